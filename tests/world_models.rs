//! Object models: fitted to their size, closed where they should be, hollow where things go
//! inside (checked by casting rays into them).

use parry3d::math::{Pose, Vector};
use parry3d::query::{Ray, RayCast};
use parry3d::shape::TriMesh as ParryMesh;
use pickplace::world::Category;
use pickplace::world::models::object_mesh;

fn parry(m: &pickplace::collision::TriMesh) -> ParryMesh {
    let v: Vec<Vector> = m
        .vertices
        .iter()
        .map(|p| Vector::new(p.x as f32, p.y as f32, p.z as f32))
        .collect();
    ParryMesh::new(v, m.triangles.clone()).unwrap()
}

/// Height at which a vertical ray from above hits the model at (x, y), relative to its bottom.
fn hit_height(mesh: &ParryMesh, x: f64, y: f64, size: [f64; 3]) -> Option<f64> {
    let ray = Ray::new(
        Vector::new(x as f32, y as f32, 1.0),
        Vector::new(0.0, 0.0, -1.0),
    );
    mesh.cast_ray(&Pose::identity(), &ray, 10.0, true)
        .map(|t| 1.0 - t as f64 + size[2] / 2.0)
}

#[test]
fn every_model_fits_its_size_exactly() {
    for c in Category::ALL {
        for size in [[0.08, 0.08, 0.10], [0.2, 0.12, 0.05], [0.05, 0.05, 0.05]] {
            let m = object_mesh(c, size);
            assert!(!m.triangles.is_empty());
            let (lo, hi) = m
                .vertices
                .iter()
                .fold(([f64::MAX; 3], [f64::MIN; 3]), |(lo, hi), p| {
                    (
                        [lo[0].min(p.x), lo[1].min(p.y), lo[2].min(p.z)],
                        [hi[0].max(p.x), hi[1].max(p.y), hi[2].max(p.z)],
                    )
                });
            for k in 0..3 {
                assert!((hi[k] - lo[k] - size[k]).abs() < 1e-9, "{c:?} axis {k}");
                assert!(
                    (hi[k] + lo[k]).abs() < 1e-9,
                    "{c:?} not centred on axis {k}"
                );
            }
            assert!(
                m.triangles
                    .iter()
                    .all(|t| t.iter().all(|&i| (i as usize) < m.vertices.len()))
            );
        }
    }
}

#[test]
fn containers_mugs_and_cups_are_hollow_and_solids_are_not() {
    let size = [0.12, 0.12, 0.10];
    for c in Category::ALL {
        let m = parry(&object_mesh(c, size));
        let centre = match c {
            // The mug's body sits off the bounding-box centre because of its handle.
            Category::Mug => -0.15 * size[0],
            _ => 0.0,
        };
        let h = hit_height(&m, centre, 0.0, size);
        match c {
            Category::Bowl | Category::Box | Category::Mug | Category::Cup => {
                let h = h.expect("a ray down the middle hits the floor");
                assert!(h < 0.25 * size[2], "{c:?}: floor at {h}");
            }
            Category::Block | Category::Can | Category::Ball | Category::Bottle => {
                let h = h.expect("solid");
                assert!(h > 0.95 * size[2], "{c:?}: top at {h}");
            }
            Category::Plate => {
                let h = h.expect("plate");
                assert!(h < 0.5 * size[2], "plate is dished: {h}");
            }
            Category::Banana => {}
        }
    }
}

#[test]
fn the_banana_is_curved() {
    let size = [0.18, 0.06, 0.04];
    let m = parry(&object_mesh(Category::Banana, size));
    // Its middle bulges to one side of the bounding box; the other side's middle is empty.
    let a = hit_height(&m, 0.0, 0.02, size);
    let b = hit_height(&m, 0.0, -0.025, size);
    assert!(
        a.is_some() != b.is_some(),
        "middle cross-section should sit on one side: {a:?} {b:?}"
    );
}
