//! Convex hulls of point sets in `f64`, incremental (Clarkson–Shor style, without conflict
//! lists: the pieces hulled here have at most a few thousand points).
//!
//! Written here rather than taken from parry: parry 0.31's `f32` quickhull can return hulls
//! that leave input points outside by centimetres on nearly coplanar input (the collision
//! meshes' groups with their thickened copies are exactly that), and a collision hull that
//! misses part of the mesh misses collisions. Every point here ends inside the hull or
//! within about 10 nm of it (a micrometre for the rare input that has to be put in general
//! position first); `tests` check it on such input.

use std::collections::HashMap;

use nalgebra::{Point3, Vector3};

/// The hull of `points`: its vertices and outward-wound triangles indexing them, a closed
/// surface (every edge in two faces). `None` when the points span no volume (fewer than
/// four, or all within about `1e-9` times their extent of a plane).
///
/// # Examples
/// ```
/// use pickplace::nalgebra::Point3;
/// let mut pts: Vec<Point3<f64>> = (0..8)
///     .map(|i| Point3::new((i & 1) as f64, ((i >> 1) & 1) as f64, (i >> 2) as f64))
///     .collect();
/// pts.push(Point3::new(0.5, 0.5, 0.5));
/// let (v, f) = pickplace::collision::convex_hull(&pts).unwrap();
/// assert_eq!((v.len(), f.len()), (8, 12));
/// assert!(pickplace::collision::convex_hull(&pts[..3]).is_none());
/// ```
pub fn convex_hull(points: &[Point3<f64>]) -> Option<(Vec<Point3<f64>>, Vec<[u32; 3]>)> {
    let hull = hull_once(points)?;
    if closed(&hull) {
        return Some(hull);
    }
    // Nearly coplanar input can make the faces a point sees a set that is no disc (a face
    // within rounding of the point's plane counted on one side, its neighbours on the
    // other), which leaves an edge in three faces: a surface no solid bounds. Moving every
    // point outward from the centre by a few parts in 10^9 of the set's size, along a
    // deterministic pseudo-random direction mix, puts the input in general position; the
    // hull then holds every input point within that distance.
    let c = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / points.len() as f64;
    let scale = points
        .iter()
        .map(|p| (p.coords - c).norm())
        .fold(0.0, f64::max);
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        // splitmix64: a fixed sequence, so the same input gives the same hull.
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for amplitude in [1e-8, 1e-7, 1e-6] {
        let a = amplitude * scale;
        let moved: Vec<Point3<f64>> = points
            .iter()
            .map(|p| {
                let d = p.coords - c;
                let out = d * (2.0 * a / d.norm().max(1e-300));
                Point3::from(p.coords + out + Vector3::new(next(), next(), next()) * a)
            })
            .collect();
        if let Some(h) = hull_once(&moved)
            && closed(&h)
        {
            return Some(h);
        }
    }
    None
}

/// Whether outward-wound triangles bound a solid: every directed edge once, its reverse
/// once, and Euler's `F = 2V - 4`.
fn closed((v, f): &(Vec<Point3<f64>>, Vec<[u32; 3]>)) -> bool {
    let mut edges = std::collections::HashSet::with_capacity(f.len() * 3);
    for t in f {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return false;
        }
        for k in 0..3 {
            if !edges.insert((t[k], t[(k + 1) % 3])) {
                return false;
            }
        }
    }
    f.len() + 4 == 2 * v.len() && edges.iter().all(|&(a, b)| edges.contains(&(b, a)))
}

