//! Trajectory benchmarks: parsing a 2000-row CSV path, building and sampling paths of each
//! kind, and the joint derivatives of 1000 samples. `cargo bench --bench trajectory`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use redres::joint_trajectory::joint_derivatives;
use redres::path_csv;
use redres::trajectory::{PathKind, Timing, Trajectory, Waypoint};
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Duration;

fn helix_csv(n: usize) -> String {
    let mut s = String::from("t,x,y,z,roll,pitch,yaw\n");
    for i in 0..n {
        let u = i as f64 / (n - 1) as f64;
        let th = 8.0 * std::f64::consts::PI * u;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            20.0 * u,
            35.0 + 6.0 * th.cos(),
            6.0 * th.sin(),
            8.0 + 6.0 * u,
            0.3 * th.sin(),
            0.4,
            2.0 * th
        );
    }
    s
}

fn waypoints() -> Vec<Waypoint> {
    let w = |t, pose| Waypoint { t, pose };
    vec![
        w(0.0, [30.0, 20.0, 10.0, 0.0, 0.6, 0.4]),
        w(33.3, [30.0, 10.0, 10.0, 2.284, 0.716, -0.733]),
        w(66.6, [30.0, 0.0, 10.0, 0.2, 0.3, 0.5]),
        w(100.0, [30.0, 10.0, 10.0, 0.6, 0.4, 1.2]),
    ]
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("trajectory");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    let text = helix_csv(2000);
    g.bench_function("csv_parse_2000_rows", |b| {
        b.iter(|| path_csv::parse(black_box(&text)).unwrap())
    });
    let rows = path_csv::parse(&text).unwrap().rows;
    g.bench_function("dense_2000_rows_build_and_sample_2000", |b| {
        b.iter(|| {
            Trajectory::from_poses(black_box(&rows))
                .unwrap()
                .sample(2000)
                .unwrap()
        })
    });
    let w = waypoints();
    for kind in [
        PathKind::Linear,
        PathKind::CubicSpline,
        PathKind::RpyCubicSpline,
    ] {
        g.bench_function(format!("{}_sample_1000", kind.as_str()), |b| {
            b.iter(|| {
                Trajectory::new(kind, black_box(&w))
                    .unwrap()
                    .with_timing(Timing::RestToRest)
                    .sample(1000)
                    .unwrap()
            })
        });
    }
    let samples = Trajectory::new(PathKind::CubicSpline, &w)
        .unwrap()
        .with_timing(Timing::RestToRest)
        .sample(1000)
        .unwrap();
    let scales: Vec<_> = samples.iter().map(|s| s.time_scale).collect();
    let q: Vec<[f64; 7]> = samples
        .iter()
        .map(|s| {
            let x = s.xyz_rpy;
            [x[0] * 0.01, x[1] * 0.01, x[2] * 0.01, x[3], x[4], x[5], 0.1]
        })
        .collect();
    g.bench_function("joint_derivatives_1000", |b| {
        b.iter(|| joint_derivatives(black_box(&scales), black_box(&q)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
