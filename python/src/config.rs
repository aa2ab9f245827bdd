//! `redres.Config` and `redres.plan(arm, path, **settings)`: a config built from Python
//! values (dicts mirroring the TOML tables, or their keys flat), converted to TOML values
//! and read by the library's own parse and validation (`RawConfig::from_table`), so that
//! it is checked by the same code and fails with the same errors as a file.

use crate::arm::PyArm;
use crate::convert::{pose_rows, PoseRow, BOTTOM_ROW_TOLERANCE};
use crate::error::{value, BindError};
use crate::plan::{run_plan, PyPlan};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use redres::config::{table_of_key, tables, Plan, RawConfig};
use redres::path_csv::{timed_pose, Layout};
use redres::robot::Robot;
use redres::trajectory::TimedPose;
use std::path::PathBuf;

/// A Python value as a TOML value, for the key `key` (named in errors).
fn to_toml(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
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

/// Put `value` at `table.key`, refusing a key given twice.
fn put(root: &mut toml::Table, table: &str, key: &str, v: toml::Value) -> PyResult<()> {
    let t = root
        .entry(table)
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(t) = t.as_table_mut() else {
        return Err(value(format!("{table}: expected a dict")).into());
    };
    if t.insert(key.to_string(), v).is_some() {
        return Err(value(format!("{table}.{key}: given twice")).into());
    }
    Ok(())
}

/// The settings (table dicts, or keys by name) as the config's tables.
pub fn settings_tables(settings: Option<&Bound<'_, PyDict>>) -> PyResult<toml::Table> {
    let mut root = toml::Table::new();
    let Some(settings) = settings else {
        return Ok(root);
    };
    let names: Vec<&str> = tables().iter().map(|(t, _)| *t).collect();
    for (k, v) in settings.iter() {
        let k: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        if names.contains(&k.as_str()) {
            let Ok(d) = v.cast::<PyDict>() else {
                return Err(value(format!(
                    "{k}: a table is a dict of its keys, got {}",
                    v.get_type().name()?
                ))
                .into());
            };
            for (key, val) in table_of(d, &k)? {
                put(&mut root, &k, &key, val)?;
            }
        } else if let Some(table) = table_of_key(&k) {
            let val = to_toml(&v, &format!("{table}.{k}"))?;
            put(&mut root, table, &k, val)?;
        } else {
            return Err(value(format!(
                "{k}: unknown setting: not a table ({}) nor a key of one",
                names.join(", ")
            ))
            .into());
        }
    }
    Ok(root)
}

/// The rows of an (N, 4, 4) or (N, 6) pose array with their times, checked as the rows of
/// a CSV path are ([`timed_pose`]).
fn dense_rows(poses: &[PoseRow], times: &[f64]) -> PyResult<Vec<TimedPose>> {
    let mut out: Vec<TimedPose> = Vec::with_capacity(poses.len());
    for (i, (row, &t)) in poses.iter().zip(times).enumerate() {
        let (layout, values) = match row {
            PoseRow::Xyzrpy(v) => (
                Layout::Rpy,
                std::iter::once(t).chain(*v).collect::<Vec<_>>(),
            ),
            PoseRow::Matrix(m) => {
                bottom_row(m, i)?;
                let r = [m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]];
                let p = [m[3], m[7], m[11]];
                (
                    Layout::Matrix,
                    std::iter::once(t).chain(r).chain(p).collect(),
                )
            }
        };
        let row = timed_pose(layout, &values, out.last().map(|r| r.t))
            .map_err(|e| value(format!("path[{i}]: {e}")))?;
        out.push(row);
    }
    Ok(out)
}

fn bottom_row(m: &[f64; 16], i: usize) -> PyResult<()> {
    let bottom = [m[12], m[13], m[14], m[15] - 1.0];
    if bottom.iter().any(|d| !(d.abs() <= BOTTOM_ROW_TOLERANCE)) {
        return Err(value(format!(
            "path[{i}]: bottom row must be [0, 0, 0, 1] (within {BOTTOM_ROW_TOLERANCE:.0e}), got [{}, {}, {}, {}]",
            m[12], m[13], m[14], m[15]
        ))
        .into());
    }
    Ok(())
}

/// A pose as the numbers of a TOML waypoint: 6, or 12 (row-major rotation, then x, y, z).
fn waypoint(row: &PoseRow, i: usize) -> PyResult<toml::Value> {
    let nums: Vec<f64> = match row {
        PoseRow::Xyzrpy(v) => v.to_vec(),
        PoseRow::Matrix(m) => {
            bottom_row(m, i)?;
            vec![
                m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10], m[3], m[7], m[11],
            ]
        }
    };
    Ok(toml::Value::Array(
        nums.into_iter().map(toml::Value::Float).collect(),
    ))
}

