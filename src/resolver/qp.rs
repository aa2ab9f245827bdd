//! Stage 3: refinement by a sequential convex QP solved with Clarabel.
//!
//! Variables δ_i = φ_i − φ̄_i around the current iterate φ̄. With θ_i(φ̄_i + δ_i) ≈
//! θ̄_i + g_i δ_i (g_i = ∂θ_i/∂φ by central differences, h = 1e-5; ∂θ2/∂φ = GK1 exactly) and
//! ω_i ≈ ω̄_i + ω′_i δ_i + ½ min(ω″_i, 0) δ_i² (only the concave part, so that rewarding ω
//! keeps the problem convex), the QP is
//!
//! min ½ δᵀPδ + qᵀδ =
//!   −w_ω Σ_i (ω′_i δ_i + ½ min(ω″_i, 0) δ_i²)/(N·ω_ref)
//!   + w_q (N−1) Σ_i Σ_j W_j (Δθ̄_ij + g_{i+1,j} δ_{i+1} − g_ij δ_i)²
//!   + w_2 (N−1) Σ_i (Δθ̄_i2 + GK1 (δ_{i+1} − δ_i))²
//!   + w_φ (N−1)³ Σ_i (Δ²φ̄_i + δ_{i+1} − 2δ_i + δ_{i−1})² + ρ Σ_i δ_i²
//!
//! subject to lo_i ≤ φ̄_i + δ_i ≤ hi_i (the admissible run chosen by the DP), |δ_i| ≤ Δ
//! (trust region), joint limits θ_min ≤ θ̄_i + g_i δ_i ≤ θ_max for limited joints, per-step
//! joint change |Δθ| ≤ v_max·Δt if configured, and — when θ2 is held exactly — the
//! equalities GK1 (δ_{i+1} − δ_i) = −Δθ̄_i2 (a zero cone). With a joint-acceleration
//! limit a_max (`QpSettings::max_joint_acceleration`), also |q̈̄_ij + Σ_k c_ik g_kj δ_k| ≤
//! a_max,j, q̈ being the linear stencil of `trajectory.csv`'s ddq (`joint_trajectory`). The
//! DP cannot keep it, so while the iterate breaks it the rows are relaxed by one slack
//! variable bounded by the current violation, the QP minimises that slack first (with the
//! trust region kept at its start), and a step is accepted when it lowers the true
//! violation; once within, steps must stay within.
//!
//! P is pentadiagonal; Clarabel gets its upper triangle in CSC form. `model` assembles
//! the QP of an iteration, one Clarabel solve gives a status and a step, and [`refine`] runs
//! the trust-region loop around them. After each solve the
//! true cost is evaluated with the closed-form IK at φ̄ + δ: a step that lowers it and keeps
//! every sample admissible is accepted and Δ doubles (up to 8× its start), otherwise Δ is
//! quartered. The loop stops when max|δ| < tolerance, Δ < tolerance, an accepted step
//! lowers the cost by less than [`COST_TOLERANCE`] (relative), two steps in a row are
//! rejected whose QP predicted no decrease above that tolerance (the model stationary at
//! the iterate), or after `max_iterations`.
//!
//! With a collision check ([`super::resolve_with`]), also d_i + (∂d/∂φ)_i δ_i ≥ d_min per
//! sample (the clearance's slope from its witness points and the joints' motion along the
//! self-motion), and a step is accepted only if every sample keeps d_min on the true
//! clearance.

mod acceleration;
pub(crate) mod model;
mod report;
mod solver;

pub use report::{QpReport, SolveStatus, StopReason};

use solver::{clarabel_settings, solve, Solve};

