//! What the strategy did: one record per phase (which block, when in match time, how long
//! it computed), and its counters. This is the strategy's own account; success is judged
//! elsewhere, from the simulator's ground truth.

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

/// A pose as the log writes it: `[x, y, z, qx, qy, qz, qw]`.
pub fn pose_array(p: &Isometry3<f64>) -> [f64; 7] {
    let t = p.translation.vector;
    let q = p.rotation;
    [t.x, t.y, t.z, q.i, q.j, q.k, q.w]
}

/// A step of the task.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// To the search pose over the static platform.
    Search,
    /// Reading the camera and converting to world poses.
    Detect,
    /// The sequencing algorithm: every block and yaw, costed and checked.
    Sequence,
    /// A joint-space move to the pre-grasp pose above the chosen block (fingers opening).
    Approach,
    /// The straight-line descent around the block.
    Descend,
    /// Closing the fingers and checking the width.
    Grasp,
    /// Straight up with the block.
    Lift,
    /// The hybrid planner's move to the pre-place pose over the tower.
    Transfer,
    /// The straight-line descent to the tower's next layer.
    Place,
    /// Opening the fingers.
    Release,
    /// Straight up, clear of the tower (or of a block missed).
    Retreat,
    /// More camera frames of the chosen block from above it, before the descent.
    Look,
    /// Camera frames of the tower from above it: how many layers really stand.
    Verify,
    /// The slowed last centimetres of a place.
    Guard,
    /// Watching the turntable's blocks to track them.
    Watch,
    /// Waiting for a block to come into reach (still watching).
    Wait,
    /// Down around a moving block and along with it while the fingers close.
    Follow,
    /// A push of a static block with the closed gripper, to make room for the fingers.
    Nudge,
}

impl Phase {
    /// The phase's name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Search => "search",
            Phase::Detect => "detect",
            Phase::Sequence => "sequence",
            Phase::Approach => "approach",
            Phase::Descend => "descend",
            Phase::Grasp => "grasp",
            Phase::Lift => "lift",
            Phase::Transfer => "transfer",
            Phase::Place => "place",
            Phase::Release => "release",
            Phase::Retreat => "retreat",
            Phase::Look => "look",
            Phase::Verify => "verify",
            Phase::Guard => "guard",
            Phase::Watch => "watch",
            Phase::Wait => "wait",
            Phase::Follow => "follow",
            Phase::Nudge => "nudge",
        }
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One phase as it happened.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseRecord {
    /// Which step.
    pub phase: Phase,
    /// The block it was about, if one.
    pub block: Option<usize>,
    /// Match time when it began (s).
    pub start: f64,
    /// Match time when it ended (s).
    pub end: f64,
    /// Wall time the strategy spent computing in it: IK, collision checks, planning (ms).
    pub plan_ms: f64,
    /// What came of it, when there is something to say (a width, a count).
    pub note: String,
}

/// The strategy's account of a task.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TaskLog {
    /// Every phase, in order.
    pub phases: Vec<PhaseRecord>,
    /// Grasps closed on a block.
    pub grasp_attempts: usize,
    /// Grasps whose width said a block was held.
    pub grasp_successes: usize,
    /// Blocks released on the tower, in order.
    pub placed: Vec<usize>,
    /// Where each was meant to go: (block, x, y, z of its centre).
    pub place_targets: Vec<(usize, [f64; 3])>,
    /// Match time when the static phase ended (s).
    pub static_end: Option<f64>,
    /// Grasps closed on a turntable block.
    pub dynamic_grasp_attempts: usize,
    /// Of those, grasps that held the block through the lift.
    pub dynamic_grasp_successes: usize,
    /// Each dynamic block released on the tower: (block, match time its cycle began, match
    /// time it ended, after the retreat).
    pub dynamic_cycles: Vec<(usize, f64, f64)>,
    /// What the strategy noticed and did about it (a lost block, a shorter tower).
    pub events: Vec<(f64, String)>,
    /// Every planned motion the arm ran, in order: joint-space moves, tool lines and
    /// followed paths, each with its query (start, goal, the block boxes in the model).
    pub moves: Vec<MoveRecord>,
    /// Every camera frame the strategy read, its detections in the world.
    pub frames: Vec<DetectionFrame>,
    /// Every fit of the turntable tracker, with what it predicted.
    pub fits: Vec<FitRecord>,
    /// Every grasp closed on a block, and what came of it.
    pub grasps: Vec<GraspRecord>,
}

/// What made a motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MoveKind {
    /// The hybrid planner in joint space, timed at the joint limits.
    Joint,
    /// A straight tool line (IK step by step).
    Line,
    /// A tool path following a moving block (velocity IK at 100 Hz).
    Follow,
}

impl MoveKind {
    /// `joint`, `line` or `follow`.
    pub fn name(self) -> &'static str {
        match self {
            MoveKind::Joint => "joint",
            MoveKind::Line => "line",
            MoveKind::Follow => "follow",
        }
    }
}

/// A block box in the collision model (world frame).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstacleRecord {
    /// Its name in the collision scene (`block_3`, `tower_0`).
    pub name: String,
    /// Pose of its centre, `[x, y, z, qx, qy, qz, qw]` (m). For the held block, in the
    /// `panda_hand` frame instead.
    pub pose: [f64; 7],
    /// Half its extent along each of its axes, margins included (m).
    pub half_extents: [f64; 3],
}

