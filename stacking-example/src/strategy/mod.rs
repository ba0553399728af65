//! The strategies: what the robot does, written against the hardware traits alone
//! ([`crate::hardware`]), so the same code drives the simulator or a real Panda.
//!
//! A [`Player`] is one robot's strategy state: the team's [`Layout`] of the world, the
//! [`Motion`] toolbox (IK, the collision model, the hybrid planner, straight tool lines),
//! the tower it believes it has built, and a [`TaskLog`]. The static task (the seed's
//! Algorithm 3, [`Player::run_static`]) searches the static platform, detects, ranks every
//! block and grasp yaw with the seed's sequencing cost, and picks and places block after
//! block; the phases a block goes through after it is held (lift, transfer, place, release,
//! retreat) are one shared step (`Player::place_held`), which the dynamic task reuses
//! ([`Player::run_dynamic`]: the turntable tracked with Eq. 22 and intercepted;
//! [`Player::run_dynamic_seed`]: the seed's Algorithm 4).
//!
//! ```
//! use reach_stacking::{scene::{SceneConfig, Team}, sim::Simulation};
//! use reach_stacking::strategy::{Layout, Player, PlayerOptions};
//! let scene = SceneConfig::default();
//! let sim = Simulation::new(&scene, 7)?;
//! let mut robot = sim.robot(Team::Blue)?;
//! let layout = Layout::new(&scene, Team::Blue)?;
//! let ee_from_camera = reach_stacking::hardware::BlockDetector::ee_from_camera(&robot.detector);
//! let mut player = Player::new(layout, &ee_from_camera, PlayerOptions::default())?;
//! player.run_static(&mut robot)?;
//! drop(robot);
//! assert_eq!(sim.world().tower(Team::Blue).blocks.len(), 4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod dynamic_task;
pub mod layout;
pub mod log;
pub mod motion;
pub mod nudge;
pub mod perception;
mod player;
mod seed_dynamic;
pub mod sequencing;
mod static_task;
pub mod tracking;
pub mod vision;

pub use dynamic_task::DynamicOptions;
pub use layout::Layout;
pub use log::{Phase, PhaseRecord, TaskLog};
pub use motion::{LineSpeed, Motion, MotionOptions};
pub use player::{Player, PlayerOptions};
pub use seed_dynamic::UNKNOWN_BLOCK;

use reach_collision::CollisionError;
use reach_ik::IkError;
use reach_kinematics::KinematicsError;
use reach_planning::PlanError;
use thiserror::Error;

/// Why a strategy stopped.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TaskError {
    /// A device failed (the arm refused a trajectory, a time limit, a lost connection).
    #[error("{device}: {source}")]
    Hardware {
        /// Which device: `arm`, `gripper`, `detector` or `clock`.
        device: &'static str,
        /// The device's own error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// Inverse kinematics failed.
    #[error(transparent)]
    Ik(#[from] IkError),
    /// The planner failed.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The collision model could not be built.
    #[error(transparent)]
    Collision(#[from] CollisionError),
    /// Forward kinematics refused a configuration.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// A trajectory could not be built.
    #[error(transparent)]
    Trajectory(#[from] crate::trajectory::TrajectoryError),
    /// A straight tool line would collide.
    #[error("the {what} line collides")]
    Blocked {
        /// Which line.
        what: &'static str,
    },
    /// The arm still moved well after its trajectory should have ended.
    #[error("the arm did not stop at the end of its trajectory")]
    StillMoving,
    /// No pose the arm can reach, collision free, for this step.
    #[error("no reachable collision-free pose for the {what}")]
    Unreachable {
        /// Which step.
        what: &'static str,
    },
}

impl TaskError {
    /// The device's own error, if a device failed (to tell a simulator's time limit from a
    /// fault, say).
    pub fn device_error(&self) -> Option<&(dyn std::error::Error + Send + Sync + 'static)> {
        match self {
            TaskError::Hardware { source, .. } => Some(source.as_ref()),
            _ => None,
        }
    }
}

/// Wraps a device's error.
pub(crate) fn device<E: std::error::Error + Send + Sync + 'static>(
    device: &'static str,
) -> impl FnOnce(E) -> TaskError {
    move |e| TaskError::Hardware {
        device,
        source: Box::new(e),
    }
}
