//! The `plan` contract binary (`docs/cli.md`):
//! `cargo run --release --example plan -- --problem PROB.json --out OUT.json`
//!
//! Extra request fields: `"resolution"` (m, motion-validation step, default 0.01, within
//! [1e-4, 0.1]), `"max_acceleration"` (rad/s^2, default 2.0, within (0, 1000]),
//! `"attached".touch_links`. Extra output fields: `iterations`, `path_length`,
//! `cloud_points`. Point clouds are voxel-filtered at 1 cm and points on the robot at the
//! start configuration are removed (self filter).

#[path = "common/args.rs"]
mod args;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use pickplace::collision::{
    AttachedObject, CheckerOptions, GroupChecker, Obstacle, ObstacleShape, PointCloud, RobotSpheres,
};
use pickplace::grasp::Arm;
use pickplace::kinematics::Robot;
use pickplace::kinematics::ik::pose_from_xyz_quat;
use pickplace::plan::{Goal, PlanOptions, PlanStatus, plan, try_time_parameterize};
use serde::Deserialize;
use serde_json::{Value, json};

#[derive(Deserialize)]
struct Shape {
    #[serde(default)]
    id: Option<String>,
    shape: String,
    #[serde(default)]
    size: Option<[f64; 3]>,
    #[serde(default)]
    radius: Option<f64>,
    #[serde(default)]
    length: Option<f64>,
    #[serde(default)]
    xyz: [f64; 3],
    #[serde(default = "unit_quat")]
    quat_xyzw: [f64; 4],
    #[serde(default)]
    link: Option<String>,
    #[serde(default)]
    touch_links: Option<Vec<String>>,
}

fn unit_quat() -> [f64; 4] {
    [0.0, 0.0, 0.0, 1.0]
}

#[derive(Deserialize)]
struct PoseGoal {
    #[serde(default)]
    tip: Option<String>,
    #[serde(default)]
    base: Option<String>,
    xyz: [f64; 3],
    quat_xyzw: [f64; 4],
}

#[derive(Deserialize)]
struct GoalSpec {
    #[serde(default)]
    joints: Option<Vec<f64>>,
    #[serde(default)]
    pose: Option<PoseGoal>,
}

#[derive(Deserialize)]
struct Problem {
    #[serde(default = "default_group")]
    group: String,
    #[serde(default)]
    state: BTreeMap<String, f64>,
    start: Vec<f64>,
    goal: GoalSpec,
    #[serde(default)]
    obstacles: Vec<Shape>,
    #[serde(default)]
    cloud: Option<String>,
    #[serde(default)]
    attached: Option<Shape>,
    #[serde(default = "default_timeout")]
    timeout_ms: f64,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    resolution: Option<f64>,
    #[serde(default)]
    max_acceleration: Option<f64>,
    #[serde(default)]
    robot: Option<RobotEntry>,
}

/// The problem's `robot`: URDF and SRDF paths (relative to the problem file's folder when
/// not found as given) and mesh package folders.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotEntry {
    urdf: String,
    #[serde(default)]
    srdf: Option<String>,
    #[serde(default)]
    package_dirs: Vec<String>,
}

/// Longest `timeout_ms` (ms): ten minutes.
const MAX_TIMEOUT_MS: f64 = 600_000.0;
/// Largest `max_acceleration` (rad/s^2).
const MAX_ACCELERATION: f64 = 1000.0;

const USAGE: &str = "usage: plan --problem PROB.json [--out OUT.json] [--fitted]

Plans a collision-free joint path for a PR2 group (RRT-Connect, shortcut, time-parameterised)
and writes it as JSON to OUT.json (stdout without --out). PROB: {\"group\": \"right_arm\",
\"state\": {..}, \"start\": [q..], \"goal\": {\"joints\": [q..]} or {\"pose\": {\"tip\": .., \"xyz\": [..],
\"quat_xyzw\": [..]}}, \"obstacles\": [..], \"cloud\": \"points.ply\", \"attached\": {..},
\"timeout_ms\": 1000, \"seed\": 0}. The answer always has \"ok\" and \"status\" (solved, timeout,
start_in_collision, goal_in_collision, robot_in_collision (links the group does not move collide),
goal_unreachable, invalid_input, ...) and a \"detail\".
Collisions are checked on the official PR2 meshes' convex pieces; --fitted uses the faster
fitted-primitive model, which refuses some states close to contact that the meshes leave
clear. Exit status 0 whenever an answer was written, 1 if it could not be written, 2 on bad
arguments. See docs/cli.md.";

