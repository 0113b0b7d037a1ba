//! GPD-style candidate generation: local frames, hand orientations, depth and finger
//! placement search on occupancy grids of the hand's slab, antipodal test, ranking.

use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, SymmetricEigen, Translation3, UnitQuaternion, Vector3,
};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::{
    Grasp, GraspError, GraspFeatures, GraspOptions, GraspResult, GraspScorer, GraspStats,
    GripperModel, NoGraspReason,
};
use crate::collision::{PointCloud, PointGrid};

/// Grid cell of the hand-slab occupancy grids (m).
const CELL: f64 = 0.005;
const INV_CELL: f64 = 1.0 / CELL;
/// Hand-frame x range of the grids (m).
const GX0: f64 = -0.22;
const GX1: f64 = 0.11;
/// Hand-frame y half range of the grids (m).
const GY: f64 = 0.13;
// A search's runs of occupied columns fit in 64 columns.
const _: () = assert!(2.0 * GY / CELL <= 64.0);
/// Width added to the measured one for silhouette points the camera missed (m).
const SILHOUETTE: f64 = 0.004;
/// Least room between a finger and the object when the hand arrives (m).
const MIN_CLEARANCE: f64 = 0.003;

/// A body rising less than this above the table (m) and wider than the opening every way
/// is flat: nothing a parallel gripper reaches from above holds it (a plate is 0.025 m).
const FLAT_HEIGHT: f64 = 0.035;

/// Voxel of the solid estimate (m).
const SOLID_VOXEL: f64 = 0.003;
/// Free room around the fingers measured up to this many grid cells.
const MARGIN_CELLS: i64 = 2;
/// Approach depths searched past the sampled surface point (m).
const MAX_DEPTH: f64 = 0.08;
/// How far past the pads the contact test looks for the surface's shape (m).
const CONTACT_EXT: f64 = 0.012;

/// Voxel-averages points (and the matching normals), in the voxels' key order (sorted
/// by x, then y, then z index), so the result is deterministic.
fn voxelize(
    points: &[Point3<f64>],
    normals: Option<&[Vector3<f64>]>,
    voxel: f64,
) -> (Vec<Point3<f64>>, Vec<Vector3<f64>>) {
    let mut map: std::collections::HashMap<
        (i64, i64, i64),
        usize,
        crate::collision::cloud::FastHash,
    > = std::collections::HashMap::with_capacity_and_hasher(
        points.len() / 2,
        crate::collision::cloud::FastHash,
    );
    let mut acc: Vec<(Vector3<f64>, Vector3<f64>, usize)> = Vec::new();
    let mut keys: Vec<((i64, i64, i64), usize)> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let key = (
            floor_i64(p.x / voxel),
            floor_i64(p.y / voxel),
            floor_i64(p.z / voxel),
        );
        let k = *map.entry(key).or_insert_with(|| {
            acc.push((Vector3::zeros(), Vector3::zeros(), 0));
            keys.push((key, acc.len() - 1));
            acc.len() - 1
        });
        let e = &mut acc[k];
        e.0 += p.coords;
        if let Some(n) = normals {
            e.1 += n[i];
        }
        e.2 += 1;
    }
    keys.sort_unstable_by_key(|k| k.0);
    keys.iter()
        .map(|&(_, k)| {
            let (s, n, c) = &acc[k];
            (Point3::from(s / *c as f64), *n)
        })
        .unzip()
}

/// [`voxelize`] without normals, the voxels in two halves of their x index side by side:
/// each voxel's points fall in one half, in their order, and the first half's voxels come
/// first in the key order, so the averages and their order are the same.
fn voxelize_in_halves(points: &[Point3<f64>], voxel: f64) -> Vec<Point3<f64>> {
    if points.len() < 4096 {
        return voxelize(points, None, voxel).0;
    }
    let x = |p: &Point3<f64>| floor_i64(p.x / voxel);
    let mut xs: Vec<i64> = points.iter().map(x).collect();
    let mid = xs.len() / 2;
    let split = *xs.select_nth_unstable(mid).1;
    let (low, high): (Vec<Point3<f64>>, Vec<Point3<f64>>) =
        points.iter().partition(|p| x(p) < split);
    let (mut low, high) = rayon::join(
        || voxelize(&low, None, voxel).0,
        || voxelize(&high, None, voxel).0,
    );
    low.extend(high);
    low
}

/// The classes of a hand-frame point in a search's grids, one bit each in a class set:
/// the target's points in the pads' slab, the target's in the fingers' slab outside the
/// pads', other things' points in the fingers' slab, and anything in the palm's slab
/// outside the fingers'. The pads' slab lies inside the fingers', and theirs inside the
/// palm's.
const PAD_PTS: u32 = 1;
const FINGER_PTS: u32 = 2;
const OBSTACLE_PTS: u32 = 4;
const PALM_PTS: u32 = 8;
/// What each part of the hand must not meet, or (the pads) must hold.
const AT_PADS: u32 = PAD_PTS;
const AT_FINGERS: u32 = PAD_PTS | FINGER_PTS;
const AT_OBSTACLES: u32 = OBSTACLE_PTS;
const AT_PALM: u32 = PAD_PTS | FINGER_PTS | OBSTACLE_PTS | PALM_PTS;

/// Grid rows held as bits of two words per column and class.
const ROW_WORDS: usize = 2;
// The grid's rows fit in them.
const _: () = assert!((GX1 - GX0) / CELL <= (64 * ROW_WORDS) as f64);
/// Words per column: every class's.
const COLUMN_WORDS: usize = 4 * ROW_WORDS;

/// Bits `r0..r1` (`0 <= r0 < r1 <= 128`) of a two-word row set.
fn row_bits(r0: usize, r1: usize) -> [u64; ROW_WORDS] {
    let mut m = [0u64; ROW_WORDS];
    for (w, word) in m.iter_mut().enumerate() {
        let (lo, hi) = (r0.max(64 * w), r1.min(64 * (w + 1)));
        if lo < hi {
            *word = (u64::MAX >> (64 - (hi - lo))) << (lo - 64 * w);
        }
    }
    m
}

/// A search's grids: per column and point class, the set of rows with a point; and the
/// target's points per cell in the pads' slab. Only the pads' test counts points; every
/// other test asks whether a rectangle of cells holds any point of some classes, a few
/// columns' words or-ed together.
struct Grids<'a> {
    bits: &'a [u64],
    pad: &'a [u32],
    rows: i64,
    cols: i64,
}

impl Grids<'_> {
    /// Rows `r0..r1` and columns `c0..c1`, half open, clamped to the grid; `None` if empty.
    #[inline]
    fn clamp(&self, r0: i64, r1: i64, c0: i64, c1: i64) -> Option<(usize, usize, usize, usize)> {
        let (r0, r1) = (r0.clamp(0, self.rows), r1.clamp(0, self.rows));
        let (c0, c1) = (c0.clamp(0, self.cols), c1.clamp(0, self.cols));
        (r1 > r0 && c1 > c0).then_some((r0 as usize, r1 as usize, c0 as usize, c1 as usize))
    }

    /// Whether rows `r0..r1`, columns `c0..c1` hold a point of a class in `classes`.
    #[inline]
    fn any(&self, classes: u32, r0: i64, r1: i64, c0: i64, c1: i64) -> bool {
        let Some((r0, r1, c0, c1)) = self.clamp(r0, r1, c0, c1) else {
            return false;
        };
        let mut acc = [0u64; ROW_WORDS];
        for column in self.bits[c0 * COLUMN_WORDS..c1 * COLUMN_WORDS].chunks_exact(COLUMN_WORDS) {
            for class in 0..4 {
                if classes >> class & 1 == 1 {
                    for w in 0..ROW_WORDS {
                        acc[w] |= column[class * ROW_WORDS + w];
                    }
                }
            }
        }
        let m = row_bits(r0, r1);
        (acc[0] & m[0]) | (acc[1] & m[1]) != 0
    }

    /// The target's points in the pads' slab in rows `r0..r1`, columns `c0..c1`.
    fn pad_points(&self, r0: i64, r1: i64, c0: i64, c1: i64) -> u32 {
        let Some((r0, r1, c0, c1)) = self.clamp(r0, r1, c0, c1) else {
            return 0;
        };
        let cols = self.cols as usize;
        (r0..r1)
            .map(|r| self.pad[r * cols + c0..r * cols + c1].iter().sum::<u32>())
            .sum()
    }
}

/// `(p.xy() - c.xy()).norm() < r`, the square root taken only near the circle (a frame's
/// hundreds of thousands of points go through this, most of them far from it).
#[inline]
fn within_xy(p: &Point3<f64>, c: &Point3<f64>, r: f64) -> bool {
    let d = p.xy() - c.xy();
    let d2 = d.norm_squared();
    // Far inside or far outside by a margin no rounding reaches; else as written.
    if d2 > r * r * (1.0 + 1e-9) {
        false
    } else if d2 < r * r * (1.0 - 1e-9) {
        true
    } else {
        d.norm() < r
    }
}

/// `v.floor() as i64` without the libm call that baseline x86-64 makes of `floor` (the
/// grids call this millions of times per object).
#[inline]
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    t - ((t as f64) > v) as i64
}
fn row_of(x: f64) -> i64 {
    floor_i64((x - GX0) / CELL)
}
fn col_of(y: f64) -> i64 {
    floor_i64((y + GY) / CELL)
}

/// The occupancy grids of one search, kept per thread between searches.
#[derive(Default)]
struct Scratch {
    /// Per column, per point class, the rows with a point ([`Grids`]).
    bits: Vec<u64>,
    /// The target's points per cell in the pads' slab.
    pad: Vec<u32>,
    /// The pad points' exact extent across each cell, for widths finer than a cell.
    ymin: Vec<f32>,
    ymax: Vec<f32>,
    /// The target's points near the pads' slab, in the hand frame: the first `slab_len`
    /// (the buffer holds one more than the target has points, so that a point is written
    /// before the test whether it counts).
    slab: Vec<[f32; 3]>,
    slab_len: usize,
}

impl Scratch {
    /// Grids of `rows` x `cols` empty cells and an empty slab. A search empties the cells
    /// it filled when it ends, so only a grid of another size is filled anew.
    fn reset(&mut self, rows: usize, cols: usize) {
        let n = rows * cols;
        if self.pad.len() != n {
            self.bits.clear();
            self.bits.resize(cols * COLUMN_WORDS, 0);
            self.pad.clear();
            self.pad.resize(n, 0);
            self.ymin.clear();
            self.ymin.resize(n, f32::INFINITY);
            self.ymax.clear();
            self.ymax.resize(n, f32::NEG_INFINITY);
        }
        self.slab_len = 0;
    }

    /// Empties the row bits, and the window of rows `r0..r1` and columns `c0..c1` of the
    /// pads' grids (`stride` wide).
    fn clear(&mut self, stride: usize, (r0, r1): (usize, usize), (c0, c1): (usize, usize)) {
        self.bits.fill(0);
        for r in r0..r1 {
            let span = r * stride + c0..r * stride + c1;
            self.pad[span.clone()].fill(0);
            self.ymin[span.clone()].fill(f32::INFINITY);
            self.ymax[span].fill(f32::NEG_INFINITY);
        }
    }
}

/// Points in blocks of this many, each block bounded by a sphere.
const BLOCK: usize = 16;

/// The coordinate (m, each axis) of the points that fill up the last block: far beyond
/// any hand's grid.
const FILL: f32 = 1.0e4;

/// Points as three coordinate arrays in single precision, relative to an origin near
/// them: the searches' inner loop reads them once per hand, and single precision halves
/// what it reads (hand-frame coordinates need micrometres, not nanometres). The points
/// are in Morton order of 4 mm cells and cut into blocks of [`BLOCK`], each bounded by a
/// sphere: a hand's slab is a few centimetres thick, so most blocks are ruled out whole
/// by their centre. The last block is filled up with points far away, which no test of
/// a hand a metre across keeps, so every block is full and the loop over one has a fixed
/// length (which the compiler vectorises).
#[derive(Default)]
struct Soa {
    origin: Vector3<f64>,
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// Per block: its bounding sphere's centre and radius.
    blocks: Vec<[f32; 4]>,
}

/// Spreads the low 21 bits of `v` to every third bit.
fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    (x | x << 2) & 0x1249249249249249
}

