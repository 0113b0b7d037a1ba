//! Placement evaluation (the placement issue's protocol): generated scenes, every relation,
//! small and large held objects (boxes up to 24 cm). Each answer is checked independently
//! of the library's own test: the held object is moved to the answered pose in a copy of the
//! scene, which must then validate (on the table, supported, no overlaps), and the relation
//! must hold by the contract's text under both readings of "extent" (the object's own and
//! its footprint's world box). A refusal counts as right only when a brute-force search
//! (1 cm grid, four yaws) finds no valid pose either.
//!
//! `cargo run --release --example place_eval -- [SCENES] [--first SEED] [--net] [--physics]`
//!
//! `--net` takes the relation network's maps in place of the geometric prior; `--physics`
//! also executes each valid answer in the physics world (released 5 mm up, settled) and
//! counts the answers whose relation still holds with the object standing.

#[path = "common/args.rs"]
mod args;

use std::time::Instant;

use pickplace::place::net::NetOrPrior;
use pickplace::place::{
    GeometricPrior, PlaceOptions, PlaceScene, PlacementSource, Relation, place,
};
use pickplace::world::physics::{Physics, PhysicsOptions, natural_tilt, settle_scene, tilt_of};
use pickplace::world::scenes::{as_large_held_box, random_scene};
use pickplace::world::{Category, Scene, SceneObject, Support};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The contract's relation, for one reading of the extents (`world` = footprint box).
fn holds_one(rel: Relation, r: &SceneObject, p: &SceneObject, world: bool) -> bool {
    let ext = |o: &SceneObject| {
        if world {
            let (s, c) = o.yaw.sin_cos();
            [
                c.abs() * o.size[0] + s.abs() * o.size[1],
                s.abs() * o.size[0] + c.abs() * o.size[1],
            ]
        } else {
            [o.size[0], o.size[1]]
        }
    };
    let (sr, sp) = (ext(r), ext(p));
    let (cr, cp) = (r.xyz, p.xyz);
    match rel {
        Relation::Left => {
            cp[1] > cr[1] + (sr[1] + sp[1]) / 2.0 && (cp[0] - cr[0]).abs() < sr[0].max(sp[0])
        }
        Relation::Right => {
            cp[1] < cr[1] - (sr[1] + sp[1]) / 2.0 && (cp[0] - cr[0]).abs() < sr[0].max(sp[0])
        }
        Relation::Behind => {
            cp[0] > cr[0] + (sr[0] + sp[0]) / 2.0 && (cp[1] - cr[1]).abs() < sr[1].max(sp[1])
        }
        Relation::InFront => {
            cp[0] < cr[0] - (sr[0] + sp[0]) / 2.0 && (cp[1] - cr[1]).abs() < sr[1].max(sp[1])
        }
        Relation::OnTop => {
            (p.bottom() - r.top()).abs() < 0.01 && r.footprint_contains(cp[0], cp[1], 0.0)
        }
        Relation::Inside => r.footprint_contains(cp[0], cp[1], r.wall()) && p.bottom() < r.top(),
    }
}

/// Whether `p` (the held object at its new pose) is a valid answer in `scene`.
fn valid(scene: &Scene, held: usize, rel: Relation, reference: usize, p: &SceneObject) -> bool {
    let mut s = scene.clone();
    s.objects[held] = p.clone();
    // Objects that rested on or in the held one would fall: the generated scenes have none.
    if s.validate().is_err() {
        return false;
    }
    let support_ok = match (rel, s.support(held)) {
        (Relation::OnTop, Ok(Support::OnTop(k))) => k == reference,
        (Relation::Inside, Ok(Support::Inside(k))) => k == reference,
        (Relation::OnTop | Relation::Inside, _) => false,
        (_, Ok(Support::Table)) => true,
        _ => false,
    };
    let r = &s.objects[reference];
    support_ok && holds_one(rel, r, p, false) && holds_one(rel, r, p, true)
}

