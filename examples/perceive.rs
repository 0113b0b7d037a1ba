//! The `perceive` contract binary (`docs/cli.md`):
//! `cargo run --release --example perceive -- --scene SCENE.json --out DIR [--noise]`, or
//! `--rgb RGB.png --depth DEPTH.png --camera CAMERA.json --out DIR` for a real frame.
//! DIR gets rgb.png, depth.png (16-bit mm), cloud.ply, cloud.pcd (the same cloud, binary
//! PCD) and segments.json.

#[path = "common/args.rs"]
mod args;

use std::path::PathBuf;
use std::time::Instant;

use pickplace::kinematics::Robot;
use pickplace::world::Scene;
use pickplace::world::camera::{Frame, Intrinsics, render};
use pickplace::world::image_io::{encode_depth, encode_rgb, load_frame};
use pickplace::world::segment::{SegmentOptions, labelled_cloud, segment_frame};
use serde_json::json;

const USAGE: &str = "usage: perceive --scene SCENE.json [--out DIR] [--noise]
       perceive --rgb RGB.png --depth DEPTH.png --camera CAMERA.json [--out DIR]

Renders the scene from the PR2's head camera (or reads a real RGB-D frame) and segments it.
DIR (default target/perceive_out) gets rgb.png, depth.png (16-bit mm), cloud.ply and cloud.pcd
(points in base_footprint with normals, colours and segment labels) and segments.json.
--noise adds Kinect-like depth noise to a rendered frame. Exit status 0 on success, 2 on bad
input (the problem on stderr). See docs/cli.md.";

fn fail(msg: &str) -> ! {
    eprintln!("perceive: {msg}");
    std::process::exit(2)
}

fn frame_from_files(rgb: &str, depth: &str, camera: &str) -> Frame {
    let read =
        |p: &str| std::fs::read(p).unwrap_or_else(|e| fail(&format!("cannot read {p}: {e}")));
    let cam = String::from_utf8_lossy(&read(camera)).into_owned();
    load_frame(&read(rgb), &read(depth), &cam).unwrap_or_else(|e| fail(&e.to_string()))
}

fn main() {
    let args = args::Args::parse(
        "perceive",
        USAGE,
        &["--scene", "--out", "--rgb", "--depth", "--camera"],
        &["--noise"],
        0,
    );
    let flag = |n: &str| args.value(n);
    let out = PathBuf::from(flag("--out").unwrap_or_else(|| "target/perceive_out".into()));
    let t0 = Instant::now();
    if flag("--scene").is_some()
        && ["--rgb", "--depth", "--camera"]
            .iter()
            .any(|f| flag(f).is_some())
    {
        args.fail("give either --scene or --rgb, --depth and --camera, not both");
    }
    let frame = if let Some(scene_path) = flag("--scene") {
        let text = std::fs::read_to_string(&scene_path)
            .unwrap_or_else(|e| fail(&format!("cannot read {scene_path}: {e}")));
        let scene = Scene::from_json(&text).unwrap_or_else(|e| fail(&e.to_string()));
        let mut f = render(&scene, &Robot::pr2(), Intrinsics::default())
            .unwrap_or_else(|e| fail(&e.to_string()));
        if args.switch("--noise") {
            f.add_kinect_noise(0);
        }
        f
    } else {
        match (flag("--rgb"), flag("--depth"), flag("--camera")) {
            (Some(r), Some(d), Some(c)) => frame_from_files(&r, &d, &c),
            _ => args.fail("give --scene SCENE.json, or --rgb, --depth and --camera"),
        }
    };
    let (_, segs) = segment_frame(&frame, &SegmentOptions::default());
    // From reading the input to the segments (rendering included for --scene).
    let perceive_us = t0.elapsed().as_secs_f64() * 1e6;
    std::fs::create_dir_all(&out)
        .unwrap_or_else(|e| fail(&format!("cannot create {}: {e}", out.display())));
    let (w, h) = (frame.intrinsics.width, frame.intrinsics.height);
    let write = |name: &str, bytes: Vec<u8>| {
        std::fs::write(out.join(name), bytes)
            .unwrap_or_else(|e| fail(&format!("cannot write {name}: {e}")))
    };
    write(
        "rgb.png",
        encode_rgb(w, h, &frame.rgb).unwrap_or_else(|e| fail(&e.to_string())),
    );
    write(
        "depth.png",
        encode_depth(w, h, &frame.depth, 1000.0).unwrap_or_else(|e| fail(&e.to_string())),
    );
    let cloud = labelled_cloud(&frame, &segs);
    let f = std::fs::File::create(out.join("cloud.ply")).unwrap_or_else(|e| fail(&e.to_string()));
    cloud
        .write_ply(std::io::BufWriter::new(f))
        .unwrap_or_else(|e| fail(&format!("cannot write cloud.ply: {e}")));
    // The same cloud for PCL users (binary PCD).
    let f = std::fs::File::create(out.join("cloud.pcd")).unwrap_or_else(|e| fail(&e.to_string()));
    cloud
        .write_pcd(std::io::BufWriter::new(f), true)
        .unwrap_or_else(|e| fail(&format!("cannot write cloud.pcd: {e}")));
    let segments: Vec<_> = segs
        .iter()
        .map(|s| json!({"label": s.label, "xyz": [s.centroid.x, s.centroid.y, s.centroid.z], "bbox": s.bbox,
                        "points": s.points.len(), "mean_rgb": s.mean_rgb}))
        .collect();
    let doc = json!({"segments": segments, "perceive_us": perceive_us});
    write(
        "segments.json",
        serde_json::to_string_pretty(&doc)
            .expect("JSON values serialise")
            .into_bytes(),
    );
    println!(
        "{} segments, {:.1} ms; wrote {}",
        segs.len(),
        perceive_us / 1e3,
        out.display()
    );
}
