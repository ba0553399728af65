//! `reach.Robot`: a chain with its forward kinematics, Jacobian and IK.

use crate::arrays::{self, Floats, TargetError, array, positive, target_from, vector, vector_into};
use crate::errors::{IntoPyErr, OrRaise};
use crate::scratch::Scratch;
use nalgebra::{Isometry3, Matrix6xX};
use numpy::ndarray::ArrayView2;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayDyn, PyArrayMethods, ToPyArray};
use pyo3::prelude::*;
use reach_ik::{
    IkError, IkReport as RustReport, IkSolver, LevenbergMarquardt, LmOptions, PandaSolver,
    PandaSolverOptions, RestartOptions, Restarts, Tolerance,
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
    /// The default seed (mid-limits), kept so a solve does not rebuild it.
    mid: Vec<f64>,
    data: Scratch<ChainData>,
    solver: Scratch<Option<(IkConfig, Solver)>>,
}

impl Robot {
    pub(crate) fn new(chain: Chain) -> Robot {
        let chain = Arc::new(chain);
        Robot {
            panda: PandaSolver::new(chain.clone()).is_ok(),
            mid: chain.mid_limits(),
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

    /// The 16 values of one (4, 4) target, checked and converted.
    fn target(target: &Bound<'_, PyAny>) -> PyResult<Isometry3<f64>> {
        if let Some(values) = arrays::small_f64(target, &[4, 4]) {
            return target_from(&values).map_err(|e| e.into_py_err("target", false));
        }
        let input = arrays::floats(target, "target")?;
        if input.shape() != [4, 4] {
            return Err(crate::errors::input(
                crate::errors::Input::Shape,
                format!(
                    "target must have shape (4, 4), got {}",
                    arrays::shape_text(input.shape())
                ),
            ));
        }
        target_from(input.values()).map_err(|e| e.into_py_err("target", false))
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
        let mut buffer = [0.0; STACK_DOF];
        let mut heap = Vec::new();
        let values = joint_buffer(self.chain.dof(), &mut buffer, &mut heap);
        vector_into(q, "q", values)?;
        Ok(self.chain.within_limits(values))
    }

    /// The tool pose at `q` as a 4 x 4 homogeneous matrix in the base frame.
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q_in = q;
        let mut buffer = [0.0; STACK_DOF];
        let mut heap = Vec::new();
        let q = joint_buffer(self.chain.dof(), &mut buffer, &mut heap);
        vector_into(q_in, "q", q)?;
        let mut out = [0.0; 16];
        self.data.with(
            || self.chain.new_data(),
            |data| {
                self.chain.update_frames(q, data).or_raise()?;
                arrays::write_pose(data.tool_pose(), &mut out);
                Ok::<_, PyErr>(())
            },
        )?;
        Ok(ArrayView2::from_shape((4, 4), &out[..])
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?
            .to_pyarray(py))
    }

    /// The tool poses of every row of `qs` (N, dof): an (N, 4, 4) array, computed over all
    /// cores with the GIL released.
    fn fk_batch<'py>(
        &self,
        py: Python<'py>,
        qs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let dof = self.chain.dof();
        let input = arrays::floats(qs, "qs")?;
        let n = match input.shape() {
            [n, c] if *c == dof => *n,
            other => {
                return Err(crate::errors::input(
                    crate::errors::Input::Shape,
                    format!(
                        "qs must have shape (N, {dof}), got {}",
                        arrays::shape_text(other)
                    ),
                ));
            }
        };
        let out = PyArray3::<f64>::zeros(py, [n, 4, 4], false);
        let mut writer = out.readwrite();
        let poses = writer.as_slice_mut().map_err(arrays::layout_error)?;
        let (chain, qs) = (&self.chain, input.values());
        // The input is a copy (Python code may write to its array while the GIL is
        // released); the poses go straight into numpy's buffer, over rayon's pool in chunks (one
        // scratch per chunk); the first invalid row by index is the error.
        let failure = py.detach(|| {
            use rayon::prelude::*;
            poses
                .par_chunks_mut(16)
                .enumerate()
                .with_min_len(FK_CHUNK)
                .map_init(
                    || chain.new_data(),
                    |data, (i, pose)| {
                        let q = &qs[i * dof..(i + 1) * dof];
                        match chain.update_frames(q, data) {
                            Ok(()) => {
                                arrays::write_pose(data.tool_pose(), pose);
                                None
                            }
                            Err(e) => Some((i, e)),
                        }
                    },
                )
                .flatten()
                .min_by_key(|(i, _)| *i)
        });
        if let Some((i, e)) = failure {
            return Err(crate::errors::KinematicsError::new_err(format!(
                "qs[{i}]: {e}"
            )));
        }
        drop(writer);
        Ok(out)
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
        let target = Self::target(target)?;
        let dof = self.chain.dof();
        let (mut seed_buffer, mut q_buffer) = ([0.0; STACK_DOF], [0.0; STACK_DOF]);
        let (mut seed_heap, mut q_heap) = (Vec::new(), Vec::new());
        let seed = match seed {
            Some(s) => {
                let buffer = joint_buffer(dof, &mut seed_buffer, &mut seed_heap);
                vector_into(s, "seed", buffer)?;
                &*buffer
            }
            None => &self.mid[..],
        };
        let q = joint_buffer(dof, &mut q_buffer, &mut q_heap);
        let result = self.with_solver(config, |s| Ok(s.solve(&target, seed, q)))?;
        match IkReport::from_result(&result) {
            Some(report) if report.success => Ok((Some(PyArray1::from_slice(py, q)), report)),
            Some(report) => Ok((None, report)),
            None => Err(result.err().map_or_else(
                || pyo3::exceptions::PyRuntimeError::new_err("unreachable"),
                IntoPyErr::into_py_err,
            )),
        }
    }

