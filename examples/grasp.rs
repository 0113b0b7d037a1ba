//! The `grasp` contract binary (`docs/cli.md`):
//! `cargo run --release --example grasp -- --cloud SCENE.ply --target LABEL --out OUT.json [--reachable]`
//!
//! Extra options: `--state STATE.json` (a joint name -> value map for `--reachable`;
//! default the contract's typical state), `--seed N`, `--max N`.
//! Extra output fields: `width`/`opening` per grasp, `stats` (where candidates were lost),
//! `reason` when no grasp came out, `joint_names` for `q`.

#[path = "common/args.rs"]
mod args;

use std::time::Instant;

use pickplace::collision::{PointCloud, RobotSpheres};
use pickplace::grasp::{
    GraspOptions, GripperModel, HeuristicScorer, Reachability, ReachabilityOptions, sample_grasps,
};
use pickplace::kinematics::Robot;
use pickplace::world::scenes::typical_state;
use serde_json::{Value, json};

const USAGE: &str = "usage: grasp --cloud SCENE.ply --target LABEL [--out OUT.json] [--reachable] [--state STATE.json] [--viewpoint X,Y,Z] [--seed N] [--max N]

Samples antipodal grasps for the PR2 gripper on the points of segment LABEL of a labelled
point cloud (PLY, points in base_footprint, as perceive writes it) and ranks them, best
first. --reachable also solves IK for right_arm_and_torso and checks the robot against
the cloud; --state gives that IK's joint state (a JSON name -> value map, default the
typical state). Writes JSON to OUT.json (stdout without --out): grasps (pose of
r_gripper_tool_frame, width, score, reachable, q), candidates, grasp_us, and reason when no
grasp came out. Exit status 0 when an answer was written, 2 on bad input (the problem on
stderr). See docs/cli.md.";

fn fail(msg: &str) -> ! {
    eprintln!("grasp: {msg}");
    std::process::exit(2)
}

fn main() {
    let args = args::Args::parse(
        "grasp",
        USAGE,
        &[
            "--cloud",
            "--target",
            "--out",
            "--state",
            "--seed",
            "--max",
            "--viewpoint",
        ],
        &["--reachable"],
        0,
    );
    let t0 = Instant::now();
    let cloud_path = args.required("--cloud", "SCENE.ply");
    let target: u32 = args
        .parsed("--target", "a non-negative integer label")
        .unwrap_or_else(|| args.fail("--target LABEL is required"));
    let mut opts = GraspOptions::default();
    if let Some(s) = args.parsed("--seed", "a non-negative integer") {
        opts.seed = s;
    }
    if let Some(m) = args.parsed::<usize>("--max", "a positive integer") {
        if m == 0 {
            args.fail("--max must be a positive integer, got `0`");
        }
        opts.max_grasps = m;
    }
    if let Some(v) = args.value("--viewpoint") {
        let xyz: Vec<f64> = v
            .split(',')
            .map(|c| c.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .unwrap_or_else(|_| args.fail(&format!("--viewpoint must be X,Y,Z, got `{v}`")));
        if xyz.len() != 3 || xyz.iter().any(|c| !c.is_finite()) {
            args.fail(&format!(
                "--viewpoint must be three finite numbers X,Y,Z, got `{v}`"
            ));
        }
        opts.viewpoint = Some(nalgebra::Point3::new(xyz[0], xyz[1], xyz[2]));
    }
    let bytes = std::fs::read(&cloud_path)
        .unwrap_or_else(|e| fail(&format!("cannot read {cloud_path}: {e}")));
    let out_path = args.value("--out");
    let reachable = args.switch("--reachable");
    let doc = match PointCloud::from_ply(&bytes) {
        Err(e) => empty(&format!("{cloud_path}: {e}"), t0),
        Ok(cloud) => run(&cloud, target, &opts, reachable, args.value("--state"), t0),
    };
    let text = serde_json::to_string_pretty(&doc).expect("JSON values serialise");
    match out_path {
        Some(p) => {
            std::fs::write(&p, text).unwrap_or_else(|e| fail(&format!("cannot write {p}: {e}")))
        }
        None => println!("{text}"),
    }
}

fn empty(reason: &str, t0: Instant) -> Value {
    json!({"grasps": [], "candidates": 0, "reason": reason,
           "grasp_us": t0.elapsed().as_secs_f64() * 1e6})
}

fn run(
    cloud: &PointCloud,
    target: u32,
    opts: &GraspOptions,
    reachable: bool,
    state_path: Option<String>,
    t0: Instant,
) -> Value {
    let gripper = GripperModel::pr2();
    let mut result = match sample_grasps(cloud, target, &gripper, opts, &HeuristicScorer) {
        Ok(r) => r,
        Err(e) => return empty(&e.to_string(), t0),
    };
    let mut joint_names: Vec<String> = Vec::new();
    let mut reason = result.reason.map(|r| r.explain().to_owned());
    if reachable && !result.grasps.is_empty() {
        let robot = Robot::pr2();
        let spheres = RobotSpheres::pr2(&robot).expect("the PR2 sphere model loads");
        let map: std::collections::BTreeMap<String, f64> = match state_path {
            Some(p) => {
                let text = std::fs::read_to_string(&p)
                    .unwrap_or_else(|e| fail(&format!("cannot read {p}: {e}")));
                args::from_json(&text)
                    .unwrap_or_else(|e| fail(&format!("{p}: not a joint name -> value map: {e}")))
            }
            None => typical_state(),
        };
        let state = match robot.state_from_map(map.iter().map(|(k, v)| (k.as_str(), *v))) {
            Ok(s) => s,
            Err(e) => return empty(&e.to_string(), t0),
        };
        match Reachability::new(
            &robot,
            &spheres,
            &state,
            cloud,
            target,
            &ReachabilityOptions::default(),
        ) {
            Ok(reach) => {
                joint_names = reach
                    .ik()
                    .chain()
                    .joints()
                    .iter()
                    .map(|&j| robot.joint(j).name.clone())
                    .collect();
                reach.filter(&mut result.grasps);
                if !result.grasps.iter().any(|g| g.reachable) {
                    reason = Some(
                        pickplace::grasp::NoGraspReason::Unreachable
                            .explain()
                            .to_owned(),
                    );
                }
            }
            Err(e) => return empty(&e.to_string(), t0),
        }
    }
    let grasp_us = t0.elapsed().as_secs_f64() * 1e6;
    let grasps: Vec<Value> = result
        .grasps
        .iter()
        .map(|g| {
            let t = g.pose.translation.vector;
            let q = g.pose.rotation.quaternion();
            json!({
                "pose": {"xyz": [t.x, t.y, t.z], "quat_xyzw": [q.i, q.j, q.k, q.w]},
                "width": g.width,
                "opening": g.opening,
                "score": g.score,
                "reachable": g.reachable,
                "q": g.q,
                "antipodal_deg": g.features.antipodal_angle.to_degrees(),
            })
        })
        .collect();
    let s = result.stats;
    json!({
        "grasps": grasps,
        "candidates": result.candidates,
        "grasp_us": grasp_us,
        "reason": reason,
        "joint_names": joint_names,
        "stats": {"orientations": s.orientations, "too_wide": s.too_wide, "collisions": s.collisions,
                  "too_few_points": s.too_few_points, "not_antipodal": s.not_antipodal, "passed": s.passed},
    })
}
