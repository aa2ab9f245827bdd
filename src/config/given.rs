//! What a config file cannot hold, given in code (the Python package's `redres.Config`
//! and `redres.OnlineResolver`): the path as poses given as numbers, a robot given as a
//! [`Robot`], and the robot and resolver settings for a stream of poses. Every check is
//! here, in the config layer, with the errors of a file's keys: the caller only converts.

use super::raw::{RawConfig, RawKind, RawTrajectory};
use super::{cfg, keys, DEFAULT_SAMPLES};
use crate::error::Result;
use crate::path_csv::{timed_pose, Layout};
use crate::pose::ROTATION_TOLERANCE;
use crate::resolver::{Method, RobotOnlineResolver};
use crate::robot::Robot;
use crate::trajectory::TimedPose;

/// Poses given as numbers (e.g. the rows of a numpy array), TCP in the world, for
/// [`RawConfig::with_path`].
#[derive(Debug, Clone, PartialEq)]
pub enum PathPoses {
    /// `[x, y, z, roll, pitch, yaw]` per pose (mm, rad; R = Rz(yaw)·Ry(pitch)·Rx(roll)).
    XyzRpy(Vec<[f64; 6]>),
    /// A row-major 4×4 homogeneous transform per pose (mm); its bottom row must be
    /// `[0, 0, 0, 1]` (within [`ROTATION_TOLERANCE`]) and its rotation a rotation.
    Matrix(Vec<[f64; 16]>),
}

impl PathPoses {
    /// The number of poses.
    #[must_use]
    pub fn len(&self) -> usize {
        match self {
            PathPoses::XyzRpy(v) => v.len(),
            PathPoses::Matrix(v) => v.len(),
        }
    }

    /// No pose.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Pose `i` as a CSV row's numbers after its time (6 numbers, or 12: the row-major
    /// rotation, then x, y, z — the numbers of a TOML waypoint too), with its layout.
    fn row(&self, i: usize) -> Result<(Layout, Vec<f64>)> {
        match self {
            PathPoses::XyzRpy(v) => Ok((Layout::Rpy, v[i].to_vec())),
            PathPoses::Matrix(v) => {
                let m = &v[i];
                let bottom = [m[12], m[13], m[14], m[15] - 1.0];
                if bottom.iter().any(|d| !(d.abs() <= ROTATION_TOLERANCE)) {
                    return Err(cfg(
                        format!("path[{i}]"),
                        format!(
                            "bottom row must be [0, 0, 0, 1] (within {ROTATION_TOLERANCE:.0e}), got [{}, {}, {}, {}]",
                            m[12], m[13], m[14], m[15]
                        ),
                    ));
                }
                let r = [m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]];
                Ok((
                    Layout::Matrix,
                    r.into_iter().chain([m[3], m[7], m[11]]).collect(),
                ))
            }
        }
    }
}

impl RawConfig {
    /// The path as dense timed poses (rows joined by straight lines + slerp, as a CSV file's
    /// are): `kind = "csv"` (the default here) without `file`. [`Self::with_path`] makes
    /// them from numbers.
    #[must_use]
    pub fn with_poses(mut self, poses: Vec<TimedPose>) -> Self {
        let tr = self.trajectory.get_or_insert_with(RawTrajectory::default);
        tr.kind.get_or_insert(RawKind::Csv);
        self.poses = Some(poses);
        self
    }

    /// This robot instead of a `[robot]` table (which must then be absent or empty: a robot
    /// given twice is an error of [`validate`](Self::validate)).
    #[must_use]
    pub fn with_robot(mut self, robot: Robot) -> Self {
        self.robot_given = Some(robot);
        self
    }

