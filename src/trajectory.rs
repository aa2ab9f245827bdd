//! Cartesian trajectories: a path through poses, composed with a time law.
//!
//! A [`Trajectory`] is x(t) = path(τ(t)): the path is parametrised by its own time τ (the
//! waypoint or row times), the time law τ(t) ([`Timing`], module [`timing`]) maps the same
//! span onto itself.
//!
//! Path kinds ([`PathKind`], for TOML waypoints `[x, y, z, roll, pitch, yaw]`):
//! - [`PathKind::Linear`]: position on straight lines, orientation along the shortest
//!   rotation between successive waypoints (slerp), constant rates on each segment;
//! - [`PathKind::CubicSpline`]: position by a natural cubic spline, orientation by a C²
//!   rotation spline on SO(3) through every waypoint (a natural cubic spline in the rotation
//!   vectors relative to the first waypoint; see [Construction](#construction));
//! - [`PathKind::RpyCubicSpline`] and [`PathKind::RpyLinear`]: the six numbers interpolated
//!   independently, as the paper does (its Case 3 is `rpy_cubic_spline`): a yaw of 3.0 → −3.0
//!   then turns 6 rad the long way.
//!
//! A dense path from timed poses ([`Trajectory::from_poses`], e.g. rows of a CSV file) is
//! joined like `linear`: straight lines + slerp between rows.
//!
//! Two successive poses a half turn apart (within [`so3::HALF_TURN_TOLERANCE`]) have no
//! shortest rotation; `linear`, `cubic_spline` and dense paths refuse them
//! ([`TrajectoryError::HalfTurn`]): add a pose between them.
//!
//! Each [`Sample`] carries the pose, the linear velocity (mm/s) and the angular velocity
//! (world frame, rad/s) at its time.
//!
//! # Construction
//! `cubic_spline` orientation: R(τ) = R₀ · exp(skew(s(τ))), s the natural cubic spline through
//! s_k = log(R₀ᵀ R_k), each s_k taken as the representative (axis · (angle + 2πm)) closest to
//! s_{k−1}. R is C² because exp is analytic and s is C²; R(τ_k) = R_k to round-off; the
//! angular velocity is ω = R₀ · J_l(s) · ṡ ([`so3::left_jacobian`]). s̈ = 0 at both ends, so
//! ω̇ = 0 at the first waypoint; at the last ω̇ = R₀ · J̇_l(s) · ṡ (quadratic in ω, not 0;
//! `rest_to_rest` makes both ends rest anyway). With two waypoints it is
//! the slerp. It depends on the choice of R₀ (not bi-invariant); distortion grows with the
//! rotation away from R₀.
//!
//! ```
//! use redres::trajectory::{PathKind, Timing, Trajectory, Waypoint};
//! let w = |t, yaw| Waypoint { t, pose: [30.0, 10.0, 10.0, 0.0, 0.0, yaw] };
//! let tr = Trajectory::new(PathKind::Linear, &[w(0.0, 3.0), w(10.0, -3.0)])
//!     .unwrap()
//!     .with_timing(Timing::RestToRest);
//! let s = tr.sample(11).unwrap();
//! // The short way through ±π: 2π − 6 rad about +z, at rest at both ends.
//! assert!(s[5].angular_velocity[2] > 0.0);
//! assert_eq!(s[0].angular_velocity, [0.0; 3]);
//! assert!(s[10].pose.rotation_error(&s[0].pose) > 0.28);
//! ```

mod path;
pub mod so3;
mod spline;
pub mod timing;

pub use timing::{TimeScale, Timing};

use crate::error::kinematics::{check_all_finite, KinematicsError};

/// The result type of the trajectory module.
type Result<T, E = TrajectoryError> = std::result::Result<T, E>;
use crate::pose::Pose;
use path::Path;
use serde::{Deserialize, Serialize};
use thiserror::Error as ThisError;

