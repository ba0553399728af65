//! RRT as the seed's Algorithm 2.

use rand::{Rng, RngExt};

use crate::planner::{Search, check_positive, check_probability, steer, straight};
use crate::tree::Tree;
use crate::{
    DiscreteMotionValidator, JointSpace, MotionValidator, Path, PlanError, Planner, Problem,
    Simplifier, StateValidityChecker, Termination,
};

/// Options of [`Rrt`].
///
/// ```
/// let options = reach_planning::RrtOptions { goal_bias: 0.1, ..Default::default() };
/// assert_eq!(options.step_size, None);
/// assert!(options.try_direct);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtOptions {
    /// Probability of sampling the goal instead of a uniform state (0 to 1; default 0.05).
    pub goal_bias: f64,
    /// Largest edge added to the tree (weighted metric). `None` (the default) adds the
    /// sample itself, as Algorithm 2 does.
    pub step_size: Option<f64>,
    /// Return `[start, goal]` when the straight line is valid (Algorithm 2, line 5;
    /// default `true`).
    pub try_direct: bool,
    /// Greedily remove waypoints from the result ([`Simplifier::reduce_vertices`];
    /// default `false`, as the seed returned the raw tree path).
    pub simplify: bool,
}

impl Default for RrtOptions {
    fn default() -> Self {
        Self {
            goal_bias: 0.05,
            step_size: None,
            try_direct: true,
            simplify: false,
        }
    }
}

/// The seed's Algorithm 2: a single tree from the start; the straight line is tried
/// first; a random state (the goal with probability `goal_bias`) is joined to its nearest
/// node if the edge is valid, and after each new node the goal itself is tried. The
/// termination's iteration budget plays the role of `N_samples`.
///
/// Algorithm 2 checks the sample for collision before the edge; here the edge check
/// starts with its far end, the sample, which is the same test in the same order.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{JointSpace, Planner, Problem, Rrt, Termination};
///
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// let problem = Problem::new(space, vec![-0.8, 0.0], vec![0.8, 0.0])?;
/// let mut wall = |q: &[f64]| q[0].abs() > 0.05 || q[1] > 0.6;
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
/// let path = Rrt::default().solve(&problem, &mut wall, &mut rng, &mut Termination::iterations(10_000))?;
/// assert!(path.len() >= 3);
/// assert_eq!(path.last(), Some(&[0.8, 0.0][..]));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Rrt<M = DiscreteMotionValidator> {
    options: RrtOptions,
    motion: M,
    tree: Tree,
    goal: Vec<f64>,
    q_rand: Vec<f64>,
    q_new: Vec<f64>,
    simplifier: Simplifier,
}

impl Default for Rrt {
    fn default() -> Self {
        Self::from_parts(RrtOptions::default(), DiscreteMotionValidator::default())
    }
}

impl Rrt {
    /// An RRT with `options` and the default [`DiscreteMotionValidator`].
    ///
    /// # Errors
    /// [`PlanError::InvalidParameter`] for a goal bias outside [0, 1] or a step size that
    /// is not finite and positive.
    ///
    /// ```
    /// use reach_planning::{Rrt, RrtOptions};
    /// assert!(Rrt::new(RrtOptions { step_size: Some(0.5), ..Default::default() }).is_ok());
    /// assert!(Rrt::new(RrtOptions { goal_bias: 1.5, ..Default::default() }).is_err());
    /// ```
    pub fn new(options: RrtOptions) -> Result<Self, PlanError> {
        check_probability("goal_bias", options.goal_bias)?;
        if let Some(step) = options.step_size {
            check_positive("step_size", step)?;
        }
        Ok(Self::from_parts(
            options,
            DiscreteMotionValidator::default(),
        ))
    }
}

impl<M: MotionValidator> Rrt<M> {
    fn from_parts(options: RrtOptions, motion: M) -> Self {
        Self {
            options,
            motion,
            tree: Tree::default(),
            goal: Vec::new(),
            q_rand: Vec::new(),
            q_new: Vec::new(),
            simplifier: Simplifier::new(),
        }
    }

    /// The same planner checking edges with `motion`.
    ///
    /// ```
    /// use reach_planning::{DiscreteMotionValidator, Rrt};
    /// let rrt = Rrt::default().with_motion_validator(DiscreteMotionValidator::new(0.01)?);
    /// assert_eq!(rrt.motion_validator().resolution(), 0.01);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_motion_validator<N: MotionValidator>(self, motion: N) -> Rrt<N> {
        Rrt::from_parts(self.options, motion)
    }

    /// The options.
    ///
    /// ```
    /// assert_eq!(reach_planning::Rrt::default().options().goal_bias, 0.05);
    /// ```
    pub fn options(&self) -> &RrtOptions {
        &self.options
    }

    /// The motion validator.
    ///
    /// ```
    /// assert_eq!(reach_planning::Rrt::default().motion_validator().resolution(), 1.0 / 32.0);
    /// ```
    pub fn motion_validator(&self) -> &M {
        &self.motion
    }

    /// Algorithm 2 from line 5 on, for a valid `start` and `goal`.
    fn plan(
        &mut self,
        space: &JointSpace,
        start: &[f64],
        goal: &[f64],
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError> {
        if self.options.try_direct && self.motion.is_motion_valid(space, validity, start, goal) {
            return Ok(straight(start, goal));
        }
        let dof = space.dof();
        self.q_rand.resize(dof, 0.0);
        self.q_new.resize(dof, 0.0);
        self.tree.reset(start);
        while !stop.should_stop() {
            if self.options.goal_bias > 0.0 && rng.random::<f64>() < self.options.goal_bias {
                self.q_rand.copy_from_slice(goal);
            } else {
                space.sample(rng, &mut self.q_rand);
            }
            let near = self.tree.nearest(&self.q_rand, space);
            match self.options.step_size {
                Some(step) => {
                    steer(
                        space,
                        self.tree.state(near),
                        &self.q_rand,
                        step,
                        &mut self.q_new,
                    );
                }
                None => self.q_new.copy_from_slice(&self.q_rand),
            }
            if !self
                .motion
                .is_motion_valid(space, validity, self.tree.state(near), &self.q_new)
            {
                continue;
            }
            let node = self.tree.push(&self.q_new, near);
            let reached = self.q_new == goal
                || self
                    .motion
                    .is_motion_valid(space, validity, &self.q_new, goal);
            if reached {
                return Ok(self.extract(node, goal, space, validity));
            }
        }
        Err(stop.timeout())
    }

    fn extract(
        &mut self,
        node: usize,
        goal: &[f64],
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
    ) -> Path {
        let mut path = Path::new(space.dof());
        self.tree.push_branch_reversed(node, &mut path);
        if path.last() != Some(goal) {
            path.push_unchecked(goal);
        }
        if self.options.simplify {
            self.simplifier
                .reduce_vertices(&mut path, space, validity, &mut self.motion);
        }
        path
    }
}

impl<M: MotionValidator> Planner for Rrt<M> {
    fn name(&self) -> &'static str {
        "rrt"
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

impl<M: MotionValidator> Search for Rrt<M> {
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
        self.plan(problem.space(), problem.start(), goal, validity, rng, stop)
    }
}
