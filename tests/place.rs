//! Placement: every relation as the contract defines it, the held object's full extent,
//! infeasible requests reported as such, and a property test over generated scenes.

use nalgebra::Vector3;
use pickplace::place::{
    Body, GeometricPrior, PlaceError, PlaceOptions, PlaceScene, PlaceStatus, Relation, place,
    placement_valid, relation_holds,
};
use pickplace::world::scenes::random_scene;
use pickplace::world::{Category, Scene};
use proptest::prelude::*;

fn scene() -> Scene {
    Scene::from_json(include_str!("../examples/data/scene.json")).unwrap()
}

/// `place` with the geometric prior and default options, which must not fail.
fn place_with_prior(
    ps: &PlaceScene,
    held: usize,
    rel: Relation,
    reference: usize,
) -> pickplace::place::PlaceResult {
    place(
        ps,
        held,
        rel,
        reference,
        &GeometricPrior::default(),
        &PlaceOptions::default(),
    )
    .unwrap()
}

#[test]
fn every_relation_is_solved_and_holds() {
    let s = scene();
    let ps = PlaceScene::from_scene(&s);
    let (can, bowl) = (ps.index("can").unwrap(), ps.index("bowl").unwrap());
    for rel in Relation::ALL {
        let r = place_with_prior(&ps, can, rel, bowl);
        if rel == Relation::OnTop {
            // A can does not span the bowl's opening: nothing to rest on.
            assert_eq!(r.status, PlaceStatus::NoSupport);
            assert!(r.placements.is_empty());
            continue;
        }
        assert_eq!(r.status, PlaceStatus::Solved, "{rel:?}");
        let p = &r.placements[0];
        assert!(
            relation_holds(rel, &ps.objects[bowl].body, &p.body, ps.objects[bowl].wall),
            "{rel:?}"
        );
        assert!(placement_valid(&ps, can, rel, bowl, &p.body));
        // Independent of the library: the scene with the can moved there validates.
        let mut moved = s.clone();
        moved.objects[can].xyz = [p.body.centre.x, p.body.centre.y, p.body.centre.z];
        moved.objects[can].yaw = p.body.yaw;
        assert!(moved.validate().is_ok(), "{rel:?}: {:?}", moved.validate());
    }
}

#[test]
fn a_large_box_left_of_a_small_one_does_not_overlap_it() {
    // The seed paper's failure case: a big box placed left of a small one.
    let mut s = scene();
    s.objects[0].category = Category::Box;
    s.objects[0].size = [0.24, 0.22, 0.1];
    s.objects[0].xyz = [0.75, -0.45, 0.77];
    let ps = PlaceScene::from_scene(&s);
    let mug = ps.index("mug").unwrap();
    let r = place_with_prior(&ps, 0, Relation::Left, mug);
    assert_eq!(r.status, PlaceStatus::Solved);
    let p = &r.placements[0].body;
    for (k, o) in ps.objects.iter().enumerate() {
        if k != 0 {
            assert!(!o.body.overlaps(p, 0.0), "overlaps {}", o.id);
        }
    }
}

#[test]
fn impossible_requests_are_refused_with_the_reason() {
    let s = scene();
    let ps = PlaceScene::from_scene(&s);
    let (can, mug, bowl) = (
        ps.index("can").unwrap(),
        ps.index("mug").unwrap(),
        ps.index("bowl").unwrap(),
    );
    assert!(matches!(
        place(
            &ps,
            can,
            Relation::Inside,
            mug,
            &GeometricPrior::default(),
            &PlaceOptions::default()
        ),
        Err(PlaceError::NotAContainer { .. })
    ));
    assert!(matches!(
        place(
            &ps,
            can,
            Relation::Left,
            can,
            &GeometricPrior::default(),
            &PlaceOptions::default()
        ),
        Err(PlaceError::SelfReference(_))
    ));
    // Something bigger than the bowl does not go inside it.
    let mut big = s.clone();
    big.objects[can].size = [0.3, 0.3, 0.1];
    let ps = PlaceScene::from_scene(&big);
    let r = place_with_prior(&ps, can, Relation::Inside, bowl);
    assert_eq!(r.status, PlaceStatus::TooLarge);
    assert!(r.placements.is_empty());
    // Right of an object at the table's right edge: no room.
    let mut edge = s.clone();
    edge.objects[2].xyz = [0.8, -0.66, 0.77];
    edge.objects[2].yaw = 0.0;
    let ps = PlaceScene::from_scene(&edge);
    let r = place_with_prior(&ps, can, Relation::Right, 2);
    assert_eq!(r.status, PlaceStatus::NoRoom);
}

