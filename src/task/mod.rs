//! The main job: language-driven pick-and-place in the simulated world, step by step.
//!
//! A [`Task`] holds the world (the scene's true objects, which only the simulator reads) and
//! the robot's state. [`Task::run`] parses an instruction into steps; each step perceives
//! (renders the head camera and segments: from here on only pixels and depth are used),
//! grounds the target (asking the [`Operator`] when unsure), samples and checks grasps,
//! plans to the pre-grasp, approaches, executes the grasp in the world, lifts with the object
//! attached, grounds the placement, optimises the placement pose, plans to it with the object
//! attached, lowers, releases, lets the object settle and verifies the relation. Each stage
//! has typed failures; grasps and placements are retried as a person would retry them.
//!
//! [`tidy_up`] decomposes a tidy-up request into such steps.
//!
//! Entry points: [`Task`], [`Operator`], [`Scripted`], [`StepReport`] (with its
//! [`StepFailure`]), [`tidy_up`].

mod execute;
mod failure;
mod report;

use std::collections::VecDeque;
use std::time::Instant;

use nalgebra::{Point3, Vector3};
use serde::Serialize;

use crate::collision::{PointCloud, RobotSpheres};
use crate::grasp::GripperModel;
use crate::kinematics::Robot;
use crate::lang::dialogue::{Dialogue, Turn, Unresolved};
use crate::lang::features::{CategoryModel, SegmentView, view_segments};
use crate::lang::ground::GroundError;
use crate::lang::ground::{GroundOptions, Reading, describe, question, readings};
use crate::lang::parse::{Expr, ParseError, Reply, parse_instruction, parse_reply};
use crate::world::camera::{Frame, Intrinsics, render};
use crate::world::segment::{Plane, SegmentOptions, labelled_cloud_of, segment_frame_points};
use crate::world::{Scene, SceneError};

pub use execute::{Execution, settle};
pub use failure::{Reason, Stage, StepFailure};
pub use report::{draw_camera_view, draw_top_view};

/// What a question asks about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The object to pick up.
    Target,
    /// The object the placement is relative to.
    Reference,
}

/// How close (as a ratio of fits) the second reading of a sentence must come to the best
/// for the robot to ask which is meant.
pub const READING_TIE: f64 = 0.75;

/// Answers the robot's questions.
pub trait Operator {
    /// The answer to `question`, or `None` when no answer comes.
    fn answer(&mut self, question: &str) -> Option<String>;

    /// The answer to `question` about the object in `role` (a person knows which of the
    /// instruction's phrases the robot is asking about); [`Operator::answer`] by default.
    ///
    /// # Examples
    /// ```
    /// use pickplace::task::{Operator, Role};
    /// /// Agrees about the pick target, never about the reference.
    /// struct Picky;
    /// impl Operator for Picky {
    ///     fn answer(&mut self, _q: &str) -> Option<String> {
    ///         Some("yes".into())
    ///     }
    ///     fn answer_about(&mut self, role: Role, q: &str) -> Option<String> {
    ///         match role {
    ///             Role::Target => self.answer(q),
    ///             Role::Reference => Some("no".into()),
    ///         }
    ///     }
    /// }
    /// let mut op = Picky;
    /// assert_eq!(op.answer_about(Role::Target, "Do you mean the mug?").as_deref(), Some("yes"));
    /// assert_eq!(op.answer_about(Role::Reference, "Do you mean the bowl?").as_deref(), Some("no"));
    /// ```
    fn answer_about(&mut self, role: Role, question: &str) -> Option<String> {
        let _ = role;
        self.answer(question)
    }
}

/// Replies given in advance (the `--answers` of the main job), in order.
#[derive(Debug, Clone, Default)]
pub struct Scripted {
    answers: VecDeque<String>,
}

impl Scripted {
    /// From `"no;yes"`-style text.
    pub fn from_list(s: &str) -> Scripted {
        Scripted {
            answers: s
                .split(';')
                .map(|a| a.trim().to_owned())
                .filter(|a| !a.is_empty())
                .collect(),
        }
    }
}

impl Operator for Scripted {
    fn answer(&mut self, _question: &str) -> Option<String> {
        self.answers.pop_front()
    }
}

