//! The link points of the true chain (the collision skeleton's S, A, E, W, TCP), their
//! velocities for a joint velocity, and the self-motion dq/dφ at a fixed TCP pose.
//!
//! # The points
//!
//! S, A, W as in the module docs of [`super`] (A = [`Chain::points`]' A), the TCP from
//! the FK, and **E**: where axis 4 crosses the plane Π through S perpendicular to the
//! current axis 2, the elbow point of the branch signature and of the nominal fit. On an
//! ideal chain these are the model's frame origins 2, 3, 4, 5 and the TCP.
//!
//! # Their velocities
//!
//! A joint velocity q̇ moves a point P fixed in link k at Σ_{j ≤ k} q̇ⱼ aⱼ × (P − oⱼ)
//! (aⱼ, oⱼ the world axis and origin of joint j). S lies on axis 1 (fixed); W and the
//! TCP are fixed in link 7. A is fixed in link 2: axis 3 is, and Π (fixed in link 1) is
//! mapped to itself by a turn about axis 2, which is normal to it. E is fixed in link 3 for
//! joints 1 and 2 by the same argument, but a turn about axis 3 (only nearly parallel to
//! axis 2 on a real chain) tilts axis 4 against Π: E then also slides along axis 4 by
//! λ a₄ with n·(v + λ a₄) = 0 (n = axis 2, v the rigid part of joint 3), which keeps it in
//! Π. On an ideal chain λ = 0.
//!
//! # The self-motion
//!
//! At a fixed TCP pose the joints move along the null space of the 6 × 7 geometric
//! Jacobian J; dq/dφ is the null vector scaled so that φ changes at rate 1: the solution
//! of [J; ∂φ/∂q] x = e₇, with ∂φ/∂q the gradient of the exact IK's seventh equation (W held
//! at the TCP's wrist centre, which the null space does not move).

use super::kin::{jacobian_of, ChainFrames};
use super::phi::point_a;
use super::Chain;
use nalgebra::{SMatrix, SVector, Vector3};

type V3 = Vector3<f64>;

/// E at the frames `f`: axis 4 ∩ the plane through `s` perpendicular to axis 2 (module
/// docs); `None` where axis 4 is parallel to that plane.
fn point_e(f: &ChainFrames, s: &V3) -> Option<V3> {
    let (o4, a4, n) = (f.origins[3], f.axes[3], f.axes[1]);
    let den = a4.dot(&n);
    (den.abs() > 1e-9).then(|| o4 + a4 * ((s - o4).dot(&n) / den))
}

/// The points S, A, E, W, TCP of the true chain at one q (world, mm), with the frames
/// they were computed from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPoints {
    /// S, A, E, W, TCP.
    pub points: [V3; 5],
    /// The chain's axes and frames at q.
    pub frames: ChainFrames,
}

/// Which point of [`LinkPoints`] the chain cannot place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UndefinedPoint {
    /// A: axis 3 is parallel to the plane through S perpendicular to axis 2.
    A,
    /// E: axis 4 is parallel to that plane.
    E,
}

impl Chain {
    /// S, A, E, W and the TCP at the user's joints `q` (module docs).
    pub fn link_points(&self, q: &[f64; 7]) -> Result<LinkPoints, UndefinedPoint> {
        let f = self.frames(q);
        let s = self.shoulder;
        let a = point_a(&f, &s).ok_or(UndefinedPoint::A)?;
        let e = point_e(&f, &s).ok_or(UndefinedPoint::E)?;
        let w = f.tcp.apply(&self.wrist_in_tool);
        Ok(LinkPoints {
            points: [s, a, e, w, f.tcp.p],
            frames: f,
        })
    }

    /// The velocities of the points `p` ([`Self::link_points`]) for the joint velocity
    /// `dq` (module docs), mm per unit of `dq`'s time.
    #[must_use]
    pub fn link_point_velocities(p: &LinkPoints, dq: &[f64; 7]) -> [V3; 5] {
        let f = &p.frames;
        let rigid = |x: &V3, joints: std::ops::Range<usize>| {
            joints.fold(V3::zeros(), |acc, j| {
                acc + f.axes[j].cross(&(x - f.origins[j])) * dq[j]
            })
        };
        let [s, a, e, w, tcp] = p.points;
        let n = f.axes[1];
        let v3 = f.axes[2].cross(&(e - f.origins[2])) * dq[2];
        let den = f.axes[3].dot(&n);
        let slide = if den != 0.0 {
            f.axes[3] * (-n.dot(&v3) / den)
        } else {
            V3::zeros()
        };
        [
            rigid(&s, 0..1),
            rigid(&a, 0..2),
            rigid(&e, 0..2) + v3 + slide,
            rigid(&w, 0..7),
            rigid(&tcp, 0..7),
        ]
    }

