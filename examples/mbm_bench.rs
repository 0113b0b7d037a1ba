//! MotionBenchMaker (Chamzas et al. 2022) as VAMP ships it, planned for Panda, UR5 and Fetch
//! from their own URDF, SRDF and collision meshes:
//! `cargo run --release --example mbm_bench -- --resources DIR [--robot panda|ur5|fetch|all]
//! [--limit N] [--timeout-ms T] [--vamp PYTHON]`
//!
//! DIR is VAMP's `resources` folder, with each robot's `problems.tar.bz2` unpacked in place
//! (`DIR/ROBOT/problems/SET_ROBOT/{sceneNNNN,requestNNNN}.yaml`). Scenes and requests are
//! MoveIt YAML, read by `pickplace::plan::moveit`. The robot is `DIR/ROBOT/ROBOT.urdf` and
//! `.srdf` with `package://` resolved in `DIR/ROBOT` (`collision::load_robot_files`, convex
//! pieces cached on disk: `PICKPLACE_CACHE=off` measures a cold load). Each problem's
//! `planner_us` is the scene's checker built, the path planned, shortcut and
//! time-parameterised. Every solved path is checked again, independently of the planner's
//! checker, on the robot's collision meshes as triangle meshes (parry) against the
//! obstacles at 0.5 degree (1 mm for prismatic joints) steps. `--vamp PYTHON` runs VAMP's
//! `scripts/evaluate_mbm.py` (from DIR/..) for the same robot with that interpreter and
//! prints its figures beside ours.

#[path = "common/args.rs"]
mod args;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use nalgebra::Isometry3;
use pickplace::collision::decompose::DecomposeOptions;
use pickplace::collision::{
    CheckerOptions, GroupChecker, Obstacle, RobotSpheres, TriMesh, load_robot_files,
    resolve_mesh_path,
};
use pickplace::kinematics::{FkWorkspace, Geometry, JointId, LinkId, Robot};
use pickplace::parry3d;
use pickplace::plan::moveit::{MoveItRequest, parse_yaml, read_request, scene_obstacles};
use pickplace::plan::{Goal, PlanOptions, PlanStatus, plan, try_time_parameterize};
use rand::{Rng, SeedableRng};

const USAGE: &str = "usage: mbm_bench --resources DIR [--robot panda|ur5|fetch|all] [--limit N]
                 [--timeout-ms T] [--vamp PYTHON]

Plans every MotionBenchMaker problem under DIR/ROBOT/problems (VAMP's resources folder, the
problems unpacked) on the robot's own meshes, checks each path again on its collision meshes
at 0.5 degree steps, and prints solved %, median / p95 / max planner_us per robot.
--limit N: the first N problems of each scene set. --timeout-ms: per problem [1000].
--vamp PYTHON: also run VAMP's scripts/evaluate_mbm.py (DIR/../scripts) with PYTHON.";

/// One problem: scene set, index, obstacles, request.
type Problem = (String, usize, Vec<Obstacle>, MoveItRequest);

/// Per link, its collision shapes and their origins in the link frame.
type LinkShapes = Vec<Vec<(parry3d::shape::SharedShape, Isometry3<f64>)>>;

const ROBOTS: [&str; 3] = ["panda", "ur5", "fetch"];

fn main() {
    let args = args::Args::parse(
        "mbm_bench",
        USAGE,
        &[
            "--robot",
            "--resources",
            "--limit",
            "--timeout-ms",
            "--vamp",
        ],
        &[],
        0,
    );
    let resources = PathBuf::from(args.required("--resources", "DIR"));
    let which = args.value("--robot").unwrap_or_else(|| "all".into());
    let robots: Vec<&str> = match which.as_str() {
        "all" => ROBOTS.to_vec(),
        r if ROBOTS.contains(&r) => vec![r],
        other => args.fail(&format!(
            "--robot must be panda, ur5, fetch or all, got `{other}`"
        )),
    };
    let limit: usize = args
        .parsed("--limit", "a count")
        .unwrap_or(usize::MAX)
        .max(1);
    let timeout_ms: f64 = args
        .parsed("--timeout-ms", "milliseconds")
        .unwrap_or(1000.0);
    let vamp = args.value("--vamp");
    let mut rows = Vec::new();
    for r in robots {
        match bench(&resources, r, limit, timeout_ms) {
            Ok(row) => {
                let v = vamp.as_ref().map(|py| run_vamp(py, &resources, r, limit));
                rows.push((row, v));
            }
            Err(e) => {
                eprintln!("mbm_bench: {r}: {e}");
                std::process::exit(1);
            }
        }
    }
    println!();
    println!(
        "| robot | problems | solved | median us | p95 us | max us | invalid on meshes | load s | checks/s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for (row, v) in &rows {
        println!(
            "| {} (pickplace) | {} | {:.1}% | {:.0} | {:.0} | {:.0} | {} | {:.2} | {:.0} |",
            row.robot,
            row.problems,
            100.0 * row.solved as f64 / row.problems as f64,
            pct(&row.times, 0.5),
            pct(&row.times, 0.95),
            pct(&row.times, 1.0),
            row.invalid,
            row.load.as_secs_f64(),
            row.checks_per_s
        );
        if let Some(v) = v {
            match v {
                Ok(v) => println!(
                    "| {} (VAMP) | {} | {:.1}% | {:.0} | {:.0} | {:.0} | not checked | - | - |",
                    row.robot,
                    v.problems,
                    100.0 * v.solved as f64 / v.problems.max(1) as f64,
                    v.median,
                    v.p95,
                    v.max
                ),
                Err(e) => println!("| {} (VAMP) | failed: {e} |", row.robot),
            }
        }
    }
}

