//! Property tests over arbitrary f64 bit patterns (NaN, ±∞, subnormals included) and over
//! inputs at or within 1e-12 of the numerical boundaries. No input may panic, and no `Ok`
//! result may hold a NaN.
//!
//! The default run uses `REDRES_PROPTEST_CASES` = 256 cases per property (fast). The large
//! run — 6 properties × 200 000 = 1.2 × 10⁶ cases — is
//!
//! ```sh
//! REDRES_PROPTEST_CASES=200000 cargo test --release --test tests props
//! ```

use proptest::prelude::*;
use redres::config::RawConfig;
use redres::{fk, ik, jacobian, singularity, Arm, Branch, Geometry, Joints, Pose};

fn cases() -> u32 {
    std::env::var("REDRES_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

fn bits() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<u64>().prop_map(f64::from_bits),
        -100.0f64..100.0,
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
    ]
}

fn finite_joints(q: &Joints) -> bool {
    q.to_array().iter().all(|v| v.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, .. ProptestConfig::default() })]

    #[test]
    fn fk_jacobian_recover_never_panic(q in proptest::collection::vec(bits(), 7)) {
        let arm = Arm::paper();
        if let Ok(q) = Joints::from_slice(&q) {
            let pose = fk::fk(&arm, &q);
            // Huge angles lose precision but FK stays finite.
            prop_assert!(pose.position().iter().all(|v| v.is_finite()));
            let w = jacobian::manipulability_closed_form(&arm, &q);
            prop_assert!(w.is_finite() && w >= 0.0);
            let c = singularity::classify(&arm, &q);
            let _ = c.condition_numbers();
            if let Ok(r) = ik::recover(&arm, &q) {
                prop_assert!(r.phi.is_finite());
            }
        }
    }

    #[test]
    fn ik_never_panics_and_ok_is_exact(v in proptest::collection::vec(bits(), 6), phi in bits(), b in 0usize..8) {
        let arm = Arm::paper();
        if let Ok(pose) = Pose::from_slice(&v) {
            if let Ok(prob) = ik::IkProblem::new(&arm, &pose) {
                let f = prob.feasible();
                prop_assert!(f.lo().is_finite() && f.hi().is_finite());
                if let Ok((sol, w)) = prob.solve_with_manipulability(phi, Branch::ALL[b]) {
                    prop_assert!(finite_joints(&sol.joints) && w.is_finite());
                    let back = fk::fk(&arm, &sol.joints);
                    // Positions up to ~1e2 mm here: the round trip holds to round-off.
                    prop_assert!(back.position_error(&pose) < 1e-9 * (1.0 + pose.position().norm()));
                }
            }
        }
    }

    #[test]
    fn rotation_matrix_input_never_panics(m in proptest::collection::vec(bits(), 12), phi in -4.0f64..4.0) {
        let arm = Arm::paper();
        if let Ok(pose) = Pose::from_slice(&m) {
            if let Ok(all) = ik::solve_all(&arm, &pose, phi) {
                prop_assert!(all.iter().all(|s| finite_joints(&s.joints)));
            }
        }
    }

    #[test]
    fn singular_prediction_never_panics(v in proptest::collection::vec(bits(), 6), phi in bits(), b in 0usize..8) {
        let arm = Arm::paper();
        if let Ok(pose) = Pose::from_slice(&v) {
            if let Ok(set) = singularity::predict(&arm, &pose) {
                prop_assert!(set.singular_phis.iter().all(|s| s.phi.is_finite()));
                let d = set.distance(phi, Branch::ALL[b]);
                prop_assert!(!phi.is_finite() || !d.is_nan());
            }
        }
    }

    #[test]
    fn boundaries_give_no_nan(
        which in 0usize..5, eps in -1e-12f64..1e-12, az in -3.2f64..3.2, el in -1.5f64..1.5,
        rpy in proptest::collection::vec(-3.2f64..3.2, 3), b in 0usize..8, u in 0.0f64..1.0,
    ) {
        let arm = Arm::paper();
        let g = Geometry::PAPER;
        let (d1, reach) = (g.d1(), g.d2() + g.d3() + g.d4());
        // W at distance L from S in direction (az, el).
        let at = |l: f64| [l * el.cos() * az.cos(), l * el.cos() * az.sin(), d1 + l * el.sin()];
        let (p, phi) = match which {
            0 => (at(reach * (1.0 + eps)), eps),                    // outer reach, φ ≈ 0
            1 => (at(30.0), 0.0),                                   // interior, with φ at φ_hi ± ε below
            2 => ([eps.abs() + 1e-13, 0.0, 40.0], 0.0),             // W next to the joint-1 axis
            3 => (at(25.0 + 20.0 * u), eps),                        // generic, φ = ε
            _ => (at(reach - 1e-9 * u), 1e-6 * eps),                // just inside outer reach
        };
        let pose = Pose::from_xyz_rpy([p[0], p[1], p[2], rpy[0], rpy[1], rpy[2]]).unwrap();
        if let Ok(prob) = ik::IkProblem::new(&arm, &pose) {
            let phi = if which == 1 { prob.feasible().hi() + eps } else { phi };
            if let Ok(sol) = prob.solve(phi, Branch::ALL[b]) {
                prop_assert!(finite_joints(&sol.joints));
                prop_assert!(fk::fk(&arm, &sol.joints).position_error(&pose) < 1e-6);
            }
        }
        // Wrist aligned within 1e-12: θ6 = ε.
        let q = Joints::try_new([az, el, 0.7, -0.4, 0.3, eps, u]).unwrap();
        if let Ok(r) = ik::recover(&arm, &q) {
            let sol = ik::solve(&arm, &r.pose, r.phi, r.branch).unwrap();
            prop_assert!(finite_joints(&sol.joints));
            prop_assert!(fk::fk(&arm, &sol.joints).rotation_error(&r.pose) < 1e-9);
        }
    }

    #[test]
    fn config_parsing_never_panics(
        text in "[a-z_\\[\\]=\\. 0-9\"\n,-]{0,200}",
        nums in proptest::collection::vec(bits(), 4),
        key in 0usize..6,
    ) {
        let _ = RawConfig::parse(&text).map(RawConfig::validate);
        // A valid file with one number replaced by an arbitrary float (TOML has nan and inf).
        let fmt = |x: f64| if x.is_nan() { "nan".to_string() } else if x.is_infinite() { if x > 0.0 { "inf".into() } else { "-inf".into() } } else { format!("{x:e}") };
        let fields = ["singular_margin = 0.05", "min_manipulability = 100.0", "travel = 1.0", "duration = 10.0", "smoothness = 0.0", "count = 360"];
        let replacement = match key {
            0 => format!("singular_margin = {}", fmt(nums[0])),
            1 => format!("min_manipulability = {}", fmt(nums[1])),
            2 => format!("travel = {}", fmt(nums[2])),
            3 => format!("duration = {}", fmt(nums[3])),
            4 => format!("smoothness = {}", fmt(nums[0])),
            _ => format!("count = {}", (nums[1].abs() % 1e6) as i64),
        };
        let cfg = crate::resolver::GOOD_CONFIG.replace(fields[key], &replacement);
        if let Ok(plan) = RawConfig::parse(&cfg).and_then(RawConfig::validate) {
            prop_assert!(plan.settings.validate().is_ok());
        }
    }
}
