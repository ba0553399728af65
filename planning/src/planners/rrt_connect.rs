//! RRT-Connect (Kuffner and LaValle, 2000), the fast default.

use rand::Rng;

use crate::planner::{
    Search, check_non_negative, check_positive, check_probability, steer, straight,
};
use crate::tree::Tree;
use crate::{
    DiscreteMotionValidator, Goal, JointSpace, MotionValidator, Path, PlanError, Planner, Problem,
    Simplifier, StateValidityChecker, Termination,
};

/// Options of [`RrtConnect`].
///
/// ```
/// let options = reach_planning::RrtConnectOptions { range: Some(0.5), ..Default::default() };
/// assert!(options.try_direct && options.simplify);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtConnectOptions {
    /// Longest edge of one extension step (weighted metric, radians for an arm). `None`
    /// (the default) takes a fifth of the space's [`JointSpace::extent`], as OMPL does:
    /// 2.6 rad for the Panda, where ranges of 2 to 3 needed the fewest collision checks on
    /// the 7-joint test problems (a range of 1 needed twice as many). Longer steps cross
    /// open space in fewer nodes; shorter ones thread narrow passages.
    pub range: Option<f64>,
    /// Return `[start, goal]` when the straight line is valid, before growing any tree
    /// (default `true`: most arm moves between nearby poses are straight lines).
    pub try_direct: bool,
    /// Greedily remove waypoints from the result with [`Simplifier::reduce_vertices`]
    /// (default `true`; a handful of edge checks that usually halve the path's length).
    pub simplify: bool,
    /// Random shortcut attempts after the vertex reduction ([`Simplifier::shortcut`];
    /// default 0).
    pub shortcut_attempts: usize,
    /// Extend the smaller tree each iteration instead of strictly alternating (default
    /// `true`), so a tree stuck in a cluttered corner gets the samples it needs.
    pub balance: bool,
    /// Dynamic-domain sampling (default on), see [`DynamicDomain`]; `None` samples the
    /// whole space for every node.
    pub dynamic_domain: Option<DynamicDomain>,
    /// Samples drawn near the straight line from the start to the goal ([`LineBias`]);
    /// `None` (the default) draws every sample uniformly from the bounds.
    pub line_bias: Option<LineBias>,
}

impl Default for RrtConnectOptions {
    fn default() -> Self {
        Self {
            range: None,
            try_direct: true,
            simplify: true,
            shortcut_attempts: 0,
            balance: true,
            dynamic_domain: Some(DynamicDomain::default()),
            line_bias: None,
        }
    }
}

/// Samples drawn near the straight line from the start to the (first) goal: with
/// probability `probability` a sample is [`JointSpace::sample_near_segment`] of that line
/// with offsets up to `spread` along each joint, else uniform in the bounds. Where the
/// line itself is blocked, most problems have a way round close to it: the trees then
/// grow along it rather than across the whole space, so they meet after fewer steps and
/// their path is shorter. The uniform samples keep the search complete.
///
/// The defaults, 0.9 and 1.5 rad, were the fastest of those tried on MotionBenchMaker's
/// Panda problems (`planning_benchmark --queries`); against uniform sampling they cut the
/// `cage` family's median planning time to about a third and the p95 by more than half.
/// The planning guide gives the figures and the command.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{JointSpace, LineBias, Planner, Problem, RrtConnect, RrtConnectOptions, Termination};
///
/// let bias = LineBias::default();
/// assert_eq!((bias.probability, bias.spread), (0.9, 1.5));
/// // A wall across the line, with a gap above it.
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// let problem = Problem::new(space, vec![-0.8, 0.0], vec![0.8, 0.0])?;
/// let mut wall = |q: &[f64]| q[0].abs() > 0.05 || q[1] > 0.6;
/// let options = RrtConnectOptions { line_bias: Some(bias), ..Default::default() };
/// let mut planner = RrtConnect::new(options)?;
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
/// let path = planner.solve(&problem, &mut wall, &mut rng, &mut Termination::iterations(10_000))?;
/// let fine = path.resample(0.01)?;
/// assert!(fine.waypoints().all(|q| wall(q)));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineBias {
    /// Share of the samples drawn near the line, in [0, 1] (default 0.9).
    pub probability: f64,
    /// Largest offset along each joint (rad, or m) of a sample from its point of the line
    /// (default 1.5).
    pub spread: f64,
}

