//! TOML configuration of a planning run, in two stages: raw serde structs
//! (`deny_unknown_fields`, so a typo is an error naming the key and line), then
//! [`RawConfig::validate`] into domain types ([`Plan`]).
//!
//! This is the only module that knows the key names. The library below it names Rust
//! fields in its errors ([`ResolveError::InvalidSetting`](crate::resolver::ResolveError::InvalidSetting), e.g. `ResolverSettings::grid`); this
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
//! Only `[trajectory]` is required, and in it `kind` and `waypoints` (or `kind = "csv"` and
//! `file`); every other table and key has a default (docs/CONFIG.md lists them all): the
//! paper's arm, knots 1 s apart, [`DEFAULT_SAMPLES`] samples, the library's grid and margins,
//! Case 3's weights ([`DEFAULT_WEIGHTS`], and why). A missing required key is named with
//! the line of its table, a missing `[trajectory]` with the file's last line.
//!
//! Optional sections `[resolver]` (`method = "position" | "velocity" | "online"`),
//! `[velocity]` (`feedback_gain`, `null_space_gain`, `integrator = "heun" | "euler"`,
//! `start_phi`), `[online]` (`horizon`, samples of lookahead, default 50),
//! `[constraints]` (`hold_theta2 = "weighted" | "exact"`, `max_joint_speed`,
//! `max_joint_acceleration`), `[dp]`
//! (`max_phi_step`), `[qp]` (`max_iterations`, `trust_region`, `tolerance`, `proximal`) and
//! `[output]` (`dir`, `figures`, `name`, `animation`, `timings`) take the defaults of [`ResolverSettings`](crate::resolver::ResolverSettings),
//! [`VelocitySettings`](crate::resolver::VelocitySettings) and [`OutputSettings`] when absent. The velocity method
//! ([`crate::resolver::velocity`]) uses `[candidates]` for its start configuration
//! (grid, margins, branch) and ignores `[dp]`, `[qp]` and `[constraints]`.

use crate::error::{Error, Result};
use crate::robot::Robot;
use serde::Deserialize;
use std::path::Path;

mod collision;
mod given;
mod keys;
mod raw;
mod robot;
mod robot_chain;
mod tables;
mod time_optimal;
mod trajectory;
mod validate;

pub use collision::{ObstaclePath, RawCollision, RawObstacle};
pub use given::PathPoses;
pub use keys::key_of_field;
pub use raw::{
    RawCandidates, RawConfig, RawConstraints, RawDp, RawKind, RawOnline, RawOutput, RawQp,
    RawResolver, RawTrajectory, RawVelocity, RawWeights,
};
pub use robot::{
    CalibrationSpec, ChainJointSpec, ChainSpec, ChainToolSpec, Continuous, CorrectionSpec,
    LimitSpec, RobotSpec,
};
pub use tables::{table_of_key, tables};
pub use time_optimal::retime_settings;
pub use validate::{OutputSettings, Plan, DEFAULT_SAMPLES, DEFAULT_WEIGHTS};

