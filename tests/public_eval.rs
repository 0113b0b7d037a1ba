//! The public-object grasp evaluation's own parts (examples/common/public.rs), on meshes
//! built here: the ray-cast renderer puts its points on the true surface and its noise
//! along the rays, the resting pose puts the lowest face on the table, and the judge
//! accepts a good grasp and names what is wrong with bad ones.

#[path = "../examples/common/public.rs"]
mod public;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};
use pickplace::collision::TriMesh;
use pickplace::grasp::GripperModel;
use pickplace::kinematics::Robot;
use pickplace::world::camera::Intrinsics;
use public::{TABLE_Z, box_mesh, judge, judge_solid, place_on_table, raycast_frame};

/// A 4 x 5 x 6 cm box standing on the table at (0.7, -0.1).
fn standing_box() -> TriMesh {
    box_mesh(
        Point3::new(0.7, -0.1, TABLE_Z + 0.03),
        Vector3::new(0.02, 0.025, 0.03),
    )
}

/// Distance from `p` to the surface of the axis-aligned box `c` +- `h`.
fn box_surface_distance(p: &Point3<f64>, c: &Point3<f64>, h: &Vector3<f64>) -> f64 {
    let d = (p - c).abs() - h;
    let outside = d.sup(&Vector3::zeros()).norm();
    if outside > 0.0 { outside } else { -d.max() }
}

#[test]
fn ray_cast_points_lie_on_the_true_surface_and_noise_moves_them_along_the_rays() {
    let robot = Robot::pr2();
    let cam = public::head_camera(&robot);
    let m = standing_box();
    let (c, h) = (
        Point3::new(0.7, -0.1, TABLE_Z + 0.03),
        Vector3::new(0.02, 0.025, 0.03),
    );
    let clean = raycast_frame(&m, Intrinsics::default(), &cam, None);
    let pts = clean.points();
    let obj: Vec<usize> = (0..pts.len())
        .filter(|&i| clean.labels[i] == 1 && pts[i].is_some())
        .collect();
    assert!(obj.len() > 300, "{} object pixels", obj.len());
    for &i in &obj {
        let p = pts[i].unwrap();
        assert!(box_surface_distance(&p, &c, &h) < 1e-4, "{p:?} off the box");
    }
    // Table pixels lie on the table top, and the box hides part of it.
    let table = (0..pts.len())
        .filter(|&i| clean.labels[i] == 0 && pts[i].is_some_and(|p| (p.z - TABLE_Z).abs() < 1e-6));
    assert!(table.count() > 10_000);
    // The top face is seen (the camera looks down at it).
    assert!(
        obj.iter()
            .any(|&i| (pts[i].unwrap().z - (TABLE_Z + 0.06)).abs() < 1e-4)
    );

    let noisy = raycast_frame(
        &m,
        Intrinsics::default(),
        &cam,
        Some(public::DepthNoise { seed: 3 }),
    );
    let npts = noisy.points();
    let eye = cam.translation.vector;
    let (mut moved, mut dropped, mut sq) = (0, 0, 0.0);
    for &i in &obj {
        let (Some(p), Some(q)) = (pts[i], npts[i]) else {
            dropped += 1;
            continue;
        };
        // Along the same ray from the camera.
        let (a, b) = ((p.coords - eye).normalize(), (q.coords - eye).normalize());
        assert!(a.cross(&b).norm() < 1e-6, "noise off the ray");
        let e = (q - p).norm();
        sq += e * e;
        moved += usize::from(e > 1e-5);
    }
    let rms = (sq / (obj.len() - dropped) as f64).sqrt();
    assert!(rms > 0.0008 && rms < 0.006, "rms depth error {rms}");
    assert!(moved * 2 > obj.len(), "{moved} of {} moved", obj.len());
    assert!(dropped > 0 && dropped * 5 < obj.len(), "{dropped} dropped");
    // Seeded: the same seed, the same frame.
    assert_eq!(
        noisy.depth,
        raycast_frame(
            &m,
            Intrinsics::default(),
            &cam,
            Some(public::DepthNoise { seed: 3 })
        )
        .depth
    );
    // Clouds: estimated normals face the camera and are unit; none when asked for none.
    let cloud = public::cloud_of(&noisy, true);
    let ns = cloud.normals.as_ref().unwrap();
    assert_eq!(ns.len(), cloud.points.len());
    assert!(
        cloud
            .points
            .iter()
            .zip(ns)
            .all(|(p, n)| (n.norm() - 1.0).abs() < 1e-9 && n.dot(&(eye - p.coords)) >= 0.0)
    );
    assert!(public::cloud_of(&noisy, false).normals.is_none());
}

