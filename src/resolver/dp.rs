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

/// Columns per chunk when the tests relax a row in pieces (the result must not depend on
/// the split).
#[cfg(all(test, feature = "config"))]
const DP_CHUNK: usize = 256;

/// Columns relaxed together, their running minima kept in registers (one AVX2 vector).
const BLOCK: usize = 4;

/// One row of the grid in structure-of-arrays form (one array per joint), with `pad`
/// ghost columns on each side that repeat the circle, so that the window k + d of every
/// column is one contiguous slice: the relaxation then runs as straight loops over k.
struct RowSoa {
    pad: usize,
    q: [Vec<f64>; 7],
    /// V of the row (only for the previous row).
    v: Vec<f64>,
    /// Whether every joint filled in lies in [−π, π] (or is NaN): then the difference of
    /// two joints lies in [−2π, 2π], where the kernel's wrap is exact.
    in_range: bool,
}

impl RowSoa {
    fn new(m: usize, pad: usize) -> Self {
        RowSoa {
            pad,
            q: std::array::from_fn(|_| vec![0.0; m + 2 * pad + BLOCK]),
            v: vec![f64::INFINITY; m + 2 * pad + BLOCK],
            in_range: true,
        }
    }

    /// Fill padded positions `t0..t1` (position t holds column (t − pad) mod m) from the
    /// joints `q` of a row of `m` columns, and V from `v` if given.
    fn fill(&mut self, m: usize, q: &[[f64; 7]], v: Option<&[f64]>, t0: usize, t1: usize) {
        let t1 = t1.min(self.v.len());
        let q = &q[..m];
        let mut in_range = true;
        // Runs of consecutive columns (no wrap inside a run).
        let mut t = t0;
        while t < t1 {
            let k = (t + m - self.pad % m) % m;
            let run = (m - k).min(t1 - t);
            let src = &q[k..k + run];
            for j in 0..7 {
                for (dst, qk) in self.q[j][t..t + run].iter_mut().zip(src) {
                    *dst = qk[j];
                }
            }
            in_range &= src
                .as_flattened()
                .iter()
                .fold(true, |ok, x| ok & !(x.abs() > PI));
            if let Some(v) = v {
                self.v[t..t + run].copy_from_slice(&v[k..k + run]);
            }
            t += run;
        }
        self.in_range = in_range;
    }

    /// V of the row (m columns) into every padded position.
    fn fill_v(&mut self, v: &[f64]) {
        let m = v.len();
        let mut k = (m - self.pad % m) % m;
        for x in self.v.iter_mut() {
            *x = v[k];
            k += 1;
            if k == m {
                k = 0;
            }
        }
    }
}

/// The edge model of one DP step: weights, window, and the smoothness term of each offset
/// d (which does not depend on the sample or the column).
struct RowModel<'a> {
    weights: &'a Weights,
    k_win: usize,
    scale: f64,
    /// The joint-step limit of the current step (set per step: samples need not be
    /// evenly spaced in time).
    speed_step: [f64; 7],
    /// w_φ·(d·δφ)² for d = −K..=K.
    smooth: Vec<f64>,
}

/// The vectorised row relaxation of [`dynamic_programming`] on a band of columns, for
/// the online method's window DP ([`super::online`]): rows are loaded only over the band.
pub(crate) struct BandRelax<'a> {
    model: RowModel<'a>,
    prev: RowSoa,
    cur: RowSoa,
    m: usize,
}

impl<'a> BandRelax<'a> {
    /// The edge model of the offline DP with `scale` = N − 1 on a grid of `m` columns.
    pub(crate) fn new(
        weights: &'a Weights,
        k_win: usize,
        scale: f64,
        speed_step: [f64; 7],
        m: usize,
    ) -> Self {
        let dphi = 2.0 * PI / m as f64;
        BandRelax {
            model: RowModel::new(weights, k_win, scale, speed_step, dphi),
            prev: RowSoa::new(m, k_win),
            cur: RowSoa::new(m, 0),
            m,
        }
    }

    /// The joint-step limit of the following [`Self::relax`] calls.
    pub(crate) fn set_speed_step(&mut self, speed_step: [f64; 7]) {
        self.model.speed_step = speed_step;
    }

