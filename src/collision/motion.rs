//! How an obstacle moves: not at all, at a constant linear and angular velocity, or through
//! a pose per waypoint of the path, interpolated as the path's poses are.
//!
//! A motion is a rigid *displacement* of the obstacle from its placement as given, a
//! function of the sample time t: a translation p(t) of its reference point c (a sphere's
//! or a box's centre, the midpoint of a capsule's or a cylinder's a–b, a half-space's
//! point) and a rotation R(t) about it, so every point x of the obstacle as given is at
//! c + p(t) + R(t)·(x − c) ([`Shape::displaced`]).
//!
//! - [`Motion::Static`]: p = 0, R = I.
//! - [`Motion::velocity`]: p(t) = v·(t − t₀), R(t) = exp(ω·(t − t₀)), t₀ the path's first
//!   time: the obstacle is as given at the path's start.
//! - [`Motion::poses`]: one displacement `[x, y, z, roll, pitch, yaw]` per waypoint of the
//!   path (R = Rz(yaw)·Ry(pitch)·Rx(roll), as for a pose), interpolated in time by a
//!   trajectory of the path's own kind, knot times and time law: the obstacle is at its
//!   k-th displacement exactly when the path is at its k-th waypoint, and between them
//!   moves as the path's poses do (straight lines and slerp for `linear`, the same splines
//!   for the others; under `rest_to_rest` it starts and stops with the path).

use super::{CollisionError, Shape};
use crate::trajectory::{so3, Trajectory, Waypoint};
use nalgebra::{Rotation3, Vector3};

/// How an obstacle moves with time (module docs).
///
/// ```
/// use nalgebra::Vector3;
/// use redres::collision::{Motion, Obstacle, Shape};
/// let ball = Shape::Sphere { center: Vector3::new(20.0, 0.0, 10.0), radius: 2.0 };
/// // 1 mm/s along y from t = 0 s.
/// let m = Motion::velocity(Vector3::new(0.0, 1.0, 0.0), Vector3::zeros(), 0.0).unwrap();
/// let o = Obstacle::new(ball).unwrap().with_motion(m);
/// let Shape::Sphere { center, .. } = *o.at(5.0).unwrap().shape() else { unreachable!() };
/// assert_eq!(center, Vector3::new(20.0, 5.0, 10.0));
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub enum Motion {
    /// Fixed where it is given.
    #[default]
    Static,
    /// A constant velocity from the placement as given at `start`.
    Velocity {
        /// The reference point's velocity, mm/s (world).
        linear: Vector3<f64>,
        /// The angular velocity about the reference point, rad/s (world).
        angular: Vector3<f64>,
        /// The time at which the obstacle is as given, s (the path's first time).
        start: f64,
    },
    /// A displacement per waypoint of the path, interpolated as the path is.
    Poses {
        /// The displacements as given, `[x, y, z, roll, pitch, yaw]` (mm, rad).
        poses: Vec<[f64; 6]>,
        /// Their interpolation: the path's kind, knot times and time law.
        path: Box<Trajectory>,
    },
}

/// A rigid displacement: the translation of the reference point and the rotation about it.
pub(super) type Displacement = (Vector3<f64>, Rotation3<f64>);

