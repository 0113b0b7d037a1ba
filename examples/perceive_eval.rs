//! Segmentation evaluation on generated scenes (the world issue's protocol): objects found
//! as exactly one segment (centroid within the object's footprint, 1 cm slack), extra
//! segments, and time per frame (render, segment), with and without Kinect-like noise.
//!
//! With `--foreign`, every frame is lit and encoded another way (`Lighting::foreign`: sun
//! direction, ambient, tint, exposure, highlights, a lamp by the camera, cast shadows,
//! plain gamma), standing in for frames from another renderer.
//!
//! `cargo run --release --example perceive_eval -- [N] [--first SEED] [--gap M] [--foreign]`

#[path = "common/args.rs"]
mod args;

use std::time::Instant;

use pickplace::kinematics::Robot;
use pickplace::world::camera::{Intrinsics, Lighting, render_lit};
use pickplace::world::scenes::random_scene;
use pickplace::world::segment::{SegmentOptions, score, segment_frame};

const USAGE: &str = "usage: perceive_eval [N] [--first VALUE] [--gap VALUE] [--foreign]

Segmentation evaluation on generated scenes (the world issue's protocol): objects found
as exactly one segment (centroid within the object's footprint, 1 cm slack), extra
segments, and time per frame (render, segment), with and without Kinect-like noise.";

fn main() {
    let args = args::Args::parse(
        "perceive_eval",
        USAGE,
        &["--first", "--gap"],
        &["--foreign"],
        1,
    );
    let n: u64 = args.positional(0, "a count").unwrap_or(50);
    let first: u64 = args.parsed("--first", "a number").unwrap_or(10_000);
    let gap: f64 = args.parsed("--gap", "a number").unwrap_or(0.03);
    let foreign = args.switch("--foreign");
    let robot = Robot::pr2();
    for noise in [false, true] {
        let (mut objects, mut found, mut extra) = (0usize, 0usize, 0usize);
        let (mut t_render, mut t_seg) = (0.0, 0.0);
        for k in 0..n {
            let scene = random_scene(first + k, gap);
            let t = Instant::now();
            let lighting = if foreign {
                Lighting::foreign(first + k)
            } else {
                Lighting::default()
            };
            let mut f =
                render_lit(&scene, &robot, Intrinsics::default(), &lighting).expect("render");
            if noise {
                f.add_kinect_noise(k);
            }
            t_render += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let (_, segs) = segment_frame(&f, &SegmentOptions::default());
            t_seg += t.elapsed().as_secs_f64();
            let sc = score(&scene, &segs);
            objects += sc.objects;
            found += sc.found;
            extra += sc.extra;
        }
        println!(
            "noise={noise} foreign-lighting={foreign}: {n} scenes, {objects} objects, found {:.1}%, extra segments {:.1}%, render {:.1} ms, segment {:.1} ms per frame",
            100.0 * found as f64 / objects as f64,
            100.0 * extra as f64 / objects as f64,
            1e3 * t_render / n as f64,
            1e3 * t_seg / n as f64
        );
    }
}