    /// Solves every target of `targets` (N, 4, 4) over all cores, releasing the GIL.
    ///
    /// `seeds`: None (mid-limits), one seed (dof,) or one per target (N, dof); one (4, 4)
    /// target is a batch of one. Returns `(qs, success)`: qs (N, dof) with NaN rows where a
    /// target was not reached, success (N,) booleans: the answers of `ik` on each target.
    /// The same options as `ik`; an invalid target raises for the first one by index.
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
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<bool>>)> {
        let config = IkConfig::new(tolerance, angle_tolerance, timeout)?;
        let dof = self.chain.dof();
        let input = arrays::floats(targets, "targets")?;
        let n = match input.shape() {
            [4, 4] => 1,
            [n, 4, 4] => *n,
            other => {
                return Err(crate::errors::input(
                    crate::errors::Input::Shape,
                    format!(
                        "targets must have shape (4, 4) or (N, 4, 4), got {}",
                        arrays::shape_text(other)
                    ),
                ));
            }
        };
        let seeds_in = seeds.map(|s| arrays::floats(s, "seeds")).transpose()?;
        let seeds = self.batch_seeds(seeds_in.as_ref(), n)?;
        let solver = self.with_solver(config, |s| Ok(s.clone()))?;
        let qs = PyArray2::<f64>::zeros(py, [n, dof], false);
        let success = PyArray1::<bool>::zeros(py, n, false);
        let (mut q_writer, mut ok_writer) = (qs.readwrite(), success.readwrite());
        let batch = Batch {
            targets: input.values(),
            seeds,
            dof,
        };
        let q_out = q_writer.as_slice_mut().map_err(arrays::layout_error)?;
        let ok_out = ok_writer.as_slice_mut().map_err(arrays::layout_error)?;
        let failure = py.detach(|| batch.solve(&solver, q_out, ok_out));
        if let Some((i, e)) = failure {
            return Err(e.into_py_err(&format!("targets[{i}]"), true));
        }
        drop((q_writer, ok_writer));
        Ok((qs, success))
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
    /// The seeds of a batch: the same `dof` values for all, or `n * dof` (borrowed).
    fn batch_seeds<'a>(&'a self, seeds: Option<&'a Floats>, n: usize) -> PyResult<Seeds<'a>> {
        let dof = self.chain.dof();
        let Some(seeds) = seeds else {
            return Ok(Seeds::Same(&self.mid));
        };
        match seeds.shape() {
            [d] if *d == dof => Ok(Seeds::Same(seeds.values())),
            [m, d] if *m == n && *d == dof => Ok(Seeds::PerTarget(seeds.values())),
            other => Err(crate::errors::input(
                crate::errors::Input::Shape,
                format!(
                    "seeds must have shape ({dof},) or ({n}, {dof}), got {}",
                    arrays::shape_text(other)
                ),
            )),
        }
    }
}

