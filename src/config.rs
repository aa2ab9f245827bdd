//! TOML configuration of a planning run, in two stages: raw serde structs
//! (`deny_unknown_fields`, so a typo is an error naming the key and line), then
//! [`RawConfig::validate`] into domain types ([`Plan`]).
//!
//! This is the only module that knows the key names. The library below it names Rust
//! fields in its errors ([`Error::InvalidSetting`], e.g. `ResolverSettings::grid`); this
//! module reports them under their key and line ([`Error::Setting`], e.g.
//! `line 17: candidates.count = 0: must be in 8..=1048576`).
//!
//! ```
//! use redres::config::RawConfig;
//! let text = std::fs::read_to_string(
//!     std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case1.toml"),
//! )
//! .unwrap();
//! let plan = RawConfig::parse(&text).unwrap().validate().unwrap();
//! assert_eq!(plan.samples, 201);
//! let bad = RawConfig::parse(&text.replace("count = 1440", "count = 0")).unwrap();
//! let e = bad.validate().unwrap_err().to_string();
//! assert!(e.contains("candidates.count = 0"), "{e}");
//! ```
//!
//! ```toml
//! [robot]
//! geometry = [10.0, 20.0, 30.0, 20.0]      # d1..d4, mm
//! # base = [0, 0, 0, 0, 0, 0]              # frame 0 in the world: x, y, z, roll, pitch, yaw
//! # tool = [0, 0, 0, 0, 0, 0]              # the TCP in frame 7 (at W)
//! # joint_offsets = [0, 0, 0, 0, 0, 0, 0]  # θ_model = direction·θ_user + offset, rad
//! # joint_directions = [1, 1, 1, 1, 1, 1, 1]
//! # limits = [[-3.2, 3.2], "continuous", ...]  # 7 × [min, max] (user joints, rad) or "continuous"
//!
//! [trajectory]
//! kind = "cubic_spline"                    # linear | cubic_spline | rpy_linear | rpy_cubic_spline | csv
//! # file = "path.csv"                      # kind = "csv": t,x,y,z,roll,pitch,yaw or t,r11..r33,x,y,z
//! timing = "as_given"                      # or "rest_to_rest" (at rest at both ends)
//! waypoints = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]
//! duration = 100.0                         # s, knots equally spaced (or give `times`)
//! samples = 1001                          # or time_step = 0.1 (s)
//!
//! [candidates]
//! count = 1440                             # φ grid over (−π, π]
//! singular_margin = 0.05                   # rad
//! min_manipulability_fraction = 0.01       # exclude φ with ω < 1 % of the grid's best ω
//! # min_manipulability = 100.0             # or (and) an absolute floor, mm³
//! branch = [1, 1, 1]                       # or "auto"
//!
//! [weights]
//! manipulability = 1.0
//! travel = 0.1
//! joint_weights = [1, 1, 1, 1, 1, 1, 1]
//! theta2_hold = 0.0
//! smoothness = 1e-6
//! ```
//!
//! Optional sections `[resolver]` (`method = "position" | "velocity" | "online"`),
//! `[velocity]` (`feedback_gain`, `null_space_gain`, `integrator = "heun" | "euler"`,
//! `start_phi`), `[online]` (`horizon`, samples of lookahead, default 50),
//! `[constraints]` (`hold_theta2 = "weighted" | "exact"`, `max_joint_speed`,
//! `max_joint_acceleration`), `[dp]`
//! (`max_phi_step`), `[qp]` (`max_iterations`, `trust_region`, `tolerance`, `proximal`) and
//! `[output]` (`dir`, `figures`, `name`, `animation`, `timings`) take the defaults of [`ResolverSettings`],
//! [`VelocitySettings`] and [`OutputSettings`] when absent. The velocity method
//! ([`crate::resolver::velocity`]) uses `[candidates]` for its start configuration
//! (grid, margins, branch) and ignores `[dp]`, `[qp]` and `[constraints]`.

