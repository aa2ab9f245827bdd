//! [`RawConfig::validate`]: the raw tables into a [`Plan`].

use super::raw::{RawConfig, RawKind};
use super::trajectory::{resolve_file, trajectory};
use super::{cfg, keys, robot};
use crate::error::Result;
use crate::resolver::{
    BranchChoice, OnlineSettings, QpSettings, ResolverSettings, ResolverSettingsBuilder,
    VelocitySettings,
};
use crate::robot::Robot;
use crate::trajectory::Trajectory;
use serde::Deserialize;
use std::path::PathBuf;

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
