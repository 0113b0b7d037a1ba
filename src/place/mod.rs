//! Placement: where to put a held object so that a spatial relation to a reference holds,
//! with the held object's full extent taken into account (the seed paper sampled one pixel
//! of a Spatial-RelNet map and failed with large objects for lack of it).
//!
//! A [`PlacementSource`] (the ONNX relation network of the language module, or the
//! [`GeometricPrior`]) gives a probability map over the table; each of its modes seeds one
//! Clarabel solve ([`optimize::solve`]) for the position that keeps the held object's
//! footprint on the table, inside the relation's region, supported, and clear of every
//! other object; the solutions are checked exactly against the contract's definitions
//! ([`relation_holds`]) and ranked by probability and clearance.
//!
//! Entry points: [`place`], [`PlaceScene`], [`Relation`], [`relation_holds`],
//! [`GeometricPrior`], [`PlaceOptions`].

pub mod net;
pub mod optimize;
mod prior;
mod relation;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};
use thiserror::Error;

pub use prior::{GeometricPrior, Masked, PlacementMap, PlacementSource};
pub use relation::{Body, Relation, relation_holds};

use crate::world::{Category, Scene};

/// An object as placement sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceObject {
    /// Identifier.
    pub id: String,
    /// Its box.
    pub body: Body,
    /// Category, when known.
    pub category: Option<Category>,
    /// Wall thickness when it is a container (its inner footprint is the footprint shrunk
    /// by it), else 0.
    pub wall: f64,
    /// How much its horizontal extents were grown beyond what was seen, for safety (m);
    /// 0 for a scene file's true sizes. Collisions and a side relation's separation use
    /// the grown box, the relation's alignment (`|c_P.x - c_R.x| < max(s_R.x, s_P.x)` for
    /// `left`) the box shrunk back, so that growing never loosens a relation. A grown
    /// (perceived) round reference has no yaw the camera can see: a side relation keeps
    /// the held object clear of it by the diagonal of the square around its disc, which
    /// holds at any true yaw.
    pub grown: f64,
    /// When perceived, the narrowest its footprint may be across (m): a box along
    /// principal axes that the points leave ill-defined (a cube's) or seen from one side
    /// is wider than the object, and a side relation's alignment, which a wider box
    /// loosens, counts on no more than this across either axis. `None` for a scene
    /// file's true sizes.
    pub narrowest: Option<f64>,
}

impl PlaceObject {
    /// `body` (this object's box, at any pose) as a side relation's alignment reads it:
    /// shrunk back by [`PlaceObject::grown`] and no wider than
    /// [`PlaceObject::narrowest`] either way.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Vector3;
    /// use pickplace::place::{Body, PlaceObject};
    /// let body = Body { centre: Vector3::new(0.7, 0.0, 0.78), size: Vector3::new(0.10, 0.09, 0.06), yaw: 0.0 };
    /// let cube = PlaceObject {
    ///     id: "cube".into(), body, category: None, wall: 0.0, grown: 0.01, narrowest: Some(0.06),
    /// };
    /// let a = cube.aligned(&body);
    /// assert!((a.size.x - 0.06).abs() < 1e-12 && (a.size.y - 0.06).abs() < 1e-12);
    /// assert_eq!(a.size.z, 0.06);
    /// ```
    pub fn aligned(&self, body: &Body) -> Body {
        let mut b = body.shrunk(self.grown);
        if let Some(n) = self.narrowest {
            b.size.x = b.size.x.min(n);
            b.size.y = b.size.y.min(n);
        }
        b
    }

    /// Whether things can go inside it.
    pub fn is_container(&self) -> bool {
        self.category.is_some_and(|c| c.is_container())
    }
}

/// The table and the objects on it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceScene {
    /// Table top's corner with the smallest x and y.
    pub table_min: Vector2<f64>,
    /// And the largest.
    pub table_max: Vector2<f64>,
    /// Height of the table top (m).
    pub table_top: f64,
    /// The objects.
    pub objects: Vec<PlaceObject>,
}

