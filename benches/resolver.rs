//! Resolver benchmarks on Case 3 at 1001 samples × 1440 φ candidates:
//! the candidate stage at 1 and 2 threads (batched IK, and the previous scalar loop as a
//! reference in the same run), the DP (vectorised rows, and the previous scalar rows), one
//! SQP iteration, and the whole pipeline (figures excluded). `cargo bench --bench resolver`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rayon::prelude::*;
use redres::ik::IkProblem;
use redres::resolver::candidates::{phi_grid, CandidateGrid, Cell};
use redres::resolver::{candidates, dp, qp, BranchChoice, ResolverSettings, Weights};
use redres::singularity::SingularSet;
use redres::{config, plan, wrap_to_pi, Arm, Branch};
use std::f64::consts::PI;
use std::path::Path;
use std::time::Duration;

/// The candidate grid as it was before the batched IK (one scalar
/// `solve_with_manipulability` per cell, rows in place in parallel): the reference for the
/// speed-up, measured in the same run.
fn candidates_scalar(
    arm: &Arm,
    problems: &[IkProblem],
    singular: &[SingularSet],
    settings: &ResolverSettings,
    branch: Branch,
) -> (Vec<Cell>, Vec<f64>, Vec<[f64; 7]>) {
    let phis = phi_grid(settings.grid);
    let (n, m) = (problems.len(), phis.len());
    let mut cells = vec![Cell::Infeasible; n * m];
    let mut omega = vec![0.0; n * m];
    let mut joints = vec![[0.0; 7]; n * m];
    cells
        .par_chunks_mut(m)
        .zip(omega.par_chunks_mut(m))
        .zip(joints.par_chunks_mut(m))
        .enumerate()
        .for_each(|(i, ((cells, omega), joints))| {
            for (k, &phi) in phis.iter().enumerate() {
                let (c, w, q) = match problems[i].solve_with_manipulability(phi, branch) {
                    Err(_) => (Cell::Infeasible, f64::NAN, [f64::NAN; 7]),
                    Ok((sol, w)) => {
                        let cell = if !arm.within_limits(&sol.joints) {
                            Cell::JointLimit
                        } else if singular[i].distance(phi, branch) < settings.singular_margin {
                            Cell::NearSingular
                        } else if w < settings.min_manipulability {
                            Cell::LowManipulability
                        } else {
                            Cell::Admissible
                        };
                        (cell, w, sol.joints.to_array())
                    }
                };
                cells[k] = c;
                omega[k] = w;
                joints[k] = q;
            }
        });
    (cells, omega, joints)
}

/// The DP's inner loop as it was before the vectorised rows (each cell on its own, rows
/// collected into a new vector): the reference, without the backtracking.
fn dp_scalar_rows(
    grid: &CandidateGrid,
    w: &Weights,
    settings: &ResolverSettings,
    omega_ref: f64,
) -> f64 {
    let (n, m) = (grid.rows(), grid.cols());
    let dphi = 2.0 * PI / m as f64;
    let k_win = ((settings.max_phi_step / dphi + 1e-9).floor() as isize).clamp(1, m as isize / 2);
    let scale = (n - 1) as f64;
    let node = |i: usize, k: usize| {
        -w.manipulability * grid.omega()[grid.idx(i, k)] / omega_ref / n as f64
    };
    let step_cost = |a: &[f64; 7], b: &[f64; 7]| {
        let mut travel = 0.0;
        for j in 0..7 {
            let d = wrap_to_pi(b[j] - a[j]);
            travel += w.joint_weights[j] * d * d;
        }
        let d2 = wrap_to_pi(b[1] - a[1]);
        w.travel * travel + w.theta2_hold * d2 * d2
    };
    let mut v: Vec<f64> = (0..m)
        .map(|k| {
            if grid.admissible(0, k) {
                node(0, k)
            } else {
                f64::INFINITY
            }
        })
        .collect();
    let mut back = vec![0i32; n * m];
    for i in 1..n {
        let row: Vec<(f64, i32)> = (0..m)
            .into_par_iter()
            .with_min_len(64)
            .map(|k| {
                if !grid.admissible(i, k) {
                    return (f64::INFINITY, 0);
                }
                let qk = &grid.joints_at(i, k);
                let (mut best, mut best_d) = (f64::INFINITY, 0);
                for d in -k_win..=k_win {
                    let kp = (k as isize + d).rem_euclid(m as isize) as usize;
                    let vp = v[kp];
                    if !vp.is_finite() {
                        continue;
                    }
                    let qp = &grid.joints_at(i - 1, kp);
                    let step = d as f64 * dphi;
                    let e = scale * (step_cost(qp, qk) + w.smoothness * step * step);
                    if vp + e < best {
                        best = vp + e;
                        best_d = d as i32;
                    }
                }
                (best + node(i, k), best_d)
            })
            .collect();
        for (k, (c, d)) in row.into_iter().enumerate() {
            v[k] = c;
            back[i * m + k] = d;
        }
    }
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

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
    let arm = p.robot.model_arm();
    let (problems, singular) = candidates::prepare(&arm, &samples).unwrap();
    let mut g = c.benchmark_group("case3_1001x1440");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    g.throughput(Throughput::Elements(
        (samples.len() * p.settings.grid) as u64,
    ));
    for threads in [1, 2] {
        let pl = pool(threads);
        g.bench_function(
            format!("candidates_scalar_reference_{threads}_threads"),
            |b| {
                b.iter(|| {
                    pl.install(|| {
                        candidates_scalar(&arm, &problems, &singular, &p.settings, branch)
                    })
                })
            },
        );
        g.bench_function(format!("candidates_{threads}_threads"), |b| {
            b.iter(|| {
                pl.install(|| {
                    candidates::evaluate(
                        &arm,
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
        &arm,
        &samples,
        &problems,
        &singular,
        &p.settings,
        branch,
        &|| {},
    );
    let omega_ref = grid.omega_ref();
    {
        // The reference reproduces the grid the library computes.
        let (cells, omega, joints) =
            candidates_scalar(&arm, &problems, &singular, &p.settings, branch);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert!(cells == grid.cells() && bits(&omega) == bits(grid.omega()));
        assert!(joints
            .iter()
            .zip((0..grid.rows()).flat_map(|i| grid.row_joints(i)))
            .all(|(a, b)| bits(a) == bits(&b)));
    }
    let v_end =
        dp::dynamic_programming(&grid, &samples, &p.settings.weights, &p.settings, omega_ref)
            .unwrap()
            .cost;
    assert_eq!(
        v_end.to_bits(),
        dp_scalar_rows(&grid, &p.settings.weights, &p.settings, omega_ref).to_bits()
    );
    for threads in [1, 2] {
        let pl = pool(threads);
        g.bench_function(format!("dp_scalar_reference_{threads}_threads"), |b| {
            b.iter(|| {
                pl.install(|| dp_scalar_rows(&grid, &p.settings.weights, &p.settings, omega_ref))
            })
        });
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
    g.bench_function("sqp_one_iteration", |b| {
        b.iter(|| qp::refine(&arm, &grid, &start, &one.weights, &one, omega_ref, &samples).unwrap())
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
