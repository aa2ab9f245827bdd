//! TOML configuration of a planning run, in two stages: raw serde structs
//! (`deny_unknown_fields`, so a typo is an error naming the key and line), then
//! [`RawConfig::validate`] into domain types ([`Plan`]).
//!
//! ```toml
//! [robot]
//! geometry = [10.0, 20.0, 30.0, 20.0]      # d1..d4, mm
//! # limits = [[-3.1, 3.1], ...]            # 7 × [min, max], rad (optional)
//!
//! [trajectory]
//! kind = "cubic_spline"                    # or "linear"
//! waypoints = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]
//! duration = 100.0                         # s, knots equally spaced (or give `times`)
//! samples = 1001                          # or time_step = 0.1 (s)
//!
//! [candidates]
//! count = 1440                             # φ grid over (−π, π]
//! singular_margin = 0.05                   # rad
//! min_manipulability = 1.0                 # mm³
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
//! Optional sections `[resolver]` (`method = "position" | "velocity"`), `[velocity]`
//! (`feedback_gain`, `null_space_gain`, `integrator = "heun" | "euler"`, `start_phi`),
//! `[constraints]` (`hold_theta2 = "weighted" | "exact"`, `max_joint_speed`), `[dp]`
//! (`max_phi_step`), `[qp]` (`max_iterations`, `trust_region`, `tolerance`, `proximal`) and
//! `[output]` (`dir`, `figures`, `name`, `animation`) take the defaults of [`ResolverSettings`],
//! [`VelocitySettings`] and [`OutputSettings`] when absent. The velocity method
//! ([`crate::resolver::velocity`]) uses `[candidates]` for its start configuration
//! (grid, margins, branch) and ignores `[dp]`, `[qp]` and `[constraints]`.

use crate::arm::{Arm, Geometry, JointLimit};
use crate::error::{Error, Result};
use crate::ik::Branch;
use crate::resolver::{
    BranchChoice, HoldTheta2, Integrator, Method, QpSettings, ResolverSettings, VelocitySettings,
    Weights,
};
use crate::trajectory::{PathKind, Trajectory, Waypoint};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// `[robot]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRobot {
    /// d1..d4, mm.
    pub geometry: Option<[f64; 4]>,
    /// Seven [min, max] pairs, rad.
    pub limits: Option<Vec<[f64; 2]>>,
}

/// `[trajectory]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTrajectory {
    /// Interpolation.
    pub kind: PathKind,
    /// Pose waypoints `[x, y, z, roll, pitch, yaw]`.
    pub waypoints: Vec<[f64; 6]>,
    /// Knot times, s (one per waypoint); or use `duration`.
    pub times: Option<Vec<f64>>,
    /// Total time, s, knots equally spaced (ignored when `times` is given).
    pub duration: Option<f64>,
    /// Number of samples (≥ 2), ends included; or give `time_step`.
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
    /// mm³.
    pub min_manipulability: f64,
    /// Branch.
    /// `"auto"` or `[g1, g2, g3]` (each 1 or −1); checked in [`RawConfig::validate`] so the
    /// error can say what was expected.
    pub branch: toml::Value,
}

/// `[constraints]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConstraints {
    /// `"weighted"` (default) or `"exact"`.
    pub hold_theta2: Option<String>,
    /// rad/s.
    pub max_joint_speed: Option<f64>,
}

/// `[resolver]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawResolver {
    /// `"position"` (default) or `"velocity"`.
    pub method: Option<String>,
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
    pub integrator: Option<String>,
    /// φ of the start configuration, rad.
    pub start_phi: Option<f64>,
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
    /// Whether to draw the GIF `{name}_arm.gif` (with the figures).
    pub animation: Option<bool>,
}

/// The whole file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawConfig {
    /// `[robot]`.
    pub robot: Option<RawRobot>,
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
    /// Also draw `{name}_arm.gif` (see [`crate::plot::animation`]) when drawing figures.
    pub animation: bool,
}