/// The robot a problem's `robot` entry names, or the embedded PR2 without one, with its
/// culling spheres.
///
/// The files must exist, be non-empty and parse (an error names the file). A robot with
/// the PR2's joints and limits is planned with the embedded PR2 (`model` says which);
/// any other robot is loaded with its collision meshes as convex pieces
/// (`collision::load_robot_files`, `package://` resolved through `package_dirs`) and
/// culled by each piece's bounding sphere.
fn load_robot_entry(
    entry: Option<&RobotEntry>,
    prob_path: &str,
    model: Model,
) -> Result<(Robot, RobotSpheres), (String, String)> {
    let pr2 = match model {
        Model::Exact => Robot::pr2_exact(),
        Model::Fitted => Robot::pr2(),
    };
    let embedded = |robot: Robot| {
        let spheres = match model {
            Model::Exact => RobotSpheres::pr2_exact(&robot),
            Model::Fitted => RobotSpheres::pr2(&robot),
        }
        .expect("embedded spheres");
        (robot, spheres)
    };
    let Some(entry) = entry else {
        return Ok(embedded(pr2));
    };
    let invalid = |m: String| ("invalid_input".to_owned(), m);
    let read = |what: &str, file: &str| -> Result<String, (String, String)> {
        let p = resolve(file, prob_path);
        let text = std::fs::read_to_string(&p)
            .map_err(|e| invalid(format!("robot.{what} {}: {e}", p.display())))?;
        if text.trim().is_empty() {
            return Err(invalid(format!("robot.{what} {} is empty", p.display())));
        }
        Ok(text)
    };
    let urdf = read("urdf", &entry.urdf)?;
    let srdf = match &entry.srdf {
        Some(srdf_path) => read("srdf", srdf_path)?,
        None => String::new(),
    };
    let robot = Robot::from_urdf_srdf(&urdf, &srdf).map_err(|e| {
        invalid(format!(
            "robot: {}{}: {e}",
            entry.urdf,
            entry
                .srdf
                .as_ref()
                .map(|s| format!(" with {s}"))
                .unwrap_or_default()
        ))
    })?;
    let same_joints = robot.joints().len() == pr2.joints().len()
        && robot.joints().iter().all(|j| {
            pr2.joint_id(&j.name)
                .is_some_and(|id| pr2.joint(id).limits == j.limits && pr2.joint(id).kind == j.kind)
        });
    if same_joints {
        return Ok(embedded(pr2));
    }
    // Any other robot: its own meshes.
    let urdf_path = resolve(&entry.urdf, prob_path);
    let srdf_path = entry.srdf.as_ref().map(|s| resolve(s, prob_path));
    let dirs: Vec<std::path::PathBuf> = entry
        .package_dirs
        .iter()
        .map(|d| resolve(d, prob_path))
        .collect();
    let robot = pickplace::collision::load_robot_files(
        &urdf_path,
        srdf_path.as_deref(),
        &dirs,
        &pickplace::collision::decompose::DecomposeOptions::default(),
    )
    .map_err(|e| invalid(format!("robot {}: {e}", entry.urdf)))?;
    let spheres = RobotSpheres::bounding(&robot);
    Ok((robot, spheres))
}

/// `file` as given when it exists or is absolute, else relative to the problem's folder.
fn resolve(file: &str, prob_path: &str) -> std::path::PathBuf {
    let p = Path::new(file);
    if p.is_relative() && !p.exists() {
        Path::new(prob_path)
            .parent()
            .unwrap_or(Path::new("."))
            .join(p)
    } else {
        p.to_path_buf()
    }
}

fn default_group() -> String {
    "right_arm".into()
}
fn default_timeout() -> f64 {
    1000.0
}

