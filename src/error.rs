//! Typed errors. Bad input is an [`Error`]; outcomes (solver status, degeneracy) are data.
//!
//! Every variant says *what* was wrong and *where* (which number, which key, which
//! waypoint), so the CLI can print it as a single line.

use thiserror::Error as ThisError;

/// The result type of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong in redres.
#[derive(Debug, Clone, PartialEq, ThisError)]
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
    /// The configuration file or settings are invalid.
    #[error("config: {key}: {reason}")]
    Config {
        /// The key (dotted path) that is wrong, or `"<file>"`.
        key: String,
        /// What is wrong with it.
        reason: String,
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
        /// Solver status as text.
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
    /// An input/output failure (reading a config, writing results).
    #[error("{path}: {reason}")]
    Io {
        /// The file or directory concerned.
        path: String,
        /// The operating system's message.
        reason: String,
    },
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
