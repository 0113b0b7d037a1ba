//! The fast checker against parry's exact answer, point clouds, attached objects, PLY.

use nalgebra::{Isometry3, Point3, Vector3};
use pickplace::collision::convert::pose_to_parry;
use pickplace::collision::{
    AttachedObject, CheckerOptions, GroupChecker, Obstacle, ObstacleShape, PointCloud,
    RobotGeometry, RobotSpheres,
};
use pickplace::kinematics::ik::random_config;
use pickplace::kinematics::{FkWorkspace, Robot};
use pickplace::plan::scenarios::{TabletopProblem, tabletop_problem, tabletop_state};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn checker(
    robot: &Robot,
    state: &[f64],
    obstacles: &[Obstacle],
    cloud: Option<&[Point3<f64>]>,
    attached: &[AttachedObject],
    opts: &CheckerOptions,
) -> GroupChecker {
    let g = robot.group("right_arm").unwrap();
    GroupChecker::new(
        robot,
        &RobotSpheres::pr2(robot).unwrap(),
        &g.joints,
        robot.link_id("torso_lift_link").unwrap(),
        robot.link_id("r_gripper_tool_frame").unwrap(),
        state,
        obstacles,
        cloud,
        attached,
        opts,
    )
    .unwrap()
}

/// The right arm's checker for a tabletop problem's scene, default options.
fn problem_checker(robot: &Robot, p: &TabletopProblem) -> GroupChecker {
    checker(
        robot,
        &p.state,
        &p.obstacles,
        None,
        &[],
        &CheckerOptions::default(),
    )
}

/// parry's exact answer: any right-arm-moved link primitive intersecting any obstacle.
fn exact_obstacle_collision(
    robot: &Robot,
    geom: &RobotGeometry,
    state: &[f64],
    obstacles: &[Obstacle],
) -> bool {
    let mut ws = FkWorkspace::new(robot);
    robot.forward(state, &mut ws);
    let moved: Vec<usize> = (0..robot.links().len())
        .filter(|&l| {
            robot
                .link(pickplace::kinematics::LinkId(l as u16))
                .name
                .starts_with("r_")
        })
        .collect();
    moved.iter().any(|&l| {
        let x = ws.poses[l];
        geom.shapes[l].iter().any(|(o, s)| {
            let p = pose_to_parry(&(x * o));
            obstacles.iter().any(|ob| {
                let (xo, so) = ob.exact_shape();
                // (By distance: parry 0.31's intersection test between two cuboids reports
                // some pairs millimetres apart as intersecting.)
                parry3d::query::distance(&p, s.as_ref(), &pose_to_parry(&xo), so.as_ref())
                    .unwrap()
                    .distance
                    <= 0.0
            })
        })
    })
}

#[test]
fn obstacle_checks_agree_with_parry() {
    let robot = Robot::pr2();
    let spheres = RobotSpheres::pr2(&robot).unwrap();
    let geom = RobotGeometry::new(&robot);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let (mut agree, mut total, mut hits) = (0, 0, 0);
    for seed in 0..6 {
        let p = tabletop_problem(&robot, &spheres, seed);
        let c = checker(
            &robot,
            &p.state,
            &p.obstacles,
            None,
            &[],
            &CheckerOptions {
                self_collision: false,
                ..CheckerOptions::default()
            },
        );
        for _ in 0..400 {
            let q = random_config(c.chain(), &mut rng);
            let mut state = p.state.clone();
            c.chain().insert(&q, &mut state);
            let exact = exact_obstacle_collision(&robot, &geom, &state, &p.obstacles);
            let fast = !c.is_free(&q);
            // Conservative: never free where parry finds a collision.
            assert!(
                !exact || fast,
                "seed {seed}: parry collides but the checker says free at {q:?}"
            );
            agree += (exact == fast) as usize;
            hits += exact as usize;
            total += 1;
        }
    }
    assert!(hits > 100, "scenes too easy: {hits} collisions");
    assert!(
        agree as f64 >= 0.995 * total as f64,
        "agreement {agree}/{total}"
    );
}

