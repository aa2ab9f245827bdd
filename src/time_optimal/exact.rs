//! A resolved path, exact between its samples, and its time-optimal timing.
//!
//! # The path
//! The resolver gives, at each sample k, the path time τ_k, the redundancy angle φ_k and
//! the joints q_k = IK(X(τ_k), φ_k) (exact: FK ≤ 1e-9 mm). Between samples the path is
//! q(s) = IK(X(s), φ(s)), s the path time: X the Cartesian path (the trajectory in its own
//! time, [`Timing::AsGiven`]) and φ(s) the not-a-knot cubic spline through the unwrapped
//! φ_k. So every point of the path, not only the samples, puts the TCP on the path: an
//! output resampled at any time is the IK at the interpolated φ, not interpolated joints.
//!
//! The timing needs q′(s) and q″(s). They are those of the not-a-knot cubic spline per
//! joint ([`JointPath`], [`Ends::NotAKnot`]) through q(s) at a denser grid: each sample
//! interval cut into `subdivisions` pieces (the exact IK at each point, the samples' own
//! q_k at the samples). The spline is checked against the exact IK at the middle of every
//! piece; where it is more than [`INTERPOLATION_TOLERANCE`] rad off, that sample interval
//! is cut twice as fine, up to [`MAX_SUBDIVISIONS`] pieces
//! ([`TimingError::InterpolationTooCoarse`] beyond: more samples are needed). The joint
//! limits are then kept exactly on that spline ([`parameterize_with`], cuts between grid
//! points), whose distance to the exact path is reported
//! ([`Retimed::interpolation_error`]).
//!
//! # TCP limits
//! The TCP follows X(s) exactly, so its linear speed is |dX/ds|·ṡ and its angular speed
//! |ω(s)|·ṡ, with dX/ds and ω(s) the Cartesian path's own velocity in its own time: the
//! optional limits on them are [`RateLimit`]s (kept at the grid points exactly, sampled
//! between them), reported as [`Limit::Rate`](super::Limit::Rate) [`TCP_SPEED`] and
//! [`TCP_ANGULAR_SPEED`].

use super::law::{Limit, PathState, TimeLaw};
use super::spline::{Ends, JointPath};
use super::{limit_curves, parameterize_with, LimitCurves, Limits, RateLimit, TimingError};
use crate::ik::Branch;
use crate::joints::{continue_from, wrap_to_pi, Joints};
use crate::robot::Robot;
use crate::trajectory::{Timing, Trajectory};
use rayon::prelude::*;

/// The largest distance, rad, between the joint spline and the exact IK accepted at the
/// middle of a grid piece before its sample interval is cut finer.
pub const INTERPOLATION_TOLERANCE: f64 = 1e-12;
/// The most pieces a sample interval is cut into.
pub const MAX_SUBDIVISIONS: usize = 256;
/// The largest distance, rad, between a sample's joints and the IK of its pose at its φ.
const EXACT_TOLERANCE: f64 = 1e-9;

/// One resolved sample: its path time, φ and joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knot {
    /// Path time τ (the trajectory's own time), s.
    pub tau: f64,
    /// φ, rad.
    pub phi: f64,
    /// The robot's joints, rad (continuous along the samples).
    pub joints: [f64; 7],
}

/// What a retiming keeps: joint limits, optional TCP limits, and the grid's density.
#[derive(Debug, Clone, PartialEq)]
pub struct RetimeSettings {
    /// Joint speed and acceleration limits (7 each) and the path speeds at the ends
    /// (ṡ = 1: the trajectory's own speed).
    pub limits: Limits,
    /// The TCP's linear speed at most this, mm/s.
    pub max_tcp_speed: Option<f64>,
    /// The TCP's angular speed at most this, rad/s.
    pub max_tcp_angular_speed: Option<f64>,
    /// Grid pieces per sample interval to start with (≥ 1; refined where needed).
    pub subdivisions: usize,
}

impl RetimeSettings {
    /// These joint limits (7 each), at rest at both ends, no TCP limit, 8 pieces per
    /// sample interval.
    #[must_use]
    pub fn new(max_joint_speed: [f64; 7], max_joint_acceleration: [f64; 7]) -> Self {
        RetimeSettings {
            limits: Limits::new(max_joint_speed.to_vec(), max_joint_acceleration.to_vec()),
            max_tcp_speed: None,
            max_tcp_angular_speed: None,
            subdivisions: 8,
        }
    }
}

