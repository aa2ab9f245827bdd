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
    /// Following the self-motion of the pose from a solution nearby (the fallback of the
    /// exact IK) found no solution at φ on the branch asked for: the curve followed folds
    /// before φ (φ lies outside the true chain's feasible set on that curve, `beyond_rad`
    /// past the fold), or the solutions at φ it met have another branch's signature.
    /// Local evidence, not a proof: another stretch of the self-motion may hold one.
    #[error("exact IK: no solution found at φ = {phi:.6} on this branch: the self-motion followed of the pose folds at φ = {fold_phi:.6} ({beyond_rad:.3e} rad short of φ; NaN: no fold), {rejected} solution(s) at φ on another branch ({steps} continuation steps)")]
    NoSolutionNear {
        /// The φ asked for.
        phi: f64,
        /// φ at the fold of the self-motion (NaN if none was met).
        fold_phi: f64,
        /// |φ − fold_phi|, rad (NaN if no fold).
        beyond_rad: f64,
        /// Solutions at φ found with another branch's signature.
        rejected: usize,
        /// Continuation steps made.
        steps: usize,
    },
    /// Walking the whole self-motion curves of the pose from every start given (the global
    /// fallback of the exact IK) met no solution at φ on the branch asked for.
    #[error("exact IK: no solution at φ = {phi:.6} on this branch on {curves} self-motion curve(s) of the pose walked ({closed} closed, {rejected} solution(s) at φ on another branch, {steps} continuation steps)")]
    NoSolutionOnSelfMotion {
        /// The φ asked for.
        phi: f64,
        /// Curves walked.
        curves: usize,
        /// Of those, walked once around (back at their start).
        closed: usize,
        /// Solutions at φ found with another branch's signature.
        rejected: usize,
        /// Continuation steps made.
        steps: usize,
    },
    /// Following the self-motion of the pose failed (steps too small, or the tangent
    /// undefined) before reaching φ or a fold.
    #[error("exact IK: following the self-motion failed after {steps} continuation steps")]
    TraceFailed {
        /// Continuation steps made.
        steps: usize,
    },
    /// The refinement of a nominal singular φ on the true chain
    /// ([`super::refine_singular`]) found no local minimum of σ_min along the self-motion
    /// within its window.
    #[error("singular φ near {phi0:.6} on the true chain: {reason} ({samples} samples of σ_min along the self-motion, window ±{window_rad} rad of φ)")]
    NoSingularMinimum {
        /// The nominal singular φ.
        phi0: f64,
        /// Why: the start is not on the pose, the tangent is undefined there, or σ_min
        /// keeps decreasing to an end of the window.
        reason: &'static str,
        /// σ_min samples taken along the curve.
        samples: usize,
        /// The window's half-width in φ, rad.
        window_rad: f64,
    },
}