/// The fewest poses a thread of `fk_batch` computes at once (about 0.1 ms of work): small
/// batches stay on one thread.
const FK_CHUNK: usize = 1024;

/// Joint vectors up to this length live on the stack in `fk` and `ik`.
const STACK_DOF: usize = 16;

/// A joint vector of `dof` values: in `stack` when it fits, else in `heap`.
fn joint_buffer<'a>(
    dof: usize,
    stack: &'a mut [f64; STACK_DOF],
    heap: &'a mut Vec<f64>,
) -> &'a mut [f64] {
    if dof <= STACK_DOF {
        &mut stack[..dof]
    } else {
        heap.resize(dof, 0.0);
        heap
    }
}

/// The seeds of a batch, flat.
#[derive(Clone, Copy, Debug)]
enum Seeds<'a> {
    /// One seed for every target.
    Same(&'a [f64]),
    /// `dof` values per target.
    PerTarget(&'a [f64]),
}

/// The inputs of `ik_batch`, as numpy holds them.
struct Batch<'a> {
    /// 16 values (a 4 x 4 matrix, C order) per target.
    targets: &'a [f64],
    seeds: Seeds<'a>,
    dof: usize,
}

impl Batch<'_> {
    fn seed(&self, i: usize) -> &[f64] {
        match self.seeds {
            Seeds::Same(s) => s,
            Seeds::PerTarget(s) => &s[i * self.dof..(i + 1) * self.dof],
        }
    }

    /// Target `i`: converted and solved into `q`, `ok` set. A target that is not reached
    /// gets NaN joints; an invalid one (or a failure other than not converging) is returned.
    fn solve_one(
        &self,
        solver: &mut Solver,
        i: usize,
        q: &mut [f64],
        ok: &mut bool,
    ) -> Result<(), TargetError> {
        let target = target_from(&self.targets[16 * i..16 * (i + 1)])?;
        match solver.solve(&target, self.seed(i), q) {
            Ok(_) => *ok = true,
            Err(IkError::NotConverged { .. }) => {
                *ok = false;
                q.fill(f64::NAN);
            }
            Err(e) => return Err(TargetError::Ik(e)),
        }
        Ok(())
    }

    /// Every target over rayon's pool, each thread with its own solver (cloned from
    /// `solver`: every solver of reach-ik reseeds its generator per solve, so the results are
    /// those of solving one after the other). Returns the first invalid target, if any.
    fn solve(
        &self,
        solver: &Solver,
        q_out: &mut [f64],
        ok_out: &mut [bool],
    ) -> Option<(usize, TargetError)> {
        use rayon::prelude::*;
        if self.dof == 0 {
            let mut solver = solver.clone();
            return ok_out.iter_mut().enumerate().find_map(|(i, ok)| {
                self.solve_one(&mut solver, i, &mut [], ok)
                    .err()
                    .map(|e| (i, e))
            });
        }
        q_out
            .par_chunks_mut(self.dof)
            .zip(ok_out.par_iter_mut())
            .enumerate()
            // Chunks of a few dozen targets: few solver clones, still balanced.
            .with_min_len(32)
            .map_init(
                || solver.clone(),
                |s, (i, (q, ok))| self.solve_one(s, i, q, ok).err().map(|e| (i, e)),
            )
            .flatten()
            .min_by_key(|(i, _)| *i)
    }
}
