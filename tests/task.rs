//! The main job end to end in the simulated world.

use pickplace::task::{Reason, Scripted, Stage, Task, TaskOptions};
use pickplace::world::Scene;

fn demo() -> Scene {
    Scene::from_json(include_str!("../examples/data/demo_scene.json")).unwrap()
}

#[test]
fn a_pick_and_place_moves_the_object_where_the_relation_holds() {
    let mut task = Task::new(demo(), TaskOptions::default()).unwrap();
    let reports = task.run(
        "pick up the green cup and put it in front of the left bowl",
        &mut Scripted::default(),
    );
    assert_eq!(reports.len(), 1);
    let r = &reports[0];
    assert_eq!(r.target_id.as_deref(), Some("cup"));
    assert_eq!(r.reference_id.as_deref(), Some("bowl_left"));
    assert!(r.grasped && r.placed && r.relation_holds, "{r:?}");
    assert!(r.plan_us > 0.0 && r.total_us >= r.plan_us);
    // The computation is booked to its stages, which together stay within the total.
    assert!(r.perceive_us > 0.0 && r.grasp_us > 0.0 && r.reach_us > 0.0 && r.place_us > 0.0);
    let stages = r.perceive_us + r.grasp_us + r.reach_us + r.place_us;
    assert!(
        stages <= r.total_us * 1.001 + 1.0,
        "{stages} of {}",
        r.total_us
    );
    // The world is consistent afterwards and the cup stands in front of the left bowl.
    assert!(task.scene.validate().is_ok());
    let cup = task.scene.objects.iter().find(|o| o.id == "cup").unwrap();
    let bowl = task
        .scene
        .objects
        .iter()
        .find(|o| o.id == "bowl_left")
        .unwrap();
    assert!(cup.xyz[0] < bowl.xyz[0] - (cup.size[0] + bowl.size[0]) / 2.0);
    // "it" now means the cup.
    assert_eq!(task.last.as_deref(), Some("cup"));
}

#[test]
fn ambiguity_is_asked_about_and_failures_are_reported_by_stage() {
    let mut task = Task::new(demo(), TaskOptions::default()).unwrap();
    // Three red bowls and no answers: the robot asks and stops without acting.
    let r = task.run(
        "pick up the red bowl and put it left of the cup",
        &mut Scripted::default(),
    );
    assert!(!r[0].questions.is_empty());
    let f = r[0].failure.as_ref().unwrap();
    assert!(f.is(Stage::Ground, Reason::NoAnswer), "{f:?}");
    assert!(!r[0].grasped);
    // Unknown words: stopped at grounding, nothing moved.
    let before = task.scene.clone();
    let r = task.run("pick up the flurble", &mut Scripted::default());
    let f = r[0].failure.as_ref().unwrap();
    assert!(f.is(Stage::Ground, Reason::UnknownWords), "{f:?}");
    assert!(f.detail.contains("flurble"), "{f}");
    assert_eq!(task.scene, before);
}

#[test]
fn a_sentence_that_reads_two_ways_is_asked_about() {
    // One bowl, one cube, one ball in a row: "move the bowl to the left of the cube to the
    // left of the purple ball" means either reference, so the robot asks which.
    let scene = || {
        Scene::from_json(
            r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
            "objects": [
              {"id": "bowl", "category": "bowl", "color": "orange", "size": [0.13, 0.13, 0.06], "xyz": [0.62, 0.2, 0.75]},
              {"id": "cube", "category": "block", "color": "yellow", "size": [0.06, 0.06, 0.06], "xyz": [0.65, -0.05, 0.75]},
              {"id": "ball", "category": "ball", "color": "purple", "size": [0.07, 0.07, 0.07], "xyz": [0.68, -0.3, 0.755]}],
            "state": {}}"#,
        )
        .map(|mut s| {
            s.state = demo().state;
            s
        })
        .unwrap()
    };
    let text = "move the bowl to the left of the cube to the left of the purple ball";
    let mut refs = Vec::new();
    for answer in ["yes", "no"] {
        let mut task = Task::new(scene(), TaskOptions::default()).unwrap();
        let r = &task.run(text, &mut Scripted::from_list(answer))[0];
        assert_eq!(r.target_id.as_deref(), Some("bowl"), "{r:?}");
        assert_eq!(r.questions.len(), 1, "{r:?}");
        assert!(
            r.questions[0].starts_with("Do you mean to put it to the left of the"),
            "{:?}",
            r.questions
        );
        refs.push(r.reference_id.clone().unwrap());
    }
    // Yes takes the reading asked about, no the other one.
    refs.sort();
    assert_eq!(refs, ["ball", "cube"]);
    // With no answer the best reading stands and the question is on record.
    let mut task = Task::new(scene(), TaskOptions::default()).unwrap();
    let r = &task.run(text, &mut Scripted::default())[0];
    assert_eq!(r.questions.len(), 1);
    assert!(r.reference_id.is_some() && r.failure.is_none(), "{r:?}");
}

