//! The main job's evaluation (the paper's robot-table experiment, in simulation): N seeded
//! episodes in parallel. Each: a scene within the right arm's reach, an instruction from the
//! grammar (pick a random object, place it in a random relation to another whose region a
//! top-down hand can reach without moving the base; a quarter of
//! the descriptions deliberately ambiguous), a truthful simulated operator who answers the
//! robot's questions by the scene's truth (and sometimes corrects it), and the whole
//! pipeline executed. Scenes from seed 3,000,000 on (not used for any tuning or training).
//!
//! Reports target selection, grasping, placing-base grounding, placing success, questions
//! per instruction, overall pick-and-place and computation per action, as a table on
//! stdout and as `evaluation.md` and `evaluation.json` in `--out DIR` (default `target/evaluation`).
//!
//! `cargo run --release --example evaluate -- [N] [--first SEED] [--noise] [--out DIR] [-v]
//! [--dump DIR] [--net]`: `-v` names each failing episode, `--dump` writes its scene and
//! instruction, `--net` takes placement maps from the relation network
//! (`TaskOptions::relation_net`).
//!
//! `-- N --tidy [--first SEED]`: the paper's tidy-up experiment instead: N scenes of two
//! boxes and four objects (`world::scenes::tidy_scene`, seeds from 8,000,000), the request
//! "put the coloured objects in the left box and the rest in the right one", asked again
//! (at most three rounds) until everything is put away; reports the actions (grasp
//! attempts and placements) per scene and how many objects ended in the right box.

#[path = "common/args.rs"]
mod args;

use std::collections::BTreeMap;

use pickplace::kinematics::{IkOptions, IkSolver, Robot};
use pickplace::lang::features::truth_views;
use pickplace::lang::grammar::{instruction, referring_expression};
use pickplace::lang::ground::{GroundOptions, ground};
use pickplace::lang::parse::{parse_expression, parse_instruction};
use pickplace::place::{Body, Relation, relation_holds};
use pickplace::task::{Operator, Role, Task, TaskOptions};
use pickplace::world::Scene;
use pickplace::world::scenes::reachable_scene;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde_json::json;

/// Answers as a person who knows which object is meant.
struct Truthful {
    scene: Scene,
    /// The object meant by the pick phrase and by the place phrase.
    target: usize,
    reference: usize,
    rng: ChaCha8Rng,
}

impl Operator for Truthful {
    fn answer(&mut self, question: &str) -> Option<String> {
        self.answer_about(Role::Target, question)
    }

    fn answer_about(&mut self, role: Role, question: &str) -> Option<String> {
        let meant = match role {
            Role::Target => self.target,
            Role::Reference => self.reference,
        };
        let views = truth_views(&self.scene);
        if let Some(rest) = question.strip_prefix("Do you mean to put it ") {
            // Which object the placement is relative to: read the offer as a command.
            let offer = format!("put it {}", rest.trim_end_matches('?'));
            let yes = parse_instruction(&offer).ok().and_then(|i| {
                // The reading that moves "it" itself.
                let s = i.steps.first()?;
                let (_, e) = std::iter::once((&s.target, &s.place))
                    .chain(s.alternatives.iter().map(|(t, p)| (t, p)))
                    .find(|(t, _)| t.pronoun && t.related.is_none())?
                    .1
                    .clone()?;
                let g = ground(&views, &e, Some(self.target), &GroundOptions::default()).ok()?;
                Some(g.best == self.reference)
            });
            return Some(if yes == Some(true) { "yes" } else { "no" }.into());
        }
        let desc = question
            .trim_start_matches("Do you mean ")
            .trim_end_matches('?')
            .to_owned();
        let Ok(e) = parse_expression(&desc) else {
            return Some("no".into());
        };
        let yes =
            ground(&views, &e, None, &GroundOptions::default()).is_ok_and(|g| g.best == meant);
        Some(if yes {
            "yes".into()
        } else if self.rng.random_bool(0.3) {
            format!(
                "no, {}",
                referring_expression(&self.scene, meant, false, &mut self.rng).0
            )
        } else {
            "no".into()
        })
    }
}

