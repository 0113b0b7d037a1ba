//! Executing one pick-and-place in the simulated world: grasp selection and retries,
//! planned motions (pre-grasp, approach, lift, carry with the object attached, descend,
//! retreat), the grasp judged on the object's true shape, release and settling.

use std::f64::consts::FRAC_PI_2;
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector2, Vector3};

use super::{Perception, Reason, Stage, StepFailure, StepReport, Task};
use crate::collision::{AttachedObject, CheckerOptions, GroupChecker, ObstacleShape};
use crate::grasp::{
    Arm, Grasp, GraspOptions, HeuristicScorer, Reachability, ReachabilityOptions, check_on_shape,
    sample_grasps,
};
use crate::kinematics::{IkMode, IkOptions, IkSolver, Seed};
use crate::place::{
    Body, GeometricPrior, PlaceObject, PlaceOptions, PlaceScene, Relation, place, relation_holds,
};
use crate::plan::{Goal, MotionValidator, PlanOptions, PlanStatus, plan};
use crate::world::models::object_mesh;
use crate::world::{Category, Scene, SceneObject, Support};

/// What execution did, for pictures and reports.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Execution {
    /// The grasp executed (tool pose), if any.
    pub grasp: Option<Isometry3<f64>>,
    /// The placement distribution's map and the chosen placement.
    pub map: Option<crate::place::PlacementMap>,
}

/// Drops object `i` of `scene` straight down onto what is under it (a box's floor or a
/// bowl's shell when it fits inside, else the highest top under its footprint, else the
/// table) and reports whether it then rests stably: its centre over its support.
pub fn settle(scene: &mut Scene, i: usize) -> bool {
    let o = scene.objects[i].clone();
    let mut bottom = scene.table.top();
    let mut stable = true;
    let mut inside = false;
    for (k, c) in scene.objects.iter().enumerate() {
        if k == i || !c.category.is_container() || o.bottom() <= c.bottom() {
            continue;
        }
        let floor = match c.category {
            // Where the shell meets its footprint's farthest reach.
            Category::Bowl => c.bowl_floor(o.farthest_from(c.xyz[0], c.xyz[1])),
            _ => o.within(c, c.wall() - 0.003).then(|| c.wall().min(0.01)),
        };
        if let Some(f) = floor {
            bottom = c.bottom() + f;
            inside = true;
        }
    }
    if !inside {
        for (k, c) in scene.objects.iter().enumerate() {
            if k == i || c.top() > o.bottom() + 0.02 {
                continue;
            }
            let a = Body {
                centre: Vector3::from(o.xyz),
                size: Vector3::from(o.size),
                yaw: o.yaw,
            };
            let b = Body {
                centre: Vector3::new(c.xyz[0], c.xyz[1], c.xyz[2]),
                size: Vector3::new(c.size[0], c.size[1], 10.0),
                yaw: c.yaw,
            };
            // Footprints overlap: it rests on that top.
            let flat = |x: &Body| Body {
                centre: Vector3::new(x.centre.x, x.centre.y, 0.0),
                size: Vector3::new(x.size.x, x.size.y, 1.0),
                yaw: x.yaw,
            };
            if flat(&a).overlaps(&flat(&b), 0.0) && c.top() > bottom {
                bottom = c.top();
                stable =
                    c.footprint_contains(o.xyz[0], o.xyz[1], 0.0) && !c.category.is_container();
            }
        }
    }
    scene.objects[i].xyz[2] = bottom + o.size[2] / 2.0;
    stable
}

fn arm_q(task: &Task, chain: &crate::kinematics::Chain) -> Vec<f64> {
    chain.variables().iter().map(|&v| task.state[v]).collect()
}

fn set_arm_q(task: &mut Task, chain: &crate::kinematics::Chain, q: &[f64]) {
    for (k, &v) in chain.variables().iter().enumerate() {
        task.state[v] = q[k];
    }
}

fn set_fingers(task: &mut Task, opening: f64) {
    crate::grasp::set_finger_opening(&task.robot, &mut task.state, task.arm, opening);
}

/// Farthest horizontal reach of a gripper's tool frame from its arm's shoulder pan axis
/// ([`Arm::shoulder_xy`], m): the shoulder lift offset, upper arm, forearm and
/// wrist-to-tool lengths in a line.
const ARM_REACH: f64 = 0.1 + 0.4 + 0.321 + 0.18;

/// Whether `arm`'s wrist can be where the tool pose `x` puts it at all: the wrist flex
/// joint lies 0.18 m behind the tool frame along the approach, and at most the upper arm
/// and forearm (0.721 m) from the shoulder lift joint, which circles the pan axis at 0.1 m,
/// at a height the torso sets (0.79 to 1.10 m: `base_link` 0.051 m up, the torso lift
/// 0.7397 m above it and travelling 0.31 m). A necessary condition, not IK.
fn wrist_in_reach(arm: Arm, x: &Isometry3<f64>) -> bool {
    let w = x * Point3::new(-0.18, 0.0, 0.0);
    let h = (w.coords.xy() - arm.shoulder_xy()).norm() - 0.1;
    let (lo, hi) = (0.051 + 0.739675, 0.051 + 0.739675 + 0.31);
    let dz = if w.z < lo {
        lo - w.z
    } else if w.z > hi {
        w.z - hi
    } else {
        0.0
    };
    h.hypot(dz) <= 0.4 + 0.321 + 0.005
}

/// IK options for the closed form's whole sweep of the arm's redundancy from `seed`
/// (5,720 samples, about 0.2 ms), collisions ignored: bounded by samples, not time, so that
/// the machine's load does not change the answer.
fn whole_sweep(seed: &[f64]) -> IkOptions {
    IkOptions {
        seed: Seed::Given(seed.to_vec()),
        max_attempts: 1,
        max_samples: 6000,
        timeout: Duration::from_secs(1),
        numeric_fallback: false,
        ..IkOptions::default()
    }
}

/// One arm's grasps of a target, as [`Task::arm_grasps`] orders them.
struct ArmGrasps {
    arm: Arm,
    reach: Reachability,
    chain: crate::kinematics::Chain,
    grasps: Vec<Grasp>,
    /// How many grasps (the first) reach a rough goal of the placement.
    placeable: usize,
}

/// The target's distance from the nearer shoulder of the arms `tried` (m), when no grasp in
/// `grasps` puts the wrist of any of them within reach ([`wrist_in_reach`]).
fn beyond_reach(
    tried: &[ArmGrasps],
    grasps: &[Grasp],
    view: &crate::lang::features::SegmentView,
) -> Option<f64> {
    if tried
        .iter()
        .any(|a| grasps.iter().any(|g| wrist_in_reach(a.arm, &g.pose)))
    {
        return None;
    }
    tried
        .iter()
        .map(|a| (view.centre - a.arm.shoulder_xy()).norm())
        .min_by(f64::total_cmp)
}

/// Where the object would go, roughly, for `rel` with reference view `r` (object centre).
fn rough_goal(
    rel: Relation,
    r: &crate::lang::features::SegmentView,
    t: &crate::lang::features::SegmentView,
    table_z: f64,
) -> Vec<Vector3<f64>> {
    let d = 0.5 * (r.extent.max() + t.extent.max()) + 0.03;
    let z = match rel {
        Relation::OnTop | Relation::Inside => table_z + r.height + 0.01 + t.height / 2.0,
        _ => table_z + t.height / 2.0 + 0.01,
    };
    let c = r.centre;
    // The relation's region: along its direction, and slid across it as the contract allows.
    let (along, across) = match rel {
        Relation::Left => (Vector2::new(0.0, 1.0), Vector2::new(1.0, 0.0)),
        Relation::Right => (Vector2::new(0.0, -1.0), Vector2::new(1.0, 0.0)),
        Relation::Behind => (Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0)),
        Relation::InFront => (Vector2::new(-1.0, 0.0), Vector2::new(0.0, 1.0)),
        Relation::OnTop | Relation::Inside => {
            return vec![Vector3::new(c.x, c.y, z)];
        }
    };
    let slide = 0.4 * r.extent.max().max(t.extent.max());
    [(d, 0.0), (d, -slide), (d, slide), (d + 0.05, 0.0)]
        .iter()
        .map(|&(a, b)| {
            let q = c + along * a + across * b;
            Vector3::new(q.x, q.y, z)
        })
        .collect()
}

/// A solution of `pose` under `o` that `checker` finds free: the closed form sweeps on
/// through the arm's redundancy past colliding ones.
fn free_solution(
    ik: &IkSolver,
    checker: &GroupChecker,
    pose: &Isometry3<f64>,
    o: &IkOptions,
) -> Option<Vec<f64>> {
    ik.solve_accepting(pose, o, &mut |q| checker.is_free(q))
        .ok()
        .map(|sol| sol.q)
}

fn up(x: &Isometry3<f64>, dz: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(x.translation.vector + Vector3::new(0.0, 0.0, dz)),
        x.rotation,
    )
}

