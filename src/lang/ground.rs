//! Comprehension and generation of referring expressions over segment views, in the
//! modular manner of MAttNet (Yu et al. 2018): a subject module (colour and category), a
//! location module (the location words, relative to the other candidates) and a
//! relationship module (relations to nearby objects), their scores multiplied. Candidates
//! within `margin` (the seed's m1 = 0.1) of the best are possible targets; the question
//! asked about one of them uses the generated expression that the comprehension scores as
//! the least ambiguous (generation re-ranked by comprehension).

use thiserror::Error;

use super::features::SegmentView;
use super::parse::{Expr, Location, Size};
use crate::place::Relation;
use crate::world::{Category, Color};

/// Errors of [`ground`].
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GroundError {
    /// The scene has no segments.
    #[error("no objects were found on the table")]
    NoObjects,
    /// "it" or "that" with nothing held or mentioned before.
    #[error("`it` refers to nothing: no object was picked or named before")]
    NoReferent,
    /// Nothing matches the expression.
    #[error("nothing here matches `{expr}` (best score {best:.2})")]
    NotFound {
        /// The expression.
        expr: String,
        /// The best score.
        best: f64,
    },
}

/// Which comprehension scores the candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Comprehension {
    /// The hand-built modular scores of this module (products of soft matches, in [0, 1]).
    #[default]
    Rules,
    /// The learned listener ([`super::net::Listener`], cosine scores in [-1, 1]);
    /// expressions with a pronoun fall back to the rules, which know what "it" is.
    Net,
}

/// Options. Defaults in brackets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundOptions {
    /// The comprehension [`Comprehension::Rules`].
    pub comprehension: Comprehension,
    /// [`Comprehension::Net`]: below this best score nothing matches [0.0].
    pub net_min_score: f64,
    /// [`Comprehension::Net`]: below this best score the match is confirmed [0.5].
    pub net_confident: f64,
    /// Candidates within this of the best score are possible targets [0.1].
    pub margin: f64,
    /// Below this best score nothing matches [0.02].
    pub min_score: f64,
    /// Below this best score the match is confirmed with a question [0.5].
    pub confident: f64,
}

impl Default for GroundOptions {
    fn default() -> Self {
        GroundOptions {
            comprehension: Comprehension::Rules,
            net_min_score: 0.0,
            net_confident: 0.5,
            margin: 0.1,
            min_score: 0.02,
            confident: 0.5,
        }
    }
}

/// The outcome of [`ground`].
#[derive(Debug, Clone, PartialEq)]
pub struct Grounding {
    /// Index (into the views) of the best candidate.
    pub best: usize,
    /// Score of every view.
    pub scores: Vec<f64>,
    /// Possible targets (within the margin of the best), best first.
    pub candidates: Vec<usize>,
    /// More than one possible target.
    pub ambiguous: bool,
}

/// How acceptable the word for category `said` is for an object of category `is`: people
/// call mugs cups and cubes boxes now and then.
fn word_fit(said: Category, is: Category) -> f64 {
    use Category::*;
    if said == is {
        return 1.0;
    }
    match (said, is) {
        (Cup, Mug) | (Mug, Cup) => 0.35,
        (Can, Cup) | (Cup, Can) | (Can, Bottle) | (Bottle, Can) => 0.15,
        (Box, Block) | (Block, Box) | (Bowl, Plate) | (Plate, Bowl) | (Bowl, Cup) => 0.15,
        _ => 0.02,
    }
}

fn subject(v: &SegmentView, e: &Expr) -> f64 {
    let mut s = 1.0;
    if let Some(c) = e.color {
        s *= v.color[c as usize];
    }
    if !e.categories.is_empty() {
        let fit: f64 = Category::ALL
            .iter()
            .enumerate()
            .map(|(k, is)| {
                v.category[k]
                    * e.categories
                        .iter()
                        .map(|said| word_fit(*said, *is))
                        .fold(0.0, f64::max)
            })
            .sum();
        s *= fit.min(1.0);
    }
    s
}

