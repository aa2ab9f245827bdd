//! Python objects ↔ redres values: numbers in, numpy arrays out.
//!
//! Inputs: any array-like of real numbers (lists, tuples, numpy arrays of any integer or
//! float dtype, any strides, read-only or not) is read as float64. Anything else — strings,
//! objects, complex numbers, booleans — is a `TypeError`; a wrong shape is a `RedresError`.
//! Nothing is ever truncated or clamped.

use crate::error::{value, BindError, BindResult};
use nalgebra::{Matrix3, Vector3};
use numpy::npyffi::flags::NPY_ARRAY_ALIGNED;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::intern;
use pyo3::prelude::*;
use redres::{Branch, Joints, Pose};

/// Tolerance on the bottom row of a homogeneous transform: `[0, 0, 0, 1]` within this
/// (the same tolerance as the orthonormality of its rotation).
pub const BOTTOM_ROW_TOLERANCE: f64 = redres::pose::ROTATION_TOLERANCE;

/// The numbers of an array-like, copied in C order, with its shape.
pub struct Numbers {
    /// numpy's shape.
    pub shape: Vec<usize>,
    /// The values in C order.
    pub data: Vec<f64>,
}

/// Copy a float64 array (any strides) out of numpy.
///
/// `to_vec` copies without numpy-crate borrow tracking (safe while the GIL is held: no
/// Rust code writes the array meanwhile), which is most of the per-call cost otherwise.
fn copy_out(a: &Bound<'_, PyArrayDyn<f64>>) -> PyResult<Numbers> {
    let py = a.py();
    let shape = a.shape().to_vec();
    // `to_vec` copies in memory order, which is C order only for a C-contiguous array
    // (a Fortran-ordered one is "contiguous" too), and reads f64 values, which must be
    // aligned: anything else gets an aligned C copy by numpy.
    // SAFETY: `as_array_ptr` is a live PyArrayObject while `a` is (GIL held).
    let aligned = unsafe { (*a.as_array_ptr()).flags } & NPY_ARRAY_ALIGNED != 0;
    let data = if a.is_c_contiguous() && aligned {
        a.to_vec().map_err(|e| value(e.to_string()))?
    } else {
        // ndarray.copy(): C order, aligned, the same shape (0-d stays 0-d).
        let c = a.call_method0(intern!(py, "copy"))?;
        c.cast_into::<PyArrayDyn<f64>>()?
            .to_vec()
            .map_err(|e| value(e.to_string()))?
    };
    Ok(Numbers { shape, data })
}

/// Read `obj` as float64 numbers: numpy arrays of any real dtype, byte order and strides,
/// and nested sequences of numbers.
pub fn f64_array(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Numbers> {
    let py = obj.py();
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return copy_out(a);
    }
    let type_name = || {
        obj.get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| "?".into())
    };
    let np = py.import(intern!(py, "numpy"))?;
    let arr = np
        .call_method1(intern!(py, "asarray"), (obj,))
        .map_err(|e| {
            BindError::Type(format!(
                "{what}: expected an array of real numbers, got {}: {e}",
                type_name()
            ))
        })?;
    let kind: String = arr
        .getattr(intern!(py, "dtype"))?
        .getattr(intern!(py, "kind"))?
        .extract()?;
    // i, u: integers; f: floats. b (bool), c (complex), O, U, S, M, m, V are refused: their
    // conversion to float would be a silent reinterpretation.
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        let dtype = arr.getattr(intern!(py, "dtype"))?.str()?.to_string();
        return Err(BindError::Type(format!(
            "{what}: expected real numbers, got {} with dtype {dtype}",
            type_name()
        ))
        .into());
    }
    let f = np.call_method1(
        intern!(py, "asarray"),
        (arr, intern!(py, "float64"), intern!(py, "C")),
    )?;
    copy_out(&f.cast_into::<PyArrayDyn<f64>>()?)
}

/// Fixed-size rows of a C-ordered slice whose length is a multiple of `N`.
fn rows_of<const N: usize>(s: &[f64]) -> Vec<[f64; N]> {
    s.chunks_exact(N)
        .map(|c| {
            let mut r = [0.0; N];
            r.copy_from_slice(c);
            r
        })
        .collect()
}

fn shape_str(shape: &[usize]) -> String {
    let parts: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
    if parts.len() == 1 {
        format!("({},)", parts[0])
    } else {
        format!("({})", parts.join(", "))
    }
}

/// Joint vectors: one `(7,)` or a batch `(N, 7)`, copied row by row (`batch` tells which).
pub struct JointRows {
    /// The rows, each 7 angles (not yet checked for finiteness).
    pub rows: Vec<[f64; 7]>,
    /// True for `(N, 7)` input.
    pub batch: bool,
}

