//! Rigid-body physics of the tabletop with rapier3d: the table as a fixed box, every
//! object as a dynamic body shaped like its model ([`super::models::object_mesh`]) with a
//! plausible mass and friction, stepped until everything rests. Deterministic: the same
//! scene gives the same poses, step for step.
//!
//! Convex objects (blocks, balls, cans, cups, bottles, plates) collide as the convex hull
//! of their model; the others (bowls and boxes with real walls, mugs with their handle,
//! curved bananas) as a convex decomposition of it, computed once per category on the
//! nominal model and scaled to each object's size.
//!
//! Entry points: [`Physics::new`], [`Physics::settle`], [`Physics::apply`].
//!
//! ```
//! use pickplace::world::Scene;
//! use pickplace::world::physics::{Physics, PhysicsOptions};
//! // A block released 3 cm above the table falls, settles and stays.
//! let mut scene = Scene::from_json(r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
//!   "objects": [{"id": "b", "category": "block", "color": "red", "size": [0.05, 0.05, 0.05], "xyz": [0.8, 0.0, 0.745]}],
//!   "state": {}}"#).unwrap();
//! scene.objects[0].xyz[2] += 0.03;
//! let mut physics = Physics::new(&scene, &PhysicsOptions::default()).unwrap();
//! let rest = physics.settle();
//! assert!(rest.settled && rest.time < 2.0);
//! physics.apply(&mut scene);
//! assert!((scene.objects[0].xyz[2] - 0.745).abs() < 0.002);
//! ```

use std::sync::OnceLock;

use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d::prelude::{
    ColliderBuilder, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle, SharedShape,
};
use thiserror::Error;

use super::models::object_mesh;
use super::{Category, Scene, SceneObject};
use crate::collision::convert::{pose_from_parry, pose_to_parry, vec_from_parry, vec_to_parry};

/// Why a physics world could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PhysicsError {
    /// The scene is not one physics can start from.
    #[error("scene: {0}")]
    Scene(String),
    /// The options make no sense.
    #[error("options: {0}")]
    Options(String),
}

/// How the world is simulated.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicsOptions {
    /// Time step (s) [1/240].
    pub dt: f64,
    /// Longest simulated time [`Physics::settle`] waits for rest (s) [3].
    pub max_time: f64,
    /// Speed below which a point of a body counts as at rest (m/s) [0.002].
    pub rest_speed: f64,
    /// How long every body must stay at rest to count as settled (s) [0.1].
    pub rest_time: f64,
    /// Friction coefficient of every contact [0.7].
    pub friction: f64,
    /// Density of the objects' solid (kg/m^3) [600]: a full can of 7 cm by 12 cm weighs
    /// about 0.3 kg, a box's thin walls much less.
    pub density: f64,
    /// Angular damping (1/s) [4]: the rolling resistance a rigid solver lacks, so that a
    /// round-bottomed bowl stops rocking and a ball stops rolling as real ones do.
    pub angular_damping: f64,
    /// Linear damping (1/s) [0.5].
    pub linear_damping: f64,
}

impl Default for PhysicsOptions {
    fn default() -> Self {
        PhysicsOptions {
            dt: 1.0 / 240.0,
            max_time: 3.0,
            rest_speed: 0.002,
            rest_time: 0.1,
            friction: 0.7,
            density: 600.0,
            angular_damping: 4.0,
            linear_damping: 0.5,
        }
    }
}

/// What [`Physics::settle`] reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settle {
    /// Every body rested for [`PhysicsOptions::rest_time`].
    pub settled: bool,
    /// Simulated time when it settled, or when it gave up (s).
    pub time: f64,
    /// Fastest point speed of any body at the end (m/s), over its farthest corner.
    pub max_speed: f64,
}

/// A tabletop in rapier3d: the table fixed, one dynamic body per scene object, in order.
pub struct Physics {
    world: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    reach: Vec<f64>,
    opts: PhysicsOptions,
    time: f64,
}

impl std::fmt::Debug for Physics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Physics")
            .field("bodies", &self.bodies.len())
            .field("time", &self.time)
            .finish()
    }
}