fn location(views: &[SegmentView], subj: &[f64], i: usize, l: Location) -> f64 {
    let top = subj.iter().copied().fold(0.0, f64::max);
    let set: Vec<usize> = (0..views.len()).filter(|&k| subj[k] >= 0.5 * top).collect();
    if set.len() <= 1 && l != Location::Middle {
        // A location word with one candidate only says where it is on the table.
        let c = views[i].centre;
        return match l {
            Location::Left => sigmoid(c.y / 0.1),
            Location::Right => sigmoid(-c.y / 0.1),
            Location::Front | Location::Back | Location::Middle => 1.0,
        };
    }
    let y = |k: usize| views[k].centre.y;
    let x = |k: usize| views[k].centre.x;
    let tau = 0.04;
    match l {
        Location::Left => {
            let m = set.iter().map(|&k| y(k)).fold(f64::NEG_INFINITY, f64::max);
            (-(m - y(i)).max(0.0) / tau).exp()
        }
        Location::Right => {
            let m = set.iter().map(|&k| y(k)).fold(f64::INFINITY, f64::min);
            (-(y(i) - m).max(0.0) / tau).exp()
        }
        Location::Back => {
            let m = set.iter().map(|&k| x(k)).fold(f64::NEG_INFINITY, f64::max);
            (-(m - x(i)).max(0.0) / tau).exp()
        }
        Location::Front => {
            let m = set.iter().map(|&k| x(k)).fold(f64::INFINITY, f64::min);
            (-(x(i) - m).max(0.0) / tau).exp()
        }
        Location::Middle => {
            let mut ys: Vec<f64> = set.iter().map(|&k| y(k)).collect();
            ys.sort_by(f64::total_cmp);
            if ys.len() < 3 {
                // "middle" of two or one: whichever is nearer the table's centre line.
                return (-(y(i).abs()) / 0.15).exp();
            }
            let med = ys[ys.len() / 2];
            (-(y(i) - med).abs() / tau).exp()
        }
    }
}

/// How well view `i` is the biggest (smallest, tallest, shortest) of the views that fit the
/// rest of the description (`subj`, as for [`location`]): by the ratio to the extreme, a
/// quarter off scoring about 0.3. One candidate fits any size word.
fn size(views: &[SegmentView], subj: &[f64], i: usize, z: Size) -> f64 {
    let top = subj.iter().copied().fold(0.0, f64::max);
    let set: Vec<usize> = (0..views.len()).filter(|&k| subj[k] >= 0.5 * top).collect();
    if set.len() <= 1 {
        return 1.0;
    }
    let measure = |k: usize| {
        let v = &views[k];
        match z {
            Size::Big | Size::Small => (v.extent.x * v.extent.y * v.height).max(1e-9).ln(),
            Size::Tall | Size::Short => v.height.max(1e-4).ln(),
        }
    };
    let tau = match z {
        Size::Big | Size::Small => 0.25,
        Size::Tall | Size::Short => 0.12,
    };
    let m = set.iter().map(|&k| measure(k));
    let off = match z {
        Size::Big | Size::Tall => m.fold(f64::NEG_INFINITY, f64::max) - measure(i),
        Size::Small | Size::Short => measure(i) - m.fold(f64::INFINITY, f64::min),
    };
    (-off.max(0.0) / tau).exp()
}