fn shape_of(s: &Shape) -> Result<ObstacleShape, String> {
    let pos = |v: Option<f64>, what: &str| match v {
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        _ => Err(format!(
            "{} `{}` needs a positive `{what}`",
            s.shape,
            s.id.clone().unwrap_or_default()
        )),
    };
    Ok(match s.shape.as_str() {
        "box" => {
            let z = s.size.ok_or_else(|| "box needs `size`".to_string())?;
            if !z.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err("box `size` must be positive".into());
            }
            ObstacleShape::Box {
                size: Vector3::from(z),
            }
        }
        "cylinder" => ObstacleShape::Cylinder {
            radius: pos(s.radius, "radius")?,
            length: pos(s.length, "length")?,
        },
        "sphere" => ObstacleShape::Sphere {
            radius: pos(s.radius, "radius")?,
        },
        "capsule" => ObstacleShape::Capsule {
            radius: pos(s.radius, "radius")?,
            length: pos(s.length, "length")?,
        },
        other => {
            return Err(format!(
                "unknown shape `{other}` (box, cylinder, sphere, capsule)"
            ));
        }
    })
}

/// A shape and its pose from a contract obstacle (or attached object) entry.
fn shape_and_pose(s: &Shape) -> Result<(ObstacleShape, nalgebra::Isometry3<f64>), String> {
    let shape = shape_of(s)?;
    let pose = pose_from_xyz_quat(s.xyz, s.quat_xyzw).map_err(|e| e.to_string())?;
    Ok((shape, pose))
}

struct Out {
    v: Value,
}

fn respond(path: &Option<String>, out: Out) {
    let s = serde_json::to_string_pretty(&out.v).expect("serialisable");
    match path {
        Some(p) => {
            if let Err(e) = std::fs::write(p, s) {
                eprintln!("plan: cannot write {p}: {e}");
                std::process::exit(1);
            }
        }
        None => println!("{s}"),
    }
}

fn failure(status: &str, detail: String, joint_names: &[String], t0: Instant) -> Out {
    Out {
        v: json!({"ok": false, "status": status, "joint_names": joint_names, "path": [],
                  "trajectory": {"points": []}, "plan_us": t0.elapsed().as_secs_f64() * 1e6,
                  "planner_us": 0.0, "detail": detail}),
    }
}

fn main() {
    let t0 = Instant::now();
    let args = args::Args::parse("plan", USAGE, &["--problem", "--out"], &["--fitted"], 0);
    let prob_path = args.required("--problem", "PROB.json");
    let model = if args.switch("--fitted") {
        Model::Fitted
    } else {
        Model::Exact
    };
    let out = run(&prob_path, model, t0);
    respond(&args.value("--out"), out);
}

/// Which embedded PR2 checks collisions.
#[derive(Clone, Copy)]
enum Model {
    /// `Robot::pr2_exact`: the official meshes as convex pieces (nothing refused that the
    /// meshes leave clear).
    Exact,
    /// `Robot::pr2`: fitted primitives, several times faster, refusing some states close to
    /// contact that the meshes leave clear.
    Fitted,
}

