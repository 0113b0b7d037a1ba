//! Placement distributions: a pixelwise probability map over the table (a top-down grid in
//! `base_footprint`) for a relation and a reference object. [`PlacementSource`] is the
//! trait the ONNX relation network and the geometric prior both implement.

use nalgebra::Vector2;

use super::{PlaceScene, Relation, relation::Body};

/// A top-down grid of placement probabilities over the table.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementMap {
    /// World (x, y) of cell (0, 0)'s centre.
    pub origin: Vector2<f64>,
    /// Cell size (m).
    pub cell: f64,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Values, row-major over y then x (`values[iy * nx + ix]`), summing to 1 (or all 0).
    pub values: Vec<f64>,
}

impl PlacementMap {
    /// An all-zero map covering the table with `cell`-metre cells.
    pub fn over_table(scene: &PlaceScene, cell: f64) -> PlacementMap {
        let size = scene.table_max - scene.table_min;
        let nx = (size.x / cell).ceil().max(1.0) as usize;
        let ny = (size.y / cell).ceil().max(1.0) as usize;
        PlacementMap {
            origin: scene.table_min + Vector2::repeat(cell / 2.0),
            cell,
            nx,
            ny,
            values: vec![0.0; nx * ny],
        }
    }

    /// The centre of cell (ix, iy).
    pub fn centre(&self, ix: usize, iy: usize) -> Vector2<f64> {
        self.origin + Vector2::new(ix as f64, iy as f64) * self.cell
    }

    /// The value at a world point (bilinear; 0 outside).
    pub fn at(&self, p: &Vector2<f64>) -> f64 {
        let f = (p - self.origin) / self.cell;
        if f.x < 0.0 || f.y < 0.0 || f.x > (self.nx - 1) as f64 || f.y > (self.ny - 1) as f64 {
            return 0.0;
        }
        let (ix, iy) = (f.x.floor() as usize, f.y.floor() as usize);
        let (ix1, iy1) = ((ix + 1).min(self.nx - 1), (iy + 1).min(self.ny - 1));
        let (tx, ty) = (f.x - ix as f64, f.y - iy as f64);
        let v = |x: usize, y: usize| self.values[y * self.nx + x];
        (1.0 - ty) * ((1.0 - tx) * v(ix, iy) + tx * v(ix1, iy))
            + ty * ((1.0 - tx) * v(ix, iy1) + tx * v(ix1, iy1))
    }

    /// The centre of the cell with the largest value, if any value is positive.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Vector2;
    /// use pickplace::place::PlacementMap;
    /// let mut m = PlacementMap { origin: Vector2::zeros(), cell: 0.1, nx: 3, ny: 2, values: vec![0.0; 6] };
    /// assert_eq!(m.best(), None);
    /// m.values[4] = 1.0; // ix 1, iy 1
    /// assert!((m.best().unwrap() - Vector2::new(0.1, 0.1)).norm() < 1e-12);
    /// ```
    pub fn best(&self) -> Option<Vector2<f64>> {
        (0..self.values.len())
            .max_by(|&a, &b| self.values[a].total_cmp(&self.values[b]))
            .filter(|&k| self.values[k] > 0.0)
            .map(|k| self.centre(k % self.nx, k / self.nx))
    }

    /// The largest value.
    pub fn max(&self) -> f64 {
        self.values.iter().copied().fold(0.0, f64::max)
    }

    /// Scales the values to sum to 1 (leaves an all-zero map alone).
    pub fn normalize(&mut self) {
        let s: f64 = self.values.iter().sum();
        if s > 0.0 {
            for v in &mut self.values {
                *v /= s;
            }
        }
    }

    /// Seeds for the optimiser: the map's cells above `floor` times the maximum, best
    /// first, greedily kept at least `spacing` metres apart (so local maxima first, then
    /// the rest of the mass spread out).
    pub fn modes(&self, floor: f64, spacing: f64, max: usize) -> Vec<Vector2<f64>> {
        let top = self.max();
        if top <= 0.0 {
            return Vec::new();
        }
        let mut cells: Vec<(f64, Vector2<f64>)> = Vec::new();
        for iy in 0..self.ny {
            for ix in 0..self.nx {
                let v = self.values[iy * self.nx + ix];
                if v >= floor * top && v > 0.0 {
                    cells.push((v, self.centre(ix, iy)));
                }
            }
        }
        cells.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut out: Vec<Vector2<f64>> = Vec::new();
        for (_, p) in cells {
            if out.iter().all(|q| (q - p).norm() >= spacing) {
                out.push(p);
                if out.len() >= max {
                    break;
                }
            }
        }
        out
    }
}

