//! Rotations as a Lie group: exponential and logarithm, the left Jacobian, the shortest
//! rotation between two orientations (slerp) and the angular velocity of RPY rates.
//!
//! Rotation vectors `v` (axis · angle, rad) act on the right of a base rotation or alone:
//! `exp(v)` is the rotation by |v| about v/|v|. For R(t) = R_b · exp(v(t)) the angular
//! velocity in the world (base) frame is ω = R_b · J_l(v) · v̇, with J_l the left Jacobian
//! of SO(3) ([`left_jacobian`]).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Two orientations whose relative rotation is closer than this (rad) to a half turn (π)
/// have no well-defined shortest rotation between them: input noise of this size can flip
/// its direction. Paths refuse such a pair ([`super::TrajectoryError::HalfTurn`]) rather
/// than pick one of the two directions silently.
pub const HALF_TURN_TOLERANCE: f64 = 1e-6;

/// Below this angle (rad) the Rodrigues coefficients are evaluated by their Taylor series
/// (the closed forms lose digits to cancellation there; the series error is < 1e-17).
const SERIES_BELOW: f64 = 1e-2;

/// The skew-symmetric matrix skew(v) with skew(v) u = v × u.
#[must_use]
pub fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// sin θ / θ, (1 − cos θ)/θ², (θ − sin θ)/θ³, accurate for every θ ≥ 0.
fn rodrigues_coefficients(theta: f64) -> (f64, f64, f64) {
    if theta < SERIES_BELOW {
        let t2 = theta * theta;
        (
            1.0 - t2 / 6.0 + t2 * t2 / 120.0,
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0,
        )
    } else {
        let (s, c) = theta.sin_cos();
        let t2 = theta * theta;
        (s / theta, (1.0 - c) / t2, (theta - s) / (t2 * theta))
    }
}

/// exp(skew(v)) = I + (sin θ/θ)skew(v) + ((1 − cos θ)/θ²)skew(v)², θ = |v| (Rodrigues).
///
/// ```
/// use nalgebra::Vector3;
/// use redres::trajectory::so3;
/// let r = so3::exp(&Vector3::new(0.0, 0.0, 0.5));
/// assert!((r.angle() - 0.5).abs() < 1e-15);
/// assert!((so3::log(&r) - Vector3::new(0.0, 0.0, 0.5)).norm() < 1e-15);
/// ```
#[must_use]
pub fn exp(v: &Vector3<f64>) -> Rotation3<f64> {
    let (a, b, _) = rodrigues_coefficients(v.norm());
    let k = hat(v);
    Rotation3::from_matrix_unchecked(Matrix3::identity() + k * a + k * k * b)
}

/// The principal rotation vector of `r`: angle in [0, π], accurate near 0 and near π
/// (taken from the unit quaternion, angle = 2·atan2(|q_v|, |q_w|)).
#[must_use]
pub fn log(r: &Rotation3<f64>) -> Vector3<f64> {
    quaternion_log(&UnitQuaternion::from_rotation_matrix(r))
}

/// The principal rotation vector of a unit quaternion (the hemisphere w ≥ 0).
pub(crate) fn quaternion_log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    if s == 0.0 {
        return Vector3::zeros();
    }
    v * (2.0 * s.atan2(w) / s)
}

/// The left Jacobian of SO(3): d/dt exp(skew(v)) · exp(skew(v))ᵀ = skew(J_l(v) v̇), with
/// J_l(v) = I + ((1 − cos θ)/θ²)skew(v) + ((θ − sin θ)/θ³)skew(v)².
#[must_use]
pub fn left_jacobian(v: &Vector3<f64>) -> Matrix3<f64> {
    let (_, b, c) = rodrigues_coefficients(v.norm());
    let k = hat(v);
    Matrix3::identity() + k * b + k * k * c
}

/// The rotation vector of the shortest rotation from `a` to `b`, in `a`'s frame
/// (b = a · exp(v), |v| ≤ π); `None` when the two are a half turn apart within
/// [`HALF_TURN_TOLERANCE`] (the shortest rotation is then ambiguous).
#[must_use]
pub fn shortest_step(a: &Rotation3<f64>, b: &Rotation3<f64>) -> Option<Vector3<f64>> {
    let v = log(&(a.inverse() * b));
    if v.norm() > std::f64::consts::PI - HALF_TURN_TOLERANCE {
        None
    } else {
        Some(v)
    }
}

