//! The hardware the stacking task talks to, behind four traits: [`Arm`], [`Gripper`],
//! [`BlockDetector`] and [`Clock`]. The task sees nothing else, so the same strategy drives
//! the rapier simulation ([`crate::sim`]) or a real Franka Panda (see `docs/stacking.md`,
//! "Implementing the hardware traits for a real arm").
//!
//! Each trait has its own `Error` type, as a driver's failures are its own (a libfranka
//! reflex, a ROS timeout, a simulator's time limit). Calls that move something block until it
//! is done, as Franka's own calls do, except [`Arm::start`], which returns at once so a
//! strategy can detect or grasp while the arm moves.

use crate::trajectory::JointTrajectory;
use nalgebra::Isometry3;

/// Degrees of freedom of the arm (the Panda's seven joints).
pub const ARM_DOF: usize = 7;

/// Joint positions (rad) and velocities (rad/s) of the arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointState {
    /// Joint positions (rad).
    pub position: [f64; ARM_DOF],
    /// Joint velocities (rad/s).
    pub velocity: [f64; ARM_DOF],
}

/// A 7-joint arm under joint-position control.
pub trait Arm {
    /// What can go wrong (a refused trajectory, a safety stop, a lost connection).
    type Error: std::error::Error + Send + Sync + 'static;

    /// The measured joint state.
    fn state(&mut self) -> Result<JointState, Self::Error>;

    /// Follows `trajectory` and returns when it has ended (or with an error when the arm
    /// refused it or stopped on a fault). The trajectory must start where the arm is.
    fn execute(&mut self, trajectory: Box<dyn JointTrajectory>) -> Result<(), Self::Error>;

    /// Starts following `trajectory` and returns at once, replacing any motion in progress
    /// (the new trajectory must start where the arm is commanded to be now).
    fn start(&mut self, trajectory: Box<dyn JointTrajectory>) -> Result<(), Self::Error>;

    /// Whether a started trajectory is still running. A fault that stopped it is returned
    /// here (once) as an error.
    fn is_moving(&mut self) -> Result<bool, Self::Error>;

    /// Stops any motion and holds the current position.
    fn stop(&mut self) -> Result<(), Self::Error>;
}

/// Positions of the hand's two fingers (m, each from the hand's centre line, 0 to 0.04 on a
/// Panda).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GripperState {
    /// Left and right finger positions.
    pub finger_positions: [f64; 2],
}

impl GripperState {
    /// The opening between the fingers: the sum of the two positions (what the seed checks:
    /// 0.038 to 0.051 m holds a 0.0508 m block).
    ///
    /// ```
    /// let s = reach_stacking::hardware::GripperState { finger_positions: [0.025, 0.0252] };
    /// assert!((s.width() - 0.0502).abs() < 1e-12);
    /// ```
    pub fn width(&self) -> f64 {
        self.finger_positions[0] + self.finger_positions[1]
    }
}

/// A two-finger parallel gripper.
pub trait Gripper {
    /// What can go wrong.
    type Error: std::error::Error + Send + Sync + 'static;

    /// The measured finger positions.
    fn state(&mut self) -> Result<GripperState, Self::Error>;

    /// Moves the fingers to the opening `width` (m) without squeezing, and returns the state
    /// when they have stopped.
    fn open(&mut self, width: f64) -> Result<GripperState, Self::Error>;

    /// Closes the fingers until something stops them (or they meet) and squeezes it with
    /// `force` (N); `width` (m) is the expected width of the object, which a driver may use
    /// to approach it gently. Returns the state once the fingers have stopped: whether
    /// something is held is for the caller to judge from the width (a hand that met nothing
    /// reads about 0).
    fn grasp(&mut self, width: f64, force: f64) -> Result<GripperState, Self::Error>;
}

/// One detected block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// The block's identity (its tag).
    pub id: usize,
    /// Pose of the block's centre in the camera frame (camera z along the viewing axis).
    pub camera_from_block: Isometry3<f64>,
}

/// A camera on the hand that reports blocks.
pub trait BlockDetector {
    /// What can go wrong.
    type Error: std::error::Error + Send + Sync + 'static;

    /// The blocks seen now.
    fn detections(&mut self) -> Result<Vec<Detection>, Self::Error>;

    /// The camera's calibrated pose in the end-effector (tool) frame:
    /// `world_from_block = world_from_ee * ee_from_camera * camera_from_block`.
    fn ee_from_camera(&self) -> Isometry3<f64>;
}

/// The time the task runs on.
pub trait Clock {
    /// What can go wrong (a simulation's time limit, for one).
    type Error: std::error::Error + Send + Sync + 'static;

    /// Seconds since the start of the match.
    fn now(&self) -> f64;

    /// Lets `seconds` pass (the arm keeps following a started trajectory meanwhile).
    fn wait(&mut self, seconds: f64) -> Result<(), Self::Error>;
}

/// The four devices of one robot, as a strategy receives them (the simulator's
/// [`crate::sim::SimRobot`] is one).
#[derive(Debug)]
pub struct Robot<A, G, D, C> {
    /// The arm.
    pub arm: A,
    /// The hand.
    pub gripper: G,
    /// The wrist camera's block detector.
    pub detector: D,
    /// The match's time.
    pub clock: C,
}
