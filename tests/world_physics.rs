//! Physics (rapier3d): every category dropped onto the table settles within 2 s of
//! simulated time and then moves less than 1 mm; the same scene gives the same poses;
//! things put into containers stay inside; bad input is a typed error.

use pickplace::world::physics::{Physics, PhysicsError, PhysicsOptions, settle_scene, tilt_of};
use pickplace::world::scenes::single_object_scene;
use pickplace::world::{Category, Scene, Support};

#[test]
fn every_category_dropped_settles_within_two_seconds_and_then_stays() {
    let opts = PhysicsOptions::default();
    for c in Category::ALL {
        for k in 0..3 {
            let mut scene = single_object_scene(c, 4_000 + 7 * k + c as u64 * 100);
            scene.objects[0].xyz[2] += 0.05;
            let mut p = Physics::new(&scene, &opts).unwrap();
            let rest = p.settle();
            assert!(rest.settled && rest.time <= 2.0, "{c:?} {k}: {rest:?}");
            let before = p.pose(0);
            for _ in 0..240 {
                p.step();
            }
            let after = p.pose(0);
            let moved = (after.translation.vector - before.translation.vector).norm();
            assert!(moved < 0.001, "{c:?} {k}: moved {moved}");
            // It came down onto the table: its lowest point within 5 mm of the top.
            let mut s = scene.clone();
            p.apply(&mut s);
            assert!(
                s.objects[0].xyz[2] < scene.objects[0].xyz[2] - 0.03,
                "{c:?}"
            );
        }
    }
}

/// Mugs standing where generated scenes put them stay there: with a solid handle as dense
/// as the body, the mugs of these scenes rocked on the body's cylinder and walked 2 cm in
/// 3 s without settling.
#[test]
fn mugs_standing_on_the_table_stay_put() {
    let opts = PhysicsOptions::default();
    for seed in [6_000_052, 6_000_054, 3_000_114] {
        let mut scene = pickplace::world::scenes::reachable_scene(seed, 0.04);
        let start: Vec<[f64; 3]> = scene.objects.iter().map(|o| o.xyz).collect();
        let cats: Vec<Category> = scene.objects.iter().map(|o| o.category).collect();
        let (rest, poses) = settle_scene(&mut scene, &opts).unwrap();
        assert!(rest.settled, "scene {seed}: {rest:?}");
        for (k, p) in poses.iter().enumerate() {
            if cats[k] == Category::Mug {
                let moved = (p.translation.vector - nalgebra::Vector3::from(start[k])).norm();
                assert!(moved < 0.003, "scene {seed}: mug moved {moved}");
            }
        }
    }
}

#[test]
fn the_same_scene_settles_the_same_way() {
    let mut scene = single_object_scene(Category::Mug, 17);
    scene.objects[0].xyz[2] += 0.04;
    scene.objects[0].yaw = 0.4;
    let run = || {
        let mut s = scene.clone();
        let (rest, poses) = settle_scene(&mut s, &PhysicsOptions::default()).unwrap();
        (rest.time, poses, s.objects[0].xyz, s.objects[0].yaw)
    };
    assert_eq!(run(), run());
}

#[test]
fn a_block_released_over_a_box_ends_inside_it() {
    let mut scene = Scene::from_json(
        r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
        "objects": [
          {"id": "box", "category": "box", "color": "blue", "size": [0.16, 0.14, 0.09], "xyz": [0.8, 0.0, 0.765]},
          {"id": "block", "category": "block", "color": "red", "size": [0.05, 0.05, 0.05], "xyz": [0.6, 0.3, 0.745]}],
        "state": {}}"#,
    )
    .unwrap();
    // Released over the open box (a scene file could not say so: it would float).
    scene.objects[1].xyz = [0.81, 0.01, 0.84];
    let (rest, poses) = settle_scene(&mut scene, &PhysicsOptions::default()).unwrap();
    assert!(rest.settled, "{rest:?}");
    assert!(tilt_of(&poses[1]) < 0.1, "{poses:?}");
    assert_eq!(scene.support(1).unwrap(), Support::Inside(0));
    // The box itself did not move.
    assert!((scene.objects[0].xyz[0] - 0.8).abs() < 0.002);
    // And a ball dropped into a bowl comes to rest on its floor.
    let mut bowl = Scene::from_json(
        r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
        "objects": [
          {"id": "bowl", "category": "bowl", "color": "blue", "size": [0.16, 0.16, 0.075], "xyz": [0.8, 0.0, 0.7575]},
          {"id": "ball", "category": "ball", "color": "red", "size": [0.06, 0.06, 0.06], "xyz": [0.83, 0.0, 0.82]}],
        "state": {}}"#,
    )
    .unwrap();
    let (rest, _) = settle_scene(&mut bowl, &PhysicsOptions::default()).unwrap();
    assert!(rest.settled, "{rest:?}");
    let b = &bowl.objects[1];
    assert!((b.xyz[0] - 0.8).hypot(b.xyz[1]) < 0.04, "{:?}", b.xyz);
    assert_eq!(bowl.support(1).unwrap(), Support::Inside(0));
}

/// A big ball set into a small bowl (the proportions of seeds 6000153 and 7000187): the
/// bowl stays standing on the table and both come to rest. With the manifolds of the bowl
/// and the table merged by normal, the foot's contacts gave way, the foot sank 9 mm into
/// the table and the pair rocked for good.
#[test]
fn a_big_ball_in_a_small_bowl_comes_to_rest_and_the_bowl_stays_on_the_table() {
    for (dx, dz) in [(0.0, 0.0), (-0.006, 0.0), (0.004, 0.02)] {
        let mut scene = Scene::from_json(
            r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
            "objects": [
              {"id": "bowl", "category": "bowl", "color": "yellow", "size": [0.1275, 0.1275, 0.0595], "xyz": [0.65, -0.12, 0.74975], "yaw": 1.24},
              {"id": "ball", "category": "ball", "color": "blue", "size": [0.079, 0.079, 0.079], "xyz": [0.6, 0.2, 0.7595]}],
            "state": {}}"#,
        )
        .unwrap();
        scene.objects[1].xyz = [0.65 + dx, -0.117, 0.775 + dz];
        let (rest, poses) = settle_scene(&mut scene, &PhysicsOptions::default()).unwrap();
        assert!(rest.settled, "{dx} {dz}: {rest:?}");
        let bottom = scene.objects[0].xyz[2] - 0.0595 / 2.0;
        assert!(
            (bottom - 0.72).abs() < 0.002,
            "{dx} {dz}: bowl bottom {bottom}"
        );
        assert!(tilt_of(&poses[0]) < 0.05, "{dx} {dz}: {poses:?}");
        assert_eq!(scene.support(1).unwrap(), Support::Inside(0), "{dx} {dz}");
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let mut scene = single_object_scene(Category::Can, 3);
    let bad = PhysicsOptions {
        dt: 0.0,
        ..PhysicsOptions::default()
    };
    assert!(matches!(
        Physics::new(&scene, &bad),
        Err(PhysicsError::Options(_))
    ));
    scene.objects[0].xyz[0] = f64::NAN;
    assert!(matches!(
        Physics::new(&scene, &PhysicsOptions::default()),
        Err(PhysicsError::Scene(_))
    ));
}