/// How well view `i` is the `k`-th (from 1) counted from side `from` among the views that
/// fit the rest of the description (`subj`, as for [`location`]): by its distance, along
/// the counting axis, from the `k`-th one's position. None if there are fewer than `k`.
fn nth(views: &[SegmentView], subj: &[f64], i: usize, k: usize, from: Location) -> f64 {
    let top = subj.iter().copied().fold(0.0, f64::max);
    let set: Vec<usize> = (0..views.len()).filter(|&j| subj[j] >= 0.5 * top).collect();
    if k == 0 || set.len() < k {
        return 0.0;
    }
    // The coordinate that grows away from the side counted from.
    let key = |j: usize| {
        let c = views[j].centre;
        match from {
            Location::Left | Location::Middle => -c.y,
            Location::Right => c.y,
            Location::Front => c.x,
            Location::Back => -c.x,
        }
    };
    let mut order: Vec<f64> = set.iter().map(|&j| key(j)).collect();
    order.sort_by(f64::total_cmp);
    (-(key(i) - order[k - 1]).abs() / 0.04).exp()
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// How well view `a` stands in `rel` to view `b` (soft, as people use the words).
fn relation_score(a: &SegmentView, b: &SegmentView, rel: Relation) -> f64 {
    let d = a.centre - b.centre;
    let ra = 0.5 * a.extent.x;
    let rb = 0.5 * b.extent.x;
    // The sideways tolerance grows with the distance along the relation's axis: people
    // judge "left of" by direction, so an object 25 cm to the left and 10 cm nearer is
    // still left of it.
    let side = |along: f64, across: f64| {
        let gap = along - 0.5 * (ra + rb);
        let tolerance = ra + rb + 0.05 + 0.5 * along.max(0.0);
        sigmoid(gap / 0.015) * (-(across / tolerance).powi(2)).exp()
    };
    match rel {
        Relation::Left => side(d.y, d.x),
        Relation::Right => side(-d.y, d.x),
        Relation::Behind => side(d.x, d.y),
        Relation::InFront => side(-d.x, d.y),
        Relation::OnTop => {
            let over = (-(d.norm() / (rb + 0.01)).powi(2)).exp();
            let above = sigmoid(((a.centroid.z - b.centroid.z) - 0.02) / 0.01);
            over * above
        }
        Relation::Inside => {
            let within = (-(d.norm() / (0.7 * rb + 0.01)).powi(2)).exp();
            let smaller = sigmoid((b.extent.x - a.extent.x) / 0.02);
            within * smaller
        }
    }
}

/// The comprehension score of every view for `e`. `referent` is what "it" means.
pub fn scores(views: &[SegmentView], e: &Expr, referent: Option<usize>) -> Vec<f64> {
    let n = views.len();
    let mut s: Vec<f64> = if e.pronoun {
        (0..n)
            .map(|k| if Some(k) == referent { 1.0 } else { 0.0 })
            .collect()
    } else {
        views.iter().map(|v| subject(v, e)).collect()
    };
    if !e.locations.is_empty() {
        let subj = s.clone();
        for i in 0..n {
            for &l in &e.locations {
                s[i] *= location(views, &subj, i, l);
            }
        }
    }
    if let Some((k, from)) = e.nth {
        let subj = s.clone();
        for i in 0..n {
            s[i] *= nth(views, &subj, i, k, from);
        }
    }
    if !e.sizes.is_empty() {
        let subj = s.clone();
        for i in 0..n {
            for &z in &e.sizes {
                s[i] *= size(views, &subj, i, z);
            }
        }
    }
    if let Some((rel, sub)) = &e.related {
        let o = scores(views, sub, referent);
        for i in 0..n {
            let best = (0..n)
                .filter(|&k| k != i)
                .map(|k| o[k] * relation_score(&views[i], &views[k], *rel))
                .fold(0.0, f64::max);
            s[i] *= best;
        }
    }
    if let Some(sub) = &e.beside {
        let o = scores(views, sub, referent);
        for i in 0..n {
            let best = (0..n)
                .filter(|&k| k != i)
                .map(|k| o[k] * beside_score(&views[i], &views[k]))
                .fold(0.0, f64::max);
            s[i] *= best;
        }
    }
    s
}

/// How well view `a` stands beside view `b`, on any side: the gap between their footprints
/// (as discs) against 20 cm.
fn beside_score(a: &SegmentView, b: &SegmentView) -> f64 {
    let gap = ((a.centre - b.centre).norm() - 0.5 * (a.extent.x + b.extent.x)).max(0.0);
    (-(gap / 0.2).powi(2)).exp()
}

/// The side of `reference` that "beside" means for moving `target`: the side it already
/// stands on ([`Relation::Left`] where its centre is at the reference's left or level with
/// it, else [`Relation::Right`]), so that it moves least.
///
/// # Examples
/// ```
/// use pickplace::lang::features::truth_views;
/// use pickplace::lang::ground::side_beside;
/// use pickplace::place::Relation;
/// let scene = pickplace::world::Scene::from_json(include_str!("../../examples/data/scene.json")).unwrap();
/// let v = truth_views(&scene); // the can (y 0), the bowl (y 0.3), the mug (y -0.25)
/// assert_eq!(side_beside(&v[2], &v[0]), Relation::Right);
/// assert_eq!(side_beside(&v[1], &v[0]), Relation::Left);
/// ```
pub fn side_beside(target: &SegmentView, reference: &SegmentView) -> Relation {
    if target.centre.y >= reference.centre.y {
        Relation::Left
    } else {
        Relation::Right
    }
}

fn mentions_pronoun(e: &Expr) -> bool {
    e.pronoun
        || e.related.as_ref().is_some_and(|(_, r)| mentions_pronoun(r))
        || e.beside.as_ref().is_some_and(|r| mentions_pronoun(r))
}

/// Grounds `e` among `views`.
///
/// # Examples
/// See the crate's language tests; grounding needs segment views from a frame.
pub fn ground(
    views: &[SegmentView],
    e: &Expr,
    referent: Option<usize>,
    opts: &GroundOptions,
) -> Result<Grounding, GroundError> {
    if views.is_empty() {
        return Err(GroundError::NoObjects);
    }
    if e.pronoun && referent.is_none() {
        return Err(GroundError::NoReferent);
    }
    let use_net = opts.comprehension == Comprehension::Net && !mentions_pronoun(e);
    let (s, min_score, confident) = if use_net {
        let s = super::net::Listener::pr2()
            .scores(views, &e.text)
            .unwrap_or_else(|_| vec![-1.0; views.len()]);
        (s, opts.net_min_score, opts.net_confident)
    } else {
        (scores(views, e, referent), opts.min_score, opts.confident)
    };
    let best = (0..s.len())
        .max_by(|&a, &b| s[a].total_cmp(&s[b]))
        .expect("non-empty");
    if s[best] < min_score {
        return Err(GroundError::NotFound {
            expr: e.phrase(),
            best: s[best],
        });
    }
    let mut candidates: Vec<usize> = (0..s.len())
        .filter(|&k| s[k] >= s[best] - opts.margin)
        .collect();
    candidates.sort_by(|&a, &b| s[b].total_cmp(&s[a]));
    Ok(Grounding {
        best,
        // A weak match is a guess: it is confirmed before it is acted on.
        ambiguous: candidates.len() > 1 || s[best] < confident,
        candidates,
        scores: s,
    })
}

fn argmax(p: &[f64; 10]) -> usize {
    (0..10).max_by(|&a, &b| p[a].total_cmp(&p[b])).expect("ten")
}

/// How a description is generated ([`describe_with`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Generation {
    /// The speaker network's beams re-ranked by comprehension
    /// ([`super::speaker::generate`]), the templates where no beam singles the segment out.
    Net,
    /// Template phrases scored by comprehension ([`describe_by_templates`]).
    Templates,
}

