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
use reach_kinematics::robots::{
    PANDA_ACCELERATION, PANDA_JERK, PANDA_LOWER, PANDA_UPPER, PANDA_VELOCITY,
};
use thiserror::Error;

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

    /// Stops any motion: the arm brakes within its limits (as the robot's own stop does)
    /// and then holds; [`is_moving`](Self::is_moving) says when it has come to rest.
    fn stop(&mut self) -> Result<(), Self::Error>;

    /// The reflex behind `error`, if the controller stopped the arm on one (a command past
    /// a joint's limits); `None` for any other error, and by default.
    fn reflex(error: &Self::Error) -> Option<Reflex> {
        let _ = error;
        None
    }
}

/// The controller's period: one joint-position command every millisecond, as on a Franka.
pub const COMMAND_PERIOD: f64 = 0.001;

/// A command the controller refused, stopping the arm (Franka calls these reflexes): which
/// joint, which quantity, its value and the limit. Velocity, acceleration and jerk are the
/// finite differences of the commanded positions at [`COMMAND_PERIOD`], as libfranka
/// computes them, so a trajectory that starts away from the arm's commanded state (a jump,
/// or a start at rest while the arm moves) breaks them on its first command.
///
/// ```
/// use reach_stacking::hardware::Reflex;
/// let r = Reflex::JerkLimit { joint: 1, jerk: 9000.0, limit: 3750.0 };
/// assert_eq!(r.joint(), 1);
/// assert_eq!(r.to_string(), "joint 1: commanded jerk 9000.0 rad/s^3 past its limit 3750.0");
/// ```
#[derive(Clone, Copy, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum Reflex {
    /// A commanded position beyond a joint limit.
    #[error("joint {joint}: commanded position {position:.4} rad outside [{lower:.4}, {upper:.4}]")]
    PositionLimit {
        /// Joint index, 0 to 6.
        joint: usize,
        /// The commanded position (rad).
        position: f64,
        /// The joint's lower limit (rad).
        lower: f64,
        /// The joint's upper limit (rad).
        upper: f64,
    },
    /// A commanded velocity above a joint's limit.
    #[error("joint {joint}: commanded velocity {velocity:.4} rad/s past its limit {limit:.3}")]
    VelocityLimit {
        /// Joint index, 0 to 6.
        joint: usize,
        /// The commanded velocity (rad/s).
        velocity: f64,
        /// The limit (rad/s).
        limit: f64,
    },
    /// A commanded acceleration above a joint's limit.
    #[error(
        "joint {joint}: commanded acceleration {acceleration:.2} rad/s^2 past its limit {limit:.1}"
    )]
    AccelerationLimit {
        /// Joint index, 0 to 6.
        joint: usize,
        /// The commanded acceleration (rad/s^2).
        acceleration: f64,
        /// The limit (rad/s^2).
        limit: f64,
    },
    /// A commanded jerk above a joint's limit.
    #[error("joint {joint}: commanded jerk {jerk:.1} rad/s^3 past its limit {limit:.1}")]
    JerkLimit {
        /// Joint index, 0 to 6.
        joint: usize,
        /// The commanded jerk (rad/s^3).
        jerk: f64,
        /// The limit (rad/s^3).
        limit: f64,
    },
}

impl Reflex {
    /// The joint the reflex is about.
    ///
    /// ```
    /// let r = reach_stacking::hardware::Reflex::VelocityLimit { joint: 4, velocity: 3.0, limit: 2.61 };
    /// assert_eq!(r.joint(), 4);
    /// ```
    pub fn joint(&self) -> usize {
        match *self {
            Reflex::PositionLimit { joint, .. }
            | Reflex::VelocityLimit { joint, .. }
            | Reflex::AccelerationLimit { joint, .. }
            | Reflex::JerkLimit { joint, .. } => joint,
        }
    }
}

/// Relative slack on the velocity, acceleration and jerk limits: rounding in the finite
/// differences (a jerk is a third difference over 1e-9 s^3), nothing more.
const LIMIT_SLACK: f64 = 1e-6;
/// Slack on the position limits (rad).
const POSITION_SLACK: f64 = 1e-6;

