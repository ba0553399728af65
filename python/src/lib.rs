//! Python bindings of reach (the `reach` module): kinematics, inverse kinematics, collision
//! checking and planning over numpy arrays. Built into a wheel by maturin (`python/build.sh`);
//! see `python/README.md` for the Python API and `python/reach.pyi` for its types.
//!
//! Every method checks its input before any Rust code sees it (shapes, dtypes) and turns each
//! crate error into its Python class with the same message, so no panic reaches Python. The
//! models are immutable and shared; scratch buffers and solvers sit behind mutexes, taken
//! with `try_lock` and replaced by fresh ones when another thread holds them, so the batch
//! calls can release the GIL.

mod arrays;
mod collision;
mod errors;
mod robot;
mod scratch;
mod trajectory;

use pyo3::prelude::*;

/// The `reach` module.
#[pymodule]
fn reach(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<robot::IkReport>()?;
    m.add_class::<collision::Scene>()?;
    m.add_class::<collision::CollisionChecker>()?;
    m.add_class::<trajectory::Trajectory>()?;
    Ok(())
}