impl Soa {
    fn new(points: &[Point3<f64>], origin: Vector3<f64>) -> Soa {
        let mut s = Soa {
            origin,
            ..Soa::default()
        };
        // 4 mm cells, offset by 2^20 so that every index is positive in its 21 bits.
        let cell = |v: f64| (v / 0.004 + 1048576.0).clamp(0.0, 2097151.0) as u64;
        let mut order: Vec<(u64, usize)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let d = p.coords - origin;
                let key = spread3(cell(d.x)) | spread3(cell(d.y)) << 1 | spread3(cell(d.z)) << 2;
                (key, i)
            })
            .collect();
        order.sort_unstable();
        for &(_, i) in &order {
            let d = points[i].coords - origin;
            s.x.push(d.x as f32);
            s.y.push(d.y as f32);
            s.z.push(d.z as f32);
        }
        let n = s.x.len();
        for b in (0..n).step_by(BLOCK) {
            let e = (b + BLOCK).min(n);
            let m = (e - b) as f32;
            let c = [
                s.x[b..e].iter().sum::<f32>() / m,
                s.y[b..e].iter().sum::<f32>() / m,
                s.z[b..e].iter().sum::<f32>() / m,
            ];
            let r2 = (b..e)
                .map(|i| {
                    (s.x[i] - c[0]).powi(2) + (s.y[i] - c[1]).powi(2) + (s.z[i] - c[2]).powi(2)
                })
                .fold(0.0f32, f32::max);
            // A little slack for the rounding of the centre's hand-frame coordinates.
            s.blocks.push([c[0], c[1], c[2], r2.sqrt() + 1e-4]);
        }
        let padded = s.blocks.len() * BLOCK;
        for v in [&mut s.x, &mut s.y, &mut s.z] {
            v.resize(padded, FILL);
        }
        s
    }
}

/// A hand's grid and slabs in single precision: what binning points needs.
struct Binner {
    /// The hand's axes in the world frame.
    ax: [f32; 3],
    ay: [f32; 3],
    az: [f32; 3],
    palm_z: f32,
    finger_z: f32,
    pad_z: f32,
    /// The contact test's region: half its thickness, and its extent along the approach.
    cz: f32,
    cx0: f32,
    cx1: f32,
    /// The grid's extent and the inverse of its cell.
    gx0: f32,
    gx1: f32,
    gy: f32,
    inv: f32,
    last_row: f32,
    last_col: f32,
    cols: usize,
}

impl Binner {
    /// Counts `pts` (the target's when `SOLID`, else the obstacles') into the grids of
    /// `scratch` for a hand at `p`, widening `win` (first and last row, first and last
    /// column) to the cells the target's points in the pads' slab fell in: the points in
    /// the fingers' slab, or when `OUTER` those in the rest of the palm's (which only the
    /// palm's test and the contact test read, so a search bins them only once some
    /// placement has passed the fingers' tests).
    ///
    /// A block at a time: its bounding sphere against the grid's slab first, then its
    /// points into hand-frame coordinates, through the same test and to their cells
    /// (arithmetic the compiler vectorises), and the points kept, one set bit of a mask at
    /// a time, counted into their cells. The counts do not depend on the order.
    #[inline(always)]
    fn bin<const SOLID: bool, const OUTER: bool>(
        &self,
        pts: &Soa,
        p: &Vector3<f64>,
        scratch: &mut Scratch,
        win: &mut [u32; 4],
    ) {
        let o = p - pts.origin;
        let (px, py, pz) = (o.x as f32, o.y as f32, o.z as f32);
        let Scratch {
            bits,
            pad,
            ymin,
            ymax,
            slab,
            slab_len,
        } = scratch;
        let (ax, ay, az) = (self.ax, self.ay, self.az);
        let (gx0, gx1, gy, inv) = (self.gx0, self.gx1, self.gy, self.inv);
        let (palm_z, finger_z, pad_z) = (self.palm_z, self.finger_z, self.pad_z);
        let (cz, cx0, cx1) = (self.cz, self.cx0, self.cx1);
        let cols = self.cols;
        let mut n = *slab_len;
        let [mut r0, mut r1, mut c0, mut c1] = *win;
        let (mut hx, mut hy, mut hz) = ([0f32; BLOCK], [0f32; BLOCK], [0f32; BLOCK]);
        let (mut row, mut col) = ([0u32; BLOCK], [0u32; BLOCK]);
        for (bi, b) in pts.blocks.iter().enumerate() {
            let d = [b[0] - px, b[1] - py, b[2] - pz];
            let bz = d[0] * az[0] + d[1] * az[1] + d[2] * az[2];
            let bx = d[0] * ax[0] + d[1] * ax[1] + d[2] * ax[2];
            let by = d[0] * ay[0] + d[1] * ay[1] + d[2] * ay[2];
            let r = b[3];
            // The inner slab is the fingers' (a block wholly outside it is ruled out), the
            // outer the rest of the palm's (a block wholly inside the fingers' is).
            let outside = if OUTER {
                bz.abs() > palm_z + r || bz.abs() + r < finger_z
            } else {
                bz.abs() > finger_z + r
            };
            if outside || bx < gx0 - r || bx >= gx1 + r || by.abs() >= gy + r {
                continue;
            }
            let base = bi * BLOCK;
            let (xs, ys, zs) = (
                &pts.x[base..base + BLOCK],
                &pts.y[base..base + BLOCK],
                &pts.z[base..base + BLOCK],
            );
            let (mut mask, mut pads) = (0u32, 0u32);
            for l in 0..BLOCK {
                let d = [xs[l] - px, ys[l] - py, zs[l] - pz];
                hz[l] = d[0] * az[0] + d[1] * az[1] + d[2] * az[2];
                hx[l] = d[0] * ax[0] + d[1] * ax[1] + d[2] * ax[2];
                hy[l] = d[0] * ay[0] + d[1] * ay[1] + d[2] * ay[2];
                let in_slab = if OUTER {
                    (hz[l].abs() > finger_z) & (hz[l].abs() <= palm_z)
                } else {
                    hz[l].abs() <= finger_z
                };
                let keep = in_slab & (hx[l] >= gx0) & (hx[l] < gx1) & (hy[l].abs() < gy);
                mask |= u32::from(keep) << l;
                pads |= u32::from(keep & (hz[l].abs() <= pad_z)) << l;
                // A kept point's offsets are positive: truncation is the floor, and a
                // product spares the division. Clamping first to the last cell is taking
                // the last cell after truncating.
                let (fr, fc) = (
                    ((hx[l] - gx0) * inv).max(0.0).min(self.last_row),
                    ((hy[l] + gy) * inv).max(0.0).min(self.last_col),
                );
                // SAFETY: `max` and `min` return their other operand where one is NaN, so
                // both values lie in `[0, last]` (at most 65), which an `i32` holds.
                (row[l], col[l]) = unsafe {
                    (
                        fr.to_int_unchecked::<i32>() as u32,
                        fc.to_int_unchecked::<i32>() as u32,
                    )
                };
            }
            // The target's points in the pads' slab first, the rest after (two loops: which
            // class a point is in is no branch to mispredict).
            let (mut first, mut rest) = if SOLID && !OUTER {
                (mask & pads, mask & !pads)
            } else {
                (0, mask)
            };
            while first != 0 {
                let l = first.trailing_zeros() as usize;
                first &= first - 1;
                let (x, y, z) = (hx[l], hy[l], hz[l]);
                let (rw, cl) = (row[l] as usize, col[l] as usize);
                bits[cl * COLUMN_WORDS + (rw >> 6)] |= 1 << (rw & 63);
                (r0, r1) = (r0.min(rw as u32), r1.max(rw as u32));
                (c0, c1) = (c0.min(cl as u32), c1.max(cl as u32));
                let k = rw * cols + cl;
                pad[k] += 1;
                // (Selects, which compile to one instruction each: `f32::min` pays for
                // NaN, and no value here is NaN.)
                ymin[k] = if y < ymin[k] { y } else { ymin[k] };
                ymax[k] = if y > ymax[k] { y } else { ymax[k] };
                // Written first, kept by counting it.
                slab[n] = [x, y, z];
                n += usize::from((z.abs() < cz) & (x >= cx0) & (x < cx1));
            }
            while rest != 0 {
                let l = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                let (x, y, z) = (hx[l], hy[l], hz[l]);
                let (rw, cl) = (row[l] as usize, col[l] as usize);
                let az = z.abs();
                // The class: 1 (fingers' slab) for the target, 2 (fingers') for other
                // things, and 3 for anything in the rest of the palm's slab.
                let class = match (SOLID, OUTER) {
                    (true, false) => 1,
                    (true, true) => 2 + usize::from(az > pad_z),
                    (false, false) => 2,
                    (false, true) => 3,
                };
                bits[cl * COLUMN_WORDS + class * ROW_WORDS + (rw >> 6)] |= 1 << (rw & 63);
                if SOLID {
                    slab[n] = [x, y, z];
                    n += usize::from((az < cz) & (x >= cx0) & (x < cx1));
                }
            }
        }
        *slab_len = n;
        *win = [r0, r1, c0, c1];
    }
}

thread_local! {
    static SCRATCH: std::cell::Cell<Scratch> = std::cell::Cell::new(Scratch::default());
}

struct Scene<'a> {
    gripper: &'a GripperModel,
    opts: &'a GraspOptions,
    /// Target points (visible, voxelised) and the unseen volume under them.
    solid: Soa,
    /// Other points that stand above the table.
    obstacles: Soa,
    table_z: f64,
    /// Segment's centroid.
    centre: Point3<f64>,
    /// A sphere holding every solid point: its centre and radius.
    solid_centre: Point3<f64>,
    solid_radius: f64,
}

/// One hand placement that passed the fit and collision tests.
struct Placement {
    pose: Isometry3<f64>,
    /// The hand's offset from the sampled point in the hand frame: depth along x and the
    /// centre across y (the pose is the point moved by these).
    shift: (f64, f64),
    width: f64,
    opening: f64,
    /// Free room around the fingers (m, up to `MARGIN_CELLS` cells).
    margin: f64,
}

enum Outcome {
    TooWide,
    Collides,
    TooFew,
    /// The placements, each with its contact test ([`Scene::antipodal`]).
    Found(Vec<(Placement, (f64, usize))>),
}