impl Motion {
    /// A constant linear velocity (mm/s) and angular velocity (rad/s, about the obstacle's
    /// reference point) from the placement as given at time `start` (s); each number
    /// finite ([`CollisionError::MotionNotFinite`]).
    pub fn velocity(
        linear: Vector3<f64>,
        angular: Vector3<f64>,
        start: f64,
    ) -> Result<Motion, CollisionError> {
        for (field, v) in [("velocity", &linear), ("angular_velocity", &angular)] {
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(CollisionError::MotionNotFinite {
                    field,
                    index,
                    value: v[index],
                });
            }
        }
        if !start.is_finite() {
            return Err(CollisionError::MotionNotFinite {
                field: "start",
                index: 0,
                value: start,
            });
        }
        Ok(Motion::Velocity {
            linear,
            angular,
            start,
        })
    }

    /// One displacement per waypoint of `path` (the same count as its knots,
    /// [`CollisionError::PoseCount`]; finite, [`CollisionError::MotionNotFinite`] with the
    /// flat index 6k + j), interpolated by a trajectory of `path`'s kind, knot times and
    /// time law ([`CollisionError::MotionPath`] where that trajectory refuses them, e.g. two
    /// successive rotations a half turn apart).
    pub fn poses(path: &Trajectory, poses: &[[f64; 6]]) -> Result<Motion, CollisionError> {
        let times = path.knot_times();
        if poses.len() != times.len() {
            return Err(CollisionError::PoseCount {
                got: poses.len(),
                expected: times.len(),
            });
        }
        for (k, p) in poses.iter().enumerate() {
            if let Some(j) = p.iter().position(|x| !x.is_finite()) {
                return Err(CollisionError::MotionNotFinite {
                    field: "poses",
                    index: 6 * k + j,
                    value: p[j],
                });
            }
        }
        let knots: Vec<Waypoint> = times
            .iter()
            .zip(poses)
            .map(|(&t, &pose)| Waypoint { t, pose })
            .collect();
        let tr = Trajectory::new(path.kind(), &knots)
            .map_err(|e| CollisionError::MotionPath {
                reason: e.to_string(),
            })?
            .with_timing(path.timing());
        Ok(Motion::Poses {
            poses: poses.to_vec(),
            path: Box::new(tr),
        })
    }

    /// Whether the obstacle stays where it is given.
    #[must_use]
    pub fn is_static(&self) -> bool {
        matches!(self, Motion::Static)
    }

    /// The displacement at time `t` (s); `None` for a static obstacle.
    /// [`CollisionError::MotionPath`] for a time outside the path's span (poses).
    pub(super) fn displacement(&self, t: f64) -> Result<Option<Displacement>, CollisionError> {
        match self {
            Motion::Static => Ok(None),
            Motion::Velocity {
                linear,
                angular,
                start,
            } => {
                let dt = t - start;
                Ok(Some((linear * dt, so3::exp(&(angular * dt)))))
            }
            Motion::Poses { path, .. } => {
                let s = path.evaluate(t).map_err(|e| CollisionError::MotionPath {
                    reason: e.to_string(),
                })?;
                Ok(Some((*s.pose.position(), *s.pose.rotation3())))
            }
        }
    }
}

impl Shape {
    /// The shape displaced rigidly: its reference point (module docs) moved by `p` and the
    /// shape turned by `r` about it.
    #[must_use]
    pub fn displaced(&self, p: &Vector3<f64>, r: &Rotation3<f64>) -> Shape {
        let about = |c: Vector3<f64>, x: Vector3<f64>| c + p + r * (x - c);
        match *self {
            Shape::Sphere { center, radius } => Shape::Sphere {
                center: center + p,
                radius,
            },
            Shape::Box {
                center,
                half_extents,
                rpy,
            } => {
                let turned = r * Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
                let (roll, pitch, yaw) = turned.euler_angles();
                Shape::Box {
                    center: center + p,
                    half_extents,
                    rpy: [roll, pitch, yaw],
                }
            }
            Shape::Capsule { a, b, radius } => {
                let c = 0.5 * (a + b);
                Shape::Capsule {
                    a: about(c, a),
                    b: about(c, b),
                    radius,
                }
            }
            Shape::Cylinder { a, b, radius } => {
                let c = 0.5 * (a + b);
                Shape::Cylinder {
                    a: about(c, a),
                    b: about(c, b),
                    radius,
                }
            }
            Shape::HalfSpace { point, normal } => Shape::HalfSpace {
                point: point + p,
                normal: r * normal,
            },
        }
    }
}

/// The displacements: a velocity's against its closed form, the poses at the knots and
/// with the path's time law, and a displaced shape's distances preserved.
#[cfg(test)]
mod tests {
    use super::Motion;
    use crate::collision::Shape;
    use crate::trajectory::{PathKind, Timing, Trajectory, Waypoint};
    use nalgebra::{Rotation3, Vector3};

    fn path(kind: PathKind, timing: Timing) -> Trajectory {
        let w = |t, x| Waypoint {
            t,
            pose: [x, 10.0, 10.0, 0.1, 0.2, 0.3],
        };
        Trajectory::new(kind, &[w(2.0, 30.0), w(4.0, 31.0), w(8.0, 29.0)])
            .unwrap()
            .with_timing(timing)
    }

