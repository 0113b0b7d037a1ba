//! Forward kinematics: serial chains with precomputed fixed transforms, the whole tree
//! into a caller-owned workspace, and the geometric Jacobian.

use nalgebra::{Isometry3, Matrix6xX, Translation3, Unit, UnitQuaternion, Vector3};

use super::error::KinematicsError;
use super::model::{JointId, JointType, LinkId, Robot};

/// Link poses of a whole state, in the root frame. Reused between calls.
#[derive(Debug, Clone)]
pub struct FkWorkspace {
    /// `x_root_link` for every link, indexed by [`LinkId`].
    pub poses: Vec<Isometry3<f64>>,
}

impl FkWorkspace {
    /// A workspace sized for `robot`.
    pub fn new(robot: &Robot) -> Self {
        FkWorkspace {
            poses: vec![Isometry3::identity(); robot.links().len()],
        }
    }
    /// The pose of a link in the root frame after [`Robot::forward`].
    pub fn pose(&self, link: LinkId) -> &Isometry3<f64> {
        &self.poses[link.0 as usize]
    }
}

// Fdlibm's kernels `__kernel_sin` / `__kernel_cos`, without the tail term.
// (Fdlibm's constants, digit for digit.)
#[allow(clippy::excessive_precision)]
const PIO2_1: f64 = 1.570_796_326_734_125_614_17; // the first 33 bits of pi/2
#[allow(clippy::excessive_precision)]
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11; // pi/2 - PIO2_1
#[allow(clippy::excessive_precision)]
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-1,
    8.333_333_333_322_489_461_24e-3,
    -1.984_126_982_985_794_931_34e-4,
    2.755_731_370_707_006_767_89e-6,
    -2.505_076_025_340_686_341_95e-8,
    1.589_690_995_211_550_102_21e-10,
];
#[allow(clippy::excessive_precision)]
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-2,
    -1.388_888_888_887_410_957_49e-3,
    2.480_158_728_947_672_941_78e-5,
    -2.755_731_435_139_066_330_35e-7,
    2.087_572_321_298_174_827_90e-9,
    -1.135_964_755_778_819_482_65e-11,
];

/// Whether [`sin_cos`] hands `x` to the library.
#[inline]
fn beyond_kernel(x: f64) -> bool {
    x.is_nan() || x.abs() > 1e5
}

/// The quadrant of `x`: `x * 2/pi` rounded half away from zero (by truncation:
/// `f64::round` is a library call).
#[inline]
fn quadrant(x: f64) -> i64 {
    (x * std::f64::consts::FRAC_2_PI + 0.5f64.copysign(x)) as i64
}

/// `(sin, cos)` from the kernels' values on the remainder, by the quadrant: `(sr, cr)`,
/// `(cr, -sr)`, `(-sr, -cr)`, `(-cr, sr)`. Without branches: the quadrant of a joint's
/// angle is as good as random, and a mispredicted branch on it cost more than the kernels.
#[inline(always)]
fn by_quadrant(q: i64, sr: f64, cr: f64) -> (f64, f64) {
    let (sr, cr) = (sr.to_bits(), cr.to_bits());
    let swap = ((q & 1) as u64).wrapping_neg();
    let (s, c) = ((sr & !swap) | (cr & swap), (cr & !swap) | (sr & swap));
    let neg_s = ((q as u64 >> 1) & 1) << 63;
    let neg_c = (((q as u64).wrapping_add(1) >> 1) & 1) << 63;
    (f64::from_bits(s ^ neg_s), f64::from_bits(c ^ neg_c))
}

/// `(sin x, cos x)` within an ulp or two of the library's, without its call: the
/// quadrant by `x * 2/pi` rounded, the remainder by a two-part `pi/2` (exact products for
/// quadrants below 2^20), then the fdlibm kernel polynomials on `[-pi/4, pi/4]`. Values
/// beyond 10^5 and non-finite ones go to `f64::sin_cos`.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if beyond_kernel(x) {
        return x.sin_cos();
    }
    let q = quadrant(x);
    let k = q as f64;
    let r = (x - k * PIO2_1) - k * PIO2_1T;
    let z = r * r;
    let ps = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5]))));
    let pc = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))));
    let sr = r + r * z * ps;
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let cr = w + (((1.0 - w) - hz) + z * z * pc);
    by_quadrant(q, sr, cr)
}

