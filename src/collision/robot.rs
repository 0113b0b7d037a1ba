//! Robot link shapes posed by forward kinematics.

use nalgebra::Isometry3;
use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::shape::SharedShape;

use super::convert::{geometry_to_parry, pose_from_parry, pose_to_parry};
use super::gjk::{support_of, within};
use crate::kinematics::{FkWorkspace, LinkId, Robot};

/// Collision shapes of every link (primitives from the URDF), ready for exact checks.
#[derive(Clone)]
pub struct RobotGeometry {
    /// Per link: `(x_link_shape, shape)`.
    pub shapes: Vec<Vec<(Isometry3<f64>, SharedShape)>>,
}

impl std::fmt::Debug for RobotGeometry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotGeometry")
            .field(
                "links_with_shapes",
                &self.shapes.iter().filter(|s| !s.is_empty()).count(),
            )
            .finish()
    }
}

impl RobotGeometry {
    /// Shapes from the model's collision elements (meshes are skipped: the project's models use primitives).
    pub fn new(robot: &Robot) -> Self {
        let shapes = robot
            .links()
            .iter()
            .map(|l| {
                l.collisions
                    .iter()
                    .filter_map(|c| {
                        geometry_to_parry(&c.geometry).map(|(s, corr)| (c.origin * corr, s))
                    })
                    .collect()
            })
            .collect();
        RobotGeometry { shapes }
    }

    /// Links that have collision geometry.
    pub fn links_with_geometry(&self) -> Vec<LinkId> {
        (0..self.shapes.len())
            .filter(|&i| !self.shapes[i].is_empty())
            .map(|i| LinkId(i as u16))
            .collect()
    }

    /// World-space AABB of a link for posed links in `ws`.
    pub fn link_aabb(&self, ws: &FkWorkspace, link: LinkId) -> Option<Aabb> {
        let x = ws.pose(link);
        let mut out: Option<Aabb> = None;
        for (o, s) in &self.shapes[link.0 as usize] {
            let bb = s.compute_aabb(&pose_to_parry(&(x * o)));
            out = Some(match out {
                Some(a) => a.merged(&bb),
                None => bb,
            });
        }
        out
    }

    /// Exact test whether two posed links come within `margin` metres of each other (piece
    /// pairs whose boxes, grown by the margin, are apart are skipped).
    pub fn links_within(&self, ws: &FkWorkspace, a: LinkId, b: LinkId, margin: f64) -> bool {
        if margin <= 0.0 {
            return self.links_intersect(ws, a, b);
        }
        let (xa, xb) = (ws.pose(a), ws.pose(b));
        let posed = |x: &Isometry3<f64>, l: LinkId| -> Vec<_> {
            self.shapes[l.0 as usize]
                .iter()
                .map(|(o, s)| {
                    let p = pose_to_parry(&(x * o));
                    (s.compute_aabb(&p), p, s)
                })
                .collect()
        };
        let (pa, pb) = (posed(xa, a), posed(xb, b));
        pa.iter().any(|(ba, pa, sa)| {
            let ba = ba.loosened(margin as f32);
            pb.iter()
                .any(|(bb, pb, sb)| ba.intersects(bb) && shapes_within(pa, sa, pb, sb, margin))
        })
    }

    /// Exact test whether two posed links intersect.
    pub fn links_intersect(&self, ws: &FkWorkspace, a: LinkId, b: LinkId) -> bool {
        let (xa, xb) = (ws.pose(a), ws.pose(b));
        for (oa, sa) in &self.shapes[a.0 as usize] {
            let pa = pose_to_parry(&(xa * oa));
            for (ob, sb) in &self.shapes[b.0 as usize] {
                let pb = pose_to_parry(&(xb * ob));
                if shapes_within(&pa, sa, &pb, sb, 0.0) {
                    return true;
                }
            }
        }
        false
    }
}

/// Whether two posed shapes come within `margin`: convex pieces by our `f64` GJK (see
/// `gjk`), other shapes by parry.
fn shapes_within(
    pa: &parry3d::math::Pose,
    sa: &SharedShape,
    pb: &parry3d::math::Pose,
    sb: &SharedShape,
    margin: f64,
) -> bool {
    if sa.as_convex_polyhedron().is_some() || sb.as_convex_polyhedron().is_some() {
        let (xa, xb) = (pose_from_parry(pa), pose_from_parry(pb));
        if let (Some(ga), Some(gb)) = (support_of(sa, &xa), support_of(sb, &xb)) {
            return within(&ga, &gb, margin);
        }
    }
    if margin <= 0.0 {
        return parry3d::query::intersection_test(pa, sa.as_ref(), pb, sb.as_ref())
            .map(|r| r.intersecting)
            .unwrap_or(true);
    }
    parry3d::query::distance(pa, sa.as_ref(), pb, sb.as_ref())
        .map(|d| (d.distance as f64) <= margin)
        .unwrap_or(true)
}
