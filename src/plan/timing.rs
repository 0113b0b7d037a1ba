//! Time parameterisation of a piecewise-linear joint path: time-optimal along each
//! straight segment under per-joint velocity and acceleration limits, at rest at every
//! waypoint (no corner blending), sampled like a ROS `JointTrajectory`.

/// One trajectory sample.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryPoint {
    /// Joint positions.
    pub positions: Vec<f64>,
    /// Joint velocities.
    pub velocities: Vec<f64>,
    /// Joint accelerations.
    pub accelerations: Vec<f64>,
    /// Time from the start, seconds.
    pub time_from_start: f64,
}

/// A sampled trajectory.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    /// Samples in time order.
    pub points: Vec<TrajectoryPoint>,
}

impl Trajectory {
    /// Total duration, seconds.
    pub fn duration(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.time_from_start)
    }
}

/// Time-parameterises `path` with velocity limits `vmax` and acceleration limits `amax`
/// (per joint, positive), sampling every `dt` seconds plus every phase boundary.
///
/// # Examples
/// ```
/// let path = vec![vec![0.0, 0.0], vec![1.0, 0.5], vec![1.0, 1.0]];
/// let t = pickplace::plan::time_parameterize(&path, &[1.0, 1.0], &[2.0, 2.0], 0.05);
/// assert!(t.duration() > 1.0);
/// for p in &t.points {
///     assert!(p.velocities.iter().all(|v| v.abs() <= 1.0 + 1e-9));
/// }
/// ```
pub fn time_parameterize(path: &[Vec<f64>], vmax: &[f64], amax: &[f64], dt: f64) -> Trajectory {
    let mut points = Vec::new();
    if path.is_empty() {
        return Trajectory { points };
    }
    let n = path[0].len();
    let zero = vec![0.0; n];
    let mut t0 = 0.0;
    points.push(TrajectoryPoint {
        positions: path[0].clone(),
        velocities: zero.clone(),
        accelerations: zero.clone(),
        time_from_start: 0.0,
    });
    for w in path.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| y - x).collect();
        // Path parameter s in [0, 1]: joint j moves d_j * s.
        let mut sv = f64::INFINITY;
        let mut sa = f64::INFINITY;
        for j in 0..n {
            if d[j].abs() > 1e-12 {
                sv = sv.min(vmax[j] / d[j].abs());
                sa = sa.min(amax[j] / d[j].abs());
            }
        }
        if !sv.is_finite() {
            continue; // zero-length segment
        }
        // Trapezoid (or triangle) from rest to rest over s = 1.
        let (t_acc, v_peak, t_cruise) = if sv * sv / sa >= 1.0 {
            let ta = (1.0 / sa).sqrt();
            (ta, sa * ta, 0.0)
        } else {
            let ta = sv / sa;
            (ta, sv, (1.0 - sv * ta) / sv)
        };
        let total = 2.0 * t_acc + t_cruise;
        let state = |t: f64| -> (f64, f64, f64) {
            if t < t_acc {
                (0.5 * sa * t * t, sa * t, sa)
            } else if t < t_acc + t_cruise {
                (0.5 * sa * t_acc * t_acc + v_peak * (t - t_acc), v_peak, 0.0)
            } else {
                let r = (total - t).max(0.0);
                (1.0 - 0.5 * sa * r * r, sa * r, -sa)
            }
        };
        let mut times: Vec<f64> = Vec::new();
        let mut t = dt;
        while t < total - 1e-9 {
            times.push(t);
            t += dt;
        }
        times.push(t_acc);
        times.push(t_acc + t_cruise);
        times.push(total);
        times.retain(|&x| x > 1e-12 && x <= total + 1e-12);
        times.sort_by(f64::total_cmp);
        times.dedup_by(|x, y| (*x - *y).abs() < 1e-9);
        for &t in &times {
            let (s, sd, sdd) = state(t);
            let at_end = (t - total).abs() < 1e-12;
            points.push(TrajectoryPoint {
                positions: if at_end {
                    b.clone()
                } else {
                    a.iter().zip(&d).map(|(x, dj)| x + dj * s).collect()
                },
                velocities: if at_end {
                    zero.clone()
                } else {
                    d.iter().map(|dj| dj * sd).collect()
                },
                accelerations: if at_end {
                    zero.clone()
                } else {
                    d.iter().map(|dj| dj * sdd).collect()
                },
                time_from_start: t0 + t,
            });
        }
        t0 += total;
    }
    Trajectory { points }
}