impl Task {
    /// Solves IK near `seed` and checks the configuration.
    fn ik_free(
        &self,
        ik: &IkSolver,
        checker: &GroupChecker,
        pose: &Isometry3<f64>,
        seed: &[f64],
    ) -> Option<Vec<f64>> {
        (0..6).find_map(|s| {
            let from = if s == 0 {
                Seed::Given(seed.to_vec())
            } else {
                Seed::Random
            };
            free_solution(ik, checker, pose, &self.free_ik_options(from, s, 600, 8))
        })
    }

    /// [`ik_free`](Self::ik_free) with ten times the samples of the arm's redundancy, from
    /// `seed` alone: for a pose just beside one reached (above a placement), where the
    /// solutions may lie in a narrow band of the sweep that 600 samples miss (a pre-place
    /// over a box at the edge of the workspace: in 30 tidy-up scenes, 152 pre-places that
    /// the short sweep missed had a collision-free solution within 6000 samples).
    fn ik_free_near(
        &self,
        ik: &IkSolver,
        checker: &GroupChecker,
        pose: &Isometry3<f64>,
        seed: &[f64],
    ) -> Option<Vec<f64>> {
        self.ik_free(ik, checker, pose, seed).or_else(|| {
            let o = self.free_ik_options(Seed::Given(seed.to_vec()), 0, 6000, 1);
            free_solution(ik, checker, pose, &o)
        })
    }

    /// The options of one try of [`ik_free`](Self::ik_free): the pose's closed form from
    /// `from`, the `k`-th random stream, `max_samples` samples of the redundancy.
    fn free_ik_options(
        &self,
        from: Seed,
        k: u64,
        max_samples: usize,
        max_attempts: usize,
    ) -> IkOptions {
        IkOptions {
            mode: IkMode::Pose,
            seed: from,
            rng_seed: self.opts.seed.wrapping_add(k),
            // A budget of samples, not of time, so that the answer does not depend on the
            // machine's load; the timeout is a safety net far beyond the budget (a 20 ms
            // timeout is reached when collision checks fill the sweep on a loaded machine,
            // and episodes then come out differently run alone and in a batch).
            max_samples,
            timeout: Duration::from_secs(1),
            max_attempts,
            numeric_fallback: false,
            ..IkOptions::default()
        }
    }

    /// The arm in use and the torso (from `base_footprint` to the tool frame) against
    /// `obstacles` and `cloud` as the robot stands now, carrying `attached`, with the
    /// forearm allowed to touch the proximal fingers as in [`Reachability`].
    fn arm_checker(
        &self,
        obstacles: &[crate::collision::Obstacle],
        cloud: &[Point3<f64>],
        attached: &[AttachedObject],
    ) -> Result<GroupChecker, crate::collision::CollisionError> {
        let g = &self
            .robot
            .group(&self.arm.group_with_torso())
            .expect("PR2 group")
            .joints;
        let base = self.robot.link_id("base_footprint").expect("link");
        let tip = self.robot.link_id(&self.arm.tool_frame()).expect("link");
        let copts = CheckerOptions {
            allowed_self: Reachability::allowed_self(self.arm),
            ..CheckerOptions::default()
        };
        GroupChecker::new(
            &self.robot,
            &self.spheres,
            g,
            base,
            tip,
            &self.state,
            obstacles,
            Some(cloud),
            attached,
            &copts,
        )
    }

