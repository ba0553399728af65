//! `reach.Robot`: a chain with its forward kinematics, Jacobian and IK.

use crate::arrays::{self, array, poses, positive, rows, vector};
use crate::errors::{IntoPyErr, OrRaise};
use crate::scratch::Scratch;
use nalgebra::{Isometry3, Matrix6xX};
use numpy::{PyArray1, PyArrayDyn};
use pyo3::prelude::*;
use reach_ik::{
    BatchSeeds, IkError, IkReport as RustReport, IkSolver, LevenbergMarquardt, LmOptions,
    PandaSolver, PandaSolverOptions, RestartOptions, Restarts, Tolerance, solve_batch,
    target_from_matrix,
};
use reach_kinematics::{Chain, ChainData, robots};
use std::sync::Arc;
use std::time::Duration;

/// The IK options a solver was built with.
#[derive(Clone, Copy, Debug, PartialEq)]
struct IkConfig {
    tolerance: Tolerance,
    /// Wall-time budget of one solve (s); `None` for none.
    timeout: Option<f64>,
}

impl IkConfig {
    fn new(tolerance: f64, angle_tolerance: Option<f64>, timeout: Option<f64>) -> PyResult<Self> {
        let position = positive(tolerance, "tolerance")?;
        let angle = positive(angle_tolerance.unwrap_or(tolerance), "angle_tolerance")?;
        // Capped so the conversion to a Duration cannot overflow (1e9 s is 30 years).
        let timeout = timeout
            .map(|t| positive(t, "timeout").map(|t| t.min(1e9)))
            .transpose()?;
        Ok(IkConfig {
            tolerance: Tolerance { position, angle },
            timeout,
        })
    }
}

/// The solver for a chain: the closed-form Panda solver when the chain is a Panda,
/// otherwise Levenberg-Marquardt with random restarts (reach-ik's `default_solver`, with
/// options).
#[derive(Clone, Debug)]
enum Solver {
    Panda(Box<PandaSolver>),
    Generic(Box<Restarts<LevenbergMarquardt>>),
}

impl Solver {
    fn build(chain: &Arc<Chain>, panda: bool, config: &IkConfig) -> Result<Solver, IkError> {
        let restarts = RestartOptions {
            time_budget: config.timeout.map(Duration::from_secs_f64),
            ..Default::default()
        };
        if panda {
            let options = PandaSolverOptions {
                tolerance: config.tolerance,
                restarts,
                ..Default::default()
            };
            return Ok(Solver::Panda(Box::new(PandaSolver::with_options(
                chain.clone(),
                options,
            )?)));
        }
        let lm = LmOptions {
            tolerance: config.tolerance,
            ..Default::default()
        };
        let lm = LevenbergMarquardt::with_options(chain.clone(), lm)?;
        Ok(Solver::Generic(Box::new(Restarts::new(lm, restarts)?)))
    }

    fn inner(&self) -> &dyn IkSolver {
        match self {
            Solver::Panda(s) => s.as_ref(),
            Solver::Generic(s) => s.as_ref(),
        }
    }

    fn inner_mut(&mut self) -> &mut dyn IkSolver {
        match self {
            Solver::Panda(s) => s.as_mut(),
            Solver::Generic(s) => s.as_mut(),
        }
    }
}

impl IkSolver for Solver {
    fn chain(&self) -> &Arc<Chain> {
        self.inner().chain()
    }
    fn lower_limits(&self) -> &[f64] {
        self.inner().lower_limits()
    }
    fn upper_limits(&self) -> &[f64] {
        self.inner().upper_limits()
    }
    fn set_limits(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), IkError> {
        self.inner_mut().set_limits(lower, upper)
    }
    fn tolerance(&self) -> Tolerance {
        self.inner().tolerance()
    }
    fn solve(
        &mut self,
        target: &Isometry3<f64>,
        seed: &[f64],
        q_out: &mut [f64],
    ) -> Result<RustReport, IkError> {
        self.inner_mut().solve(target, seed, q_out)
    }
}

