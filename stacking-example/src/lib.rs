//! # reach-stacking
//!
//! A Franka Panda block-stacking match: the competition world of the seed report (tables,
//! platforms, a turntable, static and dynamic blocks), simulated with rapier3d, behind
//! hardware traits a real arm can implement.
//!
//! The design decision: the task talks only to four traits ([`hardware::Arm`],
//! [`hardware::Gripper`], [`hardware::BlockDetector`], [`hardware::Clock`]), each with its
//! own error type. The simulator ([`sim`]) implements them; so could a Franka driver. Success
//! is judged from the simulator's ground truth ([`sim::World::tower`]), never from what the
//! strategy believes.
//!
//! - [`scene`]: every number of the world as a TOML-overridable field.
//! - [`spawn`]: the seeded spawn of the blocks.
//! - [`trajectory`]: timed joint trajectories, what the arm executes.
//! - [`sim`]: the rapier world, the simulated Panda, camera and ground truth.
//! - [`strategy`]: against the hardware traits, the static task (the seed's Algorithm 3),
//!   the dynamic task (the turntable tracked with the seed's Eq. 22 and intercepted) and
//!   the seed's own dynamic fallback (its Algorithm 4).
//! - [`run`]: seeded matches on the simulator judged from ground truth, one or many, one
//!   team or both, scored by the competition's rules.
//! - [`queries`]: a match's planned moves as planning queries for the planning benchmark.
//! - [`record`]: the world's state at a fixed rate, as JSON lines.
//! - [`pictures`]: a record read back, the eval plots, rerun recordings (feature `rerun`).
//!
//! Units are SI throughout (m, kg, s, N, rad), except fields named `_deg`.
//!
//! ```
//! use reach_stacking::{hardware::{Arm, Clock}, scene::{SceneConfig, Team}, sim::Simulation};
//! use reach_stacking::trajectory::WaypointTrajectory;
//! let mut scene = SceneConfig::default();
//! scene.blocks.dynamic_count = 0;
//! let sim = Simulation::new(&scene, 3)?;
//! let mut robot = sim.robot(Team::Blue)?;
//! let start = robot.arm.state()?.position;
//! let mut goal = start;
//! goal[0] += 0.3;
//! robot.arm.execute(Box::new(WaypointTrajectory::timed(&[start, goal], 0.5)?))?;
//! assert!((robot.arm.state()?.position[0] - goal[0]).abs() < 1e-12);
//! assert!(robot.clock.now() > 0.0);
//! # Ok::<(), reach_stacking::sim::SimError>(())
//! ```

pub mod figures;
pub mod hardware;
pub mod pictures;
pub mod queries;
pub mod randomize;
pub mod record;
pub mod run;
pub mod scene;
pub mod sim;
pub mod spawn;
pub mod strategy;
pub mod trajectory;

/// The guide's examples (`docs/stacking.md`), compiled and run as doc-tests so the guide
/// stays true.
#[cfg(doctest)]
#[doc = include_str!("../../docs/stacking.md")]
struct StackingGuide;
