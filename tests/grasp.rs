//! Grasping: candidates judged on the objects' true shapes, typed failures, determinism,
//! and the true-shape judge itself.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use pickplace::collision::PointCloud;
use pickplace::grasp::{
    GraspError, GraspOptions, GripperModel, HeuristicScorer, NoGraspReason, check_on_shape,
    sample_grasps,
};
use pickplace::kinematics::Robot;
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::models::object_mesh;
use pickplace::world::scenes::{single_object_scene, typical_size, typical_state};
use pickplace::world::segment::{SegmentOptions, labelled_cloud, segment_frame};
use pickplace::world::{Category, Color, Scene, SceneObject, Table};

fn one_object(c: Category, xy: [f64; 2], yaw: f64) -> Scene {
    let s = typical_size(c);
    Scene {
        table: Table {
            size: [0.9, 1.4, 0.04],
            xyz: [0.95, 0.0, 0.70],
        },
        objects: vec![SceneObject {
            id: "o".into(),
            category: c,
            color: Color::Red,
            size: s,
            xyz: [xy[0], xy[1], 0.72 + s[2] / 2.0],
            yaw,
        }],
        state: typical_state(),
    }
}

fn seen(scene: &Scene, noise: bool) -> (PointCloud, u32) {
    let mut f = render(scene, &Robot::pr2(), Intrinsics::default()).unwrap();
    if noise {
        f.add_kinect_noise(3);
    }
    let (_, segs) = segment_frame(&f, &SegmentOptions::default());
    assert_eq!(segs.len(), 1);
    (labelled_cloud(&f, &segs), segs[0].label)
}

#[test]
fn grasps_on_cans_cups_and_blocks_hold_on_the_true_shape() {
    let gripper = GripperModel::pr2();
    let opts = GraspOptions::default();
    let friction = opts.friction_deg.to_radians();
    let mut good = 0;
    let mut total = 0;
    for (c, xy, yaw) in [
        (Category::Can, [0.7, -0.1], 0.0),
        (Category::Can, [0.75, 0.1], 0.5),
        (Category::Cup, [0.68, -0.2], 0.0),
        (Category::Block, [0.72, 0.0], 0.0),
        (Category::Block, [0.7, -0.15], 0.3),
    ] {
        let scene = one_object(c, xy, yaw);
        let (cloud, label) = seen(&scene, true);
        let r = sample_grasps(&cloud, label, &gripper, &opts, &HeuristicScorer).unwrap();
        assert!(!r.grasps.is_empty(), "{c:?}: {:?}", r.reason);
        let o = &scene.objects[0];
        let mesh = object_mesh(o.category, o.size);
        for g in r.grasps.iter().take(3) {
            assert!(g.width <= gripper.max_opening && g.opening <= gripper.max_opening);
            total += 1;
            if check_on_shape(&gripper, &g.pose, g.opening, &mesh, &o.pose(), friction).ok {
                good += 1;
            }
        }
    }
    // The top three of five objects: most hold on the true shape.
    assert!(good * 10 >= total * 7, "{good} of {total} held");
}

