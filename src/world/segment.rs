//! Segmentation in place of Mask R-CNN: the table plane by RANSAC, Euclidean clustering of
//! what stands on it, and for each segment its pixel mask, cloud, 2-D box, 3-D centroid and
//! mean colour. Works from the depth and colour pixels alone (any renderer or camera).

use nalgebra::{Isometry3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::camera::Intrinsics;

/// One segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// 1-based label.
    pub label: u32,
    /// Pixel indices (row-major).
    pub pixels: Vec<usize>,
    /// Points in `base_footprint`.
    pub points: Vec<Point3<f64>>,
    /// Centroid of the points.
    pub centroid: Point3<f64>,
    /// `[u0, v0, u1, v1]`, inclusive.
    pub bbox: [usize; 4],
    /// Mean sRGB colour.
    pub mean_rgb: [f64; 3],
}

/// Options. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentOptions {
    /// Plane inlier distance (m) [0.012].
    pub plane_tolerance: f64,
    /// Height above the plane below which points count as table (m) [0.008].
    pub min_height: f64,
    /// Largest gap between points of one cluster (m) [0.012].
    pub cluster_gap: f64,
    /// Smallest segment (points) [60].
    pub min_points: usize,
    /// RANSAC iterations [200].
    pub iterations: usize,
    /// Seed [0].
    pub seed: u64,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        SegmentOptions {
            plane_tolerance: 0.012,
            min_height: 0.008,
            cluster_gap: 0.012,
            min_points: 60,
            iterations: 200,
            seed: 0,
        }
    }
}

/// The table plane found: unit normal (pointing up) and offset, `n . p = d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vector3<f64>,
    /// Offset.
    pub d: f64,
}

/// Back-projects a depth image (metres, 0 = none) into `base_footprint` points, keeping the
/// pixel index of each.
pub fn depth_to_points(
    depth: &[f32],
    intr: &Intrinsics,
    x_world_cam: &Isometry3<f64>,
) -> Vec<(usize, Point3<f64>)> {
    let mut out = Vec::with_capacity(depth.len() / 2);
    for v in 0..intr.height {
        for u in 0..intr.width {
            let i = v * intr.width + u;
            let z = depth[i] as f64;
            if z > 0.0 && z.is_finite() {
                let p = Point3::new(
                    (u as f64 - intr.cx) / intr.fx * z,
                    (v as f64 - intr.cy) / intr.fy * z,
                    z,
                );
                out.push((i, x_world_cam * p));
            }
        }
    }
    out
}