#[test]
fn a_box_rests_on_its_largest_face_scaled_into_the_range() {
    // A flat slab 10 x 6 x 2 given standing on its narrow end: it is laid down flat.
    let slab = box_mesh(Point3::origin(), Vector3::new(0.01, 0.03, 0.05));
    for seed in 0..5 {
        let p = place_on_table(&slab, seed, [0.07, 0.13]).unwrap();
        let (lo, hi) = public::aabb(&p.mesh.vertices);
        assert!((lo.z - TABLE_Z).abs() < 0.001, "{lo:?}");
        let size = (hi - lo).z;
        // Thickness after scaling: 2/10 of the extent.
        assert!(
            (size - 0.2 * p.extent).abs() < 1e-6,
            "height {size} extent {}",
            p.extent
        );
        assert!((0.07..0.13).contains(&p.extent));
    }
}

/// A top-down hand over `at`, closing along world y turned `yaw_deg` about z.
fn top_down(at: Point3<f64>, yaw_deg: f64) -> Isometry3<f64> {
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        -Vector3::z(),
        Vector3::y(),
        Vector3::x(),
    ]));
    let tilt = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_deg.to_radians());
    Isometry3::from_parts(at.into(), UnitQuaternion::from_rotation_matrix(&(tilt * r)))
}

#[test]
fn the_judge_accepts_an_antipodal_grasp_and_names_each_fault() {
    let g = GripperModel::pr2();
    let m = standing_box();
    let solid = judge_solid(&m).unwrap();
    let f = 25f64.to_radians();
    // Across the 5 cm: fine.
    let at = Point3::new(0.7, -0.1, TABLE_Z + 0.04);
    let (c, why) = judge(&g, &top_down(at, 0.0), 0.075, &solid, f);
    assert!(c.ok, "{why:?} {c:?}");
    assert!((c.width - 0.05).abs() < 1e-3, "{}", c.width);
    // Opened narrower than the box: the fingers are in it.
    assert_eq!(
        judge(&g, &top_down(at, 0.0), 0.04, &solid, f).1,
        Some("hand collides")
    );
    // Beside the box: nothing between the fingers.
    let beside = Point3::new(0.7, 0.05, TABLE_Z + 0.04);
    assert_eq!(
        judge(&g, &top_down(beside, 0.0), 0.075, &solid, f).1,
        Some("nothing between the fingers")
    );
    // Low enough for the fingertips to go into the table.
    let low = Point3::new(0.7, -0.1, TABLE_Z + 0.01);
    assert_eq!(
        judge(&g, &top_down(low, 0.0), 0.075, &solid, f).1,
        Some("table")
    );
    // Closing turned 35 degrees from the faces' normals: outside a 25-degree cone.
    let (c, why) = judge(&g, &top_down(at, 35.0), 0.085, &solid, f);
    assert_eq!(why, Some("outside the friction cone"), "{c:?}");
    // Across the 5 cm of a box 10 cm wide the other way... the 10 cm: too wide to close on.
    let wide = box_mesh(
        Point3::new(0.7, -0.1, TABLE_Z + 0.03),
        Vector3::new(0.02, 0.047, 0.03),
    );
    let (c, _) = judge(
        &g,
        &top_down(at, 0.0),
        0.12,
        &judge_solid(&wide).unwrap(),
        f,
    );
    assert!(!c.ok && c.width > g.max_opening, "{c:?}");
    // The brute-force search finds a grasp on the 4 x 5 cm box, none on a 10 x 10 cm one.
    let placed = |m: TriMesh| public::Placed {
        solid: judge_solid(&m).unwrap(),
        mesh: m,
        extent: 0.1,
    };
    assert!(public::top_down_graspable(&g, &placed(standing_box()), f));
    let square = box_mesh(
        Point3::new(0.7, -0.1, TABLE_Z + 0.03),
        Vector3::new(0.05, 0.05, 0.03),
    );
    assert!(!public::top_down_graspable(&g, &placed(square), f));
}

#[test]
fn a_union_of_convex_pieces_is_solid_to_the_judge() {
    // Two overlapping boxes as one mesh of two components, the second so large that the
    // whole hand lies inside it and crosses none of its triangles: it still collides.
    let a = standing_box();
    let b = box_mesh(
        Point3::new(0.7, -0.1, TABLE_Z + 0.04),
        Vector3::new(0.4, 0.4, 0.4),
    );
    let n = a.vertices.len() as u32;
    let mut m = a.clone();
    m.vertices.extend(b.vertices.iter().copied());
    m.triangles
        .extend(b.triangles.iter().map(|t| t.map(|i| i + n)));
    assert_eq!(public::components(&m).len(), 2);
    let solid = judge_solid(&m).unwrap();
    let g = GripperModel::pr2();
    let at = Point3::new(0.7, -0.1, TABLE_Z + 0.04);
    let (c, _) = judge(&g, &top_down(at, 0.0), 0.075, &solid, 25f64.to_radians());
    assert!(c.collides, "{c:?}");
}