impl Scene<'_> {
    /// Whether some placement [`Scene::search`] could find for hand rotation `r` at `p`
    /// might clear the table: false when even the highest of them (over the depths and the
    /// finger centres that can hold a target point) has its palm or a finger below the
    /// table clearance, which the search would reject one by one after binning every point.
    ///
    /// A placement is `p` moved by `r * (s, cy, 0)` with the depth `s` in `[0, MAX_DEPTH]`
    /// and the pads about points of the target (within its bounding sphere); its lowest
    /// point is no higher than its palm's lowest corner, nor than the mean of each pair of
    /// finger corners facing each other across the opening (which does not depend on the
    /// opening).
    fn may_clear_table(&self, p: &Point3<f64>, r: &Rotation3<f64>) -> bool {
        let g = self.gripper;
        let m = r.matrix();
        let (xz, yz, zz) = (m[(2, 0)], m[(2, 1)], m[(2, 2)]);
        let mut low = f64::INFINITY;
        for x in g.palm_x {
            for y in [-g.palm_half_y, g.palm_half_y] {
                for z in [-g.palm_half_z, g.palm_half_z] {
                    low = low.min(xz * x + yz * y + zz * z);
                }
            }
        }
        for x in g.finger_x {
            for z in [-g.finger_half_z, g.finger_half_z] {
                low = low.min(xz * x + zz * z);
            }
        }
        // The target's bounding sphere in the hand frame about `p`.
        let c = r.inverse() * (self.solid_centre - p);
        let rad = self.solid_radius;
        let (s0, s1) = (
            (c.x - rad - g.pad_x[1]).max(0.0),
            (c.x + rad - g.pad_x[0]).min(MAX_DEPTH),
        );
        let (y0, y1) = ((c.y - rad).max(-GY), (c.y + rad).min(GY));
        if s0 > s1 || y0 > y1 {
            // No target point between the pads at any depth: the search decides (too few).
            return true;
        }
        let top = p.z + (s0 * xz).max(s1 * xz) + (y0 * yz).max(y1 * yz) + low;
        top >= self.table_z + self.opts.table_clearance
    }

    /// Searches depth and finger placements for hand rotation `r` at surface point `p`.
    fn search(&self, p: &Point3<f64>, r: &Rotation3<f64>) -> Outcome {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::wide_vectors() {
            // SAFETY: the processor has every feature `search_wide` is compiled for.
            return unsafe { self.search_wide(p, r) };
        }
        self.search_in(p, r, true)
    }

    /// [`search`](Self::search) compiled for AVX2: the same operations (Rust fuses no
    /// product and sum on its own), so the same placements bit for bit, eight single
    /// precision lanes a register instead of four.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    fn search_wide(&self, p: &Point3<f64>, r: &Rotation3<f64>) -> Outcome {
        self.search_in(p, r, true)
    }

    /// The search; `lazy`: the points in the palm's slab outside the fingers' are binned
    /// only when a placement has passed the fingers' tests ([`Scene::placements`]), else
    /// first (which the tests compare).
    #[inline(always)]
    fn search_in(&self, p: &Point3<f64>, r: &Rotation3<f64>, lazy: bool) -> Outcome {
        let g = self.gripper;
        let rows = ((GX1 - GX0) / CELL).ceil() as usize;
        let cols = (2.0 * GY / CELL).ceil() as usize;
        // The grids, reused from the thread's last search (hundreds run per object).
        let mut scratch = SCRATCH.with(|s| s.take());
        scratch.reset(rows, cols);
        // Hand-frame coordinates one axis at a time: the slab's thickness (z) rules out
        // most points after one dot product.
        let m = r.matrix();
        let col = |j: usize| [m[(0, j)] as f32, m[(1, j)] as f32, m[(2, j)] as f32];
        let (ax, ay, az) = (col(0), col(1), col(2));
        // The contact test's region about any placement: the pads' slab widened by its
        // margin, over every depth searched.
        let (cx0, cx1) = (
            (g.pad_x[0] - CONTACT_EXT) as f32,
            (g.pad_x[1] + CONTACT_EXT + MAX_DEPTH) as f32,
        );
        let cz = (g.pad_half_z + CONTACT_EXT) as f32;
        let (palm_z, finger_z, pad_z) = (
            g.palm_half_z as f32,
            g.finger_half_z as f32,
            g.pad_half_z as f32,
        );
        let (gx0, gx1, gy) = (GX0 as f32, GX1 as f32, GY as f32);
        let inv = INV_CELL as f32;
        let binner = Binner {
            ax,
            ay,
            az,
            palm_z,
            finger_z,
            pad_z,
            cz,
            cx0,
            cx1,
            gx0,
            gx1,
            gy,
            inv,
            last_row: (rows - 1) as f32,
            last_col: (cols - 1) as f32,
            cols,
        };
        // The window of the pads' cells that points fell in: only it is searched for runs
        // and emptied again.
        let mut win = [u32::MAX, 0, u32::MAX, 0];
        if scratch.slab.len() <= self.solid.x.len() {
            scratch.slab.resize(self.solid.x.len() + 1, [0.0; 3]);
        }
        binner.bin::<true, false>(&self.solid, &p.coords, &mut scratch, &mut win);
        binner.bin::<false, false>(&self.obstacles, &p.coords, &mut scratch, &mut win);
        // The window's first and last row and column + 1.
        let window = |win: &[u32; 4]| {
            let win = win.map(|v| v as usize);
            if win[0] > win[1] {
                ((0, 0), (0, 0))
            } else {
                ((win[0], win[1] + 1), (win[2], win[3] + 1))
            }
        };
        let mut decided = if lazy {
            self.placements(p, r, &scratch, window(&win).1, rows, cols, false)
        } else {
            None
        };
        if decided.is_none() {
            binner.bin::<true, true>(&self.solid, &p.coords, &mut scratch, &mut win);
            binner.bin::<false, true>(&self.obstacles, &p.coords, &mut scratch, &mut win);
            decided = self.placements(p, r, &scratch, window(&win).1, rows, cols, true);
        }
        let (all, any_points, any_fit) =
            decided.expect("with the palm's slab binned, the placements are decided");
        let (wr, wc) = window(&win);
        // The contact tests, on the slab's points while they are at hand.
        let found: Vec<(Placement, (f64, usize))> = all
            .into_iter()
            .map(|pl| {
                let t = self.antipodal(&pl, &scratch.slab[..scratch.slab_len]);
                (pl, t)
            })
            .collect();
        scratch.clear(cols, wr, wc);
        SCRATCH.with(|s| s.replace(scratch));
        if !found.is_empty() {
            return Outcome::Found(found);
        }
        if !any_points {
            Outcome::TooFew
        } else if !any_fit {
            Outcome::TooWide
        } else {
            Outcome::Collides
        }
    }

    /// The placements of hand rotation `r` at `p` that pass the fit and the collision
    /// tests, and whether any run of points and any fitting run was met (see
    /// [`Scene::search`]), from grids of the points in the fingers' slab and, when `palm`,
    /// in the palm's. Without the palm's slab: `None` as soon as a placement has passed
    /// the fingers' tests (the palm's comes next, and only the palm's slab can decide it).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn placements(
        &self,
        p: &Point3<f64>,
        r: &Rotation3<f64>,
        scratch: &Scratch,
        wc: (usize, usize),
        rows: usize,
        cols: usize,
        palm: bool,
    ) -> Option<(Vec<Placement>, bool, bool)> {
        let g = self.gripper;
        let Scratch {
            bits,
            pad,
            ymin,
            ymax,
            ..
        } = scratch;
        let grids = Grids {
            bits,
            pad,
            rows: rows as i64,
            cols: cols as i64,
        };
        let max_w = g.max_opening - 2.0 * MIN_CLEARANCE;
        let (mut any_fit, mut any_points) = (false, false);
        let steps = (MAX_DEPTH / CELL).round() as i64;
        // GPD pushes the hand as deep as it goes; a rim is held best higher up, so
        // shallower depths (1.5 and 3 cm up, and just 1 cm past the sampled point) are kept
        // too.
        let mut all: Vec<Placement> = Vec::new();
        let mut deepest: Option<i64> = None;
        for k in (0..=steps).rev() {
            if let Some(d) = deepest
                && k != d - 3
                && k != d - 6
                && k != 2
            {
                continue;
            }
            let s = k as f64 * CELL;
            let (pr0, pr1) = (row_of(s + g.pad_x[0]), row_of(s + g.pad_x[1]) + 1);
            // Runs of occupied columns in the pad rows (none outside the window).
            let mut occupied = [false; 64];
            for c in wc.0..wc.1 {
                occupied[c] = grids.any(AT_PADS, pr0, pr1, c as i64, c as i64 + 1);
            }
            let mut c = wc.0;
            let mut found = Vec::new();
            while c < cols {
                if !occupied[c] {
                    c += 1;
                    continue;
                }
                // A run ends at two empty columns in a row (a gap of at least 1 cm).
                let start = c;
                let mut end = c;
                let mut j = c + 1;
                while j < cols && (occupied[j] || (j + 1 < cols && occupied[j + 1])) {
                    if occupied[j] {
                        end = j;
                    }
                    j += 1;
                }
                c = j;
                any_points = true;
                let span = |c: usize, lo: bool| {
                    (pr0.max(0)..pr1.min(rows as i64))
                        .map(|r| {
                            let k = r as usize * cols + c;
                            (if lo { ymin[k] } else { -ymax[k] }) as f64
                        })
                        .fold(f64::INFINITY, f64::min)
                };
                let (e0, e1) = (span(start, true), -span(end, false));
                let y0 = if e0.is_finite() {
                    e0
                } else {
                    -GY + start as f64 * CELL
                };
                let y1 = if e1.is_finite() {
                    e1
                } else {
                    -GY + (end + 1) as f64 * CELL
                };
                // Silhouette pixels are the first a depth camera drops: allow for them.
                let width = y1 - y0 + SILHOUETTE;
                let npts = grids.pad_points(pr0, pr1, start as i64, end as i64 + 1);
                if npts < self.opts.min_points as u32 {
                    continue;
                }
                if width > max_w {
                    continue;
                }
                any_fit = true;
                let cy = (y0 + y1) / 2.0;
                let opening = (width + 2.0 * self.opts.clearance).min(g.max_opening);
                // Fingers: no solid or obstacle point.
                let (fr0, fr1) = (row_of(s + g.finger_x[0]), row_of(s + g.finger_x[1]) + 1);
                let t = g.finger_thickness;
                let fl = (
                    col_of(cy + opening / 2.0),
                    col_of(cy + opening / 2.0 + t) + 1,
                );
                let fr = (
                    col_of(cy - opening / 2.0 - t),
                    col_of(cy - opening / 2.0) + 1,
                );
                let at_fingers = AT_FINGERS | AT_OBSTACLES;
                if grids.any(at_fingers, fr0, fr1, fl.0, fl.1)
                    || grids.any(at_fingers, fr0, fr1, fr.0, fr.1)
                {
                    continue;
                }
                // Nothing foreign between the fingers.
                let inner = (col_of(cy - opening / 2.0), col_of(cy + opening / 2.0) + 1);
                if grids.any(AT_OBSTACLES, fr0, fr1, inner.0, inner.1) {
                    continue;
                }
                if !palm {
                    return None;
                }
                // Palm: nothing at all.
                let (qr0, qr1) = (row_of(s + g.palm_x[0]), row_of(s + g.palm_x[1]) + 1);
                if grids.any(
                    AT_PALM,
                    qr0,
                    qr1,
                    col_of(cy - g.palm_half_y),
                    col_of(cy + g.palm_half_y) + 1,
                ) {
                    continue;
                }
                let pose = Isometry3::from_parts(
                    Translation3::from(p.coords + r * Vector3::new(s, cy, 0.0)),
                    UnitQuaternion::from_rotation_matrix(r),
                );
                if g.lowest_z(&pose, opening) < self.table_z + self.opts.table_clearance {
                    continue;
                }
                // Free room around the fingers (past the tips and outside the outer
                // faces), in whole cells up to MARGIN_CELLS: a hidden floor or wall seen
                // through noise is nearer than it looks.
                let margin = (1..=MARGIN_CELLS)
                    .take_while(|&j| {
                        let (a, b) = (fl.0, fl.1 + j);
                        let (c, d) = (fr.0 - j, fr.1);
                        let rows = (fr0, fr1 + j);
                        !grids.any(at_fingers, rows.0, rows.1, a, b)
                            && !grids.any(at_fingers, rows.0, rows.1, c, d)
                    })
                    .count() as f64
                    * CELL;
                found.push(Placement {
                    pose,
                    shift: (s, cy),
                    width,
                    opening,
                    margin,
                });
            }
            if !found.is_empty() {
                deepest.get_or_insert(k);
                all.extend(found);
            }
        }
        Some((all, any_points, any_fit))
    }

    /// Worst contact angle of the two sides (rad) and the points between the pads.
    ///
    /// A finger first meets the object where the object reaches farthest towards it inside
    /// the pad region. Where that extreme is a smooth maximum, the surface normal there is
    /// the closing axis itself; where it sits at the pad's edge or on a corner, it is tilted
    /// by the slope of the surface. So on each side the extreme's envelope (the object's
    /// reach towards the finger, in 4 mm bins along the approach and across the pad height,
    /// in a region a little larger than the pad) must be flat across the extreme, to within
    /// the friction cone's slope, in both directions.
    ///
    /// `slab` holds the target's points in the hand frame about the sampled point, as
    /// [`Scene::search`] gathered them: a placement's frame is that one shifted by
    /// [`Placement::shift`].
    #[inline(always)]
    fn antipodal(&self, pl: &Placement, slab: &[[f32; 3]]) -> (f64, usize) {
        let g = self.gripper;
        const BIN: f64 = 0.004;
        const EXT: f64 = CONTACT_EXT;
        let (x0, x1) = (g.pad_x[0] - EXT, g.pad_x[1] + EXT);
        let (z0, z1) = (-g.pad_half_z - EXT, g.pad_half_z + EXT);
        let nr = ((x1 - x0) / BIN).ceil() as usize;
        let nz = ((z1 - z0) / BIN).ceil() as usize;
        let mut hi = vec![f64::NEG_INFINITY; nr * nz];
        let mut lo = vec![f64::INFINITY; nr * nz];
        let mut n = 0;
        let shift = Vector3::new(pl.shift.0, pl.shift.1, 0.0);
        for &[x, y, z] in slab {
            let h = Vector3::new(f64::from(x), f64::from(y), f64::from(z)) - shift;
            if h.x < x0 || h.x >= x1 || h.z < z0 || h.z >= z1 || h.y.abs() > pl.opening / 2.0 {
                continue;
            }
            if h.x >= g.pad_x[0] && h.x <= g.pad_x[1] && h.z.abs() <= g.pad_half_z {
                n += 1;
            }
            // SAFETY: the tests above hold `x0 <= h.x < x1` and `z0 <= h.z < z1` (so
            // neither is NaN): both quotients lie in `[0, 10^3]`, which a `u32` holds.
            let (r, z) = unsafe {
                (
                    ((h.x - x0) / BIN).to_int_unchecked::<u32>() as usize,
                    ((h.z - z0) / BIN).to_int_unchecked::<u32>() as usize,
                )
            };
            let k = r.min(nr - 1) * nz + z.min(nz - 1);
            // (Selects, which compile to one instruction each: no value here is NaN, and
            // `f64::max` pays for them.)
            hi[k] = if h.y > hi[k] { h.y } else { hi[k] };
            lo[k] = if h.y < lo[k] { h.y } else { lo[k] };
        }
        if n == 0 {
            return (std::f64::consts::FRAC_PI_2, 0);
        }
        // Pad bins: those whose centres lie inside the pad region.
        let in_pad = |r: usize, z: usize| {
            let x = x0 + (r as f64 + 0.5) * BIN;
            let zz = z0 + (z as f64 + 0.5) * BIN;
            x >= g.pad_x[0] && x <= g.pad_x[1] && zz.abs() <= g.pad_half_z
        };
        let tan_f = self.opts.friction_deg.to_radians().tan();
        let noise = 0.003;
        let side = |vals: &[f64], sign: f64| -> f64 {
            let v = |r: usize, z: usize| sign * vals[r * nz + z];
            let mut best = (f64::NEG_INFINITY, 0usize, 0usize);
            for r in 0..nr {
                for z in 0..nz {
                    if in_pad(r, z) && v(r, z).is_finite() && v(r, z) > best.0 {
                        best = (v(r, z), r, z);
                    }
                }
            }
            let (m, r0, z0b) = best;
            if !m.is_finite() {
                return std::f64::consts::FRAC_PI_2;
            }
            // The reach of the neighbourhood 2 to 3 bins away, in each direction.
            let reach = |dr: i64, dz: i64| -> Option<(f64, f64)> {
                for k in [2i64, 3, 1] {
                    let (r, z) = (r0 as i64 + dr * k, z0b as i64 + dz * k);
                    if r < 0 || z < 0 || r >= nr as i64 || z >= nz as i64 {
                        continue;
                    }
                    let x = v(r as usize, z as usize);
                    if x.is_finite() {
                        return Some((x, k as f64 * BIN));
                    }
                }
                None
            };
            let mut worst: f64 = 0.0;
            // The face's tilt across the pad (a body held at a slant): the least-squares
            // slope of the reach along the pad's width, in the extreme's row.
            {
                let (mut sz, mut sv, mut szz, mut szv, mut k) = (0.0, 0.0, 0.0, 0.0, 0.0);
                for z in 0..nz {
                    let zz = z0 + (z as f64 + 0.5) * BIN;
                    let val = v(r0, z);
                    if zz.abs() <= g.pad_half_z + BIN && val.is_finite() && m - val < 0.01 {
                        sz += zz;
                        sv += val;
                        szz += zz * zz;
                        szv += zz * val;
                        k += 1.0;
                    }
                }
                let den = k * szz - sz * sz;
                if k >= 4.0 && den > 1e-12 {
                    worst = worst.max(((k * szv - sz * sv) / den).abs().atan());
                }
            }
            for (dr, dz) in [(1i64, 0i64), (0, 1)] {
                let (a, b) = (reach(dr, dz), reach(-dr, dz.wrapping_neg()));
                if a.is_none() && b.is_none() {
                    // Nothing either way along this axis: a lone point, no face to push on.
                    worst = worst.max(std::f64::consts::FRAC_PI_4);
                    continue;
                }
                // Tilt: the envelope's gradient across the extreme.
                let grad = match (a, b) {
                    (Some((va, da)), Some((vb, db))) => (va - vb) / (da + db),
                    (Some((va, da)), None) => (va - m) / da,
                    (None, Some((vb, db))) => (m - vb) / db,
                    (None, None) => 0.0,
                };
                worst = worst.max(grad.abs().atan());
                // Corner: the surface falls away on both sides faster than the cone allows.
                for (x, d) in [a, b].into_iter().flatten() {
                    let drop = m - x;
                    if drop > tan_f * d + noise {
                        worst = worst.max(((drop - noise) / d).atan());
                    }
                }
            }
            worst
        };
        (side(&hi, 1.0).max(side(&lo, -1.0)), n)
    }
}

