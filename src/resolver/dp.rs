//! Stage 2: the global choice. Dynamic programming over the candidate grid picks, for a
//! fixed branch, the sequence of admissible cells of least cost
//!
//! V_i(k) = c_node(i, k) + min_{|k − k'| ≤ K} [V_{i−1}(k') + c_edge(i, k', k)],
//!
//! with c_node = −w_ω·ω_ik/(N·ω_ref) and
//! c_edge = (N−1)·[w_q Σ_j W_j Δθ_j² + w_2 Δθ_2² + w_φ Δφ²] (first differences of φ stand in
//! for the QP's second differences). K = ⌈max_phi_step / δφ⌉ cells; the grid is a circle, so
//! the window wraps through ±π. Rows are computed in parallel over k, each cell on its own,
//! and ties go to the lowest offset: the result does not depend on the thread count.
//! Cost O(N·M·(2K+1)).
//!
//! The backtracked path also gives, per sample, the connected run of admissible cells that
//! contains it: the interval the QP may move in.
//!
//! With θ2 held exactly, θ2 = GK1·φ + φ_SM is one constant c for the whole path, so
//! φ_i = GK1·(c − φ_SM,i): the DP is replaced by a scan over c ([`theta2_constant`]).

use super::candidates::{evaluate_cell, CandidateGrid, Cell};
use super::cost::{self, step_cost, Weights};
use super::ResolverSettings;
use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::joints::{unwrap_angles, wrap_to_pi};
use crate::trajectory::Sample;
use rayon::prelude::*;
use std::f64::consts::PI;

/// A start path for the QP.
#[derive(Debug, Clone)]
pub struct StartPath {
    /// φ per sample, unwrapped (continuous).
    pub phi: Vec<f64>,
    /// Admissible interval [lo, hi] per sample, in the same unwrapped frame.
    pub intervals: Vec<[f64; 2]>,
    /// Total cost of the path under the DP's (or the scan's) model.
    pub cost: f64,
}

/// The grid and the samples must describe the same ≥ 2 samples.
pub(crate) fn check_sizes(grid: &CandidateGrid, samples: &[Sample]) -> Result<()> {
    let ok = grid.rows >= 2
        && grid.rows == samples.len()
        && grid.problems.len() == grid.rows
        && grid.singular.len() == grid.rows
        && grid.cells.len() == grid.rows * grid.cols()
        && grid.cols() >= 2;
    if ok {
        Ok(())
    } else {
        Err(Error::SizeMismatch {
            what: "candidate grid rows (≥ 2) against samples",
            expected: samples.len(),
            got: grid.rows,
        })
    }
}

/// The largest change of each joint allowed between consecutive samples (rad), +∞ without
/// a speed limit.
pub(crate) fn joint_step_limit(samples: &[Sample], settings: &ResolverSettings) -> [f64; 7] {
    match (samples.first(), samples.last()) {
        (Some(a), Some(b)) if samples.len() > 1 => joint_step_limit_dt(
            (b.t - a.t) / (samples.len() - 1) as f64,
            settings.qp.max_joint_speed,
        ),
        _ => [f64::INFINITY; 7],
    }
}

/// `max_joint_speed · dt` per joint, +∞ without a limit.
pub(crate) fn joint_step_limit_dt(dt: f64, max_joint_speed: Option<[f64; 7]>) -> [f64; 7] {
    max_joint_speed.map_or([f64::INFINITY; 7], |v| v.map(|vj| vj * dt))
}

/// Whether every joint j moves by at most `limit[j]` from `a` to `b` (mod 2π).
#[inline]
pub(crate) fn within_step(a: &[f64; 7], b: &[f64; 7], limit: &[f64; 7]) -> bool {
    (0..7).all(|j| limit[j].is_infinite() || wrap_to_pi(b[j] - a[j]).abs() <= limit[j])
}

/// Number of window cells for a step of at most `max_step` rad on a grid of `m` cells
/// (at least 1, at most half the circle).
fn window(max_step: f64, m: usize) -> usize {
    let dphi = 2.0 * PI / m as f64;
    let cells = (max_step / dphi + 1e-9).floor();
    (if cells.is_finite() {
        cells.min(m as f64)
    } else {
        1.0
    } as usize)
        .clamp(1, m / 2)
}

