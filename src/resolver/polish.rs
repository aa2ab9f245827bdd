//! A path resolved on the nominal arm, polished onto the true chain of a calibrated robot
//! ([`Robot::chain`]).
//!
//! The candidate grid, the DP and the SQP run on the nominal arm (the ideal arm fitted to
//! the chain). Then at every sample the exact IK on the true chain ([`Robot::ik`]: the
//! closed form on the nominal arm seeds Newton/LM on the chain, converged to
//! [`crate::chain::TOLERANCE`]) is solved at the resolved φ and branch, seeded by the
//! nominal joints; a sample where it fails (not converged, branch changed) is
//! [`ResolveError::TrueChain`] naming the sample. ω, λ and σ_min are then the chain's, and
//! the verification FK ([`Robot::fk`] on the chain) must track every sample to 1e-9 mm and
//! 1e-9 rad, and σ_min on the chain must not be below the nominal verification's singular
//! threshold. The grid excluded φ near the chain's refined singular φ too
//! (`true_singular`; docs/CONVENTIONS.md, "Singular φ on the true chain").
//!
//! # The nominal cost and the true one
//!
//! The DP chooses φ on the nominal arm's ω and joint travel; the output is the true
//! chain's path at the same φ. Its cost differs from the DP's by at most the per-sample ω
//! difference and twice the largest joint difference per travel step. Measured on Case 3
//! (configs/case3.toml, the paper's 10/20/30/20 mm arm) with every joint origin moved at
//! random (seed 2021) by tests/chain.rs (`case3_on_a_calibrated_arm_is_exact_on_the_true_chain`):
//!
//! | origins moved by | max ω_true/ω_nominal − 1 | max \|q_true − q_nominal\| | mean ω vs the ideal arm's |
//! | --- | --- | --- | --- |
//! | 0.2 mm, 0.001 rad (2 mm, 0.01 rad on a 300 mm arm) | 4.4e-3 | 9.1e-3 rad | −0.29 % |
//! | 2 mm, 0.01 rad (links changed by up to 10 %) | 4.4e-2 | 9.1e-2 rad | −2.85 % |
//!
//! so the DP's ω term is within about 0.5 % (resp. 5 %) of the true one, sample by sample:
//! of the order of the relative size of the calibration (ω ∝ length³ near the nominal arm).
//! FK on the chain tracked every sample to 3.3e-14 mm (resp. 2.1e-11 mm).

use super::verify::MIN_SIGMA_MIN;
use super::{Resolution, ResolvedSample};
use crate::jacobian::singular_index;
use crate::joints::Joints;
use crate::resolver::error::{ResolveError, Result};
use crate::robot::Robot;
use crate::trajectory::Sample;

/// Tracking tolerance of the polished path (mm, rad).
const MAX_ERR: f64 = 1e-9;

/// The user's joints `user` (resolved on the nominal arm) replaced by the exact IK on the
/// true chain at each sample's φ and `res.branch`, and ω, λ, σ_min of `res.samples` by the
/// chain's. `samples` are the TCP poses in the world.
pub(super) fn polish(
    robot: &Robot,
    samples: &[Sample],
    res: &mut Resolution,
    user: &[Joints],
) -> Result<Vec<Joints>> {
    use rayon::prelude::*;
    let branch = res.branch;
    let out: Vec<Result<Joints>> = (0..user.len())
        .into_par_iter()
        .map(|i| {
            let s = &res.samples[i];
            robot
                .ik(&samples[i].pose, s.phi, branch, Some(&user[i]))
                .map(|sol| sol.joints)
                .map_err(|e| ResolveError::TrueChain {
                    index: i,
                    t: samples[i].t,
                    source: Box::new(e),
                })
        })
        .collect();
    let out: Vec<Joints> = out.into_iter().collect::<Result<_>>()?;
    for (s, q) in res.samples.iter_mut().zip(&out) {
        let d = robot.dexterity(q);
        s.manipulability = d.manipulability;
        s.singular_index = singular_index(d.manipulability);
        s.sigma_min = d.sigma_min;
    }
    Ok(out)
}

/// The verification of a polished path: every sample's tracking error on the true chain
/// within 1e-9 and its σ_min on the true chain at least the nominal verification's
/// singular threshold (else [`ResolveError::Verification`] naming it), and the statistics of ω
/// and σ_min recomputed (the fraction of the grid maximum scaled by Σω_true / Σω_nominal).
pub(super) fn verify(res: &mut Resolution, nominal_omega_sum: f64) -> Result<()> {
    for (i, s) in res.samples.iter().enumerate() {
        if !(s.pos_err <= MAX_ERR && s.rot_err <= MAX_ERR) {
            return Err(ResolveError::Verification {
                index: i,
                t: s.t,
                reason: format!(
                    "tracking error on the true chain {:e} mm / {:e} rad",
                    s.pos_err, s.rot_err
                ),
            });
        }
        if !(s.sigma_min >= MIN_SIGMA_MIN) {
            return Err(ResolveError::Verification {
                index: i,
                t: s.t,
                reason: format!(
                    "sigma_min(J) on the true chain = {:e} < {MIN_SIGMA_MIN:e} at phi {:.6}: singular",
                    s.sigma_min, s.phi
                ),
            });
        }
    }
    let n = res.samples.len().max(1) as f64;
    let f = |f: fn(&ResolvedSample) -> f64| res.samples.iter().map(f);
    let sum: f64 = f(|s| s.manipulability).sum();
    let v = &mut res.verification;
    v.omega_min = f(|s| s.manipulability).fold(f64::INFINITY, f64::min);
    v.omega_max = f(|s| s.manipulability).fold(f64::NEG_INFINITY, f64::max);
    v.omega_mean = sum / n;
    v.min_sigma_min = f(|s| s.sigma_min).fold(f64::INFINITY, f64::min);
    if nominal_omega_sum > 0.0 {
        v.omega_fraction_of_max *= sum / nominal_omega_sum;
    }
    let (lo, hi) = crate::joints::unwrap_angles(f(|s| s.joints[1]))
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), t| {
            (lo.min(t), hi.max(t))
        });
    v.theta2_range = hi - lo;
    Ok(())
}
