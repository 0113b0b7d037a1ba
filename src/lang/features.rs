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
    /// The smallest rectangle around the footprint ([`footprint_rect`]): what placement
    /// plans with, tighter than the principal axes' box when the axes are off (a box
    /// seen from one side).
    pub rect: FootprintRect,
}

/// A rectangle on the table: centre, extents (length >= width) and the length's yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootprintRect {
    /// Centre (m, `base_footprint`).
    pub centre: Vector2<f64>,
    /// Length and width (m), length >= width.
    pub extent: Vector2<f64>,
    /// Yaw of the length axis (rad).
    pub yaw: f64,
}

/// A round object's footprint from the rectangle around what the camera sees of it: the
/// camera sees the near side, so the rectangle is as wide as the disc across the line of
/// sight but shallower along it. The disc's diameter is the rectangle's length, its centre
/// half the difference farther from the camera (at `eye`, x and y) along the short side.
///
/// # Examples
/// ```
/// use nalgebra::Vector2;
/// use pickplace::lang::features::{FootprintRect, round_footprint};
/// // A can 8 cm across, seen from the robot (at the origin) as 8 x 5 cm, its near side at
/// // x = 0.675.
/// let seen = FootprintRect {
///     centre: Vector2::new(0.7, 0.0),
///     extent: Vector2::new(0.08, 0.05),
///     yaw: std::f64::consts::FRAC_PI_2,
/// };
/// let disc = round_footprint(seen, Vector2::zeros());
/// assert_eq!(disc.extent, Vector2::new(0.08, 0.08));
/// assert!((disc.centre - Vector2::new(0.715, 0.0)).norm() < 1e-9);
/// ```
pub fn round_footprint(r: FootprintRect, eye: Vector2<f64>) -> FootprintRect {
    let (d, w) = (r.extent.x, r.extent.y);
    let short = Vector2::new(-r.yaw.sin(), r.yaw.cos());
    let away = if short.dot(&(r.centre - eye)) >= 0.0 {
        short
    } else {
        -short
    };
    FootprintRect {
        centre: r.centre + away * (d - w) / 2.0,
        extent: Vector2::new(d, d),
        yaw: r.yaw,
    }
}

/// The footprint's centroid and principal axes (the major first) of `points`, in x and y.
fn principal_axes(points: &[Point3<f64>]) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
    let n = points.len().max(1) as f64;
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
    (
        m,
        e.eigenvectors.column(imax).into(),
        e.eigenvectors.column(imin).into(),
    )
}