/// The kernels of [`sin_cos`] on eight values `x` with quadrants `k`, two to a register
/// and the four registers' steps interleaved.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn kernels_sse2(x: &[f64; 8], k: &[f64; 8]) -> ([f64; 8], [f64; 8]) {
    use std::arch::x86_64::*;
    // SAFETY (of every intrinsic below): SSE2 is part of every x86-64 target.
    unsafe {
        let load = |v: &[f64; 8], i: usize| _mm_set_pd(v[2 * i + 1], v[2 * i]);
        let x: [__m128d; 4] = std::array::from_fn(|i| load(x, i));
        let k: [__m128d; 4] = std::array::from_fn(|i| load(k, i));
        let r: [__m128d; 4] = std::array::from_fn(|i| {
            _mm_sub_pd(
                _mm_sub_pd(x[i], _mm_mul_pd(k[i], _mm_set1_pd(PIO2_1))),
                _mm_mul_pd(k[i], _mm_set1_pd(PIO2_1T)),
            )
        });
        let z = r.map(|r| _mm_mul_pd(r, r));
        let (mut ps, mut pc) = ([_mm_set1_pd(S[5]); 4], [_mm_set1_pd(C[5]); 4]);
        for j in (0..5).rev() {
            for i in 0..4 {
                ps[i] = _mm_add_pd(_mm_set1_pd(S[j]), _mm_mul_pd(z[i], ps[i]));
                pc[i] = _mm_add_pd(_mm_set1_pd(C[j]), _mm_mul_pd(z[i], pc[i]));
            }
        }
        let one = _mm_set1_pd(1.0);
        let (mut sin, mut cos) = ([0.0; 8], [0.0; 8]);
        for i in 0..4 {
            let sr = _mm_add_pd(r[i], _mm_mul_pd(_mm_mul_pd(r[i], z[i]), ps[i]));
            let hz = _mm_mul_pd(_mm_set1_pd(0.5), z[i]);
            let w = _mm_sub_pd(one, hz);
            let cr = _mm_add_pd(
                w,
                _mm_add_pd(
                    _mm_sub_pd(_mm_sub_pd(one, w), hz),
                    _mm_mul_pd(_mm_mul_pd(z[i], z[i]), pc[i]),
                ),
            );
            _mm_storeu_pd(sin[2 * i..].as_mut_ptr(), sr);
            _mm_storeu_pd(cos[2 * i..].as_mut_ptr(), cr);
        }
        (sin, cos)
    }
}

/// [`sin_cos`] of eight values at once, bit for bit the same values: on x86-64 the
/// kernels' steps run on two values per SSE2 register, four registers side by side, so a
/// chain's joints, whose products wait on these, get them sooner.
#[inline(always)]
pub(crate) fn sin_cos8(x: &[f64; 8]) -> ([f64; 8], [f64; 8]) {
    #[cfg(target_arch = "x86_64")]
    if !x.iter().any(|&v| beyond_kernel(v)) {
        let q = x.map(quadrant);
        let (mut sin, mut cos) = kernels_sse2(x, &q.map(|q| q as f64));
        for i in 0..8 {
            (sin[i], cos[i]) = by_quadrant(q[i], sin[i], cos[i]);
        }
        return (sin, cos);
    }
    let (mut sin, mut cos) = ([0.0; 8], [0.0; 8]);
    for i in 0..8 {
        (sin[i], cos[i]) = sin_cos(x[i]);
    }
    (sin, cos)
}

