//! The GIF of Case 3 (`plot::animation`, 100 frames of 1280 × 640 px) at 1 and 2 threads,
//! and the scene it draws (FK, Jacobian, singular φ and the 200 × 180 φ–ω map).
//! `cargo bench --bench animation`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use redres::plot::animation;
use redres::{config, plan};
use std::path::Path;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let p =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml")).unwrap();
    let run = plan::run(&p, &|| {}).unwrap();
    let res = &run.resolution;
    let scene = animation::resolution_scene(&p.robot, res, None).unwrap();
    let mut g = c.benchmark_group("case3_gif");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("scene", |b| {
        b.iter(|| animation::resolution_scene(&p.robot, res, None).unwrap())
    });
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("gif_{threads}_threads"), |b| {
            b.iter(|| pool.install(|| animation::gif(&scene, "case3").unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