#[test]
fn tidy_up_finds_a_box_the_category_model_misreads() {
    // Seed 8,000,000's right box stands half out of the camera's view, and the category
    // model reads it as a mug: its size says container.
    let scene = pickplace::world::scenes::tidy_scene(8_000_000, 0.04);
    let boxes: Vec<[f64; 3]> = scene
        .objects
        .iter()
        .filter(|o| o.category.is_container())
        .map(|o| o.xyz)
        .collect();
    assert_eq!(boxes.len(), 2);
    let mut task = Task::new(scene, TaskOptions::default()).unwrap();
    let moves = pickplace::task::tidy_up(
        &mut task,
        "put the coloured objects in the left box and the rest in the right one",
    )
    .expect("two containers");
    // Every object is coloured: all go to the left box (the larger y).
    let left = if boxes[0][1] > boxes[1][1] {
        boxes[0]
    } else {
        boxes[1]
    };
    assert_eq!(moves.len(), 4);
    for (_, c) in &moves {
        assert!(
            (c.x - left[0]).hypot(c.y - left[1]) < 0.05,
            "{c:?} vs {left:?}"
        );
    }
}

#[test]
fn a_bottle_goes_into_a_box_seen_from_its_corner_and_stands() {
    // An open box turned seen from the robot, a ball in it: its points' principal axes
    // are off its edges, and the box along them is centimetres too large, which would put
    // the bottle beside the ball onto the wall.
    for (yaw, seed) in [(-1.02, 1), (1.47, 2), (-0.92, 3)] {
        let scene = Scene::from_json(&format!(
            r#"{{"table": {{"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]}},
            "objects": [
              {{"id": "box1", "category": "box", "color": "red", "size": [0.224, 0.192, 0.144],
                "xyz": [0.66, 0.214, 0.792], "yaw": {yaw}}},
              {{"id": "ball1", "category": "ball", "color": "green", "size": [0.06, 0.06, 0.06],
                "xyz": [0.65, 0.21, 0.758], "yaw": 0.0}},
              {{"id": "bottle1", "category": "bottle", "color": "blue", "size": [0.06, 0.06, 0.19],
                "xyz": [0.70, -0.12, 0.815], "yaw": 0.0}}],
            "state": {{"torso_lift_joint": 0.2, "head_tilt_joint": 0.75,
              "r_shoulder_pan_joint": -2.0, "r_shoulder_lift_joint": 1.1,
              "r_upper_arm_roll_joint": -1.6, "r_elbow_flex_joint": -1.9,
              "r_wrist_flex_joint": -0.5, "l_shoulder_pan_joint": 2.0,
              "l_shoulder_lift_joint": 1.1, "l_upper_arm_roll_joint": 1.6,
              "l_elbow_flex_joint": -1.9, "l_wrist_flex_joint": -0.5}}}}"#
        ))
        .unwrap();
        let mut task = Task::new(
            scene,
            TaskOptions {
                seed,
                ..TaskOptions::default()
            },
        )
        .unwrap();
        let r = &task.run("put the bottle in the box", &mut Scripted::default())[0];
        assert!(
            r.grasped && r.placed && r.relation_holds,
            "yaw {yaw}: {r:?}"
        );
    }
}

