//! Fitting primitive collision geometry to meshes, and covering primitives with spheres.
//!
//! The fit covers every given point (mesh vertices plus dense surface samples) exactly:
//! each point lies inside at least one primitive. Candidates are boxes, cylinders and
//! capsules in frames from the points' principal axes and rotations about them; a link may
//! be split into up to three slabs along its principal axis when that saves volume.

use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3,
};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// A primitive solid. Cylinders and capsules run along their frame's z axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Box with half extents.
    Box {
        /// Half extents (m).
        half: Vector3<f64>,
    },
    /// Cylinder.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Half length (m).
        half_length: f64,
    },
    /// Capsule: segment of half length `half_length` swept by a ball of `radius`.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half length of the segment (m).
        half_length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
}

/// A primitive placed in a link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primitive {
    /// `x_link_shape`.
    pub pose: Isometry3<f64>,
    /// The solid.
    pub shape: Shape,
}

impl Primitive {
    /// Volume (m^3).
    pub fn volume(&self) -> f64 {
        use std::f64::consts::PI;
        match self.shape {
            Shape::Box { half } => 8.0 * half.x * half.y * half.z,
            Shape::Cylinder {
                radius,
                half_length,
            } => PI * radius * radius * 2.0 * half_length,
            Shape::Capsule {
                radius,
                half_length,
            } => PI * radius * radius * 2.0 * half_length + 4.0 / 3.0 * PI * radius.powi(3),
            Shape::Sphere { radius } => 4.0 / 3.0 * PI * radius.powi(3),
        }
    }

    /// Signed distance of a link-frame point (negative inside; exact outside for all shapes).
    ///
    /// # Examples
    /// ```
    /// use nalgebra::{Isometry3, Point3};
    /// use pickplace::collision::fit::{Primitive, Shape};
    /// let s = Primitive { pose: Isometry3::identity(), shape: Shape::Sphere { radius: 0.1 } };
    /// assert!((s.signed_distance(&Point3::new(0.3, 0.0, 0.0)) - 0.2).abs() < 1e-12);
    /// ```
    pub fn signed_distance(&self, p_link: &Point3<f64>) -> f64 {
        let p = self.pose.inverse_transform_point(p_link);
        match self.shape {
            Shape::Box { half } => {
                let q = p.coords.abs() - half;
                let outside = q.map(|v| v.max(0.0)).norm();
                outside + q.max().min(0.0)
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => {
                let dr = (p.x * p.x + p.y * p.y).sqrt() - radius;
                let dz = p.z.abs() - half_length;
                let o = Vector2::new(dr.max(0.0), dz.max(0.0)).norm();
                o + dr.max(dz).min(0.0)
            }
            Shape::Capsule {
                radius,
                half_length,
            } => {
                let z = p.z.clamp(-half_length, half_length);
                (p.coords - Vector3::new(0.0, 0.0, z)).norm() - radius
            }
            Shape::Sphere { radius } => p.coords.norm() - radius,
        }
    }
}

/// Smallest circle enclosing 2-D points (Welzl's algorithm, iterative, seeded shuffle).
pub fn min_enclosing_circle(points: &[Vector2<f64>]) -> (Vector2<f64>, f64) {
    let mut pts = points.to_vec();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    pts.shuffle(&mut rng);
    let eps = 1e-12;
    let inside = |c: &Vector2<f64>, r: f64, p: &Vector2<f64>| (p - c).norm() <= r + eps;
    let circ2 = |a: &Vector2<f64>, b: &Vector2<f64>| ((a + b) * 0.5, (a - b).norm() * 0.5);
    let circ3 = |a: &Vector2<f64>, b: &Vector2<f64>, c: &Vector2<f64>| {
        let bx = b - a;
        let cx = c - a;
        let d = 2.0 * (bx.x * cx.y - bx.y * cx.x);
        if d.abs() < 1e-18 {
            // Collinear: the widest pair.
            let cands = [circ2(a, b), circ2(a, c), circ2(b, c)];
            return cands
                .into_iter()
                .max_by(|x, y| x.1.total_cmp(&y.1))
                .expect("three candidates");
        }
        let b2 = bx.norm_squared();
        let c2 = cx.norm_squared();
        let ux = (cx.y * b2 - bx.y * c2) / d;
        let uy = (bx.x * c2 - cx.x * b2) / d;
        let u = Vector2::new(ux, uy);
        (a + u, u.norm())
    };
    if pts.is_empty() {
        return (Vector2::zeros(), 0.0);
    }
    let (mut c, mut r) = (pts[0], 0.0);
    for i in 1..pts.len() {
        if inside(&c, r, &pts[i]) {
            continue;
        }
        c = pts[i];
        r = 0.0;
        for j in 0..i {
            if inside(&c, r, &pts[j]) {
                continue;
            }
            (c, r) = circ2(&pts[i], &pts[j]);
            for k in 0..j {
                if !inside(&c, r, &pts[k]) {
                    (c, r) = circ3(&pts[i], &pts[j], &pts[k]);
                }
            }
        }
    }
    // Guard against rounding: grow to the farthest point.
    let rmax = pts.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
    (c, rmax.max(r))
}

/// Vertices of the convex hull of `points` (all points when the hull is degenerate). The
/// hull is computed in `f32`; each hull vertex is mapped back to the input point nearest
/// to it so no coordinate is rounded.
pub fn hull_vertices(points: &[Point3<f64>]) -> Vec<Point3<f64>> {
    if points.len() < 8 {
        return points.to_vec();
    }
    let pts: Vec<parry3d::math::Vector> =
        points.iter().map(super::convert::point_to_parry).collect();
    match parry3d::transformation::try_convex_hull(&pts) {
        Ok((v, _)) if v.len() >= 4 => {
            let mut out: Vec<Point3<f64>> = Vec::with_capacity(v.len());
            for hv in &v {
                // Nearest original point (exact coordinates, no f32 rounding).
                let mut best = (f32::INFINITY, 0usize);
                for (i, p) in pts.iter().enumerate() {
                    let d = (*p - *hv).length_squared();
                    if d < best.0 {
                        best = (d, i);
                        if d == 0.0 {
                            break;
                        }
                    }
                }
                out.push(points[best.1]);
            }
            out
        }
        _ => points.to_vec(),
    }
}

fn principal_axes(points: &[Point3<f64>]) -> Rotation3<f64> {
    let n = points.len() as f64;
    let mean = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p.coords - mean;
        cov += d * d.transpose();
    }
    let eig = cov.symmetric_eigen();
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let e0: Vector3<f64> = eig.eigenvectors.column(idx[0]).into_owned();
    let e1: Vector3<f64> = eig.eigenvectors.column(idx[1]).into_owned();
    let e0 = e0.normalize();
    let e1 = (e1 - e0 * e0.dot(&e1)).normalize();
    let e2 = e0.cross(&e1);
    Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[e0, e1, e2]))
}