/// Run the DP on `grid`.
pub fn dynamic_programming(
    grid: &CandidateGrid,
    samples: &[Sample],
    weights: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
) -> Result<StartPath> {
    let (n, m) = (grid.rows, grid.cols());
    check_sizes(grid, samples)?;
    let k_win = window(settings.max_phi_step, m) as isize;
    let dphi = 2.0 * PI / m as f64;
    let scale = (n.max(2) - 1) as f64;
    let per_sample = 1.0 / n as f64;
    let speed_step = joint_step_limit(samples, settings);
    let node = |i: usize, k: usize| -> f64 {
        -weights.manipulability * grid.omega[grid.idx(i, k)] / omega_ref * per_sample
    };
    let mut v: Vec<f64> = (0..m)
        .map(|k| {
            if grid.admissible(0, k) {
                node(0, k)
            } else {
                f64::INFINITY
            }
        })
        .collect();
    let mut back: Vec<i32> = vec![0; n * m];
    for i in 1..n {
        let row: Vec<(f64, i32)> = (0..m)
            .into_par_iter()
            .with_min_len(64)
            .map(|k| {
                if !grid.admissible(i, k) {
                    return (f64::INFINITY, 0);
                }
                let qk = &grid.joints[grid.idx(i, k)];
                let mut best = f64::INFINITY;
                let mut best_d = 0i32;
                for d in -k_win..=k_win {
                    let kp = (k as isize + d).rem_euclid(m as isize) as usize;
                    let vp = v[kp];
                    if !vp.is_finite() {
                        continue;
                    }
                    let qp = &grid.joints[grid.idx(i - 1, kp)];
                    if !within_step(qp, qk, &speed_step) {
                        continue;
                    }
                    let step = d as f64 * dphi;
                    let e = scale * (step_cost(weights, qp, qk) + weights.smoothness * step * step);
                    if vp + e < best {
                        best = vp + e;
                        best_d = d as i32;
                    }
                }
                (best + node(i, k), best_d)
            })
            .collect();
        if row.iter().all(|(c, _)| !c.is_finite()) {
            return Err(Error::NoAdmissiblePhi {
                index: i,
                t: samples[i].t,
                reason: format!(
                    "branch {}: no admissible phi within ResolverSettings::max_phi_step = {} rad{} of an admissible phi at the previous sample",
                    grid.branch,
                    settings.max_phi_step,
                    if speed_step.iter().any(|l| l.is_finite()) { " and within QpSettings::max_joint_speed" } else { "" }
                ),
            });
        }
        for (k, (c, d)) in row.into_iter().enumerate() {
            v[k] = c;
            back[i * m + k] = d;
        }
    }
    // Best end cell (lowest index on ties), then backtrack.
    let mut k_end = 0;
    for k in 1..m {
        if v[k] < v[k_end] {
            k_end = k;
        }
    }
    let total = v[k_end];
    let mut cols = vec![0usize; n];
    cols[n - 1] = k_end;
    for i in (1..n).rev() {
        let d = back[i * m + cols[i]] as isize;
        cols[i - 1] = (cols[i] as isize + d).rem_euclid(m as isize) as usize;
    }
    // Unwrap with the DP's own steps: φ_i = φ_{i−1} − d_i·δφ (k_{i−1} = k_i + d_i).
    let mut phi = vec![grid.phis[cols[0]]; n];
    for i in 1..n {
        phi[i] = phi[i - 1] - back[i * m + cols[i]] as f64 * dphi;
    }
    let intervals = (0..n)
        .map(|i| run_interval(grid, i, cols[i], phi[i]))
        .collect();
    Ok(StartPath {
        phi,
        intervals,
        cost: total,
    })
}

/// On a circle of `m` cells, how many consecutive cells left and right of `k` satisfy
/// `ok` (each at most m − 1).
fn circular_run(m: usize, k: usize, ok: impl Fn(usize) -> bool) -> (usize, usize) {
    let mut left = 0;
    while left < m - 1 && ok((k + m - left - 1) % m) {
        left += 1;
    }
    let mut right = 0;
    while right < m - 1 && ok((k + right + 1) % m) {
        right += 1;
    }
    (left, right)
}

