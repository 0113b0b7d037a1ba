//! Language: parsing, grounding on rendered frames, the dialogue, and the grammar's
//! expressions grounded back to their objects.

use pickplace::kinematics::Robot;
use pickplace::lang::dialogue::{Dialogue, Turn};
use pickplace::lang::features::{CategoryModel, SegmentView, truth_views, view_segments};
use pickplace::lang::grammar::referring_expression;
use pickplace::lang::ground::{GroundError, GroundOptions, best_reading, ground, readings, scores};
use pickplace::lang::parse::{
    Location, ParseError, Reply, parse_expression, parse_instruction, parse_reply,
};
use pickplace::place::Relation;
use pickplace::world::camera::{Intrinsics, render};
use pickplace::world::scenes::random_scene;
use pickplace::world::segment::{SegmentOptions, segment_frame};
use pickplace::world::{Category, Color, Scene};
use rand::SeedableRng;

fn demo() -> Scene {
    Scene::from_json(include_str!("../examples/data/demo_scene.json")).unwrap()
}

fn views_of(scene: &Scene) -> Vec<SegmentView> {
    let f = render(scene, &Robot::pr2(), Intrinsics::default()).unwrap();
    let (plane, segs) = segment_frame(&f, &SegmentOptions::default());
    view_segments(&f, plane.as_ref(), &segs, &CategoryModel::pr2())
}

fn object_at(scene: &Scene, v: &SegmentView) -> String {
    scene
        .objects
        .iter()
        .find(|o| o.footprint_contains(v.centroid.x, v.centroid.y, -0.01))
        .map(|o| o.id.clone())
        .unwrap_or_default()
}

#[test]
fn instructions_parse_into_steps() {
    let i = parse_instruction("Pick up the yellow thing and place it behind the middle red bowl.")
        .unwrap();
    assert_eq!(i.steps.len(), 1);
    let s = &i.steps[0];
    assert_eq!(s.target.color, Some(Color::Yellow));
    assert!(s.target.categories.is_empty());
    let (rel, r) = s.place.as_ref().unwrap();
    assert_eq!(*rel, Relation::Behind);
    assert_eq!(
        (r.color, r.categories.clone(), r.locations.clone()),
        (
            Some(Color::Red),
            vec![Category::Bowl],
            vec![Location::Middle]
        )
    );
    let i =
        parse_instruction("could you grab the cube on the left, then put it into the blue crate")
            .unwrap();
    assert_eq!(
        i.steps.len(),
        1,
        "a place clause after `then` belongs to the pick"
    );
    assert_eq!(i.steps[0].target.categories, vec![Category::Block]);
    assert_eq!(i.steps[0].target.locations, vec![Location::Left]);
    assert_eq!(i.steps[0].place.as_ref().unwrap().0, Relation::Inside);
    let i =
        parse_instruction("put the can in the box and after that put the ball on top of the plate")
            .unwrap();
    assert_eq!(i.steps.len(), 2);
    assert_eq!(i.steps[1].place.as_ref().unwrap().0, Relation::OnTop);
    // Every relation phrase.
    for (text, rel) in [
        ("put the can to the left of the mug", Relation::Left),
        ("put the can right of the mug", Relation::Right),
        ("put the can in front of the mug", Relation::InFront),
        ("put the can behind the mug", Relation::Behind),
        ("put the can onto the plate", Relation::OnTop),
        ("put the can inside the bowl", Relation::Inside),
    ] {
        assert_eq!(
            parse_instruction(text).unwrap().steps[0]
                .place
                .as_ref()
                .unwrap()
                .0,
            rel,
            "{text}"
        );
    }
}

#[test]
fn unknown_and_empty_input_is_an_error_never_a_guess() {
    assert_eq!(parse_instruction("   "), Err(ParseError::Empty));
    match parse_instruction("pick up the flurble") {
        Err(ParseError::UnknownWords(w)) => assert_eq!(w, vec!["flurble".to_owned()]),
        other => panic!("{other:?}"),
    }
    assert!(parse_instruction("put the can behind").is_err());
    assert!(matches!(parse_expression("the"), Ok(e) if e.is_empty()));
}