impl Default for LineBias {
    fn default() -> Self {
        Self {
            probability: 0.9,
            spread: 1.5,
        }
    }
}

/// Dynamic-domain sampling (Yershova, Jaillet, Simeon and LaValle 2005): a node whose
/// extension was blocked gets a radius, and a later sample farther than that from it (when
/// it is the nearest node) is dropped without any collision check. Boundary nodes next to
/// obstacles thereby stop soaking up samples from the far side of the space.
///
/// ```
/// let dd = reach_planning::DynamicDomain::default();
/// assert_eq!((dd.radius, dd.min_radius), (4.0, 1.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicDomain {
    /// Radius given to a node on its first blocked extension (weighted metric; default 4).
    pub radius: f64,
    /// Relative growth on a successful and shrink on a blocked extension (default 1e-4).
    pub alpha: f64,
    /// Smallest radius (default 1).
    pub min_radius: f64,
}

impl Default for DynamicDomain {
    fn default() -> Self {
        Self {
            radius: 4.0,
            alpha: 1e-4,
            min_radius: 1.0,
        }
    }
}

/// 2^53: a word's top 53 bits over it are uniform in [0, 1).
const COIN_SCALE: f64 = (1u64 << 53) as f64;

/// Checks the options' numbers.
pub(crate) fn check_options(options: &RrtConnectOptions) -> Result<(), PlanError> {
    if let Some(range) = options.range {
        check_positive("range", range)?;
    }
    if let Some(dd) = options.dynamic_domain {
        check_positive("dynamic_domain.radius", dd.radius)?;
        check_positive("dynamic_domain.min_radius", dd.min_radius)?;
        if !(0.0..1.0).contains(&dd.alpha) {
            return Err(PlanError::InvalidParameter {
                name: "dynamic_domain.alpha",
                value: dd.alpha,
                expected: "in [0, 1)",
            });
        }
    }
    if let Some(bias) = options.line_bias {
        check_probability("line_bias.probability", bias.probability)?;
        check_non_negative("line_bias.spread", bias.spread)?;
    }
    Ok(())
}

/// RRT-Connect: a tree from each end; each iteration extends one tree a step towards a
/// random state, then greedily grows the other tree towards the new node until it is
/// reached or blocked; the trees swap roles every iteration.
///
/// Trees live in flat arenas kept inside the planner and nearest neighbours are a linear
/// scan, so after the first call on a problem size a solve allocates only its result.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{JointSpace, Planner, Problem, RrtConnect, Termination};
///
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// let problem = Problem::new(space, vec![-0.8, 0.0], vec![0.8, 0.0])?;
/// let mut wall = |q: &[f64]| q[0].abs() > 0.05 || q[1] > 0.6;
/// let mut planner = RrtConnect::default();
/// let mut solve = |seed| {
///     let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
///     planner.solve(&problem, &mut wall, &mut rng, &mut Termination::iterations(10_000))
/// };
/// let path = solve(3)?;
/// assert!(path.len() >= 3);
/// assert_eq!(solve(3)?, path); // same seed, same path
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone)]
pub struct RrtConnect<M = DiscreteMotionValidator> {
    options: RrtConnectOptions,
    motion: M,
    trees: [Tree; 2],
    /// The step length in use (the option, or a fifth of the extent of the last space).
    range: f64,
    /// Dynamic-domain radius of each node, parallel to the trees (infinite until blocked).
    radii: [Vec<f64>; 2],
    goal: Vec<f64>,
    /// The valid goal states of a goal set, flat: the roots of the goal tree.
    goals: Vec<f64>,
    q_rand: Vec<f64>,
    q_new: Vec<f64>,
    q_step: Vec<f64>,
    simplifier: Simplifier,
}