/// Options. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskOptions {
    /// Kinect-like depth noise on the camera [false].
    pub noise: bool,
    /// Seed of everything random (noise, sampling, planning) [0].
    pub seed: u64,
    /// Grasps tried before giving up [4].
    pub grasp_attempts: usize,
    /// Placements tried before giving up [4].
    pub place_attempts: usize,
    /// Questions asked at most per expression [4].
    pub max_questions: usize,
    /// Settle released objects with rigid-body physics ([`crate::world::physics`]) rather
    /// than only dropping them onto their support [true].
    pub physics: bool,
    /// Placement maps from the relation network ([`crate::place::net::NetOrPrior`], the
    /// geometric prior as its fallback) rather than from the prior alone [false].
    pub relation_net: bool,
}

impl Default for TaskOptions {
    fn default() -> Self {
        TaskOptions {
            noise: false,
            seed: 0,
            grasp_attempts: 4,
            place_attempts: 4,
            max_questions: 4,
            physics: true,
            relation_net: false,
        }
    }
}

/// Errors that stop a task before any step.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TaskError {
    /// The scene is invalid or names joints the robot lacks.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

/// What one step did (the contract's `report.json` step, plus diagnostics).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StepReport {
    /// The step's words.
    pub instruction: String,
    /// Questions the robot asked.
    pub questions: Vec<String>,
    /// The operator's replies.
    pub answers: Vec<String>,
    /// The scene id of the object picked (the simulator's reading of the chosen segment).
    pub target_id: Option<String>,
    /// The scene id of the placement reference.
    pub reference_id: Option<String>,
    /// The relation.
    pub relation: Option<String>,
    /// Whether the object was lifted and held.
    pub grasped: bool,
    /// Whether the object was released where it stands, supported, clear of others.
    pub placed: bool,
    /// Whether the relation holds after settling (true geometry).
    pub relation_holds: bool,
    /// Planning time (us).
    pub plan_us: f64,
    /// Computation time of the step, instruction to last trajectory: perceiving the frame,
    /// grounding, grasping, placing and planning; rendering, simulating and drawing the
    /// pictures excluded (us).
    pub total_us: f64,
    /// Rendering the simulated camera (us), not part of `total_us`.
    pub render_us: f64,
    /// Perceiving the frame (segmentation and segment features, us), part of `total_us`.
    pub perceive_us: f64,
    /// Simulating the world's physics (us), not part of `total_us`.
    pub simulate_us: f64,
    /// Of `total_us`: sampling and ranking grasp candidates (us).
    pub grasp_us: f64,
    /// Of `total_us`: choosing a reachable grasp and the motion to it (IK, collision
    /// checks, planning; us).
    pub reach_us: f64,
    /// Of `total_us`: lifting, the placement (distribution, optimisation, the arm's
    /// reach) and the motions with the object in hand (us).
    pub place_us: f64,
    /// Grasp attempts executed.
    pub grasp_attempts: usize,
    /// Actions executed (grasp attempts and placements).
    pub actions: usize,
    /// Where and why it stopped, when it did not finish (null in the report when it did).
    pub failure: Option<StepFailure>,
    /// The held object's centre at the chosen placement.
    pub placement: Option<[f64; 3]>,
    /// Trajectory waypoints executed (all motions).
    pub waypoints: usize,
    /// The arm that grasped ("right" or "left"), when one did.
    pub arm: Option<String>,
}

/// Voxel of [`Perception::coarse`] (m): the reachability checks' resolution.
const COARSE_VOXEL: f64 = 0.01;

/// What was seen in one look.
#[derive(Debug, Clone)]
pub struct Perception {
    /// The frame.
    pub frame: Frame,
    /// The table plane.
    pub plane: Option<Plane>,
    /// Segment views.
    pub views: Vec<SegmentView>,
    /// The labelled cloud.
    pub cloud: PointCloud,
    /// The labelled cloud reduced to one point per 1 cm voxel and label
    /// ([`crate::collision::voxel_filter_labelled`]): what the robot's collision checks
    /// see, reduced once per look.
    pub coarse: PointCloud,
    /// The segments' pixel masks (per view).
    pub masks: Vec<Vec<usize>>,
}

/// Perceives a frame: segments, views, cloud.
pub fn perceive_frame(frame: Frame, model: &CategoryModel) -> Perception {
    // The frame's points once, for the segmentation and the cloud.
    let points = frame.points();
    let (plane, segs) = segment_frame_points(&frame, &points, &SegmentOptions::default());
    let views = view_segments(&frame, plane.as_ref(), &segs, model);
    let cloud = labelled_cloud_of(&frame, &segs, points);
    let coarse = crate::collision::voxel_filter_labelled(&cloud, COARSE_VOXEL);
    Perception {
        coarse,
        masks: segs.iter().map(|s| s.pixels.clone()).collect(),
        frame,
        plane,
        views,
        cloud,
    }
}

