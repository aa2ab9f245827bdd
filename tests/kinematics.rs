//! FK, IK, recovery and Jacobian: round trips, finite differences, paper values, errors.

use crate::util::*;
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use redres::{fk, ik, jacobian, Arm, Branch, Geometry, JointLimit, Joints, KinematicsError, Pose};
use std::f64::consts::PI;

#[test]
fn fk_ik_round_trip_all_branches_10k() {
    let arm = Arm::paper();
    let mut rng = rng(1);
    let (mut worst_p, mut worst_r) = (0.0f64, 0.0f64);
    for _ in 0..10_000 {
        let pose = random_reachable_pose(&arm, &mut rng);
        let prob = ik::IkProblem::new(&arm, &pose).unwrap();
        let phi = random_feasible_phi(&prob.feasible(), &mut rng);
        let all = prob.solve_all(phi).unwrap();
        for (b, sol) in Branch::ALL.iter().zip(all.iter()) {
            let back = fk::fk(&arm, &sol.joints);
            worst_p = worst_p.max(back.position_error(&pose));
            worst_r = worst_r.max(back.rotation_error(&pose));
            // The single-branch solver agrees with the shared one.
            let one = prob.solve(phi, *b).unwrap();
            assert_eq!(one.joints, sol.joints, "branch {b}");
        }
    }
    println!("FK∘IK over 10⁴ × 8: worst position error {worst_p:e} mm, rotation {worst_r:e} rad");
    assert!(worst_p <= 1e-9, "worst position error {worst_p:e} mm");
    assert!(worst_r <= 1e-9, "worst rotation error {worst_r:e} rad");
}

#[test]
fn joints_recover_ik_round_trip_10k() {
    // Margin from the singular set and branch boundaries: |sin θ6| ≥ 0.05 (GK3 and the
    // wrist well defined), |cos θ4| ≥ 0.05 (E off the line AW, GK2 well defined) and W at
    // least 1 mm from the joint-1 axis.
    let arm = Arm::paper();
    let mut rng = rng(2);
    let mut n = 0;
    let mut worst = 0.0f64;
    while n < 10_000 {
        let q = random_joints(&mut rng);
        let w = *fk::fk(&arm, &q).position();
        if q.get(5).unwrap().sin().abs() < 0.05
            || q.get(3).unwrap().cos().abs() < 0.05
            || w.x.hypot(w.y) < 1.0
        {
            continue;
        }
        n += 1;
        let r = ik::recover(&arm, &q).unwrap();
        let sol = ik::solve(&arm, &r.pose, r.phi, r.branch).unwrap();
        assert!(!sol.wrist_aligned);
        worst = worst.max(sol.joints.max_angle_diff(&q));
    }
    println!("joints → (pose, φ, branch) → IK over 10⁴: worst joint error {worst:e} rad");
    assert!(worst <= 1e-9, "worst joint error {worst:e} rad");
}

#[test]
fn point_a_is_branch_independent() {
    let arm = Arm::paper();
    let mut rng = rng(3);
    for _ in 0..2000 {
        let pose = random_reachable_pose(&arm, &mut rng);
        let prob = ik::IkProblem::new(&arm, &pose).unwrap();
        let phi = random_feasible_phi(&prob.feasible(), &mut rng);
        let a_expected = prob.point_a(phi).unwrap();
        for sol in prob.solve_all(phi).unwrap() {
            let a = fk::points(&arm, &sol.joints).a;
            assert!(
                (a - a_expected).norm() <= 1e-9,
                "A differs by {}",
                (a - a_expected).norm()
            );
            let r = ik::recover(&arm, &sol.joints).unwrap();
            assert!((r.phi - redres::wrap_to_pi(phi)).abs() < 1e-8);
        }
    }
}

