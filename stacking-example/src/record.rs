//! Recording a match: the full state of the world at a fixed rate, one JSON object per
//! line (`--record FILE`), so any run can be replayed and plotted.
//!
//! Each line is a [`Frame`]: the match time, the turntable's angle, every block's pose, each
//! team's tower as the judge sees it, and for each robot its joints, finger positions and
//! width, every link's and finger's pose, the phase its strategy was in, and what the
//! strategy's log holds from the frame before to this one (phases begun, moves planned,
//! camera frames, tracker fits, grasps, events: [`FrameLog`]), so the whole log can be read
//! back in order ([`crate::pictures::replay`]). The last frame is the world as it was judged.
//! Poses are `[x, y, z, qx, qy, qz, qw]` in the world frame, metres; the world's numbers are
//! rounded to the micrometre (and micro-radian), the log's are not.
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
use crate::strategy::log::{DetectionFrame, FitRecord, GraspRecord, MoveRecord};
use crate::strategy::{Phase, PhaseRecord, TaskLog};
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::io::Write;
use std::sync::{Arc, Mutex, PoisonError};

/// The arm's links, as the record names them (the fingers follow them in a frame).
pub const LINKS: [&str; 9] = [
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Match time (s).
    pub t: f64,
    /// The turntable's angle from its start, in (-pi, pi] (rad).
    pub turntable_angle: f64,
    /// Every block.
    pub blocks: Vec<BlockFrame>,
    /// Each team's tower, judged from the ground truth at this instant.
    #[serde(default)]
    pub towers: Vec<TowerFrame>,
    /// In the last frame only: each team's tower as the match was judged, after the
    /// frame (at the match's end), and when.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub judged: Option<Judged>,
    /// Every robot.
    pub robots: Vec<RobotFrame>,
}

/// One block in a frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BlockFrame {
    /// Its id.
    pub id: usize,
    /// `static_blue`, `static_red` or `dynamic`.
    pub kind: Cow<'static, str>,
    /// Its pose.
    pub pose: [f64; 7],
}

/// The towers the match was judged on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Judged {
    /// Match time of the judgement (s).
    pub t: f64,
    /// Each team's tower.
    pub towers: Vec<TowerFrame>,
}

/// A team's tower in a frame ([`crate::sim::Tower`] in short).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TowerFrame {
    /// The team.
    pub team: Team,
    /// The competition's score (Value x Altitude in mm).
    pub score: f64,
    /// Height of its highest point above the platform (m).
    pub height: f64,
    /// Its blocks, by layer.
    pub blocks: Vec<TowerBlockFrame>,
}

/// A block of a tower in a frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TowerBlockFrame {
    /// The block.
    pub id: usize,
    /// 1 on the platform, 2 on such a block, and so on.
    pub layer: usize,
    /// Whether a face points up.
    pub upright: bool,
    /// Height of its centre above the platform (mm).
    pub altitude_mm: f64,
}

/// What a robot's strategy logged since the frame before (by match time), in log order.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FrameLog {
    /// Phases begun.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phases: Vec<PhaseRecord>,
    /// Motions begun, with their planning queries.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub moves: Vec<MoveRecord>,
    /// Camera frames read.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub camera: Vec<DetectionFrame>,
    /// Turntable fits.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub fits: Vec<FitRecord>,
    /// Grasps closed (with what came of them).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub grasps: Vec<GraspRecord>,
    /// Events noted.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<(f64, String)>,
}

impl FrameLog {
    /// Whether it holds nothing.
    pub fn is_empty(&self) -> bool {
        self.phases.is_empty()
            && self.moves.is_empty()
            && self.camera.is_empty()
            && self.fits.is_empty()
            && self.grasps.is_empty()
            && self.events.is_empty()
    }
}

/// One robot in a frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    pub links: Vec<(Cow<'static, str>, [f64; 7])>,
    /// What its strategy logged since the frame before.
    #[serde(default, skip_serializing_if = "FrameLog::is_empty")]
    pub log: FrameLog,
}

