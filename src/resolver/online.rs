//! The online (streaming) method: poses arrive one at a time and the joints of each are
//! emitted after a fixed lookahead.
//!
//! [`OnlineResolver`] keeps a window of the last H samples not yet emitted (the
//! *horizon*, [`OnlineSettings::horizon`]) and, ahead of them, the last two samples it
//! emitted. Each new pose adds one row to the candidate grid (only the new row is
//! evaluated, with the batched IK); once H samples wait, every push
//!
//! 1. runs the DP of the offline method over the waiting rows, starting from the sample
//!    emitted last (its φ fixed, so only the cone of cells reachable from it within
//!    `max_phi_step` per sample is relaxed: the same optimum as the full rows at a fraction
//!    of the work), which gives each waiting sample its admissible interval;
//! 2. takes one SQP step (the offline QP, [`super::qp`]) on the window, warm-started from
//!    the previous window's refined φ where it lies in the DP's intervals, with the two
//!    emitted samples pinned (δ = 0), so the second differences across the seam count;
//! 3. emits the oldest waiting sample: closed-form IK at its φ, checked like the offline
//!    result (FK error ≤ 1e-9 mm / rad, singular margin, σ_min), so there is no drift.
//!
//! Each sample is refined by H SQP steps (one per window it is part of) before it leaves.
//! The cost is the offline cost of the whole trajectory restricted to the window: its
//! factors are those of an `n_ref`-sample path (see [`super::cost`]), and ω_ref is the
//! largest admissible ω seen so far. The window cost also carries a terminal term, the ω
//! of the window's last sample held for the samples still to come, in the DP's end cell
//! and in the SQP's objective alike, so that a basin of higher ω beyond the horizon is not
//! traded for less travel within it. The term sees no travel beyond the horizon: on Case 3
//! the online path holds more ω than the offline one (+1 %) for more joint travel (+19 %),
//! because it cannot see, 50 samples ahead, that φ must climb later (BENCHMARKS.md).
//! [`OnlineResolver::finish`] flushes the last H samples with shrinking windows.
//!
//! ```
//! use redres::resolver::online::{OnlineResolver, OnlineSettings};
//! use redres::resolver::ResolverSettings;
//! use redres::trajectory::{PathKind, Trajectory, Waypoint};
//! use redres::Arm;
//! let w = |t, x| Waypoint { t, pose: [x, 10.0, 10.0, 0.6, 0.4, 1.2] };
//! let samples = Trajectory::new(PathKind::Linear, &[w(0.0, 30.0), w(10.0, 32.0)])
//!     .unwrap()
//!     .sample(40)
//!     .unwrap();
//! let settings = ResolverSettings::builder().grid(360).build().unwrap();
//! let online = OnlineSettings { horizon: 10 };
//! let mut r = OnlineResolver::new(&Arm::paper(), &settings, online, samples.len()).unwrap();
//! let mut out = Vec::new();
//! for s in &samples {
//!     out.extend(r.push(*s).unwrap()); // nothing for the first 9 poses, then one each
//! }
//! out.extend(r.finish().unwrap());
//! assert_eq!(out.len(), 40);
//! assert!(out.iter().all(|s| s.pos_err < 1e-9));
//! ```

use super::candidates::{self, evaluate_row, exclude_below, Cell, PathRows, RowOut, RowStats};
use super::cost::step_cost;
use super::dp::{
    circular_runs, interval_of_run, joint_step_limit_dt, window, within_step, BandRelax, BandRow,
};
use super::qp::{refine_rows, WindowProblem};
use super::verify::resolved_sample;
use super::{HoldTheta2, ResolvedSample, ResolverSettings};
use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::ik::{Branch, IkProblem, PhiBatch};
use crate::joints::wrap_to_pi;
use crate::singularity::{predict, SingularSet};
use crate::trajectory::Sample;
use serde::Serialize;
use std::f64::consts::PI;

/// Settings of the online method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct OnlineSettings {
    /// H: samples of lookahead (≥ 2); the joints of a pose are emitted H − 1 poses later.
    pub horizon: usize,
}

impl Default for OnlineSettings {
    /// H = 50.
    fn default() -> Self {
        OnlineSettings { horizon: 50 }
    }
}

/// Largest horizon accepted.
pub const MAX_HORIZON: usize = 100_000;

