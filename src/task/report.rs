//! Pictures for the main job's report: the camera view with the chosen segment and grasp,
//! and top views of the table (before, after, with the placement heat map).

use nalgebra::{Isometry3, Point3};

use crate::place::PlacementMap;
use crate::world::camera::Frame;
use crate::world::image_io::{ImageError, encode_rgb};
use crate::world::{Scene, TABLE_RGB};

fn line(img: &mut [[u8; 3]], w: usize, h: usize, a: (f64, f64), b: (f64, f64), c: [u8; 3]) {
    let n = ((a.0 - b.0).abs().max((a.1 - b.1).abs()).ceil() as usize).max(1);
    for k in 0..=n {
        let t = k as f64 / n as f64;
        let (x, y) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
        for (dx, dy) in [(0, 0), (1, 0), (0, 1)] {
            let (u, v) = (x.round() as i64 + dx, y.round() as i64 + dy);
            if u >= 0 && v >= 0 && (u as usize) < w && (v as usize) < h {
                img[v as usize * w + u as usize] = c;
            }
        }
    }
}

/// The camera image with every segment outlined, the chosen one tinted, and the grasp
/// (fingers and approach) drawn, as PNG.
pub fn draw_camera_view(
    frame: &Frame,
    masks: &[Vec<usize>],
    chosen: Option<usize>,
    grasp: Option<&Isometry3<f64>>,
    opening: f64,
) -> Result<Vec<u8>, ImageError> {
    let (w, h) = (frame.intrinsics.width, frame.intrinsics.height);
    let mut img = frame.rgb.clone();
    let mut label = vec![0usize; w * h];
    for (k, m) in masks.iter().enumerate() {
        for &i in m {
            label[i] = k + 1;
        }
    }
    for i in 0..w * h {
        let l = label[i];
        if l == 0 {
            continue;
        }
        let (u, v) = (i % w, i / w);
        let edge = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
            .iter()
            .any(|(du, dv)| {
                let (x, y) = (u as i64 + du, v as i64 + dv);
                x < 0
                    || y < 0
                    || x >= w as i64
                    || y >= h as i64
                    || label[y as usize * w + x as usize] != l
            });
        if Some(l - 1) == chosen {
            let c = img[i];
            img[i] = [c[0] / 2, (c[1] / 2).saturating_add(120), c[2] / 2];
            if edge {
                img[i] = [0, 255, 0];
            }
        } else if edge {
            img[i] = [255, 255, 255];
        }
    }
    if let Some(g) = grasp {
        let inv = frame.pose.inverse();
        let intr = frame.intrinsics;
        let project = |p: Point3<f64>| {
            let c = inv * (g * p);
            (
                intr.fx * c.x / c.z.max(1e-3) + intr.cx,
                intr.fy * c.y / c.z.max(1e-3) + intr.cy,
            )
        };
        let hw = opening / 2.0;
        let red = [255, 40, 40];
        for s in [-1.0, 1.0] {
            line(
                &mut img,
                w,
                h,
                project(Point3::new(-0.05, s * hw, 0.0)),
                project(Point3::new(0.02, s * hw, 0.0)),
                red,
            );
        }
        line(
            &mut img,
            w,
            h,
            project(Point3::new(-0.05, -hw, 0.0)),
            project(Point3::new(-0.05, hw, 0.0)),
            red,
        );
        line(
            &mut img,
            w,
            h,
            project(Point3::new(-0.15, 0.0, 0.0)),
            project(Point3::new(-0.05, 0.0, 0.0)),
            [255, 200, 0],
        );
    }
    encode_rgb(w, h, &img)
}

/// A top view of the table (2 mm per pixel, x up the image, y to the left) with each
/// object's footprint in its colour, optionally the placement heat map over it, as PNG.
pub fn draw_top_view(scene: &Scene, map: Option<&PlacementMap>) -> Result<Vec<u8>, ImageError> {
    let t = &scene.table;
    let px = 0.002;
    let (wx, wy) = (t.size[0], t.size[1]);
    let (w, h) = ((wy / px) as usize, (wx / px) as usize);
    let mut img = vec![TABLE_RGB; w * h];
    let top = map.map(|m| m.max()).unwrap_or(0.0);
    // Each footprint's circumscribed circle (squared radius): pixels outside it skip the
    // object's exact (rotated) test.
    let reach: Vec<f64> = scene
        .objects
        .iter()
        .map(|o| 0.25 * (o.size[0] * o.size[0] + o.size[1] * o.size[1]))
        .collect();
    for r in 0..h {
        for c in 0..w {
            let x = t.xyz[0] + wx / 2.0 - (r as f64 + 0.5) * px;
            let y = t.xyz[1] + wy / 2.0 - (c as f64 + 0.5) * px;
            let mut pix = TABLE_RGB;
            if let Some(m) = map
                && top > 0.0
            {
                let v = (m.at(&nalgebra::Vector2::new(x, y)) / top).clamp(0.0, 1.0);
                let mix = |a: u8, b: u8| (a as f64 * (1.0 - v) + b as f64 * v) as u8;
                pix = [mix(pix[0], 255), mix(pix[1], 0), mix(pix[2], 40)];
            }
            let mut best = f64::NEG_INFINITY;
            for (o, r2) in scene.objects.iter().zip(&reach) {
                let (dx, dy) = (x - o.xyz[0], y - o.xyz[1]);
                if dx * dx + dy * dy > *r2 {
                    continue;
                }
                if o.footprint_contains(x, y, 0.0) && o.top() > best {
                    best = o.top();
                    let c = o.color.rgb();
                    let edge = !o.footprint_contains(x, y, 0.004);
                    pix = if edge { [20, 20, 20] } else { c };
                }
            }
            img[r * w + c] = pix;
        }
    }
    encode_rgb(w, h, &img)
}
