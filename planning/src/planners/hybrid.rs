//! The seed's control-point planner: straight lines between control points, planning only
//! where a line is blocked.

use rand::Rng;

use crate::planner::Search;

use crate::{
    DiscreteMotionValidator, JointSpace, MotionValidator, Path, PlanError, Planner, Problem,
    RrtConnect, RrtConnectOptions, StateValidityChecker, Termination,
};

/// Options of [`Hybrid`].
///
/// ```
/// let options = reach_planning::HybridOptions::default();
/// assert_eq!(options.end_fraction, 0.2);
/// assert!(options.control_points.is_empty());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct HybridOptions {
    /// Without explicit control points, two are placed on the straight line, this
    /// fraction of the way from the start and from the goal (strictly between 0 and 0.5;
    /// default 0.2), so planning happens only near the ends.
    pub end_fraction: f64,
    /// Explicit control points between start and goal, in order (for example the
    /// pre-grasp and pre-place poses above the blocks). Overrides `end_fraction`.
    pub control_points: Vec<Vec<f64>>,
    /// Options of the RRT-Connect that plans a blocked stretch.
    pub connect: RrtConnectOptions,
}

impl Default for HybridOptions {
    fn default() -> Self {
        Self {
            end_fraction: 0.2,
            control_points: Vec::new(),
            connect: RrtConnectOptions::default(),
        }
    }
}

/// The seed's method (section 3.1, Fig. 5): the move is split at control points; each
/// stretch between consecutive points is a straight joint-space line when that line is
/// valid and is planned with RRT-Connect otherwise. The seed put the control points so
/// that the middle stretch is free and planned only the grasp and place ends.
///
/// A control point that is itself invalid is dropped (its neighbours are joined
/// directly). Control points that end up on a straight line with their neighbours are
/// removed from the result, so the arm does not stop at them.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{Hybrid, JointSpace, Planner, Problem, Termination};
///
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// let problem = Problem::new(space, vec![-0.8, 0.0], vec![0.8, 0.0])?;
/// let mut free = |_: &[f64]| true;
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
/// let path = Hybrid::default().solve(&problem, &mut free, &mut rng, &mut Termination::iterations(1000))?;
/// assert_eq!(path.len(), 2); // all stretches straight and collinear
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Hybrid<M = DiscreteMotionValidator> {
    options: HybridOptions,
    connect: RrtConnect<M>,
    goal: Vec<f64>,
    points: Vec<f64>,
}

impl Default for Hybrid {
    fn default() -> Self {
        let options = HybridOptions::default();
        let connect = RrtConnect::from_parts(options.connect, DiscreteMotionValidator::default());
        Self {
            options,
            connect,
            goal: Vec::new(),
            points: Vec::new(),
        }
    }
}

impl Hybrid {
    /// A hybrid planner with `options` and the default [`DiscreteMotionValidator`].
    ///
    /// # Errors
    /// [`PlanError::InvalidParameter`] for an `end_fraction` outside (0, 0.5) when no
    /// control points are given, or an invalid RRT-Connect range. Control points are
    /// checked against the problem's space in `solve`.
    ///
    /// ```
    /// use reach_planning::{Hybrid, HybridOptions};
    /// assert!(Hybrid::new(HybridOptions { end_fraction: 0.7, ..Default::default() }).is_err());
    /// let explicit = HybridOptions { end_fraction: 0.7, control_points: vec![vec![0.0]], ..Default::default() };
    /// assert!(Hybrid::new(explicit).is_ok());
    /// ```
    pub fn new(options: HybridOptions) -> Result<Self, PlanError> {
        crate::planners::rrt_connect::check_options(&options.connect)?;
        let f = options.end_fraction;
        if options.control_points.is_empty() && !(f > 0.0 && f < 0.5) {
            return Err(PlanError::InvalidParameter {
                name: "end_fraction",
                value: f,
                expected: "in (0, 0.5)",
            });
        }
        let connect = RrtConnect::from_parts(options.connect, DiscreteMotionValidator::default());
        Ok(Self {
            options,
            connect,
            goal: Vec::new(),
            points: Vec::new(),
        })
    }
}