/// What an IK solve reports: whether it converged, the iterations and restarts it used and
/// the final position (m) and angle (rad) errors.
#[pyclass(module = "reach", frozen, get_all)]
#[derive(Clone, Debug)]
pub(crate) struct IkReport {
    success: bool,
    iterations: usize,
    restarts: usize,
    position_error: f64,
    angle_error: f64,
}

#[pymethods]
impl IkReport {
    fn __repr__(&self) -> String {
        format!(
            "IkReport(success={}, iterations={}, restarts={}, position_error={:e}, angle_error={:e})",
            if self.success { "True" } else { "False" },
            self.iterations,
            self.restarts,
            self.position_error,
            self.angle_error
        )
    }

    fn __bool__(&self) -> bool {
        self.success
    }
}

impl IkReport {
    /// The report of a solve, or `None` for an error other than not converging.
    fn from_result(result: &Result<RustReport, IkError>) -> Option<IkReport> {
        match result {
            Ok(r) => Some(IkReport {
                success: true,
                iterations: r.iterations,
                restarts: r.restarts,
                position_error: r.position_error,
                angle_error: r.angle_error,
            }),
            Err(IkError::NotConverged {
                iterations,
                position_error,
                angle_error,
            }) => Some(IkReport {
                success: false,
                iterations: *iterations,
                restarts: 0,
                position_error: *position_error,
                angle_error: *angle_error,
            }),
            Err(_) => None,
        }
    }
}

/// A serial chain (from a URDF or the built-in Panda) with its forward kinematics,
/// Jacobian and inverse kinematics.
#[pyclass(module = "reach", frozen)]
#[derive(Debug)]
pub(crate) struct Robot {
    pub(crate) chain: Arc<Chain>,
    /// Whether reach-ik's closed-form Panda solver accepts the chain.
    pub(crate) panda: bool,
    data: Scratch<ChainData>,
    solver: Scratch<Option<(IkConfig, Solver)>>,
}

impl Robot {
    pub(crate) fn new(chain: Chain) -> Robot {
        let chain = Arc::new(chain);
        Robot {
            panda: PandaSolver::new(chain.clone()).is_ok(),
            data: Scratch::new(chain.new_data()),
            solver: Scratch::new(None),
            chain,
        }
    }

    /// Runs `f` on a solver built with `config` (the cached one when its options match).
    fn with_solver<R>(
        &self,
        config: IkConfig,
        f: impl FnOnce(&mut Solver) -> PyResult<R>,
    ) -> PyResult<R> {
        self.solver.with(
            || None,
            |cached| {
                if cached.as_ref().map(|(c, _)| *c) != Some(config) {
                    let solver = Solver::build(&self.chain, self.panda, &config).or_raise()?;
                    *cached = Some((config, solver));
                }
                match cached {
                    Some((_, solver)) => f(solver),
                    None => Err(pyo3::exceptions::PyRuntimeError::new_err("no IK solver")),
                }
            },
        )
    }

    fn seed(&self, seed: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<f64>> {
        match seed {
            Some(s) => vector(s, "seed", self.chain.dof()),
            None => Ok(self.chain.mid_limits()),
        }
    }

    fn target(pose: &nalgebra::IsometryMatrix3<f64>) -> PyResult<Isometry3<f64>> {
        target_from_matrix(pose).or_raise()
    }

    fn limits(&self, pick: impl Fn(&reach_kinematics::JointLimits) -> Option<f64>) -> Vec<f64> {
        let joints = self.chain.joints();
        joints
            .iter()
            .map(|j| pick(j.limits()).unwrap_or(f64::INFINITY))
            .collect()
    }
}

#[pymethods]
impl Robot {
    /// The chain from `base` to `tip` of the URDF file at `path`.
    #[staticmethod]
    fn from_urdf(path: std::path::PathBuf, base: &str, tip: &str) -> PyResult<Robot> {
        let chain = Chain::from_urdf_file(&path, base, tip).or_raise()?;
        Ok(Robot::new(chain))
    }

    /// The chain from `base` to `tip` of a URDF given as text.
    #[staticmethod]
    fn from_urdf_string(urdf: &str, base: &str, tip: &str) -> PyResult<Robot> {
        let chain = Chain::from_urdf_str(urdf, base, tip).or_raise()?;
        Ok(Robot::new(chain))
    }

