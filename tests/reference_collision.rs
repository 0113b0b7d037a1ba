//! The checker against the official PR2 collision meshes (from `PICKPLACE_REFERENCE` or
//! `../shared/reference`): random right-arm states around random tabletop scenes, judged by
//! parry's exact distance between the official triangle meshes and the obstacles, over
//! every link pair the official SRDF keeps. A state at least 2 mm clear that the checker
//! refuses is a false refusal; a penetrating state it accepts is a missed collision.
//!
//! Skips (with a note) when the reference is absent, unless `PICKPLACE_REQUIRE_REFERENCE=1`.
//! Link pairs are judged by an exact `f64` triangle-against-triangle distance: parry's
//! mesh-against-mesh distance answers 0 for some pairs millimetres apart.

use std::collections::HashSet;
use std::path::PathBuf;

use nalgebra::{Isometry3, Vector3};
use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::shape::SharedShape;
use pickplace::collision::convert::pose_to_parry;
use pickplace::collision::{CheckerOptions, GroupChecker, Obstacle, RobotSpheres, TriMesh};
use pickplace::kinematics::{FkWorkspace, Geometry, LinkId, Robot};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn reference() -> Option<PathBuf> {
    let dir = std::env::var_os("PICKPLACE_REFERENCE")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/reference"));
    if dir.join("pr2_description/urdf/pr2.urdf").exists() {
        return Some(dir);
    }
    assert!(
        std::env::var("PICKPLACE_REQUIRE_REFERENCE").as_deref() != Ok("1"),
        "reference PR2 description not found at {}",
        dir.display()
    );
    eprintln!("reference PR2 description absent: skipped");
    None
}

/// The official robot: its URDF's links with their meshes as parry triangle meshes.
struct Official {
    robot: Robot,
    meshes: Vec<Vec<(Isometry3<f64>, SharedShape)>>,
    /// Each link's triangles (link frame), for exact link-against-link distances.
    grids: Vec<MeshGrid>,
    enabled: HashSet<(LinkId, LinkId)>,
}

