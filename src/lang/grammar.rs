//! A seeded grammar of referring expressions and instructions over a scene's true objects:
//! the data set generator for training and the evaluation's source of phrasings (colours,
//! categories and their synonyms, locations among like objects, relations to other objects,
//! varied verbs and politeness). Expressions are built to identify their target uniquely
//! unless asked to be ambiguous.

use rand::Rng;
use rand::seq::IndexedRandom;

use crate::place::Relation;
use crate::world::{Category, Scene, SceneObject};

/// Which phrasings the grammar may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Phrasing {
    /// Every form the grammar knows.
    #[default]
    All,
    /// Without the forms in [`HELD_OUT`]: the learned listener's training phrasings, so that
    /// its evaluation meets synonyms and templates it never saw.
    Train,
}

/// Word forms and templates held out of [`Phrasing::Train`] (templates written with `X`
/// for the noun phrase).
pub const HELD_OUT: [&str; 12] = [
    "coffee mug",
    "glass",
    "crate",
    "sphere",
    "tin",
    "dish",
    "cube",
    "item",
    "X in the center",
    "nearest X",
    "farthest X",
    "on the left of",
];

fn held_out(form: &str) -> bool {
    HELD_OUT.contains(&form)
}

/// One of `options` (forms, with `X` for the noun phrase), never a held-out one under
/// [`Phrasing::Train`] (the first option is never held out).
fn pick<'a, R: Rng>(options: &[&'a str], phrasing: Phrasing, rng: &mut R) -> &'a str {
    let allowed: Vec<&str> = options
        .iter()
        .copied()
        .filter(|f| phrasing == Phrasing::All || !held_out(f))
        .collect();
    allowed.choose(rng).copied().unwrap_or(options[0])
}

fn noun<R: Rng>(c: Category, phrasing: Phrasing, rng: &mut R) -> &'static str {
    let options: &[&str] = match c {
        Category::Mug => &["mug", "mug", "coffee mug"],
        Category::Cup => &["cup", "cup", "glass"],
        Category::Bowl => &["bowl"],
        Category::Box => &["box", "box", "crate"],
        Category::Ball => &["ball", "ball", "sphere"],
        Category::Banana => &["banana"],
        Category::Bottle => &["bottle"],
        Category::Can => &["can", "can", "tin"],
        Category::Plate => &["plate", "plate", "dish"],
        Category::Block => &["block", "cube", "block"],
    };
    pick(options, phrasing, rng)
}

#[derive(Clone, Copy, PartialEq)]
enum Loc {
    Left,
    Right,
    Middle,
    Front,
    Back,
}

/// The location words that single out `t` among `set` (indices), with a 4 cm margin.
fn locations(scene: &Scene, set: &[usize], t: usize) -> Vec<Loc> {
    let o = |k: usize| &scene.objects[k];
    let others: Vec<usize> = set.iter().copied().filter(|&k| k != t).collect();
    if others.is_empty() {
        return vec![];
    }
    let m = 0.04;
    let mut out = Vec::new();
    let (x, y) = (o(t).xyz[0], o(t).xyz[1]);
    if others.iter().all(|&k| o(k).xyz[1] < y - m) {
        out.push(Loc::Left);
    }
    if others.iter().all(|&k| o(k).xyz[1] > y + m) {
        out.push(Loc::Right);
    }
    if others.iter().all(|&k| o(k).xyz[0] > x + m) {
        out.push(Loc::Front);
    }
    if others.iter().all(|&k| o(k).xyz[0] < x - m) {
        out.push(Loc::Back);
    }
    if others.len() == 2 {
        let l = others.iter().filter(|&&k| o(k).xyz[1] > y + m).count();
        let r = others.iter().filter(|&&k| o(k).xyz[1] < y - m).count();
        if l == 1 && r == 1 {
            out.push(Loc::Middle);
        }
    }
    out
}

fn loc_phrase<R: Rng>(l: Loc, np: &str, phrasing: Phrasing, rng: &mut R) -> String {
    let forms: &[&str] = match l {
        Loc::Left => &["left X", "X on the left", "leftmost X"],
        Loc::Right => &["right X", "X on the right", "rightmost X"],
        Loc::Middle => &["middle X", "X in the middle", "X in the center"],
        Loc::Front => &["front X", "X in the front", "X closest to you", "nearest X"],
        Loc::Back => &["back X", "X at the back", "farthest X"],
    };
    pick(forms, phrasing, rng).replace('X', np)
}

/// Whether `a` is in `rel` to `b` clearly enough to say so (for relations in expressions).
fn clearly(scene: &Scene, a: usize, b: usize, rel: Relation) -> bool {
    let (oa, ob) = (&scene.objects[a], &scene.objects[b]);
    let d = [oa.xyz[0] - ob.xyz[0], oa.xyz[1] - ob.xyz[1]];
    let r = |o: &SceneObject| 0.5 * o.size[0].max(o.size[1]);
    let gap = r(oa) + r(ob);
    match rel {
        Relation::Left => d[1] > gap && d[0].abs() < 0.5 * d[1],
        Relation::Right => -d[1] > gap && d[0].abs() < -0.5 * d[1],
        Relation::Behind => d[0] > gap && d[1].abs() < 0.5 * d[0],
        Relation::InFront => -d[0] > gap && d[1].abs() < -0.5 * d[0],
        _ => false,
    }
}

fn rel_words<R: Rng>(rel: Relation, phrasing: Phrasing, rng: &mut R) -> &'static str {
    let f: &[&str] = match rel {
        Relation::Left => &["left of", "to the left of", "on the left of"],
        Relation::Right => &["right of", "to the right of", "on the right of"],
        Relation::Behind => &["behind"],
        Relation::InFront => &["in front of"],
        Relation::OnTop => &["on top of", "on", "onto"],
        Relation::Inside => &["in", "into", "inside"],
    };
    pick(f, phrasing, rng)
}

