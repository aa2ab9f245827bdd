//! The online window's edges, computed once per step: the cost of every edge from a row
//! into the next (all M columns × 2K + 1 offsets) when the later row arrives, so that each
//! window's DP is a min-plus pass over stored costs instead of recomputing the 7-joint
//! travel of every edge in every window (a row takes part in H windows).
//!
//! An edge that breaks the joint-speed limit is stored as +∞. The min-plus pass then
//! takes, per column, the least V + e among predecessors of finite V (lowest offset on
//! ties), which is the choice of [`RowModel::relax`]: there an over-limit edge is skipped,
//! here its candidate V + ∞ = ∞ is never below the running minimum (which starts at ∞);
//! every other edge has the same bits, computed by the same operations in the same order.

#[cfg(target_arch = "x86_64")]
use super::simd::{self, Simd};
use super::{within_step, BandRelax, BandRow, RowModel, RowSoa, Terms, BLOCK};
use crate::isa::Isa;
use crate::resolver::cost::step_cost;
use std::f64::consts::PI;

/// The edge costs of one step of the window, into every column of a row from the row
/// before it: `e[off · stride + col]` for offset d = off − K (the predecessor column
/// col + d mod M), +∞ where the step breaks the joint-speed limit.
pub(crate) struct BandEdges {
    stride: usize,
    e: Vec<f64>,
}

impl BandEdges {
    /// Storage for a grid of `m` columns and a window of ±`k_win` cells.
    pub(crate) fn new(m: usize, k_win: usize) -> Self {
        let stride = m + BLOCK;
        BandEdges {
            stride,
            e: vec![f64::INFINITY; (2 * k_win + 1) * stride],
        }
    }
}

impl BandRelax<'_> {
    /// The edges from row `prev` (joints `prev_q`, M cells) into row `cur` (`cur_q`), with
    /// the joint-speed limit set by [`Self::set_speed_step`]: by the vectorised kernel's
    /// arithmetic when every joint lies in [−π, π], else by the scalar [`step_cost`] (the
    /// two agree to the bit where both apply).
    pub(crate) fn edges(
        &self,
        (prev, prev_q): (&BandRow, &[[f64; 7]]),
        (cur, cur_q): (&BandRow, &[[f64; 7]]),
        out: &mut BandEdges,
    ) {
        let model = &self.model;
        let m = self.m;
        let k = model.k_win;
        let (p, c) = (&prev.0, &cur.0);
        let stride = m + BLOCK;
        if out.stride != stride || out.e.len() != (2 * k + 1) * stride {
            *out = BandEdges::new(m, k);
        }
        let fits = model.smooth.len() == 2 * k + 1
            && p.len() >= m + 2 * k + BLOCK
            && c.len() >= m + 2 * k + BLOCK
            && p.q.iter().chain(&c.q).all(|q| q.len() >= m + 2 * k + BLOCK);
        if p.in_range && c.in_range && fits {
            edges_on(Isa::best(), model, p, c, m, out);
            return;
        }
        // A joint outside [−π, π] (or buffers of another size): the scalar cost.
        let kw = k as isize;
        for (off, &sm) in model.smooth.iter().enumerate() {
            let d = off as isize - kw;
            let row = &mut out.e[off * stride..off * stride + m];
            for (col, (qk, e)) in cur_q.iter().zip(row.iter_mut()).enumerate() {
                let kp = (col as isize + d).rem_euclid(m as isize) as usize;
                let qp = &prev_q[kp];
                *e = if within_step(qp, qk, &model.speed_step) {
                    model.scale * (step_cost(model.weights, qp, qk) + sm)
                } else {
                    f64::INFINITY
                };
            }
        }
    }

    /// [`Self::relax`] from stored edges ([`Self::edges`] of the step into this row):
    /// columns `k0..k0 + best.len()` (within 0..m), the previous row's V being `v` (m
    /// columns, +∞ where not reachable; copied into `prev` over the band). The same
    /// minima and offsets as [`Self::relax`] with the scalar fallback, to the bit.
    pub(crate) fn relax_cached(
        &self,
        edges: &BandEdges,
        prev: &mut BandRow,
        v: &[f64],
        k0: usize,
        best: &mut [f64],
        best_d: &mut [f64],
    ) {
        let k = self.model.k_win;
        let t1 = k0 + best.len() + 2 * k + BLOCK;
        prev.0.fill_v(self.m, v, k0, t1);
        let pv = &prev.0.v;
        let len = best.len();
        let blocks = len.div_ceil(BLOCK);
        let fits = best_d.len() == len
            && k0 + blocks * BLOCK <= edges.stride
            && edges.e.len() >= 2 * k * edges.stride + k0 + blocks * BLOCK
            && pv.len() >= k0 + blocks * BLOCK + 2 * k;
        let cached = Cached {
            e: &edges.e,
            stride: edges.stride,
            k_win: k,
            pv,
            k0,
        };
        match Isa::best() {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 if fits => {
                // SAFETY: `best` returned it, so the CPU has AVX-512F; every read lies
                // within the buffers (`fits`, checked just above).
                unsafe { min_plus_avx512(&cached, best, best_d) }
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 if fits => {
                // SAFETY: as above, with AVX2.
                unsafe { min_plus_avx2(&cached, best, best_d) }
            }
            _ => min_plus_portable(&cached, best, best_d),
        }
    }
}