/// Best single primitive covering `points` exactly, trying boxes, cylinders and capsules in
/// frames from the principal axes and rotations about each of them.
pub fn fit_single(points: &[Point3<f64>]) -> Primitive {
    // Primitives are convex: covering the convex hull's vertices covers every point.
    let hull = hull_vertices(points);
    let points: &[Point3<f64>] = &hull;
    let base = principal_axes(points);
    let mut frames = vec![base];
    // Also the link's own axes: CAD parts are often aligned with them.
    frames.push(Rotation3::identity());
    for axis in 0..3 {
        let a = nalgebra::Unit::new_normalize(base.matrix().column(axis).into_owned());
        for k in 1..15 {
            let th = k as f64 * std::f64::consts::FRAC_PI_2 / 15.0;
            frames.push(Rotation3::from_axis_angle(&a, th) * base);
        }
    }
    let mut best: Option<Primitive> = None;
    let mut consider = |p: Primitive| {
        if best.is_none_or(|b| p.volume() < b.volume()) {
            best = Some(p);
        }
    };
    let mut local: Vec<Vector3<f64>> = Vec::with_capacity(points.len());
    for r in &frames {
        local.clear();
        local.extend(points.iter().map(|p| r.inverse() * p.coords));
        // Box.
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for v in &local {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        let centre = r * ((lo + hi) * 0.5);
        consider(Primitive {
            pose: Isometry3::from_parts(
                Translation3::from(centre),
                UnitQuaternion::from_rotation_matrix(r),
            ),
            shape: Shape::Box {
                half: (hi - lo) * 0.5,
            },
        });
        // Cylinders and capsules along each axis of this frame.
        for ax in 0..3 {
            let (u, v) = ((ax + 1) % 3, (ax + 2) % 3);
            let proj: Vec<Vector2<f64>> = local.iter().map(|p| Vector2::new(p[u], p[v])).collect();
            let (c2, r0) = min_enclosing_circle(&proj);
            // Frame: z along axis `ax`.
            let cols = [
                r.matrix().column(u).into_owned(),
                r.matrix().column(v).into_owned(),
                r.matrix().column(ax).into_owned(),
            ];
            let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&cols));
            let rot = if rot.matrix().determinant() < 0.0 {
                Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
                    cols[1], cols[0], cols[2],
                ]))
            } else {
                rot
            };
            let q = UnitQuaternion::from_rotation_matrix(&rot);
            let (tlo, thi) = local
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p[ax]), b.max(p[ax]))
                });
            let mut axis_centre = Vector3::zeros();
            axis_centre[u] = c2.x;
            axis_centre[v] = c2.y;
            let radial: Vec<(f64, f64)> = local
                .iter()
                .map(|p| (p[ax], (Vector2::new(p[u], p[v]) - c2).norm()))
                .collect();
            let mut cc = axis_centre;
            cc[ax] = 0.5 * (tlo + thi);
            consider(Primitive {
                pose: Isometry3::from_parts(Translation3::from(r * cc), q),
                shape: Shape::Cylinder {
                    radius: r0,
                    half_length: 0.5 * (thi - tlo),
                },
            });
            for k in 0..40 {
                let rr = r0 * (1.0 + k as f64 * 0.02) + 1e-9;
                let mut a = f64::INFINITY;
                let mut b = f64::NEG_INFINITY;
                for &(t, d) in &radial {
                    let h = (rr * rr - d * d).max(0.0).sqrt();
                    a = a.min(t + h);
                    b = b.max(t - h);
                }
                let (mid, half) = if b < a {
                    (0.5 * (a + b), 0.0)
                } else {
                    (0.5 * (a + b), 0.5 * (b - a))
                };
                let mut cc = axis_centre;
                cc[ax] = mid;
                consider(Primitive {
                    pose: Isometry3::from_parts(Translation3::from(r * cc), q),
                    shape: if half == 0.0 {
                        Shape::Sphere { radius: rr }
                    } else {
                        Shape::Capsule {
                            radius: rr,
                            half_length: half,
                        }
                    },
                });
            }
        }
    }
    best.expect("at least one candidate")
}

