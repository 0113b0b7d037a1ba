//! Placement-pose optimisation with Clarabel: from a mode of the placement distribution,
//! the position that stays closest to it while keeping the held object's full footprint
//! on the table, in the relation's region, supported, and separated from every other
//! object by a half-plane (the best separating axis at the mode), with a clearance slack
//! that the objective rewards.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus};
use nalgebra::Vector2;

use super::relation::Body;
use super::{PlaceScene, Relation};

/// One solve's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solve {
    /// The held object's centre (x, y).
    pub xy: Vector2<f64>,
    /// Clearance slack reached (m).
    pub clearance: f64,
    /// Clarabel's status.
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Linear constraints `a . (x, y, t, u) <= b`: `t` the clearance from other objects, `u`
/// the margin inside the relation's region (both rewarded).
struct Lp {
    rows: Vec<([f64; 4], f64)>,
}

impl Lp {
    fn le(&mut self, a: [f64; 3], b: f64) {
        self.rows.push(([a[0], a[1], a[2], 0.0], b));
    }

    /// A relation constraint, tightened by the margin `u`.
    fn le_rel(&mut self, a: [f64; 2], b: f64) {
        self.rows.push(([a[0], a[1], 0.0, 1.0], b));
    }
}

/// Margin inside a side relation's region that the objective rewards, at most (m): the
/// perceived centres and extents are good to about a centimetre (round objects' centres
/// fall short along the line of sight by up to 1.5 cm). 1.5, 2.5 and 3.5 cm gave 79, 81
/// and 79% overall on `evaluate 100 --first 6000000`, and 1.5 and 2.5 cm the same 70% on
/// `--first 7000000`.
pub const MAX_RELATION_MARGIN: f64 = 0.025;

/// Minimum margin kept on every strict inequality (m).
pub const MARGIN: f64 = 0.004;

/// How far from a bowl's centre a placement inside it may be (m), before the margin's
/// reward centres it.
pub const BOWL_CENTRING: f64 = 0.01;