fn official(dir: &std::path::Path) -> Official {
    let desc = dir.join("pr2_description");
    let urdf = std::fs::read_to_string(desc.join("urdf/pr2.urdf")).unwrap();
    let robot = Robot::from_urdf(&urdf).unwrap();
    let meshes: Vec<Vec<(Isometry3<f64>, SharedShape)>> = robot
        .links()
        .iter()
        .map(|l| {
            l.collisions
                .iter()
                .filter_map(|c| match &c.geometry {
                    Geometry::Mesh { filename, scale } => {
                        let rel = filename.trim_start_matches("package://pr2_description/");
                        let m = TriMesh::from_file(&desc.join(rel)).unwrap();
                        let v = m
                            .vertices
                            .iter()
                            .map(|p| {
                                parry3d::math::Vector::new(
                                    (p.x * scale.x) as f32,
                                    (p.y * scale.y) as f32,
                                    (p.z * scale.z) as f32,
                                )
                            })
                            .collect();
                        Some((
                            c.origin,
                            SharedShape::trimesh(v, m.triangles.clone()).unwrap(),
                        ))
                    }
                    Geometry::Box { size } => Some((
                        c.origin,
                        SharedShape::cuboid(
                            (size.x / 2.0) as f32,
                            (size.y / 2.0) as f32,
                            (size.z / 2.0) as f32,
                        ),
                    )),
                    _ => None,
                })
                .collect()
        })
        .collect();
    let srdf = std::fs::read_to_string(desc.join("srdf/pr2.srdf")).unwrap();
    let doc = roxmltree::Document::parse(&srdf).unwrap();
    let disabled: HashSet<(String, String)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("disable_collisions"))
        .map(|n| {
            let (a, b) = (n.attribute("link1").unwrap(), n.attribute("link2").unwrap());
            (a.min(b).to_owned(), a.max(b).to_owned())
        })
        .collect();
    let with: Vec<LinkId> = (0..robot.links().len())
        .filter(|&i| !meshes[i].is_empty())
        .map(|i| LinkId(i as u16))
        .collect();
    let mut enabled = HashSet::new();
    for (k, &a) in with.iter().enumerate() {
        for &b in &with[k + 1..] {
            let (na, nb) = (&robot.link(a).name, &robot.link(b).name);
            if !disabled.contains(&(na.min(nb).clone(), na.max(nb).clone())) {
                enabled.insert((a, b));
            }
        }
    }
    let grids = meshes
        .iter()
        .map(|m| {
            let mut tris = Vec::new();
            for (x, s) in m {
                if let Some(tm) = s.as_trimesh() {
                    for t in tm.triangles() {
                        let p = |v: parry3d::math::Vector| {
                            x * P3::new(v.x as f64, v.y as f64, v.z as f64)
                        };
                        tris.push([p(t.a), p(t.b), p(t.c)]);
                    }
                } else if let Some(c) = s.as_cuboid() {
                    // The base's box as its twelve triangles.
                    let h = c.half_extents;
                    let v = |i: usize| {
                        x * P3::new(
                            if i & 1 == 0 { -h.x } else { h.x } as f64,
                            if i & 2 == 0 { -h.y } else { h.y } as f64,
                            if i & 4 == 0 { -h.z } else { h.z } as f64,
                        )
                    };
                    for f in [
                        [0, 1, 3, 2],
                        [4, 5, 7, 6],
                        [0, 1, 5, 4],
                        [2, 3, 7, 6],
                        [0, 2, 6, 4],
                        [1, 3, 7, 5],
                    ] {
                        tris.push([v(f[0]), v(f[1]), v(f[2])]);
                        tris.push([v(f[0]), v(f[2]), v(f[3])]);
                    }
                }
            }
            MeshGrid::new(tris, 0.02)
        })
        .collect();
    Official {
        robot,
        meshes,
        grids,
        enabled,
    }
}

type P3 = nalgebra::Point3<f64>;

