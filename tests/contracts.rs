//! The contract binaries (`ik`, `plan`) run as a user runs them: JSON in, JSON out, with
//! the fields `../shared/CONTRACTS.md` fixes. `cargo test` builds the examples beside the
//! test binaries, which is where these tests find them.

use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap().join("examples");
    let p = dir.join(name);
    assert!(
        p.exists(),
        "example binary {} not built (cargo test builds examples)",
        p.display()
    );
    p
}

fn data(name: &str) -> String {
    format!("{}/examples/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn run(bin: &str, args: &[&str]) -> Value {
    let out = Command::new(example(bin)).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{bin} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{bin} printed no JSON ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

#[test]
fn ik_binary_follows_the_contract() {
    let v = run("ik", &["--requests", &data("ik_request.json")]);
    let names: Vec<&str> = v["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 7);
    assert_eq!(names[0], "r_shoulder_pan_joint");
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), 4);
    for r in &results[..3] {
        assert_eq!(r["ok"], true, "{r}");
        assert_eq!(r["q"].as_array().unwrap().len(), 7);
        assert!(r["pos_err"].as_f64().unwrap() <= 1e-4 && r["rot_err"].as_f64().unwrap() <= 1e-3);
        assert!(r["solve_us"].as_f64().unwrap() > 0.0);
    }
    assert_eq!(results[3]["ok"], false, "2 m away is unreachable");
    assert!(
        results[3]["error"]
            .as_str()
            .unwrap()
            .contains("unreachable")
    );
}

#[test]
fn plan_binary_follows_the_contract() {
    let dir = std::env::temp_dir().join("pickplace_plan_contract");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out.json");
    let o = Command::new(example("plan"))
        .args([
            "--problem",
            &data("plan_problem.json"),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["ok"], true, "{v}");
    assert_eq!(v["status"], "solved");
    assert_eq!(v["joint_names"].as_array().unwrap().len(), 7);
    let path = v["path"].as_array().unwrap();
    assert!(path.len() >= 2);
    assert_eq!(
        path[0],
        serde_json::json!([-2.0, 1.1, -1.6, -1.9, 0.0, -0.5, 0.0])
    );
    let pts = v["trajectory"]["points"].as_array().unwrap();
    let mut last = -1.0;
    for p in pts {
        let t = p["time_from_start"].as_f64().unwrap();
        assert!(t > last || t == 0.0);
        last = t;
        for k in ["positions", "velocities", "accelerations"] {
            assert_eq!(p[k].as_array().unwrap().len(), 7);
        }
    }
    assert!(v["plan_us"].as_f64().unwrap() > 0.0);

    // Start in collision: the arm through the table.
    let mut prob: Value =
        serde_json::from_str(&std::fs::read_to_string(data("plan_problem.json")).unwrap()).unwrap();
    prob["start"] = serde_json::json!([0.0, 0.4, 0.0, -0.15, 0.0, -0.1, 0.0]);
    let bad = dir.join("start_in_collision.json");
    std::fs::write(&bad, prob.to_string()).unwrap();
    let v = run("plan", &["--problem", bad.to_str().unwrap()]);
    assert_eq!(v["ok"], false);
    assert_eq!(v["status"], "start_in_collision");
    assert!(
        v["detail"].as_str().unwrap().contains("table"),
        "{}",
        v["detail"]
    );

    // The left arm (which the right arm's group does not move) held out into a block:
    // every state is in collision, said as such and not blamed on the right arm.
    let mut left: Value =
        serde_json::from_str(&std::fs::read_to_string(data("plan_problem.json")).unwrap()).unwrap();
    left["state"] = serde_json::json!({"torso_lift_joint": 0.2});
    left["obstacles"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!(
            {"id": "block", "shape": "box", "size": [0.3, 0.12, 0.3], "xyz": [0.55, 0.19, 1.0]}
        ));
    let left_path = dir.join("robot_in_collision.json");
    std::fs::write(&left_path, left.to_string()).unwrap();
    let v = run("plan", &["--problem", left_path.to_str().unwrap()]);
    assert_eq!(v["status"], "robot_in_collision", "{v}");
    let detail = v["detail"].as_str().unwrap();
    assert!(
        detail.contains("block") && detail.contains("l_"),
        "{detail}"
    );
    assert!(v["planner_us"].is_number(), "{v}");

    // Malformed input: a clear status, still JSON.
    let junk = dir.join("junk.json");
    std::fs::write(&junk, "{\"start\": [1, 2").unwrap();
    let v = run("plan", &["--problem", junk.to_str().unwrap()]);
    assert_eq!(v["status"], "invalid_input");
    prob["start"] = serde_json::json!([-2.0, 1.1, -1.6, -1.9, 0.0, -0.5, 0.0]);
    prob["obstacles"][0]["size"] = serde_json::json!([0.9, -1.0, 0.04]);
    std::fs::write(&bad, prob.to_string()).unwrap();
    let v = run("plan", &["--problem", bad.to_str().unwrap()]);
    assert_eq!(v["status"], "invalid_input");
    assert!(v["detail"].as_str().unwrap().contains("obstacle 0"));
}

#[test]
fn perceive_binary_follows_the_contract() {
    let dir = std::env::temp_dir().join("pickplace_perceive_contract");
    let _ = std::fs::remove_dir_all(&dir);
    let o = Command::new(example("perceive"))
        .args([
            "--scene",
            &data("scene.json"),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["rgb.png", "depth.png", "cloud.ply", "segments.json"] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("segments.json")).unwrap()).unwrap();
    let segs = v["segments"].as_array().unwrap();
    assert_eq!(segs.len(), 3, "three objects in the scene");
    for s in segs {
        assert!(s["label"].as_u64().unwrap() >= 1);
        assert_eq!(s["xyz"].as_array().unwrap().len(), 3);
        assert_eq!(s["bbox"].as_array().unwrap().len(), 4);
        assert!(s["points"].as_u64().unwrap() > 100);
    }
    assert!(v["perceive_us"].as_f64().unwrap() > 0.0);
    let cloud =
        pickplace::collision::PointCloud::from_ply(&std::fs::read(dir.join("cloud.ply")).unwrap())
            .unwrap();
    assert!(cloud.normals.is_some() && cloud.colors.is_some() && cloud.labels.is_some());
    let depth =
        pickplace::world::image_io::decode(&std::fs::read(dir.join("depth.png")).unwrap()).unwrap();
    assert_eq!(
        (depth.width, depth.height, depth.channels, depth.bit_depth),
        (640, 480, 1, 16)
    );
    // Round trip: the written frame, read back as a "real" camera frame, segments the same.
    let cam = serde_json::json!({"width": 640, "height": 480, "fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5,
        "depth_scale": 0.001, "frame": "wide_stereo_optical_frame", "pose": camera_pose_json()});
    std::fs::write(dir.join("camera.json"), cam.to_string()).unwrap();
    let dir2 = dir.join("again");
    let o = Command::new(example("perceive"))
        .args([
            "--rgb",
            dir.join("rgb.png").to_str().unwrap(),
            "--depth",
            dir.join("depth.png").to_str().unwrap(),
            "--camera",
            dir.join("camera.json").to_str().unwrap(),
            "--out",
            dir2.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v2: Value =
        serde_json::from_str(&std::fs::read_to_string(dir2.join("segments.json")).unwrap())
            .unwrap();
    assert_eq!(v2["segments"].as_array().unwrap().len(), 3);
}

fn camera_pose_json() -> Value {
    let scene =
        pickplace::world::Scene::from_json(&std::fs::read_to_string(data("scene.json")).unwrap())
            .unwrap();
    let robot = pickplace::kinematics::Robot::pr2();
    let q = scene.check_state(&robot).unwrap();
    let x = pickplace::world::camera::camera_pose(&robot, &q).unwrap();
    let t = x.translation.vector;
    let r = x.rotation.coords;
    serde_json::json!({"xyz": [t.x, t.y, t.z], "quat_xyzw": [r.x, r.y, r.z, r.w]})
}

fn perceived_cloud(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pickplace_contract_{name}"));
    let o = Command::new(example("perceive"))
        .args([
            "--scene",
            &data("scene.json"),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    dir.join("cloud.ply")
}

#[test]
fn grasp_binary_follows_the_contract() {
    let cloud = perceived_cloud("grasp");
    // The mug (label 3 in this scene's left-to-right order) is within the right arm's reach.
    let v = run(
        "grasp",
        &[
            "--cloud",
            cloud.to_str().unwrap(),
            "--target",
            "3",
            "--reachable",
        ],
    );
    let grasps = v["grasps"].as_array().unwrap();
    assert!(!grasps.is_empty(), "{v}");
    assert!(v["candidates"].as_u64().unwrap() >= grasps.len() as u64);
    assert!(v["grasp_us"].as_f64().unwrap() > 0.0);
    let scores: Vec<f64> = grasps
        .iter()
        .map(|g| g["score"].as_f64().unwrap())
        .collect();
    let reach: Vec<bool> = grasps
        .iter()
        .map(|g| g["reachable"].as_bool().unwrap())
        .collect();
    assert!(reach[0], "a reachable grasp comes first: {v}");
    for w in reach.windows(2) {
        assert!(w[0] || !w[1], "reachable grasps first");
    }
    for (g, s) in grasps.iter().zip(&scores) {
        assert_eq!(g["pose"]["xyz"].as_array().unwrap().len(), 3);
        let q = g["pose"]["quat_xyzw"].as_array().unwrap();
        let n: f64 = q.iter().map(|x| x.as_f64().unwrap().powi(2)).sum();
        assert!((n - 1.0).abs() < 1e-9);
        let w = g["width"].as_f64().unwrap();
        assert!(w > 0.0 && w <= 0.088, "width {w}");
        assert!(s.is_finite());
        if g["reachable"] == true {
            assert_eq!(g["q"].as_array().unwrap().len(), 8, "right_arm_and_torso");
        } else {
            assert!(g["q"].is_null());
        }
    }
    // Bad input: an unknown label answers with no grasps and a reason.
    let v = run(
        "grasp",
        &["--cloud", cloud.to_str().unwrap(), "--target", "42"],
    );
    assert!(v["grasps"].as_array().unwrap().is_empty());
    assert!(v["reason"].as_str().unwrap().contains("42"), "{v}");
}

#[test]
fn place_binary_follows_the_contract() {
    for rel in ["left", "right", "behind", "in front", "inside"] {
        let v = run(
            "place",
            &[
                "--scene",
                &data("scene.json"),
                "--held",
                "can",
                "--relation",
                rel,
                "--reference",
                "bowl",
            ],
        );
        assert_eq!(v["ok"], true, "{rel}: {v}");
        assert_eq!(v["status"], "solved");
        assert_eq!(v["relation_holds"], true);
        assert_eq!(v["pose"]["xyz"].as_array().unwrap().len(), 3);
        assert_eq!(v["pose"]["quat_xyzw"].as_array().unwrap().len(), 4);
        let p = v["probability"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&p) && p > 0.0);
        assert!(v["solver"]["status"].as_str().unwrap().contains("Solved"));
        assert!(v["solver"]["iterations"].as_u64().unwrap() > 0);
        assert!(v["place_us"].as_f64().unwrap() > 0.0);
    }
    // On top of a bowl a can does not span: nothing would hold it there.
    let v = run(
        "place",
        &[
            "--scene",
            &data("scene.json"),
            "--held",
            "can",
            "--relation",
            "on top",
            "--reference",
            "bowl",
        ],
    );
    assert_eq!(v["ok"], false, "{v}");
    assert_eq!(v["status"], "no_support");
    assert!(v["pose"].is_null());
    assert!(v["detail"].as_str().unwrap().contains("bowl"), "{v}");
    // Inside something that is not a container: refused with the reason.
    let v = run(
        "place",
        &[
            "--scene",
            &data("scene.json"),
            "--held",
            "can",
            "--relation",
            "inside",
            "--reference",
            "mug",
        ],
    );
    assert_eq!(v["ok"], false);
    assert_eq!(v["status"], "not_a_container");
    let v = run(
        "place",
        &[
            "--scene",
            &data("scene.json"),
            "--held",
            "can",
            "--relation",
            "under",
            "--reference",
            "mug",
        ],
    );
    assert_eq!(v["ok"], false);
    assert_eq!(v["status"], "unknown_relation");
}

#[test]
fn ground_binary_follows_the_contract() {
    let v = run(
        "ground",
        &["--scene", &data("scene.json"), "--expr", "the yellow mug"],
    );
    let xyz: Vec<f64> = v["target"]["xyz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    // The mug stands at (0.7, -0.25).
    assert!(
        (xyz[0] - 0.7).abs() < 0.05 && (xyz[1] + 0.25).abs() < 0.05,
        "{v}"
    );
    assert_eq!(v["target"]["bbox"].as_array().unwrap().len(), 4);
    assert_eq!(v["ambiguous"], false);
    assert!(v["question"].is_null());
    assert!(v["score"].as_f64().unwrap() > 0.5);
    assert!(v["ground_us"].as_f64().unwrap() > 0.0);
    assert!(!v["candidates"].as_array().unwrap().is_empty());
    // A whole instruction: relation and reference from its place clause.
    let v = run(
        "ground",
        &[
            "--scene",
            &data("scene.json"),
            "--expr",
            "pick up the red can and put it inside the blue bowl",
        ],
    );
    assert_eq!(v["relation"], "inside");
    let r: Vec<f64> = v["reference"]["xyz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!(
        (r[0] - 0.85).abs() < 0.06 && (r[1] - 0.3).abs() < 0.06,
        "{v}"
    );
    // A weak match is confirmed by a question, never presented as certain.
    let v = run(
        "ground",
        &["--scene", &data("scene.json"), "--expr", "the cup"],
    );
    assert_eq!(v["ambiguous"], true);
    assert!(v["question"].as_str().unwrap().starts_with("Do you mean"));
    // Unknown words: an error, no target.
    let v = run(
        "ground",
        &["--scene", &data("scene.json"), "--expr", "the glorp"],
    );
    assert!(v["target"].is_null());
    assert!(v["error"].as_str().unwrap().contains("glorp"));
}

#[test]
fn pick_and_place_binary_writes_the_report() {
    let dir = std::env::temp_dir().join("pickplace_contract_pnp");
    let o = Command::new(example("pick_and_place"))
        .args([
            "--instruction",
            "pick up the cup and put it in front of the left bowl",
            "--answers",
            "yes",
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 1);
    let s = &steps[0];
    for k in [
        "instruction",
        "questions",
        "answers",
        "target_id",
        "reference_id",
        "relation",
        "grasped",
        "placed",
        "relation_holds",
        "plan_us",
        "total_us",
    ] {
        assert!(s.get(k).is_some(), "step lacks `{k}`: {s}");
    }
    assert_eq!(s["target_id"], "cup");
    assert_eq!(s["reference_id"], "bowl_left");
    assert_eq!(s["relation"], "in front");
    assert_eq!(s["grasped"], true, "{s}");
    assert_eq!(s["placed"], true, "{s}");
    assert_eq!(s["relation_holds"], true, "{s}");
    assert!(s["failure"].is_null(), "a success has a null failure: {s}");
    let objs = v["final_objects"].as_array().unwrap();
    assert_eq!(objs.len(), 6);
    let cup = objs.iter().find(|o| o["id"] == "cup").unwrap();
    let x = cup["xyz"][0].as_f64().unwrap();
    assert!(x < 0.74 - 0.075, "in front of the left bowl: {cup}");
    for f in ["top_before.png", "top_after.png", "step1_camera.png"] {
        assert!(dir.join(f).exists(), "{f} written");
    }
}

/// The report's `failure` of a step that stopped: an object with one of the seven stages, a
/// reason code, a sentence and the ids involved.
fn typed_failure(s: &Value) -> (&str, &str) {
    let f = s["failure"]
        .as_object()
        .unwrap_or_else(|| panic!("failure object: {s}"));
    let mut keys: Vec<&str> = f.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(keys, ["detail", "ids", "reason", "stage"], "{s}");
    let stage = f["stage"].as_str().unwrap();
    assert!(
        [
            "perceive", "ground", "grasp", "plan", "execute", "place", "verify"
        ]
        .contains(&stage),
        "{s}"
    );
    let reason = f["reason"].as_str().unwrap();
    assert!(
        !reason.is_empty() && reason.chars().all(|c| c.is_ascii_lowercase() || c == '_'),
        "{s}"
    );
    assert!(!f["detail"].as_str().unwrap().is_empty(), "{s}");
    assert!(
        f["ids"].as_array().unwrap().iter().all(Value::is_string),
        "{s}"
    );
    (stage, reason)
}

#[test]
fn pick_and_place_reports_a_failed_step_by_stage_and_reason() {
    let dir = std::env::temp_dir().join(format!(
        "pickplace_contract_pnp_fail_{}",
        std::process::id()
    ));
    let report_in = |scene: &[&str], instruction: &str| -> Value {
        let o = Command::new(example("pick_and_place"))
            .args(scene)
            .args([
                "--instruction",
                instruction,
                "--no-pictures",
                "--out",
                dir.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap()
    };
    let report = |instruction: &str| report_in(&[], instruction);
    // An object that is not there: stopped at grounding, nothing grasped.
    let v = report("pick up the red can and put it in the box");
    let s = &v["steps"][0];
    assert_eq!(typed_failure(s), ("ground", "not_found"));
    assert!(
        s["failure"]["detail"].as_str().unwrap().contains("red can"),
        "{s}"
    );
    assert_eq!(s["grasped"], false);
    // Words the parser does not know: a grounding failure too.
    let v = report("put the glorp in the box");
    let s = &v["steps"][0];
    assert_eq!(typed_failure(s), ("ground", "unknown_words"));
    assert!(
        s["failure"]["detail"].as_str().unwrap().contains("glorp"),
        "{s}"
    );
    // A ball at the table's far edge, 1.37 m from the nearer shoulder: out of reach, said
    // before any motion, with the distance.
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("far_ball.json");
    std::fs::write(
        &scene,
        r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.7]},
        "objects": [
          {"id": "ball", "category": "ball", "color": "black", "size": [0.074, 0.074, 0.074],
           "xyz": [1.32, 0.0, 0.757], "yaw": 0.0},
          {"id": "box", "category": "box", "color": "blue", "size": [0.14, 0.12, 0.09],
           "xyz": [0.68, -0.05, 0.765], "yaw": 0.3}],
        "state": {"head_tilt_joint": 0.75, "torso_lift_joint": 0.2,
          "l_elbow_flex_joint": -1.9, "l_shoulder_lift_joint": 1.1, "l_shoulder_pan_joint": 2.0,
          "l_upper_arm_roll_joint": 1.6, "l_wrist_flex_joint": -0.5,
          "r_elbow_flex_joint": -1.9, "r_shoulder_lift_joint": 1.1, "r_shoulder_pan_joint": -2.0,
          "r_upper_arm_roll_joint": -1.6, "r_wrist_flex_joint": -0.5}}"#,
    )
    .unwrap();
    let v = report_in(
        &["--scene", scene.to_str().unwrap()],
        "put the ball in the box",
    );
    let s = &v["steps"][0];
    assert_eq!(typed_failure(s), ("grasp", "out_of_reach"));
    assert_eq!(s["failure"]["ids"], serde_json::json!(["ball"]), "{s}");
    assert!(
        s["failure"]["detail"].as_str().unwrap().contains("1.37 m"),
        "{s}"
    );
    assert_eq!(s["grasped"], false);
    assert_eq!(s["plan_us"], 0.0, "no motion was planned: {s}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A robot that is not the PR2 (three joints, two links as an STL mesh through
/// `package://`): planned around a post, the path checked here on the mesh itself (parry's
/// triangle mesh against the post's box) at 0.5 degree steps.
#[test]
fn plan_binary_plans_for_a_robot_from_files() {
    use pickplace::kinematics::{FkWorkspace, Robot};
    use pickplace::nalgebra::{Isometry3, Point3, Vector3};
    use pickplace::parry3d::math::{Pose, Vector};
    use pickplace::parry3d::shape::{Cuboid, Cylinder, TriMesh as ParryMesh};
    let prob_path = data("arm3/plan_arm3.json");
    let v = run("plan", &["--problem", &prob_path]);
    assert_eq!(v["status"], "solved", "{v}");
    assert_eq!(v["joint_names"], serde_json::json!(["j1", "j2", "j3"]));
    let path: Vec<Vec<f64>> = serde_json::from_value(v["path"].clone()).unwrap();
    assert!(path.len() >= 3, "the post is in the straight way: {path:?}");

    let robot =
        Robot::from_urdf(&std::fs::read_to_string(data("arm3/arm3.urdf")).unwrap()).unwrap();
    let mesh = pickplace::collision::TriMesh::from_file(std::path::Path::new(&data(
        "arm3/meshes/link.stl",
    )))
    .unwrap();
    let verts: Vec<Vector> = mesh
        .vertices
        .iter()
        .map(|p| Vector::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    let link_mesh = ParryMesh::new(verts, mesh.triangles.clone()).unwrap();
    let post = Cuboid::new(Vector::new(0.05, 0.05, 0.6));
    let post_pose = Pose::from_translation(Vector::new(0.3, 0.0, 0.6));
    let tool = Cylinder::new(0.05, 0.03);
    let to_pose = |x: &Isometry3<f64>| pickplace::collision::convert::pose_to_parry(x);
    let ids = ["link1", "link2", "tool"].map(|n| robot.link_id(n).unwrap());
    let joints = ["j1", "j2", "j3"].map(|n| robot.joint_id(n).unwrap());
    let mut ws = FkWorkspace::new(&robot);
    let mut state = robot.default_state();
    let mut samples = 0;
    for w in path.windows(2) {
        let steps = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| ((b - a).abs() / 0.5f64.to_radians()).ceil() as usize)
            .max()
            .unwrap()
            .max(1);
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            for (j, (a, b)) in joints.iter().zip(w[0].iter().zip(&w[1])) {
                state[robot.joint(*j).variable.unwrap()] = a + (b - a) * t;
            }
            robot.forward(&state, &mut ws);
            for (i, link) in ids.iter().enumerate() {
                let x = *ws.pose(*link);
                let hit = if i < 2 {
                    pickplace::parry3d::query::intersection_test(
                        &to_pose(&x),
                        &link_mesh,
                        &post_pose,
                        &post,
                    )
                } else {
                    let x = x
                        * Isometry3::translation(0.0, 0.0, 0.05)
                        * Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
                    pickplace::parry3d::query::intersection_test(
                        &to_pose(&x),
                        &tool,
                        &post_pose,
                        &post,
                    )
                }
                .unwrap()
                .intersecting;
                assert!(!hit, "link {i} meets the post at {:?}", state);
            }
            samples += 1;
        }
    }
    assert!(samples > 100);
    let _ = Point3::<f64>::origin();

    // The start moved into the post: refused, naming it.
    let mut prob: Value =
        serde_json::from_str(&std::fs::read_to_string(&prob_path).unwrap()).unwrap();
    prob["start"] = serde_json::json!([0.0, 0.8, 0.8]);
    let dir = std::env::temp_dir().join("pickplace_plan_arm3");
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["arm3.urdf", "arm3.srdf"] {
        std::fs::copy(data(&format!("arm3/{f}")), dir.join(f)).unwrap();
    }
    prob["robot"]["package_dirs"] = serde_json::json!([data("arm3")]);
    let bad = dir.join("start_in_post.json");
    std::fs::write(&bad, prob.to_string()).unwrap();
    let v = run("plan", &["--problem", bad.to_str().unwrap()]);
    assert_eq!(v["status"], "start_in_collision", "{v}");
    assert!(v["detail"].as_str().unwrap().contains("post"), "{v}");
}
