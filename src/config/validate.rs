//! [`RawConfig::validate`]: the raw tables into a [`Plan`].

use super::raw::{RawConfig, RawKind, RawWeights};
use super::robot::RobotSpec;
use super::time_optimal::TimeOptimalKeys;
use super::trajectory::{resolve_file, trajectory};
use super::{cfg, keys, robot};
use crate::error::{Error, Result};
use crate::resolver::online::auto::AutoHorizon;
use crate::resolver::{
    BranchChoice, CoarseSettings, OnlineSettings, QpSettings, ResolverSettings,
    ResolverSettingsBuilder, VelocitySettings, Weights,
};
use crate::robot::Robot;
use crate::time_optimal::RetimeSettings;
use crate::trajectory::Trajectory;
use serde::Deserialize;
use std::path::PathBuf;

/// Joint speed and acceleration limits (rad/s, rad/s², θ1..θ7), each optional.
type JointLimits = (Option<[f64; 7]>, Option<[f64; 7]>);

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
    /// With a time-optimal timing: write the output at this rate, Hz (each sample the
    /// exact IK at the interpolated φ); `None`: one row per trajectory sample.
    pub rate_hz: Option<f64>,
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
    /// The path is dense poses given in code ([`RawConfig::with_poses`]), not a file.
    pub poses_given: bool,
    /// Resolver settings. With a time-optimal timing, without the joint speed and
    /// acceleration limits: those are the retiming's ([`Plan::time_optimal`]), and the
    /// path is resolved in its own time.
    pub settings: ResolverSettings,
    /// With `trajectory.timing = "time_optimal"`: what the retiming of the resolved path
    /// keeps ([`crate::time_optimal::retime`]); `None` otherwise.
    pub time_optimal: Option<RetimeSettings>,
    /// Outputs.
    pub output: OutputSettings,
    /// The collision check (`[[obstacles]]`, `[robot] link_radii`, `[collision]`,
    /// `constraints.min_clearance`), when obstacles or a minimum clearance are given;
    /// `None` otherwise (nothing is computed and no output changes).
    pub collision: Option<crate::resolver::ClearanceSettings>,
    /// The link radii of `[robot]` (`link_radii`, else the URDF's `<collision>` geometry,
    /// else the default), with or without a collision check: those of `collision`'s scene
    /// when there is one.
    pub link_radii: crate::collision::LinkRadii,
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

    /// Only the robot and the resolver settings, for a resolver fed pose by pose (e.g.
    /// [`crate::resolver::online::OnlineResolver`]): every table but `[trajectory]` (not
    /// read) and `[output]` is checked as by [`validate`](Self::validate).
    pub fn validate_resolver(self) -> Result<(Robot, ResolverSettings)> {
        let text = self.text.clone();
        self.plan_robot()
            .and_then(|robot| {
                let limits = self.joint_limits()?;
                Ok((robot, self.resolver_settings(limits)?))
            })
            .map_err(|e| keys::config_error(e, text.as_deref()))
    }

    /// `[robot]`, or the robot given in code.
    fn plan_robot(&self) -> Result<Robot> {
        match &self.robot_given {
            None => robot(&self.robot, self.base_dir.as_deref()),
            // `link_radii` is the collision check's, not the robot's: it may go with one.
            Some(_)
                if RobotSpec {
                    link_radii: None,
                    ..self.robot.clone()
                } != RobotSpec::default() =>
            {
                Err(cfg(
                    "robot",
                    "the robot is given twice (as a robot and as a [robot] table): give one",
                ))
            }
            Some(r) => Ok(r.clone()),
        }
    }

    fn validate_inner(mut self) -> Result<Plan> {
        let robot = self.plan_robot()?;
        let text = self.text.clone();
        let text = text.as_deref();
        let Some(tr) = self.trajectory.take() else {
            return Err(Error::Config {
                file: None,
                line: text.map(|t| t.lines().count().max(1)),
                key: "trajectory".into(),
                reason: "the file ends without a [trajectory] table: a config needs the path \
                         (`kind` and `waypoints`, or kind = \"csv\" and `file`)"
                    .into(),
            });
        };
        let table_line = text.and_then(|t| line_of_table(t, "trajectory"));
        let Some(kind) = tr.kind else {
            return Err(Error::Config {
                file: None,
                line: table_line,
                key: "trajectory.kind".into(),
                reason: "missing: linear | cubic_spline | rpy_linear | rpy_cubic_spline | csv"
                    .into(),
            });
        };
        let poses_given = kind == RawKind::Csv && self.poses.is_some();
        let csv_file = (kind == RawKind::Csv && self.poses.is_none())
            .then(|| {
                tr.file
                    .as_deref()
                    .map(|f| resolve_file(self.base_dir.as_deref(), f))
            })
            .flatten();
        let timed_keys = TimeOptimalKeys {
            start_path_speed: tr.start_path_speed,
            end_path_speed: tr.end_path_speed,
            max_tcp_speed: self.constraints.max_tcp_speed,
            max_tcp_angular_speed: self.constraints.max_tcp_angular_speed,
            rate_hz: self.output.rate_hz,
        };
        let (trajectory, samples, at_rows) = trajectory(
            tr,
            kind,
            self.poses.take(),
            table_line,
            self.base_dir.as_deref(),
        )?;
        let (max_joint_speed, max_joint_acceleration) = self.joint_limits()?;
        let seven = |v: &Option<toml::Value>| v.as_ref().is_some_and(toml::Value::is_array);
        let time_optimal = super::time_optimal::settings(
            trajectory.timing(),
            &timed_keys,
            max_joint_speed.map(|v| (v, seven(&self.constraints.max_joint_speed))),
            max_joint_acceleration.map(|v| (v, seven(&self.constraints.max_joint_acceleration))),
            text.and_then(|t| keys::line_of_key(t, "trajectory.timing")),
        )?;
        // A time-optimal timing keeps the joint limits itself: the resolver runs without.
        let resolver_limits = if time_optimal.is_some() {
            (None, None)
        } else {
            (max_joint_speed, max_joint_acceleration)
        };
        let settings = self.resolver_settings(resolver_limits)?;
        let link_radii = self.link_radii()?;
        let collision = self.clearance_settings_with(
            link_radii,
            Some(super::collision::ObstaclePath::of(
                &trajectory,
                kind != RawKind::Csv,
            )),
        )?;
        let o = self.output;
        let output = OutputSettings {
            dir: PathBuf::from(o.dir.unwrap_or_else(|| "out".into())),
            figures: o.figures.unwrap_or(true),
            name: o.name.unwrap_or_else(|| "plan".into()),
            animation: o.animation.unwrap_or(false),
            timings: o.timings.unwrap_or(false),
            rate_hz: timed_keys.rate_hz,
        };
        Ok(Plan {
            robot,
            trajectory,
            samples,
            at_rows,
            csv_file,
            poses_given,
            settings,
            time_optimal,
            output,
            collision,
            link_radii,
        })
    }

    /// `constraints.max_joint_speed` and `max_joint_acceleration`, each a number or 7.
    fn joint_limits(&self) -> Result<JointLimits> {
        let limit = |key: &str, unit: &str, v: &Option<toml::Value>| {
            v.as_ref().map(|v| per_joint(key, unit, v)).transpose()
        };
        Ok((
            limit(
                "constraints.max_joint_speed",
                "rad/s",
                &self.constraints.max_joint_speed,
            )?,
            limit(
                "constraints.max_joint_acceleration",
                "rad/s²",
                &self.constraints.max_joint_acceleration,
            )?,
        ))
    }

    /// Every table of the resolver (`[candidates]`, `[weights]`, `[resolver]`,
    /// `[velocity]`, `[online]`, `[coarse_to_fine]`, `[constraints]`, `[dp]`, `[qp]`) as checked settings, with
    /// these joint speed and acceleration limits.
    fn resolver_settings(
        &self,
        (max_joint_speed, max_joint_acceleration): JointLimits,
    ) -> Result<ResolverSettings> {
        let branch = match &self.candidates.branch {
            None => d_branch(),
            Some(b) => BranchChoice::deserialize(b.clone())
                .map_err(|e| cfg("candidates.branch", e.message().replace('\n', " ")))?,
        };
        let dv = VelocitySettings::default();
        let v = &self.velocity;
        let velocity = VelocitySettings {
            feedback_gain: v.feedback_gain.unwrap_or(dv.feedback_gain),
            null_space_gain: v.null_space_gain.unwrap_or(dv.null_space_gain),
            integrator: v.integrator.unwrap_or(dv.integrator),
            start_phi: v.start_phi,
        };
        let d = ResolverSettingsBuilder::default();
        let (dq, q) = (QpSettings::default(), &self.qp);
        let c = &self.candidates;
        Ok(ResolverSettingsBuilder {
            method: self.resolver.method.unwrap_or_default(),
            velocity,
            online: online_settings(&self.online)?,
            coarse_to_fine: CoarseSettings {
                knots: self.coarse_to_fine.knots.unwrap_or(d.coarse_to_fine.knots),
                max_refinements: self
                    .coarse_to_fine
                    .max_refinements
                    .unwrap_or(d.coarse_to_fine.max_refinements),
            },
            grid: c.count.unwrap_or(d.grid),
            singular_margin: c.singular_margin.unwrap_or(d.singular_margin),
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
            weights: weights(&self.weights),
            hold_theta2: self.constraints.hold_theta2.unwrap_or_default(),
            max_phi_step: self.dp.max_phi_step.unwrap_or(d.max_phi_step),
            qp: QpSettings {
                max_iterations: q.max_iterations.unwrap_or(dq.max_iterations),
                trust_region: q.trust_region.unwrap_or(dq.trust_region),
                tolerance: q.tolerance.unwrap_or(dq.tolerance),
                proximal: q.proximal.unwrap_or(dq.proximal),
                max_joint_speed,
                max_joint_acceleration,
            },
        }
        .build()?)
    }
}

