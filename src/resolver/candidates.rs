//! Stage 1: the candidate grid. For every sample and every φ of a uniform grid over
//! (−π, π], the closed-form IK of one branch, its manipulability, and whether the cell is
//! admissible. Rows are evaluated in parallel (rayon) and collected in order, so the grid
//! does not depend on the thread count.

use super::clearance::{CollisionPairs, GridClearance, OnDemand, RowOutcome};
use super::ResolverSettings;
use crate::arm::Arm;
use crate::collision::Pair;
use crate::error::kinematics::KinematicsError;
use crate::ik::{Branch, IkProblem, IkSolution, PhiBatch};
use crate::resolver::error::{ResolveError, Result};
use crate::singularity::{predict, SingularPhi, SingularSet};
use crate::trajectory::Sample;
use rayon::prelude::*;
use serde::Serialize;
use std::f64::consts::PI;

mod classify;
mod joints;
use joints::joints_into;

use classify::{classify, RowClassifier};

/// Why a cell of the grid was excluded (or not).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cell {
    /// Admissible.
    Admissible,
    /// The triangle A-E-W does not close at this φ.
    Infeasible,
    /// A joint is outside its limit.
    JointLimit,
    /// Within the singular margin of a predicted singular φ.
    NearSingular,
    /// ω below the configured minimum.
    LowManipulability,
    /// Closer than the minimum clearance to an obstacle or to the arm itself (the pair:
    /// [`CandidateGrid::collision`]).
    Collision,
}

impl Cell {
    /// Why a cell is excluded, in words.
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            Cell::Admissible => "admissible",
            Cell::Infeasible => "triangle open",
            Cell::JointLimit => "joint limits",
            Cell::NearSingular => "within the singular margin",
            Cell::LowManipulability => "below the minimum manipulability",
            Cell::Collision => "in collision",
        }
    }
}

/// The grid φ_k = −π + (k + 1)·2π/M, k = 0..M−1 (so φ_{M−1} = π).
#[must_use]
pub fn phi_grid(m: usize) -> Vec<f64> {
    (0..m)
        .map(|k| {
            if k + 1 == m {
                PI
            } else {
                -PI + (k + 1) as f64 * 2.0 * PI / m as f64
            }
        })
        .collect()
}

/// The evaluated grid for one branch: N rows (samples) × M columns (φ). Made only by
/// [`evaluate`], so its sizes always agree; read it through the accessors.
#[derive(Debug, Clone)]
pub struct CandidateGrid {
    pub(crate) branch: Branch,
    pub(crate) phis: Vec<f64>,
    pub(crate) rows: usize,
    /// Row-major N×M; NaN where IK has no solution.
    pub(crate) omega: Vec<f64>,
    /// Joints per cell (row-major N×M) only where a test stored them
    /// ([`Self::store_joints`]); empty otherwise: the joints are recomputed from `batch` on
    /// demand ([`Self::fill_joints`], the same bits), which keeps a cell at 9 bytes.
    pub(crate) joints: Vec<[f64; 7]>,
    /// sin φ and cos φ of the grid, for recomputing the joints.
    pub(crate) batch: PhiBatch,
    pub(crate) cells: Vec<Cell>,
    pub(crate) singular: Vec<SingularSet>,
    pub(crate) problems: Vec<IkProblem>,
    /// Per row, its admissible ω at a glance (kept in step with `cells` by every change).
    pub(crate) row_stats: Vec<RowStats>,
    /// Per cell, a pair below the minimum clearance and its distance (mm; or an upper
    /// bound of it, still below the minimum) where the cell is [`Cell::Collision`] (the
    /// collision check's row sweep); empty when no clearance was checked.
    pub(crate) collisions: CollisionPairs,
    /// Per cell, the weighted soft clearance cost of an admissible cell (the DP's node
    /// cost adds it); empty when the term is off.
    pub(crate) soft: Vec<f64>,
}

/// The admissible ω of one row at a glance: computed while the row is in cache, so that
/// ω_ref and the argmax need no pass over the whole grid (a sequential ~1.4 M-cell scan
/// each, several ms on Case 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RowStats {
    /// The admissible column of largest ω (lowest index on ties), if any.
    best: Option<usize>,
    /// The largest admissible ω, 0 if none (`fold(0.0, f64::max)`).
    pub(crate) max: f64,
}

