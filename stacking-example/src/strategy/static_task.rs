//! The static task: the seed's Algorithm 3, done better.
//!
//! 1. Move to a search pose with the camera over the static platform and detect.
//! 2. Sequencing: every block and each of its four grasp yaws (from whichever of its axes
//!    are horizontal), costed with the seed's `mu * 0.5 * |q_current - q_target|` and
//!    checked twice, with the seed's 2-D gripper circles and with the 3-D model; the
//!    cheapest collision-free grasp whose straight descent is clear goes first.
//! 3. Approach the pre-grasp pose (fingers opening on the way), descend in a straight line,
//!    close, check the width (retry from a fresh detection when it says nothing is held).
//! 4. Lift, transfer with the hybrid planner, descend to the tower's next layer, release,
//!    retreat ([`Player::place_held`]).
//! 5. Back to the search pose and detect again (a neighbour may have been nudged), until no
//!    block is left on the platform.

use crate::hardware::{ARM_DOF, Arm, BlockDetector, Clock, Gripper, Robot};
use crate::strategy::log::Phase;
use crate::strategy::motion::{BlockObstacle, above, largest_step};
use crate::strategy::perception::{BlockEstimate, face_yaw, grasp_yaws, top_down};
use crate::strategy::player::{Held, Outcome, block_name, block_obstacle};
use crate::strategy::sequencing::{
    GraspCandidate, circle_hits, neighbour_circles, rank, sequencing_cost,
};
use crate::strategy::vision::{FrameMerge, Sighting};
use crate::strategy::{Player, TaskError, device};
use crate::trajectory::SampledTrajectory;
use nalgebra::Isometry3;
use reach_collision::{BlockCircle, GripperCircles};
use std::f64::consts::FRAC_PI_2;

/// A pre-grasp and a grasp further apart than this (rad, any joint) are on different IK
/// branches: the straight descent between them would not be straight.
const BRANCH_JUMP: f64 = 0.8;

/// Gap between two blocks' sides within which the held one's padded box may overlap the
/// other's margins (m): the model's padding, the block margin and the sphere cover's
/// bulge, with room to spare.
const BESIDE: f64 = 0.02;

/// How much higher than the options' `grasp_offset` a grasp may take the block (m), tried
/// deepest first: the hand's underside sits about a block's half height above the tool, so
/// at the usual depth it skims the neighbours' tops; 12 mm higher it clears them while the
/// fingers still hold the block's upper 2 cm.
const GRASP_RAISES: [f64; 3] = [0.0, 0.006, 0.012];

/// Detections more the static task makes when neither a grasp nor a push is clear.
const RELOOKS: usize = 2;

/// The grasp the sequencing chose, with its descent planned.
#[derive(Debug)]
struct Choice {
    candidate: GraspCandidate,
    estimate: BlockEstimate,
    descent: SampledTrajectory,
    /// The descent's query and answer, for the log.
    descent_plan: Option<crate::strategy::motion::PlannedMove>,
    /// The obstacles of the blocks close beside it, which its straight lift cannot meet.
    beside: Vec<String>,
}