fn hull_once(points: &[Point3<f64>]) -> Option<(Vec<Point3<f64>>, Vec<[u32; 3]>)> {
    if points.len() < 4
        || points
            .iter()
            .any(|p| !p.coords.iter().all(|v| v.is_finite()))
    {
        return None;
    }
    let (lo, hi) = points.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
    );
    let scale = (hi - lo).norm();
    if scale.is_nan() || scale <= 0.0 {
        return None;
    }
    let eps = 1e-9 * scale;
    // An initial tetrahedron from extreme points.
    let a = (0..points.len()).min_by(|&i, &j| points[i].x.total_cmp(&points[j].x))?;
    let b = (0..points.len()).max_by(|&i, &j| {
        (points[i] - points[a])
            .norm_squared()
            .total_cmp(&(points[j] - points[a]).norm_squared())
    })?;
    let ab = points[b] - points[a];
    if ab.norm() <= eps {
        return None;
    }
    let c = (0..points.len()).max_by(|&i, &j| {
        ab.cross(&(points[i] - points[a]))
            .norm_squared()
            .total_cmp(&ab.cross(&(points[j] - points[a])).norm_squared())
    })?;
    let n = ab.cross(&(points[c] - points[a]));
    if n.norm() <= eps * ab.norm() {
        return None;
    }
    let d = (0..points.len()).max_by(|&i, &j| {
        n.dot(&(points[i] - points[a]))
            .abs()
            .total_cmp(&n.dot(&(points[j] - points[a])).abs())
    })?;
    if n.dot(&(points[d] - points[a])).abs() <= eps * n.norm() {
        return None;
    }
    let inner = Point3::from(
        (points[a].coords + points[b].coords + points[c].coords + points[d].coords) / 4.0,
    );
    let mut faces: Vec<[usize; 3]> = Vec::new();
    let mut alive: Vec<bool> = Vec::new();
    let mut normals: Vec<(Vector3<f64>, f64)> = Vec::new();
    let plane = |f: &[usize; 3]| -> (Vector3<f64>, f64) {
        let n = (points[f[1]] - points[f[0]]).cross(&(points[f[2]] - points[f[0]]));
        let len = n.norm();
        let n = if len > 0.0 { n / len } else { n };
        (n, n.dot(&points[f[0]].coords))
    };
    for mut f in [[a, b, c], [a, b, d], [a, c, d], [b, c, d]] {
        // Outward: the interior point is behind.
        let (n, o) = plane(&f);
        if n.dot(&inner.coords) - o > 0.0 {
            f.swap(1, 2);
        }
        normals.push(plane(&f));
        faces.push(f);
        alive.push(true);
    }
    // Farthest points first: fewer faces made and removed.
    let mut order: Vec<usize> = (0..points.len())
        .filter(|i| ![a, b, c, d].contains(i))
        .collect();
    order.sort_by(|&i, &j| {
        (points[j] - inner)
            .norm_squared()
            .total_cmp(&(points[i] - inner).norm_squared())
    });
    let mut edge_count: HashMap<(usize, usize), usize> = HashMap::new();
    for &p in &order {
        let pt = points[p].coords;
        let visible: Vec<usize> = (0..faces.len())
            .filter(|&k| alive[k] && normals[k].0.dot(&pt) - normals[k].1 > eps)
            .collect();
        if visible.is_empty() {
            continue;
        }
        edge_count.clear();
        for &k in &visible {
            let f = faces[k];
            for e in 0..3 {
                *edge_count.entry((f[e], f[(e + 1) % 3])).or_default() += 1;
            }
        }
        // Sorted: the same input gives the same faces in the same order in every process.
        let mut horizon: Vec<(usize, usize)> = edge_count
            .keys()
            .filter(|&&(u, v)| !edge_count.contains_key(&(v, u)))
            .copied()
            .collect();
        horizon.sort_unstable();
        for &k in &visible {
            alive[k] = false;
        }
        for (u, v) in horizon {
            // (u, v) ran outward-wound on a visible face: (u, v, p) keeps that winding.
            let f = [u, v, p];
            normals.push(plane(&f));
            faces.push(f);
            alive.push(true);
        }
    }
    // Compact: hull vertices only, renumbered.
    let mut index: HashMap<usize, u32> = HashMap::new();
    let mut verts = Vec::new();
    let mut tris = Vec::new();
    for (k, f) in faces.iter().enumerate() {
        if !alive[k] {
            continue;
        }
        let mut t = [0u32; 3];
        for (slot, &i) in t.iter_mut().zip(f) {
            *slot = *index.entry(i).or_insert_with(|| {
                verts.push(points[i]);
                (verts.len() - 1) as u32
            });
        }
        tris.push(t);
    }
    (tris.len() >= 4).then_some((verts, tris))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// How far the farthest point lies in front of any face (m).
    fn worst_outside(points: &[Point3<f64>], v: &[Point3<f64>], f: &[[u32; 3]]) -> f64 {
        f.iter()
            .flat_map(|t| {
                let [a, b, c] = t.map(|i| v[i as usize]);
                let n = (b - a).cross(&(c - a)).normalize();
                points.iter().map(move |p| n.dot(&(p - a)))
            })
            .fold(f64::MIN, f64::max)
    }

    #[test]
    fn nearly_coplanar_thickened_patches_stay_inside_their_hull() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            // A curved patch with a copy half a millimetre behind it, as decompose makes.
            let mut pts = Vec::new();
            for _ in 0..rng.random_range(6..120) {
                let (u, w) = (rng.random_range(-0.05..0.05), rng.random_range(-0.05..0.05));
                let z = 0.02 * (u * u + w * w) + rng.random_range(-1e-7..1e-7);
                pts.push(Point3::new(u, w, z));
                pts.push(Point3::new(u, w, z - 0.0005));
            }
            let (v, f) = convex_hull(&pts).unwrap();
            let w = worst_outside(&pts, &v, &f);
            assert!(w <= 1e-8, "a point {w} m outside");
            // Closed: every edge in two faces, once each way.
            let mut e = std::collections::HashSet::new();
            for t in &f {
                for k in 0..3 {
                    assert!(e.insert((t[k], t[(k + 1) % 3])));
                }
            }
            assert!(e.iter().all(|&(a, b)| e.contains(&(b, a))));
        }
    }

    #[test]
    fn flat_and_tiny_inputs_have_no_hull() {
        let flat: Vec<Point3<f64>> = (0..10)
            .map(|i| Point3::new(i as f64, (i * i) as f64, 0.0))
            .collect();
        assert!(convex_hull(&flat).is_none());
        assert!(convex_hull(&[Point3::origin(); 5]).is_none());
    }
}