/// A validated planning run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The arm.
    pub arm: Arm,
    /// The path.
    pub trajectory: Trajectory,
    /// Samples along it.
    pub samples: usize,
    /// Resolver settings.
    pub settings: ResolverSettings,
    /// Outputs.
    pub output: OutputSettings,
}

fn cfg(key: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::Config {
        key: key.into(),
        reason: reason.into(),
    }
}

/// `candidates.branch`: `"auto"` or three signs.
fn parse_branch(v: &toml::Value) -> Result<BranchChoice> {
    let bad = || {
        cfg(
            "candidates.branch",
            format!("{v}: expected \"auto\" or [g1, g2, g3] with each 1 or -1"),
        )
    };
    match v {
        toml::Value::String(w) if w == "auto" => Ok(BranchChoice::Auto),
        toml::Value::Array(a) if a.len() == 3 => {
            let mut s = [0i64; 3];
            for (slot, x) in s.iter_mut().zip(a) {
                *slot = x.as_integer().ok_or_else(bad)?;
            }
            Branch::from_ints(s)
                .map(BranchChoice::Fixed)
                .ok_or_else(bad)
        }
        _ => Err(bad()),
    }
}

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

impl RawConfig {
    /// Parse TOML text; errors give the line and what is wrong in one line.
    pub fn parse(text: &str) -> Result<Self> {
        toml::from_str::<RawConfig>(text).map_err(|e| {
            let msg = e.message().replace('\n', " ");
            match e.span() {
                Some(span) => cfg(format!("line {}", line_of(text, span.start)), msg),
                None => cfg("<file>", msg),
            }
        })
    }

