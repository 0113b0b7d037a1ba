//! Malformed input to the seven contract binaries, table-driven: every case must end fast
//! (a wall-clock guard kills it after 20 s and fails), without a panic, with a non-zero
//! exit or a typed failure in its JSON, and with a message that names the problem.
//!
//! The binaries are the ones `cargo test` builds beside the test binaries (as in
//! `tests/contracts.rs`); the inputs are written to a temporary folder.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// Longest any one case may run.
const GUARD: Duration = Duration::from_secs(20);

fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let p = exe
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("examples")
        .join(name);
    assert!(
        p.exists(),
        "example binary {} not built (cargo test builds examples)",
        p.display()
    );
    p
}

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/data")
        .join(name)
}

fn read_json(name: &str) -> Value {
    serde_json::from_str(&std::fs::read_to_string(data(name)).unwrap()).unwrap()
}

/// One malformed input: the binary, its arguments, and a word the answer must contain
/// (case-insensitive) to count as naming the problem.
struct Case {
    bin: &'static str,
    args: Vec<String>,
    needle: String,
}

/// What a run left: exit code (None if killed), stdout, stderr, and any JSON it wrote to
/// its `--out` (a file, or `report.json`/`segments.json` in a folder).
struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    out_file: String,
    elapsed: Duration,
}

fn run_case(c: &Case, out: &Path) -> Outcome {
    let mut args = c.args.clone();
    for a in &mut args {
        if a == "@OUT" {
            *a = out.to_string_lossy().into_owned();
        }
    }
    let t0 = Instant::now();
    let mut child = Command::new(example(c.bin))
        .args(&args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drain the pipes on their own threads so a chatty child cannot block on a full pipe.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let ho = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = so.read_to_end(&mut s);
        s
    });
    let he = std::thread::spawn(move || {
        let mut s = Vec::new();
        let _ = se.read_to_end(&mut s);
        s
    });
    let code = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st.code();
        }
        if t0.elapsed() > GUARD {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let elapsed = t0.elapsed();
    let stdout = String::from_utf8_lossy(&ho.join().unwrap()).into_owned();
    let stderr = String::from_utf8_lossy(&he.join().unwrap()).into_owned();
    let out_file = if out.is_dir() {
        ["report.json", "segments.json"]
            .iter()
            .filter_map(|f| std::fs::read_to_string(out.join(f)).ok())
            .collect()
    } else {
        std::fs::read_to_string(out).unwrap_or_default()
    };
    Outcome {
        code,
        stdout,
        stderr,
        out_file,
        elapsed,
    }
}

/// Whether a JSON answer reports a failure in its binary's vocabulary.
fn typed_failure(bin: &str, v: &Value) -> bool {
    match bin {
        "ik" => {
            v["error"].is_string()
                || v["results"]
                    .as_array()
                    .is_some_and(|r| !r.is_empty() && r.iter().all(|x| x["ok"] == false))
        }
        "plan" | "place" => v["ok"] == false && v["status"].is_string() && v["status"] != "solved",
        "grasp" => v["grasps"].as_array().is_some_and(Vec::is_empty) && v["reason"].is_string(),
        "ground" => v["target"].is_null() && v["error"].is_string(),
        "pick_and_place" => v["steps"].as_array().is_some_and(|s| {
            !s.is_empty()
                && s.iter()
                    .all(|x| !x["failure"].is_null() && x["placed"] == false)
        }),
        _ => false,
    }
}

