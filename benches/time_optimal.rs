//! Time-optimal parameterisation (TOPP-RA) of Case-3-sized joint paths: 1000 and 8000
//! samples × 7 joints (Case 3's samples, and the grid its `time_optimal` plan retimes on),
//! smooth curves with zero-inertia points, joint speed and acceleration limits, the grid on
//! the samples. After the criterion runs, the `toppra` Python package (the peer) times the
//! same paths with the same limits and grid (`tests/data/toppra_duration.py`, 11 runs, its
//! spline included, as `spline+parameterize` here), and both durations are printed.
//!
//! `cargo bench -j 1 --bench time_optimal -- --warm-up-time 1 --measurement-time 3`
#![allow(missing_docs)]

use criterion::{criterion_group, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::time_optimal::{parameterize, JointPath, Limits};
use std::hint::black_box;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

/// `n` samples of 7 joints over s ∈ [0, 100] (Case 3's span): a few seeded sines each.
fn samples(n: usize) -> (Vec<f64>, Vec<[f64; 7]>) {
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
    let s: Vec<f64> = (0..n).map(|k| k as f64 * 100.0 / (n - 1) as f64).collect();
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

fn limits() -> Limits {
    Limits::new(vec![0.05; 7], vec![0.01; 7])
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("time_optimal");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    let limits = limits();
    for n in [1000, 8000] {
        let (s, q) = samples(n);
        let path = JointPath::new(&s, &q).unwrap();
        let grid = path.knots().to_vec();
        g.bench_function(format!("spline_{n}x7"), |b| {
            b.iter(|| JointPath::new(black_box(&s), black_box(&q)).unwrap())
        });
        g.bench_function(format!("parameterize_{n}x7"), |b| {
            b.iter(|| parameterize(black_box(&path), &limits, &grid).unwrap())
        });
        g.bench_function(format!("spline+parameterize_{n}x7"), |b| {
            b.iter(|| {
                let p = JointPath::new(black_box(&s), black_box(&q)).unwrap();
                parameterize(&p, &limits, p.knots()).unwrap()
            })
        });
    }
    g.finish();
}

/// toppra on the same paths: its median wall time and duration beside ours.
fn peer() {
    let limits = limits();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/toppra_duration.py");
    for n in [1000, 8000] {
        let (s, q) = samples(n);
        let path = JointPath::new(&s, &q).unwrap();
        let ours = parameterize(&path, &limits, path.knots()).unwrap();
        let file = std::env::temp_dir().join(format!("redres-bench-toppra-{n}.json"));
        let input = serde_json::json!({
            "s": s,
            "q": q,
            "max_joint_speed": limits.max_joint_speed,
            "max_joint_acceleration": limits.max_joint_acceleration,
        });
        std::fs::write(&file, input.to_string()).unwrap();
        let out = Command::new("python3")
            .arg(&script)
            .arg(&file)
            .args(["--runs", "11"])
            .output();
        let _ = std::fs::remove_file(&file);
        match out {
            Ok(o) if o.status.success() => {
                let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
                let theirs = v["duration"].as_f64().unwrap();
                println!(
                    "toppra {n}x7: median {:.2} ms (best {:.2} ms) of 11 runs, duration {theirs:.6} s; redres duration {:.6} s ({} rounds), relative difference {:+.2e}",
                    v["median"].as_f64().unwrap() * 1e3,
                    v["seconds"].as_f64().unwrap() * 1e3,
                    ours.duration(),
                    ours.rounds,
                    (ours.duration() - theirs) / theirs
                );
            }
            Ok(o) => println!(
                "toppra {n}x7: failed: {}",
                String::from_utf8_lossy(&o.stderr)
            ),
            Err(e) => println!("toppra {n}x7: python3 did not run: {e}"),
        }
    }
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    peer();
}