impl PlaceScene {
    /// From a scene file.
    pub fn from_scene(scene: &Scene) -> PlaceScene {
        let t = &scene.table;
        let c = Vector2::new(t.xyz[0], t.xyz[1]);
        let h = Vector2::new(t.size[0], t.size[1]) / 2.0;
        PlaceScene {
            table_min: c - h,
            table_max: c + h,
            table_top: t.top(),
            objects: scene
                .objects
                .iter()
                .map(|o| PlaceObject {
                    id: o.id.clone(),
                    body: Body {
                        centre: Vector3::from(o.xyz),
                        size: Vector3::from(o.size),
                        yaw: o.yaw,
                    },
                    category: Some(o.category),
                    wall: o.wall(),
                    grown: 0.0,
                    narrowest: None,
                })
                .collect(),
        }
    }

    /// Index of the object `id`.
    pub fn index(&self, id: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.id == id)
    }
}

/// Why a request was refused before any solve.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum PlaceError {
    /// No object has this id.
    #[error("no object `{0}` in the scene")]
    UnknownObject(String),
    /// The held object cannot be its own reference.
    #[error("`{0}` cannot be placed in relation to itself")]
    SelfReference(String),
    /// `inside` needs a container (bowl or box).
    #[error("`{id}` is a {category}, not a container (inside needs a bowl or a box)")]
    NotAContainer {
        /// Reference id.
        id: String,
        /// Its category.
        category: String,
    },
    /// Non-finite or non-positive numbers.
    #[error("invalid geometry: {0}")]
    InvalidGeometry(String),
}

/// Outcome category of [`place`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum PlaceStatus {
    /// A pose that satisfies the relation and every placement rule.
    Solved,
    /// Nothing fits: no pose satisfies the relation without collision, off the table or
    /// unsupported.
    NoRoom,
    /// The held object does not fit inside the container.
    TooLarge,
    /// Nothing rests on top of the reference (a ball, a banana, a bottle's cap, or an open
    /// top the held object does not span: [`Category::holds_on_top`]).
    NoSupport,
}

impl PlaceStatus {
    /// The `status` string of the `place` example.
    pub fn as_str(self) -> &'static str {
        match self {
            PlaceStatus::Solved => "solved",
            PlaceStatus::NoRoom => "no_room",
            PlaceStatus::TooLarge => "too_large",
            PlaceStatus::NoSupport => "no_support",
        }
    }
}

/// Options of [`place`]. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceOptions {
    /// Modes of the distribution tried [6].
    pub modes: usize,
    /// Clearance from other objects the objective rewards, at most (m) [0.03].
    pub max_clearance: f64,
    /// Also try the held object turned a quarter about z [true].
    pub try_rotations: bool,
}

impl Default for PlaceOptions {
    fn default() -> Self {
        PlaceOptions {
            modes: 6,
            max_clearance: 0.03,
            try_rotations: true,
        }
    }
}

/// One candidate placement.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// The held object's box at the placement.
    pub body: Body,
    /// Map value at the placement, relative to the map's maximum (0 to 1).
    pub probability: f64,
    /// Clearance slack reached (m).
    pub clearance: f64,
    /// Clarabel's status, as its name.
    pub solver_status: String,
    /// Clarabel's iterations.
    pub iterations: u32,
}

impl Placement {
    /// `x_world_object` at the placement.
    pub fn pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::from(self.body.centre),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.body.yaw),
        )
    }
}

/// The outcome of [`place`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceResult {
    /// What happened.
    pub status: PlaceStatus,
    /// Valid placements, best first (empty unless solved).
    pub placements: Vec<Placement>,
    /// Solves run.
    pub solves: usize,
    /// Clarabel iterations over all solves.
    pub iterations: u32,
    /// The distribution the modes came from.
    pub map: PlacementMap,
}

/// Exact check of a placement against the contract's rules: on the table, the relation,
/// no overlap with any other object, for `inside` the footprint within the inner walls, and
/// for `on top` a top that can hold it ([`Category::holds_on_top`]).
pub fn placement_valid(
    scene: &PlaceScene,
    held: usize,
    rel: Relation,
    reference: usize,
    p: &Body,
) -> bool {
    let r = &scene.objects[reference];
    let on_table = p.corners().iter().all(|c| {
        c.x >= scene.table_min.x
            && c.x <= scene.table_max.x
            && c.y >= scene.table_min.y
            && c.y <= scene.table_max.y
    });
    if !on_table || !relation_holds(rel, &r.body, p, r.wall) {
        return false;
    }
    if rel == Relation::OnTop
        && let Some(c) = r.category
        && !c.holds_on_top(r.body.size.x.min(r.body.size.y), p.size.x.min(p.size.y))
    {
        return false;
    }
    // The alignment of a side relation on the boxes as seen, not as grown.
    if rel.direction().is_some()
        && !relation_holds(
            rel,
            &r.aligned(&r.body),
            &scene.objects[held].aligned(p),
            0.0,
        )
    {
        return false;
    }
    if rel == Relation::Inside
        && !p
            .corners()
            .iter()
            .all(|c| r.body.footprint_contains(c.x, c.y, r.wall))
    {
        return false;
    }
    scene.objects.iter().enumerate().all(|(k, o)| {
        k == held
            || ((rel == Relation::Inside || rel == Relation::OnTop) && k == reference)
            || !o.body.overlaps(p, 0.0)
    })
}