fn run(prob_path: &str, model: Model, t0: Instant) -> Out {
    let text = match std::fs::read_to_string(prob_path) {
        Ok(t) => t,
        Err(e) => {
            return failure(
                "invalid_input",
                format!("cannot read {prob_path}: {e}"),
                &[],
                t0,
            );
        }
    };
    let prob: Problem = match args::from_json(&text) {
        Ok(p) => p,
        Err(e) => return failure("invalid_input", format!("bad problem JSON: {e}"), &[], t0),
    };
    let (robot, spheres) = match load_robot_entry(prob.robot.as_ref(), prob_path, model) {
        Ok(r) => r,
        Err((status, detail)) => return failure(&status, detail, &[], t0),
    };
    // Everything that needs no robot model is checked before any planning.
    if let Some(msg) = check_numbers(&prob) {
        return failure("invalid_input", msg, &[], t0);
    }
    let group = match robot.require_group(&prob.group) {
        Ok(g) => g.clone(),
        Err(e) => {
            let names: Vec<&str> = robot.groups().iter().map(|g| g.name.as_str()).collect();
            return failure(
                "invalid_input",
                format!(
                    "{e} in robot `{}` (its groups: {})",
                    robot.name(),
                    if names.is_empty() {
                        "none; give an SRDF".to_owned()
                    } else {
                        names.join(", ")
                    }
                ),
                &[],
                t0,
            );
        }
    };
    let joint_names: Vec<String> = group
        .joints
        .iter()
        .map(|&j| robot.joint(j).name.clone())
        .collect();
    let Some((base, chain_tip)) = group.chain else {
        return failure(
            "invalid_input",
            format!("group `{}` is not a chain", prob.group),
            &joint_names,
            t0,
        );
    };
    let state = match robot.state_from_map(prob.state.iter().map(|(k, v)| (k.as_str(), *v))) {
        Ok(s) => s,
        Err(e) => return failure("invalid_input", e.to_string(), &joint_names, t0),
    };
    let mut obstacles = Vec::new();
    for (i, o) in prob.obstacles.iter().enumerate() {
        let (shape, pose) = match shape_and_pose(o) {
            Ok(sp) => sp,
            Err(e) => {
                return failure(
                    "invalid_input",
                    format!("obstacle {i}: {e}"),
                    &joint_names,
                    t0,
                );
            }
        };
        obstacles.push(Obstacle {
            id: o.id.clone().unwrap_or_else(|| format!("obstacle{i}")),
            shape,
            pose,
        });
    }
    let mut attached = Vec::new();
    if let Some(a) = &prob.attached {
        let (shape, pose) = match shape_and_pose(a) {
            Ok(sp) => sp,
            Err(e) => return failure("invalid_input", format!("attached: {e}"), &joint_names, t0),
        };
        let link = a
            .link
            .clone()
            .unwrap_or_else(|| robot.link(chain_tip).name.clone());
        let side = if link.starts_with("l_") {
            Arm::Left
        } else {
            Arm::Right
        };
        // By default the PR2's gripper on that side, or on another robot the link itself.
        let pr2_gripper = side.gripper_links();
        let default_touch = if pr2_gripper.iter().all(|l| robot.link_id(l).is_some()) {
            pr2_gripper
        } else {
            vec![link.clone()]
        };
        let touch = a.touch_links.clone().unwrap_or(default_touch);
        attached.push(AttachedObject {
            id: a.id.clone().unwrap_or_else(|| "attached".into()),
            link,
            shape,
            pose,
            touch_links: touch,
            allowed_obstacles: Vec::new(),
        });
    }
    // Tip: the pose goal's tip when it names one, else the group's chain tip.
    let tip_name = prob.goal.pose.as_ref().and_then(|p| p.tip.clone());
    let tip = match &tip_name {
        Some(t) => match robot.require_link(t) {
            Ok(l) => l,
            Err(e) => return failure("invalid_input", e.to_string(), &joint_names, t0),
        },
        None => chain_tip,
    };
    // Point cloud: read, voxel filter, self filter at the start configuration.
    let mut cloud_points = Vec::new();
    let mut cloud_note = String::new();
    if let Some(c) = &prob.cloud {
        let p = resolve(c, prob_path);
        let cloud = match std::fs::read(&p)
            .map_err(|e| e.to_string())
            .and_then(|b| PointCloud::from_ply(&b).map_err(|e| e.to_string()))
        {
            Ok(c) => c,
            Err(e) => {
                return failure(
                    "invalid_input",
                    format!("cloud {}: {e}", p.display()),
                    &joint_names,
                    t0,
                );
            }
        };
        if cloud.points.is_empty() {
            cloud_note = "point cloud is empty: planned without it".into();
        }
        if cloud.points.len() > 5_000_000 {
            return failure(
                "invalid_input",
                format!(
                    "point cloud has {} points (at most 5000000)",
                    cloud.points.len()
                ),
                &joint_names,
                t0,
            );
        }
        let mut voxels = std::collections::HashSet::new();
        for q in &cloud.points {
            let k = (
                (q.x / 0.01).floor() as i64,
                (q.y / 0.01).floor() as i64,
                (q.z / 0.01).floor() as i64,
            );
            if voxels.insert(k) {
                cloud_points.push(*q);
            }
        }
        if cloud.points.len() > 200_000 {
            cloud_note = format!(
                "point cloud of {} points voxel-filtered to {}",
                cloud.points.len(),
                cloud_points.len()
            );
        }
    }
    // One plan per process: the checker's far proofs would cost more at set-up than they
    // save in the search.
    let opts = CheckerOptions {
        far_proofs: false,
        ..CheckerOptions::default()
    };
    let make = |pts: Option<&[nalgebra::Point3<f64>]>| {
        GroupChecker::new(
            &robot,
            &spheres,
            &group.joints,
            base,
            tip,
            &state,
            &obstacles,
            pts,
            &attached,
            &opts,
        )
    };
    let mut checker = match make(None) {
        Ok(c) => c,
        Err(e) => return failure("invalid_input", e.to_string(), &joint_names, t0),
    };
    if prob.start.len() != group.joints.len() {
        return failure(
            "invalid_input",
            format!(
                "start has {} values, group `{}` has {} joints",
                prob.start.len(),
                prob.group,
                group.joints.len()
            ),
            &joint_names,
            t0,
        );
    }
    if !cloud_points.is_empty() {
        // Self filter: drop points on the robot (within 2 cm of its shapes) at the start.
        let on_robot = if checker.chain().within_limits(&prob.start) {
            checker.points_on_robot(&prob.start, &cloud_points, 0.02)
        } else {
            vec![false; cloud_points.len()]
        };
        let mut it = on_robot.iter();
        let probe = |_: &nalgebra::Point3<f64>| *it.next().expect("one flag per point");
        let before = cloud_points.len();
        let mut probe = probe;
        cloud_points.retain(|p| !probe(p));
        if cloud_points.len() < before && cloud_note.is_empty() {
            cloud_note = format!(
                "{} cloud points on the robot removed",
                before - cloud_points.len()
            );
        }
        checker = match make(Some(&cloud_points)) {
            Ok(c) => c,
            Err(e) => return failure("invalid_input", e.to_string(), &joint_names, t0),
        };
    }
    let goal = if let Some(q) = &prob.goal.joints {
        Goal::Joints(q.clone())
    } else if let Some(p) = &prob.goal.pose {
        let x_frame_tip = match pose_from_xyz_quat(p.xyz, p.quat_xyzw) {
            Ok(x) => x,
            Err(e) => return failure("invalid_input", format!("goal pose: {e}"), &joint_names, t0),
        };
        // (`base_footprint` on the PR2: the tree's root.)
        let root = &robot.link(robot.root()).name;
        let frame = match robot.require_link(p.base.as_deref().unwrap_or(root)) {
            Ok(l) => l,
            Err(e) => return failure("invalid_input", e.to_string(), &joint_names, t0),
        };
        let x_base_frame = robot.frame_pose(&state, base, frame);
        Goal::Pose(x_base_frame * x_frame_tip)
    } else {
        return failure(
            "invalid_input",
            "goal needs `joints` or `pose`".into(),
            &joint_names,
            t0,
        );
    };
    // Start and joint goal against the limits, naming the joint (the planner's own check
    // knows only indices).
    for (what, q, status) in [
        ("start", Some(&prob.start), "start_outside_limits"),
        ("goal", prob.goal.joints.as_ref(), "goal_outside_limits"),
    ] {
        let Some(q) = q else { continue };
        for (&j, &v) in group.joints.iter().zip(q.iter()) {
            let joint = robot.joint(j);
            let l = joint.limits;
            if v.is_finite()
                && joint.kind != pickplace::kinematics::JointType::Continuous
                && (v < l.lower - 1e-9 || v > l.upper + 1e-9)
            {
                return failure(
                    status,
                    format!(
                        "{what}: joint `{}` = {} is outside its limits [{}, {}]",
                        joint.name,
                        args::short_num(v),
                        l.lower,
                        l.upper
                    ),
                    &joint_names,
                    t0,
                );
            }
        }
    }
    // MoveIt's state semantics: a link the group does not move touching the world or the
    // rest of the robot puts every state in collision; said as such, naming the pairs.
    if !checker.static_contacts().is_empty() {
        let pairs: Vec<String> = checker
            .static_contacts()
            .iter()
            .map(|c| format!("{} / {}", checker.body_name(c.a), checker.body_name(c.b)))
            .collect();
        return failure(
            "robot_in_collision",
            format!(
                "links the group does not move are in collision: {}",
                pairs.join(", ")
            ),
            &joint_names,
            t0,
        );
    }
    let mut popts = PlanOptions::default();
    popts.rrt.seed = prob.seed;
    // `check_numbers` bounded it: the conversion cannot fail.
    popts.rrt.timeout =
        Duration::try_from_secs_f64(prob.timeout_ms * 1e-3).unwrap_or(Duration::from_secs(1));
    if let Some(r) = prob.resolution {
        popts.resolution = r;
    }
    let r = plan(&checker, &prob.start, &goal, &popts);
    let mut detail = r.detail.clone();
    if !cloud_note.is_empty() {
        detail = format!("{detail}; {cloud_note}");
    }
    if r.status != PlanStatus::Solved {
        let mut o = failure(r.status.as_str(), detail, &joint_names, t0);
        o.v["iterations"] = json!(r.iterations);
        o.v["planner_us"] = json!(r.elapsed.as_secs_f64() * 1e6);
        return o;
    }
    let c = checker.chain();
    let amax: Vec<f64> = (0..c.dof())
        .map(|i| {
            if c.prismatic()[i] {
                0.1
            } else {
                prob.max_acceleration.unwrap_or(2.0)
            }
        })
        .collect();
    let traj = match try_time_parameterize(&r.path, c.velocity_limits(), &amax, 0.05) {
        Ok(t) => t,
        Err(e) => return failure("invalid_input", format!("timing: {e}"), &joint_names, t0),
    };
    let length = pickplace::plan::path_length(&r.path);
    let points: Vec<Value> = traj
        .points
        .iter()
        .map(|p| json!({"positions": p.positions, "velocities": p.velocities, "accelerations": p.accelerations, "time_from_start": p.time_from_start}))
        .collect();
    Out {
        v: json!({"ok": true, "status": "solved", "joint_names": joint_names, "path": r.path,
                  "trajectory": {"joint_names": joint_names, "points": points},
                  "plan_us": t0.elapsed().as_secs_f64() * 1e6, "planner_us": r.elapsed.as_secs_f64() * 1e6,
                  "iterations": r.iterations, "path_length": length, "cloud_points": cloud_points.len(), "detail": detail}),
    }
}

