//! Kinematics micro-benchmarks: FK, Jacobian + ω, IK (one branch and all 8).
#![allow(missing_docs)]
//!
//! `cargo bench --bench kinematics`. Inputs are seeded random reachable poses.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::{fk, ik, jacobian, Arm, Branch, Joints, Pose};
use std::f64::consts::PI;

fn inputs(n: usize) -> (Vec<Joints>, Vec<(ik::IkProblem, Pose, f64)>) {
    let arm = Arm::paper();
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut qs = Vec::new();
    let mut problems = Vec::new();
    while problems.len() < n {
        let q: [f64; 7] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
        let q = Joints::try_new(q).unwrap();
        let pose = fk::fk(&arm, &q);
        let Ok(r) = ik::recover(&arm, &q) else {
            continue;
        };
        qs.push(q);
        problems.push((ik::IkProblem::new(&arm, &pose).unwrap(), r.pose, r.phi));
    }
    (qs, problems)
}

fn bench(c: &mut Criterion) {
    let arm = Arm::paper();
    let (qs, problems) = inputs(1024);
    let mut i = 0usize;
    let mut next = || {
        i = (i + 1) & 1023;
        i
    };
    c.bench_function("fk", |b| b.iter(|| fk::fk(&arm, black_box(&qs[next()]))));
    c.bench_function("jacobian+omega", |b| {
        b.iter(|| jacobian::manipulability(&arm, black_box(&qs[next()])))
    });
    c.bench_function("omega_closed_form", |b| {
        b.iter(|| jacobian::manipulability_closed_form(&arm, black_box(&qs[next()])))
    });
    c.bench_function("ik_one_branch+omega_prepared", |b| {
        b.iter(|| {
            let (p, _, phi) = &problems[next()];
            p.solve_with_manipulability(black_box(*phi), Branch::ALL[3])
        })
    });
    c.bench_function("ik_all_8_prepared", |b| {
        b.iter(|| {
            let (p, _, phi) = &problems[next()];
            p.solve_all(black_box(*phi))
        })
    });
    c.bench_function("ik_one_branch_prepared", |b| {
        b.iter(|| {
            let (p, _, phi) = &problems[next()];
            p.solve(black_box(*phi), Branch::ALL[3])
        })
    });
    c.bench_function("ik_one_branch_from_pose", |b| {
        b.iter(|| {
            let (_, pose, phi) = &problems[next()];
            ik::solve(&arm, black_box(pose), black_box(*phi), Branch::ALL[3])
        })
    });
    c.bench_function("ik_all_8_from_pose", |b| {
        b.iter(|| {
            let (_, pose, phi) = &problems[next()];
            ik::solve_all(&arm, black_box(pose), black_box(*phi))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