use super::candidates::{evaluate_cell, CandidateGrid, Cell, PathRows};
use super::clearance::GridClearance;
use super::context::Context;
use super::cost::{self, CostTerms, Weights};
use super::dp::{within_step, StartPath};
use super::{HoldTheta2, QpSettings, ResolverSettings};
use crate::arm::Arm;
use crate::joint_trajectory::{acceleration_stencils, joint_derivatives};
use crate::joints::wrap_to_pi;
use crate::resolver::error::{ResolveError, Result};
use crate::trajectory::{Sample, TimeScale};
use acceleration::{violation_of, AccelerationLimit, ACCELERATION_TOLERANCE};
use clarabel::solver::{DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver};
use model::{AccelerationRows, Bounds, Derivs, Linearisation, Model};
use rayon::prelude::*;
use std::time::Instant;

/// Relative cost decrease below which an accepted step ends the SQP.
pub const COST_TOLERANCE: f64 = 1e-10;

/// Consecutive rejected steps whose QP predicted no decrease above [`COST_TOLERANCE`]
/// (relative) that end the SQP with [`StopReason::ModelStationary`].
pub const STATIONARY_REJECTIONS: usize = 2;

/// The iterate's evaluation: joints, ω per sample.
pub(crate) struct Eval {
    pub(crate) joints: Vec<[f64; 7]>,
    pub(crate) omega: Vec<f64>,
}

/// Evaluate a path; `Err((sample, cell))` for the first sample not admissible there.
pub(crate) fn evaluate_path(
    arm: &Arm,
    grid: PathRows,
    settings: &ResolverSettings,
    phi: &[f64],
) -> std::result::Result<Eval, (usize, Cell)> {
    let cells: Vec<(Cell, f64, [f64; 7])> = phi
        .par_iter()
        .enumerate()
        .map(|(i, &p)| {
            evaluate_cell(
                arm,
                &grid.problems[i],
                &grid.singular[i],
                settings,
                p,
                grid.branch,
            )
        })
        .collect();
    if let Some(i) = cells.iter().position(|(c, _, _)| *c != Cell::Admissible) {
        return Err((i, cells[i].0));
    }
    Ok(Eval {
        joints: cells.iter().map(|c| c.2).collect(),
        omega: cells.iter().map(|c| c.1).collect(),
    })
}

/// Derivatives at one sample: g = ∂θ/∂φ, ω′, ω″.
pub(crate) fn derivatives(grid: PathRows, i: usize, phi: f64, q0: &[f64; 7], w0: f64) -> Derivs {
    const H: f64 = 1e-5;
    let prob = &grid.problems[i];
    let at = |p: f64| {
        prob.solve_with_manipulability(p, grid.branch)
            .ok()
            .map(|(s, w)| (s.joints.to_array(), w))
    };
    let slope = |a: &[f64; 7], b: &[f64; 7], h: f64| -> [f64; 7] {
        let mut g: [f64; 7] = std::array::from_fn(|j| wrap_to_pi(a[j] - b[j]) / h);
        g[1] = grid.branch.gk1.as_f64(); // θ2 = GK1·φ + φ_SM: exact
        g
    };
    match (at(phi + H), at(phi - H)) {
        (Some((a, wp)), Some((b, wm))) => (
            slope(&a, &b, 2.0 * H),
            (wp - wm) / (2.0 * H),
            (wp - 2.0 * w0 + wm) / (H * H),
        ),
        // At the edge of the feasible set: one-sided, no curvature.
        (Some((a, wp)), None) => (slope(&a, q0, H), (wp - w0) / H, 0.0),
        (None, Some((b, wm))) => (slope(q0, &b, H), (w0 - wm) / H, 0.0),
        (None, None) => (slope(q0, q0, H), 0.0, 0.0),
    }
}

/// The state of the SQP: the iterate, its evaluation, its cost, and the linearisation.
struct Iterate {
    phi: Vec<f64>,
    ev: Eval,
    terms: CostTerms,
    /// Its acceleration-limit violation (0 without a limit).
    violation: f64,
    /// Derivatives at `phi`; empty until computed (they change only with the iterate).
    derivs: Vec<Derivs>,
}

