//! Object models: a triangle mesh for every contract category, in the object frame (centre
//! of the bounding box at the origin, z up), fitted exactly to the requested `size`.
//! Containers, mugs and cups are open shells with real walls, so things fit inside them.

use nalgebra::{Point3, Vector3};

use crate::collision::TriMesh;

use super::Category;

/// Wall thickness of hollow models before scaling to size (m, for a 0.1 m object).
const WALL: f64 = 0.006;

fn push_quad(m: &mut TriMesh, a: u32, b: u32, c: u32, d: u32) {
    m.triangles.push([a, b, c]);
    m.triangles.push([a, c, d]);
}

/// Surface of revolution about z of a profile of (radius, z) points; a radius of 0 closes
/// the surface at that point. Normals face away from the axis when the profile runs upwards.
fn revolve(profile: &[(f64, f64)], segments: usize) -> TriMesh {
    let mut m = TriMesh::default();
    let mut rings: Vec<Vec<u32>> = Vec::new();
    for &(r, z) in profile {
        if r <= 1e-12 {
            m.vertices.push(Point3::new(0.0, 0.0, z));
            rings.push(vec![(m.vertices.len() - 1) as u32]);
        } else {
            let start = m.vertices.len() as u32;
            for k in 0..segments {
                let a = std::f64::consts::TAU * k as f64 / segments as f64;
                m.vertices.push(Point3::new(r * a.cos(), r * a.sin(), z));
            }
            rings.push((start..start + segments as u32).collect());
        }
    }
    for w in rings.windows(2) {
        let (lo, hi) = (&w[0], &w[1]);
        for k in 0..segments {
            let k1 = (k + 1) % segments;
            match (lo.len(), hi.len()) {
                (1, 1) => {}
                (1, _) => m.triangles.push([lo[0], hi[k], hi[k1]]),
                (_, 1) => m.triangles.push([lo[k], lo[k1], hi[0]]),
                _ => push_quad(&mut m, lo[k], lo[k1], hi[k1], hi[k]),
            }
        }
    }
    m
}

fn cuboid(centre: Vector3<f64>, half: Vector3<f64>) -> TriMesh {
    let mut m = TriMesh::default();
    for i in 0..8 {
        let s = Vector3::new(
            if i & 1 == 0 { -1.0 } else { 1.0 },
            if i & 2 == 0 { -1.0 } else { 1.0 },
            if i & 4 == 0 { -1.0 } else { 1.0 },
        );
        m.vertices
            .push(Point3::from(centre + half.component_mul(&s)));
    }
    for f in [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ] {
        push_quad(&mut m, f[0], f[1], f[2], f[3]);
    }
    m
}

fn merge(parts: Vec<TriMesh>) -> TriMesh {
    let mut m = TriMesh::default();
    for p in parts {
        let off = m.vertices.len() as u32;
        m.vertices.extend(p.vertices);
        m.triangles
            .extend(p.triangles.into_iter().map(|t| t.map(|i| i + off)));
    }
    m
}

/// A tube of radius `r(s)` swept along a path (closed at both ends).
fn sweep(path: &[Point3<f64>], radius: impl Fn(f64) -> f64, segments: usize) -> TriMesh {
    let mut m = TriMesh::default();
    let n = path.len();
    for (i, p) in path.iter().enumerate() {
        let t = if i + 1 < n {
            path[i + 1] - p
        } else {
            p - path[i - 1]
        }
        .normalize();
        let up = if t.z.abs() < 0.9 {
            Vector3::z()
        } else {
            Vector3::x()
        };
        let u = t.cross(&up).normalize();
        let v = t.cross(&u);
        let r = radius(i as f64 / (n - 1) as f64);
        for k in 0..segments {
            let a = std::f64::consts::TAU * k as f64 / segments as f64;
            m.vertices.push(p + (u * a.cos() + v * a.sin()) * r);
        }
    }
    for i in 0..n - 1 {
        for k in 0..segments {
            let k1 = (k + 1) % segments;
            let (a, b) = ((i * segments + k) as u32, (i * segments + k1) as u32);
            let (c, d) = (
                ((i + 1) * segments + k1) as u32,
                ((i + 1) * segments + k) as u32,
            );
            push_quad(&mut m, a, b, c, d);
        }
    }
    for (ring, centre) in [(0usize, path[0]), (n - 1, path[n - 1])] {
        m.vertices.push(centre);
        let c = (m.vertices.len() - 1) as u32;
        for k in 0..segments {
            let k1 = (k + 1) % segments;
            m.triangles.push([
                c,
                (ring * segments + k1) as u32,
                (ring * segments + k) as u32,
            ]);
        }
    }
    m
}

