//! Invariants of the embedded exact PR2 (`robots/pr2/exact/`): every convex piece becomes a
//! collision shape, and every piece lies inside its link's culling spheres, so the sphere
//! layer can only cull what is truly clear.

use pickplace::collision::RobotSpheres;
use pickplace::collision::convert::geometry_to_parry;
use pickplace::kinematics::{Geometry, Robot};

#[test]
fn every_piece_becomes_a_collision_shape() {
    let robot = Robot::pr2_exact();
    let mut missing = Vec::new();
    let mut pieces = 0;
    for l in robot.links() {
        for (k, c) in l.collisions.iter().enumerate() {
            if let Geometry::Convex { .. } = c.geometry {
                pieces += 1;
                if geometry_to_parry(&c.geometry).is_none() {
                    missing.push(format!("{} piece {k}", l.name));
                }
            }
        }
    }
    assert!(pieces > 300, "{pieces} pieces");
    assert!(missing.is_empty(), "pieces without a shape: {missing:?}");
}

#[test]
fn culling_spheres_cover_every_piece_vertex() {
    let robot = Robot::pr2_exact();
    let spheres = RobotSpheres::pr2_exact(&robot).unwrap();
    let mut outside = Vec::new();
    for (i, l) in robot.links().iter().enumerate() {
        for c in &l.collisions {
            let Geometry::Convex { points } = &c.geometry else {
                continue;
            };
            for p in points.iter() {
                let q = c.origin * p;
                if !spheres.covers(i, &q) {
                    outside.push((l.name.clone(), q));
                }
            }
        }
    }
    assert!(
        outside.is_empty(),
        "{} piece vertices outside their link's spheres, first {:?}",
        outside.len(),
        outside.first()
    );
}

/// The pieces as the model tool holds them (moved outward by micrometres before they are
/// written) and as read back: each has a closed hull that parry takes as a polyhedron.
/// Nearly coplanar pieces (a 2 mm disc of the upper-arm roll link, slabs of the base and
/// torso) are where a hull's faces can fail to close.
#[test]
fn every_embedded_piece_has_a_closed_hull_parry_accepts() {
    use pickplace::nalgebra::Point3;
    let pieces = pickplace::robots::parse_convex(pickplace::robots::PR2_CONVEX).unwrap();
    let mut failed = Vec::new();
    for (name, ps) in &pieces {
        for (k, p) in ps.iter().enumerate() {
            for push in [0.0, 2e-6, 4e-6] {
                let c =
                    p.iter().fold(Point3::origin().coords, |a, q| a + q.coords) / p.len() as f64;
                let w: Vec<Point3<f64>> = p
                    .iter()
                    .map(|q| {
                        let d = q.coords - c;
                        Point3::from(q.coords + d * (push / d.norm().max(1e-9)))
                    })
                    .collect();
                let shape = pickplace::collision::convex_hull(&w).and_then(|(v, f)| {
                    let pts: Vec<_> = v
                        .iter()
                        .map(pickplace::collision::convert::point_to_parry)
                        .collect();
                    pickplace::parry3d::shape::SharedShape::convex_mesh(pts, &f)
                });
                if shape.is_none() {
                    failed.push(format!("{name} piece {k} pushed {push}"));
                }
            }
        }
    }
    assert!(failed.is_empty(), "{failed:?}");
}

/// Decompositions are kept between loads: the second load of a robot reads its pieces from
/// the cache, bit for bit; a corrupted cache file is decomposed again.
#[test]
fn decompositions_are_cached_between_loads() {
    use pickplace::collision::{decompose::DecomposeOptions, load_robot_files};
    let cache = std::env::temp_dir().join(format!("pickplace_cache_test_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&cache);
    // (The only test in this binary that sets it.)
    unsafe { std::env::set_var("PICKPLACE_CACHE", &cache) };
    let data = format!("{}/examples/data/arm3", env!("CARGO_MANIFEST_DIR"));
    let urdf = std::path::Path::new(&data).join("arm3.urdf");
    let dirs = [std::path::PathBuf::from(&data)];
    let opts = DecomposeOptions::default();
    let pieces = |r: &Robot| -> Vec<Vec<[u64; 3]>> {
        r.links()
            .iter()
            .flat_map(|l| &l.collisions)
            .filter_map(|c| match &c.geometry {
                Geometry::Convex { points } => Some(
                    points
                        .iter()
                        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
                        .collect(),
                ),
                _ => None,
            })
            .collect()
    };
    let first = load_robot_files(&urdf, None, &dirs, &opts).unwrap();
    let files: Vec<_> = std::fs::read_dir(&cache).unwrap().flatten().collect();
    assert_eq!(files.len(), 1, "one mesh, one cache file");
    let second = load_robot_files(&urdf, None, &dirs, &opts).unwrap();
    assert_eq!(pieces(&first), pieces(&second));
    std::fs::write(files[0].path(), "mesh cached\npiece 4\n0 0 NaN\n").unwrap();
    let third = load_robot_files(&urdf, None, &dirs, &opts).unwrap();
    assert_eq!(pieces(&first), pieces(&third));
    unsafe { std::env::remove_var("PICKPLACE_CACHE") };
    let _ = std::fs::remove_dir_all(&cache);
}
