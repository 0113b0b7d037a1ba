//! Scene files: the contract's example loads; every kind of bad scene gets its own error;
//! random and truncated input never panics.

use pickplace::kinematics::Robot;
use pickplace::world::{Category, Color, Scene, SceneError, SceneObject, Support, Table};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const EXAMPLE: &str = r#"{ "table":   {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
  "objects": [ {"id": "mug1", "category": "mug", "color": "red",
                "size": [0.08, 0.08, 0.10], "xyz": [0.75, 0.2, 0.77], "yaw": 0.3} ],
  "state":   {"torso_lift_joint": 0.2, "head_tilt_joint": 0.75} }"#;

fn table() -> Table {
    Table {
        size: [0.9, 1.4, 0.04],
        xyz: [0.95, 0.0, 0.70],
    }
}

fn obj(id: &str, category: Category, size: [f64; 3], x: f64, y: f64, bottom: f64) -> SceneObject {
    SceneObject {
        id: id.into(),
        category,
        color: Color::Blue,
        size,
        xyz: [x, y, bottom + size[2] / 2.0],
        yaw: 0.0,
    }
}

fn scene(objects: Vec<SceneObject>) -> Scene {
    Scene {
        table: table(),
        objects,
        state: Default::default(),
    }
}

#[test]
fn the_contract_example_loads_and_round_trips() {
    let s = Scene::from_json(EXAMPLE).unwrap();
    assert_eq!(s.objects[0].category, Category::Mug);
    assert!((s.table.top() - 0.72).abs() < 1e-12);
    assert_eq!(s.support(0).unwrap(), Support::Table);
    let q = s.check_state(&Robot::pr2()).unwrap();
    assert_eq!(q.len(), Robot::pr2().num_variables());
    let again = Scene::from_json(&serde_json::to_string(&s).unwrap()).unwrap();
    assert_eq!(again, s);
}

#[test]
fn unknown_category_and_colour_say_what_is_allowed() {
    let e = Scene::from_json(&EXAMPLE.replace("\"mug\"", "\"teapot\"")).unwrap_err();
    assert!(
        matches!(&e, SceneError::Json(m) if m.contains("teapot") && m.contains("banana")),
        "{e}"
    );
    let e = Scene::from_json(&EXAMPLE.replace("\"red\"", "\"mauve\"")).unwrap_err();
    assert!(
        matches!(&e, SceneError::Json(m) if m.contains("mauve") && m.contains("brown")),
        "{e}"
    );
    assert!(matches!(
        Scene::from_json("{\"table\": 3}"),
        Err(SceneError::Json(_))
    ));
}

#[test]
fn bad_scenes_get_their_own_errors() {
    let top = 0.72;
    let mut nan = scene(vec![obj(
        "a",
        Category::Can,
        [0.06, 0.06, 0.1],
        0.8,
        0.0,
        top,
    )]);
    nan.objects[0].xyz[1] = f64::NAN;
    assert!(matches!(nan.validate(), Err(SceneError::NonFinite(_))));
    let floating = scene(vec![obj(
        "a",
        Category::Can,
        [0.06, 0.06, 0.1],
        0.8,
        0.0,
        top + 0.05,
    )]);
    assert!(matches!(floating.validate(), Err(SceneError::Floating { id, .. }) if id == "a"));
    let off = scene(vec![obj(
        "a",
        Category::Can,
        [0.06, 0.06, 0.1],
        1.39,
        0.0,
        top,
    )]);
    assert!(matches!(off.validate(), Err(SceneError::OffTable(id)) if id == "a"));
    let overlap = scene(vec![
        obj("a", Category::Block, [0.06, 0.06, 0.06], 0.8, 0.0, top),
        obj("b", Category::Block, [0.06, 0.06, 0.06], 0.83, 0.02, top),
    ]);
    assert!(matches!(overlap.validate(), Err(SceneError::Overlap(a, b)) if a == "a" && b == "b"));
    let dup = scene(vec![
        obj("a", Category::Block, [0.06, 0.06, 0.06], 0.8, 0.0, top),
        obj("a", Category::Block, [0.06, 0.06, 0.06], 0.9, 0.3, top),
    ]);
    assert!(matches!(dup.validate(), Err(SceneError::DuplicateId(id)) if id == "a"));
    let huge = scene(vec![obj(
        "a",
        Category::Block,
        [0.06, 0.06, 2.0],
        0.8,
        0.0,
        top,
    )]);
    assert!(matches!(huge.validate(), Err(SceneError::BadSize { .. })));
    let mut state = scene(vec![]);
    state.state.insert("elbow_of_doom".into(), 1.0);
    assert!(
        matches!(state.check_state(&Robot::pr2()), Err(SceneError::UnknownJoint(j)) if j == "elbow_of_doom")
    );
}

