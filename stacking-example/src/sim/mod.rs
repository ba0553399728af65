//! The rapier3d simulation of the competition world, and its implementation of the hardware
//! traits.
//!
//! What is physical: blocks are dynamic cuboids with friction, dropped from their spawn
//! height; the fingers are dynamic bodies on prismatic joints pushed by force-limited
//! position motors, so a block is held by contact and friction alone. What is kinematic: the
//! turntable turns at its rate, and the arm links follow the commanded joint trajectory
//! exactly through forward kinematics, as a stiff joint-position controller does, so a bad
//! motion really knocks blocks. Tables and platforms are fixed.
//!
//! [`World`] is the simulation itself: stepping, ground truth, and the controls the hardware
//! handles use. [`Simulation`] shares a world between the handles of one or two robots
//! ([`SimRobot`]: [`SimArm`], [`SimGripper`], [`SimDetector`], [`SimClock`]) and advances it
//! in lockstep, so each team's strategy can run on its own thread and the match stays
//! deterministic.
//!
//! ```
//! use reach_stacking::{scene::{SceneConfig, Team}, sim::Simulation, hardware::{Clock, Gripper}};
//! let mut scene = SceneConfig::default();
//! scene.blocks.dynamic_count = 0; // a quicker world for the example
//! let sim = Simulation::new(&scene, 1)?;
//! let mut robot = sim.robot(Team::Blue)?;
//! robot.clock.wait(0.5)?;                       // blocks fall and settle meanwhile
//! let closed = robot.gripper.grasp(0.0, 20.0)?; // nothing between the fingers
//! assert!(closed.width() < 0.002);
//! let now = robot.clock.now();                  // (read before locking the world below)
//! assert_eq!(sim.world().time(), now);
//! # Ok::<(), reach_stacking::sim::SimError>(())
//! ```

mod camera;
mod convert;
mod faults;
mod geometry;
mod judge;
mod panda;
mod shared;
mod truth;
mod world;

/// The simulated controller's reflexes are the hardware's ([`crate::hardware::Reflex`]).
pub use crate::hardware::Reflex as ArmFault;
pub use judge::{GraspContacts, HOLD_MIN_S, JudgedHold};
pub use shared::{SimArm, SimClock, SimDetector, SimGripper, SimRobot, Simulation, WorldGuard};
pub use truth::{BlockState, EnvContact, RobotState, Support, Tower, TowerBlock};
pub use world::{Observer, PartKind, World};

use crate::scene::{SceneError, Team};
use crate::spawn::BlockId;
use crate::trajectory::TrajectoryError;
use reach_kinematics::KinematicsError;
use thiserror::Error;

/// What can go wrong in the simulation; the error type of every simulated hardware trait.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// The scene is not usable.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Forward kinematics refused a configuration.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// A trajectory could not be built.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// The scene has no robot for this team.
    #[error("the scene has no {team} robot")]
    NoRobot {
        /// The team asked for.
        team: Team,
    },
    /// Another strategy already drives this team's robot.
    #[error("the {team} robot is already in use")]
    RobotInUse {
        /// The team asked for.
        team: Team,
    },
    /// A trajectory that does not start where the arm is (a real controller refuses jumps).
    #[error("trajectory starts joint {joint} at {trajectory:.4} rad but the arm is at {arm:.4}")]
    TrajectoryStart {
        /// Joint index, 0 to 6.
        joint: usize,
        /// The trajectory's first position.
        trajectory: f64,
        /// Where the arm is.
        arm: f64,
    },
    /// The controller stopped the arm.
    #[error("the arm stopped on a reflex: {0}")]
    Reflex(ArmFault),
    /// A bad argument (a width out of range, a negative wait, a NaN).
    #[error("bad {what}: {value}")]
    InvalidArgument {
        /// What the argument was.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// The match's time is up.
    #[error("the time limit was reached at {time:.3} s")]
    TimeLimit {
        /// Simulated time (s).
        time: f64,
    },
    /// A hardware handle was used while the same thread held the world's lock
    /// ([`Simulation::world`]); drop the guard first.
    #[error("the world is locked by this thread: drop the WorldGuard before using the robot")]
    WorldLocked,
    /// No block has this id.
    #[error("no block {0}")]
    UnknownBlock(BlockId),
    /// A broken invariant of the simulator itself.
    #[error("simulator bug: {0}")]
    Internal(&'static str),
}

/// Collision groups: the environment, the blocks, and one group per robot. A robot does not
/// collide with itself (its links overlap at the joints); link 0, bolted to the table, does
/// not collide with the environment.
mod groups {
    use crate::scene::Team;
    use rapier3d_f64::prelude::{Group, InteractionGroups, InteractionTestMode};

    const ENV: Group = Group::GROUP_1;
    const BLOCKS: Group = Group::GROUP_2;

    fn team_group(team: Team) -> Group {
        match team {
            Team::Blue => Group::GROUP_3,
            Team::Red => Group::GROUP_4,
        }
    }

    fn other(team: Team) -> Group {
        match team {
            Team::Blue => team_group(Team::Red),
            Team::Red => team_group(Team::Blue),
        }
    }

    /// Tables, platforms, the turntable and the floor.
    pub(crate) fn env() -> InteractionGroups {
        InteractionGroups::new(ENV, Group::ALL, InteractionTestMode::And)
    }

    /// Blocks touch everything.
    pub(crate) fn block() -> InteractionGroups {
        InteractionGroups::new(BLOCKS, Group::ALL, InteractionTestMode::And)
    }

    /// A robot part; `with_env` is false for the base link.
    pub(crate) fn robot(team: Team, with_env: bool) -> InteractionGroups {
        let mut filter = BLOCKS | other(team);
        if with_env {
            filter |= ENV;
        }
        InteractionGroups::new(team_group(team), filter, InteractionTestMode::And)
    }
}

/// Collider user data: what a collider belongs to, so contact pairs classify without maps.
mod tag {
    use crate::scene::Team;

    const ENV: u128 = 1;
    const BLOCK: u128 = 2;
    const ROBOT: u128 = 3;

    /// Environment part `index`.
    pub(crate) fn env(index: usize) -> u128 {
        ENV | (index as u128) << 8
    }

    /// Block `id`.
    pub(crate) fn block(id: usize) -> u128 {
        BLOCK | (id as u128) << 8
    }

    /// A part of `team`'s robot.
    pub(crate) fn robot(team: Team) -> u128 {
        ROBOT | (team.index() as u128) << 8
    }

    /// Whether the tagged collider can carry a block: an environment part or a block.
    pub(crate) fn carries(tag: u128) -> bool {
        matches!(tag & 0xff, ENV | BLOCK)
    }

    /// The environment part index, if the tag is one.
    pub(crate) fn as_env(tag: u128) -> Option<usize> {
        (tag & 0xff == ENV).then_some((tag >> 8) as usize)
    }
}
