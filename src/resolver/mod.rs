//! Optimisation-based redundancy resolution: choose φ(t) along a trajectory so the arm
//! tracks every pose exactly (closed-form IK), moves smoothly, keeps manipulability high,
//! keeps θ2 still when asked, and stays clear of the predicted singular φ.
//!
//! Three stages (see each module):
//! 1. [`candidates`]: a grid of φ over (−π, π] per sample, evaluated in parallel — IK,
//!    joint limits, ω, distance to the predicted singular set — giving the heatmap matrix;
//! 2. [`dp`]: dynamic programming over the grid picks the admissible interval sequence and
//!    a start path globally (a local QP alone could be trapped between singular sets);
//!    with θ2 held exactly, a scan over the constant θ2 instead;
//! 3. [`qp`]: a sequential convex QP (Clarabel) refines the path within those intervals.
//!
//! The result is verified (FK error, σ_min, distance to the singular set) before it is
//! returned; a plan that fails verification is an error.
//!
//! [`Method::Velocity`] picks the velocity-level baseline instead ([`velocity`]):
//! resolved-rate control with a null-space ω gradient, no grid, no look-ahead; its tracking
//! error is reported, not enforced. [`Method::Online`] streams the poses through a
//! lookahead window ([`online`]): the position method's stages on H samples at a time,
//! every pose exact. [`Method::CoarseToFine`] plans long, dense paths: the position method
//! on a coarse subset of the samples, φ interpolated to every sample and checked there,
//! refined where a check fails ([`coarse`]). All return a [`Resolution`], whose [`MethodReport`] is the report
//! of the method that ran.

mod branches;
pub mod candidates;
#[cfg(test)]
mod cases;
#[cfg(test)]
mod checks;
mod clearance;
mod clearance_chain;
pub mod coarse;
mod context;
pub mod cost;
pub mod dp;
pub(crate) mod error;
mod field;
pub mod online;
mod polish;
mod position;
pub mod qp;
mod robot;
mod robot_online;
mod settings;
mod true_singular;
pub mod velocity;
mod verify;

pub use branches::{
    joint_travel, BranchOutcome, BranchReport, BranchSelection, BranchStage, ChoiceRule,
    FeasibleBranch,
};
pub use candidates::{CandidateGrid, Cell};
pub use clearance::ClearanceSettings;
pub use coarse::{CoarseReport, CoarseSettings, Refinement};
pub use cost::{CostTerms, Weights};
pub use error::{RateKind, ResolveError};
pub use field::SettingField;
pub use online::{OnlineReport, OnlineSettings};
pub use qp::QpReport;
pub use robot::{model_resolution, resolve, resolve_with, wrist_sample};
pub use robot_online::RobotOnlineResolver;
pub use settings::{
    BranchChoice, HoldTheta2, Method, QpSettings, ResolverSettings, ResolverSettingsBuilder,
};
pub use velocity::{Integrator, VelocityReport, VelocitySettings};

use crate::arm::Arm;
use crate::ik::Branch;
use crate::trajectory::{Sample, TrajectoryError};
use error::Result;
use serde::Serialize;
use std::time::Instant;

/// One resolved sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ResolvedSample {
    /// Time, s.
    pub t: f64,
    /// φ, rad, wrapped to (−π, π].
    pub phi: f64,
    /// θ1..θ7, rad.
    pub joints: [f64; 7],
    /// ω, mm³.
    pub manipulability: f64,
    /// λ = 1/(ω+1).
    pub singular_index: f64,
    /// σ_min(J).
    pub sigma_min: f64,
    /// |p_FK − p_planned|, mm.
    pub pos_err: f64,
    /// Angle of R_FKᵀ R_planned, rad.
    pub rot_err: f64,
    /// Distance in φ to the nearest predicted singular φ of the branch, rad.
    pub singular_distance: f64,
}

/// The checks run on every result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Verification {
    /// Largest position error, mm.
    pub max_pos_err: f64,
    /// Largest rotation error, rad.
    pub max_rot_err: f64,
    /// Smallest σ_min(J) along the path.
    pub min_sigma_min: f64,
    /// Smallest distance to a predicted singular φ, rad.
    pub min_singular_distance: f64,
    /// Largest |Δφ| between samples, rad.
    pub max_dphi: f64,
    /// Largest |Δ²φ|, rad.
    pub max_d2phi: f64,
    /// Range of θ2 along the path (max − min, unwrapped), rad.
    pub theta2_range: f64,
    /// Smallest, mean and largest ω, mm³.
    pub omega_min: f64,
    /// Mean ω.
    pub omega_mean: f64,
    /// Largest ω.
    pub omega_max: f64,
    /// Σ ω along the path divided by Σ of the per-sample admissible grid maximum (can
    /// slightly exceed 1: the final φ is off the grid). NaN (`null` in JSON) for the
    /// velocity method, which evaluates no candidate grid.
    pub omega_fraction_of_max: f64,
}

