//! Property tests of forward kinematics, Jacobians and inverse kinematics.

mod common;

use nalgebra::{Isometry3, Matrix6xX, Vector3};
use pickplace::kinematics::ik::random_config;
use pickplace::kinematics::{
    Chain, FkWorkspace, IkMode, IkOptions, IkSolver, Robot, Seed, pose_error,
};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn pr2() -> &'static Robot {
    static R: std::sync::OnceLock<Robot> = std::sync::OnceLock::new();
    R.get_or_init(Robot::pr2)
}

fn right_arm_chain() -> Chain {
    let r = pr2();
    Chain::new(
        r,
        r.link_id("torso_lift_link").unwrap(),
        r.link_id("r_gripper_tool_frame").unwrap(),
    )
    .unwrap()
}

fn arm_values() -> impl Strategy<Value = Vec<f64>> {
    let c = right_arm_chain();
    let ranges: Vec<_> = (0..7).map(|i| c.lower()[i]..=c.upper()[i]).collect();
    ranges
}

fn state_values() -> impl Strategy<Value = Vec<f64>> {
    let r = pr2();
    r.variables()
        .iter()
        .map(|&j| {
            let l = r.joint(j).limits;
            l.lower..=l.upper
        })
        .collect::<Vec<_>>()
}

/// k's FK of the same URDF file, for the links whose paths have no mimic joints.
fn k_pose(kc: &k::Chain<f64>, link: &str) -> Isometry3<f64> {
    let t = kc.find_link(link).unwrap().world_transform().unwrap();
    let v = t.translation.vector;
    let q = t.rotation.quaternion();
    Isometry3::from_parts(
        nalgebra::Translation3::new(v.x, v.y, v.z),
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q.w, q.i, q.j, q.k)),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn fk_agrees_with_k_and_the_reference_urdf(state in state_values()) {
        let Some(path) = common::reference_urdf_path() else {
            return Ok(());
        };
        let r = pr2();
        let kc = k::Chain::<f64>::from_urdf_file(path).unwrap();
        for (i, &j) in r.variables().iter().enumerate() {
            let name = &r.joint(j).name;
            if let Some(node) = kc.find(name) {
                node.set_joint_position_unchecked(state[i]);
            }
        }
        kc.update_transforms();
        let mut ws = FkWorkspace::new(r);
        r.forward(&state, &mut ws);
        for link in ["r_gripper_tool_frame", "l_gripper_tool_frame", "wide_stereo_optical_frame",
                     "r_forearm_link", "head_tilt_link", "torso_lift_link", "r_wrist_roll_link"] {
            let a = k_pose(&kc, link);
            let b = ws.pose(r.link_id(link).unwrap());
            let (dp, dr) = pose_error(&a, b);
            prop_assert!(dp < 1e-9 && dr < 1e-9, "{link}: {dp} {dr}");
        }
    }

    #[test]
    fn chain_fk_equals_tree_fk(state in state_values()) {
        let r = pr2();
        let base = r.link_id("base_link").unwrap();
        let tip = r.link_id("r_gripper_tool_frame").unwrap();
        let c = Chain::new(r, base, tip).unwrap();
        let mut q = vec![0.0; c.dof()];
        c.extract(&state, &mut q);
        let mut ws = FkWorkspace::new(r);
        r.forward(&state, &mut ws);
        let tree = ws.pose(base).inverse() * ws.pose(tip);
        let (dp, dr) = pose_error(&c.fk(&q), &tree);
        prop_assert!(dp < 1e-12 && dr < 1e-12);
    }

    #[test]
    fn frame_poses_compose(state in state_values()) {
        let r = pr2();
        let a = r.link_id("base_footprint").unwrap();
        let b = r.link_id("torso_lift_link").unwrap();
        let c = r.link_id("r_gripper_tool_frame").unwrap();
        let ab = r.frame_pose(&state, a, b);
        let bc = r.frame_pose(&state, b, c);
        let ac = r.frame_pose(&state, a, c);
        let (dp, dr) = pose_error(&(ab * bc), &ac);
        prop_assert!(dp < 1e-12 && dr < 1e-12);
        let (dp, dr) = pose_error(&(ab * ab.inverse()), &Isometry3::identity());
        prop_assert!(dp < 1e-12 && dr < 1e-12);
    }

    #[test]
    fn jacobian_matches_finite_differences(q in arm_values()) {
        let c = right_arm_chain();
        let mut jac = Matrix6xX::zeros(7);
        let x = c.jacobian(&q, &mut jac);
        let h = 1e-6;
        for i in 0..7 {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let (xp, xm) = (c.fk(&qp), c.fk(&qm));
            let dv = (xp.translation.vector - xm.translation.vector) / (2.0 * h);
            let dw = (xp.rotation * xm.rotation.inverse()).scaled_axis() / (2.0 * h);
            let jv: Vector3<f64> = jac.fixed_view::<3, 1>(0, i).into_owned();
            let jw: Vector3<f64> = jac.fixed_view::<3, 1>(3, i).into_owned();
            prop_assert!((dv - jv).norm() < 1e-6, "linear column {i}: {dv:?} vs {jv:?}");
            prop_assert!((dw - jw).norm() < 1e-6, "angular column {i}");
        }
        prop_assert!(pose_error(&x, &c.fk(&q)).0 < 1e-15);
    }

    #[test]
    fn ik_round_trips_and_stays_within_limits(q in arm_values(), seed_kind in 0u8..3) {
        let r = pr2();
        let state = r.state_from_map([("torso_lift_joint", 0.2)]).unwrap();
        let ik = IkSolver::for_group(r, "right_arm", "torso_lift_link", "r_gripper_tool_frame", &state).unwrap();
        let target = ik.chain().fk(&q);
        let seed = match seed_kind { 0 => Seed::Midpoint, 1 => Seed::Random, _ => Seed::Given(ik.midpoint()) };
        let sol = ik.solve(&target, &IkOptions { seed, timeout: std::time::Duration::from_millis(50), ..IkOptions::default() }).unwrap();
        prop_assert!(ik.chain().within_limits(&sol.q));
        for (i, v) in sol.q.iter().enumerate() {
            prop_assert!(*v >= ik.chain().lower()[i] && *v <= ik.chain().upper()[i], "joint {i} = {v}");
        }
        let (dp, dr) = pose_error(&ik.chain().fk(&sol.q), &target);
        prop_assert!(dp < 1e-5 && dr < 1e-4, "{dp} {dr}");
    }

    #[test]
    fn free_approach_ik_keeps_position_and_approach(q in arm_values()) {
        let r = pr2();
        let state = r.default_state();
        let ik = IkSolver::for_group(r, "right_arm", "torso_lift_link", "r_gripper_tool_frame", &state).unwrap();
        let target = ik.chain().fk(&q);
        let opts = IkOptions { mode: IkMode::FreeApproachRotation, timeout: std::time::Duration::from_millis(50), ..IkOptions::default() };
        let sol = ik.solve(&target, &opts).unwrap();
        let x = ik.chain().fk(&sol.q);
        prop_assert!((x.translation.vector - target.translation.vector).norm() < 1e-5);
        let a = x.rotation * Vector3::x();
        let b = target.rotation * Vector3::x();
        prop_assert!(a.angle(&b) < 1e-4);
        prop_assert!(ik.chain().within_limits(&sol.q));
    }
}

