//! The method-specific fields of `summary.json` ([`super::summary_json`]).

use crate::resolver::{CoarseReport, PositionReport, ResolverSettings};
use serde_json::json;

/// The position method's fields: `candidates_per_sample`, `status`, `qp`, `start_costs`,
/// `branches`, `branch_choice`.
pub(super) fn position(v: &mut serde_json::Value, p: &PositionReport) {
    v["candidates_per_sample"] = json!(p.grid.cols());
    v["status"] = json!(p.qp.stop);
    v["qp"] = json!({
        "iterations": p.qp.iterations,
        "accepted_steps": p.qp.accepted,
        "last_solver_status": p.qp.last_status,
        "solver_iterations": p.qp.solver_iterations,
    });
    v["start_costs"] = json!(p.qp.initial);
    v["branches"] = json!(p.branches);
    v["branch_choice"] = json!({
        "rule": p.selection.rule,
        "chosen": p.selection.chosen,
        "evaluated": p.selection.evaluated,
        "feasible": p.selection.feasible,
        "runner_up": p.selection.runner_up.map(|(b, d)| json!({ "branch": b, "cost_above": d })),
        "why": p.selection.why(),
    });
}

/// The coarse-to-fine method's: the position method's fields of the coarse plan (on its
/// knots), and `coarse_to_fine`: `knots` (how many), `knot_spacing_max` (the largest
/// knot interval, samples), `refinements` (each round: `failing`, `index`, `t`,
/// `reason`, `knots`) and the method's `settings` (also when they are the defaults).
pub(super) fn coarse_to_fine(
    v: &mut serde_json::Value,
    settings: &ResolverSettings,
    c: &CoarseReport,
) {
    position(v, &c.coarse);
    let spacing = c.knots.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
    v["coarse_to_fine"] = json!({
        "knots": c.knots.len(),
        "knot_spacing_max": spacing,
        "refinements": c.refinements,
        "settings": settings.coarse_to_fine,
    });
}
