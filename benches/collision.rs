//! The collision geometry (issue 22, phase 1): one clearance query of the paper arm with 5
//! obstacles (a sphere, a box, a capsule, a cylinder and a half-space) and the 6
//! self-collision pairs, over 256 seeded random configurations.
#![allow(missing_docs)]
//!
//! `cargo bench --bench collision`. `clearance` is the query on a skeleton already placed;
//! `clearance_of` includes placing it (FK of the robot's frames and TCP).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::collision::{LinkRadii, Obstacle, Scene, Shape, Skeleton};
use redres::robot::Robot;
use redres::{Joints, Pose};
use std::f64::consts::PI;

fn bench(c: &mut Criterion) {
    let robot =
        Robot::paper().with_tool(Pose::from_xyz_rpy([0.0, 0.0, 8.0, 0.0, 0.0, 0.0]).unwrap());
    let v = Vector3::new;
    let shapes = [
        Shape::Sphere {
            center: v(30.0, 20.0, 25.0),
            radius: 6.0,
        },
        Shape::Box {
            center: v(-35.0, 10.0, 0.0),
            half_extents: v(8.0, 12.0, 20.0),
            rpy: [0.0, 0.0, 0.4],
        },
        Shape::Capsule {
            a: v(10.0, -40.0, -10.0),
            b: v(40.0, -30.0, 20.0),
            radius: 4.0,
        },
        Shape::Cylinder {
            a: v(0.0, 45.0, -30.0),
            b: v(0.0, 45.0, 30.0),
            radius: 5.0,
        },
        Shape::HalfSpace {
            point: v(0.0, 0.0, -45.0),
            normal: v(0.0, 0.0, 1.0),
        },
    ];
    let obstacles = shapes.iter().map(|s| Obstacle::new(*s).unwrap()).collect();
    let scene = Scene::new(LinkRadii::DEFAULT, obstacles);
    let mut rng = ChaCha8Rng::seed_from_u64(22);
    let qs: Vec<Joints> = (0..256)
        .map(|_| Joints::try_new(std::array::from_fn(|_| rng.gen_range(-PI..PI))).unwrap())
        .collect();
    let skeletons: Vec<Skeleton> = qs
        .iter()
        .map(|q| Skeleton::of(&robot, q).unwrap())
        .collect();
    let mut g = c.benchmark_group("collision");
    let mut i = 0;
    g.bench_function("clearance 5 obstacles + self", |b| {
        b.iter(|| {
            i = (i + 1) % skeletons.len();
            black_box(scene.clearance(black_box(&skeletons[i])).unwrap())
        })
    });
    g.bench_function("clearance_of 5 obstacles + self (with FK)", |b| {
        b.iter(|| {
            i = (i + 1) % qs.len();
            black_box(scene.clearance_of(&robot, black_box(&qs[i])).unwrap())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