/// Wall-clock time of each stage, s.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Timings {
    /// Preparing poses and predicting singular sets.
    pub prepare: f64,
    /// Candidate grid(s); for the velocity method, the start search at sample 0.
    pub candidates: f64,
    /// DP / θ2 scan (of every branch evaluated, in parallel over the branches).
    pub global: f64,
    /// SQP (of every branch that reached it, in parallel over the branches).
    pub qp: f64,
    /// Velocity method: the integration along the samples; online method: the whole
    /// stream (row evaluation, window DP, SQP step, checks per sample).
    pub integrate: f64,
    /// Verification (position method: of every refined branch).
    pub verify: f64,
}

/// What the position method did: the candidate grid of the chosen branch (for the
/// heatmap), the DP's start path and intervals, the SQP's report, and every branch
/// evaluated with how one was chosen.
#[derive(Debug, Clone)]
pub struct PositionReport {
    /// The candidate grid of the chosen branch.
    pub grid: CandidateGrid,
    /// The start path of the SQP (unwrapped φ).
    pub start_phi: Vec<f64>,
    /// The admissible intervals the SQP moved in.
    pub intervals: Vec<[f64; 2]>,
    /// The SQP's report.
    pub qp: QpReport,
    /// Every branch evaluated, in order (one for a fixed branch): feasible with its
    /// numbers, or the stage that failed and why.
    pub branches: Vec<BranchReport>,
    /// The branch chosen and why.
    pub selection: BranchSelection,
}

/// The report of the method that ran.
#[derive(Debug, Clone)]
pub enum MethodReport {
    /// [`Method::Position`].
    Position(Box<PositionReport>),
    /// [`Method::Velocity`].
    Velocity(VelocityReport),
    /// [`Method::Online`].
    Online(OnlineReport),
    /// [`Method::CoarseToFine`]: the position method's report on the coarse knots.
    CoarseToFine(Box<CoarseReport>),
}

/// The resolver's result, for either [`Method`].
#[derive(Debug, Clone)]
pub struct Resolution {
    /// The branch used (velocity method: the branch of the start configuration).
    pub branch: Branch,
    /// Per-sample result.
    pub samples: Vec<ResolvedSample>,
    /// Final cost terms (true, not linearised). For the velocity method ω_ref is the
    /// largest ω on its own path (no grid), so only the travel, θ2 and smoothness terms
    /// compare across methods.
    pub costs: CostTerms,
    /// Checks on the result.
    pub verification: Verification,
    /// Stage timings.
    pub timings: Timings,
    /// What the method did.
    pub report: MethodReport,
    /// With a collision check ([`resolve_with`]): every sample's clearance, recomputed
    /// from its joints after the resolution (the least over the checked pairs, with the
    /// pair and witness points); `None` without one.
    pub clearance: Option<Vec<crate::collision::Clearance>>,
}

impl Resolution {
    /// The method that produced it.
    #[must_use]
    pub fn method(&self) -> Method {
        match self.report {
            MethodReport::Position(_) => Method::Position,
            MethodReport::Velocity(_) => Method::Velocity,
            MethodReport::Online(_) => Method::Online,
            MethodReport::CoarseToFine(_) => Method::CoarseToFine,
        }
    }

    /// The position method's report.
    #[must_use]
    pub fn position(&self) -> Option<&PositionReport> {
        match &self.report {
            MethodReport::Position(p) => Some(p),
            _ => None,
        }
    }

    /// The velocity method's report.
    #[must_use]
    pub fn velocity(&self) -> Option<&VelocityReport> {
        match &self.report {
            MethodReport::Velocity(v) => Some(v),
            _ => None,
        }
    }

    /// The online method's report.
    #[must_use]
    pub fn online(&self) -> Option<&OnlineReport> {
        match &self.report {
            MethodReport::Online(o) => Some(o),
            _ => None,
        }
    }

    /// The coarse-to-fine method's report.
    #[must_use]
    pub fn coarse_to_fine(&self) -> Option<&CoarseReport> {
        match &self.report {
            MethodReport::CoarseToFine(c) => Some(c),
            _ => None,
        }
    }

    /// The candidate grid of the chosen branch (position method).
    #[must_use]
    pub fn grid(&self) -> Option<&CandidateGrid> {
        self.position().map(|p| &p.grid)
    }

    /// The SQP's report (position method).
    #[must_use]
    pub fn qp(&self) -> Option<&QpReport> {
        self.position().map(|p| &p.qp)
    }
}

/// Most candidate-grid cells one run may hold (samples × candidates × branches): ~10 bytes
/// a cell (ω, the cell, a DP back-pointer; the joints are recomputed), ~300 MB.
pub const MAX_CELLS: f64 = 3e7;

