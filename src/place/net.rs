//! The relation network, in the manner of Spatial-RelNet: a top-down window of the table
//! centred on the reference object in, one pixelwise probability map per relation out (the
//! six of [`Relation::ALL`], in that order), for the optimiser to seed its solves from
//! ([`RelationNet`] is a [`PlacementSource`]).
//!
//! The window is [`GRID`] x [`GRID`] cells of [`CELL`] m in `base_footprint`, cell (i, j)
//! at `reference centre + ((i - (GRID-1)/2) CELL, (j - (GRID-1)/2) CELL)`, i along x. The
//! input has [`CHANNELS`] planes ([`relnet_input`]): the other objects' footprints, the
//! height of what stands there, the reference's footprint, the table, the held object's
//! extents along x and y, whether the reference is a container, and the two cell offsets.
//! The network was trained (`training/train_relnet.py`, data from `examples/relnet_data.rs`)
//! to predict where the held object's centre may go so that the contract's definition of
//! the relation holds, on the table and clear of everything else ([`relnet_labels`]).
//! `models/RELNET.md` is its model card.

use crate::onnx::{Input, Model};
use nalgebra::{Vector2, Vector3};

use super::{PlaceScene, PlacementMap, PlacementSource, Relation, relation::Body};
use crate::lang::net::NetError;

/// Cells along each side of the window.
pub const GRID: usize = 48;
/// Cell size (m): the window spans 0.96 m.
pub const CELL: f64 = 0.02;
/// Input planes.
pub const CHANNELS: usize = 9;
/// Heights and extents are given in units of this (m).
const SCALE: f64 = 0.3;

/// The world (x, y) of window cell (i, j) around `centre`.
pub fn cell_centre(centre: &Vector2<f64>, i: usize, j: usize) -> Vector2<f64> {
    let h = (GRID as f64 - 1.0) / 2.0;
    centre + Vector2::new((i as f64 - h) * CELL, (j as f64 - h) * CELL)
}

/// Whether object `k` is the held one (its box is `held`'s, wherever it stood).
fn is_held(scene: &PlaceScene, k: usize, held: &Body) -> bool {
    let b = &scene.objects[k].body;
    b.centre.xy() == held.centre.xy() && b.size == held.size
}

/// The network's input for putting `held` in relation to object `reference`: `CHANNELS`
/// planes of `GRID` x `GRID` values, plane-major, rows along x (`[c][i][j]`).
///
/// # Examples
/// ```
/// use pickplace::place::{PlaceScene, net::{relnet_input, CHANNELS, GRID}};
/// use pickplace::world::scenes::random_scene;
/// let ps = PlaceScene::from_scene(&random_scene(1, 0.03));
/// let x = relnet_input(&ps, &ps.objects[0].body, 1);
/// assert_eq!(x.len(), CHANNELS * GRID * GRID);
/// // The reference's footprint covers the window's centre.
/// assert_eq!(x[2 * GRID * GRID + (GRID / 2) * GRID + GRID / 2], 1.0);
/// ```
pub fn relnet_input(scene: &PlaceScene, held: &Body, reference: usize) -> Vec<f32> {
    let n = GRID * GRID;
    let mut x = vec![0f32; CHANNELS * n];
    let r = &scene.objects[reference];
    let c = r.body.centre.xy();
    // The held object's world-aligned footprint extents.
    let (s, co) = held.yaw.sin_cos();
    let ex = (held.size.x * co).abs() + (held.size.y * s).abs();
    let ey = (held.size.x * s).abs() + (held.size.y * co).abs();
    let container = r.is_container() as u8 as f32;
    let h = (GRID as f64 - 1.0) / 2.0;
    for i in 0..GRID {
        for j in 0..GRID {
            let p = cell_centre(&c, i, j);
            let k = i * GRID + j;
            let mut height = 0.0f64;
            for (o, obj) in scene.objects.iter().enumerate() {
                if is_held(scene, o, held) && o != reference {
                    continue;
                }
                if obj.body.footprint_contains(p.x, p.y, 0.0) {
                    height = height.max(obj.body.top() - scene.table_top);
                    if o == reference {
                        x[2 * n + k] = 1.0;
                    } else {
                        x[k] = 1.0;
                    }
                }
            }
            x[n + k] = (height / SCALE) as f32;
            let on_table = p.x >= scene.table_min.x
                && p.x <= scene.table_max.x
                && p.y >= scene.table_min.y
                && p.y <= scene.table_max.y;
            x[3 * n + k] = on_table as u8 as f32;
            x[4 * n + k] = (ex / SCALE) as f32;
            x[5 * n + k] = (ey / SCALE) as f32;
            x[6 * n + k] = container;
            x[7 * n + k] = ((i as f64 - h) / (GRID as f64 / 2.0)) as f32;
            x[8 * n + k] = ((j as f64 - h) / (GRID as f64 / 2.0)) as f32;
        }
    }
    x
}

