//! The DP's row relaxation: one row of the grid in structure-of-arrays form and the
//! vectorised kernel that relaxes a run of its columns from the previous row, bit for bit
//! as the scalar [`step_cost`] and [`within_step`] compute it.
//!
//! A row buffer ([`RowSoa`]) holds, at position t, the cell of column (t − pad) mod m, so
//! that a window of columns that wraps through ±π is one contiguous slice. A relaxation
//! names where its columns sit in the two buffers: `pp0`, the position in the previous
//! row of the column K before the first, and `cp0`, the position in the current row of the
//! first column.

mod row;
#[cfg(target_arch = "x86_64")]
mod simd;

pub(super) use row::RowSoa;

use super::within_step;
use crate::isa::Isa;
use crate::resolver::cost::{step_cost, Weights};
use std::f64::consts::PI;

/// Columns per chunk when the tests relax a row in pieces (the result must not depend on
/// the split).
#[cfg(test)]
pub(super) const DP_CHUNK: usize = 256;

/// Columns relaxed together by the portable kernel (its running minima in one array), and
/// at least the lanes of the widest vector kernel; the row buffers carry this many spare
/// positions at the end, so that a last, partial block or vector reads inside them.
pub(super) const BLOCK: usize = 8;

#[cfg(target_arch = "x86_64")]
const _: () = assert!(simd::MAX_LANES <= BLOCK);

/// The edge model of one DP step: weights, window, and the smoothness term of each offset
/// d (which does not depend on the sample or the column).
#[derive(Clone)]
pub(super) struct RowModel<'a> {
    pub(super) weights: &'a Weights,
    pub(super) k_win: usize,
    pub(super) scale: f64,
    /// The joint-step limit of the current step (set per step: samples need not be
    /// evenly spaced in time).
    pub(super) speed_step: [f64; 7],
    /// w_φ·(d·δφ)² for d = −K..=K.
    pub(super) smooth: Vec<f64>,
}

/// A row of the online method's window in the kernel's layout (K ghost columns on each
/// side), transposed once when the row arrives: every later window relaxes it in place
/// (transposing it again per window was a third of the time at H = 200).
pub(crate) struct BandRow(RowSoa);

impl BandRow {
    /// A row of `m` columns for a window of ±`k_win` cells.
    pub(crate) fn new(m: usize, k_win: usize) -> Self {
        BandRow(RowSoa::new(m, k_win))
    }

    /// Load the joints of the row (`m` cells).
    pub(crate) fn load(&mut self, joints: &[[f64; 7]]) {
        let len = self.0.len();
        self.0.fill(joints.len(), joints, 0, len);
    }
}

/// The vectorised row relaxation of [`super::dynamic_programming`] on a band of columns,
/// for the online method's window DP ([`crate::resolver::online`]).
pub(crate) struct BandRelax<'a> {
    model: RowModel<'a>,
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
            m,
        }
    }

    /// The joint-step limit of the following [`Self::relax`] calls.
    pub(crate) fn set_speed_step(&mut self, speed_step: [f64; 7]) {
        self.model.speed_step = speed_step;
    }
}

