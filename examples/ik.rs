//! The `ik` contract binary (`docs/cli.md`):
//! `cargo run --release --example ik -- --requests REQ.json --out OUT.json`
//!
//! Extra request fields: `"mode"`: `"pose"` (default), `"position"` or `"free_approach"`;
//! `"rng_seed"`: seed of random seeds and restarts; `"total_timeout_ms"`: the whole
//! request's budget (default 60000). Extra result fields: `attempts`, `analytic`, `error`
//! (why a target failed).

#[path = "common/args.rs"]
mod args;

use std::time::{Duration, Instant};

use pickplace::kinematics::ik::pose_from_xyz_quat;
use pickplace::kinematics::{IkMode, IkOptions, IkSolver, Robot, Seed};
use serde::Deserialize;
use serde_json::{Value, json};

#[derive(Deserialize)]
struct Target {
    xyz: [f64; 3],
    quat_xyzw: [f64; 4],
}

#[derive(Deserialize)]
struct Request {
    #[serde(default = "default_group")]
    group: String,
    #[serde(default = "default_tip")]
    tip: String,
    #[serde(default = "default_base")]
    base: String,
    #[serde(default)]
    state: std::collections::BTreeMap<String, f64>,
    #[serde(default)]
    seed: Option<Value>,
    #[serde(default = "default_timeout")]
    timeout_ms: f64,
    #[serde(default)]
    mode: Option<String>,
    #[serde(default)]
    rng_seed: u64,
    #[serde(default = "default_total_timeout")]
    total_timeout_ms: f64,
    targets: Vec<Target>,
}

fn default_group() -> String {
    "right_arm".into()
}
fn default_tip() -> String {
    "r_gripper_tool_frame".into()
}
fn default_base() -> String {
    "torso_lift_link".into()
}
fn default_timeout() -> f64 {
    5.0
}
fn default_total_timeout() -> f64 {
    60_000.0
}

/// Most targets one request may hold: a million-target file is a mistake, and the
/// results must fit in memory beside it.
const MAX_TARGETS: usize = 100_000;
/// Longest `timeout_ms` for one target (ms).
const MAX_TIMEOUT_MS: f64 = 60_000.0;
/// Longest `total_timeout_ms` (ms).
const MAX_TOTAL_TIMEOUT_MS: f64 = 3_600_000.0;

const USAGE: &str = "usage: ik --requests REQ.json [--out OUT.json]

