//! The six spatial relations exactly as `../shared/CONTRACTS.md` defines them, as the
//! robot sees them (x forward away from the robot, y to its left).

use nalgebra::{Vector2, Vector3};

/// A spatial relation between a placed object P and a reference R.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Relation {
    /// P left of R (+y).
    Left,
    /// P right of R (-y).
    Right,
    /// P behind R (farther from the robot, +x).
    Behind,
    /// P in front of R (closer to the robot, -x).
    InFront,
    /// P on R's top surface.
    OnTop,
    /// P inside container R.
    Inside,
}

impl Relation {
    /// All six, in the contract's order.
    pub const ALL: [Relation; 6] = [
        Relation::Left,
        Relation::Right,
        Relation::Behind,
        Relation::InFront,
        Relation::OnTop,
        Relation::Inside,
    ];

    /// The contract's name.
    pub fn name(self) -> &'static str {
        match self {
            Relation::Left => "left",
            Relation::Right => "right",
            Relation::Behind => "behind",
            Relation::InFront => "in front",
            Relation::OnTop => "on top",
            Relation::Inside => "inside",
        }
    }

    /// The words that place something in this relation to an object ("to the left of").
    ///
    /// # Examples
    /// ```
    /// use pickplace::place::Relation;
    /// assert_eq!(Relation::InFront.phrase(), "in front of");
    /// ```
    pub fn phrase(self) -> &'static str {
        match self {
            Relation::Left => "to the left of",
            Relation::Right => "to the right of",
            Relation::Behind => "behind",
            Relation::InFront => "in front of",
            Relation::OnTop => "on top of",
            Relation::Inside => "inside",
        }
    }

    /// Parses the contract's names (and `in_front`, `front`, `on_top`, `on`, `in`).
    ///
    /// # Examples
    /// ```
    /// use pickplace::place::Relation;
    /// assert_eq!(Relation::from_name("in front"), Some(Relation::InFront));
    /// assert_eq!(Relation::from_name("under"), None);
    /// ```
    pub fn from_name(s: &str) -> Option<Relation> {
        let s = s.trim().to_ascii_lowercase().replace(['_', '-'], " ");
        Some(match s.as_str() {
            "left" | "left of" => Relation::Left,
            "right" | "right of" => Relation::Right,
            "behind" | "back" => Relation::Behind,
            "in front" | "front" | "in front of" => Relation::InFront,
            "on top" | "on top of" | "on" | "onto" => Relation::OnTop,
            "inside" | "in" | "into" => Relation::Inside,
            _ => return None,
        })
    }

    /// The horizontal direction P lies in from R, for the four side relations.
    pub fn direction(self) -> Option<Vector2<f64>> {
        match self {
            Relation::Left => Some(Vector2::new(0.0, 1.0)),
            Relation::Right => Some(Vector2::new(0.0, -1.0)),
            Relation::Behind => Some(Vector2::new(1.0, 0.0)),
            Relation::InFront => Some(Vector2::new(-1.0, 0.0)),
            _ => None,
        }
    }
}

/// An upright box-shaped body: centre, extent (in its yawed frame) and yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Centre of the bounding box (m).
    pub centre: Vector3<f64>,
    /// Extent along its own axes (m).
    pub size: Vector3<f64>,
    /// Rotation about z (rad).
    pub yaw: f64,
}

impl Body {
    /// The same box with its horizontal extents `by` smaller (never below zero).
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Vector3;
    /// use pickplace::place::Body;
    /// let b = Body { centre: Vector3::zeros(), size: Vector3::new(0.1, 0.05, 0.1), yaw: 0.0 };
    /// assert!((b.shrunk(0.02).size - Vector3::new(0.08, 0.03, 0.1)).norm() < 1e-12);
    /// ```
    pub fn shrunk(&self, by: f64) -> Body {
        Body {
            size: Vector3::new(
                (self.size.x - by).max(0.0),
                (self.size.y - by).max(0.0),
                self.size.z,
            ),
            ..*self
        }
    }

    /// Extents of the world-axis-aligned box around the yawed footprint.
    pub fn aabb_size(&self) -> Vector2<f64> {
        let (s, c) = self.yaw.sin_cos();
        Vector2::new(
            c.abs() * self.size.x + s.abs() * self.size.y,
            s.abs() * self.size.x + c.abs() * self.size.y,
        )
    }

    /// Half width of the footprint along unit direction `n` (its support function).
    pub fn support(&self, n: &Vector2<f64>) -> f64 {
        let (s, c) = self.yaw.sin_cos();
        let u = Vector2::new(c, s);
        let v = Vector2::new(-s, c);
        0.5 * (self.size.x * n.dot(&u).abs() + self.size.y * n.dot(&v).abs())
    }

