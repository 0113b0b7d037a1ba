//! Grasp evaluation (the grasping issue's protocol): one object of every category at a time
//! on the table, seen by the head camera with Kinect-like noise, segmented, grasps sampled
//! from the cloud; the top grasp and the top five judged against the object's true mesh
//! (collision-free, antipodal within the friction cone); time per object for candidates and
//! ranking, and separately with reachability.
//!
//! Plates are scored apart: the contract's plate is a flat disc wider than the gripper
//! opens, which no parallel grasp from above holds, so the right answer is no grasp with
//! the reason `Flat`. The totals are over the other nine categories.
//!
//! With `--public DIR` it measures objects the project did not make instead: the meshes
//! of pybullet_data's `random_urdfs` under DIR (`--objects A-B`, inclusive; fetch them
//! with `public_objects.sh`) and its mug (`--mug`), and with `--contract` the contract's
//! categories' true meshes, each scaled to a largest extent of 7 to 13 cm (the contract's
//! objects keep their size), rested on its most stable face at a seeded place and yaw,
//! rendered by ray casting the true mesh from the head camera with Kinect-like noise
//! along the rays (examples/common/public.rs, not the project's renderer), and sampled
//! with estimated normals and without normals. Each grasp is judged on the true solid
//! with a 25-degree friction cone, no wider than 0.088 m, and clear of the table.
//!
//! `cargo run --release --example grasp_eval -- [PER_CATEGORY] [--first SEED] [--reachable] [--clean] [--only CATEGORY]`
//! `cargo run --release --example grasp_eval -- [PER_OBJECT] --public DIR [--objects A-B] [--mug] [--contract] [--first SEED] [--verbose]`

#[path = "common/args.rs"]
mod args;
#[path = "common/public.rs"]
mod public;

use std::time::Instant;

use pickplace::collision::RobotSpheres;
use pickplace::grasp::{
    GraspOptions, GripperModel, HeuristicScorer, NoGraspReason, Reachability, ReachabilityOptions,
    check_on_shape, sample_grasps,
};
use pickplace::kinematics::Robot;
use pickplace::world::Category;
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::models::object_mesh;
use pickplace::world::scenes::single_object_scene;
use pickplace::world::segment::{SegmentOptions, labelled_cloud, segment_frame};

const USAGE: &str = "usage: grasp_eval [N] [--first VALUE] [--only VALUE] [--reachable] [--clean]
       grasp_eval [N] --public DIR [--objects A-B] [--mug] [--contract] [--first VALUE] [--verbose] [--oracle]

