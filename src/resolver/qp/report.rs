//! What the SQP reports: why it stopped, Clarabel's status, and the costs before and after.

use super::super::cost::CostTerms;
use clarabel::solver::SolverStatus;
use serde::Serialize;

/// Why the SQP stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// An accepted step was shorter than the tolerance: converged.
    StepTolerance,
    /// Steps kept being rejected until the trust region fell below the tolerance: no
    /// further progress possible from this iterate (a stall, not a proof of optimality).
    TrustRegionCollapsed,
    /// An accepted step lowered the cost by less than [`COST_TOLERANCE`](super::COST_TOLERANCE) (relative):
    /// converged in cost.
    CostTolerance,
    /// Two steps in a row were rejected whose QP predicted no decrease of the cost above
    /// [`COST_TOLERANCE`](super::COST_TOLERANCE) (relative): the iterate is stationary for
    /// the convex model (whose gradient is the cost's) to that tolerance. Converged to first
    /// order; the rejections mean the true cost's decrease, if any, is below the model's
    /// accuracy.
    ModelStationary,
    /// `max_iterations` reached.
    MaxIterations,
    /// Clarabel stopped without a solution (numerical trouble or its iteration limit); the
    /// last accepted iterate is kept. See `last_status`.
    SolverStopped,
}

/// Clarabel's status of one QP solve (its `SolverStatus`, named the same way).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum SolveStatus {
    /// Not solved (no solve finished).
    Unsolved,
    /// Solved to the requested accuracy.
    Solved,
    /// Primal infeasibility certificate found.
    PrimalInfeasible,
    /// Dual infeasibility certificate found.
    DualInfeasible,
    /// Solved to reduced accuracy.
    AlmostSolved,
    /// Primal infeasible, to reduced accuracy.
    AlmostPrimalInfeasible,
    /// Dual infeasible, to reduced accuracy.
    AlmostDualInfeasible,
    /// Clarabel's iteration limit.
    MaxIterations,
    /// Clarabel's time limit.
    MaxTime,
    /// Numerical error.
    NumericalError,
    /// No more progress possible.
    InsufficientProgress,
    /// Stopped by a callback.
    CallbackTerminated,
}

impl From<SolverStatus> for SolveStatus {
    fn from(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Unsolved => SolveStatus::Unsolved,
            SolverStatus::Solved => SolveStatus::Solved,
            SolverStatus::PrimalInfeasible => SolveStatus::PrimalInfeasible,
            SolverStatus::DualInfeasible => SolveStatus::DualInfeasible,
            SolverStatus::AlmostSolved => SolveStatus::AlmostSolved,
            SolverStatus::AlmostPrimalInfeasible => SolveStatus::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible => SolveStatus::AlmostDualInfeasible,
            SolverStatus::MaxIterations => SolveStatus::MaxIterations,
            SolverStatus::MaxTime => SolveStatus::MaxTime,
            SolverStatus::NumericalError => SolveStatus::NumericalError,
            SolverStatus::InsufficientProgress => SolveStatus::InsufficientProgress,
            SolverStatus::CallbackTerminated => SolveStatus::CallbackTerminated,
        }
    }
}

impl SolveStatus {
    /// A solution came back (to full or reduced accuracy).
    #[must_use]
    pub fn is_solved(self) -> bool {
        matches!(self, SolveStatus::Solved | SolveStatus::AlmostSolved)
    }

    /// Clarabel claims the QP is infeasible (primal or dual, full or reduced accuracy).
    #[must_use]
    pub fn is_infeasible(self) -> bool {
        matches!(
            self,
            SolveStatus::PrimalInfeasible
                | SolveStatus::DualInfeasible
                | SolveStatus::AlmostPrimalInfeasible
                | SolveStatus::AlmostDualInfeasible
        )
    }
}

impl std::fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{self:?}")
    }
}

/// What the SQP did.
#[derive(Debug, Clone, Serialize)]
pub struct QpReport {
    /// SQP iterations (QP solves).
    pub iterations: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// Why the loop stopped.
    pub stop: StopReason,
    /// Clarabel's status of the last solve (`None`: no solve ran).
    pub last_status: Option<SolveStatus>,
    /// Clarabel interior-point iterations of each solve.
    pub solver_iterations: Vec<u32>,
    /// Wall time of each QP solve (setup + solve), s.
    pub solve_seconds: Vec<f64>,
    /// Cost terms before the first and after the last iteration.
    pub initial: CostTerms,
    /// Cost terms at the result.
    pub fin: CostTerms,
}

impl QpReport {
    /// Before the first iteration, at cost `terms`.
    pub(super) fn starting_at(terms: CostTerms) -> Self {
        QpReport {
            iterations: 0,
            accepted: 0,
            stop: StopReason::MaxIterations,
            last_status: None,
            solver_iterations: Vec::new(),
            solve_seconds: Vec::new(),
            initial: terms,
            fin: terms,
        }
    }

    /// Whether the SQP converged (in step or in cost), as opposed to stalling or stopping.
    #[must_use]
    pub fn converged(&self) -> bool {
        matches!(
            self.stop,
            StopReason::StepTolerance | StopReason::CostTolerance | StopReason::ModelStationary
        )
    }
}
