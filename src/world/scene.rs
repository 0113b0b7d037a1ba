//! Scene files: a table, objects on it (or inside or on top of each other) and the robot's
//! joint state, with validation that names what is wrong.

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Object categories of the contract.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Category {
    /// A cylinder with a handle on one side.
    Mug,
    /// A cylinder narrowing towards its base, no handle.
    Cup,
    /// An open hemispherical shell (container).
    Bowl,
    /// An open-top box with thin walls (container).
    Box,
    /// A sphere.
    Ball,
    /// A curved, tapered elongated body.
    Banana,
    /// A cylinder with a narrow neck.
    Bottle,
    /// A short cylinder.
    Can,
    /// A flat disc.
    Plate,
    /// A cube.
    Block,
}

impl Category {
    /// Every category.
    pub const ALL: [Category; 10] = [
        Category::Mug,
        Category::Cup,
        Category::Bowl,
        Category::Box,
        Category::Ball,
        Category::Banana,
        Category::Bottle,
        Category::Can,
        Category::Plate,
        Category::Block,
    ];

    /// Whether something with a footprint of least extent `held_min` (m) can rest on top
    /// of an object of this category whose footprint's least extent is `own_min`: on a
    /// flat top (blocks, cans, plates) anything can; on an open top (bowls, boxes, cups,
    /// mugs) only what spans the opening, 1 cm past it; on a ball, a banana or a bottle's
    /// cap nothing stays.
    ///
    /// # Examples
    /// ```
    /// use pickplace::world::Category;
    /// assert!(Category::Block.holds_on_top(0.06, 0.05));
    /// assert!(!Category::Ball.holds_on_top(0.07, 0.05));
    /// assert!(!Category::Bowl.holds_on_top(0.15, 0.06));
    /// assert!(Category::Bowl.holds_on_top(0.15, 0.20));
    /// ```
    pub fn holds_on_top(self, own_min: f64, held_min: f64) -> bool {
        match self {
            Category::Ball | Category::Banana | Category::Bottle => false,
            Category::Bowl | Category::Box | Category::Cup | Category::Mug => {
                held_min >= own_min + 0.01
            }
            Category::Block | Category::Can | Category::Plate => true,
        }
    }

    /// Whether objects can be placed `inside` it.
    pub fn is_container(self) -> bool {
        matches!(self, Category::Bowl | Category::Box)
    }

    /// Whether its footprint is round (a disc of diameter `min(size.x, size.y)`), so that
    /// its box's yaw is invisible and its box's corners are not part of it.
    ///
    /// # Examples
    /// ```
    /// use pickplace::world::Category;
    /// assert!(Category::Bowl.is_round() && !Category::Mug.is_round() && !Category::Box.is_round());
    /// ```
    pub fn is_round(self) -> bool {
        matches!(
            self,
            Category::Bowl
                | Category::Ball
                | Category::Can
                | Category::Cup
                | Category::Bottle
                | Category::Plate
        )
    }

    /// The contract's name.
    pub fn name(self) -> &'static str {
        match self {
            Category::Mug => "mug",
            Category::Cup => "cup",
            Category::Bowl => "bowl",
            Category::Box => "box",
            Category::Ball => "ball",
            Category::Banana => "banana",
            Category::Bottle => "bottle",
            Category::Can => "can",
            Category::Plate => "plate",
            Category::Block => "block",
        }
    }

    /// Parses a contract name.
    pub fn from_name(s: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == s)
    }
}

/// Colours of the contract (matte sRGB albedos).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[allow(missing_docs)]
pub enum Color {
    Red,
    Green,
    Blue,
    Yellow,
    Orange,
    Purple,
    White,
    Black,
    Pink,
    Brown,
}

/// The table top's albedo.
pub const TABLE_RGB: [u8; 3] = [180, 150, 110];

impl Color {
    /// Every colour.
    pub const ALL: [Color; 10] = [
        Color::Red,
        Color::Green,
        Color::Blue,
        Color::Yellow,
        Color::Orange,
        Color::Purple,
        Color::White,
        Color::Black,
        Color::Pink,
        Color::Brown,
    ];

