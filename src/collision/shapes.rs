//! World shapes and the sphere-versus-shape kernels of the fast checker.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use parry3d::shape::SharedShape;

use super::TriMesh;
use super::convert::{point_to_parry, pose_to_parry};

/// Shape of a world object. Cylinders and capsules run along their local z axis.
#[derive(Debug, Clone, PartialEq)]
pub enum ObstacleShape {
    /// Box with full extents.
    Box {
        /// Full extents (m).
        size: Vector3<f64>,
    },
    /// Cylinder.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length (m).
        length: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// Capsule; `length` is the segment's length.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Segment length (m).
        length: f64,
    },
    /// Convex hull of points (object frame).
    ConvexHull {
        /// Points (m).
        points: Vec<Point3<f64>>,
    },
    /// Triangle mesh (object frame).
    Mesh {
        /// The mesh.
        mesh: TriMesh,
    },
}

/// A named object of the world, posed in `base_footprint`.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Identifier (used in collision reports and allowed-contact lists).
    pub id: String,
    /// Shape.
    pub shape: ObstacleShape,
    /// `x_world_object`.
    pub pose: Isometry3<f64>,
}

impl Obstacle {
    /// A box obstacle.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::{Isometry3, Vector3};
    /// let table = pickplace::collision::Obstacle::cuboid("table", Vector3::new(0.9, 1.4, 0.04), Isometry3::translation(0.95, 0.0, 0.7));
    /// assert_eq!(table.id, "table");
    /// ```
    pub fn cuboid(id: &str, size: Vector3<f64>, pose: Isometry3<f64>) -> Obstacle {
        Obstacle {
            id: id.to_owned(),
            shape: ObstacleShape::Box { size },
            pose,
        }
    }

    /// A cylinder obstacle (axis along the pose's z).
    pub fn cylinder(id: &str, radius: f64, length: f64, pose: Isometry3<f64>) -> Obstacle {
        Obstacle {
            id: id.to_owned(),
            shape: ObstacleShape::Cylinder { radius, length },
            pose,
        }
    }

    /// A sphere obstacle.
    pub fn sphere(id: &str, radius: f64, pose: Isometry3<f64>) -> Obstacle {
        Obstacle {
            id: id.to_owned(),
            shape: ObstacleShape::Sphere { radius },
            pose,
        }
    }

    /// True when every dimension is finite and positive and the pose is finite.
    pub fn is_valid(&self) -> bool {
        let pose_ok = self.pose.translation.vector.iter().all(|v| v.is_finite())
            && self.pose.rotation.coords.iter().all(|v| v.is_finite());
        let dims_ok = match &self.shape {
            ObstacleShape::Box { size } => size.iter().all(|v| v.is_finite() && *v > 0.0),
            ObstacleShape::Cylinder { radius, length }
            | ObstacleShape::Capsule { radius, length } => {
                radius.is_finite() && length.is_finite() && *radius > 0.0 && *length >= 0.0
            }
            ObstacleShape::Sphere { radius } => radius.is_finite() && *radius > 0.0,
            ObstacleShape::ConvexHull { points } => {
                points.len() >= 4
                    && points
                        .iter()
                        .all(|p| p.coords.iter().all(|v| v.is_finite()))
            }
            ObstacleShape::Mesh { mesh } => !mesh.triangles.is_empty(),
        };
        pose_ok && dims_ok
    }

    /// The shape for parry's exact queries and `x_world_shape` (parry's cylinders run
    /// along y, so theirs includes a quarter turn).
    pub fn exact_shape(&self) -> (Isometry3<f64>, SharedShape) {
        let (s, _) = self.to_parry();
        let iso = match self.shape {
            ObstacleShape::Cylinder { .. } => {
                self.pose
                    * Isometry3::from_parts(
                        nalgebra::Translation3::identity(),
                        nalgebra::UnitQuaternion::from_axis_angle(
                            &Vector3::x_axis(),
                            std::f64::consts::FRAC_PI_2,
                        ),
                    )
            }
            _ => self.pose,
        };
        (iso, s)
    }

