//! Objects from meshes the project did not make, seen by a ray-cast depth camera and
//! judged on their true shape: the grasp evaluation's public-object protocol.
//!
//! - [`load_urdf_mesh`] reads a URDF's visual mesh (its file and scale);
//! - [`place_on_table`] scales a mesh so its largest extent is a seeded 7 to 13 cm, rests
//!   it on the convex-hull face under which its centroid sits lowest (the most stable
//!   resting face), and puts it at a seeded place and yaw on the table;
//! - [`raycast_frame`] renders the head camera's depth image by casting every pixel's ray
//!   at the true mesh, the table top and the floor, with Kinect-like noise along the rays
//!   (axial noise growing with depth, disparity quantisation, dropouts at depth edges and
//!   at random): a renderer of its own, not `world::camera`;
//! - [`cloud_of`] turns the frame into a labelled cloud (1 = object, 0 = the rest), with
//!   normals estimated by PCA over each pixel's neighbours and faced towards the camera,
//!   or without normals;
//! - [`judge`] tests a grasp on the true solid: something between the fingers on both
//!   sides, antipodal within the friction cone, no wider than the gripper opens, and no
//!   finger, palm or table penetration.
//!
//! Included with `#[path = "common/public.rs"] mod public;` (and by the tests).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Rotation3, Vector3};
use parry3d::query::Ray;
use parry3d::shape::SharedShape;
use pickplace::collision::convert::{point_to_parry, vec_to_parry};
use pickplace::collision::{PointCloud, TriMesh, convex_hull};
use pickplace::grasp::{GripperModel, ShapeCheck, check_on_parry};
use pickplace::world::camera::{Frame, Intrinsics};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The table top's height (the contract's table: 0.04 thick, centred at 0.70).
pub const TABLE_Z: f64 = 0.72;
/// The table top's extent in x and y.
pub const TABLE_X: [f64; 2] = [0.5, 1.4];
/// See [`TABLE_X`].
pub const TABLE_Y: [f64; 2] = [-0.7, 0.7];

/// The mesh named by a URDF's first visual (else collision) `<mesh>`, scaled as it says.
pub fn load_urdf_mesh(urdf: &Path) -> Result<TriMesh, String> {
    let text = std::fs::read_to_string(urdf).map_err(|e| format!("{}: {e}", urdf.display()))?;
    let doc = roxmltree::Document::parse(&text).map_err(|e| format!("{}: {e}", urdf.display()))?;
    let mesh = ["visual", "collision"]
        .iter()
        .find_map(|tag| {
            doc.descendants()
                .filter(|n| n.has_tag_name(*tag))
                .flat_map(|n| n.descendants())
                .find(|n| n.has_tag_name("mesh"))
        })
        .ok_or_else(|| format!("{}: no mesh", urdf.display()))?;
    let file = mesh
        .attribute("filename")
        .ok_or_else(|| format!("{}: mesh without filename", urdf.display()))?;
    let scale: Vec<f64> = mesh
        .attribute("scale")
        .unwrap_or("1 1 1")
        .split_whitespace()
        .filter_map(|s| s.parse().ok())
        .collect();
    let scale = match scale.as_slice() {
        [x, y, z] => Vector3::new(*x, *y, *z),
        _ => Vector3::repeat(1.0),
    };
    let path: PathBuf = urdf.parent().unwrap_or(Path::new(".")).join(file);
    let mut m = TriMesh::from_file(&path).map_err(|e| e.to_string())?;
    for v in &mut m.vertices {
        *v = Point3::from(v.coords.component_mul(&scale));
    }
    Ok(m)
}

/// The mesh's connected components (triangles sharing vertices), as separate meshes.
pub fn components(m: &TriMesh) -> Vec<TriMesh> {
    let n = m.vertices.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for t in &m.triangles {
        for k in 1..3 {
            let (a, b) = (
                find(&mut parent, t[0] as usize),
                find(&mut parent, t[k] as usize),
            );
            parent[a] = b;
        }
    }
    let mut out: Vec<TriMesh> = Vec::new();
    let mut of_root = std::collections::HashMap::new();
    let mut index = vec![u32::MAX; n];
    for t in &m.triangles {
        let r = find(&mut parent, t[0] as usize);
        let c = *of_root.entry(r).or_insert_with(|| {
            out.push(TriMesh::default());
            out.len() - 1
        });
        let mut tri = [0u32; 3];
        for (k, &v) in t.iter().enumerate() {
            if index[v as usize] == u32::MAX {
                index[v as usize] = out[c].vertices.len() as u32;
                out[c].vertices.push(m.vertices[v as usize]);
            }
            tri[k] = index[v as usize];
        }
        out[c].triangles.push(tri);
    }
    out
}

