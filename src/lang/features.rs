//! What the grounding sees of each segment, from pixels and depth only: colour (white-
//! balanced against the table, robust to shading), shape features for the category, and the
//! footprint and height for locations and relations.

use nalgebra::{Point3, Vector2};
use serde::{Deserialize, Serialize};

use crate::world::camera::Frame;
use crate::world::segment::{Plane, Segment};
use crate::world::{Category, Color, TABLE_RGB};

/// Number of shape features.
pub const NUM_FEATURES: usize = 9;

/// Names of the shape features, in order.
pub const FEATURE_NAMES: [&str; NUM_FEATURES] = [
    "log height",
    "log length",
    "log width",
    "width / length",
    "directional extent spread",
    "hollowness",
    "height / length",
    "points beyond the rim circle",
    "bend",
];

/// One segment as the grounding sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentView {
    /// The segment's label.
    pub label: u32,
    /// 3-D centroid of its points (`base_footprint`).
    pub centroid: Point3<f64>,
    /// Centre of its footprint (middle of the points' extent along its principal axes).
    pub centre: Vector2<f64>,
    /// Footprint extents along its principal axes (m), length >= width.
    pub extent: Vector2<f64>,
    /// Yaw of the length axis (rad).
    pub yaw: f64,
    /// Height above the table (m).
    pub height: f64,
    /// Image box `[u0, v0, u1, v1]`.
    pub bbox: [usize; 4],
    /// Estimated albedo (linear RGB, white-balanced by the table).
    pub albedo: [f64; 3],
    /// Probability of each colour (in [`Color::ALL`] order).
    pub color: [f64; 10],
    /// Shape features (see [`FEATURE_NAMES`]).
    pub shape: [f64; NUM_FEATURES],
    /// Probability of each category (in [`Category::ALL`] order).
    pub category: [f64; 10],
}

