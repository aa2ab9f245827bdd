//! The grid's joints, recomputed on demand: the grid keeps ω and the cell of every
//! candidate (9 bytes), not its seven joints (56 more); the batched IK recomputes a row's
//! joints bit for bit as [`evaluate`](super::evaluate) computed them (its module docs: the
//! batch and the scalar solve agree to the bit), so every stage that reads them decides
//! as if they had been stored.

use super::{CandidateGrid, Cell};
use crate::ik::LANES;
use crate::ik::{Branch, IkProblem, PhiBatch};

impl CandidateGrid {
    /// The joint angles of cell (i, k), NaN where IK has no solution (recomputed: the grid
    /// does not store them; the same bits as the grid was evaluated with). NaN outside the
    /// grid.
    #[must_use]
    pub fn joints_at(&self, i: usize, k: usize) -> [f64; 7] {
        if i >= self.rows || k >= self.cols() {
            return [f64::NAN; 7];
        }
        if let Some(q) = self.joints.get(self.idx(i, k)) {
            return *q;
        }
        let solved = self.problems[i].solve_with_manipulability(self.phis[k], self.branch);
        solved.map_or([f64::NAN; 7], |(s, _)| s.joints.to_array())
    }

    /// The joint angles of row `i` (M cells, NaN where IK has no solution), recomputed by
    /// the batched IK as [`evaluate`](super::evaluate) computed them; empty outside the grid.
    #[must_use]
    pub fn row_joints(&self, i: usize) -> Vec<[f64; 7]> {
        if i >= self.rows {
            return Vec::new();
        }
        let mut q = vec![[0.0; 7]; self.cols()];
        self.fill_joints(i, &mut q);
        q
    }

    /// The joints of the rows `i0`, `i0 + 1`, … into `out` (M cells a row, as many rows as
    /// `out` holds, at most the rows left): copied where stored, else recomputed by the
    /// batched IK, bit for bit as [`evaluate`](super::evaluate) computed them.
    pub(crate) fn fill_joints(&self, i0: usize, out: &mut [[f64; 7]]) {
        let m = self.cols();
        let (a, b) = (i0 * m, (i0 * m + out.len()).min(self.rows * m));
        if let Some(src) = self.joints.get(a..b) {
            out[..src.len()].copy_from_slice(src);
            return;
        }
        let first = i0.min(self.rows);
        for (i, (row, p)) in out.chunks_mut(m).zip(&self.problems[first..]).enumerate() {
            // A block of φ all Infeasible (the IK had no solution there) is not solved
            // again: NaN, as the solve would give. (No cells while the collision check
            // holds them: every block is solved.)
            let cells = self.cells.get((first + i) * m..(first + i + 1) * m);
            let skip = |b: usize| {
                cells.is_some_and(|c| {
                    c.iter()
                        .skip(b * LANES)
                        .take(LANES)
                        .all(|&c| c == Cell::Infeasible)
                })
            };
            p.solve_batch_joints(&self.batch, self.branch, skip, |k, s| {
                row[k] = s.unwrap_or([f64::NAN; 7]);
            });
        }
    }

    /// Store the joints of every cell (for the tests that change them).
    #[cfg(test)]
    pub(crate) fn store_joints(&mut self) {
        let mut q = vec![[0.0; 7]; self.cells.len()];
        self.fill_joints(0, &mut q);
        self.joints = q;
    }
}

/// The joints of every φ of `phis` on `branch` into `out` (NaN where the IK has none), bit
/// for bit as the grid's kernel computes them.
pub(super) fn joints_into(p: &IkProblem, phis: &PhiBatch, branch: Branch, out: &mut [[f64; 7]]) {
    p.solve_batch_joints(
        phis,
        branch,
        |_| false,
        |k, s| {
            if let Some(q) = out.get_mut(k) {
                *q = s.unwrap_or([f64::NAN; 7]);
            }
        },
    );
}