    /// sRGB albedo.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pickplace::world::Color::Red.rgb(), [200, 30, 30]);
    /// ```
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Color::Red => [200, 30, 30],
            Color::Green => [40, 160, 60],
            Color::Blue => [40, 70, 200],
            Color::Yellow => [230, 210, 40],
            Color::Orange => [240, 130, 30],
            Color::Purple => [130, 50, 160],
            Color::White => [235, 235, 235],
            Color::Black => [30, 30, 30],
            Color::Pink => [240, 140, 180],
            Color::Brown => [120, 75, 40],
        }
    }

    /// The contract's name.
    pub fn name(self) -> &'static str {
        match self {
            Color::Red => "red",
            Color::Green => "green",
            Color::Blue => "blue",
            Color::Yellow => "yellow",
            Color::Orange => "orange",
            Color::Purple => "purple",
            Color::White => "white",
            Color::Black => "black",
            Color::Pink => "pink",
            Color::Brown => "brown",
        }
    }

    /// Parses a contract name.
    pub fn from_name(s: &str) -> Option<Color> {
        Color::ALL.into_iter().find(|c| c.name() == s)
    }
}

/// The table: a box whose top surface is at `xyz.z + size.z / 2`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Full extents (m).
    pub size: [f64; 3],
    /// Centre of the table-top box in `base_footprint` (m).
    pub xyz: [f64; 3],
}

impl Table {
    /// Height of the top surface.
    pub fn top(&self) -> f64 {
        self.xyz[2] + self.size[2] / 2.0
    }

    /// Whether a point's (x, y) lies on the table top, `margin` inside its edge.
    pub fn contains_xy(&self, x: f64, y: f64, margin: f64) -> bool {
        (x - self.xyz[0]).abs() <= self.size[0] / 2.0 - margin
            && (y - self.xyz[1]).abs() <= self.size[1] / 2.0 - margin
    }
}

/// One object of a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneObject {
    /// Identifier, unique in the scene.
    pub id: String,
    /// Category.
    pub category: Category,
    /// Colour.
    pub color: Color,
    /// Extent of its bounding box in its yawed frame (m).
    pub size: [f64; 3],
    /// Centre of that box in `base_footprint` (m).
    pub xyz: [f64; 3],
    /// Rotation about z (rad).
    #[serde(default)]
    pub yaw: f64,
}