    #[test]
    fn a_velocity_moves_and_turns_from_its_start() {
        let v = Vector3::new(1.0, -2.0, 0.5);
        let w = Vector3::new(0.0, 0.0, 0.25);
        let m = Motion::velocity(v, w, 2.0).unwrap();
        let (p, r) = m.displacement(6.0).unwrap().unwrap();
        assert_eq!(p, v * 4.0);
        assert!((r.angle() - 1.0).abs() < 1e-15);
        let (p0, r0) = m.displacement(2.0).unwrap().unwrap();
        assert_eq!((p0, r0.angle()), (Vector3::zeros(), 0.0));
        assert!(Motion::velocity(Vector3::new(f64::NAN, 0.0, 0.0), w, 0.0).is_err());
        assert!(Motion::Static.displacement(1.0).unwrap().is_none());
    }

    #[test]
    fn poses_are_met_at_the_knots_under_the_path_s_time_law() {
        let poses = [
            [0.0; 6],
            [5.0, 0.0, -1.0, 0.0, 0.0, 0.5],
            [0.0, 3.0, 0.0, 0.2, 0.0, 0.0],
        ];
        for kind in [
            PathKind::Linear,
            PathKind::CubicSpline,
            PathKind::RpyLinear,
            PathKind::RpyCubicSpline,
        ] {
            for timing in [Timing::AsGiven, Timing::RestToRest] {
                let tr = path(kind, timing);
                let m = Motion::poses(&tr, &poses).unwrap();
                // Where the path is at waypoint k (τ = t_k), the obstacle is at pose k.
                for (k, t_k) in tr.knot_times().into_iter().enumerate() {
                    let t = match timing {
                        Timing::RestToRest if k == 1 => continue,
                        _ => t_k,
                    };
                    let (p, r) = m.displacement(t).unwrap().unwrap();
                    let want = crate::Pose::from_xyz_rpy(poses[k]).unwrap();
                    assert!((p - want.position()).norm() < 1e-12, "{kind:?} {k}");
                    assert!(
                        (r.matrix() - want.rotation()).norm() < 1e-12,
                        "{kind:?} {k}"
                    );
                }
                // Between the knots: the path's own interpolation of the same numbers.
                let t = 5.3;
                let s = tr.evaluate(t).unwrap().time_scale.tau;
                let (p, _) = m.displacement(t).unwrap().unwrap();
                let alone = Trajectory::new(
                    kind,
                    &tr.knot_times()
                        .iter()
                        .zip(&poses)
                        .map(|(&t, &pose)| Waypoint { t, pose })
                        .collect::<Vec<_>>(),
                )
                .unwrap()
                .evaluate(s)
                .unwrap();
                assert!((p - alone.pose.position()).norm() < 1e-12, "{kind:?}");
            }
        }
        let tr = path(PathKind::Linear, Timing::AsGiven);
        assert!(Motion::poses(&tr, &poses[..2]).is_err());
        let mut bad = poses;
        bad[2][4] = f64::INFINITY;
        assert!(Motion::poses(&tr, &bad).is_err());
        assert!(Motion::poses(&tr, &poses)
            .unwrap()
            .displacement(9.0)
            .is_err());
    }

    #[test]
    fn a_displaced_shape_is_the_shape_moved_rigidly() {
        let p = Vector3::new(3.0, -1.0, 2.0);
        let r = Rotation3::from_euler_angles(0.3, -0.2, 1.1);
        let a = Vector3::new(1.0, 2.0, 3.0);
        let b = Vector3::new(4.0, 0.0, 5.0);
        let Shape::Capsule { a: a2, b: b2, .. } =
            (Shape::Capsule { a, b, radius: 1.0 }).displaced(&p, &r)
        else {
            unreachable!()
        };
        assert!(((a2 - b2).norm() - (a - b).norm()).abs() < 1e-12);
        assert!((0.5 * (a2 + b2) - (0.5 * (a + b) + p)).norm() < 1e-12);
        let boxed = Shape::Box {
            center: a,
            half_extents: Vector3::new(1.0, 2.0, 3.0),
            rpy: [0.1, 0.2, 0.3],
        };
        let Shape::Box { center, rpy, .. } = boxed.displaced(&p, &r) else {
            unreachable!()
        };
        assert_eq!(center, a + p);
        let want = r * Rotation3::from_euler_angles(0.1, 0.2, 0.3);
        let got = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        assert!((want.matrix() - got.matrix()).norm() < 1e-12);
        let plane = Shape::HalfSpace {
            point: a,
            normal: Vector3::z(),
        };
        let Shape::HalfSpace { point, normal } = plane.displaced(&p, &r) else {
            unreachable!()
        };
        assert_eq!(point, a + p);
        assert!((normal - r * Vector3::z()).norm() < 1e-15);
    }
}
