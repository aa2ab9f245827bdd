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

    /// One row of the window DP from stored edges ([`Self::edges`] of the step into this
    /// row), fused with its write-back: for columns `k0..k0 + back_d.len()` (within 0..m),
    /// the least V + e over the predecessors of finite V (lowest offset on ties), the
    /// relaxation of [`Self::relax`] with the scalar fallback to the bit; then, where the
    /// cell is admissible and that least value finite, V = least − `per_sample`·ω into
    /// `out` (+∞ elsewhere), and its offset into `back_d` (any value where V is +∞: such a
    /// cell is on no path). The previous row's V is `v`. Returns whether some V written is
    /// finite. `out`'s ghost columns are left to [`BandV::wrap`], once the row is written.
    ///
    /// `no_neg_inf`: the caller guarantees that `v` holds no −∞. The test that a
    /// predecessor's V is finite is then left out, with the same result: V + e for V = +∞
    /// is +∞ or NaN (e ≥ 0, +∞ or NaN), below no running minimum, and so is NaN + e; only
    /// −∞ would win without the test. Three of the eight vector operations per edge; its
    /// win was within the noise at load 11.5 (BENCHMARKS.md, "Online at 1 ms").
    ///
    /// Fused because the write-back as a separate scalar loop per cell was 11 % of a push
    /// at H = 120, and V was copied into the row buffer before each pass (7 %): the pass
    /// now reads V in place. With the band trimmed to the columns reached, a push at
    /// H = 120 took 0.71-0.91× main's in alternating runs (BENCHMARKS.md, "Online at 1 ms").
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn relax_cached(
        &self,
        edges: &BandEdges,
        v: &BandV,
        cells: &BandCells,
        (per_sample, no_neg_inf): (f64, bool),
        k0: usize,
        out: &mut BandV,
        back_d: &mut [f64],
    ) -> bool {
        let k = self.model.k_win;
        let m = self.m;
        let len = back_d.len();
        let blocks = len.div_ceil(BLOCK);
        let fits = k0 + len <= m
            && v.m == m
            && out.m == m
            && v.k == k
            && out.k == k
            && k0 + blocks * BLOCK <= edges.stride
            && edges.e.len() >= 2 * k * edges.stride + k0 + blocks * BLOCK
            && v.v.len() >= k0 + blocks * BLOCK + 2 * k
            && out.v.len() >= k0 + k + len
            && cells.gate.len() >= k0 + blocks * BLOCK
            && cells.omega.len() >= k0 + blocks * BLOCK;
        let cached = Cached {
            e: &edges.e,
            stride: edges.stride,
            k_win: k,
            pv: &v.v,
            k0,
            gate: &cells.gate,
            omega: &cells.omega,
            per_sample,
        };
        let out = &mut out.v[k0 + k..];
        match Isa::best() {
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 if fits => {
                // SAFETY: `best` returned it, so the CPU has AVX-512F; every read and write
                // lies within the buffers (`fits`, checked just above).
                unsafe {
                    if no_neg_inf {
                        min_plus_avx512::<false>(&cached, out, back_d)
                    } else {
                        min_plus_avx512::<true>(&cached, out, back_d)
                    }
                }
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 if fits => {
                // SAFETY: as above, with AVX2.
                unsafe {
                    if no_neg_inf {
                        min_plus_avx2::<false>(&cached, out, back_d)
                    } else {
                        min_plus_avx2::<true>(&cached, out, back_d)
                    }
                }
            }
            _ => min_plus_portable(&cached, out, back_d),
        }
    }
}

/// V of one window row in the min-plus pass's layout: position t holds column
/// (t − K) mod m (K ghost columns on each side, [`BLOCK`] spare positions at the end), so
/// that the pass reads the predecessors of every column of the next row straight from it.
pub(crate) struct BandV {
    m: usize,
    k: usize,
    v: Vec<f64>,
}