impl OnlineSettings {
    /// Check: 2 ≤ horizon ≤ [`MAX_HORIZON`]. Errors name the field
    /// (`OnlineSettings::horizon`).
    pub fn validate(&self) -> Result<()> {
        if self.horizon < 2 || self.horizon > MAX_HORIZON {
            return Err(Error::setting(
                "OnlineSettings::horizon",
                self.horizon as f64,
                format!("must be in 2..={MAX_HORIZON} samples"),
            ));
        }
        Ok(())
    }
}

/// One sample in the window: its pose and its row of the candidate grid; `phi` is the
/// emitted φ (unwrapped, continuous with the emitted path) once it has been emitted.
struct Row {
    sample: Sample,
    index: usize,
    cells: Vec<Cell>,
    omega: Vec<f64>,
    joints: Vec<[f64; 7]>,
    /// The joints in the window DP's layout.
    soa: BandRow,
    /// The admissible run around each column ([`circular_runs`]): the sample's interval
    /// wherever the window's DP path passes.
    runs: Vec<(u32, u32)>,
    emitted: Option<ResolvedSample>,
    phi: f64,
}

/// What the online method did.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct OnlineReport {
    /// Window solves (one per emitted sample).
    pub solves: usize,
    /// SQP steps accepted (the others were rejected: the cost did not fall).
    pub accepted: usize,
    /// Solves whose warm start was inadmissible and restarted from the DP path.
    pub cold_starts: usize,
    /// Samples at which the DP's path left the previous window's intervals.
    pub dp_switches: usize,
}

/// The streaming resolver (see the module docs).
pub struct OnlineResolver {
    arm: Arm,
    settings: ResolverSettings,
    horizon: usize,
    n_ref: usize,
    branch: Branch,
    batch: PhiBatch,
    /// DP window K (cells) and w_φ·(d·δφ)² for d = −K..=K.
    k_win: usize,
    smooth: Vec<f64>,
    /// The (≤ 2) emitted samples still in the window, then the waiting ones.
    rows: Vec<Row>,
    problems: Vec<IkProblem>,
    singular: Vec<SingularSet>,
    /// Refined φ of the waiting rows from the last solve (one fewer than waiting).
    warm: Vec<f64>,
    omega_ref: f64,
    received: usize,
    spare: Vec<Row>,
    report: OnlineReport,
    /// DP scratch: V of the previous and current row, back pointers.
    v: Vec<f64>,
    v_next: Vec<f64>,
    back: Vec<i8>,
    /// Rows of the first window whose forward pass is done (see `fill`).
    filled: usize,
}

impl OnlineResolver {
    /// A resolver for `arm` with the offline `settings` (grid, margins, weights, DP
    /// window, QP) and lookahead `online.horizon`; the cost is normalised as for an
    /// `n_ref`-sample trajectory (the offline run's N; for a stream of unknown length, its
    /// expected length: it sets the balance of the terms like the offline N).
    /// `settings.branch = Auto` takes the branch with the largest admissible ω at the first
    /// pose. Errors: bad horizon or `n_ref` < 2 ([`Error::InvalidSetting`]), θ2 held
    /// exactly ([`Error::Unsupported`]).
    pub fn new(
        arm: &Arm,
        settings: &ResolverSettings,
        online: OnlineSettings,
        n_ref: usize,
    ) -> Result<Self> {
        online.validate()?;
        if n_ref < 2 {
            return Err(Error::setting(
                "OnlineResolver::n_ref",
                n_ref as f64,
                "must be ≥ 2 samples",
            ));
        }
        if settings.hold_theta2 == HoldTheta2::Exact {
            return Err(Error::Unsupported {
                what: "ResolverSettings::hold_theta2 = exact with the online method",
                reason: "the θ2 scan needs the whole path; use hold_theta2 = weighted",
            });
        }
        let m = settings.grid;
        let k_win = window(settings.max_phi_step, m);
        let dphi = 2.0 * PI / m as f64;
        let k = k_win as isize;
        let smooth = (-k..=k)
            .map(|d| {
                let step = d as f64 * dphi;
                settings.weights.smoothness * step * step
            })
            .collect();
        Ok(OnlineResolver {
            arm: arm.clone(),
            settings: settings.clone(),
            horizon: online.horizon,
            n_ref,
            branch: Branch::ALL[0],
            batch: PhiBatch::new(&candidates::phi_grid(m)),
            k_win,
            smooth,
            rows: Vec::new(),
            problems: Vec::new(),
            singular: Vec::new(),
            warm: Vec::new(),
            omega_ref: 0.0,
            received: 0,
            spare: Vec::new(),
            report: OnlineReport::default(),
            v: vec![f64::INFINITY; m],
            v_next: vec![f64::INFINITY; m],
            back: Vec::new(),
            filled: 0,
        })
    }