#[test]
fn bad_geometry_is_an_error() {
    let mut ps = PlaceScene::from_scene(&scene());
    ps.objects[1].body.size.x = f64::NAN;
    assert!(matches!(
        place(
            &ps,
            0,
            Relation::Left,
            2,
            &GeometricPrior::default(),
            &PlaceOptions::default()
        ),
        Err(PlaceError::InvalidGeometry(_))
    ));
}

#[test]
fn relations_follow_the_contract_text() {
    let r = Body {
        centre: Vector3::new(0.8, 0.0, 0.77),
        size: Vector3::new(0.1, 0.1, 0.1),
        yaw: 0.0,
    };
    let at = |x: f64, y: f64| Body {
        centre: Vector3::new(x, y, 0.75),
        size: Vector3::new(0.06, 0.06, 0.06),
        yaw: 0.0,
    };
    assert!(relation_holds(Relation::Left, &r, &at(0.8, 0.09), 0.0));
    assert!(
        !relation_holds(Relation::Left, &r, &at(0.8, 0.07), 0.0),
        "touching is not left of"
    );
    assert!(
        !relation_holds(Relation::Left, &r, &at(0.95, 0.2), 0.0),
        "too far behind"
    );
    assert!(relation_holds(Relation::Behind, &r, &at(0.89, 0.0), 0.0));
    assert!(relation_holds(Relation::InFront, &r, &at(0.71, 0.02), 0.0));
    assert!(relation_holds(Relation::Right, &r, &at(0.8, -0.09), 0.0));
    let on = Body {
        centre: Vector3::new(0.8, 0.0, 0.85),
        ..at(0.0, 0.0)
    };
    assert!(relation_holds(Relation::OnTop, &r, &on, 0.0));
    let inside = Body {
        centre: Vector3::new(0.8, 0.0, 0.75),
        ..at(0.0, 0.0)
    };
    assert!(relation_holds(Relation::Inside, &r, &inside, 0.01));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn solved_placements_are_valid(seed in 0u64..10_000, rel_i in 0usize..6, pick in 0usize..6) {
        let s = random_scene(seed, 0.03);
        let ps = PlaceScene::from_scene(&s);
        let n = ps.objects.len();
        let held = pick % n;
        let rel = Relation::ALL[rel_i];
        let reference = (held + 1) % n;
        match place(&ps, held, rel, reference, &GeometricPrior::default(), &PlaceOptions::default()) {
            Ok(r) => {
                for p in &r.placements {
                    prop_assert!(placement_valid(&ps, held, rel, reference, &p.body));
                    prop_assert!((0.0..=1.0).contains(&p.probability));
                }
                prop_assert_eq!(r.status == PlaceStatus::Solved, !r.placements.is_empty());
            }
            Err(PlaceError::NotAContainer { .. }) => prop_assert!(rel == Relation::Inside),
            Err(e) => prop_assert!(false, "{e}"),
        }
    }
}

#[test]
fn growing_the_boxes_for_safety_never_loosens_a_relation() {
    // A can beside a box seen 2 cm larger than it is: beside the grown box by x, but not
    // aligned with the box as seen.
    let s = scene();
    let mut ps = PlaceScene::from_scene(&s);
    let (can, bowl) = (ps.index("can").unwrap(), ps.index("bowl").unwrap());
    let r = ps.objects[bowl].body;
    let held = ps.objects[can].body;
    let sx = r.aabb_size().x.min(r.size.x);
    let p = Body {
        centre: Vector3::new(
            r.centre.x + sx + 0.01,
            r.centre.y + 0.5 * (r.aabb_size().y + held.aabb_size().y) + 0.03,
            held.centre.z,
        ),
        ..held
    };
    ps.objects[can].body = p;
    ps.objects[bowl].body.size += Vector3::new(0.04, 0.04, 0.0);
    assert!(relation_holds(
        Relation::Left,
        &ps.objects[bowl].body,
        &p,
        0.0
    ));
    assert!(placement_valid(&ps, can, Relation::Left, bowl, &p));
    ps.objects[bowl].grown = 0.04;
    assert!(!placement_valid(&ps, can, Relation::Left, bowl, &p));
    // And the optimiser keeps to the box as seen.
    ps.objects[can].body = held;
    let out = place_with_prior(&ps, can, Relation::Left, bowl);
    let seen = ps.objects[bowl].body.shrunk(0.04);
    for pl in &out.placements {
        assert!(relation_holds(Relation::Left, &seen, &pl.body, 0.0));
        assert!(relation_holds(
            Relation::Left,
            &ps.objects[bowl].body,
            &pl.body,
            0.0
        ));
    }
}

