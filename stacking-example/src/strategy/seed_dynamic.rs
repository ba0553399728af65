//! The seed's dynamic task (its Algorithm 4), kept as a strategy to measure beside ours
//! (`--dynamic-strategy seed`).
//!
//! The seed gave up on vision for the turntable: the hand waits at a fixed grab pose on
//! the blocks' ring, tilted 45 degrees about its own y axis (the fingers' closing axis) so
//! that the open jaws lean into the oncoming blocks, and closes; if the width does not say
//! "block" (0.038 to 0.051 m) it opens, sleeps 7 s and closes again, until a block rode
//! into the jaws. Then a fixed pre-place pose eight blocks above the goal platform, a
//! slowed descent onto the tower with the tilt kept (the block sits tilted in the hand),
//! release, and up. No tracking, no prediction, no check of the tower.
//!
//! What it does not know it does not pretend to: the block in the hand is not identified
//! (its phases carry no block id, and its cycles are logged under [`UNKNOWN_BLOCK`]).

use crate::hardware::{ARM_DOF, Arm, BlockDetector, Clock, Gripper, Robot};
use crate::strategy::log::Phase;
use crate::strategy::motion::{BlockObstacle, above};
use crate::strategy::perception::top_down;
use crate::strategy::{Player, TaskError, device};
use nalgebra::{Isometry3, UnitQuaternion, Vector2, Vector3};
use std::f64::consts::FRAC_PI_2;

/// The block id the seed's strategy logs its cycles under: it never looks, so it does not
/// know which block it holds.
pub const UNKNOWN_BLOCK: usize = usize::MAX;

/// The tilt of the tool about its y axis at the grab pose (rad): Algorithm 4's 45 degrees.
const TILT: f64 = -std::f64::consts::FRAC_PI_4;
/// The sleep between two closes on nothing (s): Algorithm 4's `rospy.sleep(7.0)`.
const RETRY_SLEEP: f64 = 7.0;
/// The pre-grab pose is this far above the grab pose (m).
const PREGRAB_HEIGHT: f64 = 0.10;
/// The pre-place pose: eight blocks above the goal platform (the seed's 0.40 m).
const PREPLACE_BLOCKS: f64 = 8.0;
/// Closes on one wait at the grab pose before the strategy gives up (a match without a
/// time limit must end).
const MAX_CLOSES: usize = 60;

