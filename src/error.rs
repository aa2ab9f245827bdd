//! Typed errors. Bad input is an [`Error`]; outcomes (solver status, degeneracy) are data.
//!
//! Every variant says *what* was wrong and *where* (which number, which field, which
//! waypoint), so the CLI can print it as a single line. The core names Rust fields
//! ([`Error::InvalidSetting`]); only the `config` module speaks of TOML keys
//! ([`Error::Config`], [`Error::Setting`]).

use std::path::PathBuf;
use thiserror::Error as ThisError;

/// The result type of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in redres.
#[derive(Debug, ThisError)]
#[non_exhaustive]
pub enum Error {
    /// A number that must be finite was NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// What the number belongs to (e.g. `"pose"`, `"joints"`).
        what: &'static str,
        /// Its position in that input.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A scalar that must be finite was NaN or infinite.
    #[error("{what} is not finite ({value})")]
    NonFiniteScalar {
        /// What the number is (e.g. `"phi"`).
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A number that must be finite and > 0 is not (a function argument, e.g. a grid step).
    #[error("{what} must be finite and > 0, got {value}")]
    NotPositive {
        /// What the number is.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A list of numbers had the wrong length.
    #[error("{what}: expected {expected} numbers, got {got}")]
    WrongCount {
        /// What the list is.
        what: &'static str,
        /// Accepted length(s), in words.
        expected: &'static str,
        /// The length given.
        got: usize,
    },
    /// A rotation matrix that is not orthonormal or not proper.
    #[error("rotation matrix is not a proper rotation: |RᵀR − I| = {deviation:.3e}, det = {det:.6} (tolerance {tolerance:.0e}, det must be > 0)")]
    NotARotation {
        /// Frobenius norm of RᵀR − I.
        deviation: f64,
        /// Determinant of the matrix.
        det: f64,
        /// The tolerance applied to `deviation`.
        tolerance: f64,
    },
    /// Link lengths that are not finite and strictly positive.
    #[error(
        "invalid geometry: d{index} = {value} (each of d1..d4 must be finite, > 0 and ≤ 1e6 mm)"
    )]
    InvalidGeometry {
        /// 1-based link index (d1..d4).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A joint limit that is not an interval.
    #[error(
        "invalid limits for joint {joint}: min = {min}, max = {max} (need −π ≤ min ≤ max ≤ π)"
    )]
    InvalidLimits {
        /// 1-based joint number.
        joint: usize,
        /// Lower limit given.
        min: f64,
        /// Upper limit given.
        max: f64,
    },
    /// A joint limit in the user's joint space that is not a finite interval min ≤ max
    /// ([`crate::JointLimit::new_any`]).
    #[error("joint {joint}: [{min}, {max}] is not a finite interval min ≤ max")]
    NotAnInterval {
        /// 1-based joint number.
        joint: usize,
        /// Lower bound given.
        min: f64,
        /// Upper bound given.
        max: f64,
    },
    /// The wrist centre W lies on the joint-1 axis: θ1 is undefined (singular condition 3).
    #[error("wrist centre on the joint-1 axis (horizontal distance {radius:.3e} mm): θ1 is undefined (singular condition 3)")]
    OnJoint1Axis {
        /// √(p_x² + p_y²) of the wrist centre, in mm.
        radius: f64,
    },
    /// No φ puts the wrist centre within reach of the arm.
    #[error("position unreachable: |SW| = {sw:.6} mm, reachable |SW| is [{min:.6}, {max:.6}] mm")]
    Unreachable {
        /// Distance shoulder → wrist centre, in mm.
        sw: f64,
        /// Smallest reachable |SW|.
        min: f64,
        /// Largest reachable |SW|.
        max: f64,
    },
    /// φ lies outside the feasible set of this pose.
    #[error("phi = {phi:.6} rad is outside the feasible set {feasible} of this pose")]
    PhiOutOfRange {
        /// The φ asked for (wrapped to (−π, π]).
        phi: f64,
        /// The feasible set, formatted.
        feasible: String,
    },
    /// A setting outside its range, named by its Rust field (`ResolverSettings::grid`,
    /// `Weights::joint_weights` with `index`). The `config` module reports the
    /// same problem as [`Error::Setting`], under its TOML key.
    #[error("{field}{} = {value}: {expected}", index_suffix(*index))]
    InvalidSetting {
        /// The field (shown as `Type::field`).
        field: crate::resolver::SettingField,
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
    /// The configuration file is malformed (syntax, unknown or missing key, wrong type, keys
    /// that exclude each other).
    #[error("config {}{key}: {reason}", location(file, *line))]
    Config {
        /// The file, when read from one.
        file: Option<PathBuf>,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The key (dotted path), or `"<file>"`.
        key: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A value in the configuration file is out of range ([`Error::InvalidSetting`] under
    /// its TOML key).
    #[error("config {}{key} = {value}: {expected}", location(file, *line))]
    Setting {
        /// The file, when read from one.
        file: Option<PathBuf>,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The key (dotted path, with `[i]` for an array element).
        key: String,
        /// The value given.
        value: f64,
        /// What the value must be.
        expected: String,
    },
    /// A combination of settings the chosen method does not support.
    #[error("{what} is not supported: {reason}")]
    Unsupported {
        /// The setting and method.
        what: &'static str,
        /// Why, and what to use instead.
        reason: &'static str,
    },
    /// A waypoint of a trajectory failed; `source` says how.
    #[error("waypoint {index} (t = {t:.6} s): {source}")]
    Waypoint {
        /// Sample index along the trajectory.
        index: usize,
        /// Its time, in seconds.
        t: f64,
        /// What went wrong there.
        source: Box<Error>,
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
        with_limit: Box<Error>,
    },
    /// No branch of [`BranchChoice::Auto`](crate::resolver::BranchChoice::Auto) gave a
    /// verified path: each branch tried, in order, with its own error.
    #[error("no feasible branch: {}", list_branches(tried))]
    NoFeasibleBranch {
        /// Each branch tried and what stopped it.
        tried: Vec<(crate::ik::Branch, Error)>,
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
    /// A path's poses or times, or a request to a trajectory, are wrong.
    #[error("trajectory: {0}")]
    Trajectory(#[from] crate::trajectory::TrajectoryError),
    /// The input of the joint derivatives or of the ROS joint trajectory is wrong.
    #[error("joint trajectory: {0}")]
    JointTrajectory(#[from] crate::joint_trajectory::JointTrajectoryError),
    /// A time-optimal parameterisation's input is wrong, or it has none.
    #[error("time-optimal timing: {0}")]
    Timing(#[from] crate::time_optimal::TimingError),
    /// A figure could not be drawn or encoded.
    #[error("figure {name}: {reason}")]
    Figure {
        /// The figure (file stem or kind).
        name: String,
        /// What failed.
        reason: String,
    },
    /// A value could not be serialised (e.g. `summary.json`).
    #[error("{what}: {source}")]
    Serialize {
        /// What was being written.
        what: &'static str,
        /// The serialiser's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// An input/output failure (reading a config, writing results).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or directory concerned (for outputs: the final name, never a
        /// temporary file).
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A sample of a path failed (e.g. its wrist centre is on the joint-1 axis); `source`
    /// says how.
    #[error("sample {index} (t = {t} s): {source}")]
    AtSample {
        /// Sample index.
        index: usize,
        /// Its time, s.
        t: f64,
        /// What went wrong there.
        source: Box<Error>,
    },
    /// A file read back (a plan's `trajectory.csv` or `summary.json`) is malformed: a
    /// missing column or key, a field that is not a number.
    #[error("{}: {}{reason}", path.display(), location(&None, *line))]
    Malformed {
        /// The file.
        path: PathBuf,
        /// 1-based line, when known.
        line: Option<usize>,
        /// What is wrong.
        reason: String,
    },
    /// Data read from a file failed a check of the library (times that do not increase, a
    /// sample the kinematics reject); `source` says which.
    #[error("{}: {}{source}", path.display(), location(&None, *line))]
    InFile {
        /// The file.
        path: PathBuf,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The library's error.
        source: Box<Error>,
    },
    /// The robot model refused (a bad `[robot]` field, a joint outside its limits, a path
    /// that leaves them); boxed because [`crate::robot::RobotError`] can hold an `Error`.
    #[error(transparent)]
    Robot(Box<crate::robot::RobotError>),
    /// A URDF could not be imported (see [`crate::urdf_import`]).
    #[cfg(feature = "config")]
    #[error(transparent)]
    UrdfImport(Box<crate::urdf_import::UrdfImportError>),
    /// A directory stands where an output file of the set is to go.
    #[error("{}: a directory is in the way of this output file (nothing was written)", path.display())]
    OutputBlocked {
        /// The output file's path.
        path: PathBuf,
    },
}

impl From<crate::robot::RobotError> for Error {
    fn from(e: crate::robot::RobotError) -> Self {
        match e {
            // The model's own error needs no wrapper.
            crate::robot::RobotError::Kinematics(e) => e,
            other => Error::Robot(Box::new(other)),
        }
    }
}

#[cfg(feature = "config")]
impl From<crate::urdf_import::UrdfImportError> for Error {
    fn from(e: crate::urdf_import::UrdfImportError) -> Self {
        Error::UrdfImport(Box::new(e))
    }
}

/// Which joint rate limit [`Error::JointRate`] is about.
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
    pub(crate) fn kept(self) -> &'static str {
        match self {
            RateKind::Speed => "limit",
            RateKind::Acceleration => "speed and acceleration limit",
        }
    }
}

fn index_suffix(index: Option<usize>) -> String {
    index.map_or(String::new(), |i| format!("[{i}]"))
}

fn location(file: &Option<PathBuf>, line: Option<usize>) -> String {
    let mut s = String::new();
    if let Some(f) = file {
        s.push_str(&format!("{}: ", f.display()));
    }
    if let Some(l) = line {
        s.push_str(&format!("line {l}: "));
    }
    s
}

impl Error {
    /// An [`Error::InvalidSetting`] for a scalar field.
    pub(crate) fn setting(
        field: crate::resolver::SettingField,
        value: f64,
        expected: impl Into<String>,
    ) -> Self {
        Error::InvalidSetting {
            field,
            index: None,
            value,
            expected: expected.into(),
        }
    }

    /// An [`Error::Io`] for `path`.
    #[cfg(any(feature = "config", feature = "plot"))]
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// Check a setting: finite and > 0 (or ≥ 0 with `allow_zero`).
pub(crate) fn check_positive(
    field: crate::resolver::SettingField,
    value: f64,
    allow_zero: bool,
) -> Result<()> {
    if value.is_finite() && (value > 0.0 || (allow_zero && value == 0.0)) {
        Ok(())
    } else {
        Err(Error::setting(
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

/// Reject a non-finite scalar.
pub(crate) fn check_finite(what: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFiniteScalar { what, value })
    }
}

/// Reject a slice holding any non-finite number, naming the first.
pub(crate) fn check_all_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(Error::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// `(+1,+1,+1): reason; (+1,-1,+1): reason` on one line.
fn list_branches(tried: &[(crate::ik::Branch, Error)]) -> String {
    tried
        .iter()
        .map(|(b, e)| format!("{b}: {}", e.to_string().replace('\n', " ")))
        .collect::<Vec<_>>()
        .join("; ")
}
