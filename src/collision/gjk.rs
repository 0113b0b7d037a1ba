//! Distance between convex shapes in `f64` by GJK (Gilbert, Johnson, Keerthi 1988), with
//! the simplex reduced by closest-point regions (Ericson, *Real-Time Collision Detection*,
//! 9.5 and 5.1).
//!
//! Written here for the convex pieces of collision meshes: parry 0.31's `f32` GJK returns
//! distances from its `ConvexPolyhedron` that are off by millimetres to centimetres for
//! about a quarter of query points around hulls of 50 vertices (`tests` compare against
//! the brute-force distance to the faces), which would miss real collisions.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

use parry3d::shape::SharedShape;

/// A convex shape's support function in the world frame.
pub(crate) enum Support<'a> {
    /// Vertices (local frame) posed by rotation and translation.
    #[cfg_attr(not(test), allow(dead_code))]
    Points(&'a [Point3<f64>], Matrix3<f64>, Vector3<f64>),
    /// The same with parry's `f32` vertices.
    PointsF32(&'a [parry3d::math::Vector], Matrix3<f64>, Vector3<f64>),
    /// Box half extents, posed.
    Cuboid(Vector3<f64>, Matrix3<f64>, Vector3<f64>),
    /// Ball radius at a centre.
    Ball(f64, Vector3<f64>),
    /// Cylinder along the local y axis (parry's convention): half height, radius, posed.
    CylinderY(f64, f64, Matrix3<f64>, Vector3<f64>),
    /// Capsule: segment ends (world) and radius.
    Capsule(Vector3<f64>, Vector3<f64>, f64),
}

impl Support<'_> {
    fn support(&self, d: &Vector3<f64>) -> Vector3<f64> {
        match self {
            Support::Points(pts, r, t) => {
                let l = r.tr_mul(d);
                let mut best = f64::NEG_INFINITY;
                let mut arg = Vector3::zeros();
                for p in pts.iter() {
                    let s = p.coords.dot(&l);
                    if s > best {
                        best = s;
                        arg = p.coords;
                    }
                }
                r * arg + t
            }
            Support::PointsF32(pts, r, t) => {
                // The vertex is chosen in f32 (the points' own precision; a tie within
                // rounding picks a vertex at most ~1e-7 m behind the extreme), then posed in
                // f64.
                let l = r.tr_mul(d);
                let (lx, ly, lz) = (l.x as f32, l.y as f32, l.z as f32);
                let mut best = f32::NEG_INFINITY;
                let mut arg = 0;
                for (k, p) in pts.iter().enumerate() {
                    let s = p.x * lx + p.y * ly + p.z * lz;
                    if s > best {
                        best = s;
                        arg = k;
                    }
                }
                let p = pts.get(arg).copied().unwrap_or_default();
                r * Vector3::new(p.x as f64, p.y as f64, p.z as f64) + t
            }
            Support::Cuboid(h, r, t) => {
                let l = r.tr_mul(d);
                let s = Vector3::new(h.x.copysign(l.x), h.y.copysign(l.y), h.z.copysign(l.z));
                r * s + t
            }
            Support::Ball(rad, c) => {
                let n = d.norm();
                if n > 0.0 { c + d * (rad / n) } else { *c }
            }
            Support::CylinderY(hh, rad, r, t) => {
                let l = r.tr_mul(d);
                let radial = Vector3::new(l.x, 0.0, l.z);
                let n = radial.norm();
                let mut s = if n > 0.0 {
                    radial * (rad / n)
                } else {
                    Vector3::zeros()
                };
                s.y = hh.copysign(l.y);
                r * s + t
            }
            Support::Capsule(a, b, rad) => {
                let base = if d.dot(a) >= d.dot(b) { a } else { b };
                let n = d.norm();
                if n > 0.0 { base + d * (rad / n) } else { *base }
            }
        }
    }
}

