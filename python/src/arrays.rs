//! numpy in and out: inputs of any real dtype (or nested sequences) become contiguous `f64`
//! buffers with their shape checked; outputs are new numpy arrays that own their data.

use crate::errors::{Input, input};
use nalgebra::{
    Isometry3, IsometryMatrix3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3,
};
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
    // C-contiguous: one copy under the GIL, without rust-numpy's borrow bookkeeping. (Its
    // `to_vec` also copies Fortran-order arrays, in memory order: those take the path below.)
    if array.is_c_contiguous()
        && let Ok(data) = array.to_vec()
    {
        return Ok(Floats {
            shape: array.shape().to_vec(),
            data,
        });
    }
    let readonly = array
        .try_readonly()
        .map_err(|e| input(Input::Value, format!("{name}: {e}")))?;
    let shape = readonly.shape().to_vec();
    // Logical (C) order whatever the strides.
    let data = readonly.as_array().iter().copied().collect();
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

impl Floats {
    /// The array's shape.
    pub(crate) fn shape(&self) -> &[usize] {
        &self.shape
    }

    /// Its values in C order.
    pub(crate) fn values(&self) -> &[f64] {
        &self.data
    }
}

/// The values of a C-contiguous float64 array of exactly `shape`, copied without rust-numpy's
/// borrow bookkeeping (cheaper for a few values than borrowing), or `None` when `obj` is
/// anything else (the general path then converts or explains).
pub(crate) fn small_f64(obj: &Bound<'_, PyAny>, shape: &[usize]) -> Option<Vec<f64>> {
    let array = obj.cast::<PyArrayDyn<f64>>().ok()?;
    if array.shape() != shape || !array.is_c_contiguous() {
        return None;
    }
    array.to_vec().ok()
}

/// The `n` values of a contiguous float64 vector, copied into `out`, or `None`.
fn read_f64_vector(obj: &Bound<'_, PyAny>, out: &mut [f64]) -> Option<()> {
    let array = obj.cast::<numpy::PyArray1<f64>>().ok()?;
    if array.len() != out.len() || !array.is_c_contiguous() {
        return None;
    }
    out.copy_from_slice(&array.to_vec().ok()?);
    Some(())
}

