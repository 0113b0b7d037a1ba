//! Segmentation of rendered frames against the renderer's ground-truth masks: objects found
//! as exactly one segment (centroid within the object's footprint), few extra segments.

use pickplace::kinematics::Robot;
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::segment::{SegmentOptions, segment_frame};

#[test]
fn separated_objects_are_found_as_one_segment_each() {
    let robot = Robot::pr2();
    let (mut objects, mut found, mut extra) = (0, 0, 0);
    for seed in 0..8 {
        let scene = pickplace::world::scenes::random_scene(seed, 0.03);
        let f = render(&scene, &robot, Intrinsics::default()).unwrap();
        let (plane, segs) = segment_frame(&f, &SegmentOptions::default());
        let plane = plane.expect("table found");
        assert!(
            (plane.d / plane.normal.z - 0.72).abs() < 0.01,
            "table height {}",
            plane.d
        );
        let sc = pickplace::world::segment::score(&scene, &segs);
        objects += sc.objects;
        found += sc.found;
        extra += sc.extra;
    }
    assert!(
        found as f64 >= 0.95 * objects as f64,
        "found {found} of {objects}"
    );
    assert!(
        extra as f64 <= 0.05 * objects as f64,
        "{extra} extra segments for {objects} objects"
    );
}
