//! One robot's strategy state and the steps every task shares: timed, logged motions and
//! the journey of a held block onto the tower.

use crate::hardware::{
    ARM_DOF, Arm, BlockDetector, Clock, Detection, Gripper, GripperState, Robot,
};
use crate::strategy::log::{
    DetectionFrame, DetectionRecord, GraspOutcome, Phase, PhaseRecord, TaskLog, pose_array,
};
use crate::strategy::motion::{BlockObstacle, LineSpeed, Motion, MotionOptions, above};
use crate::strategy::perception::{face_yaw, top_down, wrap_angle};
use crate::strategy::sequencing::sequencing_cost;
use crate::strategy::vision::{FrameMerge, Sighting, Vision};
use crate::strategy::{DynamicOptions, Layout, TaskError, device};
use crate::trajectory::JointTrajectory;
use nalgebra::{Isometry3, Vector2, Vector3};
use reach_planning::SmoothTrajectory;
use std::f64::consts::FRAC_PI_2;
use std::time::Instant;

/// The heights, widths, forces and speeds of the tasks. Heights are of the tool point.
#[derive(Clone, Debug, PartialEq)]
pub struct PlayerOptions {
    /// Height of the camera above the static blocks' centres at the search pose (m).
    pub search_height: f64,
    /// Camera frames merged at the first detection (later ones take one unless a block
    /// seen before is missing).
    pub first_frames: usize,
    /// Most camera frames merged in one detection.
    pub max_frames: usize,
    /// Frames are added to a detection until every block's position is known to this
    /// standard error (m, from the scatter of its detections), up to the most.
    pub detect_precision: f64,
    /// Time between two camera frames (s).
    pub frame_interval: f64,
    /// Height of the pre-grasp pose above the grasp (m).
    pub approach_height: f64,
    /// Height of the grasp above the block's centre (m): keeps the fingertips off the
    /// platform.
    pub grasp_offset: f64,
    /// Opening of the fingers around a block (m).
    pub open_width: f64,
    /// Squeeze of a grasp (N).
    pub grasp_force: f64,
    /// Widths that mean a block is held square in the fingers (m; the seed's 0.038 to
    /// 0.051).
    pub held_width: [f64; 2],
    /// Widths above the square band up to this (m) mean a block held a degree or two off
    /// its faces (a cube pinched at an angle reads wider: 0.0508 (cos a + sin a)); such a
    /// grasp counts once the lift shows the fingers still hold it.
    pub off_square_width: f64,
    /// Most camera frames taken of the tower before a place.
    pub tower_frames: usize,
    /// Height above the place where the descent slows down (m).
    pub guard_height: f64,
    /// The slowed last stretch of a place.
    pub guard_line: LineSpeed,
    /// Opening of the fingers at a release (m): wide enough to let go, narrow enough not
    /// to sweep the block (they open fully on the next move).
    pub release_width: f64,
    /// Grasps tried on one block before it is given up.
    pub max_attempts: usize,
    /// How high the block is lifted straight up before the transfer (m).
    pub lift_height: f64,
    /// Height of the pre-place pose above the place (m).
    pub preplace_height: f64,
    /// Gap left under a block when it is released (m).
    pub place_gap: f64,
    /// How far the hand goes straight up after a release (m).
    pub retreat_height: f64,
    /// How much of the held block's bottom the collision model leaves out on the vertical
    /// lift and place lines (m): more than the model's padding and sphere overshoot, so the
    /// block may leave and meet its surfaces.
    pub vertical_trim: f64,
    /// Straight lines with the hand empty or around a block.
    pub line: LineSpeed,
    /// Straight lines carrying a block down onto the tower.
    pub place_line: LineSpeed,
    /// The motion toolbox.
    pub motion: MotionOptions,
    /// The dynamic task.
    pub dynamic: DynamicOptions,
}

impl Default for PlayerOptions {
    fn default() -> Self {
        PlayerOptions {
            search_height: 0.30,
            first_frames: 6,
            max_frames: 12,
            detect_precision: 0.002,
            frame_interval: 0.03,
            approach_height: 0.07,
            grasp_offset: 0.003,
            open_width: 0.08,
            grasp_force: 40.0,
            held_width: [0.038, 0.051],
            off_square_width: 0.058,
            tower_frames: 5,
            guard_height: 0.012,
            guard_line: LineSpeed {
                speed: 0.05,
                acceleration: 1.0,
            },
            release_width: 0.066,
            max_attempts: 3,
            lift_height: 0.08,
            preplace_height: 0.05,
            place_gap: 0.001,
            retreat_height: 0.06,
            vertical_trim: 0.02,
            line: LineSpeed {
                speed: 0.5,
                acceleration: 5.0,
            },
            place_line: LineSpeed {
                speed: 0.3,
                acceleration: 3.0,
            },
            motion: MotionOptions::default(),
            dynamic: DynamicOptions::default(),
        }
    }
}

