//! Case 3 with all three resolvers in one run: `cargo run --release --example compare [CONFIG]`.
//!
//! The position method (candidate grid, DP, SQP; configs/case3.toml as it is), the online
//! method (the same settings streamed through a lookahead window of `[online] horizon`
//! samples, default 50, and of 4× that), and the
//! velocity-level baseline (resolved-rate control with the pseudo-inverse, pose-error
//! feedback k_p and a null-space step k_ω·∇ω), started from the position method's first
//! configuration (same φ, same branch), with its default settings and with a few variations
//! (open loop, Euler, no null-space term). Prints one table: tracking error (largest and at
//! the end), smallest σ_min and ω, mean ω, joint travel Σ_i Σ_j |Δθ_ij|, branch changes and
//! the compute time (median of 3 runs; sampling + resolving, no figures, no files).

use redres::resolver::{self, Integrator, Method, Resolution, VelocitySettings};
use redres::{config, plan};
use std::path::PathBuf;

fn travel(res: &Resolution) -> f64 {
    resolver::joint_travel(&res.samples)
}

fn timed(p: &config::Plan) -> Result<(plan::PlanResult, f64), redres::Error> {
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..3 {
        let r = plan::run(p, &|| {})?;
        times.push(r.seconds);
        last = Some(r);
    }
    times.sort_by(f64::total_cmp);
    match last {
        Some(r) => Ok((r, times[1])),
        None => unreachable!(),
    }
}

fn main() -> Result<(), redres::Error> {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("configs/case3.toml"));
    let mut p = config::load(&path)?;
    p.settings = p.settings.modified(|s| s.method = Method::Position)?;
    let (pos, pos_t) = timed(&p)?;
    let start_phi = pos.resolution.samples[0].phi;
    let d = VelocitySettings::default();
    let variants: [(&str, VelocitySettings); 5] = [
        (
            "velocity, defaults (Heun, k_p = 1 /s, k_ω = 1e-4)",
            VelocitySettings { ..d },
        ),
        (
            "velocity, open loop (k_p = 0)",
            VelocitySettings {
                feedback_gain: 0.0,
                ..d
            },
        ),
        (
            "velocity, no null-space step (k_ω = 0)",
            VelocitySettings {
                null_space_gain: 0.0,
                ..d
            },
        ),
        (
            "velocity, Euler",
            VelocitySettings {
                integrator: Integrator::Euler,
                ..d
            },
        ),
        (
            "velocity, Euler, open loop",
            VelocitySettings {
                integrator: Integrator::Euler,
                feedback_gain: 0.0,
                ..d
            },
        ),
    ];
    let mut rows = vec![("position (grid + DP + SQP)".to_string(), pos, pos_t)];
    // The configured horizon, and a 4× longer one: the look-ahead trades latency (and the
    // delay before a pose's joints are emitted) for closeness to the offline path.
    let horizon = p.settings.online.horizon;
    for h in [horizon, 4 * horizon] {
        let mut o = p.clone();
        o.settings = o.settings.modified(|s| {
            s.method = Method::Online;
            s.online.horizon = h;
        })?;
        let (online, online_t) = timed(&o)?;
        let name = format!("online (H = {h}, DP + 1 SQP step per sample)");
        rows.push((name, online, online_t));
    }
    for (name, v) in variants {
        let mut q = p.clone();
        q.settings = q.settings.modified(|s| {
            s.method = Method::Velocity;
            s.velocity = VelocitySettings {
                start_phi: Some(start_phi),
                ..v
            };
        })?;
        let (r, t) = timed(&q)?;
        rows.push((name.to_string(), r, t));
    }
    println!(
        "{}: {} samples over {} s, branch {}, start φ = {start_phi:.6} rad for every method",
        path.display(),
        p.samples,
        p.trajectory.time_span().1 - p.trajectory.time_span().0,
        rows[0].1.resolution.branch
    );
    println!();
    println!("| method | max pos err (mm) | final pos err (mm) | max rot err (rad) | final rot err (rad) | min σ_min | min ω (mm³) | mean ω (mm³) | joint travel Σ\\|Δθ\\| (rad) | branch changes | time (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, r, t) in &rows {
        let res = &r.resolution;
        let v = &res.verification;
        let last = res.samples[res.samples.len() - 1];
        let changes = res
            .velocity()
            .map_or("0 (fixed)".to_string(), |x| x.branch_changes.to_string());
        println!(
            "| {name} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.4} | {:.0} | {:.0} | {:.4} | {changes} | {t:.4} |",
            v.max_pos_err,
            last.pos_err,
            v.max_rot_err,
            last.rot_err,
            v.min_sigma_min,
            v.omega_min,
            v.omega_mean,
            travel(res),
        );
    }
    let pt = rows[0].1.resolution.timings;
    let vt = rows[2].1.resolution.timings;
    println!();
    println!(
        "stages (last run): position: prepare {:.4} s, candidates {:.4} s, DP {:.4} s, SQP {:.4} s, verify {:.4} s; velocity: prepare {:.4} s (singular-set prediction for the report), start {:.4} s, integrate {:.4} s, verify {:.4} s",
        pt.prepare, pt.candidates, pt.global, pt.qp, pt.verify, vt.prepare, vt.candidates, vt.integrate, vt.verify
    );
    Ok(())
}
