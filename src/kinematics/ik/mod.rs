//! Inverse kinematics.
//!
//! [`IkSolver`] solves for any chain of a group. For arms shaped like the PR2's (shoulder
//! pan/lift/roll with an offset pan axis, elbow flex, spherical wrist; all fixed
//! transforms pure translations along the link's x) it uses a closed-form solution with
//! the upper-arm roll as a sampled free parameter (the parameterisation IKFast uses for
//! the PR2), with any joints before the arm (the torso) swept as further free
//! parameters. Every other chain, and every mode the closed form cannot serve, goes to a
//! damped-least-squares Newton solver with joint limits enforced at every step and seeded
//! random restarts.

mod analytic;
mod numeric;

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::error::KinematicsError;
use super::fk::{Chain, pose_error};
use super::model::{JointId, LinkId, Robot};

pub use analytic::Pr2ArmAnalytic;

/// Where the solver starts.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Seed {
    /// The middle of every joint's limits (0 for continuous joints).
    #[default]
    Midpoint,
    /// Uniformly random inside the limits, drawn from [`IkOptions::rng_seed`].
    Random,
    /// Given values for the chain's joints (checked against the limits).
    Given(Vec<f64>),
}

/// What part of the target pose must be met.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IkMode {
    /// Position and orientation.
    #[default]
    Pose,
    /// Position only.
    Position,
    /// Position and the tool's approach (+x) axis; rotation about it is free (grasps).
    FreeApproachRotation,
}

/// Options of [`IkSolver::solve`]. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    /// Which constraints apply [`IkMode::Pose`].
    pub mode: IkMode,
    /// Initial guess [`Seed::Midpoint`].
    pub seed: Seed,
    /// Wall-clock budget [5 ms].
    pub timeout: Duration,
    /// Numeric restarts at most [200].
    pub max_attempts: usize,
    /// Position tolerance, metres [1e-5].
    pub pos_tolerance: f64,
    /// Rotation tolerance, radians [1e-4].
    pub rot_tolerance: f64,
    /// Seed of the random restarts [0].
    pub rng_seed: u64,
    /// Where the chain has a closed-form solver and its sweep found nothing, also try the
    /// numeric solver [true]. Off, an unreachable pose costs the sweep only (hot loops over
    /// many candidate poses).
    pub numeric_fallback: bool,
    /// Closed-form free-parameter samples at most [unlimited]: a budget that, unlike
    /// `timeout`, does not depend on how loaded the machine is, so that the same seed
    /// gives the same answer (hot loops set this and keep `timeout` as a safety net).
    pub max_samples: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            mode: IkMode::Pose,
            seed: Seed::Midpoint,
            timeout: Duration::from_millis(5),
            max_attempts: 200,
            pos_tolerance: 1e-5,
            rot_tolerance: 1e-4,
            rng_seed: 0,
            numeric_fallback: true,
            max_samples: usize::MAX,
        }
    }
}

/// A solution.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint values of the chain's active joints, inside limits (continuous wrapped to [-pi, pi]).
    pub q: Vec<f64>,
    /// Position error, metres.
    pub pos_err: f64,
    /// Rotation error, radians (for the modes that constrain rotation).
    pub rot_err: f64,
    /// Free-parameter samples or numeric restarts used.
    pub attempts: usize,
    /// Whether the closed form produced it.
    pub analytic: bool,
}

/// An IK solver for one chain of a robot.
#[derive(Debug, Clone)]
pub struct IkSolver {
    chain: Chain,
    analytic: Option<Pr2ArmAnalytic>,
    /// Names of the chain's joints, for error messages.
    names: Vec<String>,
}

pub(crate) fn wrap_angle(a: f64) -> f64 {
    // Most angles are in range already (and stay exact that way).
    if (-std::f64::consts::PI..std::f64::consts::PI).contains(&a) {
        return a;
    }
    let two_pi = std::f64::consts::TAU;
    let mut x = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if x < -std::f64::consts::PI {
        x += two_pi;
    }
    x
}

