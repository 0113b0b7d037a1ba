//! Convex pieces of a collision mesh that stay within a stated distance of it.
//!
//! A link's collision mesh is turned into convex pieces for the exact narrow phase: the
//! mesh's convex hull where that is within [`DecomposeOptions::tolerance`] of the mesh, else
//! the hulls of groups of its triangles found by recursive median splits (along the
//! principal axis that gives the smaller total hull volume), followed by a merge pass over
//! pieces that share an edge.
//!
//! Two properties hold by construction and are checked by the tests:
//! - **Covering**: every triangle of the mesh lies inside the hull of its group, so every
//!   point of the mesh's surface is inside some piece (nothing the mesh touches is missed).
//! - **Tight**: every sampled point of every piece's surface is within `tolerance` of the
//!   mesh's surface, or inside the mesh when the mesh is closed and consistently oriented
//!   (so a piece adds at most about `tolerance` beyond the real geometry).
//!
//! Each group's hull also holds its triangles' vertices moved `thickness` against their
//! triangle's normal, so flat patches still make solid pieces.

use std::collections::HashMap;

use nalgebra::{Matrix3, Point3, Vector3};
use parry3d::math::Vector;
use parry3d::query::PointQuery;
use parry3d::shape::{TriMesh as ParryMesh, TriMeshFlags};

use super::CollisionError;
use super::stl::TriMesh;

/// Options of [`decompose`]. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct DecomposeOptions {
    /// Largest distance of a piece's surface from the mesh, metres [0.001].
    pub tolerance: f64,
    /// Spacing of the samples on a piece's surface at which the tolerance is tested,
    /// metres [0.0015].
    pub spacing: f64,
    /// How far each group's vertices are also moved against their triangle's normal,
    /// metres [0.0005] (less than `tolerance`).
    pub thickness: f64,
    /// Largest number of triangles a mesh may have [200000].
    pub max_triangles: usize,
}

impl Default for DecomposeOptions {
    fn default() -> Self {
        DecomposeOptions {
            tolerance: 0.001,
            spacing: 0.0015,
            thickness: 0.0005,
            max_triangles: 200_000,
        }
    }
}

/// The result of [`decompose`].
#[derive(Debug, Clone, PartialEq)]
pub struct Decomposition {
    /// Each piece as the vertices of its convex hull (mesh frame, metres).
    pub pieces: Vec<Vec<Point3<f64>>>,
    /// The largest sampled distance of any piece's surface from the mesh (0 inside a closed
    /// mesh), metres.
    pub max_deviation: f64,
    /// Whether the mesh was closed and consistently oriented (inside points count as on it).
    pub closed: bool,
    /// Whether the single convex hull was enough.
    pub hull_only: bool,
}

struct Ctx<'a> {
    mesh: &'a TriMesh,
    query: ParryMesh,
    closed: bool,
    /// Consistently wound but with holes: inside is where the winding number is over 1/2.
    wound: bool,
    normals: Vec<Vector3<f64>>,
    centroids: Vec<Point3<f64>>,
    opts: &'a DecomposeOptions,
}

fn to_v(p: &Point3<f64>) -> Vector {
    Vector::new(p.x as f32, p.y as f32, p.z as f32)
}

