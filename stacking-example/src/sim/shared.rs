//! A world shared by the hardware handles of one or two robots, advanced in lockstep.
//!
//! Each robot's handles form one agent. Simulated time stands still while any agent is
//! computing (a match charges the computing to the clock through its metered handles, see
//! [`crate::run::ComputeTime`]); when every agent is
//! waiting (in [`Clock::wait`], [`Arm::execute`] or a gripper call), the world steps until
//! the first of them has what it waits for. Commands therefore take effect at well-defined
//! simulated times whatever the threads do, and a seeded match is deterministic.

use crate::hardware::{
    Arm, BlockDetector, Clock, Detection, Gripper, GripperState, JointState, Robot,
};
use crate::scene::{SceneConfig, Team};
use crate::sim::{SimError, World};
use crate::trajectory::JointTrajectory;
use nalgebra::Isometry3;
use std::ops::{Deref, DerefMut};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};

/// Slack when comparing simulated times (s).
const TIME_EPS: f64 = 1e-9;
/// Extra time [`Arm::execute`] allows past a trajectory's end before it gives up (s).
const EXECUTE_MARGIN: f64 = 1.0;

/// What a waiting agent waits for; each also ends at its deadline.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Until {
    Deadline,
    ArmIdle,
    GripperSettled,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Wake {
    deadline: f64,
    until: Until,
}

#[derive(Debug)]
struct Agent {
    team: Team,
    /// Cleared when the agent's handles are dropped, without the lock (a thread holding a
    /// [`WorldGuard`] may drop them).
    active: Arc<AtomicBool>,
    wake: Option<Wake>,
}

impl Agent {
    fn is_active(&self) -> bool {
        self.active.load(Ordering::SeqCst)
    }
}

#[derive(Debug)]
struct Inner {
    world: World,
    agents: Vec<Agent>,
    time_limit: Option<f64>,
}

#[derive(Debug)]
struct Shared {
    inner: Mutex<Inner>,
    changed: Condvar,
}

impl Inner {
    fn satisfied(&self, agent: usize) -> bool {
        let a = &self.agents[agent];
        let Some(wake) = a.wake else { return true };
        if self.world.time() >= wake.deadline - TIME_EPS {
            return true;
        }
        let Ok(robot) = self.world.robot(a.team) else {
            return true;
        };
        match wake.until {
            Until::Deadline => false,
            Until::ArmIdle => !robot.panda.is_moving(),
            Until::GripperSettled => robot.panda.gripper_settled(),
        }
    }

    fn all_waiting(&self) -> bool {
        self.agents
            .iter()
            .filter(|a| a.is_active())
            .all(|a| a.wake.is_some())
    }

    fn any_satisfied(&self) -> bool {
        (0..self.agents.len()).any(|i| self.agents[i].is_active() && self.satisfied(i))
    }

    fn time_up(&self) -> bool {
        self.time_limit
            .is_some_and(|limit| self.world.time() >= limit - TIME_EPS)
    }
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic elsewhere leaves the world usable: take it anyway rather than panic too.
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Blocks agent `agent` until `wake` holds, stepping the world whenever every agent is
    /// waiting.
    fn wait(&self, agent: usize, wake: Wake) -> Result<(), SimError> {
        let mut inner = self.lock();
        inner.agents[agent].wake = Some(wake);
        loop {
            if inner.satisfied(agent) {
                inner.agents[agent].wake = None;
                return Ok(());
            }
            if inner.time_up() {
                inner.agents[agent].wake = None;
                return Err(SimError::TimeLimit {
                    time: inner.world.time(),
                });
            }
            // Step only when nobody can act; an agent already due must run first.
            if inner.all_waiting() && !inner.any_satisfied() {
                while !inner.any_satisfied() && !inner.time_up() {
                    inner.world.step();
                }
                self.changed.notify_all();
            } else {
                inner = self
                    .changed
                    .wait(inner)
                    .unwrap_or_else(PoisonError::into_inner);
            }
        }
    }
}

/// A world shared between robots' hardware handles (cheap to clone: all clones are the same
/// world).
#[derive(Clone, Debug)]
pub struct Simulation {
    shared: Arc<Shared>,
}

thread_local! {
    /// Whether this thread holds a [`WorldGuard`]: a handle used meanwhile would wait for
    /// the lock forever, so it returns [`SimError::WorldLocked`] instead.
    static HOLDS_WORLD: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// The world, locked for reading ground truth or for stepping by hand. While a thread holds
/// one, that thread's hardware handles return [`SimError::WorldLocked`].
#[derive(Debug)]
pub struct WorldGuard<'a>(MutexGuard<'a, Inner>);

impl Drop for WorldGuard<'_> {
    fn drop(&mut self) {
        HOLDS_WORLD.with(|h| h.set(false));
    }
}

