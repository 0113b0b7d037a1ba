//! Our PR2 model against the reference description: identical joints, identical forward
//! kinematics, collision primitives and sphere sets covering every reference mesh vertex,
//! and a collision matrix that the tool reproduces bit for bit.

mod common;

use nalgebra::Point3;
use pickplace::collision::TriMesh;
use pickplace::collision::acm::compute_disabled_pairs;
use pickplace::collision::fit::Primitive;
use pickplace::kinematics::{DisableReason, FkWorkspace, Geometry, JointType, Robot};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[test]
fn every_reference_joint_is_ours_and_identical() {
    let Some(urdf) = common::reference_urdf() else {
        return;
    };
    let reference = Robot::from_urdf(&urdf).expect("reference loads");
    let ours = Robot::pr2();
    assert_eq!(reference.joints().len(), ours.joints().len());
    for rj in reference.joints() {
        let oj = ours.joint(
            ours.joint_id(&rj.name)
                .unwrap_or_else(|| panic!("joint {} missing", rj.name)),
        );
        assert_eq!(rj.kind, oj.kind, "{}", rj.name);
        assert_eq!(
            reference.link(rj.parent).name,
            ours.link(oj.parent).name,
            "{}",
            rj.name
        );
        assert_eq!(
            reference.link(rj.child).name,
            ours.link(oj.child).name,
            "{}",
            rj.name
        );
        assert_eq!(rj.origin, oj.origin, "origin of {}", rj.name);
        if rj.kind != JointType::Fixed {
            assert_eq!(rj.axis, oj.axis, "axis of {}", rj.name);
        }
        assert_eq!(rj.limits, oj.limits, "limits of {}", rj.name);
        assert_eq!(
            rj.mimic.map(|m| (
                reference.joint(m.joint).name.clone(),
                m.multiplier,
                m.offset
            )),
            oj.mimic
                .map(|m| (ours.joint(m.joint).name.clone(), m.multiplier, m.offset)),
            "mimic of {}",
            rj.name
        );
    }
    for l in reference.links() {
        assert!(ours.link_id(&l.name).is_some(), "link {} missing", l.name);
    }
}

#[test]
fn soft_limits_are_the_safety_controller_limits() {
    let pr2 = Robot::pr2();
    let j = pr2.joint(pr2.joint_id("r_shoulder_pan_joint").unwrap());
    assert_eq!(
        (j.limits.lower, j.limits.upper),
        (-2.1353981634, 0.564601836603)
    );
    let t = pr2.joint(pr2.joint_id("torso_lift_joint").unwrap());
    assert_eq!((t.limits.lower, t.limits.upper), (0.0115, 0.305));
    let c = pr2.joint(pr2.joint_id("r_forearm_roll_joint").unwrap());
    assert_eq!(c.kind, JointType::Continuous);
    assert_eq!(
        (c.limits.lower, c.limits.upper),
        (-std::f64::consts::PI, std::f64::consts::PI)
    );
}

#[test]
fn forward_kinematics_matches_the_reference_for_every_link() {
    let Some(urdf) = common::reference_urdf() else {
        return;
    };
    let reference = Robot::from_urdf(&urdf).unwrap();
    let ours = Robot::pr2();
    let mut wr = FkWorkspace::new(&reference);
    let mut wo = FkWorkspace::new(&ours);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let mut qr = reference.default_state();
        for (i, &j) in reference.variables().iter().enumerate() {
            let l = reference.joint(j).limits;
            qr[i] = rng.random_range(l.lower..=l.upper);
        }
        let mut qo = ours.default_state();
        for (i, &j) in reference.variables().iter().enumerate() {
            let oi = ours
                .variable_index(ours.joint_id(&reference.joint(j).name).unwrap())
                .unwrap();
            qo[oi] = qr[i];
        }
        reference.forward(&qr, &mut wr);
        ours.forward(&qo, &mut wo);
        for (li, l) in reference.links().iter().enumerate() {
            let a = wr.poses[li];
            let b = wo.pose(ours.link_id(&l.name).unwrap());
            let (dp, dr) = pickplace::kinematics::pose_error(&a, b);
            assert!(
                dp < 1e-9 && dr < 1e-9,
                "link {} differs by {dp} m / {dr} rad",
                l.name
            );
        }
    }
}

/// Every reference collision mesh: (link name, vertices in the link frame); `None` when
/// the reference is absent.
fn reference_mesh_vertices() -> Option<Vec<(String, Vec<Point3<f64>>)>> {
    let dir = common::reference_dir()?.join("pr2_description");
    let reference = Robot::from_urdf(&common::reference_urdf()?).unwrap();
    let mut out = Vec::new();
    for l in reference.links() {
        for c in &l.collisions {
            if let Geometry::Mesh { filename, scale } = &c.geometry {
                let rel = filename.trim_start_matches("package://pr2_description/");
                let mesh = TriMesh::from_stl(&std::fs::read(dir.join(rel)).unwrap()).unwrap();
                let v = mesh
                    .vertices
                    .iter()
                    .map(|p| c.origin * Point3::new(p.x * scale.x, p.y * scale.y, p.z * scale.z))
                    .collect();
                out.push((l.name.clone(), v));
            }
        }
    }
    assert!(
        out.len() >= 30,
        "expected the PR2's 31 collision meshes, found {}",
        out.len()
    );
    Some(out)
}