fn lin(c: f64) -> f64 {
    let x = c / 255.0;
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// The lit colour of a set of pixels: the mean of the brighter half (linear RGB).
fn lit_colour(rgb: &[[u8; 3]], pixels: &[usize]) -> [f64; 3] {
    let mut v: Vec<[f64; 3]> = pixels
        .iter()
        .map(|&i| {
            let c = rgb[i];
            [lin(c[0] as f64), lin(c[1] as f64), lin(c[2] as f64)]
        })
        .collect();
    if v.is_empty() {
        return [0.0; 3];
    }
    v.sort_by(|a, b| (a[0] + a[1] + a[2]).total_cmp(&(b[0] + b[1] + b[2])));
    let half = &v[v.len() / 2..];
    let n = half.len() as f64;
    let mut s = [0.0; 3];
    for c in half {
        for k in 0..3 {
            s[k] += c[k];
        }
    }
    s.map(|x| x / n)
}

/// Colour probabilities of an albedo estimate: chromaticity decides the hue, log luminance
/// (loosely) the lightness.
pub fn colour_probabilities(albedo: &[f64; 3]) -> [f64; 10] {
    let chroma = |c: &[f64; 3]| {
        let s = (c[0] + c[1] + c[2]).max(1e-6);
        (c[0] / s, c[1] / s, s)
    };
    let (r, g, s) = chroma(albedo);
    let mut logits = [0.0; 10];
    for (k, c) in Color::ALL.iter().enumerate() {
        let a = c.rgb().map(|v| lin(v as f64));
        let (rr, gg, ss) = chroma(&a);
        let dc = ((r - rr).powi(2) + (g - gg).powi(2)).sqrt() / 0.05;
        let dl = (s.max(1e-4) / ss).ln() / 0.6;
        logits[k] = -0.5 * (dc * dc + dl * dl);
    }
    softmax(&logits)
}

fn softmax(l: &[f64; 10]) -> [f64; 10] {
    let m = l.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let e = l.map(|x| (x - m).exp());
    let s: f64 = e.iter().sum();
    e.map(|x| x / s)
}

/// Shape features of a segment's points above a table at `table_z`; also the footprint
/// centre, extents (length, width) and yaw, and the height.
pub fn shape_features(
    points: &[Point3<f64>],
    table_z: f64,
) -> ([f64; NUM_FEATURES], Vector2<f64>, Vector2<f64>, f64, f64) {
    let n = points.len().max(1) as f64;
    let mut zs: Vec<f64> = points.iter().map(|p| p.z - table_z).collect();
    zs.sort_by(f64::total_cmp);
    let pct = |v: &[f64], q: f64| -> f64 {
        if v.is_empty() {
            0.0
        } else {
            v[((v.len() - 1) as f64 * q).round() as usize]
        }
    };
    let height = pct(&zs, 0.98).max(0.005);
    let m = points.iter().map(|p| p.coords.xy()).sum::<Vector2<f64>>() / n;
    let mut c = nalgebra::Matrix2::zeros();
    for p in points {
        let d = p.coords.xy() - m;
        c += d * d.transpose();
    }
    let e = nalgebra::SymmetricEigen::new(c);
    let (imax, imin) = if e.eigenvalues[0] >= e.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    let u: Vector2<f64> = e.eigenvectors.column(imax).into();
    let w: Vector2<f64> = e.eigenvectors.column(imin).into();
    let along = |dir: &Vector2<f64>| {
        let mut v: Vec<f64> = points
            .iter()
            .map(|p| (p.coords.xy() - m).dot(dir))
            .collect();
        v.sort_by(f64::total_cmp);
        (pct(&v, 0.01), pct(&v, 0.99))
    };
    let (a0, a1) = along(&u);
    let (b0, b1) = along(&w);
    let length = (a1 - a0).max(0.005);
    let width = (b1 - b0).max(0.005);
    let centre = m + u * (a0 + a1) / 2.0 + w * (b0 + b1) / 2.0;
    // Extents in eight directions: round footprints keep them equal.
    let mut ext: Vec<f64> = (0..8)
        .map(|k| {
            let t = std::f64::consts::PI * k as f64 / 8.0;
            let (lo, hi) = along(&Vector2::new(t.cos(), t.sin()));
            hi - lo
        })
        .collect();
    ext.sort_by(f64::total_cmp);
    let spread = ext[7] / ext[0].max(1e-3);
    // The rim: the top tenth of the points, its centre by a circle fit, its radius the
    // outermost of them.
    let rim: Vec<Vector2<f64>> = points
        .iter()
        .filter(|p| p.z - table_z > 0.85 * height)
        .map(|p| p.coords.xy())
        .collect();
    let (hollow, out) = match circle_fit(&rim) {
        Some((rc, _)) => {
            let mut d: Vec<f64> = rim.iter().map(|p| (p - rc).norm()).collect();
            d.sort_by(f64::total_cmp);
            let rr = pct(&d, 0.95).max(0.005);
            // Hollowness: of the points inside the rim, the share well below it (the inside
            // of a container).
            let inside: Vec<&Point3<f64>> = points
                .iter()
                .filter(|p| (p.coords.xy() - rc).norm() < 0.9 * rr)
                .collect();
            let hollow = if inside.is_empty() {
                0.0
            } else {
                inside
                    .iter()
                    .filter(|p| p.z - table_z < height - 0.02)
                    .count() as f64
                    / inside.len() as f64
            };
            // Handles: points beyond the rim circle.
            let out = points
                .iter()
                .filter(|p| (p.coords.xy() - rc).norm() > 1.15 * rr + 0.004)
                .count() as f64
                / n;
            (hollow, out)
        }
        None => (0.0, 0.0),
    };
    // Bend: the mid-line's quadratic coefficient along the length, times the length.
    let (mut sxxy, mut sx4) = (0.0, 0.0);
    for p in points {
        let d = p.coords.xy() - centre;
        let (x, y) = (d.dot(&u), d.dot(&w));
        let x2 = x * x;
        sxxy += x2 * y;
        sx4 += x2 * x2;
    }
    let bend = if sx4 > 1e-12 {
        (sxxy / sx4).abs() * length
    } else {
        0.0
    };
    let f = [
        height.ln(),
        length.ln(),
        width.ln(),
        width / length,
        spread,
        hollow,
        height / length,
        out,
        bend,
    ];
    (
        f,
        centre,
        Vector2::new(length, width),
        u.y.atan2(u.x),
        height,
    )
}

/// Algebraic (Kasa) circle fit: centre and radius.
fn circle_fit(pts: &[Vector2<f64>]) -> Option<(Vector2<f64>, f64)> {
    if pts.len() < 5 {
        return None;
    }
    let mut a = nalgebra::Matrix3::zeros();
    let mut b = nalgebra::Vector3::zeros();
    for p in pts {
        let r = nalgebra::Vector3::new(p.x, p.y, 1.0);
        a += r * r.transpose();
        b += r * -(p.x * p.x + p.y * p.y);
    }
    let sol = a.lu().solve(&b)?;
    let c = Vector2::new(-sol.x / 2.0, -sol.y / 2.0);
    let r2 = c.norm_squared() - sol.z;
    (r2 > 0.0).then(|| (c, r2.sqrt()))
}

/// A Gaussian naive-Bayes category model over the shape features.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CategoryModel {
    /// Per category (in [`Category::ALL`] order): feature means.
    pub mean: Vec<[f64; NUM_FEATURES]>,
    /// Per category: feature variances.
    pub var: Vec<[f64; NUM_FEATURES]>,
    /// How the model was made (data, held-out accuracy).
    pub card: String,
}