    /// What the resolver did so far.
    #[must_use]
    pub fn report(&self) -> OnlineReport {
        self.report
    }

    /// The branch resolved on (fixed at the first pose).
    #[must_use]
    pub fn branch(&self) -> Branch {
        self.branch
    }

    fn emitted_rows(&self) -> usize {
        self.rows.iter().take_while(|r| r.emitted.is_some()).count()
    }

    /// Add the next pose. Returns the joints of the oldest waiting sample once H samples
    /// wait (`None` before). Errors: a time not after the previous one, an unreachable
    /// pose, a sample with no admissible φ within reach, or an emitted sample failing its
    /// checks; the resolver should not be used after an error.
    pub fn push(&mut self, sample: Sample) -> Result<Option<ResolvedSample>> {
        let index = self.received;
        if !sample.t.is_finite() {
            return Err(Error::NonFinite {
                what: "Sample::t",
                index,
                value: sample.t,
            });
        }
        if let Some(last) = self.rows.last() {
            if !(sample.t > last.sample.t) {
                return Err(Error::NotIncreasing {
                    what: "Sample::t",
                    index,
                    value: sample.t,
                    previous: last.sample.t,
                });
            }
        }
        let wrap = |e: Error| Error::Waypoint {
            index,
            t: sample.t,
            source: Box::new(e),
        };
        let problem = IkProblem::new(&self.arm, &sample.pose).map_err(wrap)?;
        let set = predict(&self.arm, &sample.pose).map_err(wrap)?;
        if index == 0 {
            self.branch = self.first_branch(sample, &problem, &set);
        }
        let mut row = self.evaluate(sample, index, &problem, &set);
        self.omega_ref = self.omega_ref.max(RowStats::of(&row.cells, &row.omega).max);
        // The relative ω floor against the largest admissible ω seen so far.
        let floor = self.settings.min_manipulability_fraction * self.omega_ref;
        exclude_below(&mut row.cells, &row.omega, floor);
        if !row.cells.contains(&Cell::Admissible) {
            return Err(Error::NoAdmissiblePhi {
                index,
                t: sample.t,
                reason: format!("branch {}: every candidate is excluded", self.branch),
            });
        }
        let m = self.settings.grid;
        let cells = &row.cells;
        circular_runs(m, |c| cells[c] == Cell::Admissible, &mut row.runs);
        self.rows.push(row);
        self.problems.push(problem);
        self.singular.push(set);
        self.received += 1;
        if self.emitted_rows() == 0 {
            self.fill()?;
        }
        if self.rows.len() - self.emitted_rows() < self.horizon {
            return Ok(None);
        }
        self.step().map(Some)
    }

    /// No more poses: emit every waiting sample (windows shrinking to one sample).
    pub fn finish(&mut self) -> Result<Vec<ResolvedSample>> {
        let mut out = Vec::new();
        while self.rows.len() > self.emitted_rows() {
            out.push(self.step()?);
        }
        Ok(out)
    }

    /// The branch for `BranchChoice::Auto`: the largest admissible ω at the first pose.
    fn first_branch(&mut self, sample: Sample, problem: &IkProblem, set: &SingularSet) -> Branch {
        let choices = self.settings.branch.branches(&self.arm);
        let mut best = (f64::NEG_INFINITY, choices[0]);
        for b in choices.iter().copied() {
            self.branch = b;
            let r = self.evaluate(sample, 0, problem, set);
            let w = RowStats::of(&r.cells, &r.omega).max;
            self.spare.push(r);
            if w > best.0 {
                best = (w, b);
            }
        }
        best.1
    }

