//! The collision-aware candidate grid (issue 22: "the candidate grid with 5 obstacles plus
//! self-collision ≤ 2× the time without obstacles on Case 3's grid"): Case 3 at 1001
//! samples × 1440 φ candidates, the grid alone (`candidates`) and the grid with the
//! collision exclusion (`candidates+collision`: 5 obstacles, a sphere on the free plan's
//! elbow and one on its forearm (Case 4's), a table half-space, a box column and a
//! cylinder post beside the arm, plus the 6 self-collision pairs, min clearance 1 mm), at 1
//! and 2 threads. `cargo bench --bench collision_grid`.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use redres::collision::{LinkRadii, Obstacle, Scene, Shape};
use redres::config;
use redres::resolver::candidates::{self, Cell};
use redres::resolver::{BranchChoice, ClearanceSettings};
use std::path::Path;
use std::time::Duration;

/// The 5 obstacles of the benchmark.
pub fn obstacles() -> Vec<Obstacle> {
    let v = Vector3::new;
    [
        Shape::Sphere {
            center: v(24.82, 13.22, 29.12),
            radius: 1.0,
        },
        Shape::Sphere {
            center: v(24.11, 1.59, 18.07),
            radius: 1.0,
        },
        Shape::HalfSpace {
            point: v(0.0, 0.0, -25.0),
            normal: v(0.0, 0.0, 1.0),
        },
        Shape::Box {
            center: v(0.0, -35.0, 10.0),
            half_extents: v(5.0, 5.0, 20.0),
            rpy: [0.0, 0.0, 0.3],
        },
        Shape::Cylinder {
            a: v(-30.0, 20.0, -25.0),
            b: v(-30.0, 20.0, 40.0),
            radius: 4.0,
        },
    ]
    .iter()
    .map(|s| Obstacle::new(*s).unwrap())
    .collect()
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

fn bench(c: &mut Criterion) {
    let mut p =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml")).unwrap();
    p.samples = 1001;
    p.settings = p.settings.modified(|s| s.grid = 1440).unwrap();
    let samples = p.trajectory.sample(p.samples).unwrap();
    let BranchChoice::Fixed(branch) = p.settings.branch else {
        panic!("case3 has a fixed branch")
    };
    let arm = p.robot.model_arm();
    let (problems, singular) = candidates::prepare(&arm, &samples).unwrap();
    let check = ClearanceSettings::new(Scene::new(LinkRadii::DEFAULT, obstacles()), 1.0).unwrap();
    let grid = || {
        candidates::evaluate(
            &arm,
            &samples,
            &problems,
            &singular,
            &p.settings,
            branch,
            &|| {},
        )
    };
    {
        let mut g = grid();
        let before = g.cells().iter().filter(|c| **c == Cell::Admissible).count();
        g.exclude_collisions_of(&p.robot, &check, &samples).unwrap();
        // The resolver's path (each row checked as it is evaluated): the same cells.
        let fused = candidates::evaluate_excluding_collisions(
            &arm,
            &samples,
            &problems,
            &singular,
            &p.settings,
            branch,
            &p.robot,
            &check,
        )
        .unwrap();
        assert_eq!(fused.cells(), g.cells());
        let collision = g.cells().iter().filter(|c| **c == Cell::Collision).count();
        let mut by_pair = std::collections::BTreeMap::new();
        for i in 0..g.rows() {
            for k in 0..g.cols() {
                if let Some((pair, _)) = g.collision(i, k) {
                    *by_pair.entry(pair.to_string()).or_insert(0usize) += 1;
                }
            }
        }
        println!(
            "{} cells, {before} admissible without obstacles, {collision} excluded as \
             collisions, by the pair found: {by_pair:?}",
            g.len()
        );
    }
    let mut g = c.benchmark_group("collision_grid_case3_1001x1440");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    for threads in [1, 2] {
        let pl = pool(threads);
        g.bench_function(format!("candidates_{threads}_threads"), |b| {
            b.iter(|| pl.install(grid))
        });
        g.bench_function(
            format!("candidates+collision_5_obstacles_self_{threads}_threads"),
            |b| {
                b.iter(|| {
                    pl.install(|| {
                        candidates::evaluate_excluding_collisions(
                            &arm,
                            &samples,
                            &problems,
                            &singular,
                            &p.settings,
                            branch,
                            &p.robot,
                            &check,
                        )
                        .unwrap()
                    })
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