/// The solid the judge tests against: a compound of the components' convex hulls when the
/// mesh is a union of convex pieces (as `random_urdfs` are), else the mesh itself as an
/// oriented triangle mesh (a closed mesh then tests points inside), else as a surface.
pub fn judge_solid(m: &TriMesh) -> Option<SharedShape> {
    let parts = components(m);
    let convex = parts.len() > 1
        && parts.iter().all(|p| {
            // Convex: every vertex on or behind every face's plane.
            p.triangles.iter().all(|t| {
                let [a, b, c] = t.map(|i| p.vertices[i as usize]);
                let nrm = (b - a).cross(&(c - a));
                let l = nrm.norm();
                l < 1e-12 || {
                    let nrm = nrm / l;
                    let d: Vec<f64> = p.vertices.iter().map(|v| (v - a).dot(&nrm)).collect();
                    let (lo, hi) = d
                        .iter()
                        .fold((0.0f64, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
                    lo > -1e-4 || hi < 1e-4
                }
            })
        });
    if convex {
        let pieces: Vec<_> = parts
            .iter()
            .filter_map(|p| {
                let (v, f) = convex_hull(&p.vertices)?;
                let v: Vec<_> = v.iter().map(point_to_parry).collect();
                SharedShape::convex_mesh(v, &f).map(|s| (parry3d::math::Pose::IDENTITY, s))
            })
            .collect();
        if !pieces.is_empty() {
            return Some(SharedShape::compound(pieces));
        }
    }
    let verts: Vec<_> = m.vertices.iter().map(point_to_parry).collect();
    use parry3d::shape::TriMeshFlags;
    SharedShape::trimesh_with_flags(
        verts.clone(),
        m.triangles.clone(),
        TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
    )
    .ok()
    .or_else(|| SharedShape::trimesh(verts, m.triangles.clone()).ok())
}

/// The mesh's volume centroid (signed tetrahedra from the origin); the area centroid of
/// its triangles where it encloses no volume.
pub fn centroid(m: &TriMesh) -> Point3<f64> {
    let (mut vol, mut c) = (0.0, Vector3::zeros());
    let (mut area, mut ca) = (0.0, Vector3::zeros());
    for t in &m.triangles {
        let [a, b, d] = t.map(|i| m.vertices[i as usize].coords);
        let v = a.dot(&b.cross(&d)) / 6.0;
        vol += v;
        c += v * (a + b + d) / 4.0;
        let s = (b - a).cross(&(d - a)).norm() / 2.0;
        area += s;
        ca += s * (a + b + d) / 3.0;
    }
    let extent = aabb(&m.vertices);
    let size = (extent.1 - extent.0).norm();
    if vol.abs() > 1e-6 * size.powi(3) {
        Point3::from(c / vol)
    } else {
        Point3::from(ca / area.max(1e-300))
    }
}

/// The points' axis-aligned bounds.
pub fn aabb(p: &[Point3<f64>]) -> (Vector3<f64>, Vector3<f64>) {
    p.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), q| (lo.inf(&q.coords), hi.sup(&q.coords)),
    )
}

/// The mesh's narrowest horizontal width: the least extent of its vertices over level
/// directions one degree apart (a level closing across the whole object needs at least
/// this opening).
pub fn narrowest(m: &TriMesh) -> f64 {
    (0..180)
        .map(|k| {
            let a = (k as f64).to_radians();
            let d = Vector3::new(a.cos(), a.sin(), 0.0);
            let (lo, hi) =
                m.vertices
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                        let x = v.coords.dot(&d);
                        (lo.min(x), hi.max(x))
                    });
            hi - lo
        })
        .fold(f64::INFINITY, f64::min)
}

/// A public object placed on the table, in world (`base_footprint`) coordinates.
pub struct Placed {
    /// The true mesh, posed.
    pub mesh: TriMesh,
    /// Its solid for the judge, posed.
    pub solid: SharedShape,
    /// Its largest extent (m).
    pub extent: f64,
}

