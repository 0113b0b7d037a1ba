//! The one place where nalgebra `f64` types meet parry's glam `f32` types.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use parry3d::math::{Pose, Vector};
use parry3d::shape::{Ball, Cuboid, Cylinder, SharedShape};

use super::fit::{Primitive, Shape};
use crate::kinematics::Geometry;

/// nalgebra pose to parry pose.
#[inline]
pub fn pose_to_parry(x: &Isometry3<f64>) -> Pose {
    let t = x.translation.vector;
    let q = x.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        parry3d::math::Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32)
            .normalize(),
    )
}

/// parry pose to nalgebra pose.
#[inline]
pub fn pose_from_parry(x: &Pose) -> Isometry3<f64> {
    let (t, q) = (x.translation, x.rotation);
    Isometry3::from_parts(
        nalgebra::Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
}

/// nalgebra vector to parry vector.
#[inline]
pub fn vec_to_parry(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// nalgebra point to parry vector.
#[inline]
pub fn point_to_parry(p: &Point3<f64>) -> Vector {
    Vector::new(p.x as f32, p.y as f32, p.z as f32)
}

/// Rotation taking parry's y-aligned cylinders and capsules to our z-aligned ones.
fn y_to_z() -> Isometry3<f64> {
    Isometry3::from_parts(
        nalgebra::Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    )
}

/// A URDF primitive as a parry shape and the pose correction to apply after the element's
/// origin (`x_link_parry = origin * correction`). Meshes return `None`.
pub fn geometry_to_parry(g: &Geometry) -> Option<(SharedShape, Isometry3<f64>)> {
    Some(match g {
        Geometry::Box { size } => (
            SharedShape::new(Cuboid::new(vec_to_parry(&(size * 0.5)))),
            Isometry3::identity(),
        ),
        Geometry::Sphere { radius } => (
            SharedShape::new(Ball::new(*radius as f32)),
            Isometry3::identity(),
        ),
        Geometry::Cylinder { radius, length } => (
            SharedShape::new(Cylinder::new((*length * 0.5) as f32, *radius as f32)),
            y_to_z(),
        ),
        Geometry::Capsule { radius, length } => (
            SharedShape::capsule_z((*length * 0.5) as f32, *radius as f32),
            Isometry3::identity(),
        ),
        Geometry::Convex { points } => (convex_shape(points)?, Isometry3::identity()),
        Geometry::Mesh { .. } => return None,
    })
}

/// The parry hull of a convex piece, built once per piece (pieces are shared `Arc`s: the
/// cache holds each one it has seen, so its address stays its own).
fn convex_shape(points: &std::sync::Arc<[Point3<f64>]>) -> Option<SharedShape> {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    type Cache = HashMap<usize, (Arc<[Point3<f64>]>, Option<SharedShape>)>;
    static CACHE: OnceLock<Mutex<Cache>> = OnceLock::new();
    let key = Arc::as_ptr(points) as *const Point3<f64> as usize;
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Ok(c) = cache.lock()
        && let Some((_, s)) = c.get(&key)
    {
        return s.clone();
    }
    // The hull from our own f64 construction (see `collision::hull`), given to parry as a
    // convex mesh: parry's own quickhull can drop points of nearly coplanar sets.
    //
    // The points are rounded to `f32` (parry's precision) first, so that the hull's vertices
    // stay distinct there; should parry still refuse the hull, the piece's bounding box
    // stands in for it: larger, never smaller, so no collision goes unseen.
    let mut rounded: Vec<Point3<f64>> = points
        .iter()
        .map(|p| {
            let q = point_to_parry(p);
            Point3::new(q.x as f64, q.y as f64, q.z as f64)
        })
        .collect();
    rounded.sort_by(|a, b| {
        (a.x, a.y, a.z)
            .partial_cmp(&(b.x, b.y, b.z))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    rounded.dedup();
    let shape = super::hull::convex_hull(&rounded)
        .and_then(|(v, f)| {
            let pts: Vec<Vector> = v.iter().map(point_to_parry).collect();
            SharedShape::convex_mesh(pts, &f)
        })
        .or_else(|| bounding_box_shape(points));
    if let Ok(mut c) = cache.lock() {
        if c.len() >= 1 << 20 {
            c.clear();
        }
        c.insert(key, (points.clone(), shape.clone()));
    }
    shape
}

/// The bounding box of `points` as a convex polyhedron (`None` for a flat or empty set).
fn bounding_box_shape(points: &[Point3<f64>]) -> Option<SharedShape> {
    let (lo, hi) = points.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
    );
    if !(hi - lo).iter().all(|e| e.is_finite() && *e > 0.0) {
        return None;
    }
    let corners: Vec<Vector> = (0..8)
        .map(|i| {
            let pick = |k: usize| if i >> k & 1 == 0 { lo[k] } else { hi[k] };
            Vector::new(pick(0) as f32, pick(1) as f32, pick(2) as f32)
        })
        .collect();
    SharedShape::convex_hull(&corners)
}

/// A fitted primitive as a parry shape with its full link-frame pose.
pub fn primitive_to_parry(p: &Primitive) -> (SharedShape, Isometry3<f64>) {
    match p.shape {
        Shape::Box { half } => (SharedShape::new(Cuboid::new(vec_to_parry(&half))), p.pose),
        Shape::Sphere { radius } => (SharedShape::new(Ball::new(radius as f32)), p.pose),
        Shape::Cylinder {
            radius,
            half_length,
        } => (
            SharedShape::new(Cylinder::new(half_length as f32, radius as f32)),
            p.pose * y_to_z(),
        ),
        Shape::Capsule {
            radius,
            half_length,
        } => (
            SharedShape::capsule_z(half_length as f32, radius as f32),
            p.pose,
        ),
    }
}

/// parry vector to nalgebra vector.
#[inline]
pub fn vec_from_parry(v: &Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// Our triangle mesh as a parry shape (`None` for a degenerate mesh).
pub fn trimesh_to_parry(m: &super::TriMesh) -> Option<SharedShape> {
    let verts: Vec<_> = m.vertices.iter().map(point_to_parry).collect();
    SharedShape::trimesh(verts, m.triangles.clone()).ok()
}

/// A box of half extents `half` as a parry shape.
pub fn cuboid_to_parry(half: &Vector3<f64>) -> SharedShape {
    SharedShape::new(Cuboid::new(vec_to_parry(half)))
}