/// One robot's figures.
struct Row {
    robot: String,
    problems: usize,
    solved: usize,
    /// `planner_us` of the solved problems.
    times: Vec<f64>,
    invalid: usize,
    load: Duration,
    checks_per_s: f64,
}

fn pct(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let i = ((s.len() as f64 * p).ceil() as usize).clamp(1, s.len()) - 1;
    s[i]
}

/// The problems of one robot: `(set, index, scene obstacles, request)`, sets in name
/// order, the first `limit` of each.
fn read_problems(dir: &Path, limit: usize) -> Result<Vec<Problem>, String> {
    let pdir = dir.join("problems");
    let mut sets: Vec<PathBuf> = std::fs::read_dir(&pdir)
        .map_err(|e| format!("{}: {e} (unpack problems.tar.bz2 there)", pdir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    sets.sort();
    let mut out = Vec::new();
    for set in sets {
        let name = set.file_name().unwrap().to_string_lossy().into_owned();
        for i in 1..=limit {
            let scene = set.join(format!("scene{i:04}.yaml"));
            let request = set.join(format!("request{i:04}.yaml"));
            if !scene.is_file() || !request.is_file() {
                break;
            }
            let read = |p: &Path| -> Result<_, String> {
                let t = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
                parse_yaml(&t).map_err(|e| format!("{}: {e}", p.display()))
            };
            let obstacles =
                scene_obstacles(&read(&scene)?).map_err(|e| format!("{}: {e}", scene.display()))?;
            let req = read_request(&read(&request)?)
                .map_err(|e| format!("{}: {e}", request.display()))?;
            out.push((name.clone(), i, obstacles, req));
        }
    }
    if out.is_empty() {
        return Err(format!("no problems under {}", pdir.display()));
    }
    Ok(out)
}

/// The group's chain: the SRDF's, or for a joint list whose joints lie on one path from the
/// root, root to the last joint's child link.
fn group_chain(robot: &Robot, name: &str) -> Result<(Vec<JointId>, LinkId, LinkId), String> {
    let g = robot.require_group(name).map_err(|e| e.to_string())?;
    if let Some((b, t)) = g.chain {
        return Ok((g.joints.clone(), b, t));
    }
    let last = *g
        .joints
        .iter()
        .max_by_key(|&&j| {
            robot
                .path(robot.root(), robot.joint(j).child)
                .map_or(0, |p| p.len())
        })
        .ok_or_else(|| format!("group `{name}` has no joints"))?;
    let tip = robot.joint(last).child;
    let path = robot
        .path(robot.root(), tip)
        .map_err(|e| format!("group `{name}`: {e}"))?;
    if let Some(j) = g.joints.iter().find(|j| !path.contains(j)) {
        return Err(format!(
            "group `{name}`: joint `{}` is not on one chain with the others",
            robot.joint(*j).name
        ));
    }
    Ok((g.joints.clone(), robot.root(), tip))
}

/// The robot's collision geometry for the independent check: per link, parry shapes (a
/// triangle mesh per mesh file, scaled; primitives as themselves) and their origins.
fn mesh_model(
    urdf: &str,
    srdf: &str,
    dirs: &[PathBuf],
    urdf_dir: &Path,
) -> Result<(Robot, LinkShapes), String> {
    let robot = Robot::from_urdf_srdf(urdf, srdf).map_err(|e| e.to_string())?;
    let mut links = Vec::new();
    for l in robot.links() {
        let mut shapes = Vec::new();
        for c in &l.collisions {
            match &c.geometry {
                Geometry::Mesh { filename, scale } => {
                    let p = resolve_mesh_path(filename, dirs, urdf_dir)
                        .map_err(|e| format!("link `{}`: {filename} {e}", l.name))?;
                    let mut m =
                        TriMesh::from_file(&p).map_err(|e| format!("{}: {e}", p.display()))?;
                    for v in &mut m.vertices {
                        v.coords.component_mul_assign(scale);
                    }
                    let s = pickplace::collision::convert::trimesh_to_parry(&m)
                        .ok_or_else(|| format!("{}: no triangles", p.display()))?;
                    shapes.push((s, c.origin));
                }
                g => {
                    if let Some((s, x)) = pickplace::collision::convert::geometry_to_parry(g) {
                        shapes.push((s, c.origin * x));
                    }
                }
            }
        }
        links.push(shapes);
    }
    Ok((robot, links))
}

/// The first sample of `path` (chain order over `joints`) at which a link's collision mesh
/// meets an obstacle: `(sample, link, obstacle)`.
#[allow(clippy::too_many_arguments)]
fn mesh_check(
    robot: &Robot,
    links: &[Vec<(parry3d::shape::SharedShape, Isometry3<f64>)>],
    joints: &[JointId],
    state: &[f64],
    path: &[Vec<f64>],
    obstacles: &[(parry3d::shape::SharedShape, parry3d::math::Pose)],
    samples: &mut usize,
) -> Option<(Vec<f64>, String, usize)> {
    let mut ws = FkWorkspace::new(robot);
    let mut state = state.to_vec();
    let step: Vec<f64> = joints
        .iter()
        .map(|&j| {
            if robot.joint(j).kind == pickplace::kinematics::JointType::Prismatic {
                0.001
            } else {
                0.5f64.to_radians()
            }
        })
        .collect();
    for w in path.windows(2) {
        let n = w[0]
            .iter()
            .zip(&w[1])
            .zip(&step)
            .map(|((a, b), s)| ((b - a).abs() / s).ceil() as usize)
            .max()
            .unwrap_or(1)
            .max(1);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let q: Vec<f64> = w[0]
                .iter()
                .zip(&w[1])
                .map(|(a, b)| a + (b - a) * t)
                .collect();
            for (&j, v) in joints.iter().zip(&q) {
                state[robot.joint(j).variable.expect("movable")] = *v;
            }
            robot.forward(&state, &mut ws);
            *samples += 1;
            for (li, shapes) in links.iter().enumerate() {
                let x = *ws.pose(LinkId(li as u16));
                for (s, origin) in shapes {
                    let xs = pickplace::collision::convert::pose_to_parry(&(x * origin));
                    for (oi, (o, xo)) in obstacles.iter().enumerate() {
                        let hit = parry3d::query::intersection_test(&xs, &**s, xo, &**o)
                            .map(|r| r.intersecting)
                            .unwrap_or(false);
                        if hit {
                            return Some((q, robot.links()[li].name.clone(), oi));
                        }
                    }
                }
            }
        }
    }
    None
}

fn bench(resources: &Path, name: &str, limit: usize, timeout_ms: f64) -> Result<Row, String> {
    let dir = resources.join(name);
    let urdf_path = dir.join(format!("{name}.urdf"));
    let srdf_path = dir.join(format!("{name}.srdf"));
    let dirs = vec![dir.clone()];
    let t_read = Instant::now();
    let problems = read_problems(&dir, limit)?;
    let read_s = t_read.elapsed().as_secs_f64();

    let t_load = Instant::now();
    let robot = load_robot_files(
        &urdf_path,
        Some(&srdf_path),
        &dirs,
        &DecomposeOptions::default(),
    )
    .map_err(|e| format!("loading {}: {e}", urdf_path.display()))?;
    let mesh_load = t_load.elapsed();
    let spheres = RobotSpheres::bounding(&robot);
    let group_name = problems[0].3.group.clone();
    let (joints, base, tip) = group_chain(&robot, &group_name)?;
    // Joints the request names and the URDF lacks (Fetch's wheels) are left out.
    // Values within 1e-5 of a limit are taken at the limit (MBM writes +-pi where Fetch's
    // URDF says +-3.14159).
    let known = |list: &[(String, f64)]| -> Vec<(String, f64)> {
        list.iter()
            .filter_map(|(k, v)| {
                let j = robot.joint(robot.joint_id(k)?);
                let (lo, hi) = (j.limits.lower, j.limits.upper);
                let v = if (lo - 1e-5..lo).contains(v) {
                    lo
                } else if (hi..hi + 1e-5).contains(v) {
                    hi
                } else {
                    *v
                };
                Some((k.clone(), v))
            })
            .collect()
    };
    let start_state = robot
        .state_from_map(
            known(&problems[0].3.start)
                .iter()
                .map(|(k, v)| (k.as_str(), *v)),
        )
        .map_err(|e| format!("start state: {e}"))?;
    let opts = CheckerOptions::default();
    // The robot's own proofs (which links can never meet), made once per robot.
    let empty = GroupChecker::new(
        &robot,
        &spheres,
        &joints,
        base,
        tip,
        &start_state,
        &[],
        None,
        &[],
        &opts,
    )
    .map_err(|e| format!("checker: {e}"))?;
    let load = t_load.elapsed();
    drop(empty);
    let pieces: usize = robot.links().iter().map(|l| l.collisions.len()).sum();
    println!(
        "{name}: {} problems read in {read_s:.2} s; robot loaded in {:.2} s ({:.2} s meshes, {pieces} convex pieces; cache {}), group `{group_name}` ({} joints)",
        problems.len(),
        load.as_secs_f64(),
        mesh_load.as_secs_f64(),
        pickplace::collision::cache_dir()
            .map(|d| d.display().to_string())
            .unwrap_or_else(|| "off".into()),
        joints.len()
    );

    let urdf = std::fs::read_to_string(&urdf_path).map_err(|e| e.to_string())?;
    let srdf = std::fs::read_to_string(&srdf_path).map_err(|e| e.to_string())?;
    let (mrobot, mlinks) = mesh_model(&urdf, &srdf, &dirs, &dir)?;
    let mjoints: Vec<JointId> = joints
        .iter()
        .map(|&j| mrobot.require_joint(&robot.joint(j).name))
        .collect::<Result<_, _>>()
        .map_err(|e| e.to_string())?;

    let mut row = Row {
        robot: name.to_owned(),
        problems: problems.len(),
        solved: 0,
        times: Vec::new(),
        invalid: 0,
        load,
        checks_per_s: 0.0,
    };
    let mut build_us = Vec::new();
    let mut samples = 0;
    let mut failures: Vec<String> = Vec::new();
    let mut check_time = Duration::ZERO;
    let mut checks = 0usize;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for (set, index, obstacles, req) in &problems {
        let t0 = Instant::now();
        let start_map = known(&req.start);
        let state = match robot.state_from_map(start_map.iter().map(|(k, v)| (k.as_str(), *v))) {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!("{set}/{index}: start state: {e}"));
                continue;
            }
        };
        if req.group != group_name {
            failures.push(format!("{set}/{index}: group `{}`", req.group));
            continue;
        }
        let checker = match GroupChecker::new(
            &robot,
            &spheres,
            &joints,
            base,
            tip,
            &state,
            obstacles,
            None,
            &[],
            &opts,
        ) {
            Ok(c) => c,
            Err(e) => {
                failures.push(format!("{set}/{index}: checker: {e}"));
                continue;
            }
        };
        let built = t0.elapsed();
        let value = |list: &[(String, f64)], j: JointId| {
            let n = &robot.joint(j).name;
            list.iter().find(|(k, _)| k == n).map(|(_, v)| *v)
        };
        let goal_map = known(&req.goal);
        let start: Option<Vec<f64>> = joints.iter().map(|&j| value(&start_map, j)).collect();
        let goal: Option<Vec<f64>> = joints.iter().map(|&j| value(&goal_map, j)).collect();
        let (Some(start), Some(goal)) = (start, goal) else {
            failures.push(format!(
                "{set}/{index}: a group joint missing in start or goal"
            ));
            continue;
        };
        let mut popts = PlanOptions::default();
        popts.rrt.seed = *index as u64;
        popts.rrt.timeout = Duration::from_secs_f64(timeout_ms * 1e-3);
        let r = plan(&checker, &start, &Goal::Joints(goal), &popts);
        if r.status != PlanStatus::Solved {
            failures.push(format!(
                "{set}/{index}: {} ({})",
                r.status.as_str(),
                r.detail
            ));
            continue;
        }
        let c = checker.chain();
        let amax: Vec<f64> = (0..c.dof())
            .map(|i| if c.prismatic()[i] { 0.1 } else { 2.0 })
            .collect();
        if let Err(e) = try_time_parameterize(&r.path, c.velocity_limits(), &amax, 0.05) {
            failures.push(format!("{set}/{index}: timing: {e}"));
            continue;
        }
        let us = t0.elapsed().as_secs_f64() * 1e6;
        row.solved += 1;
        row.times.push(us);
        build_us.push(built.as_secs_f64() * 1e6);

        // Exact checks per second: random configurations of this scene.
        let (lo, hi) = (c.lower().to_vec(), c.upper().to_vec());
        let qs: Vec<Vec<f64>> = (0..200)
            .map(|_| {
                lo.iter()
                    .zip(&hi)
                    .map(|(l, h)| {
                        let (l, h) = (l.max(-std::f64::consts::PI), h.min(std::f64::consts::PI));
                        rng.random_range(l..=h)
                    })
                    .collect()
            })
            .collect();
        let tc = Instant::now();
        let mut free = 0;
        for q in &qs {
            free += checker.is_free(q) as usize;
        }
        check_time += tc.elapsed();
        checks += qs.len();
        std::hint::black_box(free);

        let mstate: Vec<f64> = {
            let mut s = mrobot.default_state();
            for (k, v) in &req.start {
                if let Some(j) = mrobot.joint_id(k)
                    && let Some(var) = mrobot.joint(j).variable
                {
                    s[var] = *v;
                }
            }
            s
        };
        let obs: Vec<_> = obstacles.iter().map(Obstacle::to_parry).collect();
        if let Some((q, link, oi)) = mesh_check(
            &mrobot,
            &mlinks,
            &mjoints,
            &mstate,
            &r.path,
            &obs,
            &mut samples,
        ) {
            row.invalid += 1;
            failures.push(format!(
                "{set}/{index}: path meets `{}` with `{link}` on the meshes at {q:.3?}",
                obstacles[oi].id
            ));
        }
    }
    row.checks_per_s = checks as f64 / check_time.as_secs_f64().max(1e-9);
    for f in &failures {
        println!("  {f}");
    }
    println!(
        "{name}: solved {}/{}; planner_us median {:.0}, p95 {:.0}, max {:.0} (checker build median {:.0}); {} paths invalid on the meshes ({samples} mesh samples); {:.0} exact checks/s on random states",
        row.solved,
        row.problems,
        pct(&row.times, 0.5),
        pct(&row.times, 0.95),
        pct(&row.times, 1.0),
        pct(&build_us, 0.5),
        row.invalid,
        row.checks_per_s
    );
    Ok(row)
}

