//! Reachability as MoveIt checked it in the paper: IK for the grasp and a pre-grasp
//! backed off along the approach axis, robot collisions against the scene cloud, and a
//! collision-free straight approach between the two.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::{Arm, Grasp, GraspError};
use crate::collision::{CheckerOptions, GroupChecker, PointCloud, RobotSpheres, voxel_filter};
use crate::kinematics::{IkMode, IkOptions, IkSolver, Robot, Seed};
use crate::plan::MotionValidator;

/// Options of [`Reachability`]. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct ReachabilityOptions {
    /// The arm whose gripper grasps [`Arm::Right`].
    pub arm: Arm,
    /// Group that reaches: the arm's joints and the torso [`right_arm_and_torso`].
    pub group: String,
    /// Pre-grasp distance back along the approach axis (m) [0.10].
    pub pregrasp_distance: f64,
    /// IK seeds tried per grasp (midpoint, then seeded random) [12].
    pub ik_seeds: usize,
    /// Voxel the cloud is reduced to for robot collision checks (m) [0.01].
    pub voxel: f64,
    /// Resolution of the approach's edge check (m) [0.01].
    pub resolution: f64,
}

impl Default for ReachabilityOptions {
    fn default() -> Self {
        ReachabilityOptions {
            arm: Arm::Right,
            group: "right_arm_and_torso".into(),
            pregrasp_distance: 0.10,
            ik_seeds: 12,
            voxel: 0.01,
            resolution: 0.01,
        }
    }
}

/// The PR2 gripper's finger joint angle for an opening (m), by the gripper's linear map
/// (0.548 rad at 0.088 m).
pub fn finger_angle(opening: f64) -> f64 {
    (0.548 * opening / 0.088).clamp(0.0, 0.548)
}

impl ReachabilityOptions {
    /// The defaults with `arm` grasping (and its group with the torso reaching).
    ///
    /// # Examples
    /// ```
    /// use pickplace::grasp::{Arm, ReachabilityOptions};
    /// let o = ReachabilityOptions::for_arm(Arm::Left);
    /// assert_eq!((o.arm, o.group.as_str()), (Arm::Left, "left_arm_and_torso"));
    /// assert_eq!(ReachabilityOptions::for_arm(Arm::Right), ReachabilityOptions::default());
    /// ```
    pub fn for_arm(arm: Arm) -> ReachabilityOptions {
        ReachabilityOptions {
            arm,
            group: arm.group_with_torso(),
            ..ReachabilityOptions::default()
        }
    }
}

/// IK and collision checks of grasps for one scene.
#[derive(Debug, Clone)]
pub struct Reachability {
    ik: IkSolver,
    /// The cloud without the target: the grasp itself may touch the target.
    free: GroupChecker,
    /// The whole cloud: the pre-grasp must not touch anything.
    full: GroupChecker,
    opts: ReachabilityOptions,
}

/// Sets the finger joints of `arm`'s gripper (and their mimics) in a full robot state to
/// `opening` metres apart.
pub fn set_finger_opening(robot: &Robot, state: &mut [f64], arm: Arm, opening: f64) {
    for j in arm.finger_joints() {
        if let Some(id) = robot.joint_id(&j)
            && let Some(k) = robot.variable_index(id)
        {
            state[k] = finger_angle(opening);
        }
    }
}

impl Reachability {
    /// Compiles the checks for `cloud` (world frame) with segment `target` to be grasped;
    /// the rest of the robot sits at `state` (full robot state), fingers open.
    pub fn new(
        robot: &Robot,
        spheres: &RobotSpheres,
        state: &[f64],
        cloud: &PointCloud,
        target: u32,
        opts: &ReachabilityOptions,
    ) -> Result<Reachability, GraspError> {
        super::check_fields(cloud)?;
        let mut state = state.to_vec();
        set_finger_opening(robot, &mut state, opts.arm, 0.05);
        let g = robot.require_group(&opts.group)?;
        let base = robot.require_link("base_footprint")?;
        let tip = robot.require_link(&opts.arm.tool_frame())?;
        let ik = IkSolver::new(robot, &g.joints, base, tip, &state)?;
        let labels = cloud.labels.as_deref();
        let all = voxel_filter(&cloud.points, opts.voxel);
        let others: Vec<Point3<f64>> = cloud
            .points
            .iter()
            .enumerate()
            .filter(|(i, _)| labels.is_none_or(|l| l[*i] != target))
            .map(|(_, p)| *p)
            .collect();
        let others = voxel_filter(&others, opts.voxel);
        // The fitted boxes of the proximal finger links cover the finger meshes generously
        // and touch the forearm's boxes at full wrist flex, where the meshes never meet (the
        // reference PR2 SRDF disables these pairs as Never): grasps from above need that flex.
        let allowed_self = Self::allowed_self(opts.arm);
        let copts = CheckerOptions {
            allowed_self,
            ..CheckerOptions::default()
        };
        let free = GroupChecker::new(
            robot,
            spheres,
            &g.joints,
            base,
            tip,
            &state,
            &[],
            Some(&others),
            &[],
            &copts,
        )?;
        let full = GroupChecker::new(
            robot,
            spheres,
            &g.joints,
            base,
            tip,
            &state,
            &[],
            Some(&all),
            &[],
            &copts,
        )?;
        Ok(Reachability {
            ik,
            free,
            full,
            opts: opts.clone(),
        })
    }

