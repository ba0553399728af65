//! What the strategy did: one record per phase (which block, when in match time, how long
//! it computed), and its counters. This is the strategy's own account; success is judged
//! elsewhere, from the simulator's ground truth.

use serde::Serialize;

/// A step of the task.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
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
        }
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One phase as it happened.
#[derive(Clone, Debug, PartialEq, Serialize)]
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
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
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
}

impl TaskLog {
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
