//! The window DP of the online method: the forward pass over the waiting rows (from the
//! emitted sample, within the cone it reaches), its back pointers, the admissible
//! intervals along its path, and the first window's rows relaxed as they arrive.

use super::OnlineResolver;
use crate::joints::wrap_to_pi;
use crate::resolver::candidates::Cell;
use crate::resolver::cost::step_cost;
use crate::resolver::dp::{interval_of_run, joint_step_limit_dt, within_step, BandRelax};
use crate::resolver::error::{ResolveError, Result};
use std::f64::consts::PI;

impl OnlineResolver {
    /// The DP over the waiting rows from the last emitted sample (or from any admissible
    /// cell of the first row before anything was emitted): the DP path (unwrapped, in the
    /// frame of the emitted φ) and the admissible interval of every window sample (pinned
    /// samples: their own φ).
    pub(super) fn dp(&mut self, pinned: usize) -> Result<(Vec<f64>, Vec<[f64; 2]>)> {
        let m = self.settings.grid;
        let dphi = 2.0 * PI / m as f64;
        let waiting = self.rows.len() - pinned;
        if pinned > 0 {
            self.back.clear();
            self.back.resize(waiting * m, 0);
            let k = self.k_win as isize;
            let mut v = vec![f64::INFINITY; m];
            let c = self.seed_first_row(pinned, &mut v);
            self.v.load(&v);
            self.relax_rows(pinned, 1..waiting, (c - k, c + k))?;
        } else {
            // Nothing emitted yet: the forward pass over the first window, relaxed row by
            // row as the poses arrived (`fill`); catch up on any row not yet relaxed.
            self.fill()?;
        }
        let phis = self.batch.phis();
        let first = &self.rows[pinned];
        if self.v.columns().iter().all(|v| !v.is_finite()) {
            return Err(ResolveError::NoAdmissiblePhi {
                index: first.index,
                t: first.sample.t,
                reason: format!(
                    "branch {}: no admissible phi within ResolverSettings::max_phi_step = {} rad of the emitted phi",
                    self.branch, self.settings.max_phi_step
                ),
            });
        }
        // Best end cell (lowest index on ties) under the terminal term, then backtrack.
        // Terminal term: the ω of the window's last sample, held for the samples still to
        // come (n_ref − index − 1). Without it the window sees only H samples of a basin's
        // travel and not its ω later on: on Case 3 (H = 50) it kept a basin of lower ω
        // from the start (mean ω −16 % against the offline method; −4.6 % with the term
        // in the DP only, +1.1 % with it in the SQP too).
        let last = &self.rows[self.rows.len() - 1];
        let per_sample = self.settings.weights.manipulability / self.omega_ref / self.n_ref as f64;
        let tail = self.terminal_count() * per_sample;
        let end_value = |col: usize| {
            let v = self.v.get(col);
            if v.is_finite() {
                v - tail * last.omega[col]
            } else {
                v
            }
        };
        let mut end = 0;
        for col in 1..m {
            if end_value(col) < end_value(end) {
                end = col;
            }
        }
        let mut cols = vec![0usize; waiting];
        cols[waiting - 1] = end;
        for j in (1..waiting).rev() {
            let d = self.back[j * m + cols[j]] as isize;
            cols[j - 1] = (cols[j] as isize + d).rem_euclid(m as isize) as usize;
        }
        let mut phi = vec![0.0; waiting];
        phi[0] = if pinned > 0 {
            let pe = self.rows[pinned - 1].phi;
            pe + wrap_to_pi(phis[cols[0]] - wrap_to_pi(pe))
        } else {
            phis[cols[0]]
        };
        for j in 1..waiting {
            phi[j] = phi[j - 1] - self.back[j * m + cols[j]] as f64 * dphi;
        }
        let mut intervals: Vec<[f64; 2]> = self.rows[..pinned].iter().map(|r| [r.phi; 2]).collect();
        for j in 0..waiting {
            let (left, right) = self.rows[pinned + j].runs[cols[j]];
            intervals.push(interval_of_run(m, (left as usize, right as usize), phi[j]));
        }
        Ok((phi, intervals))
    }

