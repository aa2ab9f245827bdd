//! `redres.plan_toml` and the `Plan` result: `RawConfig::parse` + `validate`, then
//! `plan::run`, with the GIL released (`redres.plan` and `redres.Config` are in
//! [`crate::config`]).

use crate::error::{value, BindError};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use redres::config::{Plan, RawConfig};
use redres::plan::PlanResult;
use redres::resolver::ResolvedSample;
use redres::time_optimal::TimedSample;
use std::path::PathBuf;

/// The result of a planning run (``redres.plan(path)`` or ``redres.plan_toml(text)``):
/// one row per trajectory sample, as in ``trajectory.csv``.
///
/// Arrays: ``t`` (s), ``phi`` (rad), ``q`` (N, 7) rad, ``dq`` (N, 7) rad/s, ``ddq``
/// (N, 7) rad/s² (the numbers of ``trajectory.csv``), ``poses`` (N, 4, 4) the planned TCP
/// poses, ``manipulability`` (mm³),
/// ``singular_index``, ``sigma_min``, ``pos_err`` (mm), ``rot_err`` (rad),
/// ``singular_distance`` (rad). ``summary`` is the dict of ``summary.json``; ``save(dir)``
/// writes the same files as ``redres plan``.
///
/// A time-optimal plan (``timing = "time_optimal"``, or ``retime(...)``) has a row per row
/// of its time law, as in its ``trajectory.csv``: its samples at their new times, or the
/// rows at ``rate_hz`` (each the exact IK at the interpolated phi); ``s``, ``sdot`` and
/// ``sddot`` are then the path time and its rates.
#[pyclass(name = "Plan", module = "redres", frozen)]
pub struct PyPlan {
    plan: Plan,
    run: PlanResult,
}

pub fn run_plan(py: Python<'_>, plan: Plan) -> PyResult<PyPlan> {
    let run = py
        .detach(|| redres::plan::run(&plan, &|| {}))
        .map_err(BindError::from)?;
    Ok(PyPlan { plan, run })
}

/// plan_toml(text) -> Plan
///
/// As ``plan(path)``, from the text of a config.
#[pyfunction]
pub fn plan_toml(py: Python<'_>, text: &str) -> PyResult<PyPlan> {
    let p = RawConfig::parse(text)
        .and_then(RawConfig::validate)
        .map_err(BindError::from)?;
    run_plan(py, p)
}

/// Rows of 7 as an (N, 7) array.
fn rows7<'py>(py: Python<'py>, rows: &[[f64; 7]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    Ok(Array2::from_shape_vec((rows.len(), 7), flat)
        .map_err(|e| value(e.to_string()))?
        .into_pyarray(py))
}

impl PyPlan {
    /// The figures of the run in memory, as `redres plan` renders them.
    fn figures(&self) -> redres::Result<Vec<(String, Vec<u8>)>> {
        let p = &self.plan;
        // In the time of the run's time law (retimed: the new times), and the MVC figure.
        let (samples, drawn, knots) = redres::plan::figure_inputs(p, &self.run);
        let mut files = redres::plot::figures::figure_files(
            &p.output.name,
            &p.robot,
            &samples,
            &drawn,
            &knots,
        )?;
        if let Some(t) = &self.run.timed {
            files.extend(redres::plot::mvc::mvc_files(&p.output.name, &t.retimed)?);
        }
        Ok(files)
    }

    /// The rows of a retimed run (its time law's), `None` for one in its own time.
    fn rows(&self) -> Option<&[TimedSample]> {
        self.run.timed.as_ref().map(|t| t.rows.as_slice())
    }

    /// A column: of the time law's rows when retimed (`timed`), else of the samples.
    fn row_column<'py>(
        &self,
        py: Python<'py>,
        timed: impl Fn(&TimedSample) -> f64,
        sample: impl Fn(&ResolvedSample) -> f64,
    ) -> Bound<'py, PyArray1<f64>> {
        match self.rows() {
            Some(rows) => Array1::from_iter(rows.iter().map(timed)).into_pyarray(py),
            None => self.column(py, sample),
        }
    }

    /// A column of the resolver's samples that a resampled run (`output.rate_hz`) has not
    /// at its rows: an error naming it.
    fn sample_column<'py>(
        &self,
        py: Python<'py>,
        name: &str,
        f: impl Fn(&ResolvedSample) -> f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if let Some(rate) = self.run.timed.as_ref().and_then(|t| t.rate_hz) {
            return Err(value(format!(
                "{name}: computed at the trajectory samples only, and this plan's rows are \
                 resampled at output.rate_hz = {rate}; retime without rate_hz for a row per sample"
            ))
            .into());
        }
        Ok(self.column(py, f))
    }

    /// Every sample's clearance, or an error naming `name` when the check is off or the
    /// rows are resampled.
    fn clearances(&self, name: &str) -> PyResult<&[redres::collision::Clearance]> {
        if let Some(rate) = self.run.timed.as_ref().and_then(|t| t.rate_hz) {
            return Err(value(format!(
                "{name}: computed at the trajectory samples only, and this plan's rows are \
                 resampled at output.rate_hz = {rate}; retime without rate_hz for a row per sample"
            ))
            .into());
        }
        self.run.resolution.clearance.as_deref().ok_or_else(|| {
            value(format!(
                "{name}: this plan has no collision check (give obstacles or \
                 constraints.min_clearance)"
            ))
            .into()
        })
    }

    fn column<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&ResolvedSample) -> f64,
    ) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(self.run.resolution.samples.iter().map(f)).into_pyarray(py)
    }
}