#[test]
fn open_containers_are_pinched_across_the_rim_closing_level() {
    let gripper = GripperModel::pr2();
    let opts = GraspOptions::default();
    let friction = opts.friction_deg.to_radians();
    for (c, xy, yaw) in [
        (Category::Bowl, [0.72, -0.05], 0.0),
        (Category::Bowl, [0.66, 0.15], 0.0),
        (Category::Mug, [0.68, -0.12], 0.7),
    ] {
        let scene = one_object(c, xy, yaw);
        let (cloud, label) = seen(&scene, true);
        let r = sample_grasps(&cloud, label, &gripper, &opts, &HeuristicScorer).unwrap();
        let o = &scene.objects[0];
        let mesh = object_mesh(o.category, o.size);
        let top = o.xyz[2] + o.size[2] / 2.0;
        // Thin pinches near the top (across the wall) that close within 15 degrees of level
        // and hold on the true shape: the rim grasps.
        let rim: Vec<_> = r
            .grasps
            .iter()
            .filter(|g| g.width < 0.03 && g.pose.translation.z > top - 0.03)
            .collect();
        assert!(
            !rim.is_empty(),
            "{c:?}: no rim pinch among {}",
            r.grasps.len()
        );
        // Some lean (an arm reaches far rims only so) and still close level, and hold.
        let leaning_level_held = rim
            .iter()
            .filter(|g| {
                let down = -(g.pose.rotation * Vector3::x()).z;
                (0.4..0.97).contains(&down)
                    && (g.pose.rotation * Vector3::y()).z.abs() < 5f64.to_radians().sin()
                    && check_on_shape(&gripper, &g.pose, g.opening, &mesh, &o.pose(), friction).ok
            })
            .count();
        assert!(
            c != Category::Bowl || leaning_level_held >= 1,
            "{c:?}: no leaning rim pinch closes level and holds"
        );
        // The top three hold (a mug's handle leaves fewer good ones: its top one).
        let n = if c == Category::Bowl { 3 } else { 1 };
        for (k, g) in r.grasps.iter().take(n).enumerate() {
            assert!(
                check_on_shape(&gripper, &g.pose, g.opening, &mesh, &o.pose(), friction).ok,
                "{c:?}: grasp {k} does not hold"
            );
        }
    }
}

#[test]
fn round_open_bodies_are_held_across_their_middle_or_their_rim() {
    // Cups, mugs and bowls as the grasp evaluation places them, with noise: the top grasp
    // holds on the true shape for nearly all (a grasp across a chord off the body's axis,
    // or a rim pinch closing at a tilt, does not).
    let gripper = GripperModel::pr2();
    let opts = GraspOptions::default();
    let friction = opts.friction_deg.to_radians();
    let (mut held, mut n) = (0, 0);
    let mut missed = Vec::new();
    for c in [Category::Cup, Category::Mug, Category::Bowl] {
        for k in 0..8u64 {
            let seed = 420_000 + k * 17 + c as u64 * 1000;
            let scene = single_object_scene(c, seed);
            let mut f = render(&scene, &Robot::pr2(), Intrinsics::default()).unwrap();
            f.add_kinect_noise(seed);
            let (_, segs) = segment_frame(&f, &SegmentOptions::default());
            let o = &scene.objects[0];
            let Some(seg) = segs
                .iter()
                .find(|s| o.footprint_contains(s.centroid.x, s.centroid.y, 0.0))
            else {
                continue;
            };
            let cloud = labelled_cloud(&f, &segs);
            let r = sample_grasps(&cloud, seg.label, &gripper, &opts, &HeuristicScorer).unwrap();
            n += 1;
            let mesh = object_mesh(o.category, o.size);
            if r.grasps.first().is_some_and(|g| {
                check_on_shape(&gripper, &g.pose, g.opening, &mesh, &o.pose(), friction).ok
            }) {
                held += 1;
            } else {
                missed.push(seed);
            }
        }
    }
    eprintln!("{held} of {n} held; missed {missed:?}");
    assert!(n >= 22, "only {n} segmented");
    assert!(held * 8 >= n * 7, "{held} of {n} held; missed {missed:?}");
}

