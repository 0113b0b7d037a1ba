//! Closed-form IK for PR2-shaped 7-DOF arms with the upper-arm roll as free parameter.
//!
//! Structure (checked by [`Pr2ArmAnalytic::detect`] on the chain's constant transforms):
//! pan about z, an offset `l0` along x, lift about y and roll about x meeting in the
//! shoulder, the upper arm `L1` along x, elbow flex about y, forearm roll about x, the
//! forearm `L2` along x, then wrist flex about y and wrist roll about x meeting in the wrist
//! centre. With the roll `q2` fixed, the wrist centre gives a quadratic in `cos q3`, then
//! `q0` and `q1` in closed form; the wrist is an X-Y-X Euler decomposition. Joints before
//! the pan joint (the torso) are swept as outer free parameters.

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::wrap_angle;
use crate::kinematics::fk::Chain;

const TOL: f64 = 1e-9;
/// Step of the free-parameter sweep, radians.
const ROLL_STEP: f64 = 0.01;

/// Parameters of the closed form, extracted from a chain.
#[derive(Debug, Clone)]
pub struct Pr2ArmAnalytic {
    /// Number of joints before the arm (swept).
    prefix: usize,
    l0: f64,
    l1: f64,
    l2: f64,
    /// Inverse of the tool transform after the wrist roll.
    tool_inv: Isometry3<f64>,
    /// Whether the tool's x axis is the wrist roll axis (needed for free approach rotation).
    tool_on_roll_axis: bool,
    /// `(sin, cos)` of `k * ROLL_STEP` for every step the roll's range holds: the sweep's
    /// roll values by the angle-sum formulas, one library `sin_cos` per solve.
    roll_steps: Vec<(f64, f64)>,
}

fn is_x_translation(t: &Isometry3<f64>) -> Option<f64> {
    let r = t.rotation.angle();
    let v = t.translation.vector;
    (r.abs() < TOL && v.y.abs() < TOL && v.z.abs() < TOL).then_some(v.x)
}

impl Pr2ArmAnalytic {
    /// Recognises the PR2 arm structure at the end of a chain (with up to two joints before it).
    pub fn detect(chain: &Chain) -> Option<Pr2ArmAnalytic> {
        let n = chain.dof();
        if !(7..=9).contains(&n) {
            return None;
        }
        let p = n - 7;
        let axes = chain.axes();
        let want = [
            Vector3::z(),
            Vector3::y(),
            Vector3::x(),
            Vector3::y(),
            Vector3::x(),
            Vector3::y(),
            Vector3::x(),
        ];
        for (k, w) in want.iter().enumerate() {
            if chain.prismatic()[p + k] || (axes[p + k].into_inner() - w).norm() > TOL {
                return None;
            }
        }
        let f = chain.fixed();
        let l0 = is_x_translation(&f[p + 1])?;
        let e = is_x_translation(&f[p + 2])?;
        let l1 = is_x_translation(&f[p + 3])? + e;
        let g = is_x_translation(&f[p + 4])?;
        let l2 = is_x_translation(&f[p + 5])? + g;
        let w = is_x_translation(&f[p + 6])?;
        if w.abs() > TOL || l0.abs() < 1e-6 || l1 <= 0.0 || l2 <= 0.0 {
            return None;
        }
        let tool = f[p + 7];
        let tool_on_roll_axis = {
            let ax = tool.rotation * Vector3::x();
            (ax - Vector3::x()).norm() < TOL
                && tool.translation.vector.y.abs() < TOL
                && tool.translation.vector.z.abs() < TOL
        };
        let span = chain.upper()[p + 2] - chain.lower()[p + 2];
        let steps = if span.is_finite() {
            ((span / ROLL_STEP).ceil() as usize) + 1
        } else {
            0
        };
        Some(Pr2ArmAnalytic {
            prefix: p,
            l0,
            l1,
            l2,
            tool_inv: tool.inverse(),
            tool_on_roll_axis,
            roll_steps: (0..=steps)
                .map(|k| (k as f64 * ROLL_STEP).sin_cos())
                .collect(),
        })
    }

    /// Pose of the pan joint frame in the chain base for prefix values `qp`.
    fn pan_frame(&self, chain: &Chain, qp: &[f64]) -> Isometry3<f64> {
        let f = chain.fixed();
        let mut t = f[0];
        for (i, &v) in qp.iter().enumerate() {
            let m = chain.motion(i, v);
            t = t * m * f[i + 1];
        }
        t
    }