impl Deref for WorldGuard<'_> {
    type Target = World;
    fn deref(&self) -> &World {
        &self.0.world
    }
}

impl DerefMut for WorldGuard<'_> {
    fn deref_mut(&mut self) -> &mut World {
        &mut self.0.world
    }
}

impl Simulation {
    /// The world of `scene` with blocks spawned from `seed`.
    ///
    /// # Errors
    /// As [`World::new`].
    pub fn new(scene: &SceneConfig, seed: u64) -> Result<Simulation, SimError> {
        Ok(Self::from_world(World::new(scene, seed)?))
    }

    /// Shares an existing world.
    pub fn from_world(world: World) -> Simulation {
        let inner = Inner {
            world,
            agents: Vec::new(),
            time_limit: None,
        };
        Simulation {
            shared: Arc::new(Shared {
                inner: Mutex::new(inner),
                changed: Condvar::new(),
            }),
        }
    }

    /// Locks the world (keep the guard short: the robots wait meanwhile; do not lock it
    /// twice in one thread).
    pub fn world(&self) -> WorldGuard<'_> {
        let guard = WorldGuard(self.shared.lock());
        HOLDS_WORLD.with(|h| h.set(true));
        guard
    }

    /// Ends every wait with [`SimError::TimeLimit`] once simulated time reaches `limit`.
    pub fn set_time_limit(&self, limit: Option<f64>) -> Result<(), SimError> {
        self.lock()?.time_limit = limit;
        self.shared.changed.notify_all();
        Ok(())
    }

    /// The hardware handles of `team`'s robot. One set per robot at a time: the robot is
    /// free again when all four handles are dropped.
    ///
    /// Time runs whenever every robot taken so far is waiting, so take all the robots of a
    /// match (or use [`robots`](Self::robots)) before any of them starts playing.
    ///
    /// # Errors
    /// [`SimError::NoRobot`] if the scene has no such robot, [`SimError::RobotInUse`] if its
    /// handles are out, [`SimError::WorldLocked`] if this thread holds the world.
    pub fn robot(&self, team: Team) -> Result<SimRobot, SimError> {
        let mut inner = self.lock()?;
        self.take_robot(&mut inner, team)
    }

    /// The handles of several robots at once, in order: none of them can play before all
    /// are taken, which keeps a match deterministic.
    ///
    /// # Errors
    /// As [`robot`](Self::robot); on an error no robot is taken.
    pub fn robots(&self, teams: &[Team]) -> Result<Vec<SimRobot>, SimError> {
        let mut inner = self.lock()?;
        let taken: Vec<_> = teams
            .iter()
            .map(|&team| self.take_robot(&mut inner, team))
            .collect();
        // Unlock first: on an error the handles taken so far drop in `collect`, and
        // retiring their agents takes the lock.
        drop(inner);
        taken.into_iter().collect()
    }

    fn take_robot(&self, inner: &mut Inner, team: Team) -> Result<SimRobot, SimError> {
        let ee_from_camera = inner.world.robot(team)?.camera.reported_ee_from_camera();
        if inner.agents.iter().any(|a| a.is_active() && a.team == team) {
            return Err(SimError::RobotInUse { team });
        }
        let active = Arc::new(AtomicBool::new(true));
        inner.agents.push(Agent {
            team,
            active: active.clone(),
            wake: None,
        });
        let agent = inner.agents.len() - 1;
        let link = Arc::new(AgentLink {
            shared: self.shared.clone(),
            agent,
            team,
            active,
        });
        Ok(SimRobot {
            arm: SimArm { link: link.clone() },
            gripper: SimGripper { link: link.clone() },
            detector: SimDetector {
                link: link.clone(),
                ee_from_camera,
            },
            clock: SimClock { link },
        })
    }

    fn lock(&self) -> Result<MutexGuard<'_, Inner>, SimError> {
        if HOLDS_WORLD.with(|h| h.get()) {
            return Err(SimError::WorldLocked);
        }
        Ok(self.shared.lock())
    }
}

/// One robot's tie to the shared world; dropping the last handle retires the agent so the
/// others no longer wait for it.
#[derive(Debug)]
struct AgentLink {
    shared: Arc<Shared>,
    agent: usize,
    team: Team,
    active: Arc<AtomicBool>,
}

impl AgentLink {
    fn lock(&self) -> Result<MutexGuard<'_, Inner>, SimError> {
        if HOLDS_WORLD.with(|h| h.get()) {
            return Err(SimError::WorldLocked);
        }
        Ok(self.shared.lock())
    }

    fn wait(&self, deadline: f64, until: Until) -> Result<(), SimError> {
        drop(self.lock()?);
        self.shared.wait(self.agent, Wake { deadline, until })
    }

    fn now(&self) -> Result<f64, SimError> {
        Ok(self.lock()?.world.time())
    }
}

