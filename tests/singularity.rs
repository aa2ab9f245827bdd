//! Singularity analysis: joint-space conditions against σ_min(J), completeness, pose/φ
//! prediction against σ_min and λ sweeps (the paper's Case 2), robustness.

use crate::util::*;
use nalgebra::{Rotation3, Unit, Vector3};
use proptest::prelude::*;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use redres::singularity::{
    classify, classify_with_tolerance, numeric_singular_phis, paper_type1_pose, paper_type2_pose,
    predict, predict_with, Criterion, PredictTolerance, SingularSet, SingularityKind, SweepOptions,
};
use redres::{fk, ik, jacobian, wrap_to_pi, Arm, Branch, Geometry, Joints, Pose, Sign};
use std::f64::consts::{FRAC_PI_2, PI};

fn sigma_min(arm: &Arm, q: [f64; 7]) -> f64 {
    jacobian::sigma_min(arm, &Joints::try_new(q).unwrap())
}

fn random_q(rng: &mut ChaCha8Rng) -> [f64; 7] {
    random_joints(rng).to_array()
}

/// 0 or π.
fn zero_or_pi(rng: &mut ChaCha8Rng) -> f64 {
    if rng.gen_bool(0.5) {
        0.0
    } else {
        PI
    }
}

/// Impose condition `k` (1-4) on random joints.
fn impose(arm: &Arm, k: u8, rng: &mut ChaCha8Rng) -> [f64; 7] {
    let mut q = random_q(rng);
    match k {
        1 => {
            q[5] = zero_or_pi(rng);
            q[2] = zero_or_pi(rng);
        }
        2 => {
            q[5] = zero_or_pi(rng);
            q[4] = zero_or_pi(rng);
        }
        3 => {
            // d2·c2 + d3·c23 + d4·s234 = A·c2 + B·s2 with A = d2 + d3·c3 + d4·s34,
            // B = −d3·s3 + d4·c34: zero at θ2 = atan2(−A, B) (+ π).
            let g = arm.geometry();
            let (s3, c3) = q[2].sin_cos();
            let (s34, c34) = (q[2] + q[3]).sin_cos();
            let a = g.d2() + g.d3() * c3 + g.d4() * s34;
            let b = -g.d3() * s3 + g.d4() * c34;
            q[1] = (-a).atan2(b) + zero_or_pi(rng);
        }
        _ => {
            q[2] = zero_or_pi(rng);
            q[3] = if rng.gen_bool(0.5) {
                FRAC_PI_2
            } else {
                -FRAC_PI_2
            };
        }
    }
    q
}

#[test]
fn each_condition_imposed_gives_zero_sigma_min() {
    let arm = Arm::paper();
    let mut rng = rng(301);
    for k in 1..=4u8 {
        let mut worst = 0.0f64;
        for _ in 0..300 {
            let q = impose(&arm, k, &mut rng);
            let s = sigma_min(&arm, q);
            worst = worst.max(s);
            let c = classify(&arm, &Joints::try_new(q).unwrap());
            assert!(
                c.holds(SingularityKind::from_number(k).unwrap()),
                "condition {k} imposed but not classified: {:?}",
                c.residuals
            );
            assert!(c.condition_numbers().contains(&k));
        }
        assert!(worst <= 1e-9, "condition {k}: σ_min up to {worst:e}");
    }
}

/// Measured bound: over random joints whose four residuals all exceed 0.05, σ_min(J) stays
/// ≥ 1.17e-3 (uniform samples give ≈ 4e-3; the infimum, ≈ 1.165e-3, is found by sampling
/// near the corner s6 = 0, |s3| = |s5| = 0.05 and descending, where σ_min ≈ 0.47·s3·s5·…).
/// The test asserts σ_min ≥ 1e-3.
#[test]
fn residual_margin_bounds_sigma_min() {
    let arm = Arm::paper();
    let mut rng = rng(302);
    let e = 0.05f64;
    let mut min_uniform = f64::INFINITY;
    let mut min_corner = f64::INFINITY;
    let (mut n_uniform, mut n_corner) = (0, 0);
    for i in 0..60_000 {
        let mut q = random_q(&mut rng);
        let corner = i % 2 == 1;
        if corner {
            // Near the weakest corner: s6 ≈ 0 and |s3|, |s5| just above the margin.
            let t = |rng: &mut ChaCha8Rng, m: f64| {
                let v = rng.gen_range(m..m + 0.02);
                zero_or_pi(rng) + if rng.gen_bool(0.5) { v } else { -v }
            };
            q[5] = t(&mut rng, 0.0);
            q[2] = t(&mut rng, e.asin());
            q[4] = t(&mut rng, e.asin());
        }
        let j = Joints::try_new(q).unwrap();
        let c = classify(&arm, &j);
        if c.residuals.iter().all(|&r| r > e) {
            let s = jacobian::sigma_min(&arm, &j);
            if corner {
                n_corner += 1;
                min_corner = min_corner.min(s);
            } else {
                n_uniform += 1;
                min_uniform = min_uniform.min(s);
            }
        }
    }
    assert!(
        n_uniform > 20_000 && n_corner > 1_000,
        "{n_uniform} {n_corner}"
    );
    eprintln!(
        "σ_min with all residuals > {e}: uniform min {min_uniform:.4e} ({n_uniform} samples), \
         corner min {min_corner:.4e} ({n_corner} samples)"
    );
    assert!(min_uniform >= 1e-3, "uniform: σ_min = {min_uniform:e}");
    assert!(min_corner >= 1e-3, "corner: σ_min = {min_corner:e}");
}

