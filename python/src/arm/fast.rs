//! The fast paths of `ik`, `ik_all` and `ik_batch`: an exact `numpy.ndarray` of native
//! float64, C-contiguous and aligned, is recognised by reading its `PyArrayObject` header
//! (type, dtype number, byte order, flags, shape: a few loads, no numpy-crate type check,
//! no dtype object made or compared) and read through its data pointer; results are
//! written straight into a numpy array made by one `PyArray_NewFromDescr` call with a
//! cached ndarray type and float64 dtype, or into the caller's `out=` after its dtype,
//! shape, contiguity and writeability are checked (a wrong `out` is an error, never a
//! silent write of another shape).
//!
//! Measured with `perf record` on a loop of `Arm.ik` (2026-12-25, the 2-core AMD VM): the
//! numpy crate's wrappers on this path (`is_type_of`, `get_dtype`, `PyArray_DescrFromType`,
//! `dtype`, `is_equiv_to`, `get_type_object`, `into_dimension`, `new_uninit`) were ~5 % of
//! a call's samples; with the header reads, numpy's own allocation is what is left.
//!
//! Anything else (lists, other dtypes, other strides, subclasses, byte-swapped or
//! unaligned arrays) takes the general path of [`crate::convert`], which gives the same
//! numbers and raises the same errors.

use crate::error::{value, BindError};
use numpy::npyffi::flags::{NPY_ARRAY_ALIGNED, NPY_ARRAY_C_CONTIGUOUS, NPY_ARRAY_WRITEABLE};
use numpy::npyffi::{npy_intp, NpyTypes, PyArrayObject, PyArray_Descr, NPY_TYPES, PY_ARRAY_API};
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyFloat;
use std::os::raw::c_int;

/// numpy's ndarray type and its native float64 dtype, looked up once per process (both
/// live as long as numpy, which is never unloaded once imported; the dtype reference is
/// kept for the process's life). Stored as addresses so that the cell is `Sync`.
struct NumpyPtrs {
    array_type: usize,
    f64_descr: usize,
}

static NUMPY: PyOnceLock<NumpyPtrs> = PyOnceLock::new();

