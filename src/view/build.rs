//! Building a [`Scene`]: per sample the points, ω, σ_min and the nearest singular φ, and the
//! φ–ω map; on a robot also the world points, the TCP frame and each link's clearance.

use super::{
    PhiOmegaMap, Scene, SceneCollision, SceneFrames, SceneSample, HEATMAP_PHIS, HEATMAP_TIMES,
};
use crate::arm::Arm;
use crate::collision::{self, CollisionError, Pair, Skeleton};
use crate::error::{Error, KinematicsError, Result};
use crate::fk;
use crate::ik::{Branch, IkProblem};
use crate::jacobian;
use crate::joints::Joints;
use crate::pose::Pose;
use crate::resolver::{ClearanceSettings, ResolveError};
use crate::robot::Robot;
use crate::singularity;
use crate::trajectory::TrajectoryError;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

fn v3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Round to 6 decimals (the viewer's JSON stays short; 1e-6 mm is far below a pixel).
fn r6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// The columns of a rotation, rounded.
fn axes(r: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|c| [r[(0, c)], r[(1, c)], r[(2, c)]].map(r6))
}

/// One sample's kinematics, as the scene keeps it.
struct Kin {
    points: [[f64; 3]; 5],
    tool: [[f64; 3]; 3],
    omega: f64,
    sigma_min: f64,
    /// The model's wrist pose in frame 0 (the IK map and the singular prediction).
    pose: Pose,
    world: Option<[[f64; 3]; 6]>,
    tcp_axes: Option<[[f64; 3]; 3]>,
    link_clearance: Option<[Option<f64>; 5]>,
    obstacles: Option<Vec<collision::Shape>>,
}

/// The model arm's kinematics at the model's joints.
fn model_kin(arm: &Arm, q: &Joints) -> Kin {
    let p = fk::points(arm, q);
    let pose = fk::fk(arm, q);
    let j = jacobian::jacobian(arm, q);
    Kin {
        points: [
            [0.0; 3],
            v3(&p.shoulder).map(r6),
            v3(&p.a).map(r6),
            v3(&p.elbow).map(r6),
            v3(&p.wrist).map(r6),
        ],
        tool: axes(pose.rotation()),
        omega: jacobian::manipulability_of(&j),
        sigma_min: jacobian::sigma_min_of(&j),
        pose,
        world: None,
        tcp_axes: None,
        link_clearance: None,
        obstacles: None,
    }
}

/// Each link's least clearance over the checked pairs it is in.
fn link_clearance(
    scene: &collision::Scene,
    s: &Skeleton,
) -> std::result::Result<[Option<f64>; 5], CollisionError> {
    let mut out = [None::<f64>; 5];
    for pair in scene.pairs() {
        let d = scene.distance(s, pair)?.distance;
        let links = match pair {
            Pair::Obstacle { link, .. } => [link, link],
            Pair::SelfCollision { a, b } => [a, b],
        };
        for l in links {
            let slot = &mut out[l.index()];
            *slot = Some(slot.map_or(d, |x: f64| x.min(d)));
        }
    }
    Ok(out.map(|d| d.map(r6)))
}

/// The robot's kinematics at the user's joints `q`, at time `t` (s; moving obstacles are
/// placed there).
fn robot_kin(robot: &Robot, q: &Joints, t: f64, check: Option<&ClearanceSettings>) -> Result<Kin> {
    let collision = |e: CollisionError| Error::from(ResolveError::from(e));
    let skeleton = Skeleton::of(robot, q).map_err(collision)?;
    let mut k = match robot.chain() {
        None => model_kin(robot.arm(), &robot.to_model(q)),
        Some(_) => {
            let world = *skeleton.points();
            let f = robot.fk(q);
            let base = robot.base();
            let (rb, pb) = (base.rotation(), base.position());
            let local = |p: &Vector3<f64>| v3(&(rb.transpose() * (p - pb))).map(r6);
            let d = robot.dexterity(q);
            Kin {
                points: [0, 1, 2, 3, 4].map(|k| local(&world[k])),
                tool: axes(&(rb.transpose() * f.wrist.rotation())),
                omega: d.manipulability,
                sigma_min: d.sigma_min,
                pose: robot.wrist_pose(&f.tcp),
                world: Some(world.map(|p| v3(&p).map(r6))),
                tcp_axes: Some(axes(f.tcp.rotation())),
                link_clearance: None,
                obstacles: None,
            }
        }
    };
    if k.world.is_none() && !robot.frames_are_identity() {
        k.world = Some(skeleton.points().map(|p| v3(&p).map(r6)));
        k.tcp_axes = Some(axes(robot.fk(q).tcp.rotation()));
    }
    if let Some(c) = check {
        let scene = c.scene_at(t).map_err(collision)?;
        k.link_clearance = Some(link_clearance(&scene, &skeleton).map_err(collision)?);
        if !c.scene().is_static() {
            k.obstacles = Some(scene.obstacles().iter().map(|o| *o.shape()).collect());
        }
    }
    Ok(k)
}

impl Scene {
    /// The scene of the samples (t s, φ rad, θ1..θ7 rad) of one branch on `arm`. Fails on
    /// fewer than 2 samples, non-finite numbers, times that do not increase, or a sample
    /// with W on the joint-1 axis.
    pub fn new(arm: &Arm, branch: Branch, samples: &[(f64, f64, [f64; 7])]) -> Result<Scene> {
        build(arm, branch, samples, &|_, q| Ok(model_kin(arm, q)))
    }