/// Rotation taking `n` to `-z`.
fn face_down(n: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::rotation_between(n, &-Vector3::z()).unwrap_or_else(|| {
        // n is +z: turn over about x.
        Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

/// Scales `m` to a seeded largest extent in `extent` (m: the largest side of its bounds
/// as it rests, before the yaw), rests it on its most stable convex-hull face, and puts it at a seeded place (the contract's single-object area:
/// x 0.6 to 0.85, y -0.35 to 0.2) and yaw on the table.
pub fn place_on_table(m: &TriMesh, seed: u64, extent: [f64; 2]) -> Option<Placed> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7075_626c_6963);
    let c = centroid(m);
    let (hv, hf) = convex_hull(&m.vertices)?;
    // Hull faces grouped by plane; a face rests stably when the centroid projects inside
    // it; of those, the one that leaves the centroid lowest.
    let mut best: Option<(f64, Vector3<f64>)> = None;
    for t in &hf {
        let [a, b, d] = t.map(|i| hv[i as usize]);
        let nrm = (b - a).cross(&(d - a));
        if nrm.norm() < 1e-12 {
            continue;
        }
        let nrm = nrm.normalize();
        let h = (a - c).dot(&nrm);
        if h <= 0.0 {
            continue;
        }
        // The centroid's projection inside any hull triangle of this plane.
        let p = c + nrm * h;
        let inside = hf.iter().any(|u| {
            let [x, y, z] = u.map(|i| hv[i as usize]);
            let n2 = (y - x).cross(&(z - x));
            n2.norm() > 1e-12
                && n2.normalize().dot(&nrm) > 0.9999
                && ((x - c).dot(&nrm) - h).abs() < 1e-6 * (1.0 + h)
                && [(x, y), (y, z), (z, x)]
                    .iter()
                    .all(|(e0, e1)| (e1 - e0).cross(&(p - e0)).dot(&nrm) >= -1e-12)
        });
        if inside && best.is_none_or(|(bh, _)| h < bh) {
            best = Some((h, nrm));
        }
    }
    let (_, nrm) = best?;
    let yaw = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    let down = face_down(&nrm);
    // The largest side of the resting pose's bounds before the yaw.
    let rested: Vec<Point3<f64>> = m
        .vertices
        .iter()
        .map(|v| Point3::from(down * (v - c)))
        .collect();
    let (lo, hi) = aabb(&rested);
    let size = (hi - lo).max();
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw) * down;
    let turned: Vec<Point3<f64>> = m
        .vertices
        .iter()
        .map(|v| rot * (v - c))
        .map(Point3::from)
        .collect();
    let (lo, hi) = aabb(&turned);
    let target = rng.random_range(extent[0]..extent[1]);
    let k = target / size;
    let at = Vector3::new(
        rng.random_range(0.6..0.85),
        rng.random_range(-0.35..0.2),
        0.0,
    );
    let mid = (lo + hi) / 2.0 * k;
    let shift = Vector3::new(at.x - mid.x, at.y - mid.y, TABLE_Z + 0.0005 - lo.z * k);
    let mesh = TriMesh {
        vertices: turned
            .iter()
            .map(|v| Point3::from(v.coords * k + shift))
            .collect(),
        triangles: m.triangles.clone(),
    };
    let solid = judge_solid(&mesh)?;
    Some(Placed {
        mesh,
        solid,
        extent: target,
    })
}

/// The Kinect-like depth model of [`raycast_frame`].
#[derive(Debug, Clone, Copy)]
pub struct DepthNoise {
    /// Seed of the noise.
    pub seed: u64,
}

