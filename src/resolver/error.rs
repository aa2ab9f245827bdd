//! The resolver's errors: a setting out of range (named by its Rust field), a grid too
//! large, no admissible φ, a limit that cannot be kept, a solver that failed. No file, key,
//! figure or I/O variant: the config layer reports these under their TOML keys
//! (`crate::Error::Setting`), the plan layer with their files.

use super::SettingField;
use crate::collision::{CollisionError, Pair};
use crate::error::kinematics::KinematicsError;
use crate::ik::Branch;
use crate::robot::RobotError;
use crate::trajectory::TrajectoryError;
use thiserror::Error as ThisError;

/// Everything the resolver refuses or fails at.
#[derive(Debug, ThisError)]
#[non_exhaustive]
pub enum ResolveError {
    /// A setting outside its range, named by its Rust field (`ResolverSettings::grid`,
    /// `Weights::joint_weights` with `index`). The `config` module reports the same problem
    /// under its TOML key.
    #[error("{field}{} = {value}: {expected}", index_suffix(*index))]
    InvalidSetting {
        /// The field (shown as `Type::field`).
        field: SettingField,
        /// The position in an array field.
        index: Option<usize>,
        /// The value given.
        value: f64,
        /// What the value must be.
        expected: String,
    },
    /// The cost weights are all zero: there is nothing to optimise.
    #[error("all weights are zero: nothing to optimise")]
    AllWeightsZero,
    /// A candidate grid larger than the resolver accepts.
    #[error("{samples} samples × {candidates} candidates × {branches} branch(es) = {cells:.2e} grid cells, more than {max:.0e} (~65 bytes each)")]
    TooManyCells {
        /// Samples N.
        samples: usize,
        /// Candidates per sample M (`ResolverSettings::grid`).
        candidates: usize,
        /// Branches evaluated.
        branches: usize,
        /// N·M·branches.
        cells: f64,
        /// The largest accepted.
        max: f64,
    },
    /// Two inputs that must describe the same samples do not (a library caller mixed the
    /// data of two runs).
    #[error("size mismatch: {what}: expected {expected}, got {got}")]
    SizeMismatch {
        /// What was compared.
        what: &'static str,
        /// The size required.
        expected: usize,
        /// The size given.
        got: usize,
    },
    /// A branch choice that gives no branch to evaluate.
    #[error("the branch choice gives no branch to evaluate")]
    NoBranch,
    /// A combination of settings the chosen method does not support.
    #[error("{what} is not supported: {reason}")]
    Unsupported {
        /// The setting and method.
        what: &'static str,
        /// Why, and what to use instead.
        reason: &'static str,
    },
    /// A sample of the trajectory failed; `source` says how.
    #[error("waypoint {index} (t = {t:.6} s): {source}")]
    Waypoint {
        /// Sample index along the trajectory.
        index: usize,
        /// Its time, in seconds.
        t: f64,
        /// What went wrong there.
        source: Box<ResolveError>,
    },
    /// A trajectory sample has no admissible φ (every candidate excluded).
    #[error("no admissible phi at sample {index} (t = {t:.6} s): {reason}")]
    NoAdmissiblePhi {
        /// Sample index.
        index: usize,
        /// Its time, in seconds.
        t: f64,
        /// Why every candidate was excluded.
        reason: String,
    },
    /// A joint speed or acceleration limit cannot be kept on this path in this time: the
    /// path the resolver picks without the speed and acceleration limits moves `joint` at
    /// `needed` rad/s (or accelerates it at `needed` rad/s², the `ddq` of
    /// `trajectory.csv`), over `allowed`. The same samples over `duration` seconds keep
    /// every speed and acceleration limit (stretching the times by k divides speeds by k
    /// and accelerations by k²; the span is set by the larger of needed / allowed and, for
    /// the accelerations, √(needed / allowed)).
    #[error("joint {joint} needs {needed:.4} {unit} at sample {index} (t = {t:.3} s), over its limit {allowed} {unit} (QpSettings::{field}[{}]): the same path over at least {duration:.4} s keeps every {kept}; with the limit the resolver stopped: {with_limit}", joint - 1, unit = kind.unit(), field = kind.field(), kept = kind.kept())]
    JointRate {
        /// Speed or acceleration.
        kind: RateKind,
        /// The joint (1..=7).
        joint: usize,
        /// The sample where it is largest against its limit (for a speed: the end of that
        /// step).
        index: usize,
        /// Its time, s.
        t: f64,
        /// The speed (rad/s) or |q̈| (rad/s²) needed there.
        needed: f64,
        /// The limit, rad/s or rad/s².
        allowed: f64,
        /// The shortest span over which the unlimited path keeps every speed and
        /// acceleration limit, s.
        duration: f64,
        /// What stopped the resolver with the limit (each branch tried, for `auto`).
        with_limit: Box<ResolveError>,
    },
    /// No branch of [`BranchChoice::Auto`](crate::resolver::BranchChoice::Auto) gave a
    /// verified path: each branch tried, in order, with its own error.
    #[error("no feasible branch: {}", list_branches(tried))]
    NoFeasibleBranch {
        /// Each branch tried and what stopped it.
        tried: Vec<(Branch, ResolveError)>,
    },
    /// The start path handed to the SQP is not admissible at a sample.
    #[error("the start path is not admissible at sample {index}: phi = {phi:.6} rad ({reason})")]
    InadmissibleStart {
        /// Sample index.
        index: usize,
        /// φ of the start path there, rad.
        phi: f64,
        /// Why the cell is excluded.
        reason: &'static str,
    },
    /// A resolved path failed a check it must pass (tracking error, singularity, speed).
    #[error("verification failed at sample {index} (t = {t:.6} s): {reason}")]
    Verification {
        /// Sample index.
        index: usize,
        /// Its time, in seconds.
        t: f64,
        /// The check that failed, with the numbers.
        reason: String,
    },
    /// Coarse-to-fine: a sample of the interpolated path still fails a check after the
    /// coarse knots were refined around it as often as allowed (or down to every sample).
    #[error("coarse-to-fine: sample {index} (t = {t:.6} s) fails a check after {refinements} refinement(s) of the coarse knots ({knots} knots): {reason}")]
    NotRefined {
        /// Sample index (of the fine path).
        index: usize,
        /// Its time, in seconds.
        t: f64,
        /// The check that failed, with the numbers.
        reason: String,
        /// Refinements made.
        refinements: usize,
        /// Coarse knots at the last attempt.
        knots: usize,
    },
    /// The QP solver did not produce a solution.
    #[error("QP solver failed: {status}")]
    Solver {
        /// Solver status and context, as text.
        status: String,
    },
    /// The velocity method could not go on (a pseudo-inverse failed, rates not finite).
    #[error("velocity method: {reason}")]
    Integration {
        /// What failed.
        reason: String,
    },
    /// The kinematics refused (a pose unreachable, W on the joint-1 axis, a non-finite
    /// number).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The robot model refused (a joint outside its limits, a path that leaves them).
    #[error(transparent)]
    Robot(Box<RobotError>),
    /// The exact IK on a calibrated robot's true chain failed at a sample of a path
    /// resolved on its nominal arm (not converged: iterations and residual; or the branch
    /// changed).
    #[error("exact IK on the true chain failed at sample {index} (t = {t:.6} s): {source}")]
    TrueChain {
        /// The sample.
        index: usize,
        /// Its time, s.
        t: f64,
        /// What the robot reported.
        source: Box<RobotError>,
    },
    /// The collision geometry refused (a robot whose link capsules it cannot place, a
    /// pair it has no distance for).
    #[error("collision: {0}")]
    Collision(#[from] CollisionError),
    /// Every candidate φ of sample `index` that passed the other checks is closer than
    /// the minimum clearance; `pair` blocks the best of them (the largest clearance,
    /// `clearance` mm). At sample 0 this is [`ResolveError::StartInCollision`].
    #[error("no collision-free phi at sample {index} (t = {t:.6} s): the best candidate has clearance {clearance:.4} mm < {min} mm, blocked by {pair}")]
    NoCollisionFreePhi {
        /// Sample index.
        index: usize,
        /// Its time, s.
        t: f64,
        /// The pair of the best candidate.
        pair: Pair,
        /// The best candidate's clearance, mm.
        clearance: f64,
        /// The minimum clearance, mm.
        min: f64,
    },
    /// The start pose (sample 0) is in collision at every φ that passed the other checks.
    #[error("the start pose (t = {t:.6} s) is in collision at every phi: the best candidate has clearance {clearance:.4} mm < {min} mm, blocked by {pair}")]
    StartInCollision {
        /// Its time, s.
        t: f64,
        /// The pair of the best candidate.
        pair: Pair,
        /// The best candidate's clearance, mm.
        clearance: f64,
        /// The minimum clearance, mm.
        min: f64,
    },
    /// A pair that no φ moves (the base column O-S or the tool W-TCP against an obstacle,
    /// or against each other) is closer than the minimum clearance at sample `index`: the
    /// path of the TCP (or the base) itself is blocked, whatever φ.
    #[error("sample {index} (t = {t:.6} s): {pair} has clearance {clearance:.4} mm < {min} mm, and no phi moves it (the tool path or the base itself is blocked)")]
    PathBlocked {
        /// Sample index.
        index: usize,
        /// Its time, s.
        t: f64,
        /// The pair.
        pair: Pair,
        /// Its clearance, mm.
        clearance: f64,
        /// The minimum clearance, mm.
        min: f64,
    },
    /// A resolved sample's clearance, recomputed from its joints independently of the
    /// optimiser, is below the minimum.
    #[error("clearance check failed at sample {index} (t = {t:.6} s): {pair} at {clearance:.6} mm < {min} mm")]
    Clearance {
        /// Sample index.
        index: usize,
        /// Its time, s.
        t: f64,
        /// The closest pair.
        pair: Pair,
        /// Its clearance, mm.
        clearance: f64,
        /// The minimum clearance, mm.
        min: f64,
    },
    /// The joint derivatives refused (their samples, their time laws).
    #[error("joint trajectory: {0}")]
    JointTrajectory(#[from] crate::joint_trajectory::JointTrajectoryError),
    /// The trajectory refused (its samples, its times).
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
}

impl From<RobotError> for ResolveError {
    fn from(e: RobotError) -> Self {
        match e {
            // The model's own error needs no wrapper.
            RobotError::Kinematics(e) => ResolveError::Kinematics(e),
            other => ResolveError::Robot(Box::new(other)),
        }
    }
}

/// Which joint rate limit [`ResolveError::JointRate`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RateKind {
    /// The joint speed, rad/s (`QpSettings::max_joint_speed`).
    Speed,
    /// The joint acceleration, rad/s² (`QpSettings::max_joint_acceleration`).
    Acceleration,
}

impl RateKind {
    /// The unit of the rate: `rad/s` or `rad/s²`.
    #[must_use]
    pub fn unit(self) -> &'static str {
        match self {
            RateKind::Speed => "rad/s",
            RateKind::Acceleration => "rad/s²",
        }
    }

