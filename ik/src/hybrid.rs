//! The default Panda solver (closed form first, numeric polish and restarts after) and the
//! default solver for any chain.

use crate::IkError;
use crate::lm::{LevenbergMarquardt, LmOptions};
use crate::panda::{PandaIk, PandaIkOptions};
use crate::restarts::{RestartOptions, Restarts};
use crate::solver::{IkReport, IkSolver, Tolerance};
use nalgebra::Isometry3;
use reach_kinematics::Chain;
use std::sync::Arc;

/// Options of [`PandaSolver`]. `tolerance` overrides the tolerances inside `analytic` and
/// `numeric`, so all stages agree on what a solution is.
///
/// ```
/// let o = reach_ik::PandaSolverOptions::default();
/// assert_eq!(o.tolerance, reach_ik::Tolerance::default());
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PandaSolverOptions {
    /// The tolerance a solution meets.
    pub tolerance: Tolerance,
    /// The closed-form stage (its q7 sweep).
    pub analytic: PandaIkOptions,
    /// The numeric polish and restart stage.
    pub numeric: LmOptions,
    /// The restart budget of the numeric stage.
    pub restarts: RestartOptions,
}

/// The default solver for Panda chains: the closed-form q7 sweep of [`PandaIk`] (exact, about
/// a microsecond); when no q7 of the sweep has a solution within the limits, Levenberg-
/// Marquardt from the sweep's nearest miss (the geometric solution closest to the limits);
/// when that fails too, [`Restarts`] of Levenberg-Marquardt from the seed and from random
/// configurations.
///
/// ```
/// use reach_ik::{IkSolver, PandaSolver};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let goal = [-1.2, 0.7, 0.4, -1.1, -2.0, 2.9, 1.3];
/// let target = chain.forward_kinematics(&goal, &mut chain.new_data())?;
/// let mut solver = PandaSolver::new(chain.clone())?;
/// let mut q = [0.0; 7];
/// let report = solver.solve(&target, &chain.mid_limits(), &mut q)?;
/// assert!(report.position_error < 1e-9 && chain.within_limits(&q));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct PandaSolver {
    analytic: PandaIk,
    numeric: Restarts<LevenbergMarquardt>,
    polish: Vec<f64>,
}

impl PandaSolver {
    /// The solver for a Panda `chain` with default options.
    ///
    /// ```
    /// let chain = reach_kinematics::Chain::from_dh(
    ///     &[reach_kinematics::DhRow::revolute(0.0, 0.0, 1.0, 0.0)],
    ///     reach_kinematics::DhConvention::Standard,
    /// )?;
    /// assert!(matches!(reach_ik::PandaSolver::new(chain), Err(reach_ik::IkError::UnsupportedChain { .. })));
    /// # Ok::<(), reach_kinematics::KinematicsError>(())
    /// ```
    pub fn new(chain: impl Into<Arc<Chain>>) -> Result<Self, IkError> {
        Self::with_options(chain, PandaSolverOptions::default())
    }

    /// The solver with `options`, checked.
    ///
    /// ```
    /// use reach_ik::{PandaSolver, PandaSolverOptions, Tolerance};
    /// let options = PandaSolverOptions { tolerance: Tolerance { position: 1e-6, angle: 1e-6 }, ..Default::default() };
    /// let solver = PandaSolver::with_options(reach_kinematics::robots::panda(), options)?;
    /// assert_eq!(reach_ik::IkSolver::tolerance(&solver).position, 1e-6);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn with_options(
        chain: impl Into<Arc<Chain>>,
        options: PandaSolverOptions,
    ) -> Result<Self, IkError> {
        let chain = chain.into();
        let analytic = PandaIkOptions {
            tolerance: options.tolerance,
            ..options.analytic
        };
        let numeric = LmOptions {
            tolerance: options.tolerance,
            ..options.numeric
        };
        let analytic = PandaIk::with_options(chain.clone(), analytic)?;
        let lm = LevenbergMarquardt::with_options(chain.clone(), numeric)?;
        Ok(PandaSolver {
            analytic,
            numeric: Restarts::new(lm, options.restarts)?,
            polish: vec![0.0; chain.dof()],
        })
    }

    /// The closed-form stage.
    ///
    /// ```
    /// let s = reach_ik::PandaSolver::new(reach_kinematics::robots::panda())?;
    /// assert_eq!(s.analytic().options().q7_step, 0.05);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn analytic(&self) -> &PandaIk {
        &self.analytic
    }

    /// The numeric stage.
    ///
    /// ```
    /// let s = reach_ik::PandaSolver::new(reach_kinematics::robots::panda())?;
    /// assert_eq!(s.numeric().options().max_attempts, 200);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn numeric(&self) -> &Restarts<LevenbergMarquardt> {
        &self.numeric
    }
}