/// The support function of a parry shape posed at `x` (`None` for shapes without one here:
/// meshes, compounds).
pub(crate) fn support_of<'a>(shape: &'a SharedShape, x: &Isometry3<f64>) -> Option<Support<'a>> {
    let r = *x.rotation.to_rotation_matrix().matrix();
    let t = x.translation.vector;
    if let Some(c) = shape.as_convex_polyhedron() {
        return Some(Support::PointsF32(c.points(), r, t));
    }
    if let Some(c) = shape.as_cuboid() {
        let h = c.half_extents;
        return Some(Support::Cuboid(
            Vector3::new(h.x as f64, h.y as f64, h.z as f64),
            r,
            t,
        ));
    }
    if let Some(b) = shape.as_ball() {
        return Some(Support::Ball(b.radius as f64, t));
    }
    if let Some(c) = shape.as_cylinder() {
        return Some(Support::CylinderY(
            c.half_height as f64,
            c.radius as f64,
            r,
            t,
        ));
    }
    if let Some(c) = shape.as_capsule() {
        let v = |p: parry3d::math::Vector| x * Point3::new(p.x as f64, p.y as f64, p.z as f64);
        return Some(Support::Capsule(
            v(c.segment.a).coords,
            v(c.segment.b).coords,
            c.radius as f64,
        ));
    }
    None
}

/// The closest point to the origin of the simplex `s` (1 to 4 points of the Minkowski
/// difference), which is reduced to the points that span that closest feature. `None` when
/// the origin is inside the tetrahedron.
fn reduce(s: &mut Vec<Vector3<f64>>) -> Option<Vector3<f64>> {
    match s.len() {
        1 => Some(s[0]),
        2 => {
            let (a, b) = (s[0], s[1]);
            let ab = b - a;
            let t = (-a.dot(&ab) / ab.norm_squared().max(1e-300)).clamp(0.0, 1.0);
            if t <= 0.0 {
                s.truncate(1);
                Some(a)
            } else if t >= 1.0 {
                *s = vec![b];
                Some(b)
            } else {
                Some(a + ab * t)
            }
        }
        3 => Some(closest_triangle(s)),
        _ => {
            // The faces whose plane separates the origin from the fourth vertex.
            let p = [s[0], s[1], s[2], s[3]];
            let faces = [[0, 1, 2, 3], [0, 1, 3, 2], [0, 2, 3, 1], [1, 2, 3, 0]];
            let mut best: Option<(f64, Vector3<f64>, Vec<Vector3<f64>>)> = None;
            for f in faces {
                let (a, b, c, d) = (p[f[0]], p[f[1]], p[f[2]], p[f[3]]);
                let n = (b - a).cross(&(c - a));
                let side_o = -a.dot(&n);
                let side_d = (d - a).dot(&n);
                if side_o * side_d >= 0.0 && side_d != 0.0 {
                    continue;
                }
                let mut tri = vec![a, b, c];
                let q = closest_triangle(&mut tri);
                let dq = q.norm_squared();
                if best.as_ref().is_none_or(|b| dq < b.0) {
                    best = Some((dq, q, tri));
                }
            }
            let (_, q, tri) = best?;
            *s = tri;
            Some(q)
        }
    }
}