/// `arm`: a `redres.Arm`, returned (the config takes it as its robot), or a dict of the
/// `[robot]` keys, put into `root`.
pub fn arm_input(
    arm: Option<&Bound<'_, PyAny>>,
    root: &mut toml::Table,
) -> PyResult<Option<Robot>> {
    let Some(arm) = arm.filter(|a| !a.is_none()) else {
        return Ok(None);
    };
    if let Ok(a) = arm.cast::<PyArm>() {
        return Ok(Some(a.get().robot.clone()));
    }
    let Ok(d) = arm.cast::<PyDict>() else {
        return Err(PyTypeError::new_err(format!(
            "arm: expected a redres.Arm or a dict like [robot], got {}",
            arm.get_type().name()?
        )));
    };
    if root.contains_key("robot") {
        return Err(value("robot: given twice (as `arm` and as `robot`)").into());
    }
    root.insert("robot".into(), toml::Value::Table(table_of(d, "robot")?));
    Ok(None)
}

/// Validate a config from Python values (see [`PyConfig`]).
pub fn build(
    arm: Option<&Bound<'_, PyAny>>,
    path: Option<&Bound<'_, PyAny>>,
    settings: Option<&Bound<'_, PyDict>>,
) -> PyResult<Plan> {
    let mut root = settings_tables(settings)?;
    let robot = arm_input(arm, &mut root)?;
    let mut poses = None;
    if let Some(path) = path.filter(|p| !p.is_none()) {
        let rows = pose_rows(path, "path")?;
        if !rows.batch {
            return Err(value("path: expected N poses, shape (N, 4, 4) or (N, 6), got one").into());
        }
        let tr = root
            .entry("trajectory")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| value("trajectory: expected a dict"))?;
        let kind = tr
            .get("kind")
            .and_then(toml::Value::as_str)
            .unwrap_or("csv");
        if kind == "csv" {
            // A dense path: the rows of a CSV file, given as numbers.
            let n = rows.rows.len();
            let times: Vec<f64> = match tr.remove("times") {
                None => (0..n).map(|i| i as f64).collect(),
                Some(v) => times_of(&v, n)?,
            };
            tr.insert("kind".into(), toml::Value::String("csv".into()));
            poses = Some(dense_rows(&rows.rows, &times)?);
        } else {
            if tr.contains_key("waypoints") {
                return Err(
                    value("trajectory.waypoints: the path is given as `path`: give one").into(),
                );
            }
            let wps = rows
                .rows
                .iter()
                .enumerate()
                .map(|(i, r)| waypoint(r, i))
                .collect::<PyResult<Vec<_>>>()?;
            tr.insert("waypoints".into(), toml::Value::Array(wps));
        }
    }
    let mut raw = RawConfig::from_table(root).map_err(BindError::from)?;
    if let Some(p) = poses {
        raw = raw.with_poses(p);
    }
    if let Some(r) = robot {
        raw = raw.with_robot(r);
    }
    Ok(raw.validate().map_err(BindError::from)?)
}

/// `trajectory.times` for N poses: N finite numbers (their order is checked per row).
fn times_of(v: &toml::Value, n: usize) -> PyResult<Vec<f64>> {
    let wrong = || {
        value(format!(
            "trajectory.times: expected {n} numbers (s), one per pose of `path`"
        ))
    };
    let a = v.as_array().ok_or_else(wrong)?;
    if a.len() != n {
        return Err(value(format!(
            "trajectory.times: {} times for {n} poses of `path`",
            a.len()
        ))
        .into());
    }
    a.iter()
        .map(|x| {
            x.as_float()
                .or_else(|| x.as_integer().map(|i| i as f64))
                .ok_or_else(wrong)
        })
        .collect::<Result<_, _>>()
        .map_err(Into::into)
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
/// redres.RedresError: trvel: unknown setting: not a table (robot, trajectory, candidates, weights, resolver, velocity, online, constraints, dp, qp, output) nor a key of one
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

    /// The resolver method: ``"position"``, ``"velocity"`` or ``"online"``.
    #[getter]
    fn method(&self) -> &'static str {
        self.plan.settings.method.as_str()
    }

    /// The arm planned for.
    #[getter]
    fn arm(&self) -> PyArm {
        PyArm {
            robot: self.plan.robot.clone(),
        }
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