/// Convex parts of the nominal model of a non-convex category (0.1 m cube bounding box),
/// computed once.
fn nominal_parts(category: Category) -> &'static [Vec<Point3<f64>>] {
    static PARTS: OnceLock<Vec<Vec<Vec<Point3<f64>>>>> = OnceLock::new();
    let all = PARTS.get_or_init(|| {
        Category::ALL
            .iter()
            .map(|&c| {
                if !concave(c) {
                    return Vec::new();
                }
                let m = object_mesh(c, [0.1; 3]);
                let verts: Vec<_> = m.vertices.iter().map(|p| vec_to_parry(&p.coords)).collect();
                let shape = SharedShape::convex_decomposition(&verts, &m.triangles);
                let Some(compound) = shape.as_compound() else {
                    return vec![m.vertices.clone()];
                };
                compound
                    .shapes()
                    .iter()
                    .filter_map(|(pose, part)| {
                        let hull = part.as_convex_polyhedron()?;
                        let x = pose_from_parry(pose);
                        Some(
                            hull.points()
                                .iter()
                                .map(|p| x * Point3::from(vec_from_parry(p)))
                                .collect(),
                        )
                    })
                    .collect()
            })
            .collect()
    });
    &all[category as usize]
}

/// Rotation taking parry's y-aligned cylinders to z.
fn up_q() -> nalgebra::UnitQuaternion<f64> {
    nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
}

fn concave(c: Category) -> bool {
    matches!(c, Category::Box)
}

/// Points of a solid of revolution with `n` sides through the profile points `(r, z)` of
/// a model whose profile spans radius `rmax` and height `zmax`, fitted to `size` as
/// [`object_mesh`] fits it (its box centred at the origin).
fn rings(
    profile: &[(f64, f64)],
    rmax: f64,
    zmax: f64,
    size: [f64; 3],
    n: usize,
) -> Vec<Point3<f64>> {
    let mut out = Vec::new();
    for &(r, z) in profile {
        for k in 0..n {
            let a = std::f64::consts::TAU * (k as f64 + 0.5) / n as f64;
            out.push(Point3::new(
                r / rmax * size[0] / 2.0 * a.cos(),
                r / rmax * size[1] / 2.0 * a.sin(),
                (z / zmax - 0.5) * size[2],
            ));
        }
    }
    out
}

/// The shape whose mass an object of `category` has when that is not its collision
/// shape's: a mug's body alone. A solid handle as dense as the solid body would put the
/// centre of mass off the body's axis, where a real mug's thin shell does not, and the mug
/// rocks on the cylinder's contact and walks across the table.
fn object_mass_shape(category: Category, size: [f64; 3]) -> Option<SharedShape> {
    (category == Category::Mug).then(|| {
        let (sx, sy) = (size[0] / 0.107, size[1] / 0.08);
        let body = Isometry3::translation(-0.0135 * sx, 0.0, 0.0)
            * Isometry3::from_parts(nalgebra::Translation3::identity(), up_q());
        SharedShape::compound(vec![(
            pose_to_parry(&body),
            SharedShape::cylinder(size[2] as f32 / 2.0, (0.04 * sx.min(sy)) as f32),
        )])
    })
}

