//! Grounding evaluation: generated scenes rendered by the head camera (half with Kinect-like
//! noise), segmented; instructions from the grammar (a quarter of them deliberately
//! ambiguous); the clarifying dialogue answered by a truthful operator (yes when the robot
//! asks about the true target, otherwise no, and now and then a correction). Reports target
//! selection without and with dialogue, questions per instruction, and placing-base
//! (reference) grounding. Scenes from seed 2,000,000 on: not used to train the category
//! model.
//!
//! With `--net`, the learned listener (`lang::net`) scores instead of the hand-built
//! modules; the unique expressions are also counted apart when they use a synonym or
//! template held out of the listener's training (`grammar::HELD_OUT`).
//!
//! Every segment is also described by the speaker network (beams re-ranked by
//! comprehension) and by the templates; a description counts as resolved when the
//! comprehension in use picks that segment without a question, and as right by the truth
//! when grounding it on the scene's true objects (by the hand-built rules, which need no
//! pixels) picks the segment's object.
//!
//! Every instruction is also said in rarer words (relation phrasings such as "in back of"
//! and "on the left-hand side of", polite openings, shades; `paraphrase`), and counted as
//! read alike when it parses to the same steps, targets and places.
//!
//! With `--foreign`, every frame is lit and encoded another way (`Lighting::foreign`),
//! standing in for frames from another renderer.
//!
//! `cargo run --release --example ground_eval -- [SCENES] [--first SEED] [--net] [--net-confident S] [--foreign]`

#[path = "common/args.rs"]
mod args;

use pickplace::kinematics::Robot;
use pickplace::lang::dialogue::{Dialogue, Turn};
use pickplace::lang::features::{CategoryModel, truth_views, view_of, view_segments};
use pickplace::lang::grammar::HELD_OUT;
use pickplace::lang::grammar::{instruction, referring_expression};
use pickplace::lang::ground::{
    Comprehension, Generation, GroundOptions, best_reading, describe_with, ground,
};
use pickplace::lang::parse::parse_instruction;
use pickplace::lang::speaker::generate;
use pickplace::place::Relation;
use pickplace::world::Scene;
use pickplace::world::camera::{Intrinsics, Lighting, render_lit};
use pickplace::world::scenes::random_scene;
use pickplace::world::segment::{SegmentOptions, segment_frame};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const USAGE: &str =
    "usage: ground_eval [N] [--first VALUE] [--net-confident VALUE] [-v] [--foreign] [--net]

Grounding evaluation: generated scenes rendered by the head camera (half with
Kinect-like noise), segmented; instructions from the grammar (a quarter of them
deliberately ambiguous); the clarifying dialogue answered by a truthful operator (yes
when the robot asks about the true target, otherwise no, and now and then a correction).
Reports target selection without and with dialogue, questions per instruction, and
placing-base (reference) grounding. Scenes from seed 2,000,000 on: not used to train the
category model.";

