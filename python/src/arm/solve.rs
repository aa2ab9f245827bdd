//! `Arm.ik`, `Arm.ik_all`, `Arm.ik_batch`: the library's `Robot::ik` / `Robot::ik_all`
//! on converted poses, one solve per row, batches in parallel (rayon) without the GIL.

use super::{build::seven, fast};
use crate::convert::{
    branch as parse_branch, f64_array, joints, one_pose, pose_rows, scalar, PoseRow,
};
use crate::error::{value, BindError, BindResult};
use numpy::{PyArray, PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use rayon::prelude::*;
use redres::robot::{Limits, Robot, RobotError, RobotIkSolution};
use redres::{Branch, JointLimit, Joints};

/// `ik_batch`'s result: joints (N, 7) and ok (N,).
pub type BatchOut<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArray1<bool>>);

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

/// One pose (unchecked): a C-contiguous float64 (4, 4) array read directly, anything else
/// through the general conversion (the same numbers, or the error for a bad shape); `Err`
/// with the number of poses for a batch.
fn pose_row(pose: &Bound<'_, PyAny>) -> PyResult<Result<PoseRow, usize>> {
    if let Some(m) = fast::exact::<16>(pose, &[4, 4]) {
        return Ok(Ok(PoseRow::Matrix(m)));
    }
    let rows = pose_rows(pose, "T")?;
    Ok(match (rows.batch, rows.rows.first()) {
        (false, Some(row)) => Ok(*row),
        _ => Err(rows.rows.len()),
    })
}

/// The caller's `out` (`None` when not given), checked before any work.
fn out_of<'a, 'py>(
    out: Option<&'a Bound<'py, PyAny>>,
    shape: &[usize],
) -> PyResult<Option<&'a Bound<'py, PyArrayDyn<f64>>>> {
    match out.filter(|o| !o.is_none()) {
        Some(o) => Ok(Some(fast::checked_out::<f64>(o, shape, "float64")?)),
        None => Ok(None),
    }
}

/// `phi`: a Python float directly, anything else through [`scalar`].
fn phi_of(phi: &Bound<'_, PyAny>) -> PyResult<f64> {
    match fast::float(phi) {
        Some(v) => Ok(v),
        None => scalar(phi, "phi"),
    }
}

/// The array to return: the caller's checked `out` filled with `data`, or a fresh one.
fn output<'py>(
    py: Python<'py>,
    out: Option<&Bound<'py, PyArrayDyn<f64>>>,
    shape: &[usize],
    data: &[f64],
) -> Bound<'py, PyArrayDyn<f64>> {
    match out {
        Some(a) => {
            fast::write(a, data);
            a.clone()
        }
        None => fast::new_f64(py, shape, data),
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
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let row = pose_row(pose)?;
    let br = parse_branch(branch)?;
    let phi = phi_of(phi)?;
    let seed = seed_of(seed)?;
    let row = row.map_err(|n| {
        value(format!(
            "T: ik takes one pose, (4, 4) or (6,); use ik_batch for {n} poses"
        ))
    })?;
    // A wrong `out` is refused before the solve, whatever the solve gives.
    let out = out_of(out, &[7])?;
    let q = solve_row(robot, &row, phi, br, seed.as_ref())?;
    Ok(output(py, out, &[7], &q))
}

/// `Arm.ik_all`.
pub fn ik_all<'py>(
    robot: &Robot,
    py: Python<'py>,
    pose: &Bound<'py, PyAny>,
    phi: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let pose = match fast::exact::<16>(pose, &[4, 4]) {
        Some(m) => PoseRow::Matrix(m).to_pose().map_err(|e| e.at("T"))?,
        None => one_pose(pose, "T")?,
    };
    let phi = phi_of(phi)?;
    let seed = seed_of(seed)?;
    let out = out_of(out, &[8, 7])?;
    let sols = robot
        .ik_all(&pose, phi, seed.as_ref())
        .map_err(BindError::from)?;
    let mut q = [f64::NAN; 56];
    for (row, s) in q.chunks_exact_mut(7).zip(sols.iter()) {
        if let Ok(v) = within_limits(robot, *s) {
            row.copy_from_slice(&v);
        }
    }
    Ok(output(py, out, &[8, 7], &q))
}