/// The collision shape of an object of `category` and `size`, in its box frame: round
/// bodies from few-sided rings (a hull of a finely tessellated surface of revolution
/// makes the contact solver creep), a bowl as bands of its shell on a small flat foot,
/// the rest as a convex decomposition of the model.
fn object_shape(category: Category, size: [f64; 3]) -> Option<SharedShape> {
    let hull = |pts: &[Point3<f64>]| {
        let v: Vec<_> = pts.iter().map(|p| vec_to_parry(&p.coords)).collect();
        SharedShape::convex_hull(&v)
    };
    let id = pose_to_parry(&Isometry3::identity());
    let up = pose_to_parry(&Isometry3::from_parts(
        nalgebra::Translation3::identity(),
        nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    ));
    let r = 0.25 * (size[0] + size[1]);
    let w = 0.006;
    // A z-aligned cylinder of radius `r0` times the object's, from height fraction `z0` to
    // `z1` of its box.
    let cyl = |r0: f64, z0: f64, z1: f64| {
        let pose = Isometry3::translation(0.0, 0.0, ((z0 + z1) / 2.0 - 0.5) * size[2])
            * Isometry3::from_parts(nalgebra::Translation3::identity(), up_q());
        (
            pose_to_parry(&pose),
            SharedShape::cylinder(((z1 - z0) / 2.0 * size[2]) as f32, (r0 * r) as f32),
        )
    };
    Some(match category {
        Category::Block => SharedShape::cuboid(
            size[0] as f32 / 2.0,
            size[1] as f32 / 2.0,
            size[2] as f32 / 2.0,
        ),
        Category::Ball => SharedShape::ball(0.5 * size[0].min(size[1]).min(size[2]) as f32),
        Category::Can | Category::Plate => SharedShape::compound(vec![(
            up,
            SharedShape::cylinder(size[2] as f32 / 2.0, r as f32),
        )]),
        // Stacked cylinders (a hull of rings would creep on the table).
        Category::Cup => {
            // Radius 0.7 at the base to 1 at the rim, in thirds.
            SharedShape::compound(vec![
                cyl(0.75, 0.0, 1.0 / 3.0),
                cyl(0.85, 1.0 / 3.0, 2.0 / 3.0),
                cyl(0.95, 2.0 / 3.0, 1.0),
            ])
        }
        Category::Bottle => SharedShape::compound(vec![
            cyl(1.0, 0.0, 0.6),
            cyl(0.75, 0.6, 0.72),
            cyl(0.5, 0.72, 0.8),
            cyl(0.34, 0.8, 1.0),
        ]),
        // The body as a cylinder off the box's centre, the handle as a bar on +x, as
        // [`object_mesh`] shapes them (x from -0.04 to 0.067, y within 0.04, 0.1 high).
        Category::Mug => {
            let (sx, sy, sz) = (size[0] / 0.107, size[1] / 0.08, size[2] / 0.1);
            let body = Isometry3::translation(-0.0135 * sx, 0.0, 0.0)
                * Isometry3::from_parts(nalgebra::Translation3::identity(), up_q());
            let handle = Isometry3::translation((0.0535 - 0.0135) * sx, 0.0, 0.0);
            SharedShape::compound(vec![
                (
                    pose_to_parry(&body),
                    SharedShape::cylinder(size[2] as f32 / 2.0, (0.04 * sx.min(sy)) as f32),
                ),
                (
                    pose_to_parry(&handle),
                    SharedShape::cuboid(
                        (0.0135 * sx) as f32,
                        (0.007 * sy) as f32,
                        (0.03 * sz) as f32,
                    ),
                ),
            ])
        }
        // A chain of capsules along the arc, as thick as the tapered body is high (the
        // model's tube on a circular arc in the xy plane, fitted to the size).
        Category::Banana => {
            let path = |a: f64| Vector3::new(0.5 * a.sin(), 0.5 * (1.0 - a.cos()), 0.0);
            let radius = |t: f64| 0.02 + 0.05 * (std::f64::consts::PI * t).sin();
            // The nominal tube's bounding box, as the model's fitting sees it.
            let (mut lo, mut hi) = (Vector3::repeat(f64::MAX), Vector3::repeat(f64::MIN));
            for i in 0..=48 {
                let t = i as f64 / 48.0;
                let a = -0.6 + 1.2 * t;
                let n = Vector3::new(-a.sin(), a.cos(), 0.0);
                for k in 0..32 {
                    let th = std::f64::consts::TAU * k as f64 / 32.0;
                    let q = path(a) + radius(t) * (th.cos() * n + th.sin() * Vector3::z());
                    lo = lo.inf(&q);
                    hi = hi.sup(&q);
                }
            }
            let (c, ext) = ((lo + hi) / 2.0, hi - lo);
            let scale = Vector3::new(size[0] / ext.x, size[1] / ext.y, size[2] / ext.z);
            let fit = |q: Vector3<f64>| (q - c).component_mul(&scale);
            let pieces = 8;
            let parts: Vec<_> = (0..pieces)
                .map(|i| {
                    let (t0, t1) = (i as f64 / pieces as f64, (i + 1) as f64 / pieces as f64);
                    let (a0, a1) = (-0.6 + 1.2 * t0, -0.6 + 1.2 * t1);
                    let r = radius((t0 + t1) / 2.0) * scale.z;
                    (
                        id,
                        SharedShape::capsule(
                            vec_to_parry(&fit(path(a0))),
                            vec_to_parry(&fit(path(a1))),
                            r as f32,
                        ),
                    )
                })
                .collect();
            SharedShape::compound(parts)
        }
        Category::Bowl => {
            // The shell from FOOT degrees up in three bands of twelve sectors, and the cap
            // under it as a solid foot, flat at the bottom.
            const FOOT: f64 = 35.0;
            let at = |a: f64, inner: bool| {
                let rr = if inner { 0.05 - w } else { 0.05 };
                (rr * a.sin(), 0.05 - rr * a.cos())
            };
            let deg = |d: f64| d.to_radians();
            let mut parts = Vec::new();
            let foot_r = at(deg(FOOT), false).0 / 0.05 * r;
            let foot_h = (w / 0.05 * size[2]).max(at(deg(FOOT), false).1 / 0.05 * size[2]);
            parts.push((
                pose_to_parry(
                    &(Isometry3::translation(0.0, 0.0, foot_h / 2.0 - size[2] / 2.0)
                        * Isometry3::from_parts(nalgebra::Translation3::identity(), up_q())),
                ),
                SharedShape::cylinder((foot_h / 2.0) as f32, foot_r as f32),
            ));
            let n = 12;
            for band in [[FOOT, 48.0], [48.0, 69.0], [69.0, 90.0]] {
                let prof: Vec<(f64, f64)> = [band[0], (band[0] + band[1]) / 2.0, band[1]]
                    .iter()
                    .flat_map(|&d| [at(deg(d), false), at(deg(d), true)])
                    .collect();
                let all = rings(&prof, 0.05, 0.05, size, 4 * n);
                // One piece per sector: its two edge angles (and the middle) of every ring.
                for k in 0..n {
                    let pts: Vec<Point3<f64>> = (0..prof.len())
                        .flat_map(|j| (0..=4).map(move |e| (j, (4 * k + e) % (4 * n))))
                        .map(|(j, e)| all[j * 4 * n + e])
                        .collect();
                    parts.push((id, hull(&pts)?));
                }
            }
            SharedShape::compound(parts)
        }
        _ => {
            let scale = Vector3::new(size[0], size[1], size[2]) / 0.1;
            let parts: Vec<_> = nominal_parts(category)
                .iter()
                .filter_map(|pts| {
                    let scaled: Vec<Point3<f64>> = pts
                        .iter()
                        .map(|p| Point3::from(p.coords.component_mul(&scale)))
                        .collect();
                    hull(&scaled).map(|s| (id, s))
                })
                .collect();
            if parts.is_empty() {
                return None;
            }
            SharedShape::compound(parts)
        }
    })
}