impl SceneObject {
    /// `x_world_object` (centre of the bounding box, yawed).
    pub fn pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw),
        )
    }

    /// Bottom height.
    pub fn bottom(&self) -> f64 {
        self.xyz[2] - self.size[2] / 2.0
    }

    /// Top height.
    pub fn top(&self) -> f64 {
        self.xyz[2] + self.size[2] / 2.0
    }

    /// The footprint's corners in the world (counter-clockwise).
    pub fn footprint(&self) -> [Vector2<f64>; 4] {
        let (s, c) = self.yaw.sin_cos();
        let (hx, hy) = (self.size[0] / 2.0, self.size[1] / 2.0);
        let centre = Vector2::new(self.xyz[0], self.xyz[1]);
        [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
            .map(|(x, y)| centre + Vector2::new(c * x - s * y, s * x + c * y))
    }

    /// Whether the world point (x, y) lies inside the footprint shrunk by `margin`.
    pub fn footprint_contains(&self, x: f64, y: f64, margin: f64) -> bool {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (x - self.xyz[0], y - self.xyz[1]);
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        lx.abs() <= self.size[0] / 2.0 - margin && ly.abs() <= self.size[1] / 2.0 - margin
    }

    /// Whether its true footprint (a disc for [round](Category::is_round) objects, else its
    /// box) lies within `other`'s footprint shrunk by `margin`.
    ///
    /// # Examples
    /// ```
    /// use pickplace::world::{Category, Color, SceneObject};
    /// let obj = |category, size: f64, y: f64, yaw: f64| SceneObject {
    ///     id: String::new(), category, color: Color::Red, size: [size, size, size],
    ///     xyz: [0.8, y, 0.76], yaw,
    /// };
    /// let bowl = obj(Category::Bowl, 0.16, 0.0, 0.0);
    /// // A ball's disc fits where a block's yawed box of the same size reaches past the side.
    /// assert!(obj(Category::Ball, 0.06, 0.045, 0.7).within(&bowl, 0.0));
    /// assert!(!obj(Category::Block, 0.06, 0.045, 0.7).within(&bowl, 0.0));
    /// ```
    pub fn within(&self, other: &SceneObject, margin: f64) -> bool {
        if self.category.is_round() {
            let r = 0.5 * self.size[0].min(self.size[1]);
            other.footprint_contains(self.xyz[0], self.xyz[1], margin + r)
        } else {
            self.footprint()
                .iter()
                .all(|c| other.footprint_contains(c.x, c.y, margin))
        }
    }

    /// How far its true footprint (see [`SceneObject::within`]) reaches from the point
    /// (x, y) at most (m).
    pub fn farthest_from(&self, x: f64, y: f64) -> f64 {
        let p = Vector2::new(x, y);
        if self.category == Category::Mug {
            // Its body (a disc off the box's centre) and its handle's tip on the local +x
            // side, as [`super::models`] shapes it: x from -0.04 to 0.067, y within 0.04.
            let (sx, sy) = (self.size[0] / 0.107, self.size[1] / 0.08);
            let (sn, cs) = self.yaw.sin_cos();
            let at = |lx: f64| Vector2::new(self.xyz[0] + cs * lx, self.xyz[1] + sn * lx);
            let body = at(-0.0135 * sx);
            let tip = at(self.size[0] / 2.0);
            return ((body - p).norm() + 0.04 * sx.max(sy)).max((tip - p).norm());
        }
        if self.category.is_round() {
            let r = 0.5 * self.size[0].min(self.size[1]);
            (Vector2::new(self.xyz[0], self.xyz[1]) - p).norm() + r
        } else {
            self.footprint()
                .iter()
                .map(|c| (c - p).norm())
                .fold(0.0, f64::max)
        }
    }

    /// For a bowl, the height of its inner surface above its bottom (m) at horizontal
    /// distance `d` from its axis, as [`super::models`] shapes it (a hemispherical shell
    /// scaled to `size`); `None` beyond the inner rim or for other categories.
    ///
    /// # Examples
    /// ```
    /// use pickplace::world::Scene;
    /// let s = Scene::from_json(r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
    ///   "objects": [{"id": "bowl", "category": "bowl", "color": "blue", "size": [0.16, 0.16, 0.08], "xyz": [0.8, 0.0, 0.76]}],
    ///   "state": {}}"#).unwrap();
    /// let bowl = &s.objects[0];
    /// let (floor, side) = (bowl.bowl_floor(0.0).unwrap(), bowl.bowl_floor(0.06).unwrap());
    /// assert!(floor > 0.005 && floor < 0.015 && side > floor && side < 0.08);
    /// assert!(bowl.bowl_floor(0.08).is_none());
    /// ```
    pub fn bowl_floor(&self, d: f64) -> Option<f64> {
        if self.category != Category::Bowl {
            return None;
        }
        // The unit shell: outer radius 0.05, wall 0.006, height 0.05.
        let r_in = 0.44 * self.size[0].min(self.size[1]);
        (d < r_in).then(|| self.size[2] * (1.0 - 0.88 * (1.0 - (d / r_in).powi(2)).sqrt()))
    }

    /// Whether it rests inside container `c`: within a box's inner walls, or within a
    /// bowl's inner rim (the shell holds it up where it is wider than the bowl's floor),
    /// with its bottom between the container's bottom and rim.
    pub fn inside(&self, c: &SceneObject) -> bool {
        let fits = match c.category {
            Category::Bowl => c
                .bowl_floor(self.farthest_from(c.xyz[0], c.xyz[1]))
                .is_some(),
            Category::Box => self.within(c, c.wall() - 0.003),
            _ => false,
        };
        fits && self.bottom() >= c.bottom() - SUPPORT_TOL && self.bottom() < c.top()
    }

    /// Wall thickness of containers (m): the inner footprint is the footprint shrunk by it.
    pub fn wall(&self) -> f64 {
        match self.category {
            Category::Box => 0.006,
            Category::Bowl => 0.006 + 0.15 * self.size[0].min(self.size[1]),
            _ => 0.0,
        }
    }
}

/// What an object rests on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Support {
    /// The table top.
    Table,
    /// The top of another object (index).
    OnTop(usize),
    /// Inside a container (index).
    Inside(usize),
}

/// A scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// The table.
    pub table: Table,
    /// The objects.
    #[serde(default)]
    pub objects: Vec<SceneObject>,
    /// Robot joint values (name -> value); missing joints sit at 0 (torso at 0.0115).
    #[serde(default)]
    pub state: BTreeMap<String, f64>,
}