/// A generated expression for view `i`, as [`describe_with`] with [`Generation::Net`]:
/// the phrase (without "the"), its parse and its margin over the next best view under the
/// hand-built comprehension.
pub fn describe(views: &[SegmentView], i: usize) -> (String, Expr, f64) {
    describe_with(views, i, Generation::Net)
}

/// A generated expression for view `i` by `how`.
///
/// # Examples
/// ```
/// use pickplace::lang::features::truth_views;
/// use pickplace::lang::ground::{Generation, describe_with};
/// let scene = pickplace::world::scenes::random_scene(3, 0.03);
/// let views = truth_views(&scene);
/// for how in [Generation::Net, Generation::Templates] {
///     let (text, _, margin) = describe_with(&views, 1, how);
///     assert!(!text.is_empty() && margin > 0.0, "{text}");
/// }
/// ```
pub fn describe_with(views: &[SegmentView], i: usize, how: Generation) -> (String, Expr, f64) {
    if how == Generation::Net
        && let Some(g) = super::speaker::generate(views, i)
    {
        return (g.text, g.expr, g.margin);
    }
    describe_by_templates(views, i)
}

/// A generated expression for view `i` from templates: candidate phrases (colour and
/// category; with a location word; with a relation to a neighbour) scored by
/// comprehension, the one that singles `i` out by the widest margin chosen (shorter ones
/// preferred on ties).
///
/// Returns the phrase (without "the") and its margin over the next best view.
pub fn describe_by_templates(views: &[SegmentView], i: usize) -> (String, Expr, f64) {
    let v = &views[i];
    let color = Color::ALL[argmax(&v.color)];
    let cat = Category::ALL[argmax(&v.category)];
    let base = Expr {
        color: Some(color),
        categories: vec![cat],
        text: format!("{} {}", color.name(), cat.name()),
        ..Expr::default()
    };
    let mut options: Vec<Expr> = vec![
        base.clone(),
        Expr {
            color: None,
            text: cat.name().to_owned(),
            ..base.clone()
        },
    ];
    for l in [
        Location::Left,
        Location::Right,
        Location::Middle,
        Location::Front,
        Location::Back,
    ] {
        options.push(Expr {
            locations: vec![l],
            text: format!("{} {} {}", l.word(), color.name(), cat.name()),
            ..base.clone()
        });
    }
    for (k, o) in views.iter().enumerate() {
        if k == i {
            continue;
        }
        let oc = Color::ALL[argmax(&o.color)];
        let ok = Category::ALL[argmax(&o.category)];
        for rel in [
            Relation::Left,
            Relation::Right,
            Relation::Behind,
            Relation::InFront,
        ] {
            if relation_score(v, o, rel) < 0.5 {
                continue;
            }
            let words = match rel {
                Relation::Left => "left of",
                Relation::Right => "right of",
                Relation::Behind => "behind",
                _ => "in front of",
            };
            options.push(Expr {
                related: Some((
                    rel,
                    Box::new(Expr {
                        color: Some(oc),
                        categories: vec![ok],
                        text: format!("{} {}", oc.name(), ok.name()),
                        ..Expr::default()
                    }),
                )),
                text: format!(
                    "{} {} {words} the {} {}",
                    color.name(),
                    cat.name(),
                    oc.name(),
                    ok.name()
                ),
                ..base.clone()
            });
        }
    }
    let mut best: Option<(f64, Expr)> = None;
    for e in options {
        let s = scores(views, &e, None);
        let other = (0..s.len())
            .filter(|&k| k != i)
            .map(|k| s[k])
            .fold(0.0, f64::max);
        let margin = s[i] - other - 0.002 * e.text.len() as f64;
        if best.as_ref().is_none_or(|(m, _)| margin > *m) {
            best = Some((margin, e));
        }
    }
    let (m, e) = best.expect("at least one option");
    (e.text.clone(), e, m)
}