#[test]
fn replies_parse() {
    assert_eq!(parse_reply("Yes.").unwrap(), Reply::Yes);
    assert_eq!(parse_reply("yeah that one").unwrap(), Reply::Yes);
    assert_eq!(parse_reply("no").unwrap(), Reply::No);
    match parse_reply("no, the banana on the right").unwrap() {
        Reply::Correction(e) => {
            assert_eq!(e.categories, vec![Category::Banana]);
            assert_eq!(e.locations, vec![Location::Right]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn grounding_finds_the_paper_example_and_asks_when_ambiguous() {
    let scene = demo();
    let views = views_of(&scene);
    let opts = GroundOptions::default();
    let e = parse_expression("the middle red bowl").unwrap();
    let g = ground(&views, &e, None, &opts).unwrap();
    assert!(!g.ambiguous);
    assert_eq!(object_at(&scene, &views[g.best]), "bowl_middle");
    let g = ground(
        &views,
        &parse_expression("the yellow thing").unwrap(),
        None,
        &opts,
    )
    .unwrap();
    assert_eq!(object_at(&scene, &views[g.best]), "banana");
    // Three red bowls: ambiguous, and the question singles one out.
    let e = parse_expression("the red bowl").unwrap();
    let g = ground(&views, &e, None, &opts).unwrap();
    assert!(g.ambiguous);
    assert_eq!(g.candidates.len(), 3);
    let (mut d, turn) = Dialogue::start(&views, &e, None, opts);
    let Turn::Ask(q) = turn else {
        panic!("{turn:?}")
    };
    assert!(
        q.starts_with("Do you mean the ") && q.contains("bowl"),
        "{q}"
    );
    // No: the next candidate; then a correction naming one not asked about yet.
    let t = d.reply("no");
    let Turn::Ask(q2) = t else { panic!("{t:?}") };
    let (side, id) = if q.contains("right") || q2.contains("right") {
        ("left", "bowl_left")
    } else {
        ("right", "bowl_right")
    };
    match d.reply(&format!("no, the red bowl on the {side}")) {
        Turn::Resolved(k) => assert_eq!(object_at(&scene, &views[k]), id),
        other => panic!("{other:?}"),
    }
    assert_eq!(d.answers.len(), 2);
    // Nothing like it on the table.
    assert!(matches!(
        ground(
            &views,
            &parse_expression("the purple bottle").unwrap(),
            None,
            &opts
        ),
        Err(GroundError::NotFound { .. })
    ));
    // "it" with nothing before.
    assert_eq!(
        ground(&views, &parse_expression("it").unwrap(), None, &opts),
        Err(GroundError::NoReferent)
    );
}

#[test]
fn relations_in_expressions_pick_the_reading_that_fits() {
    let scene = demo();
    let views = views_of(&scene);
    let i = parse_instruction("put the cup behind the box").unwrap();
    let (t, p) = best_reading(&views, &i.steps[0], None);
    let g = ground(&views, &t, None, &GroundOptions::default()).unwrap();
    assert_eq!(object_at(&scene, &views[g.best]), "cup");
    let (rel, r) = p.unwrap();
    assert_eq!(rel, Relation::Behind);
    let g = ground(&views, &r, None, &GroundOptions::default()).unwrap();
    assert_eq!(object_at(&scene, &views[g.best]), "box");
}

#[test]
fn the_grammar_s_unique_expressions_ground_to_their_objects() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let (mut right, mut total) = (0, 0);
    for seed in 0..40 {
        let scene = random_scene(500 + seed, 0.03);
        let views = truth_views(&scene);
        for t in 0..scene.objects.len() {
            let (text, unique) = referring_expression(&scene, t, false, &mut rng);
            if !unique {
                continue;
            }
            let e = parse_expression(&text).unwrap_or_else(|err| panic!("{text}: {err}"));
            total += 1;
            if ground(&views, &e, None, &GroundOptions::default()).is_ok_and(|g| g.best == t) {
                right += 1;
            }
        }
    }
    assert!(right * 100 >= total * 97, "{right} of {total}");
}

#[test]
fn a_nested_relation_is_read_where_it_names_one_object() {
    // One bowl, two cubes: "the cube to the left of the purple ball" is the reference;
    // "the bowl left of the cube" would name a cube that the sentence leaves unclear.
    let scene = Scene::from_json(
        r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
        "objects": [
          {"id": "bowl", "category": "bowl", "color": "orange", "size": [0.13, 0.13, 0.06], "xyz": [0.65, 0.25, 0.75]},
          {"id": "cube_a", "category": "block", "color": "yellow", "size": [0.06, 0.06, 0.06], "xyz": [0.7, 0.0, 0.75]},
          {"id": "cube_b", "category": "block", "color": "green", "size": [0.06, 0.06, 0.06], "xyz": [0.7, -0.4, 0.75]},
          {"id": "ball", "category": "ball", "color": "purple", "size": [0.07, 0.07, 0.07], "xyz": [0.7, -0.2, 0.755]}],
        "state": {}}"#,
    )
    .unwrap();
    let views = truth_views(&scene);
    let i =
        parse_instruction("move the bowl to the left of the cube to the left of the purple ball")
            .unwrap();
    let (t, p) = best_reading(&views, &i.steps[0], None);
    let opts = GroundOptions::default();
    assert_eq!(ground(&views, &t, None, &opts).unwrap().best, 0);
    let (rel, r) = p.unwrap();
    assert_eq!(rel, Relation::Left);
    assert_eq!(
        ground(&views, &r, None, &opts).unwrap().best,
        1,
        "{:?}",
        r.text
    );
}

#[test]
fn left_of_is_judged_by_direction() {
    // The cube is 25 cm to the left of the ball and 11 cm nearer the robot: still left of
    // it, as people say; 25 cm nearer and 5 cm to the left, it is in front of it instead.
    let scene = |dx: f64, dy: f64| {
        Scene::from_json(&format!(
            r#"{{"table": {{"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]}},
            "objects": [
              {{"id": "cube", "category": "block", "color": "yellow", "size": [0.06, 0.06, 0.06], "xyz": [{}, {}, 0.75]}},
              {{"id": "ball", "category": "ball", "color": "purple", "size": [0.07, 0.07, 0.07], "xyz": [0.85, -0.38, 0.755]}}],
            "state": {{}}}}"#,
            0.85 + dx,
            -0.38 + dy
        ))
        .unwrap()
    };
    let left = parse_expression("the cube left of the purple ball").unwrap();
    let front = parse_expression("the cube in front of the purple ball").unwrap();
    let views = truth_views(&scene(-0.11, 0.25));
    let s = scores(&views, &left, None)[0];
    assert!(s > 0.7, "{s}");
    let s = scores(&views, &front, None)[0];
    assert!(s < 0.2, "{s}");
    let views = truth_views(&scene(-0.25, 0.05));
    let s = scores(&views, &left, None)[0];
    assert!(s < 0.2, "{s}");
}

