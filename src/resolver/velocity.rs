//! The velocity-level baseline: resolved-rate control with the pseudo-inverse and a
//! null-space gradient step on the manipulability (Yoshikawa 1985),
//!
//! q̇ = J⁺·(ẋ_d + k_p·e) + (I − J⁺J)·k_ω·∇_q ω,
//!
//! integrated along the sampled trajectory. It needs no candidate grid and no look-ahead:
//! each step uses only the current joints and the desired pose and velocity, so it can run
//! on a stream of samples ([`VelocityTracker`]). The price is that nothing keeps the pose
//! exact: the integration error accumulates as drift, which the optional pose-error
//! feedback (gain k_p) holds down, and nothing looks ahead to the singular φ of the poses
//! to come — the ω gradient only climbs locally. [`super::Method::Velocity`] picks it;
//! the position method (candidates, DP, SQP; exact to 1e-9 mm) is the default.
//!
//! - J is the geometric Jacobian of [`crate::jacobian`] (rows ω then v of W, base frame), so
//!   ẋ_d = [ω_d; v_d]: v_d is the sample's position rate and ω_d its angular velocity in the
//!   base frame, as the trajectory computes it (for the `rpy_*` kinds, that of the RPY rates,
//!   ω = ṙ·Rz(y)Ry(p)x̂ + ṗ·Rz(y)ŷ + ẏ·ẑ: [`crate::trajectory::so3::rpy_angular_velocity`]).
//! - e = [log(R_d·Rᵀ); p_d − p] (rotation vector in the base frame, rad, from
//!   atan2(|skew|, (tr − 1)/2) so it stays accurate near 0; position, mm).
//! - J⁺ is the Moore-Penrose pseudo-inverse: with Jᵀ = QR (Householder), J⁺ = Q·R⁻ᵀ
//!   when J has full rank (|R_ii| > [`PINV_TOLERANCE`]·max|R_ii|); otherwise Jᵀ·(JJᵀ)⁺, with
//!   (JJᵀ)⁺ from the symmetric eigen-decomposition of the 6×6 Gram matrix and eigenvalues
//!   ≤ [`PINV_TOLERANCE`]²·λ_max dropped (truncated pseudo-inverse). Not nalgebra's SVD: with
//!   U and V requested it returns wrong singular values for some of these 6×7 Jacobians
//!   (nalgebra issues #983, #1211; seen on Case 3, where one bad J⁺ put a 7.7e-4 rad kink
//!   in the path).
//! - ∇_q ω by central differences (h = 1e-6 rad) of the closed-form ω
//!   ([`crate::jacobian::manipulability_closed_form`]); ω does not depend on θ1 and θ7, whose
//!   components are exactly 0.
//! - Integration ([`Integrator`]) from sample i to i+1 over Δt = t_{i+1} − t_i. Write
//!   f(q, i) = J⁺ẋ_d,i + (I − J⁺J)·k_ω∇ω (feed-forward and null-space rates at joints q for
//!   sample i) and b_i = J⁺(q_i)·k_p·e_i (feedback on the error measured at the step's start,
//!   as a controller would, applied once per step). Explicit Euler:
//!   q_{i+1} = q_i + Δt·(f(q_i, i) + b_i). Heun's RK2 (the default): predictor
//!   q̃ = q_i + Δt·(f(q_i, i) + b_i), then q_{i+1} = q_i + Δt/2·(f(q_i, i) + f(q̃, i+1)) + Δt·b_i.
//!   (Averaging the feedback too would feed the predictor's own O(Δt²) error back into the
//!   step, a bias larger than Heun's.) Without feedback the drift is the accumulated
//!   integration error; with k_p > 0 an error decays by about (1 − k_p·Δt) per step
//!   (keep k_p·Δt < 1).
//!
//! The start configuration is the one the position method's grid would offer first: the
//! admissible candidate of largest ω at sample 0 (same grid, margins and branch choice), or
//! IK at [`VelocitySettings::start_phi`] if set. The joints then move freely: the branch may
//! change along the path (counted in [`VelocityReport::branch_changes`]), and joint limits
//! are not enforced (violations counted in [`VelocityReport::limit_violations`]).

use super::candidates::{self, evaluate_cell, phi_grid, Cell};
use super::verify::summarize;
use super::SettingField;
use super::{cost, MethodReport, Resolution, ResolvedSample, ResolverSettings, Timings};
use crate::arm::Arm;
use crate::fk::fk;
use crate::ik::{recover, Branch, IkProblem};
use crate::jacobian::{manipulability_closed_form, sigma_min, singular_index};
use crate::joints::{unwrap_angles, wrap_to_pi, Joints};
use crate::pose::Pose;
use crate::resolver::error::{check_positive, ResolveError, Result};
use crate::singularity::SingularSet;
use crate::trajectory::Sample;
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use std::time::Instant;

