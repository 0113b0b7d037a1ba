//! Why the checker confirms its hits by parry's distance query, not its intersection test:
//! random pairs of boxes and cylinders (1 to 10 cm half sizes, within 20 cm of each other,
//! random orientations), each judged by `parry3d::query::intersection_test` and by
//! `parry3d::query::distance`, with every disagreement printed beside a brute-force check
//! (the least distance to the other shape over a 41^3 grid of the first's inside: an upper
//! bound on their gap, coarse to a few millimetres).
//!
//! `cargo run --release --example parry_near_contact -- [PAIRS] [SEED]`

use parry3d::math::{Pose, Vector};
use parry3d::shape::SharedShape;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The least distance from a grid point inside `a` to `b` (0 when one lies inside `b`).
fn sampled_gap(pa: &Pose, a: &SharedShape, pb: &Pose, b: &SharedShape) -> f32 {
    let bb = a.compute_aabb(pa);
    let n = 40;
    let mut best = f32::INFINITY;
    for i in 0..=n {
        for j in 0..=n {
            for k in 0..=n {
                let t = Vector::new(i as f32, j as f32, k as f32) / n as f32;
                let p = bb.mins + (bb.maxs - bb.mins) * t;
                if a.contains_point(pa, p) {
                    best = best.min(b.distance_to_point(pb, p, true));
                }
            }
        }
    }
    best
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let pairs: usize = args.first().and_then(|s| s.parse().ok()).unwrap_or(200_000);
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for (name, cyl_a, cyl_b) in [
        ("box-box", false, false),
        ("box-cylinder", false, true),
        ("cylinder-cylinder", true, true),
    ] {
        let (mut said_touching, mut said_apart) = (0, 0);
        for _ in 0..pairs {
            let mut shape = |cylinder: bool| {
                if cylinder {
                    SharedShape::cylinder(rng.random_range(0.01..0.1), rng.random_range(0.01..0.1))
                } else {
                    SharedShape::cuboid(
                        rng.random_range(0.01..0.1),
                        rng.random_range(0.01..0.1),
                        rng.random_range(0.01..0.1),
                    )
                }
            };
            let (a, b) = (shape(cyl_a), shape(cyl_b));
            let mut pose = || {
                let mut v = || rng.random_range(-1.0f32..1.0);
                let axis = Vector::new(v(), v(), v());
                let at = Vector::new(v(), v(), v()) * 0.2;
                Pose::new(at, axis * rng.random_range(0.0..3.0))
            };
            let (pa, pb) = (pose(), pose());
            let Ok(test) = parry3d::query::intersection_test(&pa, a.as_ref(), &pb, b.as_ref())
            else {
                continue;
            };
            let Ok(d) = parry3d::query::distance(&pa, a.as_ref(), &pb, b.as_ref()) else {
                continue;
            };
            let (it, dist) = (test.intersecting, d.distance);
            if (it && dist > 1e-4) || (!it && dist <= 0.0) {
                let gap = sampled_gap(&pa, &a, &pb, &b).min(sampled_gap(&pb, &b, &pa, &a));
                println!(
                    "  {name}: intersection test {it}, distance {dist:.5} m, sampled gap {gap:.5} m"
                );
                if it {
                    said_touching += 1;
                } else {
                    said_apart += 1;
                }
            }
        }
        println!(
            "{name}: {pairs} pairs; intersecting by the test but over 0.1 mm apart by the \
             distance: {said_touching}; apart by the test but touching by the distance: \
             {said_apart}"
        );
    }
}
