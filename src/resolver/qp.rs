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
//! quartered. The loop stops when max|δ| < tolerance, Δ < tolerance, or after
//! `max_iterations`.

use super::candidates::{evaluate_cell, CandidateGrid, Cell, PathRows};
use super::cost::{self, CostTerms, Weights};
use super::dp::{within_step, StartPath};
use super::{HoldTheta2, ResolverSettings};
use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::joint_trajectory::{acceleration_stencils, joint_derivatives};
use crate::joints::wrap_to_pi;
use crate::trajectory::{Sample, TimeScale};
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus,
};
use model::{AccelerationRows, Bounds, Derivs, Linearisation, Model};

pub(crate) mod model;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// Relative cost decrease below which an accepted step ends the SQP.
pub const COST_TOLERANCE: f64 = 1e-10;

/// Why the SQP stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// An accepted step was shorter than the tolerance: converged.
    StepTolerance,
    /// Steps kept being rejected until the trust region fell below the tolerance: no
    /// further progress possible from this iterate (a stall, not a proof of optimality).
    TrustRegionCollapsed,
    /// An accepted step lowered the cost by less than [`COST_TOLERANCE`] (relative):
    /// converged in cost.
    CostTolerance,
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
    fn starting_at(terms: CostTerms) -> Self {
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
            StopReason::StepTolerance | StopReason::CostTolerance
        )
    }
}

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

/// One Clarabel solve: its status, the step δ and its interior-point iterations.
struct Solve {
    status: SolveStatus,
    delta: Vec<f64>,
    iterations: u32,
}

