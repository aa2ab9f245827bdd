//! Coarse-to-fine planning of long, dense paths ([`super::Method::CoarseToFine`]).
//!
//! The position method's grid holds N × M cells, too many for a 100 000-sample path at
//! M = 1440 (1.4 × 10⁸). This method resolves φ(t) on a subset of the samples and carries
//! it to every sample:
//!
//! 1. **Coarse knots**: every s-th sample, s = ⌈(N − 1)/(R − 1)⌉ for R =
//!    [`CoarseSettings::knots`], and always the last one.
//! 2. **Coarse plan**: the position method (grid → DP → SQP → verification) on the knots'
//!    samples, with a little slack on its hard checks ([`SLACK`]: the singular margin and
//!    the ω floors raised, the joint speed and acceleration limits lowered by 2 %; each
//!    joint limit narrowed by [`JOINT_SLACK`] at both ends), so that the interpolated path
//!    between knots has room to keep the true ones.
//! 3. **Interpolation**: the knots' unwrapped φ by a natural cubic spline in t (C²: the
//!    joints' accelerations stay continuous) to every sample.
//! 4. **Exact IK and checks at every sample**: closed-form IK on the coarse plan's branch
//!    at the interpolated φ, and the position method's checks on every sample: FK error
//!    ≤ 10⁻⁹ mm / rad, σ_min(J), the singular margin, the joint limits, the ω floor, |Δφ|
//!    ≤ `max_phi_step`, the joint speed and acceleration limits, and with a collision
//!    check the minimum clearance.
//! 5. **Local refinement**: where a sample fails, the knot intervals around it (the one
//!    holding it and its two neighbours) are halved, and the coarse plan is run again on
//!    the denser knots; at most [`CoarseSettings::max_refinements`] times. A sample that
//!    still fails (or fails with every sample a knot around it) is
//!    [`ResolveError::NotRefined`], naming the sample, its time and the check; an
//!    unreachable pose is the position method's [`ResolveError::Waypoint`] naming it.
//!
//! The cost is the same normalised cost ([`super::cost`]) as the full-resolution plan: its
//! terms approximate integrals over the path, so the coarse plan optimises the same
//! functional at a coarser step. Its φ at the knots differs from the full-resolution
//! plan's by the discretisation error of the cost, O(h²) in the knot spacing h (and by
//! the slack when a hard check is active); between knots the spline adds at most
//! (5/384)·h⁴·max|φ⁗| for a φ with a bounded fourth derivative (an ideal clamped spline;
//! O(h²) near the two natural ends). The joint travel changes by the travel of that
//! difference: on Case 3 (BENCHMARKS.md, "Coarse to fine") the 100 000-sample path from
//! 992 knots travels +0.08 % against the full-resolution plan on 10 000 samples with its
//! SQP converged (+1.0 % against that plan at the default 30 SQP iterations, which stops
//! short of convergence there).
//!
//! Memory: the coarse grid's R·M·B cells (~10 bytes each, [`super::MAX_CELLS`]; B the
//! branches evaluated) plus, per sample, its resolved sample and φ (~160 bytes: 16 MB
//! for 10⁵ samples), beside the caller's samples (and, in a plan, the outputs: the
//! 100 000-row plan of the CLI peaks at ~305 MB, most of it the CSV text in and out). The IK problem and the singular set of
//! each fine sample are made and dropped as it is checked, in parallel, and collected
//! in order, so the result is the same for any thread count.
//!
//! ```
//! use redres::resolver::{self, Method, ResolverSettings};
//! use redres::trajectory::{PathKind, Trajectory, Waypoint};
//! use redres::Arm;
//! let w = |t, x| Waypoint { t, pose: [x, 10.0, 10.0, 0.6, 0.4, 1.2] };
//! let samples = Trajectory::new(PathKind::Linear, &[w(0.0, 30.0), w(10.0, 32.0)])
//!     .unwrap()
//!     .sample(2001)
//!     .unwrap();
//! let mut b = ResolverSettings::builder().grid(360).method(Method::CoarseToFine);
//! b.coarse_to_fine.knots = 101;
//! let res = resolver::resolve_model(&Arm::paper(), &samples, &b.build().unwrap(), &|| {}).unwrap();
//! assert_eq!(res.samples.len(), 2001);
//! assert!(res.verification.max_pos_err < 1e-9); // every sample exact
//! assert_eq!(res.coarse_to_fine().unwrap().knots.len(), 101);
//! ```