/// What is wrong with a scene.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SceneError {
    /// Not valid JSON or not the scene's shape (unknown category or colour included).
    #[error("scene JSON: {0}")]
    Json(String),
    /// A number that must be finite is not.
    #[error("non-finite number in {0}")]
    NonFinite(String),
    /// A size that must be positive is not, or is implausibly large.
    #[error("{what} has an invalid size {size:?} (each extent must be in (0, {max}] m)")]
    BadSize {
        /// Which element.
        what: String,
        /// The size.
        size: [f64; 3],
        /// Largest allowed extent.
        max: f64,
    },
    /// Two objects share an id.
    #[error("duplicate object id `{0}`")]
    DuplicateId(String),
    /// An object's footprint leaves the table top.
    #[error("object `{0}` is not on the table: its footprint leaves the table top")]
    OffTable(String),
    /// An object rests on nothing.
    #[error(
        "object `{id}` floats: its bottom at {bottom:.3} m touches neither the table top at {table_top:.3} m nor another object"
    )]
    Floating {
        /// Object id.
        id: String,
        /// Its bottom height.
        bottom: f64,
        /// The table top height.
        table_top: f64,
    },
    /// Two objects intersect.
    #[error("objects `{0}` and `{1}` overlap")]
    Overlap(String, String),
    /// A joint name the robot does not have.
    #[error("unknown joint `{0}` in state")]
    UnknownJoint(String),
    /// A state value outside its joint's limits.
    #[error("state: joint `{joint}` = {value} is outside its limits [{lower}, {upper}]")]
    StateOutsideLimits {
        /// Joint name.
        joint: String,
        /// The given value.
        value: f64,
        /// Lower soft limit.
        lower: f64,
        /// Upper soft limit.
        upper: f64,
    },
    /// More objects than a scene may hold.
    #[error("the scene has {count} objects (at most {max})")]
    TooManyObjects {
        /// Objects given.
        count: usize,
        /// The limit, [`MAX_OBJECTS`].
        max: usize,
    },
}

/// Most objects a scene may hold. A tabletop for a PR2 holds a few dozen; the limit keeps
/// validation, rendering and planning bounded whatever a file says.
pub const MAX_OBJECTS: usize = 1000;

/// Height tolerance when deciding what supports an object (m).
const SUPPORT_TOL: f64 = 0.005;

/// A part of an object's true footprint.
#[derive(Debug, Clone, Copy)]
enum Part {
    /// A disc: centre, radius.
    Disc(Vector2<f64>, f64),
    /// A rectangle: centre, yaw, half extents.
    Rect(Vector2<f64>, f64, Vector2<f64>),
}

impl Part {
    fn corners(c: Vector2<f64>, yaw: f64, half: Vector2<f64>) -> [Vector2<f64>; 4] {
        let (s, k) = yaw.sin_cos();
        [
            (-half.x, -half.y),
            (half.x, -half.y),
            (half.x, half.y),
            (-half.x, half.y),
        ]
        .map(|(x, y)| c + Vector2::new(k * x - s * y, s * x + k * y))
    }
}

/// The true footprint of `o`: a disc for round objects; for a mug its body's disc and its
/// handle's rectangle (as `models::object_mesh` shapes them: the body of radius 0.04 off
/// the box's centre by 0.0135, the handle out to 0.067 and 0.007 thick, of a 0.107 x
/// 0.08 box); the box for the rest.
fn footprint_parts(o: &SceneObject) -> Vec<Part> {
    let c = Vector2::new(o.xyz[0], o.xyz[1]);
    if o.category.is_round() {
        return vec![Part::Disc(c, 0.5 * o.size[0].min(o.size[1]))];
    }
    let half = Vector2::new(o.size[0] / 2.0, o.size[1] / 2.0);
    if o.category == Category::Mug {
        let (sx, sy) = (o.size[0] / 0.107, o.size[1] / 0.08);
        let axis = Vector2::new(o.yaw.cos(), o.yaw.sin());
        let body = c + axis * (-0.0135 * sx);
        let r = 0.04 * sx.max(sy);
        // The handle from where the body ends to the box's end.
        let (x0, x1) = ((0.04 - 0.0135) * sx, half.x);
        let handle = c + axis * (0.5 * (x0 + x1));
        return vec![
            Part::Disc(body, r.min(half.y)),
            Part::Rect(handle, o.yaw, Vector2::new(0.5 * (x1 - x0), 0.007 * sy)),
        ];
    }
    vec![Part::Rect(c, o.yaw, half)]
}

