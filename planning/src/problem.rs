//! Planning problems: a space, a start and a goal.

use rand::Rng;

use crate::{JointSpace, PlanError, StateValidityChecker};

/// A set of goal states, for goals such as "any arm pose with the gripper over the block".
///
/// Regions are `Send + Sync`, so problems can be planned on several threads
/// ([`solve_batch`](crate::solve_batch)).
///
/// Planners need concrete goal states to grow trees towards, so a region must be able to
/// sample them; each planner samples until it finds one that is inside the bounds and
/// valid (up to [`GOAL_SAMPLE_ATTEMPTS`] tries) and plans to it.
///
/// ```
/// use reach_planning::{GoalRegion, GoalTolerance};
/// use rand::SeedableRng;
///
/// let region = GoalTolerance::new(vec![1.0, 1.0], 0.1)?;
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
/// let mut q = [0.0; 2];
/// assert!(region.sample_goal(&mut rng, &mut q));
/// assert!(region.is_satisfied(&q));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
pub trait GoalRegion: std::fmt::Debug + Send + Sync {
    /// Whether `q` reaches the goal.
    fn is_satisfied(&self, q: &[f64]) -> bool;

    /// Writes a state of the region into `out`; `false` if the region could not produce one.
    fn sample_goal(&self, rng: &mut dyn Rng, out: &mut [f64]) -> bool;

    /// Goal states known in advance, flat (`dof` values each), best first: for a pose goal,
    /// the collision-free IK solutions nearest the start first. Empty (the default) for a
    /// region that only samples. When there are some, [`Problem::prepare`] takes the first
    /// valid one instead of sampling, and [`RrtConnect`](crate::RrtConnect) grows its goal
    /// tree from all of them at once, so the path ends at whichever it reaches first.
    ///
    /// ```
    /// use reach_planning::{GoalRegion, GoalTolerance};
    /// let region = GoalTolerance::new(vec![0.0], 0.1)?;
    /// assert!(region.goal_states().is_empty());
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    fn goal_states(&self) -> &[f64] {
        &[]
    }
}

/// A finite set of goal configurations, such as the IK solutions of a tool pose (the
/// pose-goal adapter: `reach_ik::PoseGoal::solutions` computes collision-free solutions
/// nearest the start first, and this set hands them to the planners).
///
/// A state satisfies the set when it equals one of its states to within 1e-9 in every
/// joint (modulo 2 pi on the space's continuous joints, since planned paths are unwrapped).
/// [`GoalRegion::goal_states`] returns the states in the order given, so single-goal
/// planners plan to the first valid one and [`RrtConnect`](crate::RrtConnect) to all.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{GoalSet, JointSpace, Planner, Problem, RrtConnect, Termination};
///
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// // Two goals; the nearer one is walled off, so the path ends at the other.
/// let goals = GoalSet::new(&space, vec![0.5, 0.0, -0.5, 0.0])?;
/// let problem = Problem::with_region(space, vec![0.0, 0.0], Box::new(goals))?;
/// let mut validity = |q: &[f64]| (q[0] - 0.25).abs() > 0.05;
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
/// let path = RrtConnect::default().solve(&problem, &mut validity, &mut rng, &mut Termination::iterations(1000))?;
/// assert_eq!(path.last(), Some(&[-0.5, 0.0][..]));
/// assert!(problem.is_goal(path.last().unwrap()));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct GoalSet {
    dof: usize,
    states: Vec<f64>,
    continuous: Vec<bool>,
}

/// Per-joint slack of [`GoalSet`]'s membership test.
const GOAL_SET_SLACK: f64 = 1e-9;

