//! The `place` contract binary (`docs/cli.md`):
//! `cargo run --release --example place -- --scene SCENE.json --held ID --relation REL --reference ID --out OUT.json`
//!
//! The placement distribution is the geometric prior, or with `--source net` the relation
//! network's maps (`models/RELNET.md`), through the same trait. Extra output fields: `yaw`, `clearance`, `size` (of the held
//! object), `relation_holds`, `detail` (the reason when `ok` is false), `alternatives`.

#[path = "common/args.rs"]
mod args;

use std::time::Instant;

use pickplace::kinematics::Robot;
use pickplace::place::net::NetOrPrior;
use pickplace::place::{
    GeometricPrior, PlaceOptions, PlaceScene, PlaceStatus, PlacementSource, Relation, place,
};
use pickplace::world::Scene;
use serde_json::{Value, json};

const USAGE: &str = "usage: place --scene SCENE.json --held ID --relation REL --reference ID [--out OUT.json] [--source prior|net]

Finds where to set the held object (scene id ID) down so that it stands in relation REL
(left, right, behind, in front, on top, inside) to the reference object, clear of the other
objects and on the table. Writes JSON to OUT.json (stdout without --out): ok, status
(solved, no_support, too_large, not_a_container, unknown_object, unknown_relation,
invalid_scene, ...), pose, probability, solver, place_us. --source net uses the relation
network's maps instead of the geometric prior. Exit status 0 when an answer was written, 2
on bad arguments (the problem on stderr). See docs/cli.md.";

fn fail(msg: &str) -> ! {
    eprintln!("place: {msg}");
    std::process::exit(2)
}

fn refuse(status: &str, detail: String, t0: Instant) -> Value {
    json!({"ok": false, "status": status, "detail": detail, "pose": null, "probability": 0.0,
           "solver": {"status": "NotRun", "iterations": 0}, "place_us": t0.elapsed().as_secs_f64() * 1e6})
}

fn main() {
    let args = args::Args::parse(
        "place",
        USAGE,
        &[
            "--scene",
            "--held",
            "--relation",
            "--reference",
            "--out",
            "--source",
        ],
        &[],
        0,
    );
    let scene_path = args.required("--scene", "SCENE.json");
    let held_id = args.required("--held", "ID");
    let rel_name = args.required("--relation", "REL");
    let ref_id = args.required("--reference", "ID");
    let net_source = match args.value("--source").as_deref() {
        None | Some("prior") => false,
        Some("net") => true,
        Some(other) => args.fail(&format!("--source must be prior or net, got `{other}`")),
    };
    let text = std::fs::read_to_string(&scene_path)
        .unwrap_or_else(|e| fail(&format!("cannot read {scene_path}: {e}")));
    let t0 = Instant::now();
    let doc = run(&text, &held_id, &rel_name, &ref_id, net_source, t0);
    let out = serde_json::to_string_pretty(&doc).expect("JSON values serialise");
    match args.value("--out") {
        Some(p) => {
            std::fs::write(&p, out).unwrap_or_else(|e| fail(&format!("cannot write {p}: {e}")))
        }
        None => println!("{out}"),
    }
}

fn run(
    text: &str,
    held_id: &str,
    rel_name: &str,
    ref_id: &str,
    net_source: bool,
    t0: Instant,
) -> Value {
    let scene = match Scene::from_json(text) {
        Ok(s) => s,
        Err(e) => return refuse("invalid_scene", e.to_string(), t0),
    };
    // The robot's state is part of the scene: a state the PR2 cannot take is refused here
    // as it is by every binary that takes one.
    if let Err(e) = scene.check_state(&Robot::pr2()) {
        return refuse("invalid_scene", e.to_string(), t0);
    }
    let Some(rel) = Relation::from_name(rel_name) else {
        return refuse(
            "unknown_relation",
            format!(
                "`{rel_name}` is not a relation (left, right, behind, in front, on top, inside)"
            ),
            t0,
        );
    };
    let ps = PlaceScene::from_scene(&scene);
    let (Some(held), Some(reference)) = (ps.index(held_id), ps.index(ref_id)) else {
        let missing = if ps.index(held_id).is_none() {
            held_id
        } else {
            ref_id
        };
        return refuse(
            "unknown_object",
            format!("no object `{missing}` in the scene"),
            t0,
        );
    };
    // `--source net`: the relation network's maps in place of the geometric prior.
    let source: Box<dyn PlacementSource> = if net_source {
        Box::new(NetOrPrior::pr2())
    } else {
        Box::new(GeometricPrior::default())
    };
    let result = match place(
        &ps,
        held,
        rel,
        reference,
        source.as_ref(),
        &PlaceOptions::default(),
    ) {
        Ok(r) => r,
        Err(e) => {
            let status = match e {
                pickplace::place::PlaceError::NotAContainer { .. } => "not_a_container",
                pickplace::place::PlaceError::SelfReference(_) => "self_reference",
                _ => "invalid_request",
            };
            return refuse(status, e.to_string(), t0);
        }
    };
    let place_us = t0.elapsed().as_secs_f64() * 1e6;
    let solver = json!({"status": result.placements.first().map(|p| p.solver_status.clone()).unwrap_or_else(|| "NoFeasiblePose".into()),
                        "iterations": result.iterations, "solves": result.solves});
    let Some(best) = result.placements.first() else {
        let detail = match result.status {
            PlaceStatus::TooLarge => format!("`{held_id}` does not fit inside `{ref_id}`"),
            PlaceStatus::NoSupport => format!(
                "nothing stays on top of `{ref_id}`: its top is round, or open and narrower than `{held_id}` would need to span it"
            ),
            _ => format!(
                "no room to put `{held_id}` {} `{ref_id}` without collision or leaving the table",
                rel.name()
            ),
        };
        return json!({"ok": false, "status": result.status.as_str(), "detail": detail, "pose": null,
                      "probability": 0.0, "solver": solver, "place_us": place_us});
    };
    let pose = |p: &pickplace::place::Placement| {
        let q = p.pose().rotation;
        let c = p.body.centre;
        json!({"xyz": [c.x, c.y, c.z], "quat_xyzw": [q.i, q.j, q.k, q.w]})
    };
    let alternatives: Vec<Value> = result
        .placements
        .iter()
        .skip(1)
        .take(4)
        .map(|p| json!({"pose": pose(p), "probability": p.probability}))
        .collect();
    let r = &ps.objects[reference];
    json!({
        "ok": true,
        "status": "solved",
        "pose": pose(best),
        "yaw": best.body.yaw,
        "size": [best.body.size.x, best.body.size.y, best.body.size.z],
        "probability": best.probability,
        "clearance": best.clearance,
        "relation_holds": pickplace::place::relation_holds(rel, &r.body, &best.body, r.wall),
        "solver": solver,
        "place_us": place_us,
        "alternatives": alternatives,
    })
}
