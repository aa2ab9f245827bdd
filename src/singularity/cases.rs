//! The paper's Case 2 poses (§5.2; docs/CONVENTIONS.md, "Errata of the
//! paper"), also used by Case 3.

use crate::pose::Pose;
use nalgebra::{Matrix3, Rotation3, Vector3};

/// The printed approach vector of H_e1 (4 digits), before normalisation.
pub const PAPER_TYPE1_APPROACH: [f64; 3] = [-0.8250, -0.2750, -0.4937];
/// The printed orientation vector o of H_e1 (4 digits); not orthogonal to a (o·a = −0.349).
#[allow(clippy::approx_constant)] // 0.7071 is the paper's printed digit string, not 1/√2
pub const PAPER_TYPE1_ORIENTATION: [f64; 3] = [0.2236, -0.6708, 0.7071];
/// The position of X_e1, mm.
pub const PAPER_TYPE1_POSITION: [f64; 3] = [30.0, 10.0, 10.0];
/// X_e2 = [x, y, z, roll, pitch, yaw] (mm, rad).
pub const PAPER_X_E2: [f64; 6] = [30.0, 0.0, 10.0, 0.2, 0.3, 0.5];

/// The Type I pose X_e1 of Case 2 (docs/CONVENTIONS.md, "Errata of the paper"): W = (30, 10, 10) and the approach vector
/// a = normalise((−0.8250, −0.2750, −0.4937)); the printed H_e1 is not a rotation, so the
/// frame is completed orthonormally: o = the printed o made orthogonal to a by
/// Gram-Schmidt, n = o × a.
///
/// a lies in plane P exactly (p_x·a_y − p_y·a_x = 0, both ratios are 3), so the pose is
/// Type I singular at φ1 = 0.1988 (θ3 = 0, θ6 = 0); with the 4-digit a the circles of the
/// closed form miss tangency by 5.7e-5 mm.
///
/// The sign of a does not change the singular φ (E± = W ∓ d4·a covers both).
///
/// ```
/// use redres::singularity::paper_type1_pose;
/// let p = paper_type1_pose();
/// let r = p.rotation();
/// assert!((r.transpose() * r - nalgebra::Matrix3::identity()).norm() < 1e-12);
/// assert!((p.approach().x + 0.8250).abs() < 1e-4);
/// ```
#[must_use]
pub fn paper_type1_pose() -> Pose {
    let a = Vector3::from(PAPER_TYPE1_APPROACH).normalize();
    let o0 = Vector3::from(PAPER_TYPE1_ORIENTATION);
    let o = (o0 - a * o0.dot(&a)).normalize();
    let n = o.cross(&a);
    let r = Matrix3::from_columns(&[n, o, a]);
    Pose::new_unchecked(
        Rotation3::from_matrix_unchecked(r),
        Vector3::from(PAPER_TYPE1_POSITION),
    )
}

/// The Type II pose X_e2 = [30, 0, 10, 0.2, 0.3, 0.5] of Case 2: |SW| = 30 mm = d2 + d3 − d4
/// (and = −d2 + d3 + d4), singular at φ = 0 and φ = π.
///
/// ```
/// use redres::{Pose, singularity::{paper_type2_pose, PAPER_X_E2}};
/// assert_eq!(paper_type2_pose(), Pose::from_xyz_rpy(PAPER_X_E2).unwrap());
/// ```
#[must_use]
pub fn paper_type2_pose() -> Pose {
    let [x, y, z, roll, pitch, yaw] = PAPER_X_E2;
    Pose::new_unchecked(
        Rotation3::from_euler_angles(roll, pitch, yaw),
        Vector3::new(x, y, z),
    )
}
