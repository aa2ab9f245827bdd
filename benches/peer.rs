//! Peer benchmark: redres's closed-form IK against a numeric Jacobian IK (the `k` crate,
//! openrr) on the same seeded random reachable poses, after the TRAC-IK protocol: random
//! joint vectors, their full 6-D FK pose as the target, success = the solver's joints reach
//! the target within 1e-6 mm and 1e-6 rad, checked independently with redres's FK.
//!
//! `cargo bench --bench peer` (10,000 poses). Without `--bench` (e.g. `cargo test
//! --all-targets`) it runs a 200-pose smoke version.
//!
//! The peer loads the URDF that `redres urdf` writes (`redres::urdf::to_urdf`), so both
//! solvers work on the same kinematics (k in metres: 1e-6 mm = 1e-9 m). k's
//! `JacobianIkSolver::new(allowable_target_distance, allowable_target_angle,
//! jacobian_multiplier, num_max_try)` is run with tolerances 1e-9 m and 1e-6 rad and
//! `num_max_try = 100`, with k's default step `jacobian_multiplier = 0.5` and with the full
//! Newton step 1.0; and on the URDF as exported ([−π, π] limits, which k clamps to) and with
//! [−2π, 2π] limits (clamping never binds). (k's default `num_max_try = 10` cannot reach 1e-9 m at a
//! step of 0.5: each iteration only halves the error.) Seeds: (a) the fixed configuration
//! [`FIXED_SEED`] (all zeros is singular for this arm: s3 = s6 = 0), (b) the true joints
//! plus uniform noise in ±[`NOISE`] rad per joint (seeded), wrapped to (−π, π].
//! Single-threaded (k's nodes sit behind mutexes). Each peer solve is timed on its own;
//! redres's solves are timed in batches of 100 (a single one is ~0.2 µs, near the clock's
//! resolution) and the per-solve median is over batches.
#![allow(missing_docs)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::{fk, ik, wrap_to_pi, Arm, Branch, Joints, Pose};
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Instant;

const FIXED_SEED: [f64; 7] = [0.0, 0.5, 1.0, 0.5, 0.5, 1.0, 0.0];
const NOISE: f64 = 0.05;
const POS_TOL_MM: f64 = 1e-6;
const ROT_TOL: f64 = 1e-6;

struct Case {
    q: Joints,
    pose: Pose,
    phi: f64,
    branch: Branch,
}

fn cases(arm: &Arm, n: usize) -> Vec<Case> {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let q = Joints::try_new(std::array::from_fn(|_| rng.gen_range(-PI..PI))).unwrap();
        let Ok(r) = ik::recover(arm, &q) else {
            continue; // W on the joint-1 axis: not a well-posed target for either solver
        };
        out.push(Case {
            q,
            pose: r.pose,
            phi: r.phi,
            branch: r.branch,
        });
    }
    out
}