/// The question asked about candidate `i`.
pub fn question(views: &[SegmentView], i: usize) -> String {
    format!("Do you mean the {}?", describe(views, i).0)
}

/// How well the phrases of `e` follow the maxims a speaker keeps: each phrase names one
/// object (its best score leads the next by [`GroundOptions::margin`]) and a relation is
/// only added where the phrase without it would not name one. A factor in (0, 1]: halved
/// for each phrase that names several objects, times 0.8 for each redundant relation.
fn cooperative(views: &[SegmentView], e: &Expr, referent: Option<usize>) -> f64 {
    if e.pronoun {
        return 1.0;
    }
    let unique = |e: &Expr| {
        let s = scores(views, e, referent);
        let (mut a, mut b) = (0.0f64, 0.0f64);
        for v in s {
            if v > a {
                b = a;
                a = v;
            } else if v > b {
                b = v;
            }
        }
        a - b >= GroundOptions::default().margin
    };
    let mut f = if unique(e) { 1.0 } else { 0.5 };
    if let Some((_, sub)) = &e.related {
        let bare = Expr {
            related: None,
            ..e.clone()
        };
        if unique(&bare) {
            f *= 0.8;
        }
        f *= cooperative(views, sub, referent);
    }
    f
}

/// One reading of a step, scored against the scene ([`readings`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Reading {
    /// How well it fits: the best target score times the best reference score, times how
    /// cooperatively its phrases name their objects.
    pub fit: f64,
    /// The pick phrase.
    pub target: Expr,
    /// The place phrase and its relation.
    pub place: Option<(Relation, Expr)>,
    /// The view the pick phrase fits best.
    pub target_view: Option<usize>,
    /// The view the place phrase fits best (a container for `inside`), never the target.
    pub reference_view: Option<usize>,
}

