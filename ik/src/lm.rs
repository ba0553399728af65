//! Damped least squares / Levenberg-Marquardt position IK with adaptive damping, joint-limit
//! handling (locking joints that would cross a limit, and a limit-avoiding null-space term)
//! and a backtracking line search.

use crate::IkError;
use crate::orientation::pose_error;
use crate::solver::{IkReport, IkSolver, Limits, Tolerance, check_output, check_target};
use nalgebra::{Isometry3, IsometryMatrix3, Matrix6, Matrix6xX, Point3, Vector6};
use reach_kinematics::{Chain, ChainData};
use std::sync::Arc;

/// Options of [`LevenbergMarquardt`].
///
/// ```
/// let o = reach_ik::LmOptions::default();
/// assert_eq!(o.tolerance, reach_ik::Tolerance::default());
/// assert!(o.max_iterations >= 50);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LmOptions {
    /// The tolerance a solution meets.
    pub tolerance: Tolerance,
    /// Most iterations of one solve (each is one Jacobian and one 6 x 6 solve, plus up to
    /// `line_search_steps` forward kinematics).
    pub max_iterations: usize,
    /// Weight of one radian of orientation error against one metre of position error in
    /// the cost (1 weighs them alike).
    pub rotation_weight: f64,
    /// Damping added at every step (m^2): keeps the step bounded near singularities.
    pub damping: f64,
    /// Damping proportional to the cost (after Sugihara's `lambda = E + w`): large far from
    /// the target, vanishing near it, so convergence ends quadratic. 0.2 measured best on the
    /// Panda (1, Sugihara's value, takes about 40 % more iterations).
    pub error_damping: f64,
    /// Halvings of a step that does not lower the cost before the damping is raised instead.
    pub line_search_steps: usize,
    /// Fraction of each joint's range next to each limit where the null-space term pushes
    /// the joint back inwards (0 turns it off).
    pub limit_margin: f64,
    /// Gain of that push (rad per iteration at the limit itself). Off by default: on the
    /// Panda's TRAC-IK targets it cost iterations and no successes, since locking joints at
    /// their limits already keeps the iterates feasible.
    pub limit_gain: f64,
    /// Give up after this many iterations in a row that lower the cost by less than 1 %:
    /// a local minimum, better left to a restart.
    pub stall_iterations: usize,
}

impl Default for LmOptions {
    fn default() -> Self {
        LmOptions {
            tolerance: Tolerance::default(),
            max_iterations: 100,
            rotation_weight: 1.0,
            damping: 1e-6,
            error_damping: 0.2,
            line_search_steps: 3,
            limit_margin: 0.05,
            limit_gain: 0.0,
            stall_iterations: 8,
        }
    }
}

impl LmOptions {
    fn check(&self) -> Result<(), IkError> {
        self.tolerance.check()?;
        if self.max_iterations == 0 {
            return Err(IkError::ZeroBudget {
                what: "max_iterations",
            });
        }
        let non_negative = [
            ("damping", self.damping),
            ("error_damping", self.error_damping),
            ("limit_margin", self.limit_margin),
            ("limit_gain", self.limit_gain),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(IkError::InvalidOption {
                    name,
                    reason: format!("{v} is not a finite non-negative number"),
                });
            }
        }
        if !(self.rotation_weight.is_finite() && self.rotation_weight > 0.0) {
            return Err(IkError::InvalidOption {
                name: "rotation_weight",
                reason: format!("{} is not a positive finite number", self.rotation_weight),
            });
        }
        if self.damping + self.error_damping == 0.0 {
            return Err(IkError::InvalidOption {
                name: "damping",
                reason: "damping and error_damping are both zero".into(),
            });
        }
        Ok(())
    }
}