/// A block in the hand: which, where it sits in the tool frame, and the yaw of its side
/// faces relative to the tool's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Held {
    pub(crate) block: usize,
    pub(crate) tool_from_block: Isometry3<f64>,
    /// The block's face yaw minus the tool's yaw, in (-pi/4, pi/4].
    pub(crate) face_offset: f64,
}

impl Held {
    /// What is held when the tool at `world_from_tool` closed on a block believed at
    /// `world_from_block`.
    pub(crate) fn new(
        block: usize,
        world_from_tool: &Isometry3<f64>,
        world_from_block: &Isometry3<f64>,
    ) -> Held {
        let tool_yaw = crate::strategy::perception::tool_yaw(world_from_tool);
        Held {
            block,
            tool_from_block: world_from_tool.inverse() * world_from_block,
            face_offset: quarter_offset(face_yaw(&world_from_block.rotation) - tool_yaw),
        }
    }
}

impl Held {
    /// The block's offset across the jaws (the tool's y) as the fingers measure it: each
    /// finger stops where it meets a side of the block, so the block's centre is half the
    /// difference of the two finger positions off the hand's centre line. The camera's
    /// estimate (with the viewpoint bias of wherever it was seen from) then sets only the
    /// offset along the jaws' pads, which the closing does not touch.
    pub(crate) fn centred_by_fingers(mut self, fingers: &GripperState) -> Held {
        let [left, right] = fingers.finger_positions;
        self.tool_from_block.translation.vector.y = 0.5 * (left - right);
        self
    }

    /// The log's note of a grasp that holds: where the block sits in the tool, and where
    /// the camera's estimate (`seen`, before the fingers' correction) had it.
    pub(crate) fn note(&self, seen: &Held) -> String {
        let (o, c) = (
            1e3 * self.tool_from_block.translation.vector,
            1e3 * seen.tool_from_block.translation.vector,
        );
        format!(
            "block {} held at ({:.1}, {:.1}) mm in the tool (camera: {:.1} mm across the jaws)",
            self.block, o.x, o.y, c.y
        )
    }

    /// The held block as a box in the tool frame, its sides turned with the block's, its
    /// bottom `trim` higher than the block's (the tool points down, so up is -z): on a
    /// straight vertical line the trimmed box stays clear of the surface the block leaves
    /// or is set on, while its full width still meets anything beside the block.
    pub(crate) fn tool_from_box(&self, size: f64, trim: f64) -> (Isometry3<f64>, [f64; 3]) {
        let half = 0.5 * size;
        let centre = self.tool_from_block.translation.vector - Vector3::z() * (0.5 * trim);
        // A yaw in the world is the opposite turn about the downward tool's z.
        let turn = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -self.face_offset);
        let pose = Isometry3::from_parts(centre.into(), turn);
        (pose, [half, half, half - 0.5 * trim])
    }
}

/// `angle` modulo a quarter turn, in (-pi/4, pi/4].
fn quarter_offset(angle: f64) -> f64 {
    let a = angle.rem_euclid(FRAC_PI_2);
    if a > 0.5 * FRAC_PI_2 {
        a - FRAC_PI_2
    } else {
        a
    }
}

/// One robot's strategy: the layout it plays in, its motion toolbox, the tower it built and
/// its log.
#[derive(Debug)]
pub struct Player {
    pub(crate) layout: Layout,
    pub(crate) options: PlayerOptions,
    pub(crate) motion: Motion,
    /// The tower as placed (and verified), bottom first.
    pub(crate) tower: Vec<BlockObstacle>,
    /// Which block each layer of `tower` is.
    pub(crate) tower_ids: Vec<usize>,
    /// The camera, with the z error learnt so far.
    pub(crate) vision: Vision,
    /// Whether the turntable's blocks are being played (for the counters).
    pub(crate) dynamic: bool,
    /// Obstacles left out of the check for the next lift only (the neighbours beside a
    /// block taken from between them: a straight vertical lift cannot meet them, while the
    /// held block's padded box may overlap their margins).
    pub(crate) lift_ignores: Vec<String>,
    pub(crate) log: TaskLog,
}

/// Sightings of the tower's top block (and of a block just set on it) that a check of the
/// place takes: more frames average the camera's noise.
pub(crate) const TOP_SIGHTINGS: usize = 3;

/// How far off the block below a block just placed may be (m) before it is picked up
/// again and set down over it.
const RECENTRE_BEYOND: f64 = 0.005;

/// Heights of the look pose over the tower tried, as fractions of the pre-place height.
pub(crate) const LOOK_HEIGHTS: [f64; 3] = [1.0, 0.7, 0.5];
/// Heights of the retreat after a release tried, as fractions of the retreat height: the
/// last still lifts the open fingers clear of the block.
pub(crate) const RETREAT_HEIGHTS: [f64; 3] = [1.0, 0.75, 0.6];

/// A planned transfer: the motion to the look pose over the tower, that pose, and where
/// the tool and the block's centre go at the place.
#[derive(Debug)]
pub(crate) struct Transfer {
    trajectory: SmoothTrajectory,
    look: Isometry3<f64>,
    place: Isometry3<f64>,
    centre: Vector3<f64>,
}