impl Reading {
    /// Whether `other` would move the same object to the same place.
    pub fn same_action(&self, other: &Reading) -> bool {
        self.target_view == other.target_view
            && self.place.as_ref().map(|p| p.0) == other.place.as_ref().map(|p| p.0)
            && self.reference_view == other.reference_view
    }
}

/// Every reading of a step (the parse's main one and its alternatives), best fit first
/// (ties keep the parse's order).
///
/// The fit is the product of the best target score and the best reference score (a
/// reference that must be a container scores as one), times how cooperatively each
/// reading's phrases name their objects: "put the bowl left of the cube left of the ball"
/// is read with "the cube left of the ball" as the reference when there are several cubes
/// and one bowl. When two readings fit alike but move different objects or to different
/// places, the sentence itself is ambiguous and a robot should ask.
///
/// # Examples
/// ```
/// use pickplace::lang::features::truth_views;
/// use pickplace::lang::ground::readings;
/// use pickplace::lang::parse::parse_instruction;
/// use pickplace::world::Scene;
/// let scene = Scene::from_json(r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
///   "objects": [
///     {"id": "bowl", "category": "bowl", "color": "orange", "size": [0.13, 0.13, 0.06], "xyz": [0.62, 0.2, 0.75]},
///     {"id": "cube", "category": "block", "color": "yellow", "size": [0.06, 0.06, 0.06], "xyz": [0.65, -0.05, 0.75]},
///     {"id": "ball", "category": "ball", "color": "purple", "size": [0.07, 0.07, 0.07], "xyz": [0.68, -0.3, 0.755]}],
///   "state": {}}"#).unwrap();
/// let step = &parse_instruction("move the bowl to the left of the cube to the left of the purple ball")
///     .unwrap().steps[0];
/// let rs = readings(&truth_views(&scene), step, None);
/// // Both readings move the bowl; they differ in the reference (the cube or the ball).
/// assert_eq!((rs[0].target_view, rs[1].target_view), (Some(0), Some(0)));
/// assert_ne!(rs[0].reference_view, rs[1].reference_view);
/// ```
pub fn readings(
    views: &[SegmentView],
    step: &super::parse::Step,
    referent: Option<usize>,
) -> Vec<Reading> {
    let argmax = |s: &[f64]| (0..s.len()).max_by(|&a, &b| s[a].total_cmp(&s[b]));
    let read = |target: &Expr, place: &Option<(Relation, Expr)>| -> Reading {
        let best = |e: &Expr, r: Option<usize>| {
            if e.pronoun && r.is_none() {
                return 0.0;
            }
            scores(views, e, r).into_iter().fold(0.0, f64::max)
        };
        let ts = scores(views, target, referent);
        let t = argmax(&ts);
        let mut s = t.map(|k| ts[k]).unwrap_or(0.0);
        let mut reference_view = None;
        if let Some((rel, r)) = place {
            let rs = scores(views, r, t.or(referent));
            let container = |k: usize| {
                views[k].category[Category::Bowl as usize]
                    + views[k].category[Category::Box as usize]
            };
            let weighted: Vec<f64> = (0..rs.len())
                .map(|k| {
                    if Some(k) == t {
                        0.0
                    } else if *rel == Relation::Inside {
                        rs[k] * container(k)
                    } else {
                        rs[k]
                    }
                })
                .collect();
            reference_view = argmax(&weighted);
            let rb = weighted.iter().copied().fold(0.0, f64::max);
            s *= rb.max(best(r, referent) * 1e-3) * cooperative(views, r, t.or(referent));
        }
        Reading {
            fit: s * cooperative(views, target, referent),
            target: target.clone(),
            place: place.clone(),
            target_view: t,
            reference_view,
        }
    };
    let mut out = vec![read(&step.target, &step.place)];
    for (t, p) in &step.alternatives {
        out.push(read(t, p));
    }
    // A stable sort keeps the parse's order among equal fits.
    out.sort_by(|a, b| b.fit.total_cmp(&a.fit));
    out
}

/// The reading of a step that fits the scene best ([`readings`]).
pub fn best_reading(
    views: &[SegmentView],
    step: &super::parse::Step,
    referent: Option<usize>,
) -> (Expr, Option<(Relation, Expr)>) {
    let r = readings(views, step, referent).swap_remove(0);
    (r.target, r.place)
}
