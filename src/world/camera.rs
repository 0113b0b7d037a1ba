//! The simulated head camera: the contract's RGB-D camera at `wide_stereo_optical_frame`
//! (z forward, x right, y down), rendering RGB (Lambertian shading), depth and instance
//! masks of the table, the floor, the objects and the robot's own links, as casting each
//! pixel centre's ray gives them. Boxes (the table, the robot's links) and cylinders meet
//! the rays in closed form, row by row in parallel (rayon), each tested only inside its
//! projected bounds; the objects' triangle meshes are rasterised (the pixels whose ray
//! passes through a triangle, at the ray's exact meeting with its plane), which gives the
//! ray cast's answer at a fraction of its cost; anything else, and cast shadows, go to
//! parry's ray casts. Codes are encoded through the 255 thresholds between them, found
//! once per frame.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d::query::Ray;
use parry3d::shape::{Cuboid, SharedShape};
use rayon::prelude::*;

use super::models::object_mesh;
use super::{Scene, TABLE_RGB};
use crate::collision::convert::{point_to_parry, pose_to_parry};
use crate::kinematics::{FkWorkspace, Geometry, KinematicsError, Robot};

/// Pinhole intrinsics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Image width (px).
    pub width: usize,
    /// Image height (px).
    pub height: usize,
    /// Focal length in x (px).
    pub fx: f64,
    /// Focal length in y (px).
    pub fy: f64,
    /// Principal point x (px).
    pub cx: f64,
    /// Principal point y (px).
    pub cy: f64,
}

impl Default for Intrinsics {
    /// The contract's camera: 640 x 480, fx = fy = 525, cx = 319.5, cy = 239.5.
    fn default() -> Self {
        Intrinsics {
            width: 640,
            height: 480,
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
        }
    }
}

/// Label of pixels that see the robot itself.
pub const ROBOT_LABEL: u16 = u16::MAX;

/// A rendered frame. Pixels are row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Intrinsics it was rendered with.
    pub intrinsics: Intrinsics,
    /// `x_world_optical`.
    pub pose: Isometry3<f64>,
    /// sRGB colour.
    pub rgb: Vec<[u8; 3]>,
    /// Depth along the optical axis (m); 0 = no reading (outside 0.3 to 4 m).
    pub depth: Vec<f32>,
    /// 0 = table, floor or nothing; k = scene object k - 1; [`ROBOT_LABEL`] = the robot.
    pub labels: Vec<u16>,
}

struct Item {
    shape: SharedShape,
    pose: Isometry3<f64>,
    label: u16,
    rgb: [f64; 3],
    /// Projected pixel bounds (u0, v0, u1, v1), inclusive.
    rect: (usize, usize, usize, usize),
    /// How a camera ray meets it.
    kind: Kind,
    /// The inverse of the frame of a box's or a cylinder's [`Kind`] (`x_item_world`).
    inv: Isometry3<f64>,
}

/// How the renderer meets an item: boxes and cylinders in closed form, object meshes by
/// rasterising their triangles (every triangle in front of the camera), anything else by
/// parry's ray cast.
enum Kind {
    /// Half extents in the item's frame.
    Box(Vector3<f64>),
    /// Radius and half length along the frame's z.
    Cylinder(f64, f64),
    /// Triangles in the camera's frame.
    Mesh(Vec<[Vector3<f64>; 3]>),
    Other,
}

/// Where a ray `o + t d` (item frame) first enters the box of half extents `h` from
/// outside, and the outward normal there.
fn ray_box(o: &Vector3<f64>, d: &Vector3<f64>, h: &Vector3<f64>) -> Option<(f64, Vector3<f64>)> {
    let (mut t0, mut t1, mut axis) = (f64::NEG_INFINITY, f64::INFINITY, 0usize);
    for k in 0..3 {
        if d[k].abs() < 1e-300 {
            if o[k].abs() > h[k] {
                return None;
            }
            continue;
        }
        let (a, b) = ((-h[k] - o[k]) / d[k], (h[k] - o[k]) / d[k]);
        let (near, far) = if a < b { (a, b) } else { (b, a) };
        if near > t0 {
            (t0, axis) = (near, k);
        }
        t1 = t1.min(far);
    }
    if t0 > t1 || t0 < 0.0 {
        return None;
    }
    let mut n = Vector3::zeros();
    n[axis] = -d[axis].signum();
    Some((t0, n))
}

