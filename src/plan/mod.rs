//! Motion planning in place of MoveIt: RRT-Connect (Kuffner & LaValle 2000) over a
//! [`GroupChecker`](crate::collision::GroupChecker), motion validation whose resolution is
//! derived from how far any robot point can move, path simplification, and time
//! parameterisation within velocity and acceleration limits.
//!
//! Entry points: [`plan`] (validated start and goal, typed outcome), [`RrtConnect`],
//! [`MotionValidator`], [`simplify`], [`time_parameterize`].
//!
//! ## Why a validated path is safe for the real geometry
//! Between two configurations `a` and `b`, no robot point moves farther than
//! `D = sum_i bound_i |b_i - a_i|`, where `bound_i` is the largest distance from joint
//! `i`'s origin to any point of the geometry it carries
//! ([`GroupChecker::displacement_bounds`](crate::collision::GroupChecker::displacement_bounds)).
//! [`MotionValidator::displacement`] tightens `D` per edge with the actual distances from
//! each joint's axis at the edge's ends. States (tree nodes, goals) are checked with every
//! robot sphere and shape inflated by `resolution / 2`. Along an edge checked at `n`
//! evenly spaced configurations, each moving body is inflated by half its own bound
//! `D_m / n` (a body carried by joint `k` moves only by joints `0..=k`, so the shoulder
//! is inflated far less than the gripper), and each pair of moving bodies by half its
//! relative bound (only the joints between them move one in the other's frame): every
//! configuration along the edge is then within those margins of a checked one, so the
//! inflated checks cover the swept volume. [`MotionValidator::edge_valid`] first checks
//! `ceil(D / (4 resolution))` + 1 samples this way, then `ceil(D / resolution)` only
//! where a coarse sample failed. The spheres and primitives in turn cover the reference
//! meshes.

pub mod moveit;
mod rrt_connect;
pub mod scenarios;
mod simplify;
mod timing;

pub use rrt_connect::{Extend, RrtConnect, RrtConnectOptions};
pub use simplify::{path_length, simplify};
pub use timing::{
    MAX_TRAJECTORY_POINTS, TimingError, Trajectory, TrajectoryPoint, time_parameterize,
    try_time_parameterize,
};

use std::time::{Duration, Instant};

use nalgebra::Isometry3;

use crate::collision::GroupChecker;
use crate::kinematics::{IkOptions, IkSolver, Seed};

/// How a planning request ended (OMPL `PlannerStatus` in spirit).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum PlanStatus {
    /// A valid path was found.
    Solved,
    /// The start configuration collides.
    StartInCollision,
    /// Every goal configuration collides.
    GoalInCollision,
    /// The start violates a joint limit.
    StartOutsideLimits,
    /// The goal violates a joint limit.
    GoalOutsideLimits,
    /// No IK solution exists for the pose goal.
    GoalUnreachable,
    /// The time budget ran out.
    Timeout,
    /// The iteration budget ran out.
    IterationLimit,
    /// The request itself is malformed (wrong lengths, NaN).
    InvalidInput,
}

impl PlanStatus {
    /// The contract's status string.
    pub fn as_str(&self) -> &'static str {
        match self {
            PlanStatus::Solved => "solved",
            PlanStatus::StartInCollision => "start_in_collision",
            PlanStatus::GoalInCollision => "goal_in_collision",
            PlanStatus::StartOutsideLimits => "start_outside_limits",
            PlanStatus::GoalOutsideLimits => "goal_outside_limits",
            PlanStatus::GoalUnreachable => "goal_unreachable",
            PlanStatus::Timeout => "timeout",
            PlanStatus::IterationLimit => "iteration_limit",
            PlanStatus::InvalidInput => "invalid_input",
        }
    }
}

/// A planning goal.
#[derive(Debug, Clone, PartialEq)]
pub enum Goal {
    /// Joint values of the group.
    Joints(Vec<f64>),
    /// A set of acceptable configurations.
    Configurations(Vec<Vec<f64>>),
    /// `x_chainbase_tip` for the checker's chain tip: sampled by IK into a goal set.
    Pose(Isometry3<f64>),
}