/// What a Franka controller checks on every command: the position within the joint limits,
/// and the velocity, acceleration and jerk (finite differences of the commanded positions
/// at [`COMMAND_PERIOD`]) within Franka's published limits. The simulated arm runs one; a
/// strategy can run one over a trajectory before sending it ([`verify`](Self::verify)).
///
/// ```
/// use reach_stacking::hardware::{CommandMonitor, Reflex};
/// use reach_kinematics::robots::PANDA_NEUTRAL;
/// let mut m = CommandMonitor::at_rest(PANDA_NEUTRAL);
/// assert!(m.command(&PANDA_NEUTRAL).is_ok());   // holding still
/// let mut q = PANDA_NEUTRAL;
/// q[3] += 1e-5; // a 10 urad jump: 10 rad/s^2 (12.5 allowed), 1e4 rad/s^3 (6250 allowed)
/// assert!(matches!(m.command(&q), Err(Reflex::JerkLimit { joint: 3, .. })));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct CommandMonitor {
    position: [f64; ARM_DOF],
    velocity: [f64; ARM_DOF],
    acceleration: [f64; ARM_DOF],
}

impl CommandMonitor {
    /// A controller whose last commands held the arm still at `q`.
    pub fn at_rest(q: [f64; ARM_DOF]) -> Self {
        CommandMonitor {
            position: q,
            velocity: [0.0; ARM_DOF],
            acceleration: [0.0; ARM_DOF],
        }
    }

    /// The last accepted command: position, and its finite-difference velocity and
    /// acceleration.
    pub fn state(&self) -> ([f64; ARM_DOF], [f64; ARM_DOF], [f64; ARM_DOF]) {
        (self.position, self.velocity, self.acceleration)
    }

    /// Checks the next command (one period after the last); accepts it, or refuses it with
    /// the first limit it breaks and keeps the last state.
    ///
    /// # Errors
    /// The [`Reflex`] of the first joint and quantity past its limit (a NaN is past all).
    pub fn command(&mut self, q: &[f64; ARM_DOF]) -> Result<(), Reflex> {
        let p = COMMAND_PERIOD;
        let mut v = [0.0; ARM_DOF];
        let mut a = [0.0; ARM_DOF];
        for j in 0..ARM_DOF {
            let (lower, upper) = (PANDA_LOWER[j], PANDA_UPPER[j]);
            if !(q[j] >= lower - POSITION_SLACK && q[j] <= upper + POSITION_SLACK) {
                return Err(Reflex::PositionLimit {
                    joint: j,
                    position: q[j],
                    lower,
                    upper,
                });
            }
            v[j] = (q[j] - self.position[j]) / p;
            a[j] = (v[j] - self.velocity[j]) / p;
            let jerk = (a[j] - self.acceleration[j]) / p;
            // A NaN is past every limit.
            let past = |x: f64, limit: f64| x.is_nan() || x.abs() > limit * (1.0 + LIMIT_SLACK);
            if past(v[j], PANDA_VELOCITY[j]) {
                return Err(Reflex::VelocityLimit {
                    joint: j,
                    velocity: v[j],
                    limit: PANDA_VELOCITY[j],
                });
            }
            if past(a[j], PANDA_ACCELERATION[j]) {
                return Err(Reflex::AccelerationLimit {
                    joint: j,
                    acceleration: a[j],
                    limit: PANDA_ACCELERATION[j],
                });
            }
            if past(jerk, PANDA_JERK[j]) {
                return Err(Reflex::JerkLimit {
                    joint: j,
                    jerk,
                    limit: PANDA_JERK[j],
                });
            }
        }
        self.position = *q;
        self.velocity = v;
        self.acceleration = a;
        Ok(())
    }

    /// Runs `trajectory` through a copy of this monitor as the controller would: a command
    /// every period from the first (one period after the start) to three past the end, where
    /// the arm holds the last position.
    ///
    /// # Errors
    /// The first [`Reflex`] the controller would stop on.
    ///
    /// ```
    /// use reach_stacking::hardware::CommandMonitor;
    /// use reach_stacking::trajectory::WaypointTrajectory;
    /// use reach_kinematics::robots::PANDA_NEUTRAL;
    /// let mut goal = PANDA_NEUTRAL;
    /// goal[0] += 0.3;
    /// let quintic = WaypointTrajectory::timed(&[PANDA_NEUTRAL, goal], 1.0)?;
    /// assert!(CommandMonitor::at_rest(PANDA_NEUTRAL).verify(&quintic).is_ok());
    /// # Ok::<(), reach_stacking::trajectory::TrajectoryError>(())
    /// ```
    pub fn verify(&self, trajectory: &dyn JointTrajectory) -> Result<(), Reflex> {
        let mut m = self.clone();
        let n = (trajectory.duration() / COMMAND_PERIOD).ceil() as usize + 3;
        let mut q = [0.0; ARM_DOF];
        for k in 1..=n {
            trajectory.position_into(k as f64 * COMMAND_PERIOD, &mut q);
            m.command(&q)?;
        }
        Ok(())
    }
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
