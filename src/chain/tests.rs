//! Unit tests of the true chain.

use super::*;
use nalgebra::Vector3;

/// A skewed chain: the ideal paper arm with every origin moved a little.
fn skewed() -> Chain {
    let g = Geometry::new(150.0, 220.0, 180.0, 120.0).unwrap();
    let base = Pose::from_xyz_rpy([10.0, -20.0, 5.0, 0.1, -0.2, 0.3]).unwrap();
    let tool = Pose::from_xyz_rpy([5.0, 3.0, 40.0, 0.2, 0.1, -0.4]).unwrap();
    let c = Chain::ideal(
        &g,
        &base,
        &tool,
        [0.1, -0.3, 0.2, 0.5, -0.7, 0.4, 1.0],
        [
            Sign::Pos,
            Sign::Neg,
            Sign::Pos,
            Sign::Pos,
            Sign::Neg,
            Sign::Pos,
            Sign::Pos,
        ],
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
    c.with_corrections(&corr).unwrap()
}

#[test]
fn residual_jacobian_matches_finite_differences() {
    let c = skewed();
    let q = [0.2001, -0.7001, 1.0001, 0.8001, -0.5001, 1.1001, 0.4001];
    let target = Transform::of(&c.fk(&[0.2, -0.7, 1.0, 0.8, -0.5, 1.1, 0.4]));
    let w = target.apply(&c.wrist_in_tool);
    let e = c
        .eval(&q, &target, &w, solve::Seventh::Phi(0.3), 0)
        .unwrap();
    let h = 1e-7;
    for k in 0..7 {
        let mut qp = q;
        let mut qm = q;
        qp[k] += h;
        qm[k] -= h;
        let rp = c
            .eval(&qp, &target, &w, solve::Seventh::Phi(0.3), 0)
            .unwrap()
            .r;
        let rm = c
            .eval(&qm, &target, &w, solve::Seventh::Phi(0.3), 0)
            .unwrap()
            .r;
        let d = -(rp - rm) / (2.0 * h);
        for i in 0..7 {
            let tol = if i < 3 { 1e-3 } else { 1e-6 };
            assert!(
                (d[i] - e.jac[(i, k)]).abs() < tol,
                "row {i} col {k}: fd {} vs {}",
                d[i],
                e.jac[(i, k)]
            );
        }
    }
    let _ = Vector3::<f64>::zeros();
}

#[test]
fn solve7_agrees_with_nalgebra_lu() {
    let c = skewed();
    for k in 0..50 {
        let f = k as f64;
        let q = [
            0.3 * f,
            -0.7 + 0.1 * f,
            1.0 - 0.05 * f,
            0.8,
            -0.5 * f,
            1.1,
            0.4 + f,
        ];
        let target = Transform::of(&c.fk(&[0.2, -0.7, 1.0, 0.8, -0.5, 1.1, 0.4]));
        let w = target.apply(&c.wrist_in_tool);
        let Ok(e) = c.eval(&q, &target, &w, solve::Seventh::Phi(0.3), 0) else {
            continue;
        };
        let ours = solve7(&e.jac, &e.r).unwrap();
        let theirs = e.jac.lu().solve(&e.r).unwrap();
        let scale = theirs.norm().max(1.0);
        assert!((ours - theirs).norm() <= 1e-12 * scale, "{ours} {theirs}");
    }
    assert!(solve7(
        &nalgebra::SMatrix::<f64, 7, 7>::zeros(),
        &nalgebra::SVector::zeros()
    )
    .is_none());
}
