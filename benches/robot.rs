//! Robot-model benchmarks: the cost of base, tool, joint conventions and representatives
//! over the bare arm (FK, IK all 8 branches), a URDF import with its self-check, and Case 3
//! resolved on the ideal arm and on a calibrated one (issue 21: the candidate grid runs on
//! the nominal arm, then the path is polished by the exact IK on the true chain).
#![allow(missing_docs)]
//!
//! `cargo bench --bench robot`. Inputs are seeded random joints.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::robot::Robot;
use redres::{fk, ik, urdf, urdf_import, Arm, JointLimit, Joints, Pose, Sign};
use std::f64::consts::PI;
use std::time::Duration;

/// Case 3 (configs/case3.toml: 1000 samples × 1440 φ) resolved on the paper arm and on the
/// same arm with every joint origin moved by up to 0.2 mm and 0.001 rad (seeded), one
/// thread: the grid, DP and SQP (on the nominal arm) are the same work, the calibrated
/// robot adds the polish (one exact IK per sample) and the chain's ω and verification.
fn case3_calibrated(c: &mut Criterion) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml");
    let plan = redres::config::load(&path).unwrap();
    let samples = plan.trajectory.sample(plan.samples).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2021);
    let corr: [[f64; 6]; 7] = std::array::from_fn(|_| {
        [
            rng.gen_range(-0.115..0.115),
            rng.gen_range(-0.115..0.115),
            rng.gen_range(-0.115..0.115),
            rng.gen_range(-0.00058..0.00058),
            rng.gen_range(-0.00058..0.00058),
            rng.gen_range(-0.00058..0.00058),
        ]
    });
    let cal = plan.robot.with_corrections(&corr).unwrap();
    assert!(cal.is_calibrated());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut g = c.benchmark_group("case3 resolve, 1 thread");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(6))
        .warm_up_time(Duration::from_secs(1));
    for (name, robot) in [("ideal arm", &plan.robot), ("calibrated arm", &cal)] {
        g.bench_function(name, |b| {
            b.iter(|| {
                pool.install(|| {
                    redres::resolver::resolve(robot, &samples, &plan.settings, &|| {}).unwrap()
                })
            })
        });
    }
    g.finish();
}

fn bench(c: &mut Criterion) {
    let arm = Arm::paper();
    let robot = Robot::paper()
        .with_base(Pose::from_xyz_rpy([100.0, -20.0, 50.0, 0.1, -0.2, 0.3]).unwrap())
        .with_tool(Pose::from_xyz_rpy([5.0, 0.0, 12.0, 0.0, PI / 2.0, 0.4]).unwrap())
        .with_joint_offsets([0.1, -0.5, 0.7, 0.2, -0.4, 0.9, 0.25])
        .unwrap()
        .with_joint_directions([
            Sign::Pos,
            Sign::Pos,
            Sign::Neg,
            Sign::Pos,
            Sign::Pos,
            Sign::Neg,
            Sign::Pos,
        ])
        .with_limits(std::array::from_fn(|j| {
            (j % 2 == 0).then(|| JointLimit::new_any(j + 1, -2.0 * PI, 2.0 * PI).unwrap())
        }));
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut cases = Vec::new();
    while cases.len() < 1024 {
        let q = Joints::try_new(std::array::from_fn(|_| rng.gen_range(-PI..PI))).unwrap();
        let (Ok(ra), Ok(rr)) = (ik::recover(&arm, &q), robot.recover(&q)) else {
            continue;
        };
        cases.push((q, ra, rr));
    }
    let mut i = 0usize;
    let mut next = || {
        i = (i + 1) & 1023;
        i
    };
    c.bench_function("arm_fk", |b| {
        b.iter(|| fk::fk(&arm, black_box(&cases[next()].0)))
    });
    c.bench_function("robot_fk", |b| {
        b.iter(|| robot.fk(black_box(&cases[next()].0)))
    });
    c.bench_function("arm_ik_all_8", |b| {
        b.iter(|| {
            let (_, r, _) = &cases[next()];
            ik::solve_all(&arm, black_box(&r.pose), r.phi)
        })
    });
    c.bench_function("robot_ik_all_8", |b| {
        b.iter(|| {
            let (_, _, r) = &cases[next()];
            robot.ik_all(black_box(&r.tcp), r.phi, None)
        })
    });
    let text = urdf::robot_to_urdf(&robot);
    c.bench_function("import_urdf_with_self_check", |b| {
        b.iter(|| urdf_import::import_urdf(black_box(&text), None, None))
    });
}

criterion_group!(benches, bench, case3_calibrated);
criterion_main!(benches);