impl RowStats {
    /// The statistics of one row's cells and ω.
    pub(crate) fn of(cells: &[Cell], omega: &[f64]) -> Self {
        let mut best: Option<(usize, f64)> = None;
        let mut max = 0.0;
        for (k, (c, &w)) in cells.iter().zip(omega).enumerate() {
            if *c == Cell::Admissible {
                if best.is_none_or(|(_, b)| w > b) {
                    best = Some((k, w));
                }
                max = f64::max(max, w);
            }
        }
        RowStats {
            best: best.map(|(k, _)| k),
            max,
        }
    }
}

impl CandidateGrid {
    /// The branch evaluated.
    #[must_use]
    pub fn branch(&self) -> Branch {
        self.branch
    }
    /// Grid φ values (M).
    #[must_use]
    pub fn phis(&self) -> &[f64] {
        &self.phis
    }
    /// Number of samples N.
    #[must_use]
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// ω per cell (row-major N×M, see [`idx`](Self::idx)), mm³; NaN where IK has no
    /// solution.
    #[must_use]
    pub fn omega(&self) -> &[f64] {
        &self.omega
    }
    /// Admissibility per cell (row-major).
    #[must_use]
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }
    /// Predicted singular sets per sample.
    #[must_use]
    pub fn singular(&self) -> &[SingularSet] {
        &self.singular
    }
    /// Prepared IK per sample.
    #[must_use]
    pub fn problems(&self) -> &[IkProblem] {
        &self.problems
    }
    /// Columns M.
    #[must_use]
    pub fn cols(&self) -> usize {
        self.phis.len()
    }
    /// Flat index of (sample i, column k).
    #[must_use]
    pub fn idx(&self, i: usize, k: usize) -> usize {
        i * self.phis.len() + k
    }
    /// A pair below the minimum clearance at a [`Cell::Collision`] cell (i, k), not
    /// necessarily the closest, and its distance (mm) where the row's sweep measured it
    /// there, else an upper bound of it (its distance at a candidate before, plus how far
    /// its links can have moved since), below the minimum either way; `None` for any
    /// other cell.
    #[must_use]
    pub fn collision(&self, i: usize, k: usize) -> Option<(Pair, f64)> {
        if i < self.rows && k < self.phis.len() {
            self.collisions.get(self.idx(i, k))
        } else {
            None
        }
    }
    /// Whether cell (i, k) is admissible (false outside the grid).
    #[must_use]
    pub fn admissible(&self, i: usize, k: usize) -> bool {
        i < self.rows && k < self.phis.len() && self.cells[self.idx(i, k)] == Cell::Admissible
    }
    /// The largest admissible ω of the grid (the normalisation ω_ref); 1 mm³ when there is
    /// none above 0 (so that ω/ω_ref never divides by zero).
    #[must_use]
    pub fn omega_ref(&self) -> f64 {
        // The same maximum as one fold over every admissible ω (max is exact).
        let w = self.row_stats.iter().map(|r| r.max).fold(0.0, f64::max);
        if w > 0.0 && w.is_finite() {
            w
        } else {
            1.0
        }
    }

    /// Exclude the admissible cells with ω below `floor` (mm³) as
    /// [`Cell::LowManipulability`]: the relative floor
    /// ([`ResolverSettingsBuilder::min_manipulability_fraction`](crate::resolver::ResolverSettingsBuilder::min_manipulability_fraction) × ω_ref), applied once ω_ref is
    /// known. The cells are the same as if the absolute floor had been `floor`.
    pub fn exclude_below(&mut self, floor: f64) {
        let m = self.cols();
        self.cells
            .par_chunks_mut(m)
            .zip(self.omega.par_chunks(m))
            .zip(self.row_stats.par_iter_mut())
            .for_each(|((cells, omega), stats)| {
                exclude_below(cells, omega, floor);
                *stats = RowStats::of(cells, omega);
            });
    }

    /// Per sample, the admissible column of largest ω (lowest index on ties), if any.
    #[must_use]
    pub fn argmax(&self) -> Vec<Option<usize>> {
        self.row_stats.iter().map(|r| r.best).collect()
    }
    /// The admissible φ intervals of sample `i`: maximal runs of admissible cells, as
    /// [φ of the first cell, φ of the last cell], in increasing φ. A run through ±π is
    /// reported as two intervals, one ending at π and one starting at the first grid φ.
    #[must_use]
    pub fn admissible_intervals(&self, i: usize) -> Vec<[f64; 2]> {
        let mut out = Vec::new();
        let mut start: Option<usize> = None;
        for k in 0..self.cols() {
            match (self.admissible(i, k), start) {
                (true, None) => start = Some(k),
                (false, Some(s)) => {
                    out.push([self.phis[s], self.phis[k - 1]]);
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            out.push([self.phis[s], self.phis[self.cols() - 1]]);
        }
        out
    }

    /// The number of cells evaluated.
    #[must_use]
    pub fn len(&self) -> usize {
        self.cells.len()
    }
    /// Whether the grid is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }
}

/// Prepare every sample for IK and predict its singular set. Fails on the first sample
/// whose pose is unreachable or on the joint-1 axis, naming it.
pub fn prepare(arm: &Arm, samples: &[Sample]) -> Result<(Vec<IkProblem>, Vec<SingularSet>)> {
    let per: Vec<Result<(IkProblem, SingularSet)>> = samples
        .par_iter()
        .enumerate()
        .map(|(i, s)| {
            let wrap = |e: KinematicsError| ResolveError::Waypoint {
                index: i,
                t: s.t,
                source: Box::new(e.into()),
            };
            let prob = IkProblem::new(arm, &s.pose).map_err(wrap)?;
            let set = predict(arm, &s.pose).map_err(wrap)?;
            Ok((prob, set))
        })
        .collect();
    let mut problems = Vec::with_capacity(samples.len());
    let mut sets = Vec::with_capacity(samples.len());
    for r in per {
        let (p, s) = r?;
        problems.push(p);
        sets.push(s);
    }
    Ok((problems, sets))
}

/// Classify one candidate: IK, limits, singular margin, ω. The scalar reference of
/// [`evaluate`], which gives the same cells, ω and joints bit for bit.
#[inline]
#[must_use]
pub fn evaluate_cell(
    arm: &Arm,
    prob: &IkProblem,
    set: &SingularSet,
    settings: &ResolverSettings,
    phi: f64,
    branch: Branch,
) -> (Cell, f64, [f64; 7]) {
    let solved = prob.solve_with_manipulability(phi, branch).ok();
    classify(arm, set, settings, phi, branch, solved)
}

/// Mark the admissible cells with ω < `floor` as [`Cell::LowManipulability`].
pub(crate) fn exclude_below(cells: &mut [Cell], omega: &[f64], floor: f64) {
    for (c, w) in cells.iter_mut().zip(omega) {
        if *c == Cell::Admissible && *w < floor {
            *c = Cell::LowManipulability;
        }
    }
}

/// Where one evaluated row goes (each slice one entry per grid φ).
pub(crate) struct RowOut<'a> {
    pub(crate) cells: &'a mut [Cell],
    pub(crate) omega: &'a mut [f64],
    /// The joints, where they are kept (the online method's rows; the grid does not).
    pub(crate) joints: Option<&'a mut [[f64; 7]]>,
}