impl Player {
    /// The static task on `robot`: every block on the team's static platform onto the
    /// tower. Ends when every block seen there has been placed (or has failed
    /// [`PlayerOptions::max_attempts`](crate::strategy::PlayerOptions) grasps), or when none
    /// is left in view.
    ///
    /// # Errors
    /// [`TaskError`] when a device fails (a time limit, a refused trajectory) or a step has
    /// no collision-free motion.
    pub fn run_static<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
    ) -> Result<(), TaskError> {
        let ee_from_camera = robot.detector.ee_from_camera();
        let q_search = self.search_pose(&ee_from_camera)?;
        let mut books = Books::default();
        let (mut nudges, mut relooks) = (0, 0);
        loop {
            let open = Some(self.options.open_width);
            self.move_to(robot, Phase::Search, None, &q_search, open)?;
            let frames = self.detect(robot, &books)?;
            let blocks = books.merge(&frames);
            books.seen(&blocks);
            let skip = books.tried_out(self.options.max_attempts);
            let Some(choice) = self.sequence(robot, &blocks, &skip)? else {
                // No grasp fits: make room with a push, look again. With no push clear
                // either, look again anyway (the frames merge into sharper estimates).
                if !blocks.is_empty() && nudges < crate::strategy::nudge::MAX_NUDGES {
                    if self.nudge(robot, &blocks)? {
                        nudges += 1;
                        continue;
                    }
                    if relooks < RELOOKS {
                        relooks += 1;
                        continue;
                    }
                }
                break;
            };
            let id = choice.candidate.block;
            let placed = match self.pick(robot, choice)? {
                Some(held) => self.place_held(robot, &held)? == Outcome::Placed,
                None => false,
            };
            books.tried(id, placed);
            let left: Vec<BlockObstacle> = blocks
                .iter()
                .filter(|b| b.id != id)
                .map(|b| block_obstacle(b.id, &b.pose))
                .collect();
            self.set_obstacles(&left)?;
            if books.pending(self.options.max_attempts).is_empty() {
                break;
            }
        }
        self.log.static_end = Some(robot.clock.now());
        Ok(())
    }

    /// Joints with the camera `search_height` above the static blocks' centres, over the
    /// platform's centre.
    fn search_pose(
        &mut self,
        ee_from_camera: &Isometry3<f64>,
    ) -> Result<[f64; ARM_DOF], TaskError> {
        let c = self.layout.static_platform;
        let z = self.layout.layer_z(0) + self.options.search_height;
        let camera = nalgebra::Vector3::new(c.x, c.y, z);
        for k in [0.0, 1.0, -1.0, 2.0] {
            let yaw = k * FRAC_PI_2;
            let turn = top_down(&nalgebra::Vector3::zeros(), yaw).rotation;
            let tool = camera - turn * ee_from_camera.translation.vector;
            if let Some(q) = self.motion.solve_top_down(&top_down(&tool, yaw))
                && self.motion.is_free(&q)
            {
                return Ok(q);
            }
        }
        Err(TaskError::Unreachable {
            what: "search pose",
        })
    }

    /// The blocks the camera sees on the static platform, in the world: each frame's
    /// sightings through [`Vision`](crate::strategy::vision::Vision) (the z error learnt
    /// from blocks at rest, x and y where the ray meets the platform's resting height), a
    /// few frames merged, more (up to the options' most) while a block seen before and still
    /// `expected` there is missing, since detectors drop blocks.
    fn detect<A: Arm, G, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        books: &Books,
    ) -> Result<FrameMerge, TaskError> {
        let mut phase = self.begin(&robot.clock);
        let q = Self::joints(&mut robot.arm)?;
        let world_from_ee = self.motion.tool_pose(&q)?;
        let mut frames = FrameMerge::default();
        let expected = books.pending(self.options.max_attempts);
        let first = books.seen.is_empty();
        for frame in 0..self.options.max_frames.max(1) {
            let enough = frame >= self.options.first_frames || !first;
            if frame > 0
                && enough
                && expected.iter().all(|id| frames.has(*id))
                && books.precise(&frames, self.options.detect_precision)
            {
                break;
            }
            let detections = self.frame_detections(robot, frame)?;
            let seen = Self::compute(&mut phase, || {
                let seen = self.vision.sightings(&world_from_ee, &detections);
                self.merge_platform(&mut frames, &seen);
                seen
            });
            let missed = expected
                .iter()
                .filter(|id| !seen.iter().any(|s| s.id == **id))
                .copied()
                .collect();
            let now = robot.clock.now();
            self.log_frame(now, Phase::Detect, &world_from_ee, &seen, missed);
        }
        let blocks = frames.estimates();
        let note = format!(
            "{} on the platform in {} frame{}: {:?}; camera bias {:+.1} mm in z, {:+.1} mm in depth",
            blocks.len(),
            frames.frames,
            if frames.frames == 1 { "" } else { "s" },
            blocks.iter().map(|b| b.id).collect::<Vec<_>>(),
            1e3 * self.vision.z_bias(),
            1e3 * self.vision.depth_bias()
        );
        self.end(&robot.clock, phase, Phase::Detect, None, note);
        Ok(frames)
    }

    /// Adds one frame's sightings of blocks over the static platform to `frames`: first
    /// learns the z error from them (they rest at a known height), then puts each resting
    /// one on that height along its ray.
    pub(crate) fn merge_platform(&mut self, frames: &mut FrameMerge, seen: &[Sighting]) {
        frames.next_frame();
        let rest = self.layout.layer_z(0);
        let over: Vec<&Sighting> = seen.iter().filter(|s| self.on_platform(s)).collect();
        for s in &over {
            self.vision.learn_rest(s, rest);
        }
        for s in over {
            frames.add(s.id, &self.rest_pose(s, rest));
        }
    }

    /// The pose of a sighted block: on the plane `rest` if it rests there (nothing lies
    /// lower than the surface, so anything under half a block above it), else as detected
    /// with the z error taken out (a block on another).
    pub(crate) fn rest_pose(&self, s: &Sighting, rest: f64) -> Isometry3<f64> {
        if self.vision.corrected(s).translation.z < rest + 0.5 * self.layout.block_size {
            self.vision.on_plane(s, rest)
        } else {
            self.vision.corrected(s)
        }
    }

    /// Whether a sighted block is on the static platform (or overhangs it a little),
    /// resting or low.
    fn on_platform(&self, s: &Sighting) -> bool {
        let p = self.vision.corrected(s).translation.vector;
        let size = self.layout.block_size;
        self.layout.over_static_platform(&p, 0.5 * size)
            && p.z < self.layout.platform_top + 2.0 * size
    }

    /// The seed's sequencing: the best grasp whose descent is clear, or `None` if no block
    /// (other than those in `skip`) has one.
    fn sequence<A: Arm, G, D, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        blocks: &[BlockEstimate],
        skip: &[usize],
    ) -> Result<Option<Choice>, TaskError> {
        let mut phase = self.begin(&robot.clock);
        let q_now = Self::joints(&mut robot.arm)?;
        let choice = Self::compute(&mut phase, || self.choose(&q_now, blocks, skip))?;
        let note = match &choice {
            Some((c, n, free)) => format!(
                "{n} grasps, {free} collision free; yaw {:.0} deg, cost {:.3}{}",
                c.candidate.yaw.to_degrees(),
                c.candidate.cost,
                if c.candidate.narrow {
                    "; fingers narrow"
                } else {
                    ""
                }
            ),
            None if blocks.is_empty() => "no block on the platform".to_string(),
            None => format!("no grasp free among {} blocks", blocks.len()),
        };
        let block = choice.as_ref().map(|(c, ..)| c.candidate.block);
        self.end(&robot.clock, phase, Phase::Sequence, block, note);
        Ok(choice.map(|(c, ..)| c))
    }

    /// Ranks every grasp, then takes the first whose straight descent plans clear. Returns
    /// it with the number of grasps and of collision-free ones. Leaves the chosen block out
    /// of the collision model (the fingers go around it).
    fn choose(
        &mut self,
        q_now: &[f64; ARM_DOF],
        blocks: &[BlockEstimate],
        skip: &[usize],
    ) -> Result<Option<(Choice, usize, usize)>, TaskError> {
        let obstacles: Vec<BlockObstacle> = blocks
            .iter()
            .map(|b| block_obstacle(b.id, &b.pose))
            .collect();
        self.set_obstacles(&obstacles)?;
        let candidates = self.candidates(q_now, blocks, skip)?;
        let free = candidates.iter().filter(|c| c.collision_free()).count();
        for candidate in candidates.iter().filter(|c| c.clear_3d) {
            let Some(estimate) = blocks.iter().find(|b| b.id == candidate.block) else {
                continue;
            };
            let name = block_name(candidate.block);
            self.motion.set_enabled(&name, false)?;
            // A narrow grasp keeps the narrow model until the block is lifted clear.
            self.motion.set_narrow_fingers(candidate.narrow);
            let grasp = self.grasp_pose(estimate, candidate.yaw, candidate.height);
            let line = self.options.line;
            match self
                .motion
                .plan_line(&candidate.q_pregrasp, &grasp, line, "descent")
            {
                Ok(descent) => {
                    let choice = Choice {
                        candidate: *candidate,
                        estimate: *estimate,
                        descent,
                        descent_plan: self.motion.take_plan(),
                        beside: self.beside(estimate, blocks),
                    };
                    return Ok(Some((choice, candidates.len(), free)));
                }
                Err(_) => {
                    self.motion.set_narrow_fingers(false);
                    self.motion.set_enabled(&name, true)?
                }
            }
        }
        Ok(None)
    }

    /// The obstacle names of the blocks whose sides may come within the collision model's
    /// margins of `block`'s: centres closer than a block's diagonal and [`BESIDE`].
    fn beside(&self, block: &BlockEstimate, blocks: &[BlockEstimate]) -> Vec<String> {
        let reach = std::f64::consts::SQRT_2 * self.layout.block_size + BESIDE;
        let centre = block.pose.translation.vector.xy();
        blocks
            .iter()
            .filter(|b| b.id != block.id)
            .filter(|b| (b.pose.translation.vector.xy() - centre).norm() < reach)
            .map(|b| block_name(b.id))
            .collect()
    }

    /// The tool `height` above a block's centre for a grasp at `yaw`.
    fn grasp_pose(&self, block: &BlockEstimate, yaw: f64, height: f64) -> Isometry3<f64> {
        let centre = block.pose.translation.vector;
        top_down(&above(&centre, height), yaw)
    }

    /// Every block's four grasps: IK of the grasp and the pre-grasp above it, the seed's
    /// circle check against the neighbours, the 3-D check of both poses and the line
    /// between, and the seed's cost from `q_now`; ranked best first.
    fn candidates(
        &mut self,
        q_now: &[f64; ARM_DOF],
        blocks: &[BlockEstimate],
        skip: &[usize],
    ) -> Result<Vec<GraspCandidate>, TaskError> {
        let gripper = GripperCircles::panda(self.options.open_width)?;
        let footprints: Vec<(usize, [f64; 2], f64)> = blocks
            .iter()
            .map(|b| {
                let p = b.pose.translation.vector;
                (b.id, [p.x, p.y], face_yaw(&b.pose.rotation))
            })
            .collect();
        self.motion.set_narrow_fingers(false);
        let narrow_width = self.motion.options().narrow_finger_width;
        let narrow_gripper = GripperCircles::panda(narrow_width)?;
        let mut out = Vec::new();
        for block in blocks.iter().filter(|b| !skip.contains(&b.id)) {
            let name = block_name(block.id);
            self.motion.set_enabled(&name, false)?;
            let neighbours = neighbour_circles(&footprints, self.layout.block_size, block.id);
            for yaw in grasp_yaws(&block.pose.rotation) {
                let grips = (&gripper, &narrow_gripper, &neighbours[..]);
                out.extend(self.best_at_yaw(q_now, block, yaw, grips));
            }
            self.motion.set_enabled(&name, true)?;
        }
        rank(&mut out);
        Ok(out)
    }

    /// The best grasp of `block` at `yaw`: the deepest of [`GRASP_RAISES`] whose fingers,
    /// fully open or else narrow, are free by both checks; if none is, the deepest clear in
    /// 3-D, else the deepest.
    fn best_at_yaw(
        &mut self,
        q_now: &[f64; ARM_DOF],
        block: &BlockEstimate,
        yaw: f64,
        (open, narrow, neighbours): (&GripperCircles, &GripperCircles, &[BlockCircle]),
    ) -> Option<GraspCandidate> {
        let mut fallback: Option<GraspCandidate> = None;
        for raise in GRASP_RAISES {
            let height = self.options.grasp_offset + raise;
            let wide = self.candidate(q_now, block, (yaw, height), open, neighbours, false);
            if let Some(c) = wide.filter(GraspCandidate::collision_free) {
                return Some(c);
            }
            // The fingers fully open hit a neighbour: opened only a little wider than the
            // block (its margins for the perception's error), they may fit.
            self.motion.set_narrow_fingers(true);
            let slim = self.candidate(q_now, block, (yaw, height), narrow, neighbours, true);
            self.motion.set_narrow_fingers(false);
            if let Some(c) = slim.filter(GraspCandidate::collision_free) {
                return Some(c);
            }
            // Neither is free by both: the deepest clear in 3-D (its descent is planned and
            // checked again; the seed's circles are coarse), else the deepest at all.
            let clear = |c: &GraspCandidate| c.clear_3d;
            let here = wide.filter(clear).or(slim.filter(clear)).or(wide).or(slim);
            if fallback.is_none_or(|f| !f.clear_3d && here.is_some_and(|h| h.clear_3d)) {
                fallback = here.or(fallback);
            }
        }
        fallback
    }

    /// One grasp of `block` at `yaw` with the model's fingers as they are set: IK of the
    /// grasp and the pre-grasp above it, the circle check against `neighbours`, the 3-D
    /// check of both poses and the line between, the seed's cost from `q_now`.
    fn candidate(
        &mut self,
        q_now: &[f64; ARM_DOF],
        block: &BlockEstimate,
        (yaw, height): (f64, f64),
        gripper: &GripperCircles,
        neighbours: &[BlockCircle],
        narrow: bool,
    ) -> Option<GraspCandidate> {
        let grasp = self.grasp_pose(block, yaw, height);
        let pre = top_down(
            &above(&grasp.translation.vector, self.options.approach_height),
            yaw,
        );
        let q_grasp = self.motion.solve_top_down(&grasp)?;
        let q_pregrasp = self.motion.solve_top_down(&pre)?;
        if largest_step(&q_grasp, &q_pregrasp) > BRANCH_JUMP {
            return None;
        }
        let p = grasp.translation.vector;
        let hits = circle_hits(gripper, p.x, p.y, yaw, neighbours);
        let clear_3d = self.motion.is_free(&q_pregrasp)
            && self.motion.is_free(&q_grasp)
            && self.motion.line_is_free(&q_pregrasp, &q_grasp);
        Some(GraspCandidate {
            block: block.id,
            yaw,
            q_pregrasp,
            q_grasp,
            circle_hits: hits,
            clear_3d,
            cost: sequencing_cost(q_now, &q_grasp, hits == 0 && clear_3d),
            narrow,
            height,
        })
    }

    /// The fingers' opening for the grasp the model is set for.
    fn grasp_opening(&self) -> f64 {
        if self.motion.narrow_fingers() {
            self.motion.options().narrow_finger_width
        } else {
            self.options.open_width
        }
    }

    /// Approach, descend, close and check the width.
    /// `Some` with what is held, or `None` when the width says the fingers missed (the hand
    /// is back above the block, open).
    fn pick<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        choice: Choice,
    ) -> Result<Option<Held>, TaskError> {
        let id = choice.candidate.block;
        let block = Some(id);
        let opening = self.grasp_opening();
        let open = Some(opening);
        self.move_to(
            robot,
            Phase::Approach,
            block,
            &choice.candidate.q_pregrasp,
            open,
        )?;
        let (estimate, descent) = (choice.estimate, choice.descent);
        if let Some(plan) = choice.descent_plan {
            let record = plan.into_record(Phase::Descend, block, robot.clock.now());
            self.log.moves.push(record);
        }
        let phase = self.begin(&robot.clock);
        let note = format!(
            "{:.2} s",
            crate::trajectory::JointTrajectory::duration(&descent)
        );
        Self::run_motion(robot, Box::new(descent), None)?;
        self.end(&robot.clock, phase, Phase::Descend, block, note);
        let width = self.close_on(robot, id)?;
        let q = Self::joints(&mut robot.arm)?;
        let tool = self.motion.tool_pose(&q)?;
        if self.grasp_holds(width) {
            self.lift_ignores = choice.beside;
            let fingers = robot.gripper.state().map_err(device("gripper"))?;
            let seen = Held::new(id, &tool, &estimate.pose);
            let held = seen.centred_by_fingers(&fingers);
            self.event(&robot.clock, held.note(&seen));
            return Ok(Some(held));
        }
        robot.gripper.open(opening).map_err(device("gripper"))?;
        let up = Isometry3::from_parts(
            above(&tool.translation.vector, self.options.approach_height).into(),
            tool.rotation,
        );
        self.line_to(robot, Phase::Retreat, block, &up, self.options.line)?;
        self.motion.set_narrow_fingers(false);
        Ok(None)
    }

    /// Closes on block `id`, logs the attempt, and returns the width.
    pub(crate) fn close_on<A, G: Gripper, D, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        id: usize,
    ) -> Result<f64, TaskError> {
        let phase = self.begin(&robot.clock);
        let width = robot
            .gripper
            .grasp(self.layout.block_size, self.options.grasp_force)
            .map_err(device("gripper"))?
            .width();
        self.log.grasp_attempts += 1;
        let (now, held) = (robot.clock.now(), self.grasp_holds(width));
        self.log.push_grasp(now, id, self.dynamic, width, held);
        let [lo, hi] = self.options.held_width;
        let verdict = if (lo..=hi).contains(&width) {
            "held"
        } else if self.grasp_holds(width) {
            "held off square (the lift checks it)"
        } else {
            "missed"
        };
        let note = format!("width {:.1} mm: {verdict}", 1e3 * width);
        self.end(&robot.clock, phase, Phase::Grasp, Some(id), note);
        Ok(width)
    }
}