/// What the camera saw past: a range image about the viewpoint (the nearest return in
/// each bin of a quarter of a degree at its centre, on the plane through the target's
/// mean direction at unit distance: a central projection needs no trigonometry per
/// point), over the directions near the target. A point the camera saw beyond is empty
/// space, so the hidden volume hypothesised under and around the visible surface is
/// carved where it contradicts the view.
struct FreeSpace {
    view: Point3<f64>,
    /// The projection's axes: `w` along the target's mean direction, `u` and `v` across.
    u: Vector3<f64>,
    v: Vector3<f64>,
    w: Vector3<f64>,
    a0: f64,
    b0: f64,
    cols: usize,
    rows: usize,
    range: Vec<f32>,
}

impl FreeSpace {
    /// tan(0.25 degrees): a bin at the projection's centre.
    const BIN: f64 = 0.004_363_350;
    /// The window's margin around the target's directions, about 11.5 degrees.
    const MARGIN: f64 = 0.2;
    /// Seen free only this far (m) in front of the nearest return: noise and bin size.
    const TOLERANCE: f64 = 0.012;

    /// Projection coordinates and the distance, for points in front of the viewpoint.
    fn project(&self, q: &Point3<f64>) -> Option<(f64, f64, f64)> {
        let d = q - self.view;
        let dw = d.dot(&self.w);
        (dw > 1e-6).then(|| (d.dot(&self.u) / dw, d.dot(&self.v) / dw, dw))
    }

    /// The bin of `q` and its distance from the viewpoint, inside the window.
    fn bin(&self, q: &Point3<f64>) -> Option<(usize, f64)> {
        let (a, b, _) = self.project(q)?;
        let (c, r) = ((a - self.a0) / Self::BIN, (b - self.b0) / Self::BIN);
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.cols && (r as usize) < self.rows)
            .then(|| (r as usize * self.cols + c as usize, (q - self.view).norm()))
    }

    fn new(view: Point3<f64>, all: &[Point3<f64>], target: &[Point3<f64>]) -> FreeSpace {
        let mean = target
            .iter()
            .map(|q| {
                (q - view)
                    .try_normalize(1e-9)
                    .unwrap_or_else(Vector3::zeros)
            })
            .sum::<Vector3<f64>>();
        let w = mean.try_normalize(1e-9).unwrap_or_else(Vector3::x);
        let u = w
            .cross(&Vector3::z())
            .try_normalize(1e-9)
            .unwrap_or_else(|| w.cross(&Vector3::x()).normalize());
        let v = w.cross(&u);
        let mut fs = FreeSpace {
            view,
            u,
            v,
            w,
            a0: 0.0,
            b0: 0.0,
            cols: 1,
            rows: 1,
            range: Vec::new(),
        };
        let (mut a0, mut a1, mut b0, mut b1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for q in target {
            if let Some((a, b, _)) = fs.project(q) {
                (a0, a1, b0, b1) = (a0.min(a), a1.max(a), b0.min(b), b1.max(b));
            }
        }
        if a0 > a1 {
            return fs;
        }
        let m = Self::MARGIN;
        fs.a0 = a0 - m;
        fs.b0 = b0 - m;
        fs.cols = (((a1 + m - fs.a0) / Self::BIN).ceil().max(1.0) as usize).min(4000);
        fs.rows = (((b1 + m - fs.b0) / Self::BIN).ceil().max(1.0) as usize).min(4000);
        fs.range = vec![f32::INFINITY; fs.rows * fs.cols];
        // The window's edges in projection coordinates, a little wider: a point outside
        // them (tested with products, not quotients) is outside the window for certain.
        let slack = 1e-9;
        let (lo_a, hi_a) = (fs.a0 - slack, fs.a0 + fs.cols as f64 * Self::BIN + slack);
        let (lo_b, hi_b) = (fs.b0 - slack, fs.b0 + fs.rows as f64 * Self::BIN + slack);
        for q in all {
            let d = q - view;
            let dw = d.dot(&w);
            if dw > 1e-6 {
                let (du, dv) = (d.dot(&u), d.dot(&v));
                if du < lo_a * dw || du > hi_a * dw || dv < lo_b * dw || dv > hi_b * dw {
                    continue;
                }
            }
            if let Some((k, r)) = fs.bin(q) {
                fs.range[k] = fs.range[k].min(r as f32);
            }
        }
        fs
    }

    /// Whether the camera saw past `q` (empty space there).
    fn seen_free(&self, q: &Point3<f64>) -> bool {
        self.bin(q).is_some_and(|(k, r)| {
            let seen = self.range[k] as f64;
            seen.is_finite() && seen > r + Self::TOLERANCE
        })
    }
}

/// The ridge line of an elongated object: `across` offset `coef . (1, a, a^2)` at `a`
/// along `along` from `origin` (top view), for `a` in `range`.
struct Spine {
    origin: nalgebra::Vector2<f64>,
    along: nalgebra::Vector2<f64>,
    across: nalgebra::Vector2<f64>,
    coef: Vector3<f64>,
    range: (f64, f64),
}

impl Spine {
    /// The ridge point and the unit tangent there, at fraction `t` of the length.
    fn at(&self, t: f64) -> (nalgebra::Vector2<f64>, nalgebra::Vector2<f64>) {
        let a = self.range.0 + t * (self.range.1 - self.range.0);
        let c = &self.coef;
        let p = self.origin + self.along * a + self.across * (c.x + c.y * a + c.z * a * a);
        let d = self.along + self.across * (c.y + 2.0 * c.z * a);
        (p, d.normalize())
    }
}

/// Whether the side surfaces are flat faces: most of their horizontal normal directions
/// (`angles`, rad) fall within 8 degrees of two directions, as a block's visible faces do
/// and a cylinder's (spread over half a turn) do not.
fn faceted(angles: &[f64]) -> bool {
    if angles.len() < 10 {
        return false;
    }
    const BINS: usize = 90;
    let mut h = [0usize; BINS];
    for a in angles {
        let k = ((a + std::f64::consts::PI) / std::f64::consts::TAU * BINS as f64) as usize;
        h[k.min(BINS - 1)] += 1;
    }
    // Counts within +-8 degrees (two bins either side) of each direction.
    let win = |k: usize| (0..5).map(|d| h[(k + BINS + d - 2) % BINS]).sum::<usize>();
    let (best, at) = (0..BINS).map(|k| (win(k), k)).max().unwrap_or((0, 0));
    let second = (0..BINS)
        .filter(|&k| {
            let d = (k + BINS - at) % BINS;
            d.min(BINS - d) > 5
        })
        .map(win)
        .max()
        .unwrap_or(0);
    (best + second) * 10 > angles.len() * 6
}

