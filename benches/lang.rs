//! Criterion benchmarks of grounding (the language issue's time per grounding on one
//! core): a frame's segment views (colour, shape features, category model), parsing and
//! reading an instruction, comprehension by the hand-built modules and by the listener
//! network, and a question worded by the speaker network. Rendering and segmentation are
//! set-up, not timed. Run with `RAYON_NUM_THREADS=1 cargo bench --bench lang`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pickplace::kinematics::Robot;
use pickplace::lang::features::{CategoryModel, view_segments};
use pickplace::lang::ground::{
    Comprehension, Generation, GroundOptions, best_reading, describe_with, ground,
};
use pickplace::lang::parse::parse_instruction;
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::scenes::random_scene;
use pickplace::world::segment::{SegmentOptions, segment_frame};

fn benches(c: &mut Criterion) {
    let robot = Robot::pr2();
    let model = CategoryModel::pr2();
    let scene = random_scene(2_000_007, 0.03);
    let mut f = render(&scene, &robot, Intrinsics::default()).expect("render");
    f.add_kinect_noise(7);
    let (plane, segs) = segment_frame(&f, &SegmentOptions::default());
    let views = view_segments(&f, plane.as_ref(), &segs, &model);
    let o = &scene.objects[0];
    let text = format!(
        "pick up the {} {} and put it to the left of the {} {}",
        o.color.name(),
        o.category.name(),
        scene.objects[1].color.name(),
        scene.objects[1].category.name()
    );
    let mut g = c.benchmark_group("grounding");
    g.sample_size(30);
    g.bench_function("segment_views", |b| {
        b.iter(|| black_box(view_segments(&f, plane.as_ref(), &segs, &model)))
    });
    g.bench_function("parse_and_read", |b| {
        b.iter(|| {
            let i = parse_instruction(&text).unwrap();
            black_box(best_reading(&views, &i.steps[0], None))
        })
    });
    let step = parse_instruction(&text).unwrap().steps[0].clone();
    for (name, comprehension) in [
        ("ground_modules", Comprehension::Rules),
        ("ground_listener_net", Comprehension::Net),
    ] {
        let opts = GroundOptions {
            comprehension,
            ..GroundOptions::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| black_box(ground(&views, &step.target, None, &opts).unwrap()))
        });
    }
    for (name, how) in [
        ("question_speaker_net", Generation::Net),
        ("question_templates", Generation::Templates),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(describe_with(&views, 0, how)))
        });
    }
    g.finish();
}

criterion_group!(lang, benches);
criterion_main!(lang);
