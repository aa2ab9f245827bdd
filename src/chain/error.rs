//! Typed errors of the true chain: each names the joint, or the iterations and residual.

use thiserror::Error as ThisError;

/// What went wrong with a true chain or its exact IK.
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum ChainError {
    /// A number of a joint (or the tool, joint 8) is NaN or infinite.
    #[error("chain joint {joint}: {what}[{index}] is not finite ({value})")]
    NonFinite {
        /// 1-based joint (8: the tool).
        joint: usize,
        /// Which numbers (`"origin"`, `"axis"`, `"tool"`, `"correction"`).
        what: &'static str,
        /// Position in that list.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A joint axis of zero length.
    #[error("chain joint {joint}: the axis has zero length")]
    ZeroAxis {
        /// 1-based joint.
        joint: usize,
    },
    /// The chain does not define the points S, A or W (see the module docs).
    #[error("chain: {what}")]
    Degenerate {
        /// What is undefined.
        what: &'static str,
    },
    /// A target or seed number is not finite.
    #[error("exact IK: {what} is not finite")]
    NonFiniteInput {
        /// `"phi"` or `"seed"`.
        what: &'static str,
    },
    /// φ is undefined along the iteration (W on axis 1, or A undefined).
    #[error("exact IK: φ is undefined at iteration {iteration} (W on axis 1 or A undefined)")]
    PhiUndefined {
        /// The iteration.
        iteration: usize,
    },
    /// Newton / Levenberg–Marquardt did not reach the tolerance.
    #[error("exact IK did not converge in {iterations} iterations: residual {position_mm:.3e} mm, {rotation_rad:.3e} rad, φ {phi_rad:.3e} rad (tolerance {tolerance:.0e} relative)")]
    NotConverged {
        /// Iterations made.
        iterations: usize,
        /// Final TCP position residual, mm.
        position_mm: f64,
        /// Final TCP orientation residual, rad.
        rotation_rad: f64,
        /// Final φ residual, rad.
        phi_rad: f64,
        /// The tolerance ([`super::TOLERANCE`]).
        tolerance: f64,
    },
    /// The converged solution lies on another branch than the seed's.
    #[error("exact IK converged on branch {got} instead of {wanted} (near a branch boundary: a singular set)")]
    BranchChanged {
        /// The branch asked for, `[g1, g2, g3]`.
        wanted: String,
        /// The branch of the solution.
        got: String,
    },
}
