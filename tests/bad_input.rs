//! Bad input gets typed errors, never panics: malformed URDF/SRDF (including random and
//! truncated bytes), unknown names, NaN poses, unnormalised quaternions, seeds outside the
//! limits, unreachable targets.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use pickplace::kinematics::ik::pose_from_xyz_quat;
use pickplace::kinematics::{IkOptions, IkSolver, KinematicsError, Robot, Seed};
use pickplace::robots::{PR2_SRDF, PR2_URDF};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn solver() -> IkSolver {
    let r = Robot::pr2();
    IkSolver::for_group(
        &r,
        "right_arm",
        "torso_lift_link",
        "r_gripper_tool_frame",
        &r.default_state(),
    )
    .unwrap()
}

#[test]
fn truncated_and_corrupted_urdf_never_panics() {
    let bytes = PR2_URDF.as_bytes();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..60 {
        let cut = rng.random_range(0..bytes.len());
        let text = String::from_utf8_lossy(&bytes[..cut]);
        assert!(
            Robot::from_urdf(&text).is_err(),
            "truncated at {cut} should fail"
        );
        let mut corrupted = bytes.to_vec();
        for _ in 0..8 {
            let i = rng.random_range(0..corrupted.len());
            corrupted[i] = rng.random();
        }
        let _ = Robot::from_urdf(&String::from_utf8_lossy(&corrupted));
    }
    for _ in 0..200 {
        let n = rng.random_range(0..400);
        let junk: Vec<u8> = (0..n).map(|_| rng.random()).collect();
        assert!(Robot::from_urdf(&String::from_utf8_lossy(&junk)).is_err());
    }
}

#[test]
fn truncated_and_corrupted_srdf_never_panics() {
    let bytes = PR2_SRDF.as_bytes();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..100 {
        let cut = rng.random_range(1..bytes.len() - 20);
        let text = String::from_utf8_lossy(&bytes[..cut]);
        assert!(
            Robot::from_urdf_srdf(PR2_URDF, &text).is_err(),
            "truncated SRDF at {cut} should fail"
        );
        let mut corrupted = bytes.to_vec();
        for _ in 0..8 {
            let i = rng.random_range(0..corrupted.len());
            corrupted[i] = rng.random();
        }
        let _ = Robot::from_urdf_srdf(PR2_URDF, &String::from_utf8_lossy(&corrupted));
    }
}

#[test]
fn invalid_trees_are_reported() {
    let cases = [
        ("<robot name=\"r\"></robot>", "no links"),
        (
            "<robot name=\"r\"><link name=\"a\"/><link name=\"a\"/></robot>",
            "duplicate",
        ),
        (
            "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/></robot>",
            "one root",
        ),
        (
            "<robot name=\"r\"><link name=\"a\"/><joint name=\"j\" type=\"fixed\"><parent link=\"a\"/><child link=\"zz\"/></joint></robot>",
            "unknown child",
        ),
        (
            "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>",
            "zero axis",
        ),
        (
            "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/><limit lower=\"1\" upper=\"-1\" effort=\"1\" velocity=\"1\"/></joint></robot>",
            "invalid limits",
        ),
    ];
    for (text, what) in cases {
        match Robot::from_urdf(text) {
            Err(KinematicsError::MalformedUrdf(m)) => {
                assert!(m.contains(what), "{what}: got `{m}`")
            }
            other => panic!("{what}: expected MalformedUrdf, got {other:?}"),
        }
    }
    let bad_srdf = "<robot name=\"pr2\"><group name=\"g\"><joint name=\"nope\"/></group></robot>";
    assert!(
        matches!(Robot::from_urdf_srdf(PR2_URDF, bad_srdf), Err(KinematicsError::MalformedSrdf(m)) if m.contains("nope"))
    );
}

