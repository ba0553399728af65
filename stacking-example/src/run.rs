//! Seeded matches on the simulator, judged from its ground truth, one at a time
//! ([`run_match`]) or many in parallel ([`evaluate`]).
//!
//! The strategy runs against the simulated hardware traits only; once it is done (or the
//! time limit stops it) the tower is left to settle and then judged from the physics:
//! which blocks rest on the goal platform, one on another, upright. What the strategy
//! believes is reported beside it, never counted.
//!
//! ```
//! use reach_stacking::{run::{run_match, DynamicStrategy, RunOptions}, scene::SceneConfig};
//! // The static task alone (a full match adds the turntable and lasts 180 s).
//! let options = RunOptions { dynamic: DynamicStrategy::None, ..RunOptions::default() };
//! let report = run_match(&SceneConfig::default(), 3, &options)?;
//! assert_eq!(report.summary.static_stacked, 4);
//! assert_eq!(report.summary.env_collisions, 0);
//! # Ok::<(), reach_stacking::run::RunError>(())
//! ```

use crate::hardware::{
    Arm, BlockDetector, Clock, Detection, Gripper, GripperState, JointState, Reflex, Robot,
};
use crate::scene::{SceneConfig, Team};
use crate::sim::{BlockState, EnvContact, SimError, SimRobot, Simulation, Tower, World};
use crate::spawn::BlockKind;
use crate::strategy::{Layout, Phase, Player, PlayerOptions, TaskError, TaskLog};
use crate::trajectory::JointTrajectory;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::Instant;
use thiserror::Error;

/// Why a match could not be set up (a strategy that stops midway is not an error: the
/// match is judged as it stands).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RunError {
    /// The simulation could not be built.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The strategy could not be built.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The scene has no robot to play.
    #[error("the scene has no robot")]
    NoRobot,
}

/// What plays the turntable's blocks once the static ones are stacked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DynamicStrategy {
    /// Tracking with Eq. 22 and intercepting with velocity IK
    /// ([`Player::run_dynamic`]).
    #[default]
    Ours,
    /// The seed's fallback, Algorithm 4 ([`Player::run_dynamic_seed`]).
    Seed,
    /// None: the static task alone.
    None,
}

impl DynamicStrategy {
    /// `"ours"`, `"seed"` or `"none"`.
    pub fn name(self) -> &'static str {
        match self {
            DynamicStrategy::Ours => "ours",
            DynamicStrategy::Seed => "seed",
            DynamicStrategy::None => "none",
        }
    }
}

/// How to run a match.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// Simulated seconds after which every wait ends (the match's time limit; world.md's
    /// 3 minutes by default).
    pub time_limit: Option<f64>,
    /// The strategy's settings.
    pub player: PlayerOptions,
    /// What plays the dynamic blocks.
    pub dynamic: DynamicStrategy,
    /// Simulated seconds the tower is left alone before it is judged (cut short by the
    /// time limit: only the final state counts).
    pub settle: f64,
    /// Record the world's state every this many seconds (`None`: no record).
    pub record_period: Option<f64>,
    /// How the strategy's computing is charged to the match's clock.
    pub compute_time: ComputeTime,
}

/// How the strategy's computing (planning, perception, bookkeeping) is charged to the
/// match's simulated clock. On a real robot the world moves on while the strategy thinks;
/// the simulator stands still instead unless the time is charged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ComputeTime {
    /// Before every hardware call (a command, a reading, the time), the clock advances by
    /// the wall time the strategy spent since its previous call returned, times `scale`: the
    /// call takes effect as late as it would on the robot. Matches then depend on the
    /// machine's speed and load, so they are not reproducible to the bit. What
    /// `reach-stacking` plays and evaluates with.
    Measured {
        /// Factor on the measured time (1: this machine's speed).
        scale: f64,
    },
    /// Simulated time stands still while the strategy computes: a seeded match is
    /// reproducible to the bit, whatever the machine's load (the default, for tests).
    #[default]
    Frozen,
}

impl ComputeTime {
    /// The measured time at this machine's speed.
    pub const MEASURED: ComputeTime = ComputeTime::Measured { scale: 1.0 };
}