/// The `out.len()` values of a vector, written into `out`.
pub(crate) fn vector_into(obj: &Bound<'_, PyAny>, name: &str, out: &mut [f64]) -> PyResult<()> {
    if read_f64_vector(obj, out).is_some() {
        return Ok(());
    }
    out.copy_from_slice(&vector(obj, name, out.len())?);
    Ok(())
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

/// An IK target from the 16 values of a 4 x 4 matrix (C order): the last row must be
/// (0, 0, 0, 1) (an input error otherwise) and the rotation block orthonormal (reach-ik's
/// `InvalidTarget` otherwise, with its message).
pub(crate) fn target_from(values: &[f64]) -> Result<Isometry3<f64>, TargetError> {
    let last = &values[12..16];
    if last != [0.0, 0.0, 0.0, 1.0] {
        return Err(TargetError::LastRow([last[0], last[1], last[2], last[3]]));
    }
    let r = Matrix3::new(
        values[0], values[1], values[2], values[4], values[5], values[6], values[8], values[9],
        values[10],
    );
    let t = Vector3::new(values[3], values[7], values[11]);
    let finite = r.iter().chain(t.iter()).all(|v| v.is_finite());
    // reach-ik's own test (`target_from_matrix`), whose conversion is nalgebra's iterative
    // `Rotation3::from_matrix` (microseconds from the identity); a rotation that passes it
    // is converted in closed form, and one that fails gets reach-ik's error.
    if finite
        && (r.transpose() * r - Matrix3::identity()).amax() <= ORTHONORMAL
        && r.determinant() > 0.0
    {
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        // Renormalised: the quaternion of a matrix 1e-6 off orthonormal is off unit too.
        let q = UnitQuaternion::new_normalize(q.into_inner());
        return Ok(Isometry3::from_parts(Translation3::from(t), q));
    }
    let pose =
        IsometryMatrix3::from_parts(Translation3::from(t), Rotation3::from_matrix_unchecked(r));
    match reach_ik::target_from_matrix(&pose) {
        Err(e) => Err(TargetError::Ik(e)),
        // Within reach-ik's tolerance after all (rounding at the threshold): its conversion.
        Ok(target) => Ok(target),
    }
}

/// reach-ik's orthonormality tolerance of a target's rotation (`|R^T R - I|`, max entry).
const ORTHONORMAL: f64 = 1e-6;

/// Why a 4 x 4 matrix is no IK target.
#[derive(Debug)]
pub(crate) enum TargetError {
    /// The last row, which is not (0, 0, 0, 1).
    LastRow([f64; 4]),
    /// reach-ik's verdict on the rotation block.
    Ik(reach_ik::IkError),
}

impl TargetError {
    /// The Python exception for the matrix called `name` (`target`, `targets[3]`); in a batch
    /// reach-ik's message is prefixed with the name too.
    pub(crate) fn into_py_err(self, name: &str, batch: bool) -> PyErr {
        match self {
            TargetError::LastRow(last) => input(
                Input::Value,
                format!("{name}: the last row of a pose must be [0, 0, 0, 1], got {last:?}"),
            ),
            TargetError::Ik(e) if batch => crate::errors::IkError::new_err(format!("{name}: {e}")),
            TargetError::Ik(e) => crate::errors::IntoPyErr::into_py_err(e),
        }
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

/// The error of a new output array that numpy did not lay out contiguously (it always does).
pub(crate) fn layout_error(e: numpy::AsSliceError) -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err(e.to_string())
}

#[cfg(test)]
mod tests {
    use super::{TargetError, target_from, write_pose};
    use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Unit, Vector3};
    use std::f64::consts::PI;

    fn values(pose: &IsometryMatrix3<f64>) -> [f64; 16] {
        let mut v = [0.0; 16];
        write_pose(pose, &mut v);
        v
    }

    fn pose(axis: Vector3<f64>, angle: f64) -> IsometryMatrix3<f64> {
        let r = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
        IsometryMatrix3::from_parts(Translation3::new(0.4, -0.2, 0.3), r)
    }

    /// The closed-form conversion gives reach-ik's target (its iterative conversion) for
    /// rotations of every kind: near the identity, half turns, about every axis.
    #[test]
    fn targets_are_reach_ik_s() {
        let axes = [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            Vector3::new(1.0, 1.0, 1.0),
            Vector3::new(-0.3, 0.8, 0.1),
        ];
        for axis in axes {
            for angle in [0.0, 1e-9, 0.3, 1.5, 2.5, PI - 1e-9, PI, -2.0] {
                let p = pose(axis, angle);
                let ours = target_from(&values(&p)).expect("a rotation");
                let theirs = reach_ik::target_from_matrix(&p).expect("a rotation");
                assert!(
                    ours.rotation.angle_to(&theirs.rotation) < 1e-12,
                    "{axis:?} {angle}"
                );
                assert_eq!(ours.translation, theirs.translation);
                assert!((ours.rotation.as_ref().norm() - 1.0).abs() < 1e-15);
            }
        }
    }

    /// Matrices reach-ik rejects get its error and message; a wrong last row is ours.
    #[test]
    fn invalid_targets_get_reach_ik_s_errors() {
        let good = pose(Vector3::z(), 0.7);
        let mut skewed = values(&good);
        skewed[1] += 0.01;
        let mut nan = values(&good);
        nan[3] = f64::NAN;
        let mut mirrored = values(&good);
        for v in &mut mirrored[8..11] {
            *v = -*v;
        }
        for bad in [skewed, nan, mirrored] {
            let m = |i: usize| bad[i];
            let matrix =
                nalgebra::Matrix3::new(m(0), m(1), m(2), m(4), m(5), m(6), m(8), m(9), m(10));
            let pose = IsometryMatrix3::from_parts(
                Translation3::new(m(3), m(7), m(11)),
                Rotation3::from_matrix_unchecked(matrix),
            );
            let expected = reach_ik::target_from_matrix(&pose).expect_err("invalid");
            match target_from(&bad) {
                Err(TargetError::Ik(e)) => assert_eq!(e.to_string(), expected.to_string()),
                other => panic!("{other:?}"),
            }
        }
        let mut bottom = values(&good);
        bottom[12] = 1.0;
        assert!(matches!(
            target_from(&bottom),
            Err(TargetError::LastRow([1.0, 0.0, 0.0, 1.0]))
        ));
    }
}
