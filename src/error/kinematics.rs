//! The model and kinematics layer's errors: a number, pose, geometry or limit that is not
//! valid, and a pose or φ the closed-form IK cannot serve. No file, key, figure or I/O
//! variant: the layers above wrap these ([`crate::Error::Kinematics`]).

use thiserror::Error as ThisError;

/// What the model types (joints, poses, the arm) and the kinematics (FK, IK, the singular
/// sets) refuse.
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum KinematicsError {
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
}

/// Reject a non-finite scalar.
pub(crate) fn check_finite(what: &'static str, value: f64) -> Result<f64, KinematicsError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(KinematicsError::NonFiniteScalar { what, value })
    }
}

/// Reject a slice holding any non-finite number, naming the first.
pub(crate) fn check_all_finite(what: &'static str, values: &[f64]) -> Result<(), KinematicsError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(KinematicsError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// The result type of the model and kinematics layer.
pub(crate) type Result<T, E = KinematicsError> = std::result::Result<T, E>;