/// The length of a match (s), world.md's 2021 rules.
pub const MATCH_SECONDS: f64 = 180.0;

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            time_limit: Some(MATCH_SECONDS),
            player: PlayerOptions::default(),
            dynamic: DynamicStrategy::Ours,
            settle: 0.5,
            record_period: None,
            compute_time: ComputeTime::default(),
        }
    }
}

/// One match in figures, as `--json` prints it (for a two-team match, one per team).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunSummary {
    /// The seed of the spawn and of the camera noise.
    pub seed: u64,
    /// The team these figures are of.
    pub team: Team,
    /// What played the dynamic blocks.
    pub dynamic_strategy: DynamicStrategy,
    /// Static blocks in the tower, upright (ground truth).
    pub static_stacked: usize,
    /// Dynamic blocks in the tower, upright (ground truth).
    pub dynamic_stacked: usize,
    /// Height of the tower's highest point above the platform (m).
    pub tower_height_m: f64,
    /// The competition's score of the tower (Value x Altitude in mm).
    pub score: f64,
    /// Simulated time at the end, settling included (s).
    pub sim_time_s: f64,
    /// Simulated time when the static phase ended (s).
    pub static_phase_s: f64,
    /// Wall time of the whole match, planning included (s).
    pub wall_time_s: f64,
    /// Grasps closed on a block.
    pub grasp_attempts: usize,
    /// Grasps the width check accepted.
    pub grasp_successes: usize,
    /// Mean horizontal distance between each tower block's true centre and where the
    /// strategy meant to put it (m); `null` with no block placed.
    pub mean_place_error_m: Option<f64>,
    /// The longest planning of one phase (ms).
    pub max_plan_ms: f64,
    /// Robot contacts with tables, platforms or the turntable.
    pub env_collisions: usize,
    /// Commands the arm's controller refused, stopping the arm (reflexes: a joint past its
    /// position, velocity, acceleration or jerk limit).
    pub reflex_errors: usize,
    /// Grasps closed on a turntable block.
    pub dynamic_grasp_attempts: usize,
    /// Of those, grasps that held the block through the lift by the strategy's own width
    /// check (its belief).
    pub dynamic_grasp_successes: usize,
    /// Grasps the judge saw hold their block: between both fingers, lifted clear of its
    /// support (ground truth, [`crate::sim::GraspContacts::held`]).
    pub judged_grasp_successes: usize,
    /// Of those, grasps of turntable blocks.
    pub judged_dynamic_grasp_successes: usize,
    /// Each dynamic block's cycle (s): from the end of the previous block's place (or of
    /// the static phase) to the end of its own.
    pub dynamic_cycles_s: Vec<f64>,
    /// The mean of `dynamic_cycles_s` (`null` with none).
    pub mean_dynamic_cycle_s: Option<f64>,
    /// Whether the match's time limit ended the strategy.
    pub time_up: bool,
    /// Simulated time charged for the strategy's computing (s; 0 with
    /// [`ComputeTime::Frozen`]).
    pub compute_charged_s: f64,
}

/// One match in full.
#[derive(Clone, Debug)]
pub struct RunReport {
    /// The figures.
    pub summary: RunSummary,
    /// What the strategy did.
    pub log: TaskLog,
    /// Why the strategy stopped early, if it did.
    pub stopped: Option<String>,
    /// Every env collision.
    pub contacts: Vec<EnvContact>,
    /// The tower at the end (ground truth).
    pub tower: Tower,
    /// Every block at the end (ground truth).
    pub blocks: Vec<BlockState>,
    /// Simulated seconds per wall second over the match.
    pub speed: f64,
    /// The other team's report, in a two-team match.
    pub opponent: Option<Box<RunReport>>,
    /// The recorded states (empty unless [`RunOptions::record_period`] is set).
    pub record: Vec<crate::record::Frame>,
}

impl RunReport {
    /// Every team's report, the first team's first.
    pub fn teams(&self) -> Vec<&RunReport> {
        let mut out = vec![self];
        if let Some(other) = &self.opponent {
            out.push(other);
        }
        out
    }