impl CategoryModel {
    /// The committed model (`models/category_nb.json`).
    pub fn pr2() -> CategoryModel {
        serde_json::from_str(include_str!("../../models/category_nb.json"))
            .expect("the committed category model parses")
    }

    /// Fits the model to labelled feature vectors (variances floored for robustness).
    pub fn fit(data: &[([f64; NUM_FEATURES], Category)], card: String) -> CategoryModel {
        let mut mean = vec![[0.0; NUM_FEATURES]; 10];
        let mut var = vec![[0.0; NUM_FEATURES]; 10];
        let mut count = [0usize; 10];
        for (f, c) in data {
            let k = *c as usize;
            count[k] += 1;
            for i in 0..NUM_FEATURES {
                mean[k][i] += f[i];
            }
        }
        for k in 0..10 {
            for i in 0..NUM_FEATURES {
                mean[k][i] /= count[k].max(1) as f64;
            }
        }
        for (f, c) in data {
            let k = *c as usize;
            for i in 0..NUM_FEATURES {
                var[k][i] += (f[i] - mean[k][i]).powi(2);
            }
        }
        // Floors: a little of every feature's overall spread, so no feature is trusted to
        // the last digit on another renderer.
        let mut overall = [0.0; NUM_FEATURES];
        for k in 0..10 {
            for i in 0..NUM_FEATURES {
                var[k][i] /= count[k].max(1) as f64;
                overall[i] += var[k][i] / 10.0;
            }
        }
        for k in 0..10 {
            for i in 0..NUM_FEATURES {
                var[k][i] = (var[k][i] * 1.5).max(0.15 * overall[i]).max(1e-6);
            }
        }
        CategoryModel { mean, var, card }
    }

    /// Category probabilities (tempered so that no feature dominates).
    pub fn probabilities(&self, f: &[f64; NUM_FEATURES]) -> [f64; 10] {
        let mut l = [0.0; 10];
        for k in 0..10 {
            let mut s = 0.0;
            for i in 0..NUM_FEATURES {
                let v = self.var[k][i];
                s += -0.5 * (f[i] - self.mean[k][i]).powi(2) / v - 0.5 * v.ln();
            }
            l[k] = 0.5 * s;
        }
        softmax(&l)
    }

    /// The most likely category.
    pub fn classify(&self, f: &[f64; NUM_FEATURES]) -> Category {
        let p = self.probabilities(f);
        let k = (0..10).max_by(|&a, &b| p[a].total_cmp(&p[b])).expect("ten");
        Category::ALL[k]
    }
}