/// Covers `points` with up to `max_parts` primitives, splitting along the principal axis
/// when a split saves at least 10% of the volume per extra primitive. `overlap` widens each
/// slab so that surfaces crossing a cut stay covered.
pub fn fit_points(points: &[Point3<f64>], max_parts: usize, overlap: f64) -> Vec<Primitive> {
    let axes = principal_axes(points);
    let e0: Vector3<f64> = axes.matrix().column(0).into_owned();
    let ts: Vec<f64> = points.iter().map(|p| p.coords.dot(&e0)).collect();
    let (tmin, tmax) = ts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
            (a.min(t), b.max(t))
        });
    let slab = |lo: f64, hi: f64| -> Vec<Point3<f64>> {
        points
            .iter()
            .zip(&ts)
            .filter(|&(_, &t)| t >= lo - overlap && t <= hi + overlap)
            .map(|(p, _)| *p)
            .collect()
    };
    let total = |ps: &[Primitive]| ps.iter().map(Primitive::volume).sum::<f64>();
    let mut best = vec![fit_single(points)];
    if max_parts >= 2 {
        let mut best2: Option<Vec<Primitive>> = None;
        for k in 1..10 {
            let cut = tmin + (tmax - tmin) * k as f64 / 10.0;
            let (a, b) = (slab(tmin, cut), slab(cut, tmax));
            if a.len() < 4 || b.len() < 4 {
                continue;
            }
            let cand = vec![fit_single(&a), fit_single(&b)];
            if best2.as_ref().is_none_or(|c| total(&cand) < total(c)) {
                best2 = Some(cand);
            }
        }
        if let Some(c) = best2
            && total(&c) < 0.9 * total(&best)
        {
            best = c;
        }
    }
    if max_parts >= 3 && best.len() == 2 {
        let mut best3: Option<Vec<Primitive>> = None;
        for i in 1..7 {
            for j in (i + 1)..8 {
                let c1 = tmin + (tmax - tmin) * i as f64 / 8.0;
                let c2 = tmin + (tmax - tmin) * j as f64 / 8.0;
                let parts = [slab(tmin, c1), slab(c1, c2), slab(c2, tmax)];
                if parts.iter().any(|p| p.len() < 4) {
                    continue;
                }
                let cand: Vec<Primitive> = parts.iter().map(|p| fit_single(p)).collect();
                if best3.as_ref().is_none_or(|c| total(&cand) < total(c)) {
                    best3 = Some(cand);
                }
            }
        }
        if let Some(c) = best3
            && total(&c) < 0.9 * total(&best)
        {
            best = c;
        }
    }
    best
}

/// A sphere in a link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre in the link frame (m).
    pub centre: Point3<f64>,
    /// Radius (m).
    pub radius: f64,
}

/// Most spheres a box is covered with: the spheres only cull, exact tests decide.
const MAX_GRID: usize = 12;