/// The sizes of the start path and the grid must agree (≥ 2 samples).
fn check_sizes(grid: &CandidateGrid, start: &StartPath) -> Result<()> {
    let n = start.phi.len();
    if n < 2 || n != grid.rows || start.intervals.len() != n {
        return Err(ResolveError::SizeMismatch {
            what: "start path (φ and intervals, ≥ 2 samples) against the grid's rows",
            expected: grid.rows,
            got: if n == grid.rows {
                start.intervals.len()
            } else {
                n
            },
        });
    }
    Ok(())
}

/// Why the loop must stop on a solve without a usable step (`None`: the step is usable).
/// Infeasibility is numerical (δ = 0 satisfies every constraint by construction: the DP
/// keeps limits and speeds), so it keeps verified progress, or fails without any.
fn unusable(
    sol: &Solve,
    report: &QpReport,
    settings: &ResolverSettings,
    rows: usize,
) -> Result<Option<StopReason>> {
    if sol.status.is_infeasible() && report.accepted == 0 {
        let exact = settings.hold_theta2 == HoldTheta2::Exact;
        return Err(ResolveError::Solver {
            status: format!(
                "{} at SQP iteration {} ({} samples, {rows} constraints{})",
                sol.status,
                report.iterations,
                sol.delta.len(),
                if exact { ", θ2 held exactly" } else { "" }
            ),
        });
    }
    // Infeasible after progress, numerical trouble or iteration limit: keep the last
    // accepted iterate.
    Ok((!sol.status.is_solved()).then_some(StopReason::SolverStopped))
}

/// The derivatives of every sample at the iterate.
fn linearise(grid: PathRows, it: &Iterate) -> Vec<Derivs> {
    (0..it.phi.len())
        .into_par_iter()
        .map(|i| derivatives(grid, i, it.phi[i], &it.ev.joints[i], it.ev.omega[i]))
        .collect()
}

/// What a step is judged with.
struct StepContext<'a> {
    ctx: &'a Context<'a>,
    grid: PathRows<'a>,
    /// The joint-step limit of each step (from sample i to i + 1).
    step_limits: &'a [[f64; 7]],
    n_ref: usize,
    terminal: f64,
    acc: Option<&'a AccelerationLimit<'a>>,
}

/// The iterate φ̄ + δ when it is admissible at every sample, keeps the joint-speed limit
/// and does not raise the true cost; `None` otherwise.
fn try_step(judge: &StepContext, it: &Iterate, delta: &[f64]) -> Option<Iterate> {
    let ctx = judge.ctx;
    let n = it.phi.len();
    let cand: Vec<f64> = it.phi.iter().zip(delta).map(|(p, d)| p + d).collect();
    let e2 = evaluate_path(ctx.arm, judge.grid, ctx.settings, &cand).ok()?;
    if !ctx.collision.is_none_or(|c| c.path_clear(&e2.joints)) {
        return None;
    }
    if !(1..n).all(|i| within_step(&e2.joints[i - 1], &e2.joints[i], &judge.step_limits[i - 1])) {
        return None;
    }
    let mut t2 = cost::evaluate_window(
        ctx.weights,
        &cand,
        &e2.joints,
        &e2.omega,
        ctx.omega_ref,
        judge.n_ref,
        judge.terminal,
    );
    t2.total += super::clearance::soft_total(ctx.collision, &e2.joints, judge.n_ref);
    let violation = judge.acc.map_or(0.0, |a| a.violation(&e2.joints));
    let ok = if it.violation > ACCELERATION_TOLERANCE {
        // Restoring the acceleration limit: any step that lowers the violation.
        violation < it.violation
    } else {
        violation <= ACCELERATION_TOLERANCE && t2.total <= it.terms.total
    };
    ok.then_some(Iterate {
        phi: cand,
        ev: e2,
        terms: t2,
        violation,
        derivs: Vec::new(),
    })
}

