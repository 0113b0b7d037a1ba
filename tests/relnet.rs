//! The relation network: tract reproduces the PyTorch outputs on the committed fixture, bad
//! input is an error, and on held-out scenes the map's mode is a valid placement.

use nalgebra::Vector3;
use pickplace::place::net::{CHANNELS, GRID, RelationNet, relnet_input, relnet_labels};
use pickplace::place::{Body, PlaceScene, PlacementSource, Relation, placement_valid};
use pickplace::world::scenes::random_scene;

#[derive(serde::Deserialize)]
struct Fixture {
    input: Vec<f32>,
    stride: usize,
    output: Vec<f32>,
}

#[test]
fn tract_reproduces_the_pytorch_outputs() {
    let f: Fixture = serde_json::from_str(include_str!("../models/relnet_fixtures.json")).unwrap();
    assert_eq!(f.input.len(), CHANNELS * GRID * GRID);
    let out = RelationNet::pr2().run(&f.input).unwrap();
    assert_eq!(out.len(), 6 * GRID * GRID);
    assert_matches_fixture(&f, &out);
}

/// ONNX Runtime (the `ort` feature, with `ORT_DYLIB_PATH` naming its library) gives the
/// PyTorch maps too.
#[cfg(feature = "ort")]
#[test]
fn onnxruntime_reproduces_the_pytorch_outputs() {
    let f: Fixture = serde_json::from_str(include_str!("../models/relnet_fixtures.json")).unwrap();
    let net = RelationNet::pr2_ort().expect("ONNX Runtime loads (set ORT_DYLIB_PATH)");
    assert_eq!(net.runtime(), "onnxruntime");
    let out = net.run(&f.input).unwrap();
    assert_matches_fixture(&f, &out);
    assert!(RelationNet::from_bytes_ort(b"not onnx").is_err());
}

/// The network's maps against PyTorch's sampled outputs, to 1e-4.
fn assert_matches_fixture(f: &Fixture, out: &[f32]) {
    let worst = f
        .output
        .iter()
        .enumerate()
        .map(|(k, v)| (out[k * f.stride] - v).abs())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-4, "largest difference {worst}");
}

#[test]
fn a_wrong_sized_input_is_an_error() {
    assert!(RelationNet::pr2().run(&[0.0; 10]).is_err());
}

#[test]
fn the_labels_follow_the_contract() {
    let ps = PlaceScene::from_scene(&random_scene(3, 0.03));
    let y = relnet_labels(&ps, 0, 1);
    assert_eq!(y.len(), 6 * GRID * GRID);
    // Left of the reference: every valid cell lies beyond it along +y.
    let r = ps.objects[1].body;
    for i in 0..GRID {
        for j in 0..GRID {
            if y[i * GRID + j] == 1 {
                let p = pickplace::place::net::cell_centre(&r.centre.xy(), i, j);
                assert!(p.y > r.centre.y, "{p:?}");
            }
        }
    }
    // The input marks the reference at the window's centre.
    let x = relnet_input(&ps, &ps.objects[0].body, 1);
    assert_eq!(x[2 * GRID * GRID + (GRID / 2) * GRID + GRID / 2], 1.0);
}

#[test]
fn on_held_out_scenes_the_mode_is_a_valid_placement() {
    let net = RelationNet::pr2();
    let (mut cases, mut right) = (0, 0);
    for seed in 990_000..990_040u64 {
        let ps = PlaceScene::from_scene(&random_scene(seed, 0.03));
        let held = (seed % ps.objects.len() as u64) as usize;
        let reference = (held + 1) % ps.objects.len();
        for rel in [
            Relation::Left,
            Relation::Right,
            Relation::Behind,
            Relation::InFront,
        ] {
            let h = ps.objects[held].body;
            let base = Body {
                centre: Vector3::new(h.centre.x, h.centre.y, ps.table_top + h.size.z / 2.0),
                ..h
            };
            let y = relnet_labels(&ps, held, reference);
            let ri = Relation::ALL.iter().position(|r| *r == rel).unwrap();
            if !y[ri * GRID * GRID..(ri + 1) * GRID * GRID].contains(&1) {
                continue;
            }
            cases += 1;
            let m = net.map(&ps, &base, rel, reference);
            // An empty map counts as a miss.
            let Some(c) = m.best() else { continue };
            let b = Body {
                centre: Vector3::new(c.x, c.y, base.centre.z),
                ..base
            };
            if placement_valid(&ps, held, rel, reference, &b) {
                right += 1;
            }
        }
    }
    assert!(cases >= 100, "{cases}");
    assert!(right * 100 >= cases * 90, "{right} of {cases}");
}

#[test]
fn with_the_prior_as_fallback_inside_is_found_too() {
    use pickplace::place::net::NetOrPrior;
    let both = NetOrPrior::pr2();
    let (mut cases, mut right) = (0, 0);
    for seed in 991_000..991_200u64 {
        let ps = PlaceScene::from_scene(&random_scene(seed, 0.03));
        let Some(reference) = (0..ps.objects.len()).find(|&i| ps.objects[i].is_container()) else {
            continue;
        };
        let held = (reference + 1) % ps.objects.len();
        let h = ps.objects[held].body;
        let r = ps.objects[reference].body;
        let base = Body {
            centre: Vector3::new(h.centre.x, h.centre.y, r.bottom() + 0.01 + h.size.z / 2.0),
            ..h
        };
        let y = relnet_labels(&ps, held, reference);
        let ri = 5;
        assert_eq!(Relation::ALL[ri], Relation::Inside);
        if !y[ri * GRID * GRID..(ri + 1) * GRID * GRID].contains(&1) {
            continue;
        }
        cases += 1;
        let m = both.map(&ps, &base, Relation::Inside, reference);
        let Some(c) = m.best() else { continue };
        let b = Body {
            centre: Vector3::new(c.x, c.y, base.centre.z),
            ..base
        };
        if placement_valid(&ps, held, Relation::Inside, reference, &b) {
            right += 1;
        }
    }
    assert!(cases >= 10, "{cases}");
    assert!(right * 100 >= cases * 85, "{right} of {cases}");
}