/// One sample of a retimed path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedSample {
    /// The path state: t, s (the path time), ṡ, s̈.
    pub state: PathState,
    /// φ, rad, wrapped to (−π, π].
    pub phi: f64,
    /// The joints, rad: the exact IK at (X(s), φ(s)) (at a sample: its own joints).
    pub joints: [f64; 7],
    /// q̇ = q′(s)·ṡ, rad/s.
    pub dq: [f64; 7],
    /// q̈ = q′(s)·s̈ + q″(s)·ṡ², rad/s².
    pub ddq: [f64; 7],
    /// |p_FK − p_path|, mm.
    pub pos_err: f64,
    /// Angle of R_FKᵀ R_path, rad.
    pub rot_err: f64,
    /// ω, mm³.
    pub manipulability: f64,
}

/// A resolved path with its time-optimal timing ([`retime`]).
#[derive(Debug, Clone)]
pub struct Retimed {
    robot: Robot,
    trajectory: Trajectory,
    branch: Branch,
    knots: Vec<Knot>,
    /// Index of each sample in the dense grid.
    knot_index: Vec<usize>,
    phi: JointPath,
    /// The joint spline through the dense grid.
    pub path: JointPath,
    /// The time law on the dense grid.
    pub law: TimeLaw,
    /// The settings it keeps.
    pub settings: RetimeSettings,
    /// The largest distance between the joint spline and the exact IK at the middle of a
    /// grid piece, rad.
    pub interpolation_error: f64,
    /// Pieces of each sample interval.
    pub subdivisions: Vec<usize>,
}

/// The exact IK at path time `s` and φ ([`Robot::ik`]: on the true chain of a calibrated
/// robot), the user joints each the representative nearest `seed`; an error if there is
/// none, or one lies outside its limit.
fn exact_ik(
    robot: &Robot,
    trajectory: &Trajectory,
    branch: Branch,
    s: f64,
    phi: f64,
    seed: &[f64; 7],
) -> Result<[f64; 7], TimingError> {
    let fail = |reason: String| TimingError::Ik { s, phi, reason };
    let sample = trajectory.evaluate(s).map_err(|e| fail(e.to_string()))?;
    let seed = Joints::new_unchecked(*seed);
    let sol = robot
        .ik(&sample.pose, phi, branch, Some(&seed))
        .map_err(|e| fail(e.to_string()))?;
    if let crate::robot::Limits::Outside { joint } = sol.limits {
        return Err(TimingError::OutsideJointLimits { s, joint });
    }
    Ok(sol.joints.to_array())
}

/// |dX/ds| (mm per unit s) or, `angular`, |ω(s)| (rad per unit s) of the TCP along the
/// path in its own time; NaN off the path.
fn tcp_rate(trajectory: &Trajectory, s: f64, angular: bool) -> f64 {
    trajectory.evaluate(s).map_or(f64::NAN, |p| {
        let v = if angular {
            p.angular_velocity
        } else {
            p.linear_velocity
        };
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    })
}

/// The TCP limits as rate limits, index [`TCP_SPEED`] and [`TCP_ANGULAR_SPEED`] (+∞: none).
fn tcp_limits<'a>(
    settings: &RetimeSettings,
    speed: &'a dyn Fn(f64) -> f64,
    angular: &'a dyn Fn(f64) -> f64,
) -> [RateLimit<'a>; 2] {
    [
        RateLimit {
            max: settings.max_tcp_speed.unwrap_or(f64::INFINITY),
            rate: speed,
        },
        RateLimit {
            max: settings.max_tcp_angular_speed.unwrap_or(f64::INFINITY),
            rate: angular,
        },
    ]
}

/// The time-optimal timing of the resolved path through `knots` (at least 2, τ strictly
/// increasing; the joints exact) of `robot` along `trajectory` (its own time is used
/// whatever its timing), branch `branch`, under `settings`. See the module docs.
pub fn retime(
    robot: &Robot,
    trajectory: &Trajectory,
    branch: Branch,
    knots: &[Knot],
    settings: &RetimeSettings,
) -> Result<Retimed, TimingError> {
    let trajectory = trajectory.clone().with_timing(Timing::AsGiven);
    settings.limits.validate(7)?;
    if knots.len() < 2 {
        return Err(TimingError::TooFewSamples { got: knots.len() });
    }
    let tau: Vec<f64> = knots.iter().map(|k| k.tau).collect();
    let mut phi_u: Vec<[f64; 1]> = Vec::with_capacity(knots.len());
    for k in knots {
        let v = phi_u.last().map_or(k.phi, |p| continue_from(k.phi, p[0]));
        phi_u.push([v]);
    }
    let phi = JointPath::with_ends(&tau, &phi_u, Ends::NotAKnot)?;
    let mut parts = vec![settings.subdivisions.max(1); knots.len() - 1];
    let (path, knot_index, interpolation_error) = loop {
        let dense = dense_path(robot, &trajectory, branch, knots, &phi, &parts)?;
        let (path, knot_index, errors) = dense;
        let worst = errors.iter().copied().fold(0.0, f64::max);
        if worst <= INTERPOLATION_TOLERANCE {
            break (path, knot_index, worst);
        }
        for (k, &e) in errors.iter().enumerate() {
            if e > INTERPOLATION_TOLERANCE {
                if parts[k] >= MAX_SUBDIVISIONS {
                    return Err(TimingError::InterpolationTooCoarse {
                        s: tau[k],
                        error: e,
                        subdivisions: parts[k],
                    });
                }
                parts[k] = (parts[k] * 2).min(MAX_SUBDIVISIONS);
            }
        }
    };
    let law = {
        let (speed, angular) = (
            |s: f64| tcp_rate(&trajectory, s, false),
            |s: f64| tcp_rate(&trajectory, s, true),
        );
        parameterize_with(
            &path,
            &settings.limits,
            &tcp_limits(settings, &speed, &angular),
            path.knots(),
        )?
    };
    Ok(Retimed {
        robot: robot.clone(),
        trajectory,
        branch,
        knots: knots.to_vec(),
        knot_index,
        phi,
        path,
        law,
        settings: settings.clone(),
        interpolation_error,
        subdivisions: parts,
    })
}