#[test]
fn a_sentence_that_reads_two_ways_has_tied_readings() {
    // One bowl, one cube, one ball in a row: each reading adds one needless relation.
    let scene = Scene::from_json(
        r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
        "objects": [
          {"id": "bowl", "category": "bowl", "color": "orange", "size": [0.13, 0.13, 0.06], "xyz": [0.62, 0.2, 0.75]},
          {"id": "cube", "category": "block", "color": "yellow", "size": [0.06, 0.06, 0.06], "xyz": [0.65, -0.05, 0.75]},
          {"id": "ball", "category": "ball", "color": "purple", "size": [0.07, 0.07, 0.07], "xyz": [0.68, -0.3, 0.755]}],
        "state": {}}"#,
    )
    .unwrap();
    let views = truth_views(&scene);
    let i =
        parse_instruction("move the bowl to the left of the cube to the left of the purple ball")
            .unwrap();
    let rs = readings(&views, &i.steps[0], None);
    assert!(rs.len() >= 2);
    assert!(rs[1].fit >= 0.75 * rs[0].fit, "{} {}", rs[0].fit, rs[1].fit);
    assert_eq!((rs[0].target_view, rs[1].target_view), (Some(0), Some(0)));
    let mut refs = [rs[0].reference_view, rs[1].reference_view];
    refs.sort();
    assert_eq!(refs, [Some(1), Some(2)]);
    assert!(!rs[0].same_action(&rs[1]));
}

#[test]
fn when_every_close_candidate_is_turned_down_the_weaker_matches_are_asked_about() {
    // Three bottles, one half out of view and so only a weak match for "the bottle".
    let scene = Scene::from_json(
        r#"{"table": {"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]},
        "objects": [
          {"id": "a", "category": "bottle", "color": "green", "size": [0.06, 0.06, 0.19], "xyz": [0.78, 0.1, 0.815]},
          {"id": "b", "category": "bottle", "color": "pink", "size": [0.06, 0.06, 0.19], "xyz": [0.6, 0.06, 0.815]},
          {"id": "c", "category": "bottle", "color": "blue", "size": [0.06, 0.06, 0.19], "xyz": [0.57, -0.44, 0.815]}],
        "state": {}}"#,
    )
    .unwrap();
    let mut views = truth_views(&scene);
    views[2].category = [0.0; 10];
    views[2].category[Category::Can as usize] = 0.9;
    views[2].category[Category::Bottle as usize] = 0.1;
    let e = parse_expression("the bottle").unwrap();
    let (mut d, mut t) = Dialogue::start(&views, &e, None, GroundOptions::default());
    let mut asked = 0;
    let chosen = loop {
        match t {
            Turn::Ask(q) => {
                asked += 1;
                assert!(asked <= 3, "{q}");
                let yes = q.contains("blue");
                t = d.reply(if yes { "yes" } else { "no" });
            }
            Turn::Resolved(k) => break k,
            Turn::Failed(why) => panic!("{why}"),
        }
    };
    assert_eq!(chosen, 2);
    assert_eq!(asked, 3);
}

