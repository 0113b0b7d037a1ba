//! Path simplification: greedy vertex reduction, then seeded random shortcutting between
//! points anywhere on the path, then removal of vertices that became redundant.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::MotionValidator;

fn lerp(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + (y - x) * t).collect()
}

/// Euclidean joint-space length of a piecewise-linear path (rad).
///
/// # Examples
/// ```
/// assert_eq!(pickplace::plan::path_length(&[vec![0.0, 0.0], vec![3.0, 4.0]]), 5.0);
/// ```
pub fn path_length(path: &[Vec<f64>]) -> f64 {
    path.windows(2)
        .map(|w| {
            w[0].iter()
                .zip(&w[1])
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt()
        })
        .sum()
}

fn reduce_vertices(v: &MotionValidator, path: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut out = vec![path[0].clone()];
    let mut i = 0;
    while i < path.len() - 1 {
        let mut j = path.len() - 1;
        while j > i + 1 && !v.edge_valid(&path[i], &path[j]) {
            j -= 1;
        }
        out.push(path[j].clone());
        i = j;
    }
    out
}

/// Shorter path with the same endpoints, every edge valid under `validator`.
pub fn simplify(
    validator: &MotionValidator,
    path: &[Vec<f64>],
    attempts: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    if path.len() < 3 {
        return path.to_vec();
    }
    let mut p = reduce_vertices(validator, path);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let mut changed = false;
    for _ in 0..attempts {
        if p.len() < 3 {
            break;
        }
        // Two points on different segments.
        let n = p.len() - 1;
        let i = rng.random_range(0..n);
        let j = rng.random_range(0..n);
        if i == j {
            continue;
        }
        let (i, j) = (i.min(j), i.max(j));
        let (ti, tj) = (rng.random::<f64>(), rng.random::<f64>());
        let a = lerp(&p[i], &p[i + 1], ti);
        let b = lerp(&p[j], &p[j + 1], tj);
        let old = path_length(
            &[a.clone()]
                .iter()
                .cloned()
                .chain(p[i + 1..=j].iter().cloned())
                .chain([b.clone()])
                .collect::<Vec<_>>(),
        );
        let new_len = path_length(&[a.clone(), b.clone()]);
        if new_len >= old - 1e-9 {
            continue;
        }
        // `a` lies on a valid edge, which leaves it free at the edge's margin but not
        // necessarily at the state margin that `edge_valid` assumes of its start.
        if validator.state_valid(&a) && validator.edge_valid(&a, &b) {
            let mut q = p[..=i].to_vec();
            if ti > 1e-9 {
                q.push(a);
            }
            if tj < 1.0 - 1e-9 {
                q.push(b);
            }
            q.extend_from_slice(&p[j + 1..]);
            p = q;
            changed = true;
        }
    }
    // A second vertex pass only pays when shortcuts added vertices.
    if changed {
        reduce_vertices(validator, &p)
    } else {
        p
    }
}
