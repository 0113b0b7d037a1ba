//! The learned listener under tract reproduces the PyTorch outputs on committed fixtures,
//! and grounds held-out expressions in rendered scenes.

use pickplace::lang::net::{Listener, OBJECT_FEATURES};

#[derive(serde::Deserialize)]
struct Fixture {
    text: String,
    words: Vec<i64>,
    classes: Vec<i64>,
    objects: Vec<Vec<f32>>,
    scores: Vec<f32>,
}

#[derive(serde::Deserialize)]
struct Fixtures {
    fixtures: Vec<Fixture>,
}

#[test]
fn tract_reproduces_pytorch_on_fixtures() {
    let f: Fixtures =
        serde_json::from_str(include_str!("../models/listener_fixtures.json")).expect("fixtures");
    assert!(f.fixtures.len() >= 4);
    let l = Listener::pr2();
    for fx in &f.fixtures {
        // The Rust encoding of the text matches what the exporter fed PyTorch.
        let (w, c) = l.encode(&fx.text);
        assert_eq!(w.to_vec(), fx.words, "word ids of `{}`", fx.text);
        assert_eq!(c.to_vec(), fx.classes, "classes of `{}`", fx.text);
        let rows: Vec<[f32; OBJECT_FEATURES]> = fx
            .objects
            .iter()
            .map(|r| r.as_slice().try_into().expect("feature width"))
            .collect();
        let s = l.run(&w, &c, &rows).expect("runs");
        assert_eq!(s.len(), fx.scores.len());
        for (a, b) in s.iter().zip(&fx.scores) {
            assert!(
                (a - b).abs() < 1e-4,
                "`{}`: tract {a} vs PyTorch {b}",
                fx.text
            );
        }
    }
}

/// ONNX Runtime (the `ort` feature, with `ORT_DYLIB_PATH` naming its library) gives the
/// PyTorch scores too, and the same as tract.
#[cfg(feature = "ort")]
#[test]
fn onnxruntime_reproduces_pytorch_and_tract_on_fixtures() {
    let f: Fixtures =
        serde_json::from_str(include_str!("../models/listener_fixtures.json")).expect("fixtures");
    let ort = Listener::pr2_ort().expect("ONNX Runtime loads (set ORT_DYLIB_PATH)");
    assert_eq!(ort.runtime(), "onnxruntime");
    let tract = Listener::pr2();
    for fx in &f.fixtures {
        let (w, c) = ort.encode(&fx.text);
        let rows: Vec<[f32; OBJECT_FEATURES]> = fx
            .objects
            .iter()
            .map(|r| r.as_slice().try_into().expect("feature width"))
            .collect();
        let a = ort.run(&w, &c, &rows).expect("runs");
        let b = tract.run(&w, &c, &rows).expect("runs");
        for ((x, y), z) in a.iter().zip(&b).zip(&fx.scores) {
            assert!(
                (x - z).abs() < 1e-4,
                "`{}`: onnxruntime {x} vs PyTorch {z}",
                fx.text
            );
            assert!(
                (x - y).abs() < 1e-4,
                "`{}`: onnxruntime {x} vs tract {y}",
                fx.text
            );
        }
    }
    // A bad model is a load error, not a panic.
    assert!(matches!(
        Listener::from_bytes_ort(b"not onnx", r#"{"words": ["<pad>", "<unk>"]}"#),
        Err(pickplace::lang::net::NetError::Load(_))
    ));
}

/// The listener grounds expressions in rendered, segmented scenes it never saw, in every
/// phrasing (the held-out synonyms and templates included).
#[test]
fn listener_grounds_unseen_scenes() {
    use pickplace::kinematics::Robot;
    use pickplace::lang::features::{CategoryModel, view_of, view_segments};
    use pickplace::lang::grammar::referring_expression;
    use pickplace::lang::ground::{Comprehension, GroundOptions, ground};
    use pickplace::lang::parse::parse_expression;
    use pickplace::world::camera::{Intrinsics, render};
    use pickplace::world::scenes::random_scene;
    use pickplace::world::segment::{SegmentOptions, segment_frame};
    use rand::SeedableRng;

    let robot = Robot::pr2();
    let model = CategoryModel::pr2();
    let opts = GroundOptions {
        comprehension: Comprehension::Net,
        ..GroundOptions::default()
    };
    let (mut total, mut right) = (0, 0);
    for seed in 7_000_000..7_000_012u64 {
        let scene = random_scene(seed, 0.03);
        let f = render(&scene, &robot, Intrinsics::default()).expect("render");
        let (plane, segs) = segment_frame(&f, &SegmentOptions::default());
        let views = view_segments(&f, plane.as_ref(), &segs, &model);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for t in 0..scene.objects.len() {
            let (text, unique) = referring_expression(&scene, t, false, &mut rng);
            let Some(tv) = view_of(&scene.objects[t], &views) else {
                continue;
            };
            if !unique {
                continue;
            }
            total += 1;
            let e = parse_expression(&text).expect("grammar parses");
            if ground(&views, &e, None, &opts).is_ok_and(|g| g.best == tv) {
                right += 1;
            }
        }
    }
    assert!(total >= 30, "{total} expressions");
    assert!(right as f64 >= 0.93 * total as f64, "{right} of {total}");
}
