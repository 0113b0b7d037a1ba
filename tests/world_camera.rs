//! The simulated head camera: what it sees is where the scene says, at the right depth.

use pickplace::kinematics::Robot;
use pickplace::world::Scene;
use pickplace::world::camera::{Intrinsics, ROBOT_LABEL, render};

const SCENE: &str = r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
  "objects": [
    {"id": "can", "category": "can", "color": "red", "size": [0.07, 0.07, 0.12], "xyz": [0.8, 0.0, 0.78]},
    {"id": "bowl", "category": "bowl", "color": "blue", "size": [0.16, 0.16, 0.07], "xyz": [0.85, 0.3, 0.755]},
    {"id": "mug", "category": "mug", "color": "yellow", "size": [0.11, 0.08, 0.1], "xyz": [0.7, -0.25, 0.77], "yaw": 0.5}],
  "state": {"torso_lift_joint": 0.2, "head_tilt_joint": 0.75,
            "r_shoulder_pan_joint": -2.0, "r_shoulder_lift_joint": 1.1, "r_upper_arm_roll_joint": -1.6,
            "r_elbow_flex_joint": -1.9, "r_wrist_flex_joint": -0.5,
            "l_shoulder_pan_joint": 2.0, "l_shoulder_lift_joint": 1.1, "l_upper_arm_roll_joint": 1.6,
            "l_elbow_flex_joint": -1.9, "l_wrist_flex_joint": -0.5}}"#;

#[test]
fn objects_appear_where_the_scene_puts_them() {
    let scene = Scene::from_json(SCENE).unwrap();
    let f = render(&scene, &Robot::pr2(), Intrinsics::default()).unwrap();
    let w = f.intrinsics.width;
    for (k, o) in scene.objects.iter().enumerate() {
        let label = (k + 1) as u16;
        let pixels: Vec<usize> = (0..f.labels.len())
            .filter(|&i| f.labels[i] == label)
            .collect();
        assert!(
            pixels.len() > 200,
            "{} covers {} pixels",
            o.id,
            pixels.len()
        );
        for &i in &pixels {
            let p = f.point(i % w, i / w).expect("objects are in depth range");
            let local = o.pose().inverse() * p;
            for a in 0..3 {
                assert!(
                    local[a].abs() <= o.size[a] / 2.0 + 0.003,
                    "{}: point {p:?} outside its box",
                    o.id
                );
            }
        }
    }
    // Table pixels lie on the table top (or its front edge).
    let table: Vec<usize> = (0..f.labels.len())
        .filter(|&i| f.labels[i] == 0 && f.depth[i] > 0.0)
        .filter(|&i| f.point(i % w, i / w).is_some_and(|p| p.z > 0.5))
        .collect();
    assert!(table.len() > 20000);
    for &i in &table {
        let p = f.point(i % w, i / w).unwrap();
        assert!(
            (p.z - 0.72).abs() < 0.003 || p.x < 0.51 || p.y.abs() > 0.69,
            "table point {p:?}"
        );
    }
    // The arms are at the side, out of view of the table.
    let robot_px = f.labels.iter().filter(|&&l| l == ROBOT_LABEL).count();
    assert!(
        robot_px < f.labels.len() / 10,
        "robot covers {robot_px} pixels"
    );
    // Colours: the red can is red.
    let can: Vec<[u8; 3]> = (0..f.labels.len())
        .filter(|&i| f.labels[i] == 1)
        .map(|i| f.rgb[i])
        .collect();
    let mean = can.iter().fold([0.0; 3], |a, c| {
        [a[0] + c[0] as f64, a[1] + c[1] as f64, a[2] + c[2] as f64]
    });
    assert!(mean[0] > 2.0 * mean[1] && mean[0] > 2.0 * mean[2]);
}
