//! Geometric Jacobian, manipulability ω, singular index λ and σ_min (paper §3.1, Eq. 49-50).
//!
//! Column i of the 6×7 Jacobian (vector cross-product method, the paper's Eq. 18) is
//! `[z_i ; z_i × (W − o_i)]`: rows 0-2 are the angular velocity of frame {7}, rows 3-5 the
//! linear velocity of W, both in the base frame. Angular rows are unitless, linear rows in
//! mm, so ω = √det(JJᵀ) is in mm³ (SPEC.md §1).

use crate::arm::Arm;
use crate::fk::frames;
use crate::joints::Joints;
use nalgebra::{Matrix3, Matrix6, SMatrix};

/// A 6×7 Jacobian.
pub type Jacobian = SMatrix<f64, 6, 7>;

/// The geometric Jacobian in the base frame (rows ω then v of W).
///
/// ```
/// use redres::{Arm, Joints, jacobian::jacobian};
/// let arm = Arm::paper();
/// let q = Joints::try_new([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]).unwrap();
/// let j = jacobian(&arm, &q);
/// // Joint 1 turns about the base z axis.
/// assert!((j[(2, 0)] - 1.0).abs() < 1e-12);
/// ```
#[must_use]
pub fn jacobian(arm: &Arm, q: &Joints) -> Jacobian {
    let f = frames(arm, q);
    let w = f[6].origin;
    let mut j = Jacobian::zeros();
    for (i, fr) in f.iter().enumerate() {
        let z = fr.z();
        let v = z.cross(&(w - fr.origin));
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&z);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&v);
    }
    j
}

/// The Jacobian expressed in frame {5} (both blocks rotated by R₀₅ᵀ), as the paper's
/// Eq. (19) does. Same singular values as [`jacobian`].
#[must_use]
pub fn jacobian_in_frame5(arm: &Arm, q: &Joints) -> Jacobian {
    let f = frames(arm, q);
    let r5t: Matrix3<f64> = f[4].rotation.transpose();
    let j = jacobian(arm, q);
    let mut out = Jacobian::zeros();
    out.fixed_view_mut::<3, 7>(0, 0)
        .copy_from(&(r5t * j.fixed_view::<3, 7>(0, 0)));
    out.fixed_view_mut::<3, 7>(3, 0)
        .copy_from(&(r5t * j.fixed_view::<3, 7>(3, 0)));
    out
}

/// Manipulability ω = √det(JJᵀ), mm³ (Yoshikawa; the paper's Eq. 49 with its root restored).
///
/// det(JJᵀ) is computed by LU of the 6×6 Gram matrix and clamped at 0 against
/// round-off.
#[must_use]
pub fn manipulability_of(j: &Jacobian) -> f64 {
    let g: Matrix6<f64> = j * j.transpose();
    g.determinant().max(0.0).sqrt()
}

/// Manipulability ω at `q`, mm³.
///
/// ```
/// use redres::{Arm, Joints, jacobian};
/// let arm = Arm::paper();
/// let q = Joints::try_new([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]).unwrap();
/// let w = jacobian::manipulability(&arm, &q);
/// let s = jacobian::jacobian(&arm, &q).singular_values();
/// assert!((w - s.iter().product::<f64>()).abs() < 1e-9 * w);
/// ```
#[must_use]
pub fn manipulability(arm: &Arm, q: &Joints) -> f64 {
    manipulability_of(&jacobian(arm, q))
}

/// Singular index λ = 1/(ω + 1) (the paper's Eq. 50): near 0 far from singularities, 1 at one.
#[must_use]
pub fn singular_index(omega: f64) -> f64 {
    1.0 / (omega + 1.0)
}

/// Smallest singular value σ_min of J (by SVD, accurate to ~1e-14·σ_max).
#[must_use]
pub fn sigma_min_of(j: &Jacobian) -> f64 {
    j.singular_values().min()
}

/// Smallest singular value of the Jacobian at `q`.
#[must_use]
pub fn sigma_min(arm: &Arm, q: &Joints) -> f64 {
    sigma_min_of(&jacobian(arm, q))
}

/// ω, λ and σ_min together, sharing one Jacobian.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Dexterity {
    /// ω = √det(JJᵀ), mm³.
    pub manipulability: f64,
    /// λ = 1/(ω + 1).
    pub singular_index: f64,
    /// σ_min(J).
    pub sigma_min: f64,
}

/// [`Dexterity`] at `q`.
#[must_use]
pub fn dexterity(arm: &Arm, q: &Joints) -> Dexterity {
    let j = jacobian(arm, q);
    let w = manipulability_of(&j);
    Dexterity {
        manipulability: w,
        singular_index: singular_index(w),
        sigma_min: sigma_min_of(&j),
    }
}