/// The weights of `[weights]` when it gives none: Case 3's (`configs/case3.toml`).
///
/// Every cost term is normalised (unitless weights whose meaning does not depend on the
/// sample count, the arm's size or the path's duration), so one set carries over from one
/// path to another. Case 3's is the tuned one: manipulability first (−0.75 of the cost on
/// Case 3), a joint-travel term small enough not to fight it (0.002: ≈ 0.17; `redres sweep
/// configs/case3.toml --weight travel=…` shows the trade-off) but enough to take the short
/// way, a light φ smoothness (10⁻⁷), θ2 not held. The library's own [`Weights::default`]
/// (travel 1, smoothness 10⁻⁴) is a neutral start for code, not a tuned plan.
pub const DEFAULT_WEIGHTS: Weights = Weights {
    manipulability: 1.0,
    travel: 0.002,
    joint_weights: [1.0; 7],
    theta2_hold: 0.0,
    smoothness: 1e-7,
};

/// `trajectory.samples` when neither `samples` nor `time_step` is given (and the path is
/// not a CSV, which is then sampled at its rows): 1000 steps.
pub const DEFAULT_SAMPLES: usize = 1001;

/// `[online]`: `horizon` an integer (its range checked with the resolver's settings) or
/// `"auto"`, with the `auto_*` keys, which need it.
fn online_settings(o: &super::raw::RawOnline) -> Result<OnlineSettings> {
    let d = OnlineSettings::default();
    let auto_key = [
        o.auto_probe.map(|_| "auto_probe"),
        o.auto_travel.map(|_| "auto_travel"),
        o.auto_omega.map(|_| "auto_omega"),
        o.auto_max_horizon.map(|_| "auto_max_horizon"),
    ]
    .into_iter()
    .flatten()
    .next();
    let horizon = match &o.horizon {
        Some(toml::Value::String(s)) if s == "auto" => None,
        None => Some(d.horizon),
        Some(toml::Value::Integer(h)) => Some(usize::try_from(*h).map_err(|_| {
            cfg(
                "online.horizon",
                format!("{h}: must be an integer ≥ 2 or \"auto\""),
            )
        })?),
        Some(v) => {
            return Err(cfg(
                "online.horizon",
                format!("{v}: must be an integer ≥ 2 or \"auto\""),
            ))
        }
    };
    match (horizon, auto_key) {
        (Some(_), Some(k)) => Err(cfg(format!("online.{k}"), "only with horizon = \"auto\"")),
        (Some(horizon), None) => Ok(OnlineSettings {
            horizon,
            auto: None,
        }),
        (None, _) => {
            let a = AutoHorizon::default();
            Ok(OnlineSettings {
                horizon: d.horizon,
                auto: Some(AutoHorizon {
                    probe: o.auto_probe.unwrap_or(a.probe),
                    travel: o.auto_travel.unwrap_or(a.travel),
                    omega: o.auto_omega.unwrap_or(a.omega),
                    max_horizon: o.auto_max_horizon.unwrap_or(a.max_horizon),
                }),
            })
        }
    }
}