/// Views of every segment of a frame.
pub fn view_segments(
    frame: &Frame,
    plane: Option<&Plane>,
    segments: &[Segment],
    model: &CategoryModel,
) -> Vec<SegmentView> {
    // The table's lit colour against its albedo: the white balance and light level.
    let (w, h) = (frame.intrinsics.width, frame.intrinsics.height);
    let mut used = vec![false; w * h];
    for s in segments {
        for &i in &s.pixels {
            used[i] = true;
        }
    }
    let mut table_px = Vec::new();
    let mut zs = Vec::new();
    for i in (0..w * h).step_by(7) {
        if used[i] {
            continue;
        }
        if let (Some(p), Some(pl)) = (frame.point(i % w, i / w), plane)
            && (pl.normal.dot(&p.coords) - pl.d).abs() < 0.01
        {
            table_px.push(i);
            zs.push(p.z);
        }
    }
    zs.sort_by(f64::total_cmp);
    let table_z = if zs.is_empty() {
        segments
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.z))
            .fold(f64::INFINITY, f64::min)
    } else {
        zs[zs.len() / 2]
    };
    let t_lit = lit_colour(&frame.rgb, &table_px);
    let t_alb = TABLE_RGB.map(|v| lin(v as f64));
    let gain: [f64; 3] = if table_px.len() > 50 {
        [0, 1, 2].map(|k| (t_lit[k] / t_alb[k]).max(1e-3))
    } else {
        [1.0; 3]
    };
    segments
        .iter()
        .map(|s| {
            let lit = lit_colour(&frame.rgb, &s.pixels);
            let albedo = [0, 1, 2].map(|k| lit[k] / gain[k]);
            let (shape, centre, extent, yaw, height) = shape_features(&s.points, table_z);
            SegmentView {
                label: s.label,
                centroid: s.centroid,
                centre,
                extent,
                yaw,
                height,
                bbox: s.bbox,
                albedo,
                color: colour_probabilities(&albedo),
                category: at_border(s.bbox, w, h, model.probabilities(&shape)),
                shape,
            }
        })
        .collect()
}

/// A segment cut off by the image's edge shows only part of its object, so its shape says
/// less: its category probabilities are blended halfway towards uniform, which lets a
/// colour or a position still pick it out ("the green tin" half out of view).
fn at_border(bbox: [usize; 4], w: usize, h: usize, p: [f64; 10]) -> [f64; 10] {
    let cut = bbox[0] == 0 || bbox[1] == 0 || bbox[2] + 1 >= w || bbox[3] + 1 >= h;
    if cut { p.map(|v| 0.5 * v + 0.05) } else { p }
}

/// The one view whose centroid lies in `o`'s footprint grown by 1 cm, if exactly one does:
/// which segment shows a true object, for evaluations and training data (never for the
/// robot, which does not know the truth).
///
/// # Examples
/// ```
/// use pickplace::lang::features::{truth_views, view_of};
/// let scene = pickplace::world::scenes::random_scene(1, 0.03);
/// let v = truth_views(&scene);
/// assert_eq!(view_of(&scene.objects[0], &v), Some(0));
/// ```
pub fn view_of(o: &crate::world::SceneObject, views: &[SegmentView]) -> Option<usize> {
    let mut hits = (0..views.len())
        .filter(|&k| o.footprint_contains(views[k].centroid.x, views[k].centroid.y, -0.01));
    match (hits.next(), hits.next()) {
        (Some(k), None) => Some(k),
        _ => None,
    }
}

/// Views of a scene's true objects, as perfect perception would see them (one-hot colour
/// and category, true centres and extents): for evaluations and simulated operators that
/// know the truth, never for the robot.
///
/// # Examples
/// ```
/// let scene = pickplace::world::scenes::random_scene(1, 0.03);
/// let v = pickplace::lang::features::truth_views(&scene);
/// assert_eq!(v.len(), scene.objects.len());
/// ```
pub fn truth_views(scene: &crate::world::Scene) -> Vec<SegmentView> {
    scene
        .objects
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let mut color = [0.0; 10];
            color[o.color as usize] = 1.0;
            let mut category = [0.0; 10];
            category[o.category as usize] = 1.0;
            SegmentView {
                label: k as u32 + 1,
                centroid: Point3::from(o.xyz),
                centre: Vector2::new(o.xyz[0], o.xyz[1]),
                extent: Vector2::new(o.size[0].max(o.size[1]), o.size[0].min(o.size[1])),
                yaw: o.yaw,
                height: o.size[2],
                bbox: [0; 4],
                albedo: [0.0; 3],
                color,
                shape: [0.0; NUM_FEATURES],
                category,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::at_border;

    #[test]
    fn a_segment_cut_off_by_the_image_edge_is_less_sure_of_its_category() {
        let mut p = [0.0; 10];
        p[3] = 1.0;
        assert_eq!(at_border([10, 10, 100, 100], 640, 480, p), p);
        for bbox in [
            [0, 10, 100, 100],
            [10, 0, 100, 100],
            [10, 10, 639, 100],
            [10, 10, 100, 479],
        ] {
            let q = at_border(bbox, 640, 480, p);
            assert!((q.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(q[3] > 0.5 && q[0] > 0.04, "{q:?}");
        }
    }
}
