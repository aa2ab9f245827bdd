//! Cost terms shared by the DP, the QP and the final report.
//!
//! With N samples, normalised time s = i/(N−1) and Δs = 1/(N−1), every term approximates
//! an integral over s ∈ [0, 1], so the weights are unitless and do not change meaning with
//! the sample count:
//!
//! - manipulability: J_ω = −(1/N)·Σ_i ω_i / ω_ref, minus the mean of ω/ω_ref (ω_ref = the
//!   largest admissible ω of the candidate grid(s), so −1 ≤ J_ω ≤ 0 on the grid);
//! - joint travel ("shortest trip"): J_q = Σ_i Σ_j W_j (Δθ_ij / Δs)²·Δs = (N−1)·Σ Σ W_j Δθ_ij²;
//! - hold θ2: J_2 = (N−1)·Σ_i Δθ_i2²;
//! - smoothness: J_φ = Σ_i (Δ²φ_i / Δs²)²·Δs = (N−1)³·Σ_i (Δ²φ_i)².
//!
//! Joint differences are wrapped to (−π, π]. The total is
//! w_ω·J_ω + w_q·J_q + w_2·J_2 + w_φ·J_φ.

use super::SettingField;
use crate::joints::wrap_to_pi;
use crate::resolver::error::{check_positive, ResolveError, Result};
use serde::{Deserialize, Serialize};

/// Weights of the cost terms (unitless, ≥ 0, not all zero).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weights {
    /// w_ω: reward for manipulability.
    pub manipulability: f64,
    /// w_q: joint travel.
    pub travel: f64,
    /// W_j: per-joint weights inside the travel term.
    pub joint_weights: [f64; 7],
    /// w_2: keeping θ2 still.
    pub theta2_hold: f64,
    /// w_φ: smoothness of φ(t) (second differences; first differences in the DP).
    pub smoothness: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            manipulability: 1.0,
            travel: 1.0,
            joint_weights: [1.0; 7],
            theta2_hold: 0.0,
            smoothness: 1e-4,
        }
    }
}

impl Weights {
    /// Check: all finite and ≥ 0, and at least one of the four term weights > 0. Errors
    /// name the field (`Weights::travel`, `Weights::joint_weights[j]`).
    pub fn validate(&self) -> Result<()> {
        let named = [
            (SettingField::WeightManipulability, self.manipulability),
            (SettingField::WeightTravel, self.travel),
            (SettingField::WeightTheta2Hold, self.theta2_hold),
            (SettingField::WeightSmoothness, self.smoothness),
        ];
        for (field, v) in named {
            check_positive(field, v, true)?;
        }
        for (j, &v) in self.joint_weights.iter().enumerate() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ResolveError::InvalidSetting {
                    field: SettingField::JointWeights,
                    index: Some(j),
                    value: v,
                    expected: "must be finite and ≥ 0".into(),
                });
            }
        }
        if named.iter().all(|(_, v)| *v == 0.0) {
            return Err(ResolveError::AllWeightsZero);
        }
        Ok(())
    }
}

/// The value of each cost term (unweighted) and the weighted total.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct CostTerms {
    /// J_ω (≤ 0).
    pub manipulability: f64,
    /// J_q.
    pub travel: f64,
    /// J_2.
    pub theta2_hold: f64,
    /// J_φ.
    pub smoothness: f64,
    /// Σ w·J.
    pub total: f64,
}

/// Weighted joint-travel + θ2-hold cost of one step between two joint vectors,
/// w_q Σ_j W_j Δθ_j² + w_2 Δθ_2², before the (N−1) factor (which the caller applies).
#[inline]
pub(crate) fn step_cost(w: &Weights, a: &[f64; 7], b: &[f64; 7]) -> f64 {
    let (travel, hold) = step_terms(w, a, b);
    w.travel * travel + w.theta2_hold * hold
}

/// The unweighted step terms (Σ_j W_j Δθ_j², Δθ_2²), joint differences wrapped.
#[inline]
fn step_terms(w: &Weights, a: &[f64; 7], b: &[f64; 7]) -> (f64, f64) {
    let mut travel = 0.0;
    for j in 0..7 {
        let d = wrap_to_pi(b[j] - a[j]);
        travel += w.joint_weights[j] * d * d;
    }
    let d2 = wrap_to_pi(b[1] - a[1]);
    (travel, d2 * d2)
}

/// All terms for a path: `phi` unwrapped, `joints`, `omega` per sample.
pub(crate) fn evaluate(
    w: &Weights,
    phi: &[f64],
    joints: &[[f64; 7]],
    omega: &[f64],
    omega_ref: f64,
) -> CostTerms {
    evaluate_normalised(w, phi, joints, omega, omega_ref, phi.len())
}

/// [`evaluate_normalised`] plus a terminal term: the last sample's ω counted `terminal`
/// more times in J_ω (the online method's window: that ω held for the samples still to
/// come). `terminal = 0` is [`evaluate_normalised`], to the bit.
pub(crate) fn evaluate_window(
    w: &Weights,
    phi: &[f64],
    joints: &[[f64; 7]],
    omega: &[f64],
    omega_ref: f64,
    n_ref: usize,
    terminal: f64,
) -> CostTerms {
    let mut terms = evaluate_normalised(w, phi, joints, omega, omega_ref, n_ref);
    if terminal > 0.0 && n_ref >= 2 && phi.len() >= 2 {
        if let Some(last) = omega.last() {
            let extra = -terminal * last / omega_ref / n_ref as f64;
            terms.manipulability += extra;
            terms.total += w.manipulability * extra;
        }
    }
    terms
}

/// [`evaluate`] with the factors of an `n_ref`-sample path (1/N, N−1, (N−1)³): a window
/// of the online method is costed as a part of the whole trajectory.
pub(crate) fn evaluate_normalised(
    w: &Weights,
    phi: &[f64],
    joints: &[[f64; 7]],
    omega: &[f64],
    omega_ref: f64,
    n_ref: usize,
) -> CostTerms {
    let n = phi.len();
    if n < 2 || n_ref < 2 {
        return CostTerms::default();
    }
    let scale = (n_ref - 1) as f64;
    let manip = -omega.iter().sum::<f64>() / omega_ref / n_ref as f64;
    let (mut travel, mut hold) = (0.0, 0.0);
    for pair in joints.windows(2) {
        let (t, h) = step_terms(w, &pair[0], &pair[1]);
        travel += t;
        hold += h;
    }
    let mut smooth = 0.0;
    for i in 1..n.saturating_sub(1) {
        let d = phi[i + 1] - 2.0 * phi[i] + phi[i - 1];
        smooth += d * d;
    }
    let terms = CostTerms {
        manipulability: manip,
        travel: travel * scale,
        theta2_hold: hold * scale,
        smoothness: smooth * scale * scale * scale,
        total: 0.0,
    };
    CostTerms {
        total: w.manipulability * terms.manipulability
            + w.travel * terms.travel
            + w.theta2_hold * terms.theta2_hold
            + w.smoothness * terms.smoothness,
        ..terms
    }
}
