//! IK benchmark on the PR2 right arm, the protocol: targets are FK of uniformly
//! random joint values inside the soft limits (`torso_lift_link` -> `r_gripper_tool_frame`,
//! torso at 0.2), every solve seeded at the limit midpoint, 5 ms timeout; solved means
//! within 1e-4 m / 1e-3 rad and inside the limits.
//!
//! `cargo run --release --example ik_benchmark -- [N] [SEED] [--mode pose|free_approach|position] [--group right_arm_and_torso --base base_link]`
//!
//! Run `benches/anchors/compare_ik.sh` for the side-by-side run with TRAC-IK and IKFast.

#[path = "common/args.rs"]
mod args;

use std::time::{Duration, Instant};

use pickplace::kinematics::ik::random_config;
use pickplace::kinematics::{IkMode, IkOptions, IkSolver, Robot};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const USAGE: &str = "usage: ik_benchmark [N] [SEED] [--mode pose|free_approach|position] [--group GROUP] [--base LINK]

IK benchmark on the PR2: targets are FK of uniformly random joint values inside the soft
limits, every solve seeded at the limit midpoint with a 5 ms timeout; solved means within
1e-4 m / 1e-3 rad and inside the limits.";

fn main() {
    let args = args::Args::parse(
        "ik_benchmark",
        USAGE,
        &["--mode", "--group", "--base"],
        &[],
        2,
    );
    let flag = |n: &str| args.value(n);
    let n: usize = args.positional(0, "a count").unwrap_or(10000);
    let seed: u64 = args.positional(1, "a seed").unwrap_or(1);
    let mode = match flag("--mode").as_deref() {
        None | Some("pose") => IkMode::Pose,
        Some("free_approach") => IkMode::FreeApproachRotation,
        Some("position") => IkMode::Position,
        Some(m) => panic!("unknown mode {m}"),
    };
    let group = flag("--group").unwrap_or_else(|| "right_arm".into());
    let base = flag("--base").unwrap_or_else(|| "torso_lift_link".into());
    let robot = Robot::pr2();
    let state = robot
        .state_from_map([("torso_lift_joint", 0.2)])
        .expect("state");
    let solver =
        IkSolver::for_group(&robot, &group, &base, "r_gripper_tool_frame", &state).expect("solver");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let opts = IkOptions {
        mode,
        timeout: Duration::from_millis(5),
        ..IkOptions::default()
    };
    let mut times = Vec::with_capacity(n);
    let mut solved = 0;
    let mut analytic = 0;
    for _ in 0..n {
        let q = random_config(solver.chain(), &mut rng);
        let target = solver.chain().fk(&q);
        let t0 = Instant::now();
        let r = solver.solve(&target, &opts);
        let dt = t0.elapsed().as_secs_f64() * 1e6;
        times.push(dt);
        if let Ok(s) = r {
            let (pe, re) = solver.residual(&s.q, &target, mode);
            if pe <= 1e-4 && re <= 1e-3 && solver.chain().within_limits(&s.q) {
                solved += 1;
                analytic += s.analytic as usize;
            }
        }
    }
    times.sort_by(f64::total_cmp);
    let mean = times.iter().sum::<f64>() / n as f64;
    let pct = |p: f64| times[((n as f64 - 1.0) * p).round() as usize];
    println!(
        "pickplace IK {group} {base}->r_gripper_tool_frame mode={mode:?} n={n} solved={:.2}% (analytic {:.2}%) mean={mean:.1}us median={:.1}us p99={:.1}us max={:.1}us",
        100.0 * solved as f64 / n as f64,
        100.0 * analytic as f64 / n as f64,
        pct(0.5),
        pct(0.99),
        times[n - 1]
    );
}