/// Options of [`plan`]. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanOptions {
    /// RRT-Connect settings.
    pub rrt: RrtConnectOptions,
    /// Largest robot-point displacement between checked configurations, metres [0.01].
    pub resolution: f64,
    /// Whether to shortcut the path [true].
    pub simplify: bool,
    /// Random shortcut attempts [6].
    pub shortcut_attempts: usize,
    /// IK goal configurations to collect for pose goals [6].
    pub ik_goals: usize,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            rrt: RrtConnectOptions::default(),
            resolution: 0.01,
            simplify: true,
            shortcut_attempts: 6,
            ik_goals: 6,
        }
    }
}

/// Finest [`PlanOptions::resolution`] [`plan`] accepts, metres. Edge checks cost the
/// edge's sweep over the resolution: below a tenth of a millimetre (far finer than the
/// robot's collision padding) one edge would take longer than any plan's timeout.
pub const MIN_RESOLUTION: f64 = 1e-4;

/// Coarsest [`PlanOptions::resolution`] [`plan`] accepts, metres: coarser steps would pad
/// the robot by more than its links' own size.
pub const MAX_RESOLUTION: f64 = 0.1;

/// What [`plan`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanResult {
    /// Outcome.
    pub status: PlanStatus,
    /// Waypoints (chain order), start first, goal last; empty unless solved.
    pub path: Vec<Vec<f64>>,
    /// Tree-growing iterations.
    pub iterations: usize,
    /// Wall time.
    pub elapsed: Duration,
    /// Diagnosis: colliding bodies, violated limits.
    pub detail: String,
}

/// Checks edges at a resolution derived from the robot's geometry (see the module docs).
#[derive(Debug, Clone)]
pub struct MotionValidator {
    checker: GroupChecker,
    /// The checker's own padding (before the validator's inflation).
    base_padding: f64,
    bounds: Vec<f64>,
    /// Per moving body, per joint: how far the body's points move per unit of the joint.
    body_levers: Vec<Vec<f64>>,
    /// The checker's moving pairs: (body, body, joint of the first, joint of the second).
    pairs: Vec<(usize, usize, usize, usize)>,
    resolution: f64,
}

/// How many fine steps one coarse check covers (see [`MotionValidator::edge_valid`]).
const COARSE_FACTOR: f64 = 4.0;

impl MotionValidator {
    /// Wraps a checker: robot geometry inflated by `resolution / 2` on top of its padding.
    pub fn new(checker: &GroupChecker, resolution: f64) -> MotionValidator {
        let bounds = checker.displacement_bounds();
        MotionValidator {
            checker: checker.with_padding(checker.padding() + 0.5 * resolution),
            base_padding: checker.padding(),
            bounds,
            body_levers: checker.body_levers(),
            pairs: checker.moving_pairs(),
            resolution,
        }
    }

    /// The inflated checker used for states and edges.
    pub fn checker(&self) -> &GroupChecker {
        &self.checker
    }

    /// Whether a state is valid (inflated geometry collision-free).
    pub fn state_valid(&self, q: &[f64]) -> bool {
        self.checker.is_free(q)
    }

    /// An upper bound on how far any robot point moves along the edge from `a` to `b`.
    ///
    /// Joint `i` moves points by at most their distance from its axis per radian. That
    /// distance, taken at whichever end gives less, grows along the edge by at most what
    /// the joints after `i` move the points (their global bounds times their change); the
    /// global bound caps it.
    pub fn displacement(&self, a: &[f64], b: &[f64]) -> f64 {
        let n = a.len();
        let mut global = 0.0;
        let mut delta = [0.0f64; 16];
        for i in 0..n {
            delta[i] = (b[i] - a[i]).abs();
            global += self.bounds[i] * delta[i];
        }
        if global <= self.resolution {
            return global;
        }
        let (mut la, mut lb) = ([0.0f64; 16], [0.0f64; 16]);
        self.checker.lever_arms(a, &mut la[..n]);
        self.checker.lever_arms(b, &mut lb[..n]);
        let mut tail = 0.0;
        let mut d = 0.0;
        for i in (0..n).rev() {
            let lever = (la[i].min(lb[i]) + tail).min(self.bounds[i]);
            d += lever * delta[i];
            tail += self.bounds[i] * delta[i];
        }
        d.min(global)
    }