/// Colours and categories are read from what the camera sees under other light too: the
/// sun elsewhere, tinted light, a lamp by the camera, cast shadows, highlights, another
/// exposure and encoding (`Lighting::foreign`), standing in for another renderer.
#[test]
fn colours_and_categories_hold_under_other_lighting() {
    use pickplace::lang::features::view_of;
    use pickplace::world::camera::{Lighting, render_lit};
    let robot = Robot::pr2();
    let model = CategoryModel::pr2();
    let (mut n, mut colour, mut category) = (0, 0, 0);
    for s in 0..10u64 {
        let scene = random_scene(710_000 + s, 0.03);
        let f = render_lit(&scene, &robot, Intrinsics::default(), &Lighting::foreign(s))
            .expect("render");
        let (plane, segs) = segment_frame(&f, &SegmentOptions::default());
        let views = view_segments(&f, plane.as_ref(), &segs, &model);
        let argmax = |p: &[f64; 10]| (0..10).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
        for o in &scene.objects {
            let Some(v) = view_of(o, &views) else {
                continue;
            };
            n += 1;
            colour += usize::from(Color::ALL[argmax(&views[v].color)] == o.color);
            category += usize::from(Category::ALL[argmax(&views[v].category)] == o.category);
        }
    }
    assert!(n >= 35, "{n} objects seen");
    assert!(
        colour as f64 >= 0.95 * n as f64,
        "colour right for {colour} of {n}"
    );
    assert!(
        category as f64 >= 0.9 * n as f64,
        "category right for {category} of {n}"
    );
}

/// A step read back: the target's colour and categories, the place clause's relation and
/// reference categories.
type Reading = (
    Option<Color>,
    Vec<Category>,
    Option<(Relation, Vec<Category>)>,
);

/// The first step of `s`, read back.
fn read(s: &str) -> Reading {
    let i = parse_instruction(s).unwrap_or_else(|e| panic!("`{s}`: {e}"));
    let st = &i.steps[0];
    (
        st.target.color,
        st.target.categories.clone(),
        st.place.as_ref().map(|(r, e)| (*r, e.categories.clone())),
    )
}

#[test]
fn rarer_phrasings_of_a_relation_mean_what_the_common_ones_do() {
    use Category::{Bowl, Box, Mug};
    let mug = (Some(Color::Red), vec![Mug]);
    for (s, rel, reference) in [
        (
            "put the red mug in back of the bowl",
            Relation::Behind,
            Bowl,
        ),
        (
            "place the red mug at the back of the bowl",
            Relation::Behind,
            Bowl,
        ),
        (
            "set the red mug on the far side of the bowl",
            Relation::Behind,
            Bowl,
        ),
        (
            "put the red mug right behind the bowl",
            Relation::Behind,
            Bowl,
        ),
        (
            "put the red mug on the near side of the bowl",
            Relation::InFront,
            Bowl,
        ),
        (
            "put the red mug at the front of the bowl",
            Relation::InFront,
            Bowl,
        ),
        (
            "put the red mug on the left side of the bowl",
            Relation::Left,
            Bowl,
        ),
        (
            "put the red mug to the left-hand side of the bowl",
            Relation::Left,
            Bowl,
        ),
        (
            "put the red mug on the right hand side of the bowl",
            Relation::Right,
            Bowl,
        ),
        ("place the red mug left to the bowl", Relation::Left, Bowl),
        ("put the red mug to the bowl's right", Relation::Right, Bowl),
        (
            "put the red mug on the blue bowl's left side",
            Relation::Left,
            Bowl,
        ),
        ("put the red mug above the box", Relation::OnTop, Box),
        ("put the red mug over the box", Relation::OnTop, Box),
        ("put the red mug on to the box", Relation::OnTop, Box),
        ("stick the red mug in to the bowl", Relation::Inside, Bowl),
        (
            "could you put the red mug behind the bowl",
            Relation::Behind,
            Bowl,
        ),
        (
            "I would like you to put the red mug behind the bowl",
            Relation::Behind,
            Bowl,
        ),
        (
            "first pick up the red mug and stand it behind the bowl",
            Relation::Behind,
            Bowl,
        ),
        (
            "put the mug that is red behind the bowl",
            Relation::Behind,
            Bowl,
        ),
    ] {
        let (c, cats, place) = read(s);
        assert_eq!((c, cats), mug, "`{s}`");
        assert_eq!(place, Some((rel, vec![reference])), "`{s}`");
    }
    // "in back of" is behind, not "in" (inside) the bowl "at the back".
    assert_eq!(
        read("put the red mug in back of the bowl").2.unwrap().0,
        Relation::Behind
    );
}