/// Where a ray `o + t d` (item frame) first enters the cylinder of radius `r` and half
/// length `hl` along z from outside, and the outward normal there.
fn ray_cylinder(
    o: &Vector3<f64>,
    d: &Vector3<f64>,
    r: f64,
    hl: f64,
) -> Option<(f64, Vector3<f64>)> {
    let mut best: Option<(f64, Vector3<f64>)> = None;
    let mut take = |t: f64, n: Vector3<f64>| {
        if t >= 0.0 && best.is_none_or(|b| t < b.0) {
            best = Some((t, n));
        }
    };
    // The side.
    let a = d.x * d.x + d.y * d.y;
    if a > 1e-300 {
        let b = o.x * d.x + o.y * d.y;
        let c = o.x * o.x + o.y * o.y - r * r;
        let disc = b * b - a * c;
        if disc >= 0.0 && c > 0.0 {
            let t = (-b - disc.sqrt()) / a;
            let q = o + d * t;
            if q.z.abs() <= hl {
                take(t, Vector3::new(q.x, q.y, 0.0) / r);
            }
        }
    }
    // The caps, entered from outside.
    if d.z.abs() > 1e-300 {
        for s in [-1.0, 1.0] {
            if o.z * s > hl && d.z * s < 0.0 {
                let t = (s * hl - o.z) / d.z;
                let q = o + d * t;
                if q.x * q.x + q.y * q.y <= r * r {
                    take(t, Vector3::new(0.0, 0.0, s));
                }
            }
        }
    }
    best
}

/// Rasterises triangles `tris` (camera frame, all in front of it) into the per-pixel
/// nearest hits `buf` (ray parameter, world-frame normal, colour, label): the pixels
/// whose centre's ray passes through a triangle (edges included), at the ray's exact
/// meeting with the triangle's plane, so the result is what casting every pixel's ray
/// gives.
fn rasterise(
    tris: &[[Vector3<f64>; 3]],
    intr: &Intrinsics,
    world_cam: &nalgebra::UnitQuaternion<f64>,
    rgb: [f64; 3],
    label: u16,
    buf: &mut [(f64, Vector3<f64>, [f64; 3], u16)],
) {
    let (w, h) = (intr.width, intr.height);
    let proj = |p: &Vector3<f64>| (intr.fx * p.x / p.z + intr.cx, intr.fy * p.y / p.z + intr.cy);
    let edge = |a: (f64, f64), b: (f64, f64), p: (f64, f64)| {
        (b.0 - a.0) * (p.1 - a.1) - (b.1 - a.1) * (p.0 - a.0)
    };
    for [a, b, c] in tris {
        let (pa, pb, pc) = (proj(a), proj(b), proj(c));
        let area = edge(pa, pb, pc);
        if area.abs() < 1e-12 {
            continue;
        }
        let sign = area.signum();
        let eps = 1e-9 * area.abs().max(1.0);
        let lo_u = pa.0.min(pb.0).min(pc.0).ceil().max(0.0);
        let hi_u = pa.0.max(pb.0).max(pc.0).floor().min(w as f64 - 1.0);
        let lo_v = pa.1.min(pb.1).min(pc.1).ceil().max(0.0);
        let hi_v = pa.1.max(pb.1).max(pc.1).floor().min(h as f64 - 1.0);
        if lo_u > hi_u || lo_v > hi_v {
            continue;
        }
        let n = (b - a).cross(&(c - a));
        let na = n.dot(a);
        let n_world = world_cam * n;
        for v in lo_v as usize..=hi_v as usize {
            for u in lo_u as usize..=hi_u as usize {
                let q = (u as f64, v as f64);
                if sign * edge(pb, pc, q) < -eps
                    || sign * edge(pc, pa, q) < -eps
                    || sign * edge(pa, pb, q) < -eps
                {
                    continue;
                }
                let d = Vector3::new((q.0 - intr.cx) / intr.fx, (q.1 - intr.cy) / intr.fy, 1.0);
                let nd = n.dot(&d);
                if nd.abs() < 1e-300 {
                    continue;
                }
                let t = na / nd;
                let k = v * w + u;
                if t > 0.0 && t < buf[k].0 {
                    buf[k] = (t, n_world, rgb, label);
                }
            }
        }
    }
}

/// sRGB (or plain gamma) encoding of linear values by the 255 thresholds between codes,
/// found once: the same codes as the formula, without a power per channel and pixel.
struct Encoder {
    /// `thresholds[k]`: the least value whose code is more than k.
    thresholds: Vec<f64>,
    /// The code at the start of each of `BUCKETS` equal steps over 0 to 1.
    start: Vec<u8>,
}

