//! `Arm.feasible_phi`, `Arm.singular_phis`, `Arm.singular_set`: the library's
//! `ik::feasible_phi` and `singularity::predict` on the wrist pose of a TCP pose.

use crate::convert::{branch_tuple, one_pose};
use crate::error::BindError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use redres::robot::Robot;
use redres::{ik, singularity, Pose};

/// The wrist pose (frame {7} in frame {0}) of a TCP pose in the world.
fn wrist_of(robot: &Robot, obj: &Bound<'_, PyAny>) -> PyResult<Pose> {
    let tcp = one_pose(obj, "T")?;
    Ok(robot.wrist_pose(&tcp))
}

/// `Arm.feasible_phi`.
pub fn feasible_phi(robot: &Robot, pose: &Bound<'_, PyAny>) -> PyResult<Vec<(f64, f64)>> {
    let wrist = wrist_of(robot, pose)?;
    let f = ik::feasible_phi(robot.arm(), &wrist).map_err(BindError::from)?;
    Ok(f.intervals().into_iter().map(|[a, b]| (a, b)).collect())
}

/// `Arm.singular_phis`.
pub fn singular_phis<'py>(
    robot: &Robot,
    py: Python<'py>,
    pose: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyList>> {
    let wrist = wrist_of(robot, pose)?;
    let set = singularity::predict(robot.arm(), &wrist).map_err(BindError::from)?;
    singular_list(py, &set)
}

/// `Arm.singular_set`.
pub fn singular_set<'py>(
    robot: &Robot,
    py: Python<'py>,
    pose: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let wrist = wrist_of(robot, pose)?;
    let set = singularity::predict(robot.arm(), &wrist).map_err(BindError::from)?;
    let d = PyDict::new(py);
    d.set_item("singular_phis", singular_list(py, &set)?)?;
    let pc: Vec<u8> = set.pose_conditions.iter().map(|k| k.number()).collect();
    d.set_item("pose_conditions", pc)?;
    Ok(d)
}

/// The predicted singular φ as a list of dicts.
fn singular_list<'py>(
    py: Python<'py>,
    set: &singularity::SingularSet,
) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for s in &set.singular_phis {
        let d = PyDict::new(py);
        d.set_item("phi", s.phi)?;
        d.set_item("condition", s.condition.number())?;
        d.set_item("type", s.singularity_type().as_str())?;
        let brs: Vec<(i8, i8, i8)> = s.branches.iter().map(branch_tuple).collect();
        d.set_item("branches", brs)?;
        out.append(d)?;
    }
    Ok(out)
}
