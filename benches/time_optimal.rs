//! Time-optimal parameterisation (TOPP-RA) of a Case-3-sized joint path: 1000 samples × 7
//! joints, smooth curves with zero-inertia points, joint speed and acceleration limits, the
//! grid on the samples. `cargo bench --bench time_optimal`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::time_optimal::{parameterize, JointPath, Limits};
use std::hint::black_box;
use std::time::Duration;

/// 1000 samples of 7 joints over s ∈ [0, 100] (Case 3's span): a few seeded sines each.
fn case3_sized_samples() -> (Vec<f64>, Vec<[f64; 7]>) {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    let waves: Vec<[(f64, f64, f64); 3]> = (0..7)
        .map(|_| {
            [(); 3].map(|_| {
                (
                    rng.gen_range(0.1..0.6),
                    rng.gen_range(0.01..0.08),
                    rng.gen_range(0.0..std::f64::consts::TAU),
                )
            })
        })
        .collect();
    let s: Vec<f64> = (0..1000).map(|k| k as f64 * 100.0 / 999.0).collect();
    let q: Vec<[f64; 7]> = s
        .iter()
        .map(|&s| {
            let mut q = [0.0; 7];
            for (j, w) in waves.iter().enumerate() {
                q[j] = w.iter().map(|(a, f, p)| a * (f * s + p).sin()).sum();
            }
            q
        })
        .collect();
    (s, q)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("time_optimal");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    let (s, q) = case3_sized_samples();
    let path = JointPath::new(&s, &q).unwrap();
    let grid = path.knots().to_vec();
    let limits = Limits::new(vec![0.05; 7], vec![0.01; 7]);
    g.bench_function("spline_1000x7", |b| {
        b.iter(|| JointPath::new(black_box(&s), black_box(&q)).unwrap())
    });
    g.bench_function("toppra_1000x7", |b| {
        b.iter(|| parameterize(black_box(&path), &limits, &grid).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