#[test]
fn branch_pairs_share_manipulability_and_elbow() {
    let arm = Arm::paper();
    let mut rng = rng(4);
    for _ in 0..500 {
        let pose = random_reachable_pose(&arm, &mut rng);
        let prob = ik::IkProblem::new(&arm, &pose).unwrap();
        let phi = random_feasible_phi(&prob.feasible(), &mut rng);
        let all = prob.solve_all(phi).unwrap();
        for b in Branch::ALL {
            let twin = Branch::new(b.gk1.flip(), b.gk2.flip(), b.gk3);
            let (q, qt) = (&all[b.index()].joints, &all[twin.index()].joints);
            let (w, wt) = (
                jacobian::manipulability(&arm, q),
                jacobian::manipulability(&arm, qt),
            );
            assert!((w - wt).abs() <= 1e-9 * (1.0 + w), "{w} vs {wt}");
            let (e, et) = (fk::points(&arm, q).elbow, fk::points(&arm, qt).elbow);
            assert!((e - et).norm() < 1e-9);
            // GK3 never changes ω either.
            let flip = Branch::new(b.gk1, b.gk2, b.gk3.flip());
            let wf = jacobian::manipulability(&arm, &all[flip.index()].joints);
            assert!((w - wf).abs() <= 1e-9 * (1.0 + w));
        }
    }
}

#[test]
fn s5_s6_equals_gk1_a_dot_k() {
    let arm = Arm::paper();
    let mut rng = rng(5);
    for _ in 0..1000 {
        let pose = random_reachable_pose(&arm, &mut rng);
        let prob = ik::IkProblem::new(&arm, &pose).unwrap();
        let phi = random_feasible_phi(&prob.feasible(), &mut rng);
        let p = pose.position();
        let r = p.x.hypot(p.y);
        let k = Vector3::new(p.y / r, -p.x / r, 0.0);
        let ak = pose.approach().dot(&k);
        for (b, sol) in Branch::ALL.iter().zip(prob.solve_all(phi).unwrap()) {
            let q = sol.joints;
            let lhs = q.get(4).unwrap().sin() * q.get(5).unwrap().sin();
            assert!(
                (lhs - b.gk1.as_f64() * ak).abs() < 1e-9,
                "{lhs} vs {}",
                b.gk1.as_f64() * ak
            );
        }
    }
}

/// Rotation-matrix derivative → angular velocity: skew(ω) = Ṙ Rᵀ.
fn fd_jacobian(arm: &Arm, q: &Joints, h: f64) -> jacobian::Jacobian {
    let mut j = jacobian::Jacobian::zeros();
    for i in 0..7 {
        let mut qp = q.to_array();
        let mut qm = q.to_array();
        qp[i] += h;
        qm[i] -= h;
        let (pp, pm) = (
            fk::fk(arm, &Joints::try_new(qp).unwrap()),
            fk::fk(arm, &Joints::try_new(qm).unwrap()),
        );
        let dr: Matrix3<f64> = (pp.rotation() - pm.rotation()) / (2.0 * h);
        let s = dr * fk::fk(arm, q).rotation().transpose();
        let w = Vector3::new(
            s[(2, 1)] - s[(1, 2)],
            s[(0, 2)] - s[(2, 0)],
            s[(1, 0)] - s[(0, 1)],
        ) * 0.5;
        let v = (pp.position() - pm.position()) / (2.0 * h);
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&w);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&v);
    }
    j
}

#[test]
fn jacobian_matches_central_differences() {
    let arm = Arm::new(Geometry::new(12.0, 21.0, 27.0, 18.0).unwrap());
    let mut rng = rng(6);
    for _ in 0..500 {
        let q = random_joints(&mut rng);
        let j = jacobian::jacobian(&arm, &q);
        let jf = fd_jacobian(&arm, &q, 1e-6);
        let rel = (j - jf).norm() / j.norm();
        assert!(rel <= 1e-6, "relative FD error {rel:e}");
        // Frame-5 expression has the same singular values.
        let s = j.singular_values();
        let s5 = jacobian::jacobian_in_frame5(&arm, &q).singular_values();
        assert!((s - s5).norm() < 1e-9 * s.max());
    }
}

#[test]
fn manipulability_is_product_of_singular_values() {
    let arm = Arm::paper();
    let mut rng = rng(7);
    for _ in 0..1000 {
        let q = random_joints(&mut rng);
        let j = jacobian::jacobian(&arm, &q);
        let w = jacobian::manipulability_of(&j);
        let prod: f64 = j.singular_values().iter().product();
        assert!((w - prod).abs() <= 1e-8 * prod.max(1.0), "{w} vs {prod}");
        let d = jacobian::dexterity(&arm, &q);
        assert!((d.singular_index - 1.0 / (w + 1.0)).abs() < 1e-15);
        assert!((d.sigma_min - j.singular_values().min()).abs() < 1e-15);
    }
}