mod spline;

use super::candidates::PathRows;
use super::clearance::GridClearance;
use super::{
    cost, position, verify, Method, MethodReport, PositionReport, Resolution, ResolvedSample,
    ResolverSettings, SettingField, Timings,
};
use crate::arm::Arm;
use crate::ik::{Branch, IkProblem};
use crate::joints::{unwrap_angles, Joints};
use crate::resolver::error::{ResolveError, Result};
use crate::singularity::predict;
use crate::trajectory::Sample;
use rayon::prelude::*;
use serde::Serialize;
use spline::Spline;
use std::time::Instant;

/// The relative slack of the coarse plan's hard checks (see the module docs).
pub const SLACK: f64 = 0.02;

/// The coarse plan's slack on each joint limit, rad (each bound moved inward by it, when
/// the range is wider than twice it).
pub const JOINT_SLACK: f64 = 0.01;

/// Most coarse rows and refinements a setting may ask for.
const MAX_ROWS: usize = 1_000_000;
const MAX_REFINEMENTS: usize = 64;

/// Settings of the coarse-to-fine method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct CoarseSettings {
    /// R: the coarse knots before refinement (≥ 3); a path of at most R samples is
    /// planned at full resolution.
    pub knots: usize,
    /// Most refinement rounds (each halves the knot intervals around the failing samples
    /// and plans the knots again); 0 = none.
    pub max_refinements: usize,
}

impl Default for CoarseSettings {
    /// R = 1000, 8 refinements.
    fn default() -> Self {
        CoarseSettings {
            knots: 1000,
            max_refinements: 8,
        }
    }
}

impl CoarseSettings {
    /// Whether these are the defaults (then `summary.json`'s settings leave them out).
    #[must_use]
    pub fn is_default(&self) -> bool {
        *self == CoarseSettings::default()
    }

    /// Check the ranges; errors name the field.
    pub fn validate(&self) -> Result<()> {
        if !(3..=MAX_ROWS).contains(&self.knots) {
            return Err(ResolveError::setting(
                SettingField::CoarseKnots,
                self.knots as f64,
                format!("must be in 3..={MAX_ROWS} knots"),
            ));
        }
        if self.max_refinements > MAX_REFINEMENTS {
            return Err(ResolveError::setting(
                SettingField::CoarseMaxRefinements,
                self.max_refinements as f64,
                format!("must be in 0..={MAX_REFINEMENTS}"),
            ));
        }
        Ok(())
    }
}

/// One refinement round: what failed, and the knots after it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refinement {
    /// Samples that failed a check in this round (the per-sample checks count every
    /// failing sample; the speed, acceleration and φ-step checks their first or worst).
    pub failing: usize,
    /// The first failing sample.
    pub index: usize,
    /// Its time, s.
    pub t: f64,
    /// Its check, with the numbers.
    pub reason: String,
    /// Knots after the round.
    pub knots: usize,
}

/// What the coarse-to-fine method did.
#[derive(Debug, Clone)]
pub struct CoarseReport {
    /// The position method's report on the final knots (its grid has a row per knot).
    pub coarse: PositionReport,
    /// The final knots: indices into the samples, increasing, first and last included.
    pub knots: Vec<usize>,
    /// Every refinement round, in order (empty: the first interpolation passed).
    pub refinements: Vec<Refinement>,
}

/// The coarse plan's settings: the position method with the slack on its hard checks.
fn coarse_settings(settings: &ResolverSettings) -> Result<ResolverSettings> {
    settings.modified(|b| {
        b.method = Method::Position;
        b.singular_margin *= 1.0 + SLACK;
        b.min_manipulability *= 1.0 + SLACK;
        let f = b.min_manipulability_fraction * (1.0 + SLACK);
        if f < 1.0 {
            b.min_manipulability_fraction = f;
        }
        let lower = |l: Option<[f64; 7]>| l.map(|l| l.map(|x| x * (1.0 - SLACK)));
        b.qp.max_joint_speed = lower(b.qp.max_joint_speed);
        b.qp.max_joint_acceleration = lower(b.qp.max_joint_acceleration);
    })
}

