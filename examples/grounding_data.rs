//! Writes the learned listener's data set (JSON lines, one scene per line) from the world:
//! generated scenes (3 to 6 objects) rendered by the head camera, half with Kinect-like
//! noise, segmented, every segment's network features (`lang::net::object_features`, from
//! pixels and depth only); for scenes whose segments match the true objects one to one,
//! referring expressions from the grammar in its training phrasings (`Phrasing::Train`: the
//! held-out synonyms and templates never appear), each with its target segment, its tokens
//! and lexicon classes; and every segment's true colour and category (the attribute loss).
//!
//! `cargo run --release --example grounding_data -- FIRST_SEED COUNT OUT.jsonl [--all]`
//! (`--all`: every phrasing, for held-out evaluation files).

#[path = "common/args.rs"]
mod args;

use std::io::Write;

use pickplace::kinematics::Robot;
use pickplace::lang::features::{CategoryModel, view_of, view_segments};
use pickplace::lang::grammar::{Phrasing, referring_expression_in};
use pickplace::lang::net::{expression_tokens, object_features};
use pickplace::lang::parse::parse_expression;
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::scenes::random_scene;
use pickplace::world::segment::{SegmentOptions, segment_frame};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

const USAGE: &str = "usage: grounding_data FIRST_SEED COUNT OUT.jsonl [--all]

Writes the listener's training data: COUNT generated scenes from FIRST_SEED, segmented, with\nexpressions (--all: every phrasing, not only the training grammar's).";

fn main() {
    let args = args::Args::parse("grounding_data", USAGE, &[], &["--all"], 3);
    let first: u64 = args
        .positional(0, "a seed")
        .unwrap_or_else(|| args.fail("FIRST_SEED COUNT OUT.jsonl are required"));
    let count: u64 = args
        .positional(1, "a count")
        .unwrap_or_else(|| args.fail("COUNT OUT.jsonl are required"));
    let out_path: String = args
        .positional(2, "a path")
        .unwrap_or_else(|| args.fail("OUT.jsonl is required"));
    let phrasing = if args.switch("--all") {
        Phrasing::All
    } else {
        Phrasing::Train
    };
    let robot = Robot::pr2();
    let model = CategoryModel::pr2();
    let lines: Vec<Option<String>> = (first..first + count)
        .into_par_iter()
        .map(|seed| {
            let scene = random_scene(seed, 0.03);
            let mut f = render(&scene, &robot, Intrinsics::default()).expect("render");
            if seed % 2 == 1 {
                f.add_kinect_noise(seed);
            }
            let (plane, segs) = segment_frame(&f, &SegmentOptions::default());
            let views = view_segments(&f, plane.as_ref(), &segs, &model);
            // Each true object to its one segment, and every segment used.
            let mut of_object = Vec::new();
            for o in &scene.objects {
                of_object.push(view_of(o, &views)?);
            }
            let mut seen = of_object.clone();
            seen.sort();
            seen.dedup();
            if seen.len() != views.len() || seen.len() != scene.objects.len() {
                return None;
            }
            let feats = object_features(&views);
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
            let mut exprs = Vec::new();
            for (t, &target) in of_object.iter().enumerate() {
                for _ in 0..3 {
                    let (text, unique) =
                        referring_expression_in(&scene, t, false, phrasing, &mut rng);
                    if !unique {
                        continue;
                    }
                    let Ok(e) = parse_expression(&text) else {
                        continue;
                    };
                    let toks = expression_tokens(&e.text);
                    exprs.push(serde_json::json!({
                        "text": e.text,
                        "target": target,
                        "words": toks.iter().map(|t| t.0.clone()).collect::<Vec<_>>(),
                        "classes": toks.iter().map(|t| t.1).collect::<Vec<_>>(),
                    }));
                }
            }
            let mut category = vec![0usize; views.len()];
            let mut color = vec![0usize; views.len()];
            for (t, o) in scene.objects.iter().enumerate() {
                category[of_object[t]] = o.category as usize;
                color[of_object[t]] = o.color as usize;
            }
            Some(
                serde_json::json!({
                    "seed": seed,
                    "features": feats.iter().map(|r| r.to_vec()).collect::<Vec<_>>(),
                    "category": category,
                    "color": color,
                    "expressions": exprs,
                })
                .to_string(),
            )
        })
        .collect();
    let mut out = std::io::BufWriter::new(
        std::fs::File::create(&out_path)
            .unwrap_or_else(|e| args.fail(&format!("cannot create {out_path}: {e}"))),
    );
    let mut kept = 0;
    for l in lines.iter().flatten() {
        writeln!(out, "{l}").expect("write");
        kept += 1;
    }
    eprintln!(
        "{kept} of {count} scenes written (the rest did not segment one to one) to {}",
        out_path
    );
}