    /// The IK solver used (its chain orders the returned joint values).
    pub fn ik(&self) -> &IkSolver {
        &self.ik
    }

    /// The checker against the scene without the target.
    pub fn checker(&self) -> &GroupChecker {
        &self.free
    }

    /// The checker against the whole scene, target included.
    pub fn full_checker(&self) -> &GroupChecker {
        &self.full
    }

    /// The allowed-collision edits the checkers of `arm` use (its forearm against its
    /// proximal fingers).
    pub fn allowed_self(arm: Arm) -> Vec<(String, String)> {
        ["gripper_l_finger_link", "gripper_r_finger_link"]
            .iter()
            .map(|f| (arm.part("forearm_link"), arm.part(f)))
            .collect()
    }

    /// Joint values at the grasp and at the pre-grasp when `x_world_tool` is reachable
    /// without collision along a straight approach. Tries the pose and its half turn about
    /// the approach axis (the same grasp for a symmetric gripper).
    /// Returns the pose reached (either way round), the grasp and the pre-grasp joints.
    pub fn solve(
        &self,
        x_world_tool: &Isometry3<f64>,
    ) -> Option<(Isometry3<f64>, Vec<f64>, Vec<f64>)> {
        let flip = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
        );
        let validator = MotionValidator::new(&self.free, self.opts.resolution);
        for pose in [*x_world_tool, x_world_tool * flip] {
            let pre = pose * Isometry3::translation(-self.opts.pregrasp_distance, 0.0, 0.0);
            for s in 0..self.opts.ik_seeds.max(1) {
                let seed = if s == 0 { Seed::Midpoint } else { Seed::Random };
                // The closed form answers in microseconds or not at all: a short budget
                // (of sweep samples) keeps unreachable grasps cheap.
                let o = IkOptions {
                    mode: IkMode::Pose,
                    seed,
                    rng_seed: s as u64,
                    // Bounded by samples, not time, so that the machine's load does
                    // not change which grasps are reachable.
                    max_samples: 1000,
                    timeout: std::time::Duration::from_secs(1),
                    max_attempts: 8,
                    numeric_fallback: false,
                    ..IkOptions::default()
                };
                // Collision-free solutions only: the sweep goes on through the arm's
                // redundancy past colliding ones. Free by the approach's own (padded)
                // checker, since the approach ends there: a grasp free only by the exact
                // geometry had the approach refused.
                let Ok(qg) = self
                    .ik
                    .solve_accepting(&pose, &o, &mut |q| validator.checker().is_free(q))
                else {
                    continue;
                };
                // The pre-grasp near the grasp's solution: seed it there.
                let op = IkOptions {
                    seed: Seed::Given(qg.q.clone()),
                    ..o.clone()
                };
                let Ok(qp) = self
                    .ik
                    .solve_accepting(&pre, &op, &mut |q| self.full.is_free(q))
                else {
                    continue;
                };
                // The approach: joint-space interpolation must stay close to the straight
                // line (same IK branch) and collision-free.
                let far =
                    qg.q.iter()
                        .zip(&qp.q)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                if far > 1.5 || !validator.edge_valid(&qp.q, &qg.q) {
                    continue;
                }
                return Some((pose, qg.q, qp.q));
            }
        }
        None
    }

    /// Marks each grasp reachable (with its joint values) or not, and moves the reachable
    /// ones first, keeping their order.
    pub fn filter(&self, grasps: &mut [Grasp]) {
        for g in grasps.iter_mut() {
            match self.solve(&g.pose) {
                Some((pose, q, _)) => {
                    g.pose = pose;
                    g.reachable = true;
                    g.q = Some(q);
                }
                None => {
                    g.reachable = false;
                    g.q = None;
                }
            }
        }
        grasps.sort_by_key(|g| !g.reachable);
    }
}