    /// The [`crate::resolver::QpSettings`] field of the limit.
    #[must_use]
    pub fn field(self) -> &'static str {
        match self {
            RateKind::Speed => "max_joint_speed",
            RateKind::Acceleration => "max_joint_acceleration",
        }
    }

    /// What the stretched path keeps (the end of the message).
    #[must_use]
    pub fn kept(self) -> &'static str {
        match self {
            RateKind::Speed => "limit",
            RateKind::Acceleration => "speed and acceleration limit",
        }
    }
}

fn index_suffix(index: Option<usize>) -> String {
    index.map_or(String::new(), |i| format!("[{i}]"))
}

/// `(+1,+1,+1): reason; (+1,-1,+1): reason` on one line.
pub(crate) fn list_branches<E: std::fmt::Display>(tried: &[(Branch, E)]) -> String {
    tried
        .iter()
        .map(|(b, e)| format!("{b}: {}", e.to_string().replace('\n', " ")))
        .collect::<Vec<_>>()
        .join("; ")
}

impl ResolveError {
    /// An [`ResolveError::InvalidSetting`] for a scalar field.
    pub(crate) fn setting(field: SettingField, value: f64, expected: impl Into<String>) -> Self {
        ResolveError::InvalidSetting {
            field,
            index: None,
            value,
            expected: expected.into(),
        }
    }
}

/// Check a setting: finite and > 0 (or ≥ 0 with `allow_zero`).
pub(crate) fn check_positive(
    field: SettingField,
    value: f64,
    allow_zero: bool,
) -> Result<(), ResolveError> {
    if value.is_finite() && (value > 0.0 || (allow_zero && value == 0.0)) {
        Ok(())
    } else {
        Err(ResolveError::setting(
            field,
            value,
            if allow_zero {
                "must be finite and ≥ 0"
            } else {
                "must be finite and > 0"
            },
        ))
    }
}

/// The result type of the resolver.
pub(crate) type Result<T, E = ResolveError> = std::result::Result<T, E>;