use crate::error::{Error, Result};
use crate::pose::Pose;
use crate::resolver::{
    BranchChoice, HoldTheta2, Integrator, Method, OnlineSettings, QpSettings, ResolverSettings,
    ResolverSettingsBuilder, VelocitySettings, Weights,
};
use crate::robot::{Robot, RobotError, RobotSpec};
use crate::trajectory::{PathKind, Timing, Trajectory, Waypoint};
use serde::Deserialize;
use std::path::{Path, PathBuf};

mod keys;

pub use keys::key_of_field;

/// `[trajectory] kind`: a [`PathKind`] through TOML waypoints, or `"csv"`: a dense path
/// read from `file` (rows joined by straight lines + slerp).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RawKind {
    /// [`PathKind::Linear`].
    Linear,
    /// [`PathKind::CubicSpline`].
    CubicSpline,
    /// [`PathKind::RpyLinear`].
    RpyLinear,
    /// [`PathKind::RpyCubicSpline`].
    RpyCubicSpline,
    /// Timed poses from a CSV file ([`crate::path_csv`]).
    Csv,
}

/// `[trajectory]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTrajectory {
    /// Interpolation, or `"csv"`.
    pub kind: RawKind,
    /// Pose waypoints of the TCP in the world (not with `kind = "csv"`): 6 numbers
    /// `[x, y, z, roll, pitch, yaw]` or 12 (row-major rotation, then x, y, z; checked to be
    /// a rotation).
    pub waypoints: Option<Vec<Vec<f64>>>,
    /// With `kind = "csv"`: the CSV file, relative to the config file.
    pub file: Option<String>,
    /// `"as_given"` (default) or `"rest_to_rest"` (quintic time law over the whole path).
    pub timing: Option<Timing>,
    /// Knot times, s (one per waypoint); or use `duration`.
    pub times: Option<Vec<f64>>,
    /// Total time, s, knots equally spaced (ignored when `times` is given).
    pub duration: Option<f64>,
    /// Number of samples (≥ 2), ends included; or give `time_step`. With `kind = "csv"`
    /// and neither given, the path is sampled at its rows (`timing = "as_given"` only).
    pub samples: Option<usize>,
    /// Sample spacing, s: the span is divided into ⌈span / time_step⌉ equal steps (so the
    /// spacing is at most this). Exclusive with `samples`.
    pub time_step: Option<f64>,
}

/// `[candidates]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCandidates {
    /// Grid size M.
    pub count: usize,
    /// rad.
    pub singular_margin: f64,
    /// mm³, absolute.
    pub min_manipulability: Option<f64>,
    /// Of ω_ref (scale-free). With neither key, 0.01 of ω_ref.
    pub min_manipulability_fraction: Option<f64>,
    /// `"auto"` or `[g1, g2, g3]` (each 1 or −1), read as a [`BranchChoice`] by
    /// [`RawConfig::validate`] so that the error names the key and says what was expected.
    pub branch: toml::Value,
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
}

/// `[resolver]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawResolver {
    /// `"position"` (default), `"velocity"` or `"online"`.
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
    /// H, samples of lookahead.
    pub horizon: Option<usize>,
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
}

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// `[robot]`: geometry, base, tool, joint conventions, limits (all optional).
    #[serde(default)]
    pub robot: RobotSpec,
    /// `[trajectory]`.
    pub trajectory: RawTrajectory,
    /// `[candidates]`.
    pub candidates: RawCandidates,
    /// `[weights]`.
    pub weights: Weights,
    /// `[resolver]`.
    #[serde(default)]
    pub resolver: RawResolver,
    /// `[velocity]`.
    #[serde(default)]
    pub velocity: RawVelocity,
    /// `[online]`.
    #[serde(default)]
    pub online: RawOnline,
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
    /// The text parsed, to give errors their line.
    #[serde(skip)]
    text: Option<String>,
    /// The directory of the config file (relative `trajectory.file` paths start there).
    #[serde(skip)]
    base_dir: Option<PathBuf>,
}

