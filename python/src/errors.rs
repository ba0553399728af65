//! The `reach.ReachError` hierarchy: one exception class per crate error (same message), and
//! the binding's own input errors, which also derive from `ValueError` / `TypeError` so
//! generic Python code that catches those keeps working.

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

pyo3::create_exception!(
    reach,
    ReachError,
    PyException,
    "Base class of every error reach raises."
);
pyo3::create_exception!(
    reach,
    KinematicsError,
    ReachError,
    "A kinematics error (reach-kinematics' `KinematicsError`): a bad URDF, a joint vector of the wrong length or with NaN."
);
pyo3::create_exception!(
    reach,
    IkError,
    ReachError,
    "An inverse-kinematics error (reach-ik's `IkError`): an invalid target, seed or option."
);
pyo3::create_exception!(
    reach,
    CollisionError,
    ReachError,
    "A collision error (reach-collision's `CollisionError`): a bad shape, scene or geometry."
);
pyo3::create_exception!(
    reach,
    PlanError,
    ReachError,
    "A planning error (reach-planning's `PlanError`): invalid start or goal, timeout, no path."
);

static INPUT_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static SHAPE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static DTYPE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The binding's own errors, raised before any Rust code runs.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Input {
    /// A value out of its domain (an unknown planner name, a pose whose last row is wrong).
    Value,
    /// An array of the wrong shape.
    Shape,
    /// An array whose dtype is not a real number type.
    DType,
}

/// Builds `class name(*bases)` with a docstring, the way a `class` statement would.
fn new_class<'py>(
    py: Python<'py>,
    name: &str,
    bases: Bound<'py, PyTuple>,
    doc: &str,
) -> PyResult<Py<PyType>> {
    let namespace = PyDict::new(py);
    namespace.set_item("__doc__", doc)?;
    namespace.set_item("__module__", "reach")?;
    let class = py.get_type::<PyType>().call1((name, bases, namespace))?;
    Ok(class.cast_into::<PyType>()?.unbind())
}

/// The class of an input error.
pub(crate) fn input_class(py: Python<'_>, kind: Input) -> PyResult<Bound<'_, PyType>> {
    let input = INPUT_ERROR.get_or_try_init(py, || {
        let bases = PyTuple::new(
            py,
            [
                py.get_type::<ReachError>(),
                py.get_type::<pyo3::exceptions::PyValueError>(),
            ],
        )?;
        new_class(
            py,
            "InputError",
            bases,
            "Bad input caught by the bindings: also a ValueError.",
        )
    })?;
    let class = match kind {
        Input::Value => input,
        Input::Shape => SHAPE_ERROR.get_or_try_init(py, || {
            let bases = PyTuple::new(py, [input.bind(py).clone()])?;
            new_class(
                py,
                "ShapeError",
                bases,
                "An array of the wrong shape: also a ValueError.",
            )
        })?,
        Input::DType => DTYPE_ERROR.get_or_try_init(py, || {
            let bases = PyTuple::new(
                py,
                [
                    py.get_type::<ReachError>(),
                    py.get_type::<pyo3::exceptions::PyTypeError>(),
                ],
            )?;
            new_class(
                py,
                "DTypeError",
                bases,
                "An array or value that is not made of real numbers: also a TypeError.",
            )
        })?,
    };
    Ok(class.bind(py).clone())
}

/// An input error of `kind` with `message`.
pub(crate) fn input(kind: Input, message: impl Into<String>) -> PyErr {
    let message = message.into();
    Python::attach(|py| match input_class(py, kind) {
        Ok(class) => PyErr::from_type(class, message),
        Err(e) => e,
    })
}

/// Converts the crates' errors into their Python classes, keeping the message.
pub(crate) trait IntoPyErr {
    /// The Python exception.
    fn into_py_err(self) -> PyErr;
}

impl IntoPyErr for reach_kinematics::KinematicsError {
    fn into_py_err(self) -> PyErr {
        KinematicsError::new_err(self.to_string())
    }
}

impl IntoPyErr for reach_ik::IkError {
    fn into_py_err(self) -> PyErr {
        IkError::new_err(self.to_string())
    }
}

impl IntoPyErr for reach_collision::CollisionError {
    fn into_py_err(self) -> PyErr {
        CollisionError::new_err(self.to_string())
    }
}

impl IntoPyErr for reach_planning::PlanError {
    fn into_py_err(self) -> PyErr {
        PlanError::new_err(self.to_string())
    }
}

/// `result.map_err(IntoPyErr::into_py_err)`, shorter.
pub(crate) trait OrRaise<T> {
    /// The value, or the error as its Python exception.
    fn or_raise(self) -> PyResult<T>;
}

impl<T, E: IntoPyErr> OrRaise<T> for Result<T, E> {
    fn or_raise(self) -> PyResult<T> {
        self.map_err(IntoPyErr::into_py_err)
    }
}

/// Registers the classes on the module.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ReachError", py.get_type::<ReachError>())?;
    m.add("KinematicsError", py.get_type::<KinematicsError>())?;
    m.add("IkError", py.get_type::<IkError>())?;
    m.add("CollisionError", py.get_type::<CollisionError>())?;
    m.add("PlanError", py.get_type::<PlanError>())?;
    m.add("InputError", input_class(py, Input::Value)?)?;
    m.add("ShapeError", input_class(py, Input::Shape)?)?;
    m.add("DTypeError", input_class(py, Input::DType)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use pyo3::exceptions::{PyTypeError, PyValueError};

    #[test]
    fn classes_and_messages() {
        Python::attach(|py| {
            let shape = input_class(py, Input::Shape).unwrap();
            assert!(shape.is_subclass_of::<PyValueError>().unwrap());
            assert!(shape.is_subclass_of::<ReachError>().unwrap());
            let dtype = input_class(py, Input::DType).unwrap();
            assert!(dtype.is_subclass_of::<PyTypeError>().unwrap());
            assert!(!dtype.is_subclass_of::<PyValueError>().unwrap());

            let rust = reach_kinematics::KinematicsError::WrongLength {
                expected: 7,
                got: 3,
            };
            let message = rust.to_string();
            let err = Err::<(), _>(rust).or_raise().unwrap_err();
            assert!(err.is_instance_of::<KinematicsError>(py));
            assert!(err.is_instance_of::<ReachError>(py));
            assert_eq!(err.value(py).str().unwrap().to_string(), message);
            let err = input(Input::Shape, "q must have shape (7,), got (3,)");
            assert!(err.is_instance_of::<PyValueError>(py));
        });
    }
}