/// Room to spare that a request must leave (m): perception sees sizes to about a
/// centimetre, and a request feasible only to the millimetre is not one a person makes.
const SLACK: f64 = 0.02;

#[derive(Default, Clone)]
struct Tally {
    episodes: usize,
    target_ok: usize,
    grasped: usize,
    reference_ok: usize,
    placed_ok: usize,
    overall: usize,
    questions: usize,
    total_us: f64,
    /// Each instruction's computation (us), for the median and the 95th percentile.
    per_instruction_us: Vec<f64>,
    /// Of total_us: perceiving, grasp candidates, reaching a grasp, placing.
    stage_us: [f64; 4],
    actions: usize,
    /// Failed steps by stage, then reason.
    failures: BTreeMap<String, BTreeMap<String, usize>>,
    /// Scenes where no reference had a feasible relation (not counted as episodes).
    infeasible: usize,
}

impl Tally {
    fn infeasible() -> Tally {
        Tally {
            infeasible: 1,
            ..Tally::default()
        }
    }
}

const USAGE: &str = "usage: evaluate [N] [--first VALUE] [--out VALUE] [--dump VALUE] [--noise] [--tidy] [--net] [-v]

The main job's evaluation (the paper's robot-table experiment, in simulation): N seeded
episodes in parallel. Each: a scene within the right arm's reach, an instruction from
the grammar (pick a random object, place it in a random relation to another whose region
a top-down hand can reach without moving the base; a quarter of the descriptions
deliberately ambiguous), a truthful simulated operator who answers the robot's questions
by the scene's truth (and sometimes corrects it), and the whole pipeline executed.
Scenes from seed 3,000,000 on (not used for any tuning or training). The table goes to
stdout and, as evaluation.md and evaluation.json, to --out DIR (default target/evaluation).";