/// What became of a held block on its way to the tower.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Outcome {
    /// Released on the tower.
    Placed,
    /// Not in the fingers after the lift: the grasp did not hold.
    NotHeld,
    /// Lost between the lift and the tower.
    Lost,
}

/// When a phase began, in match time and wall time, and how long the strategy computed in
/// it so far.
#[derive(Debug)]
pub(crate) struct PhaseClock {
    start: f64,
    compute: f64,
}

impl Player {
    /// A player in `layout` whose camera sits at `ee_from_camera` (the detector's
    /// calibration).
    ///
    /// # Errors
    /// [`TaskError`] if the motion toolbox cannot be built.
    pub fn new(
        layout: Layout,
        ee_from_camera: &Isometry3<f64>,
        options: PlayerOptions,
    ) -> Result<Player, TaskError> {
        let motion = Motion::new(
            &layout.world_from_base,
            layout.obstacles.clone(),
            ee_from_camera,
            layout.block_size,
            options.motion.clone(),
        )?;
        let vision = Vision::new(ee_from_camera, layout.camera);
        Ok(Player {
            layout,
            options,
            motion,
            tower: Vec::new(),
            tower_ids: Vec::new(),
            vision,
            dynamic: false,
            lift_ignores: Vec::new(),
            log: TaskLog::default(),
        })
    }

    /// What the player did so far.
    pub fn log(&self) -> &TaskLog {
        &self.log
    }

    /// The log, taking the player apart.
    pub fn into_log(self) -> TaskLog {
        self.log
    }

    /// Layers the player believes its tower has.
    pub fn tower_layers(&self) -> usize {
        self.tower.len()
    }

    pub(crate) fn begin<C: Clock>(&self, clock: &C) -> PhaseClock {
        PhaseClock {
            start: clock.now(),
            compute: 0.0,
        }
    }

    /// Runs `f` and adds its wall time to the phase's computing time.
    pub(crate) fn compute<T>(phase: &mut PhaseClock, f: impl FnOnce() -> T) -> T {
        let t = Instant::now();
        let out = f();
        phase.compute += t.elapsed().as_secs_f64();
        out
    }

    pub(crate) fn end<C: Clock>(
        &mut self,
        clock: &C,
        phase: PhaseClock,
        kind: Phase,
        block: Option<usize>,
        note: String,
    ) {
        self.log.phases.push(PhaseRecord {
            phase: kind,
            block,
            start: phase.start,
            end: clock.now(),
            plan_ms: 1e3 * phase.compute,
            note,
        });
    }

    /// The arm's measured joints.
    pub(crate) fn joints<A: Arm>(arm: &mut A) -> Result<[f64; ARM_DOF], TaskError> {
        Ok(arm.state().map_err(device("arm"))?.position)
    }

    /// Frame `frame` of a look: after the first, waits the camera's frame interval, then
    /// reads the detector.
    pub(crate) fn frame_detections<A, G, D: BlockDetector, C: Clock>(
        &self,
        robot: &mut Robot<A, G, D, C>,
        frame: usize,
    ) -> Result<Vec<Detection>, TaskError> {
        if frame > 0 {
            robot
                .clock
                .wait(self.options.frame_interval)
                .map_err(device("clock"))?;
        }
        robot.detector.detections().map_err(device("detector"))
    }