#[test]
fn beside_places_on_the_side_the_object_stands_on_and_picks_by_nearness() {
    let scene = Scene::from_json(include_str!("../examples/data/scene.json")).unwrap();
    let views = truth_views(&scene); // can (x 0.8, y 0), bowl (0.85, 0.3), mug (0.7, -0.25)
    for s in [
        "put the yellow mug next to the can",
        "move the yellow mug beside the red can",
        "place the mug close to the can",
    ] {
        let i = parse_instruction(s).unwrap();
        let st = &i.steps[0];
        assert!(st.beside, "`{s}`");
        assert_eq!(st.target.categories, vec![Category::Mug], "`{s}`");
        let (rel, r) = st.place.as_ref().unwrap();
        assert_eq!(*rel, Relation::Left);
        assert_eq!(r.categories, vec![Category::Can]);
        // The mug stands right of the can: "beside" is its right.
        assert_eq!(
            pickplace::lang::ground::side_beside(&views[2], &views[0]),
            Relation::Right
        );
    }
    assert!(
        !parse_instruction("put the mug left of the can")
            .unwrap()
            .steps[0]
            .beside
    );
    // The thing next to the bowl is the can (the mug is farther), not the bowl itself
    // (not "beside" ignored and "bowl" taken for the head noun).
    let e = parse_expression("the thing next to the bowl").unwrap();
    assert!(e.categories.is_empty() && e.beside.is_some());
    let g = ground(&views, &e, None, &GroundOptions::default()).unwrap();
    assert_eq!(g.best, 0);
    // "Right next to": "right" stresses, it is no side.
    let e = parse_expression("the cup right next to the bowl").unwrap();
    assert!(e.locations.is_empty() && e.beside.is_some());
}

#[test]
fn size_words_pick_among_the_candidates() {
    let scene = Scene::from_json(include_str!("../examples/data/scene.json")).unwrap();
    let views = truth_views(&scene);
    let best = |s: &str| {
        let e = parse_expression(s).unwrap_or_else(|e| panic!("`{s}`: {e}"));
        ground(&views, &e, None, &GroundOptions::default())
            .unwrap()
            .best
    };
    // The bowl is the largest (16 x 16 x 7 cm) and the flattest, the can (7 x 7 x 12) the
    // smallest and the tallest.
    assert_eq!(best("the biggest object"), 1);
    assert_eq!(best("the largest thing"), 1);
    assert_eq!(best("the smallest object"), 0);
    assert_eq!(best("the tallest one"), 0);
    assert_eq!(best("the shortest object"), 1);
    // With one candidate a size word changes nothing.
    assert_eq!(best("the big mug"), 2);
    assert_eq!(best("pick up the cylinder"), 0);
}

#[test]
fn two_place_steps_can_share_one_verb_and_that_can_be_a_determiner() {
    let i =
        parse_instruction("put the cup to the left of the bowl and the ball in the box").unwrap();
    assert_eq!(i.steps.len(), 2);
    assert_eq!(i.steps[0].target.categories, vec![Category::Cup]);
    assert_eq!(i.steps[0].place.as_ref().unwrap().0, Relation::Left);
    assert_eq!(i.steps[1].target.categories, vec![Category::Ball]);
    assert_eq!(i.steps[1].place.as_ref().unwrap().0, Relation::Inside);
    assert_eq!(i.steps[1].text, "put the ball in the box");
    // "and" before a verb still joins the pick and the place of one step.
    assert_eq!(
        parse_instruction("pick up the cup and put it in the box")
            .unwrap()
            .steps
            .len(),
        1
    );
    let e = parse_expression("that red mug").unwrap();
    assert!(!e.pronoun && e.color == Some(Color::Red));
    assert!(parse_expression("that").unwrap().pronoun);
    let (c, cats, place) = read("give me that red mug");
    assert_eq!(
        (c, cats, place),
        (Some(Color::Red), vec![Category::Mug], None)
    );
    assert_eq!(
        read("place the red mug towards the left of the bowl").2,
        Some((Relation::Left, vec![Category::Bowl]))
    );
}

