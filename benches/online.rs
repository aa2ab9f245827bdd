//! Per-sample latency of the online method on Case 3 (configs/case3.toml: 1000 samples,
//! M = 1440 candidates) at H = 50 (or `REDRES_BENCH_HORIZON`): every `OnlineResolver::push`
//! is timed (row evaluation, window DP, one SQP step, checks of the emitted sample), then
//! `finish` (the last H − 1 samples, one window solve each). Prints the median, 90th and 99th percentiles and the
//! largest latency of the pushes that emit, and of the fill phase (pushes that only
//! buffer). A latency distribution along a stream, not a repeated call: criterion's
//! statistics do not fit, so this is a plain harness.
//!
//! `cargo bench --bench online` (1 thread and 2 threads; `REDRES_BENCH_HORIZON=N` for
//! another H than the default 50); without `--bench` (as in `cargo test --all-targets`) it
//! runs 120 samples at M = 360 once.
#![allow(missing_docs)]

use redres::config;
use redres::resolver::online::{OnlineResolver, OnlineSettings};
use std::path::Path;
use std::time::Instant;

/// CPU time of the calling thread, ms (with one rayon thread all the work of a push runs
/// on it, so this is the latency without the time the machine's other processes took).
fn thread_cpu_ms() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid pointer to a timespec; CLOCK_THREAD_CPUTIME_ID exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6
}

fn pct(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let i = ((v.len() as f64 - 1.0) * p).round() as usize;
    v[i]
}

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let mut p =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml")).unwrap();
    if !full {
        p.samples = 120;
        p.settings = p.settings.modified(|b| b.grid = 360).unwrap();
    }
    let s = p.trajectory.sample(p.samples).unwrap();
    // `REDRES_BENCH_HORIZON=120 cargo bench --bench online`: another H than the default.
    let online = match std::env::var("REDRES_BENCH_HORIZON") {
        Ok(h) => {
            let online = OnlineSettings {
                horizon: h.parse().unwrap_or_else(|_| {
                    panic!("REDRES_BENCH_HORIZON = {h:?}: not a whole number of samples")
                }),
                auto: None,
            };
            if let Err(e) = online.validate() {
                panic!("REDRES_BENCH_HORIZON = {h}: {e}");
            }
            online
        }
        Err(_) => OnlineSettings::default(),
    };
    println!(
        "online, Case 3: N = {}, M = {}, H = {}",
        s.len(),
        p.settings.grid,
        online.horizon
    );
    println!("| threads | emitting pushes: median (ms) | p90 | p99 | max | fill pushes: median (ms) | max | finish, per sample (ms) | total (s) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    let threads: &[usize] = if full { &[1, 2] } else { &[1] };
    let arm = p.robot.model_arm();
    let mut cpu_rows = Vec::new();
    for &t in threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap();
        pool.install(|| {
            let t0 = Instant::now();
            let mut r = OnlineResolver::new(&arm, &p.settings, online, s.len()).unwrap();
            let (mut emit, mut fill, mut cpu) = (Vec::new(), Vec::new(), Vec::new());
            for x in &s {
                let (a, c) = (Instant::now(), thread_cpu_ms());
                let e = r.push(*x).unwrap();
                let (dt, dc) = (a.elapsed().as_secs_f64() * 1e3, thread_cpu_ms() - c);
                if e.is_some() {
                    emit.push(dt);
                    cpu.push(dc);
                } else {
                    fill.push(dt);
                }
            }
            let a = Instant::now();
            let rest = r.finish().unwrap();
            let fin = a.elapsed().as_secs_f64() * 1e3 / rest.len().max(1) as f64;
            let total = t0.elapsed().as_secs_f64();
            let emax = emit.iter().copied().fold(0.0, f64::max);
            let fmax = fill.iter().copied().fold(0.0, f64::max);
            let cmax = cpu.iter().copied().fold(0.0, f64::max);
            println!(
                "| {t} | {:.3} | {:.3} | {:.3} | {emax:.3} | {:.3} | {fmax:.3} | {fin:.3} | {total:.3} |",
                pct(&mut emit, 0.5),
                pct(&mut emit, 0.9),
                pct(&mut emit, 0.99),
                pct(&mut fill, 0.5),
            );
            if t == 1 {
                cpu_rows.push(format!(
                    "thread CPU time of the emitting pushes (1 thread): median {:.3} ms, p90 {:.3}, p99 {:.3}, max {cmax:.3}",
                    pct(&mut cpu, 0.5),
                    pct(&mut cpu, 0.9),
                    pct(&mut cpu, 0.99),
                ));
            }
        });
    }
    for r in cpu_rows {
        println!("{r}");
    }
}