impl RobotFrame {
    /// The pose of the named link, if recorded.
    pub fn link(&self, name: &str) -> Option<[f64; 7]> {
        self.links.iter().find(|(n, _)| n == name).map(|(_, p)| *p)
    }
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

/// `frames` with each robot's phase filled in from its team's log, and the log itself
/// shared out over the frames ([`RobotFrame::log`]).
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
    for (team, log) in logs {
        share_out(&mut frames, team, log);
    }
    if let Some(last) = frames.last_mut() {
        last.judged = Some(Judged {
            t: round(first.summary.sim_time_s),
            towers: std::iter::once(first)
                .chain(second)
                .map(|r| tower_record(&r.tower))
                .collect(),
        });
    }
    frames
}

/// Puts each of `log`'s entries into the robot `team`'s entry of the first frame at or after
/// its time (the last frame for later ones), never into an earlier frame than the entry
/// before it, so reading the frames in order gives back the log in order.
fn share_out(frames: &mut [Frame], team: Team, log: &TaskLog) {
    let Some(robot) = frames
        .first()
        .and_then(|f| f.robots.iter().position(|r| r.team == team))
    else {
        return;
    };
    let times: Vec<f64> = frames.iter().map(|f| f.t).collect();
    let last = times.len() - 1;
    let slot = |floor: &mut usize, t: f64| {
        *floor = (*floor).max(times.partition_point(|x| *x < t - 1e-9).min(last));
        *floor
    };
    macro_rules! share {
        ($items:expr, $field:ident, $time:expr) => {{
            let mut floor = 0;
            for item in $items.iter() {
                let i = slot(&mut floor, $time(item));
                if let Some(r) = frames[i].robots.get_mut(robot) {
                    r.log.$field.push(item.clone());
                }
            }
        }};
    }
    share!(log.phases, phases, |p: &PhaseRecord| p.start);
    share!(log.moves, moves, |m: &MoveRecord| m.start_time);
    share!(log.frames, camera, |f: &DetectionFrame| f.time);
    share!(log.fits, fits, |f: &FitRecord| f.time);
    share!(log.grasps, grasps, |g: &GraspRecord| g.time);
    share!(log.events, events, |e: &(f64, String)| e.0);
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
            kind: Cow::Borrowed(match b.kind {
                BlockKind::Static(Team::Blue) => "static_blue",
                BlockKind::Static(Team::Red) => "static_red",
                BlockKind::Dynamic => "dynamic",
            }),
            pose: pose7(&b.pose),
        })
        .collect();
    let robots = world
        .teams()
        .into_iter()
        .filter_map(|team| robot_frame(world, team))
        .collect();
    let towers = world
        .teams()
        .into_iter()
        .map(|team| tower_record(&world.tower(team)))
        .collect();
    Frame {
        t: round(world.time()),
        turntable_angle: round(world.turntable_angle()),
        blocks,
        towers,
        judged: None,
        robots,
    }
}

fn tower_record(tower: &crate::sim::Tower) -> TowerFrame {
    TowerFrame {
        team: tower.team,
        score: round(tower.score),
        height: round(tower.height),
        blocks: tower
            .blocks
            .iter()
            .map(|b| TowerBlockFrame {
                id: b.id,
                layer: b.layer,
                upright: b.upright,
                altitude_mm: round(b.altitude_mm),
            })
            .collect(),
    }
}

fn robot_frame(world: &World, team: Team) -> Option<RobotFrame> {
    let state = world.robot_state(team).ok()?;
    let mut links: Vec<(Cow<'static, str>, [f64; 7])> = LINKS
        .iter()
        .filter_map(|&name| Some((name.into(), pose7(&world.link_pose(team, name)?))))
        .collect();
    if let Some([left, right]) = world.finger_poses(team) {
        links.push(("panda_leftfinger".into(), pose7(&left)));
        links.push(("panda_rightfinger".into(), pose7(&right)));
    }
    Some(RobotFrame {
        team,
        phase: None,
        block: None,
        joints: state.joints.position.map(round),
        fingers: state.gripper.finger_positions.map(round),
        gripper_width: round(state.gripper.width()),
        links,
        log: FrameLog::default(),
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