    /// Relax columns `k0..k0 + best.len()` (within 0..m) of the row with joints `cur`
    /// from the row with joints `prev` and values `v` (+∞ where not reachable). Returns
    /// true when a joint lies outside [−π, π] (where the kernel's wrap is not exact): the
    /// caller must then relax those columns with the scalar `step_cost`.
    pub(crate) fn relax(
        &mut self,
        prev: &[[f64; 7]],
        v: &[f64],
        cur: &[[f64; 7]],
        k0: usize,
        best: &mut [f64],
        best_d: &mut [f64],
    ) -> bool {
        let (m, pad) = (self.m, self.model.k_win);
        let len = best.len();
        self.cur.fill(m, cur, None, k0, k0 + len + BLOCK);
        self.prev
            .fill(m, prev, Some(v), k0, k0 + len + 2 * pad + BLOCK);
        self.model.relax(&self.prev, &self.cur, k0, best, best_d)
    }
}

impl<'a> RowModel<'a> {
    /// The row model of a window of ±`k_win` cells of width `dphi` (the smoothness term per
    /// offset computed once).
    fn new(
        weights: &'a Weights,
        k_win: usize,
        scale: f64,
        speed_step: [f64; 7],
        dphi: f64,
    ) -> Self {
        let k = k_win as isize;
        RowModel {
            weights,
            k_win,
            scale,
            speed_step,
            smooth: (-k..=k)
                .map(|d| {
                    let step = d as f64 * dphi;
                    weights.smoothness * step * step
                })
                .collect(),
        }
    }
}

/// Which terms of the edge cost a kernel copy computes (each copy specialised, so the
/// terms that cannot change the result are not computed).
#[derive(Clone, Copy)]
struct Terms {
    /// A joint-speed limit on some joint.
    limited: bool,
    /// The θ2 term w_2·Δθ_2² (left out only when it adds exactly +0).
    hold: bool,
    /// Every W_j = 1 (then W_j·Δθ_j·Δθ_j = Δθ_j·Δθ_j exactly).
    unit: bool,
}

impl Terms {
    fn of(w: &Weights, limit: &[f64; 7]) -> Self {
        // With w_2 = +0 the term is +0 for finite Δθ_2 (NaN Δθ_2 makes the travel NaN
        // anyway), and a + (+0) = a unless a = −0, which a = w_q·Σ W_j Δθ_j² with w_q
        // and every W_j of positive sign cannot be.
        let zero_hold = w.theta2_hold.to_bits() == 0
            && !w.travel.is_sign_negative()
            && w.joint_weights.iter().all(|x| !x.is_sign_negative());
        Terms {
            limited: limit.iter().any(|l| !l.is_infinite()),
            hold: !zero_hold,
            unit: w.joint_weights.iter().all(|&x| x == 1.0),
        }
    }
}

/// Calls `$f::<LIMITED, HOLD, UNIT>($args)` for the runtime `Terms`.
macro_rules! dispatch_terms {
    ($terms:expr, $f:ident, $($args:expr),*) => {
        match ($terms.limited, $terms.hold, $terms.unit) {
            (false, false, false) => $f::<false, false, false>($($args),*),
            (false, false, true) => $f::<false, false, true>($($args),*),
            (false, true, false) => $f::<false, true, false>($($args),*),
            (false, true, true) => $f::<false, true, true>($($args),*),
            (true, false, false) => $f::<true, false, false>($($args),*),
            (true, false, true) => $f::<true, false, true>($($args),*),
            (true, true, false) => $f::<true, true, false>($($args),*),
            (true, true, true) => $f::<true, true, true>($($args),*),
        }
    };
}