/// Closest point of triangle `s` to the origin; `s` is reduced to the closest feature.
fn closest_triangle(s: &mut Vec<Vector3<f64>>) -> Vector3<f64> {
    let (a, b, c) = (s[0], s[1], s[2]);
    let (ab, ac, ap) = (b - a, c - a, -a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        *s = vec![a];
        return a;
    }
    let bp = -b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        *s = vec![b];
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        *s = vec![a, b];
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = -c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        *s = vec![c];
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        *s = vec![a, c];
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        *s = vec![b, c];
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// The distance between two convex shapes (0 when they intersect), to within about
/// `1e-9` m. Stops early, answering a lower bound, once the distance is certainly above
/// `stop`.
#[cfg(test)]
pub(crate) fn distance(a: &Support, b: &Support, stop: f64) -> f64 {
    gjk(a, b, stop, f64::NEG_INFINITY)
}

/// Whether two convex shapes come within `limit` of each other: [`distance`] stopped as
/// soon as either bound decides (a point of the Minkowski difference within `limit` of the
/// origin, or a separating plane farther than it).
pub(crate) fn within(a: &Support, b: &Support, limit: f64) -> bool {
    gjk(a, b, limit, limit) <= limit
}

/// GJK answering the distance, a lower bound above `stop`, or an upper bound at most
/// `accept`.
fn gjk(a: &Support, b: &Support, stop: f64, accept: f64) -> f64 {
    let cso = |d: &Vector3<f64>| a.support(d) - b.support(&-d);
    let mut v = cso(&Vector3::x());
    let mut s: Vec<Vector3<f64>> = Vec::with_capacity(4);
    s.push(v);
    for _ in 0..64 {
        let vv = v.norm_squared();
        // (Shapes so large that the arithmetic overflows count as touching: never a
        // collision missed to rounding.)
        if vv <= 1e-24 || !vv.is_finite() {
            return 0.0;
        }
        if vv <= accept * accept && accept >= 0.0 {
            return vv.sqrt();
        }
        let w = cso(&-v);
        // Lower bound from the separating plane through w.
        let lower = v.dot(&w) / vv.sqrt();
        if !lower.is_finite() {
            return 0.0;
        }
        if lower > stop {
            return lower;
        }
        if vv - v.dot(&w) <= 1e-12 * vv.max(1e-12) {
            return vv.sqrt();
        }
        if s.iter().any(|p| (p - w).norm_squared() <= 1e-24) {
            return vv.sqrt();
        }
        s.push(w);
        match reduce(&mut s) {
            None => return 0.0,
            Some(c) => {
                if c.norm_squared() >= vv {
                    // No progress (rounding): v is as close as this gets.
                    return vv.sqrt();
                }
                v = c;
            }
        }
    }
    v.norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The distance from `p` to the hull (0 inside), by its faces.
    fn brute(p: &Vector3<f64>, v: &[Point3<f64>], f: &[[u32; 3]]) -> f64 {
        let p = Point3::from(*p);
        let inside = f.iter().all(|t| {
            let [a, b, c] = t.map(|i| v[i as usize]);
            (b - a).cross(&(c - a)).dot(&(p - a)) <= 0.0
        });
        if inside {
            return 0.0;
        }
        f.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| v[i as usize].coords - p.coords);
                let mut s = vec![a, b, c];
                closest_triangle(&mut s).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn point_distances_to_random_hulls_match_the_faces() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..200 {
            let pts: Vec<Point3<f64>> = (0..rng.random_range(4..60))
                .map(|_| {
                    Point3::new(
                        rng.random_range(-0.05..0.05),
                        rng.random_range(-0.03..0.03),
                        rng.random_range(-0.02..0.02),
                    )
                })
                .collect();
            let Some((v, f)) = crate::collision::hull::convex_hull(&pts) else {
                continue;
            };
            let hull = Support::Points(&v, Matrix3::identity(), Vector3::zeros());
            for _ in 0..50 {
                let p = Vector3::new(
                    rng.random_range(-0.08..0.08),
                    rng.random_range(-0.06..0.06),
                    rng.random_range(-0.05..0.05),
                );
                let d = distance(&hull, &Support::Ball(0.0, p), f64::INFINITY);
                let e = brute(&p, &v, &f);
                assert!((d - e).abs() < 1e-7, "gjk {d} faces {e}");
            }
        }
    }

    #[test]
    fn boxes_and_balls_at_known_distances() {
        let bx = Support::Cuboid(
            Vector3::new(0.1, 0.2, 0.3),
            Matrix3::identity(),
            Vector3::zeros(),
        );
        let ball = |x: f64| Support::Ball(0.05, Vector3::new(x, 0.0, 0.0));
        assert!((distance(&bx, &ball(0.25), f64::INFINITY) - 0.1).abs() < 1e-9);
        assert_eq!(distance(&bx, &ball(0.12), f64::INFINITY), 0.0);
        assert!(distance(&bx, &ball(2.0), 0.5) > 0.5);
    }

    #[test]
    fn overflowing_shapes_count_as_touching() {
        let pts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.1, 0.0, 0.0),
            Point3::new(0.0, 0.1, 0.0),
            Point3::new(0.0, 0.0, 0.1),
        ];
        let piece = Support::Points(&pts, Matrix3::identity(), Vector3::new(0.5, 0.0, 0.0));
        let planet = Support::Ball(1e308, Vector3::zeros());
        assert!(within(&piece, &planet, 0.0));
        assert!(within(&planet, &piece, 0.0));
    }
}
