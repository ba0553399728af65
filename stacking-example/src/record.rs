//! Recording a match: the full state of the world at a fixed rate, one JSON object per
//! line (`--record FILE`), so any run can be replayed and plotted.
//!
//! Each line is a [`Frame`]: the match time, the turntable's angle, every block's pose, and
//! for each robot its joints, finger positions and width, every link's and finger's pose,
//! and the phase its strategy was in (from the strategy's log, matched by time after the
//! match). Poses are `[x, y, z, qx, qy, qz, qw]` in the world frame, metres; numbers are
//! rounded to the micrometre (and micro-radian).
//!
//! ```
//! use reach_stacking::{record::Recorder, sim::World};
//! let mut world = World::new(&Default::default(), 0)?;
//! let recorder = Recorder::attach(&mut world, 0.1);
//! world.run_for(0.5);
//! let frames = recorder.finish(&mut world);
//! assert_eq!(frames.len(), 5);
//! assert_eq!(frames[0].blocks.len(), 16);
//! let line = serde_json::to_string(&frames[4]).unwrap();
//! assert!(line.starts_with("{\"t\":0.5,"));
//! # Ok::<(), reach_stacking::sim::SimError>(())
//! ```

use crate::run::RunReport;
use crate::scene::Team;
use crate::sim::World;
use crate::spawn::BlockKind;
use crate::strategy::{Phase, TaskLog};
use nalgebra::Isometry3;
use serde::Serialize;
use std::io::Write;
use std::sync::{Arc, Mutex, PoisonError};

/// The arm's links, as the record names them.
const LINKS: [&str; 9] = [
    "panda_link0",
    "panda_link1",
    "panda_link2",
    "panda_link3",
    "panda_link4",
    "panda_link5",
    "panda_link6",
    "panda_link7",
    "panda_hand",
];

/// One sample of the world.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Frame {
    /// Match time (s).
    pub t: f64,
    /// The turntable's angle from its start, in (-pi, pi] (rad).
    pub turntable_angle: f64,
    /// Every block.
    pub blocks: Vec<BlockFrame>,
    /// Every robot.
    pub robots: Vec<RobotFrame>,
}

/// One block in a frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BlockFrame {
    /// Its id.
    pub id: usize,
    /// `static_blue`, `static_red` or `dynamic`.
    pub kind: &'static str,
    /// Its pose.
    pub pose: [f64; 7],
}

/// One robot in a frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotFrame {
    /// Its team.
    pub team: Team,
    /// The phase its strategy was in (`null` between phases).
    pub phase: Option<Phase>,
    /// The block that phase was about.
    pub block: Option<usize>,
    /// Joint positions (rad).
    pub joints: [f64; 7],
    /// The two finger positions (m).
    pub fingers: [f64; 2],
    /// The opening between them (m).
    pub gripper_width: f64,
    /// Pose of each link, base to hand, then the left and right finger.
    pub links: Vec<(&'static str, [f64; 7])>,
}

/// Collects frames as the world steps (through [`World::set_observer`]).
#[derive(Debug)]
pub struct Recorder {
    frames: Arc<Mutex<Vec<Frame>>>,
}

impl Recorder {
    /// Records `world` every `period` seconds from now on.
    pub fn attach(world: &mut World, period: f64) -> Recorder {
        let frames = Arc::new(Mutex::new(Vec::new()));
        let sink = frames.clone();
        world.set_observer(
            period,
            Some(Box::new(move |w: &World| {
                let frame = sample(w);
                sink.lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .push(frame);
            })),
        );
        Recorder { frames }
    }

    /// Stops recording and returns the frames.
    pub fn finish(self, world: &mut World) -> Vec<Frame> {
        world.set_observer(1.0, None);
        let mut frames = self.frames.lock().unwrap_or_else(PoisonError::into_inner);
        std::mem::take(&mut *frames)
    }
}

/// `frames` with each robot's phase filled in from its team's log.
pub fn with_phases(
    mut frames: Vec<Frame>,
    first: &RunReport,
    second: Option<&RunReport>,
) -> Vec<Frame> {
    let logs: Vec<(Team, &TaskLog)> = std::iter::once(first)
        .chain(second)
        .map(|r| (r.summary.team, &r.log))
        .collect();
    for frame in &mut frames {
        for robot in &mut frame.robots {
            let Some((_, log)) = logs.iter().find(|(t, _)| *t == robot.team) else {
                continue;
            };
            // The last phase that had begun and not ended (phases follow each other).
            if let Some(p) = log
                .phases
                .iter()
                .rev()
                .find(|p| p.start <= frame.t && frame.t < p.end)
            {
                robot.phase = Some(p.phase);
                robot.block = p.block;
            }
        }
    }
    frames
}

/// Writes `frames` as JSON lines.
///
/// # Errors
/// The writer's error.
pub fn write_lines(frames: &[Frame], out: &mut impl Write) -> std::io::Result<()> {
    for frame in frames {
        serde_json::to_writer(&mut *out, frame)?;
        out.write_all(b"\n")?;
    }
    Ok(())
}

fn sample(world: &World) -> Frame {
    let blocks = world
        .blocks()
        .iter()
        .map(|b| BlockFrame {
            id: b.id,
            kind: match b.kind {
                BlockKind::Static(Team::Blue) => "static_blue",
                BlockKind::Static(Team::Red) => "static_red",
                BlockKind::Dynamic => "dynamic",
            },
            pose: pose7(&b.pose),
        })
        .collect();
    let robots = world
        .teams()
        .into_iter()
        .filter_map(|team| robot_frame(world, team))
        .collect();
    Frame {
        t: round(world.time()),
        turntable_angle: round(world.turntable_angle()),
        blocks,
        robots,
    }
}

fn robot_frame(world: &World, team: Team) -> Option<RobotFrame> {
    let state = world.robot_state(team).ok()?;
    let mut links: Vec<(&'static str, [f64; 7])> = LINKS
        .iter()
        .filter_map(|&name| Some((name, pose7(&world.link_pose(team, name)?))))
        .collect();
    if let Some([left, right]) = world.finger_poses(team) {
        links.push(("panda_leftfinger", pose7(&left)));
        links.push(("panda_rightfinger", pose7(&right)));
    }
    Some(RobotFrame {
        team,
        phase: None,
        block: None,
        joints: state.joints.position.map(round),
        fingers: state.gripper.finger_positions.map(round),
        gripper_width: round(state.gripper.width()),
        links,
    })
}

fn pose7(p: &Isometry3<f64>) -> [f64; 7] {
    let t = p.translation.vector;
    let q = p.rotation;
    [t.x, t.y, t.z, q.i, q.j, q.k, q.w].map(round)
}

/// To the micrometre: the record stays readable and small.
fn round(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}
