//! `Arm.ik`, `Arm.ik_all`, `Arm.ik_batch`: the library's `Robot::ik` / `Robot::ik_all`
//! on converted poses, one solve per row, batches in parallel (rayon) without the GIL.

use super::{build::seven, rows7};
use crate::convert::{
    branch as parse_branch, f64_array, joints, one_pose, pose_rows, scalar, PoseRow,
};
use crate::error::{value, BindError, BindResult};
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;
use rayon::prelude::*;
use redres::robot::{Limits, Robot, RobotError, RobotIkSolution};
use redres::{Branch, JointLimit, Joints};

/// `ik_batch`'s result: joints (N, 7) and ok (N,).
pub type BatchOut<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<bool>>);

/// A solution whose joints all fit their limits, or the error naming the first that does
/// not.
fn within_limits(robot: &Robot, sol: RobotIkSolution) -> BindResult<[f64; 7]> {
    match sol.limits {
        Limits::Within => Ok(sol.joints.to_array()),
        Limits::Outside { joint } => {
            let l = robot.limits()[joint - 1].unwrap_or(JointLimit::FREE);
            Err(RobotError::OutsideLimits {
                joint,
                value: sol.joints.to_array()[joint - 1],
                min: l.min(),
                max: l.max(),
            }
            .into())
        }
    }
}

/// One IK solve from plain data: what `ik` and every row of `ik_batch` run.
fn solve_row(
    robot: &Robot,
    pose: &PoseRow,
    phi: f64,
    br: Branch,
    seed: Option<&Joints>,
) -> BindResult<[f64; 7]> {
    let pose = pose.to_pose()?;
    let sol = robot.ik(&pose, phi, br, seed)?;
    within_limits(robot, sol)
}

/// A seed for IK: 7 angles, rad.
fn seed_of(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Joints>> {
    match obj.filter(|o| !o.is_none()) {
        None => Ok(None),
        Some(o) => Ok(Some(joints(&seven(o, "seed")?).map_err(|e| e.at("seed"))?)),
    }
}

/// `Arm.ik`.
pub fn ik<'py>(
    robot: &Robot,
    py: Python<'py>,
    pose: &Bound<'py, PyAny>,
    phi: &Bound<'py, PyAny>,
    branch: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let rows = pose_rows(pose, "T")?;
    let br = parse_branch(branch)?;
    let phi = scalar(phi, "phi")?;
    let seed = seed_of(seed)?;
    match (rows.batch, rows.rows.first()) {
        (false, Some(row)) => {
            let q = solve_row(robot, row, phi, br, seed.as_ref())?;
            Ok(PyArray1::from_slice(py, &q))
        }
        _ => Err(value(format!(
            "T: ik takes one pose, (4, 4) or (6,); use ik_batch for {} poses",
            rows.rows.len()
        ))
        .into()),
    }
}

/// `Arm.ik_all`.
pub fn ik_all<'py>(
    robot: &Robot,
    py: Python<'py>,
    pose: &Bound<'py, PyAny>,
    phi: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let pose = one_pose(pose, "T")?;
    let phi = scalar(phi, "phi")?;
    let seed = seed_of(seed)?;
    let sols = robot
        .ik_all(&pose, phi, seed.as_ref())
        .map_err(BindError::from)?;
    rows7(
        py,
        sols.iter()
            .flat_map(|s| within_limits(robot, *s).unwrap_or([f64::NAN; 7]))
            .collect(),
    )
}

/// `Arm.ik_batch`.
pub fn ik_batch<'py>(
    robot: &Robot,
    py: Python<'py>,
    poses: &Bound<'py, PyAny>,
    phis: &Bound<'py, PyAny>,
    branch: Option<&Bound<'py, PyAny>>,
) -> PyResult<BatchOut<'py>> {
    let rows = pose_rows(poses, "Ts")?;
    if !rows.batch {
        return Err(value(
            "Ts: ik_batch takes a batch of poses, (N, 4, 4) or (N, 6); use ik for one pose",
        )
        .into());
    }
    let br = parse_branch(branch)?;
    let n = rows.rows.len();
    let phi_arr = f64_array(phis, "phis")?;
    let phis: Vec<f64> = match (phi_arr.shape.as_slice(), phi_arr.data.as_slice()) {
        ([], [one]) => vec![*one; n],
        ([m], all) if *m == n => all.to_vec(),
        (s, _) => {
            return Err(value(format!(
                "phis: expected shape ({n},) to match Ts, or one number, got {s:?}"
            ))
            .into())
        }
    };
    let (q, ok) = py.detach(move || {
        let mut q = vec![f64::NAN; n * 7];
        let mut ok = vec![false; n];
        q.par_chunks_mut(7)
            .zip(ok.par_iter_mut())
            .zip(rows.rows.par_iter().zip(phis.par_iter()))
            .for_each(|((qrow, okv), (pose, &phi))| {
                if let Ok(sol) = solve_row(robot, pose, phi, br, None) {
                    qrow.copy_from_slice(&sol);
                    *okv = true;
                }
            });
        (q, ok)
    });
    Ok((rows7(py, q)?, Array1::from(ok).into_pyarray(py)))
}
