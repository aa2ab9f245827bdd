//! Scaling of the resolver pipeline on Case 3 (configs/case3.toml): N ∈ {100, 1000, 10000}
//! samples × M ∈ {360, 1440} φ candidates, at 1 and 2 threads (each run inside
//! `rayon::ThreadPoolBuilder::new().num_threads(t).build()?.install`). Per configuration the
//! whole `plan::run` (sampling + resolving, no figures) is timed; the stage times are those
//! of the median run. The velocity method (no grid) is timed per N for comparison.
//!
//! `cargo bench --bench scaling` (the largest case, 10000 × 1440, takes seconds per run,
//! so it runs once; configurations up to N·M = 1.44e6 run 3 times, median). Without
//! `--bench` (as in `cargo test --all-targets`) it runs N = 100, M = 360 only.
//!
//! Expected growth: candidates ∝ N·M (one closed-form IK + ω per cell), the DP ∝ N·M·(2K+1)
//! with K = ⌊max_phi_step·M/2π⌋ window cells, the SQP ∝ N per iteration (banded QP).
#![allow(missing_docs)]

use redres::resolver::Method;
use redres::{config, plan};
use std::path::Path;

struct Row {
    n: usize,
    m: usize,
    threads: usize,
    total: f64,
    stages: redres::resolver::Timings,
    qp_iterations: usize,
    qp_status: String,
    runs: usize,
}

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let base =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml")).unwrap();
    let (ns, ms): (&[usize], &[usize]) = if full {
        (&[100, 1000, 10000], &[360, 1440])
    } else {
        (&[100], &[360])
    };
    let mut rows = Vec::new();
    let mut vel = Vec::new();
    for &n in ns {
        for &m in ms {
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut p = base.clone();
                p.samples = n;
                p.settings = p.settings.modified(|s| s.grid = m).unwrap();
                let runs = if full && n * m <= 1_440_000 { 3 } else { 1 };
                let mut results: Vec<plan::PlanResult> = (0..runs)
                    .map(|_| pool.install(|| plan::run(&p, &|| {})).unwrap())
                    .collect();
                results.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
                let r = &results[runs / 2];
                rows.push(Row {
                    n,
                    m,
                    threads,
                    total: r.seconds,
                    stages: r.resolution.timings,
                    qp_iterations: r.resolution.qp().map_or(0, |q| q.iterations),
                    qp_status: r.resolution.qp().map_or(String::new(), |q| {
                        format!("{:?} (Clarabel: {:?})", q.stop, q.last_status)
                    }),
                    runs,
                });
                eprintln!("N = {n}, M = {m}, {threads} thread(s): {:.3} s", r.seconds);
            }
        }
        let mut p = base.clone();
        p.samples = n;
        p.settings = p
            .settings
            .modified(|s| s.method = Method::Velocity)
            .unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut t: Vec<(f64, f64)> = (0..3)
            .map(|_| {
                let r = pool.install(|| plan::run(&p, &|| {})).unwrap();
                (r.seconds, r.resolution.timings.integrate)
            })
            .collect();
        t.sort_by(|a, b| a.0.total_cmp(&b.0));
        vel.push((n, t[1]));
    }
    println!();
    println!("Position method on Case 3 (plan::run, median of `runs`):");
    println!("| N samples | M candidates | threads | total (s) | candidates (s) | DP (s) | SQP (s) | SQP iterations, end | SQP per iteration (ms) | prepare + verify (s) | ns per cell (candidates / (N·M)) | runs |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let s = &r.stages;
        println!(
            "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {}, {} | {:.1} | {:.3} | {:.0} | {} |",
            r.n,
            r.m,
            r.threads,
            r.total,
            s.candidates,
            s.global,
            s.qp,
            r.qp_iterations,
            r.qp_status,
            1e3 * s.qp / r.qp_iterations.max(1) as f64,
            s.prepare + s.verify,
            1e9 * s.candidates / (r.n * r.m) as f64,
            r.runs
        );
    }
    println!();
    println!("Velocity method on Case 3 (1 thread, median of 3):");
    println!("| N samples | total (s) | integration (s) | µs per sample |");
    println!("|---|---|---|---|");
    for (n, (total, integ)) in &vel {
        println!(
            "| {n} | {total:.4} | {integ:.4} | {:.1} |",
            1e6 * integ / *n as f64
        );
    }
    if full {
        // Growth factors at 1 thread, M = 1440: N 1000 → 10000, and M 360 → 1440 at N = 10000.
        let at = |n, m, t| {
            rows.iter()
                .find(|r| r.n == n && r.m == m && r.threads == t)
                .unwrap()
        };
        let (a, b) = (at(1000, 1440, 1), at(10000, 1440, 1));
        let c = at(10000, 360, 1);
        let d = at(10000, 1440, 2);
        println!();
        println!(
            "growth at 1 thread: N ×10 (1000 → 10000, M = 1440): candidates ×{:.1}, DP ×{:.1}, SQP per iteration ×{:.1}, total ×{:.1}; M ×4 (360 → 1440, N = 10000): candidates ×{:.1}, DP ×{:.1}, SQP ×{:.1}; 2 threads vs 1 at 10000 × 1440: total ×{:.2} faster (candidates ×{:.2})",
            b.stages.candidates / a.stages.candidates,
            b.stages.global / a.stages.global,
            (b.stages.qp / b.qp_iterations.max(1) as f64)
                / (a.stages.qp / a.qp_iterations.max(1) as f64),
            b.total / a.total,
            b.stages.candidates / c.stages.candidates,
            b.stages.global / c.stages.global,
            b.stages.qp / c.stages.qp,
            b.total / d.total,
            b.stages.candidates / d.stages.candidates,
        );
    }
}