/// Points for the side the camera does not see, by the symmetry most tabletop objects
/// have ("mind the gap" completion, Bohg et al. 2011): a surface of revolution about a
/// fitted vertical axis when the footprint is round, otherwise the point reflection
/// through the centre of the footprint's principal-axes rectangle. Returns the points, the
/// axis and radius of a round body, and the spine of an elongated one.
fn complete_by_symmetry(
    vis: &[Point3<f64>],
    sides: &[Point3<f64>],
    faceted: bool,
    table_z: f64,
    viewpoint: Option<Point3<f64>>,
) -> (
    Vec<Point3<f64>>,
    Option<(nalgebra::Vector2<f64>, f64)>,
    Option<Spine>,
) {
    if vis.len() < 10 {
        return (Vec::new(), None, None);
    }
    // Algebraic circle fit (Kasa) to the side surfaces' footprint, refitted twice to the
    // points near the circle (a bottle's neck or a mug's handle are not its body).
    let fit = |pts: &[&Point3<f64>]| -> Option<(f64, f64, f64)> {
        let mut a = nalgebra::Matrix3::zeros();
        let mut b = Vector3::zeros();
        for p in pts {
            let r = Vector3::new(p.x, p.y, 1.0);
            a += r * r.transpose();
            b += r * -(p.x * p.x + p.y * p.y);
        }
        let sol = a.lu().solve(&b)?;
        let (cx, cy) = (-sol.x / 2.0, -sol.y / 2.0);
        let r2 = cx * cx + cy * cy - sol.z;
        (r2 > 0.0).then(|| (cx, cy, r2.sqrt()))
    };
    let dist = |p: &Point3<f64>, cx: f64, cy: f64| ((p.x - cx).powi(2) + (p.y - cy).powi(2)).sqrt();
    let mut inliers: Vec<&Point3<f64>> = sides.iter().collect();
    let mut circle = fit(&inliers);
    for _ in 0..2 {
        let Some((cx, cy, r)) = circle else { break };
        let rms = (inliers
            .iter()
            .map(|p| (dist(p, cx, cy) - r).powi(2))
            .sum::<f64>()
            / inliers.len().max(1) as f64)
            .sqrt();
        let keep: Vec<&Point3<f64>> = sides
            .iter()
            .filter(|p| (dist(p, cx, cy) - r).abs() < (2.0 * rms).max(0.004))
            .collect();
        if keep.len() < 10 {
            break;
        }
        inliers = keep;
        circle = fit(&inliers);
    }
    let round = circle.and_then(|(cx, cy, r)| {
        // Round when most side points lie on the circle and nothing sticks out far.
        let on = sides
            .iter()
            .filter(|p| (dist(p, cx, cy) - r).abs() < 0.12 * r + 0.002)
            .count();
        let outside = vis
            .iter()
            .filter(|p| dist(p, cx, cy) > r * 1.15 + 0.004)
            .count();
        (!faceted
            && sides.len() >= 10
            && r < 0.15
            && on * 10 >= sides.len() * 6
            && outside * 10 < vis.len())
        .then_some((cx, cy, r))
    });
    // The side points of a container are its near outer wall and its far inner wall, two
    // radii: fitted together they pull the centre towards the camera. The outline on the
    // side facing the camera (the farthest point in each direction about the first fit)
    // is the outer wall alone. (Far away the outline is the top's edge, which a bottle's
    // shoulder pulls in.)
    let mut outline_centre = None;
    if let Some((cx, cy, _)) = circle {
        let towards = viewpoint
            .map(|v| nalgebra::Vector2::new(v.x - cx, v.y - cy))
            .filter(|d| d.norm() > 1e-6)
            .map(|d| d.normalize());
        const BINS: usize = 36;
        let mut far: [Option<(f64, &Point3<f64>)>; BINS] = [None; BINS];
        for p in vis {
            let (dx, dy) = (p.x - cx, p.y - cy);
            let k = (((dy.atan2(dx) + std::f64::consts::PI) / std::f64::consts::TAU * BINS as f64)
                as usize)
                .min(BINS - 1);
            let d = dx.hypot(dy);
            if towards.is_some_and(|t| t.x * dx + t.y * dy < -0.1 * d) {
                continue;
            }
            if far[k].is_none_or(|(best, _)| d > best) {
                far[k] = Some((d, p));
            }
        }
        let outline: Vec<&Point3<f64>> = far.iter().flatten().map(|(_, p)| *p).collect();
        if outline.len() >= 8 {
            let mut pts = outline.clone();
            let mut c2 = fit(&pts);
            for _ in 0..2 {
                let Some((cx, cy, r)) = c2 else { break };
                let keep: Vec<&Point3<f64>> = outline
                    .iter()
                    .copied()
                    .filter(|p| (dist(p, cx, cy) - r).abs() < (0.08 * r).max(0.004))
                    .collect();
                if keep.len() < 7 {
                    break;
                }
                pts = keep;
                c2 = fit(&pts);
            }
            outline_centre = c2;
        }
    }
    let round = round.map(|c| outline_centre.unwrap_or(c));
    let mut out = Vec::with_capacity(vis.len() * 3);
    let mut spine = None;
    if let Some((cx, cy, _)) = round {
        for p in vis {
            let (dx, dy) = (p.x - cx, p.y - cy);
            for k in 1..8 {
                let t = std::f64::consts::TAU * k as f64 / 8.0;
                let (s, c) = t.sin_cos();
                out.push(Point3::new(cx + c * dx - s * dy, cy + s * dx + c * dy, p.z));
            }
        }
    } else {
        let n = vis.len() as f64;
        let m = vis
            .iter()
            .map(|p| p.coords.xy())
            .sum::<nalgebra::Vector2<f64>>()
            / n;
        let mut c = nalgebra::Matrix2::zeros();
        for p in vis {
            let d = p.coords.xy() - m;
            c += d * d.transpose();
        }
        let e = nalgebra::SymmetricEigen::new(c);
        let u = e.eigenvectors.column(0).into_owned();
        let w = nalgebra::Vector2::new(-u.y, u.x);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in vis {
            let d = p.coords.xy() - m;
            let (a, b) = (d.dot(&u), d.dot(&w));
            lo = [lo[0].min(a), lo[1].min(b)];
            hi = [hi[0].max(a), hi[1].max(b)];
        }
        let (la, lb) = (hi[0] - lo[0], hi[1] - lo[1]);
        if la.max(lb) > 1.8 * la.min(lb) && la.max(lb) > 0.06 {
            // Elongated (a banana): mirror each cross-section about the spine, the ridge
            // of highest points along the long axis, fitted as a quadratic (a curved body
            // is not point-symmetric about its centre).
            let (ax, bx) = if la >= lb { (u, w) } else { (w, u) };
            let (a0, a1) = if la >= lb {
                (lo[0], hi[0])
            } else {
                (lo[1], hi[1])
            };
            let ab = |p: &Point3<f64>| {
                let d = p.coords.xy() - m;
                (d.dot(&ax), d.dot(&bx))
            };
            let bins = (((a1 - a0) / 0.01).ceil() as usize).max(1);
            let mut top = vec![(f64::NEG_INFINITY, 0.0, 0.0); bins];
            for p in vis {
                let (a, b) = ab(p);
                let k = (((a - a0) / 0.01) as usize).min(bins - 1);
                if p.z > top[k].0 {
                    top[k] = (p.z, a, b);
                }
            }
            let ridge: Vec<(f64, f64)> = top
                .iter()
                .filter(|t| t.0.is_finite())
                .map(|t| (t.1, t.2))
                .collect();
            let mut ata = nalgebra::Matrix3::zeros();
            let mut atb = Vector3::zeros();
            for &(a, b) in &ridge {
                let r = Vector3::new(1.0, a, a * a);
                ata += r * r.transpose();
                atb += r * b;
            }
            let coef = if ridge.len() >= 4 {
                ata.lu().solve(&atb)
            } else {
                None
            }
            .unwrap_or_else(|| {
                let mean = ridge.iter().map(|r| r.1).sum::<f64>() / ridge.len().max(1) as f64;
                Vector3::new(mean, 0.0, 0.0)
            });
            for p in vis {
                let (a, b) = ab(p);
                let spine = coef.x + coef.y * a + coef.z * a * a;
                let q = m + ax * a + bx * (2.0 * spine - b);
                out.push(Point3::new(q.x, q.y, p.z));
            }
            spine = Some(Spine {
                origin: m,
                along: ax,
                across: bx,
                coef,
                range: (a0, a1),
            });
        } else {
            let centre = m + u * (lo[0] + hi[0]) / 2.0 + w * (lo[1] + hi[1]) / 2.0;
            for p in vis {
                let q = 2.0 * centre - p.coords.xy();
                out.push(Point3::new(q.x, q.y, p.z));
            }
        }
    }
    out.retain(|p| p.z > table_z);
    (
        out,
        round.map(|(x, y, r)| (nalgebra::Vector2::new(x, y), r)),
        spine,
    )
}

/// The PCA normal at each point and, on demand, the curvature axis: normal =
/// least-variance direction of the neighbours, oriented like `hint` (or towards the
/// viewpoint); axis = least-variance direction of the neighbours' normals (the direction
/// along which the surface does not bend), falling back to a horizontal tangent on flat
/// patches. Only the sampled points need an axis, so it is not computed for the rest.
struct Frames {
    normals: Vec<Vector3<f64>>,
    grid: PointGrid,
    radius: f64,
}

impl Frames {
    fn new(
        pts: &[Point3<f64>],
        hints: &[Vector3<f64>],
        radius: f64,
        viewpoint: Option<Point3<f64>>,
        centre: &Point3<f64>,
    ) -> Frames {
        let grid = PointGrid::new(pts, radius);
        let mut normals = Vec::with_capacity(pts.len());
        for (i, p) in pts.iter().enumerate() {
            // One pass: the scatter about the point itself, less the mean's part (offsets
            // from the point are small, so nothing cancels badly).
            let (mut sum, mut outer, mut m) = (Vector3::zeros(), Matrix3::zeros(), 0usize);
            grid.any_within_indexed(&p.coords, radius, |_, q| {
                let d = q - p.coords;
                sum += d;
                outer += d * d.transpose();
                m += 1;
                false
            });
            let mean = sum / m.max(1) as f64;
            let cov = outer - mean * sum.transpose();
            let eig = SymmetricEigen::new(cov);
            let k = eig.eigenvalues.imin();
            let mut n: Vector3<f64> = eig.eigenvectors.column(k).into();
            let want = if hints[i].norm() > 0.1 {
                hints[i]
            } else if let Some(v) = viewpoint {
                v - p
            } else {
                p - centre
            };
            if n.dot(&want) < 0.0 {
                n = -n;
            }
            normals.push(n);
        }
        Frames {
            normals,
            grid,
            radius,
        }
    }

    /// The normal and the curvature axis at point `i` of `pts` (the points the frames
    /// were built from).
    fn at(&self, pts: &[Point3<f64>], i: usize) -> (Vector3<f64>, Vector3<f64>) {
        let n = self.normals[i];
        let mut s = Matrix3::zeros();
        self.grid
            .any_within_indexed(&pts[i].coords, self.radius, |j, _| {
                s += self.normals[j] * self.normals[j].transpose();
                false
            });
        let eig = SymmetricEigen::new(s);
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
        let spread = eig.eigenvalues[order[1]] / eig.eigenvalues[order[2]].max(1e-12);
        let mut axis: Vector3<f64> = eig.eigenvectors.column(order[0]).into();
        if spread < 0.02 {
            // Flat: no curvature direction; take a horizontal tangent.
            axis = n.cross(&Vector3::z());
            if axis.norm() < 1e-6 {
                axis = Vector3::y();
            }
        }
        // Make it exactly tangent.
        let axis = (axis - n * n.dot(&axis)).normalize();
        (n, axis)
    }
}

/// How deep an open container's wall may reach behind its visible surface (m).
const OPEN_WALL: f64 = 0.015;

/// Positions around an open container's rim that get level radial pinches.
const RIM_POSITIONS: usize = 16;

fn frame(x: Vector3<f64>, y: Vector3<f64>) -> Option<Rotation3<f64>> {
    let x = x.try_normalize(1e-9)?;
    let y = (y - x * x.dot(&y)).try_normalize(1e-9)?;
    let z = x.cross(&y);
    Some(Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        x, y, z,
    ])))
}

/// Whether a hand about a sampled point is searched slid along its height axis to the
/// segment's centre ([`hand_jobs`]).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Slide {
    /// At the point only.
    No,
    /// Slid instead of at the point.
    Instead,
    /// Slid as well as at the point.
    Also,
}

