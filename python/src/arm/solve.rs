//! `Arm.ik`, `Arm.ik_all`, `Arm.ik_batch`: the library's `Robot::ik` / `Robot::ik_all`
//! on converted poses, one solve per row, batches in parallel (rayon) without the GIL.

use super::{build::seven, fast};
use crate::convert::{
    branch as parse_branch, f64_array, joints, one_pose, pose_rows, scalar, PoseRow,
};
use crate::error::{value, BindResult};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use rayon::prelude::*;
use redres::robot::{Limits, Robot, RobotError, RobotIkSolution};
use redres::{Branch, JointLimit, Joints, Pose};
use std::borrow::Cow;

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
    if robot.is_calibrated() {
        return within_limits(robot, robot.ik(&pose, phi, br, seed)?);
    }
    // `Robot::ik` on an ideal arm (no true chain), its calls in its order (the same bits
    // and errors), without moving its `Result` of a solution through two more frames
    // (`memmove` and `Robot::ik` were ~6 % of a Python `Arm.ik` call in perf, 2026-12-25).
    let problem = robot.ik_problem(&pose)?;
    let sol = problem.solve(phi, br).map_err(RobotError::from)?;
    within_limits(robot, robot.user_solution(&sol, seed))
}

/// `Robot::ik_all` written into `q` (8 rows of 7, in the order of `Branch::ALL`; a row
/// whose joints do not all fit their limits is NaN); on an ideal arm with its calls in its
/// order (the same bits and errors) and each row written where it goes, without its
/// array of 8 solutions moved through the frames between (`memmove`, `try_map` and the
/// map's closure were ~20 % of a Python `Arm.ik_all` call in perf, 2026-12-25).
fn ik_all_into(
    robot: &Robot,
    pose: &Pose,
    phi: f64,
    seed: Option<&Joints>,
    q: &mut [f64; 56],
) -> BindResult<()> {
    let put = |rows: &mut [f64; 56], i: usize, s: RobotIkSolution| {
        if let (Ok(v), Some(row)) = (within_limits(robot, s), rows.chunks_exact_mut(7).nth(i)) {
            row.copy_from_slice(&v);
        }
    };
    if robot.is_calibrated() {
        for (i, s) in robot.ik_all(pose, phi, seed)?.into_iter().enumerate() {
            put(q, i, s);
        }
        return Ok(());
    }
    let problem = robot.ik_problem(pose)?;
    let sols = problem.solve_all(phi).map_err(RobotError::from)?;
    for (i, s) in sols.iter().enumerate() {
        put(q, i, robot.user_solution(s, seed));
    }
    Ok(())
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
        Some(o) => Ok(Some(fast::checked_out(o, shape)?)),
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
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    match out {
        Some(a) => {
            fast::write(a, data);
            Ok(a.clone())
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
    output(py, out, &[7], &q)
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
    let mut q = [f64::NAN; 56];
    ik_all_into(robot, &pose, phi, seed.as_ref(), &mut q)?;
    output(py, out, &[8, 7], &q)
}

/// The poses of a batch as flat numbers: `(n, matrix?, data)`, 16 or 6 numbers a pose;
/// an exact C-contiguous float64 array is borrowed, anything else converted.
fn batch_poses<'a>(poses: &'a Bound<'_, PyAny>) -> PyResult<(usize, bool, Cow<'a, [f64]>)> {
    if let Some((n, d)) = fast::batch(poses, &[4, 4]) {
        return Ok((n, true, Cow::Borrowed(d)));
    }
    if let Some((n, d)) = fast::batch(poses, &[6]) {
        return Ok((n, false, Cow::Borrowed(d)));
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
    Ok((n, matrix, Cow::Owned(d)))
}

/// The pose of one batch row: 16 numbers a matrix, 6 an xyzrpy (the only lengths
/// `batch_poses` gives; anything else would be a non-finite pose, refused by the solve).
fn row_of(c: &[f64]) -> PoseRow {
    match <[f64; 16]>::try_from(c) {
        Ok(m) => PoseRow::Matrix(m),
        Err(_) => PoseRow::Xyzrpy(<[f64; 6]>::try_from(c).unwrap_or([f64::NAN; 6])),
    }
}

/// Whether `d` shares memory with the `len` float64 at `p`.
fn overlaps(d: &[f64], p: *const f64, len: usize) -> bool {
    let (a0, a1) = (
        d.as_ptr() as usize,
        d.as_ptr() as usize + std::mem::size_of_val(d),
    );
    let b0 = p as usize;
    let b1 = b0 + len * std::mem::size_of::<f64>();
    a0 < b1 && b0 < a1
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
        // Uninitialised until the solve below writes every element of it.
        None => fast::new_uninit_f64(py, &[n, 7])?,
    };
    let ok = PyArray1::<bool>::zeros(py, n, false);
    let width = if matrix { 16 } else { 6 };
    if n == 0 {
        return Ok((q, ok));
    }
    // A caller's `out` that shares memory with a borrowed `Ts` (a view of its buffer)
    // would be written while it is read: read a copy then.
    let data = match data {
        Cow::Borrowed(d) if overlaps(d, q.data().cast_const(), n * 7) => Cow::Owned(d.to_vec()),
        d => d,
    };
    // SAFETY: `q` is C-contiguous with n * 7 float64 elements (fresh, or checked by
    // `checked_out`) and `ok` a fresh C-ordered array of n bools; both stay alive (the
    // Bounds are held) while the slices are used. `q` is written without the GIL: a
    // fresh array is not yet visible to Python; a caller's `out` must not be used by
    // another thread during the call (as with numpy's own `out=`). A borrowed `Ts` is
    // read without the GIL: it does not overlap `q` (checked above) and must not be
    // written by another thread during the call either (documented).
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