/// Cases that need files: written once into `dir`.
fn cases(dir: &Path) -> Vec<Case> {
    let w = |name: &str, text: &str| -> String {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    };
    let wj = |name: &str, v: &Value| w(name, &v.to_string());
    let mut cases = Vec::new();
    let mut add = |bin: &'static str, args: Vec<String>, needle: &str| {
        cases.push(Case {
            bin,
            args,
            needle: needle.to_owned(),
        })
    };
    let s = |v: &str| v.to_owned();
    let missing = dir.join("no_such_file.json").to_string_lossy().into_owned();
    let folder = dir.to_string_lossy().into_owned();

    // ik
    let ik = read_json("ik_request.json");
    let ik_with = |f: &dyn Fn(&mut Value)| {
        let mut v = ik.clone();
        f(&mut v);
        v
    };
    let ik_cases: Vec<(&str, Value, &str)> = vec![
        (
            "timeout_1e308",
            ik_with(&|v| v["timeout_ms"] = json!(1e308)),
            "timeout_ms",
        ),
        (
            "timeout_neg",
            ik_with(&|v| v["timeout_ms"] = json!(-5)),
            "timeout_ms",
        ),
        (
            "timeout_zero",
            ik_with(&|v| v["timeout_ms"] = json!(0)),
            "timeout_ms",
        ),
        (
            "timeout_str",
            ik_with(&|v| v["timeout_ms"] = json!("5")),
            "timeout_ms",
        ),
        (
            "total_neg",
            ik_with(&|v| v["total_timeout_ms"] = json!(-1)),
            "total_timeout_ms",
        ),
        (
            "group",
            ik_with(&|v| v["group"] = json!("third_arm")),
            "third_arm",
        ),
        (
            "group_unicode",
            ik_with(&|v| v["group"] = json!("右腕")),
            "右腕",
        ),
        ("tip", ik_with(&|v| v["tip"] = json!("r_nose")), "r_nose"),
        ("base", ik_with(&|v| v["base"] = json!("moon")), "moon"),
        (
            "state_unknown",
            ik_with(&|v| v["state"] = json!({"elbow_of_doom": 1.0})),
            "elbow_of_doom",
        ),
        (
            "state_limits",
            ik_with(&|v| v["state"] = json!({"torso_lift_joint": 50})),
            "torso_lift_joint",
        ),
        (
            "state_huge",
            ik_with(&|v| v["state"] = json!({"head_tilt_joint": 1e308})),
            "head_tilt_joint",
        ),
        (
            "state_type",
            ik_with(&|v| v["state"] = json!({"torso_lift_joint": "high"})),
            "invalid type",
        ),
        (
            "seed_word",
            ik_with(&|v| v["seed"] = json!("sideways")),
            "seed",
        ),
        (
            "seed_strings",
            ik_with(&|v| v["seed"] = json!(["a", "b"])),
            "seed",
        ),
        (
            "mode",
            ik_with(&|v| v["mode"] = json!("telepathy")),
            "telepathy",
        ),
        (
            "targets_type",
            ik_with(&|v| v["targets"] = json!(5)),
            "targets",
        ),
        (
            "targets_missing",
            ik_with(&|v| {
                v.as_object_mut().unwrap().remove("targets");
            }),
            "targets",
        ),
        (
            "xyz_short",
            ik_with(&|v| v["targets"] = json!([{"xyz": [1, 2], "quat_xyzw": [0, 0, 0, 1]}])),
            "xyz",
        ),
        (
            "quat_zero",
            ik_with(&|v| v["targets"] = json!([{"xyz": [0.5, 0, 0], "quat_xyzw": [0, 0, 0, 0]}])),
            "quaternion",
        ),
        (
            "quat_huge",
            ik_with(&|v| {
                v["targets"] = json!([{"xyz": [0.5, 0, 0], "quat_xyzw": [1e308, 1e308, 0, 1]}])
            }),
            "quaternion",
        ),
        (
            "xyz_huge",
            ik_with(&|v| v["targets"] = json!([{"xyz": [1e308, 0, 0], "quat_xyzw": [0, 0, 0, 1]}])),
            "unreachable",
        ),
    ];
    for (name, v, needle) in ik_cases {
        let p = wj(&format!("ik_{name}.json"), &v);
        add("ik", vec![s("--requests"), p], needle);
    }
    let mut big = ik.clone();
    big["targets"] = Value::Array(vec![ik["targets"][0].clone(); 200_000]);
    add(
        "ik",
        vec![s("--requests"), wj("ik_200k.json", &big)],
        "at most 100000",
    );
    add("ik", vec![s("--requests"), w("ik_empty.json", "")], "JSON");
    add(
        "ik",
        vec![
            s("--requests"),
            w("ik_trunc.json", "{\"group\": \"right_ar"),
        ],
        "JSON",
    );
    add(
        "ik",
        vec![
            s("--requests"),
            w("ik_nan.json", "{\"targets\": [{\"xyz\": [NaN, 0, 0]}]}"),
        ],
        "JSON",
    );
    add("ik", vec![s("--requests"), missing.clone()], "no_such_file");
    add("ik", vec![s("--requests"), folder.clone()], "cannot read");
    add("ik", vec![], "--requests");
    add("ik", vec![s("--requests")], "needs a value");
    add("ik", vec![s("--bogus")], "--bogus");

    // plan
    let pp = read_json("plan_problem.json");
    let pp_with = |f: &dyn Fn(&mut Value)| {
        let mut v = pp.clone();
        f(&mut v);
        v
    };
    w("empty.urdf", "");
    w("bad.urdf", "<robot name=\"x\"><link");
    w(
        "tiny.urdf",
        "<robot name=\"tiny\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"revolute\">\
         <parent link=\"a\"/><child link=\"b\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>",
    );
    w(
        "junk.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1 2\n",
    );
    let plan_cases: Vec<(&str, Value, &str)> = vec![
        (
            "timeout_1e308",
            pp_with(&|v| v["timeout_ms"] = json!(1e308)),
            "timeout_ms",
        ),
        (
            "timeout_neg",
            pp_with(&|v| v["timeout_ms"] = json!(-1)),
            "timeout_ms",
        ),
        (
            "timeout_str",
            pp_with(&|v| v["timeout_ms"] = json!("fast")),
            "timeout_ms",
        ),
        (
            "resolution_tiny",
            pp_with(&|v| v["resolution"] = json!(1e-9)),
            "resolution",
        ),
        (
            "resolution_huge",
            pp_with(&|v| v["resolution"] = json!(1e308)),
            "resolution",
        ),
        (
            "resolution_neg",
            pp_with(&|v| v["resolution"] = json!(-0.01)),
            "resolution",
        ),
        (
            "acc_zero",
            pp_with(&|v| v["max_acceleration"] = json!(0)),
            "max_acceleration",
        ),
        (
            "acc_neg",
            pp_with(&|v| v["max_acceleration"] = json!(-2)),
            "max_acceleration",
        ),
        (
            "acc_huge",
            pp_with(&|v| v["max_acceleration"] = json!(1e308)),
            "max_acceleration",
        ),
        (
            "goal_both",
            pp_with(&|v| v["goal"]["joints"] = json!([-0.3, 0.2, -1.0, -1.2, 0.0, -0.8, 0.0])),
            "both",
        ),
        ("goal_none", pp_with(&|v| v["goal"] = json!({})), "goal"),
        (
            "goal_short",
            pp_with(&|v| v["goal"] = json!({"joints": [0.0, 0.1]})),
            "goal",
        ),
        (
            "goal_limits",
            pp_with(&|v| {
                v["goal"] = json!({"joints": [-0.3, 0.2, -1.0, -1.2, 0.0, -0.8, 0.0, 1.0]})
            }),
            "goal",
        ),
        (
            "goal_outside",
            pp_with(&|v| v["goal"] = json!({"joints": [-0.3, 9.0, -1.0, -1.2, 0.0, -0.8, 0.0]})),
            "r_shoulder_lift_joint",
        ),
        (
            "goal_quat",
            pp_with(&|v| v["goal"]["pose"]["quat_xyzw"] = json!([0, 0, 0, 0])),
            "quaternion",
        ),
        (
            "goal_tip",
            pp_with(&|v| v["goal"]["pose"]["tip"] = json!("r_thumb")),
            "r_thumb",
        ),
        (
            "start_short",
            pp_with(&|v| v["start"] = json!([0.0])),
            "start",
        ),
        (
            "start_outside",
            pp_with(&|v| v["start"][1] = json!(5.0)),
            "r_shoulder_lift_joint",
        ),
        (
            "start_str",
            pp_with(&|v| v["start"] = json!(["a"])),
            "start",
        ),
        (
            "state_limits",
            pp_with(&|v| v["state"]["torso_lift_joint"] = json!(50)),
            "torso_lift_joint",
        ),
        (
            "state_unknown",
            pp_with(&|v| v["state"]["knee_joint"] = json!(0.1)),
            "knee_joint",
        ),
        ("group", pp_with(&|v| v["group"] = json!("tail")), "tail"),
        (
            "shape",
            pp_with(&|v| v["obstacles"] = json!([{"shape": "torus", "xyz": [1, 0, 1]}])),
            "torus",
        ),
        (
            "box_neg",
            pp_with(&|v| v["obstacles"] = json!([{"shape": "box", "size": [1, -1, 1]}])),
            "obstacle 0",
        ),
        (
            "sphere_zero",
            pp_with(&|v| v["obstacles"] = json!([{"shape": "sphere", "radius": 0}])),
            "radius",
        ),
        (
            "sphere_huge",
            pp_with(&|v| {
                v["obstacles"] = json!([{"id": "planet", "shape": "sphere", "radius": 1e308}])
            }),
            "planet",
        ),
        (
            "cloud_missing",
            pp_with(&|v| v["cloud"] = json!("no_such_cloud.ply")),
            "no_such_cloud",
        ),
        (
            "cloud_junk",
            pp_with(&|v| v["cloud"] = json!(dir.join("junk.ply").to_string_lossy())),
            "junk.ply",
        ),
        (
            "attached_shape",
            pp_with(&|v| v["attached"] = json!({"shape": "cloud", "link": "r_gripper_tool_frame"})),
            "cloud",
        ),
        (
            "robot_missing",
            pp_with(&|v| v["robot"] = json!({"urdf": "no_such_robot.urdf"})),
            "no_such_robot.urdf",
        ),
        (
            "robot_empty",
            pp_with(&|v| v["robot"] = json!({"urdf": dir.join("empty.urdf").to_string_lossy()})),
            "empty.urdf",
        ),
        (
            "robot_bad",
            pp_with(&|v| v["robot"] = json!({"urdf": dir.join("bad.urdf").to_string_lossy()})),
            "bad.urdf",
        ),
        (
            "robot_srdf_missing",
            pp_with(&|v| {
                v["robot"] =
                    json!({"urdf": dir.join("tiny.urdf").to_string_lossy(), "srdf": "no_such.srdf"})
            }),
            "no_such.srdf",
        ),
        (
            "robot_other",
            pp_with(&|v| v["robot"] = json!({"urdf": dir.join("tiny.urdf").to_string_lossy()})),
            "tiny",
        ),
        (
            "robot_type",
            pp_with(&|v| v["robot"] = json!("pr2")),
            "robot",
        ),
    ];
    for (name, v, needle) in plan_cases {
        let p = wj(&format!("plan_{name}.json"), &v);
        add("plan", vec![s("--problem"), p], needle);
    }
    add(
        "plan",
        vec![s("--problem"), w("plan_empty.json", "")],
        "JSON",
    );
    add(
        "plan",
        vec![s("--problem"), w("plan_trunc.json", "{\"start\": [1, 2")],
        "JSON",
    );
    add(
        "plan",
        vec![s("--problem"), w("plan_array.json", "[1, 2, 3]")],
        "JSON",
    );
    add(
        "plan",
        vec![s("--problem"), missing.clone()],
        "no_such_file",
    );
    add("plan", vec![], "--problem");
    add(
        "plan",
        vec![s("--problem"), s("a"), s("b")],
        "unexpected argument",
    );

    // Scenes for perceive, place, ground and pick_and_place.
    let scene = read_json("scene.json");
    let scene_with = |f: &dyn Fn(&mut Value)| {
        let mut v = scene.clone();
        f(&mut v);
        v
    };
    let mut many = scene.clone();
    let top = scene["table"]["xyz"][2].as_f64().unwrap()
        + scene["table"]["size"][2].as_f64().unwrap() / 2.0;
    many["objects"] = Value::Array(
        (0..90_000)
            .map(|i| {
                json!({"id": format!("b{i}"), "category": "block", "color": "red", "size": [0.001, 0.001, 0.001],
                       "xyz": [0.6 + (i % 300) as f64 * 0.002, -0.3 + (i / 300) as f64 * 0.002, top + 0.0005], "yaw": 0.0})
            })
            .collect(),
    );
    let scene_cases: Vec<(&str, Value, &str)> = vec![
        (
            "state_limits",
            scene_with(&|v| v["state"]["torso_lift_joint"] = json!(50)),
            "torso_lift_joint",
        ),
        (
            "state_unknown",
            scene_with(&|v| v["state"]["wing_joint"] = json!(0.0)),
            "wing_joint",
        ),
        (
            "category",
            scene_with(&|v| v["objects"][0]["category"] = json!("teapot")),
            "teapot",
        ),
        (
            "colour",
            scene_with(&|v| v["objects"][0]["color"] = json!("octarine")),
            "octarine",
        ),
        (
            "size_neg",
            scene_with(&|v| v["objects"][0]["size"] = json!([0.1, -0.1, 0.1])),
            "size",
        ),
        (
            "xyz_huge",
            scene_with(&|v| v["objects"][0]["xyz"] = json!([1e308, 0.0, 0.77])),
            "table",
        ),
        (
            "duplicate",
            scene_with(&|v| {
                let o = v["objects"][0].clone();
                v["objects"].as_array_mut().unwrap().push(o);
            }),
            "duplicate",
        ),
        (
            "floating",
            scene_with(&|v| {
                let z = v["objects"][0]["xyz"][2].as_f64().unwrap();
                v["objects"][0]["xyz"][2] = json!(z + 0.3);
            }),
            "floats",
        ),
        (
            "table_type",
            scene_with(&|v| v["table"] = json!("wooden")),
            "table",
        ),
        ("many", many.clone(), "at most 1000"),
    ];
    let mut scene_files = Vec::new();
    for (name, v, needle) in scene_cases {
        scene_files.push((wj(&format!("scene_{name}.json"), &v), needle));
    }
    scene_files.push((w("scene_empty.json", ""), "JSON"));
    scene_files.push((w("scene_trunc.json", "{\"table\": {\"size\": [0.9"), "JSON"));
    scene_files.push((missing.clone(), "no_such_file"));
    let good_scene = data("scene.json").to_string_lossy().into_owned();
    for (p, needle) in &scene_files {
        add(
            "perceive",
            vec![s("--scene"), p.clone(), s("--out"), s("@OUT")],
            needle,
        );
        add(
            "place",
            vec![
                s("--scene"),
                p.clone(),
                s("--held"),
                s("can"),
                s("--relation"),
                s("left"),
                s("--reference"),
                s("bowl"),
            ],
            needle,
        );
    }
    for (p, needle) in scene_files.iter().take(3) {
        add(
            "ground",
            vec![s("--scene"), p.clone(), s("--expr"), s("the red can")],
            needle,
        );
        add(
            "pick_and_place",
            vec![
                s("--scene"),
                p.clone(),
                s("--instruction"),
                s("put the can in the bowl"),
                s("--no-pictures"),
                s("--out"),
                s("@OUT"),
            ],
            needle,
        );
    }

    // perceive's other arguments
    add("perceive", vec![s("--out"), s("@OUT")], "--scene");
    add(
        "perceive",
        vec![
            s("--rgb"),
            missing.clone(),
            s("--depth"),
            missing.clone(),
            s("--camera"),
            missing.clone(),
        ],
        "no_such_file",
    );
    let junk_png = w("junk.png", "not a png");
    let cam = wj(
        "camera.json",
        &json!({"width": 640, "height": 480, "fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5,
        "depth_scale": 0.001, "frame": "wide_stereo_optical_frame", "pose": {"xyz": [0, 0, 1.2], "quat_xyzw": [0, 0, 0, 1]}}),
    );
    add(
        "perceive",
        vec![
            s("--rgb"),
            junk_png.clone(),
            s("--depth"),
            junk_png.clone(),
            s("--camera"),
            cam.clone(),
        ],
        "png",
    );
    add(
        "perceive",
        vec![
            s("--scene"),
            good_scene.clone(),
            s("--rgb"),
            junk_png.clone(),
        ],
        "not both",
    );
    add(
        "perceive",
        vec![s("--scene"), good_scene.clone(), s("--noise"), s("extra")],
        "unexpected argument",
    );

    // place's other arguments
    let place = |held: &str, rel: &str, reference: &str| {
        vec![
            s("--scene"),
            good_scene.clone(),
            s("--held"),
            s(held),
            s("--relation"),
            s(rel),
            s("--reference"),
            s(reference),
        ]
    };
    add("place", place("can", "under", "bowl"), "under");
    add("place", place("can", "", "bowl"), "relation");
    add("place", place("teapot", "left", "bowl"), "teapot");
    add("place", place("can", "left", "moon"), "moon");
    add("place", place("can", "left", "can"), "can");
    add("place", place("😀", "left", "bowl"), "😀");
    add("place", place("can", "inside", "mug"), "container");
    add(
        "place",
        vec![s("--scene"), good_scene.clone(), s("--held"), s("can")],
        "--relation",
    );
    let mut src = place("can", "left", "bowl");
    src.extend([s("--source"), s("oracle")]);
    add("place", src, "oracle");

    // grasp
    let cloud = w(
        "cloud.ply",
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty int label\nend_header\n0.7 0 0.8 1\n0.7 0.01 0.8 1\n",
    );
    let grasp = |extra: &[&str]| {
        let mut a = vec![s("--cloud"), cloud.clone()];
        a.extend(extra.iter().map(|x| s(x)));
        a
    };
    add("grasp", vec![s("--target"), s("1")], "--cloud");
    add("grasp", grasp(&[]), "--target");
    add("grasp", grasp(&["--target", "-1"]), "--target");
    add("grasp", grasp(&["--target", "one"]), "--target");
    add("grasp", grasp(&["--target", "42"]), "42");
    add("grasp", grasp(&["--target", "1", "--max", "0"]), "--max");
    add("grasp", grasp(&["--target", "1", "--seed", "x"]), "--seed");
    add(
        "grasp",
        grasp(&["--target", "1", "--viewpoint", "1,2"]),
        "--viewpoint",
    );
    add(
        "grasp",
        grasp(&["--target", "1", "--viewpoint", "1,2,inf"]),
        "--viewpoint",
    );
    add(
        "grasp",
        vec![s("--cloud"), missing.clone(), s("--target"), s("1")],
        "no_such_file",
    );
    add(
        "grasp",
        vec![s("--cloud"), w("empty.ply", ""), s("--target"), s("1")],
        "ply",
    );
    add(
        "grasp",
        vec![
            s("--cloud"),
            dir.join("junk.ply").to_string_lossy().into_owned(),
            s("--target"),
            s("1"),
        ],
        "ply",
    );
    add(
        "grasp",
        vec![
            s("--cloud"),
            w(
                "binary.ply",
                "ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty float x\nend_header\n\x01\x02",
            ),
            s("--target"),
            s("1"),
        ],
        "ply",
    );

    // ground: the expression
    let ground = |expr: &str| vec![s("--scene"), good_scene.clone(), s("--expr"), s(expr)];
    add("ground", vec![s("--scene"), good_scene.clone()], "--expr");
    add("ground", ground(""), "empty");
    add("ground", ground("!!!"), "empty");
    add("ground", ground("the glorp"), "glorp");
    add("ground", ground("the 🍌 please"), "🍌");
    add("ground", ground("the red \u{7} bowl"), "unknown word");
    add(
        "ground",
        ground(&"put the cup left of the bowl ".repeat(400)),
        "at most 1000",
    );
    add("ground", ground("pick up the purple can"), "purple can");
    add("ground", ground("the bowl\u{202e}"), "unknown word");

    // pick_and_place
    let demo = data("demo_scene.json").to_string_lossy().into_owned();
    let pnp = |instruction: &str| {
        vec![
            s("--scene"),
            demo.clone(),
            s("--instruction"),
            s(instruction),
            s("--no-pictures"),
            s("--out"),
            s("@OUT"),
        ]
    };
    add(
        "pick_and_place",
        vec![
            s("--scene"),
            demo.clone(),
            s("--no-pictures"),
            s("--out"),
            s("@OUT"),
        ],
        "--instruction",
    );
    add(
        "pick_and_place",
        pnp("pick up the red can and put it in the box"),
        "red can",
    );
    add(
        "pick_and_place",
        pnp(&"put the cup in the box ".repeat(500)),
        "at most 1000",
    );
    add("pick_and_place", pnp("put the 🍌 in the box"), "🍌");
    add("pick_and_place", pnp("put the glorp in the box"), "glorp");
    add("pick_and_place", pnp("put the banana"), "where");
    let mut a = pnp("put the cup in the box");
    a.extend([s("--seed"), s("-3")]);
    add("pick_and_place", a, "--seed");
    let mut a = pnp("put the cup in the box");
    a.extend([s("--rgb"), junk_png]);
    add("pick_and_place", a, "--depth");
    add("pick_and_place", vec![s("--instruction")], "needs a value");
    add("pick_and_place", vec![s("--frobnicate")], "--frobnicate");
    cases
}

