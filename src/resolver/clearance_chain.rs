//! The clearance of a calibrated robot ([`Robot::chain`]) in the collision-aware resolver.
//!
//! The grid, the DP and the SQP run on the nominal arm ([`super::polish`]), and the
//! output is the true chain's exact IK at the same φ and branch. So that the clearance the
//! resolver checks is the output's, every candidate (a model joint vector of the nominal
//! arm) is *placed* on the true chain before its skeleton is taken ([`placed`]): its TCP
//! pose (the nominal FK: the sample's target), its φ and branch (the nominal arm's
//! [`crate::ik::recover`]), and the exact IK on the chain there, seeded by the candidate —
//! the joints [`super::polish`] will output at that φ. A candidate the chain has no
//! solution for (near a singular set) is [`CollisionError::TrueChainIk`]; the grid marks it
//! [`super::candidates::Cell::Infeasible`] ([`mark_unplaced`]).
//!
//! The SQP's clearance rows take ∂d/∂φ from the true chain's self-motion
//! ([`crate::chain::Chain::self_motion`], dq/dφ with the TCP held) and the velocities of
//! its link points ([`crate::chain::Chain::link_point_velocities`]) at the placed joints
//! ([`chain_point_velocities`]). An ideal robot takes none of this: [`placed`] is
//! `to_user`.

use super::candidates::Cell;
use crate::collision::CollisionError;
use crate::joints::Joints;
use crate::robot::Robot;
use nalgebra::Vector3;

/// The robot's joints at which the clearance of the model's joints `q` is measured:
/// `to_user(q)` on an ideal robot, the exact IK on the true chain at `q`'s pose, φ and
/// branch on a calibrated one (module docs).
pub(crate) fn placed(robot: &Robot, q: &[f64; 7]) -> Result<Joints, CollisionError> {
    let user = robot.to_user(&Joints::new_unchecked(*q));
    let Some(chain) = robot.chain() else {
        return Ok(user);
    };
    let fail = |e: &dyn std::fmt::Display| CollisionError::TrueChainIk {
        reason: e.to_string(),
    };
    let rec =
        crate::ik::recover(&robot.model_arm(), &Joints::new_unchecked(*q)).map_err(|e| fail(&e))?;
    let tcp = robot.nominal_fk(&user).tcp;
    // Newton from the candidate itself (the closed form's joints at this φ: the seed
    // `Robot::ik` would take); its full path (the staged iteration) if that fails.
    if let Ok(ex) = crate::chain::solve(chain, &tcp, rec.phi, &user.to_array()) {
        let q = Joints::new_unchecked(ex.joints);
        if robot.chain_branch(chain, &q).is_ok_and(|b| b == rec.branch) {
            return Ok(q);
        }
    }
    robot
        .ik(&tcp, rec.phi, rec.branch, Some(&user))
        .map(|s| s.joints)
        .map_err(|e| fail(&e))
}

/// Mark the admissible cells of a row (the model's joints `joints`) that a calibrated
/// robot cannot place ([`placed`]) as [`Cell::Infeasible`]; nothing on an ideal robot.
pub(crate) fn mark_unplaced(robot: &Robot, cells: &mut [Cell], joints: &[[f64; 7]]) {
    if !robot.is_calibrated() {
        return;
    }
    for (c, q) in cells.iter_mut().zip(joints) {
        if *c == Cell::Admissible && placed(robot, q).is_err() {
            *c = Cell::Infeasible;
        }
    }
}

/// The velocities along the true chain's self-motion (per unit φ) of the skeleton's points
/// O, S, A, E, W, TCP at the robot's (placed) joints `user`; `None` on an ideal robot, and
/// where the self-motion or a point is undefined.
pub(crate) fn chain_point_velocities(robot: &Robot, user: &Joints) -> Option<[Vector3<f64>; 6]> {
    let chain = robot.chain()?;
    let q = user.to_array();
    let dq = chain.self_motion(&q)?;
    let p = chain.link_points(&q).ok()?;
    let [s, a, e, w, tcp] = crate::chain::Chain::link_point_velocities(&p, &dq);
    Some([Vector3::zeros(), s, a, e, w, tcp])
}

/// The clearance slope on a calibrated robot against differences of the true clearance
/// through the exact IK, and the check refusing a perturbed slope.
#[cfg(test)]
mod tests {
    use super::super::clearance::{ClearanceSettings, GridClearance};
    use super::placed;
    use crate::collision::{LinkRadii, Obstacle, Scene, Shape, Skeleton};
    use crate::joints::{wrap_to_pi, Joints};
    use crate::robot::Robot;
    use nalgebra::Vector3;
    use rand::{Rng, SeedableRng};
    use std::f64::consts::PI;

    fn slope_agrees(a: f64, fd: f64) -> bool {
        (a - fd).abs() <= 1e-4 * a.abs().max(fd.abs()) + 1e-6
    }

