//! Judging a grasp against the object's true shape: the hand's boxes must miss the mesh,
//! and closing the fingers must meet the surface on both sides at contacts whose normals
//! lie inside the friction cone about the line joining them.

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d::query::Ray;

use super::GripperModel;
use crate::collision::TriMesh;
use crate::collision::convert::{
    cuboid_to_parry, point_to_parry, pose_to_parry, trimesh_to_parry, vec_from_parry, vec_to_parry,
};

/// The verdict of [`check_on_shape`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeCheck {
    /// Whether the open hand (at the grasp's arrival opening) intersects the object.
    pub collides: bool,
    /// Whether both fingers meet the object between the pads.
    pub contacts: bool,
    /// Worst angle between a contact normal and the contact line (rad).
    pub angle: f64,
    /// Distance between the two contacts (m).
    pub width: f64,
    /// Collision-free, in contact on both sides, both inside the friction cone, and no
    /// wider than the gripper opens.
    pub ok: bool,
}

/// Checks the grasp `x_world_tool` (hand arriving `opening` wide) on `mesh` posed at
/// `x_world_object`, with a friction cone of `friction` radians.
///
/// Each finger closes along a grid of lines across the pad; the first surface it meets on
/// each side is its contact.
pub fn check_on_shape(
    gripper: &GripperModel,
    x_world_tool: &Isometry3<f64>,
    opening: f64,
    mesh: &TriMesh,
    x_world_object: &Isometry3<f64>,
    friction: f64,
) -> ShapeCheck {
    match trimesh_to_parry(mesh) {
        Some(shape) => check_on_parry(
            gripper,
            x_world_tool,
            opening,
            shape.as_ref(),
            x_world_object,
            friction,
        ),
        None => BAD,
    }
}

/// The verdict for a mesh that cannot be judged.
const BAD: ShapeCheck = ShapeCheck {
    collides: true,
    contacts: false,
    angle: std::f64::consts::FRAC_PI_2,
    width: 0.0,
    ok: false,
};

/// [`check_on_shape`] on any parry shape: a compound of convex pieces judges a finger
/// buried inside a solid as colliding, which a bare triangle mesh (a surface) only does
/// where the finger crosses a triangle or its centre tests inside.
///
/// # Examples
/// ```
/// use pickplace::grasp::{GripperModel, check_on_parry};
/// use pickplace::nalgebra::Isometry3;
/// use pickplace::parry3d::{math::Vector, shape::Cuboid};
/// let cube = Cuboid::new(Vector::new(0.02, 0.02, 0.02));
/// let hand = GripperModel::pr2();
/// let at = Isometry3::identity();
/// // The tool frame at the cube's centre, opened wide: both fingers meet faces head-on.
/// let c = check_on_parry(&hand, &at, 0.08, &cube, &at, 25f64.to_radians());
/// assert!(c.ok && (c.width - 0.04).abs() < 1e-3, "{c:?}");
/// // Moved 20 cm away, the fingers close on nothing.
/// let far = Isometry3::translation(0.2, 0.0, 0.0);
/// assert!(!check_on_parry(&hand, &at, 0.08, &cube, &far, 0.4).ok);
/// ```
pub fn check_on_parry(
    gripper: &GripperModel,
    x_world_tool: &Isometry3<f64>,
    opening: f64,
    shape: &dyn parry3d::shape::Shape,
    x_world_object: &Isometry3<f64>,
    friction: f64,
) -> ShapeCheck {
    let bad = BAD;
    let p_obj = pose_to_parry(x_world_object);
    let collides = gripper.boxes(opening).iter().any(|b| {
        let pose = x_world_tool * Isometry3::translation(b.centre.x, b.centre.y, b.centre.z);
        parry3d::query::intersection_test(
            &pose_to_parry(&pose),
            cuboid_to_parry(&b.half).as_ref(),
            &p_obj,
            shape,
        )
        .map(|r| r.intersecting)
        .unwrap_or(true)
    }) || {
        // A finger entirely inside the solid meets no surface: test its centre too.
        gripper.boxes(opening)[1..].iter().any(|b| {
            let c = x_world_tool * Point3::from(b.centre);
            shape.contains_point(&p_obj, point_to_parry(&c))
        })
    };
    // Close both fingers along each line across the pad (the grasp axis is the closing
    // direction for flat parallel pads): the jaw on each side touches first where its ray
    // is shortest; the contact normals there must lie inside the friction cone about y.
    let y = x_world_tool.rotation * Vector3::y();
    let mut hits: [Vec<(f64, Vector3<f64>)>; 2] = [Vec::new(), Vec::new()];
    for i in 0..7 {
        for k in 0..3 {
            let x =
                gripper.pad_x[0] + (gripper.pad_x[1] - gripper.pad_x[0]) * (i as f64 + 0.5) / 7.0;
            let z = -gripper.pad_half_z + 2.0 * gripper.pad_half_z * (k as f64 + 0.5) / 3.0;
            for (side, h) in [(1.0, 0usize), (-1.0, 1)] {
                let o = x_world_tool * Point3::new(x, side * opening / 2.0, z);
                let dir = -side * y;
                let ray = Ray::new(point_to_parry(&o), vec_to_parry(&dir));
                if let Some(hit) =
                    shape.cast_ray_and_get_normal(&p_obj, &ray, opening as f32, false)
                {
                    hits[h].push((hit.time_of_impact as f64, vec_from_parry(&hit.normal)));
                }
            }
        }
    }
    if hits[0].is_empty() || hits[1].is_empty() {
        return ShapeCheck { collides, ..bad };
    }
    let side = |h: &[(f64, Vector3<f64>)]| -> (f64, f64) {
        let t0 = h.iter().map(|c| c.0).fold(f64::INFINITY, f64::min);
        // Normals may come out either way round from a triangle: use |n . y|.
        let a = h
            .iter()
            .filter(|c| c.0 <= t0 + 0.001)
            .map(|c| c.1.normalize().dot(&y).abs().clamp(0.0, 1.0).acos())
            .fold(std::f64::consts::FRAC_PI_2, f64::min);
        (t0, a)
    };
    let (ta, aa) = side(&hits[0]);
    let (tb, ab) = side(&hits[1]);
    let width = opening - ta - tb;
    let angle = aa.max(ab);
    ShapeCheck {
        collides,
        contacts: true,
        angle,
        width,
        ok: !collides && angle <= friction && width <= gripper.max_opening,
    }
}