    /// dq/dφ at the user's joints `q` with the TCP held (module docs); `None` where φ is
    /// undefined or the system is singular (a singular arm, or φ not moving the arm).
    #[must_use]
    pub fn self_motion(&self, q: &[f64; 7]) -> Option<[f64; 7]> {
        let f = self.frames(q);
        let w = f.tcp.apply(&self.wrist_in_tool);
        let g = self.phi_at(&f, &w)?;
        let j = jacobian_of(&f, &f.tcp.p);
        let inv = 1.0 / self.scale;
        let mut m = SMatrix::<f64, 7, 7>::zeros();
        for c in 0..7 {
            for k in 0..3 {
                m[(k, c)] = j[(k, c)];
                m[(3 + k, c)] = j[(3 + k, c)] * inv;
            }
        }
        m[(6, 0)] = g.d[0];
        m[(6, 1)] = g.d[1];
        let mut rhs = SVector::<f64, 7>::zeros();
        rhs[6] = 1.0;
        let x = m.lu().solve(&rhs)?;
        x.iter()
            .all(|v| v.is_finite())
            .then(|| std::array::from_fn(|i| x[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::Geometry;
    use crate::ik::Sign;
    use crate::pose::Pose;

    fn chains() -> [Chain; 2] {
        let g = Geometry::new(150.0, 220.0, 180.0, 120.0).unwrap();
        let base = Pose::from_xyz_rpy([10.0, -20.0, 5.0, 0.1, -0.2, 0.3]).unwrap();
        let tool = Pose::from_xyz_rpy([5.0, 3.0, 40.0, 0.2, 0.1, -0.4]).unwrap();
        let dirs = [
            Sign::Pos,
            Sign::Neg,
            Sign::Pos,
            Sign::Pos,
            Sign::Neg,
            Sign::Pos,
            Sign::Pos,
        ];
        let ideal = Chain::ideal(
            &g,
            &base,
            &tool,
            [0.1, -0.3, 0.2, 0.5, -0.7, 0.4, 1.0],
            dirs,
        )
        .unwrap();
        let mut corr = [[0.0; 6]; 7];
        for (i, k) in corr.iter_mut().enumerate() {
            let f = i as f64 + 1.0;
            *k = [
                1.5 * (f * 0.7).sin(),
                1.2 * (f * 1.3).cos(),
                -1.1 * (f * 0.4).sin(),
                0.008 * (f * 2.1).sin(),
                -0.007 * (f * 0.9).cos(),
                0.009 * (f * 1.7).sin(),
            ];
        }
        let skewed = ideal.with_corrections(&corr).unwrap();
        [ideal, skewed]
    }

    /// The point velocities against central differences of the points along q̇, and dq/dφ
    /// against them too: the TCP still, φ moving at 1.
    #[test]
    fn velocities_and_self_motion_match_finite_differences() {
        let mut checked = 0;
        for chain in chains() {
            for k in 0..40 {
                let q: [f64; 7] = std::array::from_fn(|i| ((k * 7 + i) as f64 * 1.37).sin() * 2.5);
                let Ok(p) = chain.link_points(&q) else {
                    continue;
                };
                let Some(dq) = chain.self_motion(&q) else {
                    continue;
                };
                if dq.iter().any(|v| v.abs() > 50.0) {
                    continue;
                }
                let h = 1e-6;
                let at = |t: f64| -> [f64; 7] { std::array::from_fn(|i| q[i] + t * dq[i]) };
                let (pp, pm) = (
                    chain.link_points(&at(h)).unwrap(),
                    chain.link_points(&at(-h)).unwrap(),
                );
                let v = Chain::link_point_velocities(&p, &dq);
                for i in 0..5 {
                    let fd = (pp.points[i] - pm.points[i]) / (2.0 * h);
                    assert!(
                        (fd - v[i]).norm() <= 1e-5 * (1.0 + fd.norm()),
                        "point {i}: {fd} vs {}",
                        v[i]
                    );
                }
                // The TCP holds still, φ moves at 1.
                let (tp, tm) = (chain.fk(&at(h)), chain.fk(&at(-h)));
                assert!(tp.position_error(&tm) <= 1e-7 && tp.rotation_error(&tm) <= 1e-9);
                let (fp, fm) = (chain.phi(&at(h)).unwrap(), chain.phi(&at(-h)).unwrap());
                let dphi = crate::joints::wrap_to_pi(fp - fm) / (2.0 * h);
                assert!((dphi - 1.0).abs() <= 1e-6, "dφ {dphi}");
                checked += 1;
            }
        }
        assert!(checked >= 40, "{checked}");
    }

    /// On an ideal chain E is the model's frame-4 origin (the elbow) and does not slide.
    #[test]
    fn on_an_ideal_chain_e_is_the_model_elbow() {
        let g = Geometry::new(10.0, 20.0, 30.0, 20.0).unwrap();
        let arm = crate::arm::Arm::new(g);
        let chain = {
            let id = Pose::from_xyz_rpy([0.0; 6]).unwrap();
            Chain::ideal(&g, &id, &id, [0.0; 7], [Sign::Pos; 7]).unwrap()
        };
        for k in 0..20 {
            let q: [f64; 7] = std::array::from_fn(|i| ((k * 7 + i) as f64 * 0.91).cos() * 3.0);
            let p = chain.link_points(&q).unwrap();
            let m = crate::fk::points(&arm, &crate::joints::Joints::new_unchecked(q));
            for (a, b) in p.points[..4]
                .iter()
                .zip([m.shoulder, m.a, m.elbow, m.wrist])
            {
                assert!((a - b).norm() <= 1e-12, "{a} vs {b}");
            }
        }
    }
}
