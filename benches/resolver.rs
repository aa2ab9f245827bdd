//! Resolver benchmarks on Case 3 at 1001 samples × 1440 φ candidates:
//! the candidate stage at 1 and 2 threads, the DP, one SQP iteration, and the whole
//! pipeline (figures excluded). `cargo bench --bench resolver`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use redres::resolver::{candidates, dp, qp, BranchChoice};
use redres::{config, plan};
use std::path::Path;
use std::time::Duration;

fn case3() -> config::Plan {
    let mut p =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml")).unwrap();
    p.samples = 1001;
    p.settings = p.settings.modified(|s| s.grid = 1440).unwrap();
    p
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

fn bench(c: &mut Criterion) {
    let p = case3();
    let samples = p.trajectory.sample(p.samples).unwrap();
    let BranchChoice::Fixed(branch) = p.settings.branch else {
        panic!("case3 has a fixed branch")
    };
    let (problems, singular) = candidates::prepare(&p.arm, &samples).unwrap();
    let mut g = c.benchmark_group("case3_1001x1440");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    for threads in [1, 2] {
        let pl = pool(threads);
        g.bench_function(format!("candidates_{threads}_threads"), |b| {
            b.iter(|| {
                pl.install(|| {
                    candidates::evaluate(
                        &p.arm,
                        &samples,
                        &problems,
                        &singular,
                        &p.settings,
                        branch,
                        &|| {},
                    )
                })
            })
        });
    }
    let grid = candidates::evaluate(
        &p.arm,
        &samples,
        &problems,
        &singular,
        &p.settings,
        branch,
        &|| {},
    );
    let omega_ref = grid.omega_ref();
    for threads in [1, 2] {
        let pl = pool(threads);
        g.bench_function(format!("dp_{threads}_threads"), |b| {
            b.iter(|| {
                pl.install(|| {
                    dp::dynamic_programming(
                        &grid,
                        &samples,
                        &p.settings.weights,
                        &p.settings,
                        omega_ref,
                    )
                    .unwrap()
                })
            })
        });
    }
    let start =
        dp::dynamic_programming(&grid, &samples, &p.settings.weights, &p.settings, omega_ref)
            .unwrap();
    let one = p.settings.modified(|s| s.qp.max_iterations = 1).unwrap();
    let dt = 100.0 / 1000.0;
    g.bench_function("sqp_one_iteration", |b| {
        b.iter(|| qp::refine(&p.arm, &grid, &start, &one.weights, &one, omega_ref, dt).unwrap())
    });
    g.bench_function("pipeline_2_threads", |b| {
        b.iter(|| plan::run(&p, &|| {}).unwrap())
    });
    g.finish();
    // One report of the QP solve times alone (setup + Clarabel), from a full run.
    let r = plan::run(&p, &|| {}).unwrap();
    let mut t = r.resolution.qp().unwrap().solve_seconds.clone();
    t.sort_by(f64::total_cmp);
    println!(
        "QP solves: {} iterations, median {:.2} ms, max {:.2} ms; candidates: {} evaluations",
        t.len(),
        1e3 * t[t.len() / 2],
        1e3 * t[t.len() - 1],
        grid.len()
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