impl Encoder {
    fn new(lighting: &Lighting) -> Encoder {
        let thresholds: Vec<f64> = (1..=255u32)
            .map(|k| {
                // The least value whose code is k or more.
                let (mut lo, mut hi) = (0.0f64, 1.0f64);
                for _ in 0..80 {
                    let mid = 0.5 * (lo + hi);
                    if (lighting.encode(mid) as u32) >= k {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                hi
            })
            .collect();
        let code = |x: f64, th: &[f64]| th.partition_point(|&t| t <= x) as u8;
        let start = (0..Self::BUCKETS)
            .map(|i| code(i as f64 / Self::BUCKETS as f64, &thresholds))
            .collect();
        Encoder { thresholds, start }
    }

    const BUCKETS: usize = 8192;

    fn encode(&self, x: f64) -> u8 {
        // Not above zero, or not a number.
        if x.is_nan() || x <= 0.0 {
            return 0;
        }
        if x >= 1.0 {
            return 255;
        }
        // The code at the bucket's start, then the thresholds inside the bucket (rarely
        // more than one).
        let mut c = self.start[((x * Self::BUCKETS as f64) as usize).min(Self::BUCKETS - 1)];
        while c < 255 && x >= self.thresholds[c as usize] {
            c += 1;
        }
        c
    }
}

fn srgb_to_linear(c: u8) -> f64 {
    let x = c as f64 / 255.0;
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb(x: f64) -> u8 {
    let x = x.clamp(0.0, 1.0);
    let y = if x <= 0.0031308 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (y * 255.0).round() as u8
}

/// The optical frame's pose in `base_footprint` for a robot state.
pub fn camera_pose(robot: &Robot, state: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
    let cam = robot.require_link("wide_stereo_optical_frame")?;
    let root = robot.require_link("base_footprint")?;
    Ok(robot.frame_pose(state, root, cam))
}

/// Renders `scene` from the head camera with the robot posed by the scene's state.
///
/// # Examples
/// ```
/// use pickplace::world::{Scene, camera::{render, Intrinsics}};
/// let scene = Scene::from_json(r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
///   "objects": [{"id": "can", "category": "can", "color": "red", "size": [0.07, 0.07, 0.12],
///                "xyz": [0.8, 0.0, 0.78]}], "state": {"torso_lift_joint": 0.2, "head_tilt_joint": 0.75}}"#).unwrap();
/// let f = render(&scene, &pickplace::kinematics::Robot::pr2(), Intrinsics::default()).unwrap();
/// assert!(f.labels.iter().any(|&l| l == 1));
/// ```
pub fn render(scene: &Scene, robot: &Robot, intr: Intrinsics) -> Result<Frame, KinematicsError> {
    render_lit(scene, robot, intr, &Lighting::default())
}

/// How [`render_lit`] lights and encodes the image. The default is [`render`]'s look: a
/// sun from above and to the left, ambient light, Lambertian shading, sRGB. The other
/// settings stand in for other renderers and rooms, to check that perception does not
/// depend on our look ([`Lighting::foreign`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    /// Direction towards the sun (`base_footprint`) [(0.3, 0.2, 1) normalised].
    pub sun: Vector3<f64>,
    /// The sun's diffuse strength [0.65].
    pub sun_strength: f64,
    /// Ambient light [0.35].
    pub ambient: f64,
    /// A point light (position, strength at 1.5 m, falling off with distance squared)
    /// [none].
    pub point: Option<(Point3<f64>, f64)>,
    /// Blinn-Phong highlight strength (white, exponent 40) [0].
    pub specular: f64,
    /// Objects cast shadows from the sun onto the table and each other [false].
    pub shadows: bool,
    /// The light's colour, per channel [1, 1, 1].
    pub tint: [f64; 3],
    /// Exposure [1].
    pub exposure: f64,
    /// Output encoding: `None` sRGB, `Some(g)` a plain power law 1/g [None].
    pub gamma: Option<f64>,
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            sun: Vector3::new(0.3, 0.2, 1.0).normalize(),
            sun_strength: 0.65,
            ambient: 0.35,
            point: None,
            specular: 0.0,
            shadows: false,
            tint: [1.0; 3],
            exposure: 1.0,
            gamma: None,
        }
    }
}

impl Lighting {
    /// A plausible other look, seeded: the sun anywhere 30 to 80 degrees up, ambient 0.15
    /// to 0.45, a tinted light, exposure 0.75 to 1.25, highlights, and by turns a lamp by
    /// the camera, cast shadows and a plain gamma 2.2 encoding.
    ///
    /// # Examples
    /// ```
    /// use pickplace::world::camera::Lighting;
    /// assert_ne!(Lighting::foreign(1), Lighting::default());
    /// assert_eq!(Lighting::foreign(1), Lighting::foreign(1));
    /// ```
    pub fn foreign(seed: u64) -> Lighting {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x006c_6967_6874);
        let el = rng.random_range(30f64..80.0).to_radians();
        let az = rng.random_range(0.0..std::f64::consts::TAU);
        let sun = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let t = |r: &mut rand_chacha::ChaCha8Rng| r.random_range(0.85..1.15);
        Lighting {
            sun,
            sun_strength: rng.random_range(0.5..0.9),
            ambient: rng.random_range(0.15..0.45),
            point: rng
                .random_bool(0.5)
                .then(|| (Point3::new(0.1, 0.0, 1.6), rng.random_range(0.2..0.5))),
            specular: rng.random_range(0.0..0.3),
            shadows: rng.random_bool(0.5),
            tint: [t(&mut rng), t(&mut rng), t(&mut rng)],
            exposure: rng.random_range(0.75..1.25),
            gamma: rng.random_bool(0.3).then_some(2.2),
        }
    }

    fn encode(&self, x: f64) -> u8 {
        match self.gamma {
            None => linear_to_srgb(x),
            Some(g) => (x.clamp(0.0, 1.0).powf(1.0 / g) * 255.0).round() as u8,
        }
    }
}