#[test]
fn a_round_body_reports_its_axis_and_a_block_none() {
    let gripper = GripperModel::pr2();
    let opts = GraspOptions::default();
    for (c, yaw) in [
        (Category::Mug, 0.6),
        (Category::Bottle, 0.0),
        (Category::Block, 0.3),
    ] {
        let scene = one_object(c, [0.7, -0.1], yaw);
        let (cloud, label) = seen(&scene, true);
        let r = sample_grasps(&cloud, label, &gripper, &opts, &HeuristicScorer).unwrap();
        let o = &scene.objects[0];
        match (c, r.body_axis) {
            (Category::Block, a) => assert!(a.is_none(), "a block is not round: {a:?}"),
            (_, None) => panic!("{c:?}: no axis"),
            (_, Some([x, y, radius])) => {
                // The body's axis: a mug's is off its box centre, away from the handle (+x
                // in the object's frame) by half the handle's reach.
                let off = if c == Category::Mug {
                    -(o.size[0] - o.size[1]) / 2.0
                } else {
                    0.0
                };
                let truth = o.pose() * Point3::new(off, 0.0, 0.0);
                let err = ((x - truth.x).powi(2) + (y - truth.y).powi(2)).sqrt();
                assert!(err < 0.008, "{c:?}: axis {err:.4} m off");
                assert!(
                    (radius - o.size[1] / 2.0).abs() < 0.008,
                    "{c:?}: radius {radius}"
                );
            }
        }
    }
}

#[test]
fn same_seed_same_grasps() {
    let scene = one_object(Category::Can, [0.7, -0.1], 0.0);
    let (cloud, label) = seen(&scene, true);
    let g = GripperModel::pr2();
    let a = sample_grasps(
        &cloud,
        label,
        &g,
        &GraspOptions::default(),
        &HeuristicScorer,
    )
    .unwrap();
    let b = sample_grasps(
        &cloud,
        label,
        &g,
        &GraspOptions::default(),
        &HeuristicScorer,
    )
    .unwrap();
    assert_eq!(a, b);
}

#[test]
fn bad_input_gets_a_typed_error() {
    let g = GripperModel::pr2();
    let o = GraspOptions::default();
    let empty = PointCloud::default();
    assert_eq!(
        sample_grasps(&empty, 1, &g, &o, &HeuristicScorer),
        Err(GraspError::EmptyCloud)
    );
    let unlabelled = PointCloud {
        points: vec![Point3::new(0.7, 0.0, 0.75)],
        ..PointCloud::default()
    };
    assert_eq!(
        sample_grasps(&unlabelled, 1, &g, &o, &HeuristicScorer),
        Err(GraspError::NoLabels)
    );
    let scene = one_object(Category::Can, [0.7, -0.1], 0.0);
    let (cloud, _) = seen(&scene, false);
    match sample_grasps(&cloud, 7, &g, &o, &HeuristicScorer) {
        Err(GraspError::UnknownTarget { label: 7, present }) => assert_eq!(present, vec![1]),
        other => panic!("{other:?}"),
    }
    assert_eq!(
        sample_grasps(&cloud, 0, &g, &o, &HeuristicScorer),
        Err(GraspError::BackgroundTarget)
    );
    let mut nan = cloud.clone();
    nan.points[5].x = f64::NAN;
    assert_eq!(
        sample_grasps(&nan, 1, &g, &o, &HeuristicScorer),
        Err(GraspError::NonFinite(5))
    );
    // Labels or normals that are not one per point.
    let mut short = cloud.clone();
    short.labels.as_mut().unwrap().pop();
    assert_eq!(
        sample_grasps(&short, 1, &g, &o, &HeuristicScorer),
        Err(GraspError::FieldLength {
            field: "labels",
            len: cloud.points.len() - 1,
            points: cloud.points.len()
        })
    );
    let mut long = cloud.clone();
    long.normals = Some(vec![nalgebra::Vector3::z(); cloud.points.len() + 1]);
    assert_eq!(
        sample_grasps(&long, 1, &g, &o, &HeuristicScorer),
        Err(GraspError::FieldLength {
            field: "normals",
            len: cloud.points.len() + 1,
            points: cloud.points.len()
        })
    );
    // No normals: they are estimated.
    let mut bare = cloud.clone();
    bare.normals = None;
    assert!(
        !sample_grasps(&bare, 1, &g, &o, &HeuristicScorer)
            .unwrap()
            .grasps
            .is_empty()
    );
}