fn main() {
    let args = args::Args::parse(
        "ground_eval",
        USAGE,
        &["--first", "--net-confident"],
        &["-v", "--foreign", "--net"],
        1,
    );
    let n: u64 = args.positional(0, "a count").unwrap_or(60);
    let first: u64 = args.parsed("--first", "a number").unwrap_or(2_000_000);
    let verbose = args.switch("-v");
    let foreign = args.switch("--foreign");
    let opts = GroundOptions {
        comprehension: if args.switch("--net") {
            Comprehension::Net
        } else {
            Comprehension::Rules
        },
        net_confident: args
            .parsed("--net-confident", "a number")
            .unwrap_or(GroundOptions::default().net_confident),
        ..GroundOptions::default()
    };
    // The truth's judge reads by the rules: the true objects carry categories, colours and
    // sizes but none of the pixels' shape features or albedo that the listener network
    // reads (with those left at zero, the network judged 38% of its own expressions wrong).
    let truth_opts = GroundOptions {
        comprehension: Comprehension::Rules,
        ..opts
    };
    let (mut held, mut held_right) = (0, 0);
    let (mut para_n, mut para_same) = (0, 0);
    let mut para_rng = ChaCha8Rng::seed_from_u64(first ^ 0x5eed);
    let robot = Robot::pr2();
    let model = CategoryModel::pr2();
    let (mut total, mut top1, mut resolved_right, mut questions, mut unseg, mut parse_fail) =
        (0, 0, 0, 0, 0, 0);
    let (mut refs, mut refs_right) = (0, 0);
    let (mut uniq, mut uniq_right, mut amb, mut amb_flagged) = (0, 0, 0, 0);
    let (mut t_ground, mut n_ground, mut t_views) = (0.0, 0, 0.0);
    let (mut own, mut own_right, mut own_truth, mut own_truth_right) =
        ([0usize; 2], [0usize; 2], [0usize; 2], [0usize; 2]);
    let (mut t_gen, mut fallbacks) = ([0.0f64; 2], 0usize);
    for k in 0..n {
        let seed = first + k;
        let scene = random_scene(seed, 0.03);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let lighting = if foreign {
            Lighting::foreign(seed)
        } else {
            Lighting::default()
        };
        let mut f = render_lit(&scene, &robot, Intrinsics::default(), &lighting).expect("render");
        if seed % 2 == 1 {
            f.add_kinect_noise(seed);
        }
        let (plane, segs) = segment_frame(&f, &SegmentOptions::default());
        let tv0 = std::time::Instant::now();
        let views = view_segments(&f, plane.as_ref(), &segs, &model);
        t_views += tv0.elapsed().as_secs_f64();
        // The listener resolves its own generated expressions (as the only match, no
        // question), and they name the right object of the scene's truth.
        let tviews = truth_views(&scene);
        for i in 0..views.len() {
            let obj =
                (0..scene.objects.len()).find(|&o| view_of(&scene.objects[o], &views) == Some(i));
            for (h, how) in [Generation::Net, Generation::Templates]
                .into_iter()
                .enumerate()
            {
                let tg = std::time::Instant::now();
                if how == Generation::Net && generate(&views, i).is_none() {
                    fallbacks += 1;
                }
                let (_, e, _) = describe_with(&views, i, how);
                t_gen[h] += tg.elapsed().as_secs_f64();
                own[h] += 1;
                if ground(&views, &e, None, &opts).is_ok_and(|g| g.best == i && !g.ambiguous) {
                    own_right[h] += 1;
                }
                if let Some(o) = obj {
                    own_truth[h] += 1;
                    if ground(&tviews, &e, None, &truth_opts)
                        .is_ok_and(|g| g.best == o && !g.ambiguous)
                    {
                        own_truth_right[h] += 1;
                    }
                }
            }
        }
        for _ in 0..3 {
            let t = rng.random_range(0..scene.objects.len());
            let Some(tv) = view_of(&scene.objects[t], &views) else {
                unseg += 1;
                total += 1;
                continue;
            };
            let ambiguous = rng.random_bool(0.25);
            let place = if rng.random_bool(0.5) {
                let r = (0..scene.objects.len())
                    .filter(|&i| i != t)
                    .nth(rng.random_range(0..scene.objects.len() - 1));
                r.map(|r| {
                    let rels = if scene.objects[r].category.is_container() {
                        &Relation::ALL[..]
                    } else {
                        &Relation::ALL[..5]
                    };
                    (rels[rng.random_range(0..rels.len())], r)
                })
            } else {
                None
            };
            let (text, unique) = instruction(&scene, t, place, ambiguous, &mut rng);
            total += 1;
            // The same instruction in rarer words (its own random stream: the figures above
            // stay as they were) must read the same.
            let para = paraphrase(&text, &mut para_rng);
            if para != text {
                para_n += 1;
                let (a, b) = (parse_instruction(&text), parse_instruction(&para));
                if a.is_ok() && same_reading(a.as_ref().unwrap(), b.as_ref().ok()) {
                    para_same += 1;
                } else if verbose {
                    println!("  paraphrase `{para}` of `{text}` reads otherwise: {b:?}");
                }
            }
            let step = match parse_instruction(&text) {
                Ok(i) => {
                    let mut s = i.steps[0].clone();
                    let (t, p) = best_reading(&views, &s, None);
                    s.target = t;
                    s.place = p;
                    s
                }
                Err(e) => {
                    parse_fail += 1;
                    println!("  parse failed: `{text}`: {e}");
                    continue;
                }
            };
            let tg = std::time::Instant::now();
            let g = ground(&views, &step.target, None, &opts);
            t_ground += tg.elapsed().as_secs_f64();
            n_ground += 1;
            if let Ok(g) = &g
                && g.best == tv
            {
                top1 += 1;
            }
            if unique {
                uniq += 1;
                let right = g.as_ref().is_ok_and(|g| g.best == tv);
                if right {
                    uniq_right += 1;
                }
                let padded = format!(" {} ", step.target.text);
                if HELD_OUT
                    .iter()
                    .any(|h| padded.contains(&format!(" {} ", h.replace('X', "").trim())))
                {
                    held += 1;
                    held_right += usize::from(right);
                }
                if !right && verbose {
                    println!(
                        "  seed {seed}: unique `{}` -> {:?}, truth {tv}",
                        step.target.text,
                        g.as_ref().map(|g| (g.best, &g.scores))
                    );
                }
            } else {
                // Described so that others fit too: a question is due, unless the truth
                // happens to single it out after all.
                let others_fit = instruction_fits_others(&scene, &step.target, t);
                if others_fit {
                    amb += 1;
                    if g.as_ref().is_ok_and(|g| g.ambiguous) {
                        amb_flagged += 1;
                    }
                }
            }
            let (mut d, mut turn) = Dialogue::start(&views, &step.target, None, opts);
            let mut steps = 0;
            let chosen = loop {
                match turn {
                    Turn::Resolved(k) => break Some(k),
                    Turn::Failed(_) => break None,
                    Turn::Ask(_) if steps > 6 => break None,
                    Turn::Ask(q) => {
                        steps += 1;
                        questions += 1;
                        let asked_right = q.contains("Do you mean") && {
                            // The robot asks about its current candidate: check it by index.
                            d.clone().reply("yes") == Turn::Resolved(tv)
                        };
                        let answer = if asked_right {
                            "yes".to_owned()
                        } else if rng.random_bool(0.3) {
                            format!("no, {}", referring_expression(&scene, t, false, &mut rng).0)
                        } else {
                            "no".to_owned()
                        };
                        turn = d.reply(&answer);
                    }
                }
            };
            if chosen == Some(tv) {
                resolved_right += 1;
            } else if verbose {
                println!(
                    "  seed {seed}: `{text}` -> {chosen:?}, truth {tv}; questions {:?} answers {:?}",
                    d.questions, d.answers
                );
            }
            if let Some((_, r)) = place
                && let Some(rv) = view_of(&scene.objects[r], &views)
                && let Some((_, rexpr)) = &step.place
            {
                refs += 1;
                let got = ground(&views, rexpr, Some(tv), &opts);
                if got.as_ref().is_ok_and(|g| g.best == rv) {
                    refs_right += 1;
                } else if verbose {
                    println!(
                        "  seed {seed}: reference of `{text}` ({}): got {:?}, truth {rv}",
                        rexpr.text,
                        got.map(|g| (g.best, g.scores))
                    );
                }
            }
        }
    }
    for (h, name) in ["speaker network", "templates"].into_iter().enumerate() {
        println!(
            "own generated expressions ({name}): {:.1}% of {} resolved to the described segment without a question, {:.1}% of {} name the right object by the scene's truth; {:.2} ms per description",
            100.0 * own_right[h] as f64 / own[h].max(1) as f64,
            own[h],
            100.0 * own_truth_right[h] as f64 / own_truth[h].max(1) as f64,
            own_truth[h],
            1e3 * t_gen[h] / own[h].max(1) as f64,
        );
    }
    println!(
        "speaker network: no beam singled the segment out (templates used) for {fallbacks} of {}",
        own[0]
    );
    println!(
        "unique expressions: {:.1}% correct of {uniq}; ambiguous expressions flagged: {:.1}% of {amb}; {:.3} ms per grounding (scoring), {:.2} ms per frame for segment features",
        100.0 * uniq_right as f64 / uniq.max(1) as f64,
        100.0 * amb_flagged as f64 / amb.max(1) as f64,
        1e3 * t_ground / n_ground.max(1) as f64,
        1e3 * t_views / n as f64
    );
    println!(
        "paraphrased instructions (rarer relation phrasings, polite openings, shades): {:.1}% of {para_n} read as the original",
        100.0 * para_same as f64 / para_n.max(1) as f64
    );
    println!(
        "unique expressions with a form held out of the listener's training: {:.1}% correct of {held}",
        100.0 * held_right as f64 / held.max(1) as f64
    );
    println!(
        "{total} instructions over {n} scenes: target selection {:.1}% with dialogue ({:.1}% top-1 without), {:.2} questions per instruction; not segmented {unseg}, not parsed {parse_fail}; placing-base grounding {:.1}% of {refs}",
        100.0 * resolved_right as f64 / total as f64,
        100.0 * top1 as f64 / total as f64,
        questions as f64 / total as f64,
        100.0 * refs_right as f64 / refs.max(1) as f64
    );
}