/// Whether the true footprints of `a` and `b` (discs for round objects, a disc and a
/// handle for mugs, boxes for the rest) overlap by more than `margin`.
fn footprints_overlap(a: &SceneObject, b: &SceneObject, margin: f64) -> bool {
    let (pa, pb) = (footprint_parts(a), footprint_parts(b));
    pa.iter()
        .any(|x| pb.iter().any(|y| parts_overlap(x, y, margin)))
}

fn parts_overlap(a: &Part, b: &Part, margin: f64) -> bool {
    match (*a, *b) {
        (Part::Disc(ca, ra), Part::Disc(cb, rb)) => (ca - cb).norm() < ra + rb - margin,
        (Part::Disc(c, r), Part::Rect(o, yaw, half))
        | (Part::Rect(o, yaw, half), Part::Disc(c, r)) => {
            disc_meets_rect(c, r, o, yaw, half, margin)
        }
        (Part::Rect(ca, ya, ha), Part::Rect(cb, yb, hb)) => polygons_overlap(
            &Part::corners(ca, ya, ha),
            &Part::corners(cb, yb, hb),
            margin,
        ),
    }
}

/// Whether the disc (centre `c`, radius `r`) reaches more than `margin` into the rectangle
/// centred at `o` with `yaw` and `half` extents.
fn disc_meets_rect(
    c: Vector2<f64>,
    r: f64,
    o: Vector2<f64>,
    yaw: f64,
    half: Vector2<f64>,
    margin: f64,
) -> bool {
    let (s, k) = yaw.sin_cos();
    let d = c - o;
    let local = Vector2::new(k * d.x + s * d.y, -s * d.x + k * d.y);
    let outside = Vector2::new(
        (local.x.abs() - half.x).max(0.0),
        (local.y.abs() - half.y).max(0.0),
    );
    outside.norm() < r - margin
}

fn polygons_overlap(a: &[Vector2<f64>; 4], b: &[Vector2<f64>; 4], margin: f64) -> bool {
    // Separating axis test on the edge normals of both rectangles.
    for poly in [a, b] {
        for i in 0..4 {
            let e = poly[(i + 1) % 4] - poly[i];
            let n = Vector2::new(-e.y, e.x).normalize();
            let (amin, amax) = a
                .iter()
                .map(|p| p.dot(&n))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(v), h.max(v))
                });
            let (bmin, bmax) = b
                .iter()
                .map(|p| p.dot(&n))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                    (l.min(v), h.max(v))
                });
            if amax <= bmin + margin || bmax <= amin + margin {
                return false;
            }
        }
    }
    true
}