/// The arm with each limited joint's range narrowed by [`JOINT_SLACK`] at both ends.
fn coarse_arm(arm: &Arm) -> Arm {
    let l = arm.limits();
    let narrowed = std::array::from_fn(|j| {
        let (lo, hi) = (l[j].min() + JOINT_SLACK, l[j].max() - JOINT_SLACK);
        if l[j].is_free() || !(lo < hi) {
            return l[j];
        }
        crate::JointLimit::new_any(j + 1, lo, hi).unwrap_or(l[j])
    });
    arm.clone().with_limits(narrowed)
}

/// The first knots: every s-th sample and the last.
fn initial_knots(n: usize, rows: usize) -> Vec<usize> {
    if n <= rows {
        return (0..n).collect();
    }
    let stride = (n - 1).div_ceil(rows - 1);
    let mut k: Vec<usize> = (0..n - 1).step_by(stride).collect();
    k.push(n - 1);
    k
}

/// The knots with the intervals around each failing sample halved; `None` when none of
/// them can be (every sample there is a knot).
fn refine(knots: &[usize], failing: &[usize]) -> Option<Vec<usize>> {
    let intervals = knots.len() - 1;
    let mut split = vec![false; intervals];
    for &i in failing {
        let k = knots
            .partition_point(|&x| x <= i)
            .saturating_sub(1)
            .min(intervals - 1);
        for j in k.saturating_sub(1)..=(k + 1).min(intervals - 1) {
            split[j] = true;
        }
    }
    let mut out = Vec::with_capacity(knots.len() * 2);
    let mut added = false;
    for k in 0..intervals {
        out.push(knots[k]);
        if split[k] && knots[k + 1] - knots[k] > 1 {
            out.push(knots[k] + (knots[k + 1] - knots[k]) / 2);
            added = true;
        }
    }
    out.push(knots[intervals]);
    added.then_some(out)
}

/// An error of the coarse plan with its sample index mapped to the path's.
fn to_fine(e: ResolveError, knots: &[usize]) -> ResolveError {
    let f = |i: usize| knots.get(i).copied().unwrap_or(i);
    use ResolveError as E;
    match e {
        E::Waypoint { index, t, source } => E::Waypoint {
            index: f(index),
            t,
            source,
        },
        E::NoAdmissiblePhi { index, t, reason } => E::NoAdmissiblePhi {
            index: f(index),
            t,
            reason,
        },
        E::InadmissibleStart { index, phi, reason } => E::InadmissibleStart {
            index: f(index),
            phi,
            reason,
        },
        E::Verification { index, t, reason } => E::Verification {
            index: f(index),
            t,
            reason,
        },
        E::JointRate {
            kind,
            joint,
            index,
            t,
            needed,
            allowed,
            duration,
            with_limit,
        } => E::JointRate {
            kind,
            joint,
            index: f(index),
            t,
            needed,
            allowed,
            duration,
            with_limit: Box::new(to_fine(*with_limit, knots)),
        },
        E::NoCollisionFreePhi {
            index,
            t,
            pair,
            clearance,
            min,
        } => E::NoCollisionFreePhi {
            index: f(index),
            t,
            pair,
            clearance,
            min,
        },
        E::PathBlocked {
            index,
            t,
            pair,
            clearance,
            min,
        } => E::PathBlocked {
            index: f(index),
            t,
            pair,
            clearance,
            min,
        },
        E::Clearance {
            index,
            t,
            pair,
            clearance,
            min,
        } => E::Clearance {
            index: f(index),
            t,
            pair,
            clearance,
            min,
        },
        E::NoFeasibleBranch { tried } => E::NoFeasibleBranch {
            tried: tried
                .into_iter()
                .map(|(b, e)| (b, to_fine(e, knots)))
                .collect(),
        },
        e => e,
    }
}

/// The coarse plan on `knots`: its resolution and the knots' unwrapped φ.
fn plan_knots(
    arm: &Arm,
    samples: &[Sample],
    knots: &[usize],
    coarse: &ResolverSettings,
    collision: Option<GridClearance>,
) -> Result<(Resolution, Vec<f64>)> {
    let sub: Vec<Sample> = knots.iter().map(|&i| samples[i]).collect();
    // The check on the knots' samples (moving obstacles placed at their times).
    let collision = collision.map(|c| c.at_samples(&sub));
    let limited = coarse.qp.max_joint_speed.is_some() || coarse.qp.max_joint_acceleration.is_some();
    let res = match position::resolve_position(arm, &sub, coarse, collision, None, &|| {}) {
        Err(e) if limited => position::limit_diagnosis(arm, &sub, coarse, collision, None, e),
        r => r,
    }
    .map_err(|e| to_fine(e, knots))?;
    let phi = unwrap_angles(res.samples.iter().map(|s| s.phi));
    Ok((res, phi))
}