    #[test]
    fn calibrated_clearance_slope_matches_finite_differences_on_the_true_chain() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
        let c: [[f64; 6]; 7] = std::array::from_fn(|_| {
            std::array::from_fn(|k| {
                let b = if k < 3 { 0.5 } else { 0.004 };
                rng.gen_range(-b..b)
            })
        });
        let robot = Robot::paper()
            .with_base(crate::Pose::from_xyz_rpy([5.0, -3.0, 2.0, 0.1, -0.2, 0.3]).unwrap())
            .with_tool(crate::Pose::from_xyz_rpy([0.0, 0.0, 4.0, 0.0, 0.0, 0.0]).unwrap())
            .with_corrections(&c)
            .unwrap();
        assert!(robot.is_calibrated());
        let nominal = robot.nominal();
        let arm = robot.model_arm();
        let (mut checked, mut obstacle, mut own, mut refused) = (0, 0, 0, 0);
        for _ in 0..400 {
            let q0: [f64; 7] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
            let pose = crate::fk::fk(&arm, &Joints::new_unchecked(q0));
            let Ok(prob) = crate::ik::IkProblem::new(&arm, &pose) else {
                continue;
            };
            let rec = crate::ik::recover(&arm, &Joints::new_unchecked(q0)).unwrap();
            // The nominal candidate at φ, and the true chain's joints there.
            let model = |phi: f64| {
                prob.solve(phi, rec.branch)
                    .ok()
                    .map(|s| s.joints.to_array())
            };
            let true_at = |phi: f64| model(phi).and_then(|q| placed(&robot, &q).ok());
            let Some(q) = model(rec.phi) else {
                continue;
            };
            let Ok(user) = placed(&robot, &q) else {
                continue;
            };
            // The placed joints are exact on the true chain at the nominal TCP and φ.
            let tcp = nominal.fk(&robot.to_user(&Joints::new_unchecked(q))).tcp;
            let chain = robot.chain().unwrap();
            assert!(chain.fk(&user.to_array()).position_error(&tcp) <= 1e-9);
            let phi_true = chain.phi(&user.to_array()).unwrap();
            assert!(wrap_to_pi(phi_true - rec.phi).abs() <= 1e-9);
            let Some(dq) = chain.self_motion(&user.to_array()) else {
                continue;
            };
            if dq.iter().any(|v| v.abs() > 20.0) {
                continue;
            }
            let s = Skeleton::of(&robot, &user).unwrap();
            let centre = s.points()[rng.gen_range(1..6)]
                + Vector3::from_fn(|_, _| rng.gen_range(-15.0..15.0));
            let ball = Obstacle::new(Shape::Sphere {
                center: centre,
                radius: rng.gen_range(0.5..4.0),
            })
            .unwrap();
            let radii =
                LinkRadii::try_new(std::array::from_fn(|_| rng.gen_range(0.2..2.0))).unwrap();
            let settings = ClearanceSettings::new(Scene::new(radii, vec![ball]), 0.0).unwrap();
            let check = GridClearance {
                robot: &robot,
                settings: &settings,
                samples: &[],
            };
            // The model's dq/dφ is not used on a calibrated robot: zeros here.
            let Some((cl, slope)) = check.slope(&q, &[0.0; 7]).unwrap() else {
                continue;
            };
            let eta = 1e-4 / (1.0 + dq.iter().fold(0.0f64, |m, v| m.max(v.abs())));
            let d_at = |p: f64| {
                true_at(p).map(|u| {
                    let s = Skeleton::of(&robot, &u).unwrap();
                    settings.scene().distance(&s, cl.pair).unwrap().distance
                })
            };
            let (Some(dp), Some(dm), Some(dp2), Some(dm2)) = (
                d_at(rec.phi + eta),
                d_at(rec.phi - eta),
                d_at(rec.phi + eta / 2.0),
                d_at(rec.phi - eta / 2.0),
            ) else {
                continue;
            };
            if dp.min(dm) <= 0.0 {
                continue;
            }
            let fd = (4.0 * (dp2 - dm2) / eta - (dp - dm) / (2.0 * eta)) / 3.0;
            assert!(
                slope_agrees(slope, fd),
                "pair {}: analytic {slope}, finite difference {fd}",
                cl.pair
            );
            if fd.abs() > 1e-2 {
                assert!(!slope_agrees(slope * 1.01, fd) && !slope_agrees(-slope, fd));
                refused += 1;
            }
            checked += 1;
            match cl.pair {
                crate::collision::Pair::Obstacle { .. } => obstacle += 1,
                crate::collision::Pair::SelfCollision { .. } => own += 1,
            }
        }
        println!(
            "calibrated clearance slope: {checked} checked ({obstacle} obstacle, {own} self pairs), {refused} perturbed refused"
        );
        assert!(
            obstacle >= 30 && own >= 30 && refused >= 50,
            "{checked} checked: {obstacle} obstacle, {own} self, {refused} refused"
        );
    }
}