mod rates;
use rates::rate_parts;

/// Relative rank tolerance of the pseudo-inverse (on |R_ii| of the QR of Jᵀ, and on the
/// singular values in the rank-deficient fallback).
pub const PINV_TOLERANCE: f64 = 1e-6;

/// How the joint rates are integrated between two samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Explicit Euler: one rate evaluation per step, at the step's start.
    Euler,
    /// Heun's method (RK2, trapezoidal predictor-corrector): two rate evaluations per step.
    Heun,
}

/// Settings of the velocity method.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VelocitySettings {
    /// k_p, 1/s: pose-error feedback (0 = open loop: pure integration of ẋ_d).
    pub feedback_gain: f64,
    /// k_ω, rad²/(mm³·s): gain of the null-space step along ∇_q ω (ω in mm³).
    pub null_space_gain: f64,
    /// Integration scheme.
    pub integrator: Integrator,
    /// φ of the start configuration (rad); `None`: the admissible candidate of largest ω at
    /// sample 0.
    pub start_phi: Option<f64>,
}

impl Default for VelocitySettings {
    /// k_p = 1 /s, k_ω = 1e-4 rad²/(mm³·s), Heun, start at the largest ω.
    ///
    /// The gains were chosen on Case 3 (ω ≈ 3·10⁴ mm³, Δt = 0.1 s; BENCHMARKS.md): with
    /// k_ω = 1e-4 the self-motion climbs to the local maximum of ω and follows it (mean ω
    /// slightly above the position method's, σ_min ≥ 0.59); k_ω = 1e-5 drifts slowly
    /// through two branch changes to σ_min ≈ 0.24; larger k_ω moves fast enough at the start
    /// to raise the integration error. k_p = 1 /s (k_p·Δt = 0.1) cuts the drift of Heun's
    /// method from ~2e-5 mm to ≤ 2e-6 mm there.
    fn default() -> Self {
        VelocitySettings {
            feedback_gain: 1.0,
            null_space_gain: 1e-4,
            integrator: Integrator::Heun,
            start_phi: None,
        }
    }
}

impl VelocitySettings {
    /// Check: gains finite and ≥ 0, `start_phi` finite. Errors name the field.
    pub fn validate(&self) -> Result<()> {
        check_positive(SettingField::FeedbackGain, self.feedback_gain, true)?;
        check_positive(SettingField::NullSpaceGain, self.null_space_gain, true)?;
        if let Some(p) = self.start_phi {
            if !p.is_finite() {
                return Err(ResolveError::setting(
                    SettingField::StartPhi,
                    p,
                    "must be finite",
                ));
            }
        }
        Ok(())
    }
}

/// What the velocity method did, besides the per-sample results.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VelocityReport {
    /// φ of the start configuration, rad.
    pub start_phi: f64,
    /// Branch of the start configuration.
    pub start_branch: Branch,
    /// Position error at the last sample, mm.
    pub final_pos_err: f64,
    /// Rotation error at the last sample, rad.
    pub final_rot_err: f64,
    /// Integration steps taken (samples − 1).
    pub steps: usize,
    /// How many times the branch (GK1, GK2, GK3) of the joints changed between samples.
    pub branch_changes: usize,
    /// Samples with a joint outside its limit (limits are not enforced).
    pub limit_violations: usize,
}

/// The desired twist [ω; v] of a sample (rad/s, mm/s), in the Jacobian's row order.
#[must_use]
pub fn sample_twist(s: &Sample) -> [f64; 6] {
    let (w, v) = (&s.angular_velocity, &s.linear_velocity);
    [w[0], w[1], w[2], v[0], v[1], v[2]]
}

