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
//! let online = OnlineSettings { horizon: 10, auto: None };
//! let mut r = OnlineResolver::new(&Arm::paper(), &settings, online, samples.len()).unwrap();
//! let mut out = Vec::new();
//! for s in &samples {
//!     out.extend(r.push(*s).unwrap()); // nothing for the first 9 poses, then one each
//! }
//! out.extend(r.finish().unwrap());
//! assert_eq!(out.len(), 40);
//! assert!(out.iter().all(|s| s.pos_err < 1e-9));
//! ```

pub mod auto;
mod window_dp;

use super::candidates::{self, evaluate_row, exclude_below, Cell, PathRows, RowOut, RowStats};
use super::context::Context;
use super::dp::{
    circular_runs, joint_step_limit_dt, window, within_step, BandCells, BandEdges, BandRelax,
    BandRow, BandV,
};
use super::qp::{refine_rows, WindowProblem};
use super::verify::resolved_sample;
use super::{HoldTheta2, ResolvedSample, ResolverSettings, SettingField};
use crate::arm::Arm;
use crate::error::kinematics::KinematicsError;
use crate::ik::{Branch, IkProblem, PhiBatch};
use crate::resolver::error::{ResolveError, Result};
use crate::singularity::{predict, SingularSet};
use crate::trajectory::{Sample, TrajectoryError};
use serde::Serialize;

/// Settings of the online method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OnlineSettings {
    /// H: samples of lookahead (≥ 2); the joints of a pose are emitted H − 1 poses later.
    /// Unused with [`Self::auto`].
    pub horizon: usize,
    /// `Some`: the horizon is chosen on the first samples of the path ([`auto`]; config
    /// `[online] horizon = "auto"`). Only where the whole path is given
    /// ([`super::resolve_model`], `redres plan`); a stream ([`OnlineResolver`]) needs a
    /// horizon: choose it with [`auto::choose`] on the stream's first samples.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub auto: Option<auto::AutoHorizon>,
}

impl Default for OnlineSettings {
    /// H = 50, no `auto`.
    fn default() -> Self {
        OnlineSettings {
            horizon: 50,
            auto: None,
        }
    }
}

/// Largest horizon accepted.
pub const MAX_HORIZON: usize = 100_000;