#[pymethods]
impl PyPlan {
    /// Clearance, mm: per sample, the least signed distance between the link capsules and
    /// the obstacles or each other (``trajectory.csv``'s ``clearance``). Raises when the
    /// plan has no collision check (no ``obstacles``, no ``min_clearance``).
    #[getter]
    fn clearance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let c = self.clearances("clearance")?;
        Ok(Array1::from_iter(c.iter().map(|c| c.distance)).into_pyarray(py))
    }

    /// The pair attaining ``clearance`` per sample, as in ``trajectory.csv``'s
    /// ``closest_pair`` (``"E-W/obstacle 0"``, ``"O-S/A-E"``). Raises as ``clearance``.
    #[getter]
    fn closest_pair(&self) -> PyResult<Vec<String>> {
        Ok(self
            .clearances("closest_pair")?
            .iter()
            .map(|c| c.pair.to_string())
            .collect())
    }

    /// Sample times, s.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.row_column(py, |r| r.state.t, |s| s.t)
    }
    /// Redundancy angle per sample, rad, in (−π, π].
    #[getter]
    fn phi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.row_column(py, |r| r.phi, |s| s.phi)
    }
    /// Joints, (N, 7), rad.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if let Some(rows) = self.rows() {
            let q: Vec<[f64; 7]> = rows.iter().map(|r| r.joints).collect();
            return rows7(py, &q);
        }
        let s = &self.run.resolution.samples;
        let flat: Vec<f64> = s.iter().flat_map(|r| r.joints).collect();
        Ok(Array2::from_shape_vec((s.len(), 7), flat)
            .map_err(|e| value(e.to_string()))?
            .into_pyarray(py))
    }
    /// Joint velocities, (N, 7), rad/s: ``trajectory.csv``'s dq1..dq7 (q differentiated in
    /// the path time, mapped to t by the chain rule; retimed: q′(s)·ṡ of the time law).
    #[getter]
    fn dq<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if let Some(rows) = self.rows() {
            let dq: Vec<[f64; 7]> = rows.iter().map(|r| r.dq).collect();
            return rows7(py, &dq);
        }
        rows7(py, &self.run.derivatives.velocities)
    }
    /// Joint accelerations, (N, 7), rad/s²: ``trajectory.csv``'s ddq1..ddq7.
    #[getter]
    fn ddq<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if let Some(rows) = self.rows() {
            let ddq: Vec<[f64; 7]> = rows.iter().map(|r| r.ddq).collect();
            return rows7(py, &ddq);
        }
        rows7(py, &self.run.derivatives.accelerations)
    }
    /// The path time of each row, s (the path's own time τ; retimed: s of the time law).
    #[getter]
    fn s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        match self.rows() {
            Some(rows) => Array1::from_iter(rows.iter().map(|r| r.state.s)).into_pyarray(py),
            None => Array1::from_iter(self.run.samples.iter().map(|s| s.time_scale.tau))
                .into_pyarray(py),
        }
    }
    /// ds/dt of each row (the path speed ṡ; 1 under ``timing = "as_given"``).
    #[getter]
    fn sdot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        match self.rows() {
            Some(rows) => Array1::from_iter(rows.iter().map(|r| r.state.sdot)).into_pyarray(py),
            None => Array1::from_iter(self.run.samples.iter().map(|s| s.time_scale.rate))
                .into_pyarray(py),
        }
    }
    /// d²s/dt² of each row, 1/s.
    #[getter]
    fn sddot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        match self.rows() {
            Some(rows) => Array1::from_iter(rows.iter().map(|r| r.state.sddot)).into_pyarray(py),
            None => Array1::from_iter(self.run.samples.iter().map(|s| s.time_scale.acceleration))
                .into_pyarray(py),
        }
    }
    /// The planned TCP poses in the world, (N, 4, 4): the samples of the path (resampled
    /// rows: the path at each row's path time ``s``).
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let resampled = self.run.timed.as_ref().filter(|t| t.rate_hz.is_some());
        let poses: Vec<redres::Pose> = match resampled {
            Some(t) => t
                .rows
                .iter()
                .map(|r| self.plan.trajectory.evaluate(r.state.s).map(|x| x.pose))
                .collect::<Result<_, _>>()
                .map_err(BindError::from)?,
            None => self.run.samples.iter().map(|s| s.pose).collect(),
        };
        let flat: Vec<f64> = poses.iter().flat_map(crate::convert::pose_matrix).collect();
        Ok(Array3::from_shape_vec((poses.len(), 4, 4), flat)
            .map_err(|e| value(e.to_string()))?
            .into_pyarray(py))
    }
    /// ω per sample, mm³.
    #[getter]
    fn manipulability<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.row_column(py, |r| r.manipulability, |s| s.manipulability)
    }
    /// λ = 1/(ω+1) per sample.
    #[getter]
    fn singular_index<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.row_column(
            py,
            |r| redres::jacobian::singular_index(r.manipulability),
            |s| s.singular_index,
        )
    }
    /// σ_min(J) per sample.
    #[getter]
    fn sigma_min<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.sample_column(py, "sigma_min", |s| s.sigma_min)
    }
    /// |p_FK − p_planned| per sample, mm.
    #[getter]
    fn pos_err<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.row_column(py, |r| r.pos_err, |s| s.pos_err)
    }
    /// Rotation error per sample, rad.
    #[getter]
    fn rot_err<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.row_column(py, |r| r.rot_err, |s| s.rot_err)
    }
    /// Distance in phi to the nearest predicted singular phi of the branch, rad.
    #[getter]
    fn singular_distance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        self.sample_column(py, "singular_distance", |s| s.singular_distance)
    }
    /// The branch used, (g1, g2, g3).
    #[getter]
    fn branch(&self) -> (i8, i8, i8) {
        crate::convert::branch_tuple(self.run.resolution.branch)
    }
    /// Wall time of sampling + resolving, s.
    #[getter]
    fn seconds(&self) -> f64 {
        self.run.seconds
    }
    /// The arm of the config: its robot (base, tool, joint conventions, limits and, on a
    /// calibrated robot, the true chain), in whose joints ``q`` is.
    #[getter]
    fn arm(&self) -> crate::arm::PyArm {
        crate::arm::PyArm::of_plan(&self.plan)
    }
    /// The dict of ``summary.json`` (method, branch, status, costs, verification,
    /// settings), parsed from the bytes ``save(dir, figures=False)`` writes.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let files = redres::plan::output_files(&self.plan, &self.run, Vec::new())
            .map_err(BindError::from)?;
        let Some((_, bytes)) = files.iter().find(|(name, _)| name == "summary.json") else {
            return Err(value("summary: the library wrote no summary.json").into());
        };
        let text = String::from_utf8_lossy(bytes).into_owned();
        py.import("json")?.call_method1("loads", (text,))
    }
    /// retime(*, max_joint_speed, max_joint_acceleration, max_tcp_speed=None, max_tcp_angular_speed=None, start_path_speed=None, end_path_speed=None, rate_hz=None) -> Plan
    ///
    /// A new plan: this one's resolved path (phi and the joints at every sample kept) with
    /// its fastest timing within the limits, as ``trajectory.timing = "time_optimal"``
    /// gives it (TOPP-RA on a C² joint spline through the samples).
    ///
    /// - ``max_joint_speed`` (rad/s), ``max_joint_acceleration`` (rad/s²): required, one
    ///   number or 7 (a sequence or numpy array; ``inf`` = no limit), each > 0;
    /// - ``max_tcp_speed`` (mm/s), ``max_tcp_angular_speed`` (rad/s): optional TCP limits;
    /// - ``start_path_speed``, ``end_path_speed``: ṡ at the ends (default 0: at rest);
    /// - ``rate_hz``: rows at this rate instead of one per sample, each the exact IK at the
    ///   interpolated phi.
    ///
    /// The keys are those of a config file (``[constraints]``, ``[trajectory]``,
    /// ``[output]``), checked by the library as a file's are; an error
    /// (``redres.RedresError``) names the config key. The GIL is released while it runs.
    ///
    /// >>> import numpy as np, redres
    /// >>> p = redres.plan(kind="linear", waypoints=[[30, 20, 10, 0, 0.6, 0.4],
    /// ...                 [30, 10, 10, 0.6, 0.4, 1.2]], samples=21, count=360)
    /// >>> r = p.retime(max_joint_speed=0.5, max_joint_acceleration=[1.0] * 7)
    /// >>> len(r), r.summary["trajectory"]["timing"], bool(abs(r.dq).max() <= 0.5 * (1 + 1e-6))
    /// (21, 'time_optimal', True)
    /// >>> bool(r.summary["time_optimal"]["duration"] == r.t[-1] - r.t[0]), r.dq[0].tolist() == [0.0] * 7
    /// (True, True)
    /// >>> p.retime(max_joint_speed=0.5)
    /// Traceback (most recent call last):
    /// ...
    /// redres.RedresError: config constraints.max_joint_acceleration: missing: ...
    #[pyo3(signature = (*, max_joint_speed=None, max_joint_acceleration=None, max_tcp_speed=None,
        max_tcp_angular_speed=None, start_path_speed=None, end_path_speed=None, rate_hz=None,
        **other))]
    #[allow(clippy::too_many_arguments)]
    fn retime(
        &self,
        py: Python<'_>,
        max_joint_speed: Option<&Bound<'_, PyAny>>,
        max_joint_acceleration: Option<&Bound<'_, PyAny>>,
        max_tcp_speed: Option<&Bound<'_, PyAny>>,
        max_tcp_angular_speed: Option<&Bound<'_, PyAny>>,
        start_path_speed: Option<&Bound<'_, PyAny>>,
        end_path_speed: Option<&Bound<'_, PyAny>>,
        rate_hz: Option<&Bound<'_, PyAny>>,
        other: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyPlan> {
        let mut keys = toml::Table::new();
        // Another keyword is named by the library's check (a placeholder when it is None).
        for (k, v) in other.into_iter().flat_map(|d| d.iter()) {
            let k: String = k.extract()?;
            let v = if v.is_none() {
                toml::Value::String("None".into())
            } else {
                crate::config::to_toml(&v, &k)?
            };
            keys.insert(k, v);
        }
        for (k, v) in [
            ("max_joint_speed", max_joint_speed),
            ("max_joint_acceleration", max_joint_acceleration),
            ("max_tcp_speed", max_tcp_speed),
            ("max_tcp_angular_speed", max_tcp_angular_speed),
            ("start_path_speed", start_path_speed),
            ("end_path_speed", end_path_speed),
            ("rate_hz", rate_hz),
        ] {
            if let Some(v) = v.filter(|v| !v.is_none()) {
                keys.insert(k.into(), crate::config::to_toml(v, k)?);
            }
        }
        let (settings, rate) = redres::config::retime_settings(&keys).map_err(BindError::from)?;
        let (plan, run) = py
            .detach(|| redres::plan::retime(&self.plan, &self.run, settings, rate))
            .map_err(BindError::from)?;
        Ok(PyPlan { plan, run })
    }
    /// csv() -> str: the text of ``trajectory.csv``.
    fn csv(&self) -> String {
        redres::plan::trajectory_csv(&self.run)
    }
    /// save(dir=None, *, figures=None) -> list of str
    ///
    /// Write ``trajectory.csv``, ``summary.json`` and (if the config's ``output.figures``
    /// or ``figures`` says so) the figures into ``dir`` (default: the config's
    /// ``output.dir``), atomically, exactly as ``redres plan`` does. Returns the paths
    /// written.
    #[pyo3(signature = (dir=None, *, figures=None))]
    fn save(
        &self,
        py: Python<'_>,
        dir: Option<PathBuf>,
        figures: Option<bool>,
    ) -> PyResult<Vec<String>> {
        let dir = dir.unwrap_or_else(|| self.plan.output.dir.clone());
        let figures = figures.unwrap_or(self.plan.output.figures);
        let written = py
            .detach(|| {
                let figures = if figures { self.figures()? } else { Vec::new() };
                redres::plan::write_outputs(&dir, &self.plan, &self.run, figures)
            })
            .map_err(BindError::from)?;
        Ok(written
            .into_iter()
            .map(|p| p.display().to_string())
            .collect())
    }
    fn __len__(&self) -> usize {
        self.rows()
            .map_or(self.run.resolution.samples.len(), <[_]>::len)
    }
    fn __repr__(&self) -> String {
        let r = &self.run.resolution;
        let timed = self.run.timed.as_ref().map_or(String::new(), |t| {
            format!(
                ", time-optimal: {:.3} s in {} rows",
                t.retimed.duration(),
                t.rows.len()
            )
        });
        format!(
            "redres.Plan({} samples, method {}, branch {}, {:.3} s{timed})",
            r.samples.len(),
            r.method().as_str(),
            r.branch,
            self.run.seconds
        )
    }
}