/// Nelder–Mead on f over R⁷ from `x0`; returns the best point and value.
fn nelder_mead(f: impl Fn(&[f64; 7]) -> f64, x0: [f64; 7], max_iter: usize) -> ([f64; 7], f64) {
    const N: usize = 7;
    let mut s: Vec<([f64; 7], f64)> = vec![(x0, f(&x0))];
    for i in 0..N {
        let mut x = x0;
        x[i] += 0.3;
        s.push((x, f(&x)));
    }
    let lerp = |c: &[f64; 7], w: &[f64; 7], t: f64| {
        let mut x = [0.0; 7];
        for j in 0..N {
            x[j] = c[j] + t * (w[j] - c[j]);
        }
        x
    };
    for _ in 0..max_iter {
        s.sort_by(|a, b| a.1.total_cmp(&b.1));
        if s[0].1 <= 1e-13 {
            break;
        }
        let mut c = [0.0; 7];
        for v in &s[..N] {
            for j in 0..N {
                c[j] += v.0[j] / N as f64;
            }
        }
        let (w, fw) = s[N];
        let xr = lerp(&c, &w, -1.0);
        let fr = f(&xr);
        if fr < s[0].1 {
            let xe = lerp(&c, &w, -2.0);
            let fe = f(&xe);
            s[N] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < s[N - 1].1 {
            s[N] = (xr, fr);
        } else {
            let xc = lerp(&c, &w, if fr < fw { -0.5 } else { 0.5 });
            let fc = f(&xc);
            if fc < fw.min(fr) {
                s[N] = (xc, fc);
            } else {
                let b = s[0].0;
                for v in s.iter_mut().skip(1) {
                    let x = lerp(&b, &v.0, 0.5);
                    *v = (x, f(&x));
                }
            }
        }
    }
    s.sort_by(|a, b| a.1.total_cmp(&b.1));
    s[0]
}

#[test]
fn sigma_min_local_minima_land_on_the_four_conditions() {
    let arm = Arm::paper();
    let mut rng = rng(303);
    let mut hits = [0usize; 4];
    // 40 uniform starts, then 10 near condition 4 (which uniform starts rarely reach).
    for start in 0..50 {
        let x0 = if start < 40 {
            random_q(&mut rng)
        } else {
            let mut q = impose(&arm, 4, &mut rng);
            for v in &mut q {
                *v += rng.gen_range(-0.15..0.15);
            }
            q
        };
        let (x, f) = nelder_mead(|q| sigma_min(&arm, *q), x0, 2000);
        let c = classify(&arm, &Joints::try_new(x).unwrap());
        let (kind, r) = c.nearest();
        assert!(
            f <= 1e-8,
            "start {start}: Nelder-Mead stopped at σ_min = {f:e}, residuals {:?}",
            c.residuals
        );
        assert!(
            r <= 1e-6,
            "start {start}: σ_min = {f:e} but residuals {:?}",
            c.residuals
        );
        hits[usize::from(kind.number() - 1)] += 1;
    }
    eprintln!("Nelder-Mead minima per condition 1-4: {hits:?}");
    assert!(hits[3] > 0, "no start reached condition 4");
}

fn side_of(b: Branch) -> Sign {
    b.elbow_side()
}

/// Peaks of λ on a 1e-3 rad sweep, refined, with λ ≥ 0.5.
fn lambda_peaks(arm: &Arm, pose: &Pose, b: Branch) -> Vec<f64> {
    let opts = SweepOptions {
        step: 1e-3,
        criterion: Criterion::SingularIndex { min: 0.5 },
        refine_tol: 1e-10,
    };
    numeric_singular_phis(arm, pose, b, &opts)
        .unwrap()
        .iter()
        .map(|s| s.phi)
        .collect()
}

/// Every predicted φ of `b` has a numeric one within `tol` and vice versa; returns the
/// largest mismatch.
fn match_sets(set: &SingularSet, b: Branch, numeric: &[f64], tol: f64, what: &str) -> f64 {
    let predicted: Vec<f64> = set.for_branch(b).map(|s| s.phi).collect();
    let mut worst = 0.0f64;
    for &p in &predicted {
        let d = numeric
            .iter()
            .map(|&n| wrap_to_pi(n - p).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            d <= tol,
            "{what} {b}: predicted φ = {p} has no numeric dip within {tol} (numeric {numeric:?})"
        );
        worst = worst.max(d);
    }
    for &n in numeric {
        let d = set.distance(n, b);
        assert!(
            d <= tol,
            "{what} {b}: numeric dip at φ = {n} not predicted (predicted {predicted:?})"
        );
    }
    worst
}

#[test]
fn type_one_pose_prediction_matches_lambda_sweep() {
    let arm = Arm::paper();
    let pose = paper_type1_pose();
    let set = predict(&arm, &pose).unwrap();
    assert!(set.pose_conditions.is_empty());
    assert!(set.off_plane.unwrap().abs() < 1e-15, "a lies in plane P");
    // The paper's φ1 = 0.1987 (our 0.198787, from the normalised 4-digit a): condition 1 on
    // the E side GK1·GK2 = +1, the circles missing tangency by 5.7e-5 mm.
    let phi1 = set
        .singular_phis
        .iter()
        .find(|s| s.condition == SingularityKind::WristAlignedArmStraight)
        .unwrap();
    assert!((phi1.phi - 0.1987).abs() < 2e-4, "φ1 = {}", phi1.phi);
    assert!((phi1.gap - 5.67e-5).abs() < 1e-6, "gap {}", phi1.gap);
    for b in Branch::ALL {
        assert_eq!(phi1.applies_to(b), side_of(b) == Sign::Pos, "{b}");
    }
    // The paper's "±": −φ1 is the mirrored root of the φ1 formula, where EW is not ∥ a:
    // it is singular on no branch.
    let prob = ik::IkProblem::new(&arm, &pose).unwrap();
    for b in Branch::ALL {
        let s = jacobian::sigma_min(&arm, &prob.solve(-phi1.phi, b).unwrap().joints);
        assert!(s > 0.05, "{b}: σ_min({}) = {s}", -phi1.phi);
    }
    // Plus the two condition-2 crossings on the other side (E− = W + d4·a).
    let cond2: Vec<_> = set
        .singular_phis
        .iter()
        .filter(|s| s.condition == SingularityKind::WristAlignedAxis6Normal)
        .collect();
    assert_eq!(cond2.len(), 2);
    // Sweep each of the 8 branches.
    let mut worst = 0.0f64;
    for b in Branch::ALL {
        let peaks = lambda_peaks(&arm, &pose, b);
        assert!(!peaks.is_empty(), "{b}");
        worst = worst.max(match_sets(&set, b, &peaks, 1e-3, "Type I"));
    }
    eprintln!("Type I: largest |predicted − numeric λ peak| = {worst:.2e} rad");
    assert!(worst < 1e-5);
}

#[test]
fn type_two_pose_prediction_matches_lambda_sweep() {
    let arm = Arm::paper();
    let g = arm.geometry();
    let pose = paper_type2_pose();
    let set = predict(&arm, &pose).unwrap();
    assert!(set.pose_conditions.is_empty());
    assert!((set.sw_len - (g.d2() + g.d3() - g.d4())).abs() < 1e-12);
    let phis: Vec<f64> = set.singular_phis.iter().map(|s| s.phi).collect();
    assert_eq!(phis, vec![0.0, PI]);
    for s in &set.singular_phis {
        assert_eq!(s.condition, SingularityKind::ArmCollinear);
        assert_eq!(s.branches.len(), 8);
        assert!(s.gap.abs() < 1e-12 && s.avoidable && !s.boundary);
    }
    let mut worst = 0.0f64;
    for b in Branch::ALL {
        let peaks = lambda_peaks(&arm, &pose, b);
        worst = worst.max(match_sets(&set, b, &peaks, 1e-3, "Type II"));
    }
    eprintln!("Type II: largest |predicted − numeric λ peak| = {worst:.2e} rad");
    assert!(worst < 1e-6);
}

/// A random pose with W reachable and the approach vector in plane P.
fn random_in_plane_pose(arm: &Arm, rng: &mut ChaCha8Rng) -> Pose {
    let base = random_reachable_pose(arm, rng);
    let p = *base.position();
    let r = p.x.hypot(p.y);
    let u = Vector3::new(p.x / r, p.y / r, 0.0);
    let beta = rng.gen_range(-PI..PI);
    let a = u * beta.cos() + Vector3::z() * beta.sin();
    // Any n ⊥ a, turned by a random angle about a.
    let k = Vector3::new(u.y, -u.x, 0.0);
    let rot = Rotation3::from_axis_angle(&Unit::new_normalize(a), rng.gen_range(-PI..PI));
    let n = rot * k;
    let o = a.cross(&n);
    let m = nalgebra::Matrix3::from_columns(&[n, o, a]);
    Pose::try_from_matrix(m, p).unwrap()
}

#[test]
fn prediction_is_complete_on_random_poses() {
    let arm = Arm::paper();
    let mut rng = rng(304);
    let opts = SweepOptions {
        step: 1e-3,
        criterion: Criterion::SigmaMin { max: 1e-5 },
        refine_tol: 1e-11,
    };
    let (mut n_pred, mut worst) = (0usize, 0.0f64);
    for i in 0..36 {
        // 30 poses with a in plane P (Type I), 6 generic ones (no singular φ expected).
        let pose = if i < 30 {
            random_in_plane_pose(&arm, &mut rng)
        } else {
            random_reachable_pose(&arm, &mut rng)
        };
        let set = predict(&arm, &pose).unwrap();
        assert!(set.pose_conditions.is_empty());
        if i >= 30 {
            assert!(set.singular_phis.is_empty(), "{:?}", set.singular_phis);
        }
        n_pred += set.singular_phis.len();
        for b in Branch::ALL {
            let dips: Vec<f64> = numeric_singular_phis(&arm, &pose, b, &opts)
                .unwrap()
                .iter()
                .map(|s| s.phi)
                .collect();
            worst = worst.max(match_sets(&set, b, &dips, 1e-3, &format!("pose {i}")));
        }
    }
    eprintln!("random poses: {n_pred} predicted singular φ, largest mismatch {worst:.2e} rad");
    assert!(n_pred >= 30);
}

/// A configuration that satisfies a condition is predicted from its own pose: its φ and
/// branch are in the singular set (this fixes the φ = 0 / π rule of condition 4 and the
/// branch sets), for the paper's geometry and two others.
#[test]
fn singular_configurations_are_predicted_from_their_pose() {
    let geometries = [
        Geometry::PAPER,
        Geometry::new(10.0, 30.0, 20.0, 15.0).unwrap(),
        Geometry::new(5.0, 15.0, 25.0, 40.0).unwrap(),
    ];
    let mut rng = rng(305);
    for g in geometries {
        let arm = Arm::new(g);
        for k in [1u8, 2, 4] {
            let mut n = 0;
            while n < 60 {
                let q = impose(&arm, k, &mut rng);
                let j = Joints::try_new(q).unwrap();
                let w = *fk::fk(&arm, &j).position();
                if w.x.hypot(w.y) < 1.0 {
                    continue;
                }
                n += 1;
                let rec = ik::recover(&arm, &j).unwrap();
                let set = predict(&arm, &rec.pose).unwrap();
                let d = set.distance(rec.phi, rec.branch);
                assert!(
                    d <= 1e-6,
                    "geometry {:?}, condition {k}, q = {q:?}: recovered φ = {}, branch {}, \
                     distance {d:e}, predicted {:?}",
                    g.as_array(),
                    rec.phi,
                    rec.branch,
                    set.singular_phis
                );
                let (s, _) = set.nearest(rec.phi, rec.branch).unwrap();
                let expected = match k {
                    4 => vec![SingularityKind::ArmCollinear],
                    // θ6 = 0 with θ3 = 0/π is the tangency (reported as 1); θ5 = 0/π with
                    // s3 ≠ 0 a crossing (2).
                    _ => vec![
                        SingularityKind::WristAlignedArmStraight,
                        SingularityKind::WristAlignedAxis6Normal,
                    ],
                };
                assert!(expected.contains(&s.condition), "{k}: {:?}", s.condition);
            }
        }
        // Condition 3 is a pose condition.
        let q = impose(&arm, 3, &mut rng);
        let pose = fk::fk(&arm, &Joints::try_new(q).unwrap());
        let set = predict(&arm, &pose).unwrap();
        assert_eq!(
            set.pose_conditions,
            vec![SingularityKind::WristOnJoint1Axis]
        );
        assert_eq!(set.distance(0.3, Branch::ALL[0]), 0.0);
    }
}

/// d2 = d3 and W − S = d4·a: on one elbow side E = S for every φ, so S-A-E is folded
/// (s3 = 0) and EW ∥ a (s6 = 0): condition 1 along the whole self-motion.
#[test]
fn degenerate_geometry_pose_condition_one() {
    let arm = Arm::new(Geometry::new(10.0, 20.0, 20.0, 15.0).unwrap());
    let a = Vector3::new(0.6, 0.0, 0.8);
    let w = Vector3::new(0.0, 0.0, 10.0) + a * 15.0;
    let n = Vector3::new(0.0, 1.0, 0.0);
    let o = a.cross(&n);
    let pose = Pose::try_from_matrix(nalgebra::Matrix3::from_columns(&[n, o, a]), w).unwrap();
    let set = predict(&arm, &pose).unwrap();
    assert_eq!(
        set.pose_conditions,
        vec![SingularityKind::WristAlignedArmStraight]
    );
    let prob = ik::IkProblem::new(&arm, &pose).unwrap();
    for phi in [-2.0, -0.7, 0.4, 1.9] {
        let best = prob
            .solve_all(phi)
            .unwrap()
            .iter()
            .map(|s| jacobian::sigma_min(&arm, &s.joints))
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1e-6, "φ = {phi}: σ_min = {best}");
    }
}