/// Read joint vectors of shape `(7,)` or `(N, 7)`.
pub fn joint_rows(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<JointRows> {
    let a = f64_array(obj, what)?;
    let batch = match a.shape.as_slice() {
        [7] => false,
        [_, 7] => true,
        s => {
            return Err(value(format!(
                "{what}: expected shape (7,) or (N, 7), got {}",
                shape_str(s)
            ))
            .into())
        }
    };
    Ok(JointRows {
        rows: rows_of::<7>(&a.data),
        batch,
    })
}

/// Checked joints from one row.
pub fn joints(q: &[f64; 7]) -> BindResult<Joints> {
    Ok(Joints::try_new(*q)?)
}

/// One pose as given: a 4×4 homogeneous transform (row-major) or `[x, y, z, roll, pitch,
/// yaw]`. Plain data, so that batches can be checked and solved without the GIL.
#[derive(Debug, Clone, Copy)]
pub enum PoseRow {
    /// Row-major 4×4 transform.
    Matrix([f64; 16]),
    /// x, y, z (mm), roll, pitch, yaw (rad).
    Xyzrpy([f64; 6]),
}

impl PoseRow {
    /// The checked pose: finite numbers, bottom row `[0, 0, 0, 1]`, a proper rotation.
    pub fn to_pose(self) -> BindResult<Pose> {
        match self {
            PoseRow::Xyzrpy(v) => Ok(Pose::from_xyz_rpy(v)?),
            PoseRow::Matrix(m) => {
                if let Some(i) = m.iter().position(|x| !x.is_finite()) {
                    return Err(value(format!(
                        "T[{}, {}] is not finite ({})",
                        i / 4,
                        i % 4,
                        m[i]
                    )));
                }
                let bottom = [m[12], m[13], m[14], m[15] - 1.0];
                // All finite here (checked above).
                if bottom.iter().any(|d| d.abs() > BOTTOM_ROW_TOLERANCE) {
                    return Err(value(format!(
                        "T: bottom row must be [0, 0, 0, 1] (within {BOTTOM_ROW_TOLERANCE:.0e}), got [{}, {}, {}, {}]",
                        m[12], m[13], m[14], m[15]
                    )));
                }
                let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
                Ok(Pose::try_from_matrix(r, Vector3::new(m[3], m[7], m[11]))?)
            }
        }
    }
}

/// Poses: one `(4, 4)` or `(6,)`, or a batch `(N, 4, 4)` or `(N, 6)`.
pub struct PoseRows {
    /// The rows as given (checked later, per row).
    pub rows: Vec<PoseRow>,
    /// True for batch input.
    pub batch: bool,
}

/// Read poses of shape `(4, 4)`, `(6,)`, `(N, 4, 4)` or `(N, 6)`.
pub fn pose_rows(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<PoseRows> {
    let a = f64_array(obj, what)?;
    let (matrix, batch) = match a.shape.as_slice() {
        [4, 4] => (true, false),
        [6] => (false, false),
        [_, 4, 4] => (true, true),
        [_, 6] => (false, true),
        s => {
            return Err(value(format!(
                "{what}: expected shape (4, 4) or (6,) (one pose), or (N, 4, 4) or (N, 6), got {}",
                shape_str(s)
            ))
            .into())
        }
    };
    let s = &a.data;
    let rows = if matrix {
        rows_of::<16>(s).into_iter().map(PoseRow::Matrix).collect()
    } else {
        rows_of::<6>(s).into_iter().map(PoseRow::Xyzrpy).collect()
    };
    Ok(PoseRows { rows, batch })
}

/// One pose (a single `(4, 4)` or `(6,)`).
pub fn one_pose(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Pose> {
    let p = pose_rows(obj, what)?;
    match (p.batch, p.rows.first()) {
        (false, Some(row)) => Ok(row.to_pose().map_err(|e| e.at(what))?),
        _ => Err(value(format!(
            "{what}: expected one pose, shape (4, 4) or (6,), got a batch of {}",
            p.rows.len()
        ))
        .into()),
    }
}

/// Row-major homogeneous transform of a pose (translation = W, mm).
pub fn pose_matrix(p: &Pose) -> [f64; 16] {
    let r = p.rotation();
    let t = p.position();
    [
        r[(0, 0)],
        r[(0, 1)],
        r[(0, 2)],
        t.x,
        r[(1, 0)],
        r[(1, 1)],
        r[(1, 2)],
        t.y,
        r[(2, 0)],
        r[(2, 1)],
        r[(2, 2)],
        t.z,
        0.0,
        0.0,
        0.0,
        1.0,
    ]
}

/// A branch from `(g1, g2, g3)`, each ±1; `None` is `(1, 1, 1)`.
pub fn branch(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Branch> {
    let Some(obj) = obj else {
        return Ok(Branch::ALL[0]);
    };
    // Fast path: a tuple of three ints (the common spelling).
    if let Ok((a, b, c)) = obj.extract::<(i64, i64, i64)>() {
        return Ok(Branch::from_ints([a, b, c]).ok_or_else(|| {
            value(format!(
                "branch: each sign must be 1 or -1, got ({a}, {b}, {c})"
            ))
        })?);
    }
    let v: Vec<i64> = obj.extract().map_err(|_| {
        BindError::Type(format!(
            "branch: expected three integers (g1, g2, g3), each 1 or -1, got {}",
            obj.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })?;
    let arr: [i64; 3] = v.as_slice().try_into().map_err(|_| {
        value(format!(
            "branch: expected 3 signs (g1, g2, g3), got {} numbers",
            v.len()
        ))
    })?;
    Ok(Branch::from_ints(arr).ok_or_else(|| {
        value(format!(
            "branch: each sign must be 1 or -1, got ({}, {}, {})",
            arr[0], arr[1], arr[2]
        ))
    })?)
}

/// `(g1, g2, g3)` as a Python tuple of ints.
pub fn branch_tuple(b: Branch) -> (i8, i8, i8) {
    let [a, c, d] = b.to_ints();
    (a, c, d)
}

/// A finite float: `phi` and other scalars. Python ints, floats and numpy scalars are
/// accepted; NaN/inf are left to the library, which names them.
pub fn scalar(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(BindError::Type(format!("{what}: expected a real number, got bool")).into());
    }
    obj.extract::<f64>().map_err(|_| {
        BindError::Type(format!(
            "{what}: expected a real number, got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
        .into()
    })
}