/// Levenberg-Marquardt (damped least squares) position IK for any chain.
///
/// Each iteration solves `(J J^T + lambda W^-1) y = e`, `dq = J^T y` on the 6 x 6 Gram matrix
/// (cheaper than the n x n normal equations for n >= 6), with `lambda = error_damping * E +
/// damping` and `E` the weighted squared residual. Joints whose step would cross a limit are
/// set on the limit and locked for the rest of that step, so the other joints make up for
/// them; joints near a limit get a push inwards projected into the Jacobian's null space;
/// a step that does not lower the cost is halved, then the damping is raised. The solve stops
/// within tolerance, at `max_iterations`, or when progress stalls.
///
/// ```
/// use reach_ik::{IkSolver, LevenbergMarquardt};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let goal = [0.5, 0.2, -0.3, -1.8, 0.4, 2.0, -0.5];
/// let target = chain.forward_kinematics(&goal, &mut chain.new_data())?;
/// let mut lm = LevenbergMarquardt::new(chain.clone());
/// let seed = [0.4, 0.1, -0.2, -1.9, 0.3, 2.1, -0.4]; // near the goal
/// let mut q = [0.0; 7];
/// let report = lm.solve(&target, &seed, &mut q)?;
/// assert!(report.iterations < 20 && chain.within_limits(&q));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct LevenbergMarquardt {
    chain: Arc<Chain>,
    limits: Limits,
    options: LmOptions,
    data: ChainData,
    jacobian: Matrix6xX<f64>,
    tool_point: Point3<f64>,
    q: Vec<f64>,
    trial: Vec<f64>,
    step: Vec<f64>,
    locked: Vec<bool>,
}

/// Outcome of one run from one start.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Run {
    pub(crate) iterations: usize,
    pub(crate) position_error: f64,
    pub(crate) angle_error: f64,
    pub(crate) converged: bool,
}

impl LevenbergMarquardt {
    /// The solver for `chain` with default options and the chain's joint limits.
    ///
    /// ```
    /// let lm = reach_ik::LevenbergMarquardt::new(reach_kinematics::robots::panda());
    /// assert_eq!(lm.options().max_iterations, 100);
    /// ```
    pub fn new(chain: impl Into<Arc<Chain>>) -> Self {
        let chain = chain.into();
        let n = chain.dof();
        LevenbergMarquardt {
            limits: Limits::of(&chain),
            options: LmOptions::default(),
            data: chain.new_data(),
            jacobian: Matrix6xX::zeros(n),
            tool_point: Point3::from(chain.tool().translation.vector),
            q: vec![0.0; n],
            trial: vec![0.0; n],
            step: vec![0.0; n],
            locked: vec![false; n],
            chain,
        }
    }

    /// The solver with `options`, checked.
    ///
    /// ```
    /// use reach_ik::{IkError, LevenbergMarquardt, LmOptions};
    /// let none = LmOptions { max_iterations: 0, ..Default::default() };
    /// let r = LevenbergMarquardt::with_options(reach_kinematics::robots::panda(), none);
    /// assert!(matches!(r, Err(IkError::ZeroBudget { .. })));
    /// ```
    pub fn with_options(chain: impl Into<Arc<Chain>>, options: LmOptions) -> Result<Self, IkError> {
        options.check()?;
        let mut lm = LevenbergMarquardt::new(chain);
        lm.options = options;
        Ok(lm)
    }

    /// The options.
    ///
    /// ```
    /// let lm = reach_ik::LevenbergMarquardt::new(reach_kinematics::robots::panda());
    /// assert_eq!(lm.options().rotation_weight, 1.0);
    /// ```
    pub fn options(&self) -> &LmOptions {
        &self.options
    }

