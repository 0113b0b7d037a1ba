//! Generated PR2 tabletop planning problems (the benchmark protocol of the planning issue):
//! a table with its top at 0.72 m in front of the robot, 3 to 6 boxes and cylinders on it,
//! sometimes a shelf board above it, torso at 0.2, arms at the side, and random
//! collision-free right-arm start and goal configurations, mostly with the gripper over
//! the table.

use std::time::Duration;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::collision::{CheckerOptions, GroupChecker, Obstacle, RobotSpheres};
use crate::kinematics::ik::random_config;
use crate::kinematics::{IkMode, IkOptions, IkSolver, Robot, Seed};

/// One generated problem.
#[derive(Debug, Clone)]
pub struct TabletopProblem {
    /// Seed it was generated from.
    pub seed: u64,
    /// Obstacles in `base_footprint` (the table first).
    pub obstacles: Vec<Obstacle>,
    /// Joint values of the whole robot (torso 0.2, left arm at the side).
    pub state: Vec<f64>,
    /// Right-arm start.
    pub start: Vec<f64>,
    /// Right-arm goal.
    pub goal: Vec<f64>,
}

/// The state the problems use: torso 0.2, left arm at the side, head looking at the table.
pub fn tabletop_state(robot: &Robot) -> Vec<f64> {
    robot
        .state_from_map([
            ("torso_lift_joint", 0.2),
            ("head_tilt_joint", 0.75),
            ("l_shoulder_pan_joint", 2.0),
            ("l_shoulder_lift_joint", 1.1),
            ("l_upper_arm_roll_joint", 1.6),
            ("l_elbow_flex_joint", -1.9),
            ("l_wrist_flex_joint", -0.5),
            ("r_gripper_l_finger_joint", 0.3),
        ])
        .expect("PR2 joint names")
}

/// A checker for the right arm in `obstacles`.
pub fn right_arm_checker(
    robot: &Robot,
    spheres: &RobotSpheres,
    state: &[f64],
    obstacles: &[Obstacle],
) -> GroupChecker {
    let g = robot.group("right_arm").expect("right_arm group");
    GroupChecker::new(
        robot,
        spheres,
        &g.joints,
        robot.link_id("torso_lift_link").expect("link"),
        robot.link_id("r_gripper_tool_frame").expect("link"),
        state,
        obstacles,
        None,
        &[],
        &CheckerOptions::default(),
    )
    .expect("valid problem")
}

/// Generates problem `seed` (deterministic).
pub fn tabletop_problem(robot: &Robot, spheres: &RobotSpheres, seed: u64) -> TabletopProblem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let state = tabletop_state(robot);
    let top = 0.72;
    let mut obstacles = vec![Obstacle::cuboid(
        "table",
        Vector3::new(0.8, 1.4, 0.04),
        Isometry3::translation(0.95, 0.0, top - 0.02),
    )];
    let n = rng.random_range(3..=6);
    let mut placed: Vec<(f64, f64, f64)> = Vec::new();
    let mut tries = 0;
    while obstacles.len() < n + 1 && tries < 200 {
        tries += 1;
        let x = rng.random_range(0.62..1.2);
        let y = rng.random_range(-0.55..0.55);
        let h = rng.random_range(0.05..0.25);
        let r = rng.random_range(0.03..0.07);
        if placed
            .iter()
            .any(|&(px, py, pr)| ((px - x).powi(2) + (py - y).powi(2)).sqrt() < pr + r + 0.05)
        {
            continue;
        }
        placed.push((x, y, r));
        let id = format!("object{}", obstacles.len());
        if rng.random_bool(0.5) {
            let yaw = rng.random_range(-1.5..1.5);
            let pose = Isometry3::from_parts(
                Translation3::new(x, y, top + h / 2.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            );
            obstacles.push(Obstacle::cuboid(
                &id,
                Vector3::new(1.4 * r, 1.4 * r, h),
                pose,
            ));
        } else {
            obstacles.push(Obstacle::cylinder(
                &id,
                r,
                h,
                Isometry3::translation(x, y, top + h / 2.0),
            ));
        }
    }
    if rng.random_bool(0.3) {
        let z = top + rng.random_range(0.38..0.5);
        obstacles.push(Obstacle::cuboid(
            "shelf",
            Vector3::new(0.35, 1.4, 0.02),
            Isometry3::translation(1.2, 0.0, z),
        ));
    }
    let checker = right_arm_checker(robot, spheres, &state, &obstacles);
    let validator = super::MotionValidator::new(&checker, 0.01);
    let ik = IkSolver::from_chain(checker.chain().clone());
    let x_torso = robot.frame_pose(
        &state,
        robot.link_id("base_footprint").unwrap(),
        robot.link_id("torso_lift_link").unwrap(),
    );
    let sample = |rng: &mut ChaCha8Rng| -> Vec<f64> {
        loop {
            if rng.random_bool(0.8) {
                // Gripper over the table: a tool pose above it, approach pointing down or forward.
                let p = Vector3::new(
                    rng.random_range(0.5..0.95),
                    rng.random_range(-0.6..0.3),
                    top + rng.random_range(0.08..0.35),
                );
                let pitch = rng.random_range(0.0..std::f64::consts::FRAC_PI_2);
                let yaw = rng.random_range(-0.8..0.8);
                let rot =
                    UnitQuaternion::from_euler_angles(rng.random_range(-1.0..1.0), pitch, yaw);
                let x_world = Isometry3::from_parts(Translation3::from(p), rot);
                let target = x_torso.inverse() * x_world;
                let o = IkOptions {
                    seed: Seed::Random,
                    rng_seed: rng.random(),
                    timeout: Duration::from_millis(2),
                    mode: IkMode::Pose,
                    ..IkOptions::default()
                };
                if let Ok(s) = ik.solve(&target, &o)
                    && validator.state_valid(&s.q)
                {
                    return s.q;
                }
            } else {
                let q = random_config(checker.chain(), rng);
                if validator.state_valid(&q) {
                    return q;
                }
            }
        }
    };
    let start = sample(&mut rng);
    let goal = sample(&mut rng);
    TabletopProblem {
        seed,
        obstacles,
        state,
        start,
        goal,
    }
}