/// The minimum-area rectangle around the footprint of `points`: the points outside the
/// 1 %..99 % band along either principal axis are dropped as strays, then rotating
/// calipers over the convex hull of the rest.
///
/// # Examples
/// ```
/// use nalgebra::Point3;
/// use pickplace::lang::features::footprint_rect;
/// // A 10 x 4 cm rectangle turned by 0.5 rad, sampled on a grid.
/// let (s, c) = 0.5f64.sin_cos();
/// let mut pts = Vec::new();
/// for i in 0..=50 {
///     for j in 0..=20 {
///         let (a, b) = (-0.05 + 0.002 * i as f64, -0.02 + 0.002 * j as f64);
///         pts.push(Point3::new(0.7 + c * a - s * b, 0.1 + s * a + c * b, 0.75));
///     }
/// }
/// let r = footprint_rect(&pts).unwrap();
/// assert!((r.extent.x - 0.1).abs() < 0.004 && (r.extent.y - 0.04).abs() < 0.004);
/// assert!((r.yaw.rem_euclid(std::f64::consts::PI) - 0.5).abs() < 0.02);
/// assert!((r.centre - nalgebra::Vector2::new(0.7, 0.1)).norm() < 0.003);
/// ```
pub fn footprint_rect(points: &[Point3<f64>]) -> Option<FootprintRect> {
    if points.len() < 3 {
        return None;
    }
    let (m, u, w) = principal_axes(points);
    let band = |dir: &Vector2<f64>| {
        let mut v: Vec<f64> = points
            .iter()
            .map(|p| (p.coords.xy() - m).dot(dir))
            .collect();
        let k0 = ((v.len() - 1) as f64 * 0.01).round() as usize;
        let k1 = ((v.len() - 1) as f64 * 0.99).round() as usize;
        let lo = *v.select_nth_unstable_by(k0, f64::total_cmp).1;
        let hi = *v.select_nth_unstable_by(k1, f64::total_cmp).1;
        (lo, hi)
    };
    let (bu, bw) = (band(&u), band(&w));
    let mut kept: Vec<Vector2<f64>> = points
        .iter()
        .map(|p| p.coords.xy())
        .filter(|q| {
            let (a, b) = ((q - m).dot(&u), (q - m).dot(&w));
            a >= bu.0 && a <= bu.1 && b >= bw.0 && b <= bw.1
        })
        .collect();
    if kept.len() < 3 {
        return None;
    }
    // Convex hull (monotone chain).
    kept.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Vector2<f64>> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let it: Box<dyn Iterator<Item = &Vector2<f64>>> = if pass == 0 {
            Box::new(kept.iter())
        } else {
            Box::new(kept.iter().rev())
        };
        for q in it {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(*q);
        }
        hull.pop();
    }
    if hull.len() < 3 {
        return None;
    }
    let mut best: Option<(f64, FootprintRect)> = None;
    for i in 0..hull.len() {
        let d = hull[(i + 1) % hull.len()] - hull[i];
        if d.norm() < 1e-9 {
            continue;
        }
        let a = d / d.norm();
        let b = Vector2::new(-a.y, a.x);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in &hull {
            let (x, y) = (q.dot(&a), q.dot(&b));
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
        }
        let (la, lb) = (hi[0] - lo[0], hi[1] - lo[1]);
        let area = la * lb;
        if best.as_ref().is_none_or(|(ar, _)| area < *ar) {
            let centre = a * (lo[0] + hi[0]) / 2.0 + b * (lo[1] + hi[1]) / 2.0;
            let (extent, dir) = if la >= lb {
                (Vector2::new(la, lb), a)
            } else {
                (Vector2::new(lb, la), b)
            };
            best = Some((
                area,
                FootprintRect {
                    centre,
                    extent: extent.map(|v| v.max(0.005)),
                    yaw: dir.y.atan2(dir.x),
                },
            ));
        }
    }
    best.map(|(_, r)| r)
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
    // sRGB to linear for every byte value, once.
    static LIN: std::sync::OnceLock<[f64; 256]> = std::sync::OnceLock::new();
    let lut = LIN.get_or_init(|| std::array::from_fn(|b| lin(b as f64)));
    // Clipped pixels say nothing of the hue (a bright light or a highlight saturates a
    // channel): they are left out while there are others.
    let unclipped: Vec<usize> = pixels
        .iter()
        .copied()
        .filter(|&i| rgb[i].iter().all(|&c| c < 250))
        .collect();
    let chosen = if unclipped.len() * 4 >= pixels.len() {
        &unclipped[..]
    } else {
        pixels
    };
    let mut v: Vec<[f64; 3]> = chosen
        .iter()
        .map(|&i| {
            let c = rgb[i];
            [lut[c[0] as usize], lut[c[1] as usize], lut[c[2] as usize]]
        })
        .collect();
    if v.is_empty() {
        return [0.0; 3];
    }
    // The brighter half but its brightest tenth (highlights wash the colour out), by
    // selection rather than a sort.
    let lum = |a: &[f64; 3]| a[0] + a[1] + a[2];
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, |a, b| lum(a).total_cmp(&lum(b)));
    let top = &mut v[mid..];
    let keep = (top.len() * 4).div_ceil(5).max(1);
    if keep < top.len() {
        top.select_nth_unstable_by(keep, |a, b| lum(a).total_cmp(&lum(b)));
    }
    let half = &top[..keep];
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
    // The q-quantile (the element a full sort would put at round((n - 1) q)), by selection
    // in linear time: the shape features take a dozen quantiles of thousands of points.
    let pct = |v: &mut [f64], q: f64| -> f64 {
        if v.is_empty() {
            0.0
        } else {
            let k = ((v.len() - 1) as f64 * q).round() as usize;
            *v.select_nth_unstable_by(k, f64::total_cmp).1
        }
    };
    let height = pct(&mut zs, 0.98).max(0.005);
    let (m, u, w) = principal_axes(points);
    let along = |dir: &Vector2<f64>| {
        let mut v: Vec<f64> = points
            .iter()
            .map(|p| (p.coords.xy() - m).dot(dir))
            .collect();
        (pct(&mut v, 0.01), pct(&mut v, 0.99))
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
            let rr = pct(&mut d, 0.95).max(0.005);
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
    // Which segment each pixel is in (0: none): the table's pixels are the rest, and what
    // hides part of a segment is another one.
    let mut owner = vec![0u32; w * h];
    for s in segments {
        for &i in &s.pixels {
            owner[i] = s.label;
        }
    }
    let mut table_px = Vec::new();
    let mut zs = Vec::new();
    for i in (0..w * h).step_by(7) {
        if owner[i] != 0 {
            continue;
        }
        if let (Some(p), Some(pl)) = (frame.point(i % w, i / w), plane)
            && (pl.normal.dot(&p.coords) - pl.d).abs() < 0.01
        {
            table_px.push(i);
            zs.push(p.z);
        }
    }
    let table_z = if zs.is_empty() {
        segments
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.z))
            .fold(f64::INFINITY, f64::min)
    } else {
        let mid = zs.len() / 2;
        *zs.select_nth_unstable_by(mid, f64::total_cmp).1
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
                category: {
                    let p = at_border(s.bbox, w, h, model.probabilities(&shape));
                    if hidden_by_another(frame, &owner, s) {
                        p.map(|v| 0.5 * v + 0.05)
                    } else {
                        p
                    }
                },
                shape,
                rect: {
                    let r = footprint_rect(&s.points).unwrap_or(FootprintRect {
                        centre,
                        extent,
                        yaw,
                    });
                    let p = model.probabilities(&shape);
                    let k = (0..10).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap_or(0);
                    if Category::ALL[k].is_round() {
                        round_footprint(r, frame.pose.translation.vector.xy())
                    } else {
                        r
                    }
                },
            }
        })
        .collect()
}

