//! Damped least squares (Levenberg-Marquardt style) with limits enforced at every step.

use std::time::Instant;

use nalgebra::{DVector, Isometry3, Matrix6, Matrix6xX, Vector3, Vector6};

use super::{IkMode, IkOptions, wrap_angle};
use crate::kinematics::fk::Chain;

/// Scratch buffers, allocated once per solve.
pub(super) struct Workspace {
    jac: Matrix6xX<f64>,
    dq: DVector<f64>,
}

impl Workspace {
    pub(super) fn new(dof: usize) -> Self {
        Workspace {
            jac: Matrix6xX::zeros(dof),
            dq: DVector::zeros(dof),
        }
    }
}

fn error(x: &Isometry3<f64>, target: &Isometry3<f64>, mode: IkMode) -> Vector6<f64> {
    let dp = target.translation.vector - x.translation.vector;
    let dr: Vector3<f64> = match mode {
        IkMode::Pose => (target.rotation * x.rotation.inverse()).scaled_axis(),
        IkMode::Position => Vector3::zeros(),
        IkMode::FreeApproachRotation => {
            let a = x.rotation * Vector3::x();
            let b = target.rotation * Vector3::x();
            let c = a.cross(&b);
            let s = c.norm();
            if s < 1e-15 {
                if a.dot(&b) > 0.0 {
                    Vector3::zeros()
                } else {
                    // Opposite: rotate about any axis perpendicular to a.
                    let perp = if a.x.abs() < 0.9 {
                        a.cross(&Vector3::x())
                    } else {
                        a.cross(&Vector3::y())
                    };
                    perp.normalize() * std::f64::consts::PI
                }
            } else {
                c / s * s.atan2(a.dot(&b))
            }
        }
    };
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// One descent from `q0`; returns the final joint vector (inside limits).
pub(super) fn solve(
    chain: &Chain,
    target: &Isometry3<f64>,
    q0: &[f64],
    opts: &IkOptions,
    ws: &mut Workspace,
    start: Instant,
) -> Vec<f64> {
    let n = chain.dof();
    let mut q = q0.to_vec();
    let mut lambda = 1e-3;
    let position_only = opts.mode == IkMode::Position;
    let mut x = chain.jacobian(&q, &mut ws.jac);
    if position_only {
        ws.jac.fixed_rows_mut::<3>(3).fill(0.0);
    }
    let mut e = error(&x, target, opts.mode);
    let weight = |e: &Vector6<f64>| {
        e.fixed_rows::<3>(0).norm_squared() + 0.01 * e.fixed_rows::<3>(3).norm_squared()
    };
    let mut cost = weight(&e);
    let mut trial = vec![0.0; n];
    for it in 0..150 {
        let pe = e.fixed_rows::<3>(0).norm();
        let re = e.fixed_rows::<3>(3).norm();
        if pe <= opts.pos_tolerance * 0.1 && re <= opts.rot_tolerance * 0.1 {
            break;
        }
        if it % 16 == 15 && start.elapsed() > opts.timeout {
            break;
        }
        let jac = &ws.jac;
        let jjt: Matrix6<f64> = jac * jac.transpose();
        let mut a = jjt;
        for i in 0..6 {
            a[(i, i)] += lambda;
        }
        if position_only {
            for i in 3..6 {
                a[(i, i)] = 1.0;
            }
        }
        let Some(chol) = a.cholesky() else {
            lambda *= 10.0;
            continue;
        };
        let y = chol.solve(&e);
        ws.dq.gemv_tr(1.0, jac, &y, 0.0);
        for i in 0..n {
            let mut v = q[i] + ws.dq[i];
            if chain.continuous()[i] {
                v = wrap_angle(v);
            } else {
                v = v.clamp(chain.lower()[i], chain.upper()[i]);
            }
            trial[i] = v;
        }
        let xt = chain.fk(&trial);
        let et = error(&xt, target, opts.mode);
        let ct = weight(&et);
        if ct < cost {
            q.copy_from_slice(&trial);
            x = chain.jacobian(&q, &mut ws.jac);
            if position_only {
                ws.jac.fixed_rows_mut::<3>(3).fill(0.0);
            }
            e = error(&x, target, opts.mode);
            cost = ct;
            lambda = (lambda * 0.3).max(1e-9);
        } else {
            lambda *= 8.0;
            if lambda > 1e6 {
                break;
            }
        }
    }
    q
}