/// A pick-and-place session in the simulated world.
pub struct Task {
    pub(crate) robot: Robot,
    pub(crate) spheres: RobotSpheres,
    pub(crate) model: CategoryModel,
    pub(crate) gripper: GripperModel,
    /// The world's true objects (moved by execution).
    pub scene: Scene,
    /// The robot's full joint state.
    pub state: Vec<f64>,
    /// The object acted on last (what "it" means next).
    pub last: Option<String>,
    /// Options.
    pub opts: TaskOptions,
    /// The first look's frame when it came from a real camera.
    pub first_frame: Option<Frame>,
    /// Pictures of the last step: (name, PNG bytes).
    pub pictures: Vec<(String, Vec<u8>)>,
    looks: u64,
    /// Each object's full orientation where physics left it tilted (a scene holds yaw
    /// only), for [`Task::final_objects`].
    pub(crate) tilted: Vec<Option<nalgebra::UnitQuaternion<f64>>>,
    /// The robot's state at the start, out of the camera's view: the arm returns there
    /// after each placement.
    pub(crate) home: Vec<f64>,
    /// The arm of the step under way: the right, or the left where the right reaches no
    /// grasp of the target.
    pub(crate) arm: crate::grasp::Arm,
    /// The relation network, when [`TaskOptions::relation_net`] asks for it.
    pub(crate) relnet: Option<crate::place::net::NetOrPrior>,
    /// Where the tidy-up's two containers stood when last recognised (a filled box may
    /// no longer look like one).
    pub(crate) bins: Vec<Point3<f64>>,
    /// Tidy-up moves that found no room: where the object stood, where its container
    /// stood, and how many objects had been put away then. Asked again with nothing put
    /// away since, the move is not tried again (it would grasp, find no room and put the
    /// object back).
    pub(crate) no_room: Vec<(Point3<f64>, Point3<f64>, usize)>,
    /// Objects the tidy-up has put away.
    pub(crate) put_away: usize,
    /// The step under way said "beside": where its side has no placement within reach,
    /// the other side is tried with the object still in hand.
    pub(crate) beside: bool,
}

impl Task {
    /// A session on `scene` with the robot at the scene's state.
    pub fn new(scene: Scene, opts: TaskOptions) -> Result<Task, TaskError> {
        scene.validate()?;
        let robot = Robot::pr2();
        let state = scene.check_state(&robot)?;
        let spheres = RobotSpheres::pr2(&robot).expect("the PR2 sphere model loads");
        let opts_relnet = opts.relation_net;
        Ok(Task {
            robot,
            spheres,
            model: CategoryModel::pr2(),
            gripper: GripperModel::pr2(),
            scene,
            home: state.clone(),
            arm: crate::grasp::Arm::Right,
            bins: Vec::new(),
            no_room: Vec::new(),
            put_away: 0,
            beside: false,
            state,
            last: None,
            opts,
            first_frame: None,
            pictures: Vec::new(),
            looks: 0,
            tilted: Vec::new(),
            relnet: opts_relnet.then(crate::place::net::NetOrPrior::pr2),
        })
    }

    /// Looks at the table: the real first frame if one was given, else a rendering of the
    /// world. Returns the perception, the rendering time and the perceiving time (us).
    pub fn look(&mut self) -> (Perception, f64, f64) {
        let t = Instant::now();
        let frame = match self.first_frame.take() {
            Some(f) => f,
            None => {
                let mut s = self.scene.clone();
                s.state = self
                    .robot
                    .variables()
                    .iter()
                    .map(|&j| {
                        (
                            self.robot.joint(j).name.clone(),
                            self.robot.joint_value(&self.state, j),
                        )
                    })
                    .collect();
                let mut f = render(&s, &self.robot, Intrinsics::default())
                    .expect("the PR2 has a head camera");
                if self.opts.noise {
                    f.add_kinect_noise(self.opts.seed.wrapping_add(self.looks));
                }
                f
            }
        };
        self.looks += 1;
        let render_us = t.elapsed().as_secs_f64() * 1e6;
        let t = Instant::now();
        let p = perceive_frame(frame, &self.model);
        (p, render_us, t.elapsed().as_secs_f64() * 1e6)
    }

