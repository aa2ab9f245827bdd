//! `redres.Config` and `redres.plan(arm, path, **settings)`: a config built from Python
//! values (dicts mirroring the TOML tables, or their keys flat; numpy poses), converted to
//! TOML values and numbers here and checked by the library's config layer
//! (`RawConfig::from_settings`, `with_path`, `validate`), so that it fails with a file's
//! errors. Nothing is checked here but the Python types and shapes.

use crate::arm::PyArm;
use crate::convert::{pose_rows, PoseRow};
use crate::error::{value, BindError};
use crate::plan::{run_plan, PyPlan};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use redres::config::{PathPoses, Plan, RawConfig};
use redres::robot::Robot;
use std::path::PathBuf;

/// A Python value as a TOML value, for the key `key` (named in errors).
pub fn to_toml(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        let i: i64 = obj
            .extract()
            .map_err(|_| value(format!("{key}: {obj} does not fit in a 64-bit integer")))?;
        return Ok(toml::Value::Integer(i));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        return Ok(toml::Value::Table(table_of(d, key)?));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            out.push(to_toml(&item?, &format!("{key}[{i}]"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    if obj.hasattr("__fspath__")? {
        let p: PathBuf = obj.extract()?;
        return Ok(toml::Value::String(p.display().to_string()));
    }
    // numpy arrays and scalars: as Python numbers and lists.
    if obj.hasattr("tolist")? && obj.hasattr("dtype")? {
        return to_toml(&obj.call_method0("tolist")?, key);
    }
    Err(PyTypeError::new_err(format!(
        "{key}: {} has no TOML form (expected a bool, number, string, list or dict)",
        obj.get_type().name()?
    )))
}

/// A dict as a TOML table (keys strings; `None` values left out: the default).
fn table_of(d: &Bound<'_, PyDict>, key: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let k: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("{key}: keys must be strings, got {k}")))?;
        if v.is_none() {
            continue;
        }
        let sub = if key.is_empty() {
            k.clone()
        } else {
            format!("{key}.{k}")
        };
        let v = to_toml(&v, &sub)?;
        t.insert(k, v);
    }
    Ok(t)
}

/// The settings (tables as dicts, or keys by name) as TOML values, in order (`None`: the
/// default, left out). The library sorts them into tables and checks them
/// (`RawConfig::from_settings`).
pub fn settings_list(settings: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, toml::Value)>> {
    let mut out = Vec::new();
    for (k, v) in settings.into_iter().flat_map(|s| s.iter()) {
        let k: String = k.extract()?;
        if !v.is_none() {
            let v = to_toml(&v, &k)?;
            out.push((k, v));
        }
    }
    Ok(out)
}

/// `arm`: a `redres.Arm`, returned (the config takes it as its robot), or a dict of the
/// `[robot]` keys, put first into `settings` as the `robot` table.
pub fn arm_input(
    arm: Option<&Bound<'_, PyAny>>,
    settings: &mut Vec<(String, toml::Value)>,
) -> PyResult<Option<Robot>> {
    let Some(arm) = arm.filter(|a| !a.is_none()) else {
        return Ok(None);
    };
    if let Ok(a) = arm.cast::<PyArm>() {
        let a = a.get();
        // Its link radii go to the collision check, as `[robot] link_radii`.
        settings.extend(crate::arm::radii_setting(&a.radii));
        return Ok(Some(a.robot.clone()));
    }
    let Ok(d) = arm.cast::<PyDict>() else {
        return Err(PyTypeError::new_err(format!(
            "arm: expected a redres.Arm or a dict like [robot], got {}",
            arm.get_type().name()?
        )));
    };
    settings.insert(
        0,
        ("robot".into(), toml::Value::Table(table_of(d, "robot")?)),
    );
    Ok(None)
}

/// `path`: N poses, (N, 4, 4) or (N, 6), as numbers (the library checks them).
fn path_poses(path: &Bound<'_, PyAny>) -> PyResult<PathPoses> {
    let rows = pose_rows(path, "path")?;
    if !rows.batch {
        return Err(value("path: expected N poses, shape (N, 4, 4) or (N, 6), got one").into());
    }
    let mut matrices = Vec::new();
    let mut vectors = Vec::new();
    for r in rows.rows {
        match r {
            PoseRow::Matrix(m) => matrices.push(m),
            PoseRow::Xyzrpy(v) => vectors.push(v),
        }
    }
    Ok(if matrices.is_empty() {
        PathPoses::XyzRpy(vectors)
    } else {
        PathPoses::Matrix(matrices)
    })
}

/// Validate a config from Python values (see [`PyConfig`]): converted here, checked by
/// the library (`RawConfig::from_settings`, `with_path`, `with_robot`, `validate`).
pub fn build(
    arm: Option<&Bound<'_, PyAny>>,
    path: Option<&Bound<'_, PyAny>>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<Plan> {
    let mut list = settings_list(settings)?;
    let robot = arm_input(arm, &mut list)?;
    let poses = path.filter(|p| !p.is_none()).map(path_poses).transpose()?;
    let mut raw = RawConfig::from_settings(list).map_err(BindError::from)?;
    if let Some(p) = poses {
        raw = raw.with_path(p).map_err(BindError::from)?;
    }
    if let Some(r) = robot {
        raw = raw.with_robot(r);
    }
    Ok(raw.validate().map_err(BindError::from)?)
}

/// A validated planning config, built from Python values instead of a TOML file.
///
/// ``Config(arm=None, path=None, **settings)``:
///
/// - ``arm``: a ``redres.Arm`` (its base, tool, joint conventions and limits), or a dict
///   of the ``[robot]`` keys; default: the paper's arm.
/// - ``path``: poses, (N, 4, 4) or (N, 6) ``[x, y, z, roll, pitch, yaw]``. Without
///   ``kind`` (or with ``kind="csv"``) they are a dense path, as the rows of a CSV file,
///   at ``times`` (N,) (default 0, 1, …, N − 1 s). With ``kind="linear"``,
///   ``"cubic_spline"``, … they are the waypoints, at the knot ``times``.
/// - ``settings``: the TOML tables as dicts (``weights={"travel": 0.01}``) or their keys
///   by name (``travel=0.01``; no key name is in two tables). ``None`` means the default.
///
/// The values are converted to TOML and read by the library's parse and validation, so
/// every default is the file's (docs/CONFIG.md) and every error names the same key
/// (``redres.RedresError``).
///
/// >>> import numpy as np, redres
/// >>> cfg = redres.Config(kind="linear", waypoints=[[30, 20, 10, 0, 0.6, 0.4],
/// ...                     [30, 10, 10, 0.6, 0.4, 1.2]], samples=21, count=360)
/// >>> cfg.samples, cfg.method
/// (21, 'position')
/// >>> p = cfg.plan()
/// >>> p.q.shape, p.dq.shape
/// ((21, 7), (21, 7))
/// >>> poses = np.array([[30, 20 - 10 * s, 10, 0, 0.6, 0.4] for s in np.linspace(0, 1, 11)])
/// >>> redres.Config(path=poses, times=np.linspace(0, 5, 11)).samples   # dense: its rows
/// 11
/// >>> redres.Config(path=poses, weights={"travel": -1})
/// Traceback (most recent call last):
/// ...
/// redres.RedresError: config weights.travel = -1: must be finite and ≥ 0
/// >>> redres.Config(path=poses, trvel=1)
/// Traceback (most recent call last):
/// ...
/// redres.RedresError: config trvel: unknown setting: not a table (robot, trajectory, candidates, weights, resolver, velocity, online, coarse_to_fine, constraints, dp, qp, output, obstacles, collision) nor a key of one
#[pyclass(name = "Config", module = "redres", frozen)]
pub struct PyConfig {
    pub plan: Plan,
}

#[pymethods]
impl PyConfig {
    #[new]
    #[pyo3(signature = (arm=None, path=None, **settings))]
    fn new(
        arm: Option<&Bound<'_, PyAny>>,
        path: Option<&Bound<'_, PyAny>>,
        settings: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        Ok(PyConfig {
            plan: build(arm, path, settings)?,
        })
    }

    /// plan() -> Plan
    ///
    /// Sample the path and resolve phi (the GIL is released meanwhile).
    fn plan(&self, py: Python<'_>) -> PyResult<PyPlan> {
        run_plan(py, self.plan.clone())
    }

    /// Trajectory samples the plan will have.
    #[getter]
    fn samples(&self) -> usize {
        if self.plan.at_rows {
            self.plan.trajectory.knot_times().len()
        } else {
            self.plan.samples
        }
    }

    /// The resolver method: ``"position"``, ``"velocity"``, ``"online"`` or ``"coarse_to_fine"``.
    #[getter]
    fn method(&self) -> &'static str {
        self.plan.settings.method.as_str()
    }

    /// The arm planned for.
    #[getter]
    fn arm(&self) -> PyArm {
        PyArm::of_plan(&self.plan)
    }

    fn __repr__(&self) -> String {
        format!(
            "redres.Config({} samples, method {})",
            self.samples(),
            self.method()
        )
    }
}

/// plan(arm=None, path=None, **settings) -> Plan
///
/// Plan a path: ``redres.plan("configs/case3.toml")`` runs a TOML config file (as
/// ``redres plan``); ``redres.plan(cfg)`` runs a ``redres.Config``; otherwise the
/// arguments are those of ``redres.Config`` (an arm, poses, settings by table or key) and
/// it is ``redres.Config(arm, path, **settings).plan()``. The GIL is released while it
/// runs. Raises ``redres.RedresError`` naming the file and key on a bad config, or the
/// sample where resolving failed.
///
/// >>> import numpy as np, redres
/// >>> poses = np.array([[30, 20 - 10 * s, 10, 0, 0.6, 0.4] for s in np.linspace(0, 1, 21)])
/// >>> p = redres.plan(redres.Arm(), poses, times=np.linspace(0, 10, 21), count=360)
/// >>> len(p), bool(p.pos_err.max() < 1e-9)
/// (21, True)
/// >>> redres.plan(path=poses, kind="spline")
/// Traceback (most recent call last):
/// ...
/// redres.RedresError: config trajectory.kind: unknown variant `spline`, expected one of `linear`, `cubic_spline`, `rpy_linear`, `rpy_cubic_spline`, `csv`
#[pyfunction]
#[pyo3(signature = (arm=None, path=None, **settings))]
pub fn plan(
    py: Python<'_>,
    arm: Option<&Bound<'_, PyAny>>,
    path: Option<&Bound<'_, PyAny>>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyPlan> {
    let no_more = path.is_none_or(|p| p.is_none()) && settings.is_none_or(|s| s.is_empty());
    if let Some(a) = arm {
        if let Ok(c) = a.cast::<PyConfig>() {
            if !no_more {
                return Err(value(
                    "plan(config) takes no path or settings: put them in the Config",
                )
                .into());
            }
            return run_plan(py, c.get().plan.clone());
        }
        if a.is_instance_of::<PyString>() || a.hasattr("__fspath__")? {
            if !no_more {
                return Err(value(
                    "plan(file) takes no path or settings: put them in the file, or use redres.Config",
                )
                .into());
            }
            let file: PathBuf = a.extract()?;
            let p = redres::config::load(&file).map_err(BindError::from)?;
            return run_plan(py, p);
        }
    }
    run_plan(py, build(arm, path, settings)?)
}