#[test]
fn more_ways_of_saying_yes() {
    for s in [
        "that's the one",
        "absolutely",
        "okay",
        "yes, the red one",
        "this one",
    ] {
        assert_eq!(parse_reply(s).unwrap(), Reply::Yes, "`{s}`");
    }
    for s in ["no, the other one", "no that's wrong", "wrong one"] {
        assert_eq!(parse_reply(s).unwrap(), Reply::No, "`{s}`");
    }
    assert!(matches!(
        parse_reply("no, the cup next to the bowl").unwrap(),
        Reply::Correction(e) if e.beside.is_some()
    ));
}

#[test]
fn shades_materials_and_compound_nouns_keep_the_head_noun_and_the_colour() {
    for (s, color, cat) in [
        ("pick up the dark red mug", Some(Color::Red), Category::Mug),
        (
            "grab the light blue bowl",
            Some(Color::Blue),
            Category::Bowl,
        ),
        ("take the magenta ball", Some(Color::Pink), Category::Ball),
        ("pick up the cyan cup", Some(Color::Blue), Category::Cup),
        ("pick up the beige box", Some(Color::Brown), Category::Box),
        ("pick up the mug in red", Some(Color::Red), Category::Mug),
        ("pick up the coke can", None, Category::Can),
        ("pick up the water bottle", None, Category::Bottle),
        ("pick up the wine glass", None, Category::Cup),
        ("pick up the tennis ball", None, Category::Ball),
        ("pick up the wooden block", None, Category::Block),
        ("pick up the dinner plate", None, Category::Plate),
        ("pick up the red cuboid", Some(Color::Red), Category::Block),
    ] {
        let (c, cats, _) = read(s);
        assert_eq!((c, cats), (color, vec![cat]), "`{s}`");
    }
    assert_eq!(
        read("pick up the pink ball and throw it in the box").2,
        Some((Relation::Inside, vec![Category::Box]))
    );
    // A colour outside the palette is still an error, never a guess.
    assert!(matches!(
        parse_instruction("pick up the grey can"),
        Err(ParseError::UnknownWords(_))
    ));
}

#[test]
fn far_left_is_the_leftmost_and_closest_to_an_object_is_beside_it() {
    let e = parse_expression("the cup on the far left").unwrap();
    assert_eq!(e.locations, vec![Location::Left]);
    let e = parse_expression("the cup closest to the bowl").unwrap();
    assert!(e.locations.is_empty() && e.beside.is_some());
    assert_eq!(e.categories, vec![Category::Cup]);
    let e = parse_expression("the one nearest to you").unwrap();
    assert_eq!(e.locations, vec![Location::Front]);
    let e = parse_expression("the cup closest to the robot").unwrap();
    assert_eq!(e.locations, vec![Location::Front]);
}

#[test]
fn ordinals_count_from_the_side_said() {
    let scene = demo(); // red bowls at y 0.24, 0, -0.24 (indices 0, 1, 2)
    let views = truth_views(&scene);
    let best = |s: &str| {
        let e = parse_expression(s).unwrap_or_else(|e| panic!("`{s}`: {e}"));
        let g = ground(&views, &e, None, &GroundOptions::default()).unwrap();
        (g.best, g.ambiguous)
    };
    assert_eq!(best("the second bowl from the left"), (1, false));
    assert_eq!(best("the first bowl from the right"), (2, false));
    assert_eq!(best("the third red bowl from the left"), (2, false));
    assert_eq!(best("the second bowl from the right"), (1, false));
    assert_eq!(best("the first bowl"), (0, false));
    // No fourth bowl: nothing matches.
    let e = parse_expression("the fourth bowl from the left").unwrap();
    assert!(ground(&views, &e, None, &GroundOptions::default()).is_err());
    // "first" as a word of sequence is no ordinal.
    let i = parse_instruction("first pick up the banana and put it in the box").unwrap();
    assert!(i.steps[0].target.nth.is_none());
}

#[test]
fn only_fillers_before_the_place_verb_let_it_lead() {
    let (c, cats, place) = read("carefully place the yellow banana inside the black bin");
    assert_eq!((c, cats), (Some(Color::Yellow), vec![Category::Banana]));
    assert_eq!(place, Some((Relation::Inside, vec![Category::Box])));
    // A wish, and "goes" or "belongs", say where it goes.
    assert_eq!(
        read("I want the white cube behind the bottle").2,
        Some((Relation::Behind, vec![Category::Bottle]))
    );
    assert_eq!(
        read("the red mug goes in the box").2,
        Some((Relation::Inside, vec![Category::Box]))
    );
    assert_eq!(read("I want the red mug").2, None);
    // An object before the verb is the pick clause's.
    let (_, cats, place) = read("take the big one and put it in the box");
    assert!(cats.is_empty());
    assert_eq!(place, Some((Relation::Inside, vec![Category::Box])));
}