#[test]
fn paper_x_e2_rotation_and_feasible_range() {
    let pose = paper_x_e2();
    let expected = Matrix3::new(
        0.8384, -0.4183, 0.3494, 0.4580, 0.8882, -0.0355, -0.2955, 0.1898, 0.9363,
    );
    let diff = (pose.rotation() - expected).abs().max();
    assert!(diff < 5e-5, "X_e2 rotation differs by {diff}");
    let arm = Arm::paper();
    let at = Pose::from_xyz_rpy([30.0, 10.0, 10.0, 0.0, 0.0, 0.0]).unwrap();
    let f = ik::feasible_phi(&arm, &at).unwrap();
    assert_eq!(f.lo(), 0.0);
    assert!((f.hi() - 2.6252).abs() < 5e-5, "hi = {}", f.hi());
    assert_eq!(f.intervals().len(), 1);
    assert!(f.contains(2.6251) && !f.contains(2.6253) && !f.contains(-2.6253));
}

#[test]
fn feasible_set_at_outer_boundary_is_phi_zero() {
    let arm = Arm::paper();
    // |SW| = d2 + d3 + d4 = 70 straight out along x.
    let pose = Pose::from_xyz_rpy([70.0, 0.0, 10.0, 0.0, 0.0, 0.0]).unwrap();
    let f = ik::feasible_phi(&arm, &pose).unwrap();
    assert!(f.hi() < 1e-6, "hi = {}", f.hi());
    let sol = ik::solve(&arm, &pose, 0.0, Branch::ALL[0]).unwrap();
    assert!(fk::fk(&arm, &sol.joints).position_error(&pose) < 1e-9);
    assert!(matches!(
        ik::solve(&arm, &pose, 0.1, Branch::ALL[0]),
        Err(KinematicsError::PhiOutOfRange { .. })
    ));
}

#[test]
fn two_interval_feasible_set() {
    // |SW| = 15: at φ = 0, |AW| = d2 − |SW| = 5 < |d3 − d4| = 10, so φ near 0 is infeasible.
    let arm = Arm::paper();
    let pose = Pose::from_xyz_rpy([12.0, 0.0, 19.0, 0.0, 0.0, 0.0]).unwrap();
    let f = ik::feasible_phi(&arm, &pose).unwrap();
    assert!(f.lo() > 0.0);
    assert_eq!(f.intervals().len(), 2);
    assert!(matches!(
        ik::solve(&arm, &pose, 0.0, Branch::ALL[0]),
        Err(KinematicsError::PhiOutOfRange { .. })
    ));
    let phi = 0.5 * (f.lo() + f.hi());
    for sol in ik::solve_all(&arm, &pose, phi).unwrap() {
        assert!(fk::fk(&arm, &sol.joints).position_error(&pose) < 1e-9);
    }
}

#[test]
fn aligned_wrist_is_flagged_and_exact() {
    let arm = Arm::paper();
    for (t6, t7_ref) in [(0.0, 0.0), (PI, 0.0), (0.0, 0.7), (PI, -1.1)] {
        let q = Joints::try_new([0.4, 0.3, 0.8, -0.6, 0.9, t6, -0.5]).unwrap();
        let r = ik::recover(&arm, &q).unwrap();
        let prob = ik::IkProblem::new(&arm, &r.pose)
            .unwrap()
            .with_theta7_reference(t7_ref)
            .unwrap();
        let sol = prob.solve(r.phi, r.branch).unwrap();
        assert!(sol.wrist_aligned, "θ6 = {t6} not flagged");
        assert!((sol.joints.get(6).unwrap() - t7_ref).abs() < 1e-15);
        let back = fk::fk(&arm, &sol.joints);
        assert!(back.position_error(&r.pose) < 1e-9);
        assert!(
            back.rotation_error(&r.pose) < 1e-9,
            "{}",
            back.rotation_error(&r.pose)
        );
    }
}

#[test]
fn nearly_aligned_wrist_is_exact() {
    // s6 small but above the snapping tolerance: θ7 compensation keeps the pose exact.
    let arm = Arm::paper();
    for t6 in [1e-9, 1e-7, 1e-5, PI - 1e-8] {
        let q = Joints::try_new([0.4, 0.3, 0.8, -0.6, 0.9, t6, -0.5]).unwrap();
        let r = ik::recover(&arm, &q).unwrap();
        for sol in ik::solve_all(&arm, &r.pose, r.phi).unwrap() {
            let back = fk::fk(&arm, &sol.joints);
            assert!(
                back.rotation_error(&r.pose) < 1e-9,
                "θ6 = {t6}: {}",
                back.rotation_error(&r.pose)
            );
        }
    }
}