impl Robot {
    /// Poses of all links for a full state, written into `ws` (no allocation).
    ///
    /// # Examples
    /// ```
    /// use pickplace::kinematics::{FkWorkspace, Robot};
    /// let pr2 = Robot::pr2();
    /// let mut ws = FkWorkspace::new(&pr2);
    /// pr2.forward(&pr2.default_state(), &mut ws);
    /// let cam = ws.pose(pr2.link_id("wide_stereo_optical_frame").unwrap());
    /// assert!(cam.translation.z > 1.0);
    /// ```
    pub fn forward(&self, state: &[f64], ws: &mut FkWorkspace) {
        debug_assert_eq!(state.len(), self.num_variables());
        ws.poses[self.root.0 as usize] = Isometry3::identity();
        for &jid in &self.joint_order {
            let j = &self.joints[jid.0 as usize];
            let q = self.joint_value(state, jid);
            let parent = ws.poses[j.parent.0 as usize];
            ws.poses[j.child.0 as usize] = if j.is_movable() {
                parent * j.origin * j.motion(q)
            } else {
                parent * j.origin
            };
        }
    }

    /// The pose of `link` relative to `base` for a full state (allocates a workspace; use
    /// [`Robot::forward`] or a [`Chain`] in loops).
    pub fn frame_pose(&self, state: &[f64], base: LinkId, link: LinkId) -> Isometry3<f64> {
        let mut ws = FkWorkspace::new(self);
        self.forward(state, &mut ws);
        ws.pose(base).inverse() * ws.pose(link)
    }
}

/// A serial chain from `base` to `tip` with its active joints; every other joint on the
/// path is folded into constant transforms.
///
/// `fk(q) = F_0 * M_0(q_0) * F_1 * ... * M_{n-1}(q_{n-1}) * F_n`.
#[derive(Debug, Clone)]
pub struct Chain {
    base: LinkId,
    tip: LinkId,
    joints: Vec<JointId>,
    variables: Vec<usize>,
    fixed: Vec<Isometry3<f64>>,
    axes: Vec<Unit<Vector3<f64>>>,
    prismatic: Vec<bool>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    continuous: Vec<bool>,
    velocity: Vec<f64>,
}

impl Chain {
    /// The chain from `base` to `tip` with every movable joint on the path active
    /// (mimic joints follow their masters' value 0 plus offset).
    ///
    /// # Examples
    /// ```
    /// use pickplace::kinematics::{Chain, Robot};
    /// let pr2 = Robot::pr2();
    /// let base = pr2.link_id("torso_lift_link").unwrap();
    /// let tip = pr2.link_id("r_gripper_tool_frame").unwrap();
    /// let chain = Chain::new(&pr2, base, tip).unwrap();
    /// assert_eq!(chain.dof(), 7);
    /// ```
    pub fn new(robot: &Robot, base: LinkId, tip: LinkId) -> Result<Chain, KinematicsError> {
        let state = robot.default_state();
        Self::with_state(robot, base, tip, None, &state)
    }

    /// The chain from `base` to `tip` where only `active` joints move (all movable
    /// independent joints on the path when `None`); the others take their values from
    /// the full `state`.
    pub fn with_state(
        robot: &Robot,
        base: LinkId,
        tip: LinkId,
        active: Option<&[JointId]>,
        state: &[f64],
    ) -> Result<Chain, KinematicsError> {
        if state.len() != robot.num_variables() {
            return Err(KinematicsError::WrongLength {
                expected: robot.num_variables(),
                got: state.len(),
            });
        }
        let path = robot.path(base, tip)?;
        if let Some(act) = active {
            for a in act {
                if !path.contains(a) {
                    return Err(KinematicsError::NotAChain {
                        base: robot.link(base).name.clone(),
                        tip: format!(
                            "{} (joint `{}` is not on it)",
                            robot.link(tip).name,
                            robot.joint(*a).name
                        ),
                    });
                }
            }
        }
        let mut c = Chain {
            base,
            tip,
            joints: Vec::new(),
            variables: Vec::new(),
            fixed: Vec::new(),
            axes: Vec::new(),
            prismatic: Vec::new(),
            lower: Vec::new(),
            upper: Vec::new(),
            continuous: Vec::new(),
            velocity: Vec::new(),
        };
        let mut acc = Isometry3::identity();
        for jid in path {
            let j = robot.joint(jid);
            let is_active = j.variable.is_some() && active.is_none_or(|a| a.contains(&jid));
            if is_active {
                acc *= j.origin;
                c.fixed.push(acc);
                acc = Isometry3::identity();
                c.joints.push(jid);
                c.variables
                    .push(j.variable.expect("active joints are variables"));
                c.axes.push(j.axis);
                c.prismatic.push(j.kind == JointType::Prismatic);
                c.lower.push(j.limits.lower);
                c.upper.push(j.limits.upper);
                c.continuous.push(j.kind == JointType::Continuous);
                c.velocity.push(j.limits.velocity);
            } else {
                acc = acc * j.origin * j.motion(robot.joint_value(state, jid));
            }
        }
        c.fixed.push(acc);
        Ok(c)
    }

