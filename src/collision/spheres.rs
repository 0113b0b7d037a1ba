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

    /// From a JSON document `{"links": {"name": [[x, y, z, r], ...]}}`.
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

    /// Whether a link-frame point lies inside some sphere of `link`.
    pub fn covers(&self, link: usize, p: &Point3<f64>) -> bool {
        let l = &self.links[link];
        l.centres
            .iter()
            .zip(&l.radii)
            .any(|(c, r)| (p.coords - c).norm() <= *r)
    }
}