impl IkSolver for PandaSolver {
    fn chain(&self) -> &Arc<Chain> {
        self.analytic.chain()
    }

    fn lower_limits(&self) -> &[f64] {
        self.analytic.lower_limits()
    }

    fn upper_limits(&self) -> &[f64] {
        self.analytic.upper_limits()
    }

    fn set_limits(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), IkError> {
        self.analytic.set_limits(lower, upper)?;
        self.numeric.set_limits(lower, upper)
    }

    fn tolerance(&self) -> Tolerance {
        self.analytic.tolerance()
    }

    /// The closed-form branches over the q7 sweep; the numeric restarts only when that
    /// finds none (a target at the edge of the workspace, or in collision everywhere).
    fn solve_all(
        &mut self,
        target: &Isometry3<f64>,
        reference: &[f64],
        options: &crate::SolveAllOptions,
        valid: &mut dyn FnMut(&[f64]) -> bool,
        out: &mut Vec<f64>,
    ) -> Result<usize, IkError> {
        match self
            .analytic
            .solve_all(target, reference, options, valid, out)?
        {
            0 => {
                crate::multi::numeric_all(&mut self.numeric, target, reference, options, valid, out)
            }
            n => Ok(n),
        }
    }

    fn solve(
        &mut self,
        target: &Isometry3<f64>,
        seed: &[f64],
        q_out: &mut [f64],
    ) -> Result<IkReport, IkError> {
        let mut spent = match self.analytic.solve(target, seed, q_out) {
            Err(IkError::NotConverged { iterations, .. }) => iterations,
            done => return done,
        };
        let polished = match self.polish(target, q_out)? {
            Polish::Solved(report) => return Ok(add_iterations(report, spent)),
            Polish::Missed {
                iterations,
                residual,
            } => {
                spent += iterations;
                residual
            }
        };
        match self.numeric.solve(target, seed, q_out) {
            Err(IkError::NotConverged {
                iterations,
                position_error,
                angle_error,
            }) => {
                // Keep whichever of the polish and the restarts came closer.
                let mut best = (position_error, angle_error);
                if let Some(p) = polished.filter(|p| p.0 + p.1 < best.0 + best.1) {
                    q_out.copy_from_slice(&self.polish);
                    best = p;
                }
                Err(IkError::NotConverged {
                    iterations: iterations + spent,
                    position_error: best.0,
                    angle_error: best.1,
                })
            }
            other => other.map(|report| add_iterations(report, spent)),
        }
    }
}

/// What polishing the sweep's nearest miss gave.
enum Polish {
    Solved(IkReport),
    Missed {
        iterations: usize,
        residual: Option<(f64, f64)>,
    },
}

impl PandaSolver {
    /// Levenberg-Marquardt from the candidate the failed sweep left in `q_out` (its nearest
    /// miss, clamped into the limits). A miss is kept in `self.polish`.
    fn polish(&mut self, target: &Isometry3<f64>, q_out: &mut [f64]) -> Result<Polish, IkError> {
        if self.analytic.nearest_miss().is_none() {
            return Ok(Polish::Missed {
                iterations: 0,
                residual: None,
            });
        }
        self.polish.copy_from_slice(q_out);
        match self.numeric.inner_mut().solve(target, &self.polish, q_out) {
            Ok(report) => Ok(Polish::Solved(report)),
            Err(IkError::NotConverged {
                iterations,
                position_error,
                angle_error,
            }) => {
                self.polish.copy_from_slice(q_out);
                Ok(Polish::Missed {
                    iterations,
                    residual: Some((position_error, angle_error)),
                })
            }
            Err(e) => Err(e),
        }
    }
}

fn add_iterations(report: IkReport, spent: usize) -> IkReport {
    IkReport {
        iterations: report.iterations + spent,
        ..report
    }
}

/// The solver that measures best for `chain`: [`PandaSolver`] for a Panda (any base and tool),
/// otherwise [`Restarts`] of [`LevenbergMarquardt`], all with default options.
///
/// ```
/// use reach_ik::default_solver;
/// use reach_kinematics::robots;
/// let solver = default_solver(std::sync::Arc::new(robots::panda()));
/// assert_eq!(solver.chain().dof(), 7);
/// ```
pub fn default_solver(chain: Arc<Chain>) -> Box<dyn IkSolver + Send + Sync> {
    if let Ok(panda) = PandaSolver::new(chain.clone()) {
        return Box::new(panda);
    }
    let lm = LevenbergMarquardt::new(chain);
    match Restarts::new(lm.clone(), RestartOptions::default()) {
        Ok(restarts) => Box::new(restarts),
        Err(_) => Box::new(lm),
    }
}