/// Refine `start` by SQP (the trust-region loop) on the path of `samples` (whose times
/// set the joint-speed limit of each step).
pub fn refine(
    arm: &Arm,
    grid: &CandidateGrid,
    start: &StartPath,
    weights: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
    samples: &[Sample],
) -> Result<(Vec<f64>, QpReport)> {
    let cost = (weights, settings, omega_ref);
    refine_with(arm, grid, start, cost, samples, None)
}

/// [`refine`] keeping the clearance of `collision` (when given) at every sample.
pub(crate) fn refine_with(
    arm: &Arm,
    grid: &CandidateGrid,
    start: &StartPath,
    (weights, settings, omega_ref): (&Weights, &ResolverSettings, f64),
    samples: &[Sample],
    collision: Option<GridClearance>,
) -> Result<(Vec<f64>, QpReport)> {
    check_sizes(grid, start)?;
    if samples.len() != start.phi.len() {
        return Err(ResolveError::SizeMismatch {
            what: "samples (one per start-path sample)",
            expected: start.phi.len(),
            got: samples.len(),
        });
    }
    let steps: Vec<f64> = samples.windows(2).map(|w| w[1].t - w[0].t).collect();
    let scales: Vec<TimeScale> = samples.iter().map(|s| s.time_scale).collect();
    let problem = WindowProblem {
        rows: grid.path_rows(),
        intervals: &start.intervals,
        steps: &steps,
        n_ref: start.phi.len(),
        pinned: 0,
        terminal: 0.0,
    };
    let qs = &settings.qp;
    let acc = match qs.max_joint_acceleration {
        Some(limit) => {
            // Checks the time laws (finite, τ increasing) once.
            joint_derivatives(&scales, &vec![[0.0; 7]; scales.len()])?;
            Some(AccelerationLimit {
                limit,
                scales: &scales,
                stencils: acceleration_stencils(&scales),
            })
        }
        None => None,
    };
    let ctx = Context {
        arm,
        weights,
        settings,
        omega_ref,
        collision,
    };
    refine_rows_limited(
        &ctx,
        &problem,
        start.phi.clone(),
        (qs.max_iterations, qs.trust_region),
        acc.as_ref(),
    )
}

/// A path to refine: its samples, the admissible interval of each, the duration of each
/// step (s), the sample count the cost is normalised to (the path's own length offline;
/// the whole trajectory's in a window of the online method), how many leading samples
/// are fixed, and the terminal weight: how many more times the last sample's ω counts (0
/// offline; in an online window, the samples still to come, see
/// [`cost::evaluate_window`]).
pub(crate) struct WindowProblem<'a> {
    pub(crate) rows: PathRows<'a>,
    pub(crate) intervals: &'a [[f64; 2]],
    pub(crate) steps: &'a [f64],
    pub(crate) n_ref: usize,
    pub(crate) pinned: usize,
    pub(crate) terminal: f64,
}

/// The trust-region loop on `problem` from `phi`, for at most `iterations.0` iterations
/// starting at trust region `iterations.1`.
pub(crate) fn refine_rows(
    ctx: &Context,
    problem: &WindowProblem,
    phi: Vec<f64>,
    iterations: (usize, f64),
) -> Result<(Vec<f64>, QpReport)> {
    refine_rows_limited(ctx, problem, phi, iterations, None)
}