    /// Solutions for the arm joints given the wrist pose `wrist` in the pan frame and a roll
    /// value `q2`; calls `emit` with each 7-vector (continuous joints wrapped).
    #[inline]
    fn solve_roll(
        &self,
        wrist: &Isometry3<f64>,
        rot: &Matrix3<f64>,
        (q2, s2, c2): (f64, f64, f64),
        lim: &[(f64, f64); 7],
        mut emit: impl FnMut(&[f64; 7]),
    ) {
        let ok = |i: usize, v: f64| v >= lim[i].0 && v <= lim[i].1;
        let d = wrist.translation.vector;
        let (l0, l1, l2) = (self.l0, self.l1, self.l2);
        let rho2 = d.x * d.x + d.y * d.y;
        if rho2 < 1e-12 {
            return;
        }
        let alpha = (d.norm_squared() + l0 * l0 - l1 * l1 - l2 * l2) / (2.0 * l0);
        let beta = l1 * l2 / l0;
        let qa = l2 * l2 * s2 * s2 - beta * beta;
        let qb = 2.0 * alpha * beta;
        let qc = rho2 - alpha * alpha - l2 * l2 * s2 * s2;
        let mut roots = [f64::NAN; 2];
        if qa.abs() < 1e-12 {
            if qb.abs() > 1e-12 {
                roots[0] = -qc / qb;
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < -1e-12 {
                return;
            }
            let sq = disc.max(0.0).sqrt();
            // Numerically stable quadratic roots.
            let t = -0.5 * (qb + qb.signum() * sq);
            if t.abs() > 1e-15 {
                roots[0] = t / qa;
                roots[1] = qc / t;
            } else {
                roots[0] = -qb / (2.0 * qa);
            }
        }
        for &c3 in &roots {
            if !(c3.is_finite() && (-1.0 - 1e-9..=1.0 + 1e-9).contains(&c3)) {
                continue;
            }
            let c3 = c3.clamp(-1.0, 1.0);
            let s3abs = (1.0 - c3 * c3).max(0.0).sqrt();
            for s3 in [-s3abs, s3abs] {
                let q3 = s3.atan2(c3);
                if !ok(3, q3) {
                    continue;
                }
                let a = alpha - beta * c3;
                let b = l2 * s2 * s3;
                let c0 = (a * d.x + b * d.y) / rho2;
                let s0 = (a * d.y - b * d.x) / rho2;
                let q0 = s0.atan2(c0);
                if !ok(0, q0) {
                    continue;
                }
                let vx = l1 + l2 * c3;
                let vz = -l2 * s3 * c2;
                let nv = vx * vx + vz * vz;
                if nv < 1e-12 {
                    continue;
                }
                let am = a - l0;
                let c1 = (vx * am + vz * d.z) / nv;
                let s1 = (vz * am - vx * d.z) / nv;
                let q1 = s1.atan2(c1);
                if !ok(1, q1) {
                    continue;
                }
                // Rz(q0) Ry(q1) Rx(q2) Ry(q3) from the cosines and sines already at hand
                // (normalised: those of the angles atan2 returned, and atan2(0, 0) = 0),
                // with no trigonometry.
                let unit = |c: f64, s: f64| {
                    let n = (c * c + s * s).sqrt();
                    if n > 0.0 { (c / n, s / n) } else { (1.0, 0.0) }
                };
                let (k0, n0) = unit(c0, s0);
                let (k1, n1) = unit(c1, s1);
                let (k3, n3) = (c3, s3);
                let rz = Matrix3::new(k0, -n0, 0.0, n0, k0, 0.0, 0.0, 0.0, 1.0);
                let ry1 = Matrix3::new(k1, 0.0, n1, 0.0, 1.0, 0.0, -n1, 0.0, k1);
                let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, c2, -s2, 0.0, s2, c2);
                let ry3 = Matrix3::new(k3, 0.0, n3, 0.0, 1.0, 0.0, -n3, 0.0, k3);
                let r03 = rz * ry1 * rx * ry3;
                let m = r03.transpose() * rot;
                let cb = m[(0, 0)].clamp(-1.0, 1.0);
                let b0 = cb.acos();
                let sb0 = (1.0 - cb * cb).max(0.0).sqrt();
                for (q5, sb) in [(-b0, -sb0), (b0, sb0)] {
                    if !ok(5, q5) {
                        continue;
                    }
                    let (q4, q6) = if sb.abs() < 1e-9 {
                        // Wrist singular: put all the rotation in the wrist roll.
                        (0.0, (m[(2, 1)]).atan2(m[(1, 1)]))
                    } else {
                        (
                            (m[(1, 0)] / sb).atan2(-m[(2, 0)] / sb),
                            (m[(0, 1)] / sb).atan2(m[(0, 2)] / sb),
                        )
                    };
                    emit(&[q0, q1, q2, q3, wrap_angle(q4), q5, wrap_angle(q6)]);
                    if sb.abs() < 1e-9 {
                        break;
                    }
                }
                if s3abs < 1e-12 {
                    break;
                }
            }
        }
    }

    /// Sweeps the free parameters from the seed outwards; returns the first joint vector
    /// inside the limits (the one closest to the seed among those found at that sample) and
    /// the number of samples used.
    pub fn solve(
        &self,
        chain: &Chain,
        target: &Isometry3<f64>,
        seed: &[f64],
        free_rotation: bool,
        start: Instant,
        timeout: Duration,
    ) -> Option<(Vec<f64>, usize)> {
        let (q, n) = self.solve_accepting(
            chain,
            target,
            seed,
            free_rotation,
            start,
            timeout,
            usize::MAX,
            &mut |_| true,
        );
        q.map(|q| (q, n))
    }