impl RowModel<'_> {
    /// For the columns `k0..k0 + best.len()` of the current row, the least V_{i−1}(k') +
    /// c_edge over the window (lowest offset on ties) and its offset, bit for bit as
    /// [`step_cost`] and [`within_step`] compute them. Returns true (and computes nothing)
    /// if a joint lies outside [−π, π], where the kernel's wrap is not exact.
    ///
    /// Only |Δθ_j| enters the cost and the limit, and for a difference x of two angles in
    /// [−π, π] the kernel takes |wrap(x)| as |x| if |x| ≤ π, else 2π − |x|: the same
    /// rounding as |x − 2π| (x > π) or |x + 2π| (x ≤ −π), because rounding to nearest is
    /// symmetric in sign; and W·d·d is the same for d and −d.
    fn relax(
        &self,
        prev: &RowSoa,
        cur: &RowSoa,
        k0: usize,
        best: &mut [f64],
        best_d: &mut [f64],
    ) -> bool {
        if !(prev.in_range && cur.in_range) {
            return true;
        }
        // Every read stays within the padded rows (the kernel reads unchecked).
        let blocks = best.len().div_ceil(BLOCK);
        let need_prev = k0 + blocks * BLOCK + 2 * self.k_win;
        let need_cur = cur.pad + k0 + blocks * BLOCK;
        if best.len() != best_d.len()
            || prev.pad != self.k_win
            || self.smooth.len() != 2 * self.k_win + 1
            || prev.v.len() < need_prev
            || prev.q.iter().any(|q| q.len() < need_prev)
            || cur.q.iter().any(|q| q.len() < need_cur)
        {
            return true;
        }
        let terms = Terms::of(self.weights, &self.speed_step);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above) and every read is within the
            // rows (checked above).
            unsafe {
                dispatch_terms!(terms, relax_avx2, self, prev, cur, k0, best, best_d);
            }
            return false;
        }
        dispatch_terms!(terms, relax_portable, self, prev, cur, k0, best, best_d);
        false
    }

    /// [`Self::relax`] without the AVX2 copy (for the tests).
    #[cfg(all(test, feature = "config"))]
    fn relax_lanes(
        &self,
        prev: &RowSoa,
        cur: &RowSoa,
        k0: usize,
        best: &mut [f64],
        best_d: &mut [f64],
    ) -> bool {
        if !(prev.in_range && cur.in_range) {
            return true;
        }
        let terms = Terms::of(self.weights, &self.speed_step);
        dispatch_terms!(terms, relax_portable, self, prev, cur, k0, best, best_d);
        false
    }
}

/// The kernel of [`RowModel::relax`] in plain Rust, lane by lane (any target).
fn relax_portable<const LIMITED: bool, const HOLD: bool, const UNIT: bool>(
    model: &RowModel,
    prev: &RowSoa,
    cur: &RowSoa,
    k0: usize,
    best: &mut [f64],
    best_d: &mut [f64],
) {
    let len = best.len();
    let w = model.weights;
    let limit = model.speed_step;
    const TWO_PI: f64 = 2.0 * PI;
    for k in (0..len).step_by(BLOCK) {
        let kk = k0 + k;
        let kc = cur.pad + kk;
        let mut bb = [f64::INFINITY; BLOCK];
        let mut bd = [0.0; BLOCK];
        for (off, &sm) in model.smooth.iter().enumerate() {
            let d = off as f64 - model.k_win as f64;
            // Column k's predecessor k + d sits at k + d + K in the padded previous row.
            let base = kk + off;
            for l in 0..BLOCK {
                let mut travel = 0.0;
                let mut within = true;
                let mut d2 = 0.0;
                for j in 0..7 {
                    let a = (cur.q[j][kc + l] - prev.q[j][base + l]).abs();
                    let dj = if a > PI { TWO_PI - a } else { a };
                    travel += if UNIT {
                        dj * dj
                    } else {
                        w.joint_weights[j] * dj * dj
                    };
                    if LIMITED {
                        within &= dj <= limit[j];
                    }
                    if HOLD && j == 1 {
                        d2 = dj;
                    }
                }
                let step = if HOLD {
                    w.travel * travel + w.theta2_hold * (d2 * d2)
                } else {
                    w.travel * travel
                };
                let e = model.scale * (step + sm);
                let vp = prev.v[base + l];
                let cand = vp + e;
                let ok = vp.is_finite() && within && cand < bb[l];
                bb[l] = if ok { cand } else { bb[l] };
                bd[l] = if ok { d } else { bd[l] };
            }
        }
        let n_here = BLOCK.min(len - k);
        best[k..k + n_here].copy_from_slice(&bb[..n_here]);
        best_d[k..k + n_here].copy_from_slice(&bd[..n_here]);
    }
}

