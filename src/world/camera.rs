//! The simulated head camera: the contract's RGB-D camera at `wide_stereo_optical_frame`
//! (z forward, x right, y down), rendering RGB (Lambertian shading), depth and instance
//! masks by ray casting the table, the floor, the objects and the robot's own links.
//! Rows render in parallel (rayon); each shape is only tested inside its projected bounds.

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
            items.push(Item {
                shape,
                pose,
                label: (i + 1) as u16,
                rgb: lin(o.color.rgb()),
                rect,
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
                Geometry::Mesh { .. } => continue,
            };
            if shape.contains_point(&pose_to_parry(&pose), cam_origin) {
                continue;
            }
            if let Some(rect) =
                project_rect(&box_corners(&(ws.poses[li] * c.origin), Vector3::repeat(r)))
            {
                items.push(Item {
                    shape,
                    pose,
                    label: ROBOT_LABEL,
                    rgb: [0.3, 0.3, 0.32],
                    rect,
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
    let rows: Vec<Vec<([u8; 3], f32, u16)>> = (0..h)
        .into_par_iter()
        .map(|v| {
            let mut row = Vec::with_capacity(w);
            for u in 0..w {
                let d_cam = Vector3::new(
                    (u as f64 - intr.cx) / intr.fx,
                    (v as f64 - intr.cy) / intr.fy,
                    1.0,
                );
                let d = x_world_cam.rotation * d_cam;
                let o = x_world_cam.translation.vector;
                // Floor z = 0.
                let mut best: Option<(f64, Vector3<f64>, [f64; 3], u16)> = None;
                if d.z < -1e-9 {
                    let tt = -o.z / d.z;
                    best = Some((tt, Vector3::z(), floor_rgb, 0));
                }
                let ray = Ray::new(
                    parry3d::math::Vector::new(o.x as f32, o.y as f32, o.z as f32),
                    parry3d::math::Vector::new(d.x as f32, d.y as f32, d.z as f32),
                );
                for it in &items {
                    let (u0, v0, u1, v1) = it.rect;
                    if u < u0 || u > u1 || v < v0 || v > v1 {
                        continue;
                    }
                    let maxt = best.map_or(10.0, |b| b.0) as f32;
                    if let Some(hit) =
                        it.shape
                            .cast_ray_and_get_normal(&pose_to_parry(&it.pose), &ray, maxt, true)
                    {
                        let tt = hit.time_of_impact as f64;
                        if best.is_none_or(|b| tt < b.0) {
                            let n = Vector3::new(
                                hit.normal.x as f64,
                                hit.normal.y as f64,
                                hit.normal.z as f64,
                            );
                            best = Some((tt, n, it.rgb, it.label));
                        }
                    }
                }
                row.push(match best {
                    Some((tt, n, rgb, label)) => {
                        let n = if n.dot(&d) > 0.0 { -n } else { n };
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
                        (
                            [0, 1, 2]
                                .map(|k| lighting.encode(e * tint[k] * (rgb[k] * shade + glint))),
                            depth,
                            label,
                        )
                    }
                    None => ([0, 0, 0], 0.0, 0),
                });
            }
            row
        })
        .collect();
    let mut frame = Frame {
        intrinsics: intr,
        pose: x_world_cam,
        rgb: Vec::with_capacity(w * h),
        depth: Vec::with_capacity(w * h),
        labels: Vec::with_capacity(w * h),
    };
    for row in rows {
        for (c, d, l) in row {
            frame.rgb.push(c);
            frame.depth.push(d);
            frame.labels.push(l);
        }
    }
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

    /// Unit normals per pixel from neighbouring depth points, facing the camera (zero
    /// where a neighbour is missing).
    pub fn normals(&self) -> Vec<Vector3<f64>> {
        let (w, h) = (self.intrinsics.width, self.intrinsics.height);
        let mut out = vec![Vector3::zeros(); w * h];
        let cam = self.pose.translation.vector;
        for v in 0..h.saturating_sub(1) {
            for u in 0..w.saturating_sub(1) {
                let (Some(p), Some(r), Some(d)) =
                    (self.point(u, v), self.point(u + 1, v), self.point(u, v + 1))
                else {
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