impl GoalSet {
    /// The set of `states` (flat, `space.dof()` values each, best first).
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] for an empty set or a length that is not a multiple of
    /// the space's dof, [`PlanError::NonFinite`] or [`PlanError::OutOfBounds`] for a state
    /// that does not fit the space (named `"goal state"`).
    ///
    /// ```
    /// use reach_planning::{GoalSet, JointSpace, PlanError};
    /// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
    /// assert_eq!(GoalSet::new(&space, vec![0.0; 4])?.len(), 2);
    /// assert!(matches!(GoalSet::new(&space, vec![0.0; 3]), Err(PlanError::WrongLength { .. })));
    /// assert!(matches!(GoalSet::new(&space, vec![0.0, f64::NAN]), Err(PlanError::NonFinite { .. })));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn new(space: &JointSpace, states: Vec<f64>) -> Result<Self, PlanError> {
        let dof = space.dof();
        if states.is_empty() || !states.len().is_multiple_of(dof) {
            return Err(PlanError::WrongLength {
                what: "goal states",
                expected: dof,
                got: states.len() % dof,
            });
        }
        for q in states.chunks_exact(dof) {
            space.check_state("goal state", q)?;
        }
        Ok(Self {
            dof,
            states,
            continuous: space.continuous().to_vec(),
        })
    }

    /// Number of states.
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![-1.0], vec![1.0])?;
    /// assert_eq!(reach_planning::GoalSet::new(&space, vec![0.1, 0.2, 0.3])?.len(), 3);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn len(&self) -> usize {
        self.states.len() / self.dof
    }

    /// Whether the set is empty (never, for a set that was built).
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![-1.0], vec![1.0])?;
    /// assert!(!reach_planning::GoalSet::new(&space, vec![0.0])?.is_empty());
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// State `i`, if there is one.
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![-1.0], vec![1.0])?;
    /// let set = reach_planning::GoalSet::new(&space, vec![0.1, 0.2])?;
    /// assert_eq!(set.state(1), Some(&[0.2][..]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn state(&self, i: usize) -> Option<&[f64]> {
        self.states.get(i * self.dof..(i + 1) * self.dof)
    }

    fn matches(&self, q: &[f64], s: &[f64]) -> bool {
        q.iter().zip(s).zip(&self.continuous).all(|((x, y), &c)| {
            let d = if c { crate::space::wrap(x - y) } else { x - y };
            d.abs() <= GOAL_SET_SLACK
        })
    }
}

impl GoalRegion for GoalSet {
    fn is_satisfied(&self, q: &[f64]) -> bool {
        q.len() == self.dof
            && self
                .states
                .chunks_exact(self.dof)
                .any(|s| self.matches(q, s))
    }

    fn sample_goal(&self, rng: &mut dyn Rng, out: &mut [f64]) -> bool {
        use rand::RngExt;
        if out.len() != self.dof {
            return false;
        }
        let i = rng.random_range(0..self.len());
        out.copy_from_slice(&self.states[i * self.dof..(i + 1) * self.dof]);
        true
    }

    fn goal_states(&self) -> &[f64] {
        &self.states
    }
}

/// Tries of [`GoalRegion::sample_goal`] before a planner reports
/// [`PlanError::InvalidGoal`].
///
/// ```
/// assert!(reach_planning::GOAL_SAMPLE_ATTEMPTS >= 100);
/// ```
pub const GOAL_SAMPLE_ATTEMPTS: usize = 1000;

/// The box of states within `tolerance` of a configuration in every joint.
///
/// ```
/// use reach_planning::{GoalRegion, GoalTolerance};
///
/// let region = GoalTolerance::new(vec![0.0, 0.0], 0.05)?;
/// assert!(region.is_satisfied(&[0.05, -0.01]));
/// assert!(!region.is_satisfied(&[0.06, 0.0]));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct GoalTolerance {
    center: Vec<f64>,
    tolerance: f64,
}

impl GoalTolerance {
    /// The region `|q_j - center_j| <= tolerance` for every joint `j`.
    ///
    /// # Errors
    /// [`PlanError::NonFinite`] for a non-finite centre, [`PlanError::InvalidParameter`]
    /// unless `tolerance` is finite and non-negative.
    ///
    /// ```
    /// assert!(reach_planning::GoalTolerance::new(vec![0.0], -1.0).is_err());
    /// ```
    pub fn new(center: Vec<f64>, tolerance: f64) -> Result<Self, PlanError> {
        crate::space::check_finite("goal centre", &center)?;
        crate::planner::check_non_negative("tolerance", tolerance)?;
        Ok(Self { center, tolerance })
    }

    /// The centre configuration.
    ///
    /// ```
    /// let r = reach_planning::GoalTolerance::new(vec![0.5], 0.1)?;
    /// assert_eq!(r.center(), &[0.5]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn center(&self) -> &[f64] {
        &self.center
    }
}