impl Scene {
    /// Parses and validates a scene file.
    ///
    /// # Examples
    /// ```
    /// let json = r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
    ///   "objects": [{"id": "mug1", "category": "mug", "color": "red",
    ///                "size": [0.08, 0.08, 0.10], "xyz": [0.75, 0.2, 0.77], "yaw": 0.3}],
    ///   "state": {"torso_lift_joint": 0.2}}"#;
    /// let scene = pickplace::world::Scene::from_json(json).unwrap();
    /// assert_eq!(scene.objects[0].id, "mug1");
    /// let bad = json.replace("\"mug\"", "\"teapot\"");
    /// assert!(pickplace::world::Scene::from_json(&bad).is_err());
    /// ```
    pub fn from_json(text: &str) -> Result<Scene, SceneError> {
        let scene: Scene = serde_json::from_str(text).map_err(|e| {
            let m = e.to_string();
            let hint = if m.contains("unknown variant") && m.contains("mug") {
                " (categories: mug, cup, bowl, box, ball, banana, bottle, can, plate, block)"
            } else if m.contains("unknown variant") && m.contains("red") {
                " (colours: red, green, blue, yellow, orange, purple, white, black, pink, brown)"
            } else {
                ""
            };
            SceneError::Json(format!("{m}{hint}"))
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Checks finiteness, sizes, unique ids, support (table, on top, inside), the table's
    /// extent and overlaps.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_with(|_, _| true)
    }

    /// [`validate`](Self::validate), where two objects whose upright boxes (discs for round
    /// ones) overlap are reported only if `overlap(i, j)` confirms it: after physics has
    /// brought them to rest, leaning or touching, their true shapes decide
    /// ([`super::physics::penetration`]).
    ///
    /// # Examples
    /// ```
    /// use pickplace::world::{Category, Color, SceneError, SceneObject};
    /// use pickplace::world::scenes::single_object_scene;
    /// let mut scene = single_object_scene(Category::Ball, 1);
    /// let mut other = scene.objects[0].clone();
    /// other.id = "ball2".into();
    /// // Side by side, 1 cm closer than their diameters: their boxes overlap.
    /// other.xyz[1] += other.size[0] - 0.01;
    /// scene.objects.push(other);
    /// assert!(matches!(scene.validate(), Err(SceneError::Overlap(..))));
    /// assert!(scene.validate_with(|_, _| false).is_ok());
    /// ```
    pub fn validate_with(&self, overlap: impl Fn(usize, usize) -> bool) -> Result<(), SceneError> {
        self.check(overlap, false)
    }

    /// [`validate_with`](Self::validate_with) for a scene that physics has brought to rest:
    /// an object stands on the table while its centre is over the table top, though its
    /// footprint may overhang the edge (a box generated against the edge and nudged a
    /// millimetre past it by a placement beside it still stands).
    ///
    /// # Examples
    /// ```
    /// use pickplace::world::{Category, SceneError};
    /// use pickplace::world::scenes::single_object_scene;
    /// let mut scene = single_object_scene(Category::Block, 1);
    /// // Its near face 1 cm past the table's near edge, its centre well over the top.
    /// let edge = scene.table.xyz[0] - scene.table.size[0] / 2.0;
    /// scene.objects[0].yaw = 0.0;
    /// scene.objects[0].xyz[0] = edge + scene.objects[0].size[0] / 2.0 - 0.01;
    /// assert!(matches!(scene.validate(), Err(SceneError::OffTable(_))));
    /// assert!(scene.validate_at_rest(|_, _| true).is_ok());
    /// // Its centre past the edge: it would fall.
    /// scene.objects[0].xyz[0] = edge - 0.005;
    /// assert!(matches!(scene.validate_at_rest(|_, _| true), Err(SceneError::OffTable(_))));
    /// ```
    pub fn validate_at_rest(
        &self,
        overlap: impl Fn(usize, usize) -> bool,
    ) -> Result<(), SceneError> {
        self.check(overlap, true)
    }

    fn check(
        &self,
        overlap: impl Fn(usize, usize) -> bool,
        at_rest: bool,
    ) -> Result<(), SceneError> {
        let finite = |v: &[f64], what: &str| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(SceneError::NonFinite(what.to_owned()))
            }
        };
        if self.objects.len() > MAX_OBJECTS {
            return Err(SceneError::TooManyObjects {
                count: self.objects.len(),
                max: MAX_OBJECTS,
            });
        }
        finite(&self.table.size, "table.size")?;
        finite(&self.table.xyz, "table.xyz")?;
        if self.table.size.iter().any(|s| *s <= 0.0 || *s > 5.0) {
            return Err(SceneError::BadSize {
                what: "table".into(),
                size: self.table.size,
                max: 5.0,
            });
        }
        for (k, v) in &self.state {
            finite(&[*v], &format!("state.{k}"))?;
        }
        let mut ids = std::collections::HashSet::new();
        for o in &self.objects {
            finite(&o.size, &format!("size of `{}`", o.id))?;
            finite(&o.xyz, &format!("xyz of `{}`", o.id))?;
            finite(&[o.yaw], &format!("yaw of `{}`", o.id))?;
            if o.size.iter().any(|s| *s <= 0.0 || *s > 0.6) {
                return Err(SceneError::BadSize {
                    what: format!("object `{}`", o.id),
                    size: o.size,
                    max: 0.6,
                });
            }
            if !ids.insert(o.id.as_str()) {
                return Err(SceneError::DuplicateId(o.id.clone()));
            }
        }
        let mut supports = Vec::with_capacity(self.objects.len());
        for i in 0..self.objects.len() {
            let o = &self.objects[i];
            // On the table: its true footprint (a disc for round objects, a disc and a
            // handle for mugs, the box for the rest) within the table top; at rest, its
            // centre over it.
            let off = if at_rest {
                !self.table.contains_xy(o.xyz[0], o.xyz[1], 0.0)
            } else {
                footprint_parts(o).iter().any(|p| match *p {
                    Part::Disc(c, r) => !self.table.contains_xy(c.x, c.y, r),
                    Part::Rect(c, yaw, half) => Part::corners(c, yaw, half)
                        .iter()
                        .any(|q| !self.table.contains_xy(q.x, q.y, 0.0)),
                })
            };
            if off {
                return Err(SceneError::OffTable(o.id.clone()));
            }
            supports.push(self.support(i)?);
        }
        // Sweep and prune along x: only objects whose x intervals (the half diagonal of
        // their box about the centre, an upper bound whatever the yaw) meet can overlap, so
        // a scene of many objects spread over the table costs O(n log n) here, not O(n^2).
        let reach = |o: &SceneObject| 0.5 * o.size[0].hypot(o.size[1]);
        let mut order: Vec<usize> = (0..self.objects.len()).collect();
        order.sort_by(|&a, &b| {
            let (oa, ob) = (&self.objects[a], &self.objects[b]);
            (oa.xyz[0] - reach(oa)).total_cmp(&(ob.xyz[0] - reach(ob)))
        });
        for (n, &i) in order.iter().enumerate() {
            let a = &self.objects[i];
            let a_end = a.xyz[0] + reach(a);
            for &j in &order[n + 1..] {
                let b = &self.objects[j];
                if b.xyz[0] - reach(b) > a_end {
                    break;
                }
                let (i, j) = (i.min(j), i.max(j));
                let (a, b) = (&self.objects[i], &self.objects[j]);
                // Nested objects (inside / on top) are not overlaps.
                let nested = matches!(supports[i], Support::Inside(k) | Support::OnTop(k) if k == j)
                    || matches!(supports[j], Support::Inside(k) | Support::OnTop(k) if k == i);
                if nested {
                    continue;
                }
                let z_overlap =
                    a.bottom() < b.top() - SUPPORT_TOL && b.bottom() < a.top() - SUPPORT_TOL;
                if z_overlap && footprints_overlap(a, b, 1e-4) && overlap(i, j) {
                    return Err(SceneError::Overlap(a.id.clone(), b.id.clone()));
                }
            }
        }
        Ok(())
    }

