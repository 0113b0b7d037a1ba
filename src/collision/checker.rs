//! The fast configuration checker for one planning group: the group's links as covering
//! spheres (a bounding sphere per link first, then the link's spheres) against world
//! obstacles through exact sphere-versus-primitive kernels and point clouds through a grid;
//! against the rest of the robot (pre-posed) and each other (self-collision pairs from the
//! SRDF, attached objects) as their primitives, oriented boxes under separating axes.
//!
//! Conservative by construction: the spheres cover the links' primitives, which cover the
//! reference meshes, so "free" here implies free for the true geometry. `padding` inflates
//! every robot sphere (the motion validator uses it to cover the motion between checks).

use nalgebra::{Isometry3, Matrix3, Vector3};

use parry3d::shape::SharedShape;

use super::CollisionError;
use super::cloud::PointGrid;
use super::convert::{geometry_to_parry, pose_to_parry};
use super::fit::{Primitive, Shape, cover_with_spheres};
use super::gjk::{Support, support_of, within as gjk_within};
use super::shapes::{
    CompiledObstacle, Kernel, Obb, Obstacle, ObstacleShape, geometry_kernel, kernel_box,
    kernel_hits, kernel_radius, obb_overlap, obb_overlap_in,
};
use super::spheres::{LinkSpheres, RobotSpheres};
use crate::kinematics::{Chain, DisableReason, FkWorkspace, JointId, LinkId, Robot};
use crate::kinematics::{sin_cos, sin_cos8};

/// Options of [`GroupChecker`]. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckerOptions {
    /// Inflation of every robot sphere, metres [0].
    pub padding: f64,
    /// Whether link pairs the collision-matrix tool found never within its margin are
    /// skipped, as MoveIt does [true].
    pub trust_never_pairs: bool,
    /// Whether robot links are checked against each other [true].
    pub self_collision: bool,
    /// Grid cell of point-cloud queries, metres [0.04].
    pub cloud_cell: f64,
    /// Robot link / obstacle id pairs allowed to touch (e.g. the fingers and the target).
    pub allowed: Vec<(String, String)>,
    /// Robot link pairs not checked beyond the SRDF's disabled pairs (a MoveIt-style
    /// allowed-collision-matrix edit).
    pub allowed_self: Vec<(String, String)>,
    /// Whether the build proves, over the group's joint ranges, which parts of the robot
    /// each moving link can never come near [true]. The proofs (remembered process-wide)
    /// cost up to about 100 ms per new scene state and save a little per check: worth it
    /// for many checkers of one state, not for one plan in a fresh process.
    pub far_proofs: bool,
}

impl Default for CheckerOptions {
    fn default() -> Self {
        CheckerOptions {
            padding: 0.0,
            trust_never_pairs: true,
            self_collision: true,
            cloud_cell: 0.04,
            allowed: Vec::new(),
            allowed_self: Vec::new(),
            far_proofs: true,
        }
    }
}

/// An object held by the robot: fixed to `link`, may touch `touch_links`.
#[derive(Debug, Clone, PartialEq)]
pub struct AttachedObject {
    /// Identifier.
    pub id: String,
    /// The link it is fixed to.
    pub link: String,
    /// Shape (boxes, cylinders, spheres and capsules).
    pub shape: ObstacleShape,
    /// `x_link_object`.
    pub pose: Isometry3<f64>,
    /// Robot links allowed to touch it (the gripper).
    pub touch_links: Vec<String>,
    /// World obstacles allowed to touch it (its support while it is lifted off).
    pub allowed_obstacles: Vec<String>,
}

/// One side of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Body {
    /// A robot link.
    Link(LinkId),
    /// A world obstacle, by index in the checker's obstacle list.
    Obstacle(usize),
    /// The point cloud.
    Cloud,
    /// An attached object, by index.
    Attached(usize),
}

/// A colliding pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Contact {
    /// First body (always on the moving side).
    pub a: Body,
    /// Second body.
    pub b: Body,
}

#[derive(Clone)]
struct MovingBody {
    body: Body,
    /// Exact shapes in the body frame, for confirming sphere hits.
    shapes: Vec<(Isometry3<f64>, SharedShape)>,
    /// Primitive kernels in the body frame (the other side of self-collision tests).
    prims: Vec<(Kernel, Isometry3<f64>)>,
    /// The same as (kernel, rotation, translation, bounding radius).
    prims_mat: Vec<(Kernel, Matrix3<f64>, Vector3<f64>, f64)>,
    /// Spheres bounding each primitive (centre in the body frame, radius): the middle
    /// level between the body's bounding sphere and its covering spheres.
    prim_bounds: Vec<(Vector3<f64>, f64)>,
    /// Index of the active joint whose frame carries it. Every frame-bound field is in
    /// that joint's child frame (see [`MovingBody::on_joint`]).
    joint: usize,
    /// Whether every shape has a primitive (`prims[k]` is `shapes[k]`): self-collision then
    /// tests the primitives as oriented boxes instead of the spheres.
    exact_prims: bool,
    spheres: LinkSpheres,
    /// Obstacles it may touch.
    allowed_obstacles: Vec<bool>,
    /// Static bodies to test.
    static_pairs: Vec<usize>,
    /// The same, grouped by static cluster: (cluster bound centre, radius, members with
    /// [`ANYWHERE`]).
    static_groups: Vec<(Vector3<f64>, f64, Vec<(usize, Hull)>)>,
    /// The static bodies this body may come within `far_pad` of over the ranges of the
    /// joints that carry it, each with where it may (see [`near_hull`]), grouped the same
    /// way: checks padded by no more than `far_pad`, within those ranges, test only these.
    close_groups: Vec<(Vector3<f64>, f64, Vec<(usize, Hull)>)>,
    far_pad: f64,
    checks_cloud: bool,
}

impl MovingBody {
    /// `body` with its data given in its own frame moved into the frame of the joint that
    /// carries it, `offset` = `x_joint_body`: the joint's frame then poses it, with no
    /// product per body in a check.
    fn on_joint(offset: Isometry3<f64>, mut body: MovingBody) -> MovingBody {
        let at = |c: &Vector3<f64>| (offset * nalgebra::Point3::from(*c)).coords;
        for c in body.spheres.centres.iter_mut() {
            *c = at(c);
        }
        body.spheres.bound_centre = at(&body.spheres.bound_centre);
        for (o, _) in body.shapes.iter_mut() {
            *o = offset * *o;
        }
        for (_, o) in body.prims.iter_mut() {
            *o = offset * *o;
        }
        body.prim_bounds = prim_bounds(&body.prims);
        body.prims_mat = prims_mat(&body.prims);
        body
    }
}

#[derive(Clone)]
struct StaticBody {
    body: Body,
    /// Exact shapes posed in the world.
    shapes: Vec<(Isometry3<f64>, SharedShape)>,
    /// Primitive kernels posed in the world: (kernel, world-to-local rotation, origin).
    prims: Vec<(Kernel, Matrix3<f64>, Vector3<f64>, f64)>,
    /// The same primitives as world poses.
    prim_poses: Vec<(Kernel, Isometry3<f64>)>,
    /// The same as oriented boxes (exact for box kernels, bounding for the others) with
    /// their bound radii, when every shape has a primitive (else empty).
    obbs: Vec<(Kernel, Obb, f64)>,
    bound_centre: Vector3<f64>,
    bound_radius: f64,
}

const MAX_DOF: usize = 16;

/// Per-thread buffers of [`GroupChecker`]'s checks, so that a check writes only what it
/// uses (clearing kilobytes of fixed arrays cost as much as a free check's tests).
#[derive(Default)]
struct Scratch {
    /// World pose of each moving body.
    poses: Vec<(Matrix3<f64>, Vector3<f64>)>,
    /// World centres of one body's spheres.
    centres: Vec<Vector3<f64>>,
    /// World centres of the first body's spheres of a moving pair.
    pair_centres: Vec<Vector3<f64>>,
    /// One body's primitives posed in the world: (kernel, world-to-local, origin, bound).
    prims: Vec<(Kernel, Matrix3<f64>, Vector3<f64>, f64)>,
    /// One body's primitive bounds in the world: (centre, padded radius).
    bounds: Vec<(Vector3<f64>, f64)>,
    /// Each moving body's primitives as world boxes with bound radii, posed when first
    /// needed in a check.
    obbs: Vec<Vec<(Kernel, Obb, f64)>>,
    /// Each moving body's bound centre in the world.
    bounds_at: Vec<Vector3<f64>>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// A chain as rotation matrices: fixed transforms and joint axes, for forward kinematics
/// without quaternions.
#[derive(Clone)]
struct MatChain {
    /// `fixed[k]`: rotation (None when the identity) and translation.
    fixed: Vec<(Option<Matrix3<f64>>, Vector3<f64>)>,
    axes: Vec<Vector3<f64>>,
    /// Each joint's axis as a coordinate axis of its frame and a sign, when it is one (the
    /// PR2's arm joints all are): its rotation then mixes two columns only.
    unit_axes: Vec<Option<(usize, f64)>>,
    prismatic: Vec<bool>,
}

/// The coordinate axis `u` lies along, and its sign.
fn unit_axis(u: &Vector3<f64>) -> Option<(usize, f64)> {
    (0..3).find_map(|k| {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        (u[a] == 0.0 && u[b] == 0.0 && u[k].abs() == 1.0).then_some((k, u[k]))
    })
}

impl MatChain {
    fn new(chain: &Chain) -> MatChain {
        MatChain {
            fixed: chain
                .fixed()
                .iter()
                .map(|f| {
                    let r = *f.rotation.to_rotation_matrix().matrix();
                    let ident = (r - Matrix3::identity()).abs().max() < 1e-15;
                    ((!ident).then_some(r), f.translation.vector)
                })
                .collect(),
            axes: chain.axes().iter().map(|a| a.into_inner()).collect(),
            unit_axes: chain.axes().iter().map(|a| unit_axis(a)).collect(),
            prismatic: chain.prismatic().to_vec(),
        }
    }

    /// `x_world_child_k` of each joint after its motion, as (rotation, translation), handed
    /// to `out(k, rotation, translation)` in joint order.
    #[inline]
    fn frames(&self, q: &[f64], out: impl FnMut(usize, &Matrix3<f64>, &Vector3<f64>)) {
        self.frames_to(q, self.axes.len(), out)
    }