    /// The winner of a two-team match by the competition's rules: the higher score, then
    /// the higher block, then more dynamic blocks; `None` for a tie or one team.
    pub fn winner(&self) -> Option<Team> {
        let other = self.opponent.as_ref()?;
        let key = |r: &RunReport| {
            (
                r.summary.score,
                r.summary.tower_height_m,
                r.summary.dynamic_stacked as f64,
            )
        };
        let (a, b) = (key(self), key(other));
        match a.partial_cmp(&b)? {
            std::cmp::Ordering::Greater => Some(self.summary.team),
            std::cmp::Ordering::Less => Some(other.summary.team),
            std::cmp::Ordering::Equal => None,
        }
    }
}

/// Plays a match on the world of `scene` and `seed`: each of the scene's robots (one, or
/// both in the two-team match) driven by its own strategy on its own thread, the static
/// task then the dynamic one, until done or the time limit; then judges every tower from
/// the ground truth. The report is the first robot's, the other's in `opponent`.
///
/// # Errors
/// [`RunError`] if the world or a strategy cannot be built.
pub fn run_match(
    scene: &SceneConfig,
    seed: u64,
    options: &RunOptions,
) -> Result<RunReport, RunError> {
    let wall = Instant::now();
    let mut teams = scene.robots.clone();
    teams.dedup();
    if teams.is_empty() {
        return Err(RunError::NoRobot);
    }
    let sim = Simulation::new(scene, seed)?;
    sim.set_time_limit(options.time_limit)?;
    let recorder = options
        .record_period
        .map(|period| crate::record::Recorder::attach(&mut sim.world(), period));
    let mut players = Vec::new();
    for (team, robot) in teams.iter().zip(sim.robots(&teams)?) {
        let layout = Layout::new(scene, *team)?;
        let mut player_options = options.player.clone();
        player_options.motion.seed = seed ^ (team.index() as u64) << 32;
        let ee_from_camera = robot.detector.ee_from_camera();
        players.push((Player::new(layout, &ee_from_camera, player_options)?, robot));
    }
    let outcomes: Vec<(TaskLog, Option<String>, bool, f64)> = std::thread::scope(|s| {
        let handles: Vec<_> = players
            .into_iter()
            .map(|(player, robot)| s.spawn(move || play(player, robot, options)))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    (
                        TaskLog::default(),
                        Some("the strategy panicked".into()),
                        false,
                        0.0,
                    )
                })
            })
            .collect()
    });
    let mut world = sim.world();
    let record = recorder.map(|r| r.finish(&mut world)).unwrap_or_default();
    let wall = wall.elapsed().as_secs_f64();
    let mut reports: Vec<RunReport> = teams
        .iter()
        .zip(outcomes)
        .map(|(team, (log, stopped, time_up, charged))| {
            let mut report = judge(
                &world,
                *team,
                seed,
                options.dynamic,
                log,
                stopped,
                time_up,
                wall,
            );
            report.summary.compute_charged_s = charged;
            report
        })
        .collect();
    drop(world);
    let mut first = reports.remove(0);
    first.record = crate::record::with_phases(record, &first, reports.first());
    first.opponent = reports.pop().map(Box::new);
    Ok(first)
}

/// One robot's strategy: the static task, then the dynamic one, then a wait for the tower
/// to settle, its computing charged to the clock as `options` say. Returns its log, why it
/// stopped early (not for the time limit, which ends every match), whether the time limit
/// ended it and the time charged for computing.
fn play(
    mut player: Player,
    robot: SimRobot,
    options: &RunOptions,
) -> (TaskLog, Option<String>, bool, f64) {
    let mut robot = metered(robot, options.compute_time);
    let mut result = player.run_static(&mut robot);
    if result.is_ok() {
        result = match options.dynamic {
            DynamicStrategy::Ours => player.run_dynamic(&mut robot),
            DynamicStrategy::Seed => player.run_dynamic_seed(&mut robot),
            DynamicStrategy::None => Ok(()),
        };
    }
    let time_up = result.as_ref().err().is_some_and(is_time_limit);
    let stopped = result
        .err()
        .filter(|e| !is_time_limit(e))
        .map(|e| e.to_string());
    // The time limit, if it ended the match, ends this wait at once.
    let _ = robot.clock.wait(options.settle);
    let charged = robot.clock.charged();
    (player.into_log(), stopped, time_up, charged)
}

