//! The planner interface and helpers shared by the planners.

use rand::Rng;

use crate::{Path, PlanError, Problem, StateValidityChecker, Termination};

/// A motion planner: finds a valid path from a problem's start to its goal.
///
/// The trait is object safe (`Box<dyn Planner>`, a table of planners in a benchmark), and
/// so are its arguments: the validity checker and the random number generator come in as
/// `&mut dyn` because a virtual call costs about a nanosecond, noise next to a collision
/// check of 100 ns or more, while generic arguments would make `dyn Planner` impossible.
/// Planners keep their trees and buffers between calls, so reusing one planner for many
/// queries allocates nothing once the buffers have grown; the result depends only on the
/// problem, the checker and the RNG's state (same seed, same path).
///
/// Every planner checks the start and goal first ([`PlanError::InvalidStart`],
/// [`PlanError::InvalidGoal`]), returns a path whose first waypoint is the start and whose
/// last is the goal (a sampled state of a goal region), inside the bounds, with every
/// segment accepted by its [`MotionValidator`](crate::MotionValidator), and returns
/// [`PlanError::Timeout`] when `stop` fires first. In a space with continuous joints the
/// path is unwrapped ([`JointSpace::unwrap_path`](crate::JointSpace::unwrap_path)): its
/// last waypoint is the goal modulo 2 pi on those joints.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{JointSpace, Planner, Problem, RrtConnect, Termination};
///
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// let problem = Problem::new(space, vec![-0.8, 0.0], vec![0.8, 0.0])?;
/// // A wall at x = 0 with a gap at the top.
/// let mut validity = |q: &[f64]| q[0].abs() > 0.05 || q[1] > 0.6;
/// let mut planners: Vec<Box<dyn Planner>> = vec![Box::new(RrtConnect::default())];
/// for planner in &mut planners {
///     let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
///     let path = planner.solve(&problem, &mut validity, &mut rng, &mut Termination::iterations(10_000))?;
///     assert_eq!(path.first(), Some(problem.start()));
///     assert_eq!(path.last(), problem.goal_state());
///     assert!(planner.name().contains("rrt"));
/// }
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
pub trait Planner {
    /// A short name for tables (`"rrt-connect"`, `"hybrid"`, ...).
    fn name(&self) -> &'static str;

    /// Plans from the problem's start to its goal.
    ///
    /// # Errors
    /// [`PlanError::InvalidStart`], [`PlanError::InvalidGoal`], [`PlanError::Timeout`],
    /// [`PlanError::NoPath`] (planners that can tell), or a bad-input error for
    /// planner-specific inputs such as control points.
    fn solve(
        &mut self,
        problem: &Problem,
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError>;
}

/// The planners' side of [`solve`]: where their goal buffer is, and the search proper.
pub(crate) trait Search {
    /// The buffer the goal state is prepared in, kept between calls so a solve allocates
    /// only its result.
    fn goal_buffer(&mut self) -> &mut Vec<f64>;

    /// Plans from the problem's start (valid) to `goal` (valid, inside the bounds).
    fn search(
        &mut self,
        problem: &Problem,
        goal: &[f64],
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, PlanError>;
}

/// What every [`Planner::solve`] does around its search: starts the clock, checks the start
/// and goal (sampling a goal region) into the planner's goal buffer, searches, and puts the
/// buffer back whatever the outcome.
pub(crate) fn solve<P: Search + ?Sized>(
    planner: &mut P,
    problem: &Problem,
    validity: &mut dyn StateValidityChecker,
    rng: &mut dyn Rng,
    stop: &mut Termination<'_>,
) -> Result<Path, PlanError> {
    stop.start();
    // Taken out so the search can borrow the planner mutably while reading the goal.
    let mut goal = std::mem::take(planner.goal_buffer());
    goal.resize(problem.space().dof(), 0.0);
    let result = problem
        .prepare(validity, rng, &mut goal)
        .and_then(|()| planner.search(problem, &goal, validity, rng, stop))
        .map(|mut path| {
            // Continuous joints: every planner's paths come out unwrapped (the short way
            // between consecutive waypoints), whatever its trees held.
            problem.space().unwrap_path(&mut path);
            path
        });
    *planner.goal_buffer() = goal;
    result
}

/// Writes into `out` the state at most `range` (weighted metric) from `from` towards `to`;
/// returns whether that is `to` itself (then copied exactly, so trees meet bit for bit).
pub(crate) fn steer(
    space: &crate::JointSpace,
    from: &[f64],
    to: &[f64],
    range: f64,
    out: &mut [f64],
) -> bool {
    let d = space.distance(from, to);
    if d <= range {
        out.copy_from_slice(to);
        true
    } else {
        space.interpolate(from, to, range / d, out);
        false
    }
}

/// Checks that a step size or range is finite and positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<(), PlanError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PlanError::InvalidParameter {
            name,
            value,
            expected: "finite and > 0",
        })
    }
}

/// Checks that a tolerance or spread is finite and non-negative.
pub(crate) fn check_non_negative(name: &'static str, value: f64) -> Result<(), PlanError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(PlanError::InvalidParameter {
            name,
            value,
            expected: "finite and >= 0",
        })
    }
}

/// Checks that a probability lies in [0, 1].
pub(crate) fn check_probability(name: &'static str, value: f64) -> Result<(), PlanError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(PlanError::InvalidParameter {
            name,
            value,
            expected: "in [0, 1]",
        })
    }
}

/// The two-waypoint path `[start, goal]`.
pub(crate) fn straight(start: &[f64], goal: &[f64]) -> Path {
    let mut path = Path::new(start.len());
    path.push_unchecked(start);
    path.push_unchecked(goal);
    path
}