/// The poses of a batch as flat numbers: `(n, matrix?, data)`, 16 or 6 numbers a pose.
fn batch_poses(poses: &Bound<'_, PyAny>) -> PyResult<(usize, bool, Vec<f64>)> {
    if let Some((n, d)) = fast::batch(poses, &[4, 4]) {
        return Ok((n, true, d));
    }
    if let Some((n, d)) = fast::batch(poses, &[6]) {
        return Ok((n, false, d));
    }
    let rows = pose_rows(poses, "Ts")?;
    if !rows.batch {
        return Err(value(
            "Ts: ik_batch takes a batch of poses, (N, 4, 4) or (N, 6); use ik for one pose",
        )
        .into());
    }
    let n = rows.rows.len();
    let matrix = matches!(rows.rows.first(), Some(PoseRow::Matrix(_)) | None);
    let mut d = Vec::with_capacity(n * if matrix { 16 } else { 6 });
    for r in &rows.rows {
        match r {
            PoseRow::Matrix(m) => d.extend_from_slice(m),
            PoseRow::Xyzrpy(v) => d.extend_from_slice(v),
        }
    }
    Ok((n, matrix, d))
}

/// The pose of one batch row: 16 numbers a matrix, 6 an xyzrpy (the only lengths
/// `batch_poses` gives; anything else would be a non-finite pose, refused by the solve).
fn row_of(c: &[f64]) -> PoseRow {
    match <[f64; 16]>::try_from(c) {
        Ok(m) => PoseRow::Matrix(m),
        Err(_) => PoseRow::Xyzrpy(<[f64; 6]>::try_from(c).unwrap_or([f64::NAN; 6])),
    }
}

/// `Arm.ik_batch`.
pub fn ik_batch<'py>(
    robot: &Robot,
    py: Python<'py>,
    poses: &Bound<'py, PyAny>,
    phis: &Bound<'py, PyAny>,
    branch: Option<&Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyAny>>,
) -> PyResult<BatchOut<'py>> {
    let (n, matrix, data) = batch_poses(poses)?;
    let br = parse_branch(branch)?;
    let phis: Vec<f64> = match fast::float(phis) {
        Some(one) => vec![one; n],
        None => {
            let phi_arr = f64_array(phis, "phis")?;
            match (phi_arr.shape.as_slice(), phi_arr.data) {
                ([], one) if one.len() == 1 => vec![one[0]; n],
                ([m], all) if *m == n => all,
                (s, _) => {
                    return Err(value(format!(
                        "phis: expected shape ({n},) to match Ts, or one number, got {s:?}"
                    ))
                    .into())
                }
            }
        }
    };
    let q = match out_of(out, &[n, 7])? {
        Some(o) => o.clone(),
        // SAFETY: uninitialised until the solve below writes every element of it.
        None => unsafe { PyArray::<f64, _>::new(py, [n, 7].as_slice(), false) },
    };
    let ok = PyArray1::<bool>::zeros(py, n, false);
    let width = if matrix { 16 } else { 6 };
    if n == 0 {
        return Ok((q, ok));
    }
    // SAFETY: `q` is C-contiguous with n * 7 float64 elements (fresh, or checked by
    // `checked_out`) and `ok` a fresh C-ordered array of n bools; both stay alive (the
    // Bounds are held) while the slices are used. `q` is written without the GIL: a
    // fresh array is not yet visible to Python; a caller's `out` must not be used by
    // another thread during the call (as with numpy's own `out=`).
    let (qs, oks) = unsafe {
        (
            std::slice::from_raw_parts_mut(q.data(), n * 7),
            std::slice::from_raw_parts_mut(ok.data(), n),
        )
    };
    py.detach(move || {
        qs.par_chunks_mut(7)
            .zip(oks.par_iter_mut())
            .zip(data.par_chunks_exact(width).zip(phis.par_iter()))
            .for_each(|((qrow, okv), (c, &phi))| {
                match solve_row(robot, &row_of(c), phi, br, None) {
                    Ok(sol) => {
                        qrow.copy_from_slice(&sol);
                        *okv = true;
                    }
                    Err(_) => qrow.fill(f64::NAN),
                }
            });
    });
    Ok((q, ok))
}