/// `candidates.branch` by default: the library's (GK1, GK2, GK3) = (1, 1, 1).
fn d_branch() -> BranchChoice {
    ResolverSettingsBuilder::default().branch
}

/// `[weights]`, each missing weight from [`DEFAULT_WEIGHTS`].
fn weights(w: &RawWeights) -> Weights {
    let d = DEFAULT_WEIGHTS;
    Weights {
        manipulability: w.manipulability.unwrap_or(d.manipulability),
        travel: w.travel.unwrap_or(d.travel),
        joint_weights: w.joint_weights.unwrap_or(d.joint_weights),
        theta2_hold: w.theta2_hold.unwrap_or(d.theta2_hold),
        smoothness: w.smoothness.unwrap_or(d.smoothness),
    }
}

/// The line of table `name` (its header, or its key for an inline table) in `text`.
fn line_of_table(text: &str, name: &str) -> Option<usize> {
    let root = toml::de::DeTable::parse(text).ok()?;
    let (key, _) = root.get_ref().iter().find(|(k, _)| k.get_ref() == name)?;
    let start = key.span().start.min(text.len());
    Some(
        text.as_bytes()[..start]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1,
    )
}

/// A number or 7 numbers (integers read as numbers) under `key`, in `unit`.
pub(super) fn per_joint(key: &str, unit: &str, v: &toml::Value) -> Result<[f64; 7]> {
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
