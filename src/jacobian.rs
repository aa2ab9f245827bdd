//! Geometric Jacobian, manipulability ω, singular index λ and σ_min (paper §3.1, Eq. 49-50).
//!
//! Column i of the 6×7 Jacobian (vector cross-product method, the paper's Eq. 18) is
//! `[z_i ; z_i × (W − o_i)]`: rows 0-2 are the angular velocity of frame {7}, rows 3-5 the
//! linear velocity of W, both in the base frame. Angular rows are unitless, linear rows in
//! mm, so ω = √det(JJᵀ) is in mm³ (docs/CONVENTIONS.md, "Units and frames").

use crate::arm::Arm;
use crate::fk::frames;
use crate::joints::Joints;
use crate::vec2::cross;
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

/// Squared sines and cosines of θ5 and θ6.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WristSq {
    pub s5: f64,
    pub c5: f64,
    pub s6: f64,
    pub c6: f64,
}

/// ω from the planar geometry and the wrist angles — the closed form behind
/// [`manipulability_closed_form`]. Arguments are plane-P vectors (h, v) in mm:
/// `sa` = SA, `ae` = AE, `ew` = EW; `r` = horizontal reach of W (mm); and the squared sines
/// and cosines of θ5 and θ6.
#[inline]
#[must_use]
pub(crate) fn omega_planar(r: f64, sa: [f64; 2], ae: [f64; 2], ew: [f64; 2], w: WristSq) -> f64 {
    let WristSq {
        s5: s5_sq,
        c5: c5_sq,
        s6: s6_sq,
        c6: c6_sq,
    } = w;
    let aw = [ae[0] + ew[0], ae[1] + ew[1]];
    let sw = [sa[0] + aw[0], sa[1] + aw[1]];
    let (x1, x2, x3) = (cross(sw, aw), cross(sw, ew), cross(aw, ew));
    let d_l = x1 * x1 + x2 * x2 + x3 * x3;
    let t = cross(sa, ae);
    let wrist = s5_sq * (1.0 + c6_sq) + s6_sq * c5_sq;
    let w2 = r * r * (s6_sq * d_l + t * t * wrist);
    w2.max(0.0).sqrt()
}

/// Manipulability ω in closed form, from the joint angles (no Jacobian, no determinant).
///
/// Writing J in the basis (u, z₀, k) of plane P — u towards W, k = u × z₀ — and expanding
/// det(JJᵀ) by Cauchy–Binet (the only linear velocity normal to P is joint 1's, −r·k; the
/// wrist columns have no linear part) gives
///
/// ω² = r² · [ s6² · D + (d2·d3·s3)² · (s5²·(1 + c6²) + s6²·c5²) ],
///
/// with r = |d2·c2 + d3·c23 + d4·s234| the horizontal reach of W and
/// D = Σ_{i<j} (p_i × p_j)² over p ∈ {SW, AW, EW} (in-plane cross products). It vanishes
/// exactly on the paper's four conditions: r = 0 (3); s6 = 0 with s3 = 0 (1) or s5 = 0 (2);
/// D = 0, i.e. S, A, E, W collinear (4). Tested against [`manipulability`].
///
/// ```
/// use redres::{Arm, Joints, jacobian};
/// let arm = Arm::paper();
/// let q = Joints::try_new([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]).unwrap();
/// let a = jacobian::manipulability_closed_form(&arm, &q);
/// let b = jacobian::manipulability(&arm, &q);
/// assert!((a - b).abs() < 1e-9 * b);
/// ```
#[must_use]
pub fn manipulability_closed_form(arm: &Arm, q: &Joints) -> f64 {
    let g = arm.geometry();
    let (t2, t3, t4) = (q.as_vector()[1], q.as_vector()[2], q.as_vector()[3]);
    let (s2, c2) = t2.sin_cos();
    let (s23, c23) = (t2 + t3).sin_cos();
    let (s234, c234) = (t2 + t3 + t4).sin_cos();
    let sa = [g.d2() * c2, g.d2() * s2];
    let ae = [g.d3() * c23, g.d3() * s23];
    let ew = [g.d4() * s234, -g.d4() * c234];
    let r = sa[0] + ae[0] + ew[0];
    let (s5, c5) = q.as_vector()[4].sin_cos();
    let (s6, c6) = q.as_vector()[5].sin_cos();
    let w = WristSq {
        s5: s5 * s5,
        c5: c5 * c5,
        s6: s6 * s6,
        c6: c6 * c6,
    };
    omega_planar(r, sa, ae, ew, w)
}