    /// [`frames`](Self::frames) of the first `joints` joints only.
    #[inline]
    fn frames_to(
        &self,
        q: &[f64],
        joints: usize,
        mut out: impl FnMut(usize, &Matrix3<f64>, &Vector3<f64>),
    ) {
        let (mut r, mut t) = (Matrix3::identity(), Vector3::zeros());
        compose(&mut r, &mut t, &self.fixed[0]);
        let n = joints.min(self.axes.len());
        // The sines and cosines first: they do not depend on each other, and the chain's
        // products that follow do.
        let mut x = [0.0; 8];
        let m = n.min(8);
        x[..m].copy_from_slice(&q[..m]);
        let (sines, cosines) = sin_cos8(&x);
        for i in 0..n {
            let u = &self.axes[i];
            let (s, c) = if i < 8 {
                (sines[i], cosines[i])
            } else {
                sin_cos(q[i])
            };
            if self.prismatic[i] {
                t += r * (u * q[i]);
            } else if let Some((k, sign)) = self.unit_axes[i] {
                // A rotation about coordinate axis k: columns a and b turn, k stays.
                let s = s * sign;
                match k {
                    0 => turn_columns::<1, 2>(&mut r, c, s),
                    1 => turn_columns::<2, 0>(&mut r, c, s),
                    _ => turn_columns::<0, 1>(&mut r, c, s),
                }
            } else {
                // Rodrigues: cos I + sin [u]x + (1 - cos) u u^T.
                let v = 1.0 - c;
                let m = Matrix3::new(
                    c + v * u.x * u.x,
                    v * u.x * u.y - s * u.z,
                    v * u.x * u.z + s * u.y,
                    v * u.x * u.y + s * u.z,
                    c + v * u.y * u.y,
                    v * u.y * u.z - s * u.x,
                    v * u.x * u.z - s * u.y,
                    v * u.y * u.z + s * u.x,
                    c + v * u.z * u.z,
                );
                r *= m;
            }
            out(i, &r, &t);
            compose(&mut r, &mut t, &self.fixed[i + 1]);
        }
    }
}

/// (`r`, `t`) followed by the fixed transform `f`.
#[inline(always)]
fn compose(r: &mut Matrix3<f64>, t: &mut Vector3<f64>, f: &(Option<Matrix3<f64>>, Vector3<f64>)) {
    *t += *r * f.1;
    if let Some(fr) = &f.0 {
        *r *= fr;
    }
}

/// `r` turned by the angle of cosine `c` and sine `s` about the coordinate axis whose
/// neighbours (in cyclic order) are columns `A` and `B`.
#[inline(always)]
fn turn_columns<const A: usize, const B: usize>(r: &mut Matrix3<f64>, c: f64, s: f64) {
    for row in 0..3 {
        let (ra, rb) = (r[(row, A)], r[(row, B)]);
        r[(row, A)] = ra * c + rb * s;
        r[(row, B)] = rb * c - ra * s;
    }
}

/// A body's primitives (`prims_mat`, in its frame) posed by its world rotation `r` and
/// translation `t` into `out`: (kernel, world-to-local rotation, origin, bound radius).
fn pose_prims(
    out: &mut Vec<(Kernel, Matrix3<f64>, Vector3<f64>, f64)>,
    prims: &[(Kernel, Matrix3<f64>, Vector3<f64>, f64)],
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
) {
    out.clear();
    out.extend(
        prims
            .iter()
            .map(|(kind, lr, lt, kr)| (*kind, (r * lr).transpose(), r * lt + t, *kr)),
    );
}

/// An isometry from a rotation matrix and a translation.
fn to_isometry(p: &(Matrix3<f64>, Vector3<f64>)) -> Isometry3<f64> {
    Isometry3::from_parts(
        p.1.into(),
        nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(p.0),
        ),
    )
}
const MAX_SPHERES: usize = 128;

/// How far past its moving bodies' reach (and the padding) a checker keeps cloud points
/// (m): more than the padding the motion validator adds per step (half a step's motion,
/// centimetres).
const CLOUD_SLACK: f64 = 0.3;
const MAX_BODIES: usize = 32;

/// A compiled checker for one group in one scene.
#[derive(Clone)]
pub struct GroupChecker {
    chain: Chain,
    /// The chain with the world pose of its base folded in.
    world_chain: Chain,
    /// `world_chain` as rotation matrices for the hot path.
    mat_chain: MatChain,
    moving: Vec<MovingBody>,
    statics: Vec<StaticBody>,
    obstacles: Vec<CompiledObstacle>,
    obstacle_exact: Vec<Vec<(Isometry3<f64>, SharedShape)>>,
    /// Each obstacle as an oriented box with its kernel and bound radius (exact for a box,
    /// bounding for a cylinder, sphere or capsule; empty for a hull or mesh): a body whose
    /// shapes all have primitives meets it under separating axes before parry's test.
    obstacle_obbs: Vec<Vec<(Kernel, Obb, f64)>>,
    obstacle_ids: Vec<String>,
    attached_ids: Vec<String>,
    link_names: Vec<String>,
    cloud: Option<PointGrid>,
    moving_pairs: Vec<(usize, usize)>,
    /// The world box around every obstacle's box (empty when there are none).
    obstacles_box: (Vector3<f64>, Vector3<f64>),
    /// The limits of the first [`FAR_DIMS`] joints (unbounded for continuous ones), within
    /// which the moving bodies' `close_groups` hold.
    far_box: Vec<(f64, f64)>,
    /// The moving bodies each active joint carries.
    joint_bodies: Vec<Vec<usize>>,
    padding: f64,
    /// Contacts among the bodies the group does not move (against the world and each
    /// other), fixed for the checker's scene.
    static_contacts: Vec<Contact>,
}

impl std::fmt::Debug for GroupChecker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GroupChecker")
            .field("dof", &self.chain.dof())
            .field("moving_bodies", &self.moving.len())
            .field("static_bodies", &self.statics.len())
            .field("obstacles", &self.obstacle_ids)
            .field(
                "static_pairs",
                &self
                    .moving
                    .iter()
                    .map(|m| m.static_pairs.len())
                    .sum::<usize>(),
            )
            .field(
                "close_static_pairs",
                &self
                    .moving
                    .iter()
                    .map(|m| m.close_groups.iter().map(|g| g.2.len()).sum::<usize>())
                    .sum::<usize>(),
            )
            .field("moving_pairs", &self.moving_pairs.len())
            .finish()
    }
}

fn link_shapes(robot: &Robot, link: LinkId) -> Vec<(Isometry3<f64>, SharedShape)> {
    robot
        .link(link)
        .collisions
        .iter()
        .filter_map(|c| geometry_to_parry(&c.geometry).map(|(s, corr)| (c.origin * corr, s)))
        .collect()
}

/// Distances up to this count as contact in the exact tests (m): parry's `f32` GJK reports
/// shapes that touch or overlap by micrometres, and points exactly on a hull's boundary, as
/// apart by up to millimetres' worth of its own tolerance in a few per thousand such cases
/// (`tests/reference_collision.rs` finds them against the official meshes); a tenth of a
/// millimetre catches them and refuses nothing a planner would use.
pub const CONTACT_TOLERANCE: f64 = 1e-4;

/// Exact test: do two sets of posed shapes come within `pad` (plus
/// [`CONTACT_TOLERANCE`]) of each other?
fn shapes_within(
    a: &[(Isometry3<f64>, SharedShape)],
    xa: &Isometry3<f64>,
    b: &[(Isometry3<f64>, SharedShape)],
    xb: &Isometry3<f64>,
    pad: f64,
) -> bool {
    a.iter().any(|(oa, sa)| {
        let xoa = xa * oa;
        let pa = pose_to_parry(&xoa);
        b.iter().any(|(ob, sb)| {
            // Convex pieces through our f64 GJK (see `gjk`), the rest through parry.
            if sa.as_convex_polyhedron().is_some() || sb.as_convex_polyhedron().is_some() {
                let xob = xb * ob;
                if let (Some(ga), Some(gb)) = (support_of(sa, &xoa), support_of(sb, &xob)) {
                    let limit = pad.max(0.0) + CONTACT_TOLERANCE;
                    return gjk_within(&ga, &gb, limit);
                }
            }
            let pb = pose_to_parry(&(xb * ob));
            // By distance also without padding: within a few millimetres of contact,
            // parry 0.31's intersection test of a cylinder against a box or a cylinder
            // answers either way (13 and 37 disagreements with its distance query in
            // 200,000 random pairs of each; box pairs none). Where the distance said apart,
            // sampling the volumes agreed; where it said touching (12 of them), the test
            // said apart, so the distance is the safe side. (`examples/parry_near_contact`.)
            parry3d::query::distance(&pa, sa.as_ref(), &pb, sb.as_ref())
                .map(|d| (d.distance as f64) <= pad.max(0.0) + CONTACT_TOLERANCE)
                .unwrap_or(true)
        })
    })
}

/// A sphere around a compiled obstacle: its box's centre and half diagonal.
fn compiled_bound(o: &CompiledObstacle) -> (Vector3<f64>, f64) {
    ((o.lo + o.hi) * 0.5, (o.hi - o.lo).norm() * 0.5)
}

fn link_prims(robot: &Robot, link: LinkId) -> Vec<(Kernel, Isometry3<f64>)> {
    robot
        .link(link)
        .collisions
        .iter()
        .filter_map(|c| geometry_kernel(&c.geometry).map(|(k, x)| (k, c.origin * x)))
        .collect()
}

/// Self-collision test of two bodies given their primitives posed in the world: oriented
/// box separation first (exact for box pairs), parry for the rest.
#[allow(clippy::too_many_arguments)]
fn prims_collide(
    a_prims: &[(Kernel, Isometry3<f64>)],
    xa: &Isometry3<f64>,
    a_shapes: &[(Isometry3<f64>, SharedShape)],
    b_prims: &[(Kernel, Isometry3<f64>)],
    xb: &Isometry3<f64>,
    b_shapes: &[(Isometry3<f64>, SharedShape)],
    pad: f64,
) -> bool {
    if a_prims.len() != a_shapes.len() || b_prims.len() != b_shapes.len() {
        return shapes_within(a_shapes, xa, b_shapes, xb, pad);
    }
    let obb = |k: Kernel, x: Isometry3<f64>| Obb {
        c: x.translation.vector,
        r: *x.rotation.to_rotation_matrix().matrix(),
        h: kernel_box(k),
    };
    for (ia, (ka, la)) in a_prims.iter().enumerate() {
        let oa = obb(*ka, xa * la);
        for (ib, (kb, lb)) in b_prims.iter().enumerate() {
            let ob = obb(*kb, xb * lb);
            if !obb_overlap(&oa, &ob, 0.5 * pad) {
                continue;
            }
            if matches!((ka, kb), (Kernel::Box(_), Kernel::Box(_))) {
                return true;
            }
            if shapes_within(&a_shapes[ia..=ia], xa, &b_shapes[ib..=ib], xb, pad) {
                return true;
            }
        }
    }
    false
}