/// How waypoints are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathKind {
    /// Straight lines in position, the shortest rotation (slerp) in orientation.
    Linear,
    /// Natural cubic spline in position, a C² rotation spline on SO(3) in orientation.
    CubicSpline,
    /// Piecewise linear in each of `[x, y, z, roll, pitch, yaw]` (RPY as numbers).
    RpyLinear,
    /// Natural cubic spline in each of `[x, y, z, roll, pitch, yaw]` (the paper's Case 3).
    RpyCubicSpline,
}

impl PathKind {
    /// The name used in configs (`"linear"`, `"cubic_spline"`, …).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            PathKind::Linear => "linear",
            PathKind::CubicSpline => "cubic_spline",
            PathKind::RpyLinear => "rpy_linear",
            PathKind::RpyCubicSpline => "rpy_cubic_spline",
        }
    }
}

/// A pose waypoint at a time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Waypoint {
    /// Time, s.
    pub t: f64,
    /// `[x, y, z, roll, pitch, yaw]`, mm and rad.
    pub pose: [f64; 6],
}

/// A checked pose at a time (a row of a dense path).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimedPose {
    /// Time, s.
    pub t: f64,
    /// The pose (its rotation is a proper rotation by construction).
    pub pose: Pose,
}

/// One sample of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// `[x, y, z, roll, pitch, yaw]` at `t`: for `rpy_*` kinds the interpolated numbers; for
    /// the others the pose's RPY, unwrapped by 2π along the samples of
    /// [`Trajectory::sample`] (so plots are continuous). [`Sample::pose`] is authoritative.
    pub xyz_rpy: [f64; 6],
    /// Linear velocity of the wrist centre, mm/s, base frame.
    pub linear_velocity: [f64; 3],
    /// Angular velocity of the end-effector frame, rad/s, base (world) frame.
    pub angular_velocity: [f64; 3],
    /// The time law at `t`: path time τ and its derivatives.
    pub time_scale: TimeScale,
    /// The pose.
    pub pose: Pose,
}

/// What is wrong with a path's poses or times, or with a request to it.
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// Two successive poses are a half turn apart: the shortest rotation is ambiguous.
    #[error("poses {from} and {to} (t = {t} s) are a half turn (π rad, within {tol:.0e}) apart: the shortest rotation between them is ambiguous; add a pose between them", tol = so3::HALF_TURN_TOLERANCE)]
    HalfTurn {
        /// Index of the first pose.
        from: usize,
        /// Index of the second pose.
        to: usize,
        /// Time of the second pose, s.
        t: f64,
    },
    /// Fewer than two poses.
    #[error("a path needs at least 2 poses, got {got}")]
    TooFewPoses {
        /// The number given.
        got: usize,
    },
    /// A pose time that is NaN or infinite.
    #[error("pose row {index}: time {t} is not finite")]
    TimeNotFinite {
        /// Row index (from 0).
        index: usize,
        /// The time given.
        t: f64,
    },
    /// A pose time not after the one before it.
    #[error(
        "pose row {index}: time {t} s is not after {previous} s (times must increase strictly)"
    )]
    TimesNotIncreasing {
        /// Row index (from 0).
        index: usize,
        /// Its time, s.
        t: f64,
        /// The time of the row before, s.
        previous: f64,
    },
    /// A time outside the trajectory's span.
    #[error("time {t} s is outside the trajectory's span [{t0}, {t1}] s")]
    OutsideSpan {
        /// The time asked for.
        t: f64,
        /// Start of the span.
        t0: f64,
        /// End of the span.
        t1: f64,
    },
    /// Fewer than two waypoints for a trajectory.
    #[error("need at least 2 waypoints, got {got}")]
    TooFewWaypoints {
        /// The number given.
        got: usize,
    },
    /// Fewer than two samples along a trajectory.
    #[error("need at least 2 samples, got {got}")]
    TooFewSamples {
        /// The number given.
        got: usize,
    },
    /// Times that must increase strictly do not (a duplicate, a zero-length segment or a
    /// step back).
    #[error("{what}[{index}] = {value} after {previous}: times must increase strictly")]
    NotIncreasing {
        /// Which times (`"Waypoint::t"`, `"Sample::t"`).
        what: &'static str,
        /// Position of the offending time.
        index: usize,
        /// The offending time, s.
        value: f64,
        /// The time before it, s.
        previous: f64,
    },
    /// A waypoint (or a sample) of the path failed; `source` says how.
    #[error("waypoint {index} (t = {t:.6} s): {source}")]
    Waypoint {
        /// Waypoint (or sample) index.
        index: usize,
        /// Its time, in seconds.
        t: f64,
        /// What went wrong there.
        source: Box<TrajectoryError>,
    },
    /// A pose or number the model refuses (a non-finite number, not a rotation).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
}

