//! numpy in and out: inputs of any real dtype (or nested sequences) become contiguous `f64`
//! buffers with their shape checked; outputs are new numpy arrays that own their data.

use crate::errors::{Input, input};
use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3};
use numpy::ndarray::{ArrayView, IxDyn};
use numpy::{
    PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods,
    ToPyArray,
};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// A real-valued input array, copied out of Python.
#[derive(Debug, Clone)]
pub(crate) struct Floats {
    /// The array's shape.
    pub(crate) shape: Vec<usize>,
    /// Its values in C order.
    pub(crate) data: Vec<f64>,
}

/// `(3,)`, `(4, 4)`: a shape as numpy prints it.
pub(crate) fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|n| n.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// The values of a float64 array, contiguous or not.
fn copy_f64(array: &Bound<'_, PyArrayDyn<f64>>, name: &str) -> PyResult<Floats> {
    // Contiguous: one copy under the GIL, without rust-numpy's borrow bookkeeping.
    if let Ok(data) = array.to_vec() {
        return Ok(Floats {
            shape: array.shape().to_vec(),
            data,
        });
    }
    let readonly = array
        .try_readonly()
        .map_err(|e| input(Input::Value, format!("{name}: {e}")))?;
    let shape = readonly.shape().to_vec();
    let data = match readonly.as_slice() {
        Ok(slice) => slice.to_vec(),
        Err(_) => readonly.as_array().iter().copied().collect(),
    };
    Ok(Floats { shape, data })
}

/// Any array-like as `f64`: float64 arrays directly; other arrays and sequences through
/// `numpy.asarray`, accepted when their dtype is an integer or floating type.
pub(crate) fn floats(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Floats> {
    if let Ok(array) = obj.cast::<PyArrayDyn<f64>>() {
        return copy_f64(array, name);
    }
    let py = obj.py();
    let asarray = ASARRAY.import(py, "numpy", "asarray")?;
    let array = asarray.call1((obj,)).map_err(|e| {
        input(
            Input::Shape,
            format!("{name} is not a regular array of numbers: {e}"),
        )
    })?;
    let untyped = array.cast::<PyUntypedArray>()?;
    let dtype = untyped.dtype();
    if !matches!(dtype.kind(), b'f' | b'i' | b'u') {
        return Err(input(
            Input::DType,
            format!("{name} must hold real numbers, got dtype {}", dtype.str()?),
        ));
    }
    let converted = array.call_method1("astype", ("float64",))?;
    copy_f64(converted.cast::<PyArrayDyn<f64>>()?, name)
}

fn wrong_shape(name: &str, expected: &str, got: &[usize]) -> PyErr {
    input(
        Input::Shape,
        format!("{name} must have shape {expected}, got {}", shape_text(got)),
    )
}

/// A vector of `n` values.
pub(crate) fn vector(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    let f = floats(obj, name)?;
    if f.shape != [n] {
        return Err(wrong_shape(name, &format!("({n},)"), &f.shape));
    }
    Ok(f.data)
}

/// A vector of any length.
pub(crate) fn any_vector(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let f = floats(obj, name)?;
    if f.shape.len() != 1 {
        return Err(wrong_shape(name, "(n,)", &f.shape));
    }
    Ok(f.data)
}

/// An `(N, cols)` matrix: its rows and its values, row after row.
pub(crate) fn rows(obj: &Bound<'_, PyAny>, name: &str, cols: usize) -> PyResult<(usize, Vec<f64>)> {
    let f = floats(obj, name)?;
    match f.shape[..] {
        [n, c] if c == cols => Ok((n, f.data)),
        _ => Err(wrong_shape(name, &format!("(N, {cols})"), &f.shape)),
    }
}

/// A scalar that must be finite and positive (a tolerance, a duration).
pub(crate) fn positive(value: f64, name: &str) -> PyResult<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(input(
            Input::Value,
            format!("{name} must be a positive finite number, got {value}"),
        ))
    }
}

/// A homogeneous 4 x 4 transform from 16 values in C order. The last row must be
/// (0, 0, 0, 1); the rotation block is checked by the caller's crate (IK checks it is a
/// rotation).
pub(crate) fn pose_from(values: &[f64], name: &str) -> PyResult<IsometryMatrix3<f64>> {
    let last = &values[12..16];
    if last != [0.0, 0.0, 0.0, 1.0] {
        return Err(input(
            Input::Value,
            format!("{name}: the last row of a pose must be [0, 0, 0, 1], got {last:?}"),
        ));
    }
    let r = Matrix3::new(
        values[0], values[1], values[2], values[4], values[5], values[6], values[8], values[9],
        values[10],
    );
    let t = Translation3::new(values[3], values[7], values[11]);
    Ok(IsometryMatrix3::from_parts(
        t,
        Rotation3::from_matrix_unchecked(r),
    ))
}

/// One `(4, 4)` pose or a stack `(N, 4, 4)` of them.
pub(crate) fn poses(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<IsometryMatrix3<f64>>> {
    let f = floats(obj, name)?;
    match f.shape[..] {
        [4, 4] | [_, 4, 4] => f
            .data
            .chunks_exact(16)
            .enumerate()
            .map(|(i, m)| pose_from(m, &format!("{name}[{i}]")))
            .collect(),
        _ => Err(wrong_shape(name, "(4, 4) or (N, 4, 4)", &f.shape)),
    }
}

/// Writes `pose` as 16 values of a 4 x 4 matrix in C order.
pub(crate) fn write_pose(pose: &IsometryMatrix3<f64>, out: &mut [f64]) {
    let r = pose.rotation.matrix();
    let t = pose.translation.vector;
    for i in 0..3 {
        out[4 * i] = r[(i, 0)];
        out[4 * i + 1] = r[(i, 1)];
        out[4 * i + 2] = r[(i, 2)];
        out[4 * i + 3] = t[i];
    }
    out[12..16].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
}

/// A new array of `shape` owning `data`.
pub(crate) fn array<'py, T: numpy::Element>(
    py: Python<'py>,
    shape: &[usize],
    data: Vec<T>,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    // A copy into a plain numpy array: cheaper for small arrays than handing numpy the
    // Rust allocation (which needs a capsule object as the array's base).
    let view = ArrayView::from_shape(IxDyn(shape), &data)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(view.to_pyarray(py))
}