impl Physics {
    /// The world of `scene`: its table and objects as they stand (yaw only, upright).
    pub fn new(scene: &Scene, opts: &PhysicsOptions) -> Result<Physics, PhysicsError> {
        if !(opts.dt > 0.0 && opts.dt <= 0.05 && opts.max_time >= 0.0 && opts.rest_speed > 0.0)
            || !(opts.friction >= 0.0 && opts.density > 0.0 && opts.rest_time >= 0.0)
        {
            return Err(PhysicsError::Options(format!("{opts:?}")));
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&scene.table.size) || !finite(&scene.table.xyz) {
            return Err(PhysicsError::Scene("the table is not finite".into()));
        }
        let mut world = PhysicsWorld::new();
        world.gravity = vec_to_parry(&Vector3::new(0.0, 0.0, -9.81));
        world.integration_parameters.dt = opts.dt as f32;
        // No merging of a pair's manifolds that share a normal: a bowl's compound meets the
        // table with its foot and, within the prediction distance, its lowest shell band;
        // merged, the foot's contacts gave way under a ball set into it, the foot sank 9 mm
        // into the table and the pair never came to rest (seeds 6000153, 7000187).
        world.integration_parameters.contact_clustering = false;
        let t = &scene.table;
        let table = RigidBodyBuilder::fixed().translation(vec_to_parry(&Vector3::from(t.xyz)));
        let table_collider = ColliderBuilder::cuboid(
            t.size[0] as f32 / 2.0,
            t.size[1] as f32 / 2.0,
            t.size[2] as f32 / 2.0,
        )
        .friction(opts.friction as f32);
        world.insert(table, table_collider);
        let mut bodies = Vec::new();
        let mut reach = Vec::new();
        for o in &scene.objects {
            if !finite(&o.xyz) || !finite(&o.size) || !o.yaw.is_finite() {
                return Err(PhysicsError::Scene(format!(
                    "object `{}` is not finite",
                    o.id
                )));
            }
            if o.size.iter().any(|s| *s <= 0.0) {
                return Err(PhysicsError::Scene(format!(
                    "object `{}` has no size",
                    o.id
                )));
            }
            let shape = object_shape(o.category, o.size).ok_or_else(|| {
                PhysicsError::Scene(format!("object `{}`: no collision shape", o.id))
            })?;
            let body = RigidBodyBuilder::dynamic()
                .pose(pose_to_parry(&o.pose()))
                .angular_damping(opts.angular_damping as f32)
                .linear_damping(opts.linear_damping as f32)
                .ccd_enabled(true);
            let collider = ColliderBuilder::new(shape).friction(opts.friction as f32);
            let collider = match object_mass_shape(o.category, o.size) {
                Some(m) => collider.mass_properties(m.mass_properties(opts.density as f32)),
                None => collider.density(opts.density as f32),
            };
            let (h, _) = world.insert(body, collider);
            bodies.push(h);
            reach.push(0.5 * Vector3::from(o.size).norm());
        }
        Ok(Physics {
            world,
            bodies,
            reach,
            opts: opts.clone(),
            time: 0.0,
        })
    }