impl TrajectoryError {
    /// The pose (row) the error is about, from 0, if it is about one.
    #[must_use]
    pub fn row(&self) -> Option<usize> {
        match self {
            TrajectoryError::HalfTurn { to, .. } => Some(*to),
            TrajectoryError::TimeNotFinite { index, .. }
            | TrajectoryError::TimesNotIncreasing { index, .. } => Some(*index),
            _ => None,
        }
    }
}

/// A trajectory: a path through poses and a time law.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    kind: PathKind,
    path: Path,
    timing: Timing,
    /// The knots as given (waypoint RPY, or the RPY of the rows).
    waypoints: Vec<Waypoint>,
    span: (f64, f64),
}

impl Trajectory {
    /// A trajectory through `waypoints` (at least 2, times finite and strictly increasing,
    /// poses finite), timed [`Timing::AsGiven`].
    ///
    /// Errors: [`TrajectoryError::TooFewWaypoints`] for the count,
    /// [`KinematicsError::NonFinite`] and [`TrajectoryError::NotIncreasing`] for the times
    /// (`Waypoint::t`; the `config` layer names their keys), [`TrajectoryError::Waypoint`]
    /// naming the waypoint for a bad pose or a half turn to the waypoint before it
    /// ([`TrajectoryError::HalfTurn`]).
    ///
    /// ```
    /// use redres::trajectory::{PathKind, Trajectory, Waypoint};
    /// let w = |t, x| Waypoint { t, pose: [x, 10.0, 10.0, 0.0, 0.0, 0.0] };
    /// let tr = Trajectory::new(PathKind::CubicSpline, &[w(0.0, 30.0), w(1.0, 35.0), w(2.0, 30.0)]).unwrap();
    /// let s = tr.evaluate(1.0).unwrap();
    /// assert!((s.pose.position().x - 35.0).abs() < 1e-12);
    /// ```
    pub fn new(kind: PathKind, waypoints: &[Waypoint]) -> Result<Self> {
        if waypoints.len() < 2 {
            return Err(TrajectoryError::TooFewWaypoints {
                got: waypoints.len(),
            });
        }
        for (i, w) in waypoints.iter().enumerate() {
            check_all_finite("waypoint pose", &w.pose).map_err(|e| TrajectoryError::Waypoint {
                index: i,
                t: w.t,
                source: Box::new(e.into()),
            })?;
            if !w.t.is_finite() {
                return Err(KinematicsError::NonFinite {
                    what: "Waypoint::t",
                    index: i,
                    value: w.t,
                }
                .into());
            }
            if i > 0 && !(w.t > waypoints[i - 1].t) {
                return Err(TrajectoryError::NotIncreasing {
                    what: "Waypoint::t",
                    index: i,
                    value: w.t,
                    previous: waypoints[i - 1].t,
                });
            }
        }
        let times: Vec<f64> = waypoints.iter().map(|w| w.t).collect();
        let values: Vec<[f64; 6]> = waypoints.iter().map(|w| w.pose).collect();
        let timed = || -> Result<Vec<TimedPose>> {
            waypoints
                .iter()
                .map(|w| {
                    Ok(TimedPose {
                        t: w.t,
                        pose: Pose::from_xyz_rpy(w.pose)?,
                    })
                })
                .collect()
        };
        let half_turn = |e: TrajectoryError| match e {
            TrajectoryError::HalfTurn { to, t, .. } => TrajectoryError::Waypoint {
                index: to,
                t,
                source: Box::new(e),
            },
            other => other,
        };
        let path = match kind {
            PathKind::RpyLinear => Path::Rpy(spline::Spline::linear(times, values)),
            PathKind::RpyCubicSpline => Path::Rpy(spline::Spline::natural(times, values)),
            PathKind::Linear => Path::geodesic(timed()?).map_err(half_turn)?,
            PathKind::CubicSpline => Path::spline(&timed()?).map_err(half_turn)?,
        };
        Ok(Trajectory {
            kind,
            path,
            timing: Timing::AsGiven,
            waypoints: waypoints.to_vec(),
            span: (waypoints[0].t, waypoints[waypoints.len() - 1].t),
        })
    }

