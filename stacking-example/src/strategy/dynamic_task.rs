//! The dynamic task: the turntable's blocks, tracked, intercepted and stacked on the tower.
//!
//! The seed planned to track the blocks with Eq. 22 and follow them with velocity IK, and
//! fell back to a fixed grab pose because its IK was slow and its vision noisy (52 % of
//! grasps held, 71.8 s a cycle). Here the plan is carried out:
//!
//! 1. **Watch.** From a pose whose camera sees the stretch of the ring the arm can reach,
//!    and the blocks coming towards it, every frame's turntable blocks go to the
//!    [`TurntableTracker`]: x and y where the ray meets the disc's resting height, the
//!    camera's z error learnt as on the platforms. Frames are taken whenever the arm
//!    moves or waits, so the fit of Eq. 22 (centre, rate, each block's radius, phase and
//!    face yaw) sharpens all match long.
//! 2. **Choose.** For every tracked block and intercept times from now on, the top-down
//!    grasp at its predicted pose (each of its four face yaws): reachable at the intercept
//!    and through the follow after it, collision free with the neighbours at their
//!    predicted places, and reachable in time from where the arm is. The earliest such
//!    intercept wins (the seed's sequencing cost breaks ties between yaws).
//! 3. **Intercept.** The hybrid planner to the pre-grasp over where the block will be,
//!    arriving a little early (still watching); a last fit; then one timed path from the
//!    velocity IK that comes down around the block while moving with it and keeps moving
//!    with it while the fingers close, any last correction of the prediction blended in
//!    on the way down.
//! 4. **Check and place.** The width (held, off square, missed); a miss lifts clear and
//!    tries again with a fresh prediction. A held block goes the way of every block
//!    (`Player::place_held`: lift, width, transfer, tower check, slowed place, release).

use crate::hardware::{ARM_DOF, Arm, BlockDetector, Clock, Gripper, Robot};
use crate::strategy::log::{FitRecord, Phase, PredictionRecord};
use crate::strategy::motion::Motion;
use crate::strategy::motion::{BlockObstacle, above, largest_step};
use crate::strategy::perception::{top_down, wrap_angle};
use crate::strategy::player::{Held, LOOK_HEIGHTS, Outcome, RETREAT_HEIGHTS, block_name};
use crate::strategy::sequencing::sequencing_cost;
use crate::strategy::tracking::{TrackOptions, TurntableTracker};
use crate::strategy::{Player, TaskError, device};
use nalgebra::{Isometry3, Vector2, Vector3};
use std::f64::consts::FRAC_PI_2;

/// The dynamic task's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicOptions {
    /// Height of the camera above the blocks at the watch pose (m).
    pub watch_height: f64,
    /// Time watched at the start before the first choice (s).
    pub first_watch: f64,
    /// Time between two camera frames while watching or moving (s).
    pub frame_interval: f64,
    /// How long the arm waits (watching) when no block can be reached soon (s).
    pub wait_step: f64,
    /// How far ahead intercepts are looked for (s).
    pub horizon: f64,
    /// Step between the intercept times tried (s).
    pub search_step: f64,
    /// The arm reaches the pre-grasp this long before the intercept (s), for a last look.
    pub lead: f64,
    /// Time to come down from the pre-grasp around the moving block (s).
    pub descent_time: f64,
    /// Time the arm keeps moving with the block after the descent, while the fingers close
    /// (s); the lift replaces it as soon as the grasp is checked.
    pub hold_time: f64,
    /// Margin added around the neighbours for their motion during an intercept (m).
    pub neighbour_margin: f64,
    /// Grasps tried on one block before it is left alone.
    pub max_attempts: usize,
    /// Sightings of a block before it is a candidate.
    pub min_sightings: usize,
    /// How far the tracker's centre prior (the layout's) may be off (m).
    pub centre_sigma: f64,
    /// How far the tracker's rate prior (the layout's), as a fraction of it, may be off.
    pub rate_sigma: f64,
}