/// Whether the answer holds up in the world: the held object released 5 mm above its pose,
/// physics brings everything to rest, and then the relation still holds (both readings of
/// the extents) and the held object stands as it would alone (a ball has no up).
fn survives_physics(
    scene: &Scene,
    held: usize,
    rel: Relation,
    reference: usize,
    p: &SceneObject,
) -> bool {
    let opts = PhysicsOptions::default();
    // The world at rest first (a generated scene's objects stand as boxes say, not
    // always as their shapes rest), without the held object.
    let mut s = scene.clone();
    s.objects.remove(held);
    if settle_scene(&mut s, &opts).is_err() {
        return false;
    }
    let mut released = p.clone();
    released.xyz[2] += 0.005;
    s.objects.insert(held, released);
    let Ok(mut world) = Physics::new(&s, &opts) else {
        return false;
    };
    world.settle();
    world.apply(&mut s);
    // The held object at rest (another object may rock on its own).
    let rest_speed = world.speed(held);
    let o = &s.objects[held];
    let tilt = tilt_of(&world.pose(held));
    let upright = o.category == Category::Ball
        || tilt < 15f64.to_radians()
        || tilt - natural_tilt(o.category, o.size, &opts) < 15f64.to_radians();
    let r = &s.objects[reference];
    let holds = holds_one(rel, r, o, false) && holds_one(rel, r, o, true);
    let at_rest = rest_speed < 5.0 * opts.rest_speed;
    at_rest && upright && holds
}

fn z_for(scene: &Scene, rel: Relation, reference: usize, h: f64) -> f64 {
    let r = &scene.objects[reference];
    match rel {
        Relation::OnTop => r.top() + h / 2.0,
        Relation::Inside => r.bottom() + r.wall().min(0.01) + h / 2.0,
        _ => scene.table.top() + h / 2.0,
    }
}

fn feasible(scene: &Scene, held: usize, rel: Relation, reference: usize) -> bool {
    let t = &scene.table;
    let h = &scene.objects[held];
    let z = z_for(scene, rel, reference, h.size[2]);
    let (x0, x1) = (t.xyz[0] - t.size[0] / 2.0, t.xyz[0] + t.size[0] / 2.0);
    let (y0, y1) = (t.xyz[1] - t.size[1] / 2.0, t.xyz[1] + t.size[1] / 2.0);
    for k in 0..4 {
        let yaw = h.yaw + k as f64 * std::f64::consts::FRAC_PI_4;
        let mut x = x0;
        while x <= x1 {
            let mut y = y0;
            while y <= y1 {
                let p = SceneObject {
                    xyz: [x, y, z],
                    yaw,
                    ..h.clone()
                };
                if valid(scene, held, rel, reference, &p) {
                    return true;
                }
                y += 0.01;
            }
            x += 0.01;
        }
    }
    false
}

const USAGE: &str = "usage: place_eval [N] [--first VALUE] [--physics] [--net]

Placement evaluation (the placement issue's protocol): generated scenes, every relation,
small and large held objects (boxes up to 24 cm). Each answer is checked independently
of the library's own test: the held object is moved to the answered pose in a copy of
the scene, which must then validate (on the table, supported, no overlaps), and the
relation must hold by the contract's text under both readings of \"extent\" (the
object's own and its footprint's world box). A refusal counts as right only when a
brute-force search (1 cm grid, four yaws) finds no valid pose either.";