/// Closest point of triangle `abc` to `p` (Ericson, Real-Time Collision Detection 5.1.5).
fn closest_on_triangle(p: &P3, a: &P3, b: &P3, c: &P3) -> P3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Distance between segments `pq` and `rs` (Ericson 5.1.9).
fn segment_distance(p1: &P3, q1: &P3, p2: &P3, q2: &P3) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let (mut s, mut t);
    if a <= 1e-20 && e <= 1e-20 {
        return (p1 - p2).norm();
    }
    if a <= 1e-20 {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= 1e-20 {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            s = if denom > 1e-20 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
        }
    }
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// Whether segment `pq` meets triangle `abc` (Moller-Trumbore, both sides).
fn segment_hits_triangle(p: &P3, q: &P3, a: &P3, b: &P3, c: &P3) -> bool {
    let d = q - p;
    let (e1, e2) = (b - a, c - a);
    let h = d.cross(&e2);
    let det = e1.dot(&h);
    if det.abs() < 1e-18 {
        return false;
    }
    let inv = 1.0 / det;
    let sv = p - a;
    let u = inv * sv.dot(&h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = sv.cross(&e1);
    let v = inv * d.dot(&qv);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = inv * e2.dot(&qv);
    (0.0..=1.0).contains(&t)
}

/// Exact distance between two triangles in `f64` (0 when they meet).
fn triangle_distance(t: &[P3; 3], u: &[P3; 3]) -> f64 {
    for k in 0..3 {
        if segment_hits_triangle(&t[k], &t[(k + 1) % 3], &u[0], &u[1], &u[2])
            || segment_hits_triangle(&u[k], &u[(k + 1) % 3], &t[0], &t[1], &t[2])
        {
            return 0.0;
        }
    }
    let mut best = f64::INFINITY;
    for k in 0..3 {
        best = best.min((t[k] - closest_on_triangle(&t[k], &u[0], &u[1], &u[2])).norm());
        best = best.min((u[k] - closest_on_triangle(&u[k], &t[0], &t[1], &t[2])).norm());
        for j in 0..3 {
            best = best.min(segment_distance(
                &t[k],
                &t[(k + 1) % 3],
                &u[j],
                &u[(j + 1) % 3],
            ));
        }
    }
    best
}

/// A link's triangles in its frame, binned in a uniform grid for pair queries.
struct MeshGrid {
    tris: Vec<[P3; 3]>,
    cell: f64,
    bins: std::collections::HashMap<[i32; 3], Vec<u32>>,
}

impl MeshGrid {
    fn new(tris: Vec<[P3; 3]>, cell: f64) -> MeshGrid {
        let mut bins: std::collections::HashMap<[i32; 3], Vec<u32>> = Default::default();
        for (i, t) in tris.iter().enumerate() {
            let (lo, hi) = bounds(t, 0.0);
            for x in (lo.x / cell).floor() as i32..=(hi.x / cell).floor() as i32 {
                for y in (lo.y / cell).floor() as i32..=(hi.y / cell).floor() as i32 {
                    for z in (lo.z / cell).floor() as i32..=(hi.z / cell).floor() as i32 {
                        bins.entry([x, y, z]).or_default().push(i as u32);
                    }
                }
            }
        }
        MeshGrid { tris, cell, bins }
    }

    /// The smallest distance to triangle `t` (this grid's frame) below `cutoff` (else inf).
    fn distance(&self, t: &[P3; 3], cutoff: f64, seen: &mut Vec<u32>, stamp: u32) -> f64 {
        if seen.len() < self.tris.len() {
            seen.resize(self.tris.len(), 0);
        }
        let (lo, hi) = bounds(t, cutoff);
        let c = self.cell;
        let mut best = f64::INFINITY;
        for x in (lo.x / c).floor() as i32..=(hi.x / c).floor() as i32 {
            for y in (lo.y / c).floor() as i32..=(hi.y / c).floor() as i32 {
                for z in (lo.z / c).floor() as i32..=(hi.z / c).floor() as i32 {
                    for &i in self.bins.get(&[x, y, z]).map_or(&[][..], |v| &v[..]) {
                        if seen[i as usize] == stamp {
                            continue;
                        }
                        seen[i as usize] = stamp;
                        best = best.min(triangle_distance(&self.tris[i as usize], t));
                    }
                }
            }
        }
        best
    }
}

fn bounds(t: &[P3; 3], pad: f64) -> (nalgebra::Vector3<f64>, nalgebra::Vector3<f64>) {
    let lo = t[0]
        .coords
        .inf(&t[1].coords)
        .inf(&t[2].coords)
        .add_scalar(-pad);
    let hi = t[0]
        .coords
        .sup(&t[1].coords)
        .sup(&t[2].coords)
        .add_scalar(pad);
    (lo, hi)
}

/// The smallest distance (0 when touching or penetrating) over the links `moving` against
/// the obstacles and against every link in an enabled pair with them.
fn min_distance(
    o: &Official,
    ws: &FkWorkspace,
    moving: &[LinkId],
    obstacles: &[(Isometry3<f64>, SharedShape)],
    cutoff: f64,
) -> (f64, String) {
    let posed = |l: LinkId| -> Vec<(Aabb, parry3d::math::Pose, &SharedShape)> {
        o.meshes[l.0 as usize]
            .iter()
            .map(|(x, s)| {
                let p = pose_to_parry(&(ws.pose(l) * x));
                (s.compute_aabb(&p), p, s)
            })
            .collect()
    };
    let mut best = f64::INFINITY;
    let mut which = String::new();
    let mut test = |a: &[(Aabb, parry3d::math::Pose, &SharedShape)],
                    b: &[(Aabb, parry3d::math::Pose, &SharedShape)],
                    what: &dyn Fn() -> String| {
        for (ba, pa, sa) in a {
            for (bb, pb, sb) in b {
                if !ba.loosened(cutoff as f32).intersects(bb) {
                    continue;
                }
                let d = parry3d::query::distance(pa, sa.as_ref(), pb, sb.as_ref())
                    .unwrap()
                    .distance as f64;
                if d < best {
                    best = d;
                    which = what();
                }
            }
        }
    };
    let obs: Vec<_> = obstacles
        .iter()
        .map(|(x, s)| {
            let p = pose_to_parry(x);
            (s.compute_aabb(&p), p, s)
        })
        .collect();
    let all: Vec<LinkId> = (0..o.robot.links().len())
        .map(|i| LinkId(i as u16))
        .collect();
    // Link pairs: exact triangle-against-triangle distances (parry's mesh-against-mesh and
    // triangle-against-mesh distances answer 0 for some pairs millimetres apart).
    let mut seen: Vec<u32> = Vec::new();
    let mut stamp = 0u32;
    for &m in moving {
        let mn = &o.robot.link(m).name;
        test(&posed(m), &obs, &|| format!("{mn} / an obstacle"));
    }
    for &m in moving {
        let mn = &o.robot.link(m).name;
        for &l in &all {
            let key = (m.min(l), m.max(l));
            if l == m
                || !o.enabled.contains(&key)
                || (moving.contains(&l) && l < m)
                || o.grids[l.0 as usize].tris.is_empty()
                || o.grids[m.0 as usize].tris.is_empty()
            {
                continue;
            }
            // m's triangles in l's frame, against l's grid.
            let x = ws.pose(l).inverse() * ws.pose(m);
            for t in &o.grids[m.0 as usize].tris {
                let tt = [x * t[0], x * t[1], x * t[2]];
                stamp = stamp.wrapping_add(1);
                if stamp == 0 {
                    seen.iter_mut().for_each(|s| *s = 0);
                    stamp = 1;
                }
                let d = o.grids[l.0 as usize].distance(&tt, cutoff, &mut seen, stamp);
                if d < best {
                    best = d;
                    which = format!("{mn} / {}", o.robot.link(l).name);
                }
            }
        }
    }
    (best, which)
}

#[test]
#[ignore = "about 7 minutes on 2 cores: `.ci/run` runs it in its reference step (`cargo test --release --test reference_collision -- --ignored --nocapture`)"]
fn the_checker_matches_the_official_meshes_on_random_tabletop_states() {
    let Some(dir) = reference() else { return };
    let o = official(&dir);
    let ours = Robot::pr2_exact();
    let spheres = RobotSpheres::pr2_exact(&ours).unwrap();
    let group = ours.group("right_arm").unwrap().joints.clone();
    let base = ours.link_id("torso_lift_link").unwrap();
    let tip = ours.link_id("r_gripper_tool_frame").unwrap();
    // The links the right arm moves (the same names in both models).
    let moving_names: Vec<String> = ours
        .links()
        .iter()
        .filter(|l| {
            l.name.starts_with("r_")
                && !o.meshes[o.robot.link_id(&l.name).unwrap().0 as usize].is_empty()
        })
        .filter(|l| {
            let id = ours.link_id(&l.name).unwrap();
            ours.path(base, id)
                .is_ok_and(|p| p.iter().any(|j| group.contains(j)))
        })
        .map(|l| l.name.clone())
        .collect();
    let moving: Vec<LinkId> = moving_names
        .iter()
        .map(|n| o.robot.link_id(n).unwrap())
        .collect();
    assert!(moving.len() >= 9, "{moving_names:?}");
    let mut rng = ChaCha8Rng::seed_from_u64(35);
    let (mut clear, mut refused, mut penetrating, mut missed, mut total) = (0, 0, 0, 0, 0);
    let mut refusals: Vec<String> = Vec::new();
    let scenes = 40;
    let per_scene = 250;
    for _ in 0..scenes {
        // A table in front of the robot, a few objects on it, the torso somewhere.
        let top = rng.random_range(0.55..0.85);
        let tx = rng.random_range(0.75..1.05);
        let table = Obstacle::cuboid(
            "table",
            Vector3::new(0.8, 1.4, 0.04),
            Isometry3::translation(tx, rng.random_range(-0.2..0.2), top - 0.02),
        );
        let mut obstacles = vec![table];
        for k in 0..rng.random_range(1..4) {
            let s = Vector3::new(
                rng.random_range(0.04..0.15),
                rng.random_range(0.04..0.15),
                rng.random_range(0.05..0.25),
            );
            obstacles.push(Obstacle::cuboid(
                &format!("box{k}"),
                s,
                Isometry3::new(
                    Vector3::new(
                        tx - 0.35 + rng.random_range(0.0..0.4),
                        rng.random_range(-0.5..0.3),
                        top + s.z / 2.0,
                    ),
                    Vector3::z() * rng.random_range(-1.5..1.5),
                ),
            ));
        }
        let exact: Vec<(Isometry3<f64>, SharedShape)> =
            obstacles.iter().map(|ob| ob.exact_shape()).collect();
        let mut values: Vec<(String, f64)> = vec![
            ("torso_lift_joint".into(), rng.random_range(0.0115..0.3)),
            ("head_tilt_joint".into(), 0.75),
            ("l_shoulder_pan_joint".into(), 2.0),
            ("l_shoulder_lift_joint".into(), 1.1),
            ("l_upper_arm_roll_joint".into(), 1.6),
            ("l_elbow_flex_joint".into(), -1.9),
            ("l_wrist_flex_joint".into(), -0.5),
        ];
        let state = ours
            .state_from_map(values.iter().map(|(k, v)| (k.as_str(), *v)))
            .unwrap();
        let checker = GroupChecker::new(
            &ours,
            &spheres,
            &group,
            base,
            tip,
            &state,
            &obstacles,
            None,
            &[],
            &CheckerOptions::default(),
        )
        .unwrap();
        let mut ws = FkWorkspace::new(&o.robot);
        for _ in 0..per_scene {
            let q: Vec<f64> = group
                .iter()
                .map(|&j| {
                    let l = &ours.joint(j).limits;
                    rng.random_range(l.lower..=l.upper)
                })
                .collect();
            for (j, v) in group.iter().zip(&q) {
                values.retain(|(k, _)| *k != ours.joint(*j).name);
                values.push((ours.joint(*j).name.clone(), *v));
            }
            let ref_state = o
                .robot
                .state_from_map(values.iter().map(|(k, v)| (k.as_str(), *v)))
                .unwrap();
            o.robot.forward(&ref_state, &mut ws);
            let (d, pair) = min_distance(&o, &ws, &moving, &exact, 0.003);
            let free = checker.is_free(&q);
            total += 1;
            if d >= 0.002 {
                clear += 1;
                if !free {
                    refused += 1;
                    if refusals.len() < 10 {
                        let names: Vec<String> = checker
                            .contacts(&q)
                            .iter()
                            .map(|c| {
                                format!("{} / {}", checker.body_name(c.a), checker.body_name(c.b))
                            })
                            .collect();
                        refusals.push(format!("d = {:.1} mm: {names:?}", d * 1e3));
                    }
                }
            } else if d <= 1e-6 {
                penetrating += 1;
                if free {
                    missed += 1;
                    eprintln!("  missed: {pair} at {q:?}");
                }
            }
        }
    }
    eprintln!(
        "{total} states: {clear} at least 2 mm clear, {refused} of them refused; {penetrating} penetrating, {missed} of them accepted"
    );
    for r in &refusals {
        eprintln!("  refused: {r}");
    }
    assert!(
        clear >= 2000 && penetrating >= 1000,
        "too few of either kind"
    );
    assert_eq!(missed, 0, "missed collisions");
    assert!(
        refused as f64 <= 0.001 * clear as f64,
        "{refused} false refusals of {clear} clear states"
    );
}
