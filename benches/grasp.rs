//! Criterion benchmarks of grasp candidates and ranking (`sample_grasps`) on single
//! objects seen by the head camera with Kinect-like noise: the grasping issue's time per
//! object (rendering and segmentation are set-up, not timed).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pickplace::grasp::{GraspOptions, GripperModel, HeuristicScorer, sample_grasps};
use pickplace::kinematics::Robot;
use pickplace::world::Category;
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::scenes::single_object_scene;
use pickplace::world::segment::{SegmentOptions, labelled_cloud, segment_frame};

fn benches(c: &mut Criterion) {
    let robot = Robot::pr2();
    let gripper = GripperModel::pr2();
    let opts = GraspOptions::default();
    let mut group = c.benchmark_group("sample_grasps");
    group.sample_size(20);
    for (k, cat) in [
        Category::Mug,
        Category::Bowl,
        Category::Banana,
        Category::Can,
    ]
    .into_iter()
    .enumerate()
    {
        let scene = single_object_scene(cat, 60_000 + k as u64);
        let mut f = render(&scene, &robot, Intrinsics::default()).expect("render");
        f.add_kinect_noise(k as u64);
        let (_, segs) = segment_frame(&f, &SegmentOptions::default());
        let label = segs.first().expect("one segment").label;
        let cloud = labelled_cloud(&f, &segs);
        group.bench_function(cat.name(), |b| {
            b.iter(|| {
                black_box(sample_grasps(&cloud, label, &gripper, &opts, &HeuristicScorer).unwrap())
            })
        });
    }
    group.finish();
}

criterion_group!(grasp, benches);
criterion_main!(grasp);
