//! The speaker network under tract reproduces PyTorch (`models/speaker_fixtures.json`,
//! written by `training/train_speaker.py`): decoding steps to 1e-4 and the beam search's
//! expressions; and its re-ranked descriptions name the described object.

use pickplace::lang::features::truth_views;
use pickplace::lang::ground::{GroundOptions, ground};
use pickplace::lang::net::OBJECT_FEATURES;
use pickplace::lang::speaker::{BEAM, HIDDEN, Speaker, generate};
use serde::Deserialize;

#[derive(Deserialize)]
struct Step {
    features: Vec<Vec<f32>>,
    word: Vec<i64>,
    h: Vec<Vec<f32>>,
    c: Vec<Vec<f32>>,
    logp: Vec<Vec<f32>>,
    h_out: Vec<Vec<f32>>,
    c_out: Vec<Vec<f32>>,
}

#[derive(Deserialize)]
struct Beam {
    logp: f64,
    text: String,
}

#[derive(Deserialize)]
struct BeamCase {
    features: Vec<f32>,
    beams: Vec<Beam>,
}

#[derive(Deserialize)]
struct Fixtures {
    hidden: usize,
    steps: Vec<Step>,
    beams: Vec<BeamCase>,
}

fn fixtures() -> Fixtures {
    serde_json::from_str(include_str!("../models/speaker_fixtures.json")).expect("fixtures")
}

fn row(v: &[f32]) -> [f32; OBJECT_FEATURES] {
    v.try_into().expect("a feature row")
}

fn close(a: &[f32], b: &[f32], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= 1e-4, "{what}[{k}]: tract {x}, PyTorch {y}");
    }
}

/// One decoding step of `s` against PyTorch's outputs, to 1e-4.
fn check_step(s: &Speaker, st: &Step) {
    let feats: [[f32; OBJECT_FEATURES]; BEAM] = std::array::from_fn(|b| row(&st.features[b]));
    let words: [i64; BEAM] = st.word.clone().try_into().expect("BEAM words");
    let h: Vec<f32> = st.h.iter().flatten().copied().collect();
    let c: Vec<f32> = st.c.iter().flatten().copied().collect();
    let out = s.step(&feats, &words, &h, &c).expect("step");
    close(&out.logp, &st.logp.concat(), "logp");
    close(&out.h, &st.h_out.concat(), "h");
    close(&out.c, &st.c_out.concat(), "c");
}

#[test]
fn tract_reproduces_pytorch_decoding_steps() {
    let f = fixtures();
    assert_eq!(f.hidden, HIDDEN);
    assert!(!f.steps.is_empty());
    let s = Speaker::pr2();
    for st in &f.steps {
        check_step(s, st);
    }
}

/// ONNX Runtime (the `ort` feature, with `ORT_DYLIB_PATH` naming its library) gives the
/// PyTorch decoding steps and the same beams too.
#[cfg(feature = "ort")]
#[test]
fn onnxruntime_reproduces_pytorch_decoding_and_beams() {
    let f = fixtures();
    let s = Speaker::pr2_ort().expect("ONNX Runtime loads (set ORT_DYLIB_PATH)");
    assert_eq!(s.runtime(), "onnxruntime");
    for st in &f.steps {
        check_step(&s, st);
    }
    for case in &f.beams {
        let got = s.beams(&row(&case.features)).expect("beams");
        assert_eq!(got[0].1, case.beams[0].text);
    }
    assert!(Speaker::from_bytes_ort(b"not onnx", r#"{"words": []}"#).is_err());
}

#[test]
fn beam_search_matches_the_training_script() {
    let f = fixtures();
    assert!(f.beams.len() >= 6);
    for case in &f.beams {
        let got = Speaker::pr2().beams(&row(&case.features)).expect("beams");
        assert_eq!(got.len(), case.beams.len());
        // The best beam is the same expression; all beams agree in log-probability.
        assert_eq!(got[0].1, case.beams[0].text);
        for (g, want) in got.iter().zip(&case.beams) {
            assert!(
                (g.0 - want.logp).abs() < 1e-3,
                "{} {} vs {} {}",
                g.1,
                g.0,
                want.text,
                want.logp
            );
        }
    }
}

#[test]
fn a_bad_state_is_an_error() {
    let s = Speaker::pr2();
    let feats = [[0f32; OBJECT_FEATURES]; BEAM];
    assert!(s.step(&feats, &[0; BEAM], &[0.0; 3], &[0.0; 3]).is_err());
}

#[test]
fn generated_descriptions_name_their_object() {
    let (mut n, mut right, mut generated) = (0, 0, 0);
    for seed in 0..25 {
        let scene = pickplace::world::scenes::random_scene(500_000 + seed, 0.03);
        let views = truth_views(&scene);
        for i in 0..views.len() {
            n += 1;
            let Some(g) = generate(&views, i) else {
                continue;
            };
            generated += 1;
            assert!(g.logp < 0.0 && g.margin > 0.0);
            let back = ground(&views, &g.expr, None, &GroundOptions::default()).expect("grounds");
            if back.best == i && !back.ambiguous {
                right += 1;
            }
        }
        assert!(generate(&views, views.len()).is_none());
    }
    assert!(
        generated as f64 >= 0.9 * n as f64,
        "{generated} of {n} described by the network"
    );
    assert_eq!(
        right, generated,
        "every description the re-ranking keeps resolves"
    );
}