impl Default for RrtConnect {
    fn default() -> Self {
        Self::from_parts(
            RrtConnectOptions::default(),
            DiscreteMotionValidator::default(),
        )
    }
}

impl RrtConnect {
    /// An RRT-Connect with `options` and the default [`DiscreteMotionValidator`].
    ///
    /// # Errors
    /// [`PlanError::InvalidParameter`] unless `range` is finite and positive.
    ///
    /// ```
    /// use reach_planning::{RrtConnect, RrtConnectOptions};
    /// assert!(RrtConnect::new(RrtConnectOptions { range: Some(0.0), ..Default::default() }).is_err());
    /// ```
    pub fn new(options: RrtConnectOptions) -> Result<Self, PlanError> {
        check_options(&options)?;
        Ok(Self::from_parts(
            options,
            DiscreteMotionValidator::default(),
        ))
    }
}

impl<M: MotionValidator> RrtConnect<M> {
    pub(crate) fn from_parts(options: RrtConnectOptions, motion: M) -> Self {
        Self {
            options,
            motion,
            trees: Default::default(),
            range: 1.0,
            radii: Default::default(),
            goal: Vec::new(),
            goals: Vec::new(),
            q_rand: Vec::new(),
            q_new: Vec::new(),
            q_step: Vec::new(),
            simplifier: Simplifier::new(),
        }
    }