/// The joint spline through the exact IK on the grid of `parts` pieces per sample
/// interval, the index of each sample in it, and the largest distance between the spline
/// and the exact IK at the middle of a piece, per sample interval.
fn dense_path(
    robot: &Robot,
    trajectory: &Trajectory,
    branch: Branch,
    knots: &[Knot],
    phi: &JointPath,
    parts: &[usize],
) -> Result<(JointPath, Vec<usize>, Vec<f64>), TimingError> {
    let mut s = Vec::new();
    let mut owner = Vec::new();
    let mut knot_index = Vec::with_capacity(knots.len());
    for (k, w) in knots.windows(2).enumerate() {
        knot_index.push(s.len());
        for i in 0..parts[k] {
            s.push(w[0].tau + (w[1].tau - w[0].tau) * i as f64 / parts[k] as f64);
            owner.push(k);
        }
    }
    knot_index.push(s.len());
    s.push(knots[knots.len() - 1].tau);
    // Each point on its own (in parallel), its representatives nearest the straight line
    // between the two samples around it; at a sample, its own joints (checked).
    let q: Vec<Result<[f64; 7], TimingError>> = s
        .par_iter()
        .enumerate()
        .map(|(i, &si)| {
            let k = owner.get(i).copied().unwrap_or(knots.len() - 2);
            let (a, b) = (&knots[k], &knots[k + 1]);
            let f = ((si - a.tau) / (b.tau - a.tau)).clamp(0.0, 1.0);
            let seed: [f64; 7] =
                std::array::from_fn(|j| a.joints[j] + f * (b.joints[j] - a.joints[j]));
            let joints = exact_ik(robot, trajectory, branch, si, phi.evaluate(si).q[0], &seed)?;
            match knot_index.binary_search(&i) {
                Ok(n) => {
                    let own = knots[n].joints;
                    let deviation = (0..7)
                        .map(|j| (joints[j] - own[j]).abs())
                        .fold(0.0, f64::max);
                    if !(deviation <= EXACT_TOLERANCE) {
                        return Err(TimingError::NotExact {
                            index: n,
                            deviation,
                        });
                    }
                    Ok(own)
                }
                Err(_) => Ok(joints),
            }
        })
        .collect();
    let q: Vec<[f64; 7]> = q.into_iter().collect::<Result<_, _>>()?;
    let path = JointPath::with_ends(&s, &q, Ends::NotAKnot)?;
    let mids: Vec<f64> = s.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let errors: Vec<Result<f64, TimingError>> = mids
        .par_iter()
        .map(|&m| {
            let spline = path.evaluate(m).q;
            let seed: [f64; 7] = std::array::from_fn(|j| spline[j]);
            let exact = exact_ik(robot, trajectory, branch, m, phi.evaluate(m).q[0], &seed)?;
            Ok((0..7)
                .map(|j| (exact[j] - spline[j]).abs())
                .fold(0.0, f64::max))
        })
        .collect();
    let mut per_interval = vec![0.0f64; knots.len() - 1];
    for (piece, e) in errors.into_iter().enumerate() {
        let k = owner[piece];
        per_interval[k] = per_interval[k].max(e?);
    }
    Ok((path, knot_index, per_interval))
}

/// [`Limit::Rate`](super::Limit::Rate) `index` of a [`retime`]: 0 the TCP's speed, 1 its
/// angular speed.
pub const TCP_SPEED: usize = 0;
/// See [`TCP_SPEED`].
pub const TCP_ANGULAR_SPEED: usize = 1;

/// A limit is active on a stage when its usage is at least this (within 1 %).
pub const ACTIVE: f64 = 0.99;