#[test]
fn objects_inside_containers_and_on_top_are_supported() {
    let top = 0.72;
    let s = scene(vec![
        obj("box", Category::Box, [0.2, 0.2, 0.1], 0.8, 0.0, top),
        obj(
            "ball",
            Category::Ball,
            [0.06, 0.06, 0.06],
            0.82,
            0.01,
            top + 0.004,
        ),
        obj("plate", Category::Plate, [0.2, 0.2, 0.02], 0.9, 0.4, top),
        obj(
            "block",
            Category::Block,
            [0.05, 0.05, 0.05],
            0.9,
            0.4,
            top + 0.02,
        ),
    ]);
    s.validate().unwrap();
    assert_eq!(s.support(1).unwrap(), Support::Inside(0));
    assert_eq!(s.support(3).unwrap(), Support::OnTop(2));
    // Inside a non-container is an overlap, not a support.
    let mut bad = s.clone();
    bad.objects[0].category = Category::Block;
    assert!(bad.validate().is_err());
}

#[test]
fn true_shapes_decide_the_table_edge_and_a_bowl_s_hold() {
    let top = 0.72;
    // A ball at the table's near edge: its disc is on the table though its yawed box's
    // corners are not; a block there is off.
    let mut ball = obj("ball", Category::Ball, [0.06, 0.06, 0.06], 0.535, 0.0, top);
    ball.yaw = 0.78;
    scene(vec![ball.clone()]).validate().unwrap();
    let mut block = ball.clone();
    block.category = Category::Block;
    assert!(matches!(
        scene(vec![block]).validate(),
        Err(SceneError::OffTable(_))
    ));
    // A mug wider than the bowl's floor rests inside it on the shell, raised, below the
    // rim: inside. Where the shell holds it decides its height.
    let bowl = obj("bowl", Category::Bowl, [0.164, 0.164, 0.077], 0.7, 0.0, top);
    let floor = bowl
        .bowl_floor(
            obj("m", Category::Mug, [0.111, 0.081, 0.1], 0.7, 0.0, top).farthest_from(0.7, 0.0),
        )
        .unwrap();
    assert!(floor > 0.02 && floor < 0.077, "{floor}");
    let mug = obj(
        "mug",
        Category::Mug,
        [0.111, 0.081, 0.1],
        0.7,
        0.0,
        top + floor,
    );
    let s = scene(vec![bowl.clone(), mug]);
    s.validate().unwrap();
    assert_eq!(s.support(1).unwrap(), Support::Inside(0));
    // Two balls whose boxes' corners cross but whose discs do not touch stand clear; a
    // ball and a block likewise, and a ball reaching into the block's side does not.
    let mut a = obj("a", Category::Ball, [0.06, 0.06, 0.06], 0.7, 0.3, top);
    let mut b = obj(
        "b",
        Category::Ball,
        [0.06, 0.06, 0.06],
        0.7 + 0.046,
        0.3 + 0.046,
        top,
    );
    a.yaw = 0.0;
    b.yaw = 0.0;
    scene(vec![a.clone(), b]).validate().unwrap();
    let block = obj(
        "k",
        Category::Block,
        [0.06, 0.06, 0.06],
        0.7 + 0.053,
        0.3 + 0.053,
        top,
    );
    scene(vec![a.clone(), block]).validate().unwrap();
    let near = obj(
        "k",
        Category::Block,
        [0.06, 0.06, 0.06],
        0.7 + 0.05,
        0.3,
        top,
    );
    assert!(matches!(
        scene(vec![a, near]).validate(),
        Err(SceneError::Overlap(_, _))
    ));
    // A mug by its body and handle: a ball in the empty corner of the mug's box beside the
    // handle stands clear, one at the handle's end does not.
    let mug = obj("m", Category::Mug, [0.107, 0.08, 0.1], 0.7, -0.3, top);
    let corner = obj(
        "c",
        Category::Ball,
        [0.04, 0.04, 0.04],
        0.7 + 0.0535 + 0.01,
        -0.3 + 0.04 + 0.01,
        top,
    );
    scene(vec![mug.clone(), corner]).validate().unwrap();
    let end = obj(
        "e",
        Category::Ball,
        [0.04, 0.04, 0.04],
        0.7 + 0.0535 + 0.015,
        -0.3,
        top,
    );
    assert!(matches!(
        scene(vec![mug.clone(), end]).validate(),
        Err(SceneError::Overlap(_, _))
    ));
    // The same mug with its handle's side over the table's near edge is off the table,
    // with the empty corners of its box over the edge but body and handle on it, it is on.
    let mut over = mug.clone();
    over.xyz[0] = 0.5 + 0.045;
    over.yaw = std::f64::consts::PI;
    assert!(matches!(
        scene(vec![over.clone()]).validate(),
        Err(SceneError::OffTable(_))
    ));
    over.yaw = std::f64::consts::FRAC_PI_2;
    over.xyz[0] = 0.5 + 0.0405;
    scene(vec![over]).validate().unwrap();
    // A box as wide as the bowl is not held by it.
    let wide = obj(
        "wide",
        Category::Box,
        [0.15, 0.15, 0.05],
        0.7,
        0.0,
        top + 0.03,
    );
    assert!(!wide.inside(&bowl));
}

#[test]
fn random_and_truncated_scene_files_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let bytes = EXAMPLE.as_bytes();
    for _ in 0..500 {
        let cut = rng.random_range(0..bytes.len());
        let mut b = bytes[..cut].to_vec();
        if !b.is_empty() && rng.random_bool(0.5) {
            let i = rng.random_range(0..b.len());
            b[i] = rng.random_range(32..127);
        }
        let _ = Scene::from_json(&String::from_utf8_lossy(&b));
    }
}