/// Solves for the held object `held` (its yaw and height fixed; its x, y free) near `mode`.
/// `held_obj` is the held object as the scene has it, for how its box was grown beyond
/// what was seen and how narrow it may be ([`super::PlaceObject::aligned`]).
#[allow(clippy::too_many_arguments)]
pub fn solve(
    scene: &PlaceScene,
    held: &Body,
    held_obj: &super::PlaceObject,
    rel: Relation,
    reference: usize,
    others: &[usize],
    mode: Vector2<f64>,
    max_clearance: f64,
) -> Option<Solve> {
    let mut lp = Lp { rows: Vec::new() };
    // Clearance slack: 0 <= t <= max.
    lp.le([0.0, 0.0, -1.0], 0.0);
    lp.le([0.0, 0.0, 1.0], max_clearance);
    // Relation margin: 0 <= u <= max.
    lp.rows.push(([0.0, 0.0, 0.0, -1.0], 0.0));
    lp.rows.push(([0.0, 0.0, 0.0, 1.0], MAX_RELATION_MARGIN));
    // On the table: the held footprint's world box inside the table top.
    let a = held.aabb_size() / 2.0;
    let (lo, hi) = (scene.table_min, scene.table_max);
    lp.le([-1.0, 0.0, 0.0], -(lo.x + a.x + MARGIN));
    lp.le([1.0, 0.0, 0.0], hi.x - a.x - MARGIN);
    lp.le([0.0, -1.0, 0.0], -(lo.y + a.y + MARGIN));
    lp.le([0.0, 1.0, 0.0], hi.y - a.y - MARGIN);
    let r = &scene.objects[reference].body;
    let cr = r.centre.xy();
    let sep = |b: &Body| {
        let s = b.aabb_size();
        Vector2::new(s.x.max(b.size.x), s.y.max(b.size.y))
    };
    let align = |b: &Body| {
        let s = b.aabb_size();
        Vector2::new(s.x.min(b.size.x), s.y.min(b.size.y))
    };
    match rel {
        Relation::Left | Relation::Right | Relation::Behind | Relation::InFront => {
            let dir = rel.direction().expect("side relation");
            // A round reference as perceived (grown) has no visible yaw, but the contract
            // reads its extent by its box at its true yaw: up to the diagonal of the square
            // around its disc. Separated by that, the relation holds at any yaw (a block
            // left of a cup came to rest 7 mm short of the cup's box at its true yaw; on
            // 11,000,000 +1 episode, none lost on 12M, 10M, 9M, 7M, 6M, the default set or
            // the noise set). A scene file's true yaw (nothing grown) is read as given.
            let sr = {
                let o = &scene.objects[reference];
                let s = sep(r);
                if o.grown > 0.0 && o.category.is_some_and(|c| c.is_round()) {
                    let d = (r.size.x.min(r.size.y) - o.grown).max(0.0);
                    let w = std::f64::consts::SQRT_2 * d + o.grown;
                    Vector2::new(s.x.max(w), s.y.max(w))
                } else {
                    s
                }
            };
            let sp = sep(held);
            // Aligned as seen, no wider than the narrowest side: grown boxes, or boxes wider
            // than the object, would loosen it.
            let (ar, ap) = (
                align(&scene.objects[reference].aligned(r)),
                align(&held_obj.aligned(held)),
            );
            if dir.x == 0.0 {
                // Along y beyond R, aligned in x.
                let need = (sr.y + sp.y) / 2.0 + MARGIN;
                lp.le_rel([0.0, -dir.y], -(dir.y * cr.y + need));
                let w = ar.x.max(ap.x) - MARGIN;
                lp.le_rel([1.0, 0.0], cr.x + w);
                lp.le_rel([-1.0, 0.0], -(cr.x - w));
            } else {
                let need = (sr.x + sp.x) / 2.0 + MARGIN;
                lp.le_rel([-dir.x, 0.0], -(dir.x * cr.x + need));
                let w = ar.y.max(ap.y) - MARGIN;
                lp.le_rel([0.0, 1.0], cr.y + w);
                lp.le_rel([0.0, -1.0], -(cr.y - w));
            }
        }
        Relation::OnTop | Relation::Inside => {
            // In R's frame: the centre (on top) or the whole footprint (inside) within R's
            // (inner) footprint.
            let (s, c) = r.yaw.sin_cos();
            let wall = if rel == Relation::Inside {
                scene.objects[reference].wall
            } else {
                0.0
            };
            for (axis, half) in [
                (Vector2::new(c, s), r.size.x / 2.0),
                (Vector2::new(-s, c), r.size.y / 2.0),
            ] {
                let reach = if rel == Relation::Inside {
                    let inner = half - wall - held.support(&axis) - MARGIN;
                    // A bowl's inside is a hemisphere with no flat floor: only at its
                    // centre does an object come to rest upright, so it goes there (the
                    // margin's reward centres it within this).
                    if scene.objects[reference].category == Some(crate::world::Category::Bowl) {
                        inner.min(BOWL_CENTRING)
                    } else {
                        inner
                    }
                } else {
                    // Keep the centre well inside so the object stands.
                    (half - MARGIN).min(half * 0.6)
                };
                if reach < 0.0 {
                    return None;
                }
                let o = axis.dot(&cr);
                if rel == Relation::Inside {
                    // Centred in the container as far as the margin goes.
                    lp.le_rel([axis.x, axis.y], o + reach);
                    lp.le_rel([-axis.x, -axis.y], -(o - reach));
                } else {
                    lp.le([axis.x, axis.y, 0.0], o + reach);
                    lp.le([-axis.x, -axis.y, 0.0], -(o - reach));
                }
            }
        }
    }
    // Separation from every other object, along its best axis at the mode.
    for &k in others {
        let b = &scene.objects[k].body;
        let axes = |y: f64| {
            let (s, c) = y.sin_cos();
            [Vector2::new(c, s), Vector2::new(-s, c)]
        };
        let cb = b.centre.xy();
        let mut best: Option<(f64, Vector2<f64>)> = None;
        for n in axes(b.yaw).into_iter().chain(axes(held.yaw)) {
            for n in [n, -n] {
                let need = b.support(&n) + held.support(&n) + MARGIN;
                let slack = n.dot(&(mode - cb)) - need;
                if best.is_none_or(|(s, _)| slack > s) {
                    best = Some((slack, n));
                }
            }
        }
        let (_, n) = best.expect("four axes");
        let need = b.support(&n) + held.support(&n) + MARGIN;
        // n . (p - cb) >= need + t
        lp.le([-n.x, -n.y, 1.0], -(n.dot(&cb) + need));
    }
    // Objective: ||p - mode||^2 - w t - w_u u.
    let w_t = 4.0 * max_clearance.max(1e-3);
    // Strong enough to move a centimetre and a half inwards from a mode up to 15 cm away.
    let w_u = 0.5;
    let p = CscMatrix::new(
        4,
        4,
        vec![0, 1, 2, 3, 4],
        vec![0, 1, 2, 3],
        vec![2.0, 2.0, 1e-6, 1e-6],
    );
    let q = vec![-2.0 * mode.x, -2.0 * mode.y, -w_t, -w_u];
    let m = lp.rows.len();
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for j in 0..4 {
        for (i, (a, _)) in lp.rows.iter().enumerate() {
            if a[j] != 0.0 {
                rowval.push(i);
                nzval.push(a[j]);
            }
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(m, 4, colptr, rowval, nzval);
    let b: Vec<f64> = lp.rows.iter().map(|r| r.1).collect();
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let cones = [NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    let sol = &solver.solution;
    Some(Solve {
        xy: Vector2::new(sol.x[0], sol.x[1]),
        clearance: sol.x[2],
        status: sol.status,
        iterations: sol.iterations,
    })
}