    /// `arm`'s view of the sampled grasps: those its wrist can reach (all when none can),
    /// its reachability checks, and the grasps from which it reaches one of the rough
    /// `goals` of the placement first (counted in `placeable`), then the rest.
    #[allow(clippy::too_many_arguments)]
    fn arm_grasps(
        &self,
        arm: Arm,
        p: &Perception,
        label: u32,
        sampled: &[Grasp],
        goals: &[Vector3<f64>],
        x_world_est: &Isometry3<f64>,
        hand_clear: &dyn Fn(&Grasp) -> bool,
    ) -> Result<ArmGrasps, crate::grasp::GraspError> {
        // More candidates than usual, less those whose wrist the arm cannot reach at all:
        // far objects are reached only by leaning grasps that rank below the top-down
        // ones, which the wrist test passes but IK does not (an unreachable pose costs IK
        // little).
        let mut grasps: Vec<Grasp> = sampled
            .iter()
            .filter(|g| wrist_in_reach(arm, &g.pose))
            .cloned()
            .collect();
        if grasps.is_empty() {
            grasps = sampled.to_vec();
        }
        let reach = Reachability::new(
            &self.robot,
            &self.spheres,
            &self.state,
            &p.coarse,
            label,
            &ReachabilityOptions::for_arm(arm),
        )?;
        let chain = reach.ik().chain().clone();
        // A grasp is only as good as the placement it allows: the hand keeps its hold on
        // the way, so grasps from which the arm can reach the rough goal of the placement
        // (at some yaw the placement tries) come first, in their own order.
        let seed_q = arm_q(self, &chain);
        let yaw = x_world_est.rotation.euler_angles().2;
        let place_ok = |g: &Grasp| {
            let x_obj_tool = x_world_est.inverse() * g.pose;
            goals.iter().any(|c| {
                [0.0, FRAC_PI_2, -FRAC_PI_2, std::f64::consts::PI]
                    .iter()
                    .any(|dyaw| {
                        let goal = Isometry3::from_parts(
                            Translation3::from(*c),
                            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw + dyaw),
                        ) * x_obj_tool;
                        reach.ik().solve(&goal, &whole_sweep(&seed_q)).is_ok()
                    })
            })
        };
        let (grasps, placeable) = if goals.is_empty() {
            (grasps, 0)
        } else {
            let (ok, rest): (Vec<Grasp>, Vec<Grasp>) =
                grasps.into_iter().partition(|g| place_ok(g));
            let placeable = ok.len();
            let (mut first, later): (Vec<Grasp>, Vec<Grasp>) =
                ok.into_iter().partition(|g| hand_clear(g));
            first.extend(later);
            first.extend(rest);
            (first, placeable)
        };
        Ok(ArmGrasps {
            arm,
            reach,
            chain,
            grasps,
            placeable,
        })
    }

    /// A planned motion from `start` to `goal` (joint space), or why not.
    fn motion(
        &self,
        checker: &GroupChecker,
        start: &[f64],
        goal: &[f64],
        report: &mut StepReport,
    ) -> Result<Vec<Vec<f64>>, String> {
        let t = Instant::now();
        let mut opts = PlanOptions::default();
        opts.rrt.seed = self.opts.seed;
        opts.rrt.timeout = Duration::from_millis(500);
        let r = plan(checker, start, &Goal::Joints(goal.to_vec()), &opts);
        report.plan_us += t.elapsed().as_secs_f64() * 1e6;
        if r.status == PlanStatus::Solved {
            report.waypoints += r.path.len();
            Ok(r.path)
        } else {
            Err(format!("{} ({})", r.status.as_str(), r.detail))
        }
    }

    /// Executes one pick (and place, when `place_req` is given) of view `target`, booking
    /// the computation after the grasp candidates to `reach_us` (up to the grasp, or all of
    /// it when nothing was grasped) and `place_us` (after the grasp).
    pub(crate) fn execute(
        &mut self,
        p: &Perception,
        target: usize,
        place_req: Option<(Relation, usize)>,
        report: &mut StepReport,
    ) -> Execution {
        let t = Instant::now();
        let (g0, r0, s0) = (report.grasp_us, report.reach_us, report.simulate_us);
        let mut sampled = None;
        let mut exec = self.execute_inner(p, target, place_req, None, &mut sampled, report);
        let out_of_reach = report.failure.as_ref().is_some_and(|f| {
            f.is(Stage::Place, Reason::OutOfReach)
                || f.is(Stage::Place, Reason::NoReachablePlacement)
        });
        // Held, but set back down because no placement was within the arm's reach: a person
        // tries once more with the other hand.
        if report.grasped && out_of_reach {
            let first = (report.clone(), exec.clone(), self.arm);
            let other = match self.arm {
                Arm::Right => Arm::Left,
                Arm::Left => Arm::Right,
            };
            report.grasped = false;
            report.failure = None;
            report.arm = None;
            exec = self.execute_inner(p, target, place_req, Some(other), &mut sampled, report);
            if !report.grasped {
                // The other arm reached no grasp: the first try's account stands.
                report.grasped = true;
                report.failure = first.0.failure;
                report.arm = first.0.arm;
                report.placement = first.0.placement;
                exec = first.1;
                self.arm = first.2;
            }
        }
        let rest = t.elapsed().as_secs_f64() * 1e6
            - (report.grasp_us - g0)
            - (report.reach_us - r0)
            - (report.simulate_us - s0);
        if report.grasped {
            report.place_us += rest;
        } else {
            report.reach_us += rest;
        }
        exec
    }

    /// The pick and place of [`Task::execute`], which times it, with `only` that arm or (None)
    /// the arm it chooses, from the grasp candidates in `sampled` (sampled into it when
    /// None).
    fn execute_inner(
        &mut self,
        p: &Perception,
        target: usize,
        place_req: Option<(Relation, usize)>,
        only: Option<Arm>,
        sampled: &mut Option<crate::grasp::GraspResult>,
        report: &mut StepReport,
    ) -> Execution {
        let mut exec = Execution::default();
        let view = &p.views[target];
        let label = view.label;
        let Some(obj_id) = self.object_of(view) else {
            report.failure = Some(StepFailure::new(
                Stage::Perceive,
                Reason::NotAnObject,
                "the chosen segment is no object",
            ));
            return exec;
        };
        let oi = self
            .scene
            .object_index(&obj_id)
            .expect("object_of returns scene ids");
        let failed = |stage, reason, detail: String| {
            StepFailure::new(stage, reason, detail).with_ids([Some(obj_id.clone())])
        };
        // Grasps.
        // More candidates than usual, less those whose wrist the arm cannot reach at all:
        // far objects are reached only by leaning grasps that rank below the top-down ones,
        // which the wrist test passes but IK does not (an unreachable pose costs IK little).
        let gopts = GraspOptions {
            seed: self.opts.seed,
            max_grasps: 3 * GraspOptions::default().max_grasps,
            ..GraspOptions::default()
        };
        // (A second try with the other arm has the first try's candidates.)
        let result = match sampled.take() {
            Some(r) => Ok(r),
            None => {
                let t_grasp = Instant::now();
                let r = sample_grasps(&p.cloud, label, &self.gripper, &gopts, &HeuristicScorer);
                report.grasp_us += t_grasp.elapsed().as_secs_f64() * 1e6;
                r
            }
        };
        if let Ok(r) = &result {
            *sampled = Some(r.clone());
        }
        let body_axis = result.as_ref().ok().and_then(|r| r.body_axis);
        let t_reach = Instant::now();
        let sampled = match result {
            Ok(r) if !r.grasps.is_empty() => r.grasps,
            Ok(r) => {
                report.failure = Some(failed(
                    Stage::Grasp,
                    Reason::NoGrasp,
                    r.reason.map(|x| x.explain()).unwrap_or("no grasp").into(),
                ));
                return exec;
            }
            Err(e) => {
                report.failure = Some(failed(Stage::Grasp, Reason::InvalidCloud, e.to_string()));
                return exec;
            }
        };
        let friction = gopts.friction_deg.to_radians();
        // The object as perceived (on the perceived table).
        let table_z = p
            .plane
            .map(|pl| pl.d / pl.normal.z)
            .unwrap_or(self.scene.table.top());
        let est = Body {
            centre: Vector3::new(view.centre.x, view.centre.y, table_z + view.height / 2.0),
            size: Vector3::new(view.extent.x, view.extent.y, view.height),
            yaw: view.yaw,
        };
        // The same object by the smallest rectangle around its footprint (tighter where
        // the principal axes are off), for a second look when nothing seems to fit.
        let est_rect = Body {
            centre: Vector3::new(
                view.rect.centre.x,
                view.rect.centre.y,
                table_z + view.height / 2.0,
            ),
            size: Vector3::new(view.rect.extent.x, view.rect.extent.y, view.height),
            yaw: view.rect.yaw,
        };
        let x_world_est = Isometry3::from_parts(
            Translation3::from(est.centre),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), est.yaw),
        );
        let goals = place_req
            .map(|(rel, r)| rough_goal(rel, &p.views[r], view, table_z))
            .unwrap_or_default();
        // Beside its reference, a side-held object brings the hand down to the height it is
        // held at: a hand lower than a neighbour of the goal's touches it there (a bottle
        // held at mid-height beside a box). Such grasps come later.
        let side = place_req.is_some_and(|(rel, _)| rel.direction().is_some());
        let neighbour_top = p
            .views
            .iter()
            .enumerate()
            .filter(|&(k, v)| {
                k != target && goals.iter().any(|c| (v.centre.xy() - c.xy()).norm() < 0.25)
            })
            .map(|(_, v)| v.height)
            .fold(0.0, f64::max);
        let hand_clear = |g: &Grasp| {
            !side || {
                let x_obj_tool = x_world_est.inverse() * g.pose;
                hand_low(&x_obj_tool, g.width) + est.size.z / 2.0 > neighbour_top + 0.005
            }
        };
        let mut held: Option<(Isometry3<f64>, Vec<f64>, Isometry3<f64>, f64)> = None; // (tool pose, q, x_tool_obj_true, opening)
        let mut reachable_any = false;
        let mut missed: Vec<Isometry3<f64>> = Vec::new();
        let mut reached_by: Option<crate::kinematics::Chain> = None;
        // The right arm, and the left where the right reaches none of the grasps (an
        // object far to the robot's left: on fresh episodes from 11,000,000, 8 of the 11
        // targets that no right-arm grasp reached stood beyond 0.78 m and 0.17 m left);
        // the left first where the placement's rough goal lies on the left half of the
        // table and the left arm reaches it from more grasps than the right (which reaches
        // it from few), or the right from none.
        let prepare = |task: &Task, arm: Arm| {
            task.arm_grasps(arm, p, label, &sampled, &goals, &x_world_est, &hand_clear)
        };
        let mut queue: Vec<ArmGrasps> = Vec::with_capacity(2);
        match prepare(self, only.unwrap_or(Arm::Right)) {
            Ok(a) => queue.push(a),
            Err(e) => {
                report.failure = Some(failed(Stage::Grasp, Reason::InvalidCloud, e.to_string()));
                return exec;
            }
        }
        // With `only` (a second try), that arm alone.
        let nk = if only.is_some() { 1 } else { 2 };
        let goal_y = goals.iter().map(|g| g.y).sum::<f64>() / goals.len().max(1) as f64;
        // The left arm's grasps are worth ordering (a few milliseconds of IK) only where the
        // right reaches the goal from few: with fewer than 10, the same episodes succeeded
        // as with any number on 11,000,000, one more on 9,000,000, in less time.
        if only.is_none()
            && !goals.is_empty()
            && (queue[0].placeable == 0 || (goal_y > 0.0 && queue[0].placeable < 10))
        {
            match prepare(self, Arm::Left) {
                Ok(a) if a.placeable > queue[0].placeable => queue.insert(0, a),
                Ok(a) => queue.push(a),
                Err(e) => {
                    report.failure =
                        Some(failed(Stage::Grasp, Reason::InvalidCloud, e.to_string()));
                    return exec;
                }
            }
        }
        for k in 0..nk {
            if k == queue.len() {
                match prepare(self, Arm::Left) {
                    Ok(a) => queue.push(a),
                    Err(e) => {
                        report.failure =
                            Some(failed(Stage::Grasp, Reason::InvalidCloud, e.to_string()));
                        return exec;
                    }
                }
            }
            let ArmGrasps {
                arm,
                ref reach,
                ref chain,
                ref grasps,
                ..
            } = queue[k];
            self.arm = arm;
            for g in grasps {
                if report.grasp_attempts >= self.opts.grasp_attempts {
                    break;
                }
                // After a miss, a person tries a different grasp, not the same one again.
                let like_a_miss = missed.iter().any(|m| {
                    let dp = (m.translation.vector - g.pose.translation.vector).norm();
                    let ax = (m.rotation * Vector3::x()).dot(&(g.pose.rotation * Vector3::x()));
                    let ay = (m.rotation * Vector3::y())
                        .dot(&(g.pose.rotation * Vector3::y()))
                        .abs();
                    dp < 0.02 && ax > 30f64.to_radians().cos() && ay > 30f64.to_radians().cos()
                });
                if like_a_miss {
                    continue;
                }
                let Some((pose, qg, qp)) = reach.solve(&g.pose) else {
                    continue;
                };
                reachable_any = true;
                let start = arm_q(self, chain);
                let Ok(_path) = self.motion(reach.full_checker(), &start, &qp, report) else {
                    continue;
                };
                // At the pre-grasp; approach (checked by `solve`) and close.
                report.grasp_attempts += 1;
                report.actions += 1;
                set_arm_q(self, chain, &qp);
                let o = &self.scene.objects[oi];
                let mesh = object_mesh(o.category, o.size);
                let x_obj = o.pose();
                let verdict =
                    check_on_shape(&self.gripper, &pose, g.opening, &mesh, &x_obj, friction);
                if verdict.ok {
                    exec.grasp = Some(pose);
                    set_arm_q(self, chain, &qg);
                    held = Some((pose, qg, pose.inverse() * x_obj, verdict.width));
                    break;
                }
                // Missed: the fingers close on nothing firm; back to the pre-grasp.
                missed.push(g.pose);
            }
            if reachable_any {
                reached_by = Some(chain.clone());
                break;
            }
        }
        let (Some((x_grasp, qg, x_tool_obj, width)), Some(chain)) = (held, reached_by) else {
            report.failure = Some(if reachable_any && report.grasp_attempts > 0 {
                failed(
                    Stage::Execute,
                    Reason::NotHeld,
                    "the grasps tried did not hold".into(),
                )
            } else if reachable_any {
                failed(
                    Stage::Plan,
                    Reason::NoPath,
                    "no motion to the pre-grasp of a reachable grasp was found".into(),
                )
            } else if let Some(d) = beyond_reach(&queue, &sampled, view) {
                // No grasp puts the wrist where an arm can bring it: decided before any
                // motion, from the geometry alone.
                failed(
                    Stage::Grasp,
                    Reason::OutOfReach,
                    format!(
                        "the object is {d:.2} m from the nearer shoulder: no grasp puts the \
                         wrist within the arm's reach"
                    ),
                )
            } else {
                failed(
                    Stage::Grasp,
                    Reason::NoReachableGrasp,
                    "no grasp is reachable without collision by either arm".into(),
                )
            });
            self.back_home();
            return exec;
        };
        report.arm = Some(self.arm.name().into());
        report.grasped = true;
        report.reach_us += t_reach.elapsed().as_secs_f64() * 1e6;
        set_fingers(self, width);
        // The object as perceived, in the hand.
        let x_tool_est = x_grasp.inverse() * x_world_est;
        // Motions with the object attached: against the cloud without the object.
        let labels = p.coarse.labels.as_deref().unwrap_or(&[]);
        let others: Vec<Point3<f64>> = p
            .coarse
            .points
            .iter()
            .enumerate()
            .filter(|(i, _)| labels.get(*i) != Some(&label))
            .map(|(_, q)| *q)
            // Nor the points left where the object stood (its edge pixels that the
            // segmentation gave to the background): nothing else can be in that space.
            .filter(|q| {
                let l = x_world_est.inverse_transform_point(q);
                !(l.x.abs() < est.size.x / 2.0 + 0.015
                    && l.y.abs() < est.size.y / 2.0 + 0.015
                    && q.z > table_z + 0.005
                    && l.z < est.size.z / 2.0 + 0.01)
            })
            .collect();
        let others = crate::collision::voxel_filter(&others, 0.01);
        // The attached box, its bottom raised 1.5 cm so that lifting off and setting down
        // do not count the support as a collision.
        let lift_bottom = 0.015;
        let shape = ObstacleShape::Box {
            size: Vector3::new(est.size.x, est.size.y, (est.size.z - lift_bottom).max(0.01)),
        };
        let attached = AttachedObject {
            id: obj_id.clone(),
            link: self.arm.tool_frame(),
            shape,
            pose: x_tool_est * Isometry3::translation(0.0, 0.0, lift_bottom / 2.0),
            touch_links: self.arm.gripper_links(),
            allowed_obstacles: vec![],
        };
        let carrying = match self.arm_checker(&[], &others, std::slice::from_ref(&attached)) {
            Ok(c) => c,
            Err(e) => {
                report.failure = Some(failed(Stage::Plan, Reason::InvalidScene, e.to_string()));
                self.put_down(oi, &x_grasp, &x_tool_obj);
                return exec;
            }
        };
        let ik = IkSolver::from_chain(carrying.chain().clone());
        let validator = MotionValidator::new(&carrying, 0.01);
        // Lift.
        let mut q_lift = None;
        let mut blocked = Vec::new();
        for dz in [0.12, 0.08, 0.05] {
            if let Some(q) = self.ik_free(&ik, &carrying, &up(&x_grasp, dz), &qg) {
                if validator.edge_valid(&qg, &q) {
                    q_lift = Some(q);
                    break;
                }
                blocked.push(q);
            }
        }
        // Where the straight joint-space lift sweeps the arm into a neighbour (the IK's
        // elbow differs from the grasp's), a planned one from the grasp may not.
        if q_lift.is_none() {
            q_lift = blocked
                .into_iter()
                .find(|q| self.motion(&carrying, &qg, q, report).is_ok());
        }
        let Some(q_lift) = q_lift else {
            report.failure = Some(failed(
                Stage::Plan,
                Reason::Collision,
                "cannot lift the object without collision".into(),
            ));
            // Let go where it stands, and the arm back out of the camera's view.
            self.put_down(oi, &x_grasp, &x_tool_obj);
            return exec;
        };
        set_arm_q(self, &chain, &q_lift);
        let o_now = &mut self.scene.objects[oi];
        let lifted = x_grasp * x_tool_obj;
        o_now.xyz = [
            lifted.translation.x,
            lifted.translation.y,
            lifted.translation.z + 0.12,
        ];
        let Some((rel, ref_view)) = place_req else {
            // A pick without a place: put it back where it was.
            report.failure = Some(failed(
                Stage::Place,
                Reason::NoPlacementAsked,
                "no placement was asked for; the object was put back".into(),
            ));
            self.put_down(oi, &x_grasp, &x_tool_obj);
            return exec;
        };
        // The placement problem as perceived: each object as the box along its footprint's
        // principal axes, a little larger than seen; when that leaves no room, a second
        // look with the smallest rectangles around the footprints (tighter where the axes
        // are off, as for a box seen from one side) before saying so.
        let x_tool_est_rect = x_grasp.inverse()
            * Isometry3::from_parts(
                Translation3::from(est_rect.centre),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), est_rect.yaw),
            );
        // A held mug's handle turns with a yaw that is poorly seen, and its extent along
        // the table's axes with it: beside a reference, first a look with the mug as the
        // square around its turning box (the relation then holds at any yaw).
        let held_cat = most_likely(&view.category);
        let held_mug = held_cat == Category::Mug && rel.direction().is_some();
        // The boxes as perceived are read strictly first: a side relation's alignment no
        // wider than each object's narrowest side, a round reference by the disc behind
        // what the camera sees of it. That leaves fewer placements to the arm: where none
        // of them is within its reach, the boxes as seen (unless strictly changed nothing:
        // neither a side relation nor a round reference).
        let strict_differs =
            rel.direction().is_some() || most_likely(&p.views[ref_view].category).is_round();
        // "Beside" ([`Task::beside`]): the side it stands on first, then the other side, the
        // object still in hand.
        let sides = match (self.beside, rel) {
            (true, Relation::Left) => vec![Relation::Left, Relation::Right],
            (true, Relation::Right) => vec![Relation::Right, Relation::Left],
            _ => vec![rel],
        };
        let tries: Vec<(Relation, bool)> = sides
            .iter()
            .flat_map(|&side| [(side, true), (side, false)])
            .filter(|&(_, strict)| strict || strict_differs)
            .collect();
        'fit: for (ti, &(rel, strict)) in tries.iter().enumerate() {
            let more = ti + 1 < tries.len();
            report.relation = Some(rel.name().to_owned());
            let looks = [
                (false, est, x_tool_est, true),
                (false, est, x_tool_est, false),
                (true, est_rect, x_tool_est_rect, false),
            ];
            let popts = PlaceOptions {
                modes: 10,
                ..PlaceOptions::default()
            };
            let prior = GeometricPrior::default();
            let mut chosen = None;
            for (tight, est, x_tool_est, turning) in looks {
                if turning && !held_mug {
                    continue;
                }
                // The placement problem as perceived.
                let mut objs: Vec<PlaceObject> = Vec::new();
                for (k, v) in p.views.iter().enumerate() {
                    let cat = match most_likely(&v.category) {
                        // To go inside what is as large as only a container is, though the
                        // category model names something else (a box half out of the camera's
                        // view, or filled): the likelier container.
                        c if k == ref_view
                            && rel == Relation::Inside
                            && !c.is_container()
                            && super::container_like(v) =>
                        {
                            if v.category[Category::Box as usize]
                                >= v.category[Category::Bowl as usize]
                            {
                                Category::Box
                            } else {
                                Category::Bowl
                            }
                        }
                        c => c,
                    };
                    // A box to put something in by the smallest rectangle around its footprint:
                    // the points of an open box seen from one side (the near walls' outsides,
                    // the far walls' insides, the floor) turn its principal axes off its edges
                    // by up to 70 degrees, and the box along them is centimetres too large,
                    // which put objects on its walls.
                    let tight =
                        tight || (k == ref_view && rel == Relation::Inside && cat == Category::Box);
                    // A little larger than seen: the far side is hidden and depth is noisy.
                    // What already stands in the container to put it in is seen from above, its
                    // top's outline nearly whole: 5 mm is margin enough, and the 2 cm of the rest
                    // would leave no room for a third object in a box that holds three (held-out
                    // tidy scenes from 8,100,000: 85.3% of objects in the right box with 5 mm,
                    // 81.1% with 2 cm).
                    let in_container = rel == Relation::Inside
                        && k != ref_view
                        && (v.centre - p.views[ref_view].rect.centre).norm()
                            < 0.5 * p.views[ref_view].rect.extent.y;
                    let grown = if k == target {
                        // Into a container the margins of its walls, of what stands in it and of
                        // the held object add up in a small space: half the held object's
                        // margin there (fresh tidy scenes from 8,200,000: 84.0% in the right
                        // box with half the margin, 81.8% with all of it; placing on the seeds
                        // from 7M and 6M as good or better).
                        if rel == Relation::Inside { 0.005 } else { 0.01 }
                    } else if in_container {
                        0.005
                    } else {
                        0.02
                    };
                    let size = if k == target {
                        est.size + Vector3::new(grown, grown, 0.0)
                    } else {
                        let e = if tight { v.rect.extent } else { v.extent };
                        Vector3::new(e.x + grown, e.y + grown, v.height)
                    };
                    let (size, grown) = if k == target && turning {
                        let d = size.x.hypot(size.y);
                        (Vector3::new(d, d, size.z), grown + d - size.x.max(size.y))
                    } else {
                        (size, grown)
                    };
                    let wall = match cat {
                        Category::Box => 0.006,
                        // A bowl holds what fits within its inner rim (its shell is 6% of its
                        // width thick there, `SceneObject::inside`), with room for the extent's
                        // noise; physics settles it on the shell.
                        Category::Bowl => 0.003 + 0.10 * v.extent.x.min(v.extent.y),
                        _ => 0.0,
                    };
                    // Read strictly, a round reference is the disc behind what the camera
                    // sees of it: the box of its near half lies up to a centimetre and a half
                    // towards the camera.
                    let disc = strict && k == ref_view && cat.is_round();
                    objs.push(PlaceObject {
                        id: format!("segment{}", v.label),
                        body: Body {
                            centre: if tight || disc {
                                Vector3::new(
                                    v.rect.centre.x,
                                    v.rect.centre.y,
                                    table_z + v.height / 2.0,
                                )
                            } else {
                                Vector3::new(v.centre.x, v.centre.y, table_z + v.height / 2.0)
                            },
                            size,
                            yaw: if tight { v.rect.yaw } else { v.yaw },
                        },
                        category: Some(cat),
                        wall,
                        grown,
                        // The smallest rectangle's short side: a cube's principal axes are
                        // any, and its box along them up to 1.4 times as wide.
                        narrowest: strict.then(|| v.rect.extent.x.min(v.rect.extent.y)),
                    });
                }
                // The held object's box stays on the table at the placement's yaw; a round
                // object's true footprint (a disc inside that box) then does at any true yaw. A
                // mug's box (its handle) turns with a yaw that is poorly seen: keep its corners on
                // the table at any yaw.
                let (mut tmin, mut tmax) = table_extent(p, table_z);
                if held_cat == Category::Mug {
                    let r = 0.5 * est.size.x.max(est.size.y);
                    let extra = (std::f64::consts::SQRT_2 - 1.0) * r;
                    tmin += Vector2::repeat(extra);
                    tmax -= Vector2::repeat(extra);
                }
                let ps = PlaceScene {
                    table_min: tmin,
                    table_max: tmax,
                    table_top: table_z,
                    objects: objs,
                };
                // Where the arm can put the object down (IK on a 3 cm grid with the object as held
                // now, at its placement height), as a mask on the distribution.
                let inner: &dyn crate::place::PlacementSource = match &self.relnet {
                    Some(n) => n,
                    None => &prior,
                };
                // Only where the distribution has mass (within a mask cell's reach) is IK worth
                // asking: the mask multiplies the map, and nothing comes of the rest.
                let dist = inner.map(&ps, &ps.objects[target].body, rel, ref_view);
                let floor = 1e-6 * dist.max();
                let mut mask = crate::place::PlacementMap::over_table(&ps, 0.03);
                let z_place = match rel {
                    Relation::OnTop => ps.objects[ref_view].body.top() + est.size.z / 2.0,
                    // Into a container: released just above its rim (the fingers stay out of it).
                    Relation::Inside => ps.objects[ref_view].body.top() + 0.01 + est.size.z / 2.0,
                    _ => table_z + est.size.z / 2.0,
                };
                // (The same options for every cell: built once.)
                let sweep = whole_sweep(&q_lift);
                for iy in 0..mask.ny {
                    for ix in 0..mask.nx {
                        let c = mask.centre(ix, iy);
                        // Beyond the arm's length from the shoulder pan axis no IK can succeed.
                        if (c - self.arm.shoulder_xy()).norm() > ARM_REACH {
                            continue;
                        }
                        let mass = [-0.03, 0.0, 0.03].iter().any(|&dx| {
                            [-0.03, 0.0, 0.03]
                                .iter()
                                .any(|&dy| dist.at(&(c + Vector2::new(dx, dy))) > floor)
                        });
                        if !mass {
                            continue;
                        }
                        let x_world_obj = Isometry3::from_parts(
                            Translation3::new(c.x, c.y, z_place + 0.01),
                            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), est.yaw),
                        );
                        if ik
                            .solve(&(x_world_obj * x_tool_est.inverse()), &sweep)
                            .is_ok()
                        {
                            mask.values[iy * mask.nx + ix] = 1.0;
                        }
                    }
                }
                let source = crate::place::Masked { inner, mask };
                // The hand sticks out of a side-held object's footprint (the palm behind it, the
                // fingers beside it) at the height of its neighbours: first look for room for
                // object and hand together, then for the object alone (IK and collision decide).
                let hand = hand_protrusion(&x_tool_est.inverse(), &est.size, width);
                let with_hand = if hand.norm() > 0.005 && rel != Relation::Inside {
                    let mut ph = ps.clone();
                    ph.objects[target].body.size += Vector3::new(2.0 * hand.x, 2.0 * hand.y, 0.0);
                    ph.objects[target].grown += 2.0 * hand.x.max(hand.y);
                    place(&ph, target, rel, ref_view, &source, &popts)
                        .ok()
                        .map(|mut r| {
                            r.placements.retain_mut(|pl| {
                                pl.body.size = ps.objects[target].body.size;
                                crate::place::placement_valid(&ps, target, rel, ref_view, &pl.body)
                            });
                            r
                        })
                        .filter(|r| !r.placements.is_empty())
                } else {
                    None
                };
                let result = match place(&ps, target, rel, ref_view, &source, &popts) {
                    Ok(mut r) => {
                        if let Some(h) = &with_hand {
                            // Room for the hand too first, then the rest.
                            let mut first = h.placements.clone();
                            first.extend(r.placements);
                            r.placements = first;
                        }
                        r
                    }
                    Err(e) => {
                        let reason = match &e {
                            crate::place::PlaceError::NotAContainer { .. } => Reason::NotAContainer,
                            crate::place::PlaceError::SelfReference(_) => Reason::ReferenceIsTarget,
                            _ => Reason::InvalidScene,
                        };
                        report.failure = Some(
                            failed(Stage::Place, reason, e.to_string())
                                .with_ids([report.reference_id.clone()]),
                        );
                        self.put_down(oi, &x_grasp, &x_tool_obj);
                        return exec;
                    }
                };
                let again = !tight
                    && result.placements.is_empty()
                    && result.status == crate::place::PlaceStatus::NoRoom;
                let done = (ps, result, with_hand, z_place, est, x_tool_est);
                if !again {
                    chosen = Some(done);
                    break;
                }
                chosen = Some(done);
            }
            let (ps, result, with_hand, z_place, _, x_tool_est) =
                chosen.expect("at least one look");
            // A round body's axis in the perceived object's frame (a mug's box is off its body
            // by half the handle; a round body's visible half pulls its box towards the camera):
            // set into a container, the body's axis goes where the box's centre was planned, as
            // a body off the middle of a bowl's curved floor tips over. Beside a reference, so
            // does a round body's (a ball or a bottle held by the box seen on its near side
            // landed a centimetre farther than planned, past the relation's edge: on 11,000,000
            // +2 episodes, on 10,000,000 +1, none lost there, on 9M, 7M, 6M, the default set,
            // the noise set or fresh episodes from 12,000,000). A mug's footprint is off
            // its body's axis towards the handle: set into a bowl, the footprint's middle goes
            // there instead (with the body's axis there, the handle meets the bowl's wall and
            // the mug tips, 21-26 degrees; with the footprint's middle, 4-8).
            let mug_inside = held_cat == Category::Mug && rel == Relation::Inside;
            let axis_obj = body_axis.and_then(|[ax, ay, r]| {
                let axis = Vector2::new(ax, ay);
                let (f, limit) = if mug_inside {
                    let labels = p.cloud.labels.as_deref().unwrap_or(&[]);
                    let seen = p
                        .cloud
                        .points
                        .iter()
                        .zip(labels)
                        .filter(|(_, l)| **l as usize == label as usize)
                        .map(|(q, _)| q.coords.xy());
                    let camera = p.frame.pose.translation.vector.xy();
                    (mug_footprint_centre(seen, axis, r, camera), 0.04)
                } else {
                    (axis, 0.03)
                };
                let x_obj = x_grasp * x_tool_est;
                let o = x_obj.inverse_transform_point(&Point3::new(f.x, f.y, x_obj.translation.z));
                let v = Vector2::new(o.x, o.y);
                (v.norm() < limit).then_some(v)
            });
            exec.map = Some(result.map.clone());
            if result.placements.is_empty() {
                // Room on the table but none within the arm's reach is a different failure.
                // (The distance from the shoulder of the nearest room, when there is room.)
                let shoulder = self.arm.shoulder_xy();
                let beyond = if result.status == crate::place::PlaceStatus::NoRoom {
                    place(&ps, target, rel, ref_view, &prior, &popts)
                        .ok()
                        .and_then(|r| {
                            r.placements
                                .iter()
                                .map(|pl| (pl.body.centre.xy() - shoulder).norm())
                                .min_by(f64::total_cmp)
                        })
                } else {
                    None
                };
                let (reason, detail) = match (beyond, result.status) {
                    (Some(d), _) => (
                        Reason::OutOfReach,
                        format!(
                            "there is room, but beyond the arm's reach from where the robot \
                             stands: the nearest is {d:.2} m from the {} shoulder, the arm \
                             reaches {ARM_REACH:.2} m",
                            self.arm.name()
                        ),
                    ),
                    (None, crate::place::PlaceStatus::NoSupport) => (
                        Reason::NoSupport,
                        "no_support: nothing stays on top of that (a round top, or an open one \
                         the object does not span)"
                            .into(),
                    ),
                    (None, crate::place::PlaceStatus::TooLarge) => (
                        Reason::TooLarge,
                        "too_large: the object does not fit inside the container".into(),
                    ),
                    (None, s) => (
                        Reason::NoRoom,
                        format!(
                            "{}: no pose satisfies the relation clear of the other objects, on \
                             the table and supported",
                            s.as_str()
                        ),
                    ),
                };
                report.failure = Some(
                    failed(Stage::Place, reason, detail).with_ids([report.reference_id.clone()]),
                );
                if more {
                    continue 'fit;
                }
                self.put_down(oi, &x_grasp, &x_tool_obj);
                return exec;
            }
            // An arm reaches best near its shoulder: try placements in the order of their rank
            // less a penalty for reaching far (IK decides in the end).
            let shoulder = self.arm.shoulder_xy();
            let hand_first = with_hand.as_ref().map_or(0, |h| h.placements.len());
            let mut order: Vec<&crate::place::Placement> = result.placements.iter().collect();
            let key = |pl: &crate::place::Placement| {
                let d = (pl.body.centre.xy() - shoulder).norm();
                pl.probability + 0.5 * pl.clearance / 0.03 - 4.0 * (d - 0.6).max(0.0)
            };
            order[..hand_first].sort_by(|a, b| key(b).total_cmp(&key(a)));
            order[hand_first..].sort_by(|a, b| key(b).total_cmp(&key(a)));
            // A round object (as seen) stands the same at any yaw: the hand may turn about its
            // axis to find an arm pose clear of the neighbours (first the yaw as held).
            let round = held_cat.is_round() && rel != Relation::Inside;
            let held_ball = held_cat == Category::Ball && rel != Relation::Inside;
            // Any box as seen stands the same turned half round, with the hand on its other
            // side: the way to set it down beside a neighbour that the fingers would touch.
            let turns: &[f64] = if round {
                &[0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5]
            } else if rel != Relation::Inside {
                &[0.0, std::f64::consts::PI]
            } else {
                &[0.0]
            };
            let mut why = [0usize; 4];
            let mut last_plan = String::new();
            // Inside, a nudge keeps within the container's walls as seen (below).
            let container = &ps.objects[ref_view];
            let seen_container = container.body.shrunk(container.grown);
            for pl0 in order.into_iter().take(3 * self.opts.place_attempts) {
                // Reaching fails at the edge of the arm's reach: the placement, then the same
                // nudged 1.5 and 3 cm towards the shoulder where that still satisfies the relation
                // (inside, within the container's walls as seen: its grown box is larger within
                // too, and a block nudged towards a wall by that landed on it, seed 7000039).
                let towards = (shoulder - pl0.body.centre.xy())
                    .try_normalize(1e-9)
                    .unwrap_or_else(Vector2::zeros);
                for nudge in [0.0, 0.015, 0.03] {
                    let mut moved = pl0.clone();
                    moved.body.centre += Vector3::new(towards.x, towards.y, 0.0) * nudge;
                    if nudge > 0.0
                        && (!crate::place::placement_valid(&ps, target, rel, ref_view, &moved.body)
                            || rel == Relation::Inside
                                && !moved.body.corners().iter().all(|c| {
                                    seen_container.footprint_contains(c.x, c.y, container.wall)
                                }))
                    {
                        continue;
                    }
                    let pl = &moved;
                    // Tool pose that puts the perceived object's centre at the placement, 1 cm up.
                    let mut x_world_obj = Isometry3::from_parts(
                        Translation3::from(if rel == Relation::Inside {
                            Vector3::new(pl.body.centre.x, pl.body.centre.y, z_place + 0.005)
                        } else {
                            pl.body.centre + Vector3::new(0.0, 0.0, 0.01)
                        }),
                        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), pl.body.yaw),
                    );
                    if (rel == Relation::Inside || round)
                        && let Some(v) = axis_obj
                    {
                        x_world_obj *= Translation3::new(-v.x, -v.y, 0.0);
                    }
                    // Setting down, the fingers come close to the support under the object: the
                    // support's points under the footprint (3 cm around) do not count there.
                    let bottom = pl.body.bottom();
                    let near_support: Vec<Point3<f64>> = others
                        .iter()
                        .filter(|q| {
                            let d = q.coords.xy() - pl.body.centre.xy();
                            let r = 0.5 * pl.body.size.x.hypot(pl.body.size.y) + 0.03;
                            !(d.norm() < r && q.z < bottom + 0.015)
                        })
                        .copied()
                        .collect();
                    let Ok(placing) =
                        self.arm_checker(&[], &near_support, std::slice::from_ref(&attached))
                    else {
                        continue;
                    };
                    let place_validator = MotionValidator::new(&placing, 0.01);
                    let turned = |d: f64| {
                        let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d);
                        Isometry3::from_parts(x_world_obj.translation, turn * x_world_obj.rotation)
                            * x_tool_est.inverse()
                    };
                    let mut x_place = turned(0.0);
                    // Free by the descent's own (padded) checker: the descent ends there, and a pose
                    // free only by the exact geometry left the forearm within the padding of a
                    // neighbour, so that every such descent was refused.
                    // A ball has no up: held from the side at the far edge of the table, the
                    // hand may also tip towards straight down about the ball's centre, which
                    // lifts the forearm clear of the neighbours it would sweep over.
                    let tips: &[f64] = if held_ball { &[0.7, 0.9, 1.0] } else { &[] };
                    let centre = Point3::from(x_world_obj.translation.vector);
                    let found = turns
                        .iter()
                        .map(|&d| Some(turned(d)))
                        .chain(tips.iter().map(|&t| tipped(&turned(0.0), &centre, t)))
                        .flatten()
                        .find_map(|x| {
                            self.ik_free(&ik, place_validator.checker(), &x, &q_lift)
                                .map(|q| (q, x))
                        });
                    if let Some((_, x)) = &found {
                        x_place = *x;
                    }
                    let Some(q_place) = found.map(|(q, _)| q) else {
                        why[0] += 1;
                        // For the message only: the closed form's whole sweep, collisions
                        // ignored (a numeric fallback spent its full time budget on every
                        // unreachable candidate).
                        let o = whole_sweep(&q_lift);
                        if last_plan.is_empty()
                            && let Ok(sol) = ik.solve(&x_place, &o)
                        {
                            let c: Vec<String> = placing
                                .contacts(&sol.q)
                                .iter()
                                .map(|c| {
                                    format!(
                                        "{} with {}",
                                        placing.body_name(c.a),
                                        placing.body_name(c.b)
                                    )
                                })
                                .collect();
                            last_plan = format!("first IK solution collides: {}", c.join(", "));
                        }
                        continue;
                    };
                    let Some(q_pre) =
                        self.ik_free_near(&ik, &carrying, &up(&x_place, 0.10), &q_place)
                    else {
                        why[1] += 1;
                        continue;
                    };
                    // Straight down in joint space, else planned: between two free ends the
                    // straight edge can swing a link into a neighbour (seed 6000086).
                    if !place_validator.edge_valid(&q_pre, &q_place)
                        && self.motion(&placing, &q_pre, &q_place, report).is_err()
                    {
                        why[2] += 1;
                        continue;
                    }
                    let start = arm_q(self, &chain);
                    if let Err(e) = self.motion(&carrying, &start, &q_pre, report) {
                        why[3] += 1;
                        last_plan = e;
                        continue;
                    }
                    // Descend, release, let it settle.
                    report.actions += 1;
                    set_arm_q(self, &chain, &q_place);
                    let x_obj_true = x_place * x_tool_obj;
                    let o = &mut self.scene.objects[oi];
                    o.xyz = [
                        x_obj_true.translation.x,
                        x_obj_true.translation.y,
                        x_obj_true.translation.z,
                    ];
                    let (roll, pitch, yaw) = x_obj_true.rotation.euler_angles();
                    o.yaw = yaw;
                    // A ball has no up to keep.
                    let mut upright = o.category == Category::Ball
                        || roll.abs() < 15f64.to_radians() && pitch.abs() < 15f64.to_radians();
                    // Released just above what it lands on, then physics: it must come to rest
                    // there, upright, and what it touched with it.
                    let t_sim = Instant::now();
                    let mut stable = settle(&mut self.scene, oi);
                    let mut settled_by_physics = false;
                    let mut rest_poses = Vec::new();
                    if self.opts.physics {
                        self.scene.objects[oi].xyz[2] += 0.005;
                        match crate::world::physics::settle_scene(
                            &mut self.scene,
                            &crate::world::physics::PhysicsOptions::default(),
                        ) {
                            Ok((rest, poses)) => {
                                let tilt: Vec<f64> =
                                    poses.iter().map(crate::world::physics::tilt_of).collect();
                                // Keep what is tilted, for the final poses.
                                self.tilted = poses
                                    .iter()
                                    .zip(&tilt)
                                    .map(|(x, t)| (*t > 1e-3).then_some(x.rotation))
                                    .collect();
                                stable = rest.settled;
                                // Upright as it rests alone (a banana lies tilted on its side).
                                let o = &self.scene.objects[oi];
                                let natural = if tilt[oi] >= 15f64.to_radians() {
                                    crate::world::physics::natural_tilt(
                                        o.category,
                                        o.size,
                                        &crate::world::physics::PhysicsOptions::default(),
                                    )
                                } else {
                                    0.0
                                };
                                // A ball has no up to keep.
                                upright &= o.category == Category::Ball
                                    || tilt[oi] - natural < 15f64.to_radians();
                                settled_by_physics = rest.settled;
                                rest_poses = poses;
                            }
                            Err(_) => stable = false,
                        }
                    }
                    report.simulate_us += t_sim.elapsed().as_secs_f64() * 1e6;
                    report.placement = Some([pl.body.centre.x, pl.body.centre.y, pl.body.centre.z]);
                    // What physics brought to rest is supported, though a scene's upright boxes
                    // cannot show how (a bottle leaning in a bowl "floats" as a box), and
                    // clear of what it leans on or touches unless their true shapes meet (two
                    // balls side by side in a box overlap as boxes).
                    let scene = &self.scene;
                    let meet = |i: usize, j: usize| {
                        !settled_by_physics
                            || crate::world::physics::penetration(
                                &scene.objects[i],
                                &rest_poses[i],
                                &scene.objects[j],
                                &rest_poses[j],
                            ) > REST_PENETRATION
                    };
                    // At rest, what stands with its centre over the table top is on it, though
                    // a nudge has moved its footprint past the edge.
                    let validity = if settled_by_physics {
                        scene.validate_at_rest(meet)
                    } else {
                        scene.validate_with(meet)
                    };
                    let validity = match validity {
                        Err(crate::world::SceneError::Floating { .. }) if settled_by_physics => {
                            Ok(())
                        }
                        v => v,
                    };
                    let valid = validity.is_ok();
                    report.placed = valid && stable && upright;
                    // The relation on the true geometry.
                    let rid = report.reference_id.clone().unwrap_or_default();
                    if let Some(ri) = self.scene.object_index(&rid) {
                        let b = |o: &SceneObject| Body {
                            centre: Vector3::from(o.xyz),
                            size: Vector3::from(o.size),
                            yaw: o.yaw,
                        };
                        let (r, pobj) = (&self.scene.objects[ri], &self.scene.objects[oi]);
                        let support_ok = match (rel, self.scene.support(oi)) {
                            (Relation::Inside, Ok(Support::Inside(k))) => k == ri,
                            (Relation::OnTop, Ok(Support::OnTop(k))) => k == ri,
                            // At rest by physics where no upright box rests: the relation's own
                            // test (centre within, bottom below the rim or on the top) decides.
                            (Relation::Inside | Relation::OnTop, Err(_)) => settled_by_physics,
                            (Relation::Inside | Relation::OnTop, _) => false,
                            _ => true,
                        };
                        report.relation_holds = report.placed
                            && support_ok
                            && relation_holds(rel, &b(r), &b(pobj), r.wall());
                    }
                    if !report.placed {
                        // Resting on another object: both named.
                        let (reason, ids) = match &validity {
                            Err(crate::world::SceneError::Overlap(a, b)) => {
                                (Reason::Collision, vec![a.clone(), b.clone()])
                            }
                            _ => (Reason::NotPlaced, vec![obj_id.clone()]),
                        };
                        let why = match validity {
                            Err(e) => e.to_string(),
                            Ok(()) if !upright => "tilted past 15 degrees".into(),
                            Ok(()) => "its centre is not over its support".into(),
                        };
                        report.failure = Some(StepFailure {
                            ids,
                            ..StepFailure::new(
                                Stage::Verify,
                                reason,
                                format!("the object did not come to rest clear and upright: {why}"),
                            )
                        });
                    } else if report.reference_id.is_some() && !report.relation_holds {
                        // Set down and at rest, but the perceived geometry misled the placement:
                        // said, not left for the reader to find.
                        let phrase = match rel {
                            Relation::Left => "left of",
                            Relation::Right => "right of",
                            Relation::Behind => "behind",
                            Relation::InFront => "in front of",
                            Relation::OnTop => "on top of",
                            Relation::Inside => "inside",
                        };
                        report.failure = Some(
                            failed(
                                Stage::Verify,
                                Reason::RelationFailed,
                                format!(
                                    "the object came to rest where it is not {phrase} {}",
                                    report.reference_id.as_deref().unwrap_or("the reference")
                                ),
                            )
                            .with_ids([report.reference_id.clone()]),
                        );
                    }
                    // Retreat.
                    set_fingers(self, 0.088);
                    let q_up = self
                        .ik_free(&ik, &carrying, &up(&x_place, 0.10), &q_place)
                        .unwrap_or(q_pre);
                    set_arm_q(self, &chain, &q_up);
                    // And home, out of the camera's view for the next look, around what it
                    // set down.
                    let home: Vec<f64> = chain.variables().iter().map(|&v| self.home[v]).collect();
                    let placed = crate::collision::Obstacle::cuboid(
                        "placed",
                        pl.body.size,
                        Isometry3::from_parts(
                            Translation3::from(pl.body.centre),
                            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), pl.body.yaw),
                        ),
                    );
                    if let Ok(free) = self.arm_checker(std::slice::from_ref(&placed), &others, &[])
                        && self.motion(&free, &q_up, &home, report).is_ok()
                    {
                        set_arm_q(self, &chain, &home);
                    }
                    break 'fit;
                }
            }
            // No placement reached.
            report.failure = Some(failed(Stage::Place, Reason::NoReachablePlacement, format!(
                "no placement could be reached with the object in hand ({} without collision-free IK, {} without a pre-place, {} with a blocked descent, {} not planned{})",
                why[0],
                why[1],
                why[2],
                why[3],
                if last_plan.is_empty() {
                    String::new()
                } else {
                    format!(": {last_plan}")
                }
            ))
            .with_ids([report.reference_id.clone()]));
            if more {
                continue 'fit;
            }
            self.put_down(oi, &x_grasp, &x_tool_obj);
        }
        exec
    }

    /// The arms back where they started, out of the camera's view, after a step that did
    /// not finish (like putting the object back, not planned: the simulator's shortcut).
    fn back_home(&mut self) {
        let joints: Vec<_> = Arm::BOTH
            .iter()
            .filter_map(|a| self.robot.group(&a.group_with_torso()))
            .flat_map(|g| g.joints.clone())
            .collect();
        for j in joints {
            if let Some(v) = self.robot.variable_index(j) {
                self.state[v] = self.home[v];
            }
        }
    }

    /// Puts the held object back where it was grasped.
    fn put_down(&mut self, oi: usize, x_grasp: &Isometry3<f64>, x_tool_obj: &Isometry3<f64>) {
        let x = x_grasp * x_tool_obj;
        let o = &mut self.scene.objects[oi];
        o.xyz = [x.translation.x, x.translation.y, x.translation.z + 0.005];
        settle(&mut self.scene, oi);
        if let Some(t) = self.tilted.get_mut(oi) {
            *t = None;
        }
        self.back_home();
        set_fingers(self, 0.088);
    }
}