fn main() {
    let args = args::Args::parse(
        "evaluate",
        USAGE,
        &["--first", "--out", "--dump"],
        &["--noise", "--tidy", "--net", "-v"],
        1,
    );
    let flag = |n: &str| args.value(n);
    let n: u64 = args.positional(0, "a count").unwrap_or(40);
    let first: u64 = args.parsed("--first", "a number").unwrap_or(3_000_000);
    let noise = args.switch("--noise");
    let out = std::path::PathBuf::from(flag("--out").unwrap_or_else(|| "target/evaluation".into()));
    if args.switch("--tidy") {
        tidy(
            n,
            args.parsed("--first", "a number").unwrap_or(8_000_000),
            noise,
        );
        return;
    }
    let robot = Robot::pr2();
    let tallies: Vec<Tally> = (0..n)
        .into_par_iter()
        .map(|k| {
            let seed = first + k;
            let scene = reachable_scene(seed, 0.04);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let m = scene.objects.len();
            let t = rng.random_range(0..m);
            let mut others: Vec<usize> = (0..m).filter(|&i| i != t).collect();
            others.shuffle(&mut rng);
            let rels_of = |r: usize| -> &'static [Relation] {
                if scene.objects[r].category.is_container() {
                    &[
                        Relation::Inside,
                        Relation::Inside,
                        Relation::Left,
                        Relation::Right,
                        Relation::InFront,
                        Relation::Behind,
                    ]
                } else {
                    &Relation::ALL[..4]
                }
            };
            // Relations whose region lies within the arm's reach, as an experimenter would
            // ask on the real robot: a top-down hand at the region's centre, at some yaw,
            // has an IK solution (the PR2 stands still; it cannot drive closer).
            let state = robot
                .state_from_map(scene.state.iter().map(|(k, v)| (k.as_str(), *v)))
                .expect("scene state");
            let ik = IkSolver::for_group(
                &robot,
                "right_arm_and_torso",
                "base_footprint",
                "r_gripper_tool_frame",
                &state,
            )
            .expect("PR2 group");
            let top_down = |x: f64, y: f64, z: f64| {
                (0..4).any(|k| {
                    let yaw = std::f64::consts::FRAC_PI_2 * k as f64;
                    let pose = nalgebra::Isometry3::from_parts(
                        nalgebra::Translation3::new(x, y, z),
                        nalgebra::UnitQuaternion::from_axis_angle(
                            &nalgebra::Vector3::z_axis(),
                            yaw,
                        ) * nalgebra::UnitQuaternion::from_axis_angle(
                            &nalgebra::Vector3::y_axis(),
                            std::f64::consts::FRAC_PI_2,
                        ),
                    );
                    let o = IkOptions {
                        timeout: std::time::Duration::from_millis(2),
                        ..IkOptions::default()
                    };
                    ik.solve(&pose, &o).is_ok()
                })
            };
            // Whether there is clear room for the request, judged from the true scene by
            // brute force (not by our placer), as an experimenter at the real table would
            // ask: some pose of the held object on a 1 cm grid, at yaw 0 or 90 degrees,
            // satisfies the contract's relation with room to spare (the reference taken
            // `SLACK` larger), clears every other object and the table's edge by `SLACK`,
            // and a top-down hand above it has an IK solution at some yaw.
            let body = |o: &pickplace::world::SceneObject| Body {
                centre: nalgebra::Vector3::from(o.xyz),
                size: nalgebra::Vector3::from(o.size),
                yaw: o.yaw,
            };
            let reachable = |r: usize, rel: Relation| {
                let ro = &scene.objects[r];
                let h = &scene.objects[t];
                let rb = body(ro);
                let tb = &scene.table;
                let table_top = tb.top();
                if rel == Relation::Inside {
                    // The held object must fit within the inner walls.
                    let inner = ro.size[0].min(ro.size[1]) - 0.03;
                    if h.size[0].hypot(h.size[1]) > inner + 0.02 || h.size[0].max(h.size[1]) > inner
                    {
                        return false;
                    }
                }
                if rel == Relation::OnTop
                    && !ro
                        .category
                        .holds_on_top(ro.size[0].min(ro.size[1]), h.size[0].min(h.size[1]))
                {
                    return false;
                }
                let base_z = match rel {
                    Relation::OnTop => rb.top(),
                    Relation::Inside => rb.bottom() + 0.01,
                    _ => table_top,
                };
                let mut ik_tries = 0;
                for ix in 0..90 {
                    let x = tb.xyz[0] - tb.size[0] / 2.0 + 0.005 + 0.01 * ix as f64;
                    for iy in 0..140 {
                        let y = tb.xyz[1] - tb.size[1] / 2.0 + 0.005 + 0.01 * iy as f64;
                        if !(0.45..0.85).contains(&x) || !(-0.6..0.4).contains(&y) {
                            continue;
                        }
                        for yaw in [0.0, std::f64::consts::FRAC_PI_2] {
                            let p = Body {
                                centre: nalgebra::Vector3::new(x, y, base_z + h.size[2] / 2.0),
                                size: nalgebra::Vector3::from(h.size),
                                yaw,
                            };
                            let wall = 0.015;
                            // Clear room: the relation holds with the reference 2 cm
                            // larger, 2 cm from the table's edge and from other objects.
                            let grown = Body {
                                size: rb.size + nalgebra::Vector3::new(SLACK, SLACK, 0.0),
                                ..rb
                            };
                            let inside = matches!(rel, Relation::Inside | Relation::OnTop);
                            if !relation_holds(rel, if inside { &rb } else { &grown }, &p, wall) {
                                continue;
                            }
                            let on_table = p.corners().iter().all(|c| {
                                (c.x - tb.xyz[0]).abs() < tb.size[0] / 2.0 - SLACK
                                    && (c.y - tb.xyz[1]).abs() < tb.size[1] / 2.0 - SLACK
                            });
                            if !on_table {
                                continue;
                            }
                            let clear = scene.objects.iter().enumerate().all(|(k, o)| {
                                k == t
                                    || (k == r && matches!(rel, Relation::OnTop | Relation::Inside))
                                    || !p.overlaps(&body(o), SLACK)
                            });
                            if !clear {
                                continue;
                            }
                            if ik_tries >= 40 {
                                return false;
                            }
                            ik_tries += 1;
                            if top_down(x, y, p.top() + 0.03) {
                                return true;
                            }
                        }
                    }
                }
                false
            };
            // The first reference (in a seeded random order) with a feasible relation.
            let Some((r, ok)) = others.iter().find_map(|&r| {
                let ok: Vec<Relation> = rels_of(r)
                    .iter()
                    .copied()
                    .filter(|&rel| reachable(r, rel))
                    .collect();
                (!ok.is_empty()).then_some((r, ok))
            }) else {
                return Tally::infeasible();
            };
            let rel = ok[rng.random_range(0..ok.len())];
            let (text, _) = instruction(&scene, t, Some((rel, r)), rng.random_bool(0.25), &mut rng);
            let mut task = Task::new(
                scene.clone(),
                TaskOptions {
                    noise,
                    seed,
                    relation_net: std::env::args().any(|a| a == "--net"),
                    ..TaskOptions::default()
                },
            )
            .expect("valid scene");
            let mut op = Truthful {
                scene: scene.clone(),
                target: t,
                reference: r,
                rng: ChaCha8Rng::seed_from_u64(seed ^ 0x5eed),
            };
            let reports = task.run(&text, &mut op);
            let mut tally = Tally {
                episodes: 1,
                ..Tally::default()
            };
            if let Some(rep) = reports.first() {
                let tid = &scene.objects[t].id;
                let rid = &scene.objects[r].id;
                let target_ok = rep.target_id.as_ref() == Some(tid);
                let reference_ok = rep.reference_id.as_ref() == Some(rid);
                tally.target_ok += target_ok as usize;
                tally.grasped += (target_ok && rep.grasped) as usize;
                tally.reference_ok += reference_ok as usize;
                tally.placed_ok += (rep.grasped && rep.relation_holds) as usize;
                tally.overall +=
                    (target_ok && reference_ok && rep.grasped && rep.relation_holds) as usize;
                tally.questions += rep.questions.len();
                tally.total_us += rep.total_us;
                tally.per_instruction_us.push(rep.total_us);
                for (k, v) in [rep.perceive_us, rep.grasp_us, rep.reach_us, rep.place_us]
                    .into_iter()
                    .enumerate()
                {
                    tally.stage_us[k] += v;
                }
                tally.actions += rep.actions.max(1);
                let failed = !(target_ok && reference_ok && rep.grasped && rep.relation_holds);
                if let (true, Some(dir)) = (failed, flag("--dump")) {
                    // The failing episode's scene and instruction, to rerun with
                    // `pick_and_place --scene DIR/SEED.json --instruction ...`.
                    let _ = std::fs::create_dir_all(&dir);
                    let _ = std::fs::write(
                        format!("{dir}/{seed}.json"),
                        serde_json::to_string_pretty(&scene).unwrap_or_default(),
                    );
                    let _ = std::fs::write(format!("{dir}/{seed}.txt"), &text);
                }
                if let Some(f) = &rep.failure {
                    *tally
                        .failures
                        .entry(f.stage.to_string())
                        .or_default()
                        .entry(f.reason.to_string())
                        .or_default() += 1;
                    if args_verbose() {
                        eprintln!(
                            "seed {seed}: [{}] `{text}` (reference {}; asked {:?}): {f}",
                            scene.objects[t].id, scene.objects[r].id, rep.questions
                        );
                    }
                } else if args_verbose() && !(target_ok && reference_ok && rep.relation_holds) {
                    eprintln!(
                        "seed {seed}: [{}] `{text}` (reference {}; asked {:?}): no failure reported, but target {:?} reference {:?} relation holds {}",
                        scene.objects[t].id,
                        scene.objects[r].id,
                        rep.questions,
                        rep.target_id,
                        rep.reference_id,
                        rep.relation_holds
                    );
                }
            }
            tally
        })
        .collect();
    let mut s = Tally::default();
    for t in &tallies {
        s.episodes += t.episodes;
        s.infeasible += t.infeasible;
        s.target_ok += t.target_ok;
        s.grasped += t.grasped;
        s.reference_ok += t.reference_ok;
        s.placed_ok += t.placed_ok;
        s.overall += t.overall;
        s.questions += t.questions;
        s.total_us += t.total_us;
        s.per_instruction_us.extend(&t.per_instruction_us);
        for k in 0..4 {
            s.stage_us[k] += t.stage_us[k];
        }
        s.actions += t.actions;
        for (stage, reasons) in &t.failures {
            let into = s.failures.entry(stage.clone()).or_default();
            for (reason, n) in reasons {
                *into.entry(reason.clone()).or_default() += n;
            }
        }
    }
    let pct = |a: usize, b: usize| 100.0 * a as f64 / b.max(1) as f64;
    // The mean is the figure; the median and the 95th percentile show how much of
    // it the slow instructions make (a failed step tries every placement with both arms).
    s.per_instruction_us.sort_by(f64::total_cmp);
    let quantile_ms = |q: f64| {
        let v = &s.per_instruction_us;
        if v.is_empty() {
            f64::NAN
        } else {
            v[((v.len() - 1) as f64 * q).round() as usize] / 1e3
        }
    };
    let (median_ms, p95_ms) = (quantile_ms(0.5), quantile_ms(0.95));
    let rows = [
        (
            "Target object selection",
            pct(s.target_ok, s.episodes),
            78.3,
        ),
        (
            "Target grasping (of correct targets)",
            pct(s.grasped, s.target_ok),
            74.4,
        ),
        (
            "Placing-base grounding",
            pct(s.reference_ok, s.episodes),
            85.7,
        ),
        (
            "Placing success (of grasped)",
            pct(s.placed_ok, s.grasped.max(1)),
            83.3,
        ),
        ("Overall pick-and-place", pct(s.overall, s.episodes), 63.0),
    ];
    let mut md = format!(
        "# Evaluation: {} episodes from seed {first}{}\n\n| Measure | pickplace | paper (real PR2) |\n|---|---|---|\n",
        s.episodes,
        if noise { ", Kinect-like noise" } else { "" }
    );
    for (name, v, paper) in rows {
        md.push_str(&format!("| {name} | {v:.1}% | {paper:.1}% |\n"));
    }
    md.push_str(&format!(
        "| Questions per instruction | {:.2} | |\n| Computation per instruction (ms, rendering excluded) | {:.0} | ~20000 |\n\nMedian {:.0} ms, 95th percentile {:.0} ms. Of which (ms per instruction): perceiving {:.0}, grasp candidates {:.0}, reaching a grasp {:.0}, placing {:.0}, grounding and the rest {:.0}\n\nFailures by stage and reason: {:?}\n\nScenes skipped because no reference had a feasible relation (by the brute-force check from the true scene): {}\n\nReproduce: `cargo run --release --example evaluate -- {n} --first {first}{}`\n",
        s.questions as f64 / s.episodes as f64,
        s.total_us / 1e3 / s.episodes as f64,
        median_ms,
        p95_ms,
        s.stage_us[0] / 1e3 / s.episodes as f64,
        s.stage_us[1] / 1e3 / s.episodes as f64,
        s.stage_us[2] / 1e3 / s.episodes as f64,
        s.stage_us[3] / 1e3 / s.episodes as f64,
        (s.total_us - s.stage_us.iter().sum::<f64>()) / 1e3 / s.episodes as f64,
        s.failures,
        s.infeasible,
        if noise { " --noise" } else { "" }
    ));
    println!("{md}");
    std::fs::create_dir_all(&out).expect("create the output folder");
    std::fs::write(out.join("evaluation.md"), &md).expect("write evaluation.md");
    let j = json!({
        "episodes": s.episodes, "infeasible_scenes_skipped": s.infeasible, "first_seed": first, "noise": noise,
        "target_selection": pct(s.target_ok, s.episodes) / 100.0,
        "grasping": pct(s.grasped, s.target_ok) / 100.0,
        "placing_base_grounding": pct(s.reference_ok, s.episodes) / 100.0,
        "placing_success": pct(s.placed_ok, s.grasped.max(1)) / 100.0,
        "overall": pct(s.overall, s.episodes) / 100.0,
        "questions_per_instruction": s.questions as f64 / s.episodes as f64,
        "computation_ms_per_instruction": s.total_us / 1e3 / s.episodes as f64,
        "computation_ms_median": median_ms,
        "computation_ms_p95": p95_ms,
        "stage_ms_per_instruction": {
            "perceiving": s.stage_us[0] / 1e3 / s.episodes as f64,
            "grasp_candidates": s.stage_us[1] / 1e3 / s.episodes as f64,
            "reaching_a_grasp": s.stage_us[2] / 1e3 / s.episodes as f64,
            "placing": s.stage_us[3] / 1e3 / s.episodes as f64,
        },
        "failures": s.failures,
    });
    std::fs::write(
        out.join("evaluation.json"),
        serde_json::to_string_pretty(&j).expect("serialises"),
    )
    .expect("write evaluation.json");
}

