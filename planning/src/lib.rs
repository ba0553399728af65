#![doc = include_str!("../README.md")]

mod batch;
mod error;
mod path;
mod planner;
mod planners;
mod problem;
mod simplify;
mod space;
mod termination;
mod timing;
mod trajectory;
mod tree;
mod validity;

pub use batch::{BatchBudget, BatchRng, solve_batch, solve_batch_each};
pub use error::PlanError;
pub use path::Path;
pub use planner::Planner;
pub use planners::apf::{PotentialField, PotentialFieldOptions};
pub use planners::birrt::{BiRrt, BiRrtOptions};
pub use planners::hybrid::{Hybrid, HybridOptions};
pub use planners::linear::LinearPlanner;
pub use planners::rrt::{Rrt, RrtOptions};
pub use planners::rrt_connect::{DynamicDomain, LineBias, RrtConnect, RrtConnectOptions};
pub use problem::{GOAL_SAMPLE_ATTEMPTS, Goal, GoalRegion, GoalSet, GoalTolerance, Problem};
pub use simplify::Simplifier;
pub use space::JointSpace;
pub use termination::Termination;
pub use timing::{
    BlendedPath, CONTROL_PERIOD, CornerBlend, JointLimits, MotionState, OnlineStatus,
    OnlineTrajectory, SmoothTrajectory, TimingOptions,
};
pub use trajectory::{Trajectory, TrajectoryPoint};
pub use validity::{
    BisectionOrder, DiscreteMotionValidator, MotionValidator, StateValidityChecker,
};

/// The random-number crate whose [`Rng`](rand::Rng) trait planners, spaces and the simplifier
/// take: seed any generator built on the same `rand_core` (such as `rand_chacha`'s).
pub use rand;