impl DynamicOptions {
    /// The tracker's settings for a turntable believed centred at `centre` turning at
    /// `rate` (the priors, held loosely: what the camera sees outweighs them), blocks
    /// resting at height `rest_z`.
    ///
    /// ```
    /// use reach_stacking::strategy::DynamicOptions;
    /// let o = DynamicOptions::default().track_options([0.05, 0.0].into(), -0.05, 0.2254);
    /// assert_eq!(o.rate_prior.unwrap().0, -0.05);
    /// assert_eq!(o.centre_prior.unwrap().1, DynamicOptions::default().centre_sigma);
    /// ```
    pub fn track_options(&self, centre: Vector2<f64>, rate: f64, rest_z: f64) -> TrackOptions {
        TrackOptions {
            centre_prior: Some((centre, self.centre_sigma)),
            rate_prior: Some((rate, (self.rate_sigma * rate.abs()).max(1e-2))),
            rest_z,
            ..TrackOptions::default()
        }
    }
}

impl Default for DynamicOptions {
    fn default() -> Self {
        DynamicOptions {
            watch_height: 0.35,
            first_watch: 1.5,
            frame_interval: 0.05,
            wait_step: 0.25,
            horizon: 25.0,
            search_step: 0.25,
            lead: 0.15,
            descent_time: 0.3,
            hold_time: 1.2,
            neighbour_margin: 0.01,
            max_attempts: 3,
            min_sightings: 6,
            centre_sigma: 0.05,
            rate_sigma: 0.5,
        }
    }
}

/// How far the turntable's centre prior may be off before the first fit (m): sightings
/// this far beyond the disc's edge around the prior still count as on the disc.
const PRIOR_SLACK: f64 = 0.08;

/// How far above the grasp height the tool may still be when the fingers start to close
/// on a turntable block (m).
const DOWN_TOLERANCE: f64 = 0.004;

/// Longest wait after the planned descent for the tool to be down (s).
const MAX_DOWN_WAIT: f64 = 0.4;

/// How one go at a block ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cycle {
    /// The block is on the tower.
    Placed(usize),
    /// Missed, dropped or lost.
    Failed,
    /// Nothing within reach: watched a while.
    Waited,
}

/// Tries per turntable block.
#[derive(Debug, Default)]
struct DynamicBooks {
    failures: Vec<(usize, usize)>,
}

impl DynamicBooks {
    fn failed(&mut self, id: usize) {
        match self.failures.iter_mut().find(|(b, _)| *b == id) {
            Some((_, n)) => *n += 1,
            None => self.failures.push((id, 1)),
        }
    }

    fn given_up(&self, max: usize) -> Vec<usize> {
        self.failures
            .iter()
            .filter(|(_, n)| *n >= max)
            .map(|(id, _)| *id)
            .collect()
    }
}

/// A chosen intercept: which block, when, at which grasp yaw, and the joints there.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Intercept {
    block: usize,
    time: f64,
    yaw: f64,
    q_pregrasp: [f64; ARM_DOF],
}