    /// One run from `start` (clamped into the limits); the result stays in `self.q`.
    pub(crate) fn run(&mut self, target: &IsometryMatrix3<f64>, start: &[f64]) -> Run {
        self.q.copy_from_slice(start);
        self.limits.clamp(&mut self.q);
        let mut e = self.evaluate(target, Which::Current);
        self.refresh_jacobian();
        let mut cost = self.cost(&e);
        let (mut boost, mut stalled, mut iterations) = (1.0, 0, 0);
        while iterations < self.options.max_iterations && !self.accepts(&e) {
            iterations += 1;
            let lambda = (self.options.error_damping * cost + self.options.damping) * boost;
            if !self.compute_step(&e, lambda) {
                break;
            }
            match self.line_search(target, cost) {
                Some((e_new, cost_new)) => {
                    stalled = if cost_new > 0.99 * cost {
                        stalled + 1
                    } else {
                        0
                    };
                    (e, cost) = (e_new, cost_new);
                    self.refresh_jacobian();
                    boost = (boost * 0.5f64).max(1.0);
                }
                None => {
                    stalled += 1;
                    boost *= 10.0;
                }
            }
            if stalled >= self.options.stall_iterations || boost > 1e12 {
                break;
            }
        }
        let (position_error, angle_error) = split(&e);
        Run {
            iterations,
            position_error,
            angle_error,
            converged: self.accepts(&e),
        }
    }

    fn accepts(&self, e: &Vector6<f64>) -> bool {
        let (p, a) = split(e);
        self.options.tolerance.accepts(p, a)
    }

    fn cost(&self, e: &Vector6<f64>) -> f64 {
        let w = self.options.rotation_weight;
        0.5 * (e.fixed_rows::<3>(0).norm_squared() + w * w * e.fixed_rows::<3>(3).norm_squared())
    }

    /// Forward kinematics of the current or trial configuration into `data`, and the error.
    fn evaluate(&mut self, target: &IsometryMatrix3<f64>, which: Which) -> Vector6<f64> {
        let q = match which {
            Which::Current => &self.q,
            Which::Trial => &self.trial,
        };
        match self.chain.update_frames(q, &mut self.data) {
            Ok(()) => pose_error(self.data.tool_pose(), target),
            Err(_) => Vector6::repeat(f64::INFINITY),
        }
    }

    /// The Jacobian from the frames in `data` (those of the configuration just accepted).
    fn refresh_jacobian(&mut self) {
        let dof = self.chain.dof();
        if self
            .chain
            .point_jacobian_into(&self.data, dof, &self.tool_point, &mut self.jacobian)
            .is_err()
        {
            self.jacobian.fill(0.0);
        }
    }

    /// Backtracking from the full step: the first trial that lowers the cost is taken.
    fn line_search(
        &mut self,
        target: &IsometryMatrix3<f64>,
        cost: f64,
    ) -> Option<(Vector6<f64>, f64)> {
        let mut alpha = 1.0;
        for _ in 0..=self.options.line_search_steps {
            for i in 0..self.q.len() {
                self.trial[i] = self.q[i] + alpha * self.step[i];
            }
            self.limits.clamp(&mut self.trial);
            let e = self.evaluate(target, Which::Trial);
            let c = self.cost(&e);
            if c < cost {
                std::mem::swap(&mut self.q, &mut self.trial);
                return Some((e, c));
            }
            alpha *= 0.5;
        }
        None
    }
}

#[derive(Clone, Copy, Debug)]
enum Which {
    Current,
    Trial,
}

fn split(e: &Vector6<f64>) -> (f64, f64) {
    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
}

impl LevenbergMarquardt {
    /// Fills `self.step` with the damped step for error `e`. Joints whose step would cross a
    /// limit are put on the limit and locked, and the rest re-solved for what they leave
    /// (up to three passes). Returns `false` when no step can be made.
    fn compute_step(&mut self, e: &Vector6<f64>, lambda: f64) -> bool {
        self.locked.fill(false);
        let w = self.options.rotation_weight;
        let damping =
            lambda * Vector6::new(1.0, 1.0, 1.0, 1.0 / (w * w), 1.0 / (w * w), 1.0 / (w * w));
        for _pass in 0..3 {
            let mut r = *e;
            for (i, _) in self.locked.iter().enumerate().filter(|(_, l)| **l) {
                r -= self.jacobian.column(i) * self.step[i];
            }
            let gram = self.free_gram();
            let Some(chol) = add_diagonal(&gram, &damping).cholesky() else {
                return false;
            };
            let y = chol.solve(&r);
            for i in 0..self.q.len() {
                if !self.locked[i] {
                    self.step[i] = self.jacobian.column(i).dot(&y);
                }
            }
            self.add_limit_push(&chol);
            if !self.lock_violators() {
                break;
            }
        }
        self.step.iter().all(|v| v.is_finite())
    }

