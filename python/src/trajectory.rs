//! `reach.Trajectory`: a path timed at velocity and acceleration limits (reach-planning's
//! trapezoidal profiles), sampled into arrays.

use crate::arrays::{any_vector, array, floats, positive, rows, shape_text};
use crate::errors::{Input, OrRaise, input};
use numpy::{PyArray1, PyArrayDyn};
use pyo3::prelude::*;
use reach_planning::Path;

/// Most samples one call returns (keeps a tiny `dt` from exhausting memory).
const MAX_SAMPLES: usize = 10_000_000;

/// A path timed under per-joint velocity and acceleration limits.
#[pyclass(module = "reach", frozen)]
#[derive(Debug)]
pub(crate) struct Trajectory {
    inner: reach_planning::Trajectory,
}

type Samples<'py> = (
    Bound<'py, PyArrayDyn<f64>>,
    Bound<'py, PyArrayDyn<f64>>,
    Bound<'py, PyArrayDyn<f64>>,
);

impl Trajectory {
    /// Positions, velocities and accelerations at `times`, each `(len, dof)` (or `(dof,)`
    /// for one scalar time when `scalar`).
    fn samples<'py>(&self, py: Python<'py>, times: &[f64], scalar: bool) -> PyResult<Samples<'py>> {
        let dof = self.inner.dof();
        let mut out = [Vec::new(), Vec::new(), Vec::new()];
        for o in &mut out {
            o.reserve(times.len() * dof);
        }
        for &t in times {
            let p = self.inner.sample(t);
            out[0].extend_from_slice(&p.position);
            out[1].extend_from_slice(&p.velocity);
            out[2].extend_from_slice(&p.acceleration);
        }
        let shape: Vec<usize> = if scalar {
            vec![dof]
        } else {
            vec![times.len(), dof]
        };
        let [q, v, a] = out;
        Ok((
            array(py, &shape, q)?,
            array(py, &shape, v)?,
            array(py, &shape, a)?,
        ))
    }
}

#[pymethods]
impl Trajectory {
    /// Times `path` (N, dof) under `max_velocity` and `max_acceleration` (dof,) each: a
    /// trapezoidal (or triangular) profile per segment, at rest at every waypoint.
    #[new]
    fn py_new(
        path: &Bound<'_, PyAny>,
        max_velocity: &Bound<'_, PyAny>,
        max_acceleration: &Bound<'_, PyAny>,
    ) -> PyResult<Trajectory> {
        let f = floats(path, "path")?;
        let [_, dof] = f.shape[..] else {
            return Err(input(
                Input::Shape,
                format!(
                    "path must have shape (N, dof), got {}",
                    shape_text(&f.shape)
                ),
            ));
        };
        let _ = rows(path, "path", dof)?;
        let path = Path::from_flat(dof, f.data).or_raise()?;
        let v = any_vector(max_velocity, "max_velocity")?;
        let a = any_vector(max_acceleration, "max_acceleration")?;
        Ok(Trajectory {
            inner: reach_planning::Trajectory::new(&path, &v, &a).or_raise()?,
        })
    }

    /// Total duration (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// The waypoints timed (collinear ones merged): (M, dof).
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let w = self.inner.waypoints();
        array(py, &[w.len(), w.dof()], w.as_flat().to_vec())
    }

    /// The time at which each waypoint is reached (s): (M,).
    #[getter]
    fn waypoint_times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.waypoint_times())
    }

    /// `(positions, velocities, accelerations)` at `t`: a time (arrays of shape (dof,)) or
    /// an array of times (shape (T, dof)). Times are clamped to [0, duration].
    fn sample<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyResult<Samples<'py>> {
        let f = floats(t, "t")?;
        if f.data.iter().any(|t| !t.is_finite()) {
            return Err(input(Input::Value, "t: times must be finite"));
        }
        match f.shape.len() {
            0 => self.samples(py, &f.data, true),
            1 => self.samples(py, &f.data, false),
            _ => Err(input(
                Input::Shape,
                format!(
                    "t must be a number or have shape (T,), got {}",
                    shape_text(&f.shape)
                ),
            )),
        }
    }

    /// Samples every `dt` seconds from 0 to the end (the end included):
    /// `(times, positions, velocities, accelerations)`, times (T,), the others (T, dof).
    #[allow(clippy::type_complexity)]
    fn sample_uniform<'py>(
        &self,
        py: Python<'py>,
        dt: f64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
        Bound<'py, PyArrayDyn<f64>>,
    )> {
        let dt = positive(dt, "dt")?;
        let duration = self.inner.duration();
        let steps = (duration / dt).ceil();
        if steps >= MAX_SAMPLES as f64 {
            return Err(input(
                Input::Value,
                format!("dt = {dt} s gives more than {MAX_SAMPLES} samples"),
            ));
        }
        let steps = steps as usize;
        let times: Vec<f64> = (0..=steps).map(|k| (k as f64 * dt).min(duration)).collect();
        let (q, v, a) = self.samples(py, &times, false)?;
        Ok((PyArray1::from_vec(py, times), q, v, a))
    }

    fn __repr__(&self) -> String {
        format!(
            "Trajectory(dof={}, duration={:.4} s, waypoints={})",
            self.inner.dof(),
            self.inner.duration(),
            self.inner.waypoints().len()
        )
    }
}
