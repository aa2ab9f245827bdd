//! The online method as a stream for a [`Robot`]: TCP poses in the world in, one at a
//! time; the robot's (user) joints of an earlier pose out once the look-ahead is full.
//!
//! It is [`resolve`](super::resolve) with [`Method::Online`](super::Method::Online) cut
//! open: the same wrist poses go to the model's [`OnlineResolver`], and its joints are made
//! the user's and continuous in the same way (the first within the limits nearest 0, each
//! later one the 2π-representative nearest its predecessor, checked against the limits),
//! so a stream of the poses and times of a path's samples gives the joints `resolve` gives
//! for those samples, to the bit.

use super::error::{ResolveError, Result};
use super::online::{OnlineReport, OnlineResolver};
use super::{wrist_sample, ResolvedSample, ResolverSettings};
use crate::ik::Branch;
use crate::joints::Joints;
use crate::pose::Pose;
use crate::robot::Robot;
use crate::trajectory::{Sample, TimeScale};
use std::collections::VecDeque;

/// A stream of TCP poses resolved by the online method (see the module docs).
///
/// ```
/// use redres::resolver::{Method, OnlineSettings, ResolverSettings, RobotOnlineResolver};
/// use redres::robot::Robot;
/// use redres::Pose;
/// let robot = Robot::paper().with_tool(Pose::from_xyz_rpy([0.0, 0.0, 4.0, 0.0, 0.0, 0.0]).unwrap());
/// let mut b = ResolverSettings::builder().grid(360).method(Method::Online);
/// b.online = OnlineSettings { horizon: 5, auto: None };
/// let settings = b.build().unwrap();
/// let mut r = RobotOnlineResolver::new(&robot, &settings, 20).unwrap();
/// let mut out = Vec::new();
/// for i in 0..20 {
///     let pose = Pose::from_xyz_rpy([30.0, 20.0 - 0.5 * i as f64, 14.0, 0.0, 0.6, 0.4]).unwrap();
///     out.extend(r.push(i as f64, pose).unwrap());
/// }
/// assert_eq!(out.len(), 16); // the last 4 wait for the look-ahead
/// out.extend(r.finish().unwrap());
/// assert_eq!(out.len(), 20);
/// assert!(out.iter().all(|s| s.pos_err < 1e-9)); // at the TCP
/// // Not yet on a calibrated robot (a true chain): refused, not silently nominal.
/// let mut c = [[0.0; 6]; 7];
/// c[1][0] = 0.2; // joint 2's origin moved 0.2 mm along x
/// let calibrated = Robot::paper().with_corrections(&c).unwrap();
/// assert!(calibrated.is_calibrated());
/// let e = RobotOnlineResolver::new(&calibrated, &settings, 20).err().unwrap();
/// assert!(e.to_string().contains("calibrated robot"), "{e}");
/// ```
pub struct RobotOnlineResolver {
    robot: Robot,
    frames_identity: bool,
    inner: OnlineResolver,
    /// The TCP poses pushed and not yet emitted, oldest first.
    waiting: VecDeque<Pose>,
    received: usize,
    /// The last emitted sample's user joints (the next continues from them).
    previous: Option<Joints>,
    emitted: usize,
}

impl RobotOnlineResolver {
    /// A stream for `robot` with `settings` (its `online.horizon` the look-ahead), the cost
    /// normalised for `n_ref` samples (the expected length of the stream). Errors: those of
    /// [`OnlineResolver::new`], and a calibrated robot ([`Robot::is_calibrated`]:
    /// [`ResolveError::Unsupported`](super::ResolveError::Unsupported), as
    /// [`resolve`](super::resolve) polishes its path onto the true chain, which the stream
    /// does not yet).
    pub fn new(robot: &Robot, settings: &ResolverSettings, n_ref: usize) -> Result<Self> {
        if robot.is_calibrated() {
            return Err(ResolveError::Unsupported {
                what: "RobotOnlineResolver on a calibrated robot (a true chain)",
                reason: "the stream does not polish its joints onto the true chain yet; resolve the whole path (resolver::resolve with Method::Online)",
            });
        }
        let inner = OnlineResolver::new(&robot.model_arm(), settings, settings.online, n_ref)?;
        Ok(RobotOnlineResolver {
            robot: robot.clone(),
            frames_identity: robot.frames_are_identity(),
            inner,
            waiting: VecDeque::new(),
            received: 0,
            previous: None,
            emitted: 0,
        })
    }

    /// The next TCP pose in the world, at time `t` (s, after the previous pose's). Returns
    /// the oldest waiting sample (the robot's joints, tracking errors at the TCP) once the
    /// look-ahead is full, `None` before. Errors: those of [`OnlineResolver::push`], and a
    /// joint path that winds out of a limit (naming the sample and the joint); the stream
    /// should not be used after an error.
    pub fn push(&mut self, t: f64, pose: Pose) -> Result<Option<ResolvedSample>> {
        // The online method reads only the time and the pose of a sample.
        let sample = Sample {
            t,
            xyz_rpy: pose.to_xyz_rpy(),
            linear_velocity: [0.0; 3],
            angular_velocity: [0.0; 3],
            time_scale: TimeScale {
                tau: t,
                rate: 1.0,
                acceleration: 0.0,
            },
            pose,
        };
        // As `resolve`: the pose unchanged when base and tool are identities.
        let model = if self.frames_identity {
            sample
        } else {
            wrist_sample(&self.robot, &sample)
        };
        let out = self.inner.push(model)?;
        self.received += 1;
        self.waiting.push_back(pose);
        out.map(|s| self.emit(s)).transpose()
    }

    /// No more poses: every waiting sample, oldest first.
    pub fn finish(&mut self) -> Result<Vec<ResolvedSample>> {
        let rest = self.inner.finish()?;
        rest.into_iter().map(|s| self.emit(s)).collect()
    }

    /// An emitted model sample as the robot's: user joints continuous with the previous
    /// sample's, tracking errors at the TCP.
    fn emit(&mut self, mut s: ResolvedSample) -> Result<ResolvedSample> {
        let user = self.robot.to_user(&Joints::try_new(s.joints)?);
        let q = match &self.previous {
            // One sample in, one out.
            None => self
                .robot
                .continuous_path(&[user], None)?
                .into_iter()
                .next()
                .unwrap_or(user),
            Some(prev) => self.robot.continue_joints(&user, prev, self.emitted)?,
        };
        let planned = self.waiting.pop_front();
        s.joints = q.to_array();
        if let (false, Some(planned)) = (self.frames_identity, planned) {
            let tcp = self.robot.fk(&q).tcp;
            s.pos_err = tcp.position_error(&planned);
            s.rot_err = tcp.rotation_error(&planned);
        }
        self.previous = Some(q);
        self.emitted += 1;
        Ok(s)
    }

    /// Poses pushed so far.
    #[must_use]
    pub fn received(&self) -> usize {
        self.received
    }

    /// The branch resolved on (fixed at the first pose).
    #[must_use]
    pub fn branch(&self) -> Branch {
        self.inner.branch()
    }

    /// What the online method did so far.
    #[must_use]
    pub fn report(&self) -> OnlineReport {
        self.inner.report()
    }

    /// The robot.
    #[must_use]
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
}
