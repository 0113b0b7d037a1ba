//! RRT-Connect, motion validation, simplification and timing.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use pickplace::collision::RobotSpheres;
use pickplace::kinematics::Robot;
use pickplace::plan::scenarios::{right_arm_checker, tabletop_problem};
use pickplace::plan::{Goal, PlanOptions, PlanStatus, plan, time_parameterize};
use proptest::prelude::*;

fn robot() -> &'static (Robot, RobotSpheres) {
    static R: std::sync::OnceLock<(Robot, RobotSpheres)> = std::sync::OnceLock::new();
    R.get_or_init(|| {
        let r = Robot::pr2();
        let s = RobotSpheres::pr2(&r).unwrap();
        (r, s)
    })
}

#[test]
fn solved_paths_are_valid_at_a_much_finer_resolution() {
    let (r, s) = robot();
    for seed in 0..12 {
        let p = tabletop_problem(r, s, 500 + seed);
        let c = right_arm_checker(r, s, &p.state, &p.obstacles);
        let mut opts = PlanOptions::default();
        opts.rrt.seed = seed;
        let res = plan(&c, &p.start, &Goal::Joints(p.goal.clone()), &opts);
        assert_eq!(
            res.status,
            PlanStatus::Solved,
            "problem {seed}: {}",
            res.detail
        );
        assert_eq!(res.path.first().unwrap(), &p.start);
        assert_eq!(res.path.last().unwrap(), &p.goal);
        for w in res.path.windows(2) {
            let steps = 400;
            for k in 0..=steps {
                let t = k as f64 / steps as f64;
                let q: Vec<f64> = w[0]
                    .iter()
                    .zip(&w[1])
                    .map(|(a, b)| a + (b - a) * t)
                    .collect();
                assert!(
                    c.is_free(&q),
                    "problem {seed}: collision along the path at t={t}"
                );
                assert!(c.chain().within_limits(&q));
            }
        }
    }
}

#[test]
fn same_seed_same_plan() {
    let (r, s) = robot();
    let p = tabletop_problem(r, s, 77);
    let c = right_arm_checker(r, s, &p.state, &p.obstacles);
    let opts = PlanOptions::default();
    let a = plan(&c, &p.start, &Goal::Joints(p.goal.clone()), &opts);
    let b = plan(&c, &p.start, &Goal::Joints(p.goal.clone()), &opts);
    assert_eq!(a.path, b.path);
}

#[test]
fn bad_requests_get_their_own_status() {
    let (r, s) = robot();
    let p = tabletop_problem(r, s, 5);
    let c = right_arm_checker(r, s, &p.state, &p.obstacles);
    let opts = PlanOptions::default();
    let through_table = vec![0.0, 0.4, 0.0, -0.15, 0.0, -0.1, 0.0];
    let res = plan(&c, &through_table, &Goal::Joints(p.goal.clone()), &opts);
    assert_eq!(res.status, PlanStatus::StartInCollision);
    assert!(res.detail.contains("table"), "{}", res.detail);
    let res = plan(&c, &p.start, &Goal::Joints(through_table.clone()), &opts);
    assert_eq!(res.status, PlanStatus::GoalInCollision);
    let mut outside = p.goal.clone();
    outside[0] = 3.0;
    assert_eq!(
        plan(&c, &p.start, &Goal::Joints(outside), &opts).status,
        PlanStatus::GoalOutsideLimits
    );
    let mut nan = p.start.clone();
    nan[2] = f64::NAN;
    assert_eq!(
        plan(&c, &nan, &Goal::Joints(p.goal.clone()), &opts).status,
        PlanStatus::InvalidInput
    );
    assert_eq!(
        plan(&c, &p.start[..3], &Goal::Joints(p.goal.clone()), &opts).status,
        PlanStatus::InvalidInput
    );
    let far = Isometry3::from_parts(Translation3::new(3.0, 0.0, 0.0), UnitQuaternion::identity());
    assert_eq!(
        plan(&c, &p.start, &Goal::Pose(far), &opts).status,
        PlanStatus::GoalUnreachable
    );
}