/// Resolve φ along `samples` (wrist poses in frame 0) on the model `arm` with
/// `settings.method`; [`resolve`] does it for a [`crate::robot::Robot`] (TCP poses in the
/// world, the user's joints). `progress` is called once per
/// evaluated grid row (position) or integrated sample (velocity). The settings are valid
/// by construction; the samples must be ≥ 2 with finite, strictly increasing times.
///
/// ```
/// use redres::resolver::{self, ResolverSettings};
/// use redres::trajectory::{PathKind, Trajectory, Waypoint};
/// use redres::Arm;
/// let arm = Arm::paper();
/// let w = |t, x| Waypoint { t, pose: [x, 10.0, 10.0, 0.6, 0.4, 1.2] };
/// let samples = Trajectory::new(PathKind::Linear, &[w(0.0, 30.0), w(10.0, 32.0)])
///     .unwrap()
///     .sample(21)
///     .unwrap();
/// let settings = ResolverSettings::builder().grid(360).build().unwrap();
/// let res = resolver::resolve_model(&arm, &samples, &settings, &|| {}).unwrap();
/// assert_eq!(res.samples.len(), 21);
/// // Every pose is tracked exactly, clear of the predicted singular φ.
/// assert!(res.verification.max_pos_err < 1e-9);
/// assert!(res.verification.min_singular_distance >= settings.singular_margin);
/// println!("SQP: {:?}", res.qp().unwrap().stop);
/// ```
pub fn resolve_model(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<Resolution> {
    resolve_model_with(arm, samples, settings, None, None, progress)
}

/// [`resolve_model`], the position method's grid without the candidates closer than the
/// minimum clearance of `collision` (when given) and, on a calibrated robot
/// (`true_singular`), without those near the true chain's singular φ as well.
///
/// The resolution runs on a worker of rayon's pool (at once when called from one), so
/// that the parallel loops of its stages fork from a worker. Called from outside the pool
/// (the CLI's main thread, a Python thread), every one of them was a cold injection: the
/// caller slept on a latch while the workers ran it, and woke for the sequential part
/// between two loops. The DP forks twice per block of 16 rows; on Case 3 at 2 threads
/// that was ~130 sleeps and wakes of the main thread per plan (`perf record -e
/// sched:sched_switch`: a third of the plan's context switches, all in
/// `Registry::in_worker_cold`). The result does not depend on the thread that runs it.
pub(crate) fn resolve_model_with(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    collision: Option<clearance::GridClearance>,
    true_singular: Option<true_singular::TrueSingular>,
    progress: &(dyn Fn() + Sync),
) -> Result<Resolution> {
    rayon::scope(|_| {
        resolve_model_in_pool(arm, samples, settings, collision, true_singular, progress)
    })
}

/// [`resolve_model_with`] on the thread it is called on.
fn resolve_model_in_pool(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    collision: Option<clearance::GridClearance>,
    true_singular: Option<true_singular::TrueSingular>,
    progress: &(dyn Fn() + Sync),
) -> Result<Resolution> {
    if samples.len() < 2 {
        return Err(TrajectoryError::TooFewSamples { got: samples.len() }.into());
    }
    for (i, s) in samples.iter().enumerate() {
        if !s.t.is_finite() {
            return Err(crate::error::kinematics::KinematicsError::NonFinite {
                what: "Sample::t",
                index: i,
                value: s.t,
            }
            .into());
        }
        if i > 0 && !(s.t > samples[i - 1].t) {
            return Err(TrajectoryError::NotIncreasing {
                what: "Sample::t",
                index: i,
                value: s.t,
                previous: samples[i - 1].t,
            }
            .into());
        }
    }
    match settings.method {
        Method::Velocity => return velocity::resolve(arm, samples, settings, progress),
        Method::Online => return resolve_online(arm, samples, settings, progress),
        Method::CoarseToFine => {
            return coarse::resolve(arm, samples, settings, collision, progress);
        }
        Method::Position => {}
    }
    let branches = settings.branch.branches(arm).len();
    let cells = samples.len() as f64 * settings.grid as f64 * branches as f64;
    if cells > MAX_CELLS {
        return Err(ResolveError::TooManyCells {
            samples: samples.len(),
            candidates: settings.grid,
            branches,
            cells,
            max: MAX_CELLS,
        });
    }
    let limited =
        settings.qp.max_joint_speed.is_some() || settings.qp.max_joint_acceleration.is_some();
    match position::resolve_position(arm, samples, settings, collision, true_singular, progress) {
        Err(e) if limited => {
            position::limit_diagnosis(arm, samples, settings, collision, true_singular, e)
        }
        r => r,
    }
}

fn resolve_online(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<Resolution> {
    let t = Instant::now();
    let (out, phi, branch, report) = online::run(arm, samples, settings, progress)?;
    let timings = Timings {
        integrate: t.elapsed().as_secs_f64(),
        ..Timings::default()
    };
    let t = Instant::now();
    verify::check_speed(&out, samples, settings)?;
    let joints: Vec<[f64; 7]> = out.iter().map(|s| s.joints).collect();
    let omega: Vec<f64> = out.iter().map(|s| s.manipulability).collect();
    let omega_ref = omega.iter().copied().fold(0.0, f64::max);
    let costs = cost::evaluate(&settings.weights, &phi, &joints, &omega, omega_ref);
    let verification = verify::summarize(&out, &phi, f64::NAN);
    let timings = Timings {
        verify: t.elapsed().as_secs_f64(),
        ..timings
    };
    Ok(Resolution {
        branch,
        samples: out,
        costs,
        verification,
        timings,
        report: MethodReport::Online(report),
        clearance: None,
    })
}