/// One planned motion the arm ran: the planning query and its answer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MoveRecord {
    /// The phase it was planned for.
    pub phase: Phase,
    /// The block that phase was about.
    pub block: Option<usize>,
    /// What made it.
    pub kind: MoveKind,
    /// Match time when the arm began it (s).
    pub start_time: f64,
    /// Its duration as timed (s).
    pub duration: f64,
    /// Wall time the planning took (ms).
    pub plan_ms: f64,
    /// Joints at the start (rad).
    pub start: [f64; 7],
    /// Joints at the goal (rad).
    pub goal: [f64; 7],
    /// The planned path's joint waypoints, before time parameterisation (for lines and
    /// follows, the timed trajectory's waypoints), start and goal included (rad).
    pub waypoints: Vec<[f64; 7]>,
    /// The block boxes checked against at plan time (the fixed tables, platforms and
    /// turntable aside); boxes left out of the check (the block being grasped) are not
    /// listed.
    pub obstacles: Vec<ObstacleRecord>,
    /// The held block's box, attached to the hand, if one was held.
    pub attached: Option<ObstacleRecord>,
}

/// One block in a camera frame, in the world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectionRecord {
    /// The block's tag.
    pub id: usize,
    /// The pose as the detector reported it, through the calibration into the world
    /// (`[x, y, z, qx, qy, qz, qw]`, m).
    pub pose: [f64; 7],
    /// Its centre after the strategy's correction of the camera's learnt errors (m).
    pub corrected: [f64; 3],
}

/// One camera frame as the strategy read it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectionFrame {
    /// Match time (s).
    pub time: f64,
    /// The phase that read it.
    pub phase: Phase,
    /// The camera's pose in the world, `[x, y, z, qx, qy, qz, qw]` (optical frame: z along
    /// the view, x right, y down).
    pub camera: [f64; 7],
    /// What the detector reported.
    pub detections: Vec<DetectionRecord>,
    /// Blocks the strategy expected in view that the frame did not hold (dropped by the
    /// detector, or moved away).
    pub missed: Vec<usize>,
}

/// A block's predicted centre in a tracker fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PredictionRecord {
    /// The block's tag.
    pub id: usize,
    /// The time the prediction is for (s).
    pub time: f64,
    /// The predicted centre (m).
    pub position: [f64; 3],
}

/// One fit of the turntable tracker.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitRecord {
    /// Match time of the fit (s).
    pub time: f64,
    /// The fitted centre of the disc (x, y; m).
    pub centre: [f64; 2],
    /// The fitted rate about +z (rad/s).
    pub rate: f64,
    /// The fit's position residual (m, root mean square).
    pub rms: f64,
    /// Each tracked block's centre as the fit puts it at the fit's time.
    pub predictions: Vec<PredictionRecord>,
    /// The intercept chosen from this fit: the block and where it will be when the hand
    /// gets there.
    pub intercept: Option<PredictionRecord>,
}

/// What came of a grasp.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspOutcome {
    /// The width said nothing was held.
    Missed,
    /// The width said held, and nothing later was recorded (the match ended).
    Held,
    /// Not in the fingers after the lift.
    NotHeld,
    /// Lost between the lift and the tower.
    Lost,
    /// Released on the tower.
    Placed,
}

impl GraspOutcome {
    /// Every outcome, in the order plots stack them.
    pub const ALL: [GraspOutcome; 5] = [
        GraspOutcome::Placed,
        GraspOutcome::Held,
        GraspOutcome::Lost,
        GraspOutcome::NotHeld,
        GraspOutcome::Missed,
    ];

    /// The outcome's name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            GraspOutcome::Missed => "missed",
            GraspOutcome::Held => "held",
            GraspOutcome::NotHeld => "not held",
            GraspOutcome::Lost => "lost",
            GraspOutcome::Placed => "placed",
        }
    }
}

/// One grasp closed on a block.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GraspRecord {
    /// Match time the fingers closed (s).
    pub time: f64,
    /// The block.
    pub block: usize,
    /// Which try on this block it was (1 for the first).
    pub attempt: usize,
    /// Whether it was a turntable block.
    pub dynamic: bool,
    /// The width after closing (m).
    pub width: f64,
    /// What came of it.
    pub outcome: GraspOutcome,
}

impl TaskLog {
    /// Records a grasp of `block` closed at `time` (its try number counted from the log).
    pub fn push_grasp(&mut self, time: f64, block: usize, dynamic: bool, width: f64, held: bool) {
        let attempt = 1 + self.grasps.iter().filter(|g| g.block == block).count();
        self.grasps.push(GraspRecord {
            time,
            block,
            attempt,
            dynamic,
            width,
            outcome: if held {
                GraspOutcome::Held
            } else {
                GraspOutcome::Missed
            },
        });
    }

    /// Sets what came of the last grasp of `block`.
    pub fn grasp_outcome(&mut self, block: usize, outcome: GraspOutcome) {
        if let Some(g) = self.grasps.iter_mut().rev().find(|g| g.block == block) {
            g.outcome = outcome;
        }
    }

    /// The longest planning of one phase (ms).
    pub fn max_plan_ms(&self) -> f64 {
        self.phases.iter().map(|p| p.plan_ms).fold(0.0, f64::max)
    }

    /// Sim time and planning time spent per phase kind: (phase, count, seconds, ms).
    pub fn per_phase(&self) -> Vec<(Phase, usize, f64, f64)> {
        let mut out: Vec<(Phase, usize, f64, f64)> = Vec::new();
        for p in &self.phases {
            match out.iter_mut().find(|(phase, ..)| *phase == p.phase) {
                Some(entry) => {
                    entry.1 += 1;
                    entry.2 += p.end - p.start;
                    entry.3 += p.plan_ms;
                }
                None => out.push((p.phase, 1, p.end - p.start, p.plan_ms)),
            }
        }
        out
    }
}