#[test]
fn tidy_up_puts_all_four_away_where_the_boxes_are_nearly_full() {
    // Tidy scene 8,000,009 asks for three objects in one box: the third fits only when
    // what already stands in the box is planned with a small margin (with the 2 cm of
    // everything else, the mug found no room: 3 of 4 put away).
    use pickplace::world::{Color, Support};
    let scene = pickplace::world::scenes::tidy_scene(8_000_009, 0.04);
    let opts = TaskOptions {
        seed: 8_000_009,
        noise: false,
        ..TaskOptions::default()
    };
    let mut task = Task::new(scene.clone(), opts).unwrap();
    let request = "put the coloured objects in the left box and the rest in the right one";
    for _ in 0..3 {
        if task
            .run_tidy_up(request)
            .iter()
            .map(|r| r.actions)
            .sum::<usize>()
            == 0
        {
            break;
        }
    }
    let (left, right) = pickplace::world::scenes::tidy_boxes(&scene).expect("two boxes");
    let boxes = [left, right];
    for (i, o) in scene.objects.iter().enumerate() {
        if boxes.contains(&i) {
            continue;
        }
        let coloured = !matches!(o.color, Color::White | Color::Black | Color::Brown);
        let want = if coloured { left } else { right };
        assert_eq!(task.scene.support(i), Ok(Support::Inside(want)), "{}", o.id);
    }
}

/// The generated scenes' table and the robot with its arms out of the camera's view, with
/// `objects` (a JSON array's elements).
fn tabletop(objects: &str) -> Scene {
    Scene::from_json(&format!(
        r#"{{"table": {{"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.7]}},
        "objects": [{objects}],
        "state": {{"head_tilt_joint": 0.75, "torso_lift_joint": 0.2,
          "l_elbow_flex_joint": -1.9, "l_shoulder_lift_joint": 1.1, "l_shoulder_pan_joint": 2.0,
          "l_upper_arm_roll_joint": 1.6, "l_wrist_flex_joint": -0.5,
          "r_elbow_flex_joint": -1.9, "r_shoulder_lift_joint": 1.1, "r_shoulder_pan_joint": -2.0,
          "r_upper_arm_roll_joint": -1.6, "r_wrist_flex_joint": -0.5}}}}"#
    ))
    .unwrap()
}

/// A scene with a ball far to the robot's left, beyond the right arm's reach, and a box.
fn far_left_ball() -> Scene {
    tabletop(
        r#"
          {"id": "ball", "category": "ball", "color": "black", "size": [0.074, 0.074, 0.074],
           "xyz": [0.816, 0.214, 0.757], "yaw": 0.0},
          {"id": "box", "category": "box", "color": "blue", "size": [0.14, 0.12, 0.09],
           "xyz": [0.68, -0.05, 0.765], "yaw": 0.3},
          {"id": "cup", "category": "cup", "color": "red", "size": [0.08, 0.08, 0.1],
           "xyz": [0.6, -0.33, 0.77], "yaw": 0.0}"#,
    )
}

#[test]
fn the_left_arm_picks_what_the_right_cannot_reach() {
    let mut task = Task::new(
        far_left_ball(),
        TaskOptions {
            noise: false,
            ..TaskOptions::default()
        },
    )
    .unwrap();
    let r = task.run(
        "put the ball on the left of the box",
        &mut Scripted::default(),
    );
    let r = &r[0];
    assert_eq!(r.target_id.as_deref(), Some("ball"));
    assert!(r.grasped && r.placed && r.relation_holds, "{r:?}");
    assert_eq!(r.arm.as_deref(), Some("left"));
    assert!(task.scene.validate().is_ok());
    // And the cup, on the right, is the right arm's.
    let r = task.run("put the cup behind the box", &mut Scripted::default());
    assert!(r[0].grasped && r[0].relation_holds, "{:?}", r[0]);
    assert_eq!(r[0].arm.as_deref(), Some("right"));
}

/// One instruction of a generated episode: `objects` on the tabletop, the episode's seed,
/// no noise. The task (as it left the world) and the step's report.
fn episode(objects: &str, seed: u64, instruction: &str) -> (Task, pickplace::task::StepReport) {
    episode_answering(objects, seed, instruction, "")
}

/// As [`episode`], the operator giving `answers` (`"no;yes"`) to the robot's questions.
fn episode_answering(
    objects: &str,
    seed: u64,
    instruction: &str,
    answers: &str,
) -> (Task, pickplace::task::StepReport) {
    let mut task = Task::new(
        tabletop(objects),
        TaskOptions {
            noise: false,
            seed,
            ..TaskOptions::default()
        },
    )
    .unwrap();
    let r = task
        .run(instruction, &mut Scripted::from_list(answers))
        .remove(0);
    (task, r)
}