    /// The same planner checking edges with `motion`.
    ///
    /// ```
    /// use reach_planning::{DiscreteMotionValidator, RrtConnect};
    /// let p = RrtConnect::default().with_motion_validator(DiscreteMotionValidator::new(0.01)?);
    /// assert_eq!(p.motion_validator().resolution(), 0.01);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_motion_validator<N: MotionValidator>(self, motion: N) -> RrtConnect<N> {
        RrtConnect::from_parts(self.options, motion)
    }

    /// The options.
    ///
    /// ```
    /// assert_eq!(reach_planning::RrtConnect::default().options().range, None);
    /// ```
    pub fn options(&self) -> &RrtConnectOptions {
        &self.options
    }

    /// The motion validator.
    ///
    /// ```
    /// let p = reach_planning::RrtConnect::default();
    /// assert_eq!(p.motion_validator().resolution(), 1.0 / 32.0);
    /// ```
    pub fn motion_validator(&self) -> &M {
        &self.motion
    }

    /// Nodes in the start and goal trees after the last search (both 1 when the straight
    /// line was taken), for statistics.
    ///
    /// ```
    /// assert_eq!(reach_planning::RrtConnect::default().tree_sizes(), [0, 0]);
    /// ```
    pub fn tree_sizes(&self) -> [usize; 2] {
        [self.trees[0].len(), self.trees[1].len()]
    }

    /// Mutable access to the motion validator (for planners built on this one).
    pub(crate) fn motion_validator_mut(&mut self) -> &mut M {
        &mut self.motion
    }

    /// Plans between a valid `start` and `goal` without restarting `stop`.
    pub(crate) fn plan(
        &mut self,
        space: &JointSpace,
        start: &[f64],
        goal: &[f64],
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError> {
        if self.options.try_direct && self.motion.is_motion_valid(space, validity, start, goal) {
            self.trees[0].reset(start);
            self.trees[1].reset(goal);
            return Ok(straight(start, goal));
        }
        self.grow_trees(space, start, goal, validity, rng, stop)
    }

    /// The valid goal states of a region's `states` (flat, best first) into `goals`, the
    /// prepared (already checked) `goal` first.
    fn collect_goals(
        goals: &mut Vec<f64>,
        space: &JointSpace,
        goal: &[f64],
        states: &[f64],
        validity: &mut dyn StateValidityChecker,
    ) {
        goals.clear();
        goals.extend_from_slice(goal);
        let mut seen_first = false;
        for g in states.chunks_exact(space.dof()) {
            if !seen_first && g == goal {
                seen_first = true;
            } else if space.contains(g) && validity.is_valid(g) {
                goals.extend_from_slice(g);
            }
        }
    }

    /// The first of `goals` (flat) that the straight line from `start` reaches, with the
    /// trees set to that line.
    fn direct_to_any(
        &mut self,
        space: &JointSpace,
        start: &[f64],
        goals: &[f64],
        validity: &mut dyn StateValidityChecker,
    ) -> Option<Path> {
        let g = goals
            .chunks_exact(space.dof())
            .find(|g| self.motion.is_motion_valid(space, validity, start, g))?;
        self.trees[0].reset(start);
        self.trees[1].reset(g);
        Some(straight(start, g))
    }

    /// Plans from a valid `start` to any state of a goal set (`goal` its first valid one):
    /// the straight line to `goal`, then (checking the others only now, so an easy query
    /// pays for one goal) to each other valid state in order, then a goal tree grown from
    /// all of them.
    fn plan_to_set(
        &mut self,
        problem: &Problem,
        goal: &[f64],
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError> {
        let (space, start) = (problem.space(), problem.start());
        let direct = self.options.try_direct;
        if direct && let Some(path) = self.direct_to_any(space, start, goal, validity) {
            return Ok(path);
        }
        let states = match problem.goal() {
            Goal::Region(region) => region.goal_states(),
            Goal::State(_) => &[],
        };
        let mut goals = std::mem::take(&mut self.goals);
        Self::collect_goals(&mut goals, space, goal, states, validity);
        let dof = space.dof();
        let result = match direct {
            true => self.direct_to_any(space, start, &goals[dof..], validity),
            false => None,
        };
        let result = match result {
            Some(path) => Ok(path),
            None => self.grow_trees(space, start, &goals, validity, rng, stop),
        };
        self.goals = goals;
        result
    }

    /// The bidirectional search proper, without the straight-line test. `goal` holds one
    /// or more goal states (flat), all roots of the goal tree.
    pub(crate) fn grow_trees(
        &mut self,
        space: &JointSpace,
        start: &[f64],
        goal: &[f64],
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError> {
        let dof = space.dof();
        // A locked-joint-only space has zero extent; any positive step then works.
        let auto = (space.extent() / 5.0).max(f64::MIN_POSITIVE);
        self.range = self.options.range.unwrap_or(auto);
        for buf in [&mut self.q_rand, &mut self.q_new, &mut self.q_step] {
            buf.resize(dof, 0.0);
        }
        self.trees[0].reset(start);
        self.trees[1].reset(&goal[..dof]);
        for root in goal.chunks_exact(dof).skip(1) {
            self.trees[1].push_root(root);
        }
        for (radii, tree) in self.radii.iter_mut().zip(&self.trees) {
            radii.clear();
            radii.resize(tree.len(), f64::INFINITY);
        }
        let mut a = 0;
        while !stop.should_stop() {
            self.draw(space, start, &goal[..dof], rng);
            if let Some(new) = self.extend(a, space, validity)
                && let Some(near) = self.connect(1 - a, space, validity)
            {
                let mut path = self.extract(a, new, near, space);
                self.simplify(&mut path, space, validity, rng);
                return Ok(path);
            }
            a = 1 - a;
            if self.options.balance && self.trees[a].len() > self.trees[1 - a].len() {
                a = 1 - a;
            }
        }
        Err(stop.timeout())
    }

    /// The next sample into `q_rand`: near the line `start` -> `goal` when the line bias
    /// says so, else uniform.
    fn draw(&mut self, space: &JointSpace, start: &[f64], goal: &[f64], rng: &mut dyn Rng) {
        match self.options.line_bias {
            // The top 53 bits over 2^53, in [0, 1): a probability of 1 always passes.
            Some(bias) if ((rng.next_u64() >> 11) as f64) < bias.probability * COIN_SCALE => {
                space.sample_near_segment(rng, start, goal, bias.spread, &mut self.q_rand);
            }
            _ => space.sample(rng, &mut self.q_rand),
        }
    }

    /// One step of tree `t` towards `q_rand`; the new node (its state left in `q_new`).
    fn extend(
        &mut self,
        t: usize,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
    ) -> Option<usize> {
        let tree = &mut self.trees[t];
        let radii = &mut self.radii[t];
        let near = tree.nearest(&self.q_rand, space);
        let dd = self.options.dynamic_domain;
        if dd.is_some() && space.distance(tree.state(near), &self.q_rand) > radii[near] {
            return None;
        }
        steer(
            space,
            tree.state(near),
            &self.q_rand,
            self.range,
            &mut self.q_new,
        );
        let valid = self
            .motion
            .is_motion_valid(space, validity, tree.state(near), &self.q_new);
        if let Some(dd) = dd {
            let r = &mut radii[near];
            *r = match (valid, r.is_finite()) {
                (true, true) => *r * (1.0 + dd.alpha),
                (true, false) => f64::INFINITY,
                (false, true) => (*r * (1.0 - dd.alpha)).max(dd.min_radius),
                (false, false) => dd.radius,
            };
        }
        if !valid {
            return None;
        }
        radii.push(f64::INFINITY);
        Some(tree.push(&self.q_new, near))
    }

    /// Grows tree `t` towards `q_new` in steps of `range` until it gets there (returns
    /// the node joined to `q_new` by a valid edge) or is blocked.
    fn connect(
        &mut self,
        t: usize,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
    ) -> Option<usize> {
        let tree = &mut self.trees[t];
        // After the first step the newest node is the nearest: no further scans.
        let mut near = tree.nearest(&self.q_new, space);
        loop {
            let reached = steer(
                space,
                tree.state(near),
                &self.q_new,
                self.range,
                &mut self.q_step,
            );
            if !self
                .motion
                .is_motion_valid(space, validity, tree.state(near), &self.q_step)
            {
                return None;
            }
            if reached {
                return Some(near);
            }
            self.radii[t].push(f64::INFINITY);
            near = tree.push(&self.q_step, near);
        }
    }

    /// The path start -> goal through node `new` of tree `a` (state `q_new`) and node
    /// `near` of the other tree, which is joined to `q_new`.
    fn extract(&self, a: usize, new: usize, near: usize, space: &JointSpace) -> Path {
        let mut path = Path::new(space.dof());
        let (start_node, goal_node) = if a == 0 { (new, near) } else { (near, new) };
        // `q_new` is the last state of the start branch (a == 0) or the first of the goal
        // branch (a == 1), so it appears once.
        self.trees[0].push_branch_reversed(start_node, &mut path);
        self.trees[1].push_branch(goal_node, &mut path);
        path
    }

    fn simplify(
        &mut self,
        path: &mut Path,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
    ) {
        if self.options.simplify {
            self.simplifier
                .reduce_vertices(path, space, validity, &mut self.motion);
        }
        if self.options.shortcut_attempts > 0 {
            let attempts = self.options.shortcut_attempts;
            self.simplifier
                .shortcut(path, space, validity, &mut self.motion, rng, attempts);
        }
    }
}

impl<M: MotionValidator> Planner for RrtConnect<M> {
    fn name(&self) -> &'static str {
        "rrt-connect"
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

impl<M: MotionValidator> Search for RrtConnect<M> {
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
        let (space, start) = (problem.space(), problem.start());
        match problem.goal() {
            Goal::Region(region) if region.goal_states().len() > space.dof() => {
                self.plan_to_set(problem, goal, validity, rng, stop)
            }
            _ => self.plan(space, start, goal, validity, rng, stop),
        }
    }
}