    /// Before anything is emitted, the window DP starts free at the first sample and its
    /// band is every column, so its forward pass depends only on the rows so far: relax
    /// each row as it arrives (with the ω_ref known then) instead of all H at the first
    /// emission — which bounds the latency of that first solve like the others.
    pub(super) fn fill(&mut self) -> Result<()> {
        let m = self.settings.grid;
        let done = self.filled;
        let rows = self.rows.len();
        if done >= rows {
            return Ok(());
        }
        if done == 0 {
            let per_sample =
                self.settings.weights.manipulability / self.omega_ref / self.n_ref as f64;
            let first = &self.rows[0];
            let mut v = vec![f64::INFINITY; m];
            for col in 0..m {
                if first.cells[col] == Cell::Admissible {
                    v[col] = -per_sample * first.omega[col];
                }
            }
            self.v.load(&v);
            self.back.clear();
        }
        self.back.resize(rows * m, 0);
        self.relax_rows(0, done.max(1)..rows, (0, m as isize - 1))?;
        self.filled = rows;
        Ok(())
    }

    /// V of the first waiting row (`rows[pinned]`), reached from the emitted sample before
    /// it (its exact φ and joints): written into `v` (∞ elsewhere) for the columns within K
    /// of the emitted φ's nearest column, which is returned.
    pub(super) fn seed_first_row(&self, pinned: usize, v: &mut [f64]) -> isize {
        let m = self.settings.grid;
        let k = self.k_win as isize;
        let w = &self.settings.weights;
        let scale = (self.n_ref - 1) as f64;
        let per_sample = w.manipulability / self.omega_ref / self.n_ref as f64;
        let (e, first) = (&self.rows[pinned - 1], &self.rows[pinned]);
        let qe = e.emitted.as_ref().map_or([0.0; 7], |s| s.joints);
        let speed_step = joint_step_limit_dt(
            first.sample.t - e.sample.t,
            self.settings.qp.max_joint_speed,
        );
        let pe = wrap_to_pi(e.phi);
        let c = nearest_column(pe, m) as isize;
        v.fill(f64::INFINITY);
        for d in -k..=k {
            let col = (c + d).rem_euclid(m as isize) as usize;
            if first.cells[col] != Cell::Admissible
                || !within_step(&qe, &first.joints[col], &speed_step)
            {
                continue;
            }
            let step = wrap_to_pi(self.batch.phis()[col] - pe);
            let edge = scale * (step_cost(w, &qe, &first.joints[col]) + w.smoothness * step * step);
            v[col] = edge - per_sample * first.omega[col];
        }
        c
    }