impl IkSolver {
    /// A solver for `group`'s joints on the chain `base` -> `tip`; joints on the chain that are
    /// not in the group take their values from `state`.
    ///
    /// # Examples
    /// ```
    /// use pickplace::kinematics::{IkOptions, IkSolver, Robot};
    /// let pr2 = Robot::pr2();
    /// let state = pr2.state_from_map([("torso_lift_joint", 0.2)]).unwrap();
    /// let ik = IkSolver::for_group(&pr2, "right_arm", "torso_lift_link", "r_gripper_tool_frame", &state).unwrap();
    /// let target = ik.chain().fk(&[-0.5, 0.3, -1.0, -1.2, 0.4, -0.8, 0.2]);
    /// let sol = ik.solve(&target, &IkOptions::default()).unwrap();
    /// assert!(sol.pos_err < 1e-6 && sol.rot_err < 1e-6);
    /// ```
    pub fn for_group(
        robot: &Robot,
        group: &str,
        base: &str,
        tip: &str,
        state: &[f64],
    ) -> Result<IkSolver, KinematicsError> {
        let g = robot.require_group(group)?;
        let base_id = robot.require_link(base)?;
        let tip_id = robot.require_link(tip)?;
        Self::new(robot, &g.joints.clone(), base_id, tip_id, state)
    }

    /// A solver moving `active` joints on `base` -> `tip` (all of them must lie on it).
    pub fn new(
        robot: &Robot,
        active: &[JointId],
        base: LinkId,
        tip: LinkId,
        state: &[f64],
    ) -> Result<IkSolver, KinematicsError> {
        let chain = Chain::with_state(robot, base, tip, Some(active), state)?;
        let analytic = Pr2ArmAnalytic::detect(&chain);
        let names = chain
            .joints()
            .iter()
            .map(|&j| robot.joint(j).name.clone())
            .collect();
        Ok(IkSolver {
            chain,
            analytic,
            names,
        })
    }

    /// A solver over an existing chain.
    pub fn from_chain(chain: Chain) -> IkSolver {
        let analytic = Pr2ArmAnalytic::detect(&chain);
        let names = (0..chain.dof())
            .map(|i| format!("chain joint {i}"))
            .collect();
        IkSolver {
            chain,
            analytic,
            names,
        }
    }

    /// The chain solved for.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Whether the closed-form solver applies to this chain.
    pub fn has_analytic(&self) -> bool {
        self.analytic.is_some()
    }

    /// The midpoint seed.
    pub fn midpoint(&self) -> Vec<f64> {
        let c = &self.chain;
        (0..c.dof())
            .map(|i| {
                if c.continuous()[i] {
                    0.0
                } else {
                    0.5 * (c.lower()[i] + c.upper()[i])
                }
            })
            .collect()
    }

    fn seed_values(
        &self,
        opts: &IkOptions,
        rng: &mut ChaCha8Rng,
    ) -> Result<Vec<f64>, KinematicsError> {
        let c = &self.chain;
        match &opts.seed {
            Seed::Midpoint => Ok(self.midpoint()),
            Seed::Random => Ok(random_config(c, rng)),
            Seed::Given(q) => {
                if q.len() != c.dof() {
                    return Err(KinematicsError::WrongLength {
                        expected: c.dof(),
                        got: q.len(),
                    });
                }
                for (i, &v) in q.iter().enumerate() {
                    if !v.is_finite() {
                        return Err(KinematicsError::NonFinite("seed".into()));
                    }
                    if !c.continuous()[i] && (v < c.lower()[i] - 1e-9 || v > c.upper()[i] + 1e-9) {
                        return Err(KinematicsError::OutsideLimits {
                            joint: self.names[i].clone(),
                            value: v,
                            lower: c.lower()[i],
                            upper: c.upper()[i],
                        });
                    }
                }
                Ok(q.clone())
            }
        }
    }

    /// Solves for `x_base_tip` = `target`.
    ///
    /// Errors: non-finite or unnormalised targets, seeds of the wrong length or outside the
    /// limits, and [`KinematicsError::Unreachable`] with the best residual when no
    /// solution within tolerance and limits was found in time.
    pub fn solve(
        &self,
        target: &Isometry3<f64>,
        opts: &IkOptions,
    ) -> Result<IkSolution, KinematicsError> {
        self.solve_accepting(target, opts, &mut |_| true)
    }