    /// The scene object a segment view shows (the simulator's reading, for reports).
    pub fn object_of(&self, v: &SegmentView) -> Option<String> {
        let inside: Vec<&crate::world::SceneObject> = self
            .scene
            .objects
            .iter()
            .filter(|o| o.footprint_contains(v.centroid.x, v.centroid.y, -0.01))
            .collect();
        // Within several footprints (a box and what was put in it): the one whose size the
        // segment's extent matches.
        let misfit = |o: &crate::world::SceneObject| {
            let (l, w) = (o.size[0].max(o.size[1]), o.size[0].min(o.size[1]));
            (l - v.extent.x).abs() + (w - v.extent.y).abs()
        };
        match inside.as_slice() {
            [o] => Some(o.id.clone()),
            [_, _, ..] => inside
                .iter()
                .min_by(|a, b| misfit(a).total_cmp(&misfit(b)))
                .map(|o| o.id.clone()),
            [] => self
                .scene
                .objects
                .iter()
                .map(|o| {
                    (
                        o,
                        (Vector3::from(o.xyz).xy() - v.centroid.coords.xy()).norm(),
                    )
                })
                .filter(|(_, d)| *d < 0.1)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(o, _)| o.id.clone()),
        }
    }

    /// The view of the object acted on last, by position.
    fn last_view(&self, p: &Perception) -> Option<usize> {
        let id = self.last.as_ref()?;
        let o = self.scene.objects.iter().find(|o| &o.id == id)?;
        (0..p.views.len())
            .find(|&k| o.footprint_contains(p.views[k].centroid.x, p.views[k].centroid.y, -0.01))
    }

    fn resolve(
        &self,
        views: &[SegmentView],
        e: &Expr,
        referent: Option<usize>,
        role: Role,
        op: &mut dyn Operator,
        report: &mut StepReport,
    ) -> Result<usize, (Reason, String)> {
        let opts = GroundOptions::default();
        // A placement's reference is never the object in hand (the referent).
        let exclude: Vec<usize> = match role {
            Role::Target => Vec::new(),
            Role::Reference => referent.into_iter().collect(),
        };
        let (mut d, mut turn) = Dialogue::start_excluding(views, e, referent, opts, &exclude);
        let mut asked = 0;
        let out = loop {
            match turn {
                Turn::Resolved(k) => break Ok(k),
                Turn::Failed(why) => break Err((unresolved_reason(&why), why.to_string())),
                Turn::Ask(q) => {
                    if asked >= self.opts.max_questions {
                        break Err((
                            Reason::Ambiguous,
                            format!("still unsure after {asked} questions"),
                        ));
                    }
                    asked += 1;
                    match op.answer_about(role, &q) {
                        Some(a) => turn = d.reply(&a),
                        None => {
                            // No answer: keep the question on record and stop.
                            report.questions.extend(d.questions.clone());
                            report.answers.extend(d.answers.clone());
                            return Err((Reason::NoAnswer, format!("no answer to `{q}`")));
                        }
                    }
                }
            }
        };
        report.questions.extend(d.questions);
        report.answers.extend(d.answers);
        out
    }

    /// Whether the sentence itself is ambiguous: the best two readings of `step`
    /// ([`readings`]) fit the scene alike (within [`READING_TIE`]) but would move different
    /// objects or to different places ("move the bowl to the left of the cube to the left
    /// of the ball": which is the reference?).
    fn tied(&self, rs: &[Reading]) -> bool {
        rs.len() >= 2
            && rs[0].fit > 0.0
            && rs[1].fit >= READING_TIE * rs[0].fit
            && !rs[0].same_action(&rs[1])
            && self.opts.max_questions > 0
    }

    /// Asks `question` about `role` to choose between the best two readings: true when the
    /// operator says yes (or gives no answer: the best reading stands), false when no (or a
    /// correction: the other reading).
    fn confirm(
        &self,
        role: Role,
        question: String,
        op: &mut dyn Operator,
        report: &mut StepReport,
    ) -> bool {
        let answer = op.answer_about(role, &question);
        report.questions.push(question);
        match answer {
            Some(a) => {
                let yes = matches!(parse_reply(&a), Ok(Reply::Yes));
                report.answers.push(a);
                yes
            }
            None => true,
        }
    }

    /// Runs an instruction: one report per step (a parse failure gives one failed report).
    pub fn run(&mut self, instruction: &str, op: &mut dyn Operator) -> Vec<StepReport> {
        let t0 = Instant::now();
        // Whatever it moves may make room where a tidy-up found none.
        self.no_room.clear();
        let parsed = match parse_instruction(instruction) {
            Ok(p) => p,
            Err(e) => {
                return vec![StepReport {
                    instruction: instruction.to_owned(),
                    failure: Some(StepFailure::new(
                        Stage::Ground,
                        parse_reason(&e),
                        e.to_string(),
                    )),
                    total_us: t0.elapsed().as_secs_f64() * 1e6,
                    ..StepReport::default()
                }];
            }
        };
        let mut out = Vec::new();
        for step in &parsed.steps {
            let mut report = StepReport {
                instruction: step.text.clone(),
                ..StepReport::default()
            };
            let (p, render_us, perceive_us) = self.look();
            report.render_us = render_us;
            report.perceive_us = perceive_us;
            let t_compute = Instant::now();
            let referent = self.last_view(&p);
            // When the sentence reads two ways, the robot asks which: about the target
            // first when the readings move different objects, about the reference after the
            // target is settled when they put it in different places.
            let rs = readings(&p.views, step, referent);
            let tied = self.tied(&rs);
            let mut pick = 0;
            if tied
                && rs[0].target_view != rs[1].target_view
                && let Some(t) = rs[0].target_view
                && !self.confirm(Role::Target, question(&p.views, t), op, &mut report)
            {
                pick = 1;
            }
            let (target_e, mut place) = (rs[pick].target.clone(), rs[pick].place.clone());
            let target =
                match self.resolve(&p.views, &target_e, referent, Role::Target, op, &mut report) {
                    Ok(k) => k,
                    Err((reason, why)) => {
                        report.failure = Some(StepFailure::new(Stage::Ground, reason, why));
                        report.total_us =
                            report.perceive_us + t_compute.elapsed().as_secs_f64() * 1e6;
                        out.push(report);
                        continue;
                    }
                };
            report.target_id = self.object_of(&p.views[target]);
            if tied && rs[0].target_view == rs[1].target_view && rs[0].target_view == Some(target) {
                // The readings that move this object alike well, each to a place of its
                // own: asked about in turn until one is confirmed (the last one needs no
                // question).
                let mut offers: Vec<usize> = Vec::new();
                for (i, r) in rs.iter().enumerate() {
                    if r.target_view == Some(target)
                        && r.fit >= READING_TIE * rs[0].fit
                        && r.place.is_some()
                        && r.reference_view.is_some()
                        && offers.iter().all(|&j| !rs[j].same_action(r))
                    {
                        offers.push(i);
                    }
                }
                for (n, &i) in offers.iter().enumerate() {
                    let (Some((rel, _)), Some(r)) = (&rs[i].place, rs[i].reference_view) else {
                        continue;
                    };
                    let last = n + 1 == offers.len() || n + 1 >= self.opts.max_questions;
                    let q = format!(
                        "Do you mean to put it {} the {}?",
                        rel.phrase(),
                        describe(&p.views, r).0
                    );
                    if last || self.confirm(Role::Reference, q, op, &mut report) {
                        place = rs[i].place.clone();
                        break;
                    }
                }
            }
            // "Beside": the side it stands on already (decided once the reference is known).
            let beside = step.beside && place == step.place;
            let place = match place {
                None => None,
                Some((rel, rexpr)) => {
                    report.relation = Some(rel.name().to_owned());
                    let views = named_as(&p.views, target, &target_e);
                    match self.resolve(
                        &views,
                        &rexpr,
                        Some(target),
                        Role::Reference,
                        op,
                        &mut report,
                    ) {
                        Ok(r) if r == target => {
                            report.failure = Some(
                                StepFailure::new(
                                    Stage::Ground,
                                    Reason::ReferenceIsTarget,
                                    "the reference is the object to move",
                                )
                                .with_ids([report.target_id.clone()]),
                            );
                            None
                        }
                        Ok(r) => {
                            report.reference_id = self.object_of(&p.views[r]);
                            let rel = if beside {
                                crate::lang::ground::side_beside(&p.views[target], &p.views[r])
                            } else {
                                rel
                            };
                            report.relation = Some(rel.name().to_owned());
                            Some((rel, r))
                        }
                        Err((reason, why)) => {
                            report.failure = Some(
                                StepFailure::new(
                                    Stage::Ground,
                                    reason,
                                    format!("the placement: {why}"),
                                )
                                .with_ids([report.target_id.clone()]),
                            );
                            None
                        }
                    }
                }
            };
            let exec = if report.failure.is_none() {
                self.beside = beside;
                let e = self.execute(&p, target, place, &mut report);
                self.beside = false;
                e
            } else {
                Execution::default()
            };
            let computed = t_compute.elapsed().as_secs_f64() * 1e6;
            if let Ok(png) =
                draw_camera_view(&p.frame, &p.masks, Some(target), exec.grasp.as_ref(), 0.088)
            {
                self.pictures.push(("camera".into(), png));
            }
            if let Some(m) = &exec.map
                && let Ok(png) = draw_top_view(&self.scene, Some(m))
            {
                self.pictures.push(("heatmap".into(), png));
            }
            report.total_us = report.perceive_us + computed - report.simulate_us;
            if report.grasped {
                self.last = report.target_id.clone();
            }
            out.push(report);
        }
        out
    }

    /// Whether `request` asks for a tidy-up ([`Task::run_tidy_up`]) rather than one
    /// pick-and-place: "tidy up", "clean up the table", "... and the rest in the right one",
    /// "... and everything else ...", "put all the ...".
    ///
    /// # Examples
    /// ```
    /// use pickplace::task::Task;
    /// assert!(Task::is_tidy_request("put the coloured objects in the left box and everything else in the right one"));
    /// assert!(Task::is_tidy_request("Clean up the table"));
    /// assert!(!Task::is_tidy_request("put the red mug in the left box"));
    /// ```
    pub fn is_tidy_request(request: &str) -> bool {
        let l = format!(" {} ", request.to_lowercase());
        [
            "tidy",
            "clean up",
            "clear the table",
            "the rest",
            "everything else",
            "all other",
            "the others",
            "the remaining",
            " all the ",
            " all of the ",
            "everything",
        ]
        .iter()
        .any(|p| l.contains(p))
    }

    /// Runs a tidy-up request ([`tidy_up`]): one pick-and-place into a container per
    /// object, each step looking again (things move). One report per move.
    pub fn run_tidy_up(&mut self, request: &str) -> Vec<StepReport> {
        let moves = match tidy_up(self, request) {
            Ok(m) => m,
            Err(why) => {
                return vec![StepReport {
                    instruction: request.to_owned(),
                    failure: Some(StepFailure::new(Stage::Ground, Reason::NotFound, why)),
                    ..StepReport::default()
                }];
            }
        };
        let mut out = Vec::new();
        for (obj, container) in moves {
            let mut report = StepReport {
                instruction: request.to_owned(),
                relation: Some("inside".into()),
                ..StepReport::default()
            };
            let (p, render_us, perceive_us) = self.look();
            report.render_us = render_us;
            report.perceive_us = perceive_us;
            let t = Instant::now();
            let mut pictures_us = 0.0;
            let nearest = |q: &Point3<f64>| {
                (0..p.views.len()).min_by(|&a, &b| {
                    (p.views[a].centroid - q)
                        .norm()
                        .total_cmp(&(p.views[b].centroid - q).norm())
                })
            };
            // The container: the nearest segment that looks like one (what was put in it
            // before lies nearer its centre).
            let nearest_container = (0..p.views.len())
                .filter(|&k| container_like(&p.views[k]))
                .min_by(|&a, &b| {
                    (p.views[a].centroid - container)
                        .norm()
                        .total_cmp(&(p.views[b].centroid - container).norm())
                });
            let tried = self.no_room.iter().any(|(o, c, n)| {
                *n == self.put_away && (o - obj).norm() < 0.03 && (c - container).norm() < 0.05
            });
            match (nearest(&obj), nearest_container) {
                _ if tried => {
                    report.failure = Some(StepFailure::new(
                        Stage::Place,
                        Reason::NoRoom,
                        "no_room in the container (found before, and nothing was put away \
                         since)",
                    ))
                }
                (Some(k), Some(c)) if k != c && (p.views[k].centroid - obj).norm() < 0.05 => {
                    report.target_id = self.object_of(&p.views[k]);
                    report.reference_id = self.object_of(&p.views[c]);
                    let exec = self.execute(
                        &p,
                        k,
                        Some((crate::place::Relation::Inside, c)),
                        &mut report,
                    );
                    // Released into the container (what the robot knows; whether it
                    // stands there is the simulator's reading).
                    if report.placement.is_some() {
                        self.put_away += 1;
                    } else if report
                        .failure
                        .as_ref()
                        .is_some_and(|f| f.is(Stage::Place, Reason::NoRoom))
                    {
                        self.no_room.push((obj, container, self.put_away));
                    }
                    let t_pic = Instant::now();
                    if let Some(m) = &exec.map
                        && let Ok(png) = draw_top_view(&self.scene, Some(m))
                    {
                        self.pictures.push(("heatmap".into(), png));
                    }
                    pictures_us = t_pic.elapsed().as_secs_f64() * 1e6;
                }
                _ => {
                    report.failure = Some(StepFailure::new(
                        Stage::Perceive,
                        Reason::NotFound,
                        "the object or its container is no longer where it was",
                    ))
                }
            }
            // Drawing the picture is no computation of the robot's either.
            report.total_us = report.perceive_us + t.elapsed().as_secs_f64() * 1e6
                - report.simulate_us
                - pictures_us;
            out.push(report);
        }
        out
    }

    /// Final poses of the objects: (id, centre, quaternion xyzw).
    pub fn final_objects(&self) -> Vec<(String, [f64; 3], [f64; 4])> {
        self.scene
            .objects
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let q = self
                    .tilted
                    .get(i)
                    .copied()
                    .flatten()
                    .unwrap_or(o.pose().rotation);
                (o.id.clone(), o.xyz, [q.i, q.j, q.k, q.w])
            })
            .collect()
    }
}

