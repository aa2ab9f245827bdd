//! The way back: joints → (pose, φ, branch), the inverse of [`super::solve`].

use super::{Branch, Sign, AXIS_TOLERANCE};
use crate::arm::Arm;
use crate::error::kinematics::{KinematicsError, Result};
use crate::fk::{fk, points};
use crate::joints::{wrap_to_pi, Joints};
use crate::pose::Pose;
use crate::vec2::{cross, dot};
use serde::Serialize;

/// What a joint vector means in redres's parametrisation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Recovered {
    /// The end pose (FK).
    pub pose: Pose,
    /// The redundancy angle φ ∈ (−π, π]: signed angle from SW to SA about k.
    pub phi: f64,
    /// The branch (GK1, GK2, GK3).
    pub branch: Branch,
}

/// Recover (pose, φ, branch) from joints, so that `solve(pose, φ, branch)` gives the joints
/// back (mod 2π).
///
/// - GK1 = sign(x₁ · u): +1 when frame 1's x axis points towards W's azimuth.
/// - φ = signed angle from SW to SA about k = (p_y, −p_x, 0)/r.
/// - GK2 = GK1 · sign(AW × AE about k) (ψ is measured about z₂ = GK1·k); +1 when E is on
///   the line AW (c4 = 0: the branches meet there).
/// - GK3 = sign(θ6), with θ6 wrapped to (−π, π] and 0, π counted as +1.
///
/// Fails with [`KinematicsError::OnJoint1Axis`] when W is on the joint-1 axis (k undefined).
///
/// ```
/// use redres::{Arm, Joints, ik};
/// let arm = Arm::paper();
/// let q = Joints::try_new([0.3, -0.4, 0.9, 0.2, -1.0, 0.8, 0.1]).unwrap();
/// let r = ik::recover(&arm, &q).unwrap();
/// let back = ik::solve(&arm, &r.pose, r.phi, r.branch).unwrap();
/// assert!(back.joints.max_angle_diff(&q) < 1e-9);
/// ```
pub fn recover(arm: &Arm, q: &Joints) -> Result<Recovered> {
    let pose = fk(arm, q);
    let pts = points(arm, q);
    let w = pts.wrist;
    let r = w.x.hypot(w.y);
    if !(r > AXIS_TOLERANCE) {
        return Err(KinematicsError::OnJoint1Axis { radius: r });
    }
    let u = [w.x / r, w.y / r];
    let hv = |p: nalgebra::Vector3<f64>| {
        let d = p - pts.shoulder;
        [d.x * u[0] + d.y * u[1], d.z]
    };
    let sw = hv(w);
    let sa = hv(pts.a);
    let phi = wrap_to_pi(cross(sw, sa).atan2(dot(sw, sa)));

    let (s1, c1) = q.as_vector()[0].sin_cos();
    let gk1 = Sign::of(c1 * u[0] + s1 * u[1]);
    let ae = {
        let e = hv(pts.elbow);
        [e[0] - sa[0], e[1] - sa[1]]
    };
    let aw = [sw[0] - sa[0], sw[1] - sa[1]];
    let gk2 = gk1.times(Sign::of(cross(aw, ae)));
    let gk3 = Sign::of(wrap_to_pi(q.as_vector()[5]));
    Ok(Recovered {
        pose,
        phi,
        branch: Branch::new(gk1, gk2, gk3),
    })
}
