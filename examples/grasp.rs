//! The `grasp` contract binary (see `../shared/CONTRACTS.md`):
//! `cargo run --release --example grasp -- --cloud SCENE.ply --target LABEL --out OUT.json [--reachable]`
//!
//! Extra options: `--state STATE.json` (a joint name -> value map for `--reachable`;
//! default the contract's typical state), `--seed N`, `--max N`.
//! Extra output fields: `width`/`opening` per grasp, `stats` (where candidates were lost),
//! `reason` when no grasp came out, `joint_names` for `q`.

use std::time::Instant;

use pickplace::collision::{PointCloud, RobotSpheres};
use pickplace::grasp::{
    GraspOptions, GripperModel, HeuristicScorer, Reachability, ReachabilityOptions, sample_grasps,
};
use pickplace::kinematics::Robot;
use pickplace::world::scenes::typical_state;
use serde_json::{Value, json};

fn fail(msg: &str) -> ! {
    eprintln!("grasp: {msg}");
    std::process::exit(2)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let flag = |n: &str| {
        args.iter()
            .position(|a| a == n)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let t0 = Instant::now();
    let cloud_path = flag("--cloud").unwrap_or_else(|| fail("give --cloud SCENE.ply"));
    let target: u32 = flag("--target")
        .unwrap_or_else(|| fail("give --target LABEL"))
        .parse()
        .unwrap_or_else(|_| fail("--target must be a non-negative integer label"));
    let bytes = std::fs::read(&cloud_path)
        .unwrap_or_else(|e| fail(&format!("cannot read {cloud_path}: {e}")));
    let out_path = flag("--out");
    let mut opts = GraspOptions::default();
    if let Some(s) = flag("--seed") {
        opts.seed = s
            .parse()
            .unwrap_or_else(|_| fail("--seed must be an integer"));
    }
    if let Some(s) = flag("--max") {
        opts.max_grasps = s
            .parse()
            .unwrap_or_else(|_| fail("--max must be an integer"));
    }
    let reachable = args.iter().any(|a| a == "--reachable");
    let doc = match PointCloud::from_ply(&bytes) {
        Err(e) => empty(&format!("{e}"), t0),
        Ok(cloud) => run(&cloud, target, &opts, reachable, flag("--state"), t0),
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
                serde_json::from_str(&text)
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