/// The kernel of [`RowModel::relax`] with AVX2 intrinsics, four columns per vector: the
/// same IEEE operations in the same order as [`relax_portable`] (no fused multiply-add),
/// so the same bits.
///
/// # Safety
/// The CPU must support AVX2, and the rows must hold every position read (checked by
/// [`RowModel::relax`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn relax_avx2<const LIMITED: bool, const HOLD: bool, const UNIT: bool>(
    model: &RowModel,
    prev: &RowSoa,
    cur: &RowSoa,
    k0: usize,
    best: &mut [f64],
    best_d: &mut [f64],
) {
    use std::arch::x86_64::*;
    let len = best.len();
    let w = model.weights;
    let abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
    let pi = _mm256_set1_pd(PI);
    let two_pi = _mm256_set1_pd(2.0 * PI);
    let inf = _mm256_set1_pd(f64::INFINITY);
    let scale = _mm256_set1_pd(model.scale);
    let w_travel = _mm256_set1_pd(w.travel);
    let w_hold = _mm256_set1_pd(w.theta2_hold);
    let wj: [__m256d; 7] = std::array::from_fn(|j| _mm256_set1_pd(w.joint_weights[j]));
    let lim: [__m256d; 7] = std::array::from_fn(|j| _mm256_set1_pd(model.speed_step[j]));
    let pq: [*const f64; 7] = std::array::from_fn(|j| prev.q[j].as_ptr());
    let pv = prev.v.as_ptr();
    let cqp: [*const f64; 7] = std::array::from_fn(|j| cur.q[j].as_ptr().add(cur.pad));
    for k in (0..len).step_by(BLOCK) {
        let kk = k0 + k;
        let cq: [__m256d; 7] = std::array::from_fn(|j| _mm256_loadu_pd(cqp[j].add(kk)));
        let mut bb = inf;
        let mut bd = _mm256_setzero_pd();
        for (off, &sm) in model.smooth.iter().enumerate() {
            let d = _mm256_set1_pd(off as f64 - model.k_win as f64);
            let base = kk + off;
            let mut travel = _mm256_setzero_pd();
            let mut bad = _mm256_setzero_pd();
            let mut d2 = _mm256_setzero_pd();
            for j in 0..7 {
                let x = _mm256_sub_pd(cq[j], _mm256_loadu_pd(pq[j].add(base)));
                let a = _mm256_and_pd(x, abs_mask);
                let far = _mm256_cmp_pd::<_CMP_GT_OQ>(a, pi);
                let dj = _mm256_blendv_pd(a, _mm256_sub_pd(two_pi, a), far);
                let sq = if UNIT {
                    _mm256_mul_pd(dj, dj)
                } else {
                    _mm256_mul_pd(_mm256_mul_pd(wj[j], dj), dj)
                };
                travel = _mm256_add_pd(travel, sq);
                if LIMITED {
                    // Not (|Δθ_j| ≤ limit): NaN counts as over, as in `within_step`.
                    bad = _mm256_or_pd(bad, _mm256_cmp_pd::<_CMP_NLE_UQ>(dj, lim[j]));
                }
                if HOLD && j == 1 {
                    d2 = dj;
                }
            }
            let mut step = _mm256_mul_pd(w_travel, travel);
            if HOLD {
                step = _mm256_add_pd(step, _mm256_mul_pd(w_hold, _mm256_mul_pd(d2, d2)));
            }
            let e = _mm256_mul_pd(scale, _mm256_add_pd(step, _mm256_set1_pd(sm)));
            let vp = _mm256_loadu_pd(pv.add(base));
            let cand = _mm256_add_pd(vp, e);
            // vp finite: |vp| < ∞ (false for NaN).
            let finite = _mm256_cmp_pd::<_CMP_LT_OQ>(_mm256_and_pd(vp, abs_mask), inf);
            let mut ok = _mm256_and_pd(finite, _mm256_cmp_pd::<_CMP_LT_OQ>(cand, bb));
            if LIMITED {
                ok = _mm256_andnot_pd(bad, ok);
            }
            bb = _mm256_blendv_pd(bb, cand, ok);
            bd = _mm256_blendv_pd(bd, d, ok);
        }
        let n_here = BLOCK.min(len - k);
        let mut ob = [0.0; BLOCK];
        let mut od = [0.0; BLOCK];
        _mm256_storeu_pd(ob.as_mut_ptr(), bb);
        _mm256_storeu_pd(od.as_mut_ptr(), bd);
        best[k..k + n_here].copy_from_slice(&ob[..n_here]);
        best_d[k..k + n_here].copy_from_slice(&od[..n_here]);
    }
}