/// Renders the head camera (`x_world_optical` = `pose`) by casting each pixel's ray at
/// `mesh` (label 1), the table top and the floor (label 0), keeping the nearest hit.
///
/// With `noise`, each reading moves along its ray: axial noise of
/// sigma = 1.2 mm + 1.9 mm (z - 0.4)^2 (Nguyen, Izadi and Lovell 2012), then the depth is
/// quantised to the Kinect's 1/8-pixel disparity steps (baseline 7.5 cm); pixels at depth
/// edges (a neighbour 2 cm nearer or farther, or missing) drop out with probability 0.4,
/// others with probability 0.005.
pub fn raycast_frame(
    mesh: &TriMesh,
    intr: Intrinsics,
    pose: &Isometry3<f64>,
    noise: Option<DepthNoise>,
) -> Frame {
    let (w, h) = (intr.width, intr.height);
    let shape = pickplace::collision::convert::trimesh_to_parry(mesh);
    // The object's pixel window: its bounds' corners projected (all in front).
    let (lo, hi) = aabb(&mesh.vertices);
    let inv = pose.inverse();
    let (mut u0, mut v0, mut u1, mut v1) = (
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    );
    for i in 0..8 {
        let p = Point3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let q = inv * p;
        if q.z > 0.05 {
            let (u, v) = (intr.fx * q.x / q.z + intr.cx, intr.fy * q.y / q.z + intr.cy);
            (u0, v0, u1, v1) = (u0.min(u), v0.min(v), u1.max(u), v1.max(v));
        }
    }
    let cam = pose.translation.vector;
    let mut depth = vec![0f32; w * h];
    let mut labels = vec![0u16; w * h];
    let p_id = parry3d::math::Pose::IDENTITY;
    for v in 0..h {
        for u in 0..w {
            let d_opt = Vector3::new(
                (u as f64 - intr.cx) / intr.fx,
                (v as f64 - intr.cy) / intr.fy,
                1.0,
            );
            let d = pose.rotation * d_opt;
            // Range per unit of optical depth along this ray is 1 (d_opt.z = 1).
            let mut best = f64::INFINITY;
            let mut label = 0u16;
            for plane in [TABLE_Z, 0.0] {
                if d.z < -1e-9 {
                    let t = (plane - cam.z) / d.z;
                    let p = cam + d * t;
                    let on_table = p.x >= TABLE_X[0]
                        && p.x <= TABLE_X[1]
                        && p.y >= TABLE_Y[0]
                        && p.y <= TABLE_Y[1];
                    if t > 0.0 && t < best && (plane == 0.0 || on_table) {
                        best = t;
                    }
                }
            }
            if let Some(s) = &shape
                && (u as f64) >= u0 - 1.0
                && (u as f64) <= u1 + 1.0
                && (v as f64) >= v0 - 1.0
                && (v as f64) <= v1 + 1.0
            {
                let ray = Ray::new(vec_to_parry(&cam), vec_to_parry(&d));
                if let Some(t) = s.cast_ray(&p_id, &ray, best as f32, false) {
                    let t = t as f64;
                    if t < best {
                        best = t;
                        label = 1;
                    }
                }
            }
            // d_opt.z = 1: the ray parameter is the optical depth.
            if best.is_finite() && (0.3..4.0).contains(&best) {
                depth[v * w + u] = best as f32;
                labels[v * w + u] = label;
            }
        }
    }
    if let Some(n) = noise {
        let mut rng = ChaCha8Rng::seed_from_u64(n.seed ^ 0x6b69_6e65_6374);
        let orig = depth.clone();
        let (f, b) = (intr.fx, 0.075);
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let z = orig[i] as f64;
                if z <= 0.0 {
                    continue;
                }
                let edge = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .any(|(du, dv)| {
                        let (uu, vv) = (u as i64 + du, v as i64 + dv);
                        uu >= 0 && vv >= 0 && (uu as usize) < w && (vv as usize) < h && {
                            let o = orig[vv as usize * w + uu as usize] as f64;
                            o <= 0.0 || (o - z).abs() > 0.02
                        }
                    });
                if rng.random_bool(if edge { 0.4 } else { 0.005 }) {
                    depth[i] = 0.0;
                    continue;
                }
                let (a, c): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
                let g = (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * c).cos();
                let sigma = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
                let zn = z + g * sigma;
                // Disparity in 1/8 px steps.
                let disp = (8.0 * f * b / zn).round() / 8.0;
                depth[i] = (f * b / disp) as f32;
            }
        }
    }
    Frame {
        intrinsics: intr,
        pose: *pose,
        rgb: vec![[128, 128, 128]; w * h],
        depth,
        labels,
    }
}

/// The frame's points as a labelled cloud (label 1 = the object's pixels, 0 = the rest),
/// with PCA normals over each pixel's 5 x 5 neighbours within 1 cm, faced towards the
/// camera (`normals`), or with none.
pub fn cloud_of(frame: &Frame, normals: bool) -> PointCloud {
    let (w, h) = (frame.intrinsics.width, frame.intrinsics.height);
    let all = frame.points();
    let cam = frame.pose.translation.vector;
    let (mut points, mut ns, mut labels) = (Vec::new(), Vec::new(), Vec::new());
    for v in 0..h {
        for u in 0..w {
            let i = v * w + u;
            let Some(p) = all[i] else { continue };
            points.push(p);
            labels.push(u32::from(frame.labels[i] != 0));
            if normals {
                let mut nb = Vec::with_capacity(25);
                for dv in -2i64..=2 {
                    for du in -2i64..=2 {
                        let (uu, vv) = (u as i64 + du, v as i64 + dv);
                        if uu < 0 || vv < 0 || uu as usize >= w || vv as usize >= h {
                            continue;
                        }
                        if let Some(q) = all[vv as usize * w + uu as usize]
                            && (q - p).norm() < 0.01
                        {
                            nb.push(q.coords);
                        }
                    }
                }
                let n = if nb.len() >= 5 {
                    let m = nb.iter().sum::<Vector3<f64>>() / nb.len() as f64;
                    let cov = nb.iter().fold(nalgebra::Matrix3::zeros(), |c, q| {
                        c + (q - m) * (q - m).transpose()
                    });
                    let e = cov.symmetric_eigen();
                    let k = e.eigenvalues.imin();
                    let n: Vector3<f64> = e.eigenvectors.column(k).into();
                    if n.dot(&(cam - p.coords)) < 0.0 {
                        -n
                    } else {
                        n
                    }
                } else {
                    // Too few neighbours: the view ray back, as a last resort.
                    (cam - p.coords).normalize()
                };
                ns.push(n);
            }
        }
    }
    PointCloud {
        points,
        normals: normals.then_some(ns),
        colors: None,
        labels: Some(labels),
    }
}

