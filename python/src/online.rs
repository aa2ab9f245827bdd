//! `redres.OnlineResolver`: the online method as a stream, one pose in, the joints of an
//! earlier pose out once the look-ahead is full (`redres::resolver::online::OnlineResolver`
//! on the robot's model, with the robot's wrist poses and user joints, as `redres.plan`
//! with ``method="online"`` runs it).

use crate::config::{arm_input, settings_tables};
use crate::convert::one_pose;
use crate::error::{value, BindError, BindResult};
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use redres::config::RawConfig;
use redres::resolver::online::OnlineResolver;
use redres::resolver::ResolvedSample;
use redres::robot::Robot;
use redres::trajectory::{Sample, TimeScale};
use redres::Joints;

/// The online resolver as a stream of poses.
///
/// ``OnlineResolver(arm=None, *, samples=1001, **settings)``: ``arm`` as for
/// ``redres.Config`` (a ``redres.Arm`` or a ``[robot]`` dict); ``samples`` the expected
/// length of the stream (it balances the cost terms as N does offline; give the length
/// when it is known); ``settings`` every table but ``[trajectory]`` (e.g. ``horizon``,
/// ``count``, ``weights``), validated as a config's.
///
/// ``push(pose, t=None)`` takes the next TCP pose ((4, 4) or ``[x, y, z, roll, pitch,
/// yaw]``) at time ``t`` (default: the pose's index, s) and returns the joints (7,) of
/// the pose ``horizon - 1`` pushes earlier once the look-ahead is full, else ``None``.
/// ``finish()`` returns the joints of the poses still waiting, (M, 7). The joints are
/// those ``redres.plan(..., method="online")`` gives for the same poses and times, to the
/// bit.
///
/// >>> import numpy as np, redres
/// >>> r = redres.OnlineResolver(samples=20, horizon=5, count=360)
/// >>> out = [r.push([30, 20 - s / 2, 10, 0, 0.6, 0.4]) for s in range(20)]
/// >>> sum(q is None for q in out)
/// 4
/// >>> rest = r.finish()
/// >>> rest.shape
/// (4, 7)
/// >>> redres.OnlineResolver(horizon=1)
/// Traceback (most recent call last):
/// ...
/// redres.RedresError: config online.horizon = 1: must be ≥ 2 samples
#[pyclass(name = "OnlineResolver", module = "redres")]
pub struct PyOnlineResolver {
    robot: Robot,
    inner: OnlineResolver,
    /// Poses pushed.
    received: usize,
    /// Samples emitted, and the last one's user joints (the next continues from them).
    emitted: usize,
    previous: Option<Joints>,
    /// The last time pushed.
    last_t: Option<f64>,
}

impl PyOnlineResolver {
    /// The user's joints of an emitted sample, continuous with the previous one (as
    /// `robot::resolve` makes the offline path: the first within the limits nearest 0).
    fn user_joints(&mut self, s: &ResolvedSample) -> BindResult<[f64; 7]> {
        let user = self.robot.to_user(&Joints::try_new(s.joints)?);
        let q = match &self.previous {
            None => self
                .robot
                .continuous_path(&[user], None)?
                .into_iter()
                .next()
                .ok_or_else(|| value("online: no joints emitted"))?,
            Some(prev) => self.robot.continue_joints(&user, prev, self.emitted)?,
        };
        self.previous = Some(q);
        self.emitted += 1;
        Ok(q.to_array())
    }
}

#[pymethods]
impl PyOnlineResolver {
    #[new]
    #[pyo3(signature = (arm=None, *, samples=None, **settings))]
    fn new(
        arm: Option<&Bound<'_, PyAny>>,
        samples: Option<usize>,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut root = settings_tables(settings)?;
        if root.contains_key("trajectory") {
            return Err(value(
                "trajectory: the online resolver takes its poses from push() (give `samples`, the expected count, only)",
            )
            .into());
        }
        let resolver = root
            .entry("resolver")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(t) = resolver.as_table_mut() {
            t.entry("method")
                .or_insert_with(|| toml::Value::String("online".into()));
        }
        let robot = arm_input(arm, &mut root)?;
        let mut raw = RawConfig::from_table(root).map_err(BindError::from)?;
        if let Some(r) = robot {
            raw = raw.with_robot(r);
        }
        let (robot, settings) = raw.validate_resolver().map_err(BindError::from)?;
        if settings.method != redres::resolver::Method::Online {
            return Err(value(format!(
                "resolver.method = \"{}\": the OnlineResolver runs the online method",
                settings.method.as_str()
            ))
            .into());
        }
        let n_ref = samples.unwrap_or(redres::config::DEFAULT_SAMPLES);
        let inner = OnlineResolver::new(&robot.model_arm(), &settings, settings.online, n_ref)
            .map_err(|e| BindError::from(redres::config::field_error_to_key(e)))?;
        Ok(PyOnlineResolver {
            robot,
            inner,
            received: 0,
            emitted: 0,
            previous: None,
            last_t: None,
        })
    }

    /// push(pose, t=None) -> numpy.ndarray or None
    ///
    /// The next TCP pose in the world at time ``t`` (s; default its index). Returns the
    /// joints (7,) of the oldest waiting pose once ``horizon`` poses wait, else ``None``.
    #[pyo3(signature = (pose, t=None))]
    fn push<'py>(
        &mut self,
        py: Python<'py>,
        pose: &Bound<'py, PyAny>,
        t: Option<f64>,
    ) -> PyResult<Option<Bound<'py, PyArray1<f64>>>> {
        let pose = one_pose(pose, "pose")?;
        let t = t.unwrap_or(self.received as f64);
        if let Some(prev) = self.last_t {
            if !(t > prev) {
                return Err(value(format!(
                    "t = {t}: must be after the previous pose's t = {prev} (times increase strictly)"
                ))
                .into());
            }
        }
        // Only the pose and the time matter to the online method (no velocities).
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
        let wrist = redres::resolver::wrist_sample(&self.robot, &sample);
        let index = self.received;
        let out = py
            .detach(|| self.inner.push(wrist))
            .map_err(|e| BindError::from(e).at(&format!("push #{index}")))?;
        self.received += 1;
        self.last_t = Some(t);
        match out {
            None => Ok(None),
            Some(s) => {
                let q = self.user_joints(&s)?;
                Ok(Some(Array1::from_vec(q.to_vec()).into_pyarray(py)))
            }
        }
    }

    /// finish() -> numpy.ndarray
    ///
    /// No more poses: the joints of every pose still waiting, (M, 7).
    fn finish<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rest = py
            .detach(|| self.inner.finish())
            .map_err(|e| BindError::from(e).at("finish"))?;
        let mut flat = Vec::with_capacity(rest.len() * 7);
        for s in &rest {
            flat.extend(self.user_joints(s)?);
        }
        Ok(Array2::from_shape_vec((rest.len(), 7), flat)
            .map_err(|e| value(e.to_string()))?
            .into_pyarray(py))
    }

    /// Poses pushed so far.
    #[getter]
    fn received(&self) -> usize {
        self.received
    }

    /// The branch resolved on (fixed at the first pose), (g1, g2, g3).
    #[getter]
    fn branch(&self) -> (i8, i8, i8) {
        crate::convert::branch_tuple(self.inner.branch())
    }
}
