//! The joints of a grid row for its collision check: computed with the row, or when the
//! check asks for them.

/// A row's joints computed when the check asks: candidate k's (`one`, the bits of the
/// grid's kernel), and the whole row's into a buffer (`all`, for the rows the elbow sweep
/// does not take). The elbow sweep asks for the first admissible candidate's and, on Case
/// 3's grid with 5 obstacles and self-collision, 2 more of 1.3 million; the grid then runs
/// its ω-only kernel and the joints' five atan2 per cell are left out: the collision grid
/// ×0.68-0.79 (BENCHMARKS.md, "Final quiet measurement", 2026-12-25).
#[derive(Clone, Copy)]
pub(crate) struct OnDemand<'a> {
    pub(crate) one: &'a dyn Fn(usize) -> [f64; 7],
    pub(crate) all: &'a dyn Fn(&mut [[f64; 7]]),
}

/// The joints of a row's candidates for its check: computed with the row, or on demand.
pub(super) enum RowJoints<'a> {
    Stored(&'a [[f64; 7]]),
    OnDemand(OnDemand<'a>, &'a mut [[f64; 7]]),
}

impl RowJoints<'_> {
    /// The candidates of the row.
    pub(super) fn len(&self) -> usize {
        match self {
            RowJoints::Stored(q) => q.len(),
            RowJoints::OnDemand(_, buf) => buf.len(),
        }
    }

    /// Candidate k's joints.
    pub(super) fn get(&self, k: usize) -> [f64; 7] {
        match self {
            RowJoints::Stored(q) => q.get(k).copied().unwrap_or([f64::NAN; 7]),
            RowJoints::OnDemand(d, _) => (d.one)(k),
        }
    }

    /// Every candidate's joints (computed now when on demand).
    pub(super) fn all(&mut self) -> &[[f64; 7]] {
        match self {
            RowJoints::Stored(q) => q,
            RowJoints::OnDemand(d, buf) => {
                (d.all)(buf);
                buf
            }
        }
    }
}
