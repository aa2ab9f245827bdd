//! The interface to Clarabel: its settings, its static regularisation for a model, and
//! one solve (status, step, iterations).

use super::*;

/// One Clarabel solve: its status, the step δ, its interior-point iterations, and the
/// objective at δ (Clarabel's `obj_val`, ½δᵀPδ + qᵀδ of the scaled model).
pub(super) struct Solve {
    pub(super) status: SolveStatus,
    pub(super) delta: Vec<f64>,
    pub(super) iterations: u32,
    pub(super) objective: f64,
}

/// Clarabel's static regularisation for `model`: its default (10⁻⁸) times the model's
/// [`shift_curvature`](super::model::shift_curvature).
///
/// Clarabel adds the static regularisation ε to P's diagonal (and −ε to the constraint
/// block) before factorising the KKT system, and iterative refinement removes its effect
/// only while ε is small against P's curvature along the step. After scaling P to a unit
/// largest diagonal (the smoothness term's, ∝ N³), the curvature along the smooth
/// directions a step moves in (ω, travel: ∝ 1/N) is ∝ N⁻⁴ of it: 2.2e-10 at N = 10 000 on
/// Case 3, below the default ε = 10⁻⁸. Each QP then returned the step of a proximal
/// method with weight ε, 12 % of the way to the model's minimiser, and the SQP converged
/// linearly at rate 0.88 per iteration: 209 iterations at N = 10 000 against 5 at 1000
/// (the model itself, a Gauss–Newton one, converges at rate ~0.1 at any N). With ε
/// relative to that curvature, the regularisation weighs 10⁻⁸ of it at every N, and the
/// SQP takes 5 iterations at N = 1000, 7 at 3000 and 8 at 10 000.
///
/// With equality rows (θ2 held exactly, pinned samples of an online window) the default
/// stays: there ε is also what keeps the KKT system quasi-definite (the zero cone's block
/// has no diagonal of its own), and ε = 2·10⁻¹³ made Clarabel stop with
/// InsufficientProgress on Case 1 (its SQP then ended 1.5e-5 above its optimum).
fn regularisation(model: &Model) -> f64 {
    const DEFAULT: f64 = 1e-8;
    if model.equalities > 0 {
        DEFAULT
    } else {
        DEFAULT * model.shift_curvature
    }
}

/// Solve `model` once with `settings` (their static regularisation set for `model`).
pub(super) fn solve(model: &Model, settings: &DefaultSettings<f64>) -> Result<Solve> {
    let mut settings = settings.clone();
    settings.static_regularization_constant = regularisation(model);
    let mut solver = DefaultSolver::new(
        &model.p,
        &model.q,
        &model.a,
        &model.b,
        &model.cones,
        settings,
    )
    .map_err(|e| ResolveError::Solver {
        status: format!("problem data rejected: {e:?}"),
    })?;
    solver.solve();
    Ok(Solve {
        status: SolveStatus::from(solver.solution.status),
        delta: solver.solution.x,
        iterations: solver.info.iterations,
        objective: solver.solution.obj_val,
    })
}

/// Clarabel's settings, the same for every solve.
pub(super) fn clarabel_settings() -> Result<DefaultSettings<f64>> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
        .map_err(|e| ResolveError::Solver {
            status: format!("settings: {e:?}"),
        })
}