/// The height at which `held`'s centre sits for `rel` to `reference`.
fn centre_z(scene: &PlaceScene, held: &Body, rel: Relation, reference: usize) -> f64 {
    let r = &scene.objects[reference].body;
    match rel {
        Relation::OnTop => r.top() + held.size.z / 2.0,
        Relation::Inside => r.bottom() + 0.01 + held.size.z / 2.0,
        _ => scene.table_top + held.size.z / 2.0,
    }
}

/// The training target: for each relation (in [`Relation::ALL`] order) and window cell, 1
/// where `held` (object `held_index`, at its yaw) centred on the cell is a valid placement
/// ([`super::placement_valid`]), else 0. `[rel][i][j]`.
pub fn relnet_labels(scene: &PlaceScene, held_index: usize, reference: usize) -> Vec<u8> {
    let held = scene.objects[held_index].body;
    let c = scene.objects[reference].body.centre.xy();
    let mut y = vec![0u8; Relation::ALL.len() * GRID * GRID];
    for (ri, rel) in Relation::ALL.iter().enumerate() {
        if *rel == Relation::Inside && !scene.objects[reference].is_container() {
            continue;
        }
        let z = centre_z(scene, &held, *rel, reference);
        for i in 0..GRID {
            for j in 0..GRID {
                let p = cell_centre(&c, i, j);
                let b = Body {
                    centre: Vector3::new(p.x, p.y, z),
                    ..held
                };
                if super::placement_valid(scene, held_index, *rel, reference, &b) {
                    y[(ri * GRID + i) * GRID + j] = 1;
                }
            }
        }
    }
    y
}

/// The relation network, ready to run with `tract-onnx` (or ONNX Runtime, the `ort`
/// feature).
#[derive(Clone)]
pub struct RelationNet {
    model: std::sync::Arc<Model>,
}

impl std::fmt::Debug for RelationNet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RelationNet")
    }
}

/// The committed model.
const MODEL: &[u8] = include_bytes!("../../models/relnet.onnx");

impl RelationNet {
    /// Loads a network from ONNX bytes (input `[1, CHANNELS, GRID, GRID]` f32, output
    /// `[1, 6, GRID, GRID]` probabilities).
    ///
    /// # Examples
    /// ```
    /// use pickplace::place::net::RelationNet;
    /// assert!(RelationNet::from_bytes(b"not onnx").is_err());
    /// ```
    pub fn from_bytes(model: &[u8]) -> Result<RelationNet, NetError> {
        let model = Model::tract(model, &[Input::F32(&[1, CHANNELS, GRID, GRID], &[])])
            .map_err(NetError::Load)?;
        Ok(RelationNet {
            model: std::sync::Arc::new(model),
        })
    }

    /// Loads a network to run with ONNX Runtime (the `ort` feature; the library is loaded
    /// at run time from `ORT_DYLIB_PATH`).
    #[cfg(feature = "ort")]
    pub fn from_bytes_ort(model: &[u8]) -> Result<RelationNet, NetError> {
        let model = Model::ort(model).map_err(NetError::Load)?;
        Ok(RelationNet {
            model: std::sync::Arc::new(model),
        })
    }

    /// The committed network under ONNX Runtime (see [`RelationNet::from_bytes_ort`]).
    #[cfg(feature = "ort")]
    pub fn pr2_ort() -> Result<RelationNet, NetError> {
        RelationNet::from_bytes_ort(MODEL)
    }