/// The problem's numbers and fields that must agree, checked before any planning:
/// `timeout_ms`, `resolution`, `max_acceleration`, and a goal with exactly one of `joints`
/// and `pose`.
fn check_numbers(prob: &Problem) -> Option<String> {
    let t = prob.timeout_ms;
    if !(t.is_finite() && t > 0.0 && t <= MAX_TIMEOUT_MS) {
        return Some(format!(
            "timeout_ms must be a positive number of milliseconds, at most {MAX_TIMEOUT_MS}, got {}",
            args::short_num(t)
        ));
    }
    if let Some(r) = prob.resolution {
        use pickplace::plan::{MAX_RESOLUTION, MIN_RESOLUTION};
        if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&r) {
            return Some(format!(
                "resolution must be within [{MIN_RESOLUTION}, {MAX_RESOLUTION}] m, got {}",
                args::short_num(r)
            ));
        }
    }
    if let Some(a) = prob.max_acceleration
        && !(a.is_finite() && a > 0.0 && a <= MAX_ACCELERATION)
    {
        return Some(format!(
            "max_acceleration must be positive and at most {MAX_ACCELERATION} rad/s^2, got {}",
            args::short_num(a)
        ));
    }
    match (&prob.goal.joints, &prob.goal.pose) {
        (Some(_), Some(_)) => Some("goal has both `joints` and `pose`: give one".into()),
        (None, None) => Some("goal needs `joints` or `pose`".into()),
        _ => None,
    }
}
