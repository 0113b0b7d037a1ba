//! The `ground` contract binary (`docs/cli.md`):
//! `cargo run --release --example ground -- --scene SCENE.json --expr "..." --out OUT.json`,
//! or `--rgb RGB.png --depth DEPTH.png --camera CAMERA.json` for a real frame.
//!
//! Renders (or reads) the frame, segments it and grounds the expression from the pixels and
//! depth alone. The expression may be a referring expression ("the left red bowl") or a
//! whole instruction ("pick up the yellow thing and put it behind the red bowl"), whose
//! place clause gives `relation` and `reference`. Extra output fields: `error` (parse or
//! grounding failures, with `target` null), `target.label`, `target.description`,
//! `reference.score`, `segments`, `comprehension`. `--noise` adds Kinect-like noise to a
//! rendered frame. `--net` scores with the learned ONNX listener (`lang::net`, run by
//! tract) instead of the hand-built modules (see `models/LISTENER.md` for both figures).

#[path = "common/args.rs"]
mod args;

use std::time::Instant;

use pickplace::kinematics::Robot;
use pickplace::lang::features::{CategoryModel, view_segments};
use pickplace::lang::ground::side_beside;
use pickplace::lang::ground::{Comprehension, GroundOptions, describe, ground, question, readings};
use pickplace::lang::parse::{parse_expression, parse_instruction};
use pickplace::world::Scene;
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::image_io::load_frame;
use pickplace::world::segment::{SegmentOptions, segment_frame};
use serde_json::{Value, json};

const USAGE: &str =
    "usage: ground --scene SCENE.json --expr \"...\" [--out OUT.json] [--noise] [--net]
       ground --rgb RGB.png --depth DEPTH.png --camera CAMERA.json --expr \"...\" [--out OUT.json]

Renders the scene from the head camera (or reads a real RGB-D frame), segments it and
grounds the expression (\"the left red bowl\", or a whole instruction whose place clause
gives relation and reference) from the pixels and depth alone. Writes JSON to OUT.json
(stdout without --out): target, score, ambiguous, candidates, question, relation,
reference; \"error\" with target null when the expression cannot be read or matched.
--net scores with the learned listener. Exit status 0 when an answer was written, 2 on bad
input (the problem on stderr). See docs/cli.md.";

fn fail(msg: &str) -> ! {
    eprintln!("ground: {msg}");
    std::process::exit(2)
}

fn main() {
    let args = args::Args::parse(
        "ground",
        USAGE,
        &["--scene", "--expr", "--out", "--rgb", "--depth", "--camera"],
        &["--noise", "--net"],
        0,
    );
    let flag = |n: &str| args.value(n);
    let expr = args.required("--expr", "\"...\"");
    let t0 = Instant::now();
    let read =
        |p: &str| std::fs::read(p).unwrap_or_else(|e| fail(&format!("cannot read {p}: {e}")));
    if flag("--scene").is_some()
        && ["--rgb", "--depth", "--camera"]
            .iter()
            .any(|f| flag(f).is_some())
    {
        args.fail("give either --scene or --rgb, --depth and --camera, not both");
    }
    let frame = if let Some(sp) = flag("--scene") {
        let text = String::from_utf8_lossy(&read(&sp)).into_owned();
        let scene = Scene::from_json(&text).unwrap_or_else(|e| fail(&e.to_string()));
        let mut f = render(&scene, &Robot::pr2(), Intrinsics::default())
            .unwrap_or_else(|e| fail(&e.to_string()));
        if args.switch("--noise") {
            f.add_kinect_noise(0);
        }
        f
    } else {
        match (flag("--rgb"), flag("--depth"), flag("--camera")) {
            (Some(r), Some(d), Some(c)) => {
                let cam = String::from_utf8_lossy(&read(&c)).into_owned();
                load_frame(&read(&r), &read(&d), &cam).unwrap_or_else(|e| fail(&e.to_string()))
            }
            _ => args.fail("give --scene SCENE.json, or --rgb, --depth and --camera"),
        }
    };
    let (plane, segs) = segment_frame(&frame, &SegmentOptions::default());
    let views = view_segments(&frame, plane.as_ref(), &segs, &CategoryModel::pr2());
    let doc = run(&expr, &views, args.switch("--net"), t0);
    let text = serde_json::to_string_pretty(&doc).expect("JSON values serialise");
    match flag("--out") {
        Some(p) => {
            std::fs::write(&p, text).unwrap_or_else(|e| fail(&format!("cannot write {p}: {e}")))
        }
        None => println!("{text}"),
    }
}