#[test]
fn primitives_cover_every_reference_mesh_vertex_within_2mm() {
    let ours = Robot::pr2();
    let Some(meshes) = reference_mesh_vertices() else {
        return;
    };
    for (link, verts) in meshes {
        let l = ours.link(ours.link_id(&link).unwrap());
        let prims: Vec<Primitive> = l
            .collisions
            .iter()
            .filter_map(Primitive::from_collision)
            .collect();
        assert!(!prims.is_empty(), "{link} has no primitives");
        assert!(
            l.collisions
                .iter()
                .all(|c| !matches!(c.geometry, Geometry::Mesh { .. })),
            "{link} still has a mesh"
        );
        let worst = pickplace::collision::fit::max_outside(&verts, &prims);
        assert!(
            worst <= 0.002,
            "{link}: a vertex lies {worst} m outside the primitives"
        );
    }
}

#[test]
fn sphere_sets_cover_every_reference_mesh_vertex() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/robots/pr2/pr2_spheres.json"
    ))
    .unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let Some(meshes) = reference_mesh_vertices() else {
        return;
    };
    for (link, verts) in meshes {
        let spheres: Vec<[f64; 4]> = serde_json::from_value(json["links"][&link].clone())
            .unwrap_or_else(|_| panic!("no spheres for {link}"));
        for p in &verts {
            let inside = spheres
                .iter()
                .any(|s| (p - Point3::new(s[0], s[1], s[2])).norm() <= s[3] + 1e-9);
            assert!(inside, "{link}: vertex {p:?} outside every sphere");
        }
    }
}

#[test]
fn srdf_groups_and_states_resolve() {
    let pr2 = Robot::pr2();
    let names = |g: &str| -> Vec<String> {
        pr2.group(g)
            .unwrap()
            .joints
            .iter()
            .map(|&j| pr2.joint(j).name.clone())
            .collect()
    };
    assert_eq!(
        names("right_arm"),
        [
            "r_shoulder_pan_joint",
            "r_shoulder_lift_joint",
            "r_upper_arm_roll_joint",
            "r_elbow_flex_joint",
            "r_forearm_roll_joint",
            "r_wrist_flex_joint",
            "r_wrist_roll_joint"
        ]
    );
    assert_eq!(names("right_arm_and_torso")[0], "torso_lift_joint");
    assert_eq!(names("right_arm_and_torso").len(), 8);
    assert_eq!(names("left_arm").len(), 7);
    assert_eq!(names("head"), ["head_pan_joint", "head_tilt_joint"]);
    assert_eq!(names("arms").len(), 14);
    for g in [
        "left_arm_and_torso",
        "torso",
        "whole_body",
        "right_gripper",
        "left_gripper",
    ] {
        assert!(pr2.group(g).is_some(), "group {g}");
    }
    for s in [
        "tuck",
        "home",
        "arms_to_side",
        "tuck_right_arm",
        "right_arm_to_side",
    ] {
        assert!(pr2.named_states().iter().any(|n| n.name == s), "state {s}");
    }
    assert_eq!(pr2.semantic().end_effectors.len(), 2);
}

#[test]
fn collision_matrix_tool_reproduces_the_committed_srdf_bit_for_bit() {
    let pr2 = Robot::pr2();
    let committed: Vec<_> = pr2.semantic().disabled.clone();
    let samples: usize = pickplace::robots::PR2_SRDF
        .split("compute_disabled_pairs: ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .expect("sample count in the SRDF comment");
    let margin: f64 = pickplace::robots::PR2_SRDF
        .split("margin ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .expect("margin in the SRDF comment");
    let again = compute_disabled_pairs(&pr2, samples, 0.95, margin, 0);
    assert_eq!(committed, again.disabled);
    assert!(
        committed
            .iter()
            .any(|p| p.reason == DisableReason::Adjacent)
    );
    assert!(committed.iter().any(|p| p.reason == DisableReason::Never));
    let a = pr2.link_id("r_upper_arm_link").unwrap();
    let b = pr2.link_id("r_forearm_link").unwrap();
    assert!(
        !pr2.semantic()
            .is_disabled(a, pr2.link_id("base_link").unwrap())
    );
    let _ = b;
}

#[test]
fn collision_matrix_is_deterministic_for_a_seed() {
    let pr2 = Robot::pr2();
    let a = compute_disabled_pairs(&pr2, 300, 0.95, 0.01, 42);
    let b = compute_disabled_pairs(&pr2, 300, 0.95, 0.01, 42);
    assert_eq!(a, b);
}
