//! Per-link covering sphere sets with one bounding sphere each, for the fast checker.

use nalgebra::{Point3, Vector3};

use super::fit::{Primitive, cover_with_spheres};
use crate::kinematics::{KinematicsError, Robot};

/// Spheres of one link in its frame, with a bounding sphere around them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinkSpheres {
    /// Centres in the link frame (m).
    pub centres: Vec<Vector3<f64>>,
    /// Radii (m).
    pub radii: Vec<f64>,
    /// Centre of the bounding sphere in the link frame.
    pub bound_centre: Vector3<f64>,
    /// Radius of the bounding sphere.
    pub bound_radius: f64,
}

impl LinkSpheres {
    /// From `(centre, radius)` pairs; computes the bounding sphere.
    pub fn new(spheres: &[(Vector3<f64>, f64)]) -> LinkSpheres {
        if spheres.is_empty() {
            return LinkSpheres::default();
        }
        let (lo, hi) = spheres.iter().fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), (c, r)| (lo.inf(&c.add_scalar(-r)), hi.sup(&c.add_scalar(*r))),
        );
        let bc = (lo + hi) * 0.5;
        let br = spheres
            .iter()
            .map(|(c, r)| (c - bc).norm() + r)
            .fold(0.0, f64::max);
        LinkSpheres {
            centres: spheres.iter().map(|s| s.0).collect(),
            radii: spheres.iter().map(|s| s.1).collect(),
            bound_centre: bc,
            bound_radius: br,
        }
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.radii.len()
    }

    /// True when the link has no geometry.
    pub fn is_empty(&self) -> bool {
        self.radii.is_empty()
    }
}

/// Covering spheres of every link of a robot, indexed by link id.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpheres {
    /// Per link.
    pub links: Vec<LinkSpheres>,
}

impl RobotSpheres {
    /// The PR2's generated sphere sets (`robots/pr2/pr2_spheres.json`).
    ///
    /// # Examples
    /// ```
    /// let pr2 = pickplace::kinematics::Robot::pr2();
    /// let s = pickplace::collision::RobotSpheres::pr2(&pr2).unwrap();
    /// assert!(!s.links[pr2.link_id("r_forearm_link").unwrap().0 as usize].is_empty());
    /// ```
    pub fn pr2(robot: &Robot) -> Result<RobotSpheres, KinematicsError> {
        Self::from_json(robot, crate::robots::PR2_SPHERES)
    }

    /// The culling spheres of [`Robot::pr2_exact`] (`robots/pr2/exact/pr2_spheres.json`).
    pub fn pr2_exact(robot: &Robot) -> Result<RobotSpheres, KinematicsError> {
        Self::from_json(robot, crate::robots::PR2_EXACT_SPHERES)
    }