/// The clock and what the strategy's computing has cost so far, shared by a robot's
/// metered handles.
#[derive(Debug)]
struct Meter<C> {
    clock: C,
    mode: ComputeTime,
    /// When the strategy last got control back from a hardware call.
    last: Instant,
    charged: f64,
}

impl<C: Clock> Meter<C> {
    /// Lets the time the strategy computed since its last call pass.
    fn charge(&mut self) -> Result<(), C::Error> {
        let ComputeTime::Measured { scale } = self.mode else {
            return Ok(());
        };
        let dt = self.last.elapsed().as_secs_f64() * scale;
        if dt > 0.0 && dt.is_finite() {
            self.charged += dt;
            self.clock.wait(dt)?;
        }
        Ok(())
    }
}

/// A hardware handle whose every call first charges the strategy's computing to the clock
/// (see [`ComputeTime`]); the robot's four handles share one meter.
#[derive(Debug)]
pub struct Metered<T, C> {
    inner: T,
    meter: Arc<Mutex<Meter<C>>>,
}

impl<T, C: Clock> Metered<T, C> {
    fn lock(&self) -> MutexGuard<'_, Meter<C>> {
        self.meter.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Charges the computing since the last call, runs `f`, and restarts the meter when it
    /// returns (time spent inside a call is the hardware's, not the strategy's).
    fn call<R, E>(&mut self, f: impl FnOnce(&mut T) -> Result<R, E>) -> Result<R, E>
    where
        E: From<C::Error>,
    {
        self.lock().charge()?;
        let out = f(&mut self.inner);
        self.lock().last = Instant::now();
        out
    }

    /// Simulated time charged so far (s).
    pub fn charged(&self) -> f64 {
        self.lock().charged
    }
}

/// The metered clock: the meter holds the clock itself.
type MeteredClock<C> = Metered<(), C>;

/// A simulated robot's handles, metered.
type MeteredRobot = Robot<
    Metered<crate::sim::SimArm, crate::sim::SimClock>,
    Metered<crate::sim::SimGripper, crate::sim::SimClock>,
    Metered<crate::sim::SimDetector, crate::sim::SimClock>,
    MeteredClock<crate::sim::SimClock>,
>;

/// `robot`'s handles, metered.
fn metered(robot: SimRobot, mode: ComputeTime) -> MeteredRobot {
    let meter = Arc::new(Mutex::new(Meter {
        clock: robot.clock,
        mode,
        last: Instant::now(),
        charged: 0.0,
    }));
    let wrap = |inner| Metered {
        inner,
        meter: meter.clone(),
    };
    Robot {
        arm: wrap(robot.arm),
        gripper: Metered {
            inner: robot.gripper,
            meter: meter.clone(),
        },
        detector: Metered {
            inner: robot.detector,
            meter: meter.clone(),
        },
        clock: Metered { inner: (), meter },
    }
}

impl<A: Arm, C: Clock<Error = A::Error>> Arm for Metered<A, C> {
    type Error = A::Error;

    fn state(&mut self) -> Result<JointState, A::Error> {
        self.call(|a| a.state())
    }

    fn execute(&mut self, trajectory: Box<dyn JointTrajectory>) -> Result<(), A::Error> {
        self.call(|a| a.execute(trajectory))
    }

    fn start(&mut self, trajectory: Box<dyn JointTrajectory>) -> Result<(), A::Error> {
        self.call(|a| a.start(trajectory))
    }

    fn is_moving(&mut self) -> Result<bool, A::Error> {
        self.call(|a| a.is_moving())
    }

    fn stop(&mut self) -> Result<(), A::Error> {
        self.call(|a| a.stop())
    }

    fn reflex(error: &A::Error) -> Option<Reflex> {
        A::reflex(error)
    }
}

impl<G: Gripper, C: Clock<Error = G::Error>> Gripper for Metered<G, C> {
    type Error = G::Error;

    fn state(&mut self) -> Result<GripperState, G::Error> {
        self.call(|g| g.state())
    }

    fn open(&mut self, width: f64) -> Result<GripperState, G::Error> {
        self.call(|g| g.open(width))
    }

