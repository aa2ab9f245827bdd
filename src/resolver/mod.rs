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
//! error is reported, not enforced. Both return a [`Resolution`]; the position method's
//! grid and SQP report are `None` for the velocity method, whose report is in
//! [`Resolution::velocity`].

pub mod candidates;
pub mod cost;
pub mod dp;
pub mod qp;
mod settings;
pub mod velocity;

pub use candidates::{CandidateGrid, Cell};
pub use cost::{CostTerms, Weights};
pub use qp::QpReport;
pub use settings::{
    BranchChoice, HoldTheta2, Method, QpSettings, ResolverSettings, ResolverSettingsBuilder,
};
pub use velocity::{Integrator, VelocityReport, VelocitySettings};

use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::fk::fk;
use crate::ik::Branch;
use crate::jacobian::{sigma_min, singular_index};
use crate::joints::{wrap_to_pi, Joints};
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
    /// DP / θ2 scan.
    pub global: f64,
    /// SQP.
    pub qp: f64,
    /// Velocity method: the integration along the samples.
    pub integrate: f64,
    /// Verification.
    pub verify: f64,
}

/// The resolver's result, for either [`Method`].
#[derive(Debug, Clone)]
pub struct Resolution {
    /// The method that produced it.
    pub method: Method,
    /// The branch used (velocity method: the branch of the start configuration).
    pub branch: Branch,
    /// Per-sample result.
    pub samples: Vec<ResolvedSample>,
    /// The start path of the QP (unwrapped φ); empty for the velocity method.
    pub start_phi: Vec<f64>,
    /// Admissible intervals the QP moved in; empty for the velocity method.
    pub intervals: Vec<[f64; 2]>,
    /// Final cost terms (true, not linearised). For the velocity method ω_ref is the
    /// largest ω on its own path (no grid), so only the travel, θ2 and smoothness terms
    /// compare across methods.
    pub costs: CostTerms,
    /// The SQP's report (position method).
    pub qp: Option<QpReport>,
    /// The velocity method's report.
    pub velocity: Option<VelocityReport>,
    /// Checks on the result.
    pub verification: Verification,
    /// The candidate grid of the chosen branch, for the heatmap (position method).
    pub grid: Option<CandidateGrid>,
    /// Stage timings.
    pub timings: Timings,
}

/// Most candidate-grid cells one run may hold (samples × candidates × branches), ~2 GB.
pub const MAX_CELLS: f64 = 3e7;

