//! Planning benchmark on generated PR2 tabletop problems (see `pickplace::plan::scenarios`):
//! configuration checks per second on one core, RRT-Connect planning time (median, p95),
//! success and path length, side by side with the `rrt` crate's `dual_rrt_connect` on the
//! same checker. Writes every solved path to `--paths FILE` (JSON) for
//! `benches/anchors/plan_mesh_check.py`, which re-checks them against the reference meshes.
//!
//! `cargo run --release --example plan_benchmark -- [N] [--first SEED] [--paths FILE] [--no-baseline] [--exact]`

#[path = "common/args.rs"]
mod args;

use std::cell::RefCell;
use std::time::{Duration, Instant};

use pickplace::collision::RobotSpheres;
use pickplace::kinematics::Robot;
use pickplace::kinematics::ik::random_config;
use pickplace::plan::scenarios::{right_arm_checker, tabletop_problem};
use pickplace::plan::{Goal, MotionValidator, PlanOptions, PlanStatus, plan};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[((v.len() as f64 - 1.0) * p).round() as usize]
}

const USAGE: &str =
    "usage: plan_benchmark [N] [--first VALUE] [--paths VALUE] [--no-baseline] [--exact]

Planning benchmark on generated PR2 tabletop problems (see
`pickplace::plan::scenarios`): configuration checks per second on one core, RRT-Connect
planning time (median, p95), success and path length, side by side with the `rrt`
crate's `dual_rrt_connect` on the same checker. Writes every solved path to `--paths
FILE` (JSON) for `benches/anchors/plan_mesh_check.py`, which re-checks them against the
reference meshes. --exact plans on Robot::pr2_exact (the official meshes' convex pieces).";

fn main() {
    let args = args::Args::parse(
        "plan_benchmark",
        USAGE,
        &["--first", "--paths"],
        &["--no-baseline", "--exact"],
        1,
    );
    let flag = |n: &str| args.value(n);
    let n: usize = args.positional(0, "a count").unwrap_or(100);
    let first: u64 = args.parsed("--first", "a number").unwrap_or(1000);
    let baseline = !args.switch("--no-baseline");
    let exact = args.switch("--exact");
    let (robot, spheres) = if exact {
        let r = Robot::pr2_exact();
        let s = RobotSpheres::pr2_exact(&r).expect("spheres");
        (r, s)
    } else {
        let r = Robot::pr2();
        let s = RobotSpheres::pr2(&r).expect("spheres");
        (r, s)
    };
    println!(
        "model: {}",
        if exact {
            "Robot::pr2_exact (official meshes as convex pieces)"
        } else {
            "Robot::pr2 (fitted primitives)"
        }
    );

    // Collision checks per second: random right-arm configurations in generated scenes.
    let mut checks = 0usize;
    let mut free = 0usize;
    let mut check_time = Duration::ZERO;
    for s in 0..20u64 {
        let p = tabletop_problem(&robot, &spheres, first + s);
        let c = right_arm_checker(&robot, &spheres, &p.state, &p.obstacles);
        let mut rng = ChaCha8Rng::seed_from_u64(s);
        let qs: Vec<Vec<f64>> = (0..20000)
            .map(|_| random_config(c.chain(), &mut rng))
            .collect();
        let t = Instant::now();
        for q in &qs {
            free += c.is_free(q) as usize;
        }
        check_time += t.elapsed();
        checks += qs.len();
    }
    println!(
        "collision checks: {:.2e} per second on one core ({} random configurations, {:.1}% free)",
        checks as f64 / check_time.as_secs_f64(),
        checks,
        100.0 * free as f64 / checks as f64
    );

    let mut times = Vec::new();
    let mut lengths = Vec::new();
    let mut solved = 0;
    let mut b_times = Vec::new();
    let mut b_solved = 0;
    let mut paths = Vec::new();
    for k in 0..n as u64 {
        let p = tabletop_problem(&robot, &spheres, first + k);
        let checker = right_arm_checker(&robot, &spheres, &p.state, &p.obstacles);
        let mut opts = PlanOptions::default();
        opts.rrt.seed = k;
        let t = Instant::now();
        let r = plan(&checker, &p.start, &Goal::Joints(p.goal.clone()), &opts);
        let dt = t.elapsed().as_secs_f64() * 1e3;
        times.push(dt);
        if r.status == PlanStatus::Solved {
            solved += 1;
            let len = pickplace::plan::path_length(&r.path);
            lengths.push(len);
            let obstacles: Vec<_> = p
                .obstacles
                .iter()
                .map(|o| {
                    let t = o.pose.translation.vector;
                    let q = o.pose.rotation.coords;
                    match &o.shape {
                        pickplace::collision::ObstacleShape::Box { size } => json!({"id": o.id, "shape": "box", "size": [size.x, size.y, size.z], "xyz": [t.x, t.y, t.z], "quat_xyzw": [q.x, q.y, q.z, q.w]}),
                        pickplace::collision::ObstacleShape::Cylinder { radius, length } => json!({"id": o.id, "shape": "cylinder", "radius": radius, "length": length, "xyz": [t.x, t.y, t.z], "quat_xyzw": [q.x, q.y, q.z, q.w]}),
                        _ => unreachable!("scenarios use boxes and cylinders"),
                    }
                })
                .collect();
            // Every movable joint, mimic joints (the fingers) at their masters' values: the
            // re-check's model would otherwise leave them at zero.
            let value = |j: &pickplace::kinematics::Joint| -> Option<f64> {
                match (&j.mimic, j.variable) {
                    (Some(m), _) => robot
                        .joint(m.joint)
                        .variable
                        .map(|v| m.multiplier * p.state[v] + m.offset),
                    (None, Some(v)) => Some(p.state[v]),
                    _ => None,
                }
            };
            let state: serde_json::Map<String, serde_json::Value> = robot
                .joints()
                .iter()
                .filter_map(|j| value(j).map(|v| (j.name.clone(), json!(v))))
                .collect();
            paths.push(
                json!({"seed": p.seed, "state": state, "obstacles": obstacles, "path": r.path}),
            );
        } else {
            eprintln!("problem {}: {:?} {}", p.seed, r.status, r.detail);
        }
        if baseline {
            // The rrt crate on the same checker: states checked with the same inflated
            // geometry, edges only implicitly through its step length.
            let validator = MotionValidator::new(&checker, 0.01);
            let c = checker.chain().clone();
            let rng = RefCell::new(ChaCha8Rng::seed_from_u64(k));
            let t = Instant::now();
            let res = rrt::dual_rrt_connect(
                &p.start,
                &p.goal,
                |q: &[f64]| validator.state_valid(q),
                || {
                    let mut r = rng.borrow_mut();
                    (0..c.dof())
                        .map(|i| r.random_range(c.lower()[i]..c.upper()[i]))
                        .collect()
                },
                0.05,
                200_000,
            );
            b_times.push(t.elapsed().as_secs_f64() * 1e3);
            b_solved += res.is_ok() as usize;
        }
    }
    let mean_len = lengths.iter().sum::<f64>() / lengths.len().max(1) as f64;
    println!(
        "pickplace RRT-Connect: {n} problems, solved {:.1}%, median {:.3} ms, p95 {:.3} ms, max {:.3} ms, mean path length {:.2} rad",
        100.0 * solved as f64 / n as f64,
        pct(&mut times.clone(), 0.5),
        pct(&mut times.clone(), 0.95),
        pct(&mut times, 1.0),
        mean_len
    );
    if baseline {
        println!(
            "rrt crate dual_rrt_connect (same checker, step 0.05 rad, no simplification): solved {:.1}%, median {:.3} ms, p95 {:.3} ms",
            100.0 * b_solved as f64 / n as f64,
            pct(&mut b_times.clone(), 0.5),
            pct(&mut b_times, 0.95)
        );
    }
    if let Some(f) = flag("--paths") {
        std::fs::write(&f, serde_json::to_string(&paths).unwrap()).expect("write paths");
        println!("wrote {} solved paths to {f}", paths.len());
    }
}
