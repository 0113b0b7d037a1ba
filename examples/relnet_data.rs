//! Writes the relation network's training data (`training/train_relnet.py` reads it):
//! generated scenes, a held object (a large box in 30% of samples, as in `place_eval`, 10%
//! when the reference is a container), a reference (a container in 60% of the scenes that
//! have one), the network's input window ([`relnet_input`]) and the six target maps
//! ([`relnet_labels`]).
//!
//! `cargo run --release --example relnet_data -- N --first SEED --out DIR`
//!
//! Files in DIR (little-endian): `planes.u8` (N x 3 x GRID x GRID: other objects, the
//! reference, the table), `height.f32` (N x GRID x GRID), `scalars.f32` (N x 3: the held
//! object's x and y extents and the container flag, as the input's constant planes carry
//! them), `labels.u8` (N x 6 x GRID x GRID), and `full_inputs.f32` (the first 8 samples'
//! whole inputs, to check the reader's reconstruction against).

#[path = "common/args.rs"]
mod args;

use pickplace::place::PlaceScene;
use pickplace::place::net::{CHANNELS, GRID, relnet_input, relnet_labels};
use pickplace::world::scenes::{as_large_held_box, random_scene};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

const USAGE: &str = "usage: relnet_data [N] [--first VALUE] [--out VALUE]

Writes the relation network's training data (`training/train_relnet.py` reads it):
generated scenes, a held object (a large box in 30% of samples, as in `place_eval`, 10%
when the reference is a container), a reference (a container in 60% of the scenes that
have one), the network's input window ([`relnet_input`]) and the six target maps
([`relnet_labels`]).";

fn main() {
    let args = args::Args::parse("relnet_data", USAGE, &["--first", "--out"], &[], 1);
    let flag = |n: &str| args.value(n);
    let n: u64 = args.positional(0, "a count").unwrap_or(4000);
    let first: u64 = args.parsed("--first", "a number").unwrap_or(0);
    let out = flag("--out").unwrap_or_else(|| "/tmp/relnet_data".into());
    std::fs::create_dir_all(&out).expect("output folder");
    let g2 = GRID * GRID;
    let samples: Vec<(Vec<f32>, Vec<u8>)> = (0..n)
        .into_par_iter()
        .map(|k| {
            let seed = first + k;
            let mut scene = random_scene(seed, 0.03);
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7e1);
            let held = rng.random_range(0..scene.objects.len());
            // Containers are references more often (then the held object is seldom a large
            // box), so that `inside` is learnt too.
            let others: Vec<usize> = (0..scene.objects.len()).filter(|&i| i != held).collect();
            let containers: Vec<usize> = others
                .iter()
                .copied()
                .filter(|&i| scene.objects[i].category.is_container())
                .collect();
            let reference = if !containers.is_empty() && rng.random_bool(0.6) {
                containers[rng.random_range(0..containers.len())]
            } else {
                others[rng.random_range(0..others.len())]
            };
            let large_share = if scene.objects[reference].category.is_container() {
                0.1
            } else {
                0.3
            };
            if rng.random_bool(large_share) {
                as_large_held_box(&mut scene.objects[held], &mut rng);
            }
            let ps = PlaceScene::from_scene(&scene);
            let x = relnet_input(&ps, &ps.objects[held].body, reference);
            let y = relnet_labels(&ps, held, reference);
            (x, y)
        })
        .collect();
    let mut planes = Vec::with_capacity(samples.len() * 3 * g2);
    let mut height = Vec::with_capacity(samples.len() * g2 * 4);
    let mut scalars = Vec::new();
    let mut labels = Vec::with_capacity(samples.len() * 6 * g2);
    let mut full = Vec::new();
    for (k, (x, y)) in samples.iter().enumerate() {
        for c in [0usize, 2, 3] {
            planes.extend(x[c * g2..(c + 1) * g2].iter().map(|v| *v as u8));
        }
        height.extend(x[g2..2 * g2].iter().flat_map(|v| v.to_le_bytes()));
        for c in [4usize, 5, 6] {
            scalars.extend(x[c * g2].to_le_bytes());
        }
        labels.extend_from_slice(y);
        if k < 8 {
            full.extend(x.iter().flat_map(|v| v.to_le_bytes()));
        }
    }
    let w = |name: &str, bytes: &[u8]| {
        std::fs::write(format!("{out}/{name}"), bytes).expect("write");
    };
    w("planes.u8", &planes);
    w("height.f32", &height);
    w("scalars.f32", &scalars);
    w("labels.u8", &labels);
    w("full_inputs.f32", &full);
    let positive: usize = labels.iter().map(|&v| v as usize).sum();
    println!(
        "{} samples ({} channels, {GRID}x{GRID}) from seed {first} in {out}; {:.1}% positive cells",
        samples.len(),
        CHANNELS,
        100.0 * positive as f64 / labels.len() as f64
    );
}