    /// One time step.
    pub fn step(&mut self) {
        self.world.step();
        self.time += self.opts.dt;
    }

    /// Simulated time so far (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Fastest point speed of any body (m/s): its centre's speed plus its spin times its
    /// farthest corner.
    pub fn max_speed(&self) -> f64 {
        (0..self.bodies.len())
            .map(|i| self.speed(i))
            .fold(0.0, f64::max)
    }

    /// Object `i`'s fastest point speed (m/s), as [`Physics::max_speed`] measures it.
    pub fn speed(&self, i: usize) -> f64 {
        let b = &self.world.bodies[self.bodies[i]];
        let v = vec_from_parry(&b.linvel()).norm();
        let w = vec_from_parry(&b.angvel()).norm();
        v + w * self.reach[i]
    }

    /// Steps until every body has rested for [`PhysicsOptions::rest_time`] (its fastest
    /// point slower than [`PhysicsOptions::rest_speed`]), or until
    /// [`PhysicsOptions::max_time`] more has passed.
    pub fn settle(&mut self) -> Settle {
        let start = self.time;
        let mut rested = 0.0;
        while self.time - start < self.opts.max_time {
            self.step();
            let s = self.max_speed();
            if s < self.opts.rest_speed {
                rested += self.opts.dt;
                if rested >= self.opts.rest_time - 1e-9 {
                    return Settle {
                        settled: true,
                        time: self.time - start,
                        max_speed: s,
                    };
                }
            } else {
                rested = 0.0;
            }
        }
        Settle {
            settled: false,
            time: self.time - start,
            max_speed: self.max_speed(),
        }
    }

    /// Object `i`'s pose (its box centre) in the scene's frame.
    pub fn pose(&self, i: usize) -> Isometry3<f64> {
        pose_from_parry(self.world.bodies[self.bodies[i]].position())
    }

    /// Object `i`'s tilt from upright (rad).
    pub fn tilt(&self, i: usize) -> f64 {
        tilt_of(&self.pose(i))
    }

    /// Writes the bodies' positions and yaws back into `scene` (its objects in the order
    /// the world was built from) and returns each object's tilt (rad), which a scene
    /// cannot hold.
    pub fn apply(&self, scene: &mut Scene) -> Vec<f64> {
        (0..self.bodies.len().min(scene.objects.len()))
            .map(|i| {
                let x = self.pose(i);
                let o = &mut scene.objects[i];
                o.xyz = [x.translation.x, x.translation.y, x.translation.z];
                let a = x.rotation * Vector3::x();
                o.yaw = a.y.atan2(a.x);
                self.tilt(i)
            })
            .collect()
    }
}