/// Whether a nearer segment hides much of `s`'s outline: more than a sixth of its outline's
/// pixels lie beside (within two pixels) another segment's pixels at least 2 cm nearer the
/// camera. Such a segment shows only part of its object, as one cut off by the image's edge
/// does ([`at_border`]).
fn hidden_by_another(frame: &Frame, owner: &[u32], s: &Segment) -> bool {
    let (w, h) = (frame.intrinsics.width, frame.intrinsics.height);
    let (mut outline, mut hidden) = (0usize, 0usize);
    for &i in &s.pixels {
        let (u, v) = ((i % w) as i64, (i / w) as i64);
        let d = frame.depth[i];
        let mut edge = false;
        let mut behind = false;
        for (du, dv) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
            for k in 1..=2 {
                let (x, y) = (u + du * k, v + dv * k);
                if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                    break;
                }
                let j = y as usize * w + x as usize;
                if owner[j] == s.label {
                    continue;
                }
                edge |= k == 1;
                let dj = frame.depth[j];
                behind |= owner[j] != 0 && dj > 0.0 && dj < d - 0.02;
            }
        }
        outline += usize::from(edge);
        hidden += usize::from(edge && behind);
    }
    hidden * 6 > outline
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
            let extent = Vector2::new(o.size[0].max(o.size[1]), o.size[0].min(o.size[1]));
            let yaw = if o.size[1] > o.size[0] {
                o.yaw + std::f64::consts::FRAC_PI_2
            } else {
                o.yaw
            };
            SegmentView {
                label: k as u32 + 1,
                centroid: Point3::from(o.xyz),
                centre: Vector2::new(o.xyz[0], o.xyz[1]),
                extent,
                yaw: o.yaw,
                rect: FootprintRect {
                    centre: Vector2::new(o.xyz[0], o.xyz[1]),
                    extent,
                    yaw,
                },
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
