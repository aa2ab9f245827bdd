//! The position method's per-branch report: every branch evaluated, feasible (with its
//! costs, ω and joint travel) or not (the stage that failed and why), and how one was
//! chosen ([`BranchSelection`]).
//!
//! With [`BranchChoice::Auto`](super::BranchChoice::Auto) every branch goes through the
//! whole pipeline — candidate grid, DP (or θ2 scan), SQP, verification — the stages after
//! the grid in parallel over the branches, and the branch of the lowest final (true, not
//! linearised) cost is chosen; ties go to the first in the order evaluated.

use super::cost::{CostTerms, Weights};
use super::qp::StopReason;
use super::ResolvedSample;
use crate::ik::Branch;
use crate::joints::wrap_to_pi;
use serde::Serialize;

/// The stage of the position method at which a branch failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BranchStage {
    /// The candidate grid: some sample has no admissible φ on this branch.
    Candidates,
    /// The DP (or θ2 scan): no admissible start path.
    Dp,
    /// The SQP.
    Qp,
    /// The checks on the refined path (tracking, singularity, speed and acceleration
    /// limits).
    Verification,
}

impl BranchStage {
    /// Its serialised name (`"candidates"`, `"dp"`, `"qp"`, `"verification"`).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            BranchStage::Candidates => "candidates",
            BranchStage::Dp => "dp",
            BranchStage::Qp => "qp",
            BranchStage::Verification => "verification",
        }
    }
}

/// The numbers of a branch whose refined path passed verification.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeasibleBranch {
    /// Final cost terms (true, not linearised): each term unweighted, and the weighted
    /// total.
    pub costs: CostTerms,
    /// The same terms, each multiplied by its weight (they sum to the total).
    pub weighted: CostTerms,
    /// The cost terms of the DP's (or θ2 scan's) start path, before the SQP.
    pub start_costs: CostTerms,
    /// Smallest ω along the path, mm³.
    pub omega_min: f64,
    /// Mean ω along the path, mm³.
    pub omega_mean: f64,
    /// Joint travel Σ_i Σ_j |Δθ_ij| (differences wrapped to (−π, π]), rad.
    pub travel: f64,
    /// Why the SQP stopped.
    pub qp_stop: StopReason,
}

/// Feasible, or where and why not.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum BranchOutcome {
    /// The branch gave a verified path.
    Feasible(FeasibleBranch),
    /// The branch failed.
    Infeasible {
        /// The stage that failed.
        stage: BranchStage,
        /// The error's message.
        reason: String,
    },
}

/// One branch evaluated by the position method.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchReport {
    /// The branch.
    pub branch: Branch,
    /// What came of it.
    #[serde(flatten)]
    pub outcome: BranchOutcome,
}

impl BranchReport {
    /// The numbers of a feasible branch; `None` when it failed.
    #[must_use]
    pub fn feasible(&self) -> Option<&FeasibleBranch> {
        match &self.outcome {
            BranchOutcome::Feasible(f) => Some(f),
            BranchOutcome::Infeasible { .. } => None,
        }
    }
}

/// How the branch was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ChoiceRule {
    /// The settings fix the branch.
    Fixed,
    /// The lowest final cost of the feasible branches (ties: the first evaluated).
    LowestFinalCost,
}

/// The branch chosen and why.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BranchSelection {
    /// The rule applied.
    pub rule: ChoiceRule,
    /// The branch chosen.
    pub chosen: Branch,
    /// Branches evaluated.
    pub evaluated: usize,
    /// Of which feasible.
    pub feasible: usize,
    /// The feasible branch of the next lowest final cost, and how much higher its total
    /// is (≥ 0); `None` with fewer than two feasible branches.
    pub runner_up: Option<(Branch, f64)>,
}

impl BranchSelection {
    /// One line: the branch and why it was chosen.
    #[must_use]
    pub fn why(&self) -> String {
        match self.rule {
            ChoiceRule::Fixed => format!("branch {} (fixed by the settings)", self.chosen),
            ChoiceRule::LowestFinalCost => {
                let mut s = format!(
                    "branch {}: the lowest final cost of the {} feasible of {} branches evaluated",
                    self.chosen, self.feasible, self.evaluated
                );
                if let Some((b, d)) = self.runner_up {
                    s.push_str(&format!("; next {b}, higher by {d:.6}"));
                    if d == 0.0 {
                        s.push_str(" (a tie: the first in branch order wins)");
                    }
                }
                s
            }
        }
    }
}

/// Joint travel Σ_i Σ_j |Δθ_ij| of resolved samples, differences wrapped, rad.
#[must_use]
pub fn joint_travel(samples: &[ResolvedSample]) -> f64 {
    samples
        .windows(2)
        .map(|w| {
            (0..7)
                .map(|j| wrap_to_pi(w[1].joints[j] - w[0].joints[j]).abs())
                .sum::<f64>()
        })
        .sum()
}

/// Each term of `c` times its weight (the total unchanged).
pub(crate) fn weighted(c: &CostTerms, w: &Weights) -> CostTerms {
    CostTerms {
        manipulability: w.manipulability * c.manipulability,
        travel: w.travel * c.travel,
        theta2_hold: w.theta2_hold * c.theta2_hold,
        smoothness: w.smoothness * c.smoothness,
        total: c.total,
    }
}

/// Pick the lowest final cost of `totals` (`None` = infeasible), ties to the first:
/// the index chosen and the runner-up (index, how much higher).
pub(crate) fn lowest(totals: &[Option<f64>]) -> Option<(usize, Option<(usize, f64)>)> {
    let mut best: Option<usize> = None;
    for (i, t) in totals.iter().enumerate() {
        if let Some(t) = t {
            if best.is_none_or(|b| totals[b].is_none_or(|tb| *t < tb)) {
                best = Some(i);
            }
        }
    }
    let b = best?;
    let tb = totals[b]?;
    let mut second: Option<(usize, f64)> = None;
    for (i, t) in totals.iter().enumerate() {
        if let (true, Some(t)) = (i != b, t) {
            if second.is_none_or(|(_, d)| t - tb < d) {
                second = Some((i, t - tb));
            }
        }
    }
    Some((b, second))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lowest_breaks_ties_by_order_and_names_the_runner_up() {
        assert_eq!(lowest(&[None, None]), None);
        assert_eq!(
            lowest(&[Some(2.0), None, Some(1.0)]),
            Some((2, Some((0, 1.0))))
        );
        assert_eq!(
            lowest(&[None, Some(1.0), Some(1.0)]),
            Some((1, Some((2, 0.0))))
        );
        assert_eq!(lowest(&[Some(3.0)]), Some((0, None)));
    }
}
