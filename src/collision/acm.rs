//! The allowed-collision matrix tool: which link pairs never need checking, computed in
//! the manner of MoveIt's setup assistant (adjacent, default, always, never) by seeded
//! random sampling of the whole robot's joint space. Same seed, same matrix, bit for bit.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::robot::RobotGeometry;
use crate::kinematics::{DisableReason, DisabledPair, FkWorkspace, JointType, LinkId, Robot};

/// What the tool found.
#[derive(Debug, Clone, PartialEq)]
pub struct AcmReport {
    /// Disabled pairs, sorted by reason then link ids.
    pub disabled: Vec<DisabledPair>,
    /// Random samples drawn.
    pub samples: usize,
    /// Link pairs with geometry considered.
    pub pairs_considered: usize,
    /// Pairs left enabled (sometimes in collision).
    pub enabled: usize,
    /// Distance below which a pair counts as colliding (m).
    pub margin: f64,
}

/// Adjacent pairs: a link with geometry and its nearest ancestor with geometry.
pub fn adjacent_pairs(robot: &Robot, geom: &RobotGeometry) -> Vec<(LinkId, LinkId)> {
    let mut out = Vec::new();
    for l in geom.links_with_geometry() {
        let mut cur = l;
        while let Some(j) = robot.link(cur).parent_joint {
            let p = robot.joint(j).parent;
            if !geom.shapes[p.0 as usize].is_empty() {
                out.push((p.min(l), p.max(l)));
                break;
            }
            cur = p;
        }
    }
    out.sort();
    out.dedup();
    out
}

/// Computes the disabled pairs with `samples` random states (MoveIt's default is 10000)
/// and the `always` threshold (fraction of samples in collision, MoveIt: 0.95). A pair
/// counts as "in collision" when its primitives come within `margin` metres: a pair is
/// only called `Never` when it never even came that close, so that planners that trust
/// the matrix (and pad their checks by less than `margin`) stay safe.
pub fn compute_disabled_pairs(
    robot: &Robot,
    samples: usize,
    always_fraction: f64,
    margin: f64,
    seed: u64,
) -> AcmReport {
    let geom = RobotGeometry::new(robot);
    let links = geom.links_with_geometry();
    let mut pairs = Vec::new();
    for (i, &a) in links.iter().enumerate() {
        for &b in &links[i + 1..] {
            pairs.push((a, b));
        }
    }
    let pairs_considered = pairs.len();
    let mut disabled = Vec::new();
    let adjacent = adjacent_pairs(robot, &geom);
    for &(a, b) in &adjacent {
        disabled.push(DisabledPair {
            a,
            b,
            reason: DisableReason::Adjacent,
        });
    }
    pairs.retain(|p| !adjacent.contains(p));
    let mut ws = FkWorkspace::new(robot);
    robot.forward(&robot.default_state(), &mut ws);
    pairs.retain(|&(a, b)| {
        if geom.links_within(&ws, a, b, margin) {
            disabled.push(DisabledPair {
                a,
                b,
                reason: DisableReason::Default,
            });
            false
        } else {
            true
        }
    });
    let mut counts = vec![0usize; pairs.len()];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut q = robot.default_state();
    for _ in 0..samples {
        for (i, &jid) in robot.variables().iter().enumerate() {
            let j = robot.joint(jid);
            q[i] = if j.kind == JointType::Continuous {
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
            } else if j.limits.upper > j.limits.lower {
                rng.random_range(j.limits.lower..j.limits.upper)
            } else {
                j.limits.lower
            };
        }
        robot.forward(&q, &mut ws);
        let aabbs: Vec<_> = (0..robot.links().len())
            .map(|l| geom.link_aabb(&ws, LinkId(l as u16)))
            .collect();
        for (k, &(a, b)) in pairs.iter().enumerate() {
            let (Some(ba), Some(bb)) = (&aabbs[a.0 as usize], &aabbs[b.0 as usize]) else {
                continue;
            };
            use parry3d::bounding_volume::BoundingVolume;
            if ba.loosened(margin as f32).intersects(bb) && geom.links_within(&ws, a, b, margin) {
                counts[k] += 1;
            }
        }
    }
    let mut enabled = 0;
    for (k, &(a, b)) in pairs.iter().enumerate() {
        let frac = counts[k] as f64 / samples.max(1) as f64;
        if counts[k] == 0 {
            disabled.push(DisabledPair {
                a,
                b,
                reason: DisableReason::Never,
            });
        } else if frac >= always_fraction {
            disabled.push(DisabledPair {
                a,
                b,
                reason: DisableReason::Always,
            });
        } else {
            enabled += 1;
        }
    }
    AcmReport {
        disabled,
        samples,
        pairs_considered,
        enabled,
        margin,
    }
}