/// Where a relation puts things: a map over the table for placing `held` in relation `rel`
/// to object `reference` (an index into `scene.objects`).
pub trait PlacementSource {
    /// The placement distribution.
    fn map(&self, scene: &PlaceScene, held: &Body, rel: Relation, reference: usize)
    -> PlacementMap;
}

/// The geometric prior: for the side relations a Gaussian bump just beyond the reference
/// in the relation's direction (its distance grown by both objects' extents), for `on top`
/// and `inside` a bump on the reference's (inner) footprint; zero where the relation's
/// definition cannot hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometricPrior {
    /// Map cell (m) [0.01].
    pub cell: f64,
    /// Gap beyond touching that the bump is centred on (m) [0.04].
    pub gap: f64,
    /// Spread along the relation's direction (m) [0.05].
    pub sigma_along: f64,
    /// Spread across it (m) [0.03].
    pub sigma_across: f64,
}

impl Default for GeometricPrior {
    fn default() -> Self {
        GeometricPrior {
            cell: 0.01,
            gap: 0.04,
            sigma_along: 0.05,
            sigma_across: 0.03,
        }
    }
}

impl PlacementSource for GeometricPrior {
    fn map(
        &self,
        scene: &PlaceScene,
        held: &Body,
        rel: Relation,
        reference: usize,
    ) -> PlacementMap {
        let mut m = PlacementMap::over_table(scene, self.cell);
        let r = &scene.objects[reference].body;
        let c = r.centre.xy();
        match rel.direction() {
            Some(dir) => {
                let across = Vector2::new(-dir.y, dir.x);
                let reach = r.support(&dir) + held.support(&dir) + self.gap;
                let t = c + dir * reach;
                for iy in 0..m.ny {
                    for ix in 0..m.nx {
                        let p = m.centre(ix, iy);
                        let d = p - c;
                        if d.dot(&dir) <= r.support(&dir) + held.support(&dir) {
                            continue;
                        }
                        let a = (p - t).dot(&dir) / self.sigma_along;
                        let b = (p - t).dot(&across) / self.sigma_across;
                        m.values[iy * m.nx + ix] = (-0.5 * (a * a + b * b)).exp();
                    }
                }
            }
            None => {
                let wall = if rel == Relation::Inside {
                    scene.objects[reference].wall
                } else {
                    0.0
                };
                let s = (r.size.x.min(r.size.y) / 2.0 - wall).max(0.005) / 2.0;
                for iy in 0..m.ny {
                    for ix in 0..m.nx {
                        let p = m.centre(ix, iy);
                        if !r.footprint_contains(p.x, p.y, wall) {
                            continue;
                        }
                        let d = (p - c) / s;
                        m.values[iy * m.nx + ix] = (-0.5 * d.norm_squared()).exp();
                    }
                }
            }
        }
        m.normalize();
        m
    }
}

/// Another source's map multiplied by a mask (for instance where the arm can reach),
/// bilinearly sampled from a coarser grid.
#[derive(Debug, Clone)]
pub struct Masked<'a> {
    /// The distribution.
    pub inner: &'a dyn PlacementSource,
    /// Values in [0, 1] over the table.
    pub mask: PlacementMap,
}

impl std::fmt::Debug for dyn PlacementSource + '_ {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PlacementSource")
    }
}

impl PlacementSource for Masked<'_> {
    fn map(
        &self,
        scene: &PlaceScene,
        held: &Body,
        rel: Relation,
        reference: usize,
    ) -> PlacementMap {
        let mut m = self.inner.map(scene, held, rel, reference);
        for iy in 0..m.ny {
            for ix in 0..m.nx {
                let c = m.centre(ix, iy);
                m.values[iy * m.nx + ix] *= self.mask.at(&c);
            }
        }
        m.normalize();
        m
    }
}
