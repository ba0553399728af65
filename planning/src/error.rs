//! The crate's one error type.

use thiserror::Error;

/// Everything that can go wrong when setting up or solving a planning problem.
///
/// Bad input (wrong lengths, NaN, inverted bounds, states outside the bounds) is reported
/// when a value is built, so the planners' hot loops stay infallible; what remains for
/// `solve` is an invalid start or goal, a budget that ran out, or a planner that gave up.
///
/// ```
/// use reach_planning::{JointSpace, PlanError};
///
/// let err = JointSpace::new(vec![0.0, 1.0], vec![1.0, 0.5]).unwrap_err();
/// assert_eq!(err, PlanError::InvertedBounds { joint: 1, lower: 1.0, upper: 0.5 });
/// assert!(err.to_string().contains("joint 1"));
/// ```
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A state, bound or limit vector has the wrong number of entries.
    #[error("{what} has {got} entries, expected {expected}")]
    WrongLength {
        /// What was measured (`"start"`, `"upper bounds"`, ...).
        what: &'static str,
        /// The length required (the space's number of joints).
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A lower bound is above its upper bound.
    #[error("joint {joint}: lower bound {lower} is above upper bound {upper}")]
    InvertedBounds {
        /// Joint index.
        joint: usize,
        /// The lower bound given.
        lower: f64,
        /// The upper bound given.
        upper: f64,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{what}: entry {index} is not finite")]
    NonFinite {
        /// What held the value (`"start"`, `"goal"`, `"lower bounds"`, ...).
        what: &'static str,
        /// Index of the offending entry.
        index: usize,
    },
    /// A state lies outside the joint bounds.
    #[error("{what}: joint {joint} = {value} is outside [{lower}, {upper}]")]
    OutOfBounds {
        /// Which state (`"start"`, `"goal"`, `"waypoint"`, ...).
        what: &'static str,
        /// Joint index.
        joint: usize,
        /// The value given.
        value: f64,
        /// The joint's lower bound.
        lower: f64,
        /// The joint's upper bound.
        upper: f64,
    },
    /// A scalar parameter (step size, resolution, weight, limit, ...) is out of its range.
    #[error("parameter {name} = {value} is out of range ({expected})")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The range accepted, in words.
        expected: &'static str,
    },
    /// The start state is rejected by the validity checker.
    #[error("the start state is invalid (in collision or otherwise rejected)")]
    InvalidStart,
    /// The goal state is rejected by the validity checker, or no valid goal could be
    /// sampled from a goal region.
    #[error("the goal is invalid (in collision, or no valid state sampled from the region)")]
    InvalidGoal,
    /// The termination condition fired (time or iteration budget, or the stop closure)
    /// before a path was found.
    #[error("planning stopped after {iterations} iterations without a path")]
    Timeout {
        /// Iterations the planner ran.
        iterations: u64,
    },
    /// The planner finished without a path and more time would not help (a blocked
    /// straight line for the linear planner, a local minimum the potential field
    /// could not escape).
    #[error("no path found")]
    NoPath,
}