/// Where and what to write.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputSettings {
    /// Directory for `trajectory.csv`, `summary.json` and the figures.
    pub dir: PathBuf,
    /// Draw the figures.
    pub figures: bool,
    /// Prefix of figure file names.
    pub name: String,
    /// Draw `{name}_arm.gif`, the arm moving along the path (by `plot::animation`; the
    /// caller draws it, independently of `figures`). Off by default: it costs far more
    /// than the other figures.
    pub animation: bool,
    /// Put the wall time of each stage in `summary.json` (`timings`). Off by default: wall
    /// times differ from run to run, and without them the same config gives the same bytes.
    pub timings: bool,
}

/// A validated planning run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The robot: the model arm with base, tool, joint conventions and limits. Waypoints
    /// are TCP poses in the world; the results are the robot's (user) joints.
    pub robot: Robot,
    /// The path.
    pub trajectory: Trajectory,
    /// Samples along it (equally spaced in time), unless `at_rows`.
    pub samples: usize,
    /// Sample at the path's own rows ([`Trajectory::knot_times`]) instead: a CSV path
    /// with neither `samples` nor `time_step` (then `samples` is the row count).
    pub at_rows: bool,
    /// The CSV file the path was read from (`kind = "csv"`), as resolved against the
    /// config's directory; `None` for waypoints.
    pub csv_file: Option<PathBuf>,
    /// Resolver settings.
    pub settings: ResolverSettings,
    /// Outputs.
    pub output: OutputSettings,
}

fn cfg(key: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::Config {
        file: None,
        line: None,
        key: key.into(),
        reason: reason.into(),
    }
}

impl RawConfig {
    /// Parse TOML text; errors give the line, the key and what is wrong in one line.
    pub fn parse(text: &str) -> Result<Self> {
        let mut raw = toml::from_str::<RawConfig>(text).map_err(|e| keys::parse_error(text, &e))?;
        raw.text = Some(text.to_string());
        Ok(raw)
    }

    /// Turn the raw values into a [`Plan`], checking each. Errors name the key (and its
    /// line, when the config was [parsed](Self::parse) from text).
    pub fn validate(self) -> Result<Plan> {
        let text = self.text.clone();
        self.validate_inner()
            .map_err(|e| keys::config_error(e, text.as_deref()))
    }

    fn validate_inner(self) -> Result<Plan> {
        let robot = robot(&self.robot)?;
        let csv_file = (self.trajectory.kind == RawKind::Csv)
            .then(|| {
                self.trajectory
                    .file
                    .as_deref()
                    .map(|f| resolve_file(self.base_dir.as_deref(), f))
            })
            .flatten();
        let (trajectory, samples, at_rows) = trajectory(self.trajectory, self.base_dir.as_deref())?;
        let branch = BranchChoice::deserialize(self.candidates.branch.clone())
            .map_err(|e| cfg("candidates.branch", e.message().replace('\n', " ")))?;
        let dv = VelocitySettings::default();
        let v = self.velocity;
        let velocity = VelocitySettings {
            feedback_gain: v.feedback_gain.unwrap_or(dv.feedback_gain),
            null_space_gain: v.null_space_gain.unwrap_or(dv.null_space_gain),
            integrator: v.integrator.unwrap_or(dv.integrator),
            start_phi: v.start_phi,
        };
        let d = ResolverSettingsBuilder::default();
        let (dq, q) = (QpSettings::default(), self.qp);
        let c = self.candidates;
        let settings = ResolverSettingsBuilder {
            method: self.resolver.method.unwrap_or_default(),
            velocity,
            online: OnlineSettings {
                horizon: self
                    .online
                    .horizon
                    .unwrap_or(OnlineSettings::default().horizon),
            },
            grid: c.count,
            singular_margin: c.singular_margin,
            // Either floor, or both (the higher excludes); with neither, the library's
            // scale-free default.
            min_manipulability: c.min_manipulability.unwrap_or(0.0),
            min_manipulability_fraction: match (c.min_manipulability, c.min_manipulability_fraction)
            {
                (_, Some(f)) => f,
                (Some(_), None) => 0.0,
                (None, None) => d.min_manipulability_fraction,
            },
            branch,
            weights: self.weights,
            hold_theta2: self.constraints.hold_theta2.unwrap_or_default(),
            max_phi_step: self.dp.max_phi_step.unwrap_or(d.max_phi_step),
            qp: QpSettings {
                max_iterations: q.max_iterations.unwrap_or(dq.max_iterations),
                trust_region: q.trust_region.unwrap_or(dq.trust_region),
                tolerance: q.tolerance.unwrap_or(dq.tolerance),
                proximal: q.proximal.unwrap_or(dq.proximal),
                max_joint_speed: self
                    .constraints
                    .max_joint_speed
                    .as_ref()
                    .map(|v| per_joint("constraints.max_joint_speed", "rad/s", v))
                    .transpose()?,
                max_joint_acceleration: self
                    .constraints
                    .max_joint_acceleration
                    .as_ref()
                    .map(|v| per_joint("constraints.max_joint_acceleration", "rad/s²", v))
                    .transpose()?,
            },
        }
        .build()?;
        let o = self.output;
        let output = OutputSettings {
            dir: PathBuf::from(o.dir.unwrap_or_else(|| "out".into())),
            figures: o.figures.unwrap_or(true),
            name: o.name.unwrap_or_else(|| "plan".into()),
            animation: o.animation.unwrap_or(false),
            timings: o.timings.unwrap_or(false),
        };
        Ok(Plan {
            robot,
            trajectory,
            samples,
            at_rows,
            csv_file,
            settings,
            output,
        })
    }
}