/// The joint rates q̇ (rad/s) at joints `q` for the desired `target` pose and `twist`
/// [ω; v] (rad/s, mm/s): q̇ = J⁺(ẋ_d + k_p·e) + (I − J⁺J)·k_ω·∇ω.
///
/// ```
/// use redres::resolver::velocity::{joint_rates, VelocitySettings};
/// use redres::{fk, jacobian, Arm, Joints};
/// let arm = Arm::paper();
/// let q = Joints::try_new([0.1, 0.4, 0.9, 0.3, -0.6, 0.8, 0.2]).unwrap();
/// let target = fk::fk(&arm, &q);
/// let twist = [0.0, 0.0, 0.1, 1.0, -0.5, 0.2];
/// let qd = joint_rates(&arm, &q, &target, &twist, &VelocitySettings::default()).unwrap();
/// // J·q̇ reproduces the twist (the null-space part adds nothing to it).
/// let j = jacobian::jacobian(&arm, &q);
/// let x = j * nalgebra::SVector::<f64, 7>::from(qd);
/// for r in 0..6 {
///     assert!((x[r] - twist[r]).abs() < 1e-9);
/// }
/// ```
pub fn joint_rates(
    arm: &Arm,
    q: &Joints,
    target: &Pose,
    twist: &[f64; 6],
    settings: &VelocitySettings,
) -> Result<[f64; 7]> {
    let (ff, fb) = rate_parts(arm, q, target, twist, settings)?;
    Ok((ff + fb).into())
}

/// Streaming use: holds the current joints and advances them from one sample to the next.
///
/// ```
/// use redres::resolver::velocity::{VelocitySettings, VelocityTracker};
/// use redres::trajectory::{PathKind, Trajectory, Waypoint};
/// use redres::{fk, ik, Arm, Branch};
/// let arm = Arm::paper();
/// let w = |t, x| Waypoint { t, pose: [x, 10.0, 10.0, 0.6, 0.4, 1.2] };
/// let tr = Trajectory::new(PathKind::Linear, &[w(0.0, 30.0), w(10.0, 32.0)]).unwrap();
/// let samples = tr.sample(101).unwrap();
/// let q0 = ik::solve(&arm, &samples[0].pose, 0.3, Branch::ALL[0]).unwrap().joints;
/// let mut tracker = VelocityTracker::new(&arm, q0, VelocitySettings::default()).unwrap();
/// for pair in samples.windows(2) {
///     tracker.step(&pair[0], &pair[1]).unwrap();
/// }
/// let end = fk::fk(&arm, &tracker.joints());
/// assert!(end.position_error(&samples[100].pose) < 1e-3);
/// ```
#[derive(Debug, Clone)]
pub struct VelocityTracker {
    arm: Arm,
    settings: VelocitySettings,
    /// Current joints, unwrapped (continuous along the path).
    q: [f64; 7],
}

impl VelocityTracker {
    /// Start at `start` with `settings` (validated).
    pub fn new(arm: &Arm, start: Joints, settings: VelocitySettings) -> Result<Self> {
        settings.validate()?;
        Ok(VelocityTracker {
            arm: arm.clone(),
            settings,
            q: start.to_array(),
        })
    }

    /// The current joints, wrapped to (−π, π].
    #[must_use]
    pub fn joints(&self) -> Joints {
        Joints::new_unchecked(self.q).wrapped()
    }

    fn rates(&self, q: &[f64; 7], s: &Sample) -> Result<(SVector<f64, 7>, SVector<f64, 7>)> {
        rate_parts(
            &self.arm,
            &Joints::new_unchecked(*q),
            &s.pose,
            &sample_twist(s),
            &self.settings,
        )
    }

    /// Advance the joints from sample `from` (where they are now) to sample `to`, returning
    /// the new joints (wrapped). Fails if the rates are not finite.
    pub fn step(&mut self, from: &Sample, to: &Sample) -> Result<Joints> {
        let dt = to.t - from.t;
        let q = SVector::<f64, 7>::from(self.q);
        let (f1, b1) = self.rates(&self.q, from)?;
        let next = match self.settings.integrator {
            Integrator::Euler => q + (f1 + b1) * dt,
            Integrator::Heun => {
                let pred: [f64; 7] = (q + (f1 + b1) * dt).into();
                let (f2, _) = self.rates(&pred, to)?;
                q + (f1 + f2) * (0.5 * dt) + b1 * dt
            }
        };
        let next: [f64; 7] = next.into();
        if !next.iter().all(|v| v.is_finite()) {
            return Err(ResolveError::Integration {
                reason: "joints are not finite".into(),
            });
        }
        self.q = next;
        Ok(self.joints())
    }
}