/// [`refine_rows`] with an optional joint-acceleration limit. While the iterate breaks
/// it, a step is accepted when it lowers the violation (whatever the cost: restoring
/// the limit first); within it, when it stays within and does not raise the cost.
///
/// The stages of one iteration: linearise at the iterate (once per iterate), assemble the
/// QP ([`iteration_model`]), solve it, judge the step on the true cost ([`try_step`]),
/// and grow or shrink the trust region ([`next_trust`]).
fn refine_rows_limited(
    ctx: &Context,
    problem: &WindowProblem,
    phi: Vec<f64>,
    iterations: (usize, f64),
    acc: Option<&AccelerationLimit>,
) -> Result<(Vec<f64>, QpReport)> {
    let grid = problem.rows;
    let n = phi.len();
    check_window(problem, n)?;
    let qs = &ctx.settings.qp;
    let mut it = start_iterate(ctx, problem, phi, acc)?;
    let mut report = QpReport::starting_at(it.terms);
    let cl_settings = clarabel_settings()?;
    let (max_iterations, mut trust) = iterations;
    let step_limits: Vec<[f64; 7]> = problem
        .steps
        .iter()
        .map(|&dt| super::dp::joint_step_limit_dt(dt, qs.max_joint_speed))
        .collect();
    let judge = StepContext {
        ctx,
        grid,
        step_limits: &step_limits,
        n_ref: problem.n_ref,
        terminal: problem.terminal,
        acc,
    };
    let mut stationary_rejections = 0;
    for _ in 0..max_iterations {
        report.iterations += 1;
        if it.derivs.is_empty() {
            it.derivs = linearise(grid, &it);
        }
        let t0 = Instant::now();
        let model = iteration_model(ctx, problem, &it, trust, acc);
        let mut sol = solve(&model, &cl_settings)?;
        // The cost model's predicted change at the step (≤ 0 up to the solver's accuracy).
        let predicted = model.cost_scale.map(|scale| sol.objective * scale);
        // With the acceleration slack the solution has one more entry (s).
        sol.delta.truncate(n);
        report.solve_seconds.push(t0.elapsed().as_secs_f64());
        report.solver_iterations.push(sol.iterations);
        report.last_status = Some(sol.status);
        if let Some(stop) = unusable(&sol, &report, ctx.settings, model.rows)? {
            report.stop = stop;
            break;
        }
        let mut delta = sol.delta;
        // Pinned samples do not move (the equality rows hold them to round-off).
        for d in delta.iter_mut().take(problem.pinned) {
            *d = 0.0;
        }
        let step = delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        let restoring = it.violation > ACCELERATION_TOLERANCE;
        let gain = match try_step(&judge, &it, &delta) {
            Some(next) => {
                let gain = it.terms.total - next.terms.total;
                it = next;
                report.accepted += 1;
                Some(gain)
            }
            None => None,
        };
        // A rejected step whose QP predicted no decrease above the cost tolerance: the
        // model is stationary at the iterate to that tolerance. Twice in a row (the second
        // at a quarter of the trust region) ends the SQP; shrinking further only resamples
        // the solver's noise (Case 4 rejected 11 such steps before the trust region fell
        // below the tolerance, at the same iterate).
        let stationary = gain.is_none()
            && !restoring
            && predicted.is_some_and(|p| -p <= COST_TOLERANCE * it.terms.total.abs().max(1.0));
        stationary_rejections = if stationary {
            stationary_rejections + 1
        } else {
            0
        };
        if stationary_rejections >= STATIONARY_REJECTIONS {
            report.stop = StopReason::ModelStationary;
            break;
        }
        let outcome = Outcome {
            gain,
            restoring,
            step,
            total: it.terms.total,
        };
        match next_trust(&outcome, trust, qs) {
            Ok(t) => trust = t,
            Err(stop) => {
                report.stop = stop;
                break;
            }
        }
    }
    report.fin = it.terms;
    Ok((it.phi, report))
}

/// The sizes of a window problem must agree with the `n` samples of φ (≥ 2).
fn check_window(problem: &WindowProblem, n: usize) -> Result<()> {
    let grid = problem.rows;
    if n < 2
        || grid.problems.len() != n
        || grid.singular.len() != n
        || problem.intervals.len() != n
        || problem.steps.len() + 1 != n
        || problem.pinned > n
    {
        return Err(ResolveError::SizeMismatch {
            what: "path (φ, intervals, IK problems, singular sets, steps + 1; ≥ 2 samples)",
            expected: n,
            got: [
                grid.problems.len(),
                grid.singular.len(),
                problem.intervals.len(),
                problem.steps.len() + 1,
            ]
            .into_iter()
            .find(|&l| l != n)
            .unwrap_or(n),
        });
    }
    Ok(())
}