/// Whether an expression fits some object besides `t` by the scene's truth (colour and
/// category only: what makes a description ambiguous).
/// `text` with some of its phrases said in rarer ways (the forms
/// `lang::parse::normalize` reads): relation phrasings, polite openings, shades.
fn paraphrase(text: &str, rng: &mut ChaCha8Rng) -> String {
    let subs: [(&str, &[&str]); 9] = [
        (
            " on the left of ",
            &[" on the left-hand side of ", " at the left side of "],
        ),
        (
            " on the right of ",
            &[" on the right hand side of ", " to the right side of "],
        ),
        (
            " to the left of ",
            &[
                " on the left-hand side of ",
                " on the left side of ",
                " left to ",
            ],
        ),
        (
            " to the right of ",
            &[" on the right hand side of ", " to the right side of "],
        ),
        (
            " behind ",
            &[" in back of ", " at the back of ", " on the far side of "],
        ),
        (
            " in front of ",
            &[" on the near side of ", " at the front of "],
        ),
        (" on top of ", &[" above ", " over "]),
        (" left of ", &[" to the left side of "]),
        (" right of ", &[" on the right-hand side of "]),
    ];
    let mut s = format!(" {} ", text.to_lowercase());
    for (from, to) in subs {
        // A bare "left of" only where no "the" comes before it (not "on the left of").
        let at = s
            .match_indices(from)
            .map(|(k, _)| k)
            .find(|&k| !s[..k].ends_with(" the") && !s[..k].ends_with(" the "));
        if let Some(k) = at
            && rng.random_bool(0.7)
        {
            let to = to[rng.random_range(0..to.len())];
            s = format!("{}{}{}", &s[..k], to, &s[k + from.len()..]);
        }
    }
    for c in ["red", "green", "blue", "yellow", "purple", "pink", "orange"] {
        let w = format!(" {c} ");
        if s.contains(&w) && rng.random_bool(0.3) {
            s = s.replacen(&w, &format!(" bright {c} "), 1);
        }
    }
    if rng.random_bool(0.3) {
        s = format!(" could you{s}");
    }
    s.trim().to_owned()
}