    /// From a JSON document `{"links": {"name": [[x, y, z, r], ...]}}`. Errors: JSON that
    /// does not have this shape, an unknown link, a negative radius.
    pub fn from_json(robot: &Robot, text: &str) -> Result<RobotSpheres, KinematicsError> {
        let v: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| KinematicsError::MalformedUrdf(format!("sphere file: {e}")))?;
        let mut links = vec![LinkSpheres::default(); robot.links().len()];
        let map = v["links"]
            .as_object()
            .ok_or_else(|| KinematicsError::MalformedUrdf("sphere file lacks `links`".into()))?;
        for (name, arr) in map {
            let id = robot.require_link(name)?;
            let rows: Vec<[f64; 4]> = serde_json::from_value(arr.clone())
                .map_err(|e| KinematicsError::MalformedUrdf(format!("spheres of {name}: {e}")))?;
            if let Some((k, r)) = rows.iter().enumerate().find(|(_, r)| r[3] < 0.0) {
                return Err(KinematicsError::MalformedUrdf(format!(
                    "spheres of {name}: sphere {k} has radius {}",
                    r[3]
                )));
            }
            let s: Vec<(Vector3<f64>, f64)> = rows
                .iter()
                .map(|r| (Vector3::new(r[0], r[1], r[2]), r[3]))
                .collect();
            links[id.0 as usize] = LinkSpheres::new(&s);
        }
        Ok(RobotSpheres { links })
    }

    /// Generated from the URDF's primitive collision elements, each sphere exceeding its
    /// primitive by at most about `excess` metres.
    pub fn from_collisions(robot: &Robot, excess: f64) -> RobotSpheres {
        let links = robot
            .links()
            .iter()
            .map(|l| {
                let s: Vec<(Vector3<f64>, f64)> = l
                    .collisions
                    .iter()
                    .filter_map(Primitive::from_collision)
                    .flat_map(|p| cover_with_spheres(&p, excess))
                    .map(|s| (s.centre.coords, s.radius))
                    .collect();
                LinkSpheres::new(&s)
            })
            .collect();
        RobotSpheres { links }
    }

    /// Fast and conservative, for any robot loaded at run time: each convex piece's
    /// bounding sphere, each primitive covered as [`RobotSpheres::from_collisions`] covers
    /// it (within about 1 cm). Looser than [`RobotSpheres::covering`] (more states reach
    /// the exact test) but computed in microseconds per piece. A link with more than
    /// [`MAX_LINK_SPHERES`] spheres gets one around all of them.
    ///
    /// # Examples
    /// ```
    /// let urdf = r#"<robot name="r"><link name="a"><collision><geometry>
    ///   <box size="0.2 0.1 0.05"/></geometry></collision></link></robot>"#;
    /// let robot = pickplace::kinematics::Robot::from_urdf(urdf).unwrap();
    /// let s = pickplace::collision::RobotSpheres::bounding(&robot);
    /// let corner = pickplace::nalgebra::Point3::new(0.1, -0.05, 0.025);
    /// assert!(s.covers(0, &corner));
    /// ```
    pub fn bounding(robot: &Robot) -> RobotSpheres {
        let links = robot
            .links()
            .iter()
            .map(|l| {
                let mut s: Vec<(Vector3<f64>, f64)> = Vec::new();
                for c in &l.collisions {
                    match &c.geometry {
                        crate::kinematics::Geometry::Convex { points } => {
                            let pts: Vec<Vector3<f64>> =
                                points.iter().map(|p| (c.origin * p).coords).collect();
                            if let Some(b) = bounding_sphere(&pts) {
                                s.push(b);
                            }
                        }
                        _ => {
                            if let Some(p) = Primitive::from_collision(c) {
                                s.extend(
                                    cover_with_spheres(&p, 0.01)
                                        .into_iter()
                                        .map(|b| (b.centre.coords, b.radius)),
                                );
                            }
                        }
                    }
                }
                if s.len() > MAX_LINK_SPHERES {
                    // One sphere around the spheres.
                    let centres: Vec<Vector3<f64>> = s.iter().map(|(c, _)| *c).collect();
                    let mid =
                        centres.iter().fold(Vector3::zeros(), |a, c| a + c) / centres.len() as f64;
                    let r = s
                        .iter()
                        .map(|(c, r)| (c - mid).norm() + r)
                        .fold(0.0, f64::max);
                    s = vec![(mid, r)];
                }
                LinkSpheres::new(&s)
            })
            .collect();
        RobotSpheres { links }
    }

    /// Generated from every collision element (primitives and convex pieces): per link, the
    /// cells of a grid of `cell` metres that meet its geometry, covered greedily by spheres
    /// of radius at most `radius` that each hold whole cells. Conservative by construction:
    /// every point of the geometry lies in a cell that meets it, and every such cell lies
    /// in a sphere.
    ///
    /// # Examples
    /// ```
    /// let urdf = r#"<robot name="r"><link name="a"><collision><geometry>
    ///   <box size="0.2 0.1 0.05"/></geometry></collision></link></robot>"#;
    /// let robot = pickplace::kinematics::Robot::from_urdf(urdf).unwrap();
    /// let s = pickplace::collision::RobotSpheres::covering(&robot, 0.01, 0.05);
    /// assert!(!s.links[0].is_empty() && s.links[0].radii.iter().all(|r| *r <= 0.05));
    /// // Every corner of the box is in some sphere.
    /// let corner = pickplace::nalgebra::Point3::new(0.1, -0.05, 0.025);
    /// assert!(s.covers(0, &corner));
    /// ```
    ///
    /// A link that would need more than [`MAX_LINK_SPHERES`] spheres is covered again
    /// with spheres 1.4 times larger (on a grid of at least a fifth of their radius) until
    /// it needs no more.
    pub fn covering(robot: &Robot, cell: f64, radius: f64) -> RobotSpheres {
        let links = robot
            .links()
            .iter()
            .map(|l| {
                let (mut c, mut r) = (cell, radius);
                loop {
                    let s = cover_collisions(&l.collisions, c, r);
                    if s.len() <= MAX_LINK_SPHERES || r > 10.0 {
                        return LinkSpheres::new(&s);
                    }
                    r *= 1.4;
                    c = c.max(r / 5.0);
                }
            })
            .collect();
        RobotSpheres { links }
    }

    /// Whether a link-frame point lies inside some sphere of `link`.
    pub fn covers(&self, link: usize, p: &Point3<f64>) -> bool {
        let l = &self.links[link];
        l.centres
            .iter()
            .zip(&l.radii)
            .any(|(c, r)| (p.coords - c).norm() <= *r)
    }
}