Grasp evaluation (the grasping issue's protocol): one object of every category at a time
on the table, seen by the head camera with Kinect-like noise, segmented, grasps sampled
from the cloud; the top grasp and the top five judged against the object's true mesh
(collision-free, antipodal within the friction cone); time per object for candidates and
ranking, and separately with reachability.

--public DIR: public meshes (DIR/pybullet_data/random_urdfs/NNN, --objects A-B; the mug
with --mug; the contract's categories' meshes with --contract), N placements each,
rendered by ray casting with depth noise, with estimated normals and without; judged on
the true mesh. --oracle also counts the objects for which a brute-force search over
top-down hands finds a grasp the judge accepts, and the top grasp's figure over those.";

fn main() {
    let args = args::Args::parse(
        "grasp_eval",
        USAGE,
        &["--first", "--only", "--public", "--objects"],
        &[
            "--reachable",
            "--clean",
            "--mug",
            "--contract",
            "--verbose",
            "--oracle",
        ],
        1,
    );
    if args.value("--public").is_some() || args.switch("--contract") {
        public_eval(&args);
        return;
    }
    let flag = |n: &str| args.value(n);
    let per: u64 = args.positional(0, "a count").unwrap_or(10);
    let first: u64 = args.parsed("--first", "a number").unwrap_or(50_000);
    let reachable = args.switch("--reachable");
    let noise = !args.switch("--clean");
    let robot = Robot::pr2();
    let spheres = RobotSpheres::pr2(&robot).expect("PR2 spheres");
    let gripper = GripperModel::pr2();
    let opts = GraspOptions::default();
    let friction = opts.friction_deg.to_radians();
    let (mut n, mut top1, mut top5_ok, mut top5_n, mut none) = (0, 0, 0, 0, 0);
    let (mut t_grasp, mut t_reach, mut n_reach, mut n_timed) = (0.0, 0.0, 0, 0);
    let (mut plates, mut plates_refused) = (0, 0);
    println!("category  objects  top1_ok  top5_ok  empty");
    let only = flag("--only");
    for c in Category::ALL {
        if only.as_deref().is_some_and(|n| n != c.name()) {
            continue;
        }
        let (mut cn, mut c1, mut c5, mut c5n, mut cnone) = (0, 0, 0, 0, 0);
        for k in 0..per {
            let seed = first + k * 17 + c as u64 * 1000;
            let scene = single_object_scene(c, seed);
            let mut f = render(&scene, &robot, Intrinsics::default()).expect("render");
            if noise {
                f.add_kinect_noise(seed);
            }
            let (_, segs) = segment_frame(&f, &SegmentOptions::default());
            let o = &scene.objects[0];
            let Some(seg) = segs
                .iter()
                .find(|s| o.footprint_contains(s.centroid.x, s.centroid.y, 0.0))
            else {
                println!("  {} seed {seed}: not segmented", c.name());
                cn += 1;
                cnone += 1;
                continue;
            };
            let cloud = labelled_cloud(&f, &segs);
            let t = Instant::now();
            let mut r = sample_grasps(&cloud, seg.label, &gripper, &opts, &HeuristicScorer)
                .expect("valid input");
            // Plates are refused before any search: timing them would flatter the figure.
            if c != Category::Plate {
                t_grasp += t.elapsed().as_secs_f64();
                n_timed += 1;
            }
            if c == Category::Plate {
                plates += 1;
                if r.grasps.is_empty() && r.reason == Some(NoGraspReason::Flat) {
                    plates_refused += 1;
                } else {
                    println!(
                        "  plate seed {seed}: not refused as flat ({} grasps, {:?})",
                        r.grasps.len(),
                        r.reason
                    );
                }
                continue;
            }
            if reachable {
                let state = robot
                    .state_from_map(scene.state.iter().map(|(k, v)| (k.as_str(), *v)))
                    .expect("state");
                let t = Instant::now();
                let reach = Reachability::new(
                    &robot,
                    &spheres,
                    &state,
                    &cloud,
                    seg.label,
                    &ReachabilityOptions::default(),
                )
                .expect("reachability");
                reach.filter(&mut r.grasps);
                t_reach += t.elapsed().as_secs_f64();
                n_reach += r.grasps.iter().filter(|g| g.reachable).count().min(1);
            }
            cn += 1;
            let mesh = object_mesh(o.category, o.size);
            let judge = |g: &pickplace::grasp::Grasp| {
                check_on_shape(&gripper, &g.pose, g.opening, &mesh, &o.pose(), friction)
            };
            if r.grasps.is_empty() {
                cnone += 1;
                println!(
                    "  {} seed {seed}: no grasp ({:?}, {:?})",
                    c.name(),
                    r.reason,
                    r.stats
                );
                continue;
            }
            let j1 = judge(&r.grasps[0]);
            if std::env::var("GDEBUG").is_ok() {
                println!("    stats {:?}", r.stats);
                for g in r.grasps.iter().take(3) {
                    let x = g.pose.rotation * nalgebra::Vector3::x();
                    let y = g.pose.rotation * nalgebra::Vector3::y();
                    let inv = o.pose().inverse();
                    let rel = (inv * g.pose).translation.vector;
                    let x = inv.rotation * x;
                    let y = inv.rotation * y;
                    let j = judge(g);
                    let parts: Vec<bool> = gripper
                        .boxes(g.opening)
                        .iter()
                        .map(|b| {
                            use pickplace::collision::convert as cv;
                            let pose = g.pose
                                * nalgebra::Isometry3::translation(
                                    b.centre.x, b.centre.y, b.centre.z,
                                );
                            let shape = cv::trimesh_to_parry(&mesh).expect("mesh");
                            parry3d::query::intersection_test(
                                &cv::pose_to_parry(&pose),
                                cv::cuboid_to_parry(&b.half).as_ref(),
                                &cv::pose_to_parry(&o.pose()),
                                shape.as_ref(),
                            )
                            .map(|r| r.intersecting)
                            .unwrap_or(true)
                        })
                        .collect();
                    println!("      parts palm/left/right collide: {parts:?}");
                    println!("    size {:.3?}", o.size);
                    println!(
                        "    grasp rel {:.3?} x {:.2?} y {:.2?} w {:.3} open {:.3} f {:?} -> {:?}",
                        rel.as_slice(),
                        x.as_slice(),
                        y.as_slice(),
                        g.width,
                        g.opening,
                        g.features,
                        j
                    );
                }
            }
            if j1.ok {
                c1 += 1;
            } else {
                println!(
                    "  {} seed {seed}: top grasp fails: collides {} contacts {} angle {:.1} deg width {:.3}",
                    c.name(),
                    j1.collides,
                    j1.contacts,
                    j1.angle.to_degrees(),
                    j1.width
                );
            }
            for g in r.grasps.iter().take(5) {
                c5n += 1;
                if judge(g).ok {
                    c5 += 1;
                }
            }
        }
        if c == Category::Plate {
            println!(
                "{:<9} {:>7}  refused as flat: {plates_refused} of {plates}",
                c.name(),
                plates
            );
            continue;
        }
        println!(
            "{:<9} {:>7}  {:>6.1}%  {:>6.1}%  {:>5}",
            c.name(),
            cn,
            100.0 * c1 as f64 / cn.max(1) as f64,
            100.0 * c5 as f64 / c5n.max(1) as f64,
            cnone
        );
        n += cn;
        top1 += c1;
        top5_ok += c5;
        top5_n += c5n;
        none += cnone;
    }
    println!(
        "all       {n:>7}  {:>6.1}%  {:>6.1}%  {none:>5}   (noise: {noise})",
        100.0 * top1 as f64 / n as f64,
        100.0 * top5_ok as f64 / top5_n.max(1) as f64
    );
    println!(
        "candidates and ranking: {:.2} ms per object",
        1e3 * t_grasp / n_timed.max(1) as f64
    );
    if reachable {
        println!(
            "reachability: {:.2} ms per object more; objects with a reachable grasp: {:.1}%",
            1e3 * t_reach / n_timed.max(1) as f64,
            100.0 * n_reach as f64 / n as f64
        );
    }
}

/// One object of the public protocol: its name, group and true mesh in the world.
struct Item {
    name: String,
    group: &'static str,
    placed: public::Placed,
}

/// Figures of one cloud source over one group.
#[derive(Default, Clone)]
struct Tally {
    n: usize,
    top1: usize,
    top5_ok: usize,
    top5_n: usize,
    empty: usize,
    secs: f64,
    times: Vec<f64>,
}

impl Tally {
    fn line(&self, what: &str) -> String {
        let mut t = self.times.clone();
        t.sort_by(f64::total_cmp);
        let median = t.get(t.len() / 2).copied().unwrap_or(0.0);
        format!(
            "{what:<28} {:>7}  {:>6.1}%  {:>6.1}%  {:>5}  {:>7.2}  {:>7.2}",
            self.n,
            100.0 * self.top1 as f64 / self.n.max(1) as f64,
            100.0 * self.top5_ok as f64 / self.top5_n.max(1) as f64,
            self.empty,
            1e3 * self.secs / self.n.max(1) as f64,
            1e3 * median
        )
    }
}

/// The `--public` protocol (see the file's documentation).
fn public_eval(args: &args::Args) {
    use pickplace::world::scenes::single_object_scene;
    let per: u64 = args.positional(0, "a count").unwrap_or(1);
    let first: u64 = args.parsed("--first", "a number").unwrap_or(370_000);
    let verbose = args.switch("--verbose");
    let (a, b) = match args.value("--objects") {
        Some(r) => {
            let (a, b) = r.split_once('-').unwrap_or((r.as_str(), r.as_str()));
            match (a.parse::<u32>(), b.parse::<u32>()) {
                (Ok(a), Ok(b)) if a <= b && b < 500 => (a, b),
                _ => {
                    eprintln!(
                        "grasp_eval: --objects needs A-B within 0-499 (500-999 are held out)"
                    );
                    std::process::exit(2);
                }
            }
        }
        None => (0, 249),
    };
    let robot = Robot::pr2();
    let cam = public::head_camera(&robot);
    let intr = Intrinsics::default();
    let gripper = GripperModel::pr2();
    let opts = GraspOptions {
        viewpoint: Some(nalgebra::Point3::from(cam.translation.vector)),
        ..GraspOptions::default()
    };
    let friction = 25f64.to_radians();
    // The meshes, in a fixed order.
    let mut meshes: Vec<(String, &'static str, pickplace::collision::TriMesh)> = Vec::new();
    if let Some(dir) = args.value("--public") {
        let root = std::path::Path::new(&dir).join("pybullet_data");
        for k in a..=b {
            let name = format!("{k:03}");
            let urdf = root
                .join("random_urdfs")
                .join(&name)
                .join(format!("{name}.urdf"));
            match public::load_urdf_mesh(&urdf) {
                Ok(m) => meshes.push((name, "random_urdfs", m)),
                Err(e) => println!("  {name}: not loaded: {e}"),
            }
        }
        if args.switch("--mug") {
            match public::load_urdf_mesh(&root.join("objects").join("mug.urdf")) {
                Ok(m) => meshes.push(("mug".into(), "mug", m)),
                Err(e) => println!("  mug: not loaded: {e}"),
            }
        }
    }
    let mut items: Vec<Item> = Vec::new();
    for rep in 0..per {
        for (k, (name, group, m)) in meshes.iter().enumerate() {
            let seed = first + rep * 100_003 + k as u64 * 17;
            match public::place_on_table(m, seed, [0.07, 0.13]) {
                Some(placed) => items.push(Item {
                    name: format!("{name}#{rep}"),
                    group,
                    placed,
                }),
                None => println!("  {name}: no stable face or no solid"),
            }
        }
        if args.switch("--contract") {
            for c in Category::ALL {
                if c == Category::Plate {
                    continue;
                }
                let seed = first + rep * 100_003 + 5000 + c as u64 * 17;
                let o = &single_object_scene(c, seed).objects[0];
                let m = object_mesh(o.category, o.size);
                let pose = o.pose();
                let mesh = pickplace::collision::TriMesh {
                    vertices: m.vertices.iter().map(|v| pose * v).collect(),
                    triangles: m.triangles,
                };
                let Some(solid) = public::judge_solid(&mesh) else {
                    continue;
                };
                let extent = o.size.iter().copied().fold(0.0, f64::max);
                items.push(Item {
                    name: format!("{}#{rep}", c.name()),
                    group: "contract",
                    placed: public::Placed {
                        mesh,
                        solid,
                        extent,
                    },
                });
            }
        }
    }
    let sources = ["ray-cast+noise, normals", "ray-cast+noise, no normals"];
    let groups = ["random_urdfs", "mug", "contract"];
    let mut tally = vec![vec![Tally::default(); groups.len()]; sources.len()];
    let mut why_count: std::collections::BTreeMap<(usize, &str), usize> = Default::default();
    let oracle = args.switch("--oracle");
    // Per source: objects a brute-force top-down search can grasp, and of those, how many
    // the top grasp held.
    let mut feasible = [0usize; 2];
    let mut feasible_top1 = [0usize; 2];
    for (i, it) in items.iter().enumerate() {
        let can = oracle && public::top_down_graspable(&gripper, &it.placed, friction);
        let seed = first + i as u64;
        let frame = public::raycast_frame(
            &it.placed.mesh,
            intr,
            &cam,
            Some(public::DepthNoise { seed }),
        );
        let gi = groups.iter().position(|g| *g == it.group).unwrap_or(0);
        for (si, src) in sources.iter().enumerate() {
            feasible[si] += usize::from(can);
            let cloud = public::cloud_of(&frame, si == 0);
            let t = &mut tally[si][gi];
            t.n += 1;
            let start = Instant::now();
            let r = sample_grasps(&cloud, 1, &gripper, &opts, &HeuristicScorer);
            let dt = start.elapsed().as_secs_f64();
            t.secs += dt;
            t.times.push(dt);
            let r = match r {
                Ok(r) => r,
                Err(e) => {
                    t.empty += 1;
                    println!("  {} [{src}]: error {e}", it.name);
                    continue;
                }
            };
            if r.grasps.is_empty() {
                t.empty += 1;
                *why_count.entry((si, "empty")).or_default() += 1;
                if verbose {
                    println!(
                        "  {} [{src}] extent {:.3} narrowest {:.3} height {:.3}: no grasp ({:?}) {:?}",
                        it.name,
                        it.placed.extent,
                        public::narrowest(&it.placed.mesh),
                        public::aabb(&it.placed.mesh.vertices).1.z - public::TABLE_Z,
                        r.reason,
                        r.stats
                    );
                }
                continue;
            }
            let judge = |g: &pickplace::grasp::Grasp| {
                public::judge(&gripper, &g.pose, g.opening, &it.placed.solid, friction)
            };
            let (j1, why) = judge(&r.grasps[0]);
            if can {
                feasible_top1[si] += usize::from(j1.ok);
            }
            if j1.ok {
                t.top1 += 1;
            } else {
                *why_count.entry((si, why.unwrap_or("?"))).or_default() += 1;
                if verbose {
                    println!(
                        "  {} [{src}] extent {:.3}: top grasp fails: {} (angle {:.1} deg, width {:.3})",
                        it.name,
                        it.placed.extent,
                        why.unwrap_or("?"),
                        j1.angle.to_degrees(),
                        j1.width
                    );
                }
            }
            for g in r.grasps.iter().take(5) {
                t.top5_n += 1;
                if judge(g).0.ok {
                    t.top5_ok += 1;
                }
            }
        }
    }
    println!(
        "{:<28} {:>7}  {:>7}  {:>7}  {:>5}  {:>7}  {:>7}",
        "source / group", "objects", "top1", "top5", "empty", "mean_ms", "med_ms"
    );
    for (si, src) in sources.iter().enumerate() {
        let mut all = Tally::default();
        for (gi, g) in groups.iter().enumerate() {
            let t = &tally[si][gi];
            if t.n == 0 {
                continue;
            }
            println!("{}", t.line(&format!("  {g}")));
            all.n += t.n;
            all.top1 += t.top1;
            all.top5_ok += t.top5_ok;
            all.top5_n += t.top5_n;
            all.empty += t.empty;
            all.secs += t.secs;
            all.times.extend(&t.times);
        }
        println!("{}", all.line(src));
        let whys: Vec<String> = why_count
            .iter()
            .filter(|((s, _), _)| *s == si)
            .map(|((_, w), n)| format!("{w}: {n}"))
            .collect();
        println!("  top-1 failures: {}", whys.join(", "));
    }
    if oracle {
        for (si, src) in sources.iter().enumerate() {
            println!(
                "{src}: a top-down grasp exists (brute force) for {} of {} objects; the top grasp held on {} of those ({:.1}%)",
                feasible[si],
                items.len(),
                feasible_top1[si],
                100.0 * feasible_top1[si] as f64 / feasible[si].max(1) as f64
            );
        }
    }
    let range = if args.value("--public").is_some() {
        format!("random_urdfs {a:03}-{b:03}, ")
    } else {
        String::new()
    };
    println!(
        "grasp_us: candidates and ranking (sample_grasps), per object; friction cone 25 deg; {range}first seed {first}"
    );
}
