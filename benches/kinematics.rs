//! Kinematics micro-benchmarks: FK, Jacobian + ω, IK (one branch and all 8), and the
//! batched IK across φ against the scalar path on the same candidates.
#![allow(missing_docs)]
//!
//! `cargo bench --bench kinematics`. Inputs are seeded random reachable poses.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::resolver::candidates::phi_grid;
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

/// One branch + ω over all 1440 φ of the resolver's grid for one pose (poses cycled): the
/// scalar `solve_with_manipulability` per φ, and `solve_batch` (sin/cos shared). Criterion
/// reports candidates/s; time per iteration / 1440 is the amortised cost of one branch.
fn bench_batch(c: &mut Criterion) {
    let (_, problems) = inputs(1024);
    let phis = phi_grid(1440);
    let batch = ik::PhiBatch::new(&phis);
    let branch = Branch::ALL[3];
    let mut g = c.benchmark_group("ik_grid_1440");
    g.throughput(Throughput::Elements(phis.len() as u64));
    let mut i = 0usize;
    g.bench_function("one_branch+omega_scalar", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let p = &problems[i].0;
            let mut acc = 0.0;
            for &phi in &phis {
                if let Ok((s, w)) = p.solve_with_manipulability(black_box(phi), branch) {
                    acc += w + s.joints.to_array()[6];
                }
            }
            acc
        })
    });
    g.bench_function("one_branch+omega_batch", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            let p = &problems[i].0;
            let mut acc = 0.0;
            p.solve_batch(black_box(&batch), branch, |_, got| {
                if let Some((s, w)) = got {
                    acc += w + s.joints.to_array()[6];
                }
            });
            acc
        })
    });
    g.finish();
}

criterion_group!(benches, bench, bench_batch);
criterion_main!(benches);