/// Tool pose `x` turned about `centre` so that its approach (+x) leans down by `down`
/// (the sine of its angle below level) with the same heading; `None` when it leans down
/// that much already (or points straight up or down).
fn tipped(x: &Isometry3<f64>, centre: &Point3<f64>, down: f64) -> Option<Isometry3<f64>> {
    let a = x.rotation * Vector3::x();
    let heading = Vector3::new(a.x, a.y, 0.0).try_normalize(1e-9)?;
    let want = heading * (1.0 - down * down).max(0.0).sqrt() - Vector3::z() * down;
    let tip = UnitQuaternion::rotation_between(&a, &want.normalize())?;
    (a.z > -down + 0.05).then(|| Isometry3::rotation_wrt_point(tip, *centre) * x)
}

/// The height of the hand's lowest point in the held object's frame (m).
fn hand_low(x_obj_tool: &Isometry3<f64>, width: f64) -> f64 {
    hand_corners(x_obj_tool, width)
        .map(|c| c.z)
        .fold(f64::INFINITY, f64::min)
}

/// The corners of the fingers, open to the grasp's `width`, and of the palm (boxes in the
/// tool frame: +x approach, closing along y), posed by `x_obj_tool`.
fn hand_corners(x_obj_tool: &Isometry3<f64>, width: f64) -> impl Iterator<Item = Point3<f64>> {
    let boxes = [
        (
            [-0.05, 0.005],
            [-(width / 2.0 + 0.015), width / 2.0 + 0.015],
            [-0.012, 0.012],
        ),
        ([-0.16, -0.05], [-0.045, 0.045], [-0.03, 0.03]),
    ];
    let x = *x_obj_tool;
    boxes.into_iter().flat_map(move |(bx, by, bz)| {
        (0..8).map(move |k| x * Point3::new(bx[k & 1], by[(k >> 1) & 1], bz[k >> 2]))
    })
}