/// RANSAC for the dominant near-horizontal plane among `points` (the table top).
pub fn find_table(points: &[(usize, Point3<f64>)], opts: &SegmentOptions) -> Option<Plane> {
    if points.len() < 3 {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut best: Option<(usize, Plane)> = None;
    // Subsample for scoring.
    let step = (points.len() / 4000).max(1);
    for _ in 0..opts.iterations {
        let a = points[rng.random_range(0..points.len())].1;
        let b = points[rng.random_range(0..points.len())].1;
        let c = points[rng.random_range(0..points.len())].1;
        let n = (b - a).cross(&(c - a));
        if n.norm() < 1e-9 {
            continue;
        }
        let mut n = n.normalize();
        if n.z < 0.0 {
            n = -n;
        }
        if n.z < 0.9 {
            continue; // the table is near horizontal
        }
        let d = n.dot(&a.coords);
        // The floor is a horizontal plane too: prefer the highest large plane by scoring
        // inliers above 0.3 m only.
        if d < 0.3 {
            continue;
        }
        let count = points
            .iter()
            .step_by(step)
            .filter(|(_, p)| (n.dot(&p.coords) - d).abs() < opts.plane_tolerance)
            .count();
        if best.is_none_or(|(bc, _)| count > bc) {
            best = Some((count, Plane { normal: n, d }));
        }
    }
    let (_, mut plane) = best?;
    // Refine by least squares on the inliers (height as a function of x, y).
    let inl: Vec<Point3<f64>> = points
        .iter()
        .filter(|(_, p)| (plane.normal.dot(&p.coords) - plane.d).abs() < opts.plane_tolerance)
        .map(|(_, p)| *p)
        .collect();
    if inl.len() >= 3 {
        let n = inl.len() as f64;
        let c = inl.iter().map(|p| p.coords).sum::<Vector3<f64>>() / n;
        let mut cov = nalgebra::Matrix3::zeros();
        for p in &inl {
            let d = p.coords - c;
            cov += d * d.transpose();
        }
        let eig = cov.symmetric_eigen();
        let k = eig.eigenvalues.imin();
        let mut nn: Vector3<f64> = eig.eigenvectors.column(k).into_owned();
        if nn.z < 0.0 {
            nn = -nn;
        }
        plane = Plane {
            normal: nn,
            d: nn.dot(&c),
        };
    }
    Some(plane)
}

/// [`segment`] on a camera frame's depth, colour, intrinsics and pose.
///
/// # Examples
/// ```
/// use pickplace::world::camera::{Intrinsics, render};
/// use pickplace::world::segment::{SegmentOptions, segment_frame};
/// let scene = pickplace::world::scenes::random_scene(1, 0.03);
/// let f = render(&scene, &pickplace::kinematics::Robot::pr2(), Intrinsics::default()).unwrap();
/// let (plane, segs) = segment_frame(&f, &SegmentOptions::default());
/// assert!(plane.is_some() && !segs.is_empty());
/// ```
pub fn segment_frame(
    frame: &super::camera::Frame,
    opts: &SegmentOptions,
) -> (Option<Plane>, Vec<Segment>) {
    segment(
        &frame.depth,
        &frame.rgb,
        &frame.intrinsics,
        &frame.pose,
        opts,
    )
}

/// Segments a frame: returns the table plane and the segments standing on it.
pub fn segment(
    depth: &[f32],
    rgb: &[[u8; 3]],
    intr: &Intrinsics,
    x_world_cam: &Isometry3<f64>,
    opts: &SegmentOptions,
) -> (Option<Plane>, Vec<Segment>) {
    segment_points(depth_to_points(depth, intr, x_world_cam), rgb, intr, opts)
}

/// [`segment_frame`] from the frame's [`Frame::points`](super::camera::Frame::points),
/// already computed (as [`depth_to_points`] would give them).
pub(crate) fn segment_frame_points(
    frame: &super::camera::Frame,
    points: &[Option<Point3<f64>>],
    opts: &SegmentOptions,
) -> (Option<Plane>, Vec<Segment>) {
    let pts: Vec<(usize, Point3<f64>)> = points
        .iter()
        .enumerate()
        .filter(|&(i, _)| frame.depth[i].is_finite())
        .filter_map(|(i, p)| p.map(|p| (i, p)))
        .collect();
    segment_points(pts, &frame.rgb, &frame.intrinsics, opts)
}

fn segment_points(
    pts: Vec<(usize, Point3<f64>)>,
    rgb: &[[u8; 3]],
    intr: &Intrinsics,
    opts: &SegmentOptions,
) -> (Option<Plane>, Vec<Segment>) {
    let Some(plane) = find_table(&pts, opts) else {
        return (None, Vec::new());
    };
    // Extent of the table: the inliers' bounding box in x, y.
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for (_, p) in &pts {
        if (plane.normal.dot(&p.coords) - plane.d).abs() < opts.plane_tolerance {
            lo = lo.inf(&p.coords);
            hi = hi.sup(&p.coords);
        }
    }
    let above: Vec<(usize, Point3<f64>)> = pts
        .into_iter()
        .filter(|(_, p)| {
            let h = plane.normal.dot(&p.coords) - plane.d;
            h > opts.min_height
                && h < 0.6
                && p.x >= lo.x
                && p.x <= hi.x
                && p.y >= lo.y
                && p.y <= hi.y
        })
        .collect();
    // Euclidean clustering on a voxel grid: occupied voxels of `cluster_gap` that touch
    // (26-neighbourhood) belong to one cluster, and points to their voxel's cluster.
    let cell = opts.cluster_gap;
    let inv = 1.0 / cell;
    let floor = |x: f64| {
        let t = x as i64;
        t - ((t as f64) > x) as i64
    };
    let key = |p: &Point3<f64>| (floor(p.x * inv), floor(p.y * inv), floor(p.z * inv));
    let mut voxel_of: std::collections::HashMap<
        (i64, i64, i64),
        usize,
        crate::collision::cloud::FastHash,
    > = std::collections::HashMap::with_hasher(crate::collision::cloud::FastHash);
    let mut point_voxel = Vec::with_capacity(above.len());
    for (_, p) in &above {
        let n = voxel_of.len();
        point_voxel.push(*voxel_of.entry(key(p)).or_insert(n));
    }
    let mut parent: Vec<usize> = (0..voxel_of.len()).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for (&c, &vi) in &voxel_of {
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(&vj) = voxel_of.get(&(c.0 + dx, c.1 + dy, c.2 + dz)) {
                        let (ra, rb) = (find(&mut parent, vi), find(&mut parent, vj));
                        if ra != rb {
                            parent[ra.max(rb)] = ra.min(rb);
                        }
                    }
                }
            }
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> =
        std::collections::BTreeMap::new();
    for k in 0..above.len() {
        let r = find(&mut parent, point_voxel[k]);
        groups.entry(r).or_default().push(k);
    }
    let mut segs: Vec<Segment> = Vec::new();
    for (_, members) in groups {
        if members.len() < opts.min_points {
            continue;
        }
        let pixels: Vec<usize> = members.iter().map(|&k| above[k].0).collect();
        let points: Vec<Point3<f64>> = members.iter().map(|&k| above[k].1).collect();
        let centroid = Point3::from(
            points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / points.len() as f64,
        );
        let (mut u0, mut v0, mut u1, mut v1) = (usize::MAX, usize::MAX, 0, 0);
        let mut sum = [0.0; 3];
        for &i in &pixels {
            let (u, v) = (i % intr.width, i / intr.width);
            u0 = u0.min(u);
            v0 = v0.min(v);
            u1 = u1.max(u);
            v1 = v1.max(v);
            for c in 0..3 {
                sum[c] += rgb[i][c] as f64;
            }
        }
        let n = pixels.len() as f64;
        segs.push(Segment {
            label: 0,
            pixels,
            points,
            centroid,
            bbox: [u0, v0, u1, v1],
            mean_rgb: [sum[0] / n, sum[1] / n, sum[2] / n],
        });
    }
    // Stable order: left to right in the image.
    segs.sort_by_key(|s| (s.bbox[0], s.bbox[1]));
    for (k, s) in segs.iter_mut().enumerate() {
        s.label = (k + 1) as u32;
    }
    (Some(plane), segs)
}