    /// The candidate row of one sample (buffers recycled).
    fn evaluate(&mut self, sample: Sample, index: usize, p: &IkProblem, s: &SingularSet) -> Row {
        let m = self.settings.grid;
        let mut row = self.spare.pop().unwrap_or_else(|| Row {
            sample,
            index,
            cells: vec![Cell::Infeasible; m],
            omega: vec![0.0; m],
            joints: vec![[0.0; 7]; m],
            soa: BandRow::new(m, self.k_win),
            runs: Vec::new(),
            emitted: None,
            phi: 0.0,
        });
        row.sample = sample;
        row.index = index;
        row.emitted = None;
        let out = RowOut {
            cells: &mut row.cells,
            omega: &mut row.omega,
            joints: &mut row.joints,
        };
        evaluate_row(
            &self.arm,
            p,
            s,
            &self.settings,
            self.branch,
            &self.batch,
            out,
        );
        row.soa.load(&row.joints);
        row
    }

    /// Solve the window, emit its oldest waiting sample.
    fn step(&mut self) -> Result<ResolvedSample> {
        let pinned = self.emitted_rows();
        let (dp_phi, intervals) = self.dp(pinned)?;
        let waiting = self.rows.len() - pinned;
        // Warm start: the previous refined φ while it stays in the DP's intervals, then the
        // DP path moved to join it.
        let mut start: Vec<f64> = self.rows[..pinned].iter().map(|r| r.phi).collect();
        let mut warm_ok = true;
        for j in 0..waiting {
            let [lo, hi] = intervals[pinned + j];
            let w = self.warm.get(j).copied();
            let p = match w {
                Some(w) if warm_ok && w >= lo && w <= hi => w,
                Some(_) if warm_ok => {
                    warm_ok = false;
                    self.report.dp_switches += 1;
                    dp_phi[j]
                }
                None if warm_ok && j > 0 => {
                    // The new sample: continue the warm path by the DP's step.
                    let prev = start[pinned + j - 1];
                    (prev + dp_phi[j] - dp_phi[j - 1]).clamp(lo, hi)
                }
                _ => dp_phi[j],
            };
            start.push(p);
        }
        let mut cold: Vec<f64> = self.rows[..pinned].iter().map(|r| r.phi).collect();
        cold.extend_from_slice(&dp_phi);
        let mut cold_start = false;
        let (phi, accepted) = if self.rows.len() < 2 {
            (start, 0)
        } else {
            // Each step's own duration (samples need not be evenly spaced in time).
            let steps: Vec<f64> = self
                .rows
                .windows(2)
                .map(|w| w[1].sample.t - w[0].sample.t)
                .collect();
            let problem = WindowProblem {
                rows: self.path_rows(),
                intervals: &intervals,
                steps: &steps,
                n_ref: self.n_ref,
                pinned,
                terminal: self.terminal_count(),
            };
            let qs = &self.settings.qp;
            let run = |phi: Vec<f64>| {
                refine_rows(
                    &self.arm,
                    &problem,
                    phi,
                    &self.settings.weights,
                    &self.settings,
                    self.omega_ref,
                    (1, qs.trust_region),
                )
            };
            match run(start) {
                Ok((phi, r)) => (phi, r.accepted),
                Err(Error::InadmissibleStart { .. }) => {
                    let (phi, r) = run(cold)?;
                    cold_start = true;
                    (phi, r.accepted)
                }
                Err(e) => return Err(e),
            }
        };
        self.report.cold_starts += usize::from(cold_start);
        self.report.solves += 1;
        self.report.accepted += accepted;
        self.emit(pinned, &phi)
    }

