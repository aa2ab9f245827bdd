//! The DP's forward pass over the rows, with the columns split into strips that are
//! relaxed in parallel.
//!
//! V_i(k) depends only on V_{i−1}(k − K..=k + K), so a strip of columns [a, a + w) can run
//! R rows on its own from V_{i−1} over [a − R·K, a + w + R·K): at the r-th row of the block
//! it relaxes its columns widened by (R − 1 − r)·K on each side (the halo), the halo cells
//! being computed exactly as the neighbouring strip computes them. The strips meet once per
//! R rows (not once per row: a fork-join per row cost more than it saved), and each cell is
//! computed by the same operations whatever the number of strips, so the result does not
//! depend on it (tested against one strip, to the bit).
//!
//! One strip covering the whole circle needs no halo: its buffers repeat the circle (K ghost
//! columns on each side) and V is copied into the ghosts after every row.

use super::joint_step_limit;
use super::kernel::{RowModel, RowSoa, Span, BLOCK};
use crate::resolver::candidates::{CandidateGrid, Cell};
use crate::resolver::ResolverSettings;
use crate::trajectory::Sample;

/// Rows a strip runs between two meetings when the columns are split.
pub(super) const STRIP_ROWS: usize = 16;

/// Rows per block with a single strip (it has no halo; blocks only bound its buffers).
const FULL_ROWS: usize = 64;

/// What every strip reads.
pub(super) struct Pass<'a> {
    pub(super) grid: &'a CandidateGrid,
    pub(super) samples: &'a [Sample],
    pub(super) settings: &'a ResolverSettings,
    /// w_ω, ω_ref and 1/N of the node cost −w_ω·ω/ω_ref·(1/N).
    pub(super) w_omega: f64,
    pub(super) omega_ref: f64,
    pub(super) per_sample: f64,
    /// Relax every row with the scalar reference instead of the kernel (for the tests).
    pub(super) scalar_only: bool,
    /// Keep V of every own cell in [`Block::v_rows`] (for the tests).
    pub(super) record: bool,
}

impl Pass<'_> {
    /// The node cost of cell `c` (flat index), as the DP has always computed it.
    #[inline]
    pub(super) fn node(&self, c: usize) -> f64 {
        let node = -self.w_omega * self.grid.omega[c] / self.omega_ref * self.per_sample;
        // Plus the soft clearance cost, when it is on (nothing added otherwise: the same bits).
        match self.grid.soft.get(c) {
            Some(soft) => node + soft,
            None => node,
        }
    }
}

/// Rows per block for `strips` strips.
pub(super) fn block_rows(strips: usize) -> usize {
    if strips > 1 {
        STRIP_ROWS
    } else {
        FULL_ROWS
    }
}

/// What one strip computed over a block of rows.
pub(super) struct Block {
    /// V of its own columns at the block's last row.
    pub(super) v: Vec<f64>,
    /// Back-pointer offsets d of its own columns, row by row (rows × width; 0 where the
    /// cell is not admissible).
    pub(super) back: Vec<i32>,
    /// Per row: whether some own column has a finite V.
    pub(super) live: Vec<bool>,
    /// V of the own columns, row by row, when [`Pass::record`] is set (else empty).
    pub(super) v_rows: Vec<f64>,
}

/// One strip of columns with its row buffers.
pub(super) struct Strip<'a> {
    /// First column a and width w (the strip is columns a..a + w).
    pub(super) first: usize,
    pub(super) width: usize,
    /// Position of column a in the buffers.
    origin: usize,
    /// Whether the strip is the whole circle (then no halo).
    full: bool,
    model: RowModel<'a>,
    prev: RowSoa,
    cur: RowSoa,
    best: Vec<f64>,
    best_d: Vec<f64>,
    vrow: Vec<f64>,
    /// The row whose joints `prev` holds at the strip's own positions (all of them when
    /// the strip is the whole circle) since the last block: the next block starts from it.
    held: Option<usize>,
}

impl<'a> Strip<'a> {
    /// `count` strips over `m` columns (widths multiples of [`BLOCK`] but the last's), each
    /// with its own copy of `model`.
    pub(super) fn split(m: usize, count: usize, model: &RowModel<'a>) -> Vec<Self> {
        let k = model.k_win;
        let base = (m / count.max(1)).div_ceil(BLOCK) * BLOCK;
        if count <= 1 || base >= m {
            return vec![Strip::new(m, 0, m, k, true, model)];
        }
        let mut strips = Vec::with_capacity(count);
        let mut a = 0;
        while a < m {
            let w = if strips.len() + 1 == count {
                m - a
            } else {
                base.min(m - a)
            };
            strips.push(Strip::new(m, a, w, STRIP_ROWS * k, false, model));
            a += w;
        }
        strips
    }