/// Every primitive obstacle kind, turned off the axes, in the arm's reach: the checker
/// (boxes under separating axes, then parry's distance) never calls free what parry's
/// distance puts in contact, and agrees with it nearly always.
#[test]
fn every_obstacle_kind_is_checked_as_parry_measures_it() {
    let robot = Robot::pr2();
    let geom = RobotGeometry::new(&robot);
    let state = tabletop_state(&robot);
    let turn = |x: f64, y: f64, z: f64, r: Vector3<f64>| Isometry3::new(Vector3::new(x, y, z), r);
    let obstacles = [
        Obstacle::cuboid(
            "box",
            Vector3::new(0.12, 0.08, 0.2),
            turn(0.6, -0.35, 0.95, Vector3::new(0.3, 0.5, 0.7)),
        ),
        Obstacle::cylinder(
            "cylinder",
            0.05,
            0.25,
            turn(0.55, -0.05, 1.05, Vector3::new(1.1, -0.4, 0.2)),
        ),
        Obstacle::sphere("sphere", 0.08, turn(0.45, -0.55, 0.8, Vector3::zeros())),
        Obstacle {
            id: "capsule".into(),
            shape: ObstacleShape::Capsule {
                radius: 0.04,
                length: 0.3,
            },
            pose: turn(0.7, -0.2, 0.75, Vector3::new(-0.6, 0.9, 0.0)),
        },
    ];
    let c = checker(
        &robot,
        &state,
        &obstacles,
        None,
        &[],
        &CheckerOptions {
            self_collision: false,
            ..CheckerOptions::default()
        },
    );
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    let (mut agree, mut hits, n) = (0, 0, 3000);
    for _ in 0..n {
        let q = random_config(c.chain(), &mut rng);
        let mut s = state.clone();
        c.chain().insert(&q, &mut s);
        let exact = exact_obstacle_collision(&robot, &geom, &s, &obstacles);
        let fast = !c.is_free(&q);
        assert!(
            !exact || fast,
            "parry's distance touches, the checker says free at {q:?}"
        );
        agree += (exact == fast) as usize;
        hits += exact as usize;
    }
    assert!(hits > 150, "obstacles too far: {hits} contacts");
    assert!(agree as f64 >= 0.995 * n as f64, "agreement {agree}/{n}");
}

/// A gripper a few millimetres above a box on the table (tabletop problem 1006): the
/// palm's cylinder is cleared by its bounding box under separating axes. Parry's
/// intersection test calls this pair intersecting 3.5 mm apart, which is why the checker
/// confirms by parry's distance query instead.
#[test]
fn a_box_millimetres_from_an_obstacle_is_free() {
    let robot = Robot::pr2();
    let spheres = RobotSpheres::pr2(&robot).unwrap();
    let geom = RobotGeometry::new(&robot);
    let p = tabletop_problem(&robot, &spheres, 1006);
    let c = problem_checker(&robot, &p);
    let q = [
        0.31125369936410596,
        0.340488509353138,
        -0.027468491514317073,
        -0.9509957221217975,
        2.5001071972782674,
        -1.7628009460694958,
        1.8778537358033347,
    ];
    let mut state = p.state.clone();
    c.chain().insert(&q, &mut state);
    assert!(!exact_obstacle_collision(
        &robot,
        &geom,
        &state,
        &p.obstacles
    ));
    assert!(c.is_free(&q), "{:?}", c.contacts(&q));
    // Near: 5 mm of padding meets the box.
    assert!(!c.with_padding(0.005).is_free(&q));
}

#[test]
fn padding_is_monotone_and_contacts_are_named() {
    let robot = Robot::pr2();
    let spheres = RobotSpheres::pr2(&robot).unwrap();
    let p = tabletop_problem(&robot, &spheres, 3);
    let c0 = problem_checker(&robot, &p);
    let c1 = c0.with_padding(0.02);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..500 {
        let q = random_config(c0.chain(), &mut rng);
        if !c0.is_free(&q) {
            assert!(!c1.is_free(&q));
            let contacts = c0.contacts(&q);
            assert!(!contacts.is_empty());
            for k in contacts {
                assert!(!c0.body_name(k.a).is_empty() && !c0.body_name(k.b).is_empty());
            }
        }
    }
}

