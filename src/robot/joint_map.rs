//! The user's joint space: θ_model = direction·θ_user + offset.

use crate::ik::Sign;

/// One joint's convention: θ_model = direction·θ_user + offset (rad).
///
/// The offset is finite by construction ([`super::Robot::with_joint_offsets`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct JointMap {
    pub(crate) direction: Sign,
    pub(crate) offset: f64,
}

impl JointMap {
    /// The paper's convention: direction +1, offset 0.
    pub const IDENTITY: JointMap = JointMap {
        direction: Sign::Pos,
        offset: 0.0,
    };

    /// +1 or −1.
    #[must_use]
    pub fn direction(&self) -> Sign {
        self.direction
    }

    /// Offset, rad.
    #[must_use]
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// θ_model = direction·θ_user + offset; the identity map returns `user` bit for bit.
    #[inline]
    #[must_use]
    pub fn to_model(&self, user: f64) -> f64 {
        let d = match self.direction {
            Sign::Pos => user,
            Sign::Neg => -user,
        };
        if self.offset == 0.0 {
            d
        } else {
            d + self.offset
        }
    }

    /// θ_user = direction·(θ_model − offset); the identity map returns `model` bit for bit.
    #[inline]
    #[must_use]
    pub fn to_user(&self, model: f64) -> f64 {
        let m = if self.offset == 0.0 {
            model
        } else {
            model - self.offset
        };
        match self.direction {
            Sign::Pos => m,
            Sign::Neg => -m,
        }
    }
}