/// A referring expression for object `t` (with "the"), and whether it is unique by
/// construction. With `ambiguous`, prefers a description that fits others too.
pub fn referring_expression<R: Rng>(
    scene: &Scene,
    t: usize,
    ambiguous: bool,
    rng: &mut R,
) -> (String, bool) {
    referring_expression_in(scene, t, ambiguous, Phrasing::All, rng)
}

/// [`referring_expression`] with the phrasings of `phrasing` only.
///
/// # Examples
/// ```
/// use pickplace::lang::grammar::{Phrasing, referring_expression_in};
/// use rand::SeedableRng;
/// let scene = pickplace::world::scenes::random_scene(5, 0.03);
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
/// let (text, _) = referring_expression_in(&scene, 0, false, Phrasing::Train, &mut rng);
/// assert!(text.starts_with("the "));
/// assert!(!text.contains("crate") && !text.contains("farthest"));
/// ```
pub fn referring_expression_in<R: Rng>(
    scene: &Scene,
    t: usize,
    ambiguous: bool,
    phrasing: Phrasing,
    rng: &mut R,
) -> (String, bool) {
    let n = scene.objects.len();
    let o = &scene.objects[t];
    let same_cat: Vec<usize> = (0..n)
        .filter(|&k| scene.objects[k].category == o.category)
        .collect();
    let same_col: Vec<usize> = (0..n)
        .filter(|&k| scene.objects[k].color == o.color)
        .collect();
    let same_both: Vec<usize> = same_cat
        .iter()
        .copied()
        .filter(|k| same_col.contains(k))
        .collect();
    let generic = ["thing", "object", "one", "item"];
    let ph = phrasing;
    let mut unique: Vec<String> = Vec::new();
    let mut vague: Vec<String> = Vec::new();
    let cat = noun(o.category, ph, rng);
    let col = o.color.name();
    let push = |list: &mut Vec<String>, s: String| list.push(s);
    if same_cat.len() == 1 {
        push(&mut unique, cat.to_owned());
    } else {
        push(&mut vague, cat.to_owned());
    }
    if same_both.len() == 1 {
        push(&mut unique, format!("{col} {cat}"));
    } else {
        push(&mut vague, format!("{col} {cat}"));
    }
    if same_col.len() == 1 {
        push(&mut unique, format!("{col} {}", pick(&generic, ph, rng)));
    }
    for l in locations(scene, &same_cat, t) {
        push(&mut unique, loc_phrase(l, cat, ph, rng));
    }
    for l in locations(scene, &same_both, t) {
        push(&mut unique, loc_phrase(l, &format!("{col} {cat}"), ph, rng));
    }
    // Relations to a uniquely nameable other object.
    for b in 0..n {
        if b == t {
            continue;
        }
        let ob = &scene.objects[b];
        let b_unique = (0..n)
            .filter(|&k| {
                scene.objects[k].category == ob.category && scene.objects[k].color == ob.color
            })
            .count()
            == 1;
        if !b_unique {
            continue;
        }
        for rel in [
            Relation::Left,
            Relation::Right,
            Relation::Behind,
            Relation::InFront,
        ] {
            if !clearly(scene, t, b, rel) {
                continue;
            }
            // Unique if no other object of the target's category stands so to b.
            let rivals = same_cat
                .iter()
                .filter(|&&k| k != t && clearly(scene, k, b, rel))
                .count();
            let s = format!(
                "{cat} {} the {} {}",
                rel_words(rel, ph, rng),
                ob.color.name(),
                noun(ob.category, ph, rng)
            );
            if rivals == 0 {
                push(&mut unique, s);
            }
        }
    }
    let (text, is_unique) = if ambiguous && !vague.is_empty() {
        (vague.choose(rng).expect("non-empty").clone(), false)
    } else if !unique.is_empty() {
        (unique.choose(rng).expect("non-empty").clone(), true)
    } else {
        (format!("{col} {cat}"), false)
    };
    (format!("the {text}"), is_unique)
}

/// A pick-and-place instruction: pick `t`, and with a placement, put it in `rel` to `r`.
pub fn instruction<R: Rng>(
    scene: &Scene,
    t: usize,
    place: Option<(Relation, usize)>,
    ambiguous: bool,
    rng: &mut R,
) -> (String, bool) {
    let (target, tu) = referring_expression(scene, t, ambiguous, rng);
    let verbs = [
        "pick up",
        "grab",
        "take",
        "please pick up",
        "could you pick up",
        "can you grab",
        "get",
        "lift",
        "hey robot, pick up",
        "please take",
    ];
    let verb = verbs.choose(rng).expect("non-empty");
    match place {
        None => (format!("{verb} {target}"), tu),
        Some((rel, r)) => {
            let (reference, ru) = referring_expression(scene, r, false, rng);
            let forms = [
                format!(
                    "{verb} {target} and place it {} {reference}",
                    rel_words(rel, Phrasing::All, rng)
                ),
                format!(
                    "{verb} {target} and put it {} {reference}",
                    rel_words(rel, Phrasing::All, rng)
                ),
                format!(
                    "put {target} {} {reference}",
                    rel_words(rel, Phrasing::All, rng)
                ),
                format!(
                    "{verb} {target}, then set it down {} {reference}",
                    rel_words(rel, Phrasing::All, rng)
                ),
                format!(
                    "move {target} {} {reference} please",
                    rel_words(rel, Phrasing::All, rng)
                ),
            ];
            (forms.choose(rng).expect("non-empty").clone(), tu && ru)
        }
    }
}