/// How far the hand reaches beyond the held object's box on each side, along the object's
/// x and y (m, at most 6 cm): the corners of [`hand_corners`] below the object's top plus
/// 2 cm.
fn hand_protrusion(x_obj_tool: &Isometry3<f64>, size: &Vector3<f64>, width: f64) -> Vector2<f64> {
    let mut out = Vector2::<f64>::zeros();
    for c in hand_corners(x_obj_tool, width).filter(|c| c.z <= size.z / 2.0 + 0.02) {
        out.x = out.x.max(c.x.abs() - size.x / 2.0);
        out.y = out.y.max(c.y.abs() - size.y / 2.0);
    }
    out.map(|v| v.clamp(0.0, 0.06))
}

/// The most likely category of a segment's scores.
/// The middle of a mug's footprint (handle included, world xy), from its segment's points
/// (xy), its body's fitted axis and radius and the camera's position: the handle lies
/// towards the points beyond the body's radius, or, when none are seen, right behind the
/// body as the camera looks (anywhere else it would show). The world's mugs reach from
/// their axis to 1.7 radii on the handle's side: the middle is a third of a radius out.
fn mug_footprint_centre(
    seen: impl Iterator<Item = Vector2<f64>>,
    axis: Vector2<f64>,
    radius: f64,
    camera: Vector2<f64>,
) -> Vector2<f64> {
    let (mut sum, mut n) = (Vector2::zeros(), 0);
    for q in seen {
        let d = q - axis;
        let norm = d.norm();
        if norm > radius + 0.008 {
            sum += d / norm;
            n += 1;
        }
    }
    let away = axis - camera;
    let dir = if n >= 5 && sum.norm() > 1e-9 {
        sum.normalize()
    } else if away.norm() > 1e-9 {
        away.normalize()
    } else {
        return axis;
    };
    axis + dir * (MUG_FOOTPRINT_SHIFT * radius)
}