/// A primitive posed at `x` as an oriented box (exact for boxes, bounding for the others).
fn obb_of(k: Kernel, x: &Isometry3<f64>) -> Obb {
    Obb {
        c: x.translation.vector,
        r: *x.rotation.to_rotation_matrix().matrix(),
        h: kernel_box(k),
    }
}

/// A body's primitives (`prims_mat`, in its frame) posed by its world rotation `r` and
/// translation `t` as oriented boxes with bound radii.
fn pose_obbs(
    out: &mut Vec<(Kernel, Obb, f64)>,
    prims: &[(Kernel, Matrix3<f64>, Vector3<f64>, f64)],
    r: &Matrix3<f64>,
    t: &Vector3<f64>,
) {
    out.clear();
    out.extend(prims.iter().map(|(k, lr, lt, kr)| {
        (
            *k,
            Obb {
                c: r * lt + t,
                r: r * lr,
                h: kernel_box(*k),
            },
            *kr,
        )
    }));
}

/// Whether two bodies' posed primitives come within `pad`: bound spheres, then separating
/// axes with each box grown by half the pad (exact for box pairs, and conservative: two
/// shapes within `pad` share the midpoint of their closest points), then `exact(ia, ib)`
/// for pairs with another kernel. Only the primitives of `b` whose bit is set in `of_b`
/// (all from the 64th on) are tested.
fn obbs_within<F: FnMut(usize, usize) -> bool>(
    a: &[(Kernel, Obb, f64)],
    b: &[(Kernel, Obb, f64)],
    of_b: u64,
    pad: f64,
    exact: F,
) -> bool {
    obbs_within_in::<false, F>(a, b, of_b, pad, exact)
}

/// [`obbs_within`] for [`GroupChecker::run_in`]: inlined into its caller when `WIDE` (the
/// caller is then compiled for AVX2, and so is the inlined test), else the baseline
/// function.
#[inline(always)]
fn obbs_within_as<const WIDE: bool, F: FnMut(usize, usize) -> bool>(
    a: &[(Kernel, Obb, f64)],
    b: &[(Kernel, Obb, f64)],
    of_b: u64,
    pad: f64,
    exact: F,
) -> bool {
    if WIDE {
        obbs_within_in::<true, F>(a, b, of_b, pad, exact)
    } else {
        obbs_within(a, b, of_b, pad, exact)
    }
}

#[inline(always)]
fn obbs_within_in<const WIDE: bool, F: FnMut(usize, usize) -> bool>(
    a: &[(Kernel, Obb, f64)],
    b: &[(Kernel, Obb, f64)],
    of_b: u64,
    pad: f64,
    mut exact: F,
) -> bool {
    for (ia, (ka, oa, ra)) in a.iter().enumerate() {
        for (ib, (kb, ob, rb)) in b.iter().enumerate() {
            if ib < 64 && of_b & (1 << ib) == 0 {
                continue;
            }
            let rr = ra + rb + pad;
            let d = ob.c - oa.c;
            if d.norm_squared() > rr * rr {
                continue;
            }
            // Each box against the other's bound sphere first (a few products), then the
            // full separating-axis test.
            let h = 0.5 * pad;
            let (ta, tb) = (oa.r.tr_mul(&d), ob.r.tr_mul(&d));
            let (sa, sb) = (rb + h, ra + h);
            if (0..3).any(|k| ta[k].abs() > oa.h[k] + h + sa || tb[k].abs() > ob.h[k] + h + sb)
                || !(if WIDE {
                    obb_overlap_in(oa, ob, h)
                } else {
                    obb_overlap(oa, ob, h)
                })
            {
                continue;
            }
            if matches!((ka, kb), (Kernel::Box(_), Kernel::Box(_))) || exact(ia, ib) {
                return true;
            }
        }
    }
    false
}

fn prims_mat(prims: &[(Kernel, Isometry3<f64>)]) -> Vec<(Kernel, Matrix3<f64>, Vector3<f64>, f64)> {
    prims
        .iter()
        .map(|(k, o)| {
            (
                *k,
                *o.rotation.to_rotation_matrix().matrix(),
                o.translation.vector,
                kernel_radius(*k),
            )
        })
        .collect()
}

fn prim_bounds(prims: &[(Kernel, Isometry3<f64>)]) -> Vec<(Vector3<f64>, f64)> {
    prims
        .iter()
        .map(|(k, o)| (o.translation.vector, kernel_radius(*k)))
        .collect()
}

fn attached_spheres(shape: &ObstacleShape) -> Result<Vec<(Vector3<f64>, f64)>, CollisionError> {
    let prim = match shape {
        ObstacleShape::Box { size } => Shape::Box { half: size * 0.5 },
        ObstacleShape::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            half_length: length * 0.5,
        },
        ObstacleShape::Sphere { radius } => Shape::Sphere { radius: *radius },
        ObstacleShape::Capsule { radius, length } => Shape::Capsule {
            radius: *radius,
            half_length: length * 0.5,
        },
        ObstacleShape::ConvexHull { points } => {
            // Cover the hull's bounding box.
            let (lo, hi) = points.iter().fold(
                (
                    Vector3::repeat(f64::INFINITY),
                    Vector3::repeat(f64::NEG_INFINITY),
                ),
                |(lo, hi), p| (lo.inf(&p.coords), hi.sup(&p.coords)),
            );
            let p = Primitive {
                pose: Isometry3::translation(
                    (lo.x + hi.x) / 2.0,
                    (lo.y + hi.y) / 2.0,
                    (lo.z + hi.z) / 2.0,
                ),
                shape: Shape::Box {
                    half: (hi - lo) * 0.5,
                },
            };
            return Ok(cover_with_spheres(&p, 0.005)
                .iter()
                .map(|s| (s.centre.coords, s.radius))
                .collect());
        }
        ObstacleShape::Mesh { .. } => {
            return Err(CollisionError::InvalidObstacle(
                "attached meshes are not supported; use a convex hull".into(),
            ));
        }
    };
    let p = Primitive {
        pose: Isometry3::identity(),
        shape: prim,
    };
    Ok(cover_with_spheres(&p, 0.005)
        .iter()
        .map(|s| (s.centre.coords, s.radius))
        .collect())
}

/// Per moving body, per active joint of `chain`: see [`GroupChecker::body_levers`].
fn levers_of(chain: &Chain, moving: &[MovingBody]) -> Vec<Vec<f64>> {
    let n = chain.dof();
    let q0: Vec<f64> = (0..n)
        .map(|i| {
            if chain.continuous()[i] {
                0.0
            } else {
                0.5 * (chain.lower()[i] + chain.upper()[i])
            }
        })
        .collect();
    let mut frames = [Isometry3::identity(); MAX_DOF];
    chain.joint_frames(&q0, &mut frames[..n]);
    moving
        .iter()
        .map(|m| {
            (0..n)
                .map(|i| {
                    if m.joint < i {
                        0.0
                    } else if chain.prismatic()[i] {
                        1.0
                    } else {
                        let mut reach = 0.0;
                        for k in i..m.joint {
                            reach += (frames[k + 1].translation.vector
                                - frames[k].translation.vector)
                                .norm();
                        }
                        reach + m.spheres.bound_centre.norm() + m.spheres.bound_radius
                    }
                })
                .collect()
        })
        .collect()
}

/// Static pairs are proven apart for checks padded up to the checker's padding plus this
/// (m): the motion validator's per-step pads of the shoulder's links stay under it.
const FAR_MARGIN: f64 = 0.01;
/// Bodies carried by at most this many joints of the chain (plus one) get the proof: their
/// poses span few dimensions.
const FAR_MAX_JOINT: usize = 2;
/// The proof's finest cell: how far the body may move within it (m).
const FAR_RESOLUTION: f64 = 0.01;
/// Cells a proof may test before it gives up (and the pair stays).
const FAR_BUDGET: usize = 3000;

/// The joint values (of the first [`FAR_DIMS`] joints) within which a moving body may come
/// near a static one: outside it, every value within the joints' limits keeps them apart.
type Hull = [(f64, f64); FAR_DIMS];
const FAR_DIMS: usize = FAR_MAX_JOINT + 1;
const ANYWHERE: Hull = [(f64::NEG_INFINITY, f64::INFINITY); FAR_DIMS];