    /// A dense path through timed poses (e.g. the rows of a CSV file, see
    /// `path_csv`): straight lines + slerp between successive rows, timed
    /// [`Timing::AsGiven`]. At least 2 rows, times finite and strictly increasing, no half
    /// turn between successive rows; errors ([`TrajectoryError`]) name the row (from 0).
    ///
    /// ```
    /// use redres::trajectory::{TimedPose, Trajectory};
    /// use redres::Pose;
    /// let row = |t, x, yaw| TimedPose { t, pose: Pose::from_xyz_rpy([x, 10.0, 10.0, 0.0, 0.0, yaw]).unwrap() };
    /// let tr = Trajectory::from_poses(&[row(0.0, 30.0, 0.0), row(1.0, 31.0, 0.5), row(1.5, 31.0, 0.6)]).unwrap();
    /// let s = tr.evaluate(0.5).unwrap();
    /// assert!((s.pose.position().x - 30.5).abs() < 1e-12);
    /// assert!((s.angular_velocity[2] - 0.5).abs() < 1e-12);
    /// let bad = Trajectory::from_poses(&[row(0.0, 30.0, 0.0), row(0.0, 31.0, 0.5)]);
    /// assert!(bad.unwrap_err().to_string().contains("pose row 1"));
    /// ```
    pub fn from_poses(rows: &[TimedPose]) -> Result<Self> {
        if rows.len() < 2 {
            return Err(TrajectoryError::TooFewPoses { got: rows.len() });
        }
        for (i, r) in rows.iter().enumerate() {
            if !r.t.is_finite() {
                return Err(TrajectoryError::TimeNotFinite { index: i, t: r.t });
            }
            if i > 0 && !(r.t > rows[i - 1].t) {
                return Err(TrajectoryError::TimesNotIncreasing {
                    index: i,
                    t: r.t,
                    previous: rows[i - 1].t,
                });
            }
        }
        let waypoints = rows
            .iter()
            .map(|r| Waypoint {
                t: r.t,
                pose: r.pose.to_xyz_rpy(),
            })
            .collect();
        Ok(Trajectory {
            kind: PathKind::Linear,
            path: Path::geodesic(rows.to_vec())?,
            timing: Timing::AsGiven,
            waypoints,
            span: (rows[0].t, rows[rows.len() - 1].t),
        })
    }

    /// The same path under another time law.
    #[must_use]
    pub fn with_timing(mut self, timing: Timing) -> Self {
        self.timing = timing;
        self
    }

    /// The kind of interpolation (`Linear` for a dense path from poses).
    #[must_use]
    pub fn kind(&self) -> PathKind {
        self.kind
    }

    /// The time law.
    #[must_use]
    pub fn timing(&self) -> Timing {
        self.timing
    }

    /// First and last knot times.
    #[must_use]
    pub fn time_span(&self) -> (f64, f64) {
        self.span
    }