/// Spherical linear interpolation from `a` (u = 0) to `b` (u = 1) along the shortest
/// rotation, by nalgebra's `try_slerp` (never the panicking `slerp`). `try_slerp` declines
/// only when the two quaternions coincide to round-off (its sin(half-angle) is 0); the
/// rotation is then `a · exp(u·step)` with `step` from [`shortest_step`], which is the
/// same curve. Callers check the half-turn case with [`shortest_step`] first.
#[must_use]
pub fn slerp(
    a: &Rotation3<f64>,
    b: &Rotation3<f64>,
    step: &Vector3<f64>,
    u: f64,
) -> Rotation3<f64> {
    match a.try_slerp(b, u, 0.0) {
        Some(r) => r,
        None => a * exp(&(step * u)),
    }
}

/// Angular velocity (base frame, rad/s) of R = Rz(yaw)·Ry(pitch)·Rx(roll) moving at the
/// given roll, pitch and yaw rates.
///
/// ```
/// use redres::trajectory::so3::rpy_angular_velocity;
/// // A pure yaw rate is a rotation about base z whatever the roll and pitch.
/// assert_eq!(rpy_angular_velocity([0.3, 0.2, -1.0], [0.0, 0.0, 2.0]), [0.0, 0.0, 2.0]);
/// ```
#[must_use]
pub fn rpy_angular_velocity(rpy: [f64; 3], rates: [f64; 3]) -> [f64; 3] {
    let [_, pitch, yaw] = rpy;
    let [dr, dp, dy] = rates;
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    [
        dr * cy * cp - dp * sy,
        dr * sy * cp + dp * cy,
        -dr * sp + dy,
    ]
}

/// `angle` + 2πk closest to `reference`.
#[must_use]
pub(crate) fn unwrap_near(angle: f64, reference: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    angle + tau * ((reference - angle) / tau).round()
}

/// The representative of the rotation `exp(v)` (v principal) among v̂·(|v| + 2πk) closest
/// to `reference`, so that successive rotation vectors of a path stay continuous.
#[must_use]
pub(crate) fn unwrap_rotation_vector(v: &Vector3<f64>, reference: &Vector3<f64>) -> Vector3<f64> {
    let tau = std::f64::consts::TAU;
    let theta = v.norm();
    if theta == 0.0 {
        // The identity: 2πk along the reference's own direction.
        let r = reference.norm();
        if r == 0.0 {
            return Vector3::zeros();
        }
        return reference * (tau * (r / tau).round() / r);
    }
    let axis = v / theta;
    let k = ((axis.dot(reference) - theta) / tau).round();
    axis * (theta + tau * k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_log_round_trip_and_jacobian() {
        for v in [
            Vector3::new(1e-9, -2e-9, 0.0),
            Vector3::new(3e-3, 1e-3, -2e-3),
            Vector3::new(0.4, -1.1, 0.7),
            Vector3::new(0.0, 3.1, 0.0),
        ] {
            assert!((log(&exp(&v)) - v).norm() < 1e-14, "{v:?}");
            let nal = Rotation3::from_scaled_axis(v);
            assert!((exp(&v).matrix() - nal.matrix()).norm() < 1e-15);
            // J_l by central differences of exp.
            let h = 1e-6;
            let dir = Vector3::new(0.3, -0.2, 0.9);
            let d = (exp(&(v + dir * h)).matrix() - exp(&(v - dir * h)).matrix()) / (2.0 * h)
                * exp(&v).matrix().transpose();
            let w = Vector3::new(d[(2, 1)], d[(0, 2)], d[(1, 0)]);
            assert!((w - left_jacobian(&v) * dir).norm() < 1e-8);
        }
    }

    #[test]
    fn unwrap_keeps_the_rotation_and_the_continuity() {
        let v = Vector3::new(0.0, 0.0, -3.0);
        let r = Vector3::new(0.0, 0.0, 3.2);
        let u = unwrap_rotation_vector(&v, &r);
        assert!((u.z - (std::f64::consts::TAU - 3.0)).abs() < 1e-15);
        assert!((exp(&u).matrix() - exp(&v).matrix()).norm() < 1e-14);
        assert!((unwrap_near(-3.0, 3.0) - (std::f64::consts::TAU - 3.0)).abs() < 1e-15);
    }
}