fn numpy_ptrs(py: Python<'_>) -> PyResult<&'static NumpyPtrs> {
    NUMPY.get_or_try_init(py, || {
        // SAFETY: the numpy crate imports numpy's C API on first use (and panics, caught
        // by PyO3 at the call boundary, if numpy cannot be imported, as every numpy-crate
        // call of this module would); the type object is numpy's, alive while numpy is.
        let array_type = unsafe { PY_ARRAY_API.get_type_object(py, NpyTypes::PyArray_Type) };
        // SAFETY: as above; a new reference to numpy's builtin float64 descriptor, kept.
        let descr =
            unsafe { PY_ARRAY_API.PyArray_DescrFromType(py, NPY_TYPES::NPY_DOUBLE as c_int) };
        if array_type.is_null() || descr.is_null() {
            return Err(PyErr::take(py)
                .unwrap_or_else(|| BindError::Type("numpy's C API is unavailable".into()).into()));
        }
        Ok(NumpyPtrs {
            array_type: array_type as usize,
            f64_descr: descr as usize,
        })
    })
}

/// numpy's byte-order character of a native dtype: `=`, or the explicit one of this
/// machine (`<` on little-endian).
fn native_order(c: std::os::raw::c_char) -> bool {
    let c = c as u8;
    c == b'='
        || (cfg!(target_endian = "little") && c == b'<')
        || (cfg!(target_endian = "big") && c == b'>')
}

/// An exact `numpy.ndarray` (not a subclass) of native float64 whose flags include
/// `extra_flags` besides C-contiguous and aligned, with at least one dimension: its
/// header. `None` for anything else (then the general path decides).
fn raw_header(obj: &Bound<'_, PyAny>, extra_flags: c_int) -> Option<*mut PyArrayObject> {
    let np = numpy_ptrs(obj.py()).ok()?;
    let p = obj.as_ptr();
    // SAFETY: `obj` is a live object (GIL held): its `ob_type` is readable.
    if unsafe { pyo3::ffi::Py_TYPE(p) } as usize != np.array_type {
        return None;
    }
    let a = p.cast::<PyArrayObject>();
    // SAFETY: an object of exactly numpy's ndarray type is a `PyArrayObject`; its `descr`
    // is a live `PyArray_Descr` whose leading fields (`byteorder`, `type_num`) have this
    // layout in numpy 1.x and 2.x alike.
    let (nd, flags, descr) = unsafe { ((*a).nd, (*a).flags, &*(*a).descr) };
    let want = NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED | extra_flags;
    (nd >= 1
        && flags & want == want
        && descr.type_num == NPY_TYPES::NPY_DOUBLE as c_int
        && native_order(descr.byteorder))
    .then_some(a)
}

/// The shape of a header from [`raw_header`] equals `shape`.
fn shape_is(a: *mut PyArrayObject, shape: &[usize]) -> bool {
    // SAFETY: `a` is a live array header (from `raw_header`, GIL held) with `nd ≥ 1`, so
    // `dimensions` points to `nd` sizes.
    let dims = unsafe { std::slice::from_raw_parts((*a).dimensions, (*a).nd as usize) };
    dims.len() == shape.len() && dims.iter().zip(shape).all(|(&d, &s)| d as usize == s)
}

/// Copy the `N` numbers of an exact native float64 C-contiguous aligned array of exactly
/// `shape` (`None` when `obj` is not one).
pub fn exact<const N: usize>(obj: &Bound<'_, PyAny>, shape: &[usize]) -> Option<[f64; N]> {
    let a = raw_header(obj, 0)?;
    if !shape_is(a, shape) || shape.iter().product::<usize>() != N {
        return None;
    }
    let mut out = [0.0; N];
    // SAFETY: the array is C-contiguous and aligned with N float64 elements (its shape
    // was checked), so its data pointer is valid for N reads; the GIL is held and `obj`
    // keeps the array alive, so no one frees or resizes it meanwhile.
    unsafe {
        std::ptr::copy_nonoverlapping((*a).data.cast::<f64>().cast_const(), out.as_mut_ptr(), N);
    }
    Some(out)
}

/// The data of an exact native float64 C-contiguous aligned array of shape
/// `(n, inner...)`, borrowed (no copy), with `n` (`None` when `obj` is not one).
///
/// The slice is valid while `obj` is alive and nobody writes the array: callers that
/// release the GIL document that the input must not be written by another thread during
/// the call (as numpy's own GIL-free loops do).
pub fn batch<'a>(obj: &'a Bound<'_, PyAny>, inner: &[usize]) -> Option<(usize, &'a [f64])> {
    let a = raw_header(obj, 0)?;
    // SAFETY: a live header with nd ≥ 1 (see `shape_is`).
    let dims = unsafe { std::slice::from_raw_parts((*a).dimensions, (*a).nd as usize) };
    let (&n, rest) = dims.split_first()?;
    if rest.len() != inner.len() || rest.iter().zip(inner).any(|(&d, &s)| d as usize != s) {
        return None;
    }
    let n = usize::try_from(n).ok()?;
    let len = n.checked_mul(inner.iter().product::<usize>())?;
    if len == 0 {
        return Some((n, &[]));
    }
    // SAFETY: C-contiguous and aligned with `len` float64 elements (shape checked), alive
    // as long as `obj` (the returned borrow is tied to it), GIL held now.
    Some((n, unsafe {
        std::slice::from_raw_parts((*a).data.cast::<f64>().cast_const(), len)
    }))
}

/// A Python float (or numpy float64, its subclass) without the general checks.
pub fn float(obj: &Bound<'_, PyAny>) -> Option<f64> {
    obj.cast::<PyFloat>().ok().map(|f| f.value())
}

fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        s => {
            let parts: Vec<String> = s.iter().map(|x| x.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// The caller's `out` array, checked: a numpy array of `T`, exactly `shape`,
/// C-contiguous, writeable and aligned. A `TypeError` names a wrong type or dtype, a
/// `RedresError` a wrong shape, layout or a read-only array.
pub fn checked_out<'a, 'py>(
    out: &'a Bound<'py, PyAny>,
    shape: &[usize],
) -> PyResult<&'a Bound<'py, PyArrayDyn<f64>>> {
    // The common case (an exact ndarray, native float64, C-contiguous, aligned,
    // writeable, this shape) by its header; anything else is checked (and named) below.
    if let Some(h) = raw_header(out, NPY_ARRAY_WRITEABLE) {
        if shape_is(h, shape) {
            // SAFETY: an exact ndarray of native float64 (checked by `raw_header`).
            return Ok(unsafe { out.cast_unchecked::<PyArrayDyn<f64>>() });
        }
    }
    let dtype = "float64";
    let want = shape_str(shape);
    let Ok(a) = out.cast::<PyArrayDyn<f64>>() else {
        let got = match out.cast::<numpy::PyUntypedArray>() {
            Ok(u) => format!("an array of dtype {}", u.dtype()),
            Err(_) => out
                .get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_else(|_| "?".into()),
        };
        return Err(BindError::Type(format!(
            "out: expected a numpy {dtype} array of shape {want}, got {got}"
        ))
        .into());
    };
    if a.shape() != shape {
        return Err(value(format!(
            "out: expected shape {want}, got {}",
            shape_str(a.shape())
        ))
        .into());
    }
    if !a.is_c_contiguous() {
        return Err(value(format!(
            "out: must be C-contiguous (e.g. numpy.empty({want})), got strides {:?}",
            a.strides()
        ))
        .into());
    }
    // SAFETY: `as_array_ptr` is a live PyArrayObject while `a` is (GIL held).
    let flags = unsafe { (*a.as_array_ptr()).flags };
    if flags & NPY_ARRAY_WRITEABLE == 0 {
        return Err(value("out: the array is read-only").into());
    }
    if flags & NPY_ARRAY_ALIGNED == 0 {
        return Err(value("out: the array's data is not aligned for its dtype").into());
    }
    Ok(a)
}

/// A fresh C-ordered float64 array of `shape` holding `data` (whose length is the
/// product of `shape`): one `PyArray_NewFromDescr` with the cached type and dtype.
pub fn new_f64<'py>(
    py: Python<'py>,
    shape: &[usize],
    data: &[f64],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let a = new_uninit_f64(py, shape)?;
    write(&a, data);
    Ok(a)
}

/// A fresh C-ordered float64 array of `shape`, its elements not yet written: the caller
/// writes every one of them before handing it to Python (f64 has no invalid bit patterns
/// and no destructor, so reading one early would be a wrong number, not undefined
/// behaviour).
pub fn new_uninit_f64<'py>(
    py: Python<'py>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let np = numpy_ptrs(py)?;
    let mut dims = [0 as npy_intp; 3];
    let nd = shape.len();
    if nd > dims.len() {
        return Err(value(format!("new_uninit_f64: {nd} dimensions (at most 3)")).into());
    }
    for (d, &s) in dims.iter_mut().zip(shape) {
        *d = npy_intp::try_from(s).map_err(|_| value(format!("array size {s} too large")))?;
    }
    let descr = np.f64_descr as *mut PyArray_Descr;
    // SAFETY: `descr` is numpy's live float64 descriptor (kept by `NUMPY`);
    // `PyArray_NewFromDescr` steals one reference to it, given here. The type is
    // numpy's ndarray, `dims` holds `nd` sizes; null strides and data make numpy
    // allocate a C-ordered buffer. A null result is a raised Python error.
    unsafe {
        pyo3::ffi::Py_INCREF(descr.cast());
        let p = PY_ARRAY_API.PyArray_NewFromDescr(
            py,
            np.array_type as *mut pyo3::ffi::PyTypeObject,
            descr,
            nd as c_int,
            dims.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            0,
            std::ptr::null_mut(),
        );
        Ok(Bound::from_owned_ptr_or_err(py, p)?.cast_into_unchecked::<PyArrayDyn<f64>>())
    }
}

/// Write `data` into a C-contiguous, writeable float64 array of as many elements (one
/// made by [`new_f64`] or checked by [`checked_out`]).
pub fn write(a: &Bound<'_, PyArrayDyn<f64>>, data: &[f64]) {
    let n = a.len().min(data.len());
    // SAFETY: the array is C-contiguous, aligned and writeable with at least `n` float64
    // elements; the GIL is held, so no Python code reads or writes it meanwhile; `data`
    // is Rust memory, so the two do not overlap.
    unsafe { std::ptr::copy_nonoverlapping(data.as_ptr(), a.data(), n) };
}
