//! `redres.plan_toml` and the `Plan` result: `RawConfig::parse` + `validate`, then
//! `plan::run`, with the GIL released (`redres.plan` and `redres.Config` are in
//! [`crate::config`]).

use crate::error::{value, BindError};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use redres::config::{Plan, RawConfig};
use redres::plan::PlanResult;
use redres::resolver::ResolvedSample;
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
        let knots: Vec<f64> = p.trajectory.waypoints().iter().map(|w| w.t).collect();
        redres::plot::figures::figure_files(
            &p.output.name,
            &p.robot,
            &self.run.samples,
            &self.run.resolution,
            &knots,
        )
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
    /// Sample times, s.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |s| s.t)
    }
    /// Redundancy angle per sample, rad, in (−π, π].
    #[getter]
    fn phi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |s| s.phi)
    }
    /// Joints, (N, 7), rad.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = &self.run.resolution.samples;
        let flat: Vec<f64> = s.iter().flat_map(|r| r.joints).collect();
        Ok(Array2::from_shape_vec((s.len(), 7), flat)
            .map_err(|e| value(e.to_string()))?
            .into_pyarray(py))
    }
    /// Joint velocities, (N, 7), rad/s: ``trajectory.csv``'s dq1..dq7 (q differentiated in
    /// the path time, mapped to t by the chain rule).
    #[getter]
    fn dq<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows7(py, &self.run.derivatives.velocities)
    }
    /// Joint accelerations, (N, 7), rad/s²: ``trajectory.csv``'s ddq1..ddq7.
    #[getter]
    fn ddq<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows7(py, &self.run.derivatives.accelerations)
    }
    /// The planned TCP poses in the world, (N, 4, 4): the samples of the path.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let flat: Vec<f64> = self
            .run
            .samples
            .iter()
            .flat_map(|s| crate::convert::pose_matrix(&s.pose))
            .collect();
        Ok(Array3::from_shape_vec((self.run.samples.len(), 4, 4), flat)
            .map_err(|e| value(e.to_string()))?
            .into_pyarray(py))
    }
    /// ω per sample, mm³.
    #[getter]
    fn manipulability<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |s| s.manipulability)
    }
    /// λ = 1/(ω+1) per sample.
    #[getter]
    fn singular_index<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |s| s.singular_index)
    }
    /// σ_min(J) per sample.
    #[getter]
    fn sigma_min<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |s| s.sigma_min)
    }
    /// |p_FK − p_planned| per sample, mm.
    #[getter]
    fn pos_err<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |s| s.pos_err)
    }
    /// Rotation error per sample, rad.
    #[getter]
    fn rot_err<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |s| s.rot_err)
    }
    /// Distance in phi to the nearest predicted singular phi of the branch, rad.
    #[getter]
    fn singular_distance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.column(py, |s| s.singular_distance)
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
    /// The arm of the config.
    #[getter]
    fn arm(&self) -> crate::arm::PyArm {
        crate::arm::PyArm::from_arm(&self.plan.robot.model_arm())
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
        self.run.resolution.samples.len()
    }
    fn __repr__(&self) -> String {
        let r = &self.run.resolution;
        format!(
            "redres.Plan({} samples, method {}, branch {}, {:.3} s)",
            r.samples.len(),
            r.method().as_str(),
            r.branch,
            self.run.seconds
        )
    }
}
