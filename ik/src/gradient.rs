//! The seed report's iterative IK (its section 2.3.4 and Eq. 20), kept so its behaviour can be
//! measured beside the other solvers.

use crate::IkError;
use crate::orientation::displacement_and_axis;
use crate::solver::{IkReport, IkSolver, Limits, Tolerance, check_output, check_target, residuals};
use crate::tasks::JointCentring;
use crate::velocity::{VelocityIk, VelocityMethod, VelocityTarget};
use nalgebra::Isometry3;
use reach_kinematics::{Chain, ChainData};
use std::sync::Arc;

/// Options of [`GradientDescent`]; the defaults are the seed's (its lab code's step size,
/// centring rate, step and iteration limits), with this crate's tolerance.
///
/// ```
/// let o = reach_ik::GradientDescentOptions::default();
/// assert_eq!((o.learning_rate, o.centring_rate, o.max_iterations), (0.5, 0.5, 500));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GradientDescentOptions {
    /// The tolerance a solution meets.
    pub tolerance: Tolerance,
    /// Most iterations.
    pub max_iterations: usize,
    /// The step size alpha of Eq. 20.
    pub learning_rate: f64,
    /// The joint-centring rate of Eq. 19 (the secondary task; 0 turns it off).
    pub centring_rate: f64,
    /// Eq. 14 (pseudo-inverse) or Eq. 15 (transpose) for the primary task.
    pub method: VelocityMethod,
    /// Stop when the joint step is shorter than this (rad).
    pub min_step: f64,
}

impl Default for GradientDescentOptions {
    fn default() -> Self {
        GradientDescentOptions {
            tolerance: Tolerance::default(),
            max_iterations: 500,
            learning_rate: 0.5,
            centring_rate: 0.5,
            method: VelocityMethod::PseudoInverse,
            min_step: 1e-6,
        }
    }
}

/// The seed's gradient descent: `q <- q + alpha dq` (Eq. 20) with
/// `dq = J^+ [displacement; axis] + (I - J^+ J) b_centring` (Eq. 14, 17 to 19), where
/// `axis` is the sine-scaled rotation axis of Eq. 5 to 8. The only change to the seed's
/// method is that each iterate is clamped into the joint limits, so that every returned
/// configuration is valid. Its known weak spots, which the benchmark shows: the sine-scaled
/// axis fades near a half-turn error, and plain pseudo-inverse steps blow up near
/// singularities.
///
/// ```
/// use reach_ik::{GradientDescent, IkSolver};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let target = chain.forward_kinematics(&[0.1, 0.2, -0.1, -1.7, 0.1, 1.7, 0.9], &mut chain.new_data())?;
/// let mut gd = GradientDescent::new(chain.clone());
/// let mut q = [0.0; 7];
/// gd.solve(&target, &robots::PANDA_SEED_CONFIGURATION, &mut q)?;
/// assert!(chain.within_limits(&q));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct GradientDescent {
    velocity: VelocityIk,
    limits: Limits,
    options: GradientDescentOptions,
    data: ChainData,
    q: Vec<f64>,
    dq: Vec<f64>,
}

impl GradientDescent {
    /// The seed's solver for `chain` with its default options.
    ///
    /// ```
    /// let gd = reach_ik::GradientDescent::new(reach_kinematics::robots::panda());
    /// assert_eq!(gd.options().max_iterations, 500);
    /// ```
    pub fn new(chain: impl Into<Arc<Chain>>) -> Self {
        let velocity = VelocityIk::new(chain);
        let chain = velocity.chain_arc().clone();
        GradientDescent {
            limits: Limits::of(&chain),
            options: GradientDescentOptions::default(),
            data: chain.new_data(),
            q: vec![0.0; chain.dof()],
            dq: vec![0.0; chain.dof()],
            velocity,
        }
    }