fn args_verbose() -> bool {
    std::env::args().any(|a| a == "-v")
}

/// The tidy-up experiment (see the module docs).
fn tidy(n: u64, first: u64, noise: bool) {
    use pickplace::world::{Color, Support};
    let request = "put the coloured objects in the left box and the rest in the right one";
    let results: Vec<(usize, usize, usize, f64)> = (0..n)
        .into_par_iter()
        .map(|k| {
            let seed = first + k;
            let scene = pickplace::world::scenes::tidy_scene(seed, 0.04);
            let mut task = Task::new(
                scene.clone(),
                TaskOptions {
                    noise,
                    seed,
                    relation_net: std::env::args().any(|a| a == "--net"),
                    ..TaskOptions::default()
                },
            )
            .expect("valid scene");
            let (mut actions, mut us) = (0, 0.0);
            for _ in 0..3 {
                let reports = task.run_tidy_up(request);
                if args_verbose() {
                    for r in &reports {
                        if let Some(why) = &r.failure {
                            eprintln!("tidy seed {seed}: {why}");
                        }
                    }
                }
                let acted: usize = reports.iter().map(|r| r.actions).sum();
                actions += acted;
                us += reports.iter().map(|r| r.total_us).sum::<f64>();
                if acted == 0 {
                    break;
                }
            }
            let (left, right) = pickplace::world::scenes::tidy_boxes(&scene).expect("two boxes");
            let boxes = [left, right];
            let (mut right_place, mut items) = (0, 0);
            for i in 0..scene.objects.len() {
                if boxes.contains(&i) {
                    continue;
                }
                items += 1;
                let coloured = !matches!(
                    scene.objects[i].color,
                    Color::White | Color::Black | Color::Brown
                );
                let want = if coloured { left } else { right };
                if task.scene.support(i) == Ok(Support::Inside(want)) {
                    right_place += 1;
                }
            }
            if args_verbose() && right_place < items {
                eprintln!("tidy seed {seed}: {right_place} of {items} put away, {actions} actions");
            }
            (actions, right_place, items, us)
        })
        .collect();
    let scenes = results.len().max(1) as f64;
    let actions: usize = results.iter().map(|r| r.0).sum();
    let right: usize = results.iter().map(|r| r.1).sum();
    let items: usize = results.iter().map(|r| r.2).sum();
    let done = results.iter().filter(|r| r.1 == r.2).count();
    let per_action = results.iter().map(|r| r.3).sum::<f64>() / actions.max(1) as f64;
    println!("# Tidy-up: {n} scenes of two boxes and four objects from seed {first}\n");
    println!("| Measure | pickplace | paper (real PR2) |");
    println!("|---|---|---|");
    println!(
        "| Actions per scene (grasp attempts and placements) | {:.2} | 14.4 |",
        actions as f64 / scenes
    );
    println!(
        "| Objects in the right box | {:.1}% of {items} | |",
        100.0 * right as f64 / items.max(1) as f64
    );
    println!(
        "| Scenes finished | {:.1}% | |",
        100.0 * done as f64 / scenes
    );
    println!(
        "| Computation per action (ms) | {:.0} | |",
        per_action / 1e3
    );
    println!("\nReproduce: `cargo run --release --example evaluate -- {n} --tidy --first {first}`");
}