    /// As [`Pr2ArmAnalytic::solve`], but only joint vectors that `accept` takes count (a
    /// collision check): the sweep goes on through the redundancy past those it refuses.
    /// Returns the solution, if any, and the samples used either way.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_accepting(
        &self,
        chain: &Chain,
        target: &Isometry3<f64>,
        seed: &[f64],
        free_rotation: bool,
        start: Instant,
        timeout: Duration,
        max_samples: usize,
        accept: &mut dyn FnMut(&[f64]) -> bool,
    ) -> (Option<Vec<f64>>, usize) {
        if free_rotation && !self.tool_on_roll_axis {
            return (None, 0);
        }
        let p = self.prefix;
        let lo = chain.lower();
        let hi = chain.upper();
        let cont = chain.continuous();
        let mut samples = 0usize;
        let mut qp = seed[..p].to_vec();
        // Prefix sweep: the seed's values first, then a coarse grid outwards (one prefix
        // joint swept at a time suffices for the PR2 torso).
        let prefix_values: Vec<Vec<f64>> = if p == 0 {
            vec![vec![]]
        } else {
            let mut v = vec![qp.clone()];
            let steps = 12;
            for k in 1..=steps {
                for sgn in [1.0, -1.0] {
                    let mut x = qp.clone();
                    let span = hi[0] - lo[0];
                    x[0] = seed[0] + sgn * span * k as f64 / steps as f64;
                    if x[0] >= lo[0] && x[0] <= hi[0] {
                        v.push(x);
                    }
                }
            }
            v
        };
        let (rlo, rhi) = (lo[p + 2], hi[p + 2]);
        let roll_seed = seed[p + 2].clamp(rlo, rhi);
        let (seed_sin, seed_cos) = roll_seed.sin_cos();
        let max_k = (((rhi - rlo) / ROLL_STEP).ceil() as usize) + 1;
        let mut lim = [(f64::NEG_INFINITY, f64::INFINITY); 7];
        for (i, l) in lim.iter_mut().enumerate() {
            if !cont[p + i] {
                *l = (lo[p + i], hi[p + i]);
            }
        }
        let mut out: Vec<f64> = Vec::with_capacity(p + 7);
        // At most 8 solutions per roll value (two elbow cosines, two elbow signs, two wrist
        // flexes), reused from sample to sample.
        let mut found = [([0.0; 7], 0.0); 8];
        for pv in &prefix_values {
            qp.clone_from(pv);
            let pan = self.pan_frame(chain, &qp);
            let wrist = pan.inverse() * target * self.tool_inv;
            let rot = *wrist.rotation.to_rotation_matrix().matrix();
            for k in 0..=max_k {
                for sgn in [1.0, -1.0] {
                    if k == 0 && sgn < 0.0 {
                        continue;
                    }
                    let q2 = roll_seed + sgn * k as f64 * ROLL_STEP;
                    if q2 < rlo || q2 > rhi {
                        continue;
                    }
                    let (s2, c2) = match self.roll_steps.get(k) {
                        Some(&(sk, ck)) => (
                            seed_sin * ck + sgn * seed_cos * sk,
                            seed_cos * ck - sgn * seed_sin * sk,
                        ),
                        None => q2.sin_cos(),
                    };
                    if samples >= max_samples {
                        return (None, samples);
                    }
                    samples += 1;
                    if samples.is_multiple_of(64) && start.elapsed() > timeout {
                        return (None, samples);
                    }
                    let mut nf = 0;
                    self.solve_roll(&wrist, &rot, (q2, s2, c2), &lim, |q| {
                        let mut q = *q;
                        if free_rotation {
                            q[6] = seed[p + 6];
                        }
                        let mut dist = 0.0;
                        for i in 0..7 {
                            let j = p + i;
                            if cont[j] {
                                let dd = wrap_angle(q[i] - seed[j]);
                                dist += dd * dd;
                            } else {
                                if q[i] < lo[j] || q[i] > hi[j] {
                                    return;
                                }
                                dist += (q[i] - seed[j]).powi(2);
                            }
                        }
                        if nf < found.len() {
                            found[nf] = (q, dist);
                            nf += 1;
                        }
                    });
                    // Nearest the seed first, the first that is accepted.
                    let found = &mut found[..nf];
                    found.sort_by(|a, b| a.1.total_cmp(&b.1));
                    for (q, _) in found.iter() {
                        out.clear();
                        out.extend_from_slice(&qp);
                        out.extend_from_slice(q);
                        if accept(&out) {
                            return (Some(out), samples);
                        }
                    }
                }
            }
        }
        (None, samples)
    }
}
