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

/// Why a path could not be time-parameterised.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TimingError {
    /// A velocity or acceleration limit that is not positive and finite.
    #[error("{what} limit of joint {joint} is {value}: limits must be positive and finite")]
    BadLimit {
        /// `"velocity"` or `"acceleration"`.
        what: &'static str,
        /// Index of the joint in the path's order.
        joint: usize,
        /// The limit given.
        value: f64,
    },
    /// A sampling step that is not positive and finite.
    #[error("sampling step {0} s must be positive and finite")]
    BadStep(f64),
    /// Limits or waypoints of differing lengths.
    #[error("expected {expected} values per joint vector, got {got}")]
    WrongLength {
        /// Joints of the first waypoint.
        expected: usize,
        /// The mismatched length.
        got: usize,
    },
    /// The trajectory would need more samples than [`MAX_TRAJECTORY_POINTS`] (limits
    /// so low that it would take too long, or a step too fine).
    #[error(
        "the trajectory would take {points} samples (at most {max}): limits too low or step too fine"
    )]
    TooManyPoints {
        /// Samples it would take.
        points: f64,
        /// The limit.
        max: usize,
    },
}

/// Most samples a trajectory may have: memory stays bounded whatever the limits say.
pub const MAX_TRAJECTORY_POINTS: usize = 1_000_000;

/// Time-parameterises `path` with velocity limits `vmax` and acceleration limits `amax`
/// (per joint, positive), sampling every `dt` seconds plus every phase boundary.
///
/// Input that [`try_time_parameterize`] refuses (non-positive or non-finite limits or
/// `dt`, mismatched lengths, more than [`MAX_TRAJECTORY_POINTS`] samples) gives an empty
/// trajectory; call that function to learn why.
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
    try_time_parameterize(path, vmax, amax, dt).unwrap_or_default()
}

/// The trapezoid (or triangle) of one straight segment from rest to rest over the path
/// parameter s in [0, 1]: (acceleration of s, time accelerating, peak speed of s, time
/// cruising, total time); `None` for a segment of zero length.
fn profile(d: &[f64], vmax: &[f64], amax: &[f64]) -> Option<(f64, f64, f64, f64, f64)> {
    let mut sv = f64::INFINITY;
    let mut sa = f64::INFINITY;
    for j in 0..d.len() {
        if d[j].abs() > 1e-12 {
            sv = sv.min(vmax[j] / d[j].abs());
            sa = sa.min(amax[j] / d[j].abs());
        }
    }
    if !sv.is_finite() {
        return None;
    }
    let (t_acc, v_peak, t_cruise) = if sv * sv / sa >= 1.0 {
        let ta = (1.0 / sa).sqrt();
        (ta, sa * ta, 0.0)
    } else {
        let ta = sv / sa;
        (ta, sv, (1.0 - sv * ta) / sv)
    };
    Some((sa, t_acc, v_peak, t_cruise, 2.0 * t_acc + t_cruise))
}

/// [`time_parameterize`] with a typed error for input it cannot honour.
///
/// # Examples
/// ```
/// use pickplace::plan::{TimingError, try_time_parameterize};
/// let path = vec![vec![0.0], vec![1.0]];
/// assert!(try_time_parameterize(&path, &[1.0], &[2.0], 0.05).is_ok());
/// assert!(matches!(
///     try_time_parameterize(&path, &[1.0], &[0.0], 0.05),
///     Err(TimingError::BadLimit { what: "acceleration", joint: 0, .. })
/// ));
/// assert!(matches!(
///     try_time_parameterize(&path, &[1.0], &[1e-12], 0.05),
///     Err(TimingError::TooManyPoints { .. })
/// ));
/// ```
pub fn try_time_parameterize(
    path: &[Vec<f64>],
    vmax: &[f64],
    amax: &[f64],
    dt: f64,
) -> Result<Trajectory, TimingError> {
    let mut points = Vec::new();
    if path.is_empty() {
        return Ok(Trajectory { points });
    }
    let n = path[0].len();
    for len in [vmax.len(), amax.len()]
        .into_iter()
        .chain(path.iter().map(Vec::len))
    {
        if len != n {
            return Err(TimingError::WrongLength {
                expected: n,
                got: len,
            });
        }
    }
    for (what, limits) in [("velocity", vmax), ("acceleration", amax)] {
        if let Some((joint, &value)) = limits
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v > 0.0))
        {
            return Err(TimingError::BadLimit { what, joint, value });
        }
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(TimingError::BadStep(dt));
    }
    // Count the samples before making any: tiny limits mean a long trajectory.
    let mut count = 1.0;
    for w in path.windows(2) {
        let d: Vec<f64> = w[0].iter().zip(&w[1]).map(|(x, y)| y - x).collect();
        if let Some((.., total)) = profile(&d, vmax, amax) {
            count += (total / dt).ceil() + 3.0;
        }
    }
    if count.is_nan() || count > MAX_TRAJECTORY_POINTS as f64 {
        return Err(TimingError::TooManyPoints {
            points: count,
            max: MAX_TRAJECTORY_POINTS,
        });
    }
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
        let Some((sa, t_acc, v_peak, t_cruise, total)) = profile(&d, vmax, amax) else {
            continue; // zero-length segment
        };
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
    Ok(Trajectory { points })
}