#[test]
fn point_cloud_wall_blocks_the_arm() {
    let robot = Robot::pr2();
    let state = tabletop_state(&robot);
    // A vertical wall of points 0.6 m in front of the robot.
    let mut pts = Vec::new();
    for i in 0..60 {
        for j in 0..60 {
            pts.push(Point3::new(
                0.6,
                -0.9 + 0.02 * i as f64,
                0.5 + 0.02 * j as f64,
            ));
        }
    }
    let free_c = checker(&robot, &state, &[], None, &[], &CheckerOptions::default());
    let wall_c = checker(
        &robot,
        &state,
        &[],
        Some(&pts),
        &[],
        &CheckerOptions::default(),
    );
    let reach = [0.0, 0.0, 0.0, -0.15, 0.0, -0.1, 0.0]; // arm straight forward, far past the wall
    assert!(free_c.is_free(&reach));
    assert!(!wall_c.is_free(&reach));
    let side = [-2.0, 1.1, -1.6, -1.9, 0.0, -0.5, 0.0];
    assert!(wall_c.is_free(&side));
    let flags = wall_c.points_on_robot(&reach, &pts, 0.0);
    assert!(flags.iter().any(|f| *f));
}

#[test]
fn cloud_points_at_the_arm_s_full_reach_count_beside_a_far_floor() {
    // The checker keeps only the points its bodies can reach: a point at a finger tip of
    // the arm stretched out must still collide, far floor points never.
    let robot = Robot::pr2();
    let state = tabletop_state(&robot);
    let g = robot.group("right_arm").unwrap();
    let stretched = [0.0, 0.0, 0.0, -0.15, 0.0, -0.1, 0.0];
    let mut full = state.clone();
    for (j, v) in g.joints.iter().zip(stretched) {
        full[robot.joint(*j).variable.unwrap()] = v;
    }
    let mut ws = FkWorkspace::new(&robot);
    robot.forward(&full, &mut ws);
    let tip = ws
        .pose(robot.link_id("r_gripper_l_finger_tip_link").unwrap())
        .translation
        .vector;
    let floor: Vec<Point3<f64>> = (0..2000)
        .map(|k| Point3::new(2.0 + 0.001 * k as f64, -1.0 + 0.001 * k as f64, 0.0))
        .collect();
    let mut with_tip = floor.clone();
    with_tip.push(Point3::from(tip));
    let opts = CheckerOptions::default();
    let far = checker(&robot, &state, &[], Some(&floor), &[], &opts);
    let near = checker(&robot, &state, &[], Some(&with_tip), &[], &opts);
    assert!(far.is_free(&stretched));
    assert!(!near.is_free(&stretched));
}