    /// Which runtime runs it: `"tract"` or `"onnxruntime"`.
    pub fn runtime(&self) -> &'static str {
        self.model.runtime()
    }

    /// The committed network (`models/relnet.onnx`).
    pub fn pr2() -> RelationNet {
        RelationNet::from_bytes(MODEL).expect("the committed relation network loads")
    }

    /// The six maps (`[rel][i][j]`, probabilities) for an input from [`relnet_input`].
    pub fn run(&self, input: &[f32]) -> Result<Vec<f32>, NetError> {
        if input.len() != CHANNELS * GRID * GRID {
            return Err(NetError::Run(format!(
                "the input has {} values, not {}",
                input.len(),
                CHANNELS * GRID * GRID
            )));
        }
        let mut out = self
            .model
            .run(&[Input::F32(&[1, CHANNELS, GRID, GRID], input)])
            .map_err(NetError::Run)?;
        out.pop()
            .ok_or_else(|| NetError::Run("the network gave no output".to_owned()))
    }

    /// The map for one relation over its window (`[i][j]`).
    pub fn window(
        &self,
        scene: &PlaceScene,
        held: &Body,
        rel: Relation,
        reference: usize,
    ) -> Result<Vec<f32>, NetError> {
        let out = self.run(&relnet_input(scene, held, reference))?;
        let ri = Relation::ALL
            .iter()
            .position(|r| *r == rel)
            .expect("one of the six");
        Ok(out[ri * GRID * GRID..(ri + 1) * GRID * GRID].to_vec())
    }
}

impl PlacementSource for RelationNet {
    /// The network's map, resampled onto a 1 cm grid over the table (zero outside the
    /// window, or everywhere if the network fails to run).
    fn map(
        &self,
        scene: &PlaceScene,
        held: &Body,
        rel: Relation,
        reference: usize,
    ) -> PlacementMap {
        let mut m = PlacementMap::over_table(scene, 0.01);
        let Ok(w) = self.window(scene, held, rel, reference) else {
            return m;
        };
        let c = scene.objects[reference].body.centre.xy();
        let h = (GRID as f64 - 1.0) / 2.0;
        for iy in 0..m.ny {
            for ix in 0..m.nx {
                let p = m.centre(ix, iy);
                let f = (p - c) / CELL + Vector2::repeat(h);
                if f.x < 0.0 || f.y < 0.0 || f.x > h * 2.0 || f.y > h * 2.0 {
                    continue;
                }
                let (i, j) = (f.x.floor() as usize, f.y.floor() as usize);
                let (i1, j1) = ((i + 1).min(GRID - 1), (j + 1).min(GRID - 1));
                let (tx, ty) = (f.x - i as f64, f.y - j as f64);
                let v = |a: usize, b: usize| w[a * GRID + b] as f64;
                m.values[iy * m.nx + ix] = (1.0 - tx) * ((1.0 - ty) * v(i, j) + ty * v(i, j1))
                    + tx * ((1.0 - ty) * v(i1, j) + ty * v(i1, j1));
            }
        }
        m.normalize();
        m
    }
}

/// The relation network with the geometric prior as its fallback: the network's map, unless
/// its best cell is not a valid placement of the held object ([`super::placement_valid`]),
/// then the prior's.
///
/// # Examples
/// ```
/// use pickplace::place::net::NetOrPrior;
/// use pickplace::place::{place, PlaceOptions, PlaceScene, PlaceStatus, Relation};
/// use pickplace::world::scenes::random_scene;
/// let ps = PlaceScene::from_scene(&random_scene(5, 0.03));
/// let r = place(&ps, 0, Relation::Left, 1, &NetOrPrior::pr2(), &PlaceOptions::default()).unwrap();
/// assert_eq!(r.status, PlaceStatus::Solved);
/// assert!(pickplace::place::placement_valid(&ps, 0, Relation::Left, 1, &r.placements[0].body));
/// ```
#[derive(Debug, Clone)]
pub struct NetOrPrior {
    /// The network.
    pub net: RelationNet,
    /// The fallback.
    pub prior: super::GeometricPrior,
}

impl NetOrPrior {
    /// The committed network and the default prior.
    pub fn pr2() -> NetOrPrior {
        NetOrPrior {
            net: RelationNet::pr2(),
            prior: super::GeometricPrior::default(),
        }
    }
}

impl PlacementSource for NetOrPrior {
    fn map(
        &self,
        scene: &PlaceScene,
        held: &Body,
        rel: Relation,
        reference: usize,
    ) -> PlacementMap {
        let m = self.net.map(scene, held, rel, reference);
        let held_index = (0..scene.objects.len()).find(|&k| is_held(scene, k, held));
        let valid = match (m.best(), held_index) {
            (Some(c), Some(h)) => {
                let b = Body {
                    centre: Vector3::new(c.x, c.y, held.centre.z),
                    ..*held
                };
                super::placement_valid(scene, h, rel, reference, &b)
            }
            _ => false,
        };
        if valid {
            m
        } else {
            self.prior.map(scene, held, rel, reference)
        }
    }
}