/// [`render`] under other light ([`Lighting`]).
pub fn render_lit(
    scene: &Scene,
    robot: &Robot,
    intr: Intrinsics,
    lighting: &Lighting,
) -> Result<Frame, KinematicsError> {
    let state = robot.state_from_map(scene.state.iter().map(|(k, v)| (k.as_str(), *v)))?;
    let x_world_cam = camera_pose(robot, &state)?;
    let x_cam_world = x_world_cam.inverse();
    let mut items: Vec<Item> = Vec::new();
    let project_rect = |corners: &[Point3<f64>]| -> Option<(usize, usize, usize, usize)> {
        let (mut u0, mut v0, mut u1, mut v1) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for c in corners {
            let p = x_cam_world * c;
            if p.z <= 0.05 {
                // Behind or at the camera: cover the whole image to stay conservative.
                return Some((0, 0, intr.width - 1, intr.height - 1));
            }
            let (u, v) = (intr.fx * p.x / p.z + intr.cx, intr.fy * p.y / p.z + intr.cy);
            u0 = u0.min(u);
            v0 = v0.min(v);
            u1 = u1.max(u);
            v1 = v1.max(v);
        }
        if u1 < 0.0 || v1 < 0.0 || u0 > intr.width as f64 - 1.0 || v0 > intr.height as f64 - 1.0 {
            return None;
        }
        let cl = |x: f64, n: usize| x.clamp(0.0, n as f64 - 1.0);
        Some((
            cl(u0.floor() - 1.0, intr.width) as usize,
            cl(v0.floor() - 1.0, intr.height) as usize,
            cl(u1.ceil() + 1.0, intr.width) as usize,
            cl(v1.ceil() + 1.0, intr.height) as usize,
        ))
    };
    let box_corners = |pose: &Isometry3<f64>, half: Vector3<f64>| -> Vec<Point3<f64>> {
        (0..8)
            .map(|i| {
                let s = Vector3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                );
                pose * Point3::from(half.component_mul(&s))
            })
            .collect()
    };
    let lin = |c: [u8; 3]| {
        [
            srgb_to_linear(c[0]),
            srgb_to_linear(c[1]),
            srgb_to_linear(c[2]),
        ]
    };
    // Table top (legs are not modelled).
    let t = &scene.table;
    let tpose = Isometry3::translation(t.xyz[0], t.xyz[1], t.xyz[2]);
    let thalf = Vector3::new(t.size[0], t.size[1], t.size[2]) * 0.5;
    if let Some(rect) = project_rect(&box_corners(&tpose, thalf)) {
        items.push(Item {
            shape: SharedShape::new(Cuboid::new(crate::collision::convert::vec_to_parry(&thalf))),
            pose: tpose,
            label: 0,
            rgb: lin(TABLE_RGB),
            rect,
            kind: Kind::Box(thalf),
            inv: tpose.inverse(),
        });
    }
    // Objects.
    for (i, o) in scene.objects.iter().enumerate() {
        let mesh = object_mesh(o.category, o.size);
        let verts: Vec<_> = mesh.vertices.iter().map(point_to_parry).collect();
        let Ok(shape) = SharedShape::trimesh(verts, mesh.triangles.clone()) else {
            continue;
        };
        let pose = o.pose();
        let half = Vector3::new(o.size[0], o.size[1], o.size[2]) * 0.5;
        if let Some(rect) = project_rect(&box_corners(&pose, half)) {
            let x_cam_obj = x_cam_world * pose;
            let cam: Vec<Vector3<f64>> = mesh
                .vertices
                .iter()
                .map(|v| (x_cam_obj * v).coords)
                .collect();
            // Rasterised when wholly in front of the camera, else ray cast.
            let kind = if cam.iter().all(|v| v.z > 0.05) {
                Kind::Mesh(
                    mesh.triangles
                        .iter()
                        .map(|t| t.map(|k| cam[k as usize]))
                        .collect(),
                )
            } else {
                Kind::Other
            };
            items.push(Item {
                shape,
                pose,
                label: (i + 1) as u16,
                rgb: lin(o.color.rgb()),
                rect,
                kind,
                inv: pose.inverse(),
            });
        }
    }
    // The robot's own links (occlusion by the arms), except the head the camera sits in.
    let mut ws = FkWorkspace::new(robot);
    robot.forward(&state, &mut ws);
    let head = robot.joint_id("head_pan_joint");
    let cam_origin = point_to_parry(&Point3::from(x_world_cam.translation.vector));
    for (li, l) in robot.links().iter().enumerate() {
        let on_head = head.is_some_and(|h| {
            robot
                .path(robot.root(), crate::kinematics::LinkId(li as u16))
                .is_ok_and(|p| p.contains(&h))
        });
        if on_head {
            continue;
        }
        for c in &l.collisions {
            let Some((shape, corr)) = crate::collision::convert::geometry_to_parry(&c.geometry)
            else {
                continue;
            };
            let pose = ws.poses[li] * c.origin * corr;
            let r = match &c.geometry {
                Geometry::Box { size } => size.norm() / 2.0,
                Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
                    radius + length / 2.0
                }
                Geometry::Sphere { radius } => *radius,
                Geometry::Convex { points } => {
                    points.iter().map(|p| p.coords.norm()).fold(0.0, f64::max)
                }
                Geometry::Mesh { .. } => continue,
            };
            if shape.contains_point(&pose_to_parry(&pose), cam_origin) {
                continue;
            }
            let frame = ws.poses[li] * c.origin;
            // The shape's own bounding box in its frame.
            let bound = match &c.geometry {
                Geometry::Box { size } => size * 0.5,
                Geometry::Cylinder { radius, length } => {
                    Vector3::new(*radius, *radius, length / 2.0)
                }
                _ => Vector3::repeat(r),
            };
            if let Some(rect) = project_rect(&box_corners(&frame, bound)) {
                let kind = match &c.geometry {
                    Geometry::Box { size } => Kind::Box(size * 0.5),
                    Geometry::Cylinder { radius, length } => Kind::Cylinder(*radius, length / 2.0),
                    _ => Kind::Other,
                };
                items.push(Item {
                    shape,
                    pose,
                    label: ROBOT_LABEL,
                    rgb: [0.3, 0.3, 0.32],
                    rect,
                    kind,
                    inv: frame.inverse(),
                });
            }
        }
    }
    let light = lighting.sun.normalize();
    // What casts shadows: the scene's objects (and the table), with bounding spheres.
    let casters: Vec<(&Item, Point3<f64>, f64)> = items
        .iter()
        .filter(|it| it.label != ROBOT_LABEL)
        .map(|it| {
            let aabb = it.shape.compute_aabb(&pose_to_parry(&it.pose));
            let c = aabb.center();
            let r = aabb.half_extents().length() as f64;
            (it, Point3::new(c.x as f64, c.y as f64, c.z as f64), r)
        })
        .collect();
    let shadowed = |p: &Point3<f64>, self_label: u16| -> bool {
        if !lighting.shadows {
            return false;
        }
        let o = p + light * 0.002;
        let ray = Ray::new(
            parry3d::math::Vector::new(o.x as f32, o.y as f32, o.z as f32),
            parry3d::math::Vector::new(light.x as f32, light.y as f32, light.z as f32),
        );
        casters.iter().any(|(it, c, r)| {
            // A ray that passes the bounding sphere by more than its radius misses.
            let v = c - o;
            let along = v.dot(&light);
            if along < -r || (v - light * along).norm() > *r {
                return false;
            }
            it.label != self_label
                && it
                    .shape
                    .cast_ray(&pose_to_parry(&it.pose), &ray, 5.0, true)
                    .is_some()
        })
    };
    let floor_rgb = lin([128, 128, 128]);
    let (w, h) = (intr.width, intr.height);
    let o = x_world_cam.translation.vector;
    let ray_of = |u: usize, v: usize| {
        x_world_cam.rotation
            * Vector3::new(
                (u as f64 - intr.cx) / intr.fx,
                (v as f64 - intr.cy) / intr.fy,
                1.0,
            )
    };
    // The nearest hit per pixel: ray parameter, normal, colour, label. The floor (z = 0),
    // the boxes, the cylinders and what parry casts, row by row in parallel; then the
    // object meshes rasterised into it.
    type Hit = (f64, Vector3<f64>, [f64; 3], u16);
    // Per item: the camera's origin in its frame and the rotation into it, as a matrix.
    let frames: Vec<(Vector3<f64>, nalgebra::Matrix3<f64>)> = items
        .iter()
        .map(|it| {
            (
                (it.inv * Point3::from(o)).coords,
                it.inv.rotation.to_rotation_matrix().into_inner(),
            )
        })
        .collect();
    let mut hits: Vec<Hit> = vec![(f64::INFINITY, Vector3::zeros(), [0.0; 3], 0); w * h];
    hits.par_chunks_mut(w).enumerate().for_each(|(v, out)| {
        let (items, frames) = (&items, &frames);
        // The items whose bounds span this row, less the rasterised meshes.
        let row: Vec<usize> = (0..items.len())
            .filter(|&k| {
                let (_, v0, _, v1) = items[k].rect;
                v >= v0 && v <= v1 && !matches!(items[k].kind, Kind::Mesh(_))
            })
            .collect();
        for (u, px) in out.iter_mut().enumerate() {
            let d = ray_of(u, v);
            let mut best: Hit = (f64::INFINITY, Vector3::zeros(), [0.0; 3], 0);
            if d.z < -1e-9 {
                best = (-o.z / d.z, Vector3::z(), floor_rgb, 0);
            }
            for &k in &row {
                let it = &items[k];
                let (u0, _, u1, _) = it.rect;
                if u < u0 || u > u1 {
                    continue;
                }
                let (lo, rot) = &frames[k];
                let hit = match &it.kind {
                    Kind::Mesh(_) => None,
                    Kind::Box(half) => {
                        ray_box(lo, &(rot * d), half).map(|(t, n)| (t, rot.tr_mul(&n)))
                    }
                    Kind::Cylinder(r, hl) => {
                        ray_cylinder(lo, &(rot * d), *r, *hl).map(|(t, n)| (t, rot.tr_mul(&n)))
                    }
                    Kind::Other => {
                        let ray = Ray::new(
                            parry3d::math::Vector::new(o.x as f32, o.y as f32, o.z as f32),
                            parry3d::math::Vector::new(d.x as f32, d.y as f32, d.z as f32),
                        );
                        let maxt = best.0.min(10.0) as f32;
                        it.shape
                            .cast_ray_and_get_normal(&pose_to_parry(&it.pose), &ray, maxt, true)
                            .map(|hit| {
                                (
                                    hit.time_of_impact as f64,
                                    Vector3::new(
                                        hit.normal.x as f64,
                                        hit.normal.y as f64,
                                        hit.normal.z as f64,
                                    ),
                                )
                            })
                    }
                };
                if let Some((t, n)) = hit
                    && t < best.0
                {
                    best = (t, n, it.rgb, it.label);
                }
            }
            *px = best;
        }
    });
    for it in &items {
        if let Kind::Mesh(tris) = &it.kind {
            rasterise(
                tris,
                &intr,
                &x_world_cam.rotation,
                it.rgb,
                it.label,
                &mut hits,
            );
        }
    }
    let encoder = Encoder::new(lighting);
    let mut frame = Frame {
        intrinsics: intr,
        pose: x_world_cam,
        rgb: vec![[0; 3]; w * h],
        depth: vec![0.0; w * h],
        labels: vec![0; w * h],
    };
    (&mut frame.rgb, &mut frame.depth, &mut frame.labels)
        .into_par_iter()
        .zip(hits.par_iter())
        .enumerate()
        .for_each(
            |(k, ((rgb_out, depth_out, label_out), &(tt, n, rgb, label)))| {
                if !tt.is_finite() {
                    return;
                }
                let d = ray_of(k % w, k / w);
                let n = if n.dot(&d) > 0.0 { -n } else { n };
                let n = n.normalize();
                let hit = Point3::from(o + d * tt);
                let sun = if shadowed(&hit, label) {
                    0.0
                } else {
                    lighting.sun_strength * n.dot(&light).max(0.0)
                };
                let mut shade = lighting.ambient + sun;
                let mut glint = 0.0;
                if let Some((lp, strength)) = lighting.point {
                    let to = lp - hit;
                    let r2 = to.norm_squared().max(1e-6);
                    shade += strength * (2.25 / r2) * n.dot(&(to / r2.sqrt())).max(0.0);
                }
                if lighting.specular > 0.0 && sun > 0.0 {
                    let half = (light - d.normalize()).normalize();
                    glint = lighting.specular * n.dot(&half).max(0.0).powi(40);
                }
                let e = lighting.exposure;
                let tint = lighting.tint;
                // The ray direction has unit optical z, so its parameter is the depth.
                let z = tt;
                let depth = if (0.3..=4.0).contains(&z) {
                    z as f32
                } else {
                    0.0
                };
                *rgb_out =
                    [0, 1, 2].map(|c| encoder.encode(e * tint[c] * (rgb[c] * shade + glint)));
                *depth_out = depth;
                *label_out = label;
            },
        );
    Ok(frame)
}

