//! The raw tables of a config file, as serde reads them (`deny_unknown_fields`).

use super::collision::{RawCollision, RawObstacle};
use super::robot::RobotSpec;
use crate::resolver::{HoldTheta2, Integrator, Method};
use crate::robot::Robot;
use crate::trajectory::{TimedPose, Timing};
use serde::Deserialize;
use std::path::PathBuf;

/// `[trajectory] kind`: a [`PathKind`](crate::trajectory::PathKind) through TOML
/// waypoints, or `"csv"`: a dense path read from `file` (rows joined by straight lines +
/// slerp).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawKind {
    /// [`PathKind::Linear`](crate::trajectory::PathKind::Linear).
    Linear,
    /// [`PathKind::CubicSpline`](crate::trajectory::PathKind::CubicSpline).
    CubicSpline,
    /// [`PathKind::RpyLinear`](crate::trajectory::PathKind::RpyLinear).
    RpyLinear,
    /// [`PathKind::RpyCubicSpline`](crate::trajectory::PathKind::RpyCubicSpline).
    RpyCubicSpline,
    /// Timed poses from a CSV file ([`crate::path_csv`]).
    Csv,
}

/// `[trajectory]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTrajectory {
    /// Interpolation, or `"csv"` (required).
    pub kind: Option<RawKind>,
    /// Pose waypoints of the TCP in the world (not with `kind = "csv"`): 6 numbers
    /// `[x, y, z, roll, pitch, yaw]` or 12 (row-major rotation, then x, y, z; checked to be
    /// a rotation).
    pub waypoints: Option<Vec<Vec<f64>>>,
    /// With `kind = "csv"`: the CSV file, relative to the config file.
    pub file: Option<String>,
    /// `"as_given"` (default), `"rest_to_rest"` (quintic time law over the whole path) or
    /// `"time_optimal"` (the fastest time law within the joint limits of `[constraints]`).
    pub timing: Option<Timing>,
    /// Knot times, s (one per waypoint); or use `duration`. With neither, the knots are
    /// 1 s apart from t = 0.
    pub times: Option<Vec<f64>>,
    /// Total time, s, knots equally spaced (ignored when `times` is given).
    pub duration: Option<f64>,
    /// Number of samples (≥ 2), ends included; or give `time_step`. With neither,
    /// [`DEFAULT_SAMPLES`](super::DEFAULT_SAMPLES); with `kind = "csv"` and neither, the
    /// path is sampled at its rows (`timing = "as_given"` only).
    pub samples: Option<usize>,
    /// Sample spacing, s: the span is divided into ⌈span / time_step⌉ equal steps (so the
    /// spacing is at most this). Exclusive with `samples`.
    pub time_step: Option<f64>,
    /// With `timing = "time_optimal"`: the path speed ṡ at the start (≥ 0, default 0: at
    /// rest; 1: the path's own speed there).
    pub start_path_speed: Option<f64>,
    /// With `timing = "time_optimal"`: ṡ at the end (≥ 0, default 0).
    pub end_path_speed: Option<f64>,
}

/// `[candidates]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCandidates {
    /// Grid size M (default 1440).
    pub count: Option<usize>,
    /// rad (default 0.05).
    pub singular_margin: Option<f64>,
    /// mm³, absolute.
    pub min_manipulability: Option<f64>,
    /// Of ω_ref (scale-free). With neither key, 0.01 of ω_ref.
    pub min_manipulability_fraction: Option<f64>,
    /// `"auto"` or `[g1, g2, g3]` (each 1 or −1; default `[1, 1, 1]`), read as a
    /// [`BranchChoice`](crate::resolver::BranchChoice) by
    /// [`RawConfig::validate`] so that the error names the key and says what was expected.
    pub branch: Option<toml::Value>,
}

/// `[weights]`: each weight defaults to [`DEFAULT_WEIGHTS`](super::DEFAULT_WEIGHTS)'s.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawWeights {
    /// w_ω.
    pub manipulability: Option<f64>,
    /// w_q.
    pub travel: Option<f64>,
    /// W_j, θ1..θ7.
    pub joint_weights: Option<[f64; 7]>,
    /// w_2.
    pub theta2_hold: Option<f64>,
    /// w_φ.
    pub smoothness: Option<f64>,
    /// w_c: the soft clearance cost (needs `[constraints] clearance_band`; default 0, off).
    pub clearance: Option<f64>,
}

/// `[constraints]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConstraints {
    /// `"weighted"` (default) or `"exact"`.
    pub hold_theta2: Option<HoldTheta2>,
    /// rad/s: one number for every joint, or 7 numbers (θ1..θ7; `inf` = no limit), read
    /// by [`RawConfig::validate`] so that a wrong type names the key.
    pub max_joint_speed: Option<toml::Value>,
    /// rad/s²: one number for every joint, or 7 numbers (θ1..θ7; `inf` = no limit), read
    /// like `max_joint_speed`.
    pub max_joint_acceleration: Option<toml::Value>,
    /// mm/s, the TCP's linear speed (`timing = "time_optimal"` only).
    pub max_tcp_speed: Option<f64>,
    /// rad/s, the TCP's angular speed (`timing = "time_optimal"` only).
    pub max_tcp_angular_speed: Option<f64>,
    /// mm: the least clearance of every sample (to the obstacles and between the arm's
    /// non-adjacent links); turns the collision check on (default 0 with obstacles).
    pub min_clearance: Option<f64>,
    /// mm: the soft clearance cost (`[weights] clearance`) rises as the clearance falls
    /// below this band.
    pub clearance_band: Option<f64>,
}