    fn grasp(&mut self, width: f64, force: f64) -> Result<GripperState, G::Error> {
        self.call(|g| g.grasp(width, force))
    }
}

impl<D: BlockDetector, C: Clock<Error = D::Error>> BlockDetector for Metered<D, C> {
    type Error = D::Error;

    fn detections(&mut self) -> Result<Vec<Detection>, D::Error> {
        self.call(|d| d.detections())
    }

    fn ee_from_camera(&self) -> nalgebra::Isometry3<f64> {
        self.inner.ee_from_camera()
    }
}

impl<C: Clock> Clock for MeteredClock<C> {
    type Error = C::Error;

    fn now(&self) -> f64 {
        let mut meter = self.lock();
        // A time limit reached here comes back from the next call that can fail.
        let _ = meter.charge();
        meter.last = Instant::now();
        meter.clock.now()
    }

    fn wait(&mut self, seconds: f64) -> Result<(), C::Error> {
        let mut meter = self.lock();
        meter.charge()?;
        let out = meter.clock.wait(seconds);
        meter.last = Instant::now();
        out
    }
}

/// Whether a strategy stopped because the match's time was up.
fn is_time_limit(e: &TaskError) -> bool {
    e.device_error()
        .and_then(|d| d.downcast_ref::<SimError>())
        .is_some_and(|d| matches!(d, SimError::TimeLimit { .. }))
}

/// The match's figures from the world's ground truth and the strategy's log.
#[allow(clippy::too_many_arguments)]
fn judge(
    world: &World,
    team: Team,
    seed: u64,
    dynamic: DynamicStrategy,
    log: TaskLog,
    stopped: Option<String>,
    time_up: bool,
    wall: f64,
) -> RunReport {
    let tower = world.tower(team);
    let upright = |kind: fn(BlockKind) -> bool| {
        tower
            .blocks
            .iter()
            .filter(|b| b.upright && kind(b.kind))
            .count()
    };
    let errors: Vec<f64> = tower
        .blocks
        .iter()
        .filter_map(|b| {
            let (_, target) = log.place_targets.iter().find(|(id, _)| *id == b.id)?;
            let truth = world.block(b.id)?.pose.translation.vector;
            Some(((truth.x - target[0]).powi(2) + (truth.y - target[1]).powi(2)).sqrt())
        })
        .collect();
    let contacts = world
        .env_contacts(team)
        .map(<[_]>::to_vec)
        .unwrap_or_default();
    let time = world.time();
    let cycles: Vec<f64> = log.dynamic_cycles.iter().map(|(_, a, b)| b - a).collect();
    let holds = world.judged_holds(team).unwrap_or_default();
    let (judged, judged_dynamic) = judged_grasps(&log, holds);
    let summary = RunSummary {
        seed,
        team,
        dynamic_strategy: dynamic,
        static_stacked: upright(|k| matches!(k, BlockKind::Static(_))),
        dynamic_stacked: upright(|k| k == BlockKind::Dynamic),
        tower_height_m: tower.height,
        score: tower.score,
        sim_time_s: time,
        static_phase_s: log.static_end.unwrap_or(time),
        wall_time_s: wall,
        grasp_attempts: log.grasp_attempts,
        grasp_successes: log.grasp_successes,
        mean_place_error_m: (!errors.is_empty())
            .then(|| errors.iter().sum::<f64>() / errors.len() as f64),
        max_plan_ms: log.max_plan_ms(),
        env_collisions: contacts.len(),
        reflex_errors: world.reflex_errors(team).unwrap_or(0),
        dynamic_grasp_attempts: log.dynamic_grasp_attempts,
        dynamic_grasp_successes: log.dynamic_grasp_successes,
        judged_grasp_successes: judged,
        judged_dynamic_grasp_successes: judged_dynamic,
        mean_dynamic_cycle_s: (!cycles.is_empty())
            .then(|| cycles.iter().sum::<f64>() / cycles.len() as f64),
        dynamic_cycles_s: cycles,
        time_up,
        compute_charged_s: 0.0,
    };
    RunReport {
        summary,
        log,
        stopped,
        contacts,
        tower,
        blocks: world.blocks(),
        speed: time / wall.max(1e-9),
        opponent: None,
        record: Vec::new(),
    }
}