/// Evaluate one row of the grid (one sample, every φ of `batch`) into `out`: the batched
/// IK across φ, bit-identical to [`evaluate_cell`]'s scalar solve, and the row classifier.
pub(crate) fn evaluate_row(
    arm: &Arm,
    problem: &IkProblem,
    set: &SingularSet,
    settings: &ResolverSettings,
    branch: Branch,
    batch: &PhiBatch,
    out: RowOut,
) {
    let row = RowClassifier::new(arm, set, settings, branch);
    let phis = batch.phis();
    let RowOut {
        cells,
        omega,
        mut joints,
    } = out;
    if row.unlimited && joints.is_none() {
        // No limit needs the joints and none are kept: ω alone (the same ω and cells).
        problem.solve_batch_omega(batch, branch, |k, solved| {
            (cells[k], omega[k]) = match solved {
                Some((None, w)) => (row.classify_free(phis[k], w), w),
                Some((Some(sol), w)) => {
                    let (c, w, _) = row.classify(phis[k], Some((sol, w)));
                    (c, w)
                }
                None => (Cell::Infeasible, f64::NAN),
            };
        });
        return;
    }
    problem.solve_batch(batch, branch, |k, solved| {
        let (c, w, q) = row.classify(phis[k], solved);
        cells[k] = c;
        omega[k] = w;
        if let Some(j) = joints.as_deref_mut() {
            j[k] = q;
        }
    });
}

