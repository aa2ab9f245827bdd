//! Typed errors of the robot model: each names the field (and index, or joint) at fault.

use thiserror::Error as ThisError;

/// What can be wrong with a robot description or with the user's joints on it.
#[derive(Debug, ThisError)]
#[non_exhaustive]
pub enum RobotError {
    /// A number of a robot field was NaN or infinite.
    #[error("robot.{field}[{index}] is not finite ({value})")]
    NonFinite {
        /// The field (`"base"`, `"tool"`, `"joint_offsets"`, `"geometry"`).
        field: &'static str,
        /// 0-based position in that field.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A field had the wrong number of entries.
    #[error("robot.{field}: expected {expected} entries, got {got}")]
    WrongCount {
        /// The field.
        field: &'static str,
        /// How many it takes.
        expected: usize,
        /// How many were given.
        got: usize,
    },
    /// A joint direction other than +1 or −1.
    #[error("robot.joint_directions[{index}] = {value}: a direction is 1 or -1")]
    InvalidDirection {
        /// 0-based position.
        index: usize,
        /// The value given.
        value: i64,
    },
    /// A joint limit that is not a finite interval min ≤ max.
    #[error("robot.limits: joint {joint}: [{min}, {max}] is not a finite interval min ≤ max")]
    InvalidLimit {
        /// 1-based joint number.
        joint: usize,
        /// Lower bound given.
        min: f64,
        /// Upper bound given.
        max: f64,
    },
    /// The link lengths d1..d4 are invalid (see [`crate::Geometry::new`]).
    #[error("robot.geometry: {0}")]
    Geometry(crate::Error),
    /// No 2π-representative of a joint angle lies within the joint's limits.
    #[error("joint {joint}: no 2π-representative of {value:.9} rad lies within its limits [{min}, {max}]")]
    OutsideLimits {
        /// 1-based joint number.
        joint: usize,
        /// The angle (user's joint space), rad.
        value: f64,
        /// Lower limit, rad.
        min: f64,
        /// Upper limit, rad.
        max: f64,
    },
    /// Along a joint path, the representative reached continuously leaves the limits.
    #[error("sample {sample}: joint {joint} reaches {value:.9} rad continuously, outside its limits [{min}, {max}]")]
    PathOutsideLimits {
        /// 0-based sample index.
        sample: usize,
        /// 1-based joint number.
        joint: usize,
        /// The continuous angle, rad.
        value: f64,
        /// Lower limit, rad.
        min: f64,
        /// Upper limit, rad.
        max: f64,
    },
    /// The model's kinematics refused (pose unreachable, W on the joint-1 axis, φ outside
    /// the feasible set, …).
    #[error(transparent)]
    Kinematics(#[from] crate::Error),
}