/// The model of `category` fitted to `size` (full extents of the bounding box, m).
///
/// # Examples
/// ```
/// use pickplace::world::{Category, models::object_mesh};
/// let mug = object_mesh(Category::Mug, [0.08, 0.08, 0.10]);
/// let (lo, hi) = mug.vertices.iter().fold(([f64::MAX; 3], [f64::MIN; 3]), |(lo, hi), p| {
///     ([lo[0].min(p.x), lo[1].min(p.y), lo[2].min(p.z)], [hi[0].max(p.x), hi[1].max(p.y), hi[2].max(p.z)])
/// });
/// assert!((hi[2] - lo[2] - 0.10).abs() < 1e-9);
/// ```
pub fn object_mesh(category: Category, size: [f64; 3]) -> TriMesh {
    let seg = 32;
    // Nominal models about 0.1 m tall and 0.1 m across, then fitted to the size.
    let w = WALL;
    let m = match category {
        Category::Block => cuboid(Vector3::zeros(), Vector3::repeat(0.05)),
        Category::Ball => {
            let prof: Vec<(f64, f64)> = (0..=16)
                .map(|i| {
                    let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / 16.0;
                    (0.05 * a.cos(), 0.05 * a.sin())
                })
                .collect();
            revolve(&prof, seg)
        }
        Category::Can => revolve(&[(0.0, 0.0), (0.05, 0.0), (0.05, 0.1), (0.0, 0.1)], seg),
        Category::Plate => revolve(
            &[
                (0.0, 0.0),
                (0.4, 0.0),
                (0.5, 0.08),
                (0.5, 0.1),
                (0.45, 0.1),
                (0.38, 0.03),
                (0.0, 0.03),
            ],
            seg,
        ),
        Category::Bottle => revolve(
            &[
                (0.0, 0.0),
                (0.05, 0.0),
                (0.05, 0.6),
                (0.035, 0.72),
                (0.017, 0.8),
                (0.017, 1.0),
                (0.0, 1.0),
            ],
            seg,
        ),
        Category::Cup => revolve(
            &[
                (0.0, 0.0),
                (0.035, 0.0),
                (0.05, 0.1),
                (0.05 - w, 0.1),
                (0.035 - w, w),
                (0.0, w),
            ],
            seg,
        ),
        Category::Bowl => {
            // Hemispherical shell: outer surface up to the rim, inner surface back down.
            let mut prof = vec![(0.0, 0.0)];
            for i in 1..=12 {
                let a = std::f64::consts::FRAC_PI_2 * i as f64 / 12.0;
                prof.push((0.05 * a.sin(), 0.05 - 0.05 * a.cos()));
            }
            for i in (0..=12).rev() {
                let a = std::f64::consts::FRAC_PI_2 * i as f64 / 12.0;
                prof.push(((0.05 - w) * a.sin(), 0.05 - (0.05 - w) * a.cos()));
            }
            revolve(&prof, seg)
        }
        Category::Mug => {
            let body = revolve(
                &[
                    (0.0, 0.0),
                    (0.04, 0.0),
                    (0.04, 0.1),
                    (0.04 - w, 0.1),
                    (0.04 - w, w),
                    (0.0, w),
                ],
                seg,
            );
            // Handle: a half ring on +x.
            let path: Vec<Point3<f64>> = (0..=16)
                .map(|i| {
                    let a = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / 16.0;
                    Point3::new(0.038 + 0.022 * a.cos(), 0.0, 0.05 + 0.03 * a.sin())
                })
                .collect();
            merge(vec![body, sweep(&path, |_| 0.007, 12)])
        }
        Category::Box => {
            let h = 0.05;
            merge(vec![
                cuboid(
                    Vector3::new(0.0, 0.0, -h + w / 2.0),
                    Vector3::new(h, h, w / 2.0),
                ),
                cuboid(
                    Vector3::new(h - w / 2.0, 0.0, 0.0),
                    Vector3::new(w / 2.0, h, h),
                ),
                cuboid(
                    Vector3::new(-h + w / 2.0, 0.0, 0.0),
                    Vector3::new(w / 2.0, h, h),
                ),
                cuboid(
                    Vector3::new(0.0, h - w / 2.0, 0.0),
                    Vector3::new(h - w, w / 2.0, h),
                ),
                cuboid(
                    Vector3::new(0.0, -h + w / 2.0, 0.0),
                    Vector3::new(h - w, w / 2.0, h),
                ),
            ])
        }
        Category::Banana => {
            // A tapered body along a circular arc in the xy plane.
            let path: Vec<Point3<f64>> = (0..=24)
                .map(|i| {
                    let a = -0.6 + 1.2 * i as f64 / 24.0;
                    Point3::new(0.5 * a.sin(), 0.5 * (1.0 - a.cos()), 0.0)
                })
                .collect();
            sweep(
                &path,
                |s| 0.02 + 0.05 * (std::f64::consts::PI * s).sin(),
                16,
            )
        }
    };
    fit_to_size(m, size)
}

/// Translates and scales a mesh so that its bounding box is centred at the origin with
/// extents `size`.
fn fit_to_size(mut m: TriMesh, size: [f64; 3]) -> TriMesh {
    let (lo, hi) = m.vertices.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
    );
    let centre = (lo + hi) * 0.5;
    let ext = hi - lo;
    let scale = Vector3::new(size[0] / ext.x, size[1] / ext.y, size[2] / ext.z);
    for p in &mut m.vertices {
        p.coords = (p.coords - centre).component_mul(&scale);
    }
    m
}