/// The start configuration: (branch, φ, joints) of the admissible candidate of largest ω
/// at sample 0 (lowest grid index, then first branch, on ties), or at `start_phi`.
fn start_configuration(
    arm: &Arm,
    prob: &IkProblem,
    set: &SingularSet,
    settings: &ResolverSettings,
    sample: &Sample,
) -> Result<(Branch, f64, Joints)> {
    let phis = match settings.velocity.start_phi {
        Some(p) => vec![p],
        None => phi_grid(settings.grid),
    };
    let mut best: Option<(Branch, f64, [f64; 7], f64)> = None;
    let mut last = Cell::Infeasible;
    for b in settings.branch.branches(arm) {
        for &phi in &phis {
            let (cell, w, q) = evaluate_cell(arm, prob, set, settings, phi, b);
            last = cell;
            if cell == Cell::Admissible && best.as_ref().is_none_or(|x| w > x.3) {
                best = Some((b, phi, q, w));
            }
        }
    }
    let Some((b, phi, q, _)) = best else {
        return Err(match settings.velocity.start_phi {
            Some(p) => ResolveError::setting(
                SettingField::StartPhi,
                p,
                format!(
                    "not admissible at sample 0 on any branch ({} on the last)",
                    last.describe()
                ),
            ),
            None => ResolveError::NoAdmissiblePhi {
                index: 0,
                t: sample.t,
                reason: format!(
                    "velocity start: no admissible candidate among {} phi",
                    phis.len()
                ),
            },
        });
    };
    Ok((b, wrap_to_pi(phi), Joints::new_unchecked(q)))
}

/// Run the velocity method along `samples` (settings already validated by the caller,
/// [`super::resolve`]). `progress` is called once per integrated sample.
pub fn resolve(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<Resolution> {
    use rayon::prelude::*;
    let mut timings = Timings::default();
    let t = Instant::now();
    let (problems, singular) = candidates::prepare(arm, samples)?;
    timings.prepare = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let (branch, phi0, q0) =
        start_configuration(arm, &problems[0], &singular[0], settings, &samples[0])?;
    timings.candidates = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let mut tracker = VelocityTracker::new(arm, q0, settings.velocity)?;
    let mut joints = Vec::with_capacity(samples.len());
    joints.push(tracker.joints());
    progress();
    for (i, pair) in samples.windows(2).enumerate() {
        let q = tracker
            .step(&pair[0], &pair[1])
            .map_err(|e| ResolveError::Waypoint {
                index: i + 1,
                t: pair[1].t,
                source: Box::new(e),
            })?;
        joints.push(q);
        progress();
    }
    timings.integrate = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let rows: Vec<Result<(ResolvedSample, Branch)>> = joints
        .par_iter()
        .enumerate()
        .map(|(i, q)| {
            let pose = fk(arm, q);
            let rec = recover(arm, q).map_err(|e| ResolveError::Waypoint {
                index: i,
                t: samples[i].t,
                source: Box::new(e.into()),
            })?;
            let w = manipulability_closed_form(arm, q);
            Ok((
                ResolvedSample {
                    t: samples[i].t,
                    phi: rec.phi,
                    joints: q.to_array(),
                    manipulability: w,
                    singular_index: singular_index(w),
                    sigma_min: sigma_min(arm, q),
                    pos_err: pose.position_error(&samples[i].pose),
                    rot_err: pose.rotation_error(&samples[i].pose),
                    singular_distance: singular[i].distance(rec.phi, rec.branch),
                },
                rec.branch,
            ))
        })
        .collect();
    let mut out = Vec::with_capacity(rows.len());
    let mut branches = Vec::with_capacity(rows.len());
    for r in rows {
        let (s, b) = r?;
        out.push(s);
        branches.push(b);
    }
    let phi = unwrap_angles(out.iter().map(|s| s.phi));
    let verification = summarize(&out, &phi, f64::NAN);
    let q_all: Vec<[f64; 7]> = out.iter().map(|s| s.joints).collect();
    let omega: Vec<f64> = out.iter().map(|s| s.manipulability).collect();
    let omega_ref = omega.iter().copied().fold(0.0, f64::max);
    let costs = cost::evaluate(
        &settings.weights,
        &phi,
        &q_all,
        &omega,
        if omega_ref > 0.0 { omega_ref } else { 1.0 },
    );
    let last = out[out.len() - 1];
    let report = VelocityReport {
        start_phi: phi0,
        start_branch: branch,
        final_pos_err: last.pos_err,
        final_rot_err: last.rot_err,
        steps: samples.len() - 1,
        branch_changes: branches.windows(2).filter(|w| w[0] != w[1]).count(),
        limit_violations: joints.iter().filter(|q| !arm.within_limits(q)).count(),
    };
    timings.verify = t.elapsed().as_secs_f64();
    Ok(Resolution {
        branch,
        samples: out,
        costs,
        verification,
        timings,
        report: MethodReport::Velocity(report),
        clearance: None,
    })
}