    /// What object `i` rests on: a container whose inner footprint holds its footprint and
    /// whose walls reach above its bottom, else the table top, else another object's top
    /// that can hold it ([`Category::holds_on_top`]).
    pub fn support(&self, i: usize) -> Result<Support, SceneError> {
        let o = &self.objects[i];
        for (j, s) in self.objects.iter().enumerate() {
            if j != i && o.inside(s) {
                return Ok(Support::Inside(j));
            }
        }
        let top = self.table.top();
        if (o.bottom() - top).abs() <= SUPPORT_TOL {
            return Ok(Support::Table);
        }
        let least = |o: &SceneObject| o.size[0].min(o.size[1]);
        for (j, s) in self.objects.iter().enumerate() {
            if j != i
                && s.footprint_contains(o.xyz[0], o.xyz[1], 0.0)
                && (o.bottom() - s.top()).abs() <= SUPPORT_TOL
                && s.category.holds_on_top(least(s), least(o))
            {
                return Ok(Support::OnTop(j));
            }
        }
        Err(SceneError::Floating {
            id: o.id.clone(),
            bottom: o.bottom(),
            table_top: top,
        })
    }

    /// Checks the state against a robot: known joint names, values inside the limits.
    pub fn check_state(&self, robot: &crate::kinematics::Robot) -> Result<Vec<f64>, SceneError> {
        robot
            .state_from_map(self.state.iter().map(|(k, v)| (k.as_str(), *v)))
            .map_err(|e| match e {
                crate::kinematics::KinematicsError::UnknownJoint(j) => SceneError::UnknownJoint(j),
                crate::kinematics::KinematicsError::OutsideLimits {
                    joint,
                    value,
                    lower,
                    upper,
                } => SceneError::StateOutsideLimits {
                    joint,
                    value,
                    lower,
                    upper,
                },
                other => SceneError::Json(other.to_string()),
            })
    }

    /// Index of an object by id.
    pub fn object_index(&self, id: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.id == id)
    }
}
