//! What the stages of one resolution measure and constrain a path with.

use super::clearance::GridClearance;
use super::{ResolverSettings, Weights};
use crate::arm::Arm;

/// The arm, the cost weights, the settings and ω_ref (the cost's scale for ω, the grid's
/// largest ω): the tuple every stage after the candidate grid passes on.
#[derive(Clone, Copy)]
pub(crate) struct Context<'a> {
    /// The arm (IK, joint limits).
    pub(crate) arm: &'a Arm,
    /// The cost weights.
    pub(crate) weights: &'a Weights,
    /// Everything else the stages read (limits, QP settings, θ2 hold).
    pub(crate) settings: &'a ResolverSettings,
    /// ω_ref, mm³.
    pub(crate) omega_ref: f64,
    /// The collision check, when there is one: the SQP keeps every sample's clearance
    /// (linearised rows, and no accepted step below the minimum).
    pub(crate) collision: Option<GridClearance<'a>>,
}