impl Player {
    /// The seed's dynamic task (Algorithm 4): wait at the fixed, tilted grab pose over the
    /// turntable's ring, close until a block is in the jaws (open and sleep 7 s between
    /// tries), carry it to the fixed pre-place pose, set it on the tower slowly, leave;
    /// again until the tower's next layer is out of reach or time is up.
    ///
    /// # Errors
    /// [`TaskError`] when a device fails (the time limit among them) or a fixed pose is out
    /// of reach.
    pub fn run_dynamic_seed<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
    ) -> Result<(), TaskError> {
        self.dynamic = true;
        // The seed plans around nothing it has not placed itself.
        self.set_obstacles(&[])?;
        let (grab, q_pregrab) = self.seed_grab_poses()?;
        let open = Some(self.options.open_width);
        let mut cycle_start = robot.clock.now();
        let mut closes = 0;
        while self.next_layer_reachable() && closes < MAX_CLOSES {
            self.move_to(robot, Phase::Approach, None, &q_pregrab, open)?;
            self.line_to(robot, Phase::Descend, None, &grab, self.options.line)?;
            // Close until grabbed (Algorithm 4, lines 13 to 26).
            let held = loop {
                closes += 1;
                if self.seed_close(robot)? {
                    break true;
                }
                if closes >= MAX_CLOSES {
                    break false;
                }
                self.seed_open_and_sleep(robot)?;
            };
            if !held {
                break;
            }
            let here = Self::joints(&mut robot.arm)?;
            let world_from_tool = self.motion.tool_pose(&here)?;
            if self.seed_place(robot, &world_from_tool)? {
                let now = robot.clock.now();
                self.log
                    .dynamic_cycles
                    .push((UNKNOWN_BLOCK, cycle_start, now));
                cycle_start = now;
            }
        }
        Ok(())
    }

    /// The fixed grab pose (on the blocks' ring where it passes nearest the base, the
    /// jaws across the ring, the tool tilted into the oncoming blocks) and the joints at
    /// the pre-grab pose above it.
    fn seed_grab_poses(&mut self) -> Result<(Isometry3<f64>, [f64; ARM_DOF]), TaskError> {
        let tt = self.layout.turntable;
        let base = self.layout.world_from_base.translation.vector.xy();
        let toward = (base - tt.centre)
            .try_normalize(1e-9)
            .unwrap_or_else(Vector2::x);
        let ring = tt.centre + toward * (0.79 * tt.radius);
        // The blocks' direction of travel there; the tool's x along it, its y (the closing
        // axis) across the ring.
        let turn = if tt.rate >= 0.0 { 1.0 } else { -1.0 };
        let travel = Vector2::new(-toward.y, toward.x) * turn;
        let yaw = travel.y.atan2(travel.x);
        let centre = Vector3::new(ring.x, ring.y, self.layout.turntable_rest_z());
        let level = top_down(&above(&centre, self.options.grasp_offset), yaw);
        // Tilted about the tool's own y: its z (the fingers) leans against the travel.
        let tilt = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), TILT);
        let grab = Isometry3::from_parts(level.translation, level.rotation * tilt);
        let pregrab = Isometry3::from_parts(
            above(&grab.translation.vector, PREGRAB_HEIGHT).into(),
            grab.rotation,
        );
        let unreachable = TaskError::Unreachable {
            what: "seed's pre-grab pose",
        };
        let natural = self
            .motion
            .solve_top_down(&Isometry3::from_parts(pregrab.translation, level.rotation))
            .ok_or(unreachable)?;
        let q_pregrab =
            self.motion
                .solve_near(&pregrab, &natural)
                .ok_or(TaskError::Unreachable {
                    what: "seed's pre-grab pose",
                })?;
        Ok((grab, q_pregrab))
    }

    /// Closes the fingers on whatever is between them; whether the width says a block
    /// (the seed's `is_block_grabbed`). Every close is an attempt.
    fn seed_close<A, G: Gripper, D, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
    ) -> Result<bool, TaskError> {
        let phase = self.begin(&robot.clock);
        let width = robot
            .gripper
            .grasp(self.layout.block_size, self.options.grasp_force)
            .map_err(device("gripper"))?
            .width();
        let [lo, hi] = self.options.held_width;
        let held = (lo..=hi).contains(&width);
        self.log.grasp_attempts += 1;
        self.log.dynamic_grasp_attempts += 1;
        if held {
            self.log.grasp_successes += 1;
            self.log.dynamic_grasp_successes += 1;
        }
        let verdict = if held { "grabbed" } else { "nothing, retrying" };
        let note = format!("width {:.1} mm: {verdict}", 1e3 * width);
        self.end(&robot.clock, phase, Phase::Grasp, None, note);
        Ok(held)
    }

    /// Opens the fingers and sleeps the seed's 7 s at the grab pose.
    fn seed_open_and_sleep<A, G: Gripper, D, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
    ) -> Result<(), TaskError> {
        let phase = self.begin(&robot.clock);
        robot
            .gripper
            .open(self.options.open_width)
            .map_err(device("gripper"))?;
        robot.clock.wait(RETRY_SLEEP).map_err(device("clock"))?;
        let note = format!("open, {RETRY_SLEEP:.0} s for a block to ride in");
        self.end(&robot.clock, phase, Phase::Wait, None, note);
        Ok(())
    }

    /// The held block (the tool at `world_from_tool` closed on it) onto the tower: up, the
    /// planner to the pre-place pose eight blocks over the goal platform, the tilt kept so
    /// the block sits level, down (the last stretch slowed), release, up. Whether it was
    /// placed (`false`: lost on the way, the hand empty and open).
    fn seed_place<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        world_from_tool: &Isometry3<f64>,
    ) -> Result<bool, TaskError> {
        let size = self.layout.block_size;
        // The seed assumes the block level, centred in the jaws, its faces square to them.
        let centre = above(
            &world_from_tool.translation.vector,
            -self.options.grasp_offset,
        );
        let yaw = crate::strategy::perception::tool_yaw(world_from_tool);
        let world_from_block = Isometry3::from_parts(
            centre.into(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        );
        let tool_from_block = world_from_tool.inverse() * world_from_block;
        let lifted = Isometry3::from_parts(
            above(
                &world_from_tool.translation.vector,
                self.options.lift_height,
            )
            .into(),
            world_from_tool.rotation,
        );
        self.line_to(robot, Phase::Lift, None, &lifted, self.options.line)?;
        if !self.still_held(robot)? {
            self.event(&robot.clock, "the grabbed block fell out".to_string());
            return Ok(false);
        }
        // Carried as a box, a little smaller than the block (it may sit off centre).
        let half = 0.5 * size - 0.002;
        self.motion.attach_block(&tool_from_block, [half; 3])?;
        let g = self.layout.goal_platform;
        let layer = self.tower.len();
        let target_z = self.layout.layer_z(layer) + self.options.place_gap;
        let here = Self::joints(&mut robot.arm)?;
        // (cost, joints at the pre-place pose, the place pose)
        type Best = (f64, [f64; ARM_DOF], Isometry3<f64>);
        let mut best: Option<Best> = None;
        for k in 0..4 {
            let block = Isometry3::from_parts(
                Vector3::new(g.x, g.y, target_z).into(),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), k as f64 * FRAC_PI_2),
            );
            let place = block * tool_from_block.inverse();
            let high = self.layout.platform_top + PREPLACE_BLOCKS * size;
            let rise = (high - place.translation.z).max(self.options.retreat_height);
            let preplace = Isometry3::from_parts(
                above(&place.translation.vector, rise).into(),
                place.rotation,
            );
            let Some(q) = self.motion.solve_near(&preplace, &here) else {
                continue;
            };
            let cost = crate::strategy::motion::l2(&q, &here);
            if best.as_ref().is_none_or(|(c, ..)| cost < *c) {
                best = Some((cost, q, place));
            }
        }
        let Some((_, q_preplace, place)) = best else {
            self.motion.detach_block()?;
            return Err(TaskError::Unreachable {
                what: "seed's pre-place pose",
            });
        };
        self.move_to(robot, Phase::Transfer, None, &q_preplace, None)?;
        if !self.still_held(robot)? {
            self.motion.detach_block()?;
            self.event(&robot.clock, "the block fell on the way".to_string());
            robot
                .gripper
                .open(self.options.open_width)
                .map_err(device("gripper"))?;
            return Ok(false);
        }
        // Down: the block's box would meet the tower at the end, so it leaves the model
        // (the fingers stay in it); the last stretch slowed.
        self.motion.detach_block()?;
        let guard = Isometry3::from_parts(
            above(&place.translation.vector, self.options.guard_height).into(),
            place.rotation,
        );
        self.line_to(robot, Phase::Place, None, &guard, self.options.place_line)?;
        self.line_to(robot, Phase::Guard, None, &place, self.options.guard_line)?;
        self.release(robot, None)?;
        let up = Isometry3::from_parts(
            above(&place.translation.vector, self.options.retreat_height).into(),
            place.rotation,
        );
        self.line_to(robot, Phase::Retreat, None, &up, self.options.line)?;
        self.tower.push(BlockObstacle {
            name: format!("tower_{layer}"),
            pose: Isometry3::translation(g.x, g.y, target_z - self.options.place_gap),
        });
        self.tower_ids.push(UNKNOWN_BLOCK);
        Ok(true)
    }
}