fn reached(arm: &Arm, q: &[f64], target: &Pose) -> bool {
    let Ok(q) = Joints::from_slice(q) else {
        return false;
    };
    let p = fk::fk(arm, &q);
    p.position_error(target) <= POS_TOL_MM && p.rotation_error(target) <= ROT_TOL
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn to_isometry(p: &Pose) -> k::Isometry3<f64> {
    let r = p.rotation();
    let m = k::nalgebra::Matrix3::from_fn(|i, j| r[(i, j)]);
    let rot = k::nalgebra::UnitQuaternion::from_rotation_matrix(
        &k::nalgebra::Rotation3::from_matrix_unchecked(m),
    );
    let t = p.position() / 1000.0;
    k::Isometry3::from_parts(k::Translation3::new(t.x, t.y, t.z), rot)
}

struct Row {
    solver: String,
    seed: &'static str,
    median_us: f64,
    /// Median over the successful solves only.
    ok_median_us: f64,
    mean_us: f64,
    success: usize,
    claimed: usize,
    n: usize,
}

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let n = if full { 10_000 } else { 200 };
    let arm = Arm::paper();
    let cases = cases(&arm, n);
    let targets: Vec<k::Isometry3<f64>> = cases.iter().map(|c| to_isometry(&c.pose)).collect();

    // --- redres closed form, the same run ---
    let mut rows = Vec::new();
    let batch = 100;
    let rounds = if full { 5 } else { 1 };
    for all8 in [false, true] {
        let mut per = Vec::new();
        let t_all = Instant::now();
        for _ in 0..rounds {
            for chunk in cases.chunks(batch) {
                let t = Instant::now();
                for c in chunk {
                    if all8 {
                        let _ = black_box(ik::solve_all(&arm, black_box(&c.pose), c.phi));
                    } else {
                        let _ = black_box(ik::solve(&arm, black_box(&c.pose), c.phi, c.branch));
                    }
                }
                per.push(t.elapsed().as_secs_f64() / chunk.len() as f64);
            }
        }
        let mean = t_all.elapsed().as_secs_f64() / (rounds * n) as f64;
        let success = cases
            .iter()
            .filter(|c| {
                if all8 {
                    ik::solve_all(&arm, &c.pose, c.phi)
                        .map(|s| {
                            s.iter()
                                .all(|s| reached(&arm, &s.joints.to_array(), &c.pose))
                        })
                        .unwrap_or(false)
                } else {
                    ik::solve(&arm, &c.pose, c.phi, c.branch)
                        .map(|s| reached(&arm, &s.joints.to_array(), &c.pose))
                        .unwrap_or(false)
                }
            })
            .count();
        rows.push(Row {
            solver: if all8 {
                "redres ik::solve_all (8 branches)".into()
            } else {
                "redres ik::solve (recovered φ, branch)".into()
            },
            seed: "none (closed form)",
            median_us: 1e6 * median(&mut per),
            ok_median_us: 1e6 * median(&mut per),
            mean_us: 1e6 * mean,
            success,
            claimed: success,
            n,
        });
    }
    let redres_median = rows[0].median_us;

    // --- the peer: k's Jacobian IK on the exported URDF ---
    let load = |text: &str| {
        let path = std::env::temp_dir().join(format!("redres-peer-{}.urdf", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let chain = k::Chain::<f64>::from_urdf_file(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        k::SerialChain::from_end(chain.find(redres::urdf::TIP_JOINT).unwrap())
    };
    // As `redres urdf` writes it (revolute, [−π, π]), and with the limits widened to
    // [−2π, 2π] in the text (redres's joint limits live in [−π, π]) so that k's clamping
    // to the limits never binds (redres's closed form has no limits either).
    let text = redres::urdf::to_urdf(&arm);
    let pi = format!("lower=\"{}\" upper=\"{}\"", -PI, PI);
    let wide = text.replace(
        &pi,
        &format!("lower=\"{}\" upper=\"{}\"", -2.0 * PI, 2.0 * PI),
    );
    assert_eq!(wide.matches("upper=\"6.28").count(), 7);
    let chains = [("[−π, π]", load(&text)), ("[−2π, 2π]", load(&wide))];
    let mut noise_rng = ChaCha8Rng::seed_from_u64(7);
    let nearby: Vec<[f64; 7]> = cases
        .iter()
        .map(|c| {
            let q = c.q.to_array();
            std::array::from_fn(|j| wrap_to_pi(q[j] + noise_rng.gen_range(-NOISE..=NOISE)))
        })
        .collect();
    let t_peer = Instant::now();
    let configs = [(0, 0.5), (0, 1.0), (1, 1.0)];
    for (ci, step) in configs {
        let (limits, chain) = &chains[ci];
        let solver = k::JacobianIkSolver::new(1e-9, ROT_TOL, step, 100);
        for seed_kind in ["fixed", "nearby"] {
            let mut times = Vec::with_capacity(n);
            let mut ok_times = Vec::with_capacity(n);
            let (mut success, mut claimed) = (0, 0);
            for (i, c) in cases.iter().enumerate() {
                let seed = if seed_kind == "fixed" {
                    FIXED_SEED
                } else {
                    nearby[i]
                };
                chain.set_joint_positions(&seed).unwrap();
                let t = Instant::now();
                let r = k::InverseKinematicsSolver::solve(&solver, chain, &targets[i]);
                let dt = t.elapsed().as_secs_f64();
                times.push(dt);
                claimed += usize::from(r.is_ok());
                if reached(&arm, &chain.joint_positions(), &c.pose) {
                    success += 1;
                    ok_times.push(dt);
                }
            }
            let mean = times.iter().sum::<f64>() / n as f64;
            rows.push(Row {
                solver: format!("k JacobianIkSolver, step {step}, URDF limits {limits}"),
                seed: if seed_kind == "fixed" {
                    "fixed [0, .5, 1, .5, .5, 1, 0]"
                } else {
                    "nearby (true ± 0.05 rad)"
                },
                median_us: 1e6 * median(&mut times),
                ok_median_us: if ok_times.is_empty() {
                    f64::NAN
                } else {
                    1e6 * median(&mut ok_times)
                },
                mean_us: 1e6 * mean,
                success,
                claimed,
                n,
            });
        }
    }
    let peer_seconds = t_peer.elapsed().as_secs_f64();

    println!();
    println!(
        "IK on {n} seeded random reachable poses (full 6-D pose; success = within {POS_TOL_MM:e} mm and {ROT_TOL:e} rad by redres's FK); peer total {peer_seconds:.1} s"
    );
    println!("| solver | seed | median per solve | median of successful solves | mean per solve | success | solver says converged | ratio of medians to redres ik::solve |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {} | {:.3} µs | {:.3} µs | {:.3} µs | {:.2} % ({}/{}) | {:.2} % | {:.0}× |",
            r.solver,
            r.seed,
            r.median_us,
            r.ok_median_us,
            r.mean_us,
            100.0 * r.success as f64 / r.n as f64,
            r.success,
            r.n,
            100.0 * r.claimed as f64 / r.n as f64,
            r.median_us / redres_median
        );
    }
    let best = rows[2..]
        .iter()
        .min_by(|a, b| a.median_us.total_cmp(&b.median_us))
        .unwrap();
    println!(
        "redres/peer: the closed form (100 % success) is {:.0}× faster than the fastest peer configuration by median ({}, seed {}: {:.2} % success), {:.0}× by its successful solves only; target ≥ 1000×",
        best.median_us / redres_median,
        best.solver,
        best.seed,
        100.0 * best.success as f64 / best.n as f64,
        best.ok_median_us / redres_median
    );
}