    fn path_rows(&self) -> PathRows<'_> {
        PathRows {
            problems: &self.problems,
            singular: &self.singular,
            branch: self.branch,
        }
    }

    /// Emit row `pinned` at `phi[pinned]`; keep the refined φ of the rest as warm start.
    fn emit(&mut self, pinned: usize, phi: &[f64]) -> Result<ResolvedSample> {
        let p = phi[pinned];
        let row = &self.rows[pinned];
        let rows = PathRows {
            problems: &self.problems[pinned..=pinned],
            singular: &self.singular[pinned..=pinned],
            branch: self.branch,
        };
        let out = resolved_sample(
            &self.arm,
            rows,
            0,
            row.index,
            &row.sample,
            &self.settings,
            p,
        )?;
        if pinned > 0 {
            let before = &self.rows[pinned - 1];
            let prev = before.emitted.as_ref().map(|s| s.joints);
            let limit = joint_step_limit_dt(
                row.sample.t - before.sample.t,
                self.settings.qp.max_joint_speed,
            );
            if let Some(q) = prev {
                let loose = limit.map(|l| l * (1.0 + 1e-6));
                if !within_step(&q, &out.joints, &loose) {
                    let j = (0..7)
                        .find(|&j| crate::wrap_to_pi(out.joints[j] - q[j]).abs() > loose[j])
                        .unwrap_or(0);
                    return Err(Error::Verification {
                        index: row.index,
                        t: row.sample.t,
                        reason: format!(
                            "joint {} exceeds its speed limit QpSettings::max_joint_speed[{j}] ({:.3e} rad per step)",
                            j + 1,
                            limit[j]
                        ),
                    });
                }
            }
        }
        let row = &mut self.rows[pinned];
        row.phi = p;
        row.emitted = Some(out);
        self.warm = phi[pinned + 1..].to_vec();
        if pinned + 1 > 2 {
            let old = self.rows.remove(0);
            self.problems.remove(0);
            self.singular.remove(0);
            self.spare.push(old);
        }
        Ok(out)
    }

    /// The DP over the waiting rows from the last emitted sample (or from any admissible
    /// cell of the first row before anything was emitted): the DP path (unwrapped, in the
    /// frame of the emitted φ) and the admissible interval of every window sample (pinned
    /// samples: their own φ).
    fn dp(&mut self, pinned: usize) -> Result<(Vec<f64>, Vec<[f64; 2]>)> {
        let m = self.settings.grid;
        let dphi = 2.0 * PI / m as f64;
        let waiting = self.rows.len() - pinned;
        if pinned > 0 {
            self.back.clear();
            self.back.resize(waiting * m, 0);
            let k = self.k_win as isize;
            let mut v = std::mem::take(&mut self.v);
            let c = self.seed_first_row(pinned, &mut v);
            self.v = v;
            self.relax_rows(pinned, 1..waiting, (c - k, c + k))?;
        } else {
            // Nothing emitted yet: the forward pass over the first window, relaxed row by
            // row as the poses arrived (`fill`); catch up on any row not yet relaxed.
            self.fill()?;
        }
        let phis = self.batch.phis();
        let first = &self.rows[pinned];
        if self.v.iter().all(|v| !v.is_finite()) {
            return Err(Error::NoAdmissiblePhi {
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
            let v = self.v[col];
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
}

impl OnlineResolver {
    /// Before anything is emitted, the window DP starts free at the first sample and its
    /// band is every column, so its forward pass depends only on the rows so far: relax
    /// each row as it arrives (with the ω_ref known then) instead of all H at the first
    /// emission — which bounds the latency of that first solve like the others.
    fn fill(&mut self) -> Result<()> {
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
            self.v.fill(f64::INFINITY);
            for col in 0..m {
                if first.cells[col] == Cell::Admissible {
                    self.v[col] = -per_sample * first.omega[col];
                }
            }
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
    fn seed_first_row(&self, pinned: usize, v: &mut [f64]) -> isize {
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
    /// back pointers into `self.back` and leaving the last row's values in `self.v`.
    fn relax_rows(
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
        let speed = self.settings.qp.max_joint_speed;
        let (mut lo, mut hi) = band;
        let mut relax = BandRelax::new(w, self.k_win, scale, [f64::INFINITY; 7], m);
        let mut best = vec![0.0; m];
        let mut best_d = vec![0.0; m];
        // V of the row being written is ∞ outside its band. The bands grow (each is the one
        // before widened by K each way), so it is enough to reset the band itself before
        // writing: what the buffer held, two rows back, lies inside it. Only the first row
        // finds a buffer of unknown contents.
        self.v_next.fill(f64::INFINITY);
        for j in js {
            let (before, after) = self.rows.split_at_mut(pinned + j);
            let (prev, cur) = (&mut before[pinned + j - 1], &after[0]);
            // Each step's own duration (samples need not be evenly spaced in time).
            let speed_step = joint_step_limit_dt(cur.sample.t - prev.sample.t, speed);
            relax.set_speed_step(speed_step);
            let (nlo, nhi) = if hi - lo + 1 + 2 * k >= m as isize {
                (0, m as isize - 1)
            } else {
                (lo - k, hi + k)
            };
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
                self.v_next[k0..k0 + n].fill(f64::INFINITY);
                let (b, bd) = (&mut best[..n], &mut best_d[..n]);
                if relax.relax(&mut prev.soa, &self.v, &cur.soa, k0, b, bd) {
                    // A joint difference beyond the vectorised wrap's range: scalar cells.
                    for (c, col) in (k0..k0 + n).enumerate() {
                        let (bc, dc) = scalar_cell(
                            &self.v,
                            prev,
                            cur,
                            col,
                            k,
                            &self.smooth,
                            w,
                            scale,
                            speed_step,
                            m,
                        );
                        b[c] = bc;
                        bd[c] = dc;
                    }
                }
                for (c, col) in (k0..k0 + n).enumerate() {
                    if cur.cells[col] == Cell::Admissible && b[c].is_finite() {
                        let v = b[c] - per_sample * cur.omega[col];
                        self.v_next[col] = v;
                        back[col] = bd[c] as i8;
                        reached |= v.is_finite();
                    }
                }
            }
            #[cfg(test)]
            for col in 0..m {
                // What the kernel did not reach, or reached at an excluded cell, is ∞, in the
                // band and outside it (no value left over from an earlier row or window).
                let written = cur.cells[col] == Cell::Admissible
                    && (col as isize - nlo).rem_euclid(m as isize) < len as isize;
                assert!(
                    written || self.v_next[col] == f64::INFINITY,
                    "row {j}, column {col}: V = {} left over",
                    self.v_next[col]
                );
            }
            if !reached {
                return Err(Error::NoAdmissiblePhi {
                    index: cur.index,
                    t: cur.sample.t,
                    reason: format!(
                        "branch {}: no admissible phi within ResolverSettings::max_phi_step = {} rad of the emitted path",
                        self.branch, self.settings.max_phi_step
                    ),
                });
            }
            std::mem::swap(&mut self.v, &mut self.v_next);
            (lo, hi) = (nlo, nhi);
        }
        Ok(())
    }
}

/// One cell of the window DP with the scalar `step_cost`: the least V + edge over the
/// window and its offset.
#[allow(clippy::too_many_arguments)]
fn scalar_cell(
    v: &[f64],
    prev: &Row,
    cur: &Row,
    col: usize,
    k: isize,
    smooth: &[f64],
    w: &crate::resolver::Weights,
    scale: f64,
    speed_step: [f64; 7],
    m: usize,
) -> (f64, f64) {
    let qk = &cur.joints[col];
    let mut best = f64::INFINITY;
    let mut best_d = 0.0;
    for (off, &sm) in smooth.iter().enumerate() {
        let d = off as isize - k;
        let kp = (col as isize + d).rem_euclid(m as isize) as usize;
        let vp = v[kp];
        if !vp.is_finite() || !within_step(&prev.joints[kp], qk, &speed_step) {
            continue;
        }
        let e = scale * (step_cost(w, &prev.joints[kp], qk) + sm);
        if vp + e < best {
            best = vp + e;
            best_d = d as f64;
        }
    }
    (best, best_d)
}

/// The grid column nearest to φ ∈ (−π, π] (columns at −π + (k+1)·2π/M).
fn nearest_column(phi: f64, m: usize) -> usize {
    let u = ((phi + PI) * m as f64 / (2.0 * PI)).round() as isize - 1;
    u.rem_euclid(m as isize) as usize
}

/// Run the online method over a whole trajectory (`n_ref` = its length), as
/// [`super::resolve`] does for `Method::Online`. Returns the emitted samples, the branch
/// and the unwrapped φ.
pub(crate) fn run(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<(Vec<ResolvedSample>, Vec<f64>, Branch, OnlineReport)> {
    let mut r = OnlineResolver::new(arm, settings, settings.online, samples.len())?;
    let mut out = Vec::with_capacity(samples.len());
    let mut phi = Vec::with_capacity(samples.len());
    for s in samples {
        if let Some(e) = r.push(*s)? {
            out.push(e);
            phi.push(r.last_phi());
        }
        progress();
    }
    while r.rows.len() > r.emitted_rows() {
        out.push(r.step()?);
        phi.push(r.last_phi());
    }
    Ok((out, phi, r.branch, r.report))
}

impl OnlineResolver {
    /// The terminal weight of the current window: the samples still to come after its last
    /// one, for which that sample's ω is counted again (in the DP's end cell and in the
    /// SQP's objective alike, so both stages minimise the same window cost).
    fn terminal_count(&self) -> f64 {
        let last = self.rows.last().map_or(0, |r| r.index);
        self.n_ref.saturating_sub(last + 1) as f64
    }

    /// The unwrapped φ of the sample emitted last.
    fn last_phi(&self) -> f64 {
        self.rows
            .iter()
            .rev()
            .find(|r| r.emitted.is_some())
            .map_or(f64::NAN, |r| r.phi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{PathKind, Trajectory, Waypoint};

    impl OnlineResolver {
        /// V of the window's last row by a plain DP: every column of every row, the scalar
        /// cell, from the emitted sample (its row-0 values from `dp`'s own seeding).
        fn reference_last_v(&self, pinned: usize) -> Vec<f64> {
            let m = self.settings.grid;
            let k = self.k_win as isize;
            let w = &self.settings.weights;
            let scale = (self.n_ref - 1) as f64;
            let per_sample = w.manipulability / self.omega_ref / self.n_ref as f64;
            let speed = self.settings.qp.max_joint_speed;
            let mut v = vec![f64::INFINITY; m];
            self.seed_first_row(pinned, &mut v);
            for j in pinned + 1..self.rows.len() {
                let (prev, cur) = (&self.rows[j - 1], &self.rows[j]);
                let limit = joint_step_limit_dt(cur.sample.t - prev.sample.t, speed);
                let mut next = vec![f64::INFINITY; m];
                for col in 0..m {
                    if cur.cells[col] != Cell::Admissible {
                        continue;
                    }
                    let (b, _) =
                        scalar_cell(&v, prev, cur, col, k, &self.smooth, w, scale, limit, m);
                    if b.is_finite() {
                        next[col] = b - per_sample * cur.omega[col];
                    }
                }
                v = next;
            }
            v
        }
    }

    /// The window DP relaxes only the cone reachable from the emitted sample, resets only
    /// each row's band, and runs the vectorised kernel; a DP over every column with the
    /// scalar cells must give the same V in the window's last row, to the bit, at every
    /// push (with and without speed limits, a θ2 weight, and H larger than the cone needs
    /// to wrap the circle).
    #[test]
    fn window_dp_is_the_full_width_scalar_dp_to_the_bit() {
        let w = |t, x, r| Waypoint {
            t,
            pose: [x, 10.0, 10.0, 0.6, 0.4, r],
        };
        let samples = Trajectory::new(
            PathKind::CubicSpline,
            &[w(0.0, 30.0, 1.2), w(5.0, 26.0, 0.2), w(10.0, 32.0, 1.0)],
        )
        .unwrap()
        .sample(90)
        .unwrap();
        let base = ResolverSettings::builder().grid(180).build().unwrap();
        let cases = [
            (base.clone(), 12),
            (
                base.modified(|b| b.qp.max_joint_speed = Some([0.3; 7]))
                    .unwrap(),
                12,
            ),
            (
                base.modified(|b| {
                    b.weights.theta2_hold = 0.5;
                    b.max_phi_step = 0.2;
                })
                .unwrap(),
                30,
            ),
            // The band wraps through ±π after a few rows, and the speed limit leaves cells
            // of it unreached: the reset of the wrapped part is what keeps them at ∞.
            (
                base.modified(|b| {
                    b.max_phi_step = 0.2;
                    b.qp.max_joint_speed = Some([0.5; 7]);
                })
                .unwrap(),
                30,
            ),
        ];
        for (settings, horizon) in cases {
            let online = OnlineSettings { horizon };
            let mut r =
                OnlineResolver::new(&Arm::paper(), &settings, online, samples.len()).unwrap();
            let mut checked = 0;
            for s in &samples {
                r.push(*s).unwrap();
                let pinned = r.emitted_rows();
                if pinned == 0 || r.rows.len() == pinned {
                    continue;
                }
                r.dp(pinned).unwrap();
                let want = r.reference_last_v(pinned);
                for (col, (a, b)) in r.v.iter().zip(&want).enumerate() {
                    assert_eq!(a.to_bits(), b.to_bits(), "column {col}: {a} vs {b}");
                }
                checked += 1;
            }
            assert!(checked > 50, "{checked} windows checked");
        }
    }
}