/// `[robot]`: the robot, the paper's arm by default. A field's error names its key.
fn robot(spec: &RobotSpec) -> Result<Robot> {
    Robot::from_spec(spec).map_err(robot_error)
}

/// A [`RobotError`] of [`Robot::from_spec`] under the `robot.*` key it concerns.
fn robot_error(e: RobotError) -> Error {
    let key = match &e {
        RobotError::NonFinite { field, index, .. } => format!("robot.{field}[{index}]"),
        RobotError::WrongCount { field, .. } => format!("robot.{field}"),
        RobotError::InvalidDirection { index, .. } => format!("robot.joint_directions[{index}]"),
        RobotError::InvalidLimit { joint, .. } => format!("robot.limits[{}]", joint - 1),
        RobotError::Geometry(_) => "robot.geometry".into(),
        _ => "robot".into(),
    };
    // The message without its own `robot.<field>` prefix: the key says where.
    let text = match &e {
        RobotError::InvalidDirection { value, .. } => {
            format!("{value} is not a direction (1 or -1)")
        }
        _ => e.to_string(),
    };
    let reason = text
        .split_once(": ")
        .filter(|(head, _)| key.starts_with(head))
        .map_or(text.clone(), |(_, rest)| rest.to_string());
    cfg(key, reason)
}

/// A robot file: a TOML with a `[robot]` table (a plan config works too; its other
/// tables are not read). Errors name the file, the key and its line.
///
/// ```
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case1.toml");
/// let robot = redres::config::load_robot(&path).unwrap();
/// assert_eq!(robot, redres::robot::Robot::paper());
/// ```
pub fn load_robot(path: &Path) -> Result<Robot> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_robot(&text).map_err(|e| keys::with_file(e, path))
}

/// [`load_robot`] on text.
pub fn parse_robot(text: &str) -> Result<Robot> {
    #[derive(Deserialize)]
    struct RobotFile {
        robot: Option<RobotSpec>,
    }
    let file = toml::from_str::<RobotFile>(text).map_err(|e| keys::parse_error(text, &e))?;
    let Some(spec) = file.robot else {
        return Err(cfg("robot", "no [robot] table in this file"));
    };
    robot(&spec).map_err(|e| keys::config_error(e, Some(text)))
}