fn from_v(v: &Vector) -> Point3<f64> {
    Point3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// A group's convex hull: its vertices and faces.
type Hull = (Vec<Point3<f64>>, Vec<[u32; 3]>);

impl Ctx<'_> {
    fn points_of(&self, tris: &[usize]) -> Vec<Point3<f64>> {
        let mut pts = Vec::with_capacity(tris.len() * 6);
        for &t in tris {
            let n = self.normals[t] * self.opts.thickness;
            for &i in &self.mesh.triangles[t] {
                let p = self.mesh.vertices[i as usize];
                pts.push(p);
                pts.push(p - n);
            }
        }
        pts
    }

    fn hull(&self, tris: &[usize]) -> Option<Hull> {
        super::hull::convex_hull(&self.points_of(tris)).or_else(|| {
            // Slivers: the triangles grown by `thickness` along each axis (an octahedron
            // swept over them), always solid and within `thickness` of them.
            let h = self.opts.thickness.max(1e-5);
            let mut pts = Vec::new();
            for &t in tris {
                for &i in &self.mesh.triangles[t] {
                    let p = self.mesh.vertices[i as usize];
                    for d in [Vector3::x(), Vector3::y(), Vector3::z()] {
                        pts.push(p + d * h);
                        pts.push(p - d * h);
                    }
                }
            }
            super::hull::convex_hull(&pts)
        })
    }

    /// The largest distance of the hull's sampled surface from the mesh, stopping early
    /// once it exceeds `limit`.
    fn deviation(&self, hull: &Hull, spacing: f64, limit: f64) -> f64 {
        let (v, f) = hull;
        let mut worst: f64 = 0.0;
        for tri in f {
            let [a, b, c] = tri.map(|i| v[i as usize]);
            let longest = (b - a).norm().max((c - b).norm()).max((a - c).norm());
            let n = ((longest / spacing).ceil() as usize).max(1);
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, w) = (i as f64 / n as f64, j as f64 / n as f64);
                    let p = a + (b - a) * u + (c - a) * w;
                    let proj = self.query.project_local_point(to_v(&p), false);
                    let mut d = (from_v(&proj.point) - p).norm();
                    if d > self.opts.tolerance
                        && ((self.closed && proj.is_inside)
                            || (self.wound && winding_number(self.mesh, &p) > 0.5))
                    {
                        d = 0.0;
                    }
                    worst = worst.max(d);
                    if worst > limit {
                        return worst;
                    }
                }
            }
        }
        worst
    }

    fn fits(&self, hull: &Hull) -> bool {
        self.deviation(hull, self.opts.spacing, self.opts.tolerance) <= self.opts.tolerance
    }
}

fn hull_volume(h: &Hull) -> f64 {
    let (v, f) = h;
    let c = v.iter().fold(Vector3::zeros(), |a, b| a + b.coords) / v.len() as f64;
    f.iter()
        .map(|t| {
            let [a, b, d] = t.map(|i| v[i as usize].coords - c);
            a.dot(&b.cross(&d)) / 6.0
        })
        .sum::<f64>()
        .abs()
}

/// The principal axes of points (columns of the eigenvector matrix), largest spread first.
pub(crate) fn principal_axes(points: &[Point3<f64>]) -> [Vector3<f64>; 3] {
    let n = points.len().max(1) as f64;
    let c = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p.coords - c;
        cov += d * d.transpose();
    }
    let eig = nalgebra::SymmetricEigen::new(cov / n);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[j].total_cmp(&eig.eigenvalues[i]));
    order.map(|i| eig.eigenvectors.column(i).into_owned())
}

/// Whether the mesh is closed (every edge in exactly two triangles, once in each
/// direction).
fn closed_and_oriented(mesh: &TriMesh) -> bool {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    edges
        .iter()
        .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1))
}

/// Whether every directed edge is used once at most (a consistently wound surface, closed or
/// with holes).
fn consistently_wound(mesh: &TriMesh) -> bool {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            let e = edges.entry((t[k], t[(k + 1) % 3])).or_default();
            *e += 1;
            if *e > 1 {
                return false;
            }
        }
    }
    true
}

/// The generalised winding number of `p` (Jacobson et al. 2013): about 1 inside a
/// consistently wound surface, 0 outside, also with small holes.
fn winding_number(mesh: &TriMesh, p: &Point3<f64>) -> f64 {
    let mut w = 0.0;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize] - p);
        let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
        let num = a.dot(&b.cross(&c));
        let den = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
        w += 2.0 * num.atan2(den);
    }
    w / (4.0 * std::f64::consts::PI)
}

fn signed_volume(mesh: &TriMesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize].coords);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
}

/// Splits `mesh` into convex pieces (see the module docs).
///
/// Errors: a mesh with no triangles, non-finite or out-of-range vertices, more than
/// `max_triangles` triangles, or no extent in some direction (flat: it has no volume to
/// collide with).
///
/// # Examples
/// ```
/// use pickplace::collision::TriMesh;
/// use pickplace::collision::decompose::{DecomposeOptions, decompose};
/// use pickplace::nalgebra::Point3;
/// // A closed tetrahedron: its own hull.
/// let mesh = TriMesh {
///     vertices: vec![Point3::new(0.0, 0.0, 0.0), Point3::new(0.1, 0.0, 0.0),
///                    Point3::new(0.0, 0.1, 0.0), Point3::new(0.0, 0.0, 0.1)],
///     triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
/// };
/// let d = decompose(&mesh, &DecomposeOptions::default()).unwrap();
/// assert_eq!(d.pieces.len(), 1);
/// assert!(d.hull_only && d.closed);
/// ```
pub fn decompose(mesh: &TriMesh, opts: &DecomposeOptions) -> Result<Decomposition, CollisionError> {
    run(mesh, opts, None)
}