/// How deep two objects' shapes may meet after physics has brought them to rest and still
/// count as clear of each other (m): the solver's resting contacts sink about a millimetre.
const REST_PENETRATION: f64 = 0.003;

/// How far the middle of a mug's footprint is from its body's axis, in body radii: the
/// world's mug model ([`crate::world::models::object_mesh`]) has a body of radius 0.04 and a handle
/// out to 0.067.
const MUG_FOOTPRINT_SHIFT: f64 = 0.0135 / 0.04;

fn most_likely(scores: &[f64; 10]) -> Category {
    Category::ALL[(0..10)
        .max_by(|&a, &b| scores[a].total_cmp(&scores[b]))
        .unwrap_or(0)]
}

/// The table's extent as seen, from the table-plane points.
fn table_extent(p: &Perception, table_z: f64) -> (Vector2<f64>, Vector2<f64>) {
    let labels = p.cloud.labels.as_deref().unwrap_or(&[]);
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for (i, q) in p.cloud.points.iter().enumerate() {
        if labels.get(i) == Some(&0) && (q.z - table_z).abs() < 0.01 {
            xs.push(q.x);
            ys.push(q.y);
        }
    }
    if xs.len() < 100 {
        return (Vector2::new(0.5, -0.7), Vector2::new(1.4, 0.7));
    }
    // The table's edges: the extreme points, less a few stray ones (a quantile of the
    // points would move the edges inward, most where the far corners are seen sparsely).
    let k = (xs.len() / 5000).max(20);
    let n = xs.len() - 1;
    let nth = |v: &mut Vec<f64>, i: usize| *v.select_nth_unstable_by(i, f64::total_cmp).1;
    let (x0, y0) = (nth(&mut xs, k), nth(&mut ys, k));
    let (x1, y1) = (nth(&mut xs, n - k), nth(&mut ys, n - k));
    (Vector2::new(x0, y0), Vector2::new(x1, y1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A seen handle sets the direction; an unseen one is behind the body as the camera
    /// looks; either way the middle is a third of a radius from the axis.
    #[test]
    fn mug_footprints_lean_towards_the_seen_or_hidden_handle() {
        let axis = Vector2::new(0.7, -0.1);
        let camera = Vector2::new(0.0, -0.1);
        let r = 0.04;
        // The body's rim all round, and a handle's points on +y.
        let rim = (0..36).map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 36.0;
            axis + Vector2::new(a.cos(), a.sin()) * r
        });
        let handle = (0..10).map(|k| axis + Vector2::new(0.002 * k as f64 - 0.01, r + 0.02));
        let f = mug_footprint_centre(rim.clone().chain(handle), axis, r, camera);
        assert!(
            (f - (axis + Vector2::new(0.0, MUG_FOOTPRINT_SHIFT * r))).norm() < 2e-3,
            "{f:?}"
        );
        // Hidden: behind the body, away from the camera (+x here).
        let f = mug_footprint_centre(rim, axis, r, camera);
        assert!(
            (f - (axis + Vector2::new(MUG_FOOTPRINT_SHIFT * r, 0.0))).norm() < 1e-9,
            "{f:?}"
        );
    }

    /// The hand's lowest point and its reach beyond the held box, for a level side grasp
    /// (approach +x through the box's middle) and a top-down one.
    #[test]
    fn the_hand_s_extent_about_a_held_box() {
        let size = Vector3::new(0.06, 0.06, 0.2);
        // Level, closing along the object's y: the palm hangs 3 cm below the tool frame.
        let side = Isometry3::translation(0.0, 0.0, 0.05);
        assert!((hand_low(&side, 0.06) - 0.02).abs() < 1e-12);
        let out = hand_protrusion(&side, &size, 0.06);
        // The palm (16 cm behind the tool frame) sticks out along x, clamped at 6 cm;
        // the open fingers by 1.5 cm along y.
        assert!((out.x - 0.06).abs() < 1e-12, "{out:?}");
        assert!((out.y - 0.015).abs() < 1e-12, "{out:?}");
        // Top-down (approach -z) from 1 cm above the top: the fingertips are lowest, and
        // nothing of the hand is below the top plus 2 cm but the fingers, within the box
        // along x and 1.5 cm outside it along y.
        let down = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.11),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
        );
        assert!((hand_low(&down, 0.06) - 0.105).abs() < 1e-9);
        let out = hand_protrusion(&down, &size, 0.06);
        assert!(
            out.x.abs() < 1e-9 && (out.y - 0.015).abs() < 1e-9,
            "{out:?}"
        );
    }

    #[test]
    fn a_tipped_hand_keeps_its_hold_about_the_ball_s_centre() {
        // Leaning 27 degrees down towards +x+y, 2 cm above and 4 cm before the centre.
        let centre = Point3::new(0.8, -0.4, 0.75);
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.6)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.47);
        let x = Isometry3::from_parts(Translation3::new(0.77, -0.42, 0.77), rot);
        let held = x.inverse() * centre;
        for down in [0.7, 0.9, 1.0] {
            let t = tipped(&x, &centre, down).expect("leans less than that");
            let a = t.rotation * Vector3::x();
            assert!((a.z + down).abs() < 1e-9, "{a:?}");
            // The centre stays where the hand holds it.
            assert!((t.inverse() * centre - held).norm() < 1e-9);
            // The heading is kept (a straight-down hand has none).
            if down < 1.0 {
                let h0 = (x.rotation * Vector3::x()).xy().normalize();
                assert!((a.xy().normalize() - h0).norm() < 1e-9);
            }
        }
        // Already leaning that far: nothing to do.
        assert!(tipped(&x, &centre, 0.3).is_none());
    }

    #[test]
    fn every_tool_pose_the_arm_reaches_passes_the_wrist_test() {
        // The chain with the torso: its lift moves the shoulder too.
        let robot = crate::kinematics::Robot::pr2();
        for arm in Arm::BOTH {
            let chain = crate::kinematics::Chain::new(
                &robot,
                robot.require_link("base_footprint").expect("base"),
                robot.require_link(&arm.tool_frame()).expect("tip"),
            )
            .expect("chain");
            assert_eq!(chain.dof(), 8);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
            let (lo, hi) = (chain.lower().to_vec(), chain.upper().to_vec());
            let mut far = 0;
            for _ in 0..20000 {
                let q: Vec<f64> = lo
                    .iter()
                    .zip(&hi)
                    .map(|(&l, &h)| {
                        let (l, h) = (l.max(-3.2), h.min(3.2));
                        rng.random_range(l..h)
                    })
                    .collect();
                let x = chain.fk(&q);
                assert!(wrist_in_reach(arm, &x), "{arm:?} {q:?}");
                // The test is tight: some reached poses lie near its bound.
                let w = x * Point3::new(-0.18, 0.0, 0.0);
                far += ((w.coords.xy() - arm.shoulder_xy()).norm() > 0.75) as usize;
            }
            assert!(far > 0);
            // And it rules out a top-down grasp a metre away, and for the other arm one
            // beside its shoulder on the far side.
            let y = arm.shoulder_xy().y;
            let down = |x: f64, y: f64| {
                Isometry3::from_parts(
                    Translation3::new(x, y, 0.78),
                    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
                )
            };
            assert!(!wrist_in_reach(arm, &down(1.0, y)));
            assert!(wrist_in_reach(arm, &down(0.55, y)));
            assert!(!wrist_in_reach(arm, &down(0.55, -y * 4.0)));
        }
    }
}
