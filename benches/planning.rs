//! Criterion benchmarks: one configuration check (random right-arm configurations in a
//! generated tabletop scene), one edge validation, and one RRT-Connect plan with
//! simplification on generated problems.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pickplace::collision::RobotSpheres;
use pickplace::kinematics::Robot;
use pickplace::kinematics::ik::random_config;
use pickplace::plan::scenarios::{right_arm_checker, tabletop_problem};
use pickplace::plan::{Goal, MotionValidator, PlanOptions, plan};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn benches(c: &mut Criterion) {
    let robot = Robot::pr2();
    let spheres = RobotSpheres::pr2(&robot).unwrap();
    let p = tabletop_problem(&robot, &spheres, 1000);
    let checker = right_arm_checker(&robot, &spheres, &p.state, &p.obstacles);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let qs: Vec<Vec<f64>> = (0..4096)
        .map(|_| random_config(checker.chain(), &mut rng))
        .collect();
    let mut i = 0;
    c.bench_function("check_random_right_arm_configuration", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(checker.is_free(&qs[i]))
        })
    });
    // The same on the exact PR2 (the official meshes' convex pieces).
    let exact = Robot::pr2_exact();
    let exact_spheres = RobotSpheres::pr2_exact(&exact).unwrap();
    let pe = tabletop_problem(&exact, &exact_spheres, 1000);
    let exact_checker = right_arm_checker(&exact, &exact_spheres, &pe.state, &pe.obstacles);
    c.bench_function("check_random_right_arm_configuration_exact_pr2", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(exact_checker.is_free(&qs[i]))
        })
    });
    c.bench_function("build_right_arm_checker_exact_pr2", |b| {
        b.iter(|| {
            black_box(right_arm_checker(
                &exact,
                &exact_spheres,
                &pe.state,
                &pe.obstacles,
            ))
        })
    });
    let validator = MotionValidator::new(&checker, 0.01);
    c.bench_function("validate_start_goal_edge", |b| {
        b.iter(|| black_box(validator.edge_valid(&p.start, &p.goal)))
    });
    let problems: Vec<_> = (0..16)
        .map(|k| {
            let p = tabletop_problem(&robot, &spheres, 2000 + k);
            let c = right_arm_checker(&robot, &spheres, &p.state, &p.obstacles);
            (p, c)
        })
        .collect();
    let mut k = 0;
    let mut group = c.benchmark_group("rrt_connect");
    group.sample_size(30);
    group.bench_function("plan_tabletop_problem_with_simplification", |b| {
        b.iter(|| {
            k = (k + 1) % problems.len();
            let (p, c) = &problems[k];
            black_box(
                plan(
                    c,
                    &p.start,
                    &Goal::Joints(p.goal.clone()),
                    &PlanOptions::default(),
                )
                .status,
            )
        })
    });
    group.finish();
}

criterion_group!(planning, benches);
criterion_main!(planning);