    /// `sum over free joints of J_i J_i^T`.
    fn free_gram(&self) -> Matrix6<f64> {
        let mut a = Matrix6::zeros();
        for (i, column) in self.jacobian.column_iter().enumerate() {
            if !self.locked[i] {
                a.ger(1.0, &column, &column, 1.0);
            }
        }
        a
    }

    /// Adds the null-space projection of a push away from nearby limits to the free joints'
    /// steps: `b - J^T (J J^T + lambda W^-1)^-1 J b`.
    fn add_limit_push(&mut self, chol: &nalgebra::Cholesky<f64, nalgebra::U6>) {
        let margin = self.options.limit_margin;
        if margin == 0.0 || self.options.limit_gain == 0.0 {
            return;
        }
        let mut jb = Vector6::zeros();
        let mut any = false;
        for i in 0..self.q.len() {
            let b = self.limit_push(i, margin);
            self.trial[i] = b; // scratch: the push, reused below
            if b != 0.0 {
                jb += self.jacobian.column(i) * b;
                any = true;
            }
        }
        if !any {
            return;
        }
        let z = chol.solve(&jb);
        for i in 0..self.q.len() {
            if !self.locked[i] {
                self.step[i] += self.trial[i] - self.jacobian.column(i).dot(&z);
            }
        }
    }

    /// The inward push on joint `i`: zero outside the margin, `limit_gain` at the limit.
    fn limit_push(&self, i: usize, margin: f64) -> f64 {
        if self.locked[i] {
            return 0.0;
        }
        let (lo, hi) = (self.limits.lower[i], self.limits.upper[i]);
        let band = margin * (hi - lo);
        if !(band.is_finite() && band > 0.0) {
            return 0.0;
        }
        let q = self.q[i];
        let gain = self.options.limit_gain;
        if q - lo < band {
            gain * (1.0 - (q - lo) / band)
        } else if hi - q < band {
            -gain * (1.0 - (hi - q) / band)
        } else {
            0.0
        }
    }

    /// Locks every free joint whose step crosses a limit, setting its step to reach the limit;
    /// `true` if any was locked.
    fn lock_violators(&mut self) -> bool {
        let mut any = false;
        for i in 0..self.q.len() {
            let target = self.q[i] + self.step[i];
            let (lo, hi) = (self.limits.lower[i], self.limits.upper[i]);
            if !self.locked[i] && (target < lo || target > hi) {
                self.locked[i] = true;
                self.step[i] = target.clamp(lo, hi) - self.q[i];
                any = true;
            }
        }
        any
    }
}

fn add_diagonal(a: &Matrix6<f64>, d: &Vector6<f64>) -> Matrix6<f64> {
    let mut m = *a;
    for i in 0..6 {
        m[(i, i)] += d[i];
    }
    m
}

impl IkSolver for LevenbergMarquardt {
    fn chain(&self) -> &Arc<Chain> {
        &self.chain
    }

    fn lower_limits(&self) -> &[f64] {
        &self.limits.lower
    }

    fn upper_limits(&self) -> &[f64] {
        &self.limits.upper
    }

    fn set_limits(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), IkError> {
        self.limits = Limits::new(&self.chain, lower, upper)?;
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
        self.limits.check_seed(&self.chain, seed)?;
        check_output(&self.chain, q_out)?;
        let run = self.run(&target, seed);
        q_out.copy_from_slice(&self.q);
        run.into_result(0)
    }
}

impl Run {
    pub(crate) fn into_result(self, restarts: usize) -> Result<IkReport, IkError> {
        if self.converged {
            Ok(IkReport {
                iterations: self.iterations,
                restarts,
                position_error: self.position_error,
                angle_error: self.angle_error,
            })
        } else {
            Err(IkError::NotConverged {
                iterations: self.iterations,
                position_error: self.position_error,
                angle_error: self.angle_error,
            })
        }
    }
}
