//! Physics evaluation (the world issue's figure): every category dropped onto the table
//! from 5 cm at a random yaw must settle within 2 s of simulated time and then move less
//! than 1 mm over one more second; generated scenes (objects inside containers included)
//! must stay where they stand. Prints the figures and the wall time per settle.
//!
//! `cargo run --release --example physics_eval -- [PER_CATEGORY] [--first SEED]`

#[path = "common/args.rs"]
mod args;

use std::time::Instant;

use pickplace::world::Category;
use pickplace::world::physics::{Physics, PhysicsOptions};
use pickplace::world::scenes::{reachable_scene, single_object_scene};

const USAGE: &str = "usage: physics_eval [N] [--first SEED]

Drops every category from 5 cm N times and reports how the objects settle.";

fn main() {
    let args = args::Args::parse("physics_eval", USAGE, &["--first"], &[], 1);
    let per: u64 = args.positional(0, "a count").unwrap_or(10);
    let first: u64 = args.parsed("--first", "a seed").unwrap_or(90_000);
    let opts = PhysicsOptions::default();
    let (mut n, mut ok, mut wall) = (0usize, 0usize, 0.0);
    let mut worst_time: f64 = 0.0;
    let mut worst_move: f64 = 0.0;
    println!("category  drops  settled<2s  moved<1mm  worst_settle_s  worst_move_mm");
    for c in Category::ALL {
        let (mut cn, mut cs, mut cm, mut ct, mut cw) = (0, 0, 0, 0.0f64, 0.0f64);
        for k in 0..per {
            let seed = first + k * 13 + c as u64 * 1000;
            let mut scene = single_object_scene(c, seed);
            scene.objects[0].xyz[2] += 0.05;
            let t = Instant::now();
            let mut p = Physics::new(&scene, &opts).expect("physics");
            let s = p.settle();
            wall += t.elapsed().as_secs_f64();
            let before = p.pose(0);
            for _ in 0..(1.0 / opts.dt).round() as usize {
                p.step();
            }
            let after = p.pose(0);
            let moved = (after.translation.vector - before.translation.vector).norm()
                + (after.rotation.angle_to(&before.rotation)) * 0.5 * scene.objects[0].size[0];
            let good_t = s.settled && s.time <= 2.0;
            let good_m = moved < 0.001;
            cn += 1;
            cs += good_t as usize;
            cm += good_m as usize;
            ct = ct.max(s.time);
            cw = cw.max(moved);
            if !(good_t && good_m) {
                println!(
                    "  {} seed {seed}: settled {} in {:.2} s, then moved {:.2} mm, tilt {:.1} deg",
                    c.name(),
                    s.settled,
                    s.time,
                    moved * 1e3,
                    p.tilt(0).to_degrees()
                );
            }
        }
        n += cn;
        ok += cs.min(cm);
        worst_time = worst_time.max(ct);
        worst_move = worst_move.max(cw);
        println!(
            "{:<9} {:>5}  {:>9.1}%  {:>8.1}%  {:>14.2}  {:>13.3}",
            c.name(),
            cn,
            100.0 * cs as f64 / cn as f64,
            100.0 * cm as f64 / cn as f64,
            ct,
            cw * 1e3
        );
    }
    println!(
        "all drops: {n}, both figures met {:.1}%, worst settle {:.2} s, worst move {:.3} mm, {:.1} ms wall per drop (settle only)",
        100.0 * ok as f64 / n as f64,
        worst_time,
        worst_move * 1e3,
        1e3 * wall / n as f64
    );
    // Scenes as generated: everything at rest already must stay put.
    let (mut sn, mut still, mut sw) = (0, 0, 0.0);
    let mut worst: f64 = 0.0;
    for k in 0..per * 3 {
        let scene = reachable_scene(first + 500 + k, 0.04);
        let t = Instant::now();
        let mut p = Physics::new(&scene, &opts).expect("physics");
        let s = p.settle();
        sw += t.elapsed().as_secs_f64();
        let mut after = scene.clone();
        p.apply(&mut after);
        let moved = scene
            .objects
            .iter()
            .zip(&after.objects)
            .map(|(a, b)| {
                (0..3)
                    .map(|j| (a.xyz[j] - b.xyz[j]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max);
        sn += 1;
        worst = worst.max(moved);
        still += (s.settled && moved < 0.003) as usize;
        if !(s.settled && moved < 0.003) {
            let worst_obj = scene
                .objects
                .iter()
                .zip(&after.objects)
                .max_by(|(a, b), (c, d)| {
                    let m = |a: &pickplace::world::SceneObject,
                             b: &pickplace::world::SceneObject| {
                        (0..3).map(|j| (a.xyz[j] - b.xyz[j]).powi(2)).sum::<f64>()
                    };
                    m(a, b).total_cmp(&m(c, d))
                })
                .map(|(a, _)| a.category.name())
                .unwrap_or("");
            println!(
                "  scene {}: settled {} in {:.2} s, an object ({worst_obj}) moved {:.1} mm",
                first + 500 + k,
                s.settled,
                s.time,
                moved * 1e3
            );
        }
    }
    println!(
        "generated scenes: {sn}, at rest within 3 mm {:.1}%, worst {:.1} mm, {:.1} ms wall per scene",
        100.0 * still as f64 / sn as f64,
        worst * 1e3,
        1e3 * sw / sn as f64
    );
}