    /// The solver with `options`, checked.
    ///
    /// ```
    /// use reach_ik::{GradientDescent, GradientDescentOptions, IkError};
    /// let none = GradientDescentOptions { max_iterations: 0, ..Default::default() };
    /// let r = GradientDescent::with_options(reach_kinematics::robots::panda(), none);
    /// assert!(matches!(r, Err(IkError::ZeroBudget { .. })));
    /// ```
    pub fn with_options(
        chain: impl Into<Arc<Chain>>,
        options: GradientDescentOptions,
    ) -> Result<Self, IkError> {
        options.tolerance.check()?;
        if options.max_iterations == 0 {
            return Err(IkError::ZeroBudget {
                what: "max_iterations",
            });
        }
        for (name, v) in [
            ("learning_rate", options.learning_rate),
            ("centring_rate", options.centring_rate),
            ("min_step", options.min_step),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(IkError::InvalidOption {
                    name,
                    reason: format!("{v} is not a finite non-negative number"),
                });
            }
        }
        let mut gd = GradientDescent::new(chain);
        gd.options = options;
        Ok(gd)
    }

    /// The options.
    ///
    /// ```
    /// let gd = reach_ik::GradientDescent::new(reach_kinematics::robots::panda());
    /// assert_eq!(gd.options().method, reach_ik::VelocityMethod::PseudoInverse);
    /// ```
    pub fn options(&self) -> &GradientDescentOptions {
        &self.options
    }

    /// One step direction at `self.q`; `None` once within tolerance.
    fn direction(
        &mut self,
        target: &nalgebra::IsometryMatrix3<f64>,
    ) -> Result<Option<(f64, f64)>, IkError> {
        let chain = self.velocity.chain_arc().clone();
        chain.update_frames(&self.q, &mut self.data)?;
        let (position_error, angle_error) = residuals(self.data.tool_pose(), target);
        if self.options.tolerance.accepts(position_error, angle_error) {
            return Ok(None);
        }
        let (d, axis) = displacement_and_axis(self.data.tool_pose(), target);
        let twist = VelocityTarget::new(d, axis);
        let mut centring = JointCentring::new(self.options.centring_rate);
        self.velocity.solve_with_task(
            &self.q,
            &twist,
            self.options.method,
            &mut centring,
            &mut self.dq,
        )?;
        Ok(Some((position_error, angle_error)))
    }
}

impl IkSolver for GradientDescent {
    fn chain(&self) -> &Arc<Chain> {
        self.velocity.chain_arc()
    }

    fn lower_limits(&self) -> &[f64] {
        &self.limits.lower
    }

    fn upper_limits(&self) -> &[f64] {
        &self.limits.upper
    }

    fn set_limits(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), IkError> {
        self.limits = Limits::new(self.velocity.chain(), lower, upper)?;
        Ok(())
    }

    fn tolerance(&self) -> Tolerance {
        self.options.tolerance
    }

    fn solve(
        &mut self,
        target: &Isometry3<f64>,
        seed: &[f64],
        q_out: &mut [f64],
    ) -> Result<IkReport, IkError> {
        let target = check_target(target)?;
        self.limits.check_seed(self.velocity.chain(), seed)?;
        check_output(self.velocity.chain(), q_out)?;
        self.q.copy_from_slice(seed);
        let mut iterations = 0;
        let mut last = (f64::INFINITY, f64::INFINITY);
        let converged = loop {
            let Some(residual) = self.direction(&target)? else {
                break true;
            };
            last = residual;
            let step = self.dq.iter().map(|v| v * v).sum::<f64>().sqrt();
            if iterations == self.options.max_iterations
                || step.is_nan()
                || step < self.options.min_step
            {
                break false;
            }
            iterations += 1;
            for (q, dq) in self.q.iter_mut().zip(&self.dq) {
                *q += self.options.learning_rate * dq;
            }
            self.limits.clamp(&mut self.q);
        };
        q_out.copy_from_slice(&self.q);
        if converged {
            self.velocity
                .chain()
                .update_frames(&self.q, &mut self.data)?;
            last = residuals(self.data.tool_pose(), &target);
        }
        crate::lm::Run {
            iterations,
            position_error: last.0,
            angle_error: last.1,
            converged,
        }
        .into_result(0)
    }
}