/// The reason code of an instruction the parser refuses.
fn parse_reason(e: &ParseError) -> Reason {
    match e {
        ParseError::Empty => Reason::EmptyInstruction,
        ParseError::UnknownWords(_) => Reason::UnknownWords,
        ParseError::NoTarget(_) => Reason::NoTargetNamed,
        ParseError::NoReference(_) => Reason::NoReferenceNamed,
        ParseError::TooLong { .. } => Reason::TooLong,
    }
}

/// The reason code of a dialogue that ends with no object.
fn unresolved_reason(u: &Unresolved) -> Reason {
    match u {
        Unresolved::NotSeen(_) | Unresolved::Ground(GroundError::NotFound { .. }) => {
            Reason::NotFound
        }
        Unresolved::Ground(GroundError::NoObjects) => Reason::NoObjects,
        Unresolved::Ground(GroundError::NoReferent) => Reason::NoReferent,
        Unresolved::NoOtherCandidate => Reason::AllRejected,
        Unresolved::NothingAsked => Reason::Ambiguous,
    }
}

/// Whether a segment looks like a container: a bowl or a box to the category model, or, as
/// no graspable object is, wider than 12 cm every way and 5 cm tall (a box half out of the
/// camera's view or filled with what was put in it may look like something else).
pub(crate) fn container_like(v: &SegmentView) -> bool {
    let c = v.category;
    c[crate::world::Category::Bowl as usize] + c[crate::world::Category::Box as usize] > 0.5
        || v.extent.x.min(v.extent.y) > 0.12 && v.height > 0.05
}