    /// The shape for parry's exact queries, and its pose.
    pub fn to_parry(&self) -> (SharedShape, parry3d::math::Pose) {
        let y_to_z = Isometry3::from_parts(
            nalgebra::Translation3::identity(),
            nalgebra::UnitQuaternion::from_axis_angle(
                &Vector3::x_axis(),
                std::f64::consts::FRAC_PI_2,
            ),
        );
        match &self.shape {
            ObstacleShape::Box { size } => (
                SharedShape::cuboid(
                    size.x as f32 / 2.0,
                    size.y as f32 / 2.0,
                    size.z as f32 / 2.0,
                ),
                pose_to_parry(&self.pose),
            ),
            ObstacleShape::Cylinder { radius, length } => (
                SharedShape::cylinder(*length as f32 / 2.0, *radius as f32),
                pose_to_parry(&(self.pose * y_to_z)),
            ),
            ObstacleShape::Sphere { radius } => {
                (SharedShape::ball(*radius as f32), pose_to_parry(&self.pose))
            }
            ObstacleShape::Capsule { radius, length } => (
                SharedShape::capsule_z(*length as f32 / 2.0, *radius as f32),
                pose_to_parry(&self.pose),
            ),
            ObstacleShape::ConvexHull { points } => {
                let pts: Vec<_> = points.iter().map(point_to_parry).collect();
                (
                    SharedShape::convex_hull(&pts).unwrap_or_else(|| SharedShape::ball(0.0)),
                    pose_to_parry(&self.pose),
                )
            }
            ObstacleShape::Mesh { mesh } => {
                let v: Vec<_> = mesh.vertices.iter().map(point_to_parry).collect();
                (
                    SharedShape::trimesh(v, mesh.triangles.clone())
                        .unwrap_or_else(|_| SharedShape::ball(0.0)),
                    pose_to_parry(&self.pose),
                )
            }
        }
    }
}

/// An obstacle prepared for sphere queries.
#[derive(Clone)]
pub(crate) struct CompiledObstacle {
    pub kind: Kernel,
    /// Rotation world -> object.
    pub rot_inv: Matrix3<f64>,
    /// Object origin in the world.
    pub origin: Vector3<f64>,
    /// World AABB.
    pub lo: Vector3<f64>,
    pub hi: Vector3<f64>,
    pub parry: Option<(SharedShape, parry3d::math::Pose)>,
}

#[derive(Clone, Copy)]
pub(crate) enum Kernel {
    Box(Vector3<f64>),
    Cylinder(f64, f64),
    Sphere(f64),
    Capsule(f64, f64),
    /// A convex piece, by its bounding box's half extents (bounding only: the exact test is
    /// parry's on the piece).
    Hull(Vector3<f64>),
    Parry,
}

impl CompiledObstacle {
    pub fn new(o: &Obstacle) -> CompiledObstacle {
        let rot = *o.pose.rotation.to_rotation_matrix().matrix();
        let origin = o.pose.translation.vector;
        let (kind, half_extent_local): (Kernel, Vector3<f64>) = match &o.shape {
            ObstacleShape::Box { size } => (Kernel::Box(size * 0.5), size * 0.5),
            ObstacleShape::Cylinder { radius, length } => (
                Kernel::Cylinder(*radius, length * 0.5),
                Vector3::new(*radius, *radius, length * 0.5),
            ),
            ObstacleShape::Sphere { radius } => (Kernel::Sphere(*radius), Vector3::repeat(*radius)),
            ObstacleShape::Capsule { radius, length } => (
                Kernel::Capsule(*radius, length * 0.5),
                Vector3::new(*radius, *radius, length * 0.5 + radius),
            ),
            ObstacleShape::ConvexHull { points } => (Kernel::Parry, local_extent(points)),
            ObstacleShape::Mesh { mesh } => (Kernel::Parry, local_extent(&mesh.vertices)),
        };
        let centre_local = match &o.shape {
            ObstacleShape::ConvexHull { points } => local_centre(points),
            ObstacleShape::Mesh { mesh } => local_centre(&mesh.vertices),
            _ => Vector3::zeros(),
        };
        let c = origin + rot * centre_local;
        let ext = rot.abs() * half_extent_local;
        CompiledObstacle {
            kind,
            rot_inv: rot.transpose(),
            origin,
            lo: c - ext,
            hi: c + ext,
            parry: matches!(kind, Kernel::Parry).then(|| o.to_parry()),
        }
    }

    /// Whether a sphere (world centre, radius) overlaps the obstacle's AABB.
    #[inline]
    pub fn aabb_hits(&self, c: &Vector3<f64>, r: f64) -> bool {
        c.x + r >= self.lo.x
            && c.x - r <= self.hi.x
            && c.y + r >= self.lo.y
            && c.y - r <= self.hi.y
            && c.z + r >= self.lo.z
            && c.z - r <= self.hi.z
    }

