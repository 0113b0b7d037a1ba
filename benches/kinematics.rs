//! Criterion benchmarks: chain FK, whole-tree FK, Jacobian, IK (closed form and numeric).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Matrix6xX;
use pickplace::kinematics::ik::random_config;
use pickplace::kinematics::{Chain, FkWorkspace, IkMode, IkOptions, IkSolver, Robot};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn benches(c: &mut Criterion) {
    let pr2 = Robot::pr2();
    let state = pr2.state_from_map([("torso_lift_joint", 0.2)]).unwrap();
    let chain = Chain::new(
        &pr2,
        pr2.link_id("torso_lift_link").unwrap(),
        pr2.link_id("r_gripper_tool_frame").unwrap(),
    )
    .unwrap();
    let q = [-0.5, 0.3, -1.0, -1.2, 0.4, -0.8, 0.2];
    c.bench_function("fk_chain_7dof", |b| {
        b.iter(|| black_box(chain.fk(black_box(&q))))
    });
    let mut jac = Matrix6xX::zeros(7);
    c.bench_function("jacobian_7dof", |b| {
        b.iter(|| black_box(chain.jacobian(black_box(&q), &mut jac)))
    });
    let mut ws = FkWorkspace::new(&pr2);
    c.bench_function("fk_whole_pr2_tree", |b| {
        b.iter(|| pr2.forward(black_box(&state), &mut ws))
    });

    let ik = IkSolver::for_group(
        &pr2,
        "right_arm",
        "torso_lift_link",
        "r_gripper_tool_frame",
        &state,
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let targets: Vec<_> = (0..512)
        .map(|_| ik.chain().fk(&random_config(ik.chain(), &mut rng)))
        .collect();
    let mut i = 0;
    c.bench_function("ik_right_arm_random_targets_midpoint_seed", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            black_box(ik.solve(&targets[i], &IkOptions::default()).ok())
        })
    });
    let numeric = IkSolver::from_chain(ik.chain().clone());
    let opts = IkOptions {
        mode: IkMode::Position,
        ..IkOptions::default()
    };
    c.bench_function("ik_right_arm_position_only_numeric", |b| {
        b.iter(|| {
            i = (i + 1) % targets.len();
            black_box(numeric.solve(&targets[i], &opts).ok())
        })
    });
}

criterion_group!(kinematics, benches);
criterion_main!(kinematics);
