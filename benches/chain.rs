//! The true chain (issue 21): exact IK on a calibrated arm (the nominal closed form, then
//! Newton on the true chain, one branch), against the closed form on the ideal arm, and the
//! chain's FK and Jacobian.
#![allow(missing_docs)]
//!
//! `cargo bench --bench chain`. A 0.1–0.3 m arm, every joint origin moved by up to 2 mm and
//! 0.01 rad; the poses are FK of seeded random joints on the true chain.
//!
//! With `REDRES_BENCH_CPU_TIME=1` the benches measure the thread's CPU time
//! (`CLOCK_THREAD_CPUTIME_ID`) instead of the wall clock: on a machine shared with other
//! jobs the wall clock counts the time the process waits for a core.

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{black_box, Criterion, Throughput};
use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::chain;
use redres::robot::Robot;
use redres::{Geometry, Joints, Pose};
use std::f64::consts::PI;

fn bench<M: Measurement>(c: &mut Criterion<M>) {
    let ideal = Robot::new(Geometry::new(150.0, 280.0, 240.0, 120.0).unwrap())
        .with_base(Pose::from_xyz_rpy([10.0, -20.0, 30.0, 0.1, -0.05, 0.3]).unwrap())
        .with_tool(Pose::from_xyz_rpy([0.0, 5.0, 60.0, 0.0, 0.2, 0.0]).unwrap());
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let corr: [[f64; 6]; 7] = std::array::from_fn(|_| {
        [
            rng.gen_range(-1.1..1.1),
            rng.gen_range(-1.1..1.1),
            rng.gen_range(-1.1..1.1),
            rng.gen_range(-0.0055..0.0055),
            rng.gen_range(-0.0055..0.0055),
            rng.gen_range(-0.0055..0.0055),
        ]
    });
    let cal = ideal.with_corrections(&corr).unwrap();
    let mut cases = Vec::new();
    while cases.len() < 256 {
        let q = Joints::try_new(std::array::from_fn(|_| rng.gen_range(-PI..PI))).unwrap();
        let (Ok(rc), Ok(ri)) = (cal.recover(&q), ideal.recover(&q)) else {
            continue;
        };
        // Only pairs the exact IK solves (away from the singular sets).
        if cal.ik(&rc.tcp, rc.phi, rc.branch, None).is_err() {
            continue;
        }
        cases.push((q, rc, ri));
    }
    let chain = cal.chain().unwrap().clone();
    // The cases Newton solves from the nominal seed (the polished closed form, no
    // fallback): the others take the fallbacks of the exact IK, tens of µs each.
    let direct: Vec<_> = cases
        .iter()
        .filter(|(_, rc, _)| {
            cal.nominal()
                .ik(&rc.tcp, rc.phi, rc.branch, None)
                .is_ok_and(|s| chain::solve(&chain, &rc.tcp, rc.phi, &s.joints.to_array()).is_ok())
        })
        .cloned()
        .collect();
    println!(
        "chain: {} of {} cases solved by Newton from the nominal seed",
        direct.len(),
        cases.len()
    );
    // How many Newton iterations (and damped trial steps) those take from the seed.
    let mut hist = [0usize; 8];
    let mut damped = 0;
    let mut slow = 0;
    for (_, rc, _) in &direct {
        let s = cal.nominal().ik(&rc.tcp, rc.phi, rc.branch, None).unwrap();
        let ex = chain::solve(&chain, &rc.tcp, rc.phi, &s.joints.to_array()).unwrap();
        hist[ex.iterations.min(7)] += 1;
        damped += ex.damped_steps;
        slow += usize::from(ex.damped_steps > 0);
    }
    println!(
        "chain: Newton iterations from the seed (0..6, 7+): {hist:?}; {damped} damped (LM) trial \
         steps, in {slow} cases"
    );
    // The nominal seeds of the direct cases, for the Newton iteration alone.
    let seeds: Vec<(Pose, f64, [f64; 7])> = direct
        .iter()
        .map(|(_, rc, _)| {
            let s = cal.nominal().ik(&rc.tcp, rc.phi, rc.branch, None).unwrap();
            (rc.tcp, rc.phi, s.joints.to_array())
        })
        .collect();
    // 7 × 7 systems of the Newton step's shape: the TCP Jacobian and a φ row.
    let systems: Vec<(SMatrix<f64, 7, 7>, SVector<f64, 7>)> = cases
        .iter()
        .map(|(q, _, _)| {
            let j = chain.jacobian(&q.to_array());
            let mut m = SMatrix::<f64, 7, 7>::zeros();
            for c in 0..7 {
                for r in 0..6 {
                    m[(r, c)] = j[(r, c)] * if r < 3 { 1.0 } else { 1e-3 };
                }
            }
            m[(6, 0)] = 0.8;
            m[(6, 1)] = -0.4;
            (
                m,
                SVector::<f64, 7>::from_fn(|i, _| (i as f64 * 0.37).sin()),
            )
        })
        .collect();
    let mut g = c.benchmark_group("chain");
    let mut i = 0;
    g.bench_function("ik one branch, ideal arm (closed form)", |b| {
        b.iter(|| {
            i = (i + 1) % cases.len();
            let r = &cases[i].2;
            black_box(ideal.ik(black_box(&r.tcp), r.phi, r.branch, None).unwrap())
        })
    });
    g.bench_function(
        "ik one branch, calibrated arm (closed form + Newton)",
        |b| {
            b.iter(|| {
                i = (i + 1) % cases.len();
                let r = &cases[i].1;
                black_box(cal.ik(black_box(&r.tcp), r.phi, r.branch, None).unwrap())
            })
        },
    );
    g.bench_function(
        "ik one branch, calibrated arm, Newton from the seed converges",
        |b| {
            b.iter(|| {
                i = (i + 1) % direct.len();
                let r = &direct[i].1;
                black_box(cal.ik(black_box(&r.tcp), r.phi, r.branch, None).unwrap())
            })
        },
    );
    g.bench_function("newton from the seed (chain::solve)", |b| {
        b.iter(|| {
            i = (i + 1) % seeds.len();
            let (p, phi, s) = &seeds[i];
            black_box(chain::solve(&chain, black_box(p), *phi, s).unwrap())
        })
    });
    g.bench_function("newton step parts: fk", |b| {
        b.iter(|| {
            i = (i + 1) % seeds.len();
            let (p, phi, s) = &seeds[i];
            black_box(chain::bench_step(&chain, black_box(p), *phi, s, 0))
        })
    });
    g.bench_function("newton step parts: residual", |b| {
        b.iter(|| {
            i = (i + 1) % seeds.len();
            let (p, phi, s) = &seeds[i];
            black_box(chain::bench_step(&chain, black_box(p), *phi, s, 1))
        })
    });
    g.bench_function("newton step parts: residual + factor + solve", |b| {
        b.iter(|| {
            i = (i + 1) % seeds.len();
            let (p, phi, s) = &seeds[i];
            black_box(chain::bench_step(&chain, black_box(p), *phi, s, 2))
        })
    });
    g.bench_function("7x7 solve, nalgebra lu", |b| {
        b.iter(|| {
            i = (i + 1) % systems.len();
            let (m, r) = &systems[i];
            black_box(black_box(m).lu().solve(r))
        })
    });
    g.bench_function("7x7 solve, chain::solve7", |b| {
        b.iter(|| {
            i = (i + 1) % systems.len();
            let (m, r) = &systems[i];
            black_box(chain::solve7(black_box(m), r))
        })
    });
    g.bench_function("fk true chain", |b| {
        b.iter(|| {
            i = (i + 1) % cases.len();
            black_box(chain.fk(black_box(&cases[i].0.to_array())))
        })
    });
    g.bench_function("jacobian true chain", |b| {
        b.iter(|| {
            i = (i + 1) % cases.len();
            black_box(chain.jacobian(black_box(&cases[i].0.to_array())))
        })
    });
    g.finish();
}

/// The calling thread's CPU time, ns.
fn thread_cpu_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid clock id and a valid pointer to a timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

/// Criterion's measurement by the thread's CPU time (module docs).
struct CpuTime;

struct Nanoseconds;

impl ValueFormatter for Nanoseconds {
    fn scale_values(&self, _typical: f64, _values: &mut [f64]) -> &'static str {
        "ns (cpu)"
    }
    fn scale_throughputs(&self, _t: f64, _th: &Throughput, _values: &mut [f64]) -> &'static str {
        "ns (cpu)"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &Nanoseconds
    }
}

fn main() {
    if std::env::var_os("REDRES_BENCH_CPU_TIME").is_some() {
        let mut c = Criterion::default()
            .with_measurement(CpuTime)
            .configure_from_args();
        bench(&mut c);
        c.final_summary();
    } else {
        let mut c = Criterion::default().configure_from_args();
        bench(&mut c);
        c.final_summary();
    }
}
