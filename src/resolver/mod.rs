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
//! every pose exact. All return a [`Resolution`], whose [`MethodReport`] is the report
//! of the method that ran.

mod branches;
mod field;
pub mod candidates;
#[cfg(test)]
mod checks;
pub mod cost;
pub mod dp;
pub mod online;
pub mod qp;
mod robot;
mod settings;
pub mod velocity;
mod verify;

pub use branches::{
    joint_travel, BranchOutcome, BranchReport, BranchSelection, BranchStage, ChoiceRule,
    FeasibleBranch,
};
pub use candidates::{CandidateGrid, Cell};
pub use field::SettingField;
pub use cost::{CostTerms, Weights};
pub use online::{OnlineReport, OnlineSettings};
pub use qp::QpReport;
pub use robot::{model_resolution, resolve, wrist_sample};
pub use settings::{
    BranchChoice, HoldTheta2, Method, QpSettings, ResolverSettings, ResolverSettingsBuilder,
};
pub use velocity::{Integrator, VelocityReport, VelocitySettings};

use crate::arm::Arm;
use crate::error::{Error, RateKind, Result};
use crate::ik::Branch;
use crate::trajectory::Sample;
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
}

impl Resolution {
    /// The method that produced it.
    #[must_use]
    pub fn method(&self) -> Method {
        match self.report {
            MethodReport::Position(_) => Method::Position,
            MethodReport::Velocity(_) => Method::Velocity,
            MethodReport::Online(_) => Method::Online,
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

/// Most candidate-grid cells one run may hold (samples × candidates × branches), ~2 GB.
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
    if samples.len() < 2 {
        return Err(Error::TooFewSamples { got: samples.len() });
    }
    for (i, s) in samples.iter().enumerate() {
        if !s.t.is_finite() {
            return Err(Error::NonFinite {
                what: "Sample::t",
                index: i,
                value: s.t,
            });
        }
        if i > 0 && !(s.t > samples[i - 1].t) {
            return Err(Error::NotIncreasing {
                what: "Sample::t",
                index: i,
                value: s.t,
                previous: samples[i - 1].t,
            });
        }
    }
    match settings.method {
        Method::Velocity => return velocity::resolve(arm, samples, settings, progress),
        Method::Online => return resolve_online(arm, samples, settings, progress),
        Method::Position => {}
    }
    let branches = settings.branch.branches(arm).len();
    let cells = samples.len() as f64 * settings.grid as f64 * branches as f64;
    if cells > MAX_CELLS {
        return Err(Error::TooManyCells {
            samples: samples.len(),
            candidates: settings.grid,
            branches,
            cells,
            max: MAX_CELLS,
        });
    }
    let limited =
        settings.qp.max_joint_speed.is_some() || settings.qp.max_joint_acceleration.is_some();
    match resolve_position(arm, samples, settings, progress) {
        Err(e) if limited => limit_diagnosis(arm, samples, settings, e),
        r => r,
    }
}

/// When a run with a joint speed or acceleration limit fails: resolve without the limits.
/// If that path keeps every limit (the limited run could not reach it), it is the result.
/// If it breaks one, the error names the joint, where, the speed or acceleration needed
/// and the shortest span that would keep every limit ([`Error::JointRate`], of the
/// speed or the acceleration, whichever sets that span: stretching the times by k
/// divides speeds by k and accelerations by k²); otherwise the error as it was.
fn limit_diagnosis(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    with_limit: Error,
) -> Result<Resolution> {
    let Ok(free) = settings.modified(|s| {
        s.qp.max_joint_speed = None;
        s.qp.max_joint_acceleration = None;
    }) else {
        return Err(with_limit);
    };
    let Ok(res) = resolve_position(arm, samples, &free, &|| {}) else {
        return Err(with_limit);
    };
    // Speed: (needed / allowed, joint, sample, needed)
    let mut speed: (f64, usize, usize, f64) = (0.0, 0, 0, 0.0);
    if let Some(limit) = settings.qp.max_joint_speed {
        for i in 1..res.samples.len() {
            let (a, b) = (&res.samples[i - 1], &res.samples[i]);
            for j in 0..7 {
                let v = crate::wrap_to_pi(b.joints[j] - a.joints[j]).abs() / (b.t - a.t);
                let ratio = v / limit[j];
                if ratio > speed.0 {
                    speed = (ratio, j, i, v);
                }
            }
        }
    }
    // Acceleration: (sample, joint, q̈) of the largest |q̈| / limit.
    let mut acc_ratio = 0.0;
    let mut acc = (0, 0, 0.0);
    if let Some(limit) = settings.qp.max_joint_acceleration {
        match verify::worst_acceleration(&res.samples, samples, &limit) {
            Ok(w) => {
                acc = w;
                acc_ratio = w.2.abs() / limit[w.1];
            }
            Err(_) => return Err(with_limit),
        }
    }
    if !(speed.0 > 1.0 || acc_ratio > 1.0) {
        // The unlimited path keeps every limit: it is the result, once checked.
        return match verify::check_speed(&res.samples, samples, settings)
            .and_then(|()| verify::check_acceleration(&res.samples, samples, settings))
        {
            Ok(()) => Ok(res),
            Err(_) => Err(with_limit),
        };
    }
    let span = samples[samples.len() - 1].t - samples[0].t;
    let stretch = speed.0.max(acc_ratio.sqrt());
    let duration = span * stretch;
    let with_limit = Box::new(with_limit);
    Err(if speed.0 >= acc_ratio.sqrt() {
        let limit = settings.qp.max_joint_speed.unwrap_or([f64::INFINITY; 7]);
        Error::JointRate {
            kind: RateKind::Speed,
            joint: speed.1 + 1,
            index: speed.2,
            t: samples[speed.2].t,
            needed: speed.3,
            allowed: limit[speed.1],
            duration,
            with_limit,
        }
    } else {
        let limit = settings
            .qp
            .max_joint_acceleration
            .unwrap_or([f64::INFINITY; 7]);
        Error::JointRate {
            kind: RateKind::Acceleration,
            joint: acc.1 + 1,
            index: acc.0,
            t: samples[acc.0].t,
            needed: acc.2.abs(),
            allowed: limit[acc.1],
            duration,
            with_limit,
        }
    })
}

/// One branch through the position method's stages after its grid.
struct BranchRun {
    grid: CandidateGrid,
    start: dp::StartPath,
    qp: QpReport,
    out: Vec<ResolvedSample>,
    verification: Verification,
}

/// A branch that failed: at which stage, and the error.
type Failed = (BranchStage, Error);

/// Run `f` on every branch still going (in parallel; the result in branch order), time it.
fn stage<A: Send, B: Send>(
    items: Vec<(Branch, std::result::Result<A, Failed>)>,
    what: BranchStage,
    seconds: &mut f64,
    f: impl Fn(A) -> Result<B> + Sync,
) -> Vec<(Branch, std::result::Result<B, Failed>)> {
    use rayon::prelude::*;
    let t = Instant::now();
    let out = items
        .into_par_iter()
        .map(|(b, r)| (b, r.and_then(|a| f(a).map_err(|e| (what, e)))))
        .collect();
    *seconds = t.elapsed().as_secs_f64();
    out
}

fn resolve_position(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<Resolution> {
    let mut timings = Timings::default();
    let t = Instant::now();
    let (problems, singular) = candidates::prepare(arm, samples)?;
    timings.prepare = t.elapsed().as_secs_f64();

    let branches = settings.branch.branches(arm);
    if branches.is_empty() {
        return Err(Error::NoBranch);
    }
    let t = Instant::now();
    let mut grids: Vec<(Branch, std::result::Result<CandidateGrid, Failed>)> = branches
        .iter()
        .map(|&b| {
            let g = candidates::evaluate(arm, samples, &problems, &singular, settings, b, progress);
            let ok = candidates::check_every_row_admissible(&g, samples);
            (b, ok.map(|()| g).map_err(|e| (BranchStage::Candidates, e)))
        })
        .collect();
    timings.candidates = t.elapsed().as_secs_f64();
    let omega_ref = grids
        .iter()
        .filter_map(|(_, g)| g.as_ref().ok())
        .map(CandidateGrid::omega_ref)
        .fold(0.0, f64::max);
    // The relative ω floor, now that ω_ref is known: as if it had been the absolute one.
    let floor = settings.min_manipulability_fraction * omega_ref;
    let floored;
    let settings = if floor > settings.min_manipulability {
        floored = settings.modified(|s| s.min_manipulability = floor)?;
        grids = grids
            .into_iter()
            .map(|(b, g)| {
                let g = g.and_then(|mut g| {
                    g.exclude_below(floor);
                    candidates::check_every_row_admissible(&g, samples)
                        .map(|()| g)
                        .map_err(|e| (BranchStage::Candidates, e))
                });
                (b, g)
            })
            .collect();
        &floored
    } else {
        settings
    };

    // Every branch through DP, SQP and verification, in parallel over the branches (each
    // branch's computation does not depend on the thread count).
    let starts = stage(grids, BranchStage::Dp, &mut timings.global, |g| {
        let start = match settings.hold_theta2 {
            HoldTheta2::Weighted => {
                dp::dynamic_programming(&g, samples, &settings.weights, settings, omega_ref)
            }
            HoldTheta2::Exact => {
                dp::theta2_constant(arm, &g, samples, &settings.weights, settings, omega_ref)
            }
        }?;
        Ok((g, start))
    });
    let refined = stage(starts, BranchStage::Qp, &mut timings.qp, |(g, start)| {
        let (phi, qp) = qp::refine(
            arm,
            &g,
            &start,
            &settings.weights,
            settings,
            omega_ref,
            samples,
        )?;
        Ok((g, start, phi, qp))
    });
    let runs = stage(
        refined,
        BranchStage::Verification,
        &mut timings.verify,
        |(grid, start, phi, qp)| {
            let (out, verification) = verify::verify(arm, &grid, samples, settings, &phi)?;
            Ok(BranchRun {
                grid,
                start,
                qp,
                out,
                verification,
            })
        },
    );

    let reports: Vec<BranchReport> = runs
        .iter()
        .map(|(b, r)| BranchReport {
            branch: *b,
            outcome: match r {
                Ok(run) => BranchOutcome::Feasible(FeasibleBranch {
                    costs: run.qp.fin,
                    weighted: branches::weighted(&run.qp.fin, &settings.weights),
                    start_costs: run.qp.initial,
                    omega_min: run.verification.omega_min,
                    omega_mean: run.verification.omega_mean,
                    travel: branches::joint_travel(&run.out),
                    qp_stop: run.qp.stop,
                }),
                Err((stage, e)) => BranchOutcome::Infeasible {
                    stage: *stage,
                    reason: e.to_string(),
                },
            },
        })
        .collect();
    let totals: Vec<Option<f64>> = runs
        .iter()
        .map(|(_, r)| r.as_ref().ok().map(|run| run.qp.fin.total))
        .collect();
    let Some((chosen, runner_up)) = branches::lowest(&totals) else {
        let mut tried: Vec<(Branch, Error)> = runs
            .into_iter()
            .filter_map(|(b, r)| r.err().map(|(_, e)| (b, e)))
            .collect();
        return Err(match settings.branch {
            // One branch: its own error.
            BranchChoice::Fixed(_) if tried.len() == 1 => tried.remove(0).1,
            _ => Error::NoFeasibleBranch { tried },
        });
    };
    let selection = BranchSelection {
        rule: match settings.branch {
            BranchChoice::Fixed(_) => ChoiceRule::Fixed,
            BranchChoice::Auto => ChoiceRule::LowestFinalCost,
        },
        chosen: runs[chosen].0,
        evaluated: runs.len(),
        feasible: totals.iter().flatten().count(),
        runner_up: runner_up.map(|(i, d)| (runs[i].0, d)),
    };
    let Some((branch, Ok(run))) = runs.into_iter().nth(chosen) else {
        return Err(Error::NoBranch);
    };
    Ok(Resolution {
        branch,
        samples: run.out,
        costs: run.qp.fin,
        verification: run.verification,
        timings,
        report: MethodReport::Position(Box::new(PositionReport {
            grid: run.grid,
            start_phi: run.start.phi,
            intervals: run.start.intervals,
            qp: run.qp,
            branches: reports,
            selection,
        })),
    })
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
    })
}