/// A tidy-up request decomposed into moves (where the object is, where its container is),
/// from one look. `coloured` objects are those whose colour is not white, black or brown.
///
/// Understands "put the coloured objects in the left container and the rest in the right
/// one" and "put the {colour | category} objects in the ... and the rest in the ...".
pub fn tidy_up(task: &mut Task, request: &str) -> Result<Vec<(Point3<f64>, Point3<f64>)>, String> {
    let words: Vec<String> = request
        .to_lowercase()
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_owned)
        .collect();
    let (p, _, _) = task.look();
    let views = &p.views;
    // The two containers: "left" and "right" (or the first two containers named).
    let mut containers: Vec<usize> = (0..views.len())
        .filter(|&k| container_like(&views[k]))
        .collect();
    if containers.len() < 2 && task.bins.len() == 2 {
        // Filled, they may look like something else: where they stood before.
        containers = task
            .bins
            .iter()
            .filter_map(|b| {
                (0..views.len())
                    .filter(|&k| (views[k].centroid.xy() - b.xy()).norm() < 0.08)
                    .max_by(|&x, &y| views[x].extent.x.total_cmp(&views[y].extent.x))
            })
            .collect();
        containers.dedup();
    }
    if containers.len() < 2 {
        return Err(format!(
            "tidy-up needs two containers; I see {}",
            containers.len()
        ));
    }
    let by_y = |a: &usize, b: &usize| views[*b].centre.y.total_cmp(&views[*a].centre.y);
    let mut cs = containers.clone();
    cs.sort_by(by_y);
    let (left, right) = (cs[0], cs[cs.len() - 1]);
    task.bins = vec![views[left].centroid, views[right].centroid];
    let first_is_left = {
        let l = words.iter().position(|w| w == "left");
        let r = words.iter().position(|w| w == "right");
        match (l, r) {
            (Some(l), Some(r)) => l < r,
            (None, Some(_)) => false,
            _ => true,
        }
    };
    let (first, second) = if first_is_left {
        (left, right)
    } else {
        (right, left)
    };
    // What goes first: the colour or kind named before the first container ("the bottles
    // in the left box"), by the parser's synonyms.
    let before = words
        .iter()
        .position(|w| matches!(w.as_str(), "in" | "into" | "inside"))
        .unwrap_or(words.len());
    let colour = words[..before]
        .iter()
        .find_map(|w| crate::lang::parse::color_word(w));
    let category = words[..before].iter().find_map(|w| {
        match crate::lang::parse::category_word(w).as_deref() {
            Some([c]) => Some(*c),
            _ => None,
        }
    });
    let coloured = words
        .iter()
        .any(|w| w == "coloured" || w == "colored" || w == "colourful" || w == "colorful");
    let argmax = |p: &[f64; 10]| (0..10).max_by(|&a, &b| p[a].total_cmp(&p[b])).expect("ten");
    let selected = |k: usize| -> bool {
        let c = crate::world::Color::ALL[argmax(&views[k].color)];
        if coloured {
            !matches!(
                c,
                crate::world::Color::White
                    | crate::world::Color::Black
                    | crate::world::Color::Brown
            )
        } else if let Some(col) = colour {
            c == col
        } else if let Some(cat) = category {
            crate::world::Category::ALL[argmax(&views[k].category)] == cat
        } else {
            true
        }
    };
    let rest = words.iter().any(|w| {
        matches!(
            w.as_str(),
            "rest" | "others" | "other" | "else" | "remaining" | "remainder"
        )
    });
    let mut moves = Vec::new();
    // What already stands in a container is put away (asking again finishes the rest).
    let put_away = |k: usize| {
        containers.iter().any(|&c| {
            (views[k].centre - views[c].centre).norm()
                < 0.5 * views[c].extent.y.min(views[c].extent.x)
        })
    };
    let mut items: Vec<usize> = (0..views.len())
        .filter(|&k| !containers.contains(&k) && !put_away(k))
        .collect();
    // Nearest first: the arm clears the front before reaching past it.
    items.sort_by(|&a, &b| views[a].centre.x.total_cmp(&views[b].centre.x));
    for k in items {
        if selected(k) {
            moves.push((k, first));
        } else if rest {
            moves.push((k, second));
        }
    }
    Ok(moves
        .into_iter()
        .map(|(k, c)| (views[k].centroid, views[c].centroid))
        .collect())
}