fn cfg(key: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::Config {
        file: None,
        line: None,
        key: key.into(),
        reason: reason.into(),
    }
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

/// `[robot]`: the robot, the paper's arm by default, a `urdf` file read relative to `dir`.
/// A field's error names its key.
fn robot(spec: &RobotSpec, dir: Option<&Path>) -> Result<Robot> {
    spec.to_robot_in(dir)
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
    parse_robot_in(&text, path.parent()).map_err(|e| keys::with_file(e, path))
}

/// The robot of a TOML file that is a robot file (`[robot]` alone: any other table is an
/// error naming it) or a whole plan config (then validated as [`load`] does, every
/// table). Stricter than [`load_robot`], which reads `[robot]` and ignores the rest.
///
/// ```
/// let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
/// let robot = redres::config::load_robot_file(&dir.join("configs/case1.toml")).unwrap();
/// assert_eq!(robot, redres::robot::Robot::paper());
/// let e = redres::config::load_robot_file(&dir.join("Cargo.toml")).unwrap_err().to_string();
/// assert!(e.contains(": unknown section (a robot file has only [robot]"), "{e}");
/// ```
pub fn load_robot_file(path: &Path) -> Result<Robot> {
    match robot_file_kind(path)? {
        (true, _) => Ok(load(path)?.robot),
        (false, _) => load_robot(path),
    }
}

/// [`load_robot_file`] and the link radii of the file's `[robot]` table
/// ([`Plan::link_radii`]: `link_radii`, else the URDF's `<collision>` geometry, else the
/// default), what the Python `Arm.from_toml` reads.
///
/// ```
/// let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
/// let (robot, radii) =
///     redres::config::load_robot_file_with_radii(&dir.join("configs/case4.toml")).unwrap();
/// assert_eq!(robot, redres::robot::Robot::paper());
/// assert_eq!(radii, *redres::config::load(&dir.join("configs/case4.toml")).unwrap()
///     .collision.unwrap().scene().radii());
/// ```
pub fn load_robot_file_with_radii(path: &Path) -> Result<(Robot, crate::collision::LinkRadii)> {
    let (is_plan, text) = robot_file_kind(path)?;
    if is_plan {
        let plan = load(path)?;
        return Ok((plan.robot, plan.link_radii));
    }
    let in_file = |e| keys::with_file(keys::config_error(e, Some(&text)), path);
    let spec = robot_spec(&text).map_err(|e| keys::with_file(e, path))?;
    let robot = robot(&spec, path.parent()).map_err(in_file)?;
    let radii = collision::link_radii_of(&spec, path.parent()).map_err(in_file)?;
    Ok((robot, radii))
}

/// Whether the TOML file at `path` is a plan config (it has `[trajectory]`) or a robot
/// file (`[robot]` alone: any other table is an error naming it), and its text.
fn robot_file_kind(path: &Path) -> Result<(bool, String)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let table: toml::Table =
        toml::from_str(&text).map_err(|e| keys::with_file(keys::parse_error(&text, &e), path))?;
    if table.contains_key("trajectory") {
        return Ok((true, text));
    }
    if let Some(k) = table.keys().find(|k| k.as_str() != "robot") {
        return Err(keys::with_file(
            cfg(
                k.as_str(),
                "unknown section (a robot file has only [robot]; a plan config has [trajectory])",
            ),
            path,
        ));
    }
    Ok((false, text))
}

/// [`load_robot`] on text (a `urdf` file relative to the working directory).
pub fn parse_robot(text: &str) -> Result<Robot> {
    parse_robot_in(text, None)
}

/// [`load_robot`] on text, a `urdf` file read relative to `dir`.
fn parse_robot_in(text: &str, dir: Option<&Path>) -> Result<Robot> {
    robot(&robot_spec(text)?, dir).map_err(|e| keys::config_error(e, Some(text)))
}

/// The `[robot]` table of a TOML text.
fn robot_spec(text: &str) -> Result<RobotSpec> {
    #[derive(Deserialize)]
    struct RobotFile {
        robot: Option<RobotSpec>,
    }
    let file = toml::from_str::<RobotFile>(text).map_err(|e| keys::parse_error(text, &e))?;
    file.robot
        .ok_or_else(|| cfg("robot", "no [robot] table in this file"))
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

/// [`field_error_to_key`] of a [`ResolveError::JointRate`](crate::resolver::ResolveError::JointRate), naming beside the shortest uniform
/// duration that keeps the limits the duration of the time-optimal timing of the same
/// path, `time_optimal` s, when it is known.
#[must_use]
pub fn joint_rate_error_to_key(
    e: crate::resolver::ResolveError,
    time_optimal: Option<f64>,
) -> Error {
    keys::joint_rate(e, time_optimal, None)
}

/// Report an error of the library below (naming a Rust field) under its config key, with
/// no line (for errors raised after validation, e.g. by [`crate::plan::run`]).
#[must_use]
pub fn field_error_to_key(e: impl Into<Error>) -> Error {
    keys::config_error(e.into(), None)
}