Solves inverse kinematics for each target of REQ.json and writes the results as JSON to
OUT.json (stdout without --out). REQ: {\"group\": \"right_arm\", \"tip\": \"r_gripper_tool_frame\",
\"base\": \"torso_lift_link\", \"state\": {..}, \"seed\": \"midpoint\" | \"random\" | [q..],
\"timeout_ms\": 5, \"targets\": [{\"xyz\": [..], \"quat_xyzw\": [..]}]} (at most 100000 targets).
Exit status 0 with results (a target may fail: \"ok\": false and \"error\"), 2 on bad input
(the problem on stderr and as {\"error\": ..} on stdout). See docs/cli.md.";

/// A time limit in milliseconds from the request, range-checked.
fn duration_ms(field: &str, ms: f64, max: f64) -> Duration {
    if !(ms.is_finite() && ms > 0.0 && ms <= max) {
        fail(&format!(
            "{field} must be a positive number of milliseconds, at most {max}, got {}",
            args::short_num(ms)
        ));
    }
    Duration::try_from_secs_f64(ms * 1e-3).unwrap_or_else(|e| fail(&format!("{field} = {ms}: {e}")))
}

fn fail(msg: &str) -> ! {
    eprintln!("ik: {msg}");
    println!("{}", json!({"error": msg}));
    std::process::exit(2)
}

fn main() {
    let t_start = Instant::now();
    let args = args::Args::parse("ik", USAGE, &["--requests", "--out"], &[], 0);
    let out_path = args.value("--out");
    let req_path = args.required("--requests", "REQ.json");
    let text = std::fs::read_to_string(&req_path)
        .unwrap_or_else(|e| fail(&format!("cannot read {req_path}: {e}")));
    let req: Request =
        args::from_json(&text).unwrap_or_else(|e| fail(&format!("bad request JSON: {e}")));
    if req.targets.len() > MAX_TARGETS {
        fail(&format!(
            "{} targets in one request (at most {MAX_TARGETS}): split it",
            req.targets.len()
        ));
    }
    let timeout = duration_ms("timeout_ms", req.timeout_ms, MAX_TIMEOUT_MS);
    let total = duration_ms(
        "total_timeout_ms",
        req.total_timeout_ms,
        MAX_TOTAL_TIMEOUT_MS,
    );
    let robot = Robot::pr2();
    let state = robot
        .state_from_map(req.state.iter().map(|(k, v)| (k.as_str(), *v)))
        .unwrap_or_else(|e| fail(&e.to_string()));
    let solver = IkSolver::for_group(&robot, &req.group, &req.base, &req.tip, &state)
        .unwrap_or_else(|e| fail(&e.to_string()));
    let joint_names: Vec<String> = solver
        .chain()
        .joints()
        .iter()
        .map(|&j| robot.joint(j).name.clone())
        .collect();
    let seed = match &req.seed {
        None => Seed::Midpoint,
        Some(Value::String(s)) if s == "midpoint" => Seed::Midpoint,
        Some(Value::String(s)) if s == "random" => Seed::Random,
        Some(Value::Array(a)) => Seed::Given(
            a.iter()
                .map(|v| {
                    v.as_f64()
                        .unwrap_or_else(|| fail("seed values must be numbers"))
                })
                .collect(),
        ),
        Some(other) => fail(&format!(
            "seed must be \"midpoint\", \"random\" or an array, got {other}"
        )),
    };
    let mode = match req.mode.as_deref() {
        None | Some("pose") => IkMode::Pose,
        Some("position") => IkMode::Position,
        Some("free_approach") => IkMode::FreeApproachRotation,
        Some(m) => fail(&format!("unknown mode `{m}`")),
    };
    let mut results = Vec::with_capacity(req.targets.len());
    for (i, t) in req.targets.iter().enumerate() {
        // The whole request's budget: targets past it are reported, not solved, and no
        // target may run past it.
        let left = total.saturating_sub(t_start.elapsed());
        if left.is_zero() {
            results.push(json!({"ok": false, "q": null, "solve_us": 0.0, "pos_err": null,
                                "rot_err": null, "error": format!(
                                    "not attempted: total_timeout_ms = {} spent", req.total_timeout_ms)}));
            continue;
        }
        let opts = IkOptions {
            mode,
            seed: seed.clone(),
            timeout: timeout.min(left),
            rng_seed: req.rng_seed.wrapping_add(i as u64),
            ..IkOptions::default()
        };
        let t0 = Instant::now();
        let outcome = pose_from_xyz_quat(t.xyz, t.quat_xyzw)
            .and_then(|pose| solver.solve(&pose, &opts).map(|s| (s, pose)));
        let us = t0.elapsed().as_secs_f64() * 1e6;
        results.push(match outcome {
            Ok((s, pose)) => {
                let (pe, re) = solver.residual(&s.q, &pose, mode);
                let ok = pe <= 1e-4 && re <= 1e-3 && solver.chain().within_limits(&s.q);
                json!({"ok": ok, "q": s.q, "solve_us": us, "pos_err": pe, "rot_err": re,
                       "attempts": s.attempts, "analytic": s.analytic})
            }
            Err(e) => {
                let (pe, re) = match &e {
                    pickplace::kinematics::KinematicsError::Unreachable {
                        pos_err,
                        rot_err,
                        ..
                    } => (*pos_err, *rot_err),
                    _ => (f64::NAN, f64::NAN),
                };
                json!({"ok": false, "q": null, "solve_us": us,
                       "pos_err": if pe.is_finite() { json!(pe) } else { Value::Null },
                       "rot_err": if re.is_finite() { json!(re) } else { Value::Null },
                       "error": e.to_string()})
            }
        });
    }
    let out = json!({"joint_names": joint_names, "results": results});
    let s = serde_json::to_string_pretty(&out).expect("serialisable");
    match out_path {
        Some(p) => {
            std::fs::write(&p, s).unwrap_or_else(|e| fail(&format!("cannot write {p}: {e}")))
        }
        None => println!("{s}"),
    }
}