/// Resolve φ along `samples` with `settings.method`. `progress` is called once per
/// evaluated grid row (position) or integrated sample (velocity).
pub fn resolve(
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
    if settings.method == Method::Velocity {
        return velocity::resolve(arm, samples, settings, progress);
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
    resolve_position(arm, samples, settings, progress)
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
    let t = Instant::now();
    let mut grids = Vec::new();
    let mut first_err = None;
    for b in branches {
        let g = candidates::evaluate(arm, samples, &problems, &singular, settings, b, progress);
        match candidates::check_every_row_admissible(&g, samples) {
            Ok(()) => grids.push(g),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    timings.candidates = t.elapsed().as_secs_f64();
    if grids.is_empty() {
        return Err(first_err.unwrap_or(Error::NoBranch));
    }
    let omega_ref = grids
        .iter()
        .map(CandidateGrid::omega_ref)
        .fold(0.0, f64::max);

    let t = Instant::now();
    let mut best: Option<(CandidateGrid, dp::StartPath)> = None;
    let mut first_err = None;
    for g in grids {
        let start = match settings.hold_theta2 {
            HoldTheta2::Weighted => {
                dp::dynamic_programming(&g, samples, &settings.weights, settings, omega_ref)
            }
            HoldTheta2::Exact => {
                dp::theta2_constant(arm, &g, samples, &settings.weights, settings, omega_ref)
            }
        };
        match start {
            Ok(s) => {
                if best.as_ref().map_or(true, |(_, b)| s.cost < b.cost) {
                    best = Some((g, s));
                }
            }
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    timings.global = t.elapsed().as_secs_f64();
    let Some((grid, start)) = best else {
        return Err(first_err.unwrap_or(Error::NoBranch));
    };

    let t = Instant::now();
    let dt = (samples[samples.len() - 1].t - samples[0].t) / (samples.len() - 1) as f64;
    let (phi, qp_report) = qp::refine(
        arm,
        &grid,
        &start,
        &settings.weights,
        settings,
        omega_ref,
        dt,
    )?;
    timings.qp = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let (out, verification) = verify(arm, &grid, samples, settings, &phi)?;
    timings.verify = t.elapsed().as_secs_f64();
    Ok(Resolution {
        method: Method::Position,
        branch: grid.branch,
        samples: out,
        start_phi: start.phi,
        intervals: start.intervals,
        costs: qp_report.fin,
        qp: Some(qp_report),
        velocity: None,
        verification,
        grid: Some(grid),
        timings,
    })
}

/// Tolerances a result must meet: tracking error (mm, rad) and the smallest σ_min(J) that
/// does not count as singular.
const MAX_POS_ERR: f64 = 1e-9;
const MAX_ROT_ERR: f64 = 1e-9;
const MIN_SIGMA_MIN: f64 = 1e-6;

fn verify(
    arm: &Arm,
    grid: &CandidateGrid,
    samples: &[Sample],
    settings: &ResolverSettings,
    phi: &[f64],
) -> Result<(Vec<ResolvedSample>, Verification)> {
    use rayon::prelude::*;
    let n = phi.len();
    let rows: Vec<Result<ResolvedSample>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let fail = |reason: String| Error::Verification {
                index: i,
                t: samples[i].t,
                reason,
            };
            let (sol, w) = grid.problems[i]
                .solve_with_manipulability(phi[i], grid.branch)
                .map_err(|e| fail(e.to_string()))?;
            let q: Joints = sol.joints;
            let pose = fk(arm, &q);
            let pos_err = pose.position_error(&samples[i].pose);
            let rot_err = pose.rotation_error(&samples[i].pose);
            // No singular φ on this branch: the distance is +∞; report the circle's π.
            let dist = grid.singular[i]
                .distance(phi[i], grid.branch)
                .min(std::f64::consts::PI);
            if pos_err > MAX_POS_ERR || rot_err > MAX_ROT_ERR {
                return Err(fail(format!(
                    "tracking error {pos_err:e} mm / {rot_err:e} rad"
                )));
            }
            if dist < settings.singular_margin * (1.0 - 1e-9) {
                return Err(fail(format!(
                    "phi {:.6} is {dist:.6} rad from a singular phi (margin {})",
                    phi[i], settings.singular_margin
                )));
            }
            let s_min = sigma_min(arm, &q);
            if !(s_min >= MIN_SIGMA_MIN) {
                return Err(fail(format!(
                    "sigma_min(J) = {s_min:e} < {MIN_SIGMA_MIN:e} at phi {:.6}: singular",
                    phi[i]
                )));
            }
            Ok(ResolvedSample {
                t: samples[i].t,
                phi: wrap_to_pi(phi[i]),
                joints: q.to_array(),
                manipulability: w,
                singular_index: singular_index(w),
                sigma_min: s_min,
                pos_err,
                rot_err,
                singular_distance: dist,
            })
        })
        .collect();
    let out: Vec<ResolvedSample> = rows.into_iter().collect::<Result<_>>()?;
    let step_limit = dp::joint_step_limit(samples, settings);
    for i in 1..n {
        if !dp::within_step(
            &out[i - 1].joints,
            &out[i].joints,
            step_limit * (1.0 + 1e-6),
        ) {
            return Err(Error::Verification {
                index: i,
                t: samples[i].t,
                reason: format!(
                    "a joint exceeds the speed limit QpSettings::max_joint_speed ({step_limit:.3e} rad per step)"
                ),
            });
        }
    }
    let argmax_sum: f64 = grid
        .argmax()
        .iter()
        .enumerate()
        .map(|(i, k)| k.map_or(0.0, |k| grid.omega[grid.idx(i, k)]))
        .sum();
    let omega_sum: f64 = out.iter().map(|s| s.manipulability).sum();
    let fraction = if argmax_sum > 0.0 {
        omega_sum / argmax_sum
    } else {
        0.0
    };
    let v = summarize(&out, phi, fraction);
    Ok((out, v))
}

/// The path statistics of [`Verification`] from the per-sample results and the unwrapped
/// φ; `omega_fraction_of_max` is passed in (it needs the grid).
pub(crate) fn summarize(
    out: &[ResolvedSample],
    phi: &[f64],
    omega_fraction_of_max: f64,
) -> Verification {
    let n = phi.len();
    let maxf =
        |f: &dyn Fn(&ResolvedSample) -> f64| out.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    let minf = |f: &dyn Fn(&ResolvedSample) -> f64| out.iter().map(f).fold(f64::INFINITY, f64::min);
    let mut max_dphi = 0.0f64;
    let mut max_d2phi = 0.0f64;
    for i in 1..n {
        max_dphi = max_dphi.max((phi[i] - phi[i - 1]).abs());
        if i + 1 < n {
            max_d2phi = max_d2phi.max((phi[i + 1] - 2.0 * phi[i] + phi[i - 1]).abs());
        }
    }
    // θ2 unwrapped range.
    let mut th2 = out[0].joints[1];
    let (mut lo, mut hi) = (th2, th2);
    for s in &out[1..] {
        th2 += wrap_to_pi(s.joints[1] - th2);
        lo = lo.min(th2);
        hi = hi.max(th2);
    }
    let omega_sum: f64 = out.iter().map(|s| s.manipulability).sum();
    Verification {
        max_pos_err: maxf(&|s| s.pos_err),
        max_rot_err: maxf(&|s| s.rot_err),
        min_sigma_min: minf(&|s| s.sigma_min),
        min_singular_distance: minf(&|s| s.singular_distance),
        max_dphi,
        max_d2phi,
        theta2_range: hi - lo,
        omega_min: minf(&|s| s.manipulability),
        omega_mean: omega_sum / n as f64,
        omega_max: maxf(&|s| s.manipulability),
        omega_fraction_of_max,
    }
}
