//! Criterion benchmarks of the world issue's per-frame figure: rendering one 640 x 480
//! head-camera frame of a random tabletop scene (3 to 6 objects), segmenting it, and
//! both together. Run on one core with `RAYON_NUM_THREADS=1 cargo bench --bench
//! perception` (rendering and the shading pass are parallel over rows otherwise).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pickplace::kinematics::Robot;
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::scenes::random_scene;
use pickplace::world::segment::{SegmentOptions, segment_frame};

fn benches(c: &mut Criterion) {
    let robot = Robot::pr2();
    // Seeds no evaluation tunes on; the frames are rendered once for the segment bench.
    let scenes: Vec<_> = (0..8).map(|k| random_scene(20_000 + k, 0.03)).collect();
    let frames: Vec<_> = scenes
        .iter()
        .map(|s| render(s, &robot, Intrinsics::default()).expect("render"))
        .collect();
    let mut group = c.benchmark_group("perception");
    group.sample_size(20);
    let mut k = 0;
    group.bench_function("render", |b| {
        b.iter(|| {
            k = (k + 1) % scenes.len();
            black_box(render(&scenes[k], &robot, Intrinsics::default()).expect("render"))
        })
    });
    group.bench_function("segment", |b| {
        b.iter(|| {
            k = (k + 1) % frames.len();
            black_box(segment_frame(&frames[k], &SegmentOptions::default()))
        })
    });
    group.bench_function("render_and_segment", |b| {
        b.iter(|| {
            k = (k + 1) % scenes.len();
            let f = render(&scenes[k], &robot, Intrinsics::default()).expect("render");
            black_box(segment_frame(&f, &SegmentOptions::default()))
        })
    });
    group.finish();
}

criterion_group!(perception, benches);
criterion_main!(perception);