    /// Turn the raw values into a [`Plan`], checking each.
    pub fn validate(self) -> Result<Plan> {
        let robot = self.robot.unwrap_or(RawRobot {
            geometry: None,
            limits: None,
        });
        let geometry = match robot.geometry {
            Some(d) => Geometry::new(d[0], d[1], d[2], d[3])
                .map_err(|e| cfg("robot.geometry", e.to_string()))?,
            None => Geometry::PAPER,
        };
        let mut arm = Arm::new(geometry);
        if let Some(l) = robot.limits {
            if l.len() != 7 {
                return Err(cfg(
                    "robot.limits",
                    format!("need 7 [min, max] pairs, got {}", l.len()),
                ));
            }
            let mut lim = [JointLimit::FREE; 7];
            for (j, [lo, hi]) in l.iter().enumerate() {
                lim[j] = JointLimit::new(j + 1, *lo, *hi)
                    .map_err(|e| cfg(format!("robot.limits[{j}]"), e.to_string()))?;
            }
            arm = arm.with_limits(lim);
        }

        let tr = self.trajectory;
        let n = tr.waypoints.len();
        if n < 2 {
            return Err(cfg(
                "trajectory.waypoints",
                format!("need at least 2 waypoints, got {n}"),
            ));
        }
        let times: Vec<f64> = match (&tr.times, tr.duration) {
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
                t.clone()
            }
            (None, Some(d)) => {
                if !(d.is_finite() && d > 0.0) {
                    return Err(cfg(
                        "trajectory.duration",
                        format!("must be finite and > 0, got {d}"),
                    ));
                }
                (0..n).map(|i| d * i as f64 / (n - 1) as f64).collect()
            }
            (None, None) => return Err(cfg("trajectory", "give `duration` or `times`")),
        };
        for (i, t) in times.iter().enumerate() {
            if i > 0 && !(t > &times[i - 1]) {
                return Err(cfg(
                    format!("trajectory.times[{i}]"),
                    format!("times must increase strictly ({} after {}; duplicate or zero-length segment)", t, times[i - 1]),
                ));
            }
        }
        let waypoints: Vec<Waypoint> = tr
            .waypoints
            .iter()
            .zip(&times)
            .map(|(p, &t)| Waypoint { t, pose: *p })
            .collect();
        let trajectory = Trajectory::new(tr.kind, &waypoints).map_err(|e| match e {
            Error::Waypoint { index, source, .. } => {
                cfg(format!("trajectory.waypoints[{index}]"), source.to_string())
            }
            other => other,
        })?;
        let samples = match (tr.samples, tr.time_step) {
            (Some(_), Some(_)) => {
                return Err(cfg("trajectory", "give `samples` or `time_step`, not both"));
            }
            (None, None) => return Err(cfg("trajectory", "give `samples` or `time_step`")),
            (Some(n), None) => n,
            (None, Some(dt)) => {
                let (t0, t1) = trajectory.time_span();
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(cfg(
                        "trajectory.time_step",
                        format!("must be finite and > 0, got {dt}"),
                    ));
                }
                let steps = ((t1 - t0) / dt - 1e-9).ceil().max(1.0);
                if steps > 1e7 {
                    return Err(cfg(
                        "trajectory.time_step",
                        format!("{dt} s gives more than 10⁷ samples"),
                    ));
                }
                steps as usize + 1
            }
        };
        if samples < 2 {
            return Err(cfg(
                "trajectory.samples",
                format!("need at least 2, got {samples}"),
            ));
        }

        let c = self.candidates;
        let branch = parse_branch(&c.branch)?;
        let hold = match self.constraints.hold_theta2.as_deref() {
            None | Some("weighted") => HoldTheta2::Weighted,
            Some("exact") => HoldTheta2::Exact,
            Some(o) => {
                return Err(cfg(
                    "constraints.hold_theta2",
                    format!("{o:?}: expected \"weighted\" or \"exact\""),
                ))
            }
        };
        let method = match self.resolver.method.as_deref() {
            None | Some("position") => Method::Position,
            Some("velocity") => Method::Velocity,
            Some(o) => {
                return Err(cfg(
                    "resolver.method",
                    format!("{o:?}: expected \"position\" or \"velocity\""),
                ))
            }
        };
        let dv = VelocitySettings::default();
        let integrator = match self.velocity.integrator.as_deref() {
            None => dv.integrator,
            Some("heun") => Integrator::Heun,
            Some("euler") => Integrator::Euler,
            Some(o) => {
                return Err(cfg(
                    "velocity.integrator",
                    format!("{o:?}: expected \"heun\" or \"euler\""),
                ))
            }
        };
        let velocity = VelocitySettings {
            feedback_gain: self.velocity.feedback_gain.unwrap_or(dv.feedback_gain),
            null_space_gain: self.velocity.null_space_gain.unwrap_or(dv.null_space_gain),
            integrator,
            start_phi: self.velocity.start_phi,
        };
        let d = ResolverSettings::default();
        let dq = QpSettings::default();
        let settings = ResolverSettings {
            method,
            velocity,
            grid: c.count,
            singular_margin: c.singular_margin,
            min_manipulability: c.min_manipulability,
            branch,
            weights: self.weights,
            hold_theta2: hold,
            max_phi_step: self.dp.max_phi_step.unwrap_or(d.max_phi_step),
            qp: QpSettings {
                max_iterations: self.qp.max_iterations.unwrap_or(dq.max_iterations),
                trust_region: self.qp.trust_region.unwrap_or(dq.trust_region),
                tolerance: self.qp.tolerance.unwrap_or(dq.tolerance),
                proximal: self.qp.proximal.unwrap_or(dq.proximal),
                max_joint_speed: self.constraints.max_joint_speed,
            },
        };
        settings.validate()?;
        let output = OutputSettings {
            dir: PathBuf::from(self.output.dir.unwrap_or_else(|| "out".into())),
            figures: self.output.figures.unwrap_or(true),
            name: self.output.name.unwrap_or_else(|| "plan".into()),
            animation: self.output.animation.unwrap_or(false),
        };
        Ok(Plan {
            arm,
            trajectory,
            samples,
            settings,
            output,
        })
    }
}

/// Read, parse and validate a config file. Errors name the file.
pub fn load(path: &Path) -> Result<Plan> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    RawConfig::parse(&text)
        .and_then(RawConfig::validate)
        .map_err(|e| match e {
            Error::Config { key, reason } => Error::Config {
                key: format!("{}: {key}", path.display()),
                reason,
            },
            other => other,
        })
}