    /// The path given as poses. With `trajectory.kind` absent or `"csv"`, they are a dense
    /// path, the rows of a CSV file given as numbers: at `trajectory.times` (one per pose;
    /// default 0, 1, …, N − 1 s), each row checked as a CSV row is
    /// ([`timed_pose`]: finite, after the previous row's time, a rotation). With a
    /// waypoint kind (`"linear"`, `"cubic_spline"`, …) they are `trajectory.waypoints`
    /// (then not to be given too), at the knot `times` or `duration` as in a file.
    ///
    /// ```
    /// use redres::config::{PathPoses, RawConfig};
    /// let poses = PathPoses::XyzRpy(vec![[30.0, 20.0, 10.0, 0.0, 0.6, 0.4], [30.0, 10.0, 10.0, 0.6, 0.4, 1.2]]);
    /// let raw = RawConfig::from_settings([("times".to_string(), toml::Value::try_from([0.0, 4.0]).unwrap())]).unwrap();
    /// let plan = raw.with_path(poses.clone()).unwrap().validate().unwrap();
    /// assert!(plan.at_rows && plan.trajectory.time_span() == (0.0, 4.0));
    /// let raw = RawConfig::from_settings([("times".to_string(), toml::Value::try_from([4.0, 0.0]).unwrap())]).unwrap();
    /// let e = raw.with_path(poses).unwrap_err().to_string();
    /// assert!(e.starts_with("config path[1]: time 0 s is not after"), "{e}");
    /// ```
    pub fn with_path(mut self, poses: PathPoses) -> Result<Self> {
        let tr = self.trajectory.get_or_insert_with(RawTrajectory::default);
        let n = poses.len();
        match tr.kind {
            None | Some(RawKind::Csv) => {
                tr.kind = Some(RawKind::Csv);
                let times = match tr.times.take() {
                    None => (0..n).map(|i| i as f64).collect(),
                    Some(t) if t.len() == n => t,
                    Some(t) => {
                        return Err(cfg(
                            "trajectory.times",
                            format!("{} times for the {n} poses of the path", t.len()),
                        ))
                    }
                };
                let mut rows: Vec<TimedPose> = Vec::with_capacity(n);
                for (i, &t) in times.iter().enumerate() {
                    let (layout, pose) = poses.row(i)?;
                    let values: Vec<f64> = std::iter::once(t).chain(pose).collect();
                    let row = timed_pose(layout, &values, rows.last().map(|r| r.t))
                        .map_err(|e| cfg(format!("path[{i}]"), e.to_string()))?;
                    rows.push(row);
                }
                self.poses = Some(rows);
            }
            Some(_) => {
                if tr.waypoints.is_some() {
                    return Err(cfg(
                        "trajectory.waypoints",
                        "the path is given as poses: give one of the two",
                    ));
                }
                let wps = (0..n)
                    .map(|i| poses.row(i).map(|(_, v)| v))
                    .collect::<Result<Vec<_>>>()?;
                tr.waypoints = Some(wps);
            }
        }
        Ok(self)
    }

    /// The robot and resolver settings of a stream of poses (no path: no `[trajectory]`),
    /// as a [`RobotOnlineResolver`] whose cost is normalised for `samples` poses (default
    /// [`DEFAULT_SAMPLES`]). `resolver.method` defaults to `"online"` here and must be it;
    /// every other table is checked as by [`validate`](Self::validate).
    ///
    /// ```
    /// use redres::config::RawConfig;
    /// let one = |k: &str, v: i64| RawConfig::from_settings([(k.to_string(), toml::Value::Integer(v))]);
    /// let r = one("horizon", 5).unwrap().online_resolver(Some(20)).unwrap();
    /// assert_eq!(r.received(), 0);
    /// let e = one("horizon", 1).unwrap().online_resolver(None).err().unwrap().to_string();
    /// assert_eq!(e, "config online.horizon = 1: must be in 2..=100000 samples");
    /// ```
    pub fn online_resolver(mut self, samples: Option<usize>) -> Result<RobotOnlineResolver> {
        if self.trajectory.is_some() {
            return Err(cfg(
                "trajectory",
                "an online resolver takes its poses one by one (push): no path, only the expected sample count",
            ));
        }
        match self.resolver.method {
            None => self.resolver.method = Some(Method::Online),
            Some(Method::Online) => {}
            Some(m) => {
                return Err(cfg(
                    "resolver.method",
                    format!(
                        "\"{}\": an online resolver runs the online method",
                        m.as_str()
                    ),
                ))
            }
        }
        let (robot, settings) = self.validate_resolver()?;
        RobotOnlineResolver::new(&robot, &settings, samples.unwrap_or(DEFAULT_SAMPLES))
            .map_err(|e| keys::config_error(e.into(), None))
    }
}