/// Whether `b` reads as `a` does: the same steps, targets and places (their words aside).
fn same_reading(
    a: &pickplace::lang::parse::Instruction,
    b: Option<&pickplace::lang::parse::Instruction>,
) -> bool {
    use pickplace::lang::parse::Expr;
    fn bare(e: &Expr) -> Expr {
        Expr {
            text: String::new(),
            related: e.related.as_ref().map(|(r, x)| (*r, Box::new(bare(x)))),
            beside: e.beside.as_ref().map(|x| Box::new(bare(x))),
            ..e.clone()
        }
    }
    let Some(b) = b else { return false };
    a.steps.len() == b.steps.len()
        && a.steps.iter().zip(&b.steps).all(|(x, y)| {
            bare(&x.target) == bare(&y.target)
                && x.place.as_ref().map(|(r, e)| (*r, bare(e)))
                    == y.place.as_ref().map(|(r, e)| (*r, bare(e)))
                && x.beside == y.beside
        })
}

fn instruction_fits_others(scene: &Scene, e: &pickplace::lang::parse::Expr, t: usize) -> bool {
    if !e.locations.is_empty() || e.related.is_some() {
        return false;
    }
    scene.objects.iter().enumerate().any(|(k, o)| {
        k != t
            && e.color.is_none_or(|c| c == o.color)
            && (e.categories.is_empty() || e.categories.contains(&o.category))
    })
}
