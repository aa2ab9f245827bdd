//! Unit tests of the true chain.

use super::*;
use nalgebra::{SMatrix, SVector, Vector3};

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

/// The frames as they were computed before the hand-written products: nalgebra's
/// `Transform::then` and column operations.
fn frames_reference(c: &Chain, q: &[f64; 7]) -> ChainFrames {
    let mut origins = [Vector3::zeros(); 7];
    let mut axes = [Vector3::zeros(); 7];
    let mut t = Transform::IDENTITY;
    for i in 0..7 {
        t = t.then(&c.zframed[i]);
        origins[i] = t.p;
        axes[i] = t.r.column(2).into_owned();
        let (s, co) = crate::fastmath::sin_cos(q[i]);
        let x = t.r.column(0).into_owned();
        let y = t.r.column(1).into_owned();
        t.r.set_column(0, &(x * co + y * s));
        t.r.set_column(1, &(y * co - x * s));
    }
    let tcp = t.then(&c.ztool);
    let flange = Transform {
        r: t.r * c.q7.transpose(),
        p: t.p,
    };
    ChainFrames {
        origins,
        axes,
        flange,
        tcp,
    }
}

/// The hand-written FK (`frames`, `tcp_transform`) is the nalgebra one to the bit: the
/// outputs of calibrated robots do not change with it.
#[test]
fn fast_frames_are_the_reference_bit_for_bit() {
    let c = skewed();
    let mut x = 0.37f64;
    for _ in 0..2000 {
        let q: [f64; 7] = std::array::from_fn(|_| {
            x = (x * 9301.0 + 0.4927).fract();
            (x * 2.0 - 1.0) * 7.0
        });
        let want = frames_reference(&c, &q);
        assert_eq!(c.frames(&q), want);
        assert_eq!(c.tcp_transform(&q), want.tcp);
    }
}

/// The 7 × 7 solve with full-row updates is the column-range elimination to the bit.
#[test]
fn solve7_full_rows_is_the_column_range_elimination() {
    fn reference(a: &SMatrix<f64, 7, 7>, b: &SVector<f64, 7>) -> Option<SVector<f64, 7>> {
        let mut m = [[0.0f64; 8]; 7];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().take(7).enumerate() {
                *v = a[(i, j)];
            }
            row[7] = b[i];
        }
        for k in 0..7 {
            let mut p = k;
            for i in k + 1..7 {
                if m[i][k].abs() > m[p][k].abs() {
                    p = i;
                }
            }
            if !(m[p][k] != 0.0) {
                return None;
            }
            m.swap(k, p);
            let inv = 1.0 / m[k][k];
            for i in k + 1..7 {
                let f = m[i][k] * inv;
                if f != 0.0 {
                    for j in k + 1..8 {
                        m[i][j] -= f * m[k][j];
                    }
                }
            }
        }
        let mut x = SVector::<f64, 7>::zeros();
        for k in (0..7).rev() {
            let mut s = m[k][7];
            for j in k + 1..7 {
                s -= m[k][j] * x[j];
            }
            x[k] = s / m[k][k];
        }
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
    let c = skewed();
    let mut x = 0.61f64;
    let mut next = || {
        x = (x * 9301.0 + 0.4927).fract();
        x * 2.0 - 1.0
    };
    for n in 0..2000 {
        let q: [f64; 7] = std::array::from_fn(|_| next() * 3.2);
        let j = c.jacobian(&q);
        let mut a = SMatrix::<f64, 7, 7>::from_fn(|r, k| if r < 6 { j[(r, k)] } else { next() });
        if n % 7 == 0 {
            // Exact zeros below pivots, and a singular one.
            a[(4, 0)] = 0.0;
            if n % 14 == 0 {
                let col = a.column(1).into_owned();
                a.set_column(3, &col);
            }
        }
        let b = SVector::<f64, 7>::from_fn(|_, _| next());
        let (got, want) = (solve7(&a, &b), reference(&a, &b));
        assert_eq!(
            got.map(|v| v.map(f64::to_bits)),
            want.map(|v| v.map(f64::to_bits))
        );
    }
}

/// The Newton step's FK (`frames4`: the products reassociated, 4-lane columns, either
/// `sin_cos` copy) is `frames` to round-off.
#[test]
fn frames4_match_frames_to_round_off() {
    let c = &skewed();
    let mut x = 0.29f64;
    type Fk<'a> = Box<dyn Fn(&[f64; 7]) -> kin::Frames4 + 'a>;
    let mut sincos: Vec<Fk> = vec![Box::new(|q| c.frames4(q, kin::PlainSinCos))];
    #[cfg(target_arch = "x86_64")]
    if crate::isa::Isa::Avx2.available() {
        // SAFETY: the CPU has AVX2 (checked just above).
        let sc = unsafe { kin::AvxSinCos::new() };
        sincos.push(Box::new(move |q| c.frames4(q, sc)));
    }
    let tol = 1e-13 * c.scale();
    for _ in 0..2000 {
        let q: [f64; 7] = std::array::from_fn(|_| {
            x = (x * 9301.0 + 0.4927).fract();
            (x * 2.0 - 1.0) * 7.0
        });
        let want = c.frames(&q);
        for f in &sincos {
            let got = f(&q);
            for i in 0..7 {
                assert!((got.origins[i].v3() - want.origins[i]).norm() <= tol);
                assert!((got.axes[i].v3() - want.axes[i]).norm() <= 1e-14);
            }
            for j in 0..3 {
                let col = want.tcp.r.column(j).into_owned();
                assert!((got.tcp[j].v3() - col).norm() <= 1e-14);
            }
            assert!((got.tcp[3].v3() - want.tcp.p).norm() <= tol);
        }
    }
}