fn main() {
    let args = args::Args::parse(
        "place_eval",
        USAGE,
        &["--first"],
        &["--physics", "--net"],
        1,
    );
    let n: u64 = args.positional(0, "a count").unwrap_or(40);
    let first: u64 = args.parsed("--first", "a number").unwrap_or(70_000);
    let (mut requests, mut right, mut answered, mut refused, mut wrong_refusals, mut bad_poses) =
        (0, 0, 0, 0, 0, 0);
    let (mut large, mut large_right) = (0, 0);
    let mut t_total = 0.0;
    // `--physics`: each valid answer is also executed in the physics world.
    let physics = args.switch("--physics");
    let (mut settled_requests, mut settled_ok) = (0usize, 0usize);
    // `--net`: the relation network's maps in place of the geometric prior.
    let source: Box<dyn PlacementSource> = if args.switch("--net") {
        Box::new(NetOrPrior::pr2())
    } else {
        Box::new(GeometricPrior::default())
    };
    for k in 0..n {
        let mut scene = random_scene(first + k, 0.03);
        let mut rng = ChaCha8Rng::seed_from_u64(first + k);
        let held = rng.random_range(0..scene.objects.len());
        let is_large = rng.random_bool(0.4);
        if is_large {
            // A large box in place of the held object (it is in the hand, so its old place
            // does not matter).
            as_large_held_box(&mut scene.objects[held], &mut rng);
        }
        for rel in Relation::ALL {
            let refs: Vec<usize> = (0..scene.objects.len())
                .filter(|&i| {
                    i != held
                        && (rel != Relation::Inside || scene.objects[i].category.is_container())
                })
                .collect();
            if refs.is_empty() {
                continue;
            }
            let reference = refs[rng.random_range(0..refs.len())];
            // The held object is in the hand: plan on a scene without it.
            let ps = PlaceScene::from_scene(&scene);
            let t = Instant::now();
            let r = place(
                &ps,
                held,
                rel,
                reference,
                source.as_ref(),
                &PlaceOptions::default(),
            )
            .expect("valid request");
            t_total += t.elapsed().as_secs_f64();
            requests += 1;
            if is_large {
                large += 1;
            }
            let ok = match r.placements.first() {
                Some(p) => {
                    answered += 1;
                    let o = SceneObject {
                        xyz: [p.body.centre.x, p.body.centre.y, p.body.centre.z],
                        yaw: p.body.yaw,
                        ..scene.objects[held].clone()
                    };
                    let v = valid(&scene, held, rel, reference, &o);
                    if v && physics {
                        settled_requests += 1;
                        if survives_physics(&scene, held, rel, reference, &o) {
                            settled_ok += 1;
                        } else {
                            println!(
                                "  seed {} {} {} -> {}: the relation or the stance lost when physics settled",
                                first + k,
                                scene.objects[held].id,
                                rel.name(),
                                scene.objects[reference].id
                            );
                        }
                    }
                    if !v {
                        bad_poses += 1;
                        println!(
                            "  seed {} {} {} -> {}: invalid pose {:?}",
                            first + k,
                            scene.objects[held].id,
                            rel.name(),
                            scene.objects[reference].id,
                            o.xyz
                        );
                    }
                    v
                }
                None => {
                    refused += 1;
                    let f = feasible(&scene, held, rel, reference);
                    if f {
                        wrong_refusals += 1;
                        println!(
                            "  seed {} {} {} -> {}: refused ({:?}) but feasible",
                            first + k,
                            scene.objects[held].id,
                            rel.name(),
                            scene.objects[reference].id,
                            r.status
                        );
                    }
                    !f
                }
            };
            if ok {
                right += 1;
                if is_large {
                    large_right += 1;
                }
            }
        }
    }
    println!(
        "{requests} requests ({large} with large boxes): right {:.1}% (large {:.1}%); answered {answered}, invalid poses {bad_poses}; refused {refused}, of them feasible {wrong_refusals}; {:.2} ms per placement",
        100.0 * right as f64 / requests as f64,
        100.0 * large_right as f64 / large.max(1) as f64,
        1e3 * t_total / requests as f64
    );
    if physics {
        println!(
            "after physics settles: {:.1}% of {settled_requests} valid answers still hold and stand",
            100.0 * settled_ok as f64 / settled_requests.max(1) as f64
        );
    }
}