impl<'a> RowModel<'a> {
    /// The row model of a window of ±`k_win` cells of width `dphi` (the smoothness term per
    /// offset computed once).
    pub(super) fn new(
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

/// Where the columns of one relaxation sit in the two row buffers: `pp0`, the position in
/// `prev` of the column K before the first, and `cp0`, the position in `cur` of the first.
#[derive(Clone, Copy)]
pub(super) struct Span<'r> {
    pub(super) prev: &'r RowSoa,
    pub(super) cur: &'r RowSoa,
    pub(super) pp0: usize,
    pub(super) cp0: usize,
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

// After `dispatch_terms`, which it uses.
mod edges;
pub(crate) use edges::{BandCells, BandEdges, BandV};

impl RowModel<'_> {
    /// For `best.len()` consecutive columns of the current row, the first at position
    /// `cp0` of `cur`, the least V_{i−1}(k') + c_edge over the window (lowest offset on
    /// ties) and its offset, bit for bit as [`step_cost`] and [`within_step`] compute them;
    /// `pp0` is the position in `prev` of the column K before the first. Returns true (and
    /// computes nothing) if a joint lies outside [−π, π], where the kernel's wrap is not
    /// exact, or if a read would leave the buffers.
    ///
    /// Only |Δθ_j| enters the cost and the limit, and for a difference x of two angles in
    /// [−π, π] the kernel takes |wrap(x)| as |x| if |x| ≤ π, else 2π − |x|: the same
    /// rounding as |x − 2π| (x > π) or |x + 2π| (x ≤ −π), because rounding to nearest is
    /// symmetric in sign; and W·d·d is the same for d and −d.
    pub(super) fn relax(&self, span: Span, best: &mut [f64], best_d: &mut [f64]) -> bool {
        self.relax_isa(Isa::best(), span, best, best_d)
    }

    /// [`Self::relax`] with the kernel compiled for `isa` (for the tests, which run each).
    pub(super) fn relax_isa(
        &self,
        isa: Isa,
        span: Span,
        best: &mut [f64],
        best_d: &mut [f64],
    ) -> bool {
        let Span {
            prev,
            cur,
            pp0,
            cp0,
        } = span;
        if !(prev.in_range && cur.in_range) {
            return true;
        }
        // Every read stays within the buffers (the kernel reads unchecked).
        let blocks = best.len().div_ceil(BLOCK);
        let need_prev = pp0 + blocks * BLOCK + 2 * self.k_win;
        let need_cur = cp0 + blocks * BLOCK;
        if best.len() != best_d.len()
            || self.smooth.len() != 2 * self.k_win + 1
            || prev.v.len() < need_prev
            || prev.q.iter().any(|q| q.len() < need_prev)
            || cur.q.iter().any(|q| q.len() < need_cur)
        {
            return true;
        }
        self.relax_on(isa, span, best, best_d);
        false
    }

    /// The kernel of [`Self::relax`] compiled for `isa` (the portable one where the CPU
    /// lacks it); the reads must have been checked by the caller.
    fn relax_on(&self, isa: Isa, span: Span, best: &mut [f64], best_d: &mut [f64]) {
        let terms = Terms::of(self.weights, &self.speed_step);
        match isa {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 if isa.available() => {
                // SAFETY: the CPU has AVX-512F (`available` detected it at run time) and
                // every read is within the rows (checked by `relax_isa` just before).
                unsafe {
                    dispatch_terms!(terms, relax_avx512, self, span, best, best_d);
                }
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 if isa.available() => {
                // SAFETY: the CPU has AVX2 (`available` detected it at run time) and every
                // read is within the rows (checked by `relax_isa` just before).
                unsafe {
                    dispatch_terms!(terms, relax_avx2, self, span, best, best_d);
                }
            }
            _ => dispatch_terms!(terms, relax_portable, self, span, best, best_d),
        }
    }
}

/// The kernel of [`RowModel::relax`] in plain Rust, lane by lane (any target).
fn relax_portable<const LIMITED: bool, const HOLD: bool, const UNIT: bool>(
    model: &RowModel,
    span: Span,
    best: &mut [f64],
    best_d: &mut [f64],
) {
    let Span {
        prev,
        cur,
        pp0,
        cp0,
    } = span;
    let len = best.len();
    let w = model.weights;
    let limit = model.speed_step;
    const TWO_PI: f64 = 2.0 * PI;
    for k in (0..len).step_by(BLOCK) {
        let kc = cp0 + k;
        let mut bb = [f64::INFINITY; BLOCK];
        let mut bd = [0.0; BLOCK];
        for (off, &sm) in model.smooth.iter().enumerate() {
            let d = off as f64 - model.k_win as f64;
            // Column k's predecessor k + d (d = off − K) sits at pp0 + k + off.
            let base = pp0 + k + off;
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

/// The kernel of [`RowModel::relax`] with vector intrinsics, `S::LANES` columns per vector:
/// the same IEEE operations in the same order as [`relax_portable`] (no fused
/// multiply-add), so the same bits. One body for every instruction set; [`relax_avx2`] and
/// [`relax_avx512`] compile it with their features enabled.
///
/// # Safety
/// The CPU must support `S`'s instruction set, and the rows must hold every position read
/// (checked by [`RowModel::relax`]).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn relax_simd<S: simd::Simd, const LIMITED: bool, const HOLD: bool, const UNIT: bool>(
    s: S,
    model: &RowModel,
    span: Span,
    best: &mut [f64],
    best_d: &mut [f64],
) {
    let Span {
        prev,
        cur,
        pp0,
        cp0,
    } = span;
    let len = best.len();
    let w = model.weights;
    let pi = s.splat(PI);
    let two_pi = s.splat(2.0 * PI);
    let inf = s.splat(f64::INFINITY);
    let scale = s.splat(model.scale);
    let w_travel = s.splat(w.travel);
    let w_hold = s.splat(w.theta2_hold);
    let wj: [S::V; 7] = std::array::from_fn(|j| s.splat(w.joint_weights[j]));
    let lim: [S::V; 7] = std::array::from_fn(|j| s.splat(model.speed_step[j]));
    let pq: [*const f64; 7] = std::array::from_fn(|j| prev.q[j].as_ptr());
    let pv = prev.v.as_ptr();
    // SAFETY: `cp0` is within each of `cur`'s buffers (`relax_isa` checked that they hold
    // `cp0` plus every block read).
    let cqp: [*const f64; 7] = std::array::from_fn(|j| unsafe { cur.q[j].as_ptr().add(cp0) });
    for k in (0..len).step_by(S::LANES) {
        // SAFETY: positions cp0 + k .. cp0 + k + LANES lie within `cur`'s buffers: k < len
        // and `relax_isa` checked that they hold cp0 + ⌈len / BLOCK⌉·BLOCK ≥ cp0 + k + LANES
        // positions (LANES ≤ BLOCK divides BLOCK).
        let cq: [S::V; 7] = std::array::from_fn(|j| unsafe { s.load(cqp[j].add(k)) });
        let mut bb = inf;
        let mut bd = s.splat(0.0);
        for (off, &sm) in model.smooth.iter().enumerate() {
            let d = s.splat(off as f64 - model.k_win as f64);
            let base = pp0 + k + off;
            let mut travel = s.splat(0.0);
            let mut bad = s.none();
            let mut d2 = s.splat(0.0);
            for j in 0..7 {
                // SAFETY: base + LANES ≤ pp0 + ⌈len / BLOCK⌉·BLOCK + 2K, which `relax_isa`
                // checked `prev`'s buffers hold (off ≤ 2K).
                let p = unsafe { s.load(pq[j].add(base)) };
                let a = s.abs(s.sub(cq[j], p));
                let dj = s.select(s.gt(a, pi), a, s.sub(two_pi, a));
                let sq = if UNIT {
                    s.mul(dj, dj)
                } else {
                    s.mul(s.mul(wj[j], dj), dj)
                };
                travel = s.add(travel, sq);
                if LIMITED {
                    // Not (|Δθ_j| ≤ limit): NaN counts as over, as in `within_step`.
                    bad = s.or(bad, s.not_le(dj, lim[j]));
                }
                if HOLD && j == 1 {
                    d2 = dj;
                }
            }
            let mut step = s.mul(w_travel, travel);
            if HOLD {
                step = s.add(step, s.mul(w_hold, s.mul(d2, d2)));
            }
            let e = s.mul(scale, s.add(step, s.splat(sm)));
            // SAFETY: as for the joints above: `prev.v` holds base + LANES positions.
            let vp = unsafe { s.load(pv.add(base)) };
            let cand = s.add(vp, e);
            // vp finite: |vp| < ∞ (false for NaN).
            let mut ok = s.and(s.lt(s.abs(vp), inf), s.lt(cand, bb));
            if LIMITED {
                ok = s.and_not(ok, bad);
            }
            bb = s.select(ok, bb, cand);
            bd = s.select(ok, bd, d);
        }
        let n_here = S::LANES.min(len - k);
        let mut ob = [0.0; simd::MAX_LANES];
        let mut od = [0.0; simd::MAX_LANES];
        // SAFETY: `ob` and `od` hold MAX_LANES ≥ LANES values.
        unsafe {
            s.store(ob.as_mut_ptr(), bb);
            s.store(od.as_mut_ptr(), bd);
        }
        best[k..k + n_here].copy_from_slice(&ob[..n_here]);
        best_d[k..k + n_here].copy_from_slice(&od[..n_here]);
    }
}

/// [`relax_simd`] with AVX2: four columns per vector.
///
/// # Safety
/// The CPU must support AVX2, and the rows must hold every position read.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn relax_avx2<const LIMITED: bool, const HOLD: bool, const UNIT: bool>(
    model: &RowModel,
    span: Span,
    best: &mut [f64],
    best_d: &mut [f64],
) {
    // SAFETY: the caller guarantees AVX2 (this function's own contract).
    let s = unsafe { simd::Avx2::new() };
    // SAFETY: the token `s` proves AVX2; the caller guarantees that the rows hold every
    // position read.
    unsafe { relax_simd::<_, LIMITED, HOLD, UNIT>(s, model, span, best, best_d) };
}

/// [`relax_simd`] with AVX-512F: eight columns per vector, compares into mask registers.
///
/// # Safety
/// The CPU must support AVX-512F, and the rows must hold every position read.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn relax_avx512<const LIMITED: bool, const HOLD: bool, const UNIT: bool>(
    model: &RowModel,
    span: Span,
    best: &mut [f64],
    best_d: &mut [f64],
) {
    // SAFETY: the caller guarantees AVX-512F (this function's own contract).
    let s = unsafe { simd::Avx512::new() };
    // SAFETY: the token `s` proves AVX-512F; the caller guarantees that the rows hold every
    // position read.
    unsafe { relax_simd::<_, LIMITED, HOLD, UNIT>(s, model, span, best, best_d) };
}

impl RowModel<'_> {
    /// The same as [`Self::relax`], one cell at a time with the scalar [`step_cost`] and
    /// [`within_step`] (exact for any joint values): the row whose joints are `cur_q` (M
    /// cells) from the row before it (`prev_q`), columns `first`, `first + 1`, … (mod m)
    /// for `best.len()` columns, with `v_prev` the previous row's V from the column K before
    /// the first on (`best.len() + 2K` values).
    pub(super) fn relax_scalar(
        &self,
        prev_q: &[[f64; 7]],
        cur_q: &[[f64; 7]],
        first: usize,
        v_prev: &[f64],
        best: &mut [f64],
        best_d: &mut [f64],
    ) {
        let m = cur_q.len();
        let k_win = self.k_win as isize;
        for (o, (b, bd)) in best.iter_mut().zip(best_d.iter_mut()).enumerate() {
            let k = (first + o) % m;
            let qk = &cur_q[k];
            *b = f64::INFINITY;
            *bd = 0.0;
            for (off, &sm) in self.smooth.iter().enumerate() {
                let d = off as isize - k_win;
                let vp = v_prev[o + off];
                if !vp.is_finite() {
                    continue;
                }
                let kp = (k as isize + d).rem_euclid(m as isize) as usize;
                let qp = &prev_q[kp];
                if !within_step(qp, qk, &self.speed_step) {
                    continue;
                }
                let e = self.scale * (step_cost(self.weights, qp, qk) + sm);
                if vp + e < *b {
                    *b = vp + e;
                    *bd = d as f64;
                }
            }
        }
    }
}
