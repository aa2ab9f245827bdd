//! Joint velocities and accelerations of a resolved path, and its ROS
//! `trajectory_msgs/JointTrajectory` form.
//!
//! # Derivatives
//! [`joint_derivatives`] takes q at the samples and each sample's time law
//! ([`TimeScale`]: path time τ, dτ/dt, d²τ/dt²). It differentiates q with respect to τ,
//! where q is a smooth function of the path, and maps the result to time by the chain rule:
//!
//! q̇ = q′(τ)·τ̇,  q̈ = q″(τ)·τ̇² + q′(τ)·τ̈.
//!
//! Under [`Timing::AsGiven`](crate::trajectory::Timing) τ = t, so these are plain finite
//! differences in t; under `RestToRest` τ̇ = τ̈ = 0 at both ends, so q̇ and q̈ are exactly 0
//! there (not a finite-difference approximation of 0). The τ grid may be non-uniform (under
//! `RestToRest` it crowds at the ends).
//!
//! q′ and q″ are the derivatives of the Lagrange polynomial through a stencil of samples,
//! with weights for any spacing by Fornberg's algorithm (Math. Comp. 51, 1988):
//! - q′: 3 points, centred (i−1, i, i+1) inside, one-sided (0, 1, 2 / the last three) at the
//!   ends: error O(h²) everywhere (h the local spacing); on a uniform grid the interior
//!   formula is the central difference (q_{i+1} − q_{i−1})/2h.
//! - q″: 5 points centred (i−2..i+2) for 2 ≤ i ≤ N−3 (O(h³), O(h⁴) on a uniform grid), 4
//!   points one-sided (0..3 / the last four) at the two first and two last samples (O(h²)).
//!
//! The chain rule is consistent with q only where q is a smooth function of τ, i.e. where
//! the redundancy angle φ is. Under `RestToRest` the samples crowd in τ at the ends, and a
//! φ that still moves there (φ̇ ≠ 0 at t₀ while the pose is at rest) is not smooth in τ:
//! then q̇ = 0 at the ends disagrees with the differences of q. [`joint_derivatives_in_time`]
//! differentiates in t instead (always consistent with q to O(h²), but zero at the ends only
//! if q stops there).
//!
//! With fewer samples the stencil is all of them (N = 2: q″ = 0, q′ first order; N = 3 or 4:
//! q″ first order). Each joint is unwrapped (2π steps removed between successive samples)
//! before differencing, so a joint crossing ±π does not produce a spike.
//!
//! ```
//! use redres::joint_trajectory::joint_derivatives;
//! use redres::trajectory::Timing;
//! // q = t² on a non-uniform grid: q̇ = 2t, q̈ = 2, exact for a quadratic.
//! let t = [0.0, 0.1, 0.3, 0.35, 0.6, 1.0];
//! let q: Vec<[f64; 7]> = t.iter().map(|&t| [t * t; 7]).collect();
//! let scales: Vec<_> = t.iter().map(|&t| Timing::AsGiven.scale(0.0, 1.0, t)).collect();
//! let d = joint_derivatives(&scales, &q).unwrap();
//! assert!((d.velocities[3][0] - 0.7).abs() < 1e-12);
//! assert!((d.accelerations[5][6] - 2.0).abs() < 1e-9);
//! ```

/// The result type of the joint trajectory module.
type Result<T, E = JointTrajectoryError> = std::result::Result<T, E>;
use crate::joints::JOINT_NAMES;
use crate::trajectory::TimeScale;
use serde::{Deserialize, Serialize};
use thiserror::Error as ThisError;

/// What is wrong with the input of [`joint_derivatives`] or [`JointTrajectory::new`].
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum JointTrajectoryError {
    /// Fewer than 2 samples.
    #[error("need at least 2 samples, got {got}")]
    TooFewSamples {
        /// Samples given.
        got: usize,
    },
    /// Lists of different lengths.
    #[error("{what}: {got} entries for {expected} samples")]
    LengthMismatch {
        /// Which list.
        what: &'static str,
        /// Entries in it.
        got: usize,
        /// Samples.
        expected: usize,
    },
    /// A number that is NaN or infinite.
    #[error("sample {sample}: {what} is not finite ({value})")]
    NonFinite {
        /// Sample index (from 0).
        sample: usize,
        /// Which number (e.g. `"q5"`, `"tau"`).
        what: String,
        /// Its value.
        value: f64,
    },
    /// A time (path time τ or t) not after the previous sample's.
    #[error("sample {sample}: {what} = {value} is not after the previous sample's {previous}")]
    NotIncreasing {
        /// Sample index (from 0).
        sample: usize,
        /// `"tau"` or `"t"`.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The previous sample's.
        previous: f64,
    },
    /// A time from the start beyond a ROS `builtin_interfaces/Duration` (i32 seconds).
    #[error(
        "sample {sample}: time from start {seconds} s does not fit a ROS Duration (int32 seconds)"
    )]
    DurationOverflow {
        /// Sample index.
        sample: usize,
        /// The time from the start, s.
        seconds: f64,
    },
}