/// `[resolver]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawResolver {
    /// `"position"` (default), `"velocity"`, `"online"` or `"coarse_to_fine"`.
    pub method: Option<Method>,
}

/// `[velocity]`: settings of the velocity method.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVelocity {
    /// k_p, 1/s.
    pub feedback_gain: Option<f64>,
    /// k_ω, rad²/(mm³·s).
    pub null_space_gain: Option<f64>,
    /// `"heun"` (default) or `"euler"`.
    pub integrator: Option<Integrator>,
    /// φ of the start configuration, rad.
    pub start_phi: Option<f64>,
}

/// `[online]`: settings of the online method.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOnline {
    /// H, samples of lookahead, or `"auto"`.
    pub horizon: Option<toml::Value>,
    /// `horizon = "auto"`: the part of the path (its start) the horizon is chosen on.
    pub auto_probe: Option<f64>,
    /// `horizon = "auto"`: the largest joint-travel excess on the probe (fraction).
    pub auto_travel: Option<f64>,
    /// `horizon = "auto"`: the largest mean-ω deviation on the probe (fraction).
    pub auto_omega: Option<f64>,
    /// `horizon = "auto"`: the largest horizon tried.
    pub auto_max_horizon: Option<usize>,
}

/// `[coarse_to_fine]`: settings of the coarse-to-fine method.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCoarseToFine {
    /// R, coarse knots before refinement.
    pub knots: Option<usize>,
    /// Most refinement rounds.
    pub max_refinements: Option<usize>,
}

/// `[dp]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDp {
    /// rad per sample.
    pub max_phi_step: Option<f64>,
}

/// `[qp]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawQp {
    /// SQP iterations.
    pub max_iterations: Option<usize>,
    /// rad.
    pub trust_region: Option<f64>,
    /// rad.
    pub tolerance: Option<f64>,
    /// ρ.
    pub proximal: Option<f64>,
}

/// `[output]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Output directory (relative to the working directory).
    pub dir: Option<String>,
    /// Whether to draw figures.
    pub figures: Option<bool>,
    /// File-name prefix of the figures.
    pub name: Option<String>,
    /// Whether to draw the GIF `{name}_arm.gif` (independent of `figures`).
    pub animation: Option<bool>,
    /// Whether `summary.json` carries the stage wall times.
    pub timings: Option<bool>,
    /// With `timing = "time_optimal"`: resample the output at this rate, Hz.
    pub rate_hz: Option<f64>,
}

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// `[robot]`: geometry, base, tool, joint conventions, limits (all optional).
    #[serde(default)]
    pub robot: RobotSpec,
    /// `[trajectory]` (required).
    pub trajectory: Option<RawTrajectory>,
    /// `[candidates]`.
    #[serde(default)]
    pub candidates: RawCandidates,
    /// `[weights]`.
    #[serde(default)]
    pub weights: RawWeights,
    /// `[resolver]`.
    #[serde(default)]
    pub resolver: RawResolver,
    /// `[velocity]`.
    #[serde(default)]
    pub velocity: RawVelocity,
    /// `[online]`.
    #[serde(default)]
    pub online: RawOnline,
    /// `[coarse_to_fine]`.
    #[serde(default)]
    pub coarse_to_fine: RawCoarseToFine,
    /// `[constraints]`.
    #[serde(default)]
    pub constraints: RawConstraints,
    /// `[dp]`.
    #[serde(default)]
    pub dp: RawDp,
    /// `[qp]`.
    #[serde(default)]
    pub qp: RawQp,
    /// `[output]`.
    #[serde(default)]
    pub output: RawOutput,
    /// `[[obstacles]]`: one table per obstacle (world frame, mm).
    #[serde(default)]
    pub obstacles: Vec<RawObstacle>,
    /// `[collision]`: the self-collision check.
    #[serde(default)]
    pub collision: RawCollision,
    /// The text parsed, to give errors their line.
    #[serde(skip)]
    pub(super) text: Option<String>,
    /// The directory of the config file (relative `trajectory.file` paths start there).
    #[serde(skip)]
    pub(super) base_dir: Option<PathBuf>,
    /// Dense poses given in code ([`RawConfig::with_poses`]), for `kind = "csv"`.
    #[serde(skip)]
    pub(super) poses: Option<Vec<TimedPose>>,
    /// A robot given in code ([`RawConfig::with_robot`]) instead of `[robot]`.
    #[serde(skip)]
    pub(super) robot_given: Option<Robot>,
}