/// VAMP's own figures from `evaluate_mbm.py` (total time: planning and simplification).
struct Vamp {
    problems: usize,
    solved: usize,
    median: f64,
    p95: f64,
    max: f64,
}

fn run_vamp(python: &str, resources: &Path, robot: &str, limit: usize) -> Result<Vamp, String> {
    let root = resources
        .parent()
        .ok_or("--resources has no parent folder")?
        .to_path_buf();
    let script = root.join("scripts/evaluate_mbm.py");
    if !script.is_file() {
        return Err(format!("{} not found", script.display()));
    }
    if limit != usize::MAX {
        eprintln!("mbm_bench: VAMP runs every problem (--limit applies to pickplace only)");
    }
    if !resources.join(robot).join("problems.pkl").is_file() {
        let st = std::process::Command::new(python)
            .arg(resources.join("problem_tar_to_pkl_json.py"))
            .args(["--robot", robot])
            .current_dir(&root)
            .status()
            .map_err(|e| format!("{python}: {e}"))?;
        if !st.success() {
            return Err("problem_tar_to_pkl_json.py failed".into());
        }
    }
    let out = std::process::Command::new(python)
        .arg(&script)
        .args(["--robot", robot, "--print_failures", "True"])
        .current_dir(&root)
        .output()
        .map_err(|e| format!("{python}: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!(
            "evaluate_mbm.py failed: {}",
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
        ));
    }
    println!("VAMP {robot}:\n{text}");
    // Rows of the github table: `| 50%  | planning | simplification | total | ...`.
    let stat = |label: &str| -> Option<f64> {
        text.lines()
            .find(|l| l.split('|').nth(1).map(str::trim) == Some(label))
            .and_then(|l| l.split('|').nth(4))
            .and_then(|v| v.trim().parse().ok())
    };
    let count = |prefix: &str| -> usize {
        text.lines()
            .filter_map(|l| l.trim().strip_prefix(prefix))
            .map(|l| {
                l.split(',')
                    .filter(|s| !s.trim().trim_matches(['[', ']']).is_empty())
                    .count()
            })
            .sum()
    };
    let evaluating = text.lines().filter(|l| l.starts_with("Evaluating")).count();
    let invalid = count("Invalid problems:");
    let failed = count("Failed on");
    let problems = evaluating * 100;
    Ok(Vamp {
        problems,
        solved: problems.saturating_sub(invalid + failed),
        median: stat("50%").ok_or("no 50% row")?,
        p95: stat("95%").ok_or("no 95% row")?,
        max: stat("max").ok_or("no max row")?,
    })
}
