//! End-effector poses: a checked rotation plus the wrist-centre position W.
//!
//! The pose vector is `[x, y, z, roll, pitch, yaw]` (mm, rad) with
//! R = Rz(yaw) · Ry(pitch) · Rx(roll): roll about the base x axis first, then pitch about
//! the base y axis, then yaw about the base z axis (docs/CONVENTIONS.md, "Pose vector").

use crate::error::kinematics::{check_all_finite, KinematicsError, Result};
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Serialize;

/// Orthonormality tolerance for rotation matrices given by a caller: ‖RᵀR − I‖_F ≤ this.
pub const ROTATION_TOLERANCE: f64 = 1e-6;

/// Roll, pitch, yaw (rad), applied in that order about the fixed base axes x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rpy {
    /// Rotation about base x, applied first.
    pub roll: f64,
    /// Rotation about base y, applied second.
    pub pitch: f64,
    /// Rotation about base z, applied last.
    pub yaw: f64,
}

/// A pose of the end-effector: orientation R of frame {7} and position of W, base frame.
///
/// The rotation is a proper orthonormal matrix by construction.
///
/// ```
/// use redres::Pose;
/// // x, y, z in mm, then roll, pitch, yaw in rad: R = Rz(yaw)·Ry(pitch)·Rx(roll).
/// let p = Pose::from_xyz_rpy([30.0, 0.0, 10.0, 0.2, 0.3, 0.5]).unwrap();
/// assert_eq!(p.position().x, 30.0);
/// let rpy = p.rpy();
/// assert!((rpy.roll - 0.2).abs() < 1e-12 && (rpy.yaw - 0.5).abs() < 1e-12);
/// // A rotation matrix that is not one is an error, not a silent fix.
/// assert!(Pose::from_slice(&[1., 0., 0., 0., 1., 0., 0., 0., 1.1, 40., 10., 10.]).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pose {
    rotation: Rotation3<f64>,
    position: Vector3<f64>,
}

impl Pose {
    /// From `[x, y, z, roll, pitch, yaw]`; rejects non-finite numbers (naming the index).
    ///
    /// ```
    /// use redres::Pose;
    /// let p = Pose::from_xyz_rpy([30.0, 0.0, 10.0, 0.2, 0.3, 0.5]).unwrap();
    /// let r = p.rotation();
    /// assert!((r[(0, 0)] - 0.8384).abs() < 1e-4);
    /// assert!((r[(0, 1)] + 0.4183).abs() < 1e-4);
    /// let back = p.to_xyz_rpy();
    /// assert!((back[4] - 0.3).abs() < 1e-12);
    /// ```
    pub fn from_xyz_rpy(v: [f64; 6]) -> Result<Self> {
        check_all_finite("pose", &v)?;
        Ok(Pose {
            rotation: Rotation3::from_euler_angles(v[3], v[4], v[5]),
            position: Vector3::new(v[0], v[1], v[2]),
        })
    }

    /// From a rotation matrix and a position. The matrix must be orthonormal within
    /// [`ROTATION_TOLERANCE`] (Frobenius norm of RᵀR − I) and have det > 0; it is never
    /// projected onto a rotation.
    ///
    /// ```
    /// use redres::Pose;
    /// use nalgebra::{Matrix3, Vector3};
    /// let ok = Pose::try_from_matrix(Matrix3::identity(), Vector3::new(40.0, 10.0, 10.0));
    /// assert!(ok.is_ok());
    /// let skew = Matrix3::new(1.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    /// assert!(Pose::try_from_matrix(skew, Vector3::zeros()).is_err());
    /// ```
    pub fn try_from_matrix(r: Matrix3<f64>, p: Vector3<f64>) -> Result<Self> {
        check_all_finite("rotation", r.as_slice())?;
        check_all_finite("position", p.as_slice())?;
        let deviation = (r.transpose() * r - Matrix3::identity()).norm();
        let det = r.determinant();
        if !(deviation <= ROTATION_TOLERANCE) || !(det > 0.0) {
            return Err(KinematicsError::NotARotation {
                deviation,
                det,
                tolerance: ROTATION_TOLERANCE,
            });
        }
        Ok(Pose {
            rotation: Rotation3::from_matrix_unchecked(r),
            position: p,
        })
    }

    /// From 6 numbers (`x,y,z,roll,pitch,yaw`) or 12 (row-major 3×3 rotation, then `x,y,z`).
    pub fn from_slice(v: &[f64]) -> Result<Self> {
        match v.len() {
            6 => {
                let mut a = [0.0; 6];
                a.copy_from_slice(v);
                Self::from_xyz_rpy(a)
            }
            12 => {
                check_all_finite("pose", v)?;
                let r = Matrix3::from_row_slice(&v[..9]);
                Self::try_from_matrix(r, Vector3::new(v[9], v[10], v[11]))
            }
            n => Err(KinematicsError::WrongCount {
                what: "pose",
                expected: "6 (x,y,z,roll,pitch,yaw) or 12 (rotation row-major, then x,y,z)",
                got: n,
            }),
        }
    }

    /// Built by the crate from a rotation it computed (FK): no check.
    pub(crate) fn new_unchecked(rotation: Rotation3<f64>, position: Vector3<f64>) -> Self {
        Pose { rotation, position }
    }

    /// The orientation matrix R (columns n, o, a).
    #[must_use]
    pub fn rotation(&self) -> &Matrix3<f64> {
        self.rotation.matrix()
    }

    /// The orientation as a nalgebra rotation.
    #[must_use]
    pub fn rotation3(&self) -> &Rotation3<f64> {
        &self.rotation
    }

    /// The wrist-centre position W, mm.
    #[must_use]
    pub fn position(&self) -> &Vector3<f64> {
        &self.position
    }

    /// The approach vector a (third column of R).
    #[must_use]
    pub fn approach(&self) -> Vector3<f64> {
        self.rotation.matrix().column(2).into_owned()
    }

    /// Roll, pitch, yaw of the rotation (pitch in [−π/2, π/2]).
    #[must_use]
    pub fn rpy(&self) -> Rpy {
        let (roll, pitch, yaw) = self.rotation.euler_angles();
        Rpy { roll, pitch, yaw }
    }

    /// `[x, y, z, roll, pitch, yaw]`.
    #[must_use]
    pub fn to_xyz_rpy(&self) -> [f64; 6] {
        let e = self.rpy();
        let p = self.position;
        [p.x, p.y, p.z, e.roll, e.pitch, e.yaw]
    }

    /// Distance between the positions, mm.
    #[must_use]
    pub fn position_error(&self, other: &Pose) -> f64 {
        (self.position - other.position).norm()
    }

    /// Angle of the relative rotation R₁ᵀR₂, rad (accurate near 0).
    #[must_use]
    pub fn rotation_error(&self, other: &Pose) -> f64 {
        let d = self.rotation.matrix().transpose() * other.rotation.matrix();
        let (_, s, c) = rotation_sin_cos(&d);
        s.atan2(c)
    }
}

/// The rotation angle θ of a rotation matrix through its parts: (axis·sin θ from the skew
/// part, sin θ = its norm, cos θ = (tr − 1)/2). θ = atan2(sin, cos) stays accurate near 0,
/// where acos((tr − 1)/2) loses it (and is NaN when round-off puts the trace above 3).
pub(crate) fn rotation_sin_cos(m: &Matrix3<f64>) -> (Vector3<f64>, f64, f64) {
    let skew = Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5;
    (skew, skew.norm(), (m.trace() - 1.0) * 0.5)
}