    fn new(
        m: usize,
        first: usize,
        width: usize,
        origin: usize,
        full: bool,
        model: &RowModel<'a>,
    ) -> Self {
        let len = width + 2 * origin + BLOCK;
        // Position `origin` holds column `first`.
        let pad = (origin % m + m - first) % m;
        Strip {
            first,
            width,
            origin,
            full,
            model: model.clone(),
            prev: RowSoa::with_len(len, pad),
            cur: RowSoa::with_len(len, pad),
            best: vec![0.0; len],
            best_d: vec![0.0; len],
            vrow: vec![0.0; len],
            held: None,
        }
    }

    /// Relax rows `i0..i1` (at most [`block_rows`] of them) from V of row `i0 − 1`
    /// (`v_prev`, all m columns). The joints of each row are solved into the row buffers
    /// as they are needed (or copied where the grid stores them).
    pub(super) fn run(&mut self, pass: &Pass, i0: usize, i1: usize, v_prev: &[f64]) -> Block {
        let grid = pass.grid;
        let m = grid.cols();
        let k = self.model.k_win;
        let rows = i1 - i0;
        let (w, o, buf) = (self.width, self.origin, self.prev.len());
        let full = self.full;
        // Halo of the block's r-th row: the columns it relaxes beyond its own, each side.
        let halo = |r: usize| if full { 0 } else { (rows - 1 - r) * k };
        let mut block = Block {
            v: Vec::new(),
            back: vec![0; rows * w],
            live: vec![false; rows],
            v_rows: Vec::new(),
        };
        let lo = o - halo(0) - k;
        let hi = (o + w + halo(0) + k + BLOCK).min(buf);
        // Positions t0..t1 of `row` get the joints of grid row i: copied where the grid
        // stores them, else solved (`keep`: the other positions already hold row i).
        let fill = |row: &mut RowSoa, i: usize, t0: usize, t1: usize, keep: bool| match grid
            .joints
            .get(i * m..(i + 1) * m)
        {
            Some(q) => row.fill(m, q, t0, t1),
            None => {
                let cells = grid.cells.get(i * m..(i + 1) * m).unwrap_or(&[]);
                let p = &grid.problems[i];
                row.fill_ik(p, &grid.batch, grid.branch, cells, t0, t1, keep);
            }
        };
        let stored = !grid.joints.is_empty();
        if self.held == Some(i0 - 1) && !stored {
            // The last row of the block before is held at the own positions (everywhere
            // when full): only the halo is solved again.
            if !full {
                fill(&mut self.prev, i0 - 1, lo, o, true);
                fill(&mut self.prev, i0 - 1, o + w, hi, true);
            }
        } else {
            fill(&mut self.prev, i0 - 1, lo, hi, false);
        }
        self.prev.fill_v(m, v_prev, lo, hi);
        for r in 0..rows {
            let i = i0 + r;
            let e = halo(r);
            let len = w + 2 * e;
            // Positions of the first column relaxed in the current row and of the column K
            // before it in the previous one; that first column.
            let cp0 = o - e;
            let pp0 = cp0 - k;
            let first = (self.first + m - e % m) % m;
            // (The kernel's last vector may read past the run: those lanes are dropped.)
            let (f0, f1) = if full { (0, buf) } else { (cp0, cp0 + len) };
            fill(&mut self.cur, i, f0, f1, false);
            self.model.speed_step = joint_step_limit(pass.samples, i, pass.settings);
            let best = &mut self.best[..len];
            let best_d = &mut self.best_d[..len];
            let span = Span {
                prev: &self.prev,
                cur: &self.cur,
                pp0,
                cp0,
            };
            let fallback = pass.scalar_only || self.model.relax(span, best, best_d);
            if fallback {
                let v_prev = self.prev.v(pp0, pp0 + len + 2 * k);
                let (prev_q, cur_q) = (grid.row_joints(i - 1), grid.row_joints(i));
                self.model
                    .relax_scalar(&prev_q, &cur_q, first, v_prev, best, best_d);
            }
            let back = &mut block.back[r * w..(r + 1) * w];
            let mut live = false;
            let mut col = first;
            let row = i * m;
            for (x, (vx, (&b, &d))) in self.vrow[..len]
                .iter_mut()
                .zip(best.iter().zip(best_d.iter()))
                .enumerate()
            {
                let own = x >= e && x < e + w;
                *vx = if grid.cells[row + col] == Cell::Admissible {
                    if own {
                        back[x - e] = d as i32;
                    }
                    b + pass.node(row + col)
                } else {
                    f64::INFINITY
                };
                live |= own && vx.is_finite();
                col += 1;
                if col == m {
                    col = 0;
                }
            }
            block.live[r] = live;
            if pass.record {
                block.v_rows.extend_from_slice(&self.vrow[e..e + w]);
            }
            if full {
                self.cur.fill_v(m, &self.vrow[..m], 0, buf);
            } else {
                self.cur.set_v(cp0, &self.vrow[..len]);
            }
            std::mem::swap(&mut self.prev, &mut self.cur);
        }
        // The last row has no halo: its first w values are the strip's own; `prev` holds
        // its joints at the own positions (at all of them when full).
        block.v = self.vrow[..w].to_vec();
        self.held = Some(i1 - 1);
        block
    }
}
