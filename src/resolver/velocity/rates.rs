//! The joint rates of the velocity method: pseudo-inverse, ω gradient, pose-error
//! feedback (see the parent module for the formulas).

use super::{VelocitySettings, PINV_TOLERANCE};
use crate::arm::Arm;
use crate::fk::fk;
use crate::jacobian::{jacobian, manipulability_closed_form, Jacobian};
use crate::joints::Joints;
use crate::pose::Pose;
use crate::resolver::error::{ResolveError, Result};
use nalgebra::{Matrix3, Matrix6, Rotation3, SMatrix, SVector, Vector3, Vector6};

/// Step of the central differences of ω, rad.
const GRADIENT_STEP: f64 = 1e-6;

/// The rotation vector (axis · angle) of a rotation matrix, accurate near angle 0, where
/// acos((tr − 1)/2) loses it (and is NaN when round-off puts the trace above 3).
fn rotation_vector(m: &Matrix3<f64>) -> Vector3<f64> {
    let (s, sin, cos) = crate::pose::rotation_sin_cos(m);
    if sin > 1e-9 || cos > 0.0 {
        let angle = sin.atan2(cos);
        if sin > 0.0 {
            s * (angle / sin)
        } else {
            Vector3::zeros()
        }
    } else {
        // Angle ≈ π: the skew part vanishes, take the axis from the symmetric part.
        Rotation3::from_matrix_unchecked(*m).scaled_axis()
    }
}

/// The Moore-Penrose pseudo-inverse of J (see the module docs): by QR when J has full rank,
/// else truncated through the Gram matrix.
fn pseudo_inverse(j: &Jacobian) -> SMatrix<f64, 7, 6> {
    let qr = j.transpose().qr();
    let r = qr.r();
    let diag = r.diagonal().map(f64::abs);
    if diag.min() > PINV_TOLERANCE * diag.max() {
        if let Some(r_inv) = r.solve_upper_triangular(&Matrix6::identity()) {
            return qr.q() * r_inv.transpose();
        }
    }
    let eig = (j * j.transpose()).symmetric_eigen();
    let lmax = eig.eigenvalues.max();
    let cut = PINV_TOLERANCE * PINV_TOLERANCE * lmax;
    let mut inv = Matrix6::<f64>::zeros();
    for k in 0..6 {
        let l = eig.eigenvalues[k];
        if l > cut {
            let v = eig.eigenvectors.column(k);
            inv += v * v.transpose() / l;
        }
    }
    j.transpose() * inv
}

/// ∇_q ω by central differences of the closed form (θ1, θ7 components are 0).
fn omega_gradient(arm: &Arm, q: &[f64; 7]) -> SVector<f64, 7> {
    let mut g = SVector::<f64, 7>::zeros();
    for j in 1..6 {
        let mut a = *q;
        let mut b = *q;
        a[j] += GRADIENT_STEP;
        b[j] -= GRADIENT_STEP;
        let wa = manipulability_closed_form(arm, &Joints::new_unchecked(a));
        let wb = manipulability_closed_form(arm, &Joints::new_unchecked(b));
        g[j] = (wa - wb) / (2.0 * GRADIENT_STEP);
    }
    g
}

/// The two parts of q̇ at joints `q`: the feed-forward and null-space rates
/// J⁺ẋ_d + (I − J⁺J)·k_ω∇ω, and the feedback J⁺·k_p·e.
pub(super) fn rate_parts(
    arm: &Arm,
    q: &Joints,
    target: &Pose,
    twist: &[f64; 6],
    settings: &VelocitySettings,
) -> Result<(SVector<f64, 7>, SVector<f64, 7>)> {
    let j = jacobian(arm, q);
    let pinv = pseudo_inverse(&j);
    let mut ff = pinv * Vector6::from(*twist);
    if settings.null_space_gain > 0.0 {
        let g = omega_gradient(arm, &q.to_array()) * settings.null_space_gain;
        ff += g - pinv * (j * g);
    }
    let kp = settings.feedback_gain;
    let fb = if kp > 0.0 {
        let pose = fk(arm, q);
        let e_rot = rotation_vector(&(target.rotation() * pose.rotation().transpose()));
        let e_pos = target.position() - pose.position();
        pinv * (Vector6::new(e_rot.x, e_rot.y, e_rot.z, e_pos.x, e_pos.y, e_pos.z) * kp)
    } else {
        SVector::<f64, 7>::zeros()
    };
    if ff.iter().chain(fb.iter()).all(|v| v.is_finite()) {
        Ok((ff, fb))
    } else {
        Err(ResolveError::Integration {
            reason: "joint rates are not finite".into(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_vector_agrees_with_nalgebra_and_survives_round_off() {
        for (i, axis) in [[1.0, 2.0, -0.5], [0.0, 0.0, 1.0], [-3.0, 0.1, 0.2]]
            .iter()
            .enumerate()
        {
            for angle in [1e-12, 1e-7, 0.3, 2.0, 3.1, std::f64::consts::PI - 1e-7] {
                let v = Vector3::from(*axis).normalize() * angle;
                let r = Rotation3::new(v);
                let got = rotation_vector(r.matrix());
                assert!(
                    (got - v).norm() < 1e-9 * angle.max(1.0),
                    "{i} {angle}: {got} vs {v}"
                );
            }
        }
        // Trace a hair above 3 (round-off): acos would give NaN.
        let m = Matrix3::identity() * (1.0 + 1e-15);
        assert_eq!(rotation_vector(&m), Vector3::zeros());
    }

    #[test]
    #[allow(clippy::approx_constant)] // 6.28: a spread of random angles, not 2π
    fn pseudo_inverse_satisfies_the_penrose_conditions() {
        let arm = Arm::paper();
        // The Case 3 configuration where nalgebra's SVD (with U, V) is wrong, random ones,
        // and singular ones (all zeros: s3 = s6 = 0; θ6 = 0 only).
        let mut qs = vec![
            [
                0.4479169491346348 - 0.00082575,
                2.124669543989069 + 0.0018219,
                -2.2130950104406493 - 0.0017514,
                0.8582565665261489 + 0.0011549,
                2.7571582949810045 + 0.0085034,
                1.0906101376455595 + 0.0014210,
                0.5325996894457556 + 0.0038136,
            ],
            [0.0; 7],
            [0.3, 0.7, -1.1, 0.4, 0.9, 0.0, 0.2],
        ];
        let mut x = 0.37f64;
        for _ in 0..200 {
            qs.push(std::array::from_fn(|_| {
                x = (x * 997.0 + 0.123).fract();
                (x - 0.5) * 6.28
            }));
        }
        for q in qs {
            let j = jacobian(&arm, &Joints::new_unchecked(q));
            let p = pseudo_inverse(&j);
            let scale = j.norm();
            assert!((j * p * j - j).norm() < 1e-10 * scale, "{q:?}");
            assert!((p * j * p - p).norm() < 1e-10 * p.norm().max(1.0), "{q:?}");
            assert!(((j * p).transpose() - j * p).norm() < 1e-10, "{q:?}");
            assert!(((p * j).transpose() - p * j).norm() < 1e-10, "{q:?}");
        }
    }
}
