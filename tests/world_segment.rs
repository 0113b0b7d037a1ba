//! Segmentation of rendered frames against the renderer's ground-truth masks: objects found
//! as exactly one segment (centroid within the object's footprint), few extra segments.

use pickplace::kinematics::Robot;
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::segment::{SegmentOptions, segment};
use pickplace::world::{Category, Color, Scene, SceneObject, Table};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_scene(seed: u64) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let table = Table {
        size: [0.9, 1.4, 0.04],
        xyz: [0.95, 0.0, 0.70],
    };
    let mut scene = Scene {
        table,
        objects: vec![],
        state: Default::default(),
    };
    for (k, v) in [
        ("torso_lift_joint", 0.2),
        ("head_tilt_joint", 0.75),
        ("r_shoulder_pan_joint", -2.0),
        ("r_shoulder_lift_joint", 1.1),
        ("r_upper_arm_roll_joint", -1.6),
        ("r_elbow_flex_joint", -1.9),
        ("r_wrist_flex_joint", -0.5),
        ("l_shoulder_pan_joint", 2.0),
        ("l_shoulder_lift_joint", 1.1),
        ("l_upper_arm_roll_joint", 1.6),
        ("l_elbow_flex_joint", -1.9),
        ("l_wrist_flex_joint", -0.5),
    ] {
        scene.state.insert(k.into(), v);
    }
    let n = rng.random_range(3..=6);
    let mut tries = 0;
    while scene.objects.len() < n && tries < 500 {
        tries += 1;
        let c = Category::ALL[rng.random_range(0..Category::ALL.len())];
        let s = match c {
            Category::Plate => [0.18, 0.18, 0.025],
            Category::Banana => [0.18, 0.06, 0.04],
            Category::Bottle => [0.07, 0.07, 0.22],
            Category::Bowl => [0.15, 0.15, 0.07],
            Category::Box => [0.14, 0.12, 0.09],
            _ => [0.07, 0.07, 0.09],
        };
        let o = SceneObject {
            id: format!("o{}", scene.objects.len()),
            category: c,
            color: Color::ALL[rng.random_range(0..Color::ALL.len())],
            size: s,
            xyz: [
                rng.random_range(0.62..1.05),
                rng.random_range(-0.4..0.4),
                0.72 + s[2] / 2.0,
            ],
            yaw: rng.random_range(-1.5..1.5),
        };
        let mut cand = scene.clone();
        cand.objects.push(o);
        // Keep a few centimetres between objects: touching objects are a separate test.
        let spaced = cand.objects.iter().take(cand.objects.len() - 1).all(|p| {
            let q = cand.objects.last().unwrap();
            let d = ((p.xyz[0] - q.xyz[0]).powi(2) + (p.xyz[1] - q.xyz[1]).powi(2)).sqrt();
            d > 0.5 * (p.size[0].max(p.size[1]) + q.size[0].max(q.size[1])) * 1.42 / 1.0 + 0.03
        });
        if spaced && cand.validate().is_ok() {
            scene = cand;
        }
    }
    scene
}

#[test]
fn separated_objects_are_found_as_one_segment_each() {
    let robot = Robot::pr2();
    let (mut objects, mut found, mut extra) = (0, 0, 0);
    for seed in 0..8 {
        let scene = random_scene(seed);
        let f = render(&scene, &robot, Intrinsics::default()).unwrap();
        let (plane, segs) = segment(
            &f.depth,
            &f.rgb,
            &f.intrinsics,
            &f.pose,
            &SegmentOptions::default(),
        );
        let plane = plane.expect("table found");
        assert!(
            (plane.d / plane.normal.z - 0.72).abs() < 0.01,
            "table height {}",
            plane.d
        );
        let mut used = vec![false; segs.len()];
        for o in &scene.objects {
            objects += 1;
            let hits: Vec<usize> = (0..segs.len())
                .filter(|&k| o.footprint_contains(segs[k].centroid.x, segs[k].centroid.y, -0.01))
                .collect();
            if hits.len() == 1 {
                found += 1;
                used[hits[0]] = true;
            }
        }
        extra += used.iter().filter(|u| !**u).count();
    }
    assert!(
        found as f64 >= 0.95 * objects as f64,
        "found {found} of {objects}"
    );
    assert!(
        extra as f64 <= 0.05 * objects as f64,
        "{extra} extra segments for {objects} objects"
    );
}