/// The views with `target`'s category what expression `e` called it, where it named one:
/// the object in hand is what the person's words said, so "the middle bottle" counts the
/// purple bottle in hand among the bottles, however poorly it is seen (cut off at the
/// image's edge, seed 6000131).
fn named_as(views: &[SegmentView], target: usize, e: &Expr) -> Vec<SegmentView> {
    let mut out = views.to_vec();
    if let [c] = e.categories[..]
        && let Some(v) = out.get_mut(target)
    {
        v.category = [0.0; 10];
        v.category[c as usize] = 1.0;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::parse::parse_expression;
    use crate::world::Category;

    #[test]
    fn the_object_in_hand_counts_among_what_the_target_s_words_called_it() {
        let scene = crate::world::scenes::random_scene(1, 0.03);
        let one = crate::lang::features::truth_views(&scene)[0].clone();
        let mut bottle = [0.0; 10];
        bottle[Category::Bottle as usize] = 1.0;
        let at = |y: f64, category: [f64; 10]| SegmentView {
            centre: nalgebra::Vector2::new(0.7, y),
            centroid: Point3::new(0.7, y, 0.82),
            category,
            ..one.clone()
        };
        // The bottle in hand (2) is cut off by the image's edge and looks more like a can.
        let mut unsure = [0.0; 10];
        unsure[Category::Can as usize] = 0.7;
        unsure[Category::Bottle as usize] = 0.3;
        let views = vec![at(0.05, bottle), at(-0.30, bottle), at(-0.45, unsure)];
        let middle = |views: &[SegmentView]| {
            let e = parse_expression("the middle bottle").expect("parses");
            let (_, turn) =
                Dialogue::start_excluding(views, &e, Some(2), GroundOptions::default(), &[2]);
            match turn {
                Turn::Resolved(k) => k,
                t => panic!("{t:?}"),
            }
        };
        // Two bottles seen: "middle" is the one nearer the table's centre line.
        assert_eq!(middle(&views), 0);
        // Called a bottle, the one in hand counts: the middle of three.
        let held = parse_expression("the purple bottle").expect("parses");
        let named = named_as(&views, 2, &held);
        assert_eq!(named[2].category, bottle);
        assert_eq!(middle(&named), 1);
        // Words that name no one category leave the views as seen.
        let thing = parse_expression("the purple thing").expect("parses");
        assert_eq!(named_as(&views, 2, &thing), views);
    }
}