/// Joint velocities (rad/s) and accelerations (rad/s²) at each sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JointDerivatives {
    /// q̇ per sample, rad/s.
    pub velocities: Vec<[f64; 7]>,
    /// q̈ per sample, rad/s².
    pub accelerations: Vec<[f64; 7]>,
}

/// Finite-difference weights for derivatives 0..=m at `z` from nodes `x` (Fornberg 1988):
/// `c[j][k]` multiplies f(x_j) in the k-th derivative.
fn fornberg(z: f64, x: &[f64], m: usize) -> Vec<Vec<f64>> {
    let n = x.len();
    let mut c = vec![vec![0.0; m + 1]; n];
    let mut c1 = 1.0;
    let mut c4 = x[0] - z;
    c[0][0] = 1.0;
    for i in 1..n {
        let mn = i.min(m);
        let mut c2 = 1.0;
        let c5 = c4;
        c4 = x[i] - z;
        for j in 0..i {
            let c3 = x[i] - x[j];
            c2 *= c3;
            if j == i - 1 {
                for k in (1..=mn).rev() {
                    c[i][k] = c1 * (k as f64 * c[i - 1][k - 1] - c5 * c[i - 1][k]) / c2;
                }
                c[i][0] = -c1 * c5 * c[i - 1][0] / c2;
            }
            for k in (1..=mn).rev() {
                c[j][k] = (c4 * c[j][k] - k as f64 * c[j][k - 1]) / c3;
            }
            c[j][0] = c4 * c[j][0] / c3;
        }
        c1 = c2;
    }
    c
}

/// The stencil of `width` consecutive samples of `n` most centred on `i`.
fn stencil(i: usize, n: usize, width: usize) -> std::ops::Range<usize> {
    let w = width.min(n);
    let start = i.saturating_sub(w / 2).min(n - w);
    start..start + w
}

/// q̇ and q̈ from q at the samples and their time laws (see the module docs for the scheme,
/// its order and the end treatment). `scales[i]` is the time law at sample i (e.g.
/// `Sample::time_scale`); their τ must be finite and increase strictly.
pub fn joint_derivatives(scales: &[TimeScale], q: &[[f64; 7]]) -> Result<JointDerivatives> {
    let n = q.len();
    if n < 2 {
        return Err(JointTrajectoryError::TooFewSamples { got: n });
    }
    if scales.len() != n {
        return Err(JointTrajectoryError::LengthMismatch {
            what: "time scales",
            got: scales.len(),
            expected: n,
        });
    }
    for (i, s) in scales.iter().enumerate() {
        for (what, value) in [
            ("tau", s.tau),
            ("dtau/dt", s.rate),
            ("d2tau/dt2", s.acceleration),
        ] {
            if !value.is_finite() {
                return Err(JointTrajectoryError::NonFinite {
                    sample: i,
                    what: what.into(),
                    value,
                });
            }
        }
        if i > 0 && !(s.tau > scales[i - 1].tau) {
            return Err(JointTrajectoryError::NotIncreasing {
                sample: i,
                what: "tau",
                value: s.tau,
                previous: scales[i - 1].tau,
            });
        }
    }
    // Unwrapped copies, joint by joint.
    let mut u = q.to_vec();
    for i in 0..n {
        for j in 0..7 {
            if !q[i][j].is_finite() {
                return Err(JointTrajectoryError::NonFinite {
                    sample: i,
                    what: format!("q{}", j + 1),
                    value: q[i][j],
                });
            }
            if i > 0 {
                u[i][j] = crate::trajectory::so3::unwrap_near(q[i][j], u[i - 1][j]);
            }
        }
    }
    let tau: Vec<f64> = scales.iter().map(|s| s.tau).collect();
    let mut velocities = vec![[0.0; 7]; n];
    let mut accelerations = vec![[0.0; 7]; n];
    for i in 0..n {
        let r1 = stencil(i, n, 3);
        let w1 = fornberg(tau[i], &tau[r1.clone()], 1);
        let r2 = stencil(i, n, if i >= 2 && i + 2 < n { 5 } else { 4 });
        let w2 = fornberg(tau[i], &tau[r2.clone()], 2);
        let (rate, acc) = (scales[i].rate, scales[i].acceleration);
        for j in 0..7 {
            let d1: f64 = r1.clone().zip(&w1).map(|(k, w)| w[1] * u[k][j]).sum();
            let d2: f64 = r2.clone().zip(&w2).map(|(k, w)| w[2] * u[k][j]).sum();
            velocities[i][j] = d1 * rate;
            accelerations[i][j] = d2 * rate * rate + d1 * acc;
        }
    }
    Ok(JointDerivatives {
        velocities,
        accelerations,
    })
}

