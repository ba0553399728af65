//! Checked linear joint interpolation (the seed's Eq. 21).

use rand::Rng;

use crate::planner::{Search, straight};
use crate::{
    DiscreteMotionValidator, MotionValidator, Path, PlanError, Planner, Problem,
    StateValidityChecker, Termination,
};

/// The straight joint-space line from start to goal, `q(a) = (1 - a) q_start + a q_goal`
/// (the seed's Eq. 21), checked edge-wise. Fails with [`PlanError::NoPath`] if the line
/// is blocked; it uses no randomness and no iterations.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{JointSpace, LinearPlanner, Planner, PlanError, Problem, Termination};
///
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// let problem = Problem::new(space, vec![-0.8, 0.0], vec![0.8, 0.0])?;
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
/// let mut planner = LinearPlanner::default();
///
/// let mut free = |_: &[f64]| true;
/// let path = planner.solve(&problem, &mut free, &mut rng, &mut Termination::iterations(1))?;
/// assert_eq!(path.len(), 2);
///
/// let mut wall = |q: &[f64]| q[0].abs() > 0.05;
/// let err = planner.solve(&problem, &mut wall, &mut rng, &mut Termination::iterations(1));
/// assert_eq!(err, Err(PlanError::NoPath));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone)]
pub struct LinearPlanner<M = DiscreteMotionValidator> {
    motion: M,
    goal: Vec<f64>,
}

impl Default for LinearPlanner {
    fn default() -> Self {
        Self {
            motion: DiscreteMotionValidator::default(),
            goal: Vec::new(),
        }
    }
}

impl LinearPlanner {
    /// A linear planner checking edges with the default [`DiscreteMotionValidator`].
    ///
    /// ```
    /// let _ = reach_planning::LinearPlanner::new();
    /// ```
    pub fn new() -> Self {
        Self::default()
    }
}

impl<M: MotionValidator> LinearPlanner<M> {
    /// The same planner checking edges with `motion`.
    ///
    /// ```
    /// use reach_planning::{DiscreteMotionValidator, LinearPlanner};
    /// let planner = LinearPlanner::new().with_motion_validator(DiscreteMotionValidator::new(0.01)?);
    /// assert_eq!(planner.motion_validator().resolution(), 0.01);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_motion_validator<N: MotionValidator>(self, motion: N) -> LinearPlanner<N> {
        LinearPlanner {
            motion,
            goal: self.goal,
        }
    }

    /// The motion validator.
    ///
    /// ```
    /// let planner = reach_planning::LinearPlanner::new();
    /// assert_eq!(planner.motion_validator().resolution(), 1.0 / 32.0);
    /// ```
    pub fn motion_validator(&self) -> &M {
        &self.motion
    }
}

impl<M: MotionValidator> Planner for LinearPlanner<M> {
    fn name(&self) -> &'static str {
        "linear"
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

impl<M: MotionValidator> Search for LinearPlanner<M> {
    fn goal_buffer(&mut self) -> &mut Vec<f64> {
        &mut self.goal
    }

    fn search(
        &mut self,
        problem: &Problem,
        goal: &[f64],
        validity: &mut dyn StateValidityChecker,
        _rng: &mut dyn Rng,
        _stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError> {
        let (space, start) = (problem.space(), problem.start());
        if self.motion.is_motion_valid(space, validity, start, goal) {
            Ok(straight(start, goal))
        } else {
            Err(PlanError::NoPath)
        }
    }
}