    /// Displacement bounds of each moving body (the checker's order) and of each checked
    /// body pair relative to each other along the edge from `a` to `b`, given the edge's
    /// bound `d` ([`displacement`](Self::displacement)).
    ///
    /// A body carried by joint `k` moves only by joints `0..=k`, each by at most its lever
    /// arm to the body per radian. In the frame of a pair's body carried by the earlier
    /// joint, the other body moves only by the joints between the two.
    fn body_displacements(&self, a: &[f64], b: &[f64], d: f64) -> (Vec<f64>, Vec<f64>) {
        let body_d: Vec<f64> = self
            .body_levers
            .iter()
            .map(|lever| {
                let dm: f64 = (0..a.len()).map(|i| lever[i] * (b[i] - a[i]).abs()).sum();
                dm.min(d)
            })
            .collect();
        let pair_d = self
            .pairs
            .iter()
            .map(|&(i, j, ji, jj)| {
                let (later, lo, hi) = if ji >= jj { (i, jj, ji) } else { (j, ji, jj) };
                let lever = &self.body_levers[later];
                let dp: f64 = (lo + 1..=hi).map(|k| lever[k] * (b[k] - a[k]).abs()).sum();
                dp.min(body_d[i] + body_d[j])
            })
            .collect();
        (body_d, pair_d)
    }

    /// Number of fine steps of an edge: `edge_valid` checks at most that many
    /// configurations besides its end, fewer where its coarse pass clears the edge.
    pub fn steps(&self, a: &[f64], b: &[f64]) -> usize {
        let d = self.displacement(a, b);
        ((d / self.resolution).ceil() as usize).max(1)
    }

    /// Whether the straight joint-space edge from `a` (assumed valid) to `b` is valid.
    ///
    /// The end `b` must be a valid state. Between the ends, each moving body is inflated
    /// by half of what it can move between two samples (its own displacement bound, so
    /// the shoulder is padded far less than the gripper), which covers the volume it
    /// sweeps (module docs). Two levels: first `ceil(D / (F r)) + 1` evenly spaced samples
    /// (ends included; `D` the edge's displacement bound, `r` the resolution, `F` = 4),
    /// where a free sample leaves the stretch of edge around it free; then only the
    /// stretches whose coarse sample failed, at `ceil(D / r)` steps. Samples go in van der
    /// Corput order so that collisions show early, and a failed coarse sample is checked
    /// finely at once.
    pub fn edge_valid(&self, a: &[f64], b: &[f64]) -> bool {
        if !self.checker.is_free(b) {
            return false;
        }
        let d = self.displacement(a, b);
        let n = ((d / self.resolution).ceil() as usize).max(1);
        if n < 2 {
            return true;
        }
        let dof = a.len();
        let (body_d, pair_d) = self.body_displacements(a, b, d);
        let (nb, np) = (body_d.len(), pair_d.len());
        let pads = |steps: usize| -> (Vec<f64>, Vec<f64>) {
            let k = 0.5 / steps as f64;
            (
                body_d.iter().map(|x| self.base_padding + k * x).collect(),
                pair_d
                    .iter()
                    .map(|x| 2.0 * self.base_padding + k * x)
                    .collect(),
            )
        };
        let (fine_pads, fine_pair) = pads(n);
        let mut q = [0.0f64; 16];
        let at = |t: f64, q: &mut [f64; 16]| {
            for j in 0..dof {
                q[j] = a[j] + (b[j] - a[j]) * t;
            }
        };
        let fine = |k: usize, q: &mut [f64; 16]| {
            at(k as f64 / n as f64, q);
            self.checker
                .is_free_padded(&q[..dof], &fine_pads[..nb], &fine_pair[..np])
        };
        let m = (d / (COARSE_FACTOR * self.resolution)).ceil() as usize;
        let mut failed = [false; 65];
        if n <= 4 || m + 1 > failed.len() {
            return van_der_corput(n - 1).all(|k| fine(k + 1, &mut q));
        }
        let (coarse_pads, coarse_pair) = pads(m);
        // Coarse sample j sits j/m of the way and covers t within 1/(2m) of it.
        for j in van_der_corput(m + 1) {
            let t = j as f64 / m as f64;
            at(t, &mut q);
            if !self
                .checker
                .is_free_padded(&q[..dof], &coarse_pads[..nb], &coarse_pair[..np])
            {
                failed[j] = true;
                let k = (t * n as f64).round() as usize;
                if k > 0 && k < n && !fine(k, &mut q) {
                    return false;
                }
            }
        }
        // Fine samples k/n (covering t within 1/(2n)) that reach into a failed coarse
        // stretch, one more on each side against rounding.
        for j in 0..=m {
            if !failed[j] {
                continue;
            }
            let lo = (j as f64 - 0.5) / m as f64 * n as f64 - 0.5;
            let hi = (j as f64 + 0.5) / m as f64 * n as f64 + 0.5;
            let k0 = (lo.floor() as isize - 1).max(1) as usize;
            let k1 = ((hi.ceil() as isize + 1).max(0) as usize).min(n - 1);
            if k0 <= k1 && !van_der_corput(k1 - k0 + 1).all(|i| fine(k0 + i, &mut q)) {
                return false;
            }
        }
        true
    }
}