/// The linear map behind q̈ of [`joint_derivatives`]: for each sample i, the first sample
/// of its stencil and the weights c_ik with q̈_i = Σ_k c_ik·u_k (u: the joint unwrapped),
/// i.e. the q″ weights times τ̇² plus the q′ weights times τ̈. `scales` as checked by
/// [`joint_derivatives`] (finite, τ strictly increasing, ≥ 2 samples).
pub(crate) fn acceleration_stencils(scales: &[TimeScale]) -> Vec<(usize, Vec<f64>)> {
    let n = scales.len();
    if n < 2 {
        return Vec::new();
    }
    let tau: Vec<f64> = scales.iter().map(|s| s.tau).collect();
    (0..n)
        .map(|i| {
            let r1 = stencil(i, n, 3);
            let w1 = fornberg(tau[i], &tau[r1.clone()], 1);
            let r2 = stencil(i, n, if i >= 2 && i + 2 < n { 5 } else { 4 });
            let w2 = fornberg(tau[i], &tau[r2.clone()], 2);
            let (rate, acc) = (scales[i].rate, scales[i].acceleration);
            let lo = r1.start.min(r2.start);
            let hi = r1.end.max(r2.end);
            let mut c = vec![0.0; hi - lo];
            for (k, w) in r2.zip(&w2) {
                c[k - lo] += w[2] * rate * rate;
            }
            for (k, w) in r1.zip(&w1) {
                c[k - lo] += w[1] * acc;
            }
            (lo, c)
        })
        .collect()
}

/// q̇ and q̈ by finite differences in t itself (the same stencils as
/// [`joint_derivatives`] with τ = t): for q that is not smooth in the path time τ.
///
/// ```
/// use redres::joint_trajectory::joint_derivatives_in_time;
/// let t = [0.0, 1.0, 2.0, 3.0];
/// let q: Vec<[f64; 7]> = t.iter().map(|&t| [0.5 * t; 7]).collect();
/// let d = joint_derivatives_in_time(&t, &q).unwrap();
/// assert!(d.velocities.iter().all(|v| (v[2] - 0.5).abs() < 1e-15));
/// ```
pub fn joint_derivatives_in_time(t: &[f64], q: &[[f64; 7]]) -> Result<JointDerivatives> {
    let scales: Vec<TimeScale> = t
        .iter()
        .map(|&t| TimeScale {
            tau: t,
            rate: 1.0,
            acceleration: 0.0,
        })
        .collect();
    joint_derivatives(&scales, q)
}

/// `builtin_interfaces/Duration`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, 0..1e9.
    pub nanosec: u32,
}

impl Duration {
    /// The duration nearest to `seconds` (≥ 0), to the nanosecond; `None` if it does not
    /// fit (negative, not finite, or ≥ 2³¹ s).
    #[must_use]
    pub fn from_seconds(seconds: f64) -> Option<Self> {
        let ns = (seconds * 1e9).round();
        if !(ns >= 0.0 && ns < 2f64.powi(31) * 1e9) {
            return None;
        }
        let ns = ns as u64;
        Some(Duration {
            sec: i32::try_from(ns / 1_000_000_000).ok()?,
            nanosec: u32::try_from(ns % 1_000_000_000).ok()?,
        })
    }
}

/// `std_msgs/Header` (stamp zero, frame empty: the trajectory starts when it is sent).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// Time stamp.
    pub stamp: Duration,
    /// Frame id.
    pub frame_id: String,
}

/// `trajectory_msgs/JointTrajectoryPoint`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    /// Joint angles, rad.
    pub positions: Vec<f64>,
    /// Joint velocities, rad/s.
    pub velocities: Vec<f64>,
    /// Joint accelerations, rad/s².
    pub accelerations: Vec<f64>,
    /// Efforts (empty: not planned).
    pub effort: Vec<f64>,
    /// Time from the first sample.
    pub time_from_start: Duration,
}