/// The connected admissible run of row `i` containing column `k`, as an interval around the
/// unwrapped `phi` of that column (cell centres of the run's end cells).
fn run_interval(grid: &CandidateGrid, i: usize, k: usize, phi: f64) -> [f64; 2] {
    let m = grid.cols();
    let dphi = 2.0 * PI / m as f64;
    let (left, right) = circular_run(m, k, |c| grid.admissible(i, c));
    if left + right + 1 >= m {
        // The whole circle is admissible: allow half a turn either way.
        return [phi - PI + dphi, phi + PI - dphi];
    }
    [phi - left as f64 * dphi, phi + right as f64 * dphi]
}

/// The θ2-constant start path: scan c = θ2 over the grid, keep the values for which every
/// sample is admissible, take the one of least cost (lowest index on ties). The interval of
/// each sample is the admissible run of c around the best, mapped to φ.
pub fn theta2_constant(
    arm: &Arm,
    grid: &CandidateGrid,
    samples: &[Sample],
    weights: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
) -> Result<StartPath> {
    check_sizes(grid, samples)?;
    let n = grid.rows;
    let cs = grid.phis.clone();
    let m = cs.len();
    let g1 = grid.branch.gk1.as_f64();
    let path_for = |c: f64| -> Vec<f64> {
        unwrap_angles(
            (0..n).map(|i| wrap_to_pi(g1 * (c - grid.problems[i].phi_sm(grid.branch.gk1)))),
        )
    };
    // Ok(cost) when every sample is admissible; Err((first failing sample, why)).
    let speed_step = joint_step_limit(samples, settings);
    let scored: Vec<std::result::Result<f64, (usize, &'static str)>> = cs
        .par_iter()
        .map(|&c| {
            let phi = path_for(c);
            let mut joints: Vec<[f64; 7]> = Vec::with_capacity(n);
            let mut omega = Vec::with_capacity(n);
            for i in 0..n {
                let (cell, w, q) = evaluate_cell(
                    arm,
                    &grid.problems[i],
                    &grid.singular[i],
                    settings,
                    phi[i],
                    grid.branch,
                );
                if cell != Cell::Admissible {
                    return Err((i, cell.describe()));
                }
                if i > 0 && !within_step(&joints[i - 1], &q, &speed_step) {
                    return Err((i, "over QpSettings::max_joint_speed"));
                }
                joints.push(q);
                omega.push(w);
            }
            Ok(cost::evaluate(weights, &phi, &joints, &omega, omega_ref).total)
        })
        .collect();
    let mut best: Option<(usize, f64)> = None;
    for (k, s) in scored.iter().enumerate() {
        if let Ok(c) = s {
            if best.map_or(true, |(_, b)| *c < b) {
                best = Some((k, *c));
            }
        }
    }
    let Some((kb, cost)) = best else {
        // Report the constant θ2 that gets furthest along the path, and why it stops.
        let (k, (index, why)) = scored
            .iter()
            .enumerate()
            .filter_map(|(k, s)| s.err().map(|e| (k, e)))
            .fold((0, (0, "")), |a, b| if b.1 .0 > a.1 .0 { b } else { a });
        return Err(Error::NoAdmissiblePhi {
            index,
            t: samples.get(index).map_or(0.0, |s| s.t),
            reason: format!(
                "branch {}: no constant theta2 keeps every sample admissible (HoldTheta2::Exact); the best, theta2 = {:.4} rad, fails here ({why}); use a weight instead",
                grid.branch, cs[k]
            ),
        });
    };
    let dc = 2.0 * PI / m as f64;
    let (left, right) = circular_run(m, kb, |c| scored[c].is_ok());
    let (lo, hi) = (-(left as f64) * dc, right as f64 * dc);
    let (dlo, dhi) = if g1 > 0.0 { (lo, hi) } else { (-hi, -lo) };
    let phi = path_for(cs[kb]);
    let intervals = phi.iter().map(|&p| [p + dlo, p + dhi]).collect();
    Ok(StartPath {
        phi,
        intervals,
        cost,
    })
}