#[test]
fn what_one_arm_holds_but_cannot_place_the_other_arm_places() {
    // Generated episode 11,000,005: the right arm grasps the near block on the right, but
    // the bowl on the left is beyond its reach with the block in hand; the block is set
    // back and the left arm takes it there.
    let (task, r) = episode(
        r#"
          {"id": "bowl1", "category": "bowl", "color": "purple", "size": [0.1422, 0.1422, 0.06636],
           "xyz": [0.69338, 0.18853, 0.75318], "yaw": -0.9872},
          {"id": "block2", "category": "block", "color": "red", "size": [0.05668, 0.05668, 0.05668],
           "xyz": [0.74553, -0.18388, 0.74834], "yaw": 1.1383},
          {"id": "block3", "category": "block", "color": "black", "size": [0.05639, 0.05639, 0.05639],
           "xyz": [0.67175, -0.02814, 0.7482], "yaw": -0.3944},
          {"id": "block4", "category": "block", "color": "orange", "size": [0.05397, 0.05397, 0.05397],
           "xyz": [0.5739, -0.31087, 0.74699], "yaw": -0.0161},
          {"id": "block5", "category": "block", "color": "orange", "size": [0.06538, 0.06538, 0.06538],
           "xyz": [0.81785, -0.42223, 0.75269], "yaw": -1.1793}"#,
        11_000_005,
        "put the nearest cube in the bowl to the left of the black block",
    );
    assert_eq!(r.target_id.as_deref(), Some("block4"));
    assert_eq!(r.reference_id.as_deref(), Some("bowl1"));
    assert!(r.grasped && r.placed && r.relation_holds, "{r:?}");
    assert_eq!(r.arm.as_deref(), Some("left"));
    // Two grasps (one per arm) and one placement.
    assert_eq!((r.grasp_attempts, r.actions), (2, 3), "{r:?}");
    assert!(task.scene.validate().is_ok());
}

#[test]
fn a_held_ball_is_set_down_by_its_fitted_centre() {
    // Generated episode 11,000,137: the ball is seen by its near half, whose box lies a
    // centimetre towards the camera from the ball's centre. Set down by that box's centre,
    // the ball came to rest short of the right of the block; by its fitted axis, beyond.
    let (task, r) = episode(
        r#"
          {"id": "bowl1", "category": "bowl", "color": "purple", "size": [0.16488286250984469, 0.16488286250984469, 0.07694533583792752],
           "xyz": [0.7280625573297963, -0.10957800130091988, 0.7584726679189637], "yaw": -1.373722430846957},
          {"id": "can2", "category": "can", "color": "orange", "size": [0.0631529623323559, 0.0631529623323559, 0.10826222114118153],
           "xyz": [0.6318261301606236, -0.42318896483184204, 0.7741311105705907], "yaw": -0.5859427600355591},
          {"id": "ball3", "category": "ball", "color": "yellow", "size": [0.07359509625025612, 0.07359509625025612, 0.07359509625025612],
           "xyz": [0.8141032246981352, -0.4030205695313148, 0.756797548125128], "yaw": 1.496982364762852},
          {"id": "block4", "category": "block", "color": "orange", "size": [0.0660945121199167, 0.0660945121199167, 0.0660945121199167],
           "xyz": [0.7139894205208307, 0.19062596887215916, 0.7530472560599584], "yaw": 0.7889861588849891}"#,
        11_000_137,
        "grab the yellow object and place it on the right of the cube to the left of the yellow ball",
    );
    assert_eq!(r.target_id.as_deref(), Some("ball3"));
    assert_eq!(r.reference_id.as_deref(), Some("block4"));
    assert!(r.grasped && r.placed && r.relation_holds, "{r:?}");
    assert!(task.scene.validate().is_ok());
}

