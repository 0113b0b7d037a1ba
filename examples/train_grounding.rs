//! Trains the grounding's category model and reports held-out figures.
//!
//! Data: generated scenes (3 to 6 objects) rendered by the head camera, half with
//! Kinect-like noise, segmented; every segment matched to the one true object under its
//! centroid gives (shape features, category) and (estimated albedo, colour). Scenes with
//! seeds `0..N` train, seeds from 1,000,000 on are held out. Writes `models/category_nb.json`
//! and prints the model card's figures.
//!
//! `cargo run --release --example train_grounding -- [N] [--heldout M] [--write]`

#[path = "common/args.rs"]
mod args;

use pickplace::kinematics::Robot;
use pickplace::lang::features::{CategoryModel, NUM_FEATURES, colour_probabilities, view_segments};
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::scenes::random_scene;
use pickplace::world::segment::{SegmentOptions, segment_frame};
use pickplace::world::{Category, Color};
use rayon::prelude::*;

type Sample = ([f64; NUM_FEATURES], Category, [f64; 3], Color);

fn samples(seeds: std::ops::Range<u64>, model: &CategoryModel) -> Vec<Sample> {
    let robot = Robot::pr2();
    seeds
        .into_par_iter()
        .flat_map_iter(|seed| {
            let scene = random_scene(seed, 0.03);
            let mut f = render(&scene, &robot, Intrinsics::default()).expect("render");
            if seed % 2 == 1 {
                f.add_kinect_noise(seed);
            }
            let (plane, segs) = segment_frame(&f, &SegmentOptions::default());
            let views = view_segments(&f, plane.as_ref(), &segs, model);
            let mut out = Vec::new();
            for v in views {
                let hits: Vec<_> = scene
                    .objects
                    .iter()
                    .filter(|o| o.footprint_contains(v.centroid.x, v.centroid.y, 0.0))
                    .collect();
                if let [o] = hits[..] {
                    out.push((v.shape, o.category, v.albedo, o.color));
                }
            }
            out
        })
        .collect()
}

const USAGE: &str = "usage: train_grounding [N] [--heldout VALUE] [--write]

Trains the grounding's category model and reports held-out figures.";

fn main() {
    let args = args::Args::parse("train_grounding", USAGE, &["--heldout"], &["--write"], 1);
    let n: u64 = args.positional(0, "a count").unwrap_or(300);
    let m: u64 = args.parsed("--heldout", "a number").unwrap_or(100);
    let boot = CategoryModel::fit(&[], String::new());
    let train = samples(0..n, &boot);
    let test = samples(1_000_000..1_000_000 + m, &boot);
    let data: Vec<_> = train.iter().map(|s| (s.0, s.1)).collect();
    let mut model = CategoryModel::fit(&data, String::new());
    let acc = |set: &[Sample], model: &CategoryModel| {
        let cat =
            set.iter().filter(|s| model.classify(&s.0) == s.1).count() as f64 / set.len() as f64;
        let col = set
            .iter()
            .filter(|s| {
                let p = colour_probabilities(&s.2);
                let k = (0..10).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
                Color::ALL[k] == s.3
            })
            .count() as f64
            / set.len() as f64;
        (cat, col)
    };
    let (tc, tl) = acc(&train, &model);
    let (hc, hl) = acc(&test, &model);
    // Per-category held-out accuracy and confusions.
    let mut rows = String::new();
    for c in Category::ALL {
        let of: Vec<_> = test.iter().filter(|s| s.1 == c).collect();
        let right = of.iter().filter(|s| model.classify(&s.0) == c).count();
        let mut conf: std::collections::BTreeMap<&str, usize> = Default::default();
        for s in &of {
            let g = model.classify(&s.0);
            if g != c {
                *conf.entry(g.name()).or_default() += 1;
            }
        }
        rows.push_str(&format!(
            "{}: {}/{} {:?}; ",
            c.name(),
            right,
            of.len(),
            conf
        ));
    }
    model.card = format!(
        "Gaussian naive Bayes over 9 shape features of segments. Trained on {} segments from generated scenes 0..{n} (half with Kinect-like noise); held out: {} segments from scenes 1000000..{}. Category accuracy: train {:.1}%, held out {:.1}%. Colour (analytic, white-balanced by the table; not trained) held out {:.1}%. Held out per category: {rows}Reproduce: cargo run --release --example train_grounding -- {n} --heldout {m} --write",
        train.len(),
        test.len(),
        1_000_000 + m,
        100.0 * tc,
        100.0 * hc,
        100.0 * hl
    );
    println!(
        "train: {} segments, category {:.1}%, colour {:.1}%",
        train.len(),
        100.0 * tc,
        100.0 * tl
    );
    println!(
        "held out: {} segments, category {:.1}%, colour {:.1}%",
        test.len(),
        100.0 * hc,
        100.0 * hl
    );
    println!("{rows}");
    if args.switch("--write") {
        std::fs::write(
            "models/category_nb.json",
            serde_json::to_string_pretty(&model).expect("serialises"),
        )
        .expect("write models/category_nb.json");
        println!("wrote models/category_nb.json");
    }
}