/// A sphere holding `pts` (the centre of their box, the farthest point's distance plus a
/// micrometre), `None` for no points or non-finite ones.
fn bounding_sphere(pts: &[Vector3<f64>]) -> Option<(Vector3<f64>, f64)> {
    if pts.is_empty() || pts.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
        return None;
    }
    let (lo, hi) = pts.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    );
    let c = (lo + hi) * 0.5;
    let r = pts.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
    Some((c, r + 1e-6))
}

/// The most spheres [`RobotSpheres::covering`] gives one link.
pub const MAX_LINK_SPHERES: usize = 64;

/// See [`RobotSpheres::covering`].
pub(crate) fn cover_collisions(
    collisions: &[crate::kinematics::Collision],
    cell: f64,
    radius: f64,
) -> Vec<(Vector3<f64>, f64)> {
    let shapes: Vec<_> = collisions
        .iter()
        .filter_map(|c| {
            super::convert::geometry_to_parry(&c.geometry).map(|(s, corr)| (c.origin * corr, s))
        })
        .collect();
    if shapes.is_empty() || cell.is_nan() || cell <= 0.0 || radius.is_nan() || radius <= cell {
        return Vec::new();
    }
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for (x, s) in &shapes {
        let bb = s.compute_aabb(&super::convert::pose_to_parry(x));
        for k in 0..3 {
            lo[k] = lo[k].min(bb.mins[k] as f64);
            hi[k] = hi[k].max(bb.maxs[k] as f64);
        }
    }
    let n = (hi - lo).map(|e| ((e / cell).ceil() as usize).max(1));
    if n.x * n.y * n.z > 4_000_000 {
        // Too fine for the link's size: one sphere around its box.
        let c = (lo + hi) * 0.5;
        return vec![(c, (hi - lo).norm() * 0.5)];
    }
    let half_diag = 0.5 * cell * 3f64.sqrt();
    let posed: Vec<_> = shapes
        .iter()
        .map(|(x, s)| (super::convert::pose_to_parry(x), s))
        .collect();
    let mut cells: Vec<Vector3<f64>> = Vec::new();
    for i in 0..n.x {
        for j in 0..n.y {
            for k in 0..n.z {
                let c = lo + Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * cell;
                let pt = parry3d::math::Vector::new(c.x as f32, c.y as f32, c.z as f32);
                let limit = half_diag + 1e-6;
                if posed
                    .iter()
                    .zip(&shapes)
                    .any(|((x, s), (iso, _))| match super::gjk::support_of(s, iso) {
                        Some(g) => {
                            super::gjk::within(&g, &super::gjk::Support::Ball(0.0, c), limit)
                        }
                        None => (s.distance_to_point(x, pt, true) as f64) <= limit,
                    })
                {
                    cells.push(c);
                }
            }
        }
    }
    // Greedy cover: each candidate centre (a cell's) holds the cells within
    // `radius - half_diag` of it.
    let reach = radius - half_diag;
    let key = |c: &Vector3<f64>| {
        [
            ((c.x - lo.x) / cell) as i64,
            ((c.y - lo.y) / cell) as i64,
            ((c.z - lo.z) / cell) as i64,
        ]
    };
    let mut index: std::collections::HashMap<[i64; 3], usize> = std::collections::HashMap::new();
    for (i, c) in cells.iter().enumerate() {
        index.insert(key(c), i);
    }
    let span = (reach / cell).ceil() as i64;
    let neighbours = |i: usize| -> Vec<usize> {
        let k = key(&cells[i]);
        let mut out = Vec::new();
        for a in -span..=span {
            for b in -span..=span {
                for d in -span..=span {
                    if let Some(&j) = index.get(&[k[0] + a, k[1] + b, k[2] + d])
                        && (cells[j] - cells[i]).norm() <= reach + 1e-12
                    {
                        out.push(j);
                    }
                }
            }
        }
        out
    };
    let mut covered = vec![false; cells.len()];
    let mut left = cells.len();
    let mut out = Vec::new();
    let mut gain: Vec<usize> = (0..cells.len()).map(|i| neighbours(i).len()).collect();
    while left > 0 {
        // The candidate holding the most uncovered cells (gains are upper bounds, refreshed
        // lazily).
        let mut best = None;
        loop {
            let (i, g) = gain
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0)))
                .map(|(i, g)| (i, *g))
                .unwrap_or((0, 0));
            if g == 0 {
                break;
            }
            let real = neighbours(i).iter().filter(|&&j| !covered[j]).count();
            if real == g {
                best = Some(i);
                break;
            }
            gain[i] = real;
        }
        let Some(i) = best else { break };
        let mut r: f64 = 0.0;
        for j in neighbours(i) {
            if !covered[j] {
                covered[j] = true;
                left -= 1;
            }
            r = r.max((cells[j] - cells[i]).norm());
        }
        gain[i] = 0;
        out.push((cells[i], r + half_diag + 1e-6));
    }
    out
}