#[test]
fn beside_a_round_reference_the_relation_holds_at_its_unseen_yaw() {
    // Generated episode 11,000,275: the block goes left of a cup whose box, at the cup's
    // true yaw (invisible on a round body), is 12 cm across the table's axes; separated
    // from the cup as seen, the block came to rest 7 mm short of that box's edge.
    let (task, r) = episode(
        r#"
          {"id": "bowl1", "category": "bowl", "color": "pink", "size": [0.13561431205673485, 0.13561431205673485, 0.0632866789598096],
           "xyz": [0.6727228733786753, -0.15604395737563154, 0.7516433394799048], "yaw": 0.04833485183651742},
          {"id": "cup2", "category": "cup", "color": "black", "size": [0.08938069081785, 0.08938069081785, 0.1117258635223125],
           "xyz": [0.8104209530564324, -0.004196928024942981, 0.7758629317611562], "yaw": 1.1722357617805255},
          {"id": "block3", "category": "block", "color": "blue", "size": [0.051753103077510305, 0.051753103077510305, 0.051753103077510305],
           "xyz": [0.6121273203333346, 0.1462893679880392, 0.7458765515387551], "yaw": 0.6487799953454028},
          {"id": "block4", "category": "block", "color": "white", "size": [0.06716385298626902, 0.06716385298626902, 0.06716385298626902],
           "xyz": [0.7103828221252291, -0.4344192637210998, 0.7535819264931345], "yaw": 0.2781152206065325},
          {"id": "ball5", "category": "ball", "color": "brown", "size": [0.08009489987674451, 0.08009489987674451, 0.08009489987674451],
           "xyz": [0.7934718429563693, 0.21791824901519546, 0.7600474499383723], "yaw": 1.2929405211494873}"#,
        11_000_275,
        "move the block at the back on the left of the black item please",
    );
    assert_eq!(r.target_id.as_deref(), Some("block4"));
    assert_eq!(r.reference_id.as_deref(), Some("cup2"));
    assert!(r.grasped && r.placed && r.relation_holds, "{r:?}");
    assert!(task.scene.validate().is_ok());
}

#[test]
fn a_block_beside_a_bottle_is_aligned_by_what_surely_is_there() {
    // Generated episode 14,000,255: the cube's box along its principal axes (any, on a
    // square footprint) is 8.8 cm across, and the bottle seen by its near half lies 1.3 cm
    // towards the camera from its axis. Aligned with those, the cube came to rest 8.9 cm
    // off the bottle's line, past the 6.5 cm that the cube's and the bottle's widths allow;
    // aligned by the narrowest sides and the bottle's disc, within them.
    let (task, r) = episode(
        r#"
          {"id": "bowl1", "category": "bowl", "color": "green", "size": [0.16718476234704419, 0.16718476234704419, 0.07801955576195396],
           "xyz": [0.6793622334884183, -0.3346642401642922, 0.759009777880977], "yaw": 0.9725833846433378},
          {"id": "bowl2", "category": "bowl", "color": "red", "size": [0.1600478367932179, 0.1600478367932179, 0.07468899050350171],
           "xyz": [0.7503866110539045, -0.06725793445191552, 0.7573444952517508], "yaw": 1.4527157081419615},
          {"id": "block3", "category": "block", "color": "brown", "size": [0.0520731251836468, 0.0520731251836468, 0.0520731251836468],
           "xyz": [0.5931994545975788, 0.22021310117729437, 0.7460365625918234], "yaw": 1.0315794501576372},
          {"id": "bottle4", "category": "bottle", "color": "yellow", "size": [0.06365989681400545, 0.06365989681400545, 0.2000739614154457],
           "xyz": [0.6864761213560542, 0.12619489317489202, 0.8200369807077228], "yaw": 0.33050573410536743},
          {"id": "block5", "category": "block", "color": "orange", "size": [0.06518512503045108, 0.06518512503045108, 0.06518512503045108],
           "xyz": [0.5524199204635158, 0.06218246558893242, 0.7525925625152255], "yaw": 0.9410530163109465}"#,
        14_000_255,
        "lift the nearest block and place it right of the yellow one",
    );
    assert_eq!(r.target_id.as_deref(), Some("block5"));
    assert_eq!(r.reference_id.as_deref(), Some("bottle4"));
    assert!(r.grasped && r.placed && r.relation_holds, "{r:?}");
    assert!(task.scene.validate().is_ok());
}