impl Drop for AgentLink {
    fn drop(&mut self) {
        self.active.store(false, Ordering::SeqCst);
        // Taking the lock orders this after any waiter's check, so the notice is not lost
        // (a thread holding a WorldGuard holds the lock already).
        let _guard = (!HOLDS_WORLD.with(|h| h.get())).then(|| self.shared.lock());
        self.shared.changed.notify_all();
    }
}

/// The four hardware handles of one simulated robot.
pub type SimRobot = Robot<SimArm, SimGripper, SimDetector, SimClock>;

/// A simulated Panda arm ([`Arm`]).
#[derive(Debug)]
pub struct SimArm {
    link: Arc<AgentLink>,
}

/// A simulated Franka hand ([`Gripper`]).
#[derive(Debug)]
pub struct SimGripper {
    link: Arc<AgentLink>,
}

/// A simulated wrist camera ([`BlockDetector`]).
#[derive(Debug)]
pub struct SimDetector {
    link: Arc<AgentLink>,
    ee_from_camera: Isometry3<f64>,
}

/// Simulated time ([`Clock`]).
#[derive(Debug)]
pub struct SimClock {
    link: Arc<AgentLink>,
}

impl Arm for SimArm {
    type Error = SimError;

    fn state(&mut self) -> Result<JointState, SimError> {
        Ok(self
            .link
            .lock()?
            .world
            .robot(self.link.team)?
            .panda
            .joint_state())
    }

    fn execute(&mut self, trajectory: Box<dyn JointTrajectory>) -> Result<(), SimError> {
        let deadline = self.link.now()? + trajectory.duration() + EXECUTE_MARGIN;
        self.start(trajectory)?;
        self.link.wait(deadline, Until::ArmIdle)?;
        let mut inner = self.link.lock()?;
        match inner.world.robot_mut(self.link.team)?.panda.take_fault() {
            Some(fault) => Err(SimError::Reflex(fault)),
            None => Ok(()),
        }
    }

    fn start(&mut self, trajectory: Box<dyn JointTrajectory>) -> Result<(), SimError> {
        self.link
            .lock()?
            .world
            .start_trajectory(self.link.team, trajectory)
    }

    fn is_moving(&mut self) -> Result<bool, SimError> {
        let mut inner = self.link.lock()?;
        let panda = &mut inner.world.robot_mut(self.link.team)?.panda;
        match panda.take_fault() {
            Some(fault) => Err(SimError::Reflex(fault)),
            None => Ok(panda.is_moving()),
        }
    }

    fn stop(&mut self) -> Result<(), SimError> {
        let mut inner = self.link.lock()?;
        let now = inner.world.time();
        inner.world.robot_mut(self.link.team)?.panda.stop(now);
        Ok(())
    }

    fn reflex(error: &SimError) -> Option<crate::hardware::Reflex> {
        match error {
            SimError::Reflex(r) => Some(*r),
            _ => None,
        }
    }
}

impl SimGripper {
    /// Sets the fingers' goal, then waits until they settle (or time out).
    fn command(&mut self, width: f64, force: Option<f64>) -> Result<GripperState, SimError> {
        let deadline = {
            let mut inner = self.link.lock()?;
            let now = inner.world.time();
            inner.world.command_gripper(self.link.team, width, force)?;
            let panda = &inner.world.robot(self.link.team)?.panda;
            now + panda.gripper_travel_time() + panda.gripper_settle_timeout()
        };
        self.link.wait(deadline, Until::GripperSettled)?;
        self.state()
    }
}

impl Gripper for SimGripper {
    type Error = SimError;

    fn state(&mut self) -> Result<GripperState, SimError> {
        Ok(self
            .link
            .lock()?
            .world
            .robot(self.link.team)?
            .panda
            .gripper_state())
    }

    fn open(&mut self, width: f64) -> Result<GripperState, SimError> {
        self.command(width, None)
    }

    fn grasp(&mut self, width: f64, force: f64) -> Result<GripperState, SimError> {
        self.command(width, Some(force))
    }
}

impl BlockDetector for SimDetector {
    type Error = SimError;

    fn detections(&mut self) -> Result<Vec<Detection>, SimError> {
        self.link.lock()?.world.detect(self.link.team)
    }

    fn ee_from_camera(&self) -> Isometry3<f64> {
        self.ee_from_camera
    }
}

impl Clock for SimClock {
    type Error = SimError;

    fn now(&self) -> f64 {
        // Only fails while this thread holds the world, which has the same clock.
        self.link.now().unwrap_or(f64::NAN)
    }

    fn wait(&mut self, seconds: f64) -> Result<(), SimError> {
        if !(seconds.is_finite() && seconds >= 0.0) {
            return Err(SimError::InvalidArgument {
                what: "wait time",
                value: seconds,
            });
        }
        let deadline = self.link.now()? + seconds;
        self.link.wait(deadline, Until::Deadline)
    }
}