/// One waypoint's pose: 6 numbers (pose vector) or 12 (row-major rotation, then x, y, z,
/// checked as `--pose` checks it), as the pose vector the trajectory interpolates.
fn waypoint_pose(index: usize, v: &[f64]) -> Result<[f64; 6]> {
    let key = format!("trajectory.waypoints[{index}]");
    match v.len() {
        6 => Ok([v[0], v[1], v[2], v[3], v[4], v[5]]),
        12 => {
            let pose = Pose::from_slice(v).map_err(|e| cfg(&key, e.to_string()))?;
            Ok(pose.to_xyz_rpy())
        }
        n => Err(cfg(
            key,
            format!("{n} numbers: a waypoint is 6 (x, y, z, roll, pitch, yaw) or 12 (row-major rotation, then x, y, z)"),
        )),
    }
}

/// A `trajectory.file` path, relative to the config's directory when there is one.
fn resolve_file(base_dir: Option<&Path>, file: &str) -> PathBuf {
    base_dir.map_or_else(|| PathBuf::from(file), |d| d.join(file))
}

/// `[trajectory]`: the path, its sample count and whether to sample at the rows.
fn trajectory(tr: RawTrajectory, base_dir: Option<&Path>) -> Result<(Trajectory, usize, bool)> {
    let timing = tr.timing.unwrap_or_default();
    let trajectory = match tr.kind {
        RawKind::Csv => {
            if tr.waypoints.is_some() || tr.times.is_some() || tr.duration.is_some() {
                return Err(cfg(
                    "trajectory",
                    "kind = \"csv\" takes its poses and times from `file`: no `waypoints`, `times` or `duration`",
                ));
            }
            let Some(file) = tr.file.as_deref() else {
                return Err(cfg("trajectory.file", "kind = \"csv\" needs `file = \"path.csv\"`"));
            };
            csv_path(&resolve_file(base_dir, file))?
        }
        kind => {
            if tr.file.is_some() {
                return Err(cfg("trajectory.file", "`file` is read only with kind = \"csv\""));
            }
            let Some(wps) = tr.waypoints else {
                return Err(cfg("trajectory", "give `waypoints` (or kind = \"csv\" and `file`)"));
            };
            let kind = match kind {
                RawKind::Linear => PathKind::Linear,
                RawKind::CubicSpline => PathKind::CubicSpline,
                RawKind::RpyLinear => PathKind::RpyLinear,
                _ => PathKind::RpyCubicSpline,
            };
            let wps: Vec<[f64; 6]> = wps
                .iter()
                .enumerate()
                .map(|(i, p)| waypoint_pose(i, p))
                .collect::<Result<_>>()?;
            waypoint_path(kind, &wps, tr.times, tr.duration)?
        }
    }
    .with_timing(timing);
    if tr.kind == RawKind::Csv && tr.samples.is_none() && tr.time_step.is_none() {
        if timing != Timing::AsGiven {
            return Err(cfg(
                "trajectory.timing",
                "rest_to_rest re-times the path: give `samples` or `time_step` (rows are sampled as given only)",
            ));
        }
        let rows = trajectory.knot_times().len();
        return Ok((trajectory, rows, true));
    }
    let samples = match (tr.samples, tr.time_step) {
        (Some(_), Some(_)) => {
            return Err(cfg("trajectory", "give `samples` or `time_step`, not both"));
        }
        (None, None) => return Err(cfg("trajectory", "give `samples` or `time_step`")),
        (Some(n), None) => n,
        (None, Some(dt)) => {
            let (t0, t1) = trajectory.time_span();
            if !(dt.is_finite() && dt > 0.0) {
                return Err(setting(
                    "trajectory.time_step",
                    dt,
                    "must be finite and > 0",
                ));
            }
            let steps = ((t1 - t0) / dt - 1e-9).ceil().max(1.0);
            if steps > 1e7 {
                return Err(setting(
                    "trajectory.time_step",
                    dt,
                    "gives more than 10⁷ samples",
                ));
            }
            steps as usize + 1
        }
    };
    if samples < 2 {
        return Err(setting(
            "trajectory.samples",
            samples as f64,
            "need at least 2",
        ));
    }
    Ok((trajectory, samples, false))
}