    /// Whether the world point (x, y) lies in the footprint shrunk by `margin`.
    pub fn footprint_contains(&self, x: f64, y: f64, margin: f64) -> bool {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (x - self.centre.x, y - self.centre.y);
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        lx.abs() <= self.size.x / 2.0 - margin && ly.abs() <= self.size.y / 2.0 - margin
    }

    /// Footprint corners.
    pub fn corners(&self) -> [Vector2<f64>; 4] {
        let (s, c) = self.yaw.sin_cos();
        let (hx, hy) = (self.size.x / 2.0, self.size.y / 2.0);
        let o = self.centre.xy();
        [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
            .map(|(x, y)| o + Vector2::new(c * x - s * y, s * x + c * y))
    }

    /// Bottom height.
    pub fn bottom(&self) -> f64 {
        self.centre.z - self.size.z / 2.0
    }

    /// Top height.
    pub fn top(&self) -> f64 {
        self.centre.z + self.size.z / 2.0
    }

    /// Whether two upright boxes overlap (separating axes of both footprints, and heights),
    /// with `margin` of clearance required.
    pub fn overlaps(&self, other: &Body, margin: f64) -> bool {
        if self.bottom() >= other.top() - 1e-6 || other.bottom() >= self.top() - 1e-6 {
            return false;
        }
        let axes = |b: &Body| {
            let (s, c) = b.yaw.sin_cos();
            [Vector2::new(c, s), Vector2::new(-s, c)]
        };
        let d = other.centre.xy() - self.centre.xy();
        for n in axes(self).into_iter().chain(axes(other)) {
            if d.dot(&n).abs() >= self.support(&n) + other.support(&n) + margin {
                return false;
            }
        }
        true
    }
}

/// The contract's extents of R along the world axes for the separation test: the larger of
/// the object's own extent and its footprint's world bounding box, so the relation holds
/// under either reading of "extent".
fn sep_extent(b: &Body) -> Vector2<f64> {
    let a = b.aabb_size();
    Vector2::new(a.x.max(b.size.x), a.y.max(b.size.y))
}

/// And the smaller for the alignment test.
fn align_extent(b: &Body) -> Vector2<f64> {
    let a = b.aabb_size();
    Vector2::new(a.x.min(b.size.x), a.y.min(b.size.y))
}

/// Whether `rel` holds between placed P and reference R, by the contract's definition.
/// `inner_margin` is R's wall thickness (for `inside`). Support, uprightness and
/// collisions are checked elsewhere.
///
/// # Examples
/// ```
/// use nalgebra::Vector3;
/// use pickplace::place::{Body, Relation, relation_holds};
/// let r = Body { centre: Vector3::new(0.8, 0.0, 0.77), size: Vector3::new(0.1, 0.1, 0.1), yaw: 0.0 };
/// let p = Body { centre: Vector3::new(0.8, 0.15, 0.75), size: Vector3::new(0.06, 0.06, 0.06), yaw: 0.0 };
/// assert!(relation_holds(Relation::Left, &r, &p, 0.0));
/// assert!(!relation_holds(Relation::Right, &r, &p, 0.0));
/// ```
pub fn relation_holds(rel: Relation, r: &Body, p: &Body, inner_margin: f64) -> bool {
    let (cr, cp) = (r.centre, p.centre);
    let (sr, sp) = (sep_extent(r), sep_extent(p));
    let (ar, ap) = (align_extent(r), align_extent(p));
    match rel {
        Relation::Left => cp.y > cr.y + (sr.y + sp.y) / 2.0 && (cp.x - cr.x).abs() < ar.x.max(ap.x),
        Relation::Right => {
            cp.y < cr.y - (sr.y + sp.y) / 2.0 && (cp.x - cr.x).abs() < ar.x.max(ap.x)
        }
        Relation::Behind => {
            cp.x > cr.x + (sr.x + sp.x) / 2.0 && (cp.y - cr.y).abs() < ar.y.max(ap.y)
        }
        Relation::InFront => {
            cp.x < cr.x - (sr.x + sp.x) / 2.0 && (cp.y - cr.y).abs() < ar.y.max(ap.y)
        }
        Relation::OnTop => {
            (p.bottom() - r.top()).abs() < 0.01 && r.footprint_contains(cp.x, cp.y, 0.0)
        }
        Relation::Inside => r.footprint_contains(cp.x, cp.y, inner_margin) && p.bottom() < r.top(),
    }
}