/// How early before a grasp's record a judged hold of its block may begin (s): the record
/// is written once the fingers have settled.
const HOLD_LEAD_S: f64 = 0.05;

/// The grasps of `log` the judge saw hold (all, and of turntable blocks): a hold of the
/// grasp's block beginning after its closing and before the next grasp closed.
fn judged_grasps(log: &TaskLog, holds: &[crate::sim::JudgedHold]) -> (usize, usize) {
    let (mut all, mut dynamic) = (0, 0);
    for (i, g) in log.grasps.iter().enumerate() {
        let next = log.grasps.get(i + 1).map_or(f64::INFINITY, |n| n.time);
        let held = holds
            .iter()
            .any(|h| h.block == g.block && h.start >= g.time - HOLD_LEAD_S && h.start < next);
        all += usize::from(held);
        dynamic += usize::from(held && g.dynamic);
    }
    (all, dynamic)
}

/// Mean and spread of one figure over runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    /// The mean.
    pub mean: f64,
    /// The 5th percentile (nearest rank).
    pub p5: f64,
    /// The 95th percentile (nearest rank).
    pub p95: f64,
}

impl Spread {
    /// The spread of `values` (all zero for none).
    ///
    /// ```
    /// let s = reach_stacking::run::Spread::of(&[(1..=100).map(f64::from).collect::<Vec<_>>()][0]);
    /// assert_eq!((s.mean, s.p5, s.p95), (50.5, 5.0, 95.0));
    /// ```
    pub fn of(values: &[f64]) -> Spread {
        if values.is_empty() {
            return Spread::default();
        }
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let rank = |p: f64| {
            let i = (p * sorted.len() as f64).ceil() as usize;
            sorted[i.clamp(1, sorted.len()) - 1]
        };
        Spread {
            mean: sorted.iter().sum::<f64>() / sorted.len() as f64,
            p5: rank(0.05),
            p95: rank(0.95),
        }
    }
}

/// Many matches in figures, as `eval --json` prints them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalSummary {
    /// Matches run.
    pub runs: usize,
    /// Fraction of matches with every static block in the tower.
    pub static_success_rate: f64,
    /// Fraction with every static block in the tower and no env collision.
    pub clean_success_rate: f64,
    /// Mean static blocks in the tower.
    pub mean_static_stacked: f64,
    /// Mean simulated duration of the static phase (s).
    pub mean_static_phase_s: f64,
    /// Mean score.
    pub mean_score: f64,
    /// Spread of the static phase's duration (s).
    pub static_phase_s: Spread,
    /// Spread of the matches' wall time (s).
    pub wall_time_s: Spread,
    /// Spread of the mean place error (m), over matches that placed a block.
    pub place_error_m: Spread,
    /// Spread of each match's longest planning (ms).
    pub max_plan_ms: Spread,
    /// Grasps accepted over grasps closed.
    pub grasp_success_rate: f64,
    /// Matches with at least one env collision.
    pub runs_with_env_collisions: usize,
    /// Total env collisions.
    pub env_collisions: usize,
    /// Reflexes of the arm's controller, all matches together.
    pub reflex_errors: usize,
    /// Simulated seconds per wall second per thread, over all matches.
    pub sim_speed: f64,
    /// Each phase's share: sim time per match, per occurrence, and its longest planning.
    pub phases: Vec<PhaseFigures>,
    /// Seeds whose match did not stack every static block, or touched the environment.
    pub failed_seeds: Vec<u64>,
    /// Matches that could not be set up, with why.
    pub errors: Vec<String>,
    /// Turntable grasps that held through the lift over turntable grasps closed, by the
    /// strategy's own width check (its belief).
    pub dynamic_grasp_success_rate: f64,
    /// Turntable grasps the judge saw hold (both fingers, lifted clear of the support) over
    /// turntable grasps closed (ground truth).
    pub judged_dynamic_grasp_success_rate: f64,
    /// Grasps the judge saw hold over grasps closed, static and dynamic.
    pub judged_grasp_success_rate: f64,
    /// Turntable grasps closed, all matches together (0: the dynamic rates mean nothing).
    pub dynamic_grasp_attempts: usize,
    /// Mean dynamic blocks in the tower (ground truth).
    pub mean_dynamic_stacked: f64,
    /// Mean cycle per dynamic block placed (s), over every cycle of every match.
    pub mean_dynamic_cycle_s: f64,
    /// Spread of the dynamic blocks in the tower.
    pub dynamic_stacked: Spread,
    /// Fraction of matches with at least 4 dynamic blocks on the tower.
    pub four_dynamic_rate: f64,
    /// Spread of the score.
    pub score: Spread,
    /// Each match's figures, by seed.
    pub per_run: Vec<RunFigures>,
}

