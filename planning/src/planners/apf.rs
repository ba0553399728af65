//! Artificial potential field planner.

use std::fmt;

use rand::{Rng, RngExt};

use crate::planner::{Search, check_positive};
use crate::{
    DiscreteMotionValidator, JointSpace, MotionValidator, Path, PlanError, Planner, Problem,
    Simplifier, StateValidityChecker, Termination,
};

/// Options of [`PotentialField`].
///
/// ```
/// let options = reach_planning::PotentialFieldOptions { step: 0.02, ..Default::default() };
/// assert_eq!(options.influence, 0.1);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PotentialFieldOptions {
    /// Length of one descent step in joint space (default 0.05).
    pub step: f64,
    /// Weight of the attraction to the goal (default 1). Attraction is conic: a unit
    /// vector towards the goal times this gain, whatever the distance.
    pub attractive_gain: f64,
    /// Weight of the repulsion (default 0.01). The repulsive potential is
    /// `gain / 2 (1/c - 1/influence)^2` for a clearance `c` below `influence`.
    pub repulsive_gain: f64,
    /// Clearance (units of the clearance callback, e.g. metres) below which obstacles
    /// repel (default 0.1).
    pub influence: f64,
    /// Joint offset of the central differences that estimate the clearance gradient
    /// (default 1e-3).
    pub gradient_delta: f64,
    /// Within this joint distance of the goal the straight line to it is tried (default 0.5).
    pub connect_radius: f64,
    /// Iterations without progress towards the goal that count as a local minimum
    /// (default 20).
    pub stall_iterations: usize,
    /// Random steps taken on the first escape from a local minimum; the k-th escape
    /// takes k times as many (default 100). Each random step counts as an iteration.
    pub random_walk_steps: usize,
    /// Escapes tried before giving up with [`PlanError::NoPath`] (default 500).
    pub max_escapes: usize,
    /// Greedily remove waypoints from the result (default `true`: a descent leaves one
    /// waypoint per step).
    pub simplify: bool,
}

impl Default for PotentialFieldOptions {
    fn default() -> Self {
        Self {
            step: 0.05,
            attractive_gain: 1.0,
            repulsive_gain: 0.01,
            influence: 0.1,
            gradient_delta: 1e-3,
            connect_radius: 0.5,
            stall_iterations: 20,
            random_walk_steps: 100,
            max_escapes: 500,
            simplify: true,
        }
    }
}

/// Gradient descent on an attractive plus repulsive potential, with random walks of
/// growing length out of local minima: the classic potential field (Khatib 1986) the seed
/// compared against, with the escape of randomized potential fields (Barraquand and
/// Latombe 1991).
///
/// Repulsion comes from a clearance callback `FnMut(&[f64]) -> f64` (distance from the
/// robot at `q` to the nearest obstacle; any unit, matched by `influence`); its gradient is
/// estimated by central differences. Every step is still checked with the validity checker
/// and motion validator, so the path is valid whatever the callback returns.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{JointSpace, Planner, PotentialField, PotentialFieldOptions, Problem, Termination};
///
/// let space = JointSpace::new(vec![-2.0; 2], vec![2.0; 2])?;
/// let problem = Problem::new(space, vec![-1.5, 0.1], vec![1.5, 0.0])?;
/// // A round obstacle of radius 0.3 at the origin.
/// let clearance = |q: &[f64]| (q[0] * q[0] + q[1] * q[1]).sqrt() - 0.3;
/// let mut validity = |q: &[f64]| (q[0] * q[0] + q[1] * q[1]).sqrt() > 0.3;
/// let options = PotentialFieldOptions { influence: 0.5, repulsive_gain: 0.1, ..Default::default() };
/// let mut apf = PotentialField::new(options, clearance)?;
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
/// let path = apf.solve(&problem, &mut validity, &mut rng, &mut Termination::iterations(10_000))?;
/// assert_eq!(path.last(), Some(&[1.5, 0.0][..]));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
pub struct PotentialField<C, M = DiscreteMotionValidator> {
    options: PotentialFieldOptions,
    clearance: C,
    motion: M,
    goal: Vec<f64>,
    q: Vec<f64>,
    q_next: Vec<f64>,
    force: Vec<f64>,
    probe: Vec<f64>,
    simplifier: Simplifier,
}