    /// The Franka Panda (Franka's URDF, tool point 0.103 m past the hand), with its
    /// velocity and acceleration limits.
    #[staticmethod]
    fn panda() -> Robot {
        Robot::new(robots::panda())
    }

    /// The chain's name.
    #[getter]
    fn name(&self) -> String {
        self.chain.name().to_owned()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The joints' names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain
            .joints()
            .iter()
            .map(|j| j.name().to_owned())
            .collect()
    }

    /// Lower joint limits (rad or m).
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.chain.lower_limits())
    }

    /// Upper joint limits (rad or m).
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.chain.upper_limits())
    }

    /// Velocity limits (rad/s or m/s; inf where the model has none).
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.limits(|l| l.velocity))
    }

    /// Acceleration limits (rad/s^2 or m/s^2; inf where the model has none).
    #[getter]
    fn acceleration_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.limits(|l| l.acceleration))
    }

    /// Whether `q` lies within the joint limits.
    fn within_limits(&self, q: &Bound<'_, PyAny>) -> PyResult<bool> {
        let q = vector(q, "q", self.chain.dof())?;
        Ok(self.chain.within_limits(&q))
    }

    /// The tool pose at `q` as a 4 x 4 homogeneous matrix in the base frame.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = vector(q, "q", self.chain.dof())?;
        let mut out = vec![0.0; 16];
        self.data.with(
            || self.chain.new_data(),
            |data| {
                self.chain.update_frames(&q, data).or_raise()?;
                arrays::write_pose(data.tool_pose(), &mut out);
                Ok::<_, PyErr>(())
            },
        )?;
        array(py, &[4, 4], out)
    }

    /// The tool poses of every row of `qs` (N, dof): an (N, 4, 4) array. Releases the GIL.
    fn fk_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let dof = self.chain.dof();
        let (n, qs) = rows(qs, "qs", dof)?;
        let chain = &self.chain;
        let out = py.detach(|| {
            let mut data = chain.new_data();
            let mut out = vec![0.0; 16 * n];
            for (i, (q, o)) in qs
                .chunks_exact(dof.max(1))
                .zip(out.chunks_exact_mut(16))
                .enumerate()
            {
                chain
                    .update_frames(q, &mut data)
                    .map_err(|e| (i, e.to_string()))?;
                arrays::write_pose(data.tool_pose(), o);
            }
            Ok(out)
        });
        let out = out.map_err(|(i, m): (usize, String)| {
            crate::errors::KinematicsError::new_err(format!("qs[{i}]: {m}"))
        })?;
        array(py, &[n, 4, 4], out)
    }

    /// The geometric Jacobian at `q`: (6, dof), linear rows then angular, in the base frame.
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let dof = self.chain.dof();
        let q = vector(q, "q", dof)?;
        let mut j = Matrix6xX::zeros(dof);
        self.data.with(
            || self.chain.new_data(),
            |data| self.chain.jacobian_into(&q, data, &mut j).or_raise(),
        )?;
        let out = (0..6)
            .flat_map(|r| (0..dof).map(move |c| (r, c)))
            .map(|(r, c)| j[(r, c)]);
        array(py, &[6, dof], out.collect())
    }

    /// Solves for the tool pose `target` (4 x 4) from `seed` (mid-limits when None).
    ///
    /// Returns `(q, report)`: `q` is None when no solution within `tolerance` (m) and
    /// `angle_tolerance` (rad, default `tolerance`) was found within `timeout` (s, None for
    /// no time limit). Raises IkError for an invalid target, seed or option.
    #[pyo3(signature = (target, seed=None, tolerance=1e-5, angle_tolerance=None, timeout=Some(0.005)))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
        seed: Option<&Bound<'py, PyAny>>,
        tolerance: f64,
        angle_tolerance: Option<f64>,
        timeout: Option<f64>,
    ) -> PyResult<(Option<Bound<'py, PyArray1<f64>>>, IkReport)> {
        let config = IkConfig::new(tolerance, angle_tolerance, timeout)?;
        let pose = poses(target, "target")?;
        let [pose] = pose[..] else {
            return Err(crate::errors::input(
                crate::errors::Input::Shape,
                "target must have shape (4, 4)",
            ));
        };
        let target = Self::target(&pose)?;
        let seed = self.seed(seed)?;
        let mut q = vec![0.0; self.chain.dof()];
        let result = self.with_solver(config, |s| Ok(s.solve(&target, &seed, &mut q)))?;
        match IkReport::from_result(&result) {
            Some(report) if report.success => Ok((Some(PyArray1::from_slice(py, &q)), report)),
            Some(report) => Ok((None, report)),
            None => Err(result.err().map_or_else(
                || pyo3::exceptions::PyRuntimeError::new_err("unreachable"),
                IntoPyErr::into_py_err,
            )),
        }
    }

    /// Solves every target of `targets` (N, 4, 4) over all cores, releasing the GIL.
    ///
    /// `seeds`: None (mid-limits), one seed (dof,) or one per target (N, dof). Returns
    /// `(qs, success)`: qs (N, dof) with NaN rows where a target was not reached, success
    /// (N,) booleans. The same options as `ik`.
    #[pyo3(signature = (targets, seeds=None, tolerance=1e-5, angle_tolerance=None, timeout=Some(0.005)))]
    #[allow(clippy::type_complexity)]
    fn ik_batch<'py>(
        &self,
        py: Python<'py>,
        targets: &Bound<'py, PyAny>,
        seeds: Option<&Bound<'py, PyAny>>,
        tolerance: f64,
        angle_tolerance: Option<f64>,
        timeout: Option<f64>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArray1<bool>>)> {
        let config = IkConfig::new(tolerance, angle_tolerance, timeout)?;
        let dof = self.chain.dof();
        let poses = poses(targets, "targets")?;
        let targets = poses
            .iter()
            .enumerate()
            .map(|(i, p)| {
                target_from_matrix(p)
                    .map_err(|e| crate::errors::IkError::new_err(format!("targets[{i}]: {e}")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let n = targets.len();
        let seeds = self.batch_seeds(seeds, n)?;
        let solver = self.with_solver(config, |s| Ok(s.clone()))?;
        let mut qs = vec![0.0; n * dof];
        let results = py.detach(|| {
            let seeds = if seeds.len() == n * dof {
                BatchSeeds::PerTarget(&seeds)
            } else {
                BatchSeeds::Same(&seeds)
            };
            solve_batch(&solver, &targets, seeds, &mut qs)
        });
        let results = results.or_raise()?;
        let mut success = Vec::with_capacity(n);
        for (i, (r, q)) in results
            .iter()
            .zip(qs.chunks_exact_mut(dof.max(1)))
            .enumerate()
        {
            match r {
                Ok(_) => success.push(true),
                Err(IkError::NotConverged { .. }) => {
                    success.push(false);
                    q.fill(f64::NAN);
                }
                Err(e) => {
                    return Err(crate::errors::IkError::new_err(format!(
                        "targets[{i}]: {e}"
                    )));
                }
            }
        }
        Ok((array(py, &[n, dof], qs)?, PyArray1::from_vec(py, success)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={})",
            self.chain.name(),
            self.chain.dof()
        )
    }
}

impl Robot {
    /// The seeds of a batch, flat: `dof` values for all, or `n * dof`.
    fn batch_seeds(&self, seeds: Option<&Bound<'_, PyAny>>, n: usize) -> PyResult<Vec<f64>> {
        let dof = self.chain.dof();
        let Some(seeds) = seeds else {
            return Ok(self.chain.mid_limits());
        };
        let f = arrays::floats(seeds, "seeds")?;
        match f.shape[..] {
            [d] if d == dof => Ok(f.data),
            [m, d] if m == n && d == dof => Ok(f.data),
            _ => Err(crate::errors::input(
                crate::errors::Input::Shape,
                format!(
                    "seeds must have shape ({dof},) or ({n}, {dof}), got {}",
                    arrays::shape_text(&f.shape)
                ),
            )),
        }
    }
}