/// What the static task knows of the platform's blocks: which it has seen, placed, and how
/// often each grasp failed.
#[derive(Debug, Default)]
struct Books {
    seen: Vec<usize>,
    placed: Vec<usize>,
    failures: Vec<(usize, usize)>,
    /// Each block's estimate so far, how many frames it merges, and the scatter of its
    /// detections (m, per axis).
    known: Vec<(BlockEstimate, f64, Option<f64>)>,
}

/// A block whose new estimate is further than this from its old one (m), and further than
/// its detections' scatter explains, has been moved: its old frames are forgotten.
const MOVED: f64 = 0.006;

impl Books {
    /// This detection's blocks, each merged with the frames of earlier detections while it
    /// has not moved (static blocks stay put, so their estimates sharpen over the phase).
    /// A block has moved when its new estimate differs from its old one by more than the
    /// scatter of the detections explains (3.5 standard errors of the difference).
    fn merge(&mut self, frames: &FrameMerge) -> Vec<BlockEstimate> {
        let mut out = Vec::new();
        for b in frames.estimates() {
            let weight = frames.weight(b.id);
            let spread = frames.spread(b.id);
            let Some((old, w, s)) = self.known.iter_mut().find(|(k, ..)| k.id == b.id) else {
                self.known.push((b, weight, spread));
                out.push(b);
                continue;
            };
            let sigma = spread.into_iter().chain(*s).fold(0.0, f64::max);
            let limit = MOVED.max(3.5 * sigma * (1.0 / *w + 1.0 / weight).sqrt());
            let moved = (old.pose.translation.vector - b.pose.translation.vector).norm();
            if moved > limit {
                (*old, *w, *s) = (b, weight, spread);
            } else {
                let mut m = FrameMerge::default();
                m.add_weighted(b.id, &old.pose, *w);
                m.add_weighted(b.id, &b.pose, weight);
                *old = m.estimates().first().copied().unwrap_or(b);
                *w += weight;
                *s = spread.or(*s);
            }
            out.push(*old);
        }
        out
    }