/// Where moving body `m` may come within `pad` of the static boxes `b` (world frame) as
/// the joints that carry it move within their limits: the hull of the joint values where
/// that is not ruled out ([`ANYWHERE`] when the proof gives up; empty, `lo > hi`, when
/// it never does).
///
/// The joints' box of values is split in halves, along the joint that moves the body most,
/// until each cell is proven clear or the body moves less than [`FAR_RESOLUTION`] within it
/// (that cell joins the hull). Within a cell every point of the body stays within
/// `e = sum_j lever_j * halfwidth_j` of where the cell's centre puts it (`levers` as
/// [`GroupChecker::body_levers`] gives them). A check padded by `pad` finds a pair only
/// when the body's boxes and the static ones, each grown by `pad / 2` along its own axes,
/// overlap, so within `sqrt(3) pad` of each other: at the centre, within
/// `sqrt(3) pad + e`. The cell is clear when the boxes grown by half that along their axes
/// (which holds every point that near) are apart.
fn near_hull(
    chain: &Chain,
    mc: &MatChain,
    levers: &[f64],
    m: &MovingBody,
    b: &[(Kernel, Obb, f64)],
    pad: f64,
) -> Hull {
    let k = m.joint;
    let n = chain.dof();
    if k >= FAR_DIMS
        || b.is_empty()
        || m.prims_mat.is_empty()
        || m.prims_mat.iter().any(|p| matches!(p.0, Kernel::Parry))
        || b.iter().any(|p| matches!(p.0, Kernel::Parry))
        || (0..=k).any(|j| chain.continuous()[j])
    {
        return ANYWHERE;
    }
    let mut stack: Vec<Hull> = vec![{
        let mut c = ANYWHERE;
        for (j, r) in c.iter_mut().enumerate().take(k + 1) {
            *r = (chain.lower()[j], chain.upper()[j]);
        }
        c
    }];
    let mut q = vec![0.0; n];
    let mut boxes: Vec<(Kernel, Obb, f64)> = Vec::new();
    let mut hull = [(f64::INFINITY, f64::NEG_INFINITY); FAR_DIMS];
    let mut tests = 0;
    while let Some(cell) = stack.pop() {
        tests += 1;
        if tests > FAR_BUDGET {
            return ANYWHERE;
        }
        let mut e = 0.0;
        for (j, &(lo, hi)) in cell.iter().enumerate().take(k + 1) {
            q[j] = 0.5 * (lo + hi);
            e += levers[j] * 0.5 * (hi - lo);
        }
        let mut pose = None;
        mc.frames_to(&q, k + 1, |j, r, t| {
            if j == k {
                pose = Some((*r, *t));
            }
        });
        let Some((r, t)) = pose else {
            return ANYWHERE;
        };
        pose_obbs(&mut boxes, &m.prims_mat, &r, &t);
        let grow = 0.5 * (3f64.sqrt() * pad + e) + 1e-9;
        let near = boxes
            .iter()
            .any(|(_, oa, _)| b.iter().any(|(_, ob, _)| obb_overlap(oa, ob, grow)));
        if !near {
            continue;
        }
        if e < FAR_RESOLUTION {
            for (h, c) in hull.iter_mut().zip(&cell).take(k + 1) {
                h.0 = h.0.min(c.0);
                h.1 = h.1.max(c.1);
            }
            continue;
        }
        let split = (0..=k)
            .max_by(|&i, &j| {
                let w = |c: usize| levers[c] * (cell[c].1 - cell[c].0);
                w(i).total_cmp(&w(j))
            })
            .unwrap_or(0);
        let (lo, hi) = cell[split];
        let mid = 0.5 * (lo + hi);
        let mut a = cell;
        a[split].1 = mid;
        let mut c = cell;
        c[split].0 = mid;
        stack.push(c);
        stack.push(a);
    }
    // Joints the body does not ride on are free.
    for h in hull.iter_mut().skip(k + 1) {
        *h = (f64::NEG_INFINITY, f64::INFINITY);
    }
    hull
}

/// [`near_hull`], remembered across checkers (process-wide): the answer depends on the
/// body's boxes, the chain up to its joint, the static boxes and the pad only, which every
/// checker of a planning session shares.
fn near_hull_cached(
    chain: &Chain,
    mc: &MatChain,
    levers: &[f64],
    m: &MovingBody,
    b: &[(Kernel, Obb, f64)],
    pad: f64,
) -> Hull {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static CACHE: OnceLock<Mutex<HashMap<Vec<u64>, Hull>>> = OnceLock::new();
    let k = m.joint;
    if k >= FAR_DIMS || k >= chain.dof() {
        return ANYWHERE;
    }
    let mut key: Vec<u64> = vec![pad.to_bits(), k as u64];
    let mut put = |v: &[f64]| key.extend(v.iter().map(|x| x.to_bits()));
    for j in 0..=k {
        let f = &chain.fixed()[j];
        put(f.translation.vector.as_slice());
        put(f.rotation.coords.as_slice());
        put(chain.axes()[j].as_slice());
        put(&[
            chain.lower()[j],
            chain.upper()[j],
            chain.continuous()[j] as u8 as f64,
            chain.prismatic()[j] as u8 as f64,
            levers[j],
        ]);
    }
    for (kind, r, t, _) in &m.prims_mat {
        put(kernel_box(*kind).as_slice());
        put(r.as_slice());
        put(t.as_slice());
    }
    put(&[f64::NAN]);
    for (_, o, _) in b {
        put(o.c.as_slice());
        put(o.r.as_slice());
        put(o.h.as_slice());
    }
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(h) = cache.lock().ok().and_then(|c| c.get(&key).copied()) {
        return h;
    }
    let h = near_hull(chain, mc, levers, m, b, pad);
    if let Ok(mut c) = cache.lock() {
        if c.len() >= 4096 {
            c.clear();
        }
        c.insert(key, h);
    }
    h
}