impl BandV {
    /// +∞ in every column of a row of `m` columns, for a window of ±`k_win` cells.
    pub(crate) fn new(m: usize, k_win: usize) -> Self {
        BandV {
            m,
            k: k_win,
            v: vec![f64::INFINITY; m + 2 * k_win + BLOCK],
        }
    }

    /// V of column `col` (< m).
    pub(crate) fn get(&self, col: usize) -> f64 {
        self.v[col + self.k]
    }

    /// The m columns, in order.
    pub(crate) fn columns(&self) -> &[f64] {
        &self.v[self.k..self.k + self.m]
    }

    /// Set every column from `cols` (m values), the ghost columns with them.
    pub(crate) fn load(&mut self, cols: &[f64]) {
        let (k, m) = (self.k, self.m);
        self.v[k..k + m].copy_from_slice(&cols[..m]);
        self.wrap();
    }

    /// +∞ everywhere.
    pub(crate) fn clear(&mut self) {
        self.v.fill(f64::INFINITY);
    }

    /// +∞ in columns a..=b (mod m; b − a < m), not yet in the ghost positions ([`Self::wrap`]).
    pub(crate) fn clear_columns(&mut self, (a, b): (isize, isize)) {
        let m = self.m as isize;
        for c in a..=b.min(a + m - 1) {
            self.v[c.rem_euclid(m) as usize + self.k] = f64::INFINITY;
        }
    }

    /// The ghost positions from the columns they repeat (after a row is written).
    pub(crate) fn wrap(&mut self) {
        let (k, m) = (self.k, self.m as isize);
        let ghosts = (0..k).chain(k + self.m..self.v.len());
        for t in ghosts {
            let col = (t as isize - k as isize).rem_euclid(m) as usize;
            self.v[t] = self.v[col + k];
        }
    }
}

/// What the write-back needs of one row, in the min-plus pass's layout: per column 0 if
/// the cell is admissible, +∞ if not (`gate`), and ω (`omega`), both with [`BLOCK`] spare
/// values at the end for the last vector.
pub(crate) struct BandCells {
    gate: Vec<f64>,
    omega: Vec<f64>,
}

impl BandCells {
    /// Storage for a row of `m` columns.
    pub(crate) fn new(m: usize) -> Self {
        BandCells {
            gate: vec![f64::INFINITY; m + BLOCK],
            omega: vec![0.0; m + BLOCK],
        }
    }

    /// The row's cells: `admissible(col)` and ω (m values).
    pub(crate) fn load(&mut self, admissible: impl Fn(usize) -> bool, omega: &[f64]) {
        let m = omega.len();
        self.gate.resize(m + BLOCK, f64::INFINITY);
        self.omega.resize(m + BLOCK, 0.0);
        for (col, g) in self.gate[..m].iter_mut().enumerate() {
            *g = if admissible(col) { 0.0 } else { f64::INFINITY };
        }
        self.omega[..m].copy_from_slice(omega);
    }
}

/// One row's min-plus pass as it reads its inputs: the edge table and its stride, K, the
/// previous row's V in [`BandV`]'s layout, the first column, and the row's cells.
struct Cached<'a> {
    e: &'a [f64],
    stride: usize,
    k_win: usize,
    pv: &'a [f64],
    k0: usize,
    gate: &'a [f64],
    omega: &'a [f64],
    per_sample: f64,
}

/// The min-plus pass and its write-back in plain Rust (any target; also where the buffers
/// do not fit the vector kernel's reads): `out[o]` is column k0 + o.
fn min_plus_portable(c: &Cached, out: &mut [f64], back_d: &mut [f64]) -> bool {
    let mut reached = false;
    for (o, bd) in back_d.iter_mut().enumerate() {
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
        let ok = bb.abs() < f64::INFINITY && c.gate[col] < 1.0;
        let v = bb - c.per_sample * c.omega[col];
        out[o] = if ok { v } else { f64::INFINITY };
        *bd = dd;
        reached |= ok & (v.abs() < f64::INFINITY);
    }
    reached
}

