//! Typed errors, by layer. Bad input is an error; outcomes (solver status, degeneracy) are
//! data.
//!
//! Every variant says *what* was wrong and *where* (which number, which field, which
//! waypoint), so the CLI can print it as a single line. The core's errors know no file, TOML
//! key, figure or I/O:
//! - [`KinematicsError`]: the model types and the kinematics (joints, poses, the arm, FK,
//!   IK, the singular sets);
//! - [`crate::robot::RobotError`]: the user's joints on a robot;
//! - [`crate::trajectory::TrajectoryError`]: a path's waypoints, poses and times;
//! - [`crate::resolver::ResolveError`]: settings (named by their Rust fields), the grid, the
//!   DP, the SQP and verification.
//!
//! [`Error`] is the umbrella of the layers above: the config layer reports the core's
//! errors under their TOML keys ([`Error::Config`], [`Error::Setting`]), the plan layer
//! names files ([`Error::Io`], [`Error::InFile`]), the figures their own ([`Error::Figure`]).

pub mod kinematics;

pub use kinematics::KinematicsError;

use crate::resolver::ResolveError;
use std::path::PathBuf;
use thiserror::Error as ThisError;

/// The result type of this crate's upper layers.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in redres: the core's errors, and those of the layers that
/// read files and keys, write outputs and draw figures.
#[derive(Debug, ThisError)]
#[non_exhaustive]
pub enum Error {
    /// The model or the kinematics refused (a pose unreachable, W on the joint-1 axis, a
    /// number not finite, φ outside the feasible set).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The resolver refused or failed (a setting under its Rust field, no admissible φ, a
    /// limit that cannot be kept); boxed, for a small [`Error`].
    #[error(transparent)]
    Resolve(Box<ResolveError>),
    /// A path's poses or times, or a request to a trajectory, are wrong.
    #[error(transparent)]
    Trajectory(crate::trajectory::TrajectoryError),
    /// The input of the joint derivatives or of the ROS joint trajectory is wrong.
    #[error("joint trajectory: {0}")]
    JointTrajectory(#[from] crate::joint_trajectory::JointTrajectoryError),
    /// A time-optimal parameterisation's input is wrong, or it has none.
    #[error("time-optimal timing: {0}")]
    Timing(#[from] crate::time_optimal::TimingError),
    /// The robot model refused (a bad `[robot]` field, a joint outside its limits, a path
    /// that leaves them); boxed because [`crate::robot::RobotError`] can hold an `Error`.
    #[error(transparent)]
    Robot(Box<crate::robot::RobotError>),
    /// No branch of [`BranchChoice::Auto`](crate::resolver::BranchChoice::Auto) gave a
    /// verified path: each branch tried, in order, with its error under its config key
    /// ([`ResolveError::NoFeasibleBranch`] as the config layer reports it).
    #[error("no feasible branch: {}", crate::resolver::error::list_branches(tried))]
    NoFeasibleBranch {
        /// Each branch tried and what stopped it.
        tried: Vec<(crate::ik::Branch, Error)>,
    },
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
    /// A value in the configuration file is out of range ([`ResolveError::InvalidSetting`] under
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
            crate::robot::RobotError::Kinematics(e) => Error::Kinematics(e),
            other => Error::Robot(Box::new(other)),
        }
    }
}

impl From<crate::trajectory::TrajectoryError> for Error {
    fn from(e: crate::trajectory::TrajectoryError) -> Self {
        match e {
            // The model's own error needs no wrapper.
            crate::trajectory::TrajectoryError::Kinematics(e) => Error::Kinematics(e),
            other => Error::Trajectory(other),
        }
    }
}

impl From<ResolveError> for Error {
    fn from(e: ResolveError) -> Self {
        match e {
            // A lower layer's error passes through the resolver unwrapped.
            ResolveError::Kinematics(e) => Error::Kinematics(e),
            ResolveError::Robot(e) => Error::Robot(e),
            ResolveError::Trajectory(e) => e.into(),
            ResolveError::JointTrajectory(e) => Error::JointTrajectory(e),
            other => Error::Resolve(Box::new(other)),
        }
    }
}

#[cfg(feature = "config")]
impl From<crate::urdf_import::UrdfImportError> for Error {
    fn from(e: crate::urdf_import::UrdfImportError) -> Self {
        Error::UrdfImport(Box::new(e))
    }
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
    /// An [`Error::Io`] for `path`.
    #[cfg(any(feature = "config", feature = "plot"))]
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
