//! The geometric paths, parametrised by their own time τ (the waypoint or row times).
//!
//! - [`Path::Rpy`]: the six numbers `[x, y, z, roll, pitch, yaw]` interpolated independently
//!   (piecewise linear or natural cubic spline); the pose is built from the interpolated RPY.
//! - [`Path::Geodesic`]: position on straight lines, orientation along the shortest rotation
//!   between successive knots (slerp), both at constant rate on each segment.
//! - [`Path::Spline`]: position by a natural cubic spline; orientation
//!   R(τ) = R₀ · exp(skew(s(τ))), where s is the natural cubic spline through the rotation
//!   vectors s_k = log(R₀ᵀ R_k), each s_k the representative closest to s_{k−1} (so s is
//!   continuous, and no knot is reached "the long way" by an unwrapping jump). exp is
//!   analytic, so R is C² wherever s is (everywhere: s is a C² cubic spline); R(τ_k) = R_k
//!   exactly (to round-off), and the angular velocity is ω = R₀ · J_l(s) · ṡ. The natural
//!   end conditions are on s (s̈ = 0): ω̇ = 0 at the first knot (s = 0 there), while at the
//!   last ω̇ = R₀ · J̇_l(s) · ṡ, a term quadratic in ω, not 0. With two
//!   knots s is linear in τ and the path is the slerp. The construction is not invariant
//!   to the choice of R₀ (the first knot): a bi-invariant C² spline (Park & Ravani 1997)
//!   needs an iterative solve; this one needs one tridiagonal solve per component.

use super::so3;
use super::spline::{Locus, Spline};
use super::{TimedPose, TrajectoryError};
use crate::pose::Pose;
use nalgebra::{Rotation3, Vector3};

/// Pose and velocities of a path at path time τ (derivatives with respect to τ).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PathPoint {
    pub pose: Pose,
    /// `[x, y, z, roll, pitch, yaw]`: the interpolated numbers for [`Path::Rpy`], the
    /// pose's own RPY (principal values) otherwise.
    pub xyz_rpy: [f64; 6],
    /// d(position)/dτ, mm/s.
    pub linear_velocity: [f64; 3],
    /// Angular velocity (world frame) per unit τ, rad/s.
    pub angular_velocity: [f64; 3],
}

/// A path through knots.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Path {
    /// Per-component interpolation of `[x, y, z, roll, pitch, yaw]`.
    Rpy(Spline<6>),
    /// Straight lines + slerp between successive knots.
    Geodesic {
        /// The knots (≥ 2, times strictly increasing).
        knots: Vec<TimedPose>,
        /// knot k → k + 1: the rotation vector v with R_{k+1} = R_k · exp(v), |v| < π.
        steps: Vec<Vector3<f64>>,
    },
    /// Natural cubic spline in position and in the rotation vectors relative to R₀.
    Spline {
        position: Spline<3>,
        base: Rotation3<f64>,
        coords: Spline<3>,
    },
}

/// The shortest-rotation steps between successive knots; a half turn names its knots.
fn steps(knots: &[TimedPose]) -> Result<Vec<Vector3<f64>>, TrajectoryError> {
    knots
        .windows(2)
        .enumerate()
        .map(|(k, w)| {
            so3::shortest_step(w[0].pose.rotation3(), w[1].pose.rotation3()).ok_or(
                TrajectoryError::HalfTurn {
                    from: k,
                    to: k + 1,
                    t: w[1].t,
                },
            )
        })
        .collect()
}

impl Path {
    /// Straight lines + slerp through `knots` (checked by the caller: ≥ 2, times
    /// increasing).
    pub fn geodesic(knots: Vec<TimedPose>) -> Result<Self, TrajectoryError> {
        let steps = steps(&knots)?;
        Ok(Path::Geodesic { knots, steps })
    }

    /// Natural cubic splines in position and in rotation vectors relative to the first
    /// knot (see the module docs). Successive knots a half turn apart are refused as
    /// for [`Path::geodesic`]: the spline would pick a direction for them silently.
    pub fn spline(knots: &[TimedPose]) -> Result<Self, TrajectoryError> {
        steps(knots)?;
        let times: Vec<f64> = knots.iter().map(|k| k.t).collect();
        let base = *knots[0].pose.rotation3();
        let inv = base.inverse();
        let mut coords: Vec<[f64; 3]> = Vec::with_capacity(knots.len());
        let mut prev = Vector3::zeros();
        for k in knots {
            let v = so3::unwrap_rotation_vector(&so3::log(&(inv * k.pose.rotation3())), &prev);
            coords.push([v.x, v.y, v.z]);
            prev = v;
        }
        let position = knots
            .iter()
            .map(|k| {
                let p = k.pose.position();
                [p.x, p.y, p.z]
            })
            .collect();
        Ok(Path::Spline {
            position: Spline::natural(times.clone(), position),
            base,
            coords: Spline::natural(times, coords),
        })
    }

    /// Pose and τ-derivatives at `tau` (inside the span: the caller checks).
    pub fn evaluate(
        &self,
        tau: f64,
    ) -> Result<PathPoint, crate::error::kinematics::KinematicsError> {
        match self {
            Path::Rpy(s) => {
                let (x, d, _) = s.evaluate(tau);
                let pose = Pose::from_xyz_rpy(x)?;
                Ok(PathPoint {
                    pose,
                    xyz_rpy: x,
                    linear_velocity: [d[0], d[1], d[2]],
                    angular_velocity: so3::rpy_angular_velocity(
                        [x[3], x[4], x[5]],
                        [d[3], d[4], d[5]],
                    ),
                })
            }
            Path::Geodesic { knots, steps } => {
                let l = locate_knots(knots, tau);
                let (ka, kb) = (&knots[l.seg], &knots[l.seg + 1]);
                let (pa, pb) = (ka.pose.position(), kb.pose.position());
                let p = pa * l.a + pb * l.b;
                let v = (pb - pa) / l.h;
                let r = so3::slerp(ka.pose.rotation3(), kb.pose.rotation3(), &steps[l.seg], l.b);
                let w = ka.pose.rotation3() * steps[l.seg] / l.h;
                let pose = Pose::new_unchecked(r, p);
                Ok(PathPoint {
                    xyz_rpy: pose.to_xyz_rpy(),
                    pose,
                    linear_velocity: [v.x, v.y, v.z],
                    angular_velocity: [w.x, w.y, w.z],
                })
            }
            Path::Spline {
                position,
                base,
                coords,
            } => {
                let (p, v, _) = position.evaluate(tau);
                let (s, ds, _) = coords.evaluate(tau);
                let (s, ds) = (Vector3::from(s), Vector3::from(ds));
                let r = base * so3::exp(&s);
                let w = base * (so3::left_jacobian(&s) * ds);
                let pose = Pose::new_unchecked(r, Vector3::from(p));
                Ok(PathPoint {
                    xyz_rpy: pose.to_xyz_rpy(),
                    pose,
                    linear_velocity: v,
                    angular_velocity: [w.x, w.y, w.z],
                })
            }
        }
    }
}

/// The segment of `knots` holding `t` and its weights, as for the splines' knots.
fn locate_knots(knots: &[TimedPose], t: f64) -> Locus {
    let n = knots.len();
    let seg = match knots.partition_point(|k| k.t <= t) {
        0 => 0,
        p => (p - 1).min(n - 2),
    };
    let (ta, tb) = (knots[seg].t, knots[seg + 1].t);
    let h = tb - ta;
    Locus {
        seg,
        a: (tb - t) / h,
        b: (t - ta) / h,
        h,
    }
}