impl<C, M: fmt::Debug> fmt::Debug for PotentialField<C, M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PotentialField")
            .field("options", &self.options)
            .field("motion", &self.motion)
            .finish_non_exhaustive()
    }
}

impl<C: FnMut(&[f64]) -> f64> PotentialField<C> {
    /// A potential field planner with `options`, repelled through `clearance`, checking
    /// edges with the default [`DiscreteMotionValidator`].
    ///
    /// # Errors
    /// [`PlanError::InvalidParameter`] unless the step, gains, influence, gradient delta
    /// and connect radius are finite and positive.
    ///
    /// ```
    /// use reach_planning::{PotentialField, PotentialFieldOptions};
    /// let bad = PotentialFieldOptions { step: 0.0, ..Default::default() };
    /// assert!(PotentialField::new(bad, |_: &[f64]| 1.0).is_err());
    /// ```
    pub fn new(options: PotentialFieldOptions, clearance: C) -> Result<Self, PlanError> {
        check_positive("step", options.step)?;
        check_positive("attractive_gain", options.attractive_gain)?;
        check_positive("repulsive_gain", options.repulsive_gain)?;
        check_positive("influence", options.influence)?;
        check_positive("gradient_delta", options.gradient_delta)?;
        check_positive("connect_radius", options.connect_radius)?;
        Ok(Self {
            options,
            clearance,
            motion: DiscreteMotionValidator::default(),
            goal: Vec::new(),
            q: Vec::new(),
            q_next: Vec::new(),
            force: Vec::new(),
            probe: Vec::new(),
            simplifier: Simplifier::new(),
        })
    }
}