/// `trajectory_msgs/JointTrajectory`, joints named as in the exported URDF
/// ([`JOINT_NAMES`]).
///
/// ```
/// use redres::joint_trajectory::{joint_derivatives, JointTrajectory};
/// use redres::trajectory::Timing;
/// let t = [0.0, 0.5, 1.0, 1.5];
/// let q: Vec<[f64; 7]> = t.iter().map(|&t| [0.1 * t; 7]).collect();
/// let scales: Vec<_> = t.iter().map(|&t| Timing::AsGiven.scale(0.0, 1.5, t)).collect();
/// let d = joint_derivatives(&scales, &q).unwrap();
/// let jt = JointTrajectory::new(&t, &q, &d).unwrap();
/// let v = serde_json::to_value(&jt).unwrap();
/// assert_eq!(v["joint_names"][4], "joint5");
/// assert_eq!(v["points"][3]["time_from_start"]["sec"], 1);
/// assert_eq!(v["points"][3]["time_from_start"]["nanosec"], 500_000_000);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// Header.
    pub header: Header,
    /// `joint1`..`joint7`.
    pub joint_names: Vec<String>,
    /// One point per sample.
    pub points: Vec<JointTrajectoryPoint>,
}

impl JointTrajectory {
    /// From the sample times `t` (s, strictly increasing; `time_from_start` = t − t₀),
    /// the positions (as written in `trajectory.csv`) and their derivatives.
    pub fn new(t: &[f64], positions: &[[f64; 7]], d: &JointDerivatives) -> Result<Self> {
        let n = t.len();
        if n < 2 {
            return Err(JointTrajectoryError::TooFewSamples { got: n });
        }
        for (what, got) in [
            ("positions", positions.len()),
            ("velocities", d.velocities.len()),
            ("accelerations", d.accelerations.len()),
        ] {
            if got != n {
                return Err(JointTrajectoryError::LengthMismatch {
                    what,
                    got,
                    expected: n,
                });
            }
        }
        let mut points = Vec::with_capacity(n);
        for i in 0..n {
            if !t[i].is_finite() {
                return Err(JointTrajectoryError::NonFinite {
                    sample: i,
                    what: "t".into(),
                    value: t[i],
                });
            }
            if i > 0 && !(t[i] > t[i - 1]) {
                return Err(JointTrajectoryError::NotIncreasing {
                    sample: i,
                    what: "t",
                    value: t[i],
                    previous: t[i - 1],
                });
            }
            let seconds = t[i] - t[0];
            let time_from_start = Duration::from_seconds(seconds)
                .ok_or(JointTrajectoryError::DurationOverflow { sample: i, seconds })?;
            points.push(JointTrajectoryPoint {
                positions: positions[i].to_vec(),
                velocities: d.velocities[i].to_vec(),
                accelerations: d.accelerations[i].to_vec(),
                effort: Vec::new(),
                time_from_start,
            });
        }
        Ok(JointTrajectory {
            header: Header {
                stamp: Duration { sec: 0, nanosec: 0 },
                frame_id: String::new(),
            },
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            points,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fornberg_reproduces_the_classic_stencils() {
        let c = fornberg(0.0, &[-1.0, 0.0, 1.0], 2);
        assert_eq!([c[0][1], c[1][1], c[2][1]], [-0.5, 0.0, 0.5]);
        assert_eq!([c[0][2], c[1][2], c[2][2]], [1.0, -2.0, 1.0]);
        let c = fornberg(0.0, &[0.0, 1.0, 2.0], 1);
        assert_eq!([c[0][1], c[1][1], c[2][1]], [-1.5, 2.0, -0.5]);
    }

    #[test]
    fn acceleration_stencils_give_the_accelerations_of_joint_derivatives() {
        let t: Vec<f64> = (0..9).map(|i| (i as f64 * 0.37).powf(1.3)).collect();
        let scales: Vec<_> = t
            .iter()
            .map(|&x| crate::trajectory::Timing::RestToRest.scale(t[0], t[8], x))
            .collect();
        let q: Vec<[f64; 7]> = t.iter().map(|&t| [t.sin() + 0.3 * t * t; 7]).collect();
        let d = joint_derivatives(&scales, &q).unwrap();
        for (i, (lo, c)) in acceleration_stencils(&scales).iter().enumerate() {
            let a: f64 = c.iter().enumerate().map(|(k, c)| c * q[lo + k][3]).sum();
            assert!((a - d.accelerations[i][3]).abs() < 1e-9, "{i}: {a}");
        }
    }

    #[test]
    fn stencils_stay_inside() {
        assert_eq!(stencil(0, 10, 3), 0..3);
        assert_eq!(stencil(5, 10, 3), 4..7);
        assert_eq!(stencil(9, 10, 3), 7..10);
        assert_eq!(stencil(1, 10, 4), 0..4);
        assert_eq!(stencil(8, 10, 4), 6..10);
        assert_eq!(stencil(4, 10, 5), 2..7);
        assert_eq!(stencil(0, 2, 5), 0..2);
    }
}