/// One match's figures in an evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunFigures {
    /// The seed.
    pub seed: u64,
    /// Static blocks in the tower.
    pub static_stacked: usize,
    /// Dynamic blocks in the tower.
    pub dynamic_stacked: usize,
    /// Turntable grasps closed.
    pub dynamic_grasp_attempts: usize,
    /// Turntable grasps that held, by the width check.
    pub dynamic_grasp_successes: usize,
    /// Turntable grasps that held, as judged.
    pub judged_dynamic_grasp_successes: usize,
    /// Mean dynamic cycle (s), `null` with none.
    pub mean_dynamic_cycle_s: Option<f64>,
    /// The score.
    pub score: f64,
    /// Env collisions.
    pub env_collisions: usize,
    /// Reflexes of the arm's controller.
    pub reflex_errors: usize,
}

/// One phase over many matches.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseFigures {
    /// The phase.
    pub phase: Phase,
    /// How often it ran per match, on average.
    pub per_match: f64,
    /// Simulated seconds it took per match, on average.
    pub seconds_per_match: f64,
    /// Simulated seconds of one occurrence, on average.
    pub mean_s: f64,
    /// The longest planning of one occurrence (ms).
    pub max_plan_ms: f64,
}

/// Each phase's figures over `reports`, in the order the phases first appear.
fn phase_figures(reports: &[&RunReport]) -> Vec<PhaseFigures> {
    let mut out: Vec<PhaseFigures> = Vec::new();
    let n = reports.len().max(1) as f64;
    for p in reports.iter().flat_map(|r| &r.log.phases) {
        let index = match out.iter().position(|f| f.phase == p.phase) {
            Some(i) => i,
            None => {
                out.push(PhaseFigures {
                    phase: p.phase,
                    per_match: 0.0,
                    seconds_per_match: 0.0,
                    mean_s: 0.0,
                    max_plan_ms: 0.0,
                });
                out.len() - 1
            }
        };
        let f = &mut out[index];
        f.per_match += 1.0;
        f.seconds_per_match += p.end - p.start;
        f.max_plan_ms = f.max_plan_ms.max(p.plan_ms);
    }
    for f in &mut out {
        f.mean_s = f.seconds_per_match / f.per_match.max(1.0);
        f.per_match /= n;
        f.seconds_per_match /= n;
    }
    out
}