/// The per-sample data a path is evaluated with: IK problems, singular sets, the branch.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PathRows<'a> {
    pub(crate) problems: &'a [IkProblem],
    pub(crate) singular: &'a [SingularSet],
    pub(crate) branch: Branch,
}

impl CandidateGrid {
    /// The grid's samples as [`PathRows`].
    pub(crate) fn path_rows(&self) -> PathRows<'_> {
        PathRows {
            problems: &self.problems,
            singular: &self.singular,
            branch: self.branch,
        }
    }
}

/// Evaluate the grid for `branch` over all samples. `progress` is called once per finished
/// row (from worker threads; it must not influence results).
pub fn evaluate(
    arm: &Arm,
    samples: &[Sample],
    problems: &[IkProblem],
    singular: &[SingularSet],
    settings: &ResolverSettings,
    branch: Branch,
    progress: &(dyn Fn() + Sync),
) -> CandidateGrid {
    let rows = PathRows {
        problems,
        singular,
        branch,
    };
    evaluate_with(arm, samples.len(), rows, settings, progress, None).0
}

/// [`evaluate`] and then [`CandidateGrid::exclude_collisions_of`], as the resolver does it:
/// each row is checked as soon as it is evaluated, on its joints while they are at hand
/// (the same cells and errors; the public entry of the benchmarks). `robot` places the
/// model's candidates in the world; `samples` are the model's.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_excluding_collisions(
    arm: &Arm,
    samples: &[Sample],
    problems: &[IkProblem],
    singular: &[SingularSet],
    settings: &ResolverSettings,
    branch: Branch,
    robot: &crate::robot::Robot,
    clearance: &super::ClearanceSettings,
) -> Result<CandidateGrid> {
    let rows = PathRows {
        problems,
        singular,
        branch,
    };
    let check = GridClearance {
        robot,
        settings: clearance,
        samples,
    };
    let (mut grid, outcomes) =
        evaluate_with(arm, samples.len(), rows, settings, &|| {}, Some(&check));
    grid.finish_exclusion(&check, samples, outcomes)?;
    Ok(grid)
}