/// Measures given pieces against `mesh` as [`decompose`] measures its own: the largest
/// sampled distance of their surfaces from the mesh (0 inside it).
pub fn measure(
    mesh: &TriMesh,
    pieces: &[Vec<Point3<f64>>],
    opts: &DecomposeOptions,
) -> Result<Decomposition, CollisionError> {
    run(mesh, opts, Some(pieces))
}

fn run(
    mesh: &TriMesh,
    opts: &DecomposeOptions,
    given: Option<&[Vec<Point3<f64>>]>,
) -> Result<Decomposition, CollisionError> {
    if mesh.triangles.is_empty() {
        return Err(CollisionError::MalformedMesh("no triangles".into()));
    }
    if mesh.triangles.len() > opts.max_triangles {
        return Err(CollisionError::MalformedMesh(format!(
            "{} triangles (at most {})",
            mesh.triangles.len(),
            opts.max_triangles
        )));
    }
    if !(opts.tolerance > 0.0 && opts.spacing > 0.0 && opts.thickness >= 0.0)
        || opts.thickness >= opts.tolerance
    {
        return Err(CollisionError::MalformedMesh(
            "decomposition options: tolerance and spacing must be positive, thickness below the tolerance"
                .into(),
        ));
    }
    if mesh
        .vertices
        .iter()
        .any(|p| !p.coords.iter().all(|v| v.is_finite() && v.abs() < 1e4))
    {
        return Err(CollisionError::MalformedMesh(
            "non-finite or huge vertex".into(),
        ));
    }
    let nv = mesh.vertices.len() as u32;
    if mesh.triangles.iter().flatten().any(|&i| i >= nv) {
        return Err(CollisionError::MalformedMesh(
            "triangle index out of range".into(),
        ));
    }
    // Flat meshes: no extent along the smallest principal axis.
    let axes = principal_axes(&mesh.vertices);
    let spread = |ax: &Vector3<f64>| {
        let (lo, hi) = mesh
            .vertices
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), p| {
                let s = p.coords.dot(ax);
                (lo.min(s), hi.max(s))
            });
        hi - lo
    };
    if spread(&axes[2]) < 1e-5 {
        return Err(CollisionError::DegenerateMesh(format!(
            "flat: extent {:.2e} m along its thinnest axis",
            spread(&axes[2])
        )));
    }
    // Degenerate triangles carry no surface: dropped.
    let mut work = mesh.clone();
    work.triangles.retain(|t| {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        (b - a).cross(&(c - a)).norm() > 1e-14
    });
    if work.triangles.is_empty() {
        return Err(CollisionError::DegenerateMesh(
            "every triangle has zero area".into(),
        ));
    }
    let mut closed = closed_and_oriented(&work);
    let wound = !closed && consistently_wound(&work);
    if (closed || wound) && signed_volume(&work) < 0.0 {
        for t in &mut work.triangles {
            t.swap(1, 2);
        }
    }
    let flags = if closed {
        TriMeshFlags::ORIENTED
    } else {
        TriMeshFlags::empty()
    };
    let query = match ParryMesh::with_flags(
        work.vertices.iter().map(to_v).collect(),
        work.triangles.clone(),
        flags,
    ) {
        Ok(q) => q,
        Err(_) => {
            closed = false;
            ParryMesh::new(
                work.vertices.iter().map(to_v).collect(),
                work.triangles.clone(),
            )
            .map_err(|e| CollisionError::MalformedMesh(format!("triangle mesh: {e:?}")))?
        }
    };
    let normals = work
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| work.vertices[i as usize]);
            (b - a).cross(&(c - a)).normalize()
        })
        .collect();
    let centroids = work
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| work.vertices[i as usize]);
            Point3::from((a.coords + b.coords + c.coords) / 3.0)
        })
        .collect();
    let ctx = Ctx {
        mesh: &work,
        query,
        closed,
        wound,
        normals,
        centroids,
        opts,
    };
    if let Some(given) = given {
        let hulls: Vec<Hull> = given
            .iter()
            .filter_map(|p| super::hull::convex_hull(p))
            .collect();
        let max_deviation = hulls
            .iter()
            .map(|h| ctx.deviation(h, 0.5 * opts.spacing, f64::INFINITY))
            .fold(0.0, f64::max);
        return Ok(Decomposition {
            pieces: given.to_vec(),
            max_deviation,
            closed,
            hull_only: given.len() == 1,
        });
    }
    let all: Vec<usize> = (0..work.triangles.len()).collect();
    let whole = ctx.hull(&all);
    if let Some(h) = &whole
        && ctx.fits(h)
    {
        let dev = ctx.deviation(h, 0.5 * opts.spacing, f64::INFINITY);
        return Ok(Decomposition {
            pieces: vec![h.0.clone()],
            max_deviation: dev,
            closed,
            hull_only: true,
        });
    }
    // Recursive median splits.
    let mut groups: Vec<(Vec<usize>, Hull)> = Vec::new();
    let mut stack = vec![all];
    while let Some(set) = stack.pop() {
        let hull = ctx.hull(&set);
        if let Some(h) = &hull
            && (set.len() == 1 || ctx.fits(h))
        {
            groups.push((set, hull.expect("checked")));
            continue;
        }
        if set.len() == 1 {
            return Err(CollisionError::DegenerateMesh(
                "a triangle gives no solid piece".into(),
            ));
        }
        let pts: Vec<Point3<f64>> = set.iter().map(|&t| ctx.centroids[t]).collect();
        let mut best: Option<(f64, Vec<usize>, Vec<usize>)> = None;
        for ax in principal_axes(&pts) {
            let mut order: Vec<(f64, usize)> = set
                .iter()
                .map(|&t| (ctx.centroids[t].coords.dot(&ax), t))
                .collect();
            order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mid = order.len() / 2;
            let a: Vec<usize> = order[..mid].iter().map(|x| x.1).collect();
            let b: Vec<usize> = order[mid..].iter().map(|x| x.1).collect();
            let vol = |s: &[usize]| ctx.hull(s).map_or(0.0, |h| hull_volume(&h));
            let score = vol(&a) + vol(&b);
            if best.as_ref().is_none_or(|x| score < x.0) {
                best = Some((score, a, b));
            }
        }
        let (_, a, b) = best.expect("three axes tried");
        stack.push(b);
        stack.push(a);
    }
    // Merge pieces that share a mesh edge while the merged hull still fits.
    let mut edge_owner: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (gi, (set, _)) in groups.iter().enumerate() {
        for &t in set {
            let tri = work.triangles[t];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                edge_owner.entry((a.min(b), a.max(b))).or_default().push(gi);
            }
        }
    }
    let mut owner: Vec<usize> = (0..groups.len()).collect();
    let find = |owner: &mut Vec<usize>, mut i: usize| {
        while owner[i] != i {
            owner[i] = owner[owner[i]];
            i = owner[i];
        }
        i
    };
    let mut adjacent: Vec<(usize, usize)> = edge_owner
        .values()
        .flat_map(|o| {
            let mut v = Vec::new();
            for (i, &a) in o.iter().enumerate() {
                for &b in &o[i + 1..] {
                    if a != b {
                        v.push((a.min(b), a.max(b)));
                    }
                }
            }
            v
        })
        .collect();
    adjacent.sort();
    adjacent.dedup();
    let mut merged: Vec<Option<(Vec<usize>, Hull)>> = groups.into_iter().map(Some).collect();
    let mut changed = true;
    while changed {
        changed = false;
        for &(a, b) in &adjacent {
            let (ra, rb) = (find(&mut owner, a), find(&mut owner, b));
            if ra == rb {
                continue;
            }
            let (Some((sa, _)), Some((sb, _))) = (&merged[ra], &merged[rb]) else {
                continue;
            };
            let union: Vec<usize> = sa.iter().chain(sb.iter()).copied().collect();
            if let Some(h) = ctx.hull(&union)
                && ctx.fits(&h)
            {
                merged[ra] = Some((union, h));
                merged[rb] = None;
                owner[rb] = ra;
                changed = true;
            }
        }
    }
    let pieces: Vec<Hull> = merged.into_iter().flatten().map(|(_, h)| h).collect();
    let max_deviation = pieces
        .iter()
        .map(|h| ctx.deviation(h, 0.5 * opts.spacing, f64::INFINITY))
        .fold(0.0, f64::max);
    Ok(Decomposition {
        pieces: pieces.into_iter().map(|h| h.0).collect(),
        max_deviation,
        closed,
        hull_only: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An L-shaped closed prism (concave): two boxes' worth of pieces, within tolerance.
    fn l_prism() -> TriMesh {
        // Outline in xy, extruded 0..0.05 in z.
        let outline = [
            (0.0, 0.0),
            (0.2, 0.0),
            (0.2, 0.05),
            (0.05, 0.05),
            (0.05, 0.2),
            (0.0, 0.2),
        ];
        let n = outline.len() as u32;
        let mut vertices = Vec::new();
        for z in [0.0, 0.05] {
            for (x, y) in outline {
                vertices.push(Point3::new(x, y, z));
            }
        }
        let mut triangles = Vec::new();
        for k in 0..n {
            let k1 = (k + 1) % n;
            triangles.push([k, k1, n + k1]);
            triangles.push([k, n + k1, n + k]);
        }
        // Caps as a fan around the concave corner (3), which sees every other vertex.
        for k in [4u32, 5, 0, 1] {
            let k1 = (k + 1) % n;
            triangles.push([3, k1, k]);
            triangles.push([n + 3, n + k, n + k1]);
        }
        TriMesh {
            vertices,
            triangles,
        }
    }

    #[test]
    fn a_concave_mesh_gets_pieces_that_cover_and_stay_close() {
        let mesh = l_prism();
        assert!(closed_and_oriented(&mesh));
        let opts = DecomposeOptions::default();
        let d = decompose(&mesh, &opts).unwrap();
        assert!(!d.hull_only);
        assert!(d.pieces.len() >= 2, "{} pieces", d.pieces.len());
        assert!(
            d.max_deviation <= 2.0 * opts.tolerance,
            "{}",
            d.max_deviation
        );
        // Covering: every triangle lies in one piece (each piece as its face planes).
        let planes: Vec<Vec<(Vector3<f64>, f64)>> = d
            .pieces
            .iter()
            .map(|p| {
                let (v, f) = crate::collision::hull::convex_hull(p).unwrap();
                f.iter()
                    .map(|t| {
                        let [a, b, c] = t.map(|i| v[i as usize]);
                        let n = (b - a).cross(&(c - a)).normalize();
                        (n, n.dot(&a.coords))
                    })
                    .collect()
            })
            .collect();
        let outside = |pl: &[(Vector3<f64>, f64)], p: &Point3<f64>| {
            pl.iter()
                .map(|(n, o)| n.dot(&p.coords) - o)
                .fold(f64::MIN, f64::max)
        };
        for t in &mesh.triangles {
            let held = planes.iter().any(|pl| {
                t.iter()
                    .all(|&i| outside(pl, &mesh.vertices[i as usize]) <= 1e-9)
            });
            assert!(held, "triangle {t:?} in no piece");
        }
        // The concave corner's outside is not covered.
        let corner = Point3::new(0.15, 0.15, 0.025);
        assert!(planes.iter().all(|pl| outside(pl, &corner) > 0.05));
    }

    #[test]
    fn flat_and_empty_meshes_are_typed_errors() {
        let flat = TriMesh {
            vertices: vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(0.0, 1.0, 0.0),
            ],
            triangles: vec![[0, 1, 2]],
        };
        assert!(matches!(
            decompose(&flat, &DecomposeOptions::default()),
            Err(CollisionError::DegenerateMesh(_))
        ));
        assert!(decompose(&TriMesh::default(), &DecomposeOptions::default()).is_err());
        let mut bad = l_prism();
        bad.triangles.push([0, 1, 999]);
        assert!(decompose(&bad, &DecomposeOptions::default()).is_err());
    }
}