    /// The same chain expressed in another frame: `fk` returns `x_new_base * fk_old`.
    pub fn rebased(&self, x_new_old: &Isometry3<f64>) -> Chain {
        let mut c = self.clone();
        c.fixed[0] = x_new_old * c.fixed[0];
        c
    }

    /// Number of active joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    /// Base link.
    pub fn base(&self) -> LinkId {
        self.base
    }
    /// Tip link.
    pub fn tip(&self) -> LinkId {
        self.tip
    }
    /// Active joints in order from base to tip.
    pub fn joints(&self) -> &[JointId] {
        &self.joints
    }
    /// State-vector indices of the active joints.
    pub fn variables(&self) -> &[usize] {
        &self.variables
    }
    /// Lower limits of the active joints.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }
    /// Upper limits of the active joints.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }
    /// Velocity limits of the active joints (rad/s or m/s).
    pub fn velocity_limits(&self) -> &[f64] {
        &self.velocity
    }
    /// Whether each active joint is continuous (wraps).
    pub fn continuous(&self) -> &[bool] {
        &self.continuous
    }
    /// Joint axes in their joint frames.
    pub fn axes(&self) -> &[Unit<Vector3<f64>>] {
        &self.axes
    }
    /// Whether each active joint is prismatic.
    pub fn prismatic(&self) -> &[bool] {
        &self.prismatic
    }
    /// The constant transforms `F_0 .. F_n`.
    pub fn fixed(&self) -> &[Isometry3<f64>] {
        &self.fixed
    }