/// Plays `seeds` in parallel (rayon), calling `progress(done, total)` after each match;
/// returns the reports in seed order.
pub fn evaluate(
    scene: &SceneConfig,
    seeds: &[u64],
    options: &RunOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<Result<RunReport, RunError>> {
    let done = AtomicUsize::new(0);
    seeds
        .par_iter()
        .map(|&seed| {
            let report = run_match(scene, seed, options);
            progress(done.fetch_add(1, Ordering::SeqCst) + 1, seeds.len());
            report
        })
        .collect()
}

/// The figures of many matches; `static_blocks` is how many a full static phase stacks.
pub fn summarize(reports: &[Result<RunReport, RunError>], static_blocks: usize) -> EvalSummary {
    let ok: Vec<&RunReport> = reports.iter().filter_map(|r| r.as_ref().ok()).collect();
    let n = ok.len().max(1) as f64;
    let all = |f: fn(&RunSummary) -> f64| ok.iter().map(|r| f(&r.summary)).collect::<Vec<_>>();
    let full = |r: &RunReport| r.summary.static_stacked >= static_blocks;
    let clean = |r: &RunReport| full(r) && r.summary.env_collisions == 0;
    let attempts: usize = ok.iter().map(|r| r.summary.grasp_attempts).sum();
    let successes: usize = ok.iter().map(|r| r.summary.grasp_successes).sum();
    let dyn_attempts: usize = ok.iter().map(|r| r.summary.dynamic_grasp_attempts).sum();
    let dyn_successes: usize = ok.iter().map(|r| r.summary.dynamic_grasp_successes).sum();
    let judged: usize = ok.iter().map(|r| r.summary.judged_grasp_successes).sum();
    let judged_dyn: usize = ok
        .iter()
        .map(|r| r.summary.judged_dynamic_grasp_successes)
        .sum();
    let cycles: Vec<f64> = ok
        .iter()
        .flat_map(|r| r.summary.dynamic_cycles_s.iter().copied())
        .collect();
    let errors: Vec<f64> = ok
        .iter()
        .filter_map(|r| r.summary.mean_place_error_m)
        .collect();
    let sim: f64 = ok.iter().map(|r| r.summary.sim_time_s).sum();
    let wall: f64 = ok.iter().map(|r| r.summary.wall_time_s).sum();
    EvalSummary {
        runs: reports.len(),
        static_success_rate: ok.iter().filter(|r| full(r)).count() as f64 / n,
        clean_success_rate: ok.iter().filter(|r| clean(r)).count() as f64 / n,
        mean_static_stacked: all(|s| s.static_stacked as f64).iter().sum::<f64>() / n,
        mean_static_phase_s: Spread::of(&all(|s| s.static_phase_s)).mean,
        mean_score: all(|s| s.score).iter().sum::<f64>() / n,
        static_phase_s: Spread::of(&all(|s| s.static_phase_s)),
        wall_time_s: Spread::of(&all(|s| s.wall_time_s)),
        place_error_m: Spread::of(&errors),
        max_plan_ms: Spread::of(&all(|s| s.max_plan_ms)),
        grasp_success_rate: successes as f64 / attempts.max(1) as f64,
        runs_with_env_collisions: ok.iter().filter(|r| r.summary.env_collisions > 0).count(),
        env_collisions: ok.iter().map(|r| r.summary.env_collisions).sum(),
        reflex_errors: ok.iter().map(|r| r.summary.reflex_errors).sum(),
        sim_speed: sim / wall.max(1e-9),
        phases: phase_figures(&ok),
        failed_seeds: ok
            .iter()
            .filter(|r| !clean(r))
            .map(|r| r.summary.seed)
            .collect(),
        dynamic_grasp_success_rate: dyn_successes as f64 / dyn_attempts.max(1) as f64,
        judged_dynamic_grasp_success_rate: judged_dyn as f64 / dyn_attempts.max(1) as f64,
        judged_grasp_success_rate: judged as f64 / attempts.max(1) as f64,
        dynamic_grasp_attempts: dyn_attempts,
        mean_dynamic_stacked: all(|s| s.dynamic_stacked as f64).iter().sum::<f64>() / n,
        mean_dynamic_cycle_s: Spread::of(&cycles).mean,
        dynamic_stacked: Spread::of(&all(|s| s.dynamic_stacked as f64)),
        four_dynamic_rate: ok.iter().filter(|r| r.summary.dynamic_stacked >= 4).count() as f64 / n,
        score: Spread::of(&all(|s| s.score)),
        per_run: ok
            .iter()
            .map(|r| {
                let s = &r.summary;
                RunFigures {
                    seed: s.seed,
                    static_stacked: s.static_stacked,
                    dynamic_stacked: s.dynamic_stacked,
                    dynamic_grasp_attempts: s.dynamic_grasp_attempts,
                    dynamic_grasp_successes: s.dynamic_grasp_successes,
                    judged_dynamic_grasp_successes: s.judged_dynamic_grasp_successes,
                    mean_dynamic_cycle_s: s.mean_dynamic_cycle_s,
                    score: s.score,
                    env_collisions: s.env_collisions,
                    reflex_errors: s.reflex_errors,
                }
            })
            .collect(),
        errors: reports
            .iter()
            .filter_map(|r| r.as_ref().err().map(|e| e.to_string()))
            .collect(),
    }
}