/// A limit of a [`retime`] in words: `joint 5 speed`, `joint 2 acceleration`, `tcp speed`,
/// `tcp angular speed`.
#[must_use]
pub fn limit_name(limit: Limit) -> String {
    match limit {
        Limit::Speed { joint } => format!("joint {joint} speed"),
        Limit::Acceleration { joint } => format!("joint {joint} acceleration"),
        Limit::Rate { index } if index == TCP_SPEED => "tcp speed".into(),
        Limit::Rate { .. } => "tcp angular speed".into(),
    }
}

impl Retimed {
    /// The duration, s.
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.law.duration()
    }

    /// The resolved samples with their new times: each sample's own joints and φ, q̇ and
    /// q̈ of the time law there (at a grid point, s̈ of the stage after it; at the end, of
    /// the last stage).
    pub fn at_samples(&self) -> Vec<TimedSample> {
        let last = self.law.sddot.len() - 1;
        self.knots
            .par_iter()
            .zip(&self.knot_index)
            .map(|(k, &i)| {
                let state = PathState {
                    t: self.law.t[i],
                    s: self.law.s[i],
                    sdot: self.law.sdot[i],
                    sddot: self.law.sddot[i.min(last)],
                };
                self.timed(state, k.joints, wrap_to_pi(k.phi))
            })
            .collect()
    }

    /// The path at `rate_hz` (finite, > 0): t = 0, 1/rate_hz, 2/rate_hz, … and the
    /// duration (the last step shorter), each sample the exact IK at the interpolated φ.
    pub fn resample(&self, rate_hz: f64) -> Result<Vec<TimedSample>, TimingError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(TimingError::InvalidRate { value: rate_hz });
        }
        self.law
            .resample(1.0 / rate_hz)
            .par_iter()
            .map(|&state| self.sample(state))
            .collect()
    }

    /// The sample at a path state: the exact IK at (X(s), φ(s)), the representatives
    /// nearest the joint spline.
    pub fn sample(&self, state: PathState) -> Result<TimedSample, TimingError> {
        let phi = self.phi.evaluate(state.s).q[0];
        let spline = self.path.evaluate(state.s).q;
        let seed: [f64; 7] = std::array::from_fn(|j| spline[j]);
        let joints = exact_ik(
            &self.robot,
            &self.trajectory,
            self.branch,
            state.s,
            phi,
            &seed,
        )?;
        Ok(self.timed(state, joints, wrap_to_pi(phi)))
    }

    fn timed(&self, state: PathState, joints: [f64; 7], phi: f64) -> TimedSample {
        let js = self.path.joint_state(state);
        let q = Joints::new_unchecked(joints);
        let (pos_err, rot_err) = match self.trajectory.evaluate(state.s) {
            Ok(p) => {
                let tcp = self.robot.fk(&q).tcp;
                (tcp.position_error(&p.pose), tcp.rotation_error(&p.pose))
            }
            Err(_) => (f64::NAN, f64::NAN),
        };
        TimedSample {
            state,
            phi,
            joints,
            dq: std::array::from_fn(|j| js.dq[j]),
            ddq: std::array::from_fn(|j| js.ddq[j]),
            pos_err,
            rot_err,
            manipulability: self.robot.dexterity(&q).manipulability,
        }
    }

    /// The limit curves ([`limit_curves`]) of the path at each grid point, with the TCP
    /// limits (those not given: +∞).
    pub fn limit_curves(&self) -> Result<LimitCurves, TimingError> {
        let (speed, angular) = (
            |s: f64| tcp_rate(&self.trajectory, s, false),
            |s: f64| tcp_rate(&self.trajectory, s, true),
        );
        let rates = tcp_limits(&self.settings, &speed, &angular);
        limit_curves(&self.path, &self.settings.limits, &rates, &self.law.s)
    }

    /// The shortest duration of the same path at a constant path speed (a uniform
    /// slow-down of the trajectory's own timing, not at rest at the ends) that keeps every
    /// limit at the grid points.
    #[must_use]
    pub fn uniform_duration(&self) -> f64 {
        let l = &self.settings.limits;
        let mut k = 0.0f64;
        for &s in self.path.knots() {
            let p = self.path.evaluate(s);
            for j in 0..7 {
                k = k.max(p.dq[j].abs() / l.max_joint_speed[j]);
                k = k.max((p.ddq[j].abs() / l.max_joint_acceleration[j]).sqrt());
            }
            if let Ok(x) = self.trajectory.evaluate(s) {
                let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                if let Some(v) = self.settings.max_tcp_speed {
                    k = k.max(norm(x.linear_velocity) / v);
                }
                if let Some(w) = self.settings.max_tcp_angular_speed {
                    k = k.max(norm(x.angular_velocity) / w);
                }
            }
        }
        let knots = self.path.knots();
        (knots[knots.len() - 1] - knots[0]) * k
    }
}