    /// Whether a sphere (world centre, radius) intersects the obstacle.
    #[inline]
    pub fn sphere_hits(&self, c: &Vector3<f64>, r: f64) -> bool {
        if !self.aabb_hits(c, r) {
            return false;
        }
        if let Kernel::Parry = self.kind {
            let (s, pose) = self.parry.as_ref().expect("parry shape for parry kernel");
            let ball = parry3d::shape::Ball::new(r as f32);
            let bp = parry3d::math::Pose::from_translation(parry3d::math::Vector::new(
                c.x as f32, c.y as f32, c.z as f32,
            ));
            return parry3d::query::distance(&bp, &ball, pose, s.as_ref())
                .map(|d| d.distance <= 0.0)
                .unwrap_or(true);
        }
        kernel_hits(self.kind, &self.rot_inv, &self.origin, c, r)
    }
}

/// Sphere (world centre `c`, radius `r`) against a primitive posed by `rot_inv` (world to
/// local) and `origin`. `Kernel::Parry` is not handled here.
#[inline]
pub(crate) fn kernel_hits(
    kind: Kernel,
    rot_inv: &Matrix3<f64>,
    origin: &Vector3<f64>,
    c: &Vector3<f64>,
    r: f64,
) -> bool {
    {
        let p = rot_inv * (c - origin);
        match kind {
            Kernel::Box(h) => {
                let dx = (p.x.abs() - h.x).max(0.0);
                let dy = (p.y.abs() - h.y).max(0.0);
                let dz = (p.z.abs() - h.z).max(0.0);
                dx * dx + dy * dy + dz * dz <= r * r
            }
            Kernel::Cylinder(rad, h) => {
                let radial = (p.x * p.x + p.y * p.y).sqrt();
                let dr = (radial - rad).max(0.0);
                let dz = (p.z.abs() - h).max(0.0);
                dr * dr + dz * dz <= r * r
            }
            Kernel::Sphere(rad) => p.norm_squared() <= (r + rad) * (r + rad),
            Kernel::Capsule(rad, h) => {
                let z = p.z.clamp(-h, h);
                let d2 = p.x * p.x + p.y * p.y + (p.z - z) * (p.z - z);
                d2 <= (r + rad) * (r + rad)
            }
            Kernel::Hull(h) => {
                let dx = (p.x.abs() - h.x).max(0.0);
                let dy = (p.y.abs() - h.y).max(0.0);
                let dz = (p.z.abs() - h.z).max(0.0);
                dx * dx + dy * dy + dz * dz <= r * r
            }
            Kernel::Parry => true,
        }
    }
}

/// The kernel of a URDF collision element and its pose in the element's frame (identity
/// for primitives; a convex piece's principal-axes bounding box; meshes: none).
pub(crate) fn geometry_kernel(g: &crate::kinematics::Geometry) -> Option<(Kernel, Isometry3<f64>)> {
    use crate::kinematics::Geometry;
    let id = Isometry3::identity();
    Some(match g {
        Geometry::Box { size } => (Kernel::Box(size * 0.5), id),
        Geometry::Cylinder { radius, length } => (Kernel::Cylinder(*radius, length * 0.5), id),
        Geometry::Sphere { radius } => (Kernel::Sphere(*radius), id),
        Geometry::Capsule { radius, length } => (Kernel::Capsule(*radius, length * 0.5), id),
        Geometry::Convex { points } => convex_kernel(points),
        Geometry::Mesh { .. } => return None,
    })
}