#[test]
fn unknown_names_are_typed_errors() {
    let r = Robot::pr2();
    let s = r.default_state();
    assert!(matches!(
        IkSolver::for_group(&r, "no_arm", "torso_lift_link", "r_gripper_tool_frame", &s),
        Err(KinematicsError::UnknownGroup(_))
    ));
    assert!(matches!(
        IkSolver::for_group(&r, "right_arm", "nowhere", "r_gripper_tool_frame", &s),
        Err(KinematicsError::UnknownLink(_))
    ));
    assert!(matches!(
        IkSolver::for_group(
            &r,
            "right_arm",
            "r_gripper_tool_frame",
            "torso_lift_link",
            &s
        ),
        Err(KinematicsError::NotAChain { .. })
    ));
    assert!(matches!(
        r.state_from_map([("bogus", 1.0)]),
        Err(KinematicsError::UnknownJoint(_))
    ));
    assert!(matches!(
        r.state_from_map([("torso_lift_joint", f64::NAN)]),
        Err(KinematicsError::NonFinite(_))
    ));
}

#[test]
fn bad_targets_and_seeds_are_rejected() {
    let ik = solver();
    let nan = Isometry3::from_parts(
        Translation3::new(f64::NAN, 0.0, 0.0),
        UnitQuaternion::identity(),
    );
    assert!(matches!(
        ik.solve(&nan, &IkOptions::default()),
        Err(KinematicsError::NonFinite(_))
    ));
    assert!(matches!(
        pose_from_xyz_quat([0.5, 0.0, 0.0], [0.0, 0.0, 0.0, 3.0]),
        Err(KinematicsError::UnnormalisedQuaternion { .. })
    ));
    assert!(matches!(
        pose_from_xyz_quat([0.5, f64::INFINITY, 0.0], [0.0, 0.0, 0.0, 1.0]),
        Err(KinematicsError::NonFinite(_))
    ));
    let unnormalised = Isometry3::from_parts(
        Translation3::new(0.5, 0.0, 0.0),
        UnitQuaternion::new_unchecked(Quaternion::new(2.0, 0.0, 0.0, 0.0)),
    );
    assert!(matches!(
        ik.solve(&unnormalised, &IkOptions::default()),
        Err(KinematicsError::UnnormalisedQuaternion { .. })
    ));
    let target = ik.chain().fk(&ik.midpoint());
    let mut outside = ik.midpoint();
    outside[0] = 3.0;
    assert!(matches!(
        ik.solve(
            &target,
            &IkOptions {
                seed: Seed::Given(outside),
                ..IkOptions::default()
            }
        ),
        Err(KinematicsError::OutsideLimits { joint, .. }) if joint == "r_shoulder_pan_joint"
    ));
    assert!(matches!(
        ik.solve(
            &target,
            &IkOptions {
                seed: Seed::Given(vec![0.0; 3]),
                ..IkOptions::default()
            }
        ),
        Err(KinematicsError::WrongLength {
            expected: 7,
            got: 3
        })
    ));
}

#[test]
fn unreachable_target_reports_its_best_residual() {
    let ik = solver();
    let far = Isometry3::from_parts(Translation3::new(3.0, 0.0, 0.0), UnitQuaternion::identity());
    match ik.solve(
        &far,
        &IkOptions {
            timeout: std::time::Duration::from_millis(20),
            ..IkOptions::default()
        },
    ) {
        Err(KinematicsError::Unreachable {
            pos_err, attempts, ..
        }) => {
            assert!(pos_err > 1.5 && pos_err < 3.5, "best residual {pos_err}");
            assert!(attempts >= 1);
        }
        other => panic!("expected Unreachable, got {other:?}"),
    }
}

#[test]
fn same_seed_same_answer() {
    let ik = solver();
    let target = ik.chain().fk(&[-0.2, 0.1, -1.2, -0.8, 1.0, -0.6, 2.0]);
    let opts = IkOptions {
        seed: Seed::Random,
        rng_seed: 11,
        ..IkOptions::default()
    };
    let a = ik.solve(&target, &opts).unwrap();
    let b = ik.solve(&target, &opts).unwrap();
    assert_eq!(a.q, b.q);
}
