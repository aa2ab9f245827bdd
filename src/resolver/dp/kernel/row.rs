//! The kernel's row buffer: one row of the grid in structure-of-arrays form.

use super::BLOCK;
use crate::ik::{Branch, IkProblem, PhiBatch, LANES};
use crate::resolver::candidates::Cell;
use std::f64::consts::PI;

/// One row of the grid in structure-of-arrays form (one array per joint): position t holds
/// column (t − pad) mod m, so a buffer longer than the row repeats the circle and the
/// window k + d of every column is one contiguous slice: the relaxation then runs as
/// straight loops over k.
pub(in crate::resolver::dp) struct RowSoa {
    pad: usize,
    pub(super) q: [Vec<f64>; 7],
    /// V of the row (only for the previous row).
    pub(super) v: Vec<f64>,
    /// Whether every joint filled in lies in [−π, π] (or is NaN): then the difference of
    /// two joints lies in [−2π, 2π], where the kernel's wrap is exact.
    pub(super) in_range: bool,
}

impl RowSoa {
    /// A row of `m` columns with `pad` ghost columns on each side (and `BLOCK` more at the
    /// end, for the kernel's last vector).
    pub(in crate::resolver::dp) fn new(m: usize, pad: usize) -> Self {
        Self::with_len(m + 2 * pad + BLOCK, pad % m.max(1))
    }

    /// A buffer of `len` positions, position t holding column (t − pad) mod m (pad < m).
    pub(in crate::resolver::dp) fn with_len(len: usize, pad: usize) -> Self {
        RowSoa {
            pad,
            q: std::array::from_fn(|_| vec![0.0; len]),
            v: vec![f64::INFINITY; len],
            in_range: true,
        }
    }

    /// Positions in the buffer.
    pub(in crate::resolver::dp) fn len(&self) -> usize {
        self.v.len()
    }

    /// V at positions `t0..t0 + v.len()`, copied as they are.
    pub(in crate::resolver::dp) fn set_v(&mut self, t0: usize, v: &[f64]) {
        self.v[t0..t0 + v.len()].copy_from_slice(v);
    }

    /// V at positions `t0..t1`.
    pub(in crate::resolver::dp) fn v(&self, t0: usize, t1: usize) -> &[f64] {
        &self.v[t0..t1]
    }

    /// Fill positions `t0..t1` (clipped to the buffer; position t holds column
    /// (t − pad) mod m) from the joints `q` of a row of `m` columns.
    pub(in crate::resolver::dp) fn fill(&mut self, m: usize, q: &[[f64; 7]], t0: usize, t1: usize) {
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
            t += run;
        }
        self.in_range = in_range;
    }

    /// [`Self::fill`] with the joints solved here (the same bits as the grid's, as
    /// [`CandidateGrid::fill_joints`](crate::resolver::candidates::CandidateGrid) recomputes
    /// them): row `prob` of `m` columns whose cells are `cells` (a block of [`LANES`]
    /// columns all [`Cell::Infeasible`] is NaN unsolved), by the batched IK block by block,
    /// each block's vectors copied to their positions. With `keep`, the positions not
    /// filled already hold this row's joints: whether all lie in [−π, π] then covers
    /// them too. Solving the row into the buffer, instead of a block of rows solved first
    /// and copied after, cut the DP's CPU (BENCHMARKS.md, "Case 3's wall time, third
    /// pass"). Hand-written: the rows' positions wrap around the circle.
    #[allow(clippy::too_many_arguments)]
    pub(in crate::resolver::dp) fn fill_ik(
        &mut self,
        prob: &IkProblem,
        batch: &PhiBatch,
        branch: Branch,
        cells: &[Cell],
        t0: usize,
        t1: usize,
        keep: bool,
    ) {
        let m = batch.len();
        let t1 = t1.min(self.v.len());
        let mut in_range = !keep || self.in_range;
        let skip = |b: usize| {
            cells.len() == m
                && cells
                    .iter()
                    .skip(b * LANES)
                    .take(LANES)
                    .all(|&c| c == Cell::Infeasible)
        };
        // Runs of consecutive columns (no wrap inside a run).
        let mut t = t0;
        while t < t1 {
            let k = (t + m - self.pad % m) % m;
            let run = (m - k).min(t1 - t);
            let q = &mut self.q;
            let blocks = k / LANES..(k + run).div_ceil(LANES);
            prob.joints_blocks(batch, branch, blocks, skip, |b, lanes| {
                // Columns c0..c1 of this block lie in the run, at positions from `at`.
                let c0 = (b * LANES).max(k);
                let c1 = ((b + 1) * LANES).min(k + run);
                let at = t + c0 - k;
                let l0 = c0 - b * LANES;
                for (dst, src) in q.iter_mut().zip(lanes) {
                    let src = &src[l0..l0 + (c1 - c0)];
                    if let (Ok(d), Ok(s)) = (
                        <&mut [f64; LANES]>::try_from(&mut dst[at..at + src.len()]),
                        <&[f64; LANES]>::try_from(src),
                    ) {
                        // A whole vector: a fixed-size copy, not a call to memcpy.
                        *d = *s;
                    } else {
                        dst[at..at + src.len()].copy_from_slice(src);
                    }
                    in_range &= src.iter().fold(true, |ok, x| ok & !(x.abs() > PI));
                }
            });
            t += run;
        }
        self.in_range = in_range;
    }

    /// V of the row (`m` columns) into positions `t0..t1` (clipped to the buffer).
    pub(in crate::resolver::dp) fn fill_v(&mut self, m: usize, v: &[f64], t0: usize, t1: usize) {
        let t1 = t1.min(self.v.len());
        let v = &v[..m];
        let mut t = t0;
        while t < t1 {
            let k = (t + m - self.pad % m) % m;
            let run = (m - k).min(t1 - t);
            self.v[t..t + run].copy_from_slice(&v[k..k + run]);
            t += run;
        }
    }
}