    /// Relax window rows `js` (indices after `pinned`) from `self.v` (the values of the row
    /// before the first of them, reachable within columns `band`; ∞ outside it), writing
    /// back pointers into `self.back` and leaving the last row's values in `self.v`. The
    /// edges come from each row's table (`Row::edges`, computed once when it arrived).
    pub(super) fn relax_rows(
        &mut self,
        pinned: usize,
        js: std::ops::Range<usize>,
        band: (isize, isize),
    ) -> Result<()> {
        let m = self.settings.grid;
        let k = self.k_win as isize;
        let w = &self.settings.weights;
        let scale = (self.n_ref - 1) as f64;
        let per_sample = w.manipulability / self.omega_ref / self.n_ref as f64;
        let (mut lo, mut hi) = band;
        let relax = BandRelax::new(w, self.k_win, scale, [f64::INFINITY; 7], m);
        let mut best_d = vec![0.0; m];
        let full = |(a, b): (isize, isize)| b - a + 1 >= m as isize;
        // No V of the window is −∞ (which the kernel's unchecked pass requires): each is a
        // sum of edges ≥ 0 (weights ≥ 0) less at most one ω reward per row, each at most
        // per_sample·ω_ref (an admissible ω is at most ω_ref), so V is bounded below by
        // −(rows + 1)·per_sample·ω_ref whenever that is finite (with room for rounding).
        let bound = 2.0 * (self.rows.len() as f64 + 2.0) * per_sample.abs() * self.omega_ref;
        let no_neg_inf = bound.is_finite();
        // V of the row being written is ∞ outside its band. Each band is the columns the
        // row before reached (the first to the last of its V that are not +∞) widened by K
        // each way: what the DP can reach, so the same values as relaxing the whole cone
        // (the cone's edges hold the cells only a path at the largest φ step reaches, often
        // none). The buffer written holds the row two back, whose values not +∞ lie in its
        // own reached range: that range is reset where the new band does not cover it.
        // Only the first row finds a buffer of unknown contents.
        self.v_next.clear();
        let mut reached_in_next: Option<(isize, isize)> = None;
        for j in js {
            let cur = &self.rows[pinned + j];
            let (nlo, nhi) = if full((lo - k, hi + k)) {
                (0, m as isize - 1)
            } else {
                (lo - k, hi + k)
            };
            if let Some(stale) = reached_in_next {
                if !covers((nlo, nhi), stale, m) {
                    self.v_next.clear_columns(stale);
                }
            }
            let back = &mut self.back[j * m..(j + 1) * m];
            // The band as at most two column ranges of 0..m.
            let start = nlo.rem_euclid(m as isize) as usize;
            let len = (nhi - nlo + 1) as usize;
            let first_len = len.min(m - start);
            let mut reached = false;
            for (k0, n) in [(start, first_len), (0, len - first_len)] {
                if n == 0 {
                    continue;
                }
                // V = the least V + edge − ω's reward at an admissible cell reached, ∞
                // elsewhere, and its offset (the kernel's fused write-back).
                let bd = &mut best_d[..n];
                let (v, out) = (&self.v, &mut self.v_next);
                reached |= relax.relax_cached(
                    &cur.edges,
                    v,
                    &cur.band_cells,
                    (per_sample, no_neg_inf),
                    k0,
                    out,
                    bd,
                );
                for (b, &d) in back[k0..k0 + n].iter_mut().zip(bd.iter()) {
                    *b = d as i8;
                }
            }
            self.v_next.wrap();
            #[cfg(test)]
            for col in 0..m {
                // What the kernel did not reach, or reached at an excluded cell, is ∞, in the
                // band and outside it (no value left over from an earlier row or window).
                let written = cur.cells[col] == Cell::Admissible
                    && (col as isize - nlo).rem_euclid(m as isize) < len as isize;
                assert!(
                    written || self.v_next.get(col) == f64::INFINITY,
                    "row {j}, column {col}: V = {} left over",
                    self.v_next.get(col)
                );
            }
            // The reached range of this row: from its first to its last V not +∞.
            let v_at = |t: usize| {
                self.v_next
                    .get((nlo + t as isize).rem_euclid(m as isize) as usize)
            };
            let first = (0..len).find(|&t| v_at(t) != f64::INFINITY);
            let last = (0..len).rev().find(|&t| v_at(t) != f64::INFINITY);
            let range = match (first, last) {
                (Some(a), Some(b)) if reached => {
                    let a = nlo + a as isize;
                    let shift = a.div_euclid(m as isize) * m as isize;
                    (a - shift, nlo + b as isize - shift)
                }
                _ => {
                    return Err(ResolveError::NoAdmissiblePhi {
                        index: cur.index,
                        t: cur.sample.t,
                        reason: format!(
                            "branch {}: no admissible phi within ResolverSettings::max_phi_step = {} rad of the emitted path",
                            self.branch, self.settings.max_phi_step
                        ),
                    });
                }
            };
            std::mem::swap(&mut self.v, &mut self.v_next);
            reached_in_next = Some(if full((lo, hi)) {
                (0, m as isize - 1)
            } else {
                (lo, hi)
            });
            (lo, hi) = range;
        }
        Ok(())
    }

    /// The terminal weight of the current window: the samples still to come after its last
    /// one, for which that sample's ω is counted again (in the DP's end cell and in the
    /// SQP's objective alike, so both stages minimise the same window cost).
    pub(super) fn terminal_count(&self) -> f64 {
        let last = self.rows.last().map_or(0, |r| r.index);
        self.n_ref.saturating_sub(last + 1) as f64
    }

    /// The unwrapped φ of the sample emitted last.
    pub(super) fn last_phi(&self) -> f64 {
        self.rows
            .iter()
            .rev()
            .find(|r| r.emitted.is_some())
            .map_or(f64::NAN, |r| r.phi)
    }
}

/// Whether the band `(lo, hi)` (columns lo..=hi mod m, hi − lo < m unless it is every
/// column) covers the range `(a, b)` (likewise, with 0 ≤ a < m).
fn covers((lo, hi): (isize, isize), (a, b): (isize, isize), m: usize) -> bool {
    let m = m as isize;
    hi - lo + 1 >= m || [-m, 0, m].iter().any(|s| lo <= a + s && b + s <= hi)
}

/// The grid column nearest to φ ∈ (−π, π] (columns at −π + (k+1)·2π/M).
fn nearest_column(phi: f64, m: usize) -> usize {
    let u = ((phi + PI) * m as f64 / (2.0 * PI)).round() as isize - 1;
    u.rem_euclid(m as isize) as usize
}
