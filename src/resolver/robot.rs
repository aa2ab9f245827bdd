//! Redundancy resolution of a [`Robot`]: the samples are TCP poses in the world, the
//! result is the robot's (user) joints along a continuous path.
//!
//! The resolver runs on the model ([`Robot::model_arm`]: the user's limits mapped to model
//! angles, checked modulo 2π per sample) with the wrist poses base⁻¹·T·tool⁻¹. Its wrapped
//! model joints are mapped to the user's and made continuous ([`Robot::continuous_path`]):
//! each sample is the 2π-representative nearest the previous one, the first the one within
//! the limits nearest 0, and the limits are checked on those representatives — so no joint
//! moves more than π between samples, and a path that winds out of a limit is an error
//! naming the sample and the joint (position and online methods). The velocity method does
//! not enforce limits: its path is made continuous the same way and the samples outside a
//! limit are counted.
//!
//! On a calibrated robot ([`Robot::chain`]) the path is resolved on the nominal arm and
//! polished onto the true chain (`polish`: exact IK at every sample's φ and branch, FK on
//! the chain verified for every sample).
//!
//! With an identity base and tool, the samples go to the resolver unchanged and the
//! tracking errors are the resolver's (at W = the TCP); otherwise they are recomputed at
//! the TCP in the world.

use super::clearance::{ClearanceSettings, GridClearance};
use super::{resolve_model_with, MethodReport, Resolution, ResolvedSample, ResolverSettings};
use crate::error::kinematics::KinematicsError;
use crate::joints::{continue_from, Joints};
use crate::resolver::error::Result;
use crate::robot::Robot;
use crate::trajectory::Sample;
use std::borrow::Cow;

/// The sample of the wrist (frame 7 in frame 0) for a sample of the TCP in the world:
/// pose base⁻¹·T·tool⁻¹, and its twist ω_W = ω, v_W = v_tcp − ω × (p_tcp − p_W), both
/// rotated into frame 0 ([`Robot::wrist_twist`]). `xyz_rpy` is the wrist pose's (not
/// unwrapped along a path).
#[must_use]
pub fn wrist_sample(robot: &Robot, s: &Sample) -> Sample {
    let (pose, angular_velocity, linear_velocity) =
        robot.wrist_twist(&s.pose, s.angular_velocity, s.linear_velocity);
    Sample {
        t: s.t,
        xyz_rpy: pose.to_xyz_rpy(),
        linear_velocity,
        angular_velocity,
        time_scale: s.time_scale,
        pose,
    }
}

