//! The relation network's held-out figure (the language issue's "placement maps whose mode
//! satisfies the relation"): on generated scenes it never saw (seeds from 960000 by
//! default), for every relation with any valid placement, whether the map's best cell is a
//! valid placement of the held object by the contract's definition
//! ([`pickplace::place::placement_valid`]), for the network and, side by side, for the
//! geometric prior; and the time per map.
//!
//! `cargo run --release --example relnet_eval -- [SAMPLES] [--first SEED]`

#[path = "common/args.rs"]
mod args;

use std::time::Instant;

use nalgebra::Vector3;
use pickplace::place::net::{NetOrPrior, RelationNet};
use pickplace::place::{
    Body, GeometricPrior, PlaceScene, PlacementSource, Relation, placement_valid,
};
use pickplace::world::scenes::{as_large_held_box, random_scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const USAGE: &str = "usage: relnet_eval [N] [--first VALUE]

The relation network's held-out figure (the language issue's \"placement maps whose mode
satisfies the relation\"): on generated scenes it never saw (seeds from 960000 by
default), for every relation with any valid placement, whether the map's best cell is a
valid placement of the held object by the contract's definition
([`pickplace::place::placement_valid`]), for the network and, side by side, for the
geometric prior; and the time per map.";

fn main() {
    let args = args::Args::parse("relnet_eval", USAGE, &["--first"], &[], 1);
    let n: u64 = args.positional(0, "a count").unwrap_or(500);
    let first: u64 = args.parsed("--first", "a number").unwrap_or(960_000);
    let net = RelationNet::pr2();
    let prior = GeometricPrior::default();
    let names = Relation::ALL.map(|r| r.name());
    let both = NetOrPrior::pr2();
    let mut tally = [[0usize; 4]; 6]; // cases, net right, prior right, net or prior right
    let (mut t_net, mut maps) = (0.0, 0usize);
    for k in 0..n {
        let seed = first + k;
        let mut scene = random_scene(seed, 0.03);
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7e1);
        let held = rng.random_range(0..scene.objects.len());
        if rng.random_bool(0.3) {
            as_large_held_box(&mut scene.objects[held], &mut rng);
        }
        let ps = PlaceScene::from_scene(&scene);
        for (ri, rel) in Relation::ALL.iter().enumerate() {
            let refs: Vec<usize> = (0..ps.objects.len())
                .filter(|&i| {
                    i != held && (*rel != Relation::Inside || ps.objects[i].is_container())
                })
                .collect();
            if refs.is_empty() {
                continue;
            }
            let reference = refs[rng.random_range(0..refs.len())];
            let h = ps.objects[held].body;
            let z = match rel {
                Relation::OnTop => ps.objects[reference].body.top() + h.size.z / 2.0,
                Relation::Inside => ps.objects[reference].body.bottom() + 0.01 + h.size.z / 2.0,
                _ => ps.table_top + h.size.z / 2.0,
            };
            let base = Body {
                centre: Vector3::new(h.centre.x, h.centre.y, z),
                ..h
            };
            // Only requests with a valid placement somewhere (1 cm grid) count.
            let grid = pickplace::place::PlacementMap::over_table(&ps, 0.01);
            let at = |x: f64, y: f64| Body {
                centre: Vector3::new(x, y, z),
                ..base
            };
            let any = (0..grid.ny).any(|iy| {
                (0..grid.nx).any(|ix| {
                    let c = grid.centre(ix, iy);
                    placement_valid(&ps, held, *rel, reference, &at(c.x, c.y))
                })
            });
            if !any {
                continue;
            }
            tally[ri][0] += 1;
            let t = Instant::now();
            let m = net.map(&ps, &base, *rel, reference);
            t_net += t.elapsed().as_secs_f64();
            maps += 1;
            if let Some(c) = m.best()
                && placement_valid(&ps, held, *rel, reference, &at(c.x, c.y))
            {
                tally[ri][1] += 1;
            }
            let mb = both.map(&ps, &base, *rel, reference);
            if let Some(c) = mb.best()
                && placement_valid(&ps, held, *rel, reference, &at(c.x, c.y))
            {
                tally[ri][3] += 1;
            }
            let mp = prior.map(&ps, &base, *rel, reference);
            if let Some(c) = mp.best()
                && placement_valid(&ps, held, *rel, reference, &at(c.x, c.y))
            {
                tally[ri][2] += 1;
            }
        }
    }
    println!(
        "# Relation network: the map's mode a valid placement ({n} held-out scenes from seed {first})\n"
    );
    println!("| relation | requests | network | geometric prior | network, prior as fallback |");
    println!("|---|---|---|---|---|");
    let mut all = [0usize; 4];
    for (ri, name) in names.iter().enumerate() {
        let [c, a, b, d] = tally[ri];
        for k in 0..4 {
            all[k] += tally[ri][k];
        }
        let pct = |v: usize| 100.0 * v as f64 / c.max(1) as f64;
        println!(
            "| {name} | {c} | {:.1}% | {:.1}% | {:.1}% |",
            pct(a),
            pct(b),
            pct(d)
        );
    }
    let pct = |v: usize| 100.0 * v as f64 / all[0].max(1) as f64;
    println!(
        "| all | {} | {:.1}% | {:.1}% | {:.1}% |",
        all[0],
        pct(all[1]),
        pct(all[2]),
        pct(all[3])
    );
    println!(
        "\nnetwork map (input window, tract, resampling onto the table): {:.2} ms per map on one core",
        1e3 * t_net / maps.max(1) as f64
    );
}