impl GroupChecker {
    /// Compiles a checker for `active` joints on `base` -> `tip` (the group's chain), the
    /// rest of the robot at `state`, the world `obstacles`, an optional point cloud (world
    /// frame) and attached objects.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        robot: &Robot,
        spheres: &RobotSpheres,
        active: &[JointId],
        base: LinkId,
        tip: LinkId,
        state: &[f64],
        obstacles: &[Obstacle],
        cloud: Option<&[nalgebra::Point3<f64>]>,
        attached: &[AttachedObject],
        opts: &CheckerOptions,
    ) -> Result<GroupChecker, CollisionError> {
        let chain = Chain::with_state(robot, base, tip, Some(active), state)?;
        if chain.dof() > MAX_DOF {
            return Err(CollisionError::InvalidState(format!(
                "at most {MAX_DOF} active joints",
            )));
        }
        for o in obstacles {
            if !o.is_valid() {
                return Err(CollisionError::InvalidObstacle(o.id.clone()));
            }
        }
        if !(opts.padding.is_finite() && opts.padding >= 0.0) {
            return Err(CollisionError::InvalidState(
                "padding must be finite and >= 0".into(),
            ));
        }
        let mut ws = FkWorkspace::new(robot);
        robot.forward(state, &mut ws);
        let x_world_base = *ws.pose(base);
        let obstacle_ids: Vec<String> = obstacles.iter().map(|o| o.id.clone()).collect();
        for (l, o) in &opts.allowed {
            robot.require_link(l)?;
            if !obstacle_ids.contains(o) {
                return Err(CollisionError::InvalidObstacle(format!(
                    "allowed contact of `{l}` names no obstacle `{o}`"
                )));
            }
        }
        let allowed_pair = |link: &str, obstacle: &str| {
            opts.allowed.iter().any(|(l, o)| l == link && o == obstacle)
        };
        let active_joints = chain.joints().to_vec();
        let mut moving = Vec::new();
        let mut statics = Vec::new();
        for (li, ls) in spheres.links.iter().enumerate() {
            if ls.is_empty() {
                continue;
            }
            let link = LinkId(li as u16);
            let path = robot.path(robot.root(), link)?;
            let last_active = path
                .iter()
                .rev()
                .find_map(|j| active_joints.iter().position(|a| a == j));
            match last_active {
                Some(k) => {
                    let child = robot.joint(active_joints[k]).child;
                    let offset = ws.pose(child).inverse() * ws.pose(link);
                    let name = &robot.link(link).name;
                    moving.push(MovingBody::on_joint(
                        offset,
                        MovingBody {
                            body: Body::Link(link),
                            shapes: link_shapes(robot, link),
                            prims: link_prims(robot, link),
                            prim_bounds: prim_bounds(&link_prims(robot, link)),
                            prims_mat: prims_mat(&link_prims(robot, link)),
                            joint: k,
                            exact_prims: false,
                            spheres: ls.clone(),
                            allowed_obstacles: obstacle_ids
                                .iter()
                                .map(|o| allowed_pair(name, o))
                                .collect(),
                            static_pairs: Vec::new(),
                            static_groups: Vec::new(),
                            close_groups: Vec::new(),
                            far_pad: f64::NEG_INFINITY,
                            checks_cloud: true,
                        },
                    ));
                }
                None => {
                    let x = ws.pose(link);
                    let prims: Vec<(Kernel, Matrix3<f64>, Vector3<f64>, f64)> =
                        link_prims(robot, link)
                            .into_iter()
                            .map(|(k, o)| {
                                let w = x * o;
                                (
                                    k,
                                    w.rotation.to_rotation_matrix().matrix().transpose(),
                                    w.translation.vector,
                                    kernel_radius(k),
                                )
                            })
                            .collect();
                    let prim_poses: Vec<(Kernel, Isometry3<f64>)> = link_prims(robot, link)
                        .into_iter()
                        .map(|(k, o)| (k, x * o))
                        .collect();
                    let shapes = link_shapes(robot, link);
                    let obbs = if prims.len() == shapes.len() {
                        prim_poses
                            .iter()
                            .map(|(k, w)| (*k, obb_of(*k, w), kernel_radius(*k)))
                            .collect()
                    } else {
                        Vec::new()
                    };
                    statics.push(StaticBody {
                        obbs,
                        prim_poses,
                        body: Body::Link(link),
                        shapes: shapes.into_iter().map(|(o, sh)| (x * o, sh)).collect(),
                        prims,
                        bound_centre: (x * nalgebra::Point3::from(ls.bound_centre)).coords,
                        bound_radius: ls.bound_radius,
                    });
                }
            }
        }
        let mut extra = Vec::new();
        for (a, b) in &opts.allowed_self {
            let (a, b) = (robot.require_link(a)?, robot.require_link(b)?);
            extra.push((a.min(b), a.max(b)));
        }
        let skip = |a: LinkId, b: LinkId| {
            let (a, b) = (a.min(b), a.max(b));
            extra.contains(&(a, b))
                || robot.semantic().disabled.iter().any(|p| {
                    p.a == a
                        && p.b == b
                        && (opts.trust_never_pairs || p.reason != DisableReason::Never)
                })
        };
        let mut moving_pairs = Vec::new();
        if opts.self_collision {
            for i in 0..moving.len() {
                let Body::Link(a) = moving[i].body else {
                    continue;
                };
                for (si, s) in statics.iter().enumerate() {
                    let Body::Link(b) = s.body else { continue };
                    if !skip(a, b) {
                        moving[i].static_pairs.push(si);
                    }
                }
                for j in (i + 1)..moving.len() {
                    let Body::Link(b) = moving[j].body else {
                        continue;
                    };
                    // Bodies carried by the same joint keep their relative pose while the
                    // group moves: whatever holds at one configuration holds at all.
                    if moving[j].joint != moving[i].joint && !skip(a, b) {
                        moving_pairs.push((i, j));
                    }
                }
            }
        }
        // Attached objects: moving bodies when their link moves, else static obstacles.
        let mut attached_ids = Vec::new();
        for (ai, att) in attached.iter().enumerate() {
            attached_ids.push(att.id.clone());
            let link = robot.require_link(&att.link)?;
            let sph: Vec<(Vector3<f64>, f64)> = attached_spheres(&att.shape)?
                .into_iter()
                .map(|(c, r)| ((att.pose * nalgebra::Point3::from(c)).coords, r))
                .collect();
            let ls = LinkSpheres::new(&sph);
            let touch: Vec<LinkId> = att
                .touch_links
                .iter()
                .map(|t| robot.require_link(t))
                .collect::<Result<_, _>>()?;
            let path = robot.path(robot.root(), link)?;
            let last_active = path
                .iter()
                .rev()
                .find_map(|j| active_joints.iter().position(|a| a == j));
            let k = last_active.ok_or_else(|| {
                CollisionError::InvalidState(format!(
                    "attached object `{}` is on link `{}`, which the group does not move",
                    att.id, att.link
                ))
            })?;
            let child = robot.joint(active_joints[k]).child;
            let offset = ws.pose(child).inverse() * ws.pose(link);
            let mi = moving.len();
            // x_link_shape of the held object's exact shape (parry cylinders run along y).
            let (att_iso, ash) = Obstacle {
                id: att.id.clone(),
                shape: att.shape.clone(),
                pose: att.pose,
            }
            .exact_shape();
            let att_kernel = match &att.shape {
                ObstacleShape::Box { size } => Some(Kernel::Box(size * 0.5)),
                ObstacleShape::Cylinder { radius, length } => {
                    Some(Kernel::Cylinder(*radius, length * 0.5))
                }
                ObstacleShape::Sphere { radius } => Some(Kernel::Sphere(*radius)),
                ObstacleShape::Capsule { radius, length } => {
                    Some(Kernel::Capsule(*radius, length * 0.5))
                }
                _ => None,
            };
            let mb = MovingBody {
                body: Body::Attached(ai),
                shapes: vec![(att_iso, ash)],
                prims: att_kernel.map(|k| vec![(k, att.pose)]).unwrap_or_default(),
                prim_bounds: Vec::new(),
                prims_mat: Vec::new(),
                joint: k,
                exact_prims: false,
                spheres: ls,
                allowed_obstacles: obstacle_ids
                    .iter()
                    .map(|o| att.allowed_obstacles.contains(o))
                    .collect(),
                static_pairs: Vec::new(),
                static_groups: Vec::new(),
                close_groups: Vec::new(),
                far_pad: f64::NEG_INFINITY,
                checks_cloud: true,
            };
            let mut mb = MovingBody::on_joint(offset, mb);
            for (si, s) in statics.iter().enumerate() {
                if let Body::Link(b) = s.body
                    && !touch.contains(&b)
                {
                    mb.static_pairs.push(si);
                }
            }
            for (j, other) in moving.iter().enumerate() {
                if let Body::Link(b) = other.body
                    && !touch.contains(&b)
                    && b != link
                    && other.joint != k
                {
                    moving_pairs.push((j, mi));
                }
            }
            moving.push(mb);
        }
        for m in moving.iter_mut() {
            m.exact_prims = !m.prims.is_empty() && m.prims.len() == m.shapes.len();
        }
        if moving.len() > MAX_BODIES {
            return Err(CollisionError::InvalidState(format!(
                "at most {MAX_BODIES} moving bodies"
            )));
        }
        if moving.iter().any(|m| m.spheres.len() > MAX_SPHERES) {
            return Err(CollisionError::InvalidState(format!(
                "at most {MAX_SPHERES} spheres per body"
            )));
        }
        // Prune static pairs that no configuration can bring together: a body carried by
        // joint k stays within `reach` of the first active joint's origin.
        let (x0, max_reach) = {
            let x0 = ws
                .pose(robot.joint(active_joints[0]).child)
                .translation
                .vector;
            let origins: Vec<Vector3<f64>> = active_joints
                .iter()
                .map(|&j| ws.pose(robot.joint(j).child).translation.vector)
                .collect();
            let mut max_reach: f64 = 0.0;
            for m in moving.iter_mut() {
                let mut reach = 0.0;
                for k in 0..m.joint {
                    reach += (origins[k + 1] - origins[k]).norm();
                }
                reach += m.spheres.bound_centre.norm() + m.spheres.bound_radius;
                let slack = 0.05;
                m.static_pairs.retain(|&si| {
                    let s = &statics[si];
                    (s.bound_centre - x0).norm() - s.bound_radius <= reach + slack
                });
                max_reach = f64::max(max_reach, reach);
            }
            (x0, max_reach)
        };
        // Cluster the static bodies (greedy, bound spheres merged while under 0.3 m) so that
        // a moving body tests a few cluster bounds before the bodies inside them.
        let mut clusters: Vec<(Vector3<f64>, f64, Vec<usize>)> = Vec::new();
        for (si, s) in statics.iter().enumerate() {
            let mut placed = false;
            for c in clusters.iter_mut() {
                let d = (s.bound_centre - c.0).norm();
                let dir = if d > 1e-12 {
                    (s.bound_centre - c.0) / d
                } else {
                    Vector3::zeros()
                };
                // The smallest sphere around both: the cluster's, the body's (when it holds
                // the cluster: its own centre), or the one across both.
                let (r, centre) = if d + s.bound_radius <= c.1 {
                    (c.1, c.0)
                } else if d + c.1 <= s.bound_radius {
                    (s.bound_radius, s.bound_centre)
                } else {
                    let r = 0.5 * (d + c.1 + s.bound_radius);
                    (r, c.0 + dir * (r - c.1))
                };
                if r <= 0.3 {
                    c.0 = centre;
                    c.1 = r;
                    c.2.push(si);
                    placed = true;
                    break;
                }
            }
            if !placed {
                clusters.push((s.bound_centre, s.bound_radius, vec![si]));
            }
        }
        // Static bodies that the first joints' bodies can never come near (the shoulder's
        // links sit beside the torso and the other arm, and their bounds always meet).
        let world_chain = chain.rebased(&x_world_base);
        let mat_chain = MatChain::new(&world_chain);
        let levers = levers_of(&chain, &moving);
        let far_pad = opts.padding + FAR_MARGIN;
        for (m, lever) in moving.iter_mut().zip(&levers) {
            let group = |hull: &dyn Fn(usize) -> Option<Hull>| {
                clusters
                    .iter()
                    .filter_map(|(c, r, members)| {
                        let mine: Vec<(usize, Hull)> = members
                            .iter()
                            .filter_map(|&si| hull(si).map(|h| (si, h)))
                            .collect();
                        (!mine.is_empty()).then_some((*c, *r, mine))
                    })
                    .collect::<Vec<_>>()
            };
            m.static_groups = group(&|si| m.static_pairs.contains(&si).then_some(ANYWHERE));
            let hulls: Vec<Hull> = statics
                .iter()
                .enumerate()
                .map(|(si, s)| {
                    if opts.far_proofs && m.static_pairs.contains(&si) && m.exact_prims {
                        near_hull_cached(&world_chain, &mat_chain, lever, m, &s.obbs, far_pad)
                    } else {
                        ANYWHERE
                    }
                })
                .collect();
            m.close_groups = group(&|si| {
                let h = hulls[si];
                (m.static_pairs.contains(&si) && h.iter().all(|(lo, hi)| lo <= hi)).then_some(h)
            });
            m.far_pad = far_pad;
        }
        // Gripper links first: they collide most often, so early exits come sooner.
        let order: Vec<usize> = {
            let mut o: Vec<usize> = (0..moving.len()).collect();
            o.sort_by_key(|&i| std::cmp::Reverse(moving[i].joint));
            o
        };
        let remap: Vec<usize> = {
            let mut r = vec![0; order.len()];
            for (new, &old) in order.iter().enumerate() {
                r[old] = new;
            }
            r
        };
        let moving: Vec<MovingBody> = order.iter().map(|&i| moving[i].clone()).collect();
        // Pairs fewer joints apart first (the forearm and the fingers touch most often).
        let mut moving_pairs: Vec<(usize, usize)> = moving_pairs
            .into_iter()
            .map(|(a, b)| (remap[a], remap[b]))
            .collect();
        moving_pairs.sort_by_key(|&(a, b)| moving[a].joint.abs_diff(moving[b].joint));
        let link_names = robot.links().iter().map(|l| l.name.clone()).collect();
        // (No proof moves a continuous joint, whose URDF limits may be anything.)
        let far_box = (0..chain.dof().min(FAR_DIMS))
            .map(|j| {
                if chain.continuous()[j] {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else {
                    (chain.lower()[j], chain.upper()[j])
                }
            })
            .collect();
        let compiled: Vec<CompiledObstacle> = obstacles.iter().map(CompiledObstacle::new).collect();
        let obstacles_box = compiled.iter().fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), o| (lo.inf(&o.lo), hi.sup(&o.hi)),
        );
        let static_contacts = {
            let ident = Isometry3::identity();
            let exact: Vec<_> = obstacles.iter().map(|o| o.exact_shape()).collect();
            let mut out = Vec::new();
            let near = |s: &StaticBody, c: &Vector3<f64>, r: f64| {
                (s.bound_centre - c).norm() <= s.bound_radius + r
            };
            for s in &statics {
                let Body::Link(l) = s.body else { continue };
                let name = &robot.link(l).name;
                for (oi, o) in obstacles.iter().enumerate() {
                    if allowed_pair(name, &o.id) {
                        continue;
                    }
                    let (oc, or) = compiled_bound(&compiled[oi]);
                    if near(s, &oc, or)
                        && shapes_within(
                            &s.shapes,
                            &ident,
                            std::slice::from_ref(&exact[oi]),
                            &ident,
                            0.0,
                        )
                    {
                        out.push(Contact {
                            a: s.body,
                            b: Body::Obstacle(oi),
                        });
                    }
                }
            }
            for (i, a) in statics.iter().enumerate() {
                for b in &statics[i + 1..] {
                    let (Body::Link(la), Body::Link(lb)) = (a.body, b.body) else {
                        continue;
                    };
                    if skip(la, lb) || !near(a, &b.bound_centre, b.bound_radius) {
                        continue;
                    }
                    let hit = if !a.obbs.is_empty() && !b.obbs.is_empty() {
                        obbs_within(&a.obbs, &b.obbs, u64::MAX, 0.0, |ia, ib| {
                            shapes_within(
                                &a.shapes[ia..=ia],
                                &ident,
                                &b.shapes[ib..=ib],
                                &ident,
                                0.0,
                            )
                        })
                    } else {
                        shapes_within(&a.shapes, &ident, &b.shapes, &ident, 0.0)
                    };
                    if hit {
                        out.push(Contact {
                            a: a.body,
                            b: b.body,
                        });
                    }
                }
            }
            out
        };
        Ok(GroupChecker {
            obstacles_box,
            mat_chain,
            joint_bodies: (0..chain.dof())
                .map(|k| {
                    (0..moving.len())
                        .filter(|&i| moving[i].joint == k)
                        .collect()
                })
                .collect(),
            world_chain,
            chain,
            moving,
            statics,
            obstacle_obbs: compiled
                .iter()
                .map(|o| match o.kind {
                    Kernel::Parry => Vec::new(),
                    k => vec![(
                        k,
                        Obb {
                            c: o.origin,
                            r: o.rot_inv.transpose(),
                            h: kernel_box(k),
                        },
                        kernel_radius(k),
                    )],
                })
                .collect(),
            obstacles: compiled,
            obstacle_exact: obstacles.iter().map(|o| vec![o.exact_shape()]).collect(),
            obstacle_ids,
            attached_ids,
            link_names,
            cloud: cloud.and_then(|c| {
                // Points no moving body can reach are dropped (a head camera's cloud holds
                // the floor and walls: most of it, and a grid over all of it is large).
                let keep = max_reach + opts.padding + CLOUD_SLACK;
                let near: Vec<nalgebra::Point3<f64>> = c
                    .iter()
                    .filter(|p| (p.coords - x0).norm_squared() <= keep * keep)
                    .copied()
                    .collect();
                (!near.is_empty()).then(|| PointGrid::new(&near, opts.cloud_cell))
            }),
            moving_pairs,
            far_box,
            padding: opts.padding,
            static_contacts,
        })
    }

    /// Contacts of the links the group does not move, against the world and against each
    /// other (pairs the collision matrix keeps): fixed for this scene, whatever the group's
    /// configuration. MoveIt counts them as a state in collision; a planner reports them as
    /// such rather than as the moving arm's.
    pub fn static_contacts(&self) -> &[Contact] {
        &self.static_contacts
    }

    /// The chain of the group (its FK defines the joint order of configurations).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// Inflation of the robot spheres.
    pub fn padding(&self) -> f64 {
        self.padding
    }

    /// A copy with another padding.
    pub fn with_padding(&self, padding: f64) -> GroupChecker {
        let mut c = self.clone();
        c.padding = padding;
        c
    }

    /// Human-readable name of a body.
    pub fn body_name(&self, b: Body) -> String {
        match b {
            Body::Link(l) => self.link_names[l.0 as usize].clone(),
            Body::Obstacle(i) => self.obstacle_ids[i].clone(),
            Body::Cloud => "point cloud".into(),
            Body::Attached(i) => self.attached_ids[i].clone(),
        }
    }

    /// `x_world_body` for each moving body (by index) at `q`.
    fn body_poses(&self, q: &[f64], out: &mut [(Matrix3<f64>, Vector3<f64>)]) {
        self.mat_chain.frames(q, |k, rk, tk| {
            for &i in &self.joint_bodies[k] {
                out[i] = (*rk, *tk);
            }
        });
    }

    /// True when configuration `q` (chain order) collides with nothing.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::{Isometry3, Vector3};
    /// use pickplace::collision::{CheckerOptions, GroupChecker, Obstacle, RobotSpheres};
    /// use pickplace::kinematics::Robot;
    /// let pr2 = Robot::pr2();
    /// let state = pr2.state_from_map([("torso_lift_joint", 0.2)]).unwrap();
    /// let g = pr2.group("right_arm").unwrap();
    /// let table = Obstacle::cuboid("table", Vector3::new(0.9, 1.4, 0.04), Isometry3::translation(0.95, 0.0, 0.70));
    /// let checker = GroupChecker::new(&pr2, &RobotSpheres::pr2(&pr2).unwrap(), &g.joints,
    ///     pr2.link_id("torso_lift_link").unwrap(), pr2.link_id("r_gripper_tool_frame").unwrap(),
    ///     &state, &[table], None, &[], &CheckerOptions::default()).unwrap();
    /// assert!(checker.is_free(&[-2.0, 1.1, -1.6, -1.9, 0.0, -0.5, 0.0]));   // arm at the side
    /// assert!(!checker.is_free(&[0.0, 0.4, 0.0, -0.15, 0.0, -0.1, 0.0]));   // arm through the table
    /// ```
    pub fn is_free(&self, q: &[f64]) -> bool {
        self.run(q, None, None)
    }

    /// Like [`is_free`](Self::is_free) with each moving body inflated by its own padding
    /// (indexed as [`body_levers`](Self::body_levers) orders the bodies) instead of the
    /// checker's: the motion validator pads each body by how far it moves per step.
    pub(crate) fn is_free_padded(&self, q: &[f64], pads: &[f64], pair_pads: &[f64]) -> bool {
        debug_assert!(pads.iter().all(|&p| p <= self.padding + CLOUD_SLACK));
        debug_assert_eq!(pads.len(), self.moving.len());
        debug_assert_eq!(pair_pads.len(), self.moving_pairs.len());
        self.run(q, Some((pads, pair_pads)), None)
    }

    /// World poses of the moving bodies at `q` and their sphere centres and extreme points
    /// in their own frames (for testing the motion validator's bounds).
    #[cfg(test)]
    pub(crate) fn body_points(
        &self,
        q: &[f64],
    ) -> Vec<((Matrix3<f64>, Vector3<f64>), Vec<Vector3<f64>>)> {
        let mut poses = vec![(Matrix3::zeros(), Vector3::zeros()); self.moving.len()];
        self.body_poses(q, &mut poses);
        self.moving
            .iter()
            .zip(poses)
            .map(|(m, p)| {
                let pts = m
                    .spheres
                    .centres
                    .iter()
                    .zip(&m.spheres.radii)
                    .flat_map(|(c, r)| {
                        [
                            Vector3::zeros(),
                            Vector3::x(),
                            -Vector3::x(),
                            Vector3::y(),
                            -Vector3::y(),
                            Vector3::z(),
                            -Vector3::z(),
                        ]
                        .map(|d| c + d * *r)
                    })
                    .collect();
                (p, pts)
            })
            .collect()
    }

    /// The moving body pairs checked against each other, as (body, body, joint carrying the
    /// first, joint carrying the second), in the order `is_free_padded` takes their pads.
    pub(crate) fn moving_pairs(&self) -> Vec<(usize, usize, usize, usize)> {
        self.moving_pairs
            .iter()
            .map(|&(i, j)| (i, j, self.moving[i].joint, self.moving[j].joint))
            .collect()
    }

    /// Every colliding pair at `q` (empty when free).
    pub fn contacts(&self, q: &[f64]) -> Vec<Contact> {
        let mut out = Vec::new();
        self.run(q, None, Some(&mut out));
        out
    }

    /// Checks many configurations (rows of `qs`, each of length dof) into `free`.
    pub fn check_batch(&self, qs: &[f64], free: &mut [bool]) {
        let n = self.chain.dof();
        for (i, f) in free.iter_mut().enumerate() {
            *f = self.is_free(&qs[i * n..(i + 1) * n]);
        }
    }

    fn run(
        &self,
        q: &[f64],
        pads: Option<(&[f64], &[f64])>,
        out: Option<&mut Vec<Contact>>,
    ) -> bool {
        SCRATCH.with_borrow_mut(|sc| {
            #[cfg(target_arch = "x86_64")]
            if crate::cpu::wide_vectors() {
                // SAFETY: the processor has every feature `run_in_wide` is compiled for.
                return unsafe { self.run_in_wide(q, pads, out, sc) };
            }
            self.run_in::<false>(q, pads, out, sc)
        })
    }

    /// [`run_in`](Self::run_in) compiled for AVX2 (and the bit-manipulation and fused
    /// multiply-add instructions that come with it): the same operations, so the same
    /// answers bit for bit (Rust never fuses a product and a sum on its own), on four
    /// doubles a register instead of two. Called where the processor has them.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    fn run_in_wide(
        &self,
        q: &[f64],
        pads: Option<(&[f64], &[f64])>,
        out: Option<&mut Vec<Contact>>,
        sc: &mut Scratch,
    ) -> bool {
        self.run_in::<true>(q, pads, out, sc)
    }

    /// The check (`WIDE`: as compiled into [`run_in_wide`](Self::run_in_wide), whose
    /// callees it picks in their AVX2 builds).
    #[inline(always)]
    fn run_in<const WIDE: bool>(
        &self,
        q: &[f64],
        pads: Option<(&[f64], &[f64])>,
        mut out: Option<&mut Vec<Contact>>,
        sc: &mut Scratch,
    ) -> bool {
        let nb = self.moving.len();
        let Scratch {
            poses,
            centres,
            pair_centres,
            prims: wp,
            bounds: wbounds,
            obbs,
            bounds_at,
        } = sc;
        if obbs.len() < nb {
            obbs.resize(nb, Vec::new());
        }
        // Which bodies' boxes are posed, one bit per moving body.
        const _: () = assert!(MAX_BODIES <= u32::BITS as usize);
        let mut obbs_posed: u32 = 0;
        // (The chain's frames write every entry: no clearing.)
        let dof = self.chain.dof();
        if poses.len() != dof {
            poses.resize(dof, (Matrix3::zeros(), Vector3::zeros()));
        }
        // Each body's bound centre in the world, once, with the poses: the pairs and the
        // body loop share it. (A buffer kept between checks: clearing a fixed array of them
        // cost a call.)
        if bounds_at.len() < nb {
            bounds_at.resize(nb, Vector3::zeros());
        }
        let bound_at = &mut bounds_at[..nb];
        {
            let poses = &mut poses[..dof];
            self.mat_chain.frames(q, |k, rk, tk| {
                poses[k] = (*rk, *tk);
                for &i in &self.joint_bodies[k] {
                    bound_at[i] = rk * self.moving[i].spheres.bound_centre + tk;
                }
            });
        }
        let poses = &poses[..];
        let iso = |i: usize| to_isometry(&poses[self.moving[i].joint]);
        let ident = Isometry3::identity();
        let bound_at = &*bound_at;
        let pad_of = |i: usize| pads.map_or(self.padding, |(p, _)| p[i]);
        // The pairs ruled out by `near_hull` hold within the joints' limits.
        let in_far_box = self
            .far_box
            .iter()
            .zip(q)
            .all(|(h, x)| *x >= h.0 && *x <= h.1);
        let mut free = true;
        macro_rules! hit {
            ($a:expr, $b:expr) => {{
                free = false;
                match out.as_deref_mut() {
                    Some(v) => v.push(Contact { a: $a, b: $b }),
                    None => return false,
                }
            }};
        }
        // Moving against moving first: self-collisions are the most common, and these
        // pairs are few.
        for (pi, &(i, j)) in self.moving_pairs.iter().enumerate() {
            let (a, b) = (&self.moving[i], &self.moving[j]);
            let (ra, ta) = &poses[a.joint];
            let (rb, tb) = &poses[b.joint];
            let (ca, cb) = (bound_at[i], bound_at[j]);
            let pp = match pads {
                Some((_, pair)) => pair[pi],
                None => 2.0 * self.padding,
            };
            let rr = a.spheres.bound_radius + b.spheres.bound_radius + pp;
            if (ca - cb).norm_squared() > rr * rr {
                continue;
            }
            if a.exact_prims && b.exact_prims {
                // Sphere against sphere first: the spheres hold the pieces, so pairs whose
                // spheres all miss are clear without a box test.
                if a.spheres.len() <= MAX_SPHERES
                    && b.spheres.len() <= MAX_SPHERES
                    && !a.spheres.centres.is_empty()
                    && !b.spheres.centres.is_empty()
                {
                    pair_centres.clear();
                    pair_centres.extend(a.spheres.centres.iter().map(|c| ra * c + ta));
                    let meet = b
                        .spheres
                        .centres
                        .iter()
                        .zip(&b.spheres.radii)
                        .any(|(c, r)| {
                            let c = rb * c + tb;
                            let rba = r + pp + a.spheres.bound_radius;
                            (c - ca).norm_squared() <= rba * rba
                                && pair_centres.iter().zip(&a.spheres.radii).any(|(c2, r2)| {
                                    let s = r + r2 + pp;
                                    (c - c2).norm_squared() <= s * s
                                })
                        });
                    if !meet {
                        continue;
                    }
                }
                for (k, mk) in [(i, a), (j, b)] {
                    if obbs_posed & (1 << k) == 0 {
                        let (r, t) = &poses[mk.joint];
                        pose_obbs(&mut obbs[k], &mk.prims_mat, r, t);
                        obbs_posed |= 1 << k;
                    }
                }
                if obbs_within_as::<WIDE, _>(&obbs[i], &obbs[j], u64::MAX, pp, |ia, ib| {
                    shapes_within(&a.shapes[ia..=ia], &iso(i), &b.shapes[ib..=ib], &iso(j), pp)
                }) {
                    hit!(a.body, b.body);
                }
                continue;
            }
            // a's spheres against b's primitives (or b's spheres when it has none).
            pose_prims(wp, &b.prims_mat, rb, tb);
            let bprims = &wp[..];
            let collides = a
                .spheres
                .centres
                .iter()
                .zip(&a.spheres.radii)
                .any(|(c, r)| {
                    let c = ra * c + ta;
                    let r = r + pp;
                    let rbb = r + b.spheres.bound_radius;
                    if (c - cb).norm_squared() > rbb * rbb {
                        return false;
                    }
                    if !bprims.is_empty() {
                        bprims.iter().any(|(kind, ri, o, kr)| {
                            (c - o).norm_squared() <= (r + kr).powi(2)
                                && kernel_hits(*kind, ri, o, &c, r)
                        })
                    } else {
                        b.spheres
                            .centres
                            .iter()
                            .zip(&b.spheres.radii)
                            .any(|(bc2, br2)| {
                                let s = r + br2;
                                (c - (rb * bc2 + tb)).norm_squared() <= s * s
                            })
                    }
                });
            if collides
                && prims_collide(
                    &a.prims,
                    &iso(i),
                    &a.shapes,
                    &b.prims,
                    &iso(j),
                    &b.shapes,
                    pp,
                )
            {
                hit!(a.body, b.body);
            }
        }
        for (i, m) in self.moving.iter().enumerate() {
            let (r, t) = &poses[m.joint];
            let pad = pad_of(i);
            let bc = bound_at[i];
            let br = m.spheres.bound_radius + pad;
            let n = m.spheres.len().min(MAX_SPHERES);
            let mut posed = false;
            let mut bounds_posed = false;
            // Obstacles (none when the body's bound misses the box around them all).
            let (lo, hi) = &self.obstacles_box;
            let near_obstacles = (0..3).all(|k| bc[k] + br >= lo[k] && bc[k] - br <= hi[k]);
            for (oi, o) in
                self.obstacles
                    .iter()
                    .enumerate()
                    .take(if near_obstacles { usize::MAX } else { 0 })
            {
                if m.allowed_obstacles[oi] || !o.sphere_hits(&bc, br) {
                    continue;
                }
                if !m.prim_bounds.is_empty()
                    && !m
                        .prim_bounds
                        .iter()
                        .any(|(c, pr)| o.sphere_hits(&(r * c + t), pr + pad))
                {
                    continue;
                }
                if !posed {
                    centres.clear();
                    centres.extend(m.spheres.centres[..n].iter().map(|c| r * c + t));
                    posed = true;
                }
                if !(0..n).any(|k| o.sphere_hits(&centres[k], m.spheres.radii[k] + pad)) {
                    continue;
                }
                let exact = &self.obstacle_exact[oi];
                let hits = if m.exact_prims && !self.obstacle_obbs[oi].is_empty() {
                    if obbs_posed & (1 << i) == 0 {
                        pose_obbs(&mut obbs[i], &m.prims_mat, r, t);
                        obbs_posed |= 1 << i;
                    }
                    obbs_within_as::<WIDE, _>(
                        &obbs[i],
                        &self.obstacle_obbs[oi],
                        u64::MAX,
                        pad,
                        |ia, ib| {
                            shapes_within(&m.shapes[ia..=ia], &iso(i), &exact[ib..=ib], &ident, pad)
                        },
                    )
                } else {
                    shapes_within(&m.shapes, &iso(i), exact, &ident, pad)
                };
                if hits {
                    hit!(m.body, Body::Obstacle(oi));
                }
            }
            // Point cloud.
            if let Some(cloud) = &self.cloud
                && m.checks_cloud
                && cloud.any_within(&bc, br)
            {
                if !posed {
                    centres.clear();
                    centres.extend(m.spheres.centres[..n].iter().map(|c| r * c + t));
                    posed = true;
                }
                // Exact point-versus-primitive kernels for the body's primitives (parry for
                // bodies without them).
                pose_prims(wp, &m.prims_mat, r, t);
                // (A convex piece's kernel is its bounding box: parry's test on the piece
                // decides.)
                let on_shape = |k: usize, p: &Vector3<f64>| {
                    let (o, sh) = &m.shapes[k];
                    let limit = pad + CONTACT_TOLERANCE;
                    if let Some(g) = support_of(sh, &(iso(i) * o)) {
                        return gjk_within(&g, &Support::Ball(0.0, *p), limit);
                    }
                    let pt = parry3d::math::Vector::new(p.x as f32, p.y as f32, p.z as f32);
                    let pose = pose_to_parry(&(iso(i) * o));
                    (sh.distance_to_point(&pose, pt, true) as f64) <= pad + CONTACT_TOLERANCE
                };
                let exact = |p: &Vector3<f64>| {
                    if !wp.is_empty() {
                        return wp.iter().enumerate().any(|(k, (kind, ri, o, _))| {
                            kernel_hits(*kind, ri, o, p, pad)
                                && (!matches!(kind, Kernel::Hull(_)) || on_shape(k, p))
                        });
                    }
                    (0..m.shapes.len()).any(|k| on_shape(k, p))
                };
                if (0..n)
                    .any(|k| cloud.any_within_where(&centres[k], m.spheres.radii[k] + pad, exact))
                {
                    hit!(m.body, Body::Cloud);
                }
            }
            // The rest of the robot.
            // (Clusters whose bound misses the body's are skipped whole.)
            let groups = if in_far_box && pad <= m.far_pad {
                &m.close_groups
            } else {
                &m.static_groups
            };
            for &(si, ref hull) in groups
                .iter()
                .filter(|(gc, gr, _)| (bc - gc).norm_squared() <= (br + gr) * (br + gr))
                .flat_map(|(_, _, members)| members)
            {
                if !hull.iter().zip(q).all(|(h, x)| *x >= h.0 && *x <= h.1) {
                    continue;
                }
                let s = &self.statics[si];
                let rr = br + s.bound_radius;
                if (bc - s.bound_centre).norm_squared() > rr * rr {
                    continue;
                }
                if m.exact_prims && !s.obbs.is_empty() {
                    // The static primitives whose box, grown by the body's bound radius
                    // (padded), holds the bound's centre: a static body's bound (the base's
                    // is large) is met far more often than its boxes.
                    let mut near = 0u64;
                    for (k, (_, ob, _)) in s.obbs.iter().enumerate().take(64) {
                        let d = ob.r.tr_mul(&(bc - ob.c));
                        let inside = (d.x.abs() <= ob.h.x + br)
                            & (d.y.abs() <= ob.h.y + br)
                            & (d.z.abs() <= ob.h.z + br);
                        near |= (inside as u64) << k;
                    }
                    if near == 0 && s.obbs.len() <= 64 {
                        continue;
                    }
                    if obbs_posed & (1 << i) == 0 {
                        pose_obbs(&mut obbs[i], &m.prims_mat, r, t);
                        obbs_posed |= 1 << i;
                    }
                    if obbs_within_as::<WIDE, _>(&obbs[i], &s.obbs, near, pad, |ia, ib| {
                        shapes_within(&m.shapes[ia..=ia], &iso(i), &s.shapes[ib..=ib], &ident, pad)
                    }) {
                        hit!(m.body, s.body);
                    }
                    continue;
                }
                // The static body's primitives near the moving body's bound (a large body
                // such as the base is near by its bound far more often than by its parts),
                // then near one of the moving body's primitive bounds.
                let np = s.prims.len().min(64);
                let mut near: u64 = 0;
                for (k, (_, _, o, kr)) in s.prims[..np].iter().enumerate() {
                    let rr = br + kr;
                    if (bc - o).norm_squared() <= rr * rr {
                        near |= 1 << k;
                    }
                }
                if np < s.prims.len() {
                    near = u64::MAX;
                }
                if near == 0 {
                    continue;
                }
                if !m.prim_bounds.is_empty() {
                    if !bounds_posed {
                        wbounds.clear();
                        wbounds.extend(m.prim_bounds.iter().map(|(c, pr)| (r * c + t, pr + pad)));
                        bounds_posed = true;
                    }
                    let mut close: u64 = 0;
                    for (k, (kind, ri, o, kr)) in s.prims.iter().enumerate().take(64) {
                        if near & (1 << k) != 0
                            && wbounds.iter().any(|(wc, rad)| {
                                (wc - o).norm_squared() <= (rad + kr).powi(2)
                                    && kernel_hits(*kind, ri, o, wc, *rad)
                            })
                        {
                            close |= 1 << k;
                        }
                    }
                    if np == s.prims.len() {
                        near = close;
                    } else if close == 0 {
                        near = 0;
                    }
                    if near == 0 {
                        continue;
                    }
                }
                if !posed {
                    centres.clear();
                    centres.extend(m.spheres.centres[..n].iter().map(|c| r * c + t));
                    posed = true;
                }
                let collides = (0..n).any(|k| {
                    let c = centres[k];
                    let ra = m.spheres.radii[k] + pad;
                    let rb = ra + s.bound_radius;
                    (c - s.bound_centre).norm_squared() <= rb * rb
                        && s.prims.iter().enumerate().any(|(p, (kind, ri, o, kr))| {
                            (p >= 64 || near & (1 << p) != 0)
                                && (c - o).norm_squared() <= (ra + kr).powi(2)
                                && kernel_hits(*kind, ri, o, &c, ra)
                        })
                });
                if collides
                    && prims_collide(
                        &m.prims,
                        &iso(i),
                        &m.shapes,
                        &s.prim_poses,
                        &ident,
                        &s.shapes,
                        pad,
                    )
                {
                    hit!(m.body, s.body);
                }
            }
        }
        free
    }

    /// For each point (world frame), whether it lies within `margin` of the robot at `q`
    /// (moving links by their spheres, the rest by its primitives): the self filter for
    /// point clouds that see the robot.
    pub fn points_on_robot(
        &self,
        q: &[f64],
        points: &[nalgebra::Point3<f64>],
        margin: f64,
    ) -> Vec<bool> {
        let nb = self.moving.len();
        let mut poses = [(Matrix3::zeros(), Vector3::zeros()); MAX_BODIES];
        self.body_poses(q, &mut poses[..nb]);
        let posed: Vec<(Vector3<f64>, f64)> = self
            .moving
            .iter()
            .enumerate()
            .flat_map(|(i, m)| {
                let (r, t) = poses[i];
                m.spheres
                    .centres
                    .iter()
                    .zip(&m.spheres.radii)
                    .map(move |(c, rad)| (r * c + t, rad + margin))
                    .collect::<Vec<_>>()
            })
            .collect();
        points
            .iter()
            .map(|p| {
                let c = p.coords;
                posed.iter().any(|(sc, r)| (c - sc).norm_squared() <= r * r)
                    || self.statics.iter().any(|s| {
                        (c - s.bound_centre).norm() <= s.bound_radius + margin
                            && s.prims
                                .iter()
                                .any(|(k, ri, o, _)| kernel_hits(*k, ri, o, &c, margin))
                    })
            })
            .collect()
    }

    /// Per active joint, the largest distance from its axis of any geometry it carries at
    /// `q` (bodies by their bounding spheres; prismatic joints: 1): how far those points
    /// move per radian of that joint at this configuration.
    pub fn lever_arms(&self, q: &[f64], out: &mut [f64]) {
        let n = self.world_chain.dof();
        let mut frames = [Isometry3::identity(); MAX_DOF];
        self.world_chain.joint_frames(q, &mut frames[..n]);
        let mut centres = [Vector3::zeros(); MAX_BODIES];
        for (k, m) in self.moving.iter().enumerate() {
            centres[k] = (frames[m.joint] * nalgebra::Point3::from(m.spheres.bound_centre)).coords;
        }
        for i in 0..n {
            if self.world_chain.prismatic()[i] {
                out[i] = 1.0;
                continue;
            }
            let o = frames[i].translation.vector;
            let u = frames[i].rotation * self.world_chain.axes()[i].into_inner();
            let mut best: f64 = 0.0;
            for (k, m) in self.moving.iter().enumerate() {
                if m.joint < i {
                    continue;
                }
                let d = centres[k] - o;
                let radial = (d - u * d.dot(&u)).norm();
                best = best.max(radial + m.spheres.bound_radius);
            }
            out[i] = best;
        }
    }

    /// Per moving body, per active joint: the largest distance any of the body's points
    /// can move per unit change of that joint (revolute: the chain of rigid offsets from
    /// the joint's origin to the body plus the body's bounding radius, whatever the later
    /// joints do; prismatic: 1; 0 for joints that do not carry the body).
    pub(crate) fn body_levers(&self) -> Vec<Vec<f64>> {
        levers_of(&self.chain, &self.moving)
    }

    /// Largest distance any robot sphere centre can move per unit change of each joint,
    /// plus the sphere's radius: `sum_i bound[i] * |dq_i|` bounds every robot point's
    /// displacement between two configurations (revolute joints: distance to the axis;
    /// prismatic: 1).
    pub fn displacement_bounds(&self) -> Vec<f64> {
        // A point carried by joint i is no farther from its origin than the chain of rigid
        // offsets from joint i to the point's body (whatever the later joints do), plus the
        // body's bounding radius: that bounds its distance from the axis too.
        let levers = self.body_levers();
        (0..self.chain.dof())
            .map(|i| {
                if self.chain.prismatic()[i] {
                    1.0
                } else {
                    levers.iter().map(|l| l[i]).fold(0.0, f64::max)
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::RobotSpheres;
    use crate::kinematics::ik::random_config;
    use crate::plan::scenarios::{right_arm_checker, tabletop_problem};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// The checker's AVX2 build answers as the baseline build does, contacts and all, on
    /// tabletop problems (on a processor without AVX2 only the baseline build ever runs,
    /// and there is nothing to compare).
    #[test]
    fn the_wide_build_answers_as_the_baseline_build() {
        #[cfg(target_arch = "x86_64")]
        {
            if !crate::cpu::wide_vectors() {
                eprintln!("no AVX2 here: the checker runs its baseline build only");
                return;
            }
            let robot = Robot::pr2();
            let spheres = RobotSpheres::pr2(&robot).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let (mut free, mut total) = (0, 0);
            for k in 0..6 {
                let p = tabletop_problem(&robot, &spheres, k);
                let c = right_arm_checker(&robot, &spheres, &p.state, &p.obstacles);
                for _ in 0..1500 {
                    let q = random_config(c.chain(), &mut rng);
                    let (mut a, mut b) = (Vec::new(), Vec::new());
                    let (fa, fb) = SCRATCH.with_borrow_mut(|sc| {
                        let fa = c.run_in::<false>(&q, None, Some(&mut a), sc);
                        // SAFETY: `cpu::wide_vectors()` said the processor has the features.
                        let fb = unsafe { c.run_in_wide(&q, None, Some(&mut b), sc) };
                        (fa, fb)
                    });
                    assert_eq!((fa, &a), (fb, &b), "{q:?}");
                    let (fa, fb) = SCRATCH.with_borrow_mut(|sc| {
                        let fa = c.run_in::<false>(&q, None, None, sc);
                        // SAFETY: as above.
                        let fb = unsafe { c.run_in_wide(&q, None, None, sc) };
                        (fa, fb)
                    });
                    assert_eq!(fa, fb, "{q:?}");
                    free += usize::from(fa);
                    total += 1;
                }
            }
            // Both answers occur often.
            assert!(
                free > total / 5 && free < total * 4 / 5,
                "{free} of {total}"
            );
        }
    }

    /// The static pairs `near_hull` rules out change no answer: every configuration within
    /// the limits, at the checker's padding and at the largest padding the proofs cover,
    /// gives the same contacts as the checker that tests every pair. (Proofs that ignored
    /// how far a cell lets the body move rule out the shoulder's pairs with the tilting
    /// laser's mount, which the arm meets in about 2% of these configurations.)
    #[test]
    fn ruled_out_static_pairs_change_no_contact() {
        let robot = Robot::pr2();
        let spheres = RobotSpheres::pr2(&robot).unwrap();
        let p = tabletop_problem(&robot, &spheres, 3);
        let c = right_arm_checker(&robot, &spheres, &p.state, &p.obstacles);
        let ruled_out: usize = c
            .moving
            .iter()
            .map(|m| {
                let all: usize = m.static_groups.iter().map(|g| g.2.len()).sum();
                let close: usize = m.close_groups.iter().map(|g| g.2.len()).sum();
                all - close
            })
            .sum();
        let narrowed = c
            .moving
            .iter()
            .flat_map(|m| &m.close_groups)
            .flat_map(|g| &g.2)
            .filter(|(_, h)| h.iter().any(|r| r.0.is_finite() || r.1.is_finite()))
            .count();
        let mut every = c.clone();
        for m in every.moving.iter_mut() {
            m.far_pad = f64::NEG_INFINITY;
        }
        let far_pad = c.moving[0].far_pad;
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let mut contacts = 0;
        for pad in [c.padding(), far_pad] {
            let (a, b) = (c.with_padding(pad), every.with_padding(pad));
            for _ in 0..6000 {
                let q = random_config(c.chain(), &mut rng);
                let (x, y) = (a.contacts(&q), b.contacts(&q));
                assert_eq!(x, y, "padding {pad} at {q:?}");
                contacts += x.len();
            }
        }
        assert!(contacts > 1000);
        assert!(ruled_out >= 10, "{ruled_out} static pairs ruled out");
        assert!(
            narrowed >= 1,
            "no static pair narrowed to part of the joint space"
        );
    }
}