#[test]
fn outer_boundary_is_an_unavoidable_pose_condition() {
    let arm = Arm::paper();
    // |SW| = d2 + d3 + d4 = 70 along a direction in the horizontal plane.
    let pose = Pose::from_xyz_rpy([70.0 * 0.6, 70.0 * 0.8, 10.0, 0.1, 0.2, 0.3]).unwrap();
    let set = predict(&arm, &pose).unwrap();
    assert_eq!(set.pose_conditions, vec![SingularityKind::ArmCollinear]);
    let s = &set.singular_phis[0];
    assert_eq!(s.phi, 0.0);
    assert!(s.boundary && !s.avoidable);
    assert_eq!(set.distance(0.0, Branch::ALL[3]), 0.0);
    let sol = ik::solve(&arm, &pose, 0.0, Branch::ALL[0]).unwrap();
    assert!(jacobian::sigma_min(&arm, &sol.joints) < 1e-6);
}

#[test]
fn distance_helper_and_json_shape() {
    let arm = Arm::paper();
    let set = predict(&arm, &paper_type1_pose()).unwrap();
    let b_pos = Branch::ALL[0];
    let b_neg = Branch::ALL[2];
    assert!((set.distance(0.3, b_pos) - (0.3 - 0.198787)).abs() < 1e-5);
    assert!((set.distance(1.2, b_neg) - (1.257042 - 1.2)).abs() < 1e-5);
    // Modulo 2π: −2.4703 is 0.67 rad from π.
    assert!((set.distance(PI, b_neg) - (PI - 2.470259)).abs() < 1e-5);
    assert!(set.distance(f64::NAN, b_pos).is_nan());

    let v = serde_json::to_value(&set).unwrap();
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&String> = obj.keys().collect();
    keys.sort();
    assert_eq!(keys, ["pose_conditions", "singular_phis"]);
    let first = &obj["singular_phis"][0];
    let mut k: Vec<&String> = first.as_object().unwrap().keys().collect();
    k.sort();
    assert_eq!(k, ["branches", "condition", "phi", "type"]);
    assert_eq!(first["type"], "I");
    assert!(first["condition"].is_u64());
    assert_eq!(first["branches"].as_array().unwrap().len(), 4);
    assert_eq!(first["branches"][0].as_array().unwrap().len(), 3);

    let set2 = predict(&arm, &paper_type2_pose()).unwrap();
    let v2 = serde_json::to_value(&set2).unwrap();
    assert_eq!(v2["singular_phis"][0]["type"], "II");
    assert_eq!(v2["singular_phis"][0]["condition"], 4);

    // On the joint-1 axis: pose condition 3, no φ list.
    let axis = Pose::from_xyz_rpy([0.0, 0.0, 40.0, 0.0, 0.0, 0.0]).unwrap();
    let v3 = serde_json::to_value(predict(&arm, &axis).unwrap()).unwrap();
    assert_eq!(v3["pose_conditions"], serde_json::json!([3]));
    assert_eq!(v3["singular_phis"], serde_json::json!([]));

    // classify: the `conditions` list of `redres fk --json`.
    let q = Joints::try_new([0.0; 7]).unwrap();
    let c = classify(&arm, &q);
    assert_eq!(c.condition_numbers(), &[1, 2]);
    assert_eq!(
        serde_json::to_value(&c).unwrap()["conditions"],
        serde_json::json!([1, 2])
    );
    assert!(classify_with_tolerance(&arm, &q, f64::NAN).is_singular());
}