    /// Whether every block of `frames` is known to within `precision` (m, the standard
    /// error of its position from the scatter of its detections, this detection's frames
    /// and earlier ones together). A block with no scatter known yet is not.
    fn precise(&self, frames: &FrameMerge, precision: f64) -> bool {
        frames.estimates().iter().all(|b| {
            let known = self.known.iter().find(|(k, ..)| k.id == b.id);
            let sigma = frames.spread(b.id).or(known.and_then(|k| k.2));
            let n = frames.weight(b.id) + known.map_or(0.0, |k| k.1);
            sigma.is_some_and(|s| s / n.sqrt() <= precision)
        })
    }

    fn seen(&mut self, blocks: &[BlockEstimate]) {
        for b in blocks {
            if !self.seen.contains(&b.id) {
                self.seen.push(b.id);
            }
        }
    }

    fn tried(&mut self, id: usize, placed: bool) {
        if placed {
            self.placed.push(id);
        } else if let Some((_, n)) = self.failures.iter_mut().find(|(b, _)| *b == id) {
            *n += 1;
        } else {
            self.failures.push((id, 1));
        }
    }

    /// Blocks whose grasp failed `max_attempts` times.
    fn tried_out(&self, max_attempts: usize) -> Vec<usize> {
        self.failures
            .iter()
            .filter(|(_, n)| *n >= max_attempts)
            .map(|(id, _)| *id)
            .collect()
    }

    /// Blocks seen on the platform and neither placed nor given up.
    fn pending(&self, max_attempts: usize) -> Vec<usize> {
        let given_up = self.tried_out(max_attempts);
        self.seen
            .iter()
            .copied()
            .filter(|id| !self.placed.contains(id) && !given_up.contains(id))
            .collect()
    }
}