#[test]
fn every_error_variant_is_produced() {
    let arm = Arm::paper();
    let pose = paper_x_e2();
    let e = Pose::from_xyz_rpy([1.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]).unwrap_err();
    assert!(
        matches!(
            e,
            KinematicsError::NonFinite {
                what: "pose",
                index: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = ik::solve(&arm, &pose, f64::INFINITY, Branch::ALL[0]).unwrap_err();
    assert!(
        matches!(e, KinematicsError::NonFiniteScalar { what: "phi", .. }),
        "{e}"
    );
    let e = Pose::from_slice(&[1.0, 2.0, 3.0]).unwrap_err();
    assert!(
        matches!(e, KinematicsError::WrongCount { got: 3, .. }),
        "{e}"
    );
    let skew = Matrix3::new(1.0, 0.01, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    let e = Pose::try_from_matrix(skew, Vector3::new(30.0, 0.0, 10.0)).unwrap_err();
    assert!(matches!(e, KinematicsError::NotARotation { .. }), "{e}");
    assert!(e.to_string().contains("1.414e-2"), "{e}");
    let reflect = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0);
    assert!(matches!(
        Pose::try_from_matrix(reflect, Vector3::zeros()),
        Err(KinematicsError::NotARotation { .. })
    ));
    let e = Geometry::new(10.0, 0.0, 30.0, 20.0).unwrap_err();
    assert!(
        matches!(e, KinematicsError::InvalidGeometry { index: 2, .. }),
        "{e}"
    );
    let e = JointLimit::new(3, 1.0, -1.0).unwrap_err();
    assert!(
        matches!(e, KinematicsError::InvalidLimits { joint: 3, .. }),
        "{e}"
    );
    let on_axis = Pose::from_xyz_rpy([0.0, 0.0, 40.0, 0.0, 0.0, 0.0]).unwrap();
    assert!(matches!(
        ik::solve(&arm, &on_axis, 0.0, Branch::ALL[0]),
        Err(KinematicsError::OnJoint1Axis { .. })
    ));
    let far = Pose::from_xyz_rpy([80.0, 0.0, 10.0, 0.0, 0.0, 0.0]).unwrap();
    let e = ik::solve(&arm, &far, 0.0, Branch::ALL[0]).unwrap_err();
    assert!(matches!(e, KinematicsError::Unreachable { .. }), "{e}");
    let type1_position = Pose::from_xyz_rpy([30.0, 10.0, 10.0, 0.0, 0.0, 0.0]).unwrap();
    let e = ik::solve(&arm, &type1_position, 3.0, Branch::ALL[0]).unwrap_err();
    assert!(matches!(e, KinematicsError::PhiOutOfRange { .. }), "{e}");
    let e = Joints::try_new([0.0, 0.0, 0.0, f64::NEG_INFINITY, 0.0, 0.0, 0.0]).unwrap_err();
    assert!(
        matches!(
            e,
            KinematicsError::NonFinite {
                what: "joints",
                index: 3,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn recover_on_axis_is_an_error() {
    // θ2 = π/2, θ3 = 0, θ4 = −π/2: S, A, E, W stacked vertically on the joint-1 axis.
    let arm = Arm::paper();
    let q = Joints::try_new([0.0, PI / 2.0, 0.0, -PI / 2.0, 0.0, 0.0, 0.0]).unwrap();
    let w = *fk::fk(&arm, &q).position();
    assert!(w.x.hypot(w.y) < 1e-9, "W = {w}");
    assert!(matches!(
        ik::recover(&arm, &q),
        Err(KinematicsError::OnJoint1Axis { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, .. ProptestConfig::default() })]

    #[test]
    fn no_panic_on_arbitrary_numbers(
        v in proptest::collection::vec(proptest::num::f64::ANY, 6),
        m in proptest::collection::vec(proptest::num::f64::ANY, 12),
        phi in proptest::num::f64::ANY,
        q in proptest::collection::vec(proptest::num::f64::ANY, 7),
        b in 0usize..8,
    ) {
        let arm = Arm::paper();
        if let Ok(pose) = Pose::from_slice(&v) {
            if let Ok(sol) = ik::solve(&arm, &pose, phi, Branch::ALL[b]) {
                prop_assert!(sol.joints.to_array().iter().all(|x| x.is_finite()));
            }
            let _ = ik::feasible_phi(&arm, &pose);
        }
        if let Ok(pose) = Pose::from_slice(&m) {
            let _ = ik::solve_all(&arm, &pose, phi);
        }
        if let Ok(q) = Joints::from_slice(&q) {
            let d = jacobian::dexterity(&arm, &q);
            let _ = d;
            if let Ok(r) = ik::recover(&arm, &q) {
                prop_assert!(r.phi.is_finite());
            }
        }
    }

    #[test]
    fn no_panic_on_poses_in_reach(
        x in -80.0f64..80.0, y in -80.0f64..80.0, z in -70.0f64..90.0,
        r in -4.0f64..4.0, p in -4.0f64..4.0, w in -4.0f64..4.0,
        phi in -4.0f64..4.0, b in 0usize..8,
    ) {
        let arm = Arm::paper();
        let pose = Pose::from_xyz_rpy([x, y, z, r, p, w]).unwrap();
        if let Ok(sol) = ik::solve(&arm, &pose, phi, Branch::ALL[b]) {
            let back = fk::fk(&arm, &sol.joints);
            prop_assert!(back.position_error(&pose) < 1e-9);
            prop_assert!(back.rotation_error(&pose) < 1e-9);
        }
    }
}

#[test]
fn closed_form_manipulability_matches_jacobian() {
    let arm = Arm::new(Geometry::new(11.0, 19.0, 31.0, 17.0).unwrap());
    let mut rng = rng(9);
    for _ in 0..5000 {
        let q = random_joints(&mut rng);
        let a = jacobian::manipulability_closed_form(&arm, &q);
        let b = jacobian::manipulability(&arm, &q);
        assert!((a - b).abs() <= 1e-9 * b.max(1.0), "{a} vs {b} at {q:?}");
    }
    // On the singular sets both vanish.
    for q in [
        [0.3, 0.2, 0.0, 0.5, 0.7, 0.0, 0.1],      // condition 1
        [0.3, 0.2, 0.9, 0.5, 0.0, 0.0, 0.1],      // condition 2
        [0.3, 0.2, 0.0, PI / 2.0, 0.7, 1.0, 0.1], // condition 4
    ] {
        let q = Joints::try_new(q).unwrap();
        assert!(jacobian::manipulability_closed_form(&arm, &q) < 1e-9);
        assert!(jacobian::sigma_min(&arm, &q) < 1e-9);
    }
}

#[test]
fn solve_with_manipulability_matches() {
    let arm = Arm::paper();
    let mut rng = rng(10);
    for _ in 0..2000 {
        let pose = random_reachable_pose(&arm, &mut rng);
        let prob = ik::IkProblem::new(&arm, &pose).unwrap();
        let phi = random_feasible_phi(&prob.feasible(), &mut rng);
        let b = random_branch(&mut rng);
        let (sol, w) = prob.solve_with_manipulability(phi, b).unwrap();
        assert_eq!(sol, prob.solve(phi, b).unwrap());
        let expect = jacobian::manipulability(&arm, &sol.joints);
        assert!(
            (w - expect).abs() <= 1e-9 * expect.max(1.0),
            "{w} vs {expect}"
        );
    }
}

#[test]
fn huge_phi_is_taken_mod_two_pi_consistently() {
    // Regression (property test): φ = 5.25e87 gave θ2 from `φ mod 2π` in floating point,
    // which does not match sin/cos of φ.
    let arm = Arm::paper();
    let pose = Pose::from_xyz_rpy([0.0, -22.881753923246674, 0.0, 0.0, 0.0, 0.0]).unwrap();
    for phi in [5.254293396567057e87, 1e300, -7e15, 1e6 + 0.3] {
        if let Ok(sol) = ik::solve(&arm, &pose, phi, Branch::ALL[0]) {
            assert!(
                fk::fk(&arm, &sol.joints).position_error(&pose) < 1e-9,
                "φ = {phi}"
            );
        }
    }
}