/// Spheres whose union covers the primitive, each exceeding it by at most about `excess`
/// metres (boxes and flat cylinders are covered by a grid of cells' circumscribed spheres).
pub fn cover_with_spheres(p: &Primitive, excess: f64) -> Vec<Sphere> {
    let along_axis = |radius: f64, half: f64, capsule: bool| -> Vec<Sphere> {
        // Spacing d with sqrt(r^2 + (d/2)^2) <= r + excess.
        let dmax = 2.0 * ((radius + excess).powi(2) - radius * radius).sqrt();
        let span = 2.0 * half;
        if capsule {
            let n = (span / dmax).ceil().max(0.0) as usize + 1;
            let d = if n > 1 { span / (n - 1) as f64 } else { 0.0 };
            let r = (radius * radius + 0.25 * d * d).sqrt();
            (0..n)
                .map(|i| Sphere {
                    centre: p.pose * Point3::new(0.0, 0.0, -half + i as f64 * d),
                    radius: if n > 1 { r } else { radius },
                })
                .collect()
        } else {
            let n = (span / dmax).ceil().max(1.0) as usize;
            let d = span / n as f64;
            let r = (radius * radius + 0.25 * d * d).sqrt();
            (0..n)
                .map(|i| Sphere {
                    centre: p.pose * Point3::new(0.0, 0.0, -half + (i as f64 + 0.5) * d),
                    radius: r,
                })
                .collect()
        }
    };
    let grid = |half: Vector3<f64>| -> Vec<Sphere> {
        // The coarsest cubic-ish grid whose cell spheres stick out of the box by at most
        // `excess` beyond its thinnest side (at most 64 cells).
        let mut chosen: Option<Vec<Sphere>> = None;
        for step in 0..200 {
            let cell = 0.4 * 0.97f64.powi(step);
            let n = half.map(|h| ((2.0 * h) / cell).ceil().max(1.0) as usize);
            let d = Vector3::new(
                2.0 * half.x / n.x as f64,
                2.0 * half.y / n.y as f64,
                2.0 * half.z / n.z as f64,
            );
            let r = 0.5 * d.norm();
            let stick_out = r - 0.5 * d.min();
            let count = n.x * n.y * n.z;
            if count > MAX_GRID {
                break;
            }
            let mut v = Vec::with_capacity(count);
            for i in 0..n.x {
                for j in 0..n.y {
                    for k in 0..n.z {
                        let c = Point3::new(
                            -half.x + (i as f64 + 0.5) * d.x,
                            -half.y + (j as f64 + 0.5) * d.y,
                            -half.z + (k as f64 + 0.5) * d.z,
                        );
                        v.push(Sphere {
                            centre: p.pose * c,
                            radius: r,
                        });
                    }
                }
            }
            chosen = Some(v);
            if stick_out <= excess {
                break;
            }
        }
        chosen.unwrap_or_default()
    };
    match p.shape {
        Shape::Sphere { radius } => vec![Sphere {
            centre: p.pose * Point3::origin(),
            radius,
        }],
        Shape::Capsule {
            radius,
            half_length,
        } => along_axis(radius, half_length, true),
        Shape::Cylinder {
            radius,
            half_length,
        } => {
            if half_length >= 0.5 * radius {
                along_axis(radius, half_length, false)
            } else {
                grid(Vector3::new(radius, radius, half_length))
            }
        }
        Shape::Box { half } => grid(half),
    }
}

impl Primitive {
    /// The primitive of a URDF collision element (meshes have none).
    ///
    /// # Examples
    /// ```
    /// use pickplace::collision::fit::Primitive;
    /// use pickplace::kinematics::{Collision, Geometry};
    /// let c = Collision { origin: nalgebra::Isometry3::identity(), geometry: Geometry::Sphere { radius: 0.1 } };
    /// assert!(Primitive::from_collision(&c).is_some());
    /// ```
    pub fn from_collision(c: &crate::kinematics::Collision) -> Option<Primitive> {
        use crate::kinematics::Geometry;
        let shape = match &c.geometry {
            Geometry::Box { size } => Shape::Box { half: size * 0.5 },
            Geometry::Cylinder { radius, length } => Shape::Cylinder {
                radius: *radius,
                half_length: 0.5 * length,
            },
            Geometry::Capsule { radius, length } => Shape::Capsule {
                radius: *radius,
                half_length: 0.5 * length,
            },
            Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
            Geometry::Convex { .. } | Geometry::Mesh { .. } => return None,
        };
        Some(Primitive {
            pose: c.origin,
            shape,
        })
    }
}

/// The largest distance by which any point lies outside all of `prims` (negative when every
/// point is inside one): the coverage figure of a fit.
///
/// # Examples
/// ```
/// use nalgebra::{Isometry3, Point3};
/// use pickplace::collision::fit::{Primitive, Shape, max_outside};
/// let s = [Primitive { pose: Isometry3::identity(), shape: Shape::Sphere { radius: 1.0 } }];
/// assert!((max_outside(&[Point3::new(1.5, 0.0, 0.0)], &s) - 0.5).abs() < 1e-12);
/// ```
pub fn max_outside(points: &[Point3<f64>], prims: &[Primitive]) -> f64 {
    points
        .iter()
        .map(|p| {
            prims
                .iter()
                .map(|q| q.signed_distance(p))
                .fold(f64::INFINITY, f64::min)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}