impl GoalRegion for GoalTolerance {
    fn is_satisfied(&self, q: &[f64]) -> bool {
        q.len() == self.center.len()
            && q.iter()
                .zip(&self.center)
                .all(|(x, c)| (x - c).abs() <= self.tolerance)
    }

    fn sample_goal(&self, rng: &mut dyn Rng, out: &mut [f64]) -> bool {
        use rand::RngExt;
        if out.len() != self.center.len() {
            return false;
        }
        for (o, c) in out.iter_mut().zip(&self.center) {
            let u: f64 = rng.random();
            *o = c + (2.0 * u - 1.0) * self.tolerance;
        }
        true
    }
}

/// What a problem asks to reach.
///
/// ```
/// use reach_planning::{Goal, GoalTolerance};
///
/// let exact = Goal::State(vec![1.0, 2.0]);
/// let region = Goal::Region(Box::new(GoalTolerance::new(vec![1.0, 2.0], 0.1)?));
/// assert!(matches!(exact, Goal::State(_)));
/// assert!(matches!(region, Goal::Region(_)));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug)]
pub enum Goal {
    /// One goal configuration.
    State(Vec<f64>),
    /// Any state of a region.
    Region(Box<dyn GoalRegion>),
}

/// A planning query: the space, a start state and a goal.
///
/// Built with [`Problem::new`] or [`Problem::with_region`], which check lengths,
/// finiteness and bounds, so planners only have to ask the validity checker about the
/// start and goal.
///
/// ```
/// use reach_planning::{JointSpace, Problem};
///
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// let problem = Problem::new(space, vec![-0.5, 0.0], vec![0.5, 0.0])?;
/// assert_eq!(problem.start(), &[-0.5, 0.0]);
/// assert_eq!(problem.goal_state(), Some(&[0.5, 0.0][..]));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug)]
pub struct Problem {
    space: JointSpace,
    start: Vec<f64>,
    goal: Goal,
}

