//! `redres.OnlineResolver`: the online method as a stream, one pose in, the joints of an
//! earlier pose out once the look-ahead is full: the library's
//! `config::RawConfig::online_resolver` (the settings checked as a config's) and
//! `resolver::RobotOnlineResolver` (what `redres.plan` with ``method="online"`` runs).

use crate::config::{arm_input, settings_list};
use crate::convert::one_pose;
use crate::error::{value, BindError};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use redres::config::RawConfig;
use redres::resolver::{ResolvedSample, RobotOnlineResolver};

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
/// those ``redres.plan(..., method="online")`` gives for the same sample poses and times
/// (its ``Plan.poses`` and ``Plan.t``), to the bit. (A plan samples its path: at the rows
/// of a dense path it gives them back only to ~1e-13, so streaming the rows themselves
/// gives joints within the SQP's tolerance of the plan's, not its bits.)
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
/// redres.RedresError: config online.horizon = 1: must be in 2..=100000 samples
#[pyclass(name = "OnlineResolver", module = "redres")]
pub struct PyOnlineResolver {
    inner: RobotOnlineResolver,
}

/// Emitted samples' joints as an (M, 7) array.
fn joint_rows<'py>(
    py: Python<'py>,
    samples: &[ResolvedSample],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = samples.iter().flat_map(|s| s.joints).collect();
    Ok(Array2::from_shape_vec((samples.len(), 7), flat)
        .map_err(|e| value(e.to_string()))?
        .into_pyarray(py))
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
        let mut list = settings_list(settings)?;
        let robot = arm_input(arm, &mut list)?;
        let mut raw = RawConfig::from_settings(list).map_err(BindError::from)?;
        if let Some(r) = robot {
            raw = raw.with_robot(r);
        }
        let inner = raw.online_resolver(samples).map_err(BindError::from)?;
        Ok(PyOnlineResolver { inner })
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
        let index = self.inner.received();
        let t = t.unwrap_or(index as f64);
        let inner = &mut self.inner;
        let out = py
            .detach(|| inner.push(t, pose))
            .map_err(|e| BindError::from(e).at(&format!("push #{index}")))?;
        Ok(out.map(|s| PyArray1::from_slice(py, &s.joints)))
    }

    /// finish() -> numpy.ndarray
    ///
    /// No more poses: the joints of every pose still waiting, (M, 7).
    fn finish<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let inner = &mut self.inner;
        let rest = py
            .detach(|| inner.finish())
            .map_err(|e| BindError::from(e).at("finish"))?;
        joint_rows(py, &rest)
    }

    /// Poses pushed so far.
    #[getter]
    fn received(&self) -> usize {
        self.inner.received()
    }

    /// The branch resolved on (fixed at the first pose), (g1, g2, g3).
    #[getter]
    fn branch(&self) -> (i8, i8, i8) {
        crate::convert::branch_tuple(self.inner.branch())
    }
}