/// The stored edges of one step, as a min-plus pass reads them: the edge table and its
/// stride, K, the previous row's V in the row buffer's layout (position t: column
/// (t − K) mod m) and the first column.
struct Cached<'a> {
    e: &'a [f64],
    stride: usize,
    k_win: usize,
    pv: &'a [f64],
    k0: usize,
}

/// The min-plus pass in plain Rust (any target; also where the buffers do not fit the
/// vector kernel's reads: every read here is in bounds for a table of stride ≥ m).
fn min_plus_portable(c: &Cached, best: &mut [f64], best_d: &mut [f64]) {
    for (o, (b, bd)) in best.iter_mut().zip(best_d.iter_mut()).enumerate() {
        let col = c.k0 + o;
        let mut bb = f64::INFINITY;
        let mut dd = 0.0;
        for off in 0..=2 * c.k_win {
            let vp = c.pv[col + off];
            let cand = vp + c.e[off * c.stride + col];
            let ok = vp.abs() < f64::INFINITY && cand < bb;
            bb = if ok { cand } else { bb };
            dd = if ok { off as f64 - c.k_win as f64 } else { dd };
        }
        *b = bb;
        *bd = dd;
    }
}

/// The min-plus pass with vector intrinsics: the operations of [`min_plus_portable`].
///
/// # Safety
/// The CPU must support `S`'s instruction set; the table must hold
/// 2K·stride + k0 + ⌈len / BLOCK⌉·BLOCK values, with k0 + ⌈len / BLOCK⌉·BLOCK ≤ stride,
/// and V k0 + ⌈len / BLOCK⌉·BLOCK + 2K.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn min_plus_simd<S: Simd>(s: S, c: &Cached, best: &mut [f64], best_d: &mut [f64]) {
    let len = best.len();
    let inf = s.splat(f64::INFINITY);
    let ep = c.e.as_ptr();
    let pv = c.pv.as_ptr();
    for k in (0..len).step_by(S::LANES) {
        let col = c.k0 + k;
        let mut bb = inf;
        let mut bd = s.splat(0.0);
        for off in 0..=2 * c.k_win {
            let d = s.splat(off as f64 - c.k_win as f64);
            // SAFETY: col + LANES ≤ k0 + ⌈len / BLOCK⌉·BLOCK ≤ stride, and off ≤ 2K: within
            // the table (the caller's contract); likewise col + off + LANES within V.
            let (e, vp) = unsafe {
                (
                    s.load(ep.add(off * c.stride + col)),
                    s.load(pv.add(col + off)),
                )
            };
            let cand = s.add(vp, e);
            let ok = s.and(s.lt(s.abs(vp), inf), s.lt(cand, bb));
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

/// [`min_plus_simd`] with AVX2.
///
/// # Safety
/// The CPU must support AVX2; the reads as [`min_plus_simd`] requires.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn min_plus_avx2(c: &Cached, best: &mut [f64], best_d: &mut [f64]) {
    // SAFETY: the caller guarantees AVX2 and the reads (this function's contract).
    unsafe { min_plus_simd(simd::Avx2::new(), c, best, best_d) }
}

/// [`min_plus_simd`] with AVX-512F.
///
/// # Safety
/// The CPU must support AVX-512F; the reads as [`min_plus_simd`] requires.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn min_plus_avx512(c: &Cached, best: &mut [f64], best_d: &mut [f64]) {
    // SAFETY: the caller guarantees AVX-512F and the reads (this function's contract).
    unsafe { min_plus_simd(simd::Avx512::new(), c, best, best_d) }
}

/// Every edge of a step into `out` with the kernel for `isa` (the portable one where the
/// CPU lacks it); the buffers must have been checked by the caller (M + 2K + BLOCK
/// positions per row, a table of (2K + 1)·stride values, stride ≥ m + BLOCK).
fn edges_on(
    isa: Isa,
    model: &RowModel,
    prev: &RowSoa,
    cur: &RowSoa,
    m: usize,
    out: &mut BandEdges,
) {
    let terms = Terms::of(model.weights, &model.speed_step);
    match isa {
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 if isa.available() => {
            // SAFETY: the CPU has AVX-512F (detected at run time); the caller checked the
            // buffers.
            unsafe { dispatch_terms!(terms, edges_avx512, model, prev, cur, m, out) }
        }
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 if isa.available() => {
            // SAFETY: the CPU has AVX2 (detected at run time); the caller checked the buffers.
            unsafe { dispatch_terms!(terms, edges_avx2, model, prev, cur, m, out) }
        }
        _ => dispatch_terms!(terms, edges_portable, model, prev, cur, m, out),
    }
}

