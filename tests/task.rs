//! The main job end to end in the simulated world.

use pickplace::task::{Scripted, Task, TaskOptions};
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
    assert!(
        r[0].failure.as_deref().unwrap().starts_with("grounding"),
        "{:?}",
        r[0].failure
    );
    assert!(!r[0].grasped);
    // Unknown words: a language failure, nothing moved.
    let before = task.scene.clone();
    let r = task.run("pick up the flurble", &mut Scripted::default());
    assert!(r[0].failure.as_deref().unwrap().starts_with("language"));
    assert_eq!(task.scene, before);
}