#[test]
fn a_box_wider_than_the_object_never_loosens_an_alignment() {
    // The bowl seen as a box 1.35 times its width (a footprint whose principal axes are ill
    // defined): a can aligned with that box but not with the bowl's narrowest side is not
    // left of it, and the optimiser keeps to the narrowest side.
    let s = scene();
    let mut ps = PlaceScene::from_scene(&s);
    let (can, bowl) = (ps.index("can").unwrap(), ps.index("bowl").unwrap());
    let r = ps.objects[bowl].body;
    let held = ps.objects[can].body;
    let narrowest = r.size.x.min(r.size.y);
    ps.objects[bowl].body.size.x *= 1.35;
    ps.objects[bowl].body.size.y *= 1.35;
    let wide = ps.objects[bowl].body;
    let p = Body {
        centre: Vector3::new(
            r.centre.x + narrowest + 0.01,
            r.centre.y + 0.5 * (wide.aabb_size().y + held.aabb_size().y) + 0.03,
            held.centre.z,
        ),
        ..held
    };
    assert!(placement_valid(&ps, can, Relation::Left, bowl, &p));
    ps.objects[bowl].narrowest = Some(narrowest);
    assert!(!placement_valid(&ps, can, Relation::Left, bowl, &p));
    let out = place_with_prior(&ps, can, Relation::Left, bowl);
    assert!(!out.placements.is_empty());
    let limit = narrowest.max(held.aabb_size().x.min(held.size.x));
    for pl in &out.placements {
        assert!((pl.body.centre.x - r.centre.x).abs() < limit, "{pl:?}");
        assert!(relation_holds(Relation::Left, &wide, &pl.body, 0.0));
    }
}

#[test]
fn on_top_needs_a_top_that_holds_it() {
    let scene = |held: &str, reference: &str| {
        Scene::from_json(&format!(
            r#"{{"table": {{"size": [0.9, 1.4, 0.04], "xyz": [0.95, 0.0, 0.70]}},
            "objects": [{held}, {reference}], "state": {{}}}}"#
        ))
        .unwrap()
    };
    let can = r#"{"id": "p", "category": "can", "color": "red", "size": [0.07, 0.07, 0.12], "xyz": [0.7, 0.3, 0.78]}"#;
    let tray = r#"{"id": "p", "category": "box", "color": "red", "size": [0.22, 0.22, 0.05], "xyz": [0.7, 0.3, 0.745]}"#;
    let block = r#"{"id": "r", "category": "block", "color": "blue", "size": [0.08, 0.08, 0.06], "xyz": [0.8, 0.0, 0.75]}"#;
    let ball = r#"{"id": "r", "category": "ball", "color": "blue", "size": [0.07, 0.07, 0.07], "xyz": [0.8, 0.0, 0.755]}"#;
    let bowl = r#"{"id": "r", "category": "bowl", "color": "blue", "size": [0.15, 0.15, 0.07], "xyz": [0.8, 0.0, 0.755]}"#;
    let status = |held: &str, reference: &str| {
        let ps = PlaceScene::from_scene(&scene(held, reference));
        place_with_prior(&ps, 0, Relation::OnTop, 1).status
    };
    assert_eq!(status(can, block), PlaceStatus::Solved);
    assert_eq!(status(can, ball), PlaceStatus::NoSupport);
    assert_eq!(status(can, bowl), PlaceStatus::NoSupport);
    // A tray wider than the bowl rests on its rim.
    assert_eq!(status(tray, bowl), PlaceStatus::Solved);
}

#[test]
fn things_go_into_a_bowl_at_its_centre() {
    // A bowl is a hemisphere inside: off its centre an object slides and tilts.
    let s = scene();
    let mut ps = PlaceScene::from_scene(&s);
    let (can, bowl) = (ps.index("can").unwrap(), ps.index("bowl").unwrap());
    // A wide bowl and a thin can: room to be off the centre.
    ps.objects[bowl].body.size.x = 0.26;
    ps.objects[bowl].body.size.y = 0.26;
    ps.objects[can].body.size.x = 0.04;
    ps.objects[can].body.size.y = 0.04;
    let r = place_with_prior(&ps, can, Relation::Inside, bowl);
    assert_eq!(r.status, PlaceStatus::Solved);
    for p in &r.placements {
        let off = (p.body.centre.xy() - ps.objects[bowl].body.centre.xy()).norm();
        assert!(off < 2e-3, "{off} m off the bowl's centre");
    }
}
