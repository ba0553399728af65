use reach_kinematics::KinematicsError;

/// Everything that can go wrong in velocity or position inverse kinematics.
///
/// Bad input is reported, never panicked on: a non-finite or non-rotation target is
/// [`IkError::InvalidTarget`], a seed of the wrong length, non-finite or outside the limits is
/// [`IkError::InvalidSeed`], a budget of zero iterations or zero time is
/// [`IkError::ZeroBudget`]. A target the solver cannot reach within its budget is
/// [`IkError::NotConverged`], which carries the best residuals found (the best configuration
/// itself is left in the caller's output buffer).
///
/// ```
/// use reach_ik::{IkError, IkSolver, LevenbergMarquardt};
/// use reach_kinematics::robots;
/// let mut lm = LevenbergMarquardt::new(robots::panda());
/// let mut target = nalgebra::Isometry3::identity();
/// target.translation.vector.x = f64::NAN;
/// let err = lm.solve(&target, &robots::panda().mid_limits(), &mut [0.0; 7]).unwrap_err();
/// assert!(matches!(err, IkError::InvalidTarget { .. }));
/// assert!(err.to_string().starts_with("invalid target pose"));
/// ```
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// No configuration within the tolerances was found inside the budget.
    #[error(
        "no solution within tolerance after {iterations} iterations \
         (best: {position_error:e} m, {angle_error:e} rad)"
    )]
    NotConverged {
        /// Iterations spent, over all restarts.
        iterations: usize,
        /// Position error of the best configuration found (m).
        position_error: f64,
        /// Angle error of the best configuration found (rad).
        angle_error: f64,
    },
    /// The target pose is not finite, or its rotation is not a rotation.
    #[error("invalid target pose: {reason}")]
    InvalidTarget {
        /// What is wrong with it.
        reason: String,
    },
    /// The seed has the wrong length, a non-finite value, or lies outside the joint limits.
    #[error("invalid seed: {source}")]
    InvalidSeed {
        /// The check that failed.
        #[source]
        source: KinematicsError,
    },
    /// A budget of zero iterations, zero restarts' worth of time, or a zero step.
    #[error("the budget is zero: {what}")]
    ZeroBudget {
        /// Which budget.
        what: &'static str,
    },
    /// An option out of its domain (a negative tolerance, NaN gain, inverted limits, ...).
    #[error("invalid option `{name}`: {reason}")]
    InvalidOption {
        /// The option's name.
        name: &'static str,
        /// Why it is rejected.
        reason: String,
    },
    /// A velocity target or secondary-task output that is not finite.
    #[error("invalid velocity target: {reason}")]
    InvalidVelocity {
        /// What is wrong with it.
        reason: String,
    },
    /// A solver made for one kind of chain was given another (the closed-form Panda solver
    /// on a chain that is not a Panda).
    #[error("unsupported chain: {reason}")]
    UnsupportedChain {
        /// Why the chain is not supported.
        reason: String,
    },
    /// Consecutive configurations of a Cartesian path differ by more than the allowed jump
    /// (the IK flipped to another branch).
    #[error("joint {joint} jumps by {jump} rad at step {step}, above the limit of {limit} rad")]
    JointJump {
        /// Index of the path step (1 is the first step after the start).
        step: usize,
        /// The joint that jumped.
        joint: usize,
        /// Size of the jump (rad, or m for prismatic joints).
        jump: f64,
        /// The allowed jump.
        limit: f64,
    },
    /// A step of a Cartesian path could not be solved.
    #[error("Cartesian path step {step} failed: {source}")]
    PathStep {
        /// Index of the failed step (1 is the first step after the start).
        step: usize,
        /// Why it failed.
        #[source]
        source: Box<IkError>,
    },
    /// A kinematics call failed (an output buffer of the wrong length, for instance).
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
}
