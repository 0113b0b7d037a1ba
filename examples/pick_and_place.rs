//! The main job, the `pick_and_place` contract binary (`docs/cli.md`):
//! `cargo run --release --example pick_and_place -- [--scene SCENE.json] [--instruction "..."] [--answers "no;yes"] [--out DIR]`
//!
//! With no arguments: the built-in scene (three red bowls, a banana, a cup, a box) and a
//! dialogue on the terminal; press Enter at the first prompt for the demo
//! instruction (the green cup in front of the left red bowl). Several instructions may be given in sequence (one per prompt, or joined
//! with "then"). `--noise` adds Kinect-like depth noise; `--seed N` seeds everything.
//! `--rgb RGB.png --depth DEPTH.png --camera CAMERA.json` give the first look from a real
//! frame (the world to act in is still the scene).
//! DIR (default `target/pick_and_place_out`) gets `report.json` and PNG pictures per step: the
//! camera view with the chosen segment and grasp, the placement heat map, and top views.

#[path = "common/args.rs"]
mod args;

use std::io::{BufRead, IsTerminal, Write};
use std::path::PathBuf;

use pickplace::task::{Operator, Role, Scripted, StepReport, Task, TaskOptions, draw_top_view};
use pickplace::world::Scene;
use pickplace::world::image_io::load_frame;
use serde_json::json;

const DEMO: &str = include_str!("data/demo_scene.json");
const DEMO_INSTRUCTION: &str = "pick up the green cup and put it in front of the left red bowl";

const USAGE: &str = "usage: pick_and_place [--scene SCENE.json] [--instruction \"...\"] [--answers \"no;yes\"] [--out DIR]
                      [--no-pictures] [--noise] [--seed N] [--rgb RGB.png --depth DEPTH.png --camera CAMERA.json]

Perceives the table with the PR2's head camera, grounds the instruction (asking back when
an expression is ambiguous), grasps, plans, places, lets physics settle and verifies the
relation. With no arguments: the built-in scene and a dialogue on the terminal (Enter runs
the demo instruction). With --scene, give --instruction or type instructions at a
terminal: the demo instruction is never used on a scene of yours. --answers gives the
replies to the robot's questions, in order, separated by ';'. DIR (default
target/pick_and_place_out) gets report.json (steps with their outcome and failure, final
object poses) and PNG pictures unless --no-pictures. Exit status 0 when the report was
written (a step may still have failed: see its failure), 2 on bad input (the problem on
stderr).
See docs/cli.md.";

fn fail(msg: &str) -> ! {
    eprintln!("pick_and_place: {msg}");
    std::process::exit(2)
}

/// Questions on the terminal.
struct Terminal;

impl Operator for Terminal {
    fn answer(&mut self, question: &str) -> Option<String> {
        print!("robot: {question}\nyou> ");
        std::io::stdout().flush().ok()?;
        let mut line = String::new();
        std::io::stdin().lock().read_line(&mut line).ok()?;
        let a = line.trim().to_owned();
        (!a.is_empty()).then_some(a)
    }

    fn answer_about(&mut self, role: Role, question: &str) -> Option<String> {
        match role {
            Role::Target => self.answer(question),
            Role::Reference => self.answer(&format!("(where to put it) {question}")),
        }
    }
}

fn summary(r: &StepReport) -> String {
    let mut s = format!(
        "  `{}`: target {}, grasped {}{}, placed {}, relation holds {} ({:.0} ms computing, {:.0} ms planning)",
        r.instruction,
        r.target_id.as_deref().unwrap_or("-"),
        r.grasped,
        r.arm
            .as_deref()
            .map(|a| format!(" (the {a} arm)"))
            .unwrap_or_default(),
        r.placed,
        r.relation_holds,
        r.total_us / 1e3,
        r.plan_us / 1e3
    );
    if let Some(f) = &r.failure {
        s.push_str(&format!("\n    stopped at {f} ({})", f.reason));
    }
    s
}