/// `0..len` in bit-reversed (van der Corput) order.
fn van_der_corput(len: usize) -> impl Iterator<Item = usize> {
    let mut bits = 0;
    while (1usize << bits) < len {
        bits += 1;
    }
    (0..(1usize << bits))
        .map(move |i| {
            if bits == 0 {
                0
            } else {
                i.reverse_bits() >> (usize::BITS - bits)
            }
        })
        .filter(move |&k| k < len)
}

fn limits_violation(checker: &GroupChecker, q: &[f64]) -> Option<String> {
    let c = checker.chain();
    if q.len() != c.dof() {
        return Some(format!(
            "expected {} joint values, got {}",
            c.dof(),
            q.len()
        ));
    }
    for i in 0..q.len() {
        if !q[i].is_finite() {
            return Some(format!("joint {i} is not finite"));
        }
        if q[i] < c.lower()[i] - 1e-9 || q[i] > c.upper()[i] + 1e-9 {
            return Some(format!(
                "joint {i} = {} outside [{}, {}]",
                q[i],
                c.lower()[i],
                c.upper()[i]
            ));
        }
    }
    None
}

fn describe(checker: &GroupChecker, q: &[f64]) -> String {
    let pairs: Vec<String> = checker
        .contacts(q)
        .iter()
        .map(|c| format!("{}-{}", checker.body_name(c.a), checker.body_name(c.b)))
        .collect();
    if pairs.is_empty() {
        "within the motion-validation margin of an obstacle".into()
    } else {
        pairs.join(", ")
    }
}