/// Settles `scene` (after an object was released in it) and writes every position and yaw
/// back. Returns what settling reached and each object's full pose (with its tilt, which
/// a scene cannot hold). (Every body is simulated
/// awake: rapier's bodies put to sleep before their first contact sink through the table
/// once woken.)
///
/// # Examples
/// ```
/// use pickplace::world::Scene;
/// use pickplace::world::physics::{settle_scene, tilt_of, PhysicsOptions};
/// let mut scene = Scene::from_json(r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
///   "objects": [{"id": "c", "category": "can", "color": "red", "size": [0.07, 0.07, 0.12], "xyz": [0.8, 0.0, 0.78]}],
///   "state": {}}"#).unwrap();
/// scene.objects[0].xyz[2] += 0.01; // released 1 cm up
/// let (rest, poses) = settle_scene(&mut scene, &PhysicsOptions::default()).unwrap();
/// assert!(rest.settled && tilt_of(&poses[0]) < 0.01 && (scene.objects[0].xyz[2] - 0.78).abs() < 0.002);
/// ```
pub fn settle_scene(
    scene: &mut Scene,
    opts: &PhysicsOptions,
) -> Result<(Settle, Vec<Isometry3<f64>>), PhysicsError> {
    let mut p = Physics::new(scene, opts)?;
    let rest = p.settle();
    p.apply(scene);
    Ok((rest, (0..scene.objects.len()).map(|i| p.pose(i)).collect()))
}

/// How deep the collision shapes of `a` and `b` (objects as [`Physics`] shapes them, which
/// cover their models) interpenetrate when posed at `pa` and `pb` (m; 0 when apart or
/// touching; infinite when the shapes cannot be compared).
///
/// Physics keeps bodies apart, so after it has brought them to rest the upright boxes of
/// [`Scene::validate`] may overlap where the shapes only lean on each other; this says
/// whether they truly meet.
///
/// # Examples
/// ```
/// use nalgebra::Isometry3;
/// use pickplace::world::{Category, Color, SceneObject, physics::penetration};
/// let ball = SceneObject {
///     id: "b".into(), category: Category::Ball, color: Color::Red,
///     size: [0.06; 3], xyz: [0.0; 3], yaw: 0.0,
/// };
/// let at = |x: f64, z: f64| Isometry3::translation(x, 0.0, z);
/// // Stacked diagonally, touching: their boxes overlap, the spheres do not meet.
/// let d = 0.06 / 2f64.sqrt();
/// assert!(penetration(&ball, &at(0.0, 0.0), &ball, &at(d, d)) < 1e-4);
/// assert!((penetration(&ball, &at(0.0, 0.0), &ball, &at(0.05, 0.0)) - 0.01).abs() < 1e-4);
/// ```
pub fn penetration(
    a: &SceneObject,
    pa: &Isometry3<f64>,
    b: &SceneObject,
    pb: &Isometry3<f64>,
) -> f64 {
    let (Some(sa), Some(sb)) = (
        object_shape(a.category, a.size),
        object_shape(b.category, b.size),
    ) else {
        return f64::INFINITY;
    };
    match parry3d::query::contact(
        &pose_to_parry(pa),
        sa.as_ref(),
        &pose_to_parry(pb),
        sb.as_ref(),
        0.0,
    ) {
        Ok(Some(c)) => (-c.dist as f64).max(0.0),
        Ok(None) => 0.0,
        Err(_) => f64::INFINITY,
    }
}

/// The tilt of `pose` from upright (rad).
pub fn tilt_of(pose: &Isometry3<f64>) -> f64 {
    (pose.rotation * Vector3::z()).z.clamp(-1.0, 1.0).acos()
}

/// The tilt (rad) an object of `category` and `size` comes to rest at alone on a table
/// when released upright: 0 for most, but a round curved banana rolls onto its side. What
/// "upright" means for a placed object is its tilt less this.
///
/// # Examples
/// ```
/// use pickplace::world::Category;
/// use pickplace::world::physics::{natural_tilt, PhysicsOptions};
/// assert!(natural_tilt(Category::Can, [0.07, 0.07, 0.12], &PhysicsOptions::default()) < 0.01);
/// ```
pub fn natural_tilt(category: Category, size: [f64; 3], opts: &PhysicsOptions) -> f64 {
    let scene = Scene {
        table: super::Table {
            size: [1.0, 1.0, 0.04],
            xyz: [0.0, 0.0, -0.02],
        },
        objects: vec![super::SceneObject {
            id: "o".into(),
            category,
            color: super::Color::White,
            size,
            xyz: [0.0, 0.0, size[2] / 2.0 + 0.001],
            yaw: 0.0,
        }],
        state: Default::default(),
    };
    Physics::new(&scene, opts)
        .map(|mut p| {
            p.settle();
            p.tilt(0)
        })
        .unwrap_or(0.0)
}