/// Instructions written after the phrasing rules and without looking at how the parser
/// reads them, so that they test the rules on wording the rules were not written for. Of
/// the 30 written, 26 are here as held-out cases; "carefully place ..." is here too, but
/// the parser's fillers rule comes from it, so it is not held out. "in between" is no
/// relation of the contract and must be refused (the last check here); "I want the white
/// cube behind the bottle" (no verb) is the source of the wish rule and is tested in
/// `only_fillers_before_the_place_verb_let_it_lead`.
#[test]
fn a_held_out_list_of_instructions_reads_as_meant() {
    use Category::*;
    use Relation::*;
    let c = |s: &str| pickplace::world::Color::from_name(s);
    // (instruction, target colour and category, relation, reference colour and category)
    type Case = (
        &'static str,
        Option<Color>,
        Category,
        Relation,
        Option<Color>,
        Category,
    );
    let cases: [Case; 27] = [
        (
            "would you please set the green cube on top of the white box",
            c("green"),
            Block,
            OnTop,
            c("white"),
            Box,
        ),
        (
            "can you move the small red ball to the left side of the plate",
            c("red"),
            Ball,
            Left,
            None,
            Plate,
        ),
        (
            "pick the orange bottle up and place it at the rear of the brown crate",
            c("orange"),
            Bottle,
            Behind,
            c("brown"),
            Box,
        ),
        (
            "take the purple cup and put it just to the right of the bowl",
            c("purple"),
            Cup,
            Right,
            None,
            Bowl,
        ),
        (
            "grab that blue bowl and stick it in front of the mug",
            c("blue"),
            Bowl,
            InFront,
            None,
            Mug,
        ),
        (
            "put the pink block onto the large box",
            c("pink"),
            Block,
            OnTop,
            None,
            Box,
        ),
        (
            "carefully place the yellow banana inside the black bin",
            c("yellow"),
            Banana,
            Inside,
            c("black"),
            Box,
        ),
        (
            "move the white mug over to the right of the green can",
            c("white"),
            Mug,
            Right,
            c("green"),
            Can,
        ),
        (
            "hey robot, put the black ball behind the red plate please",
            c("black"),
            Ball,
            Behind,
            c("red"),
            Plate,
        ),
        (
            "place the brown cup to the left-hand side of the orange tin",
            c("brown"),
            Cup,
            Left,
            c("orange"),
            Can,
        ),
        (
            "put the red can on the far side of the blue box",
            c("red"),
            Can,
            Behind,
            c("blue"),
            Box,
        ),
        (
            "lift the green bottle, then set it down in front of the yellow bowl",
            c("green"),
            Bottle,
            InFront,
            c("yellow"),
            Bowl,
        ),
        (
            "pick up the second cup from the right and put it in the box",
            None,
            Cup,
            Inside,
            None,
            Box,
        ),
        (
            "drop the tennis ball in the container on the left",
            None,
            Ball,
            Inside,
            None,
            Bowl,
        ),
        (
            "put the biggest block on top of the plate",
            None,
            Block,
            OnTop,
            None,
            Plate,
        ),
        (
            "put the golden can to the plate's right",
            c("yellow"),
            Can,
            Right,
            None,
            Plate,
        ),
        (
            "please put the crimson ball into the big blue basket",
            c("red"),
            Ball,
            Inside,
            c("blue"),
            Box,
        ),
        (
            "put the dark green mug behind the light blue can",
            c("green"),
            Mug,
            Behind,
            c("blue"),
            Can,
        ),
        (
            "could you pick up the tallest bottle and put it in the box",
            None,
            Bottle,
            Inside,
            None,
            Box,
        ),
        (
            "take the mug that's on the left and put it in front of the bowl",
            None,
            Mug,
            InFront,
            None,
            Bowl,
        ),
        (
            "put the block that is nearest to you in the box",
            None,
            Block,
            Inside,
            None,
            Box,
        ),
        (
            "move the can which is yellow to the left of the cup",
            c("yellow"),
            Can,
            Left,
            None,
            Cup,
        ),
        (
            "put the pink ball right in front of the box",
            c("pink"),
            Ball,
            InFront,
            None,
            Box,
        ),
        (
            "set the red block down on the green plate",
            c("red"),
            Block,
            OnTop,
            c("green"),
            Plate,
        ),
        (
            "toss the yellow ball into the brown box",
            c("yellow"),
            Ball,
            Inside,
            c("brown"),
            Box,
        ),
        (
            "slide the blue block next to the red mug",
            c("blue"),
            Block,
            Left,
            c("red"),
            Mug,
        ),
        (
            "put the black mug close to the white plate",
            c("black"),
            Mug,
            Left,
            c("white"),
            Plate,
        ),
    ];
    for (s, color, cat, rel, rcolor, rcat) in cases {
        let i = parse_instruction(s).unwrap_or_else(|e| panic!("`{s}`: {e}"));
        let st = &i.steps[0];
        assert_eq!(st.target.color, color, "`{s}`");
        assert!(
            st.target.categories.contains(&cat),
            "`{s}`: {:?}",
            st.target
        );
        let (r, e) = st
            .place
            .as_ref()
            .unwrap_or_else(|| panic!("`{s}`: no place"));
        assert_eq!((*r, e.color), (rel, rcolor), "`{s}`");
        assert!(e.categories.contains(&rcat), "`{s}`: {e:?}");
    }
    // Not a relation of the contract: refused, never guessed.
    assert!(parse_instruction("place the cup in between the two bowls").is_err());
}

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    /// Words the parser's rules look at, and some it does not know.
    const WORDS: [&str; 48] = [
        "put",
        "the",
        "red",
        "mug",
        "in",
        "back",
        "of",
        "to",
        "left",
        "right",
        "side",
        "hand",
        "bowl's",
        "beside",
        "next",
        "close",
        "near",
        "by",
        "on",
        "top",
        "over",
        "above",
        "that",
        "is",
        "which",
        "it",
        "and",
        "then",
        "far",
        "second",
        "from",
        "biggest",
        "one",
        "could",
        "you",
        "carefully",
        "want",
        "goes",
        ",",
        ".",
        "front",
        "at",
        "rear",
        "this",
        "can",
        "glorp",
        "no",
        "yes",
    ];

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Any sequence of these words parses or fails with a typed error, never a panic;
        /// a parsed instruction has steps, each naming something to pick.
        #[test]
        fn word_salad_never_panics(ws in proptest::collection::vec(0..WORDS.len(), 0..14)) {
            let s: String = ws.iter().map(|&k| WORDS[k]).collect::<Vec<_>>().join(" ");
            if let Ok(i) = parse_instruction(&s) {
                prop_assert!(!i.steps.is_empty());
                for st in &i.steps {
                    prop_assert!(!st.target.is_empty(), "`{}`", s);
                }
            }
            let _ = parse_expression(&s);
            let _ = parse_reply(&s);
        }

        /// Arbitrary text too.
        #[test]
        fn any_text_never_panics(s in "\\PC{0,80}") {
            let _ = parse_instruction(&s);
            let _ = parse_expression(&s);
            let _ = parse_reply(&s);
        }
    }
}