/// The hands to search: for each sampled surface point, GPD's hands about its local frame
/// and top-down hands, each once (see below), and the hands for an elongated body's ridge
/// and an open container's rim.
fn hand_jobs(
    vis: &[Point3<f64>],
    frames: &Frames,
    opts: &GraspOptions,
    centre: &Point3<f64>,
    spine: Option<&Spine>,
    rim: Option<(nalgebra::Vector2<f64>, f64)>,
    top_z: f64,
) -> Vec<(Point3<f64>, Rotation3<f64>)> {
    // Principal axes of the segment's footprint.
    let mut cxy = nalgebra::Matrix2::zeros();
    for p in vis {
        let d = p.xy() - centre.xy();
        cxy += d * d.transpose();
    }
    let e2 = nalgebra::SymmetricEigen::new(cxy);
    let major2 = e2.eigenvectors.column(e2.eigenvalues.imax()).into_owned();
    let major = Vector3::new(major2.x, major2.y, 0.0);
    let minor = Vector3::new(-major2.y, major2.x, 0.0);
    let mut order: Vec<usize> = (0..vis.len()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    order.shuffle(&mut rng);
    order.truncate(opts.samples.max(1));
    let down = -Vector3::z();
    let mut jobs: Vec<(Point3<f64>, Rotation3<f64>)> = Vec::new();
    let mut seen: std::collections::HashSet<[i64; 9], crate::collision::cloud::FastHash> =
        std::collections::HashSet::with_hasher(crate::collision::cloud::FastHash);
    for &i in &order {
        let p = vis[i];
        let (n, a) = frames.at(vis, i);
        let b = a.cross(&n);
        // Each with how it slides to the centre (below).
        let mut rots: Vec<(Rotation3<f64>, Slide)> = Vec::new();
        let k = opts.rotations.max(1);
        for j in 0..k {
            let th =
                -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * (j as f64 + 0.5) / k as f64;
            let x = -(n * th.cos() + b * th.sin());
            // GPD's hand: fingers' height along the curvature axis, closing across it ...
            if let Some(r) = frame(x, a.cross(&x)) {
                rots.push((r, Slide::No));
            }
            // ... and the hand turned a quarter about the approach, closing along the axis.
            if let Some(r) = frame(x, a) {
                rots.push((r, Slide::Instead));
            }
        }
        // Top-down hands closing along the footprint's axes and radially (rims).
        let radial = Vector3::new(p.x - centre.x, p.y - centre.y, 0.0);
        for y in [
            minor,
            major,
            radial,
            (minor + major) * 0.5f64.sqrt(),
            (minor - major) * 0.5f64.sqrt(),
        ] {
            if let Some(r) = frame(down, y) {
                rots.push((r, Slide::Also));
            }
        }
        for (r, slide) in rots {
            let x = r * Vector3::x();
            // The PR2 cannot approach from below the table or from behind the object.
            if x.z > 0.35 || x.x < -0.25 {
                continue;
            }
            // The top-down hands and the hand turned a quarter slide along their height axis
            // (z) so that the pads straddle the object's widest chord through the segment's
            // centre; the top-down hands are searched unslid as well. (The hand closing
            // across the curvature axis is not slid, nor slid to the local centre of the
            // points within 3 cm: that costs a fifth of the search and moves no evaluated
            // figure by more than an episode. The hand turned a quarter is not searched
            // unslid: that would be a fifth of all searches for 3% of the top grasps over
            // 360 objects, and `grasp_eval` and `evaluate` differ by at most an object.)
            let mut origins = vec![p];
            if slide != Slide::No {
                let z = r * Vector3::z();
                let q = p + z * z.dot(&(centre - p));
                if (q - p).norm() > 0.003 {
                    if slide == Slide::Also {
                        origins.push(q);
                    } else {
                        origins[0] = q;
                    }
                }
            }
            for p in origins {
                // Neighbouring samples can give the same hand (slid to the same centre, or
                // sampled twice within 3 mm): search each once.
                let q = |v: f64, s: f64| (v / s).round() as i64;
                let (xa, ya) = (r * Vector3::x(), r * Vector3::y());
                let key = [
                    q(p.x, 0.003),
                    q(p.y, 0.003),
                    q(p.z, 0.003),
                    q(xa.x, 0.03),
                    q(xa.y, 0.03),
                    q(xa.z, 0.03),
                    q(ya.x, 0.03),
                    q(ya.y, 0.03),
                    q(ya.z, 0.03),
                ];
                if seen.insert(key) {
                    jobs.push((p, r));
                }
            }
        }
    }
    // An elongated body is held across its ridge line, near the middle where it is
    // thickest: top-down hands closing normal to the ridge's local tangent.
    if let Some(sp) = spine {
        for t in [0.5, 0.4, 0.6, 0.3, 0.7] {
            let (c, d) = sp.at(t);
            let top = vis
                .iter()
                .filter(|q| (q.xy() - Point3::new(c.x, c.y, 0.0).xy()).norm() < 0.01)
                .map(|q| q.z)
                .fold(f64::NEG_INFINITY, f64::max);
            if !top.is_finite() {
                continue;
            }
            let y = Vector3::new(-d.y, d.x, 0.0);
            if let Some(r) = frame(down, y) {
                jobs.push((Point3::new(c.x, c.y, top), r));
            }
        }
    }
    if let Some((a, rr)) = rim {
        for k in 0..RIM_POSITIONS {
            let phi = std::f64::consts::TAU * k as f64 / RIM_POSITIONS as f64;
            let y = Vector3::new(phi.cos(), phi.sin(), 0.0);
            let t = Vector3::z().cross(&y);
            let p = Point3::new(a.x + y.x * (rr - 0.004), a.y + y.y * (rr - 0.004), top_z);
            for deg in [-75.0f64, -60.0, -40.0, -20.0, 20.0, 40.0, 60.0, 75.0] {
                let b = deg.to_radians();
                let Some(r) = frame(down * b.cos() + t * b.sin(), y) else {
                    continue;
                };
                let x = r * Vector3::x();
                if x.x >= -0.25 {
                    jobs.push((p, r));
                }
            }
        }
    }
    jobs
}

/// Samples, tests and ranks grasps of segment `target` in `cloud` (points in
/// `base_footprint`, label 0 = table and background).
///
/// # Examples
/// ```
/// use nalgebra::Point3;
/// use pickplace::collision::PointCloud;
/// use pickplace::grasp::{sample_grasps, GraspOptions, GripperModel, HeuristicScorer};
/// // A 6 cm block (label 1) on a table (label 0), as points.
/// let mut points = vec![];
/// let mut labels = vec![];
/// for i in 0..60 { for j in 0..60 {
///     points.push(Point3::new(0.5 + i as f64 * 0.01, -0.3 + j as f64 * 0.01, 0.72)); labels.push(0);
/// }}
/// for i in 0..13 { for j in 0..13 { for k in 0..13 {
///     if i % 12 == 0 || j % 12 == 0 || k == 12 {
///         points.push(Point3::new(0.77 + i as f64 * 0.005, -0.03 + j as f64 * 0.005, 0.72 + k as f64 * 0.005));
///         labels.push(1);
///     }
/// }}}
/// let cloud = PointCloud { points, normals: None, colors: None, labels: Some(labels) };
/// let r = sample_grasps(&cloud, 1, &GripperModel::pr2(), &GraspOptions::default(), &HeuristicScorer).unwrap();
/// assert!(!r.grasps.is_empty());
/// assert!(r.grasps[0].width < 0.088);
/// ```
pub fn sample_grasps(
    cloud: &PointCloud,
    target: u32,
    gripper: &GripperModel,
    opts: &GraspOptions,
    scorer: &dyn GraspScorer,
) -> Result<GraspResult, GraspError> {
    if cloud.points.is_empty() {
        return Err(GraspError::EmptyCloud);
    }
    let labels = cloud.labels.as_ref().ok_or(GraspError::NoLabels)?;
    super::check_fields(cloud)?;
    if target == 0 {
        return Err(GraspError::BackgroundTarget);
    }
    if !(opts.voxel > 0.0
        && opts.normal_radius > 0.0
        && opts.friction_deg > 0.0
        && opts.friction_deg < 90.0)
    {
        return Err(GraspError::InvalidOptions(
            "voxel, normal_radius and friction_deg must be positive (friction below 90)".into(),
        ));
    }
    let normals = cloud.normals.as_deref();
    // One pass over the frame, its two halves side by side: the first point that is not
    // finite, and the target's points (and normals) in order.
    let scan = |range: std::ops::Range<usize>| {
        let mut bad = None;
        let (mut tp, mut tn) = (Vec::new(), Vec::new());
        for i in range {
            let p = &cloud.points[i];
            if bad.is_none() && !p.coords.iter().all(|v| v.is_finite()) {
                bad = Some(i);
            }
            if labels[i] == target {
                tp.push(*p);
                tn.push(normals.map(|n| n[i]).unwrap_or_else(Vector3::zeros));
            }
        }
        (bad, tp, tn)
    };
    let half = cloud.points.len() / 2;
    let ((bad, mut tp, mut tn), (bad2, tp2, tn2)) =
        rayon::join(|| scan(0..half), || scan(half..cloud.points.len()));
    if let Some(i) = bad.or(bad2) {
        return Err(GraspError::NonFinite(i));
    }
    tp.extend(tp2);
    tn.extend(tn2);
    if tp.is_empty() {
        let mut present: Vec<u32> = labels.iter().copied().filter(|&l| l != 0).collect();
        present.sort_unstable();
        present.dedup();
        return Err(GraspError::UnknownTarget {
            label: target,
            present,
        });
    }
    let (vis, vis_hint) = voxelize(&tp, Some(&tn), opts.voxel);
    let centre =
        Point3::from(vis.iter().map(|p| p.coords).sum::<Vector3<f64>>() / vis.len() as f64);
    let radius_xy = vis
        .iter()
        .map(|p| (p.xy() - centre.xy()).norm())
        .fold(0.0, f64::max);
    let min_z = vis.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    // The visible footprint's principal-axes rectangle, shrunk by 3 mm.
    let rect = {
        let mut c = nalgebra::Matrix2::zeros();
        for p in &vis {
            let d = p.xy() - centre.xy();
            c += d * d.transpose();
        }
        let e = nalgebra::SymmetricEigen::new(c);
        let u: nalgebra::Vector2<f64> = e.eigenvectors.column(0).into();
        let w = nalgebra::Vector2::new(-u.y, u.x);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &vis {
            let d = p.xy() - centre.xy();
            lo = [lo[0].min(d.dot(&u)), lo[1].min(d.dot(&w))];
            hi = [hi[0].max(d.dot(&u)), hi[1].max(d.dot(&w))];
        }
        (u, w, lo, hi)
    };
    // A flat body wider than the opening every way (a plate, a disc): its only antipodal
    // pairs are its top and bottom faces, and the table is in the way of a finger under it.
    let top_z = vis.iter().map(|p| p.z).fold(f64::NEG_INFINITY, f64::max);
    // Its narrowest level width: the least extent of the visible points over directions
    // 3 degrees apart (the principal axes alone miss the narrow way across a lopsided
    // outline, and a body that fits the gripper some way is no plate).
    let narrowest = (0..60)
        .map(|k| {
            let a = (k as f64 * 3.0).to_radians();
            let (c, s) = (a.cos(), a.sin());
            let (lo, hi) = vis
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    let x = p.x * c + p.y * s;
                    (lo.min(x), hi.max(x))
                });
            hi - lo
        })
        .fold(f64::INFINITY, f64::min);
    // Four independent passes, three of them over the whole frame, run side by side: the
    // surface frames, the space the camera saw free, and the table's height under the
    // object, then the other things standing above it (the reach about the object's final
    // centre is taken below, on these few).
    let (frames, (free, (table_z, above))) = rayon::join(
        || Frames::new(&vis, &vis_hint, opts.normal_radius, opts.viewpoint, &centre),
        || {
            rayon::join(
                || {
                    opts.viewpoint
                        .map(|v| FreeSpace::new(v, &cloud.points, &vis))
                },
                || {
                    // The table under the object: background points around it, a little
                    // below its lowest visible point.
                    let mut table: Vec<f64> = cloud
                        .points
                        .iter()
                        .zip(labels)
                        .filter(|(p, l)| {
                            **l == 0
                                && p.z < min_z + 0.02
                                && within_xy(p, &centre, radius_xy + 0.15)
                        })
                        .map(|(p, _)| p.z)
                        .collect();
                    let table_z = if table.len() >= 20 {
                        // The median: the element a sort would put in the middle.
                        let mid = table.len() / 2;
                        *table.select_nth_unstable_by(mid, f64::total_cmp).1
                    } else {
                        min_z
                    };
                    let above: Vec<Point3<f64>> = cloud
                        .points
                        .iter()
                        .zip(labels)
                        .filter(|(p, l)| **l != target && (**l != 0 || p.z > table_z + 0.012))
                        .map(|(p, _)| *p)
                        .collect();
                    (table_z, above)
                },
            )
        },
    );
    if top_z - table_z < FLAT_HEIGHT && narrowest > gripper.max_opening - 2.0 * MIN_CLEARANCE {
        return Ok(GraspResult {
            grasps: Vec::new(),
            candidates: 0,
            stats: GraspStats::default(),
            reason: Some(NoGraspReason::Flat),
            body_axis: None,
        });
    }
    let in_rect = |q: &Point3<f64>| {
        let (u, w, lo, hi) = &rect;
        let d = q.xy() - centre.xy();
        let (a, b) = (d.dot(u), d.dot(w));
        a > lo[0] + 0.003 && a < hi[0] - 0.003 && b > lo[1] + 0.003 && b < hi[1] - 0.003
    };
    // The side surfaces (normals near horizontal) carry the outline for the completion.
    let sides: Vec<Point3<f64>> = (0..vis.len())
        .filter(|&i| frames.normals[i].z.abs() < 0.5)
        .map(|i| vis[i])
        .collect();
    let side_normals: Vec<f64> = (0..vis.len())
        .filter(|&i| frames.normals[i].z.abs() < 0.5)
        .map(|i| frames.normals[i].y.atan2(frames.normals[i].x))
        .collect();
    let (completion, axis, spine) = complete_by_symmetry(
        &vis,
        &sides,
        faceted(&side_normals),
        table_z,
        opts.viewpoint,
    );
    // A round body's hidden volume lies within its fitted radius: the footprint's rectangle
    // has corners that a cylinder does not (a cup held across such a corner's chord looked
    // as wide as across its middle).
    let in_body =
        |q: &Point3<f64>| axis.is_none_or(|(a, r)| (q.xy().coords - a).norm() <= r + 0.003);
    // An open round container (a bowl, a cup, a mug): its highest points are on the rim,
    // and inside the rim it is seen well below the top (a bottle's highest points are its
    // neck; a can is seen inside the rim only at its top). Its rim is pinched across the
    // wall, closing radially and level (the wall is upright near the rim): the approach
    // leans along the rim's tangent, which keeps the closing level where a lean towards
    // the centre would tilt it.
    let rim = axis.filter(|&(a, r)| {
        let d = |p: &Point3<f64>| (p.xy().coords - a).norm();
        let highest = vis.iter().filter(|p| p.z > top_z - 0.01);
        let (n_top, n_rim) =
            highest.fold((0, 0), |(n, m), p| (n + 1, m + usize::from(d(p) > 0.7 * r)));
        // Seen inside: well below the top, either well within the rim (the floor) or on
        // the far half (its inner wall; a closed body shows no far side below its top).
        let towards = opts
            .viewpoint
            .map(|v| v.xy().coords - a)
            .and_then(|t| t.try_normalize(1e-9));
        let inside = vis
            .iter()
            .filter(|p| {
                let v = p.xy().coords - a;
                p.z < top_z - 0.02
                    && (v.norm() < r - 0.012
                        || towards.is_some_and(|t| v.dot(&t) < -0.3 * v.norm() && v.norm() < r))
            })
            .count();
        n_rim * 10 >= n_top * 8 && inside >= 5
    });
    // Solid: the visible surface and the unseen volume under it, down to the table, and
    // (when the viewpoint is known) the volume it hides from the camera, within the
    // segment's footprint: a hidden inner wall may be anywhere in that shadow.
    let carved = |q: &Point3<f64>| free.as_ref().is_some_and(|f| f.seen_free(q));
    let mut solid = vis.clone();
    for p in &vis {
        let mut z = p.z - 0.01;
        while z > table_z + 0.004 {
            let q = Point3::new(p.x, p.y, z);
            if !carved(&q) {
                solid.push(q);
            }
            z -= 0.01;
        }
        if let Some(v) = opts.viewpoint {
            let d = (p - v).normalize();
            let mut q = p + d * 0.008;
            // An open container's wall is thin: what it hides beyond that is its inside.
            let depth = if rim.is_some() {
                OPEN_WALL
            } else {
                f64::INFINITY
            };
            while q.z > table_z + 0.004
                && (q - p).norm() <= depth
                && (q.xy() - centre.xy()).norm() <= radius_xy
                && in_rect(&q)
                && in_body(&q)
            {
                solid.push(q);
                q += d * 0.008;
            }
        }
    }
    solid.extend(completion.into_iter().filter(|q| !carved(q)));
    // The object's centre: the fitted axis of a round object (the visible points' centroid
    // leans towards the camera), else the centroid.
    let centre = match axis {
        Some((a, _)) => Point3::new(a.x, a.y, centre.z),
        None => centre,
    };
    let reach = radius_xy + 0.3;
    // The solid's and the obstacles' point sets, and the hands to search, side by side.
    let ((solid, solid_centre, solid_radius), (obstacles, jobs)) = rayon::join(
        || {
            // The extrusions and the completion repeat points many times over: one per
            // voxel, at the grids' resolution, is all the search and the contact test need.
            let solid = voxelize_in_halves(&solid, SOLID_VOXEL);
            let (lo, hi) = solid.iter().fold(
                (
                    Vector3::repeat(f64::INFINITY),
                    Vector3::repeat(f64::NEG_INFINITY),
                ),
                |(lo, hi), q| (lo.inf(&q.coords), hi.sup(&q.coords)),
            );
            let solid_centre = Point3::from((lo + hi) / 2.0);
            let solid_radius = solid
                .iter()
                .map(|q| (q - solid_centre).norm())
                .fold(0.0, f64::max);
            (Soa::new(&solid, centre.coords), solid_centre, solid_radius)
        },
        || {
            let others: Vec<Point3<f64>> = above
                .into_iter()
                .filter(|p| within_xy(p, &centre, reach))
                .collect();
            let (obstacles, _) = voxelize(&others, None, opts.voxel);
            let jobs = hand_jobs(&vis, &frames, opts, &centre, spine.as_ref(), rim, top_z);
            (Soa::new(&obstacles, centre.coords), jobs)
        },
    );
    let scene = Scene {
        gripper,
        opts,
        solid_centre,
        solid_radius,
        solid,
        obstacles,
        table_z,
        centre,
    };
    let friction = opts.friction_deg.to_radians();
    let mut stats = GraspStats::default();
    let mut candidates = 0;
    let mut out: Vec<Grasp> = Vec::new();
    // The searches are independent: in parallel, merged in job order (deterministic).
    // Hands that cannot clear the table at any depth collide without a search.
    let results: Vec<Outcome> = jobs
        .par_iter()
        .map(|(p, r)| {
            if scene.may_clear_table(p, r) {
                scene.search(p, r)
            } else {
                Outcome::Collides
            }
        })
        .collect();
    for oc in results {
        stats.orientations += 1;
        match oc {
            Outcome::TooWide => stats.too_wide += 1,
            Outcome::Collides => stats.collisions += 1,
            Outcome::TooFew => stats.too_few_points += 1,
            Outcome::Found(pls) => {
                for (pl, (angle, npts)) in pls {
                    candidates += 1;
                    if npts < opts.min_points || angle > 1.75 * friction {
                        stats.not_antipodal += 1;
                        continue;
                    }
                    // Outside the cone as estimated from one view, but not far: kept as
                    // a fallback, ranked after every grasp inside it.
                    let fallback = angle > friction;
                    if fallback {
                        stats.not_antipodal += 1;
                    } else {
                        stats.passed += 1;
                    }
                    let x = pl.pose.rotation * Vector3::x();
                    let centre_pt = pl.pose
                        * Point3::new((gripper.pad_x[0] + gripper.pad_x[1]) / 2.0, 0.0, 0.0);
                    let features = GraspFeatures {
                        antipodal_angle: angle,
                        points: npts,
                        centring: (centre_pt.xy() - scene.centre.xy()).norm(),
                        clearance: (pl.opening - pl.width) / 2.0,
                        margin: pl.margin,
                        approach_down: -x.z,
                        approach_forward: x.x,
                        height: centre_pt.z - table_z,
                        closing_tilt: (pl.pose.rotation * Vector3::y()).z.abs(),
                    };
                    out.push(Grasp {
                        pose: pl.pose,
                        width: pl.width,
                        opening: pl.opening,
                        score: scorer.score(&features, friction)
                            - if fallback { 10.0 } else { 0.0 },
                        features,
                        reachable: false,
                        q: None,
                    });
                }
            }
        }
    }
    candidates += stats.too_wide + stats.collisions + stats.too_few_points;
    out.sort_by(|a, b| b.score.total_cmp(&a.score));
    // Non-maximum suppression: one grasp per 1 cm and 20 degrees (the hand is symmetric
    // under a half turn about its approach axis).
    let mut kept: Vec<Grasp> = Vec::new();
    for g in out {
        let similar = kept.iter().any(|k| {
            let dp = (k.pose.translation.vector - g.pose.translation.vector).norm();
            let ax = (k.pose.rotation * Vector3::x()).dot(&(g.pose.rotation * Vector3::x()));
            let ay = (k.pose.rotation * Vector3::y())
                .dot(&(g.pose.rotation * Vector3::y()))
                .abs();
            dp < 0.01 && ax > 20f64.to_radians().cos() && ay > 20f64.to_radians().cos()
        });
        if !similar {
            kept.push(g);
            if kept.len() >= opts.max_grasps {
                break;
            }
        }
    }
    // The footprint's narrowest extent (above): wider than the opening explains everything.
    let reason = if kept.is_empty() {
        Some(if narrowest > gripper.max_opening - 2.0 * MIN_CLEARANCE {
            NoGraspReason::TooWide
        } else if stats.not_antipodal > 0 {
            NoGraspReason::NotAntipodal
        } else if stats.collisions > 0 {
            NoGraspReason::Collisions
        } else if stats.too_wide > 0 {
            NoGraspReason::TooWide
        } else {
            NoGraspReason::TooFewPoints
        })
    } else {
        None
    };
    Ok(GraspResult {
        grasps: kept,
        candidates,
        stats,
        reason,
        body_axis: axis.map(|(a, r)| [a.x, a.y, r]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn within_xy_is_the_distance_test_it_stands_for() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let c = Point3::new(0.6, -0.1, 0.7);
        let (mut inside, mut near) = (0, 0);
        for _ in 0..200_000 {
            let r = rng.random_range(0.01..0.5);
            let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            // Half of them within a few rounding steps of the circle.
            let d = if rng.random_bool(0.5) {
                near += 1;
                r * (1.0 + rng.random_range(-4e-16..4e-16))
            } else {
                rng.random_range(0.0..2.0 * r)
            };
            let p = Point3::new(c.x + d * phi.cos(), c.y + d * phi.sin(), rng.random());
            let want = (p.xy() - c.xy()).norm() < r;
            assert_eq!(within_xy(&p, &c, r), want, "{p} {r}");
            inside += usize::from(want);
        }
        assert!(inside > 50_000 && near > 50_000);
    }

    #[test]
    fn voxelizing_in_halves_is_voxelizing_at_once() {
        // 20,000 points in a 6 cm cube, several to a 3 mm voxel, some on voxel edges: the
        // same averages in the same order, bit for bit.
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let pts: Vec<Point3<f64>> = (0..20_000)
            .map(|i| {
                if i % 10 == 0 {
                    Point3::new(0.003 * rng.random_range(0..20) as f64, 0.1, 0.7)
                } else {
                    Point3::new(
                        rng.random_range(-0.03..0.03),
                        rng.random_range(0.07..0.13),
                        rng.random_range(0.7..0.76),
                    )
                }
            })
            .collect();
        let bits = |v: &[Point3<f64>]| -> Vec<u64> {
            v.iter()
                .flat_map(|p| p.coords.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
                .collect()
        };
        let halves = voxelize_in_halves(&pts, SOLID_VOXEL);
        assert!(halves.len() > 5000);
        assert_eq!(bits(&halves), bits(&voxelize(&pts, None, SOLID_VOXEL).0));
    }

    #[test]
    fn fast_floor_matches_floor() {
        for v in [
            -2.0, -1.5, -1.0, -0.5, -1e-12, 0.0, 1e-12, 0.5, 1.0, 1.5, 2.0, 26.0, -26.0, 25.999,
        ] {
            assert_eq!(floor_i64(v), v.floor() as i64, "{v}");
        }
        let mut x = -3.7f64;
        while x < 3.7 {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x}");
            x += 0.0137;
        }
    }

    #[test]
    fn grid_queries_are_what_a_count_of_the_cells_says() {
        // Random points of random classes in a grid of the search's size, some in rows past
        // the first word's 64; every rectangle query, clamped at the edges as the search's
        // are, against a count of the points inside it.
        let (rows, cols) = (66usize, 52usize);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut s = Scratch::default();
        s.reset(rows, cols);
        let mut pts: Vec<(usize, usize, u32)> = Vec::new();
        for _ in 0..150 {
            let (r, c) = (rng.random_range(0..rows), rng.random_range(0..cols));
            let class = rng.random_range(0..4usize);
            s.bits[c * COLUMN_WORDS + class * ROW_WORDS + (r >> 6)] |= 1 << (r & 63);
            if class == 0 {
                s.pad[r * cols + c] += 1;
            }
            pts.push((r, c, 1 << class));
        }
        let grids = Grids {
            bits: &s.bits,
            pad: &s.pad,
            rows: rows as i64,
            cols: cols as i64,
        };
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..4000 {
            let r0 = rng.random_range(-3..rows as i64 + 3);
            let r1 = r0 + rng.random_range(-1..30);
            let c0 = rng.random_range(-3..cols as i64 + 3);
            let c1 = c0 + rng.random_range(-1..20);
            let classes = rng.random_range(1..16u32);
            let inside = |&&(r, c, _): &&(usize, usize, u32)| {
                (r0..r1).contains(&(r as i64)) && (c0..c1).contains(&(c as i64))
            };
            let want = pts.iter().filter(inside).any(|p| p.2 & classes != 0);
            assert_eq!(
                grids.any(classes, r0, r1, c0, c1),
                want,
                "{r0} {r1} {c0} {c1}"
            );
            let pads = pts.iter().filter(inside).filter(|p| p.2 == PAD_PTS).count();
            assert_eq!(grids.pad_points(r0, r1, c0, c1) as usize, pads);
            if want { hits += 1 } else { misses += 1 }
        }
        assert!(hits > 500 && misses > 500, "{hits} {misses}");
        // Emptying the window leaves nothing.
        s.clear(cols, (0, rows), (0, cols));
        assert!(s.bits.iter().all(|&w| w == 0) && s.pad.iter().all(|&n| n == 0));
    }

    /// The bit patterns of a search's outcome.
    fn digest(o: &Outcome) -> Vec<u64> {
        match o {
            Outcome::TooWide => vec![1],
            Outcome::Collides => vec![2],
            Outcome::TooFew => vec![3],
            Outcome::Found(f) => f
                .iter()
                .flat_map(|(pl, (angle, n))| {
                    let t = pl.pose.translation.vector;
                    let q = pl.pose.rotation.coords;
                    [t.x, t.y, t.z, q.x, q.y, q.z, q.w, pl.width, pl.opening]
                        .into_iter()
                        .chain([pl.margin, *angle, *n as f64])
                        .map(f64::to_bits)
                })
                .collect(),
        }
    }

    /// A hand rotation approaching from above or the side, turned at random about itself.
    fn random_hand(rng: &mut ChaCha8Rng) -> Rotation3<f64> {
        let (az, yaw) = (
            rng.random_range(-1.0..0.3f64),
            rng.random_range(0.0..std::f64::consts::TAU),
        );
        let h = (1.0 - az * az).sqrt();
        let x = Vector3::new(h * yaw.cos(), h * yaw.sin(), az);
        let side = x.cross(&Vector3::new(0.3, -0.5, 0.8)).normalize();
        let roll = rng.random_range(0.0..std::f64::consts::PI);
        let y = side * roll.cos() + x.cross(&side) * roll.sin();
        Rotation3::from_basis_unchecked(&[x, y, x.cross(&y)])
    }

    /// A random point of a 6 x 4 cm box's `solid` on its top face (`top` above `centre`)
    /// or one of its sides.
    fn face_point(
        rng: &mut ChaCha8Rng,
        solid: &[Point3<f64>],
        centre: &Point3<f64>,
        top: f64,
    ) -> Point3<f64> {
        loop {
            let q = solid[rng.random_range(0..solid.len())];
            let d = q - centre;
            if d.z > top || d.x.abs() > 0.029 || d.y.abs() > 0.019 {
                return q;
            }
        }
    }

    /// A search scene of `solid` and `others` on a table at `table_z`, its bounding sphere
    /// about `solid_centre`.
    fn test_scene<'a>(
        gripper: &'a GripperModel,
        opts: &'a GraspOptions,
        solid: &[Point3<f64>],
        others: &[Point3<f64>],
        table_z: f64,
        centre: Point3<f64>,
        solid_centre: Point3<f64>,
    ) -> Scene<'a> {
        let solid_radius = solid
            .iter()
            .map(|q| (q - solid_centre).norm())
            .fold(0.0, f64::max);
        Scene {
            gripper,
            opts,
            solid: Soa::new(solid, centre.coords),
            obstacles: Soa::new(others, centre.coords),
            table_z,
            centre,
            solid_centre,
            solid_radius,
        }
    }

    /// A solid box's points at 3 mm from corner `lo` to corner `hi`.
    fn solid_box(lo: [f64; 3], hi: [f64; 3]) -> Vec<Point3<f64>> {
        let n = |a: usize| ((hi[a] - lo[a]) / 0.003).round() as usize;
        let mut pts = Vec::new();
        for i in 0..=n(0) {
            for j in 0..=n(1) {
                for k in 0..=n(2) {
                    pts.push(Point3::new(
                        lo[0] + 0.003 * i as f64,
                        lo[1] + 0.003 * j as f64,
                        lo[2] + 0.003 * k as f64,
                    ));
                }
            }
        }
        pts
    }

    #[test]
    fn binning_the_palm_s_slab_late_finds_what_binning_it_first_finds() {
        // A box (6 x 4 x 8 cm) on a table at 0.72 m, a taller one 4 cm beside it and a low
        // one 3 cm in front as other things: hands about random points of its surface. The
        // search that bins the palm's slab only once a placement has passed the fingers'
        // tests and the one that bins it first find the same, bit for bit; many hands find
        // placements and many do not.
        let gripper = GripperModel::pr2();
        let opts = GraspOptions::default();
        let table_z = 0.72;
        let solid = solid_box([0.57, -0.02, table_z], [0.63, 0.02, table_z + 0.08]);
        let mut others = solid_box([0.57, 0.06, table_z], [0.6, 0.09, table_z + 0.15]);
        others.extend(solid_box(
            [0.5, -0.05, table_z],
            [0.53, 0.05, table_z + 0.03],
        ));
        let centre = Point3::new(0.6, 0.0, table_z + 0.04);
        let scene = test_scene(&gripper, &opts, &solid, &others, table_z, centre, centre);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut found, mut not) = (0, 0);
        for _ in 0..1500 {
            let p = face_point(&mut rng, &solid, &centre, 0.039);
            let r = random_hand(&mut rng);
            let lazy = scene.search_in(&p, &r, true);
            assert_eq!(digest(&lazy), digest(&scene.search_in(&p, &r, false)));
            if matches!(lazy, Outcome::Found(_)) {
                found += 1;
            } else {
                not += 1;
            }
        }
        assert!(found > 100 && not > 100, "found {found}, not {not}");
    }

    #[test]
    fn hands_skipped_for_the_table_would_have_found_nothing() {
        // A low box (6 x 4 x 3 cm) on a table at 0.72 m, solid at 3 mm: hands approaching
        // from above and the sides, turned at random, about random points of its top and
        // sides. Every hand `may_clear_table` rules out must find no placement when
        // searched; some must be ruled out, some must find one.
        let gripper = GripperModel::pr2();
        let opts = GraspOptions::default();
        let table_z = 0.72;
        let solid = solid_box([0.57, -0.02, table_z], [0.63, 0.019, table_z + 0.03]);
        let centre = Point3::new(0.6, 0.0, table_z + 0.015);
        let solid_centre = Point3::new(0.6, -0.0005, table_z + 0.015);
        let scene = test_scene(&gripper, &opts, &solid, &[], table_z, centre, solid_centre);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut skipped, mut found) = (0, 0);
        for _ in 0..1500 {
            // A point on its top face or one of its sides.
            let p = face_point(&mut rng, &solid, &solid_centre, 0.014);
            // Approaches from above and from the sides, turned at random about themselves.
            let r = random_hand(&mut rng);
            let searched = scene.search(&p, &r);
            // The build `search` picked (AVX2 where the processor has it) and the baseline
            // build find the same, bit for bit.
            assert_eq!(digest(&searched), digest(&scene.search_in(&p, &r, true)));
            if !scene.may_clear_table(&p, &r) {
                skipped += 1;
                assert!(
                    !matches!(searched, Outcome::Found(_)),
                    "a skipped hand at {p:?} finds a placement"
                );
            } else if matches!(searched, Outcome::Found(_)) {
                found += 1;
            }
        }
        assert!(
            skipped > 100 && found > 10,
            "skipped {skipped} found {found}"
        );
    }

    #[test]
    fn every_point_lies_in_its_block_s_sphere_and_the_filling_is_far() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let origin = Vector3::new(0.6, -0.1, 0.75);
        let pts: Vec<Point3<f64>> = (0..8003)
            .map(|_| {
                Point3::from(
                    origin
                        + Vector3::new(
                            rng.random_range(-0.05..0.05),
                            rng.random_range(-0.05..0.05),
                            rng.random_range(-0.05..0.05),
                        ),
                )
            })
            .collect();
        let s = Soa::new(&pts, origin);
        assert_eq!(s.x.len(), s.blocks.len() * BLOCK);
        assert_eq!(s.blocks.len(), 8003usize.div_ceil(BLOCK));
        let mut seen = Vec::new();
        for (b, c) in s.blocks.iter().enumerate() {
            for i in b * BLOCK..(b + 1) * BLOCK {
                let (x, y, z) = (s.x[i], s.y[i], s.z[i]);
                if x == FILL {
                    // Filling only at the end of the last block.
                    assert_eq!(b, s.blocks.len() - 1);
                    continue;
                }
                let d = ((x - c[0]).powi(2) + (y - c[1]).powi(2) + (z - c[2]).powi(2)).sqrt();
                assert!(
                    d <= c[3],
                    "point {i} is {d} from its block's centre, radius {}",
                    c[3]
                );
                seen.push([x, y, z]);
            }
        }
        // The same points, reordered.
        assert_eq!(seen.len(), pts.len());
        let mut want: Vec<[f32; 3]> = pts
            .iter()
            .map(|p| {
                let d = p.coords - origin;
                [d.x as f32, d.y as f32, d.z as f32]
            })
            .collect();
        let key = |a: &[f32; 3]| (a[0].to_bits(), a[1].to_bits(), a[2].to_bits());
        want.sort_by_key(key);
        seen.sort_by_key(key);
        assert_eq!(want, seen);
        // Morton order keeps blocks compact: 16 of these points fill a cube of 1.26 cm
        // (in the order given, a block would span the whole 10 cm box).
        let mean_r = s.blocks.iter().map(|b| b[3]).sum::<f32>() / s.blocks.len() as f32;
        assert!(mean_r < 0.02, "mean block radius {mean_r}");
    }

    #[test]
    fn blocks_are_faceted_and_cylinders_are_not() {
        // Two faces of a block seen at an angle: normals in two directions.
        let block: Vec<f64> = (0..60)
            .map(|i| if i % 2 == 0 { 0.3 } else { 1.87 })
            .collect();
        assert!(faceted(&block));
        // A cylinder's side: normals spread over half a turn.
        let cyl: Vec<f64> = (0..60).map(|i| -1.5 + 3.0 * i as f64 / 59.0).collect();
        assert!(!faceted(&cyl));
    }
}