/// Solve `model` once with `settings`.
fn solve(model: &Model, settings: &DefaultSettings<f64>) -> Result<Solve> {
    let mut solver = DefaultSolver::new(
        &model.p,
        &model.q,
        &model.a,
        &model.b,
        &model.cones,
        settings.clone(),
    )
    .map_err(|e| Error::Solver {
        status: format!("problem data rejected: {e:?}"),
    })?;
    solver.solve();
    Ok(Solve {
        status: SolveStatus::from(solver.solution.status),
        delta: solver.solution.x,
        iterations: solver.info.iterations,
    })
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
        return Err(Error::SizeMismatch {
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
        return Err(Error::Solver {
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

/// Clarabel's settings, the same for every solve.
fn clarabel_settings() -> Result<DefaultSettings<f64>> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
        .map_err(|e| Error::Solver {
            status: format!("settings: {e:?}"),
        })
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
    arm: &'a Arm,
    grid: PathRows<'a>,
    settings: &'a ResolverSettings,
    weights: &'a Weights,
    omega_ref: f64,
    /// The joint-step limit of each step (from sample i to i + 1).
    step_limits: &'a [[f64; 7]],
    n_ref: usize,
    terminal: f64,
    acc: Option<&'a AccelerationLimit<'a>>,
}

/// The iterate φ̄ + δ when it is admissible at every sample, keeps the joint-speed limit
/// and does not raise the true cost; `None` otherwise.
fn try_step(ctx: &StepContext, it: &Iterate, delta: &[f64]) -> Option<Iterate> {
    let n = it.phi.len();
    let cand: Vec<f64> = it.phi.iter().zip(delta).map(|(p, d)| p + d).collect();
    let e2 = evaluate_path(ctx.arm, ctx.grid, ctx.settings, &cand).ok()?;
    if !(1..n).all(|i| within_step(&e2.joints[i - 1], &e2.joints[i], &ctx.step_limits[i - 1])) {
        return None;
    }
    let t2 = cost::evaluate_window(
        ctx.weights,
        &cand,
        &e2.joints,
        &e2.omega,
        ctx.omega_ref,
        ctx.n_ref,
        ctx.terminal,
    );
    let violation = ctx.acc.map_or(0.0, |a| a.violation(&e2.joints));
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
    check_sizes(grid, start)?;
    if samples.len() != start.phi.len() {
        return Err(Error::SizeMismatch {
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
    refine_rows_limited(
        arm,
        &problem,
        start.phi.clone(),
        weights,
        settings,
        omega_ref,
        (qs.max_iterations, qs.trust_region),
        acc.as_ref(),
    )
}

/// The joint-acceleration limit of an SQP run: limits, time laws, q̈ stencils.
pub(crate) struct AccelerationLimit<'a> {
    limit: [f64; 7],
    scales: &'a [TimeScale],
    stencils: Vec<(usize, Vec<f64>)>,
}

/// Violations up to this (relative to the limit) count as within it in the SQP (the
/// verification allows 10⁻⁶).
const ACCELERATION_TOLERANCE: f64 = 1e-7;

impl AccelerationLimit<'_> {
    /// max_ij |q̈_ij| / limit_j − 1 (≥ 0) of the path `joints`, q̈ by
    /// [`joint_derivatives`] (what `trajectory.csv` writes); +∞ if it cannot be computed.
    fn violation(&self, joints: &[[f64; 7]]) -> f64 {
        match joint_derivatives(self.scales, joints) {
            Ok(d) => violation_of(&d.accelerations, &self.limit),
            Err(_) => f64::INFINITY,
        }
    }

    /// q̈ at every sample from the stencils, on the joints unwrapped.
    fn current(&self, joints: &[[f64; 7]]) -> Vec<[f64; 7]> {
        let mut u = joints.to_vec();
        for i in 1..u.len() {
            for j in 0..7 {
                u[i][j] = crate::trajectory::so3::unwrap_near(joints[i][j], u[i - 1][j]);
            }
        }
        self.stencils
            .iter()
            .map(|(lo, c)| {
                std::array::from_fn(|j| c.iter().enumerate().map(|(k, w)| w * u[lo + k][j]).sum())
            })
            .collect()
    }
}

/// max_ij |a_ij| / limit_j − 1, at least 0 (joints with an infinite limit skipped).
pub(crate) fn violation_of(acc: &[[f64; 7]], limit: &[f64; 7]) -> f64 {
    let mut v = 0.0f64;
    for a in acc {
        for j in (0..7).filter(|&j| limit[j].is_finite()) {
            v = v.max(a[j].abs() / limit[j] - 1.0);
        }
    }
    v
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
#[allow(clippy::too_many_arguments)]
pub(crate) fn refine_rows(
    arm: &Arm,
    problem: &WindowProblem,
    phi: Vec<f64>,
    weights: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
    iterations: (usize, f64),
) -> Result<(Vec<f64>, QpReport)> {
    refine_rows_limited(
        arm, problem, phi, weights, settings, omega_ref, iterations, None,
    )
}

/// [`refine_rows`] with an optional joint-acceleration limit. While the iterate breaks
/// it, a step is accepted when it lowers the violation (whatever the cost: restoring
/// the limit first); within it, when it stays within and does not raise the cost.
#[allow(clippy::too_many_arguments)]
fn refine_rows_limited(
    arm: &Arm,
    problem: &WindowProblem,
    phi: Vec<f64>,
    weights: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
    iterations: (usize, f64),
    acc: Option<&AccelerationLimit>,
) -> Result<(Vec<f64>, QpReport)> {
    let grid = problem.rows;
    let n = phi.len();
    if n < 2
        || grid.problems.len() != n
        || grid.singular.len() != n
        || problem.intervals.len() != n
        || problem.steps.len() + 1 != n
        || problem.pinned > n
    {
        return Err(Error::SizeMismatch {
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
    let qs = &settings.qp;
    let ev =
        evaluate_path(arm, grid, settings, &phi).map_err(|(i, cell)| Error::InadmissibleStart {
            index: i,
            phi: phi[i],
            reason: cell.describe(),
        })?;
    let (n_ref, terminal) = (problem.n_ref, problem.terminal);
    let terms = cost::evaluate_window(
        weights, &phi, &ev.joints, &ev.omega, omega_ref, n_ref, terminal,
    );
    let violation = acc.map_or(0.0, |a| a.violation(&ev.joints));
    let mut it = Iterate {
        phi,
        ev,
        terms,
        violation,
        derivs: Vec::new(),
    };
    let mut report = QpReport::starting_at(terms);
    let cl_settings = clarabel_settings()?;
    let (max_iterations, mut trust) = iterations;
    let step_limits: Vec<[f64; 7]> = problem
        .steps
        .iter()
        .map(|&dt| super::dp::joint_step_limit_dt(dt, qs.max_joint_speed))
        .collect();
    let gk1 = grid.branch.gk1.as_f64();
    for _ in 0..max_iterations {
        report.iterations += 1;
        if it.derivs.is_empty() {
            it.derivs = linearise(grid, &it);
        }
        let t0 = Instant::now();
        let lin = Linearisation {
            phi: &it.phi,
            joints: &it.ev.joints,
            derivs: &it.derivs,
            gk1,
            n_ref,
            terminal,
        };
        let bounds = Bounds {
            intervals: problem.intervals,
            trust,
            steps: problem.steps,
            pinned: problem.pinned,
        };
        let model = match acc {
            Some(a) => {
                let current = a.current(&it.ev.joints);
                let v = violation_of(&current, &a.limit);
                let rows = AccelerationRows {
                    stencils: &a.stencils,
                    limit: a.limit,
                    current: &current,
                    violation: if v > ACCELERATION_TOLERANCE { v } else { 0.0 },
                };
                model::assemble_with_acceleration(
                    arm, weights, settings, omega_ref, &lin, &bounds, &rows,
                )
            }
            None => model::assemble(arm, weights, settings, omega_ref, &lin, &bounds),
        };
        let mut sol = solve(&model, &cl_settings)?;
        // With the acceleration slack the solution has one more entry (s).
        sol.delta.truncate(n);
        report.solve_seconds.push(t0.elapsed().as_secs_f64());
        report.solver_iterations.push(sol.iterations);
        report.last_status = Some(sol.status);
        if let Some(stop) = unusable(&sol, &report, settings, model.rows)? {
            report.stop = stop;
            break;
        }
        let mut delta = sol.delta;
        // Pinned samples do not move (the equality rows hold them to round-off).
        for d in delta.iter_mut().take(problem.pinned) {
            *d = 0.0;
        }
        let step = delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        let ctx = StepContext {
            arm,
            grid,
            settings,
            weights,
            omega_ref,
            step_limits: &step_limits,
            n_ref,
            terminal,
            acc,
        };
        let mut gain = 0.0;
        let restoring = it.violation > ACCELERATION_TOLERANCE;
        let accepted = match try_step(&ctx, &it, &delta) {
            Some(next) => {
                gain = it.terms.total - next.terms.total;
                it = next;
                true
            }
            None => false,
        };
        if accepted {
            report.accepted += 1;
            // Restoring the acceleration limit: no long steps (the linearised rows on q̈
            // are poor far from the iterate).
            let cap = if restoring { 1.0 } else { 8.0 };
            trust = (2.0 * trust).min(cap * qs.trust_region);
            if step < qs.tolerance {
                report.stop = StopReason::StepTolerance;
                break;
            }
            if !restoring && gain <= COST_TOLERANCE * it.terms.total.abs().max(1.0) {
                // Gauss–Newton creeps on large-residual costs: stop when a whole accepted
                // step no longer changes the cost.
                report.stop = StopReason::CostTolerance;
                break;
            }
        } else {
            trust *= 0.25;
            if trust < qs.tolerance || step < qs.tolerance {
                report.stop = StopReason::TrustRegionCollapsed;
                break;
            }
        }
    }
    report.fin = it.terms;
    Ok((it.phi, report))
}
