//! The random rows the row checks' unit tests share ([`super::elbow`] and [`super::sweep`]):
//! a random pose of a robot, five random obstacles near its arm, random radii, self pairs,
//! threshold and branch, drawn from the test's RNG in one fixed order.

use super::{LinkRadii, Obstacle, Scene, Shape, Skeleton};
use crate::ik::IkProblem;
use crate::joints::Joints;
use crate::robot::Robot;
use crate::{Branch, Pose};
use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// The robots of the tests: the paper arm, and one with a tool and a base frame.
pub(super) fn robots() -> [Robot; 2] {
    let tool = Pose::from_xyz_rpy([3.0, -2.0, 8.0, 0.1, 0.2, 0.3]).unwrap();
    let base = Pose::from_xyz_rpy([5.0, -4.0, 2.0, 0.3, -0.2, 1.0]).unwrap();
    [
        Robot::paper(),
        Robot::paper().with_tool(tool).with_base(base),
    ]
}

/// One random row: the pose's IK problem, the scene, the threshold and the branch.
pub(super) struct RandomRow {
    pub(super) prob: IkProblem,
    pub(super) scene: Scene,
    pub(super) threshold: f64,
    pub(super) branch: Branch,
}

/// A random row of `robot` from `rng`: random joints (their pose: `None`, and nothing more
/// drawn, where it has no IK problem), then a sphere, a box, a capsule, a cylinder and a
/// half-space within 25 mm of a random point of the arm's skeleton there, the default or
/// thin (0.5 mm) radii, with or without the self pairs, a threshold of 0, 1 or 3 mm, and a
/// branch.
pub(super) fn random_row(rng: &mut ChaCha8Rng, robot: &Robot) -> Option<RandomRow> {
    let v = Vector3::new;
    let arm = robot.model_arm();
    let q0: [f64; 7] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
    let pose = crate::fk::fk(&arm, &Joints::new_unchecked(q0));
    let prob = IkProblem::new(&arm, &pose).ok()?;
    let user = robot.to_user(&Joints::new_unchecked(q0));
    let p = *Skeleton::of(robot, &user).unwrap().points();
    let near = |rng: &mut ChaCha8Rng| {
        p[rng.gen_range(1..6)]
            + v(
                rng.gen_range(-25.0..25.0),
                rng.gen_range(-25.0..25.0),
                rng.gen_range(-25.0..25.0),
            )
    };
    let shapes = [
        Shape::Sphere {
            center: near(rng),
            radius: rng.gen_range(0.5..4.0),
        },
        Shape::Box {
            center: near(rng),
            half_extents: v(3.0, 5.0, 2.0),
            rpy: [0.3, -0.4, 1.1],
        },
        Shape::Capsule {
            a: near(rng),
            b: near(rng),
            radius: 1.5,
        },
        Shape::Cylinder {
            a: near(rng),
            b: near(rng),
            radius: 2.0,
        },
        Shape::HalfSpace {
            point: near(rng) - v(0.0, 0.0, 40.0),
            normal: v(0.2, -0.1, 1.0),
        },
    ];
    let obstacles = shapes.iter().map(|s| Obstacle::new(*s).unwrap()).collect();
    // Thin links (self-collision is rare) or the default, with or without the self pairs.
    let radii = [LinkRadii::DEFAULT, LinkRadii::try_new([0.5; 5]).unwrap()];
    let scene = Scene::new(radii[rng.gen_range(0..2)], obstacles);
    let scene = if rng.gen_bool(0.5) {
        scene.without_self_collision()
    } else {
        scene
    };
    let threshold = [0.0, 1.0, 3.0][rng.gen_range(0..3)];
    let branch = Branch::ALL[rng.gen_range(0..8)];
    Some(RandomRow {
        prob,
        scene,
        threshold,
        branch,
    })
}