fn run(
    expr: &str,
    views: &[pickplace::lang::features::SegmentView],
    net: bool,
    t0: Instant,
) -> Value {
    let us = |t0: Instant| t0.elapsed().as_secs_f64() * 1e6;
    let error = |msg: String| {
        json!({"target": null, "score": 0.0, "ambiguous": false, "candidates": [], "question": null,
               "relation": null, "reference": null, "error": msg, "ground_us": us(t0)})
    };
    // An instruction with a place clause, or a plain referring expression.
    let mut alternatives = Vec::new();
    let mut beside = false;
    let (target, place) = match parse_instruction(expr) {
        Ok(i) if i.steps[0].place.is_some() => {
            let mut rs = readings(views, &i.steps[0], None);
            // Every reading the sentence allows, with how well it fits the scene.
            alternatives = rs
                .iter()
                .map(|r| {
                    json!({"fit": r.fit, "target": r.target.text,
                           "relation": r.place.as_ref().map(|p| p.0.name()),
                           "reference": r.place.as_ref().map(|p| p.1.text.clone())})
                })
                .collect();
            let r = rs.swap_remove(0);
            beside = i.steps[0].beside && r.place == i.steps[0].place;
            (r.target, r.place)
        }
        _ => match parse_expression(expr) {
            Ok(e) => (e, None),
            Err(e) => return error(e.to_string()),
        },
    };
    let opts = GroundOptions {
        comprehension: if net {
            Comprehension::Net
        } else {
            Comprehension::Rules
        },
        ..GroundOptions::default()
    };
    let g = match ground(views, &target, None, &opts) {
        Ok(g) => g,
        Err(e) => return error(e.to_string()),
    };
    let v = &views[g.best];
    let candidates: Vec<Value> = g
        .candidates
        .iter()
        .map(|&k| json!({"xyz": [views[k].centroid.x, views[k].centroid.y, views[k].centroid.z], "score": g.scores[k], "label": views[k].label}))
        .collect();
    let (relation, reference) = match &place {
        Some((rel, rexpr)) => {
            // The target is the held object by then: "it" in the reference means it.
            match ground(views, rexpr, Some(g.best), &opts) {
                Ok(r) => {
                    let rv = &views[r.best];
                    // "Beside": the side the target stands on.
                    let rel = if beside { side_beside(v, rv) } else { *rel };
                    (
                        json!(rel.name()),
                        json!({"xyz": [rv.centroid.x, rv.centroid.y, rv.centroid.z], "score": r.scores[r.best],
                                               "label": rv.label, "ambiguous": r.ambiguous, "bbox": rv.bbox}),
                    )
                }
                Err(e) => (
                    json!(rel.name()),
                    json!({"xyz": null, "error": e.to_string()}),
                ),
            }
        }
        None => (Value::Null, Value::Null),
    };
    json!({
        "target": {"xyz": [v.centroid.x, v.centroid.y, v.centroid.z], "bbox": v.bbox, "label": v.label,
                   "description": describe(views, g.best).0},
        "score": g.scores[g.best],
        "ambiguous": g.ambiguous,
        "candidates": candidates,
        "question": if g.ambiguous { json!(question(views, g.best)) } else { Value::Null },
        "relation": relation,
        "reference": reference,
        "readings": alternatives,
        "ground_us": us(t0),
        "comprehension": if net { "net" } else { "rules" },
    })
}