/// Plans from `start` to `goal`: validates both, grows RRT-Connect, simplifies.
///
/// # Examples
/// ```
/// use nalgebra::{Isometry3, Vector3};
/// use pickplace::collision::{CheckerOptions, GroupChecker, Obstacle, RobotSpheres};
/// use pickplace::kinematics::Robot;
/// use pickplace::plan::{Goal, PlanOptions, PlanStatus, plan};
/// let pr2 = Robot::pr2();
/// let state = pr2.state_from_map([("torso_lift_joint", 0.2)]).unwrap();
/// let g = pr2.group("right_arm").unwrap();
/// let table = Obstacle::cuboid("table", Vector3::new(0.9, 1.4, 0.04), Isometry3::translation(0.95, 0.0, 0.70));
/// let checker = GroupChecker::new(&pr2, &RobotSpheres::pr2(&pr2).unwrap(), &g.joints,
///     pr2.link_id("torso_lift_link").unwrap(), pr2.link_id("r_gripper_tool_frame").unwrap(),
///     &state, &[table], None, &[], &CheckerOptions::default()).unwrap();
/// let start = [-2.0, 1.1, -1.6, -1.9, 0.0, -0.5, 0.0];
/// let goal = [-0.3, 0.2, -1.0, -1.2, 0.0, -0.8, 0.0];
/// let r = plan(&checker, &start, &Goal::Joints(goal.to_vec()), &PlanOptions::default());
/// assert_eq!(r.status, PlanStatus::Solved);
/// assert_eq!(r.path.first().unwrap(), &start.to_vec());
/// ```
pub fn plan(checker: &GroupChecker, start: &[f64], goal: &Goal, opts: &PlanOptions) -> PlanResult {
    let t0 = Instant::now();
    let fail = |status: PlanStatus, detail: String| PlanResult {
        status,
        path: Vec::new(),
        iterations: 0,
        elapsed: t0.elapsed(),
        detail,
    };
    if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&opts.resolution) {
        return fail(
            PlanStatus::InvalidInput,
            format!(
                "resolution {} m is outside [{MIN_RESOLUTION}, {MAX_RESOLUTION}] m",
                opts.resolution
            ),
        );
    }
    if let Some(v) = limits_violation(checker, start) {
        let status = if start.len() != checker.chain().dof() || start.iter().any(|x| !x.is_finite())
        {
            PlanStatus::InvalidInput
        } else {
            PlanStatus::StartOutsideLimits
        };
        return fail(status, format!("start: {v}"));
    }
    let validator = MotionValidator::new(checker, opts.resolution);
    if !validator.state_valid(start) {
        return fail(
            PlanStatus::StartInCollision,
            format!("start collides: {}", describe(validator.checker(), start)),
        );
    }
    let goals: Vec<Vec<f64>> = match goal {
        Goal::Joints(q) => vec![q.clone()],
        Goal::Configurations(qs) => qs.clone(),
        Goal::Pose(x) => {
            if !x
                .translation
                .vector
                .iter()
                .chain(x.rotation.coords.iter())
                .all(|v| v.is_finite())
            {
                return fail(PlanStatus::InvalidInput, "goal pose is not finite".into());
            }
            let ik = IkSolver::from_chain(checker.chain().clone());
            let mut found = Vec::new();
            let mut any_ik = false;
            let mut colliding = String::new();
            let budget = opts.rrt.timeout.mul_f64(0.3);
            let mut k = 0u64;
            while found.len() < opts.ik_goals && t0.elapsed() < budget && k < 64 {
                let seed = if k == 0 {
                    Seed::Given(start.to_vec())
                } else {
                    Seed::Random
                };
                let o = IkOptions {
                    seed,
                    rng_seed: opts.rrt.seed.wrapping_mul(1000).wrapping_add(k),
                    timeout: Duration::from_millis(5),
                    ..IkOptions::default()
                };
                k += 1;
                if let Ok(s) = ik.solve(x, &o) {
                    any_ik = true;
                    if validator.state_valid(&s.q) {
                        if !found.iter().any(|f: &Vec<f64>| {
                            f.iter().zip(&s.q).all(|(a, b)| (a - b).abs() < 1e-3)
                        }) {
                            found.push(s.q);
                        }
                    } else if colliding.is_empty() {
                        colliding = describe(validator.checker(), &s.q);
                    }
                }
            }
            if found.is_empty() {
                return if any_ik {
                    fail(
                        PlanStatus::GoalInCollision,
                        format!("every IK solution collides, e.g. {colliding}"),
                    )
                } else {
                    fail(
                        PlanStatus::GoalUnreachable,
                        "no IK solution for the goal pose inside the limits".into(),
                    )
                };
            }
            found
        }
    };
    if goals.is_empty() {
        return fail(PlanStatus::InvalidInput, "empty goal set".into());
    }
    let mut valid_goals = Vec::new();
    let mut last_reason = String::new();
    let mut limit_fail = false;
    for g in &goals {
        if let Some(v) = limits_violation(checker, g) {
            if g.len() != checker.chain().dof() || g.iter().any(|x| !x.is_finite()) {
                return fail(PlanStatus::InvalidInput, format!("goal: {v}"));
            }
            limit_fail = true;
            last_reason = v;
        } else if !validator.state_valid(g) {
            last_reason = describe(validator.checker(), g);
        } else {
            valid_goals.push(g.clone());
        }
    }
    if valid_goals.is_empty() {
        return if limit_fail {
            fail(
                PlanStatus::GoalOutsideLimits,
                format!("goal: {last_reason}"),
            )
        } else {
            fail(
                PlanStatus::GoalInCollision,
                format!("goal collides: {last_reason}"),
            )
        };
    }
    let mut rrt = RrtConnect::new(&validator, opts.rrt.clone());
    let out = rrt.solve(start, &valid_goals, t0);
    let mut result = PlanResult {
        status: out.0,
        path: out.1,
        iterations: out.2,
        elapsed: t0.elapsed(),
        detail: String::new(),
    };
    if result.status == PlanStatus::Solved {
        if opts.simplify {
            result.path = simplify(
                &validator,
                &result.path,
                opts.shortcut_attempts,
                opts.rrt.seed,
            );
        }
        result.detail = format!("{} waypoints", result.path.len());
    } else {
        result.detail = format!("no path after {} iterations", result.iterations);
    }
    result.elapsed = t0.elapsed();
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::RobotSpheres;
    use crate::kinematics::Robot;
    use crate::kinematics::ik::random_config;
    use crate::plan::scenarios::{right_arm_checker, tabletop_problem};
    use rand::{Rng, SeedableRng};

    /// Every body's points move no farther than its bound along an edge, and a checked
    /// pair's points no farther relative to each other than the pair's bound: the per-body
    /// paddings of `edge_valid` rest on these.
    #[test]
    fn body_and_pair_displacements_bound_the_motion() {
        let robot = Robot::pr2();
        let spheres = RobotSpheres::pr2(&robot).unwrap();
        let p = tabletop_problem(&robot, &spheres, 9);
        let c = right_arm_checker(&robot, &spheres, &p.state, &p.obstacles);
        let v = MotionValidator::new(&c, 0.01);
        let pairs = c.moving_pairs();
        assert!(!pairs.is_empty());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let mut tight = 0usize;
        for _ in 0..80 {
            let a = random_config(c.chain(), &mut rng);
            let mut b = random_config(c.chain(), &mut rng);
            let shrink: f64 = rng.random_range(0.02..1.0);
            for j in 0..a.len() {
                b[j] = a[j] + (b[j] - a[j]) * shrink;
            }
            let d = v.displacement(&a, &b);
            let (body_d, pair_d) = v.body_displacements(&a, &b, d);
            let at_a = c.body_points(&a);
            for k in 1..=10 {
                let t = k as f64 / 10.0;
                let q: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + (y - x) * t).collect();
                let at_q = c.body_points(&q);
                let world =
                    |pose: &(nalgebra::Matrix3<f64>, nalgebra::Vector3<f64>),
                     p: &nalgebra::Vector3<f64>| pose.0 * p + pose.1;
                for (m, ((pa, pts), (pq, _))) in at_a.iter().zip(&at_q).enumerate() {
                    let moved = pts
                        .iter()
                        .map(|p| (world(pa, p) - world(pq, p)).norm())
                        .fold(0.0, f64::max);
                    assert!(moved <= body_d[m] * t + 1e-9, "body {m} moved {moved}");
                }
                for (pi, &(i, j, ji, jj)) in pairs.iter().enumerate() {
                    // The later body's points in the earlier body's frame.
                    let (e, l) = if ji <= jj { (i, j) } else { (j, i) };
                    let rel = |poses: &[(
                        (nalgebra::Matrix3<f64>, nalgebra::Vector3<f64>),
                        Vec<nalgebra::Vector3<f64>>,
                    )],
                               p: &nalgebra::Vector3<f64>| {
                        let (re, te) = &poses[e].0;
                        re.transpose() * (world(&poses[l].0, p) - te)
                    };
                    let moved = at_a[l]
                        .1
                        .iter()
                        .map(|p| (rel(&at_a, p) - rel(&at_q, p)).norm())
                        .fold(0.0, f64::max);
                    assert!(moved <= pair_d[pi] * t + 1e-9, "pair {pi} moved {moved}");
                    if pair_d[pi] < body_d[i] + body_d[j] {
                        tight += 1;
                    }
                }
            }
        }
        // The pair bounds are tighter than the sum of the bodies' for most pairs.
        assert!(tight > 0);
    }
}