    /// As [`IkSolver::solve`], but a solution must also pass `accept` (typically a
    /// collision check, as MoveIt's IK validity callback): the closed form sweeps on through
    /// the arm's redundancy (torso, upper arm roll) past refused solutions, and the numeric
    /// solver restarts after one. A refused pose ends as [`KinematicsError::Unreachable`].
    ///
    /// # Examples
    /// ```
    /// use nalgebra::{Isometry3, Vector3};
    /// use pickplace::kinematics::{IkOptions, IkSolver, Robot};
    /// let robot = Robot::pr2();
    /// let group = robot.require_group("right_arm_and_torso").unwrap();
    /// let base = robot.require_link("base_footprint").unwrap();
    /// let tip = robot.require_link("r_gripper_tool_frame").unwrap();
    /// let ik = IkSolver::new(&robot, &group.joints, base, tip, &robot.default_state()).unwrap();
    /// let target = Isometry3::new(Vector3::new(0.6, -0.2, 0.9), Vector3::zeros());
    /// let any = ik.solve(&target, &IkOptions::default()).unwrap();
    /// // Refuse any solution with the upper arm roll below zero: another one is found.
    /// let roll = 3; // torso, shoulder pan, shoulder lift, upper arm roll, ...
    /// let picky = ik
    ///     .solve_accepting(&target, &IkOptions::default(), &mut |q| q[roll] >= 0.0)
    ///     .unwrap();
    /// assert!(picky.q[roll] >= 0.0);
    /// assert!(any.q.len() == picky.q.len());
    /// ```
    pub fn solve_accepting(
        &self,
        target: &Isometry3<f64>,
        opts: &IkOptions,
        accept: &mut dyn FnMut(&[f64]) -> bool,
    ) -> Result<IkSolution, KinematicsError> {
        let start = Instant::now();
        check_target(target)?;
        let mut rng = ChaCha8Rng::seed_from_u64(opts.rng_seed);
        let seed = self.seed_values(opts, &mut rng)?;
        let mut best = (f64::INFINITY, f64::INFINITY);
        let mut attempts = 0;
        if let Some(a) = &self.analytic
            && opts.mode != IkMode::Position
        {
            let free_rot = opts.mode == IkMode::FreeApproachRotation;
            let (found, n) = a.solve_accepting(
                &self.chain,
                target,
                &seed,
                free_rot,
                start,
                opts.timeout,
                opts.max_samples,
                accept,
            );
            if let Some(q) = found {
                let (pe, re) = self.residual(&q, target, opts.mode);
                if pe <= opts.pos_tolerance && re <= opts.rot_tolerance {
                    return Ok(IkSolution {
                        q,
                        pos_err: pe,
                        rot_err: re,
                        attempts: n,
                        analytic: true,
                    });
                }
                best = (pe, re);
            }
            if !opts.numeric_fallback {
                // The sweep's samples.
                return Err(KinematicsError::Unreachable {
                    pos_err: best.0,
                    rot_err: best.1,
                    attempts: n,
                });
            }
        }
        let mut ws = numeric::Workspace::new(self.chain.dof());
        let mut q0 = seed;
        while start.elapsed() < opts.timeout && attempts < opts.max_attempts.max(1) + 1 {
            attempts += 1;
            let q = numeric::solve(&self.chain, target, &q0, opts, &mut ws, start);
            let (pe, re) = self.residual(&q, target, opts.mode);
            if pe <= opts.pos_tolerance
                && re <= opts.rot_tolerance
                && self.chain.within_limits(&q)
                && accept(&q)
            {
                return Ok(IkSolution {
                    q,
                    pos_err: pe,
                    rot_err: re,
                    attempts,
                    analytic: false,
                });
            }
            if pe + 0.1 * re < best.0 + 0.1 * best.1 {
                best = (pe, re);
            }
            q0 = random_config(&self.chain, &mut rng);
        }
        Err(KinematicsError::Unreachable {
            pos_err: best.0,
            rot_err: best.1,
            attempts,
        })
    }