impl<C: FnMut(&[f64]) -> f64, M: MotionValidator> PotentialField<C, M> {
    /// The same planner checking edges with `motion`.
    ///
    /// ```
    /// use reach_planning::{DiscreteMotionValidator, PotentialField, PotentialFieldOptions};
    /// let apf = PotentialField::new(PotentialFieldOptions::default(), |_: &[f64]| 1.0)?
    ///     .with_motion_validator(DiscreteMotionValidator::new(0.01)?);
    /// assert_eq!(apf.motion_validator().resolution(), 0.01);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_motion_validator<N: MotionValidator>(self, motion: N) -> PotentialField<C, N> {
        PotentialField {
            options: self.options,
            clearance: self.clearance,
            motion,
            goal: self.goal,
            q: self.q,
            q_next: self.q_next,
            force: self.force,
            probe: self.probe,
            simplifier: self.simplifier,
        }
    }

    /// The options.
    ///
    /// ```
    /// use reach_planning::{PotentialField, PotentialFieldOptions};
    /// let apf = PotentialField::new(PotentialFieldOptions::default(), |_: &[f64]| 1.0)?;
    /// assert_eq!(apf.options().step, 0.05);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn options(&self) -> &PotentialFieldOptions {
        &self.options
    }

    /// The motion validator.
    ///
    /// ```
    /// use reach_planning::{PotentialField, PotentialFieldOptions};
    /// let apf = PotentialField::new(PotentialFieldOptions::default(), |_: &[f64]| 1.0)?;
    /// assert_eq!(apf.motion_validator().resolution(), 1.0 / 32.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn motion_validator(&self) -> &M {
        &self.motion
    }

    fn descend(
        &mut self,
        space: &JointSpace,
        goal: &[f64],
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError> {
        let mut path = Path::new(space.dof());
        path.push_unchecked(&self.q);
        let (mut best, mut stalled, mut escapes) = (f64::INFINITY, 0, 0);
        while !stop.should_stop() {
            let to_goal = space.joint_distance(&self.q, goal);
            if to_goal <= self.options.connect_radius
                && self.motion.is_motion_valid(space, validity, &self.q, goal)
            {
                path.push_unchecked(goal);
                return Ok(path);
            }
            if to_goal < best - 0.1 * self.options.step {
                (best, stalled) = (to_goal, 0);
            } else {
                stalled += 1;
            }
            if stalled >= self.options.stall_iterations {
                escapes += 1;
                if escapes > self.options.max_escapes {
                    return Err(PlanError::NoPath);
                }
                // Longer walks after each failed escape (as in randomized potential
                // fields), to leave wider basins.
                let steps = self.options.random_walk_steps.saturating_mul(escapes);
                if !self.random_walk(space, validity, rng, steps, stop, &mut path) {
                    break;
                }
                (best, stalled) = (space.joint_distance(&self.q, goal), 0);
                continue;
            }
            self.compute_force(space, goal, to_goal);
            self.step_along_force(space, validity, &mut path);
        }
        Err(stop.timeout())
    }

    /// Writes the negative potential gradient at `q` into `force`.
    fn compute_force(&mut self, space: &JointSpace, goal: &[f64], to_goal: f64) {
        let o = self.options;
        // Towards the goal the short way round on continuous joints.
        space.difference_into(&self.q, goal, &mut self.force);
        for f in &mut self.force {
            *f *= o.attractive_gain / to_goal.max(f64::MIN_POSITIVE);
        }
        let c = (self.clearance)(&self.q);
        // A NaN clearance counts as far from obstacles.
        if c.is_nan() || c >= o.influence {
            return;
        }
        // Clearance floored so a touching or penetrating state still gets a finite push.
        let c = c.max(1e-6);
        let scale = o.repulsive_gain * (1.0 / c - 1.0 / o.influence) / (c * c);
        self.probe.copy_from_slice(&self.q);
        for j in 0..self.q.len() {
            let x = self.q[j];
            self.probe[j] = x + o.gradient_delta;
            let up = (self.clearance)(&self.probe);
            self.probe[j] = x - o.gradient_delta;
            let down = (self.clearance)(&self.probe);
            self.probe[j] = x;
            let grad = (up - down) / (2.0 * o.gradient_delta);
            if grad.is_finite() {
                self.force[j] += scale * grad;
            }
        }
    }

    /// Moves one step along `force` if that motion is valid.
    fn step_along_force(
        &mut self,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
        path: &mut Path,
    ) {
        let norm = self.force.iter().map(|f| f * f).sum::<f64>().sqrt();
        if norm.is_nan() || norm <= 1e-12 {
            return;
        }
        let step = self.options.step / norm;
        for ((n, q), f) in self.q_next.iter_mut().zip(&self.q).zip(&self.force) {
            *n = q + step * f;
        }
        space.clamp(&mut self.q_next);
        if self
            .motion
            .is_motion_valid(space, validity, &self.q, &self.q_next)
        {
            std::mem::swap(&mut self.q, &mut self.q_next);
            path.push_unchecked(&self.q);
        }
    }

    /// Random valid steps of length `step`, to leave a local minimum; `false` if `stop`
    /// fired on the way.
    fn random_walk(
        &mut self,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        steps: usize,
        stop: &mut Termination<'_>,
        path: &mut Path,
    ) -> bool {
        for _ in 0..steps {
            if stop.should_stop() {
                return false;
            }
            for f in &mut self.force {
                *f = rng.random::<f64>() * 2.0 - 1.0;
            }
            self.step_along_force(space, validity, path);
        }
        true
    }
}

impl<C: FnMut(&[f64]) -> f64, M: MotionValidator> Planner for PotentialField<C, M> {
    fn name(&self) -> &'static str {
        "apf"
    }

    fn solve(
        &mut self,
        problem: &Problem,
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError> {
        crate::planner::solve(self, problem, validity, rng, stop)
    }
}

impl<C: FnMut(&[f64]) -> f64, M: MotionValidator> Search for PotentialField<C, M> {
    fn goal_buffer(&mut self) -> &mut Vec<f64> {
        &mut self.goal
    }

    fn search(
        &mut self,
        problem: &Problem,
        goal: &[f64],
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError> {
        let (space, dof) = (problem.space(), problem.space().dof());
        for buf in [
            &mut self.q,
            &mut self.q_next,
            &mut self.force,
            &mut self.probe,
        ] {
            buf.resize(dof, 0.0);
        }
        self.q.copy_from_slice(problem.start());
        let mut path = self.descend(space, goal, validity, rng, stop)?;
        if self.options.simplify {
            self.simplifier
                .reduce_vertices(&mut path, space, validity, &mut self.motion);
        }
        Ok(path)
    }
}