/// How a segmentation matches a scene's true objects (the world issue's measure).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Score {
    /// Objects in the scene.
    pub objects: usize,
    /// Objects found as exactly one segment (its centroid within the object's footprint,
    /// with 1 cm slack).
    pub found: usize,
    /// Segments that matched no object.
    pub extra: usize,
}

/// Scores `segments` against the scene's objects.
pub fn score(scene: &super::Scene, segments: &[Segment]) -> Score {
    let mut used = vec![false; segments.len()];
    let mut s = Score {
        objects: scene.objects.len(),
        ..Score::default()
    };
    for o in &scene.objects {
        let hits: Vec<usize> = (0..segments.len())
            .filter(|&k| {
                o.footprint_contains(segments[k].centroid.x, segments[k].centroid.y, -0.01)
            })
            .collect();
        if hits.len() == 1 {
            s.found += 1;
            used[hits[0]] = true;
        }
    }
    s.extra = used.iter().filter(|u| !**u).count();
    s
}

/// The frame's points in `base_footprint` with normals, colours and segment labels
/// (0 = table or background), as the `perceive` example writes `cloud.ply`.
pub fn labelled_cloud(
    frame: &super::camera::Frame,
    segments: &[Segment],
) -> crate::collision::PointCloud {
    labelled_cloud_of(frame, segments, frame.points())
}

/// [`labelled_cloud`] from the frame's [`Frame::points`](super::camera::Frame::points),
/// already computed.
pub(crate) fn labelled_cloud_of(
    frame: &super::camera::Frame,
    segments: &[Segment],
    all: Vec<Option<Point3<f64>>>,
) -> crate::collision::PointCloud {
    let (w, h) = (frame.intrinsics.width, frame.intrinsics.height);
    let mut label = vec![0u32; w * h];
    for s in segments {
        for &i in &s.pixels {
            label[i] = s.label;
        }
    }
    let normals = frame.normals_of(&all);
    let n = all.iter().filter(|p| p.is_some()).count();
    let (mut points, mut ns, mut colors, mut labels) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for (i, p) in all.into_iter().enumerate() {
        if let Some(p) = p {
            points.push(p);
            ns.push(normals[i]);
            colors.push(frame.rgb[i]);
            labels.push(label[i]);
        }
    }
    crate::collision::PointCloud {
        points,
        normals: Some(ns),
        colors: Some(colors),
        labels: Some(labels),
    }
}