#[test]
fn a_later_object_shares_the_place_or_the_verb_and_a_source_is_no_head_noun() {
    let i = parse_instruction(
        "pick up the red mug and put it in the blue box, and the green cup next to it",
    )
    .unwrap();
    assert_eq!(i.steps.len(), 2);
    assert_eq!(
        i.steps[0].place.as_ref().unwrap().1.categories,
        vec![Category::Box]
    );
    assert_eq!(i.steps[1].target.categories, vec![Category::Cup]);
    assert!(i.steps[1].beside);
    // A verbless object goes where the one before it went.
    let i = parse_instruction("put the red mug in the box and then the green cup").unwrap();
    assert_eq!(i.steps.len(), 2);
    assert_eq!(i.steps[1].place, i.steps[0].place);
    // ... but "then pick up the cup" is a pick.
    let i = parse_instruction("put the red mug in the box, then pick up the green cup").unwrap();
    assert!(i.steps[1].place.is_none());
    let (_, cats, place) = read("take the cup off the plate and put it in the bowl");
    assert_eq!(cats, vec![Category::Cup]);
    assert_eq!(place, Some((Relation::Inside, vec![Category::Bowl])));
    let (_, cats, _) = read("move the cup from the red box to the left of the bowl");
    assert_eq!(cats, vec![Category::Cup]);
    let e = parse_instruction("put the cup back on the plate")
        .unwrap()
        .steps[0]
        .target
        .clone();
    assert!(e.locations.is_empty(), "{e:?}");
    assert_eq!(
        read("put the cup a bit further to the left of the bowl").2,
        Some((Relation::Left, vec![Category::Bowl]))
    );
    // "From the left" still counts an ordinal.
    let e = parse_expression("the second cup from the left").unwrap();
    assert_eq!(e.nth, Some((2, Location::Left)));
}