impl RowModel<'_> {
    /// The same as [`Self::relax`] for a whole row, one cell at a time with the scalar
    /// [`step_cost`] and [`within_step`] (exact for any joint values).
    fn relax_scalar(
        &self,
        grid: &CandidateGrid,
        i: usize,
        v: &[f64],
        best: &mut [f64],
        best_d: &mut [f64],
    ) {
        let m = grid.cols();
        let k_win = self.k_win as isize;
        for k in 0..m {
            let qk = &grid.joints[grid.idx(i, k)];
            best[k] = f64::INFINITY;
            best_d[k] = 0.0;
            for (off, &sm) in self.smooth.iter().enumerate() {
                let d = off as isize - k_win;
                let kp = (k as isize + d).rem_euclid(m as isize) as usize;
                let vp = v[kp];
                if !vp.is_finite() {
                    continue;
                }
                let qp = &grid.joints[grid.idx(i - 1, kp)];
                if !within_step(qp, qk, &self.speed_step) {
                    continue;
                }
                let e = self.scale * (step_cost(self.weights, qp, qk) + sm);
                if vp + e < best[k] {
                    best[k] = vp + e;
                    best_d[k] = d as f64;
                }
            }
        }
    }
}

/// Run the DP on `grid`.
pub fn dynamic_programming(
    grid: &CandidateGrid,
    samples: &[Sample],
    weights: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
) -> Result<StartPath> {
    dp_with(grid, samples, weights, settings, omega_ref, false)
}