/// [`evaluate`], and with a collision check each row's check run as soon as the row is
/// evaluated, on its joints while they are in the worker's buffer (the compact grid does
/// not keep them: checking afterwards recomputes them, about the grid's own IK again). The
/// cells and pairs are those of [`evaluate`] then [`CandidateGrid::exclude_collisions`]
/// (the same joints, bit for bit, and the same row check); the rows' outcomes come back in
/// order for [`CandidateGrid::finish_exclusion`] (empty without a check).
pub(crate) fn evaluate_with(
    arm: &Arm,
    n: usize,
    rows: PathRows,
    settings: &ResolverSettings,
    progress: &(dyn Fn() + Sync),
    check: Option<&GridClearance>,
) -> (CandidateGrid, Vec<RowOutcome>) {
    let PathRows {
        problems,
        singular,
        branch,
    } = rows;
    let phis = phi_grid(settings.grid);
    let m = phis.len();
    // sin φ and cos φ of the grid, once for all samples.
    let batch = PhiBatch::new(&phis);
    // Each row is written in place by one task: no per-row buffers, no sequential merge
    // (which held the 2-thread speed-up to 1.5×), and the result is independent of the
    // thread count.
    // Zero-initialised buffers come from the allocator already zeroed (calloc), so their
    // pages are first touched by the parallel writers; every cell is overwritten below.
    let mut cells = vec![Cell::Infeasible; n * m];
    // The joints are not stored (recomputed on demand: `fill_joints`).
    let mut omega = vec![0.0; n * m];
    // Not yet touched: ask for 2 MB pages, so the writers take few page faults (the 4 kB
    // fault path was a fifth of the run's CPU time).
    crate::hugepages::advise(&mut omega);
    let eval =
        |i: usize, cells: &mut [Cell], omega: &mut [f64], joints: Option<&mut [[f64; 7]]>| {
            let out = RowOut {
                cells,
                omega,
                joints,
            };
            evaluate_row(
                arm,
                &problems[i],
                &singular[i],
                settings,
                branch,
                &batch,
                out,
            );
        };
    let mut collisions = CollisionPairs::default();
    let (row_stats, outcomes) = match check {
        None => {
            let stats = cells
                .par_chunks_mut(m)
                .zip(omega.par_chunks_mut(m))
                .enumerate()
                .map(|(i, (cells, omega))| {
                    eval(i, cells, omega, None);
                    progress();
                    RowStats::of(cells, omega)
                })
                .collect();
            (stats, Vec::new())
        }
        Some(check) => {
            collisions = CollisionPairs::new(check.settings.scene().pairs(), n * m);
            // No joint limit: the ω-only kernel, the check's joints on demand (`OnDemand`).
            let on_demand = arm.is_unlimited() && !check.robot.is_calibrated();
            let both: Vec<(RowStats, RowOutcome)> = cells
                .par_chunks_mut(m)
                .zip(omega.par_chunks_mut(m))
                .zip(collisions.rows_mut(m))
                .enumerate()
                .map_init(
                    || check.worker(&phis),
                    |worker, (i, ((cells, omega), mut pairs))| {
                        let r = if on_demand {
                            eval(i, cells, omega, None);
                            let (p, set) = (&problems[i], &singular[i]);
                            let one = |k: usize| {
                                let phi = phis.get(k).copied().unwrap_or(f64::NAN);
                                evaluate_cell(arm, p, set, settings, phi, branch).2
                            };
                            let all = |out: &mut [[f64; 7]]| joints_into(p, &batch, branch, out);
                            let d = OnDemand {
                                one: &one,
                                all: &all,
                            };
                            worker.row(check, i, cells, &mut pairs, Some(d))
                        } else {
                            eval(i, cells, omega, Some(worker.joints()));
                            worker.row(check, i, cells, &mut pairs, None)
                        };
                        progress();
                        (RowStats::of(cells, omega), r)
                    },
                )
                .collect();
            both.into_iter().unzip()
        }
    };
    let grid = CandidateGrid {
        branch,
        phis,
        rows: n,
        omega,
        joints: Vec::new(),
        batch,
        cells,
        singular: singular.to_vec(),
        problems: problems.to_vec(),
        row_stats,
        collisions,
        soft: Vec::new(),
    };
    (grid, outcomes)
}

/// The first sample with no admissible cell, as an error naming the most common reason.
pub fn check_every_row_admissible(grid: &CandidateGrid, samples: &[Sample]) -> Result<()> {
    for i in 0..grid.rows {
        if (0..grid.cols()).any(|k| grid.admissible(i, k)) {
            continue;
        }
        const CELLS: [Cell; 6] = [
            Cell::Admissible,
            Cell::Infeasible,
            Cell::JointLimit,
            Cell::NearSingular,
            Cell::LowManipulability,
            Cell::Collision,
        ];
        let mut counts = [0usize; 6];
        for k in 0..grid.cols() {
            counts[grid.cells[grid.idx(i, k)] as usize] += 1;
        }
        let parts: Vec<String> = counts
            .iter()
            .enumerate()
            .filter(|(_, &c)| c > 0)
            .map(|(r, c)| format!("{c} {}", CELLS[r].describe()))
            .collect();
        return Err(ResolveError::NoAdmissiblePhi {
            index: i,
            t: samples[i].t,
            reason: format!(
                "branch {}: of {} candidates, {}",
                grid.branch,
                grid.cols(),
                parts.join(", ")
            ),
        });
    }
    Ok(())
}