fn main() {
    let args = args::Args::parse(
        "pick_and_place",
        USAGE,
        &[
            "--scene",
            "--instruction",
            "--answers",
            "--out",
            "--seed",
            "--rgb",
            "--depth",
            "--camera",
        ],
        &["--noise", "--no-pictures"],
        0,
    );
    let flag = |n: &str| args.value(n);
    let pictures = !args.switch("--no-pictures");
    let out = PathBuf::from(flag("--out").unwrap_or_else(|| "target/pick_and_place_out".into()));
    let scene_text = match flag("--scene") {
        Some(p) => {
            std::fs::read_to_string(&p).unwrap_or_else(|e| fail(&format!("cannot read {p}: {e}")))
        }
        None => DEMO.to_owned(),
    };
    let scene = Scene::from_json(&scene_text).unwrap_or_else(|e| fail(&e.to_string()));
    let opts = TaskOptions {
        noise: args.switch("--noise"),
        seed: args.parsed("--seed", "a non-negative integer").unwrap_or(0),
        ..TaskOptions::default()
    };
    let mut task = Task::new(scene, opts).unwrap_or_else(|e| fail(&e.to_string()));
    let frame_files = [flag("--rgb"), flag("--depth"), flag("--camera")];
    if frame_files.iter().any(Option::is_some) && !frame_files.iter().all(Option::is_some) {
        args.fail("a real first frame needs all three of --rgb, --depth and --camera");
    }
    if let [Some(r), Some(d), Some(c)] = frame_files {
        let read =
            |p: &str| std::fs::read(p).unwrap_or_else(|e| fail(&format!("cannot read {p}: {e}")));
        let cam = String::from_utf8_lossy(&read(&c)).into_owned();
        task.first_frame =
            Some(load_frame(&read(&r), &read(&d), &cam).unwrap_or_else(|e| fail(&e.to_string())));
    }
    std::fs::create_dir_all(&out)
        .unwrap_or_else(|e| fail(&format!("cannot create {}: {e}", out.display())));
    let write = |name: &str, bytes: &[u8]| {
        std::fs::write(out.join(name), bytes)
            .unwrap_or_else(|e| fail(&format!("cannot write {name}: {e}")))
    };
    if pictures {
        write(
            "top_before.png",
            &draw_top_view(&task.scene, None).unwrap_or_else(|e| fail(&e.to_string())),
        );
    }
    let mut steps: Vec<StepReport> = Vec::new();
    // The demo instruction belongs to the built-in scene: on a scene of the user's it is
    // never substituted for an instruction that was not given.
    let demo = flag("--scene").is_none();
    let interactive = flag("--instruction").is_none() && std::io::stdin().is_terminal();
    let mut scripted = Scripted::from_list(&flag("--answers").unwrap_or_default());
    let mut instructions: Vec<String> = flag("--instruction").into_iter().collect();
    if instructions.is_empty() && !interactive {
        if !demo {
            args.fail(
                "give --instruction \"...\" (or run at a terminal to type one): \
                 the demo instruction is only for the built-in scene",
            );
        }
        instructions.push(DEMO_INSTRUCTION.to_owned());
    }
    let mut k = 0;
    loop {
        let instruction = if interactive {
            print!(
                "instruction{}> ",
                if k == 0 && demo {
                    format!(" (Enter for \"{DEMO_INSTRUCTION}\")")
                } else {
                    " (Enter to finish)".into()
                }
            );
            std::io::stdout().flush().ok();
            let mut line = String::new();
            if std::io::stdin().lock().read_line(&mut line).unwrap_or(0) == 0 {
                break;
            }
            let l = line.trim().to_owned();
            if l.is_empty() {
                if k == 0 && demo {
                    DEMO_INSTRUCTION.to_owned()
                } else {
                    break;
                }
            } else if l == "quit" || l == "exit" {
                break;
            } else {
                l
            }
        } else {
            match instructions.get(k) {
                Some(i) => i.clone(),
                None => break,
            }
        };
        eprintln!("[{}] {instruction}", k + 1);
        let tidy = Task::is_tidy_request(&instruction);
        let reports = if tidy {
            task.run_tidy_up(&instruction)
        } else if interactive {
            task.run(&instruction, &mut Terminal)
        } else {
            task.run(&instruction, &mut scripted)
        };
        for r in reports {
            println!("{}", summary(&r));
            let n = steps.len() + 1;
            for (name, png) in task.pictures.drain(..) {
                if pictures {
                    write(&format!("step{n}_{name}.png"), &png);
                }
            }
            steps.push(r);
        }
        k += 1;
    }
    if pictures {
        write(
            "top_after.png",
            &draw_top_view(&task.scene, None).unwrap_or_else(|e| fail(&e.to_string())),
        );
    }
    let final_objects: Vec<_> = task
        .final_objects()
        .into_iter()
        .map(|(id, xyz, q)| json!({"id": id, "xyz": xyz, "quat_xyzw": q}))
        .collect();
    let report = json!({"steps": steps, "final_objects": final_objects});
    write(
        "report.json",
        serde_json::to_string_pretty(&report)
            .expect("serialises")
            .as_bytes(),
    );
    println!("wrote {}", out.display());
}