/// [`dynamic_programming`]; `scalar_only` relaxes every row with the scalar reference
/// ([`RowModel::relax_scalar`]) instead of the vectorised kernel (for the tests).
fn dp_with(
    grid: &CandidateGrid,
    samples: &[Sample],
    weights: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
    scalar_only: bool,
) -> Result<StartPath> {
    let (n, m) = (grid.rows, grid.cols());
    check_sizes(grid, samples)?;
    let k_win = window(settings.max_phi_step, m) as isize;
    let dphi = 2.0 * PI / m as f64;
    let scale = (n.max(2) - 1) as f64;
    let per_sample = 1.0 / n as f64;
    let limited = settings
        .qp
        .max_joint_speed
        .is_some_and(|v| v.iter().any(|l| l.is_finite()));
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
    let mut row_model = RowModel::new(weights, k_win as usize, scale, [f64::INFINITY; 7], dphi);
    // Both rows padded by K: the current row becomes the previous one by a swap.
    let mut prev = RowSoa::new(m, k_win as usize);
    let mut cur = RowSoa::new(m, k_win as usize);
    let padded = m + 2 * k_win as usize + BLOCK;
    let mut best = vec![0.0; m];
    let mut best_d = vec![0.0; m];
    prev.fill(m, grid.row_joints(0), Some(&v), 0, padded);
    // One thread: a row is ~50 µs of work, and splitting it across threads (one fork-join
    // per row, 1000 rows) made the DP slower, not faster: Case 3, 1001 × 1440, idle
    // machine, `cargo bench --bench resolver -- dp_`: 52 ms on 1 thread, 67 ms on 2.
    for i in 1..n {
        row_model.speed_step = joint_step_limit(samples, i, settings);
        cur.fill(m, grid.row_joints(i), None, 0, padded);
        let fallback = scalar_only || row_model.relax(&prev, &cur, 0, &mut best, &mut best_d);
        if fallback {
            row_model.relax_scalar(grid, i, &v, &mut best, &mut best_d);
        }
        let back_row = &mut back[i * m..(i + 1) * m];
        for k in 0..m {
            if grid.admissible(i, k) {
                v[k] = best[k] + node(i, k);
                back_row[k] = best_d[k] as i32;
            } else {
                v[k] = f64::INFINITY;
            }
        }
        if v.iter().all(|c| !c.is_finite()) {
            return Err(Error::NoAdmissiblePhi {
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
        cur.fill_v(&v);
        std::mem::swap(&mut prev, &mut cur);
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
pub(crate) fn circular_run(m: usize, k: usize, ok: impl Fn(usize) -> bool) -> (usize, usize) {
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

// These tests read the paper's case configs, so they need the `config` layer.
#[cfg(all(test, feature = "config"))]
mod tests {
    use super::*;
    use crate::config;
    use crate::resolver::{candidates, BranchChoice};
    use std::path::Path;

    fn case(name: &str, samples: usize, grid: usize) -> (config::Plan, Vec<Sample>, CandidateGrid) {
        let mut p = config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(name)).unwrap();
        p.samples = samples;
        p.settings = p.settings.modified(|b| b.grid = grid).unwrap();
        let s = p.trajectory.sample(p.samples).unwrap();
        let BranchChoice::Fixed(branch) = p.settings.branch else {
            panic!("{name}: fixed branch expected")
        };
        let (problems, singular) = candidates::prepare(&p.robot.model_arm(), &s).unwrap();
        let g = candidates::evaluate(
            &p.robot.model_arm(),
            &s,
            &problems,
            &singular,
            &p.settings,
            branch,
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
        portable: bool,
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
            prev.fill(m, g.row_joints(i - 1), Some(&v), 0, usize::MAX);
            cur.fill(m, g.row_joints(i), None, 0, usize::MAX);
            let (mut b1, mut d1) = (vec![0.0; m], vec![0.0; m]);
            let (mut b2, mut d2) = (vec![0.0; m], vec![0.0; m]);
            let mut fell_back = false;
            for (c, (b, d)) in b1
                .chunks_mut(DP_CHUNK)
                .zip(d1.chunks_mut(DP_CHUNK))
                .enumerate()
            {
                fell_back |= if portable {
                    model.relax_lanes(&prev, &cur, c * DP_CHUNK, b, d)
                } else {
                    model.relax(&prev, &cur, c * DP_CHUNK, b, d)
                };
            }
            model.relax_scalar(g, i, &v, &mut b2, &mut d2);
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

    #[test]
    fn kernel_rows_match_the_scalar_rows_to_the_bit() {
        for (name, n, m) in [
            ("configs/case3.toml", 120, 720),
            ("configs/case1.toml", 100, 1000),
        ] {
            let (p, s, g) = case(name, n, m);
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
                for (bare, portable) in [(false, false), (true, false), (true, true)] {
                    let finite = rows_agree(&g, &s, &w, &settings, bare, portable);
                    assert!(finite > 10 * n, "{name}: only {finite} cells compared");
                }
            }
        }
    }

    /// The vectorised rows against the scalar reference (the DP's previous inner loop), to
    /// the bit: Cases 1 and 3, with and without a joint-speed limit and a θ2 weight, and a
    /// grid with joints outside (−π, π] (where the kernel must hand the row back).
    #[test]
    fn vectorised_rows_match_the_scalar_reference_to_the_bit() {
        let mut checked = 0;
        for (name, n, m) in [
            ("configs/case3.toml", 150, 720),
            ("configs/case1.toml", 120, 1000),
        ] {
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
                let a = dp_with(&g, &s, &weights, &settings, omega_ref, false);
                let b = dp_with(&g, &s, &weights, &settings, omega_ref, true);
                same(&a, &b);
                checked += usize::from(a.is_ok());
            }
            // Joints a full turn off (still the same angles mod 2π, so the same costs up to
            // round-off): the kernel's wrap is not exact there, the scalar row is.
            for q in g.joints.iter_mut().step_by(7) {
                q[3] += 6.0 * PI;
            }
            let a = dp_with(&g, &s, &p.settings.weights, &p.settings, omega_ref, false);
            let b = dp_with(&g, &s, &p.settings.weights, &p.settings, omega_ref, true);
            same(&a, &b);
        }
        assert!(checked >= 4, "only {checked} DP runs succeeded");
    }
}
