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
//! `cargo run --release --example grasp_eval -- [PER_CATEGORY] [--first SEED] [--reachable] [--clean] [--only CATEGORY]`

#[path = "common/args.rs"]
mod args;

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

Grasp evaluation (the grasping issue's protocol): one object of every category at a time
on the table, seen by the head camera with Kinect-like noise, segmented, grasps sampled
from the cloud; the top grasp and the top five judged against the object's true mesh
(collision-free, antipodal within the friction cone); time per object for candidates and
ranking, and separately with reachability.";

fn main() {
    let args = args::Args::parse(
        "grasp_eval",
        USAGE,
        &["--first", "--only"],
        &["--reachable", "--clean"],
        1,
    );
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
