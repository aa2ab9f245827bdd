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

mod forward;
mod kernel;

use kernel::RowModel;
pub(crate) use kernel::{BandCells, BandEdges, BandRelax, BandRow, BandV};

use super::candidates::{evaluate_cell, CandidateGrid, Cell};
use super::cost::{self, Weights};
use super::ResolverSettings;
use crate::arm::Arm;
use crate::joints::{unwrap_angles, wrap_to_pi};
use crate::resolver::error::{ResolveError, Result};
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
        Err(ResolveError::SizeMismatch {
            what: "candidate grid rows (≥ 2) against samples",
            expected: samples.len(),
            got: grid.rows,
        })
    }
}

/// The largest change of each joint allowed from sample `i − 1` to sample `i` (rad):
/// `max_joint_speed · (t_i − t_{i−1})`, per step (samples need not be evenly spaced in
/// time); +∞ without a speed limit.
pub(crate) fn joint_step_limit(
    samples: &[Sample],
    i: usize,
    settings: &ResolverSettings,
) -> [f64; 7] {
    match (
        i.checked_sub(1).and_then(|h| samples.get(h)),
        samples.get(i),
    ) {
        (Some(a), Some(b)) => joint_step_limit_dt(b.t - a.t, settings.qp.max_joint_speed),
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
pub(crate) fn window(max_step: f64, m: usize) -> usize {
    let dphi = 2.0 * PI / m as f64;
    let cells = (max_step / dphi + 1e-9).floor();
    (if cells.is_finite() {
        cells.min(m as f64)
    } else {
        1.0
    } as usize)
        .clamp(1, m / 2)
}

/// Run the DP on `grid`, its columns split into as many strips as rayon has threads (when
/// the grid is wide enough for the strips' halos to be small); the result does not depend
/// on the split.
pub fn dynamic_programming(
    grid: &CandidateGrid,
    samples: &[Sample],
    weights: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
) -> Result<StartPath> {
    let k_win = window(settings.max_phi_step, grid.cols());
    let strips = strip_count(grid.cols(), k_win, rayon::current_num_threads());
    dp_with(
        grid,
        samples,
        weights,
        settings,
        omega_ref,
        DpRun::strips(strips),
    )
}

/// Strips for a grid of `m` columns and window K on `threads` threads: one per thread while
/// each strip stays at least [`MIN_STRIP_HALOS`] halos (R·K columns) wide, else fewer.
fn strip_count(m: usize, k_win: usize, threads: usize) -> usize {
    let halo = forward::STRIP_ROWS * k_win;
    threads.min(m / (MIN_STRIP_HALOS * halo).max(1)).max(1)
}

/// A strip is at least this many halos wide (the halo work is then ≲ 1/(2·this) of it).
const MIN_STRIP_HALOS: usize = 4;

/// How [`dp_with`] runs: on `strips` column strips; for the tests, `scalar_only` relaxes
/// every row with the scalar reference (`RowModel::relax_scalar`) instead of the
/// vectorised kernel, and `record` receives V of every cell (row-major N×M).
struct DpRun<'r> {
    strips: usize,
    scalar_only: bool,
    record: Option<&'r mut Vec<f64>>,
}

impl<'r> DpRun<'r> {
    /// On `strips` strips, the vectorised kernel, nothing recorded.
    fn strips(strips: usize) -> Self {
        DpRun {
            strips,
            scalar_only: false,
            record: None,
        }
    }
}

/// The back-pointer offsets d ∈ [−K, K] of every cell (row-major N×M): one byte a cell
/// when K ≤ 127 (the offsets then fit exactly), else four.
enum BackTable {
    Narrow(Vec<i8>),
    Wide(Vec<i32>),
}

impl BackTable {
    /// `len` offsets of 0, for a window of ±`k_win`.
    fn new(len: usize, k_win: usize) -> Self {
        if k_win <= i8::MAX as usize {
            BackTable::Narrow(vec![0; len])
        } else {
            BackTable::Wide(vec![0; len])
        }
    }

    /// Offsets `d` (each within ±K) from position `at` on.
    fn set(&mut self, at: usize, d: &[i32]) {
        match self {
            BackTable::Narrow(b) => {
                for (x, &d) in b[at..at + d.len()].iter_mut().zip(d) {
                    // |d| ≤ K ≤ 127: exact.
                    *x = d as i8;
                }
            }
            BackTable::Wide(b) => b[at..at + d.len()].copy_from_slice(d),
        }
    }

    /// The offset at `at`.
    fn get(&self, at: usize) -> i32 {
        match self {
            BackTable::Narrow(b) => i32::from(b[at]),
            BackTable::Wide(b) => b[at],
        }
    }
}

/// [`dynamic_programming`] as `run` says.
fn dp_with(
    grid: &CandidateGrid,
    samples: &[Sample],
    weights: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
    run: DpRun,
) -> Result<StartPath> {
    let DpRun {
        strips,
        scalar_only,
        mut record,
    } = run;
    let (n, m) = (grid.rows, grid.cols());
    check_sizes(grid, samples)?;
    let k_win = window(settings.max_phi_step, m);
    let dphi = 2.0 * PI / m as f64;
    let scale = (n.max(2) - 1) as f64;
    let limited = settings
        .qp
        .max_joint_speed
        .is_some_and(|v| v.iter().any(|l| l.is_finite()));
    let pass = forward::Pass {
        grid,
        samples,
        settings,
        w_omega: weights.manipulability,
        omega_ref,
        per_sample: 1.0 / n as f64,
        scalar_only,
        record: record.is_some(),
    };
    let mut v: Vec<f64> = (0..m)
        .map(|k| {
            if grid.admissible(0, k) {
                pass.node(grid.idx(0, k))
            } else {
                f64::INFINITY
            }
        })
        .collect();
    let mut back = BackTable::new(n * m, k_win);
    if let Some(table) = record.as_deref_mut() {
        table.clear();
        table.resize(n * m, f64::NAN);
        table[..m].copy_from_slice(&v);
    }
    let model = RowModel::new(weights, k_win, scale, [f64::INFINITY; 7], dphi);
    let mut strips = forward::Strip::split(m, strips, &model);
    let rows = forward::block_rows(strips.len());
    // Each strip solves the joints of its rows into its own row buffers (the grid does
    // not store them), the row before a block carried over from the block before.
    let mut i0 = 1;
    while i0 < n {
        let i1 = (i0 + rows).min(n);
        let blocks: Vec<forward::Block> = if strips.len() == 1 {
            strips
                .iter_mut()
                .map(|s| s.run(&pass, i0, i1, &v))
                .collect()
        } else {
            strips
                .par_iter_mut()
                .map(|s| s.run(&pass, i0, i1, &v))
                .collect()
        };
        for (s, b) in strips.iter().zip(&blocks) {
            let (a, w) = (s.first, s.width);
            v[a..a + w].copy_from_slice(&b.v);
            for (r, own) in b.back.chunks_exact(w).enumerate() {
                let row = (i0 + r) * m;
                back.set(row + a, own);
            }
            if let Some(table) = record.as_deref_mut() {
                for (r, own) in b.v_rows.chunks_exact(w).enumerate() {
                    let row = (i0 + r) * m;
                    table[row + a..row + a + w].copy_from_slice(own);
                }
            }
        }
        if let Some(r) = (0..i1 - i0).find(|&r| !blocks.iter().any(|b| b.live[r])) {
            let i = i0 + r;
            return Err(ResolveError::NoAdmissiblePhi {
                index: i,
                t: samples[i].t,
                reason: format!(
                    "branch {}: no admissible phi within ResolverSettings::max_phi_step = {} rad{} of an admissible phi at the previous sample",
                    grid.branch,
                    settings.max_phi_step,
                    if limited { " and within QpSettings::max_joint_speed" } else { "" }
                ),
            });
        }
        i0 = i1;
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
        let d = back.get(i * m + cols[i]) as isize;
        cols[i - 1] = (cols[i] as isize + d).rem_euclid(m as isize) as usize;
    }
    // Unwrap with the DP's own steps: φ_i = φ_{i−1} − d_i·δφ (k_{i−1} = k_i + d_i).
    let mut phi = vec![grid.phis[cols[0]]; n];
    for i in 1..n {
        phi[i] = phi[i - 1] - back.get(i * m + cols[i]) as f64 * dphi;
    }
    // The intervals in parallel (one walk over its run per sample: ~2 % of the plan's CPU
    // when it was the one sequential loop after the DP, `perf record` of Case 3).
    let intervals = (0..n)
        .into_par_iter()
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
pub(crate) fn circular_run(m: usize, k: usize, ok: impl Fn(usize) -> bool) -> (usize, usize) {
    // The neighbours k − 1, k − 2, … and k + 1, k + 2, … (mod m), wrapped by a compare
    // instead of an integer division per step.
    if m == 0 {
        return (0, 0);
    }
    let k = k % m;
    let mut left = 0;
    let mut c = k;
    while left < m - 1 {
        c = if c == 0 { m - 1 } else { c - 1 };
        if !ok(c) {
            break;
        }
        left += 1;
    }
    let mut right = 0;
    c = k;
    while right < m - 1 {
        c = if c + 1 == m { 0 } else { c + 1 };
        if !ok(c) {
            break;
        }
        right += 1;
    }
    (left, right)
}

/// [`circular_run`] for every column at once, in O(m) instead of O(run length) per column:
/// `runs[k] = (left, right)`. The online method keeps one per window row, which it asks for
/// its run once per window (H times) — there the per-column walk was the largest cost of a
/// window solve after the DP kernel.
pub(crate) fn circular_runs(m: usize, ok: impl Fn(usize) -> bool, runs: &mut Vec<(u32, u32)>) {
    runs.clear();
    let Some(z) = (0..m).find(|&c| !ok(c)) else {
        // The whole circle: every count is capped at m − 1.
        runs.resize(m, ((m - 1) as u32, (m - 1) as u32));
        return;
    };
    runs.resize(m, (0, 0));
    // From a failing cell z round the circle: left(k) = ok(k − 1) ? left(k − 1) + 1 : 0
    // (left(z + 1) = 0), and right likewise the other way.
    let mut run = 0u32;
    for i in 1..=m {
        let (k, before) = ((z + i) % m, (z + i - 1) % m);
        run = if ok(before) { run + 1 } else { 0 };
        runs[k].0 = run;
    }
    run = 0;
    for i in 1..=m {
        let (k, after) = ((z + m - i) % m, (z + m - i + 1) % m);
        run = if ok(after) { run + 1 } else { 0 };
        runs[k].1 = run;
    }
}

/// The connected admissible run of row `i` containing column `k`, as an interval around the
/// unwrapped `phi` of that column (cell centres of the run's end cells).
fn run_interval(grid: &CandidateGrid, i: usize, k: usize, phi: f64) -> [f64; 2] {
    let m = grid.cols();
    // Row i's cells (`grid.admissible(i, c)` without its bounds checks and index product).
    let row = &grid.cells[i * m..(i + 1) * m];
    interval_of_run(m, circular_run(m, k, |c| row[c] == Cell::Admissible), phi)
}

/// The interval of a run of `left` cells left and `right` right of a column at the
/// unwrapped `phi` (cell centres of the run's end cells), on a circle of `m` cells.
pub(crate) fn interval_of_run(m: usize, (left, right): (usize, usize), phi: f64) -> [f64; 2] {
    let dphi = 2.0 * PI / m as f64;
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
                if i > 0
                    && !within_step(&joints[i - 1], &q, &joint_step_limit(samples, i, settings))
                {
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
            if best.is_none_or(|(_, b)| *c < b) {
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
        return Err(ResolveError::NoAdmissiblePhi {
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

// The paper's Cases 1 and 3, built in code (`resolver::cases`).
#[cfg(test)]
mod tests {
    use super::kernel::{RowSoa, Span, DP_CHUNK};
    use super::*;
    use crate::isa::Isa;
    use crate::resolver::candidates;
    use crate::resolver::cases::{self, Case};

    fn case(name: &str, samples: usize, grid: usize) -> (Case, Vec<Sample>, CandidateGrid) {
        let mut p = match name {
            "case1" => cases::case1(),
            "case3" => cases::case3(),
            _ => panic!("no case {name}"),
        };
        p.settings = p.settings.modified(|b| b.grid = grid).unwrap();
        let s = p.trajectory.sample(samples).unwrap();
        let (problems, singular) = candidates::prepare(&p.arm, &s).unwrap();
        let g = candidates::evaluate(
            &p.arm,
            &s,
            &problems,
            &singular,
            &p.settings,
            p.branch,
            &|| {},
        );
        (p, s, g)
    }

    fn same(a: &Result<StartPath>, b: &Result<StartPath>) {
        match (a, b) {
            (Ok(a), Ok(b)) => {
                assert_eq!(
                    a.cost.to_bits(),
                    b.cost.to_bits(),
                    "{} vs {}",
                    a.cost,
                    b.cost
                );
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a.phi), bits(&b.phi));
                let flat =
                    |v: &[[f64; 2]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(flat(&a.intervals), flat(&b.intervals));
            }
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
            (a, b) => panic!(
                "{:?} vs {:?}",
                a.as_ref().map(|p| p.cost),
                b.as_ref().map(|p| p.cost)
            ),
        }
    }

    /// Every row of the kernel against the scalar reference, to the bit (V and offsets),
    /// on V from the scalar reference. Returns the number of finite cells compared.
    fn rows_agree(
        g: &CandidateGrid,
        s: &[Sample],
        w: &Weights,
        st: &ResolverSettings,
        bare: bool,
        isa: Isa,
    ) -> usize {
        let m = g.cols();
        let k_win = window(st.max_phi_step, m);
        let dphi = 2.0 * PI / m as f64;
        let mut model = RowModel {
            weights: w,
            k_win,
            scale: (g.rows - 1) as f64,
            speed_step: [f64::INFINITY; 7],
            smooth: (-(k_win as isize)..=k_win as isize)
                .map(|d| {
                    let step = d as f64 * dphi;
                    w.smoothness * step * step
                })
                .collect(),
        };
        let mut v: Vec<f64> = (0..m)
            .map(|k| {
                if g.admissible(0, k) {
                    -g.omega[k]
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let (mut prev, mut cur) = (RowSoa::new(m, k_win), RowSoa::new(m, 0));
        let mut finite = 0;
        for i in 1..g.rows {
            model.speed_step = joint_step_limit(s, i, st);
            let mut q = vec![[0.0; 7]; 2 * m];
            g.fill_joints(i - 1, &mut q);
            let (prev_q, cur_q) = q.split_at(m);
            prev.fill(m, prev_q, 0, usize::MAX);
            prev.fill_v(m, &v, 0, usize::MAX);
            cur.fill(m, cur_q, 0, usize::MAX);
            let (mut b1, mut d1) = (vec![0.0; m], vec![0.0; m]);
            let (mut b2, mut d2) = (vec![0.0; m], vec![0.0; m]);
            let mut fell_back = false;
            for (c, (b, d)) in b1
                .chunks_mut(DP_CHUNK)
                .zip(d1.chunks_mut(DP_CHUNK))
                .enumerate()
            {
                let span = Span {
                    prev: &prev,
                    cur: &cur,
                    pp0: c * DP_CHUNK,
                    cp0: c * DP_CHUNK,
                };
                fell_back |= model.relax_isa(isa, span, b, d);
            }
            model.relax_scalar(prev_q, cur_q, 0, prev.v(0, m + 2 * k_win), &mut b2, &mut d2);
            if !fell_back {
                for k in 0..m {
                    assert_eq!(
                        b1[k].to_bits(),
                        b2[k].to_bits(),
                        "row {i} col {k}: {} vs {}",
                        b1[k],
                        b2[k]
                    );
                    assert_eq!(d1[k], d2[k], "row {i} col {k}");
                    finite += usize::from(b1[k].is_finite());
                }
            }
            // V from the reference, or 0 on admissible cells so that the edge costs are
            // compared bare (in V their last bits are lost).
            for k in 0..m {
                v[k] = match (g.admissible(i, k), bare) {
                    (false, _) => f64::INFINITY,
                    (true, true) => 0.0,
                    (true, false) => b2[k] - g.omega[g.idx(i, k)],
                };
            }
            if v.iter().all(|x| !x.is_finite()) {
                break;
            }
        }
        finite
    }

    /// Every copy of the kernel against the scalar rows, to the bit: Cases 3 and 1, and
    /// Case 3 with the joints of each row made equal, where offsets ±d tie exactly (the
    /// lowest offset must win, as in the scalar rows).
    #[test]
    fn kernel_rows_match_the_scalar_rows_to_the_bit() {
        for (name, n, m, flat) in [
            ("case3", 120, 720, false),
            ("case1", 100, 1000, false),
            ("case3", 60, 360, true),
        ] {
            let (p, s, mut g) = case(name, n, m);
            if flat {
                g.store_joints();
                for row in g.joints.chunks_mut(m) {
                    if let Some(&q) = row.iter().find(|q| q[0].is_finite()) {
                        row.fill(q);
                    }
                }
            }
            let mut settings = p.settings.clone();
            let mut w = settings.weights;
            w.travel = 1.0;
            w.joint_weights = [1.0, 0.7, 1.3, 0.9, 0.4, 1.1, 0.6];
            w.smoothness = 1e-3;
            for (speed, hold) in [
                (None, 0.0),
                (Some([3.0, 3.0, 2.5, 3.0, f64::INFINITY, 3.0, 3.0]), 0.7),
            ] {
                settings = settings.modified(|b| b.qp.max_joint_speed = speed).unwrap();
                w.theta2_hold = hold;
                // Every copy of the kernel this CPU runs, on V and on bare edge costs.
                for (bare, isa) in [false, true]
                    .into_iter()
                    .flat_map(|b| Isa::available_all().into_iter().map(move |i| (b, i)))
                {
                    let finite = rows_agree(&g, &s, &w, &settings, bare, isa);
                    assert!(finite > 10 * n, "{name}: only {finite} cells compared");
                }
            }
        }
    }

    /// The DP on 2, 3 and 5 column strips (halos that wrap through ±π, strips narrower than
    /// their halos) against one strip, to the bit: V of every cell, path, cost, intervals,
    /// and the error when no path exists; with the kernel and with the scalar rows, with
    /// and without speed limits and a θ2 weight.
    #[test]
    fn strips_give_the_one_strip_result_to_the_bit() {
        let mut compared = 0;
        for (name, n, m) in [
            ("case3", 181, 1440),
            ("case1", 130, 1000),
            ("case3", 90, 64),
            ("case3", 70, 32),
        ] {
            let (p, s, g0) = case(name, n, m);
            let omega_ref = g0.omega_ref();
            // The grid, and the grid with one row excluded mid-block: the DP stops there.
            let mut wiped = g0.clone();
            let dead = n / 2 + 3;
            wiped.cells[dead * m..(dead + 1) * m].fill(Cell::JointLimit);
            let mut settings = p.settings.clone();
            let mut weights = settings.weights;
            for (g, (speed, hold, jw)) in [&g0, &wiped].into_iter().flat_map(|g| {
                [
                    (None, 0.0, [1.0; 7]),
                    (
                        Some([0.3, 0.3, 0.2, 0.3, f64::INFINITY, 0.3, 0.3]),
                        0.0,
                        [1.0, 0.7, 1.3, 0.9, 0.4, 1.1, 0.6],
                    ),
                    (None, 2.0, [1.0; 7]),
                ]
                .map(|x| (g, x))
            }) {
                settings = settings.modified(|b| b.qp.max_joint_speed = speed).unwrap();
                weights.theta2_hold = hold;
                weights.joint_weights = jw;
                for scalar in [false, true] {
                    let (mut v1, mut vs) = (Vec::new(), Vec::new());
                    let one = dp_with(
                        g,
                        &s,
                        &weights,
                        &settings,
                        omega_ref,
                        DpRun {
                            strips: 1,
                            scalar_only: scalar,
                            record: Some(&mut v1),
                        },
                    );
                    for strips in [2, 3, 5] {
                        let many = dp_with(
                            g,
                            &s,
                            &weights,
                            &settings,
                            omega_ref,
                            DpRun {
                                strips,
                                scalar_only: scalar,
                                record: Some(&mut vs),
                            },
                        );
                        same(&one, &many);
                        // Every cell's V, up to the row where the DP stopped (if it did).
                        let rows = match &one {
                            Ok(_) => n,
                            Err(ResolveError::NoAdmissiblePhi { index, .. }) if *index == dead => {
                                dead
                            }
                            Err(e) => panic!("{e}"),
                        };
                        if let Some(x) = (0..rows * m).find(|&x| v1[x].to_bits() != vs[x].to_bits())
                        {
                            panic!(
                                "{name}, {strips} strips, scalar rows {scalar}: V differs at row {} col {}: {} vs {}",
                                x / m,
                                x % m,
                                v1[x],
                                vs[x]
                            );
                        }
                        compared += 1;
                    }
                }
            }
        }
        assert_eq!(compared, 4 * 2 * 3 * 2 * 3);
    }

    /// Strips only where they pay: one per thread on wide grids, one on narrow ones.
    #[test]
    fn strip_count_follows_the_threads_and_the_width() {
        assert_eq!(strip_count(1440, 4, 2), 2);
        assert_eq!(strip_count(1440, 4, 1), 1);
        assert_eq!(strip_count(360, 4, 2), 1);
        assert_eq!(strip_count(100_000, 4, 8), 8);
    }

    /// The vectorised rows against the scalar reference (the DP's previous inner loop), to
    /// the bit: Cases 1 and 3, with and without a joint-speed limit and a θ2 weight, and a
    /// grid with joints outside (−π, π] (where the kernel must hand the row back).
    #[test]
    fn vectorised_rows_match_the_scalar_reference_to_the_bit() {
        let mut checked = 0;
        for (name, n, m) in [("case3", 150, 720), ("case1", 120, 1000)] {
            let (p, s, mut g) = case(name, n, m);
            let omega_ref = g.omega_ref();
            let mut settings = p.settings.clone();
            let mut weights = settings.weights;
            let uneven = [1.0, 0.7, 1.3, 0.9, 0.4, 1.1, 0.6];
            for (speed, hold, jw) in [
                (None, 0.0, [1.0; 7]),
                (
                    Some([0.3, 0.3, 0.2, 0.3, f64::INFINITY, 0.3, 0.3]),
                    0.0,
                    uneven,
                ),
                (None, 2.0, uneven),
                (Some([0.05; 7]), 0.5, [1.0; 7]),
            ] {
                settings = settings.modified(|b| b.qp.max_joint_speed = speed).unwrap();
                weights.theta2_hold = hold;
                weights.joint_weights = jw;
                let a = dp_with(
                    &g,
                    &s,
                    &weights,
                    &settings,
                    omega_ref,
                    DpRun {
                        strips: 1,
                        scalar_only: false,
                        record: None,
                    },
                );
                let b = dp_with(
                    &g,
                    &s,
                    &weights,
                    &settings,
                    omega_ref,
                    DpRun {
                        strips: 1,
                        scalar_only: true,
                        record: None,
                    },
                );
                same(&a, &b);
                checked += usize::from(a.is_ok());
            }
            // Joints a full turn off (still the same angles mod 2π, so the same costs up to
            // round-off): the kernel's wrap is not exact there, the scalar row is.
            g.store_joints();
            for q in g.joints.iter_mut().step_by(7) {
                q[3] += 6.0 * PI;
            }
            let a = dp_with(
                &g,
                &s,
                &p.settings.weights,
                &p.settings,
                omega_ref,
                DpRun {
                    strips: 1,
                    scalar_only: false,
                    record: None,
                },
            );
            let b = dp_with(
                &g,
                &s,
                &p.settings.weights,
                &p.settings,
                omega_ref,
                DpRun {
                    strips: 1,
                    scalar_only: true,
                    record: None,
                },
            );
            same(&a, &b);
        }
        assert!(checked >= 4, "only {checked} DP runs succeeded");
    }

    #[test]
    fn circular_runs_agree_with_circular_run() {
        let mut runs = Vec::new();
        let mut seed: u64 = 7;
        for m in [1usize, 2, 3, 8, 97] {
            for pattern in 0..40u64 {
                // Some rows all ok, some none, the rest random with several densities.
                let ok: Vec<bool> = (0..m)
                    .map(|_| {
                        seed = seed
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        match pattern % 4 {
                            0 => true,
                            1 => pattern % 8 != 1,
                            _ => (seed >> 33) % 10 < 3 + 2 * (pattern % 4),
                        }
                    })
                    .collect();
                circular_runs(m, |c| ok[c], &mut runs);
                assert_eq!(runs.len(), m);
                for k in 0..m {
                    let (l, r) = circular_run(m, k, |c| ok[c]);
                    assert_eq!(runs[k], (l as u32, r as u32), "m {m}, column {k}, {ok:?}");
                }
            }
        }
    }
}