/// φ of the spline at every sample.
fn interpolate(samples: &[Sample], knots: &[usize], phi: &[f64]) -> Vec<f64> {
    let t: Vec<f64> = knots.iter().map(|&i| samples[i].t).collect();
    let s = Spline::natural(&t, phi);
    let mut out = vec![0.0; samples.len()];
    for k in 0..knots.len() - 1 {
        for i in knots[k]..=knots[k + 1] {
            out[i] = s.eval_in(k, samples[i].t);
        }
    }
    out
}

/// What the checks at every sample found.
struct Fine {
    out: Vec<ResolvedSample>,
    /// (sample, check) of every failure, in sample order.
    failing: Vec<(usize, String)>,
}

/// Closed-form IK and the per-sample checks at every sample on the interpolated φ, on
/// `branch` with the ω floor `floor`.
fn check_rows(
    arm: &Arm,
    samples: &[Sample],
    phi: &[f64],
    (branch, floor): (Branch, f64),
    settings: &ResolverSettings,
    collision: Option<GridClearance>,
    progress: &(dyn Fn() + Sync),
) -> Result<Fine> {
    type Row = std::result::Result<ResolvedSample, (usize, String)>;
    let rows: Vec<Result<Row>> = samples
        .par_iter()
        .zip(phi.par_iter())
        .enumerate()
        .map(|(i, (s, &p))| {
            progress();
            let wrap = |e: crate::error::kinematics::KinematicsError| ResolveError::Waypoint {
                index: i,
                t: s.t,
                source: Box::new(e.into()),
            };
            let prob = IkProblem::new(arm, &s.pose).map_err(wrap)?;
            let set = predict(arm, &s.pose).map_err(wrap)?;
            let rows = PathRows {
                problems: std::slice::from_ref(&prob),
                singular: std::slice::from_ref(&set),
                branch,
            };
            let r = match verify::resolved_sample(arm, rows, 0, i, s, settings, p) {
                Ok(r) => r,
                Err(e) => return Ok(Err((i, e.to_string()))),
            };
            if let Some(j) = arm.first_limit_violation(&Joints::new_unchecked(r.joints)) {
                let l = arm.limits()[j];
                return Ok(Err((
                    i,
                    format!(
                        "joint {} at {:.6} rad is outside its limit [{}, {}] at phi {p:.6}",
                        j + 1,
                        r.joints[j],
                        l.min(),
                        l.max()
                    ),
                )));
            }
            if r.manipulability < floor {
                return Ok(Err((
                    i,
                    format!(
                        "manipulability {:.6e} is below the floor {floor:.6e} at phi {p:.6}",
                        r.manipulability
                    ),
                )));
            }
            if let Some(c) = collision {
                let q = c.robot.to_user(&Joints::new_unchecked(r.joints));
                if let Some(cl) = c.settings.scene_at(s.t)?.clearance_of(c.robot, &q)? {
                    if cl.distance < c.settings.min_clearance() {
                        return Ok(Err((
                            i,
                            format!(
                                "clearance {:.6} mm of {} is below {} mm",
                                cl.distance,
                                cl.pair,
                                c.settings.min_clearance()
                            ),
                        )));
                    }
                }
            }
            Ok(Ok(r))
        })
        .collect();
    let mut out = Vec::with_capacity(samples.len());
    let mut failing = Vec::new();
    for r in rows {
        match r? {
            Ok(s) => out.push(s),
            Err(f) => failing.push(f),
        }
    }
    if failing.is_empty() {
        // The checks between samples: φ step, joint speed, joint acceleration.
        if let Some(i) =
            (1..phi.len()).find(|&i| (phi[i] - phi[i - 1]).abs() > settings.max_phi_step)
        {
            failing.push((
                i,
                format!(
                    "|Δφ| = {:.6e} rad over max_phi_step {}",
                    (phi[i] - phi[i - 1]).abs(),
                    settings.max_phi_step
                ),
            ));
        }
        for check in [verify::check_speed, verify::check_acceleration] {
            match check(&out, samples, settings) {
                Ok(()) => {}
                Err(ResolveError::Verification { index, reason, .. }) => {
                    failing.push((index, reason))
                }
                Err(e) => return Err(e),
            }
        }
        failing.sort_by_key(|f| f.0);
    }
    Ok(Fine { out, failing })
}