impl<M: MotionValidator> Hybrid<M> {
    /// The same planner checking edges with `motion`.
    ///
    /// ```
    /// use reach_planning::{DiscreteMotionValidator, Hybrid};
    /// let p = Hybrid::default().with_motion_validator(DiscreteMotionValidator::new(0.01)?);
    /// assert_eq!(p.motion_validator().resolution(), 0.01);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_motion_validator<N: MotionValidator>(self, motion: N) -> Hybrid<N> {
        let connect = RrtConnect::from_parts(self.options.connect, motion);
        Hybrid {
            options: self.options,
            connect,
            goal: self.goal,
            points: self.points,
        }
    }

    /// The options.
    ///
    /// ```
    /// assert_eq!(reach_planning::Hybrid::default().options().end_fraction, 0.2);
    /// ```
    pub fn options(&self) -> &HybridOptions {
        &self.options
    }

    /// The motion validator.
    ///
    /// ```
    /// assert_eq!(reach_planning::Hybrid::default().motion_validator().resolution(), 1.0 / 32.0);
    /// ```
    pub fn motion_validator(&self) -> &M {
        self.connect.motion_validator()
    }

    /// Fills `points` (flat) with start, the valid control points, and the goal.
    fn control_sequence(
        &mut self,
        space: &JointSpace,
        start: &[f64],
        goal: &[f64],
        validity: &mut dyn StateValidityChecker,
    ) -> Result<(), PlanError> {
        let dof = space.dof();
        self.points.clear();
        self.points.extend_from_slice(start);
        if self.options.control_points.is_empty() {
            let f = self.options.end_fraction;
            for t in [f, 1.0 - f] {
                let at = self.points.len();
                self.points.resize(at + dof, 0.0);
                space.interpolate(start, goal, t, &mut self.points[at..]);
            }
        } else {
            for p in &self.options.control_points {
                space.check_state("control point", p)?;
                self.points.extend_from_slice(p);
            }
        }
        self.points.extend_from_slice(goal);
        // Drop invalid interior points, keeping the ends.
        let n = self.points.len() / dof;
        let mut kept = 1;
        for i in 1..n {
            let p = &self.points[i * dof..(i + 1) * dof];
            if i + 1 == n || validity.is_valid(p) {
                self.points.copy_within(i * dof..(i + 1) * dof, kept * dof);
                kept += 1;
            }
        }
        self.points.truncate(kept * dof);
        Ok(())
    }

    /// Joins consecutive control points: straight where valid, RRT-Connect elsewhere.
    fn join(
        &mut self,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError> {
        let dof = space.dof();
        let points = std::mem::take(&mut self.points);
        let mut path = Path::new(dof);
        path.push_unchecked(&points[..dof]);
        let mut result = Ok(());
        for (a, b) in points
            .chunks_exact(dof)
            .zip(points.chunks_exact(dof).skip(1))
        {
            if self
                .connect
                .motion_validator_mut()
                .is_motion_valid(space, validity, a, b)
            {
                path.push_unchecked(b);
                continue;
            }
            match self.connect.grow_trees(space, a, b, validity, rng, stop) {
                Ok(piece) => piece
                    .waypoints()
                    .skip(1)
                    .for_each(|w| path.push_unchecked(w)),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.points = points;
        result.map(|()| path)
    }
}

impl<M: MotionValidator> Planner for Hybrid<M> {
    fn name(&self) -> &'static str {
        "hybrid"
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

impl<M: MotionValidator> Search for Hybrid<M> {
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
        let space = problem.space();
        self.control_sequence(space, problem.start(), goal, validity)?;
        let mut path = self.join(space, validity, rng, stop)?;
        // Stretches planned separately meet at control points that may differ by 2 pi.
        space.unwrap_path(&mut path);
        // Collinear control points would make the arm stop mid-line for nothing.
        path.remove_collinear(1e-9);
        Ok(path)
    }
}