/// The first iterate: `phi` evaluated (every sample must be admissible), its cost and its
/// acceleration-limit violation.
fn start_iterate(
    ctx: &Context,
    problem: &WindowProblem,
    phi: Vec<f64>,
    acc: Option<&AccelerationLimit>,
) -> Result<Iterate> {
    let ev = evaluate_path(ctx.arm, problem.rows, ctx.settings, &phi).map_err(|(i, cell)| {
        ResolveError::InadmissibleStart {
            index: i,
            phi: phi[i],
            reason: cell.describe(),
        }
    })?;
    let mut terms = cost::evaluate_window(
        ctx.weights,
        &phi,
        &ev.joints,
        &ev.omega,
        ctx.omega_ref,
        problem.n_ref,
        problem.terminal,
    );
    terms.total += super::clearance::soft_total(ctx.collision, &ev.joints, problem.n_ref);
    let violation = acc.map_or(0.0, |a| a.violation(&ev.joints));
    Ok(Iterate {
        phi,
        ev,
        terms,
        violation,
        derivs: Vec::new(),
    })
}

/// The QP of one iteration at `it` (linearised) within trust region `trust`, with the
/// acceleration rows when there is a limit.
fn iteration_model(
    ctx: &Context,
    problem: &WindowProblem,
    it: &Iterate,
    trust: f64,
    acc: Option<&AccelerationLimit>,
) -> Model {
    let lin = Linearisation {
        phi: &it.phi,
        joints: &it.ev.joints,
        derivs: &it.derivs,
        gk1: problem.rows.branch.gk1.as_f64(),
        n_ref: problem.n_ref,
        terminal: problem.terminal,
    };
    let bounds = Bounds {
        intervals: problem.intervals,
        trust,
        steps: problem.steps,
        pinned: problem.pinned,
    };
    match acc {
        Some(a) => {
            let current = a.current(&it.ev.joints);
            let v = violation_of(&current, &a.limit);
            let rows = AccelerationRows {
                stencils: &a.stencils,
                limit: a.limit,
                current: &current,
                violation: if v > ACCELERATION_TOLERANCE { v } else { 0.0 },
            };
            model::assemble_with_acceleration(ctx, &lin, &bounds, &rows)
        }
        None => model::assemble(ctx, &lin, &bounds),
    }
}

/// What one iteration did: the cost decrease of the accepted step (`None`: rejected),
/// whether it was restoring the acceleration limit, max|δ|, and the cost after it.
struct Outcome {
    gain: Option<f64>,
    restoring: bool,
    step: f64,
    total: f64,
}

/// The trust region after an iteration, or why the loop stops: an accepted step doubles
/// it (up to 8× its start, 1× while restoring the acceleration limit), a rejected one
/// quarters it.
fn next_trust(o: &Outcome, trust: f64, qs: &QpSettings) -> std::result::Result<f64, StopReason> {
    match o.gain {
        Some(gain) => {
            // Restoring the acceleration limit: no long steps (the linearised rows on q̈
            // are poor far from the iterate).
            let cap = if o.restoring { 1.0 } else { 8.0 };
            let trust = (2.0 * trust).min(cap * qs.trust_region);
            if o.step < qs.tolerance {
                return Err(StopReason::StepTolerance);
            }
            if !o.restoring && gain <= COST_TOLERANCE * o.total.abs().max(1.0) {
                // Gauss–Newton creeps on large-residual costs: stop when a whole accepted
                // step no longer changes the cost.
                return Err(StopReason::CostTolerance);
            }
            Ok(trust)
        }
        None => {
            let trust = trust * 0.25;
            if trust < qs.tolerance || o.step < qs.tolerance {
                return Err(StopReason::TrustRegionCollapsed);
            }
            Ok(trust)
        }
    }
}