/// Resolve φ along `samples` (TCP poses in the world) for `robot`: the resolver on the
/// model with the wrist poses ([`resolve_model`](super::resolve_model)), then the user's joints, continuous (see
/// the module docs). The result's joints, errors and verification are the robot's.
///
/// ```
/// use redres::resolver::{self, ResolverSettings};
/// use redres::robot::Robot;
/// use redres::trajectory::{PathKind, Trajectory, Waypoint};
/// use redres::Pose;
/// let robot = Robot::paper().with_tool(Pose::from_xyz_rpy([0.0, 0.0, 4.0, 0.0, 0.0, 0.0]).unwrap());
/// let w = |t, x| Waypoint { t, pose: [x, 10.0, 14.0, 0.0, 0.0, 0.0] };
/// let samples = Trajectory::new(PathKind::Linear, &[w(0.0, 30.0), w(10.0, 32.0)])
///     .unwrap()
///     .sample(21)
///     .unwrap();
/// let settings = ResolverSettings::builder().grid(360).build().unwrap();
/// let res = resolver::resolve(&robot, &samples, &settings, &|| {}).unwrap();
/// assert!(res.verification.max_pos_err < 1e-9); // at the TCP
/// ```
pub fn resolve(
    robot: &Robot,
    samples: &[Sample],
    settings: &ResolverSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<Resolution> {
    resolve_with(robot, samples, settings, None, progress)
}

/// [`resolve`] with a collision check (when `collision` is given): the position method's
/// candidates closer than the minimum clearance are excluded from its grid (the first
/// sample with none left is an error naming the blocking pair), and every resolved
/// sample's clearance is recomputed from the robot's joints and checked
/// ([`Resolution::clearance`]; a sample below the minimum is
/// [`ResolveError::Clearance`](super::ResolveError::Clearance)). The velocity and online
/// methods do not avoid obstacles: their result is checked the same way.
///
/// ```
/// use nalgebra::Vector3;
/// use redres::collision::{LinkRadii, Obstacle, Scene, Shape};
/// use redres::resolver::{self, ClearanceSettings, ResolverSettings};
/// use redres::robot::Robot;
/// use redres::trajectory::{PathKind, Trajectory, Waypoint};
/// let w = |t, x| Waypoint { t, pose: [x, 10.0, 10.0, 0.6, 0.4, 1.2] };
/// let samples = Trajectory::new(PathKind::Linear, &[w(0.0, 30.0), w(10.0, 32.0)])
///     .unwrap()
///     .sample(11)
///     .unwrap();
/// let table = Obstacle::new(Shape::HalfSpace {
///     point: Vector3::new(0.0, 0.0, -40.0),
///     normal: Vector3::z(),
/// })
/// .unwrap();
/// let check = ClearanceSettings::new(Scene::new(LinkRadii::DEFAULT, vec![table]), 1.0).unwrap();
/// let settings = ResolverSettings::builder().grid(360).build().unwrap();
/// let res = resolver::resolve_with(&Robot::paper(), &samples, &settings, Some(&check), &|| {})
///     .unwrap();
/// assert!(res.clearance.unwrap().iter().all(|c| c.distance >= 1.0));
/// ```
pub fn resolve_with(
    robot: &Robot,
    samples: &[Sample],
    settings: &ResolverSettings,
    collision: Option<&ClearanceSettings>,
    progress: &(dyn Fn() + Sync),
) -> Result<Resolution> {
    let frames_identity = robot.frames_are_identity();
    let wrist: Cow<[Sample]> = if frames_identity {
        Cow::Borrowed(samples)
    } else {
        Cow::Owned(samples.iter().map(|s| wrist_sample(robot, s)).collect())
    };
    // Bound to the samples (moving obstacles are placed at their times; the wrist's have
    // the same times).
    let grid_check = collision.map(|settings| GridClearance {
        robot,
        settings,
        samples,
    });
    // On a calibrated robot the grid also excludes φ near the true chain's singular φ.
    let true_singular = robot
        .is_calibrated()
        .then_some(super::true_singular::TrueSingular { robot, samples });
    let mut res = resolve_model_with(
        &robot.model_arm(),
        &wrist,
        settings,
        grid_check,
        true_singular,
        progress,
    )?;
    let mut user: Vec<Joints> = res
        .samples
        .iter()
        .map(|s| Joints::try_new(s.joints).map(|q| robot.to_user(&q)))
        .collect::<Result<_, KinematicsError>>()?;
    let nominal_omega_sum: f64 = res.samples.iter().map(|s| s.manipulability).sum();
    if robot.is_calibrated() {
        user = super::polish::polish(robot, samples, &mut res, &user)?;
    }
    let path = match &mut res.report {
        MethodReport::Velocity(v) => {
            let path = continuous_unchecked(robot, &user);
            v.limit_violations = path
                .iter()
                .filter(|q| robot.limit_violation(q).is_some())
                .count();
            path
        }
        // The position and online methods enforce the limits per sample (candidate grid).
        _ => robot.continuous_path(&user, None)?,
    };
    for (s, q) in res.samples.iter_mut().zip(&path) {
        s.joints = q.to_array();
    }
    if !frames_identity || robot.is_calibrated() {
        tcp_errors(robot, samples, &mut res);
    }
    if robot.is_calibrated() {
        super::polish::verify(&mut res, nominal_omega_sum)?;
    }
    if let Some(c) = collision {
        super::clearance::verify(robot, c, &mut res)?;
    }
    Ok(res)
}

/// `res` with the model's joints (θ_model = direction·q + offset) in place of the robot's,
/// for drawings of the model (e.g. the arm animation, which draws frame 0 and W).
#[must_use]
pub fn model_resolution(robot: &Robot, res: &Resolution) -> Resolution {
    let mut out = res.clone();
    for s in &mut out.samples {
        s.joints = robot.to_model(&Joints::new_unchecked(s.joints)).to_array();
    }
    out
}

/// The path made continuous without a limit check: the first sample's representative
/// within the limits nearest 0 (or nearest 0), each later one nearest its predecessor.
fn continuous_unchecked(robot: &Robot, user: &[Joints]) -> Vec<Joints> {
    let mut out: Vec<Joints> = Vec::with_capacity(user.len());
    for q in user {
        let next = match out.last() {
            None => robot.representatives(q, None).0,
            Some(prev) => Joints::new_unchecked(std::array::from_fn(|j| {
                continue_from(q.as_vector()[j], prev.as_vector()[j])
            })),
        };
        out.push(next);
    }
    out
}

/// Tracking errors at the TCP in the world (the resolver measured them at W in frame 0).
fn tcp_errors(robot: &Robot, samples: &[Sample], res: &mut Resolution) {
    for (s, planned) in res.samples.iter_mut().zip(samples) {
        let tcp = robot.fk(&Joints::new_unchecked(s.joints)).tcp;
        s.pos_err = tcp.position_error(&planned.pose);
        s.rot_err = tcp.rotation_error(&planned.pose);
    }
    let max = |f: &dyn Fn(&ResolvedSample) -> f64| res.samples.iter().map(f).fold(0.0, f64::max);
    res.verification.max_pos_err = max(&|s| s.pos_err);
    res.verification.max_rot_err = max(&|s| s.rot_err);
    if let (MethodReport::Velocity(v), Some(last)) = (&mut res.report, res.samples.last()) {
        v.final_pos_err = last.pos_err;
        v.final_rot_err = last.rot_err;
    }
}