fn finite_set(set: &SingularSet) -> bool {
    set.sw_len.is_finite()
        && set.off_plane.is_none_or(f64::is_finite)
        && set
            .feasible
            .is_none_or(|f| f.lo().is_finite() && f.hi().is_finite())
        && set
            .singular_phis
            .iter()
            .all(|s| s.phi.is_finite() && s.gap.is_finite() && s.half_width.is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::with_cases(512) })]
    #[test]
    fn predict_and_classify_never_panic(
        v in prop::array::uniform6(prop::num::f64::ANY),
        q in prop::array::uniform7(prop::num::f64::ANY),
        d in prop::array::uniform4(prop::num::f64::ANY),
        tol in prop::array::uniform2(prop::num::f64::ANY),
        phi in prop::num::f64::ANY,
    ) {
        let arm = match Geometry::new(d[0], d[1], d[2], d[3]) {
            Ok(g) => Arm::new(g),
            Err(_) => Arm::paper(),
        };
        for arm in [&arm, &Arm::paper()] {
            if let Ok(pose) = Pose::from_xyz_rpy(v) {
                for t in [PredictTolerance::default(), PredictTolerance { plane: tol[0], length: tol[1] }] {
                    if let Ok(set) = predict_with(arm, &pose, &t) {
                        prop_assert!(finite_set(&set), "{:?}", set);
                        for b in Branch::ALL {
                            let d = set.distance(phi, b);
                            prop_assert!(!d.is_nan() || !phi.is_finite());
                            let _ = set.nearest(phi, b);
                        }
                    }
                }
            }
            if let Ok(j) = Joints::try_new(q) {
                for t in [tol[0], tol[1], 1e-6] {
                    let c = classify_with_tolerance(arm, &j, t);
                    prop_assert!(c.residuals.iter().all(|r| !r.is_nan()));
                    prop_assert!(!c.horizontal_reach.is_nan() && !c.tolerance.is_nan());
                }
            }
        }
    }

    #[test]
    fn predict_never_panics_on_finite_wild_poses(
        v in prop::array::uniform6(-1e6f64..1e6),
        scale in prop::sample::select(vec![1e-300, 1e-9, 1.0, 1e9, 1e300]),
    ) {
        let p = [v[0] * scale, v[1] * scale, v[2] * scale, v[3], v[4], v[5]];
        if let Ok(pose) = Pose::from_xyz_rpy(p) {
            // Link lengths above Geometry::MAX_LENGTH (1e6 mm) are rejected at construction.
            prop_assert!(Geometry::new(1e300, 1e300, 1e300, 1e300).is_err());
            for arm in [Arm::paper(), Arm::new(Geometry::new(1e6, 1e6, 1e6, 1e6).unwrap())] {
                if let Ok(set) = predict(&arm, &pose) {
                    prop_assert!(finite_set(&set), "{:?}", set);
                }
            }
        }
    }
}

#[test]
fn classify_stays_finite_for_huge_angles() {
    // θ2 + θ3 + θ4 overflows to ∞ unless the angles are wrapped first (found by
    // `predict_and_classify_never_panic`).
    let q = Joints::try_new([
        0.0,
        1.5783920105391458e308,
        0.0,
        6.879854039083959e307,
        0.0,
        0.0,
        0.0,
    ])
    .unwrap();
    let c = classify_with_tolerance(&Arm::paper(), &q, 1e-6);
    assert!(
        c.residuals.iter().all(|r| r.is_finite()),
        "{:?}",
        c.residuals
    );
    assert!(c.horizontal_reach.is_finite());
}