/// Why a grasp fails on the true solid, or `None` when it holds.
pub fn judge(
    gripper: &GripperModel,
    pose: &Isometry3<f64>,
    opening: f64,
    solid: &SharedShape,
    friction: f64,
) -> (ShapeCheck, Option<&'static str>) {
    let c = check_on_parry(
        gripper,
        pose,
        opening,
        solid.as_ref(),
        &Isometry3::identity(),
        friction,
    );
    let table = gripper.lowest_z(pose, opening) < TABLE_Z;
    let why = if c.collides {
        Some("hand collides")
    } else if table {
        Some("table")
    } else if !c.contacts {
        Some("nothing between the fingers")
    } else if c.width > gripper.max_opening {
        Some("too wide")
    } else if c.angle > friction {
        Some("outside the friction cone")
    } else {
        None
    };
    (
        ShapeCheck {
            ok: why.is_none(),
            ..c
        },
        why,
    )
}

/// Whether a brute-force search finds a top-down grasp that [`judge`] accepts: closing
/// axes every 15 degrees, hand centres on a 6 mm grid over the object's bounds, fingertips
/// 6.5 and 10 mm above the table (clear of the sampler's 6 mm table margin) and at the
/// top's height less 1 cm, arriving fully open. A lower bound on what a grasp detector
/// could find (side approaches are not tried).
pub fn top_down_graspable(gripper: &GripperModel, p: &Placed, friction: f64) -> bool {
    let (lo, hi) = aabb(&p.mesh.vertices);
    let open = gripper.max_opening;
    let tip = gripper.finger_x[1];
    let heights = [0.0065, 0.010, (hi.z - TABLE_Z - 0.01).max(0.0065)];
    for k in 0..12 {
        let a = (k as f64 * 15.0).to_radians();
        let closing = Vector3::new(-a.sin(), a.cos(), 0.0);
        let z_axis = (-Vector3::z()).cross(&closing);
        let r = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[
            -Vector3::z(),
            closing,
            z_axis,
        ]));
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(&r);
        let mut x = lo.x;
        while x <= hi.x {
            let mut y = lo.y;
            while y <= hi.y {
                for h in heights {
                    // The tool origin sits `tip` above the fingertips along the approach.
                    let at = Vector3::new(x, y, TABLE_Z + h + tip);
                    let pose = Isometry3::from_parts(at.into(), q);
                    if judge(gripper, &pose, open, &p.solid, friction).0.ok {
                        return true;
                    }
                }
                y += 0.006;
            }
            x += 0.006;
        }
    }
    false
}

/// A box of half extents `half` centred at `c`, as a closed outward-wound mesh.
pub fn box_mesh(c: Point3<f64>, half: Vector3<f64>) -> TriMesh {
    let vertices = (0..8)
        .map(|i| {
            c + Vector3::new(
                if i & 1 == 0 { -half.x } else { half.x },
                if i & 2 == 0 { -half.y } else { half.y },
                if i & 4 == 0 { -half.z } else { half.z },
            )
        })
        .collect();
    let triangles = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    TriMesh {
        vertices,
        triangles,
    }
}

/// `x_world_optical` of the PR2's head camera in the contract's typical state.
pub fn head_camera(robot: &pickplace::kinematics::Robot) -> Isometry3<f64> {
    let st = pickplace::world::scenes::typical_state();
    let state = robot
        .state_from_map(st.iter().map(|(k, v)| (k.as_str(), *v)))
        .expect("state");
    pickplace::world::camera::camera_pose(robot, &state).expect("camera")
}