#[test]
fn attached_object_collides_and_touch_links_do_not() {
    let robot = Robot::pr2();
    let state = tabletop_state(&robot);
    let table = Obstacle::cuboid(
        "table",
        Vector3::new(0.8, 1.4, 0.04),
        Isometry3::translation(0.95, 0.0, 0.70),
    );
    let held = AttachedObject {
        id: "box".into(),
        link: "r_gripper_tool_frame".into(),
        shape: ObstacleShape::Box {
            size: Vector3::new(0.06, 0.06, 0.4),
        },
        pose: Isometry3::identity(),
        touch_links: [
            "r_gripper_palm_link",
            "r_gripper_l_finger_link",
            "r_gripper_r_finger_link",
            "r_gripper_l_finger_tip_link",
            "r_gripper_r_finger_tip_link",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        allowed_obstacles: vec![],
    };
    let without = checker(
        &robot,
        &state,
        std::slice::from_ref(&table),
        None,
        &[],
        &CheckerOptions::default(),
    );
    let with = checker(
        &robot,
        &state,
        std::slice::from_ref(&table),
        None,
        std::slice::from_ref(&held),
        &CheckerOptions::default(),
    );
    // Find a configuration free without the object where the long held box reaches the table.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut found = 0;
    for _ in 0..20000 {
        let q = random_config(without.chain(), &mut rng);
        if without.is_free(&q) && !with.is_free(&q) {
            found += 1;
        }
    }
    assert!(found > 0, "the attached object never mattered");
    // Holding it does not collide with the gripper itself.
    let side = [-2.0, 1.1, -1.6, -1.9, 0.0, -0.5, 0.0];
    let c = checker(
        &robot,
        &state,
        &[],
        None,
        &[held],
        &CheckerOptions::default(),
    );
    assert!(
        c.contacts(&side)
            .iter()
            .all(|k| !matches!(k.b, pickplace::collision::Body::Link(_))
                || c.body_name(k.a) != "box"
                || !c.body_name(k.b).contains("gripper"))
    );
}

#[test]
fn invalid_obstacles_are_rejected() {
    let robot = Robot::pr2();
    let state = tabletop_state(&robot);
    let g = robot.group("right_arm").unwrap();
    let bad = Obstacle::cuboid(
        "bad",
        Vector3::new(f64::NAN, 1.0, 1.0),
        Isometry3::identity(),
    );
    let r = GroupChecker::new(
        &robot,
        &RobotSpheres::pr2(&robot).unwrap(),
        &g.joints,
        robot.link_id("torso_lift_link").unwrap(),
        robot.link_id("r_gripper_tool_frame").unwrap(),
        &state,
        &[bad],
        None,
        &[],
        &CheckerOptions::default(),
    );
    assert!(
        matches!(r, Err(pickplace::collision::CollisionError::InvalidObstacle(id)) if id == "bad")
    );
}

#[test]
fn ply_round_trips_and_bad_files_are_errors() {
    let cloud = PointCloud {
        points: vec![Point3::new(0.5, -0.25, 0.75), Point3::new(1.0, 0.0, 0.8)],
        normals: Some(vec![Vector3::z(), Vector3::x()]),
        colors: Some(vec![[200, 30, 30], [0, 0, 255]]),
        labels: Some(vec![1, 0]),
    };
    let mut buf = Vec::new();
    cloud.write_ply(&mut buf).unwrap();
    let back = PointCloud::from_ply(&buf).unwrap();
    assert_eq!(back.points.len(), 2);
    assert!((back.points[0] - cloud.points[0]).norm() < 1e-4);
    assert_eq!(back.colors, cloud.colors);
    assert_eq!(back.labels, cloud.labels);
    // Binary little endian.
    let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
    for v in [0.1f32, 0.2, 0.3] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    let b = PointCloud::from_ply(&bin).unwrap();
    assert!((b.points[0].z - 0.3).abs() < 1e-6);
    assert!(
        PointCloud::from_ply(&bin[..bin.len() - 2]).is_err(),
        "truncated binary body"
    );
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..300 {
        let cut = rng.random_range(0..buf.len());
        let mut junk = buf[..cut].to_vec();
        if !junk.is_empty() {
            let i = rng.random_range(0..junk.len());
            junk[i] = rng.random();
        }
        let _ = PointCloud::from_ply(&junk); // must not panic
    }
    assert!(PointCloud::from_ply(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\nnan 0 0\n").is_err());
}

/// Checks `n` random right-arm configurations with `pad` against parry on every link pair
/// the checker must test (a moving link and a still one, or two moving links on different
/// joints, not disabled by the SRDF): the checker must report a collision wherever parry
/// finds the pair intersecting (`pad` 0) or within the padding (twice it for two moving
/// links, which are both grown). Returns (parry's hits, agreements).
fn self_collision_against_parry(pad: f64, seed: u64, n: usize) -> (usize, usize) {
    let robot = Robot::pr2();
    let geom = RobotGeometry::new(&robot);
    let state = tabletop_state(&robot);
    let opts = CheckerOptions {
        padding: pad,
        ..CheckerOptions::default()
    };
    let c = checker(&robot, &state, &[], None, &[], &opts);
    let active = c.chain().joints().to_vec();
    // The active joint carrying each link (None: static).
    let carrier = |l: pickplace::kinematics::LinkId| {
        let path = robot.path(robot.root(), l).unwrap();
        path.iter()
            .rev()
            .find_map(|j| active.iter().position(|a| a == j))
    };
    let links = geom.links_with_geometry();
    let mut pairs = Vec::new();
    for (i, &a) in links.iter().enumerate() {
        for &b in &links[i + 1..] {
            let (ca, cb) = (carrier(a), carrier(b));
            if (ca.is_some() || cb.is_some()) && ca != cb && !robot.semantic().is_disabled(a, b) {
                let margin = if ca.is_some() && cb.is_some() {
                    2.0 * pad
                } else {
                    pad
                };
                pairs.push((a, b, margin));
            }
        }
    }
    let mut ws = FkWorkspace::new(&robot);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut exact_hits, mut agree) = (0, 0);
    for _ in 0..n {
        let q = random_config(c.chain(), &mut rng);
        let mut s = state.clone();
        c.chain().insert(&q, &mut s);
        robot.forward(&s, &mut ws);
        let exact = pairs.iter().any(|&(a, b, m)| {
            if pad > 0.0 {
                geom.links_within(&ws, a, b, m)
            } else {
                geom.links_intersect(&ws, a, b)
            }
        });
        let fast = !c.is_free(&q);
        assert!(
            !exact || fast,
            "parry finds a self-collision (padding {pad}) the checker misses at {q:?}"
        );
        exact_hits += exact as usize;
        agree += (exact == fast) as usize;
    }
    (exact_hits, agree)
}

/// With padding, a moving link within the padding of a still one, or two moving links
/// within twice it, must count as a collision: the motion validator's swept-volume
/// argument rests on it.
#[test]
fn padded_self_collision_checks_are_conservative_against_parry() {
    let n = 2000;
    let (exact_hits, agree) = self_collision_against_parry(0.005, 13, n);
    assert!(exact_hits > 100);
    // Grown along their axes, boxes are larger at edges and corners than the rounded
    // padded shapes parry measures (about 88% agreement at 5 mm), but not everything near
    // counts as a collision.
    assert!(agree as f64 >= 0.8 * n as f64, "agreement {agree}/{n}");
}

#[test]
fn self_collision_checks_are_conservative_against_parry() {
    let n = 3000;
    let (exact_hits, agree) = self_collision_against_parry(0.0, 12, n);
    assert!(exact_hits > 100);
    assert!(agree as f64 >= 0.99 * n as f64, "agreement {agree}/{n}");
}

#[test]
fn point_grid_agrees_with_brute_force() {
    use pickplace::collision::PointGrid;
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for cell in [0.01, 0.04, 0.2] {
        let pts: Vec<Point3<f64>> = (0..3000)
            .map(|_| {
                Point3::new(
                    rng.random_range(0.3..1.3),
                    rng.random_range(-0.7..0.7),
                    rng.random_range(0.6..1.2),
                )
            })
            .collect();
        let grid = PointGrid::new(&pts, cell);
        assert_eq!(grid.len(), pts.len());
        for _ in 0..2000 {
            let c = Vector3::new(
                rng.random_range(0.0..1.6),
                rng.random_range(-1.0..1.0),
                rng.random_range(0.4..1.4),
            );
            let r = rng.random_range(0.0..0.15);
            let brute = pts.iter().any(|p| (p.coords - c).norm() <= r);
            assert_eq!(
                grid.any_within(&c, r),
                brute,
                "cell {cell} centre {c:?} r {r}"
            );
        }
    }
    assert!(!PointGrid::new(&[], 0.04).any_within(&Vector3::zeros(), 1.0));
}

/// The labelled reduction keeps one point per voxel and label, so that the points of all
/// labels but one cover every voxel that filtering first and reducing then would cover.
#[test]
fn labelled_voxel_filter_keeps_each_label_per_voxel() {
    use nalgebra::Point3;
    use pickplace::collision::{PointCloud, voxel_filter, voxel_filter_labelled};
    let mut points = Vec::new();
    let mut labels = Vec::new();
    // Two labels interleaved on a 4 mm lattice, off the voxel faces: each 1 cm voxel
    // holds both.
    for i in 0..10 {
        for j in 0..10 {
            points.push(Point3::new(
                0.001 + 0.004 * i as f64,
                0.001 + 0.004 * j as f64,
                0.755,
            ));
            labels.push(((i + j) % 2) as u32 + 1);
        }
    }
    let cloud = PointCloud {
        points: points.clone(),
        normals: None,
        colors: None,
        labels: Some(labels.clone()),
    };
    let coarse = voxel_filter_labelled(&cloud, 0.01);
    let cl = coarse.labels.as_ref().expect("labels kept");
    assert_eq!(coarse.points.len(), cl.len());
    let key = |p: &Point3<f64>| {
        (
            (p.x / 0.01).floor() as i64,
            (p.y / 0.01).floor() as i64,
            (p.z / 0.01).floor() as i64,
        )
    };
    for target in [1u32, 2] {
        let filtered_first: Vec<Point3<f64>> = points
            .iter()
            .zip(&labels)
            .filter(|(_, l)| **l != target)
            .map(|(p, _)| *p)
            .collect();
        let want: std::collections::BTreeSet<_> = voxel_filter(&filtered_first, 0.01)
            .iter()
            .map(key)
            .collect();
        let got: std::collections::BTreeSet<_> = coarse
            .points
            .iter()
            .zip(cl)
            .filter(|(_, l)| **l != target)
            .map(|(p, _)| key(p))
            .collect();
        assert_eq!(got, want, "voxels of all labels but {target}");
    }
    // One point per (voxel, label), and every kept point is one of the cloud's.
    let mut seen = std::collections::BTreeSet::new();
    for (p, l) in coarse.points.iter().zip(cl) {
        assert!(seen.insert((key(p), *l)), "a voxel and label kept twice");
        assert!(points.contains(p));
    }
    // 4 x 4 voxels (the lattice spans 0.001 to 0.037), each with both labels.
    assert_eq!(seen.len(), 2 * 16);
}

#[test]
fn pcd_round_trips_reads_pcl_s_layouts_and_bad_files_are_errors() {
    let cloud = PointCloud {
        points: vec![
            Point3::new(0.5, -0.25, 0.75),
            Point3::new(1.0, 0.0, 0.8125),
            Point3::new(-0.125, 2.5, 0.0625),
        ],
        normals: Some(vec![Vector3::z(), Vector3::x(), -Vector3::y()]),
        colors: Some(vec![[200, 30, 30], [0, 0, 255], [1, 2, 3]]),
        labels: Some(vec![1, 0, 7]),
    };
    for binary in [false, true] {
        let mut buf = Vec::new();
        cloud.write_pcd(&mut buf, binary).unwrap();
        let back = PointCloud::from_pcd(&buf).unwrap();
        // Values that single precision holds exactly come back exactly.
        assert_eq!(back, cloud, "binary {binary}");
    }
    // PCL's binary_compressed: field-major values, LZF-packed (here as literal runs).
    let xs = [0.5f32, 1.5];
    let ys = [0.25f32, -0.5];
    let zs = [0.75f32, f32::NAN];
    let mut raw = Vec::new();
    for v in xs.iter().chain(&ys).chain(&zs) {
        raw.extend_from_slice(&v.to_le_bytes());
    }
    let mut packed = Vec::new();
    for chunk in raw.chunks(32) {
        packed.push((chunk.len() - 1) as u8);
        packed.extend_from_slice(chunk);
    }
    let mut file = b"# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA binary_compressed\n".to_vec();
    file.extend_from_slice(&(packed.len() as u32).to_le_bytes());
    file.extend_from_slice(&(raw.len() as u32).to_le_bytes());
    file.extend_from_slice(&packed);
    let c = PointCloud::from_pcd(&file).unwrap();
    // The point with a NaN coordinate (a missing pixel) is left out.
    assert_eq!(c.points, vec![Point3::new(0.5, 0.25, 0.75)]);
    assert!(
        PointCloud::from_pcd(&file[..file.len() - 3]).is_err(),
        "cut short"
    );
    // An rgba field and padding fields with counts.
    let ascii = b"VERSION 0.7\nFIELDS x y z _ rgba\nSIZE 4 4 4 1 4\nTYPE F F F U U\nCOUNT 1 1 1 4 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 0 0 0 0 4278255360\n";
    let c = PointCloud::from_pcd(ascii).unwrap();
    assert_eq!(c.colors, Some(vec![[0, 255, 0]]));
    for bad in [
        &b"FIELDS x y z\nSIZE 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n"[..],
        b"FIELDS x y\nSIZE 4 4\nTYPE F F\nPOINTS 1\nDATA ascii\n1 2\n",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 2\nDATA ascii\n1 2 3\n",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nPOINTS 1\nDATA ascii\n1 2 3\n",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 two 3\n",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 99999999\nDATA binary\n\0\0\0\0",
        b"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA lzma\n",
        b"",
    ] {
        assert!(
            matches!(
                PointCloud::from_pcd(bad),
                Err(pickplace::collision::CollisionError::MalformedCloud(_))
            ),
            "{}",
            String::from_utf8_lossy(bad)
        );
    }
    // Mutated files never panic.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut bin = Vec::new();
    cloud.write_pcd(&mut bin, true).unwrap();
    for base in [&bin, &file] {
        for _ in 0..500 {
            let cut = rng.random_range(0..=base.len());
            let mut junk = base[..cut].to_vec();
            for _ in 0..rng.random_range(0..4) {
                if !junk.is_empty() {
                    let i = rng.random_range(0..junk.len());
                    junk[i] = rng.random();
                }
            }
            let _ = PointCloud::from_pcd(&junk);
        }
    }
}