#[test]
fn an_object_wider_than_the_gripper_gets_no_grasp_and_a_reason() {
    // A solid 20 cm box: no opening fits it anywhere.
    let mut points = Vec::new();
    let mut labels = Vec::new();
    for i in 0..90 {
        for j in 0..140 {
            points.push(Point3::new(
                0.5 + i as f64 * 0.01,
                -0.7 + j as f64 * 0.01,
                0.72,
            ));
            labels.push(0);
        }
    }
    for i in 0..=40 {
        for j in 0..=40 {
            for k in 0..=20 {
                if i % 40 == 0 || j % 40 == 0 || k == 20 {
                    points.push(Point3::new(
                        0.6 + i as f64 * 0.005,
                        -0.1 + j as f64 * 0.005,
                        0.72 + k as f64 * 0.005,
                    ));
                    labels.push(1);
                }
            }
        }
    }
    let cloud = PointCloud {
        points,
        normals: None,
        colors: None,
        labels: Some(labels),
    };
    let r = sample_grasps(
        &cloud,
        1,
        &GripperModel::pr2(),
        &GraspOptions::default(),
        &HeuristicScorer,
    )
    .unwrap();
    assert!(r.grasps.is_empty());
    assert_eq!(r.reason, Some(NoGraspReason::TooWide), "{:?}", r.stats);
    assert!(r.reason.unwrap().explain().contains("wider"));
}

#[test]
fn a_plate_is_refused_as_flat_and_a_banana_of_its_height_is_not() {
    // The contract's plate is a flat disc 18 cm across: no antipodal pair a parallel
    // gripper can reach from above. A banana is as low but narrower than the opening.
    let g = GripperModel::pr2();
    let o = GraspOptions::default();
    for seed in 0..3 {
        let (cloud, label) = seen(&single_object_scene(Category::Plate, 7000 + seed), true);
        let r = sample_grasps(&cloud, label, &g, &o, &HeuristicScorer).unwrap();
        assert!(
            r.grasps.is_empty(),
            "seed {seed}: {} grasps",
            r.grasps.len()
        );
        assert_eq!(r.reason, Some(NoGraspReason::Flat), "seed {seed}");
        assert!(NoGraspReason::Flat.explain().contains("flat"));
        let (cloud, label) = seen(&single_object_scene(Category::Banana, 7000 + seed), true);
        let r = sample_grasps(&cloud, label, &g, &o, &HeuristicScorer).unwrap();
        assert!(!r.grasps.is_empty(), "banana seed {seed}: {:?}", r.reason);
    }
}

#[test]
fn the_true_shape_judge_tells_good_from_bad_grasps() {
    let g = GripperModel::pr2();
    let mesh = object_mesh(Category::Block, [0.06, 0.06, 0.06]);
    let x_obj = Isometry3::translation(0.7, 0.0, 0.75);
    let down = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    // Top-down, fingers across two faces, pads at mid height.
    let good = Isometry3::from_parts(Translation3::new(0.7, 0.0, 0.745), down);
    let v = check_on_shape(&g, &good, 0.08, &mesh, &x_obj, 20f64.to_radians());
    assert!(v.ok, "{v:?}");
    assert!((v.width - 0.06).abs() < 0.003);
    // Turned 45 degrees about the vertical: the fingers meet edges, not faces.
    let turned = Isometry3::from_parts(
        Translation3::new(0.7, 0.0, 0.745),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_4) * down,
    );
    let v = check_on_shape(&g, &turned, 0.088, &mesh, &x_obj, 20f64.to_radians());
    assert!(!v.ok && v.angle > 20f64.to_radians(), "{v:?}");
    // Too narrow: the fingers cut into the block.
    let v = check_on_shape(&g, &good, 0.04, &mesh, &x_obj, 20f64.to_radians());
    assert!(v.collides && !v.ok);
}