/// The min-plus pass and its write-back with vector intrinsics: the operations of
/// [`min_plus_portable`] (without the test that V is finite unless `CHECK`: see
/// [`BandRelax::relax_cached`]).
///
/// # Safety
/// The CPU must support `S`'s instruction set; the table must hold
/// 2K·stride + k0 + ⌈len / BLOCK⌉·BLOCK values, with k0 + ⌈len / BLOCK⌉·BLOCK ≤ stride,
/// V k0 + ⌈len / BLOCK⌉·BLOCK + 2K, the cells k0 + ⌈len / BLOCK⌉·BLOCK, `out` len.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn min_plus_simd<S: Simd, const CHECK: bool>(
    s: S,
    c: &Cached,
    out: &mut [f64],
    back_d: &mut [f64],
) -> bool {
    let len = back_d.len();
    let inf = s.splat(f64::INFINITY);
    let one = s.splat(1.0);
    let ps = s.splat(c.per_sample);
    let ep = c.e.as_ptr();
    let pv = c.pv.as_ptr();
    let mut reach = s.none();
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
            let ok = if CHECK {
                s.and(s.lt(s.abs(vp), inf), s.lt(cand, bb))
            } else {
                s.lt(cand, bb)
            };
            bb = s.select(ok, bb, cand);
            bd = s.select(ok, bd, d);
        }
        // SAFETY: col + LANES ≤ k0 + ⌈len / BLOCK⌉·BLOCK, which the cells hold.
        let (gate, omega) = unsafe {
            (
                s.load(c.gate.as_ptr().add(col)),
                s.load(c.omega.as_ptr().add(col)),
            )
        };
        let ok = s.and(s.lt(s.abs(bb), inf), s.lt(gate, one));
        let v = s.sub(bb, s.mul(ps, omega));
        let vn = s.select(ok, inf, v);
        reach = s.or(reach, s.and(ok, s.lt(s.abs(v), inf)));
        if k + S::LANES <= len {
            // SAFETY: k + LANES ≤ len = the length of `back_d` and of `out` (or less).
            unsafe {
                s.store(out.as_mut_ptr().add(k), vn);
                s.store(back_d.as_mut_ptr().add(k), bd);
            }
        } else {
            let n_here = len - k;
            let mut ov = [0.0; simd::MAX_LANES];
            let mut od = [0.0; simd::MAX_LANES];
            // SAFETY: `ov` and `od` hold MAX_LANES ≥ LANES values.
            unsafe {
                s.store(ov.as_mut_ptr(), vn);
                s.store(od.as_mut_ptr(), bd);
            }
            out[k..k + n_here].copy_from_slice(&ov[..n_here]);
            back_d[k..k + n_here].copy_from_slice(&od[..n_here]);
        }
    }
    let mut r = [0.0; simd::MAX_LANES];
    // SAFETY: `r` holds MAX_LANES ≥ LANES values.
    unsafe { s.store(r.as_mut_ptr(), s.select(reach, s.splat(0.0), one)) };
    r.iter().any(|&x| x != 0.0)
}

/// [`min_plus_simd`] with AVX2.
///
/// # Safety
/// The CPU must support AVX2; the reads as [`min_plus_simd`] requires.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn min_plus_avx2<const CHECK: bool>(
    c: &Cached,
    out: &mut [f64],
    back_d: &mut [f64],
) -> bool {
    // SAFETY: the caller guarantees AVX2 and the reads (this function's contract).
    unsafe { min_plus_simd::<_, CHECK>(simd::Avx2::new(), c, out, back_d) }
}

/// [`min_plus_simd`] with AVX-512F.
///
/// # Safety
/// The CPU must support AVX-512F; the reads as [`min_plus_simd`] requires.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn min_plus_avx512<const CHECK: bool>(
    c: &Cached,
    out: &mut [f64],
    back_d: &mut [f64],
) -> bool {
    // SAFETY: the caller guarantees AVX-512F and the reads (this function's contract).
    unsafe { min_plus_simd::<_, CHECK>(simd::Avx512::new(), c, out, back_d) }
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
