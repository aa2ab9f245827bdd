//! The fast paths of `ik`, `ik_all` and `ik_batch`: a C-contiguous float64 numpy array is
//! read with one `memcpy` (no per-element extraction, no intermediate `Vec`s), results
//! are written straight into a numpy array — a fresh one, or the caller's `out=` after
//! its dtype, shape, contiguity and writeability are checked (a wrong `out` is an error,
//! never a silent write of another shape).
//!
//! Anything else (lists, other dtypes, other strides, byte-swapped arrays) takes the
//! general path of [`crate::convert`], which gives the same numbers.

use crate::error::{value, BindError};
use numpy::npyffi::flags::{NPY_ARRAY_ALIGNED, NPY_ARRAY_WRITEABLE};
use numpy::{Element, PyArray, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyFloat;

/// A numpy float64 array that is C-contiguous (native byte order: numpy's `float64`
/// dtype check refuses a byte-swapped one), with its shape; `None` for anything else.
fn contiguous_f64<'a, 'py>(obj: &'a Bound<'py, PyAny>) -> Option<&'a Bound<'py, PyArrayDyn<f64>>> {
    let a = obj.cast::<PyArrayDyn<f64>>().ok()?;
    a.is_c_contiguous().then_some(a)
}

/// Copy the `N` numbers of a C-contiguous float64 array of exactly `shape` (`None` when
/// `obj` is not one).
pub fn exact<const N: usize>(obj: &Bound<'_, PyAny>, shape: &[usize]) -> Option<[f64; N]> {
    let a = contiguous_f64(obj)?;
    if a.shape() != shape || shape.iter().product::<usize>() != N {
        return None;
    }
    let mut out = [0.0; N];
    // SAFETY: the array is C-contiguous with N float64 elements (its shape was checked),
    // so its data pointer is valid for N * 8 bytes; the GIL is held and `a` keeps the
    // array alive, so no one frees or resizes it meanwhile. A byte copy does not need
    // the data to be aligned.
    unsafe {
        std::ptr::copy_nonoverlapping(
            a.data().cast::<u8>().cast_const(),
            out.as_mut_ptr().cast::<u8>(),
            N * std::mem::size_of::<f64>(),
        );
    }
    Some(out)
}

/// The data of a C-contiguous float64 array of shape `(n, inner...)`, copied in one go,
/// with `n` (`None` when `obj` is not one).
pub fn batch(obj: &Bound<'_, PyAny>, inner: &[usize]) -> Option<(usize, Vec<f64>)> {
    let a = contiguous_f64(obj)?;
    let shape = a.shape();
    let (&n, rest) = shape.split_first()?;
    if rest != inner {
        return None;
    }
    let len = n * inner.iter().product::<usize>();
    let mut data = vec![0.0; len];
    // SAFETY: as in `exact`: C-contiguous, `len` float64 elements, GIL held.
    unsafe {
        std::ptr::copy_nonoverlapping(
            a.data().cast::<u8>().cast_const(),
            data.as_mut_ptr().cast::<u8>(),
            len * std::mem::size_of::<f64>(),
        );
    }
    Some((n, data))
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
pub fn checked_out<'a, 'py, T: Element>(
    out: &'a Bound<'py, PyAny>,
    shape: &[usize],
    dtype: &str,
) -> PyResult<&'a Bound<'py, PyArrayDyn<T>>> {
    let want = shape_str(shape);
    let Ok(a) = out.cast::<PyArrayDyn<T>>() else {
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
/// product of `shape`).
pub fn new_f64<'py>(py: Python<'py>, shape: &[usize], data: &[f64]) -> Bound<'py, PyArrayDyn<f64>> {
    // SAFETY: `new` leaves the elements uninitialised; all of them are written at once
    // by `write` below before the array is handed out (f64 has no invalid bit patterns
    // and no destructor).
    let a = unsafe { PyArray::<f64, _>::new(py, shape, false) };
    write(&a, data);
    a
}

/// Write `data` into a C-contiguous, writeable float64 array of as many elements (one
/// made by [`new_f64`] or checked by [`checked_out`]).
pub fn write(a: &Bound<'_, PyArrayDyn<f64>>, data: &[f64]) {
    let n = a.len().min(data.len());
    // SAFETY: the array is C-contiguous and writeable with at least `n` elements; the
    // GIL is held, so no Python code reads or writes it meanwhile; `data` is Rust memory,
    // so the two do not overlap; a byte copy does not need alignment.
    unsafe {
        std::ptr::copy_nonoverlapping(
            data.as_ptr().cast::<u8>(),
            a.data().cast::<u8>(),
            n * std::mem::size_of::<f64>(),
        );
    }
}
