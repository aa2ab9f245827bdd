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
//! equalities GK1 (δ_{i+1} − δ_i) = −Δθ̄_i2 (a zero cone).
//!
//! P is pentadiagonal; Clarabel gets its upper triangle in CSC form. After each solve the
//! true cost is evaluated with the closed-form IK at φ̄ + δ: a step that lowers it and keeps
//! every sample admissible is accepted and Δ doubles (up to 8× its start), otherwise Δ is
//! quartered. The loop stops when max|δ| < tolerance, Δ < tolerance, or after
//! `max_iterations`.

use super::candidates::{evaluate_cell, CandidateGrid, Cell};
use super::cost::{self, CostTerms, Weights};
use super::dp::{within_step, StartPath};
use super::{HoldTheta2, ResolverSettings};
use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::joints::wrap_to_pi;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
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
struct Eval {
    joints: Vec<[f64; 7]>,
    omega: Vec<f64>,
}

/// Evaluate a path; `Err((sample, cell))` for the first sample not admissible there.
fn evaluate_path(
    arm: &Arm,
    grid: &CandidateGrid,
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
fn derivatives(
    grid: &CandidateGrid,
    i: usize,
    phi: f64,
    q0: &[f64; 7],
    w0: f64,
) -> ([f64; 7], f64, f64) {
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

/// Triplets → CSC (entries summed), `m × n`.
fn csc(m: usize, n: usize, mut t: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    t.sort_by_key(|e| (e.1, e.0));
    let mut colptr = vec![0usize; n + 1];
    let mut rowval = Vec::with_capacity(t.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(t.len());
    let mut last: Option<(usize, usize)> = None;
    for (r, c, v) in t {
        if last == Some((r, c)) {
            if let Some(x) = nzval.last_mut() {
                *x += v;
            }
            continue;
        }
        rowval.push(r);
        nzval.push(v);
        colptr[c + 1] += 1;
        last = Some((r, c));
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// Refine `start` by SQP. `dt` is the sample spacing in seconds.
pub fn refine(
    arm: &Arm,
    grid: &CandidateGrid,
    start: &StartPath,
    weights: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
    dt: f64,
) -> Result<(Vec<f64>, QpReport)> {
    let n = start.phi.len();
    if n < 2
        || n != grid.rows
        || start.intervals.len() != n
        || grid.problems.len() != n
        || grid.singular.len() != n
    {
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
    let qs = &settings.qp;
    let g1 = grid.branch.gk1.as_f64();
    let scale = (n.max(2) - 1) as f64;
    let per_sample = 1.0 / n as f64;
    let mut phi = start.phi.clone();
    let mut ev =
        evaluate_path(arm, grid, settings, &phi).map_err(|(i, cell)| Error::InadmissibleStart {
            index: i,
            phi: phi[i],
            reason: cell.describe(),
        })?;
    let mut terms = cost::evaluate(weights, &phi, &ev.joints, &ev.omega, omega_ref);
    let mut report = QpReport {
        iterations: 0,
        accepted: 0,
        stop: StopReason::MaxIterations,
        last_status: None,
        solver_iterations: Vec::new(),
        solve_seconds: Vec::new(),
        initial: terms,
        fin: terms,
    };
    let limited: Vec<usize> = (0..7).filter(|&j| !arm.limits()[j].is_free()).collect();
    let mut trust = qs.trust_region;
    let mut derivs: Vec<([f64; 7], f64, f64)> = Vec::new();
    let step_limit = super::dp::joint_step_limit_dt(dt, qs.max_joint_speed);
    for _ in 0..qs.max_iterations {
        report.iterations += 1;
        // Derivatives change only when the iterate does.
        if derivs.is_empty() {
            derivs = (0..n)
                .into_par_iter()
                .map(|i| derivatives(grid, i, phi[i], &ev.joints[i], ev.omega[i]))
                .collect();
        }
        let t0 = Instant::now();
        // --- objective ---
        let mut p_t: Vec<(usize, usize, f64)> = Vec::with_capacity(5 * n);
        let mut q = vec![0.0; n];
        let add_p = |r: usize, c: usize, v: f64, p_t: &mut Vec<(usize, usize, f64)>| {
            let (r, c) = if r <= c { (r, c) } else { (c, r) };
            p_t.push((r, c, v));
        };
        for i in 0..n {
            let (_, w1, w2) = derivs[i];
            let c = weights.manipulability * per_sample / omega_ref;
            q[i] -= c * w1;
            add_p(i, i, -c * w2.min(0.0) + 2.0 * qs.proximal, &mut p_t);
        }
        // Pair terms (δ_i, δ_{i+1}): c·(r + b δ_{i+1} − a δ_i)².
        let pair = |i: usize,
                    c: f64,
                    r: f64,
                    a: f64,
                    b: f64,
                    q: &mut Vec<f64>,
                    p_t: &mut Vec<(usize, usize, f64)>| {
            add_p(i, i, 2.0 * c * a * a, p_t);
            add_p(i + 1, i + 1, 2.0 * c * b * b, p_t);
            add_p(i, i + 1, -2.0 * c * a * b, p_t);
            q[i] -= 2.0 * c * r * a;
            q[i + 1] += 2.0 * c * r * b;
        };
        for i in 0..n.saturating_sub(1) {
            let (ga, _, _) = derivs[i];
            let (gb, _, _) = derivs[i + 1];
            for j in 0..7 {
                let c = weights.travel * scale * weights.joint_weights[j];
                if c > 0.0 {
                    let r = wrap_to_pi(ev.joints[i + 1][j] - ev.joints[i][j]);
                    pair(i, c, r, ga[j], gb[j], &mut q, &mut p_t);
                }
            }
            if weights.theta2_hold > 0.0 {
                let r = wrap_to_pi(ev.joints[i + 1][1] - ev.joints[i][1]);
                pair(i, weights.theta2_hold * scale, r, g1, g1, &mut q, &mut p_t);
            }
        }
        if weights.smoothness > 0.0 {
            let c = weights.smoothness * scale * scale * scale;
            for i in 1..n.saturating_sub(1) {
                let r = phi[i + 1] - 2.0 * phi[i] + phi[i - 1];
                let idx = [i - 1, i, i + 1];
                let v = [1.0, -2.0, 1.0];
                for a in 0..3 {
                    q[idx[a]] += 2.0 * c * r * v[a];
                    for b in a..3 {
                        add_p(idx[a], idx[b], 2.0 * c * v[a] * v[b], &mut p_t);
                    }
                }
            }
        }
        // Scale the objective so that P's largest diagonal entry is 1: the terms grow like
        // N and N³, and Clarabel's absolute tolerances expect O(1) data (without this it
        // stops with InsufficientProgress from N ≈ 3000).
        let p_scale = p_t
            .iter()
            .filter(|(r, c, _)| r == c)
            .map(|e| e.2)
            .fold(0.0f64, f64::max)
            .max(1e-300);
        for e in &mut p_t {
            e.2 /= p_scale;
        }
        for v in &mut q {
            *v /= p_scale;
        }
        let p_mat = csc(n, n, p_t);
        // --- constraints: zero cone (exact hold) first, then inequalities ---
        let mut a_t: Vec<(usize, usize, f64)> = Vec::new();
        let mut b = Vec::new();
        let mut row = 0;
        let exact = settings.hold_theta2 == HoldTheta2::Exact;
        if exact {
            for i in 0..n - 1 {
                let d2 = wrap_to_pi(ev.joints[i + 1][1] - ev.joints[i][1]);
                a_t.push((row, i + 1, g1));
                a_t.push((row, i, -g1));
                b.push(-d2);
                row += 1;
            }
        }
        let n_eq = row;
        for i in 0..n {
            let [lo, hi] = start.intervals[i];
            let up = (hi - phi[i]).min(trust).max(0.0);
            let dn = (phi[i] - lo).min(trust).max(0.0);
            a_t.push((row, i, 1.0));
            b.push(up);
            a_t.push((row + 1, i, -1.0));
            b.push(dn);
            row += 2;
        }
        for &j in &limited {
            let l = arm.limits()[j];
            for i in 0..n {
                let g = derivs[i].0[j];
                a_t.push((row, i, g));
                b.push(l.max() - ev.joints[i][j]);
                a_t.push((row + 1, i, -g));
                b.push(ev.joints[i][j] - l.min());
                row += 2;
            }
        }
        if let Some(vmax) = qs.max_joint_speed {
            let lim = vmax * dt;
            for i in 0..n.saturating_sub(1) {
                for j in 0..7 {
                    let (ga, gb) = (derivs[i].0[j], derivs[i + 1].0[j]);
                    let r = wrap_to_pi(ev.joints[i + 1][j] - ev.joints[i][j]);
                    a_t.push((row, i + 1, gb));
                    a_t.push((row, i, -ga));
                    b.push(lim - r);
                    a_t.push((row + 1, i + 1, -gb));
                    a_t.push((row + 1, i, ga));
                    b.push(lim + r);
                    row += 2;
                }
            }
        }
        let a_mat = csc(row, n, a_t);
        let mut cones = Vec::new();
        if n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_eq));
        }
        cones.push(SupportedConeT::NonnegativeConeT(row - n_eq));
        let cl_settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .build()
            .map_err(|e| Error::Solver {
                status: format!("settings: {e:?}"),
            })?;
        let mut solver =
            DefaultSolver::new(&p_mat, &q, &a_mat, &b, &cones, cl_settings).map_err(|e| {
                Error::Solver {
                    status: format!("problem data rejected: {e:?}"),
                }
            })?;
        solver.solve();
        report.solve_seconds.push(t0.elapsed().as_secs_f64());
        report.solver_iterations.push(solver.info.iterations);
        let status = SolveStatus::from(solver.solution.status);
        report.last_status = Some(status);
        if status.is_infeasible() {
            // δ = 0 satisfies every constraint by construction (the DP keeps limits and
            // speeds), so this is numerical. Keep verified progress; with none, fail.
            if report.accepted > 0 {
                report.stop = StopReason::SolverStopped;
                break;
            }
            return Err(Error::Solver {
                status: format!(
                    "{status:?} at SQP iteration {} ({} samples, {} constraints{})",
                    report.iterations,
                    n,
                    row,
                    if exact { ", θ2 held exactly" } else { "" }
                ),
            });
        }
        if !status.is_solved() {
            // Numerical trouble or iteration limit: keep the last accepted iterate.
            report.stop = StopReason::SolverStopped;
            break;
        }
        let delta = &solver.solution.x;
        let step = delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        let cand: Vec<f64> = phi.iter().zip(delta).map(|(p, d)| p + d).collect();
        let speed_ok =
            |e: &Eval| (1..n).all(|i| within_step(&e.joints[i - 1], &e.joints[i], step_limit));
        let mut gain = 0.0;
        let accepted = match evaluate_path(arm, grid, settings, &cand) {
            Ok(e2) if speed_ok(&e2) => {
                let t2 = cost::evaluate(weights, &cand, &e2.joints, &e2.omega, omega_ref);
                if t2.total <= terms.total {
                    gain = terms.total - t2.total;
                    phi = cand;
                    ev = e2;
                    terms = t2;
                    derivs.clear();
                    true
                } else {
                    false
                }
            }
            _ => false,
        };
        if accepted {
            report.accepted += 1;
            trust = (2.0 * trust).min(8.0 * qs.trust_region);
            if step < qs.tolerance {
                report.stop = StopReason::StepTolerance;
                break;
            }
            if gain <= COST_TOLERANCE * terms.total.abs().max(1.0) {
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
    report.fin = terms;
    Ok((phi, report))
}
