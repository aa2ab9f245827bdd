//! Typed errors of the robot model: each names the joint (and sample) at fault. The
//! `config` layer reports a `[robot]` table's errors under their keys.

use thiserror::Error as ThisError;

/// What can be wrong with the user's joints on a robot.
#[derive(Debug, ThisError)]
#[non_exhaustive]
pub enum RobotError {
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
    Kinematics(#[from] crate::error::kinematics::KinematicsError),
    /// The true chain, or the exact IK on it, failed (non-convergence names the iterations
    /// and the residual).
    #[error(transparent)]
    Chain(#[from] crate::chain::ChainError),
}
