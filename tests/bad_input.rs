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

/// A disabled pair naming a link the URDF lacks is skipped, as MoveIt skips it; an SRDF all
/// of whose pairs name unknown links is for another robot and refused.
#[test]
fn srdf_pairs_naming_unknown_links() {
    let urdf = r#"<robot name="r"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
      <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    let some = r#"<robot name="r">
      <disable_collisions link1="a" link2="b" reason="Adjacent"/>
      <disable_collisions link1="a" link2="bellows" reason="Never"/></robot>"#;
    let r = Robot::from_urdf_srdf(urdf, some).unwrap();
    assert_eq!(r.semantic().disabled.len(), 1);
    let none = r#"<robot name="r">
      <disable_collisions link1="x" link2="y" reason="Never"/></robot>"#;
    let e = Robot::from_urdf_srdf(urdf, none).unwrap_err().to_string();
    assert!(e.contains("another robot"), "{e}");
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

#[test]
fn a_state_outside_the_limits_names_the_joint_and_its_limits() {
    let r = Robot::pr2();
    match r.state_from_map([("torso_lift_joint", 50.0)]) {
        Err(KinematicsError::OutsideLimits {
            joint,
            value,
            lower,
            upper,
        }) => {
            assert_eq!(joint, "torso_lift_joint");
            assert_eq!((value, lower, upper), (50.0, 0.0115, 0.305));
        }
        other => panic!("{other:?}"),
    }
    // At the limit is inside; continuous joints take any finite value.
    assert!(r.state_from_map([("torso_lift_joint", 0.305)]).is_ok());
    assert!(r.state_from_map([("r_forearm_roll_joint", 7.0)]).is_ok());
}

#[test]
fn time_parameterisation_refuses_limits_it_cannot_honour() {
    use pickplace::plan::{TimingError, time_parameterize, try_time_parameterize};
    let path = vec![vec![0.0, 0.0], vec![1.0, -0.5]];
    assert!(try_time_parameterize(&path, &[1.0, 1.0], &[2.0, 2.0], 0.05).is_ok());
    for (v, a, what) in [
        ([1.0, 1.0], [0.0, 2.0], "acceleration"),
        ([1.0, 1.0], [2.0, -2.0], "acceleration"),
        ([1.0, f64::NAN], [2.0, 2.0], "velocity"),
        ([1.0, f64::INFINITY], [2.0, 2.0], "velocity"),
    ] {
        assert!(
            matches!(try_time_parameterize(&path, &v, &a, 0.05), Err(TimingError::BadLimit { what: w, .. }) if w == what),
            "{v:?} {a:?}"
        );
        assert!(time_parameterize(&path, &v, &a, 0.05).points.is_empty());
    }
    // Positive but tiny: the sample count is bounded before any sample is made.
    let t0 = std::time::Instant::now();
    assert!(matches!(
        try_time_parameterize(&path, &[1.0, 1.0], &[1e-300, 1e-300], 0.05),
        Err(TimingError::TooManyPoints { .. })
    ));
    assert!(matches!(
        try_time_parameterize(&path, &[1.0, 1.0], &[2.0, 2.0], 0.0),
        Err(TimingError::BadStep(_))
    ));
    assert!(matches!(
        try_time_parameterize(&path, &[1.0], &[2.0, 2.0], 0.05),
        Err(TimingError::WrongLength { .. })
    ));
    assert!(t0.elapsed().as_secs_f64() < 1.0);
}

#[test]
fn planning_refuses_a_resolution_too_fine_to_finish() {
    use pickplace::collision::RobotSpheres;
    use pickplace::plan::scenarios::{right_arm_checker, tabletop_problem};
    use pickplace::plan::{Goal, PlanOptions, PlanStatus, plan};
    let robot = Robot::pr2();
    let spheres = RobotSpheres::pr2(&robot).unwrap();
    let p = tabletop_problem(&robot, &spheres, 3);
    let c = right_arm_checker(&robot, &spheres, &p.state, &p.obstacles);
    for resolution in [1e-9, 0.0, -0.01, f64::NAN, 1e308] {
        let opts = PlanOptions {
            resolution,
            ..PlanOptions::default()
        };
        let t0 = std::time::Instant::now();
        let r = plan(&c, &p.start, &Goal::Joints(p.goal.clone()), &opts);
        assert_eq!(r.status, PlanStatus::InvalidInput, "{resolution}");
        assert!(r.detail.contains("resolution"), "{}", r.detail);
        assert!(t0.elapsed().as_secs_f64() < 0.5);
    }
}

#[test]
fn instructions_too_long_or_with_symbols_are_refused_by_name() {
    use pickplace::lang::parse::{
        MAX_INSTRUCTION_CHARS, ParseError, parse_expression, parse_instruction, parse_reply,
    };
    let long = "put the cup left of the bowl ".repeat(400);
    match parse_instruction(&long) {
        Err(e @ ParseError::TooLong { .. }) => {
            let m = e.to_string();
            assert!(m.contains(&MAX_INSTRUCTION_CHARS.to_string()), "{m}");
            assert!(m.len() < 200, "quotes an excerpt only: {m}");
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        parse_expression(&long),
        Err(ParseError::TooLong { .. })
    ));
    assert!(matches!(
        parse_reply(&long),
        Err(ParseError::TooLong { .. })
    ));
    for (text, word) in [
        ("pick up the 🍌 and put it in the box", "🍌"),
        ("put the cup in the 📦", "📦"),
        ("the red\u{7} bowl", "red\u{7}"),
    ] {
        match parse_instruction(text) {
            Err(ParseError::UnknownWords(w)) => assert_eq!(w, vec![word.to_owned()], "{text}"),
            other => panic!("{text}: {other:?}"),
        }
    }
    // Typographic punctuation is punctuation, not an unknown word.
    assert!(parse_instruction("put the cup \u{201c}in\u{201d} the box \u{2014} please").is_ok());
    // The object phrase, not the whole instruction, names what was not found.
    let i = parse_instruction("pick up the red can and put it in the box").unwrap();
    assert_eq!(i.steps[0].target.phrase(), "the red can");
}

#[test]
fn scenes_with_too_many_objects_are_refused_and_large_ones_validate_fast() {
    use pickplace::world::{MAX_OBJECTS, Scene, SceneError};
    let base: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/data/scene.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let top = base["table"]["xyz"][2].as_f64().unwrap()
        + base["table"]["size"][2].as_f64().unwrap() / 2.0;
    let scene_of = |n: usize| {
        let mut v = base.clone();
        v["objects"] = serde_json::Value::Array(
            (0..n)
                .map(|i| {
                    serde_json::json!({"id": format!("b{i}"), "category": "block", "color": "red",
                        "size": [0.001, 0.001, 0.001], "yaw": 0.0,
                        "xyz": [0.6 + (i % 300) as f64 * 0.002, -0.3 + (i / 300) as f64 * 0.002, top + 0.0005]})
                })
                .collect(),
        );
        v.to_string()
    };
    let t0 = std::time::Instant::now();
    assert!(matches!(
        Scene::from_json(&scene_of(90_000)),
        Err(SceneError::TooManyObjects { count: 90_000, max }) if max == MAX_OBJECTS
    ));
    // The most a scene may hold, validated within a second even on a slow machine.
    Scene::from_json(&scene_of(MAX_OBJECTS)).unwrap();
    assert!(t0.elapsed().as_secs_f64() < 2.0, "{:?}", t0.elapsed());
}