/// [`super::Method::CoarseToFine`] on the model `arm` (see the module docs).
pub(super) fn resolve(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    collision: Option<GridClearance>,
    progress: &(dyn Fn() + Sync),
) -> Result<Resolution> {
    let coarse = coarse_settings(settings)?;
    let coarse_model = coarse_arm(arm);
    let mut knots = initial_knots(samples.len(), settings.coarse_to_fine.knots);
    let mut refinements = Vec::new();
    let mut timings = Timings::default();
    loop {
        let (res, knot_phi) = plan_knots(&coarse_model, samples, &knots, &coarse, collision)?;
        let t = &res.timings;
        timings.prepare += t.prepare;
        timings.candidates += t.candidates;
        timings.global += t.global;
        timings.qp += t.qp;
        timings.verify += t.verify;
        let MethodReport::Position(report) = res.report else {
            return Err(ResolveError::NoBranch);
        };
        let omega_ref = report.grid.omega_ref();
        let floor = settings
            .min_manipulability
            .max(settings.min_manipulability_fraction * omega_ref);
        let started = Instant::now();
        let phi = interpolate(samples, &knots, &knot_phi);
        let fine = check_rows(
            arm,
            samples,
            &phi,
            (res.branch, floor),
            settings,
            collision,
            progress,
        )?;
        timings.verify += started.elapsed().as_secs_f64();
        let Some((index, reason)) = fine.failing.first().cloned() else {
            let joints: Vec<[f64; 7]> = fine.out.iter().map(|s| s.joints).collect();
            let omega: Vec<f64> = fine.out.iter().map(|s| s.manipulability).collect();
            let costs = cost::evaluate(&settings.weights, &phi, &joints, &omega, omega_ref);
            let verification =
                verify::summarize(&fine.out, &phi, res.verification.omega_fraction_of_max);
            return Ok(Resolution {
                branch: res.branch,
                samples: fine.out,
                costs,
                verification,
                timings,
                report: MethodReport::CoarseToFine(Box::new(CoarseReport {
                    coarse: *report,
                    knots,
                    refinements,
                })),
                clearance: None,
            });
        };
        let failing: Vec<usize> = fine.failing.iter().map(|f| f.0).collect();
        let next = (refinements.len() < settings.coarse_to_fine.max_refinements)
            .then(|| refine(&knots, &failing))
            .flatten();
        let Some(next) = next else {
            return Err(ResolveError::NotRefined {
                index,
                t: samples[index].t,
                reason,
                refinements: refinements.len(),
                knots: knots.len(),
            });
        };
        refinements.push(Refinement {
            failing: failing.len(),
            index,
            t: samples[index].t,
            reason,
            knots: next.len(),
        });
        knots = next;
    }
}

#[cfg(test)]
mod tests {
    use super::{initial_knots, refine};

    #[test]
    fn knots_cover_both_ends_and_refine_locally() {
        assert_eq!(initial_knots(5, 10), vec![0, 1, 2, 3, 4]);
        assert_eq!(initial_knots(11, 3), vec![0, 5, 10]);
        let k = initial_knots(101, 11);
        assert_eq!(k.len(), 11);
        assert_eq!((k[0], k[10]), (0, 100));
        let k = initial_knots(100, 11); // 99 steps, stride 10: …, 90, 99
        assert_eq!(*k.last().unwrap(), 99);
        // A failure at sample 35 halves intervals 2, 3 and 4 only.
        let r = refine(&initial_knots(101, 11), &[35]).unwrap();
        assert_eq!(
            r,
            vec![0, 10, 20, 25, 30, 35, 40, 45, 50, 60, 70, 80, 90, 100]
        );
        // Nothing to split: every sample a knot.
        assert_eq!(refine(&[0, 1, 2], &[1]), None);
    }
}