/// The edges in plain Rust: the arithmetic of `relax_portable`, per edge.
fn edges_portable<const LIMITED: bool, const HOLD: bool, const UNIT: bool>(
    model: &RowModel,
    prev: &RowSoa,
    cur: &RowSoa,
    m: usize,
    out: &mut BandEdges,
) {
    let w = model.weights;
    let limit = model.speed_step;
    let kw = model.k_win;
    const TWO_PI: f64 = 2.0 * PI;
    for (off, &sm) in model.smooth.iter().enumerate() {
        for col in 0..m {
            // Column col sits at position col + K of `cur`; its predecessor col + d
            // (d = off − K) at position col + off of `prev`.
            let (kc, base) = (col + kw, col + off);
            let mut travel = 0.0;
            let mut within = true;
            let mut d2 = 0.0;
            for j in 0..7 {
                let a = (cur.q[j][kc] - prev.q[j][base]).abs();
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
            out.e[off * out.stride + col] = if within { e } else { f64::INFINITY };
        }
    }
}

/// The edges with vector intrinsics: the operations of `relax_simd`, per edge.
///
/// # Safety
/// The CPU must support `S`'s instruction set; the buffers as [`edges_on`] requires.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn edges_simd<S: Simd, const LIMITED: bool, const HOLD: bool, const UNIT: bool>(
    s: S,
    model: &RowModel,
    prev: &RowSoa,
    cur: &RowSoa,
    m: usize,
    out: &mut BandEdges,
) {
    let w = model.weights;
    let kw = model.k_win;
    let pi = s.splat(PI);
    let two_pi = s.splat(2.0 * PI);
    let inf = s.splat(f64::INFINITY);
    let scale = s.splat(model.scale);
    let w_travel = s.splat(w.travel);
    let w_hold = s.splat(w.theta2_hold);
    let wj: [S::V; 7] = std::array::from_fn(|j| s.splat(w.joint_weights[j]));
    let lim: [S::V; 7] = std::array::from_fn(|j| s.splat(model.speed_step[j]));
    let pq: [*const f64; 7] = std::array::from_fn(|j| prev.q[j].as_ptr());
    let cqp: [*const f64; 7] = std::array::from_fn(|j| cur.q[j].as_ptr());
    let stride = out.stride;
    let ep = out.e.as_mut_ptr();
    for k in (0..m).step_by(S::LANES) {
        // SAFETY: k + K + LANES ≤ m + K + BLOCK positions, which `cur` holds (checked by
        // the caller).
        let cq: [S::V; 7] = std::array::from_fn(|j| unsafe { s.load(cqp[j].add(k + kw)) });
        for (off, &sm) in model.smooth.iter().enumerate() {
            let base = k + off;
            let mut travel = s.splat(0.0);
            let mut bad = s.none();
            let mut d2 = s.splat(0.0);
            for j in 0..7 {
                // SAFETY: base + LANES ≤ m + 2K + BLOCK positions, which `prev` holds.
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
            let mut e = s.mul(scale, s.add(step, s.splat(sm)));
            if LIMITED {
                e = s.select(bad, e, inf);
            }
            // SAFETY: off·stride + k + LANES ≤ off·stride + m + BLOCK ≤ (off + 1)·stride,
            // within the table of (2K + 1)·stride values (checked by the caller).
            unsafe { s.store(ep.add(off * stride + k), e) };
        }
    }
}

/// [`edges_simd`] with AVX2.
///
/// # Safety
/// The CPU must support AVX2; the buffers as [`edges_on`] requires.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn edges_avx2<const LIMITED: bool, const HOLD: bool, const UNIT: bool>(
    model: &RowModel,
    prev: &RowSoa,
    cur: &RowSoa,
    m: usize,
    out: &mut BandEdges,
) {
    // SAFETY: the caller guarantees AVX2 and the buffers (this function's contract).
    unsafe { edges_simd::<_, LIMITED, HOLD, UNIT>(simd::Avx2::new(), model, prev, cur, m, out) }
}

/// [`edges_simd`] with AVX-512F.
///
/// # Safety
/// The CPU must support AVX-512F; the buffers as [`edges_on`] requires.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn edges_avx512<const LIMITED: bool, const HOLD: bool, const UNIT: bool>(
    model: &RowModel,
    prev: &RowSoa,
    cur: &RowSoa,
    m: usize,
    out: &mut BandEdges,
) {
    // SAFETY: the caller guarantees AVX-512F and the buffers (this function's contract).
    unsafe { edges_simd::<_, LIMITED, HOLD, UNIT>(simd::Avx512::new(), model, prev, cur, m, out) }
}