impl Problem {
    /// A problem from `start` to the single state `goal`.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`], [`PlanError::NonFinite`] or [`PlanError::OutOfBounds`]
    /// for a start or goal that does not fit the space.
    ///
    /// ```
    /// use reach_planning::{JointSpace, PlanError, Problem};
    ///
    /// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
    /// let err = Problem::new(space, vec![0.0, 0.0], vec![2.0, 0.0]).unwrap_err();
    /// assert!(matches!(err, PlanError::OutOfBounds { what: "goal", joint: 0, .. }));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn new(space: JointSpace, start: Vec<f64>, goal: Vec<f64>) -> Result<Self, PlanError> {
        space.check_state("start", &start)?;
        space.check_state("goal", &goal)?;
        Ok(Self {
            space,
            start,
            goal: Goal::State(goal),
        })
    }

    /// A problem from `start` to any state of `region`.
    ///
    /// # Errors
    /// As [`Problem::new`] for the start.
    ///
    /// ```
    /// use reach_planning::{GoalTolerance, JointSpace, Problem};
    ///
    /// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
    /// let region = GoalTolerance::new(vec![0.5, 0.5], 0.1)?;
    /// let problem = Problem::with_region(space, vec![0.0; 2], Box::new(region))?;
    /// assert!(problem.goal_state().is_none());
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_region(
        space: JointSpace,
        start: Vec<f64>,
        region: Box<dyn GoalRegion>,
    ) -> Result<Self, PlanError> {
        space.check_state("start", &start)?;
        Ok(Self {
            space,
            start,
            goal: Goal::Region(region),
        })
    }

    /// The joint space.
    ///
    /// ```
    /// use reach_planning::{JointSpace, Problem};
    /// let space = JointSpace::new(vec![-2.0; 7], vec![2.0; 7])?;
    /// let p = Problem::new(space, vec![0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0],
    ///     vec![0.1, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0])?;
    /// assert_eq!(p.space().dof(), 7);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn space(&self) -> &JointSpace {
        &self.space
    }

    /// The start state.
    ///
    /// ```
    /// use reach_planning::{JointSpace, Problem};
    /// let p = Problem::new(JointSpace::new(vec![0.0], vec![1.0])?, vec![0.2], vec![0.8])?;
    /// assert_eq!(p.start(), &[0.2]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// The goal.
    ///
    /// ```
    /// use reach_planning::{Goal, JointSpace, Problem};
    /// let p = Problem::new(JointSpace::new(vec![0.0], vec![1.0])?, vec![0.2], vec![0.8])?;
    /// assert!(matches!(p.goal(), Goal::State(g) if g == &[0.8]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn goal(&self) -> &Goal {
        &self.goal
    }

    /// The goal configuration, if the goal is a single state.
    ///
    /// ```
    /// use reach_planning::{JointSpace, Problem};
    /// let p = Problem::new(JointSpace::new(vec![0.0], vec![1.0])?, vec![0.2], vec![0.8])?;
    /// assert_eq!(p.goal_state(), Some(&[0.8][..]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn goal_state(&self) -> Option<&[f64]> {
        match &self.goal {
            Goal::State(g) => Some(g),
            Goal::Region(_) => None,
        }
    }

    /// Whether `q` reaches the goal (equals the goal state, modulo 2 pi to within 1e-9 on
    /// continuous joints, or satisfies the region).
    ///
    /// ```
    /// use reach_planning::{JointSpace, Problem};
    /// let p = Problem::new(JointSpace::new(vec![0.0], vec![1.0])?, vec![0.2], vec![0.8])?;
    /// assert!(p.is_goal(&[0.8]));
    /// assert!(!p.is_goal(&[0.7]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn is_goal(&self, q: &[f64]) -> bool {
        match &self.goal {
            Goal::State(g) if self.space.has_continuous() => {
                // Unwrapped paths end at the goal modulo 2 pi on continuous joints.
                q.len() == g.len()
                    && (0..g.len()).all(|j| {
                        let d = q[j] - g[j];
                        if self.space.continuous()[j] {
                            crate::space::wrap(d).abs() <= 1e-9
                        } else {
                            d == 0.0
                        }
                    })
            }
            Goal::State(g) => g.as_slice() == q,
            Goal::Region(r) => r.is_satisfied(q),
        }
    }

    /// Checks the start and goal with `validity` and writes the goal state to plan to into
    /// `goal_out` (for a region: its first valid [`goal_states`](GoalRegion::goal_states)
    /// entry, else the first in-bounds valid sample). Planners call this first.
    ///
    /// # Errors
    /// [`PlanError::InvalidStart`], [`PlanError::InvalidGoal`], or
    /// [`PlanError::WrongLength`] if `goal_out` does not have `dof` entries.
    ///
    /// ```
    /// use reach_planning::{JointSpace, PlanError, Problem};
    /// use rand::SeedableRng;
    ///
    /// let p = Problem::new(JointSpace::new(vec![0.0], vec![1.0])?, vec![0.2], vec![0.8])?;
    /// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    /// let mut goal = [0.0];
    /// let mut below_half = |q: &[f64]| q[0] < 0.5;
    /// assert_eq!(p.prepare(&mut below_half, &mut rng, &mut goal), Err(PlanError::InvalidGoal));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn prepare(
        &self,
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        goal_out: &mut [f64],
    ) -> Result<(), PlanError> {
        crate::space::check_len("goal buffer", self.space.dof(), goal_out.len())?;
        if !validity.is_valid(&self.start) {
            return Err(PlanError::InvalidStart);
        }
        match &self.goal {
            Goal::State(g) => {
                goal_out.copy_from_slice(g);
                if validity.is_valid(g) {
                    Ok(())
                } else {
                    Err(PlanError::InvalidGoal)
                }
            }
            Goal::Region(r) => self.sample_region(r.as_ref(), validity, rng, goal_out),
        }
    }

    fn sample_region(
        &self,
        region: &dyn GoalRegion,
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        out: &mut [f64],
    ) -> Result<(), PlanError> {
        let dof = self.space.dof();
        for g in region.goal_states().chunks_exact(dof) {
            if self.space.contains(g) && validity.is_valid(g) {
                out.copy_from_slice(g);
                return Ok(());
            }
        }
        for _ in 0..GOAL_SAMPLE_ATTEMPTS {
            if region.sample_goal(rng, out)
                && self.space.contains(out)
                && region.is_satisfied(out)
                && validity.is_valid(out)
            {
                return Ok(());
            }
        }
        Err(PlanError::InvalidGoal)
    }
}