impl OnlineSettings {
    /// Check: 2 ≤ horizon ≤ [`MAX_HORIZON`], and `auto`'s settings
    /// ([`auto::AutoHorizon::validate`]). Errors name the field
    /// (`OnlineSettings::horizon`).
    pub fn validate(&self) -> Result<()> {
        if self.horizon < 2 || self.horizon > MAX_HORIZON {
            return Err(ResolveError::setting(
                SettingField::Horizon,
                self.horizon as f64,
                format!("must be in 2..={MAX_HORIZON} samples"),
            ));
        }
        match &self.auto {
            Some(a) => a.validate(),
            None => Ok(()),
        }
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
    /// The window DP's edges from the sample before into this one (unused in the first
    /// row), computed when the row arrives: a row is part of H windows.
    edges: BandEdges,
    /// Admissibility and ω in the window DP's layout (set once the ω floor is applied).
    band_cells: BandCells,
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
    /// The horizon chosen by [`OnlineSettings::auto`] and what its probe measured (only
    /// then).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub auto: Option<auto::AutoChoice>,
}

/// The streaming resolver (see the module docs).
pub struct OnlineResolver {
    arm: Arm,
    settings: ResolverSettings,
    horizon: usize,
    n_ref: usize,
    branch: Branch,
    batch: PhiBatch,
    /// DP window K (cells).
    k_win: usize,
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
    v: BandV,
    v_next: BandV,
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
    /// pose. Errors: bad horizon or `n_ref` < 2 ([`ResolveError::InvalidSetting`]), θ2 held
    /// exactly or `online.auto` set ([`ResolveError::Unsupported`]).
    pub fn new(
        arm: &Arm,
        settings: &ResolverSettings,
        online: OnlineSettings,
        n_ref: usize,
    ) -> Result<Self> {
        online.validate()?;
        if online.auto.is_some() {
            return Err(ResolveError::Unsupported {
                what: "OnlineSettings::auto (horizon = \"auto\") with a stream",
                reason: "the horizon is chosen on the path's first samples: choose it with resolver::online::auto::choose on the stream's first samples and set OnlineSettings::horizon",
            });
        }
        if n_ref < 2 {
            return Err(ResolveError::setting(
                SettingField::OnlineReferenceSamples,
                n_ref as f64,
                "must be ≥ 2 samples",
            ));
        }
        if settings.hold_theta2 == HoldTheta2::Exact {
            return Err(ResolveError::Unsupported {
                what: "ResolverSettings::hold_theta2 = exact with the online method",
                reason: "the θ2 scan needs the whole path; use hold_theta2 = weighted",
            });
        }
        let m = settings.grid;
        let k_win = window(settings.max_phi_step, m);
        Ok(OnlineResolver {
            arm: arm.clone(),
            settings: settings.clone(),
            horizon: online.horizon,
            n_ref,
            branch: Branch::ALL[0],
            batch: PhiBatch::new(&candidates::phi_grid(m)),
            k_win,
            rows: Vec::new(),
            problems: Vec::new(),
            singular: Vec::new(),
            warm: Vec::new(),
            omega_ref: 0.0,
            received: 0,
            spare: Vec::new(),
            report: OnlineReport::default(),
            v: BandV::new(m, k_win),
            v_next: BandV::new(m, k_win),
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
            return Err(KinematicsError::NonFinite {
                what: "Sample::t",
                index,
                value: sample.t,
            }
            .into());
        }
        if let Some(last) = self.rows.last() {
            if !(sample.t > last.sample.t) {
                return Err(TrajectoryError::NotIncreasing {
                    what: "Sample::t",
                    index,
                    value: sample.t,
                    previous: last.sample.t,
                }
                .into());
            }
        }
        let wrap = |e: KinematicsError| ResolveError::Waypoint {
            index,
            t: sample.t,
            source: Box::new(e.into()),
        };
        let m = self.settings.grid;
        let problem = IkProblem::new(&self.arm, &sample.pose).map_err(wrap)?;
        let set = predict(&self.arm, &sample.pose).map_err(wrap)?;
        if index == 0 {
            self.branch = self.first_branch(sample, &problem, &set);
        }
        let mut row = self.evaluate(sample, index, &problem, &set);
        if let Some(prev) = self.rows.last() {
            let w = &self.settings.weights;
            let scale = (self.n_ref - 1) as f64;
            let speed = self.settings.qp.max_joint_speed;
            let mut relax = BandRelax::new(w, self.k_win, scale, [f64::INFINITY; 7], m);
            relax.set_speed_step(joint_step_limit_dt(sample.t - prev.sample.t, speed));
            let from = (&prev.soa, prev.joints.as_slice());
            relax.edges(from, (&row.soa, row.joints.as_slice()), &mut row.edges);
        }
        self.omega_ref = self.omega_ref.max(RowStats::of(&row.cells, &row.omega).max);
        // The relative ω floor against the largest admissible ω seen so far.
        let floor = self.settings.min_manipulability_fraction * self.omega_ref;
        exclude_below(&mut row.cells, &row.omega, floor);
        if !row.cells.contains(&Cell::Admissible) {
            return Err(ResolveError::NoAdmissiblePhi {
                index,
                t: sample.t,
                reason: format!("branch {}: every candidate is excluded", self.branch),
            });
        }
        let cells = &row.cells;
        circular_runs(m, |c| cells[c] == Cell::Admissible, &mut row.runs);
        row.band_cells
            .load(|c| cells[c] == Cell::Admissible, &row.omega);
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
            edges: BandEdges::new(m, self.k_win),
            band_cells: BandCells::new(m),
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
            joints: Some(&mut row.joints),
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

    /// Solve the window, emit its oldest waiting sample: the window DP, a warm start, one
    /// SQP step (from the DP path if the warm start is inadmissible), the emission.
    fn step(&mut self) -> Result<ResolvedSample> {
        let pinned = self.emitted_rows();
        let (dp_phi, intervals) = self.dp(pinned)?;
        let start = self.warm_start(pinned, &dp_phi, &intervals);
        let mut cold: Vec<f64> = self.rows[..pinned].iter().map(|r| r.phi).collect();
        cold.extend_from_slice(&dp_phi);
        let (phi, accepted, cold_start) = if self.rows.len() < 2 {
            (start, 0, false)
        } else {
            self.refine_window(pinned, &intervals, start, cold)?
        };
        self.report.cold_starts += usize::from(cold_start);
        self.report.solves += 1;
        self.report.accepted += accepted;
        self.emit(pinned, &phi)
    }

    /// The start of the window's SQP: the emitted φ of the pinned rows, then the previous
    /// refined φ while it stays in the DP's intervals, then the DP path moved to join it.
    fn warm_start(&mut self, pinned: usize, dp_phi: &[f64], intervals: &[[f64; 2]]) -> Vec<f64> {
        let waiting = self.rows.len() - pinned;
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
        start
    }

    /// One SQP iteration on the window (≥ 2 rows) from `start`, or from `cold` (the DP
    /// path) when `start` is inadmissible: the refined φ, the accepted steps, and whether
    /// it started cold.
    fn refine_window(
        &self,
        pinned: usize,
        intervals: &[[f64; 2]],
        start: Vec<f64>,
        cold: Vec<f64>,
    ) -> Result<(Vec<f64>, usize, bool)> {
        // Each step's own duration (samples need not be evenly spaced in time).
        let steps: Vec<f64> = self
            .rows
            .windows(2)
            .map(|w| w[1].sample.t - w[0].sample.t)
            .collect();
        let problem = WindowProblem {
            rows: self.path_rows(),
            intervals,
            steps: &steps,
            n_ref: self.n_ref,
            pinned,
            terminal: self.terminal_count(),
        };
        let ctx = Context {
            arm: &self.arm,
            weights: &self.settings.weights,
            settings: &self.settings,
            omega_ref: self.omega_ref,
            collision: None,
        };
        let iterations = (1, self.settings.qp.trust_region);
        match refine_rows(&ctx, &problem, start, iterations) {
            Ok((phi, r)) => Ok((phi, r.accepted, false)),
            Err(ResolveError::InadmissibleStart { .. }) => {
                let (phi, r) = refine_rows(&ctx, &problem, cold, iterations)?;
                Ok((phi, r.accepted, true))
            }
            Err(e) => Err(e),
        }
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
                    return Err(ResolveError::Verification {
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
    let (online, choice) = match &settings.online.auto {
        Some(a) => {
            let c = auto::choose(arm, samples, settings, a)?;
            let online = OnlineSettings {
                horizon: c.chosen.horizon,
                auto: None,
            };
            (online, Some(c))
        }
        None => (settings.online, None),
    };
    let mut r = OnlineResolver::new(arm, settings, online, samples.len())?;
    r.report.auto = choice;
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

#[cfg(test)]
mod tests;
