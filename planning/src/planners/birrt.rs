//! Bidirectional RRT as the seed's Algorithm 1.

use rand::Rng;

use crate::planner::{Search, check_positive, steer, straight};
use crate::tree::Tree;
use crate::{
    DiscreteMotionValidator, JointSpace, MotionValidator, Path, PlanError, Planner, Problem,
    Simplifier, StateValidityChecker, Termination,
};

/// Options of [`BiRrt`].
///
/// ```
/// let options = reach_planning::BiRrtOptions::default();
/// assert_eq!(options.step_size, None);
/// assert!(!options.try_direct);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BiRrtOptions {
    /// Largest edge added to either tree (weighted metric). `None` (the default) joins the
    /// sample itself, as Algorithm 1 does.
    pub step_size: Option<f64>,
    /// Return `[start, goal]` when the straight line is valid (default `false`: Algorithm
    /// 1 has no such test).
    pub try_direct: bool,
    /// Greedily remove waypoints from the result (default `false`).
    pub simplify: bool,
}

/// The seed's Algorithm 1: one tree from the start and one from the goal; each iteration
/// draws a valid random state and tries to join it to the nearest node of each tree. The
/// search ends when one sample has joined both trees.
///
/// With a step size each tree grows at most that far towards the sample, and the trees
/// meet when both reach it.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{BiRrt, JointSpace, Planner, Problem, Termination};
///
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// let problem = Problem::new(space, vec![-0.8, 0.0], vec![0.8, 0.0])?;
/// let mut wall = |q: &[f64]| q[0].abs() > 0.05 || q[1] > 0.6;
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
/// let path = BiRrt::default().solve(&problem, &mut wall, &mut rng, &mut Termination::iterations(10_000))?;
/// assert_eq!(path.first(), Some(&[-0.8, 0.0][..]));
/// assert_eq!(path.last(), Some(&[0.8, 0.0][..]));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone)]
pub struct BiRrt<M = DiscreteMotionValidator> {
    options: BiRrtOptions,
    motion: M,
    trees: [Tree; 2],
    goal: Vec<f64>,
    q_rand: Vec<f64>,
    q_new: Vec<f64>,
    simplifier: Simplifier,
}

impl Default for BiRrt {
    fn default() -> Self {
        Self::from_parts(BiRrtOptions::default(), DiscreteMotionValidator::default())
    }
}

impl BiRrt {
    /// A bidirectional RRT with `options` and the default [`DiscreteMotionValidator`].
    ///
    /// # Errors
    /// [`PlanError::InvalidParameter`] for a step size that is not finite and positive.
    ///
    /// ```
    /// use reach_planning::{BiRrt, BiRrtOptions};
    /// assert!(BiRrt::new(BiRrtOptions { step_size: Some(-1.0), ..Default::default() }).is_err());
    /// ```
    pub fn new(options: BiRrtOptions) -> Result<Self, PlanError> {
        if let Some(step) = options.step_size {
            check_positive("step_size", step)?;
        }
        Ok(Self::from_parts(
            options,
            DiscreteMotionValidator::default(),
        ))
    }
}

impl<M: MotionValidator> BiRrt<M> {
    fn from_parts(options: BiRrtOptions, motion: M) -> Self {
        Self {
            options,
            motion,
            trees: Default::default(),
            goal: Vec::new(),
            q_rand: Vec::new(),
            q_new: Vec::new(),
            simplifier: Simplifier::new(),
        }
    }

    /// The same planner checking edges with `motion`.
    ///
    /// ```
    /// use reach_planning::{BiRrt, DiscreteMotionValidator};
    /// let p = BiRrt::default().with_motion_validator(DiscreteMotionValidator::new(0.01)?);
    /// assert_eq!(p.motion_validator().resolution(), 0.01);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_motion_validator<N: MotionValidator>(self, motion: N) -> BiRrt<N> {
        BiRrt::from_parts(self.options, motion)
    }

    /// The options.
    ///
    /// ```
    /// assert!(!reach_planning::BiRrt::default().options().simplify);
    /// ```
    pub fn options(&self) -> &BiRrtOptions {
        &self.options
    }

    /// The motion validator.
    ///
    /// ```
    /// assert_eq!(reach_planning::BiRrt::default().motion_validator().resolution(), 1.0 / 32.0);
    /// ```
    pub fn motion_validator(&self) -> &M {
        &self.motion
    }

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
        self.q_rand.resize(space.dof(), 0.0);
        self.q_new.resize(space.dof(), 0.0);
        self.trees[0].reset(start);
        self.trees[1].reset(goal);
        while !stop.should_stop() {
            space.sample(rng, &mut self.q_rand);
            if !validity.is_valid(&self.q_rand) {
                continue;
            }
            let a = self.grow(0, space, validity);
            let b = self.grow(1, space, validity);
            if let (Some(a), Some(b)) = (a, b) {
                return Ok(self.extract(a, b, space, validity));
            }
        }
        Err(stop.timeout())
    }

    /// Grows tree `t` towards the sample; the new node's index if it reached the sample.
    fn grow(
        &mut self,
        t: usize,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
    ) -> Option<usize> {
        let tree = &mut self.trees[t];
        let near = tree.nearest(&self.q_rand, space);
        let reached = match self.options.step_size {
            Some(step) => steer(space, tree.state(near), &self.q_rand, step, &mut self.q_new),
            None => {
                self.q_new.copy_from_slice(&self.q_rand);
                true
            }
        };
        if !self
            .motion
            .is_motion_valid(space, validity, tree.state(near), &self.q_new)
        {
            return None;
        }
        let node = tree.push(&self.q_new, near);
        reached.then_some(node)
    }

    fn extract(
        &mut self,
        a: usize,
        b: usize,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
    ) -> Path {
        let mut path = Path::new(space.dof());
        self.trees[0].push_branch_reversed(a, &mut path);
        // Node `b` is the same sample as node `a`: continue from its parent.
        let [_, goal_tree] = &self.trees;
        if let Some(parent) = goal_tree.parent(b) {
            goal_tree.push_branch(parent, &mut path);
        }
        if self.options.simplify {
            self.simplifier
                .reduce_vertices(&mut path, space, validity, &mut self.motion);
        }
        path
    }
}

impl<M: MotionValidator> Planner for BiRrt<M> {
    fn name(&self) -> &'static str {
        "birrt"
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

impl<M: MotionValidator> Search for BiRrt<M> {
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