    /// Runs `trajectory` to its end; with `open`, opens the fingers to that width while the
    /// arm moves.
    pub(crate) fn run_motion<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        robot: &mut Robot<A, G, D, C>,
        trajectory: Box<dyn JointTrajectory>,
        open: Option<f64>,
    ) -> Result<(), TaskError> {
        let Some(width) = open else {
            return robot.arm.execute(trajectory).map_err(device("arm"));
        };
        let end = robot.clock.now() + trajectory.duration();
        robot.arm.start(trajectory).map_err(device("arm"))?;
        robot.gripper.open(width).map_err(device("gripper"))?;
        let left = end - robot.clock.now();
        if left > 0.0 {
            robot.clock.wait(left).map_err(device("clock"))?;
        }
        // The arm stops on the step at or after the end; a fault comes back here.
        for _ in 0..100 {
            if !robot.arm.is_moving().map_err(device("arm"))? {
                return Ok(());
            }
            robot.clock.wait(0.002).map_err(device("clock"))?;
        }
        Err(TaskError::StillMoving)
    }

    /// A logged joint-space move to `goal` (planned from where the arm is).
    pub(crate) fn move_to<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        kind: Phase,
        block: Option<usize>,
        goal: &[f64; ARM_DOF],
        open: Option<f64>,
    ) -> Result<(), TaskError> {
        let mut phase = self.begin(&robot.clock);
        let from = Self::joints(&mut robot.arm)?;
        let trajectory = Self::compute(&mut phase, || self.motion.plan_joint(&from, goal))?;
        let note = format!("{:.2} s", trajectory.duration());
        self.log_move(&robot.clock, kind, block);
        Self::run_motion(robot, Box::new(trajectory), open)?;
        self.end(&robot.clock, phase, kind, block, note);
        Ok(())
    }

    /// A logged straight tool line from where the arm is to `target`.
    pub(crate) fn line_to<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        kind: Phase,
        block: Option<usize>,
        target: &Isometry3<f64>,
        speed: LineSpeed,
    ) -> Result<(), TaskError> {
        let mut phase = self.begin(&robot.clock);
        let from = Self::joints(&mut robot.arm)?;
        let trajectory = Self::compute(&mut phase, || {
            self.motion.plan_line(&from, target, speed, kind.name())
        })?;
        let note = format!("{:.2} s", trajectory.duration());
        self.log_move(&robot.clock, kind, block);
        Self::run_motion(robot, Box::new(trajectory), None)?;
        self.end(&robot.clock, phase, kind, block, note);
        Ok(())
    }

    /// Logs the motion just planned as run in `kind` from now.
    pub(crate) fn log_move<C: Clock>(&mut self, clock: &C, kind: Phase, block: Option<usize>) {
        if let Some(plan) = self.motion.take_plan() {
            self.log
                .moves
                .push(plan.into_record(kind, block, clock.now()));
        }
    }

    /// Logs a camera frame read at `time` in `phase`, the tool at `world_from_ee`: its
    /// sightings, and the blocks expected in view that it missed.
    pub(crate) fn log_frame(
        &mut self,
        time: f64,
        phase: Phase,
        world_from_ee: &Isometry3<f64>,
        seen: &[Sighting],
        missed: Vec<usize>,
    ) {
        let camera = world_from_ee * self.vision.ee_from_camera();
        let detections = seen
            .iter()
            .map(|s| DetectionRecord {
                id: s.id,
                pose: pose_array(&s.pose),
                corrected: self.vision.corrected(s).translation.vector.into(),
            })
            .collect();
        self.log.frames.push(DetectionFrame {
            time,
            phase,
            camera: pose_array(&camera),
            detections,
            missed,
        });
    }

    /// The held block's way onto the tower: straight up (the width then tells whether the
    /// grasp holds), the hybrid planner to above the tower's next layer (the block part of
    /// the collision model), the width again (a block may slip out on the way), a look at
    /// the tower (how many layers really stand), straight down with a slowed last stretch,
    /// release, straight up.
    pub(crate) fn place_held<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        held: &Held,
    ) -> Result<Outcome, TaskError> {
        let block = Some(held.block);
        let here = Self::joints(&mut robot.arm)?;
        let grasp = self.motion.tool_pose(&here)?;
        let lifted = Isometry3::from_parts(
            above(&grasp.translation.vector, self.options.lift_height).into(),
            grasp.rotation,
        );
        self.hold(held, self.options.vertical_trim)?;
        let ignored = std::mem::take(&mut self.lift_ignores);
        for name in &ignored {
            self.motion.set_enabled(name, false)?;
        }
        if let Err(e) = self.line_to(robot, Phase::Lift, block, &lifted, self.options.line) {
            if e.device_error().is_some() {
                return Err(e);
            }
            self.lift_fallback(robot, block, &here, &lifted, e)?;
        }
        for name in &ignored {
            self.motion.set_enabled(name, true)?;
        }
        // Clear of the neighbours: the fully open model again (the fingers closed on the
        // block are well inside it).
        self.motion.set_narrow_fingers(false);
        if !self.still_held(robot)? {
            self.motion.detach_block()?;
            self.log.grasp_outcome(held.block, GraspOutcome::NotHeld);
            self.event(
                &robot.clock,
                format!("block {} not held after the lift", held.block),
            );
            return Ok(Outcome::NotHeld);
        }
        self.log.grasp_successes += 1;
        if self.dynamic {
            self.log.dynamic_grasp_successes += 1;
        }
        let mut phase = self.begin(&robot.clock);
        let q_lift = Self::joints(&mut robot.arm)?;
        let plan = Self::compute(&mut phase, || self.plan_transfer(&q_lift, held))?;
        let Transfer {
            trajectory,
            look,
            place,
            centre,
        } = plan;
        let note = format!(
            "to layer {}, {:.2} s",
            self.tower.len() + 1,
            trajectory.duration()
        );
        self.log_move(&robot.clock, Phase::Transfer, block);
        Self::run_motion(robot, Box::new(trajectory), None)?;
        self.end(&robot.clock, phase, Phase::Transfer, block, note);
        if !self.still_held(robot)? {
            self.motion.detach_block()?;
            self.log.grasp_outcome(held.block, GraspOutcome::Lost);
            self.event(
                &robot.clock,
                format!("block {} lost on the way", held.block),
            );
            return Ok(Outcome::Lost);
        }
        let believed = self.tower.len();
        let top = self.verify_tower(robot, held.block)?;
        // A shorter (or taller) tower than believed: the same place, lower (or higher).
        let drop = self.layout.block_size * (believed as f64 - self.tower.len() as f64);
        let place = Isometry3::from_parts(
            above(&place.translation.vector, -drop).into(),
            place.rotation,
        );
        let centre = above(&centre, -drop);
        self.set_down(robot, held, &place, &centre)?;
        // Only on the dynamic task: the static blocks' offsets in the hand were seen from the
        // search pose, a few mm at most.
        if let Some(top) = top.filter(|_| self.dynamic && drop == 0.0) {
            self.recentre(robot, held, &place, &look, &top)?;
        }
        Ok(Outcome::Placed)
    }

    /// The lift when the straight line's IK gave up (near the edge of reach, after a grasp
    /// a little off where it was meant): as a checked joint move, and if straight up is
    /// out of reach (going up takes the wrist away from the shoulder out there), up and a
    /// little towards the base, as a line or a joint move. `error` if none can be made.
    fn lift_fallback<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        block: Option<usize>,
        here: &[f64; ARM_DOF],
        lifted: &Isometry3<f64>,
        error: TaskError,
    ) -> Result<(), TaskError> {
        let base = self.layout.world_from_base.translation.vector;
        let p = lifted.translation.vector;
        let inward = Vector3::new(base.x - p.x, base.y - p.y, 0.0)
            .try_normalize(1e-9)
            .unwrap_or_else(Vector3::zeros);
        for shift in [0.0, 0.02, 0.04] {
            let target = Isometry3::from_parts((p + inward * shift).into(), lifted.rotation);
            if shift > 0.0 {
                match self.line_to(robot, Phase::Lift, block, &target, self.options.line) {
                    Ok(()) => {
                        self.event(&robot.clock, format!("lift {:.0} mm inwards", 1e3 * shift));
                        return Ok(());
                    }
                    Err(e) if e.device_error().is_some() => return Err(e),
                    Err(_) => {}
                }
            }
            if let Some(q) = self.motion.solve_near(&target, here) {
                self.event(&robot.clock, "lift as a joint move".into());
                return self.move_to(robot, Phase::Lift, block, &q, None);
            }
        }
        Err(error)
    }

    /// A note of something the strategy noticed (a block lost, a shorter tower).
    pub(crate) fn event<C: Clock>(&mut self, clock: &C, what: String) {
        self.log.events.push((clock.now(), what));
    }

    /// Looks at the tower from above it (the held block `held` aside) and makes the
    /// tower the strategy believes in match what stands: the highest block seen over the
    /// tower's axis gives the number of layers. Frames are taken until the believed top
    /// block is seen at its height (on the dynamic task, in [`TOP_SIGHTINGS`] frames), at
    /// most the options' number. Returns where the top block is seen (x, y where the rays
    /// meet its layer's height, averaged) if the tower is as believed and the top was seen.
    fn verify_tower<A: Arm, G, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        held: usize,
    ) -> Result<Option<Vector2<f64>>, TaskError> {
        let top_id = self.tower_ids.last().copied();
        let top_z = self.layout.layer_z(self.tower.len().saturating_sub(1));
        let mut top_seen: Vec<Vector2<f64>> = Vec::new();
        let mut phase = self.begin(&robot.clock);
        let q = Self::joints(&mut robot.arm)?;
        let world_from_ee = self.motion.tool_pose(&q)?;
        let mut frames = FrameMerge::default();
        for frame in 0..self.options.tower_frames.max(1) {
            let detections = self.frame_detections(robot, frame)?;
            let seen = Self::compute(&mut phase, || {
                let seen = self.vision.sightings(&world_from_ee, &detections);
                frames.next_frame();
                for s in seen.iter().filter(|s| s.id != held) {
                    let pose = self.vision.corrected(s);
                    if self.on_tower_axis(&pose.translation.vector) {
                        frames.add(s.id, &pose);
                        if Some(s.id) == top_id {
                            let p = self.vision.on_plane(s, top_z).translation.vector;
                            top_seen.push(p.xy());
                        }
                    }
                }
                seen
            });
            let missed = self
                .tower_ids
                .last()
                .filter(|top| !seen.iter().any(|s| s.id == **top))
                .map_or_else(Vec::new, |top| vec![*top]);
            let now = robot.clock.now();
            self.log_frame(now, Phase::Verify, &world_from_ee, &seen, missed);
            let enough = !self.dynamic || top_seen.len() >= TOP_SIGHTINGS;
            if self.top_confirmed(&frames) && enough {
                break;
            }
        }
        let believed = self.tower.len();
        let seen = self.layers_seen(&frames);
        let note = format!(
            "{seen} layer{} seen in {} frame{} (believed {believed})",
            if seen == 1 { "" } else { "s" },
            frames.frames,
            if frames.frames == 1 { "" } else { "s" }
        );
        self.end(&robot.clock, phase, Phase::Verify, Some(held), note);
        if seen != believed {
            self.event(
                &robot.clock,
                format!("tower has {seen} layers, not {believed}"),
            );
            self.rebuild_tower(&frames, seen);
            return Ok(None);
        }
        Ok(mean_xy(&top_seen))
    }

    /// Whether a point is over the tower's axis (the goal platform's centre), within a
    /// block's width: a block knocked off the tower lies further out.
    fn on_tower_axis(&self, p: &Vector3<f64>) -> bool {
        (p.xy() - self.layout.goal_platform).norm() < 0.6 * self.layout.block_size
            && p.z > self.layout.platform_top
    }

    /// Whether the top block the strategy believes in is seen at its layer's height.
    fn top_confirmed(&self, frames: &FrameMerge) -> bool {
        let Some(&top) = self.tower_ids.last() else {
            return frames.frames > 0;
        };
        let layer = self.tower.len() - 1;
        frames.estimates().iter().any(|b| {
            b.id == top
                && (b.pose.translation.z - self.layout.layer_z(layer)).abs()
                    < 0.3 * self.layout.block_size
        })
    }

    /// The layers the highest block seen over the tower's axis stands for (0: none seen).
    fn layers_seen(&self, frames: &FrameMerge) -> usize {
        let top = frames
            .estimates()
            .iter()
            .map(|b| b.pose.translation.z)
            .fold(f64::NEG_INFINITY, f64::max);
        if !top.is_finite() {
            return 0;
        }
        let above = (top - self.layout.layer_z(0)) / self.layout.block_size;
        above.round().max(0.0) as usize + 1
    }

    /// The tower as `seen` layers: the believed layers up to that height, then what the
    /// frames saw for any layers above them.
    fn rebuild_tower(&mut self, frames: &FrameMerge, seen: usize) {
        self.tower.truncate(seen);
        self.tower_ids.truncate(seen);
        let mut extra: Vec<_> = frames
            .estimates()
            .into_iter()
            .filter(|b| !self.tower_ids.contains(&b.id))
            .collect();
        extra.sort_by(|a, b| a.pose.translation.z.total_cmp(&b.pose.translation.z));
        for b in extra {
            if self.tower.len() >= seen {
                break;
            }
            let layer = self.tower.len();
            let p = b.pose.translation.vector;
            self.tower.push(BlockObstacle {
                name: format!("tower_{layer}"),
                pose: Isometry3::translation(p.x, p.y, self.layout.layer_z(layer)),
            });
            self.tower_ids.push(b.id);
        }
    }

    /// After the release of `held` at `place`: back to the `look` pose the tower's top was
    /// seen from at `top` (x, y), and the block just placed seen from there too. The same
    /// pose gives both the same viewpoint bias, so the difference is how far the block
    /// truly sits off the one below (its offset along the jaws' pads in the hand, which
    /// neither the closing nor the camera's estimate at the grasp pinned down). Beyond
    /// [`RECENTRE_BEYOND`] the hand comes down around it again (its offset across the jaws
    /// is the fingers' reading, so they meet it as they let it go), closes, lifts it a
    /// little, moves it back by that difference and sets it down. Any step that cannot be
    /// made leaves the block where it is.
    fn recentre<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        held: &Held,
        place: &Isometry3<f64>,
        look: &Isometry3<f64>,
        top: &Vector2<f64>,
    ) -> Result<(), TaskError> {
        // The block just placed is in the tower's model now: out of it for these moves.
        let placed = self.tower.pop();
        let result = self.recentre_steps(robot, held, place, look, top);
        if let Some(b) = placed {
            self.tower.push(b);
        }
        self.set_obstacles(&[])?;
        match result {
            Err(e) if e.device_error().is_some() => Err(e),
            Err(e) => {
                self.motion.detach_block()?;
                self.event(&robot.clock, format!("no recentring: {e}"));
                Ok(())
            }
            Ok(()) => Ok(()),
        }
    }

    /// The moves of [`Player::recentre`].
    fn recentre_steps<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        held: &Held,
        place: &Isometry3<f64>,
        look: &Isometry3<f64>,
        top: &Vector2<f64>,
    ) -> Result<(), TaskError> {
        let block = Some(held.block);
        self.set_obstacles(&[])?;
        self.line_to(robot, Phase::Verify, block, look, self.options.line)?;
        let z = self.layout.layer_z(self.tower.len());
        let Some(seen) = self.sight_block(robot, held.block, z)? else {
            return Ok(());
        };
        let off = seen - top;
        self.event(
            &robot.clock,
            format!(
                "block {} {:.1} mm off the one below",
                held.block,
                1e3 * off.norm()
            ),
        );
        if off.norm() < RECENTRE_BEYOND || off.norm() > 0.5 * self.layout.block_size {
            return Ok(());
        }
        let up = Isometry3::from_parts(
            above(&place.translation.vector, self.options.retreat_height).into(),
            place.rotation,
        );
        self.line_to(robot, Phase::Retreat, block, &up, self.options.line)?;
        self.line_to(robot, Phase::Guard, block, place, self.options.line)?;
        let width = robot
            .gripper
            .grasp(self.layout.block_size, self.options.grasp_force)
            .map_err(device("gripper"))?
            .width();
        if !self.grasp_holds(width) {
            self.release(robot, block)?;
            return self.line_to(robot, Phase::Retreat, block, &up, self.options.line);
        }
        let shift = Vector3::new(-off.x, -off.y, 0.0);
        let carried = self.carry_by(robot, held, place, &shift);
        self.motion.detach_block()?;
        self.release(robot, block)?;
        if carried.is_ok() {
            self.event(
                &robot.clock,
                format!(
                    "block {} moved {:.1} mm over the one below",
                    held.block,
                    1e3 * off.norm()
                ),
            );
        }
        // Straight up from wherever the hand let go.
        let here = Self::joints(&mut robot.arm)?;
        let tool = self.motion.tool_pose(&here)?;
        let up = Isometry3::from_parts(
            above(&tool.translation.vector, self.options.retreat_height).into(),
            place.rotation,
        );
        self.line_to(robot, Phase::Retreat, block, &up, self.options.line)?;
        carried
    }

    /// With `held` grasped again at `place`: up by the guard height, across by `shift`, and
    /// down again (slowly, the block in the collision model).
    fn carry_by<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        held: &Held,
        place: &Isometry3<f64>,
        shift: &Vector3<f64>,
    ) -> Result<(), TaskError> {
        let block = Some(held.block);
        let at = |p: Vector3<f64>| Isometry3::from_parts(p.into(), place.rotation);
        let lifted = above(&place.translation.vector, self.options.guard_height);
        self.hold(held, self.options.vertical_trim)?;
        let speed = self.options.guard_line;
        self.line_to(robot, Phase::Lift, block, &at(lifted), speed)?;
        self.line_to(robot, Phase::Place, block, &at(lifted + shift), speed)?;
        self.line_to(
            robot,
            Phase::Guard,
            block,
            &at(place.translation.vector + shift),
            speed,
        )
    }

    /// Frames from where the arm is until block `id` is seen [`TOP_SIGHTINGS`] times (at
    /// most the options' tower frames): where it is seen, x and y where the rays meet the
    /// height `z`, averaged; `None` if it was not seen.
    fn sight_block<A: Arm, G, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        id: usize,
        z: f64,
    ) -> Result<Option<Vector2<f64>>, TaskError> {
        let q = Self::joints(&mut robot.arm)?;
        let world_from_ee = self.motion.tool_pose(&q)?;
        let mut seen_at = Vec::new();
        for frame in 0..self.options.tower_frames.max(1) {
            let detections = self.frame_detections(robot, frame)?;
            let seen = self.vision.sightings(&world_from_ee, &detections);
            for s in seen.iter().filter(|s| s.id == id) {
                seen_at.push(self.vision.on_plane(s, z).translation.vector.xy());
            }
            let now = robot.clock.now();
            self.log_frame(now, Phase::Verify, &world_from_ee, &seen, Vec::new());
            if seen_at.len() >= TOP_SIGHTINGS {
                break;
            }
        }
        Ok(mean_xy(&seen_at))
    }

    /// From above the tower: straight down to `place` (the block's centre at `centre`), the
    /// last stretch slowed, release, straight up; the block joins the tower the strategy
    /// believes in.
    fn set_down<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        held: &Held,
        place: &Isometry3<f64>,
        centre: &Vector3<f64>,
    ) -> Result<(), TaskError> {
        let block = Some(held.block);
        let guard = Isometry3::from_parts(
            above(&place.translation.vector, self.options.guard_height).into(),
            place.rotation,
        );
        // From the look pose the block comes down at a slant to the guard height above the
        // tower (its bottom trimmed by that height in the model, so the model's box stops
        // as far above the tower as the box of a vertical line does), then straight down
        // (trimmed more, to meet the tower).
        self.hold(held, self.options.guard_height)?;
        self.line_to(robot, Phase::Place, block, &guard, self.options.place_line)?;
        self.hold(held, self.options.vertical_trim)?;
        self.line_to(robot, Phase::Guard, block, place, self.options.guard_line)?;
        self.motion.detach_block()?;
        self.release(robot, Some(held.block))?;
        // The released block is not an obstacle yet: the open fingers still stand around
        // it. High on the tower the arm nears the end of its reach: a shorter retreat
        // still clears the block.
        let mut result = Ok(());
        for rise in RETREAT_HEIGHTS.map(|f| f * self.options.retreat_height) {
            let up = Isometry3::from_parts(
                above(&place.translation.vector, rise).into(),
                place.rotation,
            );
            result = self.line_to(robot, Phase::Retreat, block, &up, self.options.line);
            if result.is_ok() {
                break;
            }
        }
        result?;
        self.tower.push(BlockObstacle {
            name: format!("tower_{}", self.tower.len()),
            pose: Isometry3::translation(centre.x, centre.y, centre.z - self.options.place_gap),
        });
        self.tower_ids.push(held.block);
        self.log.placed.push(held.block);
        self.log.grasp_outcome(held.block, GraspOutcome::Placed);
        self.log.place_targets.push((held.block, (*centre).into()));
        Ok(())
    }

    /// Puts `held` in the collision model, its bottom trimmed by `trim`.
    fn hold(&mut self, held: &Held, trim: f64) -> Result<(), TaskError> {
        let (pose, half) = held.tool_from_box(self.layout.block_size, trim);
        self.motion.attach_block(&pose, half)
    }

    /// Whether the fingers still hold something, by their width.
    pub(crate) fn still_held<A, G: Gripper, D, C>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
    ) -> Result<bool, TaskError> {
        let width = robot.gripper.state().map_err(device("gripper"))?.width();
        Ok(self.grasp_holds(width))
    }

    /// Whether a width after closing can be a block in the fingers: the square band, or
    /// a little above it (a block a degree or two off its faces).
    pub(crate) fn grasp_holds(&self, width: f64) -> bool {
        let [lo, _] = self.options.held_width;
        (lo..=self.options.off_square_width).contains(&width)
    }

    /// Opens the fingers to the release width (a logged phase about `block`).
    pub(crate) fn release<A, G: Gripper, D, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        block: Option<usize>,
    ) -> Result<(), TaskError> {
        let phase = self.begin(&robot.clock);
        let state = robot
            .gripper
            .open(self.options.release_width)
            .map_err(device("gripper"))?;
        let note = format!("width {:.1} mm", 1e3 * state.width());
        self.end(&robot.clock, phase, Phase::Release, block, note);
        Ok(())
    }

    /// The transfer from `q_lift` to the look pose over the tower's next layer with the
    /// block attached to the collision model: of the four place poses whose block faces line
    /// up with the platform's sides, the one the seed's cost says is cheapest from `q_lift`
    /// among the reachable, collision-free ones. The look pose is `preplace_height` above
    /// the place, shifted so the camera is right over the tower. Returns the plan.
    fn plan_transfer(
        &mut self,
        q_lift: &[f64; ARM_DOF],
        held: &Held,
    ) -> Result<Transfer, TaskError> {
        let g = self.layout.goal_platform;
        let layer = self.tower.len();
        let centre = Vector3::new(
            g.x,
            g.y,
            self.layout.layer_z(layer) + self.options.place_gap,
        );
        self.hold(held, 0.0)?;
        // (cost, joints at the look pose, the look pose, the place pose)
        type Best = (f64, [f64; ARM_DOF], Isometry3<f64>, Isometry3<f64>);
        let mut best: Option<Best> = None;
        for k in 0..4 {
            let yaw = wrap_angle(k as f64 * FRAC_PI_2 - held.face_offset);
            let turn = top_down(&Vector3::zeros(), yaw).rotation;
            let place = top_down(
                &(centre - turn * held.tool_from_block.translation.vector),
                yaw,
            );
            if self.motion.solve_top_down(&place).is_none() {
                continue;
            }
            // Lower look poses for the top layers, where the arm nears the end of its reach.
            for fraction in LOOK_HEIGHTS {
                let look = self.look_pose(&place, fraction * self.options.preplace_height);
                let Some(q_look) = self.motion.solve_top_down(&look) else {
                    continue;
                };
                if !self.motion.is_free(&q_look) {
                    continue;
                }
                let cost = sequencing_cost(q_lift, &q_look, true);
                if best.as_ref().is_none_or(|(c, ..)| cost < *c) {
                    best = Some((cost, q_look, look, place));
                }
                break;
            }
        }
        let (_, q_look, look, place) = best.ok_or(TaskError::Unreachable {
            what: "pre-place pose",
        })?;
        let trajectory = self.motion.plan_joint(q_lift, &q_look)?;
        Ok(Transfer {
            trajectory,
            look,
            place,
            centre,
        })
    }

    /// The pose `height` above the tool's `place` pose with the camera right over the place.
    pub(crate) fn look_pose(&self, place: &Isometry3<f64>, height: f64) -> Isometry3<f64> {
        let offset = place.rotation * self.vision.ee_from_camera().translation.vector;
        Isometry3::from_parts(
            (above(&place.translation.vector, height) - Vector3::new(offset.x, offset.y, 0.0))
                .into(),
            place.rotation,
        )
    }

    /// Replaces the block obstacles with `blocks` and the tower.
    pub(crate) fn set_obstacles(&mut self, blocks: &[BlockObstacle]) -> Result<(), TaskError> {
        let mut all = blocks.to_vec();
        all.extend(self.tower.iter().cloned());
        self.motion.set_blocks(&all)
    }
}

/// A block's pose as an obstacle named after its tag.
pub(crate) fn block_obstacle(id: usize, pose: &Isometry3<f64>) -> BlockObstacle {
    BlockObstacle {
        name: block_name(id),
        pose: *pose,
    }
}

/// The collision-model name of block `id`.
pub(crate) fn block_name(id: usize) -> String {
    format!("block_{id}")
}

/// The mean of `points`, `None` for none.
fn mean_xy(points: &[Vector2<f64>]) -> Option<Vector2<f64>> {
    (!points.is_empty()).then(|| points.iter().sum::<Vector2<f64>>() / points.len() as f64)
}