impl Player {
    /// The dynamic task on `robot`: turntable blocks tracked, intercepted and stacked on
    /// the tower until the tower's next layer is out of reach, no block is left, or time
    /// is up (the clock's error ends it).
    ///
    /// # Errors
    /// [`TaskError`] when a device fails (a time limit, a refused trajectory) or a step has
    /// no collision-free motion.
    pub fn run_dynamic<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
    ) -> Result<(), TaskError> {
        self.dynamic = true;
        let mut tracker = TurntableTracker::new(self.track_options());
        let q_watch = self.watch_pose()?;
        let open = Some(self.options.open_width);
        self.move_to(robot, Phase::Watch, None, &q_watch, open)?;
        let first = self.options.dynamic.first_watch;
        self.watch(robot, &mut tracker, first, Phase::Watch)?;
        let mut books = DynamicBooks::default();
        let mut cycle_start = robot.clock.now();
        let mut failures = 0;
        while self.next_layer_reachable() {
            match self.dynamic_cycle(robot, &mut tracker, &mut books, &q_watch) {
                Ok(Cycle::Placed(id)) => {
                    let now = robot.clock.now();
                    self.log.dynamic_cycles.push((id, cycle_start, now));
                    cycle_start = now;
                    failures = 0;
                }
                Ok(Cycle::Failed | Cycle::Waited) => {}
                // A device's failure (the time limit among them) ends the task.
                Err(e) if e.device_error().is_some() => return Err(e),
                Err(e) => {
                    failures += 1;
                    self.event(&robot.clock, format!("recovering from: {e}"));
                    if failures > 3 {
                        return Err(e);
                    }
                    self.recover(robot, &q_watch)?;
                }
            }
        }
        Ok(())
    }

    /// One go at a block: choose, intercept, place. Waits (watching) if nothing is in
    /// reach soon.
    fn dynamic_cycle<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        tracker: &mut TurntableTracker,
        books: &mut DynamicBooks,
        q_watch: &[f64; ARM_DOF],
    ) -> Result<Cycle, TaskError> {
        let skip = books.given_up(self.options.dynamic.max_attempts);
        let Some(target) = self.choose_intercept(robot, tracker, &skip)? else {
            self.wait_watching(robot, tracker, q_watch)?;
            return Ok(Cycle::Waited);
        };
        let id = target.block;
        let outcome = match self.intercept(robot, tracker, &target)? {
            Some(held) => {
                tracker.remove(id);
                // Away from the turntable only the tower is in the way.
                self.set_obstacles(&[])?;
                self.place_held(robot, &held)?
            }
            None => Outcome::NotHeld,
        };
        if outcome == Outcome::Placed {
            return Ok(Cycle::Placed(id));
        }
        books.failed(id);
        Ok(Cycle::Failed)
    }

    /// After a step that found no motion: let go of anything held and go back to the
    /// watch pose.
    fn recover<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        q_watch: &[f64; ARM_DOF],
    ) -> Result<(), TaskError> {
        Self::halt(robot)?;
        self.motion.detach_block()?;
        self.set_obstacles(&[])?;
        let here = Self::joints(&mut robot.arm)?;
        let tool = self.motion.tool_pose(&here)?;
        let up = Isometry3::from_parts(
            above(&tool.translation.vector, self.options.approach_height).into(),
            tool.rotation,
        );
        robot
            .gripper
            .open(self.options.open_width)
            .map_err(device("gripper"))?;
        // Straight up first if it can (out of whatever it was in), then to the watch pose.
        let _ = self.line_to(robot, Phase::Retreat, None, &up, self.options.line);
        let open = Some(self.options.open_width);
        self.move_to(robot, Phase::Watch, None, q_watch, open)
    }

    /// The tracker's settings: the layout's turntable priors, held loosely.
    fn track_options(&self) -> TrackOptions {
        let tt = &self.layout.turntable;
        let rest = self.layout.turntable_rest_z();
        self.options.dynamic.track_options(tt.centre, tt.rate, rest)
    }

    /// The nearest point of the blocks' ring to the robot's base, and the ring's radius.
    fn window(&self) -> (Vector2<f64>, f64) {
        let tt = &self.layout.turntable;
        let base = self.layout.world_from_base.translation.vector.xy();
        let toward = (base - tt.centre)
            .try_normalize(1e-9)
            .unwrap_or_else(Vector2::x);
        // The ring the blocks ride on: world.md's 0.2413 m, a little inside the disc's edge.
        let radius = 0.79 * tt.radius;
        (tt.centre + toward * radius, radius)
    }

    /// The watch pose: the camera straight down over the ring's stretch nearest the base,
    /// its image's long side along the ring, at the height and setback from which the most
    /// of the ring is in view (reachable, collision free).
    fn watch_pose(&mut self) -> Result<[f64; ARM_DOF], TaskError> {
        let (w, radius) = self.window();
        let tt = self.layout.turntable;
        let toward = (w - tt.centre) / radius;
        let tangent = Vector2::new(-toward.y, toward.x);
        let rest = self.layout.turntable_rest_z();
        let ring: Vec<Vector3<f64>> = (-18..=18)
            .map(|k| {
                let a = toward.y.atan2(toward.x) + k as f64 * 5f64.to_radians();
                let p = tt.centre + Vector2::new(a.cos(), a.sin()) * radius;
                Vector3::new(p.x, p.y, rest)
            })
            .collect();
        let c = self.vision.ee_from_camera().translation.vector;
        let mut best: Option<(usize, [f64; ARM_DOF])> = None;
        for setback in [0.0, 0.05, 0.1, 0.15, 0.2] {
            for dh in [0.0, -0.05, 0.05, -0.1] {
                let h = self.options.dynamic.watch_height + dh;
                for sign in [1.0, -1.0] {
                    // The camera's long image axis is the tool's y: along the ring.
                    let yaw = (sign * tangent.x).atan2(-sign * tangent.y);
                    let turn = top_down(&Vector3::zeros(), yaw).rotation;
                    let camera = w + toward * setback;
                    let cam = Vector3::new(camera.x, camera.y, rest + h);
                    let tool = top_down(&(cam - turn * c), yaw);
                    let Some(q) = self.motion.solve_top_down(&tool) else {
                        continue;
                    };
                    if !self.motion.is_free(&q) {
                        continue;
                    }
                    let seen = ring
                        .iter()
                        .filter(|p| self.vision.in_view(&tool, p, 20.0))
                        .count();
                    if best.as_ref().is_none_or(|(n, _)| seen > *n) {
                        best = Some((seen, q));
                    }
                }
            }
        }
        best.map(|(_, q)| q)
            .ok_or(TaskError::Unreachable { what: "watch pose" })
    }

    /// One camera frame into the tracker: every block seen over the disc at about its
    /// resting height; blocks the fit puts well in view but not seen count a miss.
    fn turntable_frame<A: Arm, G, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        tracker: &mut TurntableTracker,
        kind: Phase,
    ) -> Result<usize, TaskError> {
        let now = robot.clock.now();
        let q = Self::joints(&mut robot.arm)?;
        let world_from_ee = self.motion.tool_pose(&q)?;
        let detections = robot.detector.detections().map_err(device("detector"))?;
        let seen = self.vision.sightings(&world_from_ee, &detections);
        let rest = self.layout.turntable_rest_z();
        let tt = self.layout.turntable;
        // The disc where the fit puts it; before any fit, around the prior with room for
        // the prior being off.
        let (centre, reach) = tracker
            .last_fit()
            .map_or((tt.centre, tt.radius + PRIOR_SLACK), |f| {
                (f.centre, tt.radius)
            });
        let mut ids = Vec::new();
        for s in &seen {
            let p = self.vision.corrected(s).translation.vector;
            let on_disc = (p.xy() - centre).norm() < reach
                && p.z < rest + 0.5 * self.layout.block_size
                && p.z > tt.top;
            if !on_disc {
                continue;
            }
            self.vision.learn_rest(s, rest);
            let pose = self.vision.on_plane(s, rest);
            tracker.observe(now, s.id, &pose.translation.vector, &pose.rotation);
            ids.push(s.id);
        }
        let mut missed = Vec::new();
        for id in tracker.ids() {
            let Some(p) = tracker.predict(id, now) else {
                continue;
            };
            if !ids.contains(&id) && self.vision.in_view(&world_from_ee, &p.position, 40.0) {
                tracker.missed(id);
                missed.push(id);
            }
        }
        self.log_frame(now, kind, &world_from_ee, &seen, missed);
        Ok(ids.len())
    }

    /// Watches for `seconds`: a frame every frame interval, then a fit.
    fn watch<A: Arm, G, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        tracker: &mut TurntableTracker,
        seconds: f64,
        kind: Phase,
    ) -> Result<(), TaskError> {
        let mut phase = self.begin(&robot.clock);
        let end = robot.clock.now() + seconds;
        let dt = self.options.dynamic.frame_interval;
        let mut frames = 0;
        loop {
            self.turntable_frame(robot, tracker, kind)?;
            frames += 1;
            let left = end - robot.clock.now();
            if left <= 1e-9 {
                break;
            }
            robot.clock.wait(left.min(dt)).map_err(device("clock"))?;
        }
        let fit = Self::compute(&mut phase, || tracker.fit().ok().cloned());
        if fit.is_some() {
            self.log_fit(robot.clock.now(), tracker, None);
        }
        let note = match fit {
            Some(f) => format!(
                "{frames} frames, {} blocks tracked; centre ({:.4}, {:.4}), rate {:.4} rad/s, rms {:.1} mm",
                f.blocks.len(),
                f.centre.x,
                f.centre.y,
                f.rate,
                1e3 * f.rms
            ),
            None => format!("{frames} frames, no fit yet"),
        };
        self.end(&robot.clock, phase, kind, None, note);
        Ok(())
    }

    /// Nothing to reach soon: back to the watch pose (if not there) and watch a while.
    fn wait_watching<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        tracker: &mut TurntableTracker,
        q_watch: &[f64; ARM_DOF],
    ) -> Result<(), TaskError> {
        let here = Self::joints(&mut robot.arm)?;
        if largest_step(&here, q_watch) > 1e-3 {
            self.move_watching(robot, tracker, q_watch, Phase::Watch, None)?;
        }
        let step = self.options.dynamic.wait_step;
        self.watch(robot, tracker, step, Phase::Wait)
    }

    /// Stops the arm (it brakes within its limits) and waits until it is at rest, so the
    /// next move starts from rest as the controller requires.
    fn halt<A: Arm, G, D, C: Clock>(robot: &mut Robot<A, G, D, C>) -> Result<(), TaskError> {
        robot.arm.stop().map_err(device("arm"))?;
        for _ in 0..500 {
            if !robot.arm.is_moving().map_err(device("arm"))? {
                return Ok(());
            }
            robot.clock.wait(0.002).map_err(device("clock"))?;
        }
        Err(TaskError::StillMoving)
    }

    /// A planned joint-space move to `goal`, taking turntable frames on the way.
    fn move_watching<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        tracker: &mut TurntableTracker,
        goal: &[f64; ARM_DOF],
        kind: Phase,
        block: Option<usize>,
    ) -> Result<(), TaskError> {
        let mut phase = self.begin(&robot.clock);
        let from = Self::joints(&mut robot.arm)?;
        let trajectory = Self::compute(&mut phase, || self.motion.plan_joint(&from, goal))?;
        let note = format!("{:.2} s", trajectory.duration());
        self.log_move(&robot.clock, kind, block);
        let end = robot.clock.now() + trajectory.duration();
        robot
            .arm
            .start(Box::new(trajectory))
            .map_err(device("arm"))?;
        robot
            .gripper
            .open(self.options.open_width)
            .map_err(device("gripper"))?;
        let dt = self.options.dynamic.frame_interval;
        while robot.clock.now() < end - 1e-9 {
            self.turntable_frame(robot, tracker, kind)?;
            let left = end - robot.clock.now();
            robot
                .clock
                .wait(left.clamp(0.0, dt))
                .map_err(device("clock"))?;
        }
        for _ in 0..100 {
            if !robot.arm.is_moving().map_err(device("arm"))? {
                break;
            }
            robot.clock.wait(0.002).map_err(device("clock"))?;
        }
        self.end(&robot.clock, phase, kind, block, note);
        Ok(())
    }

    /// The earliest intercept of any tracked block (those in `skip` aside) the arm can make
    /// from where it is, or `None` if none within the horizon.
    fn choose_intercept<A: Arm, G, D, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        tracker: &mut TurntableTracker,
        skip: &[usize],
    ) -> Result<Option<Intercept>, TaskError> {
        let mut phase = self.begin(&robot.clock);
        let now = robot.clock.now();
        let q_now = Self::joints(&mut robot.arm)?;
        let choice = Self::compute(&mut phase, || {
            if tracker.fit().is_err() {
                return Ok(None);
            }
            self.earliest_intercept(tracker, &q_now, now, skip)
        })?;
        if choice.is_some() {
            // An intercept was chosen, so the fit it came from succeeded just now.
            self.log_fit(now, tracker, choice.as_ref());
        }
        let note = match &choice {
            Some(c) => format!(
                "block {} in {:.2} s at yaw {:.0} deg",
                c.block,
                c.time - now,
                c.yaw.to_degrees()
            ),
            None => "no block within reach".to_string(),
        };
        self.end(
            &robot.clock,
            phase,
            Phase::Sequence,
            choice.map(|c| c.block),
            note,
        );
        Ok(choice)
    }

    /// Scans the intercept times from now: at each, every candidate block's four grasps.
    fn earliest_intercept(
        &mut self,
        tracker: &TurntableTracker,
        q_now: &[f64; ARM_DOF],
        now: f64,
        skip: &[usize],
    ) -> Result<Option<Intercept>, TaskError> {
        let d = self.options.dynamic.clone();
        let candidates: Vec<usize> = tracker
            .ids()
            .into_iter()
            .filter(|id| !skip.contains(id) && tracker.sightings(*id) >= d.min_sightings)
            .collect();
        if candidates.is_empty() {
            return Ok(None);
        }
        let steps = (d.horizon / d.search_step).ceil() as usize;
        for k in 0..=steps {
            let t = now + d.lead + k as f64 * d.search_step;
            self.neighbours_at(tracker, t, None)?;
            let mut best: Option<(f64, Intercept)> = None;
            for &id in &candidates {
                if let Some((cost, i)) = self.intercept_at(tracker, id, t, q_now, now)?
                    && best.as_ref().is_none_or(|(c, _)| cost < *c)
                {
                    best = Some((cost, i));
                }
            }
            if let Some((_, i)) = best {
                return Ok(Some(i));
            }
        }
        Ok(None)
    }

    /// Puts every tracked block at its predicted pose at `t` into the collision model,
    /// grown for their motion, `except` one left out (the one to be grasped).
    fn neighbours_at(
        &mut self,
        tracker: &TurntableTracker,
        t: f64,
        except: Option<usize>,
    ) -> Result<(), TaskError> {
        let obstacles: Vec<BlockObstacle> = tracker
            .ids()
            .into_iter()
            .filter(|id| Some(*id) != except)
            .filter_map(|id| {
                let p = tracker.predict(id, t)?;
                let turn = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw);
                Some(BlockObstacle {
                    name: block_name(id),
                    pose: Isometry3::from_parts(p.position.into(), turn),
                })
            })
            .collect();
        let margin = self.options.dynamic.neighbour_margin;
        self.motion
            .set_moving_blocks(&self.tower, &obstacles, margin)
    }

    /// The best grasp of block `id` intercepted at `t`, if the arm can make it: top-down at
    /// one of its four face yaws, reachable at `t` and at the end of the follow, the
    /// pre-grasp and grasp collision free (the block itself aside), the pre-grasp reached
    /// from `q_now` in time. Returns the seed's cost and the intercept.
    fn intercept_at(
        &mut self,
        tracker: &TurntableTracker,
        id: usize,
        t: f64,
        q_now: &[f64; ARM_DOF],
        now: f64,
    ) -> Result<Option<(f64, Intercept)>, TaskError> {
        let d = self.options.dynamic.clone();
        let (Some(p), Some(end)) = (
            tracker.predict(id, t),
            tracker.predict(id, t + d.descent_time + d.hold_time),
        ) else {
            return Ok(None);
        };
        let name = block_name(id);
        let present = self.motion.has_obstacle(&name);
        if present {
            self.motion.set_enabled(&name, false)?;
        }
        let mut best: Option<(f64, Intercept)> = None;
        let turned = end.yaw - p.yaw;
        for k in 0..4 {
            let yaw = wrap_angle(p.yaw + k as f64 * FRAC_PI_2);
            let grasp = top_down(&above(&p.position, self.options.grasp_offset), yaw);
            let pre = top_down(
                &above(&grasp.translation.vector, self.options.approach_height),
                yaw,
            );
            let last = top_down(
                &above(&end.position, self.options.grasp_offset),
                yaw + wrap_quarter(turned),
            );
            let (Some(q_pre), Some(q_grasp), Some(_)) = (
                self.motion.solve_top_down(&pre),
                self.motion.solve_top_down(&grasp),
                self.motion.solve_top_down(&last),
            ) else {
                continue;
            };
            if largest_step(&q_pre, &q_grasp) > 0.8
                || !self.motion.is_free(&q_pre)
                || !self.motion.is_free(&q_grasp)
                || now + self.motion.travel_time(q_now, &q_pre) + d.lead > t
            {
                continue;
            }
            if !self.lift_reachable(&grasp) || !self.lift_reachable(&last) {
                continue;
            }
            let cost = sequencing_cost(q_now, &q_pre, true);
            if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                let i = Intercept {
                    block: id,
                    time: t,
                    yaw,
                    q_pregrasp: q_pre,
                };
                best = Some((cost, i));
            }
        }
        if present {
            self.motion.set_enabled(&name, true)?;
        }
        Ok(best)
    }

    /// Whether the straight lift after a grasp at `grasp` is within reach. Near the edge
    /// of reach going straight up takes the wrist away from the shoulder: such an intercept
    /// would leave the block no lift but a slanted one (`Player::place_held`'s fallback,
    /// for grasps that close a little further out than planned).
    fn lift_reachable(&mut self, grasp: &Isometry3<f64>) -> bool {
        let p = grasp.translation.vector;
        let lifted = above(&p, self.options.lift_height);
        let pose = Isometry3::from_parts(lifted.into(), grasp.rotation);
        self.motion.solve_top_down(&pose).is_some()
    }

    /// Goes for `target`: to the pre-grasp (watching), a last fit, down around the block
    /// and along with it while the fingers close. `Some` with what is held, or `None` after
    /// a miss (the hand back up, open).
    fn intercept<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        tracker: &mut TurntableTracker,
        target: &Intercept,
    ) -> Result<Option<Held>, TaskError> {
        let id = target.block;
        self.neighbours_at(tracker, target.time, Some(id))?;
        self.move_watching(
            robot,
            tracker,
            &target.q_pregrasp,
            Phase::Approach,
            Some(id),
        )?;
        let left = target.time - robot.clock.now();
        if left < -0.05 {
            // Late (the planner had to go around something): choose again.
            self.event(
                &robot.clock,
                format!("late for block {id} by {:.2} s", -left),
            );
            return Ok(None);
        }
        if left > 0.0 {
            self.watch(robot, tracker, left, Phase::Look)?;
        }
        let follow = self.plan_follow(robot, tracker, target)?;
        let Some((follow, descent)) = follow else {
            return Ok(None);
        };
        self.log.dynamic_grasp_attempts += 1;
        let phase = self.begin(&robot.clock);
        robot.arm.start(Box::new(follow)).map_err(device("arm"))?;
        robot.clock.wait(descent).map_err(device("clock"))?;
        self.wait_until_down(robot, tracker, id)?;
        self.end(
            &robot.clock,
            phase,
            Phase::Follow,
            Some(id),
            format!("{descent:.2} s down, moving with the block"),
        );
        let width = self.close_on(robot, id)?;
        // Done moving with the block: brake (the lift starts from rest).
        Self::halt(robot)?;
        let now = robot.clock.now();
        let q = Self::joints(&mut robot.arm)?;
        let tool = self.motion.tool_pose(&q)?;
        if self.grasp_holds(width) {
            let Some(p) = tracker.predict(id, now) else {
                return Ok(None);
            };
            let turn = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw);
            let block = Isometry3::from_parts(p.position.into(), turn);
            let fingers = robot.gripper.state().map_err(device("gripper"))?;
            let seen = Held::new(id, &tool, &block);
            let held = seen.centred_by_fingers(&fingers);
            self.event(&robot.clock, held.note(&seen));
            return Ok(Some(held));
        }
        // Missed: the fingers may have pushed the block along or off the disc, where the
        // camera (its view of the grasp hidden by the hand) would not soon notice. Its
        // track starts again from fresh sightings, so no grasp goes for where it was.
        tracker.remove(id);
        robot
            .gripper
            .open(self.options.open_width)
            .map_err(device("gripper"))?;
        let up = Isometry3::from_parts(
            above(&tool.translation.vector, self.options.approach_height).into(),
            tool.rotation,
        );
        self.line_to(robot, Phase::Retreat, Some(id), &up, self.options.line)?;
        Ok(None)
    }

    /// Waits (up to [`MAX_DOWN_WAIT`]) until the tool is within [`DOWN_TOLERANCE`] of the
    /// grasp height over block `id`, by the arm's joints: the smoothed follow trails its
    /// plan, and fingers that close while the hand is still coming down meet the block
    /// high on its sides (or above it) and drag it.
    fn wait_until_down<A: Arm, G, D, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        tracker: &TurntableTracker,
        id: usize,
    ) -> Result<(), TaskError> {
        let end = robot.clock.now() + MAX_DOWN_WAIT;
        loop {
            let now = robot.clock.now();
            let Some(p) = tracker.predict(id, now) else {
                return Ok(());
            };
            let q = Self::joints(&mut robot.arm)?;
            let height = self.motion.tool_pose(&q)?.translation.z;
            if height - (p.position.z + self.options.grasp_offset) <= DOWN_TOLERANCE || now >= end {
                return Ok(());
            }
            robot.clock.wait(0.01).map_err(device("clock"))?;
        }
    }

    /// The followed path of an intercept starting now: from the pre-grasp down around the
    /// block's predicted path and along it (the difference between where the arm is and
    /// where the latest fit puts the block blended out on the way down), the tool turning
    /// with the block. The descent takes the options' time, or up to twice as long where
    /// that would be faster than a joint may go. With the descent's time, or `None` if it
    /// cannot be followed.
    fn plan_follow<A: Arm, G, D, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        tracker: &mut TurntableTracker,
        target: &Intercept,
    ) -> Result<Option<(crate::trajectory::SampledTrajectory, f64)>, TaskError> {
        let id = target.block;
        let mut phase = self.begin(&robot.clock);
        let now = robot.clock.now();
        let q0 = Self::joints(&mut robot.arm)?;
        let start = self.motion.tool_pose(&q0)?;
        let d = self.options.dynamic.clone();
        let (approach, offset) = (self.options.approach_height, self.options.grasp_offset);
        let Some(p0) = tracker.predict(id, now) else {
            return Ok(None);
        };
        let yaw0 = target.yaw + wrap_quarter(p0.yaw - target.yaw);
        let rate = tracker.last_fit().map_or(0.0, |f| f.rate);
        let planned = above(&p0.position, offset + approach);
        let shift = start.translation.vector - planned;
        let yaw_shift = wrap_quarter(crate::strategy::perception::tool_yaw(&start) - yaw0);
        let path = |t: f64, descent: f64| {
            let p = tracker
                .predict(id, now + t)
                .map_or(p0.position, |p| p.position);
            let s = smooth(t / descent);
            let height = offset + approach * (1.0 - s);
            let position = above(&p, height) + shift * (1.0 - s);
            top_down(&position, yaw0 + rate * t + yaw_shift * (1.0 - s))
        };
        self.neighbours_at(tracker, now, Some(id))?;
        let planned = Self::compute(&mut phase, || {
            let mut result = Err(TaskError::Unreachable {
                what: "followed path",
            });
            for stretch in [1.0, 1.5, 2.0] {
                let descent = stretch * d.descent_time;
                let path = |t: f64| path(t, descent);
                result = self
                    .motion
                    .follow(&q0, &path, descent + d.hold_time)
                    .map(|f| (f, descent));
                // Only a path too fast for the joints is worth taking slower.
                if !matches!(&result, Err(TaskError::Unreachable { what }) if what.contains("velocity"))
                {
                    break;
                }
            }
            result
        });
        if planned.is_ok() {
            self.log_move(&robot.clock, Phase::Follow, Some(id));
        }
        let note = match &planned {
            Ok((_, descent)) => format!(
                "last fit: {:.1} mm, {:.1} deg from the plan; {descent:.2} s down",
                1e3 * shift.norm(),
                yaw_shift.to_degrees()
            ),
            Err(e) => format!("cannot follow: {e}"),
        };
        self.end(&robot.clock, phase, Phase::Sequence, Some(id), note);
        Ok(planned.ok())
    }

    /// Logs the tracker's latest fit at `now`: every tracked block where it puts it now,
    /// and the intercept chosen from it, if one.
    fn log_fit(&mut self, now: f64, tracker: &TurntableTracker, intercept: Option<&Intercept>) {
        let Some(fit) = tracker.last_fit() else {
            return;
        };
        let predict = |id: usize, time: f64| {
            tracker.predict(id, time).map(|p| PredictionRecord {
                id,
                time,
                position: p.position.into(),
            })
        };
        let predictions = tracker
            .ids()
            .into_iter()
            .filter_map(|id| predict(id, now))
            .collect();
        let record = FitRecord {
            time: now,
            centre: fit.centre.into(),
            rate: fit.rate,
            rms: fit.rms,
            predictions,
            intercept: intercept.and_then(|i| predict(i.block, i.time)),
        };
        self.log.fits.push(record);
    }

    /// Whether the tower's next layer can still be placed: for one of the four yaws the
    /// place, a look pose above it and the lowest retreat above the place are within reach.
    pub(crate) fn next_layer_reachable(&mut self) -> bool {
        let g = self.layout.goal_platform;
        let z = self.layout.layer_z(self.tower.len())
            + self.options.place_gap
            + self.options.grasp_offset;
        let (look, rise) = (self.options.preplace_height, self.options.retreat_height);
        (0..4).any(|k| {
            let yaw = k as f64 * FRAC_PI_2;
            let place = top_down(&Vector3::new(g.x, g.y, z), yaw);
            let up = top_down(
                &above(&place.translation.vector, RETREAT_HEIGHTS[2] * rise),
                yaw,
            );
            let reach = |m: &mut Motion, pose: &Isometry3<f64>| m.solve_top_down(pose).is_some();
            reach(&mut self.motion, &place)
                && reach(&mut self.motion, &up)
                && LOOK_HEIGHTS.iter().any(|f| {
                    let pose = self.look_pose(&place, f * look);
                    reach(&mut self.motion, &pose)
                })
        })
    }
}

/// `angle` modulo a quarter turn, in (-pi/4, pi/4].
fn wrap_quarter(angle: f64) -> f64 {
    let a = angle.rem_euclid(FRAC_PI_2);
    if a > 0.5 * FRAC_PI_2 {
        a - FRAC_PI_2
    } else {
        a
    }
}

/// The quintic `10 s^3 - 15 s^4 + 6 s^5` on [0, 1] (0 before, 1 after): a start and stop
/// without a jump in velocity or acceleration.
fn smooth(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}