/// A path of TOML waypoints.
fn waypoint_path(
    kind: PathKind,
    wps: &[[f64; 6]],
    times: Option<Vec<f64>>,
    duration: Option<f64>,
) -> Result<Trajectory> {
    let n = wps.len();
    let times: Vec<f64> = match (times, duration) {
        (Some(_), Some(_)) => {
            return Err(cfg("trajectory", "give `duration` or `times`, not both"));
        }
        (Some(t), None) => {
            if t.len() != n {
                return Err(cfg(
                    "trajectory.times",
                    format!("{} times for {n} waypoints", t.len()),
                ));
            }
            t
        }
        (None, Some(d)) => {
            if !(d.is_finite() && d > 0.0) {
                return Err(setting("trajectory.duration", d, "must be finite and > 0"));
            }
            (0..n)
                .map(|i| d * i as f64 / (n.max(2) - 1) as f64)
                .collect()
        }
        (None, None) => return Err(cfg("trajectory", "give `duration` or `times`")),
    };
    let waypoints: Vec<Waypoint> = wps
        .iter()
        .zip(&times)
        .map(|(p, &t)| Waypoint { t, pose: *p })
        .collect();
    Trajectory::new(kind, &waypoints)
}

/// A dense path from a CSV file; errors name the file and the line (and row).
fn csv_path(path: &Path) -> Result<Trajectory> {
    let in_file = |line: Option<u64>, reason: String| Error::Config {
        file: Some(path.to_path_buf()),
        line: line.map(|l| l as usize),
        key: "trajectory.file".into(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let rows = crate::path_csv::parse(&text).map_err(|e| in_file(None, e.to_string()))?;
    Trajectory::from_poses(&rows.rows).map_err(|e| match &e {
        Error::Trajectory(te) => match te.row() {
            Some(r) => in_file(rows.lines.get(r).copied(), format!("(row {r}): {te}")),
            None => in_file(None, te.to_string()),
        },
        _ => e,
    })
}

/// A number or 7 numbers (integers read as numbers) under `key`, in `unit`.
fn per_joint(key: &str, unit: &str, v: &toml::Value) -> Result<[f64; 7]> {
    let num = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    let wrong = || {
        cfg(
            key,
            format!(
                "expected a number ({unit}, every joint) or 7 numbers (θ1..θ7, `inf` = no limit), got {}",
                v
            ),
        )
    };
    if let Some(x) = num(v) {
        return Ok([x; 7]);
    }
    let a = v.as_array().ok_or_else(wrong)?;
    if a.len() != 7 {
        return Err(wrong());
    }
    let mut out = [0.0; 7];
    for (o, x) in out.iter_mut().zip(a) {
        *o = num(x).ok_or_else(wrong)?;
    }
    Ok(out)
}

fn setting(key: &str, value: f64, expected: &str) -> Error {
    Error::Setting {
        file: None,
        line: None,
        key: key.into(),
        value,
        expected: expected.into(),
    }
}

/// Read, parse and validate a config file. Errors name the file (and the key and line).
///
/// ```
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml");
/// let plan = redres::config::load(&path).unwrap();
/// assert_eq!(plan.samples, 1000);
/// assert_eq!(plan.settings.grid, 1440);
/// let e = redres::config::load(std::path::Path::new("/nonexistent.toml")).unwrap_err();
/// assert!(e.to_string().starts_with("/nonexistent.toml: "));
/// ```
pub fn load(path: &Path) -> Result<Plan> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    RawConfig::parse(&text)
        .and_then(|mut raw| {
            raw.base_dir = path.parent().map(Path::to_path_buf);
            raw.validate()
        })
        .map_err(|e| keys::with_file(e, path))
}

/// Report an error of the library below (naming a Rust field) under its config key, with
/// no line (for errors raised after validation, e.g. by [`crate::plan::run`]).
#[must_use]
pub fn field_error_to_key(e: Error) -> Error {
    keys::config_error(e, None)
}
