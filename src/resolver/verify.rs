//! Verification of a resolved path: FK error, σ_min, distance to the singular set and the
//! joint-speed and joint-acceleration limits at every sample, and the path statistics of
//! [`Verification`].

use super::candidates::{CandidateGrid, PathRows};
use super::{dp, ResolvedSample, ResolverSettings, Verification};
use crate::arm::Arm;
use crate::fk::fk;
use crate::jacobian::{sigma_min, singular_index};
use crate::joints::{unwrap_angles, wrap_to_pi, Joints};
use crate::resolver::error::{ResolveError, Result};
use crate::trajectory::Sample;

/// Tolerances a result must meet: tracking error (mm, rad) and the smallest σ_min(J) that
/// does not count as singular.
const MAX_POS_ERR: f64 = 1e-9;
const MAX_ROT_ERR: f64 = 1e-9;
pub(super) const MIN_SIGMA_MIN: f64 = 1e-6;

pub(super) fn verify(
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
        .map(|i| resolved_sample(arm, grid.path_rows(), i, i, &samples[i], settings, phi[i]))
        .collect();
    let out: Vec<ResolvedSample> = rows.into_iter().collect::<Result<_>>()?;
    check_speed(&out, samples, settings)?;
    check_acceleration(&out, samples, settings)?;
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

/// The joint-speed limit between consecutive resolved samples.
pub(crate) fn check_speed(
    out: &[ResolvedSample],
    samples: &[Sample],
    settings: &ResolverSettings,
) -> Result<()> {
    let n = out.len();
    for i in 1..n {
        // The step's own duration: samples need not be evenly spaced in time.
        let step_limit = dp::joint_step_limit(samples, i, settings);
        let loose = step_limit.map(|l| l * (1.0 + 1e-6));
        if !dp::within_step(&out[i - 1].joints, &out[i].joints, &loose) {
            let j = (0..7)
                .find(|&j| wrap_to_pi(out[i].joints[j] - out[i - 1].joints[j]).abs() > loose[j])
                .unwrap_or(0);
            return Err(ResolveError::Verification {
                index: i,
                t: samples[i].t,
                reason: format!(
                    "joint {} exceeds its speed limit QpSettings::max_joint_speed[{j}] ({:.3e} rad per step)",
                    j + 1,
                    step_limit[j]
                ),
            });
        }
    }
    Ok(())
}

/// The joint-acceleration limit on q̈ as `trajectory.csv` writes it
/// ([`crate::joint_trajectory::joint_derivatives`] with each sample's time law), within a
/// relative 10⁻⁶. The error names the joint, the sample and time, q̈ and the limit.
pub(crate) fn check_acceleration(
    out: &[ResolvedSample],
    samples: &[Sample],
    settings: &ResolverSettings,
) -> Result<()> {
    let Some(limit) = settings.qp.max_joint_acceleration else {
        return Ok(());
    };
    let (i, j, a) = worst_acceleration(out, samples, &limit)?;
    if a.abs() > limit[j] * (1.0 + 1e-6) {
        return Err(ResolveError::Verification {
            index: i,
            t: samples[i].t,
            reason: format!(
                "joint {} accelerates at {a:.6e} rad/s², over its limit QpSettings::max_joint_acceleration[{j}] = {} rad/s²",
                j + 1,
                limit[j]
            ),
        });
    }
    Ok(())
}

/// The sample, joint and q̈ of the largest |q̈_ij| / limit_j along `out` (q̈ as
/// `trajectory.csv` writes it); (0, 0, 0) when no joint is limited.
pub(crate) fn worst_acceleration(
    out: &[ResolvedSample],
    samples: &[Sample],
    limit: &[f64; 7],
) -> Result<(usize, usize, f64)> {
    let scales: Vec<_> = samples.iter().map(|s| s.time_scale).collect();
    let q: Vec<[f64; 7]> = out.iter().map(|s| s.joints).collect();
    let d = crate::joint_trajectory::joint_derivatives(&scales, &q)?;
    let mut worst = (0.0, 0, 0, 0.0);
    for (i, a) in d.accelerations.iter().enumerate() {
        for j in (0..7).filter(|&j| limit[j].is_finite()) {
            let r = a[j].abs() / limit[j];
            if r > worst.0 {
                worst = (r, i, j, a[j]);
            }
        }
    }
    Ok((worst.1, worst.2, worst.3))
}

/// Row `i` of `rows` at `phi` (unwrapped), checked: closed-form IK, FK tracking error,
/// distance to the singular set, σ_min(J). `index` is the sample's index in errors.
pub(crate) fn resolved_sample(
    arm: &Arm,
    rows: PathRows,
    i: usize,
    index: usize,
    sample: &Sample,
    settings: &ResolverSettings,
    phi: f64,
) -> Result<ResolvedSample> {
    let fail = |reason: String| ResolveError::Verification {
        index,
        t: sample.t,
        reason,
    };
    let (sol, w) = rows.problems[i]
        .solve_with_manipulability(phi, rows.branch)
        .map_err(|e| fail(e.to_string()))?;
    let q: Joints = sol.joints;
    let pose = fk(arm, &q);
    let pos_err = pose.position_error(&sample.pose);
    let rot_err = pose.rotation_error(&sample.pose);
    // No singular φ on this branch: the distance is +∞; report the circle's π.
    let dist = rows.singular[i]
        .distance(phi, rows.branch)
        .min(std::f64::consts::PI);
    if pos_err > MAX_POS_ERR || rot_err > MAX_ROT_ERR {
        return Err(fail(format!(
            "tracking error {pos_err:e} mm / {rot_err:e} rad"
        )));
    }
    if dist < settings.singular_margin * (1.0 - 1e-9) {
        return Err(fail(format!(
            "phi {phi:.6} is {dist:.6} rad from a singular phi (margin {})",
            settings.singular_margin
        )));
    }
    let s_min = sigma_min(arm, &q);
    if !(s_min >= MIN_SIGMA_MIN) {
        return Err(fail(format!(
            "sigma_min(J) = {s_min:e} < {MIN_SIGMA_MIN:e} at phi {phi:.6}: singular"
        )));
    }
    Ok(ResolvedSample {
        t: sample.t,
        phi: wrap_to_pi(phi),
        joints: q.to_array(),
        manipulability: w,
        singular_index: singular_index(w),
        sigma_min: s_min,
        pos_err,
        rot_err,
        singular_distance: dist,
    })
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
    let (lo, hi) = unwrap_angles(out.iter().map(|s| s.joints[1]))
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| {
            (lo.min(t), hi.max(t))
        });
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