impl Frame {
    /// The world point seen at pixel (u, v), when it has a depth reading.
    pub fn point(&self, u: usize, v: usize) -> Option<Point3<f64>> {
        let i = &self.intrinsics;
        let z = self.depth[v * i.width + u] as f64;
        (z > 0.0).then(|| {
            self.pose
                * Point3::new(
                    (u as f64 - i.cx) / i.fx * z,
                    (v as f64 - i.cy) / i.fy * z,
                    z,
                )
        })
    }
}

impl Frame {
    /// Kinect-like depth noise, seeded: error growing with distance squared
    /// (sigma = 1.5 mm * z^2), quantisation to 1 mm, and dropped pixels at depth edges.
    pub fn add_kinect_noise(&mut self, seed: u64) {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (w, h) = (self.intrinsics.width, self.intrinsics.height);
        let orig = self.depth.clone();
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let z = orig[i];
                if z <= 0.0 {
                    continue;
                }
                let edge = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .any(|(du, dv)| {
                        let (uu, vv) = (u as i64 + du, v as i64 + dv);
                        uu >= 0 && vv >= 0 && (uu as usize) < w && (vv as usize) < h && {
                            let o = orig[vv as usize * w + uu as usize];
                            o <= 0.0 || (o - z).abs() > 0.03
                        }
                    });
                if edge && rng.random_bool(0.5) {
                    self.depth[i] = 0.0;
                    continue;
                }
                // Box-Muller.
                let (a, b): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
                let n = (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos();
                let zz = z as f64 + n * 0.0015 * (z as f64) * (z as f64);
                self.depth[i] = ((zz * 1000.0).round() / 1000.0) as f32;
            }
        }
    }

    /// Every pixel's [`Frame::point`], row by row (`None` where the depth is missing).
    ///
    /// # Examples
    /// ```
    /// use pickplace::kinematics::Robot;
    /// use pickplace::world::camera::{Intrinsics, render};
    /// use pickplace::world::scenes::random_scene;
    /// let robot = Robot::pr2();
    /// let f = render(&random_scene(1, 0.03), &robot, Intrinsics::default()).unwrap();
    /// let pts = f.points();
    /// assert_eq!(pts.len(), f.depth.len());
    /// assert_eq!(pts[1000], f.point(1000 % f.intrinsics.width, 1000 / f.intrinsics.width));
    /// ```
    pub fn points(&self) -> Vec<Option<Point3<f64>>> {
        let w = self.intrinsics.width;
        (0..self.depth.len())
            .map(|i| self.point(i % w, i / w))
            .collect()
    }

    /// Unit normals per pixel from neighbouring depth points, facing the camera (zero
    /// where a neighbour is missing).
    pub fn normals(&self) -> Vec<Vector3<f64>> {
        self.normals_of(&self.points())
    }

    /// [`Frame::normals`] from the frame's [`Frame::points`], computed once.
    ///
    /// # Examples
    /// ```
    /// use pickplace::kinematics::Robot;
    /// use pickplace::world::camera::{Intrinsics, render};
    /// use pickplace::world::scenes::random_scene;
    /// let robot = Robot::pr2();
    /// let f = render(&random_scene(2, 0.03), &robot, Intrinsics::default()).unwrap();
    /// let pts = f.points();
    /// let n = f.normals_of(&pts);
    /// assert_eq!(n, f.normals());
    /// // Unit where the pixel and its right and lower neighbours have depth, else zero.
    /// assert!(n.iter().all(|v| v.norm() == 0.0 || (v.norm() - 1.0).abs() < 1e-9));
    /// ```
    ///
    /// # Panics
    /// When `points` is not one entry per pixel.
    pub fn normals_of(&self, points: &[Option<Point3<f64>>]) -> Vec<Vector3<f64>> {
        let (w, h) = (self.intrinsics.width, self.intrinsics.height);
        assert_eq!(points.len(), w * h, "one point per pixel");
        let mut out = vec![Vector3::zeros(); w * h];
        let cam = self.pose.translation.vector;
        for v in 0..h.saturating_sub(1) {
            for u in 0..w.saturating_sub(1) {
                let i = v * w + u;
                let (Some(p), Some(r), Some(d)) = (points[i], points[i + 1], points[i + w]) else {
                    continue;
                };
                let n = (r - p).cross(&(d - p));
                if n.norm() < 1e-12 {
                    continue;
                }
                let mut n = n.normalize();
                if n.dot(&(cam - p.coords)) < 0.0 {
                    n = -n;
                }
                out[v * w + u] = n;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_encoder_gives_the_formula_s_codes() {
        for lighting in [
            Lighting::default(),
            Lighting {
                gamma: Some(2.2),
                ..Lighting::default()
            },
        ] {
            let enc = Encoder::new(&lighting);
            let mut x = -0.1;
            while x < 1.1 {
                assert_eq!(enc.encode(x), lighting.encode(x), "{x}");
                x += 1.3e-5;
            }
            // Either side of every boundary.
            for &t in &enc.thresholds {
                for y in [t, t.next_down(), t.next_up()] {
                    assert_eq!(enc.encode(y), lighting.encode(y), "{y}");
                }
            }
            assert_eq!(enc.encode(f64::NAN), lighting.encode(f64::NAN));
        }
    }

    #[test]
    fn closed_form_boxes_and_cylinders_meet_rays_where_parry_does() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..4000 {
            let half = Vector3::new(
                rng.random_range(0.02..0.3),
                rng.random_range(0.02..0.3),
                rng.random_range(0.02..0.3),
            );
            let o = Vector3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ) * 1.5;
            let aim = Vector3::new(
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
            );
            let d = aim - o;
            let ray = Ray::new(
                parry3d::math::Vector::new(o.x as f32, o.y as f32, o.z as f32),
                parry3d::math::Vector::new(d.x as f32, d.y as f32, d.z as f32),
            );
            let id = pose_to_parry(&Isometry3::identity());
            // A box.
            let cuboid = Cuboid::new(crate::collision::convert::vec_to_parry(&half));
            let ours = ray_box(&o, &d, &half);
            let theirs =
                parry3d::query::RayCast::cast_ray_and_get_normal(&cuboid, &id, &ray, 10.0, true);
            // The cylinder of radius half.x and half length half.z about z. (Parry's
            // cylinder is a support-map cast that puts its caps up to a centimetre off, so
            // ours is checked against the first inside point found by marching the ray.)
            let ours_c = ray_cylinder(&o, &d, half.x, half.z);
            let inside = |t: f64| {
                let q = o + d * t;
                q.x.hypot(q.y) <= half.x && q.z.abs() <= half.z
            };
            let step = 2e-4 / d.norm();
            let marched = (!inside(0.0))
                .then(|| (1..20_000).map(|k| k as f64 * step).find(|&t| inside(t)))
                .flatten();
            match (ours_c, marched) {
                (Some((t, _)), Some(m)) => assert!(t <= m && m - t <= step * 1.01, "{t} {m}"),
                (None, None) => {}
                (a, b) => panic!("cylinder: ours {a:?}, marched {b:?}"),
            }
            // Ours lies on the cylinder's surface, and just before it is outside.
            if let Some((t, _)) = ours_c {
                let (q, p) = (o + d * t, o + d * (t - 1e-6));
                let on_side = (q.x.hypot(q.y) - half.x).abs() < 1e-9 && q.z.abs() <= half.z + 1e-9;
                let on_cap = (q.z.abs() - half.z).abs() < 1e-9 && q.x.hypot(q.y) <= half.x + 1e-9;
                assert!(on_side || on_cap, "{:?}", q.as_slice());
                assert!(p.x.hypot(p.y) > half.x || p.z.abs() > half.z);
            }
            for (a, b, tol) in [(ours, theirs, 1e-4)] {
                match (a, b) {
                    (Some((t, n)), Some(hit)) if hit.time_of_impact > 0.0 => {
                        hits += 1;
                        let dt = (t - hit.time_of_impact as f64).abs() * d.norm();
                        assert!(dt < tol, "{t} {hit:?}");
                        let hn = Vector3::new(
                            hit.normal.x as f64,
                            hit.normal.y as f64,
                            hit.normal.z as f64,
                        );
                        assert!(dt > 1e-5 || n.dot(&hn) > 0.99, "{n} {hn}");
                    }
                    (None, None) => misses += 1,
                    // The camera inside a shape is skipped by the renderer.
                    (None, Some(hit)) if hit.time_of_impact == 0.0 => {}
                    (a, b) => {
                        // Grazing rays may go either way in single precision.
                        let t = a.map(|a| a.0).or(b.map(|b| b.time_of_impact as f64));
                        let q = o + d * t.unwrap_or(0.0);
                        let edge = (q.x.abs() - half.x).abs().min((q.y.abs() - half.y).abs()) < tol
                            || (q.z.abs() - half.z).abs() < tol
                            || (q.x.hypot(q.y) - half.x).abs() < tol;
                        assert!(
                            edge,
                            "ours {a:?} parry {b:?} at {:?} of {:?}",
                            q.as_slice(),
                            half.as_slice()
                        );
                    }
                }
            }
        }
        assert!(hits > 1000 && misses > 1000, "{hits} {misses}");
    }

    #[test]
    fn rasterised_meshes_are_what_ray_casts_see() {
        let intr = Intrinsics::default();
        let pose = Isometry3::translation(0.04, -0.02, 0.9)
            * nalgebra::UnitQuaternion::from_euler_angles(-1.1, 0.2, 0.7);
        for cat in [super::super::Category::Mug, super::super::Category::Bowl] {
            let mesh = object_mesh(cat, [0.1, 0.09, 0.11]);
            let tris: Vec<[Vector3<f64>; 3]> = mesh
                .triangles
                .iter()
                .map(|t| t.map(|k| (pose * mesh.vertices[k as usize]).coords))
                .collect();
            let mut buf = vec![(f64::INFINITY, Vector3::zeros(), [0.0; 3], 0u16); 640 * 480];
            rasterise(
                &tris,
                &intr,
                &nalgebra::UnitQuaternion::identity(),
                [1.0; 3],
                1,
                &mut buf,
            );
            let verts: Vec<_> = mesh.vertices.iter().map(point_to_parry).collect();
            let shape = SharedShape::trimesh(verts, mesh.triangles.clone()).unwrap();
            let (mut same, mut n) = (0, 0);
            for v in (140..340).step_by(2) {
                for u in (220..420).step_by(2) {
                    let d = Vector3::new(
                        (u as f64 - intr.cx) / intr.fx,
                        (v as f64 - intr.cy) / intr.fy,
                        1.0,
                    );
                    let ray = Ray::new(
                        parry3d::math::Vector::new(0.0, 0.0, 0.0),
                        parry3d::math::Vector::new(d.x as f32, d.y as f32, d.z as f32),
                    );
                    let cast = shape.cast_ray(&pose_to_parry(&pose), &ray, 10.0, true);
                    let ours = buf[v * 640 + u].0;
                    n += 1;
                    match cast {
                        Some(t) if ours.is_finite() => {
                            assert!((t as f64 - ours).abs() < 1e-4, "{u} {v}: {t} {ours}");
                            same += 1;
                        }
                        None if !ours.is_finite() => same += 1,
                        _ => {}
                    }
                }
            }
            // Only pixels whose ray grazes an edge may disagree.
            assert!(same * 1000 >= n * 998, "{same} of {n}");
        }
    }
}