#[test]
fn every_binary_refuses_bad_input_fast_and_says_why() {
    let dir = std::env::temp_dir().join(format!("pickplace_bad_input_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cases = cases(&dir);
    assert!(cases.len() >= 100, "{} cases", cases.len());
    let next = Mutex::new(0usize);
    let failures = Mutex::new(Vec::<String>::new());
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get().min(4));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let i = {
                        let mut n = next.lock().unwrap();
                        *n += 1;
                        *n - 1
                    };
                    let Some(c) = cases.get(i) else { break };
                    let out = dir.join(format!("out_{i}"));
                    let o = run_case(c, &out);
                    let label = format!("#{i} {} {:?}", c.bin, shorten(&c.args.join(" ")));
                    let text = format!("{}\n{}\n{}", o.stdout, o.stderr, o.out_file);
                    let problem = if o.code.is_none() {
                        Some(format!("killed after {:?}", o.elapsed))
                    } else if o.code == Some(101) || o.stderr.contains("panicked") {
                        Some(format!("panicked: {}", shorten(&o.stderr)))
                    } else if o.code == Some(0) && !answer_is_failure(c.bin, &o) {
                        Some(format!(
                            "accepted (exit 0, no typed failure): {}",
                            shorten(&text)
                        ))
                    } else if !text.to_lowercase().contains(&c.needle.to_lowercase()) {
                        Some(format!(
                            "message does not name `{}`: {}",
                            c.needle,
                            shorten(&text)
                        ))
                    } else {
                        None
                    };
                    if let Some(p) = problem {
                        failures.lock().unwrap().push(format!("{label}: {p}"));
                    }
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

fn answer_is_failure(bin: &str, o: &Outcome) -> bool {
    [&o.out_file, &o.stdout].iter().any(|t| {
        serde_json::from_str::<Value>(t)
            .map(|v| typed_failure(bin, &v))
            .unwrap_or(false)
    })
}

fn shorten(s: &str) -> String {
    let s = s.trim();
    if s.chars().count() > 300 {
        format!("{}...", s.chars().take(300).collect::<String>())
    } else {
        s.to_owned()
    }
}

#[test]
fn every_binary_prints_usage_for_help() {
    for bin in [
        "ik",
        "plan",
        "perceive",
        "grasp",
        "place",
        "ground",
        "pick_and_place",
    ] {
        for flag in ["--help", "-h"] {
            let o = Command::new(example(bin)).arg(flag).output().unwrap();
            let out = String::from_utf8_lossy(&o.stdout);
            assert!(o.status.success(), "{bin} {flag}: exit {:?}", o.status);
            assert!(
                out.starts_with(&format!("usage: {bin}")),
                "{bin} {flag}: {out}"
            );
            assert!(out.contains("docs/cli.md"), "{bin} {flag}: {out}");
        }
    }
}