/// A convex piece's kernel: its box along its principal axes, remembered per piece (pieces
/// are shared `Arc`s and the cache holds each one it has seen, so an address stays its own;
/// every checker build asks for the same pieces).
fn convex_kernel(points: &std::sync::Arc<[Point3<f64>]>) -> (Kernel, Isometry3<f64>) {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    type Cache = HashMap<usize, (Arc<[Point3<f64>]>, (Kernel, Isometry3<f64>))>;
    static CACHE: OnceLock<Mutex<Cache>> = OnceLock::new();
    let key = Arc::as_ptr(points) as *const Point3<f64> as usize;
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Ok(c) = cache.lock()
        && let Some((_, k)) = c.get(&key)
    {
        return *k;
    }
    let axes = super::decompose::principal_axes(points);
    let mut r = Matrix3::from_columns(&axes);
    if r.determinant() < 0.0 {
        r.set_column(2, &(-axes[2]));
    }
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for p in points.iter() {
        let l = r.tr_mul(&p.coords);
        lo = lo.inf(&l);
        hi = hi.sup(&l);
    }
    // Grown by a micrometre against rounding in the f32 exact test.
    let half = ((hi - lo) * 0.5).add_scalar(1e-6);
    let centre = r * ((lo + hi) * 0.5);
    let rot = nalgebra::UnitQuaternion::from_matrix(&r);
    let k = (
        Kernel::Hull(half),
        Isometry3::from_parts(nalgebra::Translation3::from(centre), rot),
    );
    if let Ok(mut c) = cache.lock() {
        if c.len() >= 1 << 20 {
            c.clear();
        }
        c.insert(key, (points.clone(), k));
    }
    k
}

/// Radius of a sphere around a kernel's origin that contains it.
pub(crate) fn kernel_radius(k: Kernel) -> f64 {
    match k {
        Kernel::Box(h) => h.norm(),
        Kernel::Cylinder(r, h) => (r * r + h * h).sqrt(),
        Kernel::Sphere(r) => r,
        Kernel::Capsule(r, h) => r + h,
        Kernel::Hull(h) => h.norm(),
        Kernel::Parry => f64::INFINITY,
    }
}

fn local_extent(points: &[Point3<f64>]) -> Vector3<f64> {
    let c = local_centre(points);
    points.iter().fold(Vector3::zeros(), |m: Vector3<f64>, p| {
        m.sup(&(p.coords - c).abs())
    })
}

fn local_centre(points: &[Point3<f64>]) -> Vector3<f64> {
    let (lo, hi) = points.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
    );
    (lo + hi) * 0.5
}

/// An oriented box: centre, axes (columns) and half extents.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Obb {
    pub c: Vector3<f64>,
    pub r: Matrix3<f64>,
    pub h: Vector3<f64>,
}

/// The local box of a kernel (exact for boxes, bounding for the others).
pub(crate) fn kernel_box(k: Kernel) -> Vector3<f64> {
    match k {
        Kernel::Box(h) => h,
        Kernel::Cylinder(r, h) => Vector3::new(r, r, h),
        Kernel::Sphere(r) => Vector3::repeat(r),
        Kernel::Capsule(r, h) => Vector3::new(r, r, h + r),
        Kernel::Hull(h) => h,
        Kernel::Parry => Vector3::repeat(f64::INFINITY),
    }
}

/// Separating-axis test of two oriented boxes each inflated by `pad` (Gottschalk et al.
/// 1996): false means they are certainly apart.
#[inline]
pub(crate) fn obb_overlap(a: &Obb, b: &Obb, pad: f64) -> bool {
    obb_overlap_in(a, b, pad)
}

/// [`obb_overlap`], inlined into its caller (which may be compiled for wider registers).
#[inline(always)]
pub(crate) fn obb_overlap_in(a: &Obb, b: &Obb, pad: f64) -> bool {
    let ha = a.h.add_scalar(pad);
    let hb = b.h.add_scalar(pad);
    // Rotation of b in a's frame and the translation in a's frame.
    let r = a.r.transpose() * b.r;
    let t = a.r.transpose() * (b.c - a.c);
    let eps = 1e-9;
    let ar = r.abs().add_scalar(eps);
    for i in 0..3 {
        let rb = hb[0] * ar[(i, 0)] + hb[1] * ar[(i, 1)] + hb[2] * ar[(i, 2)];
        if t[i].abs() > ha[i] + rb {
            return false;
        }
    }
    for j in 0..3 {
        let ra = ha[0] * ar[(0, j)] + ha[1] * ar[(1, j)] + ha[2] * ar[(2, j)];
        let tj = t[0] * r[(0, j)] + t[1] * r[(1, j)] + t[2] * r[(2, j)];
        if tj.abs() > ra + hb[j] {
            return false;
        }
    }
    for i in 0..3 {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        for j in 0..3 {
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            let ra = ha[i1] * ar[(i2, j)] + ha[i2] * ar[(i1, j)];
            let rb = hb[j1] * ar[(i, j2)] + hb[j2] * ar[(i, j1)];
            let tt = t[i2] * r[(i1, j)] - t[i1] * r[(i2, j)];
            if tt.abs() > ra + rb {
                return false;
            }
        }
    }
    true
}