    /// The waypoints (for a dense path: the rows, with the RPY of their rotations). Their
    /// times are path times τ; under [`Timing::RestToRest`] the trajectory passes waypoint
    /// k at the t with τ(t) = t_k.
    #[must_use]
    pub fn waypoints(&self) -> Vec<Waypoint> {
        self.waypoints.clone()
    }

    /// The sample at time `t` (in the span; never clamped).
    pub fn evaluate(&self, t: f64) -> Result<Sample> {
        let (t0, t1) = self.span;
        if !(t >= t0 && t <= t1) {
            return Err(TrajectoryError::OutsideSpan { t, t0, t1 });
        }
        let scale = self.timing.scale(t0, t1, t);
        let p = self.path.evaluate(scale.tau)?;
        let r = scale.rate;
        let v = p.linear_velocity;
        let w = p.angular_velocity;
        Ok(Sample {
            t,
            xyz_rpy: p.xyz_rpy,
            linear_velocity: [v[0] * r, v[1] * r, v[2] * r],
            angular_velocity: [w[0] * r, w[1] * r, w[2] * r],
            time_scale: scale,
            pose: p.pose,
        })
    }

    /// `count` ≥ 2 samples equally spaced in time over the whole span, ends included.
    pub fn sample(&self, count: usize) -> Result<Vec<Sample>> {
        if count < 2 {
            return Err(TrajectoryError::TooFewSamples { got: count });
        }
        let (t0, t1) = self.span;
        let times: Vec<f64> = (0..count)
            .map(|i| {
                if i + 1 == count {
                    t1
                } else {
                    t0 + (t1 - t0) * i as f64 / (count - 1) as f64
                }
            })
            .collect();
        self.samples_at(&times)
    }

    /// The knot times (waypoint or row times, path time τ).
    #[must_use]
    pub fn knot_times(&self) -> Vec<f64> {
        self.waypoints.iter().map(|w| w.t).collect()
    }

    /// Samples at the given times (each in the span, strictly increasing, ≥ 2), e.g.
    /// [`Trajectory::knot_times`] to sample a dense path exactly at its rows under
    /// [`Timing::AsGiven`]. Errors name the sample.
    ///
    /// ```
    /// use redres::trajectory::{PathKind, Trajectory, Waypoint};
    /// let w = |t, x| Waypoint { t, pose: [x, 10.0, 10.0, 0.0, 0.0, 0.0] };
    /// let tr = Trajectory::new(PathKind::Linear, &[w(0.0, 30.0), w(0.5, 31.0), w(2.0, 32.0)]).unwrap();
    /// let s = tr.sample_at(&tr.knot_times()).unwrap();
    /// assert_eq!(s[1].pose.position().x, 31.0);
    /// assert!(tr.sample_at(&[0.0, 0.0]).is_err());
    /// ```
    pub fn sample_at(&self, times: &[f64]) -> Result<Vec<Sample>> {
        if times.len() < 2 {
            return Err(TrajectoryError::TooFewSamples { got: times.len() });
        }
        for (i, w) in times.windows(2).enumerate() {
            if !(w[1] > w[0]) {
                return Err(TrajectoryError::NotIncreasing {
                    what: "sample time",
                    index: i + 1,
                    value: w[1],
                    previous: w[0],
                });
            }
        }
        self.samples_at(times)
    }

    fn samples_at(&self, times: &[f64]) -> Result<Vec<Sample>> {
        let mut out: Vec<Sample> = Vec::with_capacity(times.len());
        for (i, &t) in times.iter().enumerate() {
            let mut s = self.evaluate(t).map_err(|e| TrajectoryError::Waypoint {
                index: i,
                t,
                source: Box::new(e),
            })?;
            if !matches!(self.path, Path::Rpy(_)) {
                if let Some(prev) = out.last() {
                    for c in 3..6 {
                        s.xyz_rpy[c] = so3::unwrap_near(s.xyz_rpy[c], prev.xyz_rpy[c]);
                    }
                }
            }
            out.push(s);
        }
        Ok(out)
    }
}
