//! One robot's strategy state and the steps every task shares: timed, logged motions and
//! the journey of a held block onto the tower.

use crate::hardware::{ARM_DOF, Arm, BlockDetector, Clock, Gripper, Robot};
use crate::strategy::log::{Phase, PhaseRecord, TaskLog};
use crate::strategy::motion::{BlockObstacle, LineSpeed, Motion, MotionOptions, above};
use crate::strategy::perception::{face_yaw, top_down, wrap_angle};
use crate::strategy::sequencing::sequencing_cost;
use crate::strategy::{Layout, TaskError, device};
use crate::trajectory::JointTrajectory;
use nalgebra::{Isometry3, Vector3};
use reach_planning::Trajectory;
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
    /// Widths that mean a block is held (m; the seed's 0.038 to 0.051).
    pub held_width: [f64; 2],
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
}

impl Default for PlayerOptions {
    fn default() -> Self {
        PlayerOptions {
            search_height: 0.30,
            first_frames: 3,
            max_frames: 5,
            frame_interval: 0.03,
            approach_height: 0.07,
            grasp_offset: 0.003,
            open_width: 0.08,
            grasp_force: 40.0,
            held_width: [0.038, 0.051],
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
    /// The tower as placed, bottom first.
    pub(crate) tower: Vec<BlockObstacle>,
    pub(crate) log: TaskLog,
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
        Ok(Player {
            layout,
            options,
            motion,
            tower: Vec::new(),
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
        Self::run_motion(robot, Box::new(trajectory), None)?;
        self.end(&robot.clock, phase, kind, block, note);
        Ok(())
    }

    /// The held block's way onto the tower: straight up, the hybrid planner to above the
    /// tower's next layer (the block part of the collision model), straight down, release,
    /// straight up. Returns whether it was released on the tower (false: the width said the
    /// block slipped out on the way).
    pub(crate) fn place_held<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        held: &Held,
    ) -> Result<bool, TaskError> {
        let block = Some(held.block);
        let here = Self::joints(&mut robot.arm)?;
        let grasp = self.motion.tool_pose(&here)?;
        let lifted = Isometry3::from_parts(
            above(&grasp.translation.vector, self.options.lift_height).into(),
            grasp.rotation,
        );
        self.hold(held, self.options.vertical_trim)?;
        self.line_to(robot, Phase::Lift, block, &lifted, self.options.line)?;
        if !self.still_held(robot)? {
            self.motion.detach_block()?;
            return Ok(false);
        }
        let mut phase = self.begin(&robot.clock);
        let q_lift = Self::joints(&mut robot.arm)?;
        let plan = Self::compute(&mut phase, || self.plan_transfer(&q_lift, held))?;
        let (trajectory, place, centre) = plan;
        let note = format!(
            "to layer {}, {:.2} s",
            self.tower.len() + 1,
            trajectory.duration()
        );
        Self::run_motion(robot, Box::new(trajectory), None)?;
        self.end(&robot.clock, phase, Phase::Transfer, block, note);
        self.set_down(robot, held, &place, &centre)?;
        Ok(true)
    }

    /// From above the tower: straight down to `place` (the block's centre at `centre`),
    /// release, straight up; the block joins the tower the strategy believes in.
    fn set_down<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        held: &Held,
        place: &Isometry3<f64>,
        centre: &Vector3<f64>,
    ) -> Result<(), TaskError> {
        let block = Some(held.block);
        self.hold(held, self.options.vertical_trim)?;
        self.line_to(robot, Phase::Place, block, place, self.options.place_line)?;
        self.motion.detach_block()?;
        self.release(robot, held.block)?;
        let up = Isometry3::from_parts(
            above(&place.translation.vector, self.options.retreat_height).into(),
            place.rotation,
        );
        // The released block is not an obstacle yet: the open fingers still stand around it.
        self.line_to(robot, Phase::Retreat, block, &up, self.options.line)?;
        self.tower.push(BlockObstacle {
            name: format!("tower_{}", self.tower.len()),
            pose: Isometry3::translation(centre.x, centre.y, centre.z - self.options.place_gap),
        });
        self.log.placed.push(held.block);
        self.log.place_targets.push((held.block, (*centre).into()));
        Ok(())
    }

    /// Puts `held` in the collision model, its bottom trimmed by `trim`.
    fn hold(&mut self, held: &Held, trim: f64) -> Result<(), TaskError> {
        let (pose, half) = held.tool_from_box(self.layout.block_size, trim);
        self.motion.attach_block(&pose, half)
    }

    /// Whether the fingers still hold something, by their width.
    fn still_held<A, G: Gripper, D, C>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
    ) -> Result<bool, TaskError> {
        let width = robot.gripper.state().map_err(device("gripper"))?.width();
        let [lo, hi] = self.options.held_width;
        Ok((lo..=hi).contains(&width))
    }

    fn release<A, G: Gripper, D, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        block: usize,
    ) -> Result<(), TaskError> {
        let phase = self.begin(&robot.clock);
        let state = robot
            .gripper
            .open(self.options.open_width)
            .map_err(device("gripper"))?;
        let note = format!("width {:.1} mm", 1e3 * state.width());
        self.end(&robot.clock, phase, Phase::Release, Some(block), note);
        Ok(())
    }

    /// The transfer from `q_lift` to above the tower's next layer with the block attached
    /// to the collision model: the place pose whose block faces line up with the platform's
    /// sides, of the four, that the seed's cost says is cheapest from `q_lift` among the
    /// collision-free ones. Returns the trajectory, the tool's place pose and the block
    /// centre's target.
    fn plan_transfer(
        &mut self,
        q_lift: &[f64; ARM_DOF],
        held: &Held,
    ) -> Result<(Trajectory, Isometry3<f64>, Vector3<f64>), TaskError> {
        let g = self.layout.goal_platform;
        let layer = self.tower.len();
        let centre = Vector3::new(
            g.x,
            g.y,
            self.layout.layer_z(layer) + self.options.place_gap,
        );
        self.hold(held, 0.0)?;
        let mut best: Option<(f64, [f64; ARM_DOF], Isometry3<f64>)> = None;
        for k in 0..4 {
            let yaw = wrap_angle(k as f64 * FRAC_PI_2 - held.face_offset);
            let turn = top_down(&Vector3::zeros(), yaw).rotation;
            let place = top_down(
                &(centre - turn * held.tool_from_block.translation.vector),
                yaw,
            );
            let pre = Isometry3::from_parts(
                above(&place.translation.vector, self.options.preplace_height).into(),
                place.rotation,
            );
            let (Some(q_pre), Some(_)) = (
                self.motion.solve_top_down(&pre),
                self.motion.solve_top_down(&place),
            ) else {
                continue;
            };
            if !self.motion.is_free(&q_pre) {
                continue;
            }
            let cost = sequencing_cost(q_lift, &q_pre, true);
            if best.as_ref().is_none_or(|(c, ..)| cost < *c) {
                best = Some((cost, q_pre, place));
            }
        }
        let (_, q_pre, place) = best.ok_or(TaskError::Unreachable {
            what: "pre-place pose",
        })?;
        let trajectory = self.motion.plan_joint(q_lift, &q_pre)?;
        Ok((trajectory, place, centre))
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