/// Finds where to put object `held` so that `rel` holds to object `reference`.
///
/// # Examples
/// ```
/// use pickplace::place::{place, GeometricPrior, PlaceOptions, PlaceScene, PlaceStatus, Relation};
/// use pickplace::world::Scene;
/// let scene = Scene::from_json(r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
///   "objects": [{"id": "can", "category": "can", "color": "red", "size": [0.07, 0.07, 0.12], "xyz": [0.8, 0.0, 0.78]},
///               {"id": "bowl", "category": "bowl", "color": "blue", "size": [0.16, 0.16, 0.07], "xyz": [0.85, 0.3, 0.755]}],
///   "state": {}}"#).unwrap();
/// let ps = PlaceScene::from_scene(&scene);
/// let r = place(&ps, 0, Relation::Inside, 1, &GeometricPrior::default(), &PlaceOptions::default()).unwrap();
/// assert_eq!(r.status, PlaceStatus::Solved);
/// assert!(r.placements[0].body.centre.y > 0.25);
/// ```
pub fn place(
    scene: &PlaceScene,
    held: usize,
    rel: Relation,
    reference: usize,
    source: &dyn PlacementSource,
    opts: &PlaceOptions,
) -> Result<PlaceResult, PlaceError> {
    let n = scene.objects.len();
    if held >= n {
        return Err(PlaceError::UnknownObject(format!("#{held}")));
    }
    if reference >= n {
        return Err(PlaceError::UnknownObject(format!("#{reference}")));
    }
    if held == reference {
        return Err(PlaceError::SelfReference(scene.objects[held].id.clone()));
    }
    for o in &scene.objects {
        let b = &o.body;
        if !(b.centre.iter().all(|v| v.is_finite())
            && b.size.iter().all(|v| v.is_finite() && *v > 0.0)
            && b.yaw.is_finite())
        {
            return Err(PlaceError::InvalidGeometry(format!("object `{}`", o.id)));
        }
    }
    let r = &scene.objects[reference];
    if rel == Relation::Inside && !r.is_container() {
        return Err(PlaceError::NotAContainer {
            id: r.id.clone(),
            category: r
                .category
                .map(|c| c.name().to_owned())
                .unwrap_or_else(|| "unknown object".into()),
        });
    }
    let h = &scene.objects[held].body;
    // Nothing rests on a ball, nor on an open top it does not span.
    if rel == Relation::OnTop
        && let Some(c) = r.category
        && !c.holds_on_top(r.body.size.x.min(r.body.size.y), h.size.x.min(h.size.y))
    {
        return Ok(PlaceResult {
            status: PlaceStatus::NoSupport,
            placements: Vec::new(),
            solves: 0,
            iterations: 0,
            map: PlacementMap::over_table(scene, 0.01),
        });
    }
    let z = match rel {
        Relation::OnTop => r.body.top() + h.size.z / 2.0,
        Relation::Inside => r.body.bottom() + r.wall.min(0.01) + h.size.z / 2.0,
        _ => scene.table_top + h.size.z / 2.0,
    };
    let mut yaws = vec![h.yaw];
    if opts.try_rotations {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
        yaws.push(h.yaw + FRAC_PI_2);
        // Square to the table's axes: the narrowest footprint along the relation's
        // direction, which a tight gap (by the table's edge, between objects) may need.
        let aligned = h.yaw.rem_euclid(FRAC_PI_2);
        if aligned.min(FRAC_PI_2 - aligned) > 0.02 {
            yaws.push(h.yaw - aligned);
            yaws.push(h.yaw - aligned + FRAC_PI_2);
        }
        for k in [1.0, 3.0] {
            yaws.push(h.yaw + k * FRAC_PI_4);
        }
    }
    let diagonal = |yaw: f64| {
        let d = (yaw - h.yaw).rem_euclid(std::f64::consts::FRAC_PI_2);
        (d - std::f64::consts::FRAC_PI_4).abs() < 1e-9
    };
    let base = Body {
        centre: Vector3::new(h.centre.x, h.centre.y, z),
        ..*h
    };
    let map = source.map(scene, &base, rel, reference);
    let top = map.max();
    let modes = map.modes(0.05, 0.04, opts.modes);
    let mut placements: Vec<Placement> = Vec::new();
    let (mut solves, mut iterations) = (0, 0);
    let mut too_large = rel == Relation::Inside;
    for &yaw in &yaws {
        let held_body = Body { yaw, ..base };
        if rel == Relation::Inside {
            let fits =
                |axis: Vector2<f64>, half: f64| half - r.wall - held_body.support(&axis) > 0.0;
            let (s, c) = r.body.yaw.sin_cos();
            if fits(Vector2::new(c, s), r.body.size.x / 2.0)
                && fits(Vector2::new(-s, c), r.body.size.y / 2.0)
            {
                too_large = false;
            }
        }
        let others: Vec<usize> = (0..n)
            .filter(|&k| {
                k != held
                    && !((rel == Relation::Inside || rel == Relation::OnTop) && k == reference)
                    && {
                        let o = &scene.objects[k].body;
                        o.top() > held_body.bottom() + 1e-6 && o.bottom() < held_body.top() - 1e-6
                    }
            })
            .collect();
        // The map's modes, and for side relations the point just beyond the reference
        // (a map from a network may have none there).
        let mut seeds = modes.clone();
        if seeds.is_empty() {
            seeds.push(r.body.centre.xy());
        }
        if !placements.is_empty() && diagonal(yaw) {
            // Diagonal yaws only when nothing square-on fitted.
            continue;
        }
        if placements.is_empty() {
            // Where the plain modes are blocked, the modes of the distribution masked by
            // exact validity (the free part of the relation's region).
            let mut masked = map.clone();
            for iy in 0..masked.ny {
                for ix in 0..masked.nx {
                    let v = &mut masked.values[iy * masked.nx + ix];
                    if *v <= 0.0 {
                        continue;
                    }
                    let c = map.centre(ix, iy);
                    let b = Body {
                        centre: Vector3::new(c.x, c.y, z),
                        ..held_body
                    };
                    if !placement_valid(scene, held, rel, reference, &b) {
                        *v = 0.0;
                    }
                }
            }
            seeds.extend(masked.modes(0.0, 0.04, opts.modes));
        }
        for mode in seeds {
            let Some(s) = optimize::solve(
                scene,
                &held_body,
                &scene.objects[held],
                rel,
                reference,
                &others,
                mode,
                opts.max_clearance,
            ) else {
                continue;
            };
            solves += 1;
            iterations += s.iterations;
            if !matches!(
                s.status,
                clarabel::solver::SolverStatus::Solved
                    | clarabel::solver::SolverStatus::AlmostSolved
            ) {
                continue;
            }
            let body = Body {
                centre: Vector3::new(s.xy.x, s.xy.y, z),
                ..held_body
            };
            if !placement_valid(scene, held, rel, reference, &body) {
                continue;
            }
            // Outside the distribution's support (where a mask, say the arm's reach, rules
            // it out) is no answer.
            if top > 0.0 && map.at(&s.xy) <= 1e-9 * top {
                continue;
            }
            placements.push(Placement {
                body,
                probability: if top > 0.0 {
                    (map.at(&s.xy) / top).clamp(0.0, 1.0)
                } else {
                    0.0
                },
                clearance: s.clearance.max(0.0),
                solver_status: format!("{:?}", s.status),
                iterations: s.iterations,
            });
        }
    }
    let rank = |p: &Placement| p.probability + 0.5 * p.clearance / opts.max_clearance.max(1e-6);
    placements.sort_by(|a, b| rank(b).total_cmp(&rank(a)));
    placements.dedup_by(|a, b| {
        (a.body.centre - b.body.centre).norm() < 0.005 && (a.body.yaw - b.body.yaw).abs() < 1e-6
    });
    let status = if !placements.is_empty() {
        PlaceStatus::Solved
    } else if too_large {
        PlaceStatus::TooLarge
    } else {
        PlaceStatus::NoRoom
    };
    Ok(PlaceResult {
        status,
        placements,
        solves,
        iterations,
        map,
    })
}