#[test]
fn pose_goals_are_reached() {
    let (r, s) = robot();
    let p = tabletop_problem(r, s, 11);
    let c = right_arm_checker(r, s, &p.state, &p.obstacles);
    let target = c.chain().fk(&p.goal);
    let res = plan(&c, &p.start, &Goal::Pose(target), &PlanOptions::default());
    assert_eq!(res.status, PlanStatus::Solved, "{}", res.detail);
    let end = c.chain().fk(res.path.last().unwrap());
    let (dp, dr) = pickplace::kinematics::pose_error(&end, &target);
    assert!(dp < 1e-5 && dr < 1e-4);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn timing_never_exceeds_limits(
        pts in prop::collection::vec(prop::collection::vec(-3.0f64..3.0, 3), 2..6),
        v in prop::collection::vec(0.1f64..4.0, 3),
        a in prop::collection::vec(0.1f64..8.0, 3),
    ) {
        let t = time_parameterize(&pts, &v, &a, 0.02);
        let tol = 1e-9;
        let mut last = -1.0;
        for p in &t.points {
            prop_assert!(p.time_from_start > last || (last < 0.0 && p.time_from_start == 0.0));
            last = p.time_from_start;
            for j in 0..3 {
                prop_assert!(p.velocities[j].abs() <= v[j] + tol, "velocity {} > {}", p.velocities[j], v[j]);
                prop_assert!(p.accelerations[j].abs() <= a[j] + tol, "acceleration {} > {}", p.accelerations[j], a[j]);
            }
        }
        prop_assert_eq!(&t.points.first().unwrap().positions, &pts[0]);
        prop_assert_eq!(&t.points.last().unwrap().positions, pts.last().unwrap());
        // Consecutive samples move consistently with the velocity bound.
        for w in t.points.windows(2) {
            let dt = w[1].time_from_start - w[0].time_from_start;
            for j in 0..3 {
                prop_assert!((w[1].positions[j] - w[0].positions[j]).abs() <= v[j] * dt + 1e-9);
            }
        }
    }
}

#[test]
fn displacement_bounds_every_robot_point() {
    use pickplace::kinematics::FkWorkspace;
    use pickplace::kinematics::ik::random_config;
    use pickplace::plan::MotionValidator;
    use rand::SeedableRng;
    let (r, s) = robot();
    let p = tabletop_problem(r, s, 9);
    let c = right_arm_checker(r, s, &p.state, &p.obstacles);
    let v = MotionValidator::new(&c, 0.01);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut ws = FkWorkspace::new(r);
    let points = |q: &[f64], ws: &mut FkWorkspace| -> Vec<nalgebra::Point3<f64>> {
        let mut state = p.state.clone();
        c.chain().insert(q, &mut state);
        r.forward(&state, ws);
        let mut out = Vec::new();
        for (l, ls) in s.links.iter().enumerate() {
            for (centre, rad) in ls.centres.iter().zip(&ls.radii) {
                // The sphere's centre and its extreme points along the link axes.
                for d in [
                    nalgebra::Vector3::zeros(),
                    nalgebra::Vector3::x() * *rad,
                    nalgebra::Vector3::y() * *rad,
                    nalgebra::Vector3::z() * *rad,
                ] {
                    out.push(ws.poses[l] * nalgebra::Point3::from(centre + d));
                }
            }
        }
        out
    };
    for _ in 0..60 {
        let a = random_config(c.chain(), &mut rng);
        let mut b = random_config(c.chain(), &mut rng);
        // Short and long edges.
        let shrink: f64 = rand::Rng::random_range(&mut rng, 0.02..1.0);
        for j in 0..7 {
            b[j] = a[j] + (b[j] - a[j]) * shrink;
        }
        let bound = v.displacement(&a, &b);
        let pa = points(&a, &mut ws);
        for k in 1..=20 {
            let t = k as f64 / 20.0;
            let q: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + (y - x) * t).collect();
            let pq = points(&q, &mut ws);
            let moved = pa
                .iter()
                .zip(&pq)
                .map(|(x, y)| (x - y).norm())
                .fold(0.0, f64::max);
            assert!(
                moved <= bound * t + 1e-9,
                "a point moved {moved} m, bound {} at t={t}",
                bound * t
            );
        }
    }
}