    /// The scene of the samples (t s, φ rad, the user's joints θ1..θ7 rad) of one branch
    /// on `robot`, with the geometry of a collision check (module docs). On a robot with
    /// the model's frames, conventions and no true chain, and no check, it is
    /// [`Scene::new`] on the model arm. Fails as [`Scene::new`] does, and on a clearance
    /// that cannot be measured.
    pub fn of_robot(
        robot: &Robot,
        branch: Branch,
        samples: &[(f64, f64, [f64; 7])],
        check: Option<&ClearanceSettings>,
    ) -> Result<Scene> {
        let arm = robot.arm();
        let mut scene = build(arm, branch, samples, &|i, q| {
            robot_kin(robot, q, samples[i].0, check)
        })?;
        if scene.samples.iter().any(|s| s.world.is_some()) {
            let b = robot.base();
            let r = axes(b.rotation());
            scene.frames = Some(SceneFrames {
                base: [v3(b.position()).map(r6), r[0], r[1], r[2]],
                true_chain: robot.is_calibrated(),
            });
        }
        if let Some(c) = check {
            let s = c.scene();
            let (mut lo, mut hi) = (0.0f64.min(c.min_clearance()), f64::NEG_INFINITY);
            for d in scene.samples.iter().filter_map(|s| s.link_clearance) {
                for x in d.into_iter().flatten() {
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
            }
            scene.collision = Some(SceneCollision {
                link_radii: s.radii().to_array(),
                min_clearance: c.min_clearance(),
                obstacles: s.obstacles().iter().map(|o| *o.shape()).collect(),
                scale: [lo, hi.max(c.min_clearance()).max(lo + 1.0)],
            });
        }
        Ok(scene)
    }
}

/// The scene of `samples` on the model `arm`, each sample's kinematics from `kin` (its
/// index and joints).
fn build(
    arm: &Arm,
    branch: Branch,
    samples: &[(f64, f64, [f64; 7])],
    kin: &dyn Fn(usize, &Joints) -> Result<Kin>,
) -> Result<Scene> {
    if samples.len() < 2 {
        return Err(TrajectoryError::TooFewSamples { got: samples.len() }.into());
    }
    let mut out = Vec::with_capacity(samples.len());
    let mut poses = Vec::with_capacity(samples.len());
    for (i, &(t, phi, q)) in samples.iter().enumerate() {
        for (what, v) in [("Scene sample t", t), ("Scene sample phi", phi)] {
            if !v.is_finite() {
                return Err(KinematicsError::NonFinite {
                    what,
                    index: i,
                    value: v,
                }
                .into());
            }
        }
        if i > 0 && !(t > samples[i - 1].0) {
            return Err(TrajectoryError::NotIncreasing {
                what: "Scene sample t",
                index: i,
                value: t,
                previous: samples[i - 1].0,
            }
            .into());
        }
        let at = |e: Error| Error::AtSample {
            index: i,
            t,
            source: Box::new(e),
        };
        let joints = Joints::try_new(q).map_err(|e| at(e.into()))?;
        let k = kin(i, &joints).map_err(at)?;
        let set = singularity::predict(arm, &k.pose).map_err(|e| at(e.into()))?;
        let near = set.nearest(phi, branch);
        out.push(SceneSample {
            t,
            phi,
            joints: q,
            points: k.points,
            tool: k.tool,
            omega: k.omega,
            sigma_min: k.sigma_min,
            singular_phi: near.map(|(s, _)| s.phi),
            singular_distance: near.map(|(_, d)| d),
            world: k.world,
            tcp_axes: k.tcp_axes,
            link_clearance: k.link_clearance,
            obstacles: k.obstacles,
        });
        poses.push((k.pose, set));
    }
    let n = samples.len();
    let cols = n.min(HEATMAP_TIMES);
    let columns: Vec<usize> = (0..cols)
        .map(|c| ((c * (n - 1)) as f64 / (cols - 1) as f64).round() as usize)
        .collect();
    let phis: Vec<f64> = (0..HEATMAP_PHIS)
        .map(|k| -PI + (k + 1) as f64 * 2.0 * PI / HEATMAP_PHIS as f64)
        .collect();
    let mut omega = Vec::with_capacity(cols * HEATMAP_PHIS);
    let mut singular = Vec::new();
    let mut omega_max = 0.0f64;
    for &i in &columns {
        let (pose, _) = &poses[i];
        let prob = IkProblem::new(arm, pose).map_err(|e| Error::AtSample {
            index: i,
            t: samples[i].0,
            source: Box::new(e.into()),
        })?;
        for &phi in &phis {
            let w = prob
                .solve_with_manipulability(phi, branch)
                .ok()
                .map(|(_, w)| w)
                .filter(|w| w.is_finite());
            if let Some(w) = w {
                omega_max = omega_max.max(w);
            }
            omega.push(w.map(|w| (w * 1e3).round() / 1e3));
        }
    }
    for (i, (_, set)) in poses.iter().enumerate() {
        for s in set.for_branch(branch) {
            singular.push([samples[i].0, r6(s.phi)]);
        }
    }
    Ok(Scene {
        geometry: arm.geometry().as_array(),
        branch: branch.to_ints(),
        samples: out,
        map: PhiOmegaMap {
            times: columns.iter().map(|&i| samples[i].0).collect(),
            columns,
            phis,
            omega,
            omega_max,
            singular,
        },
        frames: None,
        collision: None,
    })
}