#[test]
fn position_only_ik_reaches_the_point() {
    let r = pr2();
    let state = r.default_state();
    let ik = IkSolver::for_group(
        r,
        "right_arm",
        "torso_lift_link",
        "r_gripper_tool_frame",
        &state,
    )
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..50 {
        let q = random_config(ik.chain(), &mut rng);
        let target = ik.chain().fk(&q);
        let opts = IkOptions {
            mode: IkMode::Position,
            timeout: std::time::Duration::from_millis(50),
            ..IkOptions::default()
        };
        let sol = ik.solve(&target, &opts).unwrap();
        assert!(
            (ik.chain().fk(&sol.q).translation.vector - target.translation.vector).norm() < 1e-5
        );
        assert!(ik.chain().within_limits(&sol.q));
    }
}

#[test]
fn arm_and_torso_and_left_arm_solve() {
    let r = pr2();
    let state = r.default_state();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for (group, base, tip) in [
        ("right_arm_and_torso", "base_link", "r_gripper_tool_frame"),
        ("left_arm", "torso_lift_link", "l_gripper_tool_frame"),
        (
            "left_arm_and_torso",
            "base_footprint",
            "l_gripper_tool_frame",
        ),
    ] {
        let ik = IkSolver::for_group(r, group, base, tip, &state).unwrap();
        assert!(ik.has_analytic(), "{group} should use the closed form");
        let mut solved = 0;
        for _ in 0..100 {
            let q = random_config(ik.chain(), &mut rng);
            let target = ik.chain().fk(&q);
            if let Ok(s) = ik.solve(
                &target,
                &IkOptions {
                    timeout: std::time::Duration::from_millis(50),
                    ..IkOptions::default()
                },
            ) {
                let (dp, dr) = pose_error(&ik.chain().fk(&s.q), &target);
                assert!(dp < 1e-5 && dr < 1e-4 && ik.chain().within_limits(&s.q));
                solved += 1;
            }
        }
        assert!(solved >= 99, "{group}: {solved}/100");
    }
}

#[test]
fn numeric_solver_alone_solves_a_chain_without_closed_form() {
    // The head chain has no closed form here: position-only numeric solves.
    let r = pr2();
    let state = r.default_state();
    let base = r.link_id("base_link").unwrap();
    let tip = r.link_id("r_elbow_flex_link").unwrap();
    let active: Vec<_> = [
        "r_shoulder_pan_joint",
        "r_shoulder_lift_joint",
        "r_upper_arm_roll_joint",
    ]
    .iter()
    .map(|n| r.joint_id(n).unwrap())
    .collect();
    let ik = IkSolver::new(r, &active, base, tip, &state).unwrap();
    assert!(!ik.has_analytic());
    let target = ik.chain().fk(&[-0.3, 0.4, -1.0]);
    let s = ik.solve(&target, &IkOptions::default()).unwrap();
    assert!(!s.analytic);
    let (dp, dr) = pose_error(&ik.chain().fk(&s.q), &target);
    assert!(dp < 1e-5 && dr < 1e-4);
}

/// Without the numeric fallback, the closed form still solves reachable poses, and an
/// unreachable one is refused as such.
#[test]
fn closed_form_without_numeric_fallback() {
    let chain = right_arm_chain();
    let ik = IkSolver::from_chain(chain.clone());
    assert!(ik.has_analytic());
    let o = IkOptions {
        numeric_fallback: false,
        ..IkOptions::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut solved = 0;
    for _ in 0..50 {
        let q = random_config(&chain, &mut rng);
        let target = chain.fk(&q);
        if let Ok(s) = ik.solve(&target, &o) {
            assert!(pose_error(&chain.fk(&s.q), &target).0 < 1e-4);
            solved += 1;
        }
    }
    assert!(solved >= 45, "{solved} of 50");
    let far = Isometry3::translation(3.0, 0.0, 0.0);
    assert!(matches!(
        ik.solve(&far, &o),
        Err(pickplace::kinematics::KinematicsError::Unreachable { .. })
    ));
}