    /// Position and rotation residual of `q` against `target` under `mode`.
    pub fn residual(&self, q: &[f64], target: &Isometry3<f64>, mode: IkMode) -> (f64, f64) {
        let x = self.chain.fk(q);
        match mode {
            IkMode::Pose => pose_error(&x, target),
            IkMode::Position => (
                (x.translation.vector - target.translation.vector).norm(),
                0.0,
            ),
            IkMode::FreeApproachRotation => {
                let a = x.rotation * Vector3::x();
                let b = target.rotation * Vector3::x();
                let ang = a.cross(&b).norm().atan2(a.dot(&b));
                (
                    (x.translation.vector - target.translation.vector).norm(),
                    ang,
                )
            }
        }
    }
}

/// Uniformly random joint values inside a chain's limits.
pub fn random_config<R: Rng>(c: &Chain, rng: &mut R) -> Vec<f64> {
    (0..c.dof())
        .map(|i| {
            if c.continuous()[i] {
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)
            } else if c.upper()[i] > c.lower()[i] {
                rng.random_range(c.lower()[i]..c.upper()[i])
            } else {
                c.lower()[i]
            }
        })
        .collect()
}

/// Rejects NaN/infinite poses and quaternions that were far from unit norm.
pub fn check_target(target: &Isometry3<f64>) -> Result<(), KinematicsError> {
    let t = &target.translation.vector;
    let q = target.rotation.quaternion();
    if !(t.iter().all(|v| v.is_finite()) && q.coords.iter().all(|v| v.is_finite())) {
        return Err(KinematicsError::NonFinite("target pose".into()));
    }
    let n = q.norm();
    if (n - 1.0).abs() > 1e-6 {
        return Err(KinematicsError::UnnormalisedQuaternion { norm: n });
    }
    Ok(())
}

/// Builds a pose from `xyz` and a quaternion `[x, y, z, w]`, rejecting non-finite values and
/// quaternions whose norm is off by more than 1e-3 (nearly unit ones are renormalised).
///
/// # Examples
/// ```
/// use pickplace::kinematics::ik::pose_from_xyz_quat;
/// assert!(pose_from_xyz_quat([0.5, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]).is_ok());
/// assert!(pose_from_xyz_quat([0.5, 0.0, 0.0], [0.0, 0.0, 0.0, 2.0]).is_err());
/// assert!(pose_from_xyz_quat([f64::NAN, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]).is_err());
/// ```
pub fn pose_from_xyz_quat(
    xyz: [f64; 3],
    quat_xyzw: [f64; 4],
) -> Result<Isometry3<f64>, KinematicsError> {
    if !xyz.iter().chain(quat_xyzw.iter()).all(|v| v.is_finite()) {
        return Err(KinematicsError::NonFinite("pose".into()));
    }
    let q = nalgebra::Quaternion::new(quat_xyzw[3], quat_xyzw[0], quat_xyzw[1], quat_xyzw[2]);
    let n = q.norm();
    if (n - 1.0).abs() > 1e-3 {
        return Err(KinematicsError::UnnormalisedQuaternion { norm: n });
    }
    Ok(Isometry3::from_parts(
        nalgebra::Translation3::new(xyz[0], xyz[1], xyz[2]),
        nalgebra::UnitQuaternion::from_quaternion(q),
    ))
}

#[cfg(test)]
mod tests {
    use super::wrap_angle;
    use std::f64::consts::{PI, TAU};

    #[test]
    fn wrap_angle_lands_in_range_and_keeps_angles_already_there() {
        for a in [-PI, -3.0, -1e-300, 0.0, 1.0, PI - 1e-12] {
            assert_eq!(wrap_angle(a), a);
        }
        for k in -2000..=2000 {
            let a = k as f64 * 0.0137;
            let w = wrap_angle(a);
            assert!((-PI..PI).contains(&w), "{a} -> {w}");
            let turns = (a - w) / TAU;
            assert!((turns - turns.round()).abs() < 1e-9, "{a} -> {w}");
        }
        assert_eq!(wrap_angle(PI), -PI);
    }
}