#[test]
fn a_block_half_hidden_by_a_bottle_is_still_a_candidate() {
    // Generated episode 14,000,121: the green bottle hides most of the red block behind
    // it, and what shows of the block looked like a mug (0.94) to the category model, so
    // nothing matched "the block". A segment a nearer one hides is only part of its
    // object: its categories are blended towards uniform, and the block is a candidate to
    // confirm (by what it looks most like).
    let (task, r) = episode_answering(
        r#"
          {"id": "bowl1", "category": "bowl", "color": "red", "size": [0.14519341929462254, 0.14519341929462254, 0.0677569290041572],
           "xyz": [0.7825795487636146, 0.18970840099091318, 0.7538784645020786], "yaw": 0.8962081919338525},
          {"id": "bottle2", "category": "bottle", "color": "green", "size": [0.07395450681133782, 0.07395450681133782, 0.23242844997849027],
           "xyz": [0.6653557594715588, -0.11710923025293812, 0.8362142249892451], "yaw": -0.5133485432518963},
          {"id": "bottle3", "category": "bottle", "color": "brown", "size": [0.07142053875339155, 0.07142053875339155, 0.224464550367802],
           "xyz": [0.7117140876834915, -0.3893874257080158, 0.832232275183901], "yaw": 0.4680246701478763},
          {"id": "ball4", "category": "ball", "color": "red", "size": [0.06445556514334005, 0.06445556514334005, 0.06445556514334005],
           "xyz": [0.5819038449692762, 0.21158804065505105, 0.75222778257167], "yaw": -1.0907638160378839},
          {"id": "block5", "category": "block", "color": "red", "size": [0.06069431453414565, 0.06069431453414565, 0.06069431453414565],
           "xyz": [0.7937595831956189, -0.17342203337378342, 0.7503471572670728], "yaw": 0.9853488169264626}"#,
        14_000_121,
        "grab the block to the right of the red bowl and place it to the right of the brown bottle",
        "yes",
    );
    assert_eq!(r.questions, ["Do you mean the red mug?"]);
    assert_eq!(r.target_id.as_deref(), Some("block5"), "{r:?}");
    assert_eq!(r.reference_id.as_deref(), Some("bottle3"));
    assert!(r.grasped && r.placed && r.relation_holds, "{r:?}");
    assert!(task.scene.validate().is_ok());
}

#[test]
fn tidy_up_reads_other_wordings_of_the_request() {
    use pickplace::world::Color;
    let scene = pickplace::world::scenes::tidy_scene(8_000_009, 0.04);
    let (left, right) = pickplace::world::scenes::tidy_boxes(&scene).expect("two boxes");
    let opts = TaskOptions {
        seed: 8_000_009,
        noise: false,
        ..TaskOptions::default()
    };
    let mut task = Task::new(scene.clone(), opts).unwrap();
    let at = |i: usize| nalgebra::Vector2::new(scene.objects[i].xyz[0], scene.objects[i].xyz[1]);
    let near = |p: &nalgebra::Point3<f64>, i: usize| (p.xy().coords - at(i)).norm() < 0.06;
    for request in [
        "put the colorful things into the left bin and everything else into the right one",
        "clean up: the coloured objects go in the left box, all others in the right box",
    ] {
        assert!(Task::is_tidy_request(request), "`{request}`");
        let moves = pickplace::task::tidy_up(&mut task, request).unwrap();
        let objects = scene.objects.len() - 2;
        assert_eq!(moves.len(), objects, "`{request}`: {moves:?}");
        for (from, to) in &moves {
            let i = (0..scene.objects.len())
                .find(|&i| near(from, i))
                .expect("an object");
            let coloured = !matches!(
                scene.objects[i].color,
                Color::White | Color::Black | Color::Brown
            );
            let want = if coloured { left } else { right };
            assert!(
                near(to, want),
                "`{request}`: {} to {to:?}",
                scene.objects[i].id
            );
        }
    }
}

#[test]
fn beside_takes_the_other_side_where_its_own_has_no_room() {
    // The mug stands right of the can, and a long box fills the can's right side up to
    // the table's edge: "next to the can" puts it on the can's left.
    let objects = r#"
      {"id": "can", "category": "can", "color": "red", "size": [0.066, 0.066, 0.12],
       "xyz": [0.72, 0.05, 0.78], "yaw": 0.0},
      {"id": "box", "category": "box", "color": "blue", "size": [0.2, 0.58, 0.1],
       "xyz": [0.75, -0.34, 0.77], "yaw": 0.0},
      {"id": "mug", "category": "mug", "color": "yellow", "size": [0.11, 0.08, 0.1],
       "xyz": [0.56, -0.02, 0.77], "yaw": 0.0}"#;
    let (task, r) = episode(objects, 7, "put the yellow mug next to the red can");
    assert!(r.placed && r.relation_holds, "{r:?}");
    assert_eq!(r.relation.as_deref(), Some("left"), "{r:?}");
    let mug = task.scene.object_index("mug").unwrap();
    assert!(
        task.scene.objects[mug].xyz[1] > 0.05,
        "{:?}",
        task.scene.objects[mug].xyz
    );
}