    /// The motion of active joint `i` for value `q`.
    #[inline]
    pub(crate) fn motion(&self, i: usize, q: f64) -> Isometry3<f64> {
        if self.prismatic[i] {
            Isometry3::from_parts(
                Translation3::from(self.axes[i].into_inner() * q),
                UnitQuaternion::identity(),
            )
        } else {
            Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axes[i], q),
            )
        }
    }

    /// `x_base_tip` for joint values `q` (length [`Chain::dof`]). No allocation.
    #[inline]
    pub fn fk(&self, q: &[f64]) -> Isometry3<f64> {
        debug_assert_eq!(q.len(), self.dof());
        let mut t = self.fixed[0];
        for i in 0..self.joints.len() {
            t = t * self.motion(i, q[i]) * self.fixed[i + 1];
        }
        t
    }

    /// Frames of the active joints' child links after their motion (`x_base_child_k`),
    /// written into `out` (length [`Chain::dof`]); returns `x_base_tip`.
    #[inline]
    pub fn joint_frames(&self, q: &[f64], out: &mut [Isometry3<f64>]) -> Isometry3<f64> {
        let mut t = self.fixed[0];
        for i in 0..self.joints.len() {
            t *= self.motion(i, q[i]);
            out[i] = t;
            t *= self.fixed[i + 1];
        }
        t
    }

    /// The chain's values extracted from a full state.
    pub fn extract(&self, state: &[f64], out: &mut [f64]) {
        for (o, &v) in out.iter_mut().zip(&self.variables) {
            *o = state[v];
        }
    }

    /// Writes the chain's values into a full state.
    pub fn insert(&self, q: &[f64], state: &mut [f64]) {
        for (&v, &x) in self.variables.iter().zip(q) {
            state[v] = x;
        }
    }

    /// Geometric Jacobian in the base frame (rows: linear velocity of the tip origin,
    /// then angular velocity), written into `jac` (6 x dof), and returns `x_base_tip`.
    ///
    /// # Examples
    /// ```
    /// use nalgebra::Matrix6xX;
    /// use pickplace::kinematics::{Chain, Robot};
    /// let pr2 = Robot::pr2();
    /// let chain = Chain::new(&pr2, pr2.link_id("torso_lift_link").unwrap(),
    ///     pr2.link_id("r_gripper_tool_frame").unwrap()).unwrap();
    /// let mut jac = Matrix6xX::zeros(chain.dof());
    /// let pose = chain.jacobian(&[0.0, 0.5, 0.0, -1.0, 0.0, -0.5, 0.0], &mut jac);
    /// assert!(pose.translation.x > 0.5);
    /// ```
    pub fn jacobian(&self, q: &[f64], jac: &mut Matrix6xX<f64>) -> Isometry3<f64> {
        debug_assert_eq!(jac.ncols(), self.dof());
        let n = self.joints.len();
        // First pass: joint frames; store axis (world) and origin in the Jacobian columns.
        let mut t = self.fixed[0];
        for i in 0..n {
            let z = t.rotation * self.axes[i].into_inner();
            let p = t.translation.vector;
            jac.fixed_view_mut::<3, 1>(0, i).copy_from(&p);
            jac.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
            t = t * self.motion(i, q[i]) * self.fixed[i + 1];
        }
        let tip = t.translation.vector;
        for i in 0..n {
            let z: Vector3<f64> = jac.fixed_view::<3, 1>(3, i).into_owned();
            if self.prismatic[i] {
                jac.fixed_view_mut::<3, 1>(0, i).copy_from(&z);
                jac.fixed_view_mut::<3, 1>(3, i).fill(0.0);
            } else {
                let p: Vector3<f64> = jac.fixed_view::<3, 1>(0, i).into_owned();
                jac.fixed_view_mut::<3, 1>(0, i)
                    .copy_from(&z.cross(&(tip - p)));
            }
        }
        t
    }

    /// True when every value is within the chain's limits (continuous joints: any value).
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.iter().enumerate().all(|(i, &v)| {
            v.is_finite()
                && (self.continuous[i]
                    || (v >= self.lower[i] - 1e-12 && v <= self.upper[i] + 1e-12))
        })
    }
}

/// Pose error between `a` and `b`: (position error in metres, rotation angle in radians).
pub fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation);
    (dp, dr)
}

#[cfg(test)]
mod tests {
    use super::{sin_cos, sin_cos8};

    #[test]
    fn the_fast_sine_and_cosine_agree_with_the_library_s() {
        let mut worst: f64 = 0.0;
        let mut x = -40.0;
        while x < 40.0 {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
            x += 0.000_937;
        }
        assert!(worst < 4e-16, "worst error {worst:e}");
        // Quadrant boundaries, large and non-finite values.
        for x in [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::PI,
            9.9e4,
            2e5,
            1e300,
        ] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!((s - s0).abs() < 1e-11 && (c - c0).abs() < 1e-11, "{x}");
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }

    #[test]
    fn sines_and_cosines_eight_at_once_are_the_single_ones_bit_for_bit() {
        let bits = |s: f64, c: f64| (s.to_bits(), c.to_bits());
        let mut v = -40.0;
        while v < 40.0 {
            let x: [f64; 8] =
                std::array::from_fn(|i| v * (1.0 - 0.23 * i as f64) + 0.01 * i as f64);
            let (s, c) = sin_cos8(&x);
            for i in 0..8 {
                let (s1, c1) = sin_cos(x[i]);
                assert_eq!(bits(s[i], c[i]), bits(s1, c1), "{}", x[i]);
            }
            v += 0.000_731;
        }
        // A value past the kernel's range, or not a number, sends all to the scalar path.
        let mut x = [0.3; 8];
        x[2] = 2e5;
        x[5] = f64::NAN;
        let (s, c) = sin_cos8(&x);
        assert_eq!(bits(s[0], c[0]), {
            let (s1, c1) = sin_cos(0.3);
            bits(s1, c1)
        });
        let (s2, c2) = 2e5f64.sin_cos();
        assert_eq!(bits(s[2], c[2]), bits(s2, c2));
        assert!(s[5].is_nan() && c[5].is_nan());
    }
}
