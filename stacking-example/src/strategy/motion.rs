//! The strategy's motion toolbox: top-down IK, the collision model of the world as the
//! strategy believes it, joint-space moves through the hybrid planner, and straight tool
//! lines through `reach-ik`, every one collision-checked and timed at the Panda's limits.
//!
//! The checker is reach-collision's sphere model of the Panda (fingers open, the wrist
//! camera, a held block when there is one) in the world frame, against the fixed layout
//! plus boxes for the blocks the camera saw and the tower the strategy built. All of it is
//! planned from the arm's measured joints; nothing here touches the hardware.

use crate::hardware::{ARM_DOF, COMMAND_PERIOD, CommandMonitor};
use crate::strategy::TaskError;
use crate::strategy::log::{MoveKind, MoveRecord, ObstacleRecord, Phase, pose_array};
use crate::strategy::perception::{tool_yaw, wrap_angle};
use crate::trajectory::{JointTrajectory, SampledTrajectory};
use nalgebra::{Isometry3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_collision::panda::{self, PandaGeometryOptions};
use reach_collision::{Primitive, RobotChecker, Scene, Shape, SphereChecker, SphereOptions};
use reach_ik::{
    CartesianOptions, LevenbergMarquardt, PandaIk, PandaSolutions, ReferenceConfiguration,
    VelocityIk, VelocityMethod, VelocityTarget, cartesian_path, pose_error,
};
use reach_kinematics::robots::{
    self, PANDA_ACCELERATION, PANDA_FINGER_TRAVEL, PANDA_JERK, PANDA_LOWER, PANDA_UPPER,
    PANDA_VELOCITY,
};
use reach_kinematics::{Chain, ChainData};
use reach_planning::{
    Hybrid, JointLimits, JointSpace, Path, Planner, Problem, SmoothTrajectory,
    StateValidityChecker, Termination, TimingOptions, Trajectory,
};
use std::f64::consts::FRAC_PI_4;
use std::sync::Arc;
use std::time::Instant;

/// Name of the held block's body in the collision model.
const HELD: &str = "held_block";
/// Largest joint step between two checked states of an edge (rad).
const CHECK_STEP: f64 = 0.01;
/// How far joint 7 may be moved from its natural value to find a top-down solution (rad).
const Q7_SEARCH: [f64; 9] = [0.0, 0.15, -0.15, 0.3, -0.3, 0.5, -0.5, 0.8, -0.8];
/// Time step of a followed tool path (s): the waypoints of [`Motion::follow`].
const FOLLOW_DT: f64 = 0.01;
/// Newton steps of the velocity IK per waypoint of a followed path.
const FOLLOW_ITERATIONS: usize = 3;
/// Largest tracking error a followed path may keep (m, rad).
const FOLLOW_TOLERANCE: f64 = 1e-4;

/// Padding of the narrow model's spheres (m).
const NARROW_PADDING: f64 = 0.001;
/// How far the closed model's cover spheres may reach beyond its shapes (m): a push slides
/// the closed fingers past a neighbour a centimetre away.
const CLOSED_OVERSHOOT: f64 = 0.002;
/// Factor on the limits of each retiming after a trajectory failed the controller's
/// checks (never seen so far: the timing verifies its own samples).
const RETIME_FACTOR: f64 = 0.8;
/// Retimings before a move is given up.
const RETIMES: usize = 3;
/// Fraction of the Panda's acceleration and jerk limits a followed path's smoothing aims at.
const FOLLOW_LIMIT_SHARE: f64 = 0.5;
/// Shortest smoothing window of a followed path (s): its waypoints' spacing.
const FOLLOW_MIN_WINDOW: f64 = 0.01;
/// Samples between the collision checks of a smoothed followed path.
const FOLLOW_CHECK_EVERY: usize = 10;

/// Speeds, margins and budgets of the motions.
#[derive(Clone, Debug, PartialEq)]
pub struct MotionOptions {
    /// Fraction of the Panda's joint velocity limits joint-space moves use.
    pub velocity_scale: f64,
    /// Fraction of the Panda's joint acceleration limits joint-space moves use.
    pub acceleration_scale: f64,
    /// Added to every sphere of the robot's collision model (m).
    pub padding: f64,
    /// Added to each half extent of a block's collision box (m).
    pub block_margin: f64,
    /// Iterations the hybrid planner may spend on one move.
    pub plan_iterations: u64,
    /// Seed of the planner's random numbers (the same seed, the same plans).
    pub seed: u64,
    /// Opening of the fingers of the second collision model, for grasps between close
    /// neighbours ([`Motion::set_narrow_fingers`]; m).
    pub narrow_finger_width: f64,
}

impl Default for MotionOptions {
    fn default() -> Self {
        MotionOptions {
            velocity_scale: 1.0,
            acceleration_scale: 1.0,
            padding: 0.005,
            block_margin: 0.003,
            plan_iterations: 20_000,
            seed: 0,
            narrow_finger_width: 0.058,
        }
    }
}

/// Speed and acceleration of a straight tool line (m/s, m/s^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSpeed {
    /// Top tool speed.
    pub speed: f64,
    /// Tool acceleration and deceleration.
    pub acceleration: f64,
}

/// A block the collision model treats as an obstacle (world frame).
#[derive(Clone, Debug, PartialEq)]
pub struct BlockObstacle {
    /// Name in the collision scene (`block_3`, `tower_0`).
    pub name: String,
    /// Pose of the block's centre.
    pub pose: Isometry3<f64>,
}

/// IK, collision model, planner and timing for one Panda.
#[derive(Debug)]
pub struct Motion {
    chain: Arc<Chain>,
    data: ChainData,
    analytic: PandaIk,
    solutions: PandaSolutions,
    lm: LevenbergMarquardt,
    velocity: VelocityIk,
    checker: RobotChecker<SphereChecker>,
    /// The same robot with its fingers opened only to `narrow_finger_width`.
    narrow: RobotChecker<SphereChecker>,
    /// Whether checks and plans use `narrow`.
    narrow_on: bool,
    /// The robot with its fingers closed, finely covered, while a push with the closed
    /// gripper is planned and run ([`Motion::set_closed_fingers`]); checks and plans use it
    /// while it is there.
    closed: Option<RobotChecker<SphereChecker>>,
    /// The camera on the hand, for rebuilding `narrow`'s fingers.
    ee_from_camera: Isometry3<f64>,
    fixed: Scene,
    planner: Hybrid,
    rng: ChaCha8Rng,
    space: JointSpace,
    block_size: f64,
    options: MotionOptions,
    /// The held block's box in the hand frame, for the log.
    held_box: Option<ObstacleRecord>,
    /// The query and answer of the last motion planned, until the log takes it.
    last_plan: Option<PlannedMove>,
}

/// A planned motion's query and answer, waiting for the log to say when it ran
/// ([`PlannedMove::into_record`]).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PlannedMove {
    kind: MoveKind,
    duration: f64,
    plan_ms: f64,
    waypoints: Vec<[f64; ARM_DOF]>,
    obstacles: Vec<ObstacleRecord>,
    attached: Option<ObstacleRecord>,
}

impl PlannedMove {
    /// The log's record of the motion, run in `phase` from match time `start_time`.
    pub(crate) fn into_record(
        self,
        phase: Phase,
        block: Option<usize>,
        start_time: f64,
    ) -> MoveRecord {
        let first = self.waypoints.first().copied().unwrap_or_default();
        let last = self.waypoints.last().copied().unwrap_or(first);
        MoveRecord {
            phase,
            block,
            kind: self.kind,
            start_time,
            duration: self.duration,
            plan_ms: self.plan_ms,
            start: first,
            goal: last,
            waypoints: self.waypoints,
            obstacles: self.obstacles,
            attached: self.attached,
        }
    }
}

impl Motion {
    /// The toolbox of a Panda at `world_from_base` among `fixed` obstacles (world frame),
    /// its camera at `ee_from_camera`, for blocks of edge `block_size`.
    ///
    /// # Errors
    /// [`TaskError`] if the chain, geometry or planner cannot be built.
    pub fn new(
        world_from_base: &Isometry3<f64>,
        fixed: Scene,
        ee_from_camera: &Isometry3<f64>,
        block_size: f64,
        options: MotionOptions,
    ) -> Result<Motion, TaskError> {
        let chain = Arc::new(robots::panda().with_base(*world_from_base)?);
        let geometry = panda::geometry(&PandaGeometryOptions {
            finger_width: 2.0 * PANDA_FINGER_TRAVEL,
            ee_from_camera: Some(*ee_from_camera),
        })?;
        let spheres = SphereOptions {
            padding: options.padding,
            ..Default::default()
        };
        let narrow_geometry = panda::geometry(&PandaGeometryOptions {
            finger_width: options
                .narrow_finger_width
                .clamp(0.0, 2.0 * PANDA_FINGER_TRAVEL),
            ee_from_camera: Some(*ee_from_camera),
        })?;
        // The narrow model is for the last centimetres around a block between close
        // neighbours: its spheres padded less (the descent is a checked straight line).
        let narrow_spheres = SphereOptions {
            padding: options.padding.min(NARROW_PADDING),
            ..spheres.clone()
        };
        let narrow = RobotChecker::<SphereChecker>::new(
            (*chain).clone(),
            narrow_geometry,
            fixed.clone(),
            narrow_spheres,
        )?;
        let checker =
            RobotChecker::<SphereChecker>::new((*chain).clone(), geometry, fixed.clone(), spheres)?;
        Ok(Motion {
            data: chain.new_data(),
            analytic: PandaIk::new(chain.clone())?,
            solutions: PandaSolutions::new(),
            lm: LevenbergMarquardt::new(chain.clone()),
            velocity: VelocityIk::new(chain.clone()),
            checker,
            narrow,
            narrow_on: false,
            closed: None,
            ee_from_camera: *ee_from_camera,
            fixed,
            planner: Hybrid::default(),
            rng: ChaCha8Rng::seed_from_u64(options.seed),
            space: JointSpace::new(PANDA_LOWER.to_vec(), PANDA_UPPER.to_vec())?,
            block_size,
            options,
            chain,
            held_box: None,
            last_plan: None,
        })
    }

    /// Checks and plans with the fingers opened only to the options'
    /// `narrow_finger_width` (`true`) or fully (`false`, the default): a grasp between
    /// close neighbours opens the fingers no wider than the block and its margins.
    pub fn set_narrow_fingers(&mut self, on: bool) {
        self.narrow_on = on;
    }

    /// Checks and plans with the fingers closed (`true`: a push with the closed gripper,
    /// its fingers side by side a pad of twice their thickness) or as before (`false`).
    /// The closed model is built from the current obstacles (those left out stay out) with
    /// a finer sphere cover than the others (reaching 2 mm past the shapes), since a push slides
    /// the pad past a neighbour millimetres away.
    ///
    /// # Errors
    /// [`TaskError::Collision`] if the model cannot be built.
    pub fn set_closed_fingers(&mut self, on: bool) -> Result<(), TaskError> {
        if !on {
            self.closed = None;
            return Ok(());
        }
        let geometry = panda::geometry(&PandaGeometryOptions {
            finger_width: 0.0,
            ee_from_camera: Some(self.ee_from_camera),
        })?;
        let options = SphereOptions {
            padding: self.options.padding.min(NARROW_PADDING),
            overshoot: CLOSED_OVERSHOOT,
            ..Default::default()
        };
        let scene = self.checker.scene().clone();
        let mut closed =
            RobotChecker::<SphereChecker>::new((*self.chain).clone(), geometry, scene, options)?;
        let names: Vec<String> = closed
            .scene()
            .objects()
            .iter()
            .map(|o| o.name.clone())
            .collect();
        for name in names {
            closed.set_object_enabled(&name, self.checker.object_enabled(&name)?)?;
        }
        self.closed = Some(closed);
        Ok(())
    }

    /// Whether checks and plans use the narrow fingers.
    pub fn narrow_fingers(&self) -> bool {
        self.narrow_on
    }

    /// The collision model in use.
    fn active(&mut self) -> &mut RobotChecker<SphereChecker> {
        if let Some(closed) = self.closed.as_mut() {
            closed
        } else if self.narrow_on {
            &mut self.narrow
        } else {
            &mut self.checker
        }
    }

    /// The options.
    pub fn options(&self) -> &MotionOptions {
        &self.options
    }

    /// World pose of the tool at `q`.
    ///
    /// # Errors
    /// [`TaskError::Kinematics`] for a `q` with a NaN.
    pub fn tool_pose(&mut self, q: &[f64; ARM_DOF]) -> Result<Isometry3<f64>, TaskError> {
        Ok(self.chain.forward_kinematics(q, &mut self.data)?)
    }

    /// Joints putting the tool at `target` (a top-down pose, see
    /// [`crate::strategy::perception::top_down`]) in the arm's natural posture for it:
    /// shoulder turned towards the target, elbow up, joints 3 and 5 near zero, joint 7 at
    /// the value that makes the yaw (moved a little if the limits need it). `None` if the
    /// target is out of reach.
    pub fn solve_top_down(&mut self, target: &Isometry3<f64>) -> Option<[f64; ARM_DOF]> {
        let local = self
            .chain
            .base()
            .inverse_transform_point(&target.translation.vector.into());
        let q1 = local.y.atan2(local.x);
        // With joints 3 and 5 at zero, joints 1 and 7 both turn the downward tool about z.
        let natural = wrap_angle(FRAC_PI_4 + q1 - tool_yaw(target));
        for offset in Q7_SEARCH {
            let q7 = natural + offset;
            if !(PANDA_LOWER[6]..=PANDA_UPPER[6]).contains(&q7) {
                continue;
            }
            let seed = [q1, 0.2, 0.0, -2.0, 0.0, 2.2, q7];
            if self
                .analytic
                .solve_q7(target, q7, Some(&seed), &mut self.solutions)
                .is_err()
            {
                continue;
            }
            let chain = &self.chain;
            self.solutions.retain(|q| chain.within_limits(q));
            if let Some(q) = self.solutions.first() {
                return Some(*q);
            }
        }
        None
    }

    /// Joints putting the tool at `target` (any orientation) nearest `reference` (L2):
    /// the closed-form solutions over a sweep of joint 7 around the reference's, within the
    /// limits and collision free. `None` if none is.
    pub fn solve_near(
        &mut self,
        target: &Isometry3<f64>,
        reference: &[f64; ARM_DOF],
    ) -> Option<[f64; ARM_DOF]> {
        let mut best: Option<(f64, [f64; ARM_DOF])> = None;
        for k in 0..=40 {
            let step = (k as f64 / 2.0).ceil() * if k % 2 == 0 { 1.0 } else { -1.0 };
            let q7 = reference[6] + 0.05 * step;
            if !(PANDA_LOWER[6]..=PANDA_UPPER[6]).contains(&q7) {
                continue;
            }
            if self
                .analytic
                .solve_q7(target, q7, Some(reference), &mut self.solutions)
                .is_err()
            {
                continue;
            }
            let found: Vec<[f64; ARM_DOF]> = self.solutions.as_slice().to_vec();
            for q in found {
                if !self.chain.within_limits(&q) || !self.active().is_free(&q) {
                    continue;
                }
                let d = largest_step(&q, reference) + 0.1 * l2(&q, reference);
                if best.as_ref().is_none_or(|(b, _)| d < *b) {
                    best = Some((d, q));
                }
            }
        }
        best.map(|(_, q)| q)
    }

    /// How long the straight joint-space move from `from` to `to` takes at the scaled
    /// limits (s): the velocity-and-acceleration trapezoid, plus the jerk limits' cost on a
    /// straight segment (`a / j`, the largest over the joints: 2 ms on a Panda), which is
    /// what [`plan_joint`](Self::plan_joint) takes on a straight line.
    pub fn travel_time(&self, from: &[f64; ARM_DOF], to: &[f64; ARM_DOF]) -> f64 {
        let (v, a) = self.limits();
        let jerk_cost = (0..ARM_DOF)
            .map(|j| a[j] / PANDA_JERK[j])
            .fold(0.0, f64::max);
        Path::from_waypoints(&[*from, *to])
            .and_then(|path| Trajectory::new(&path, &v, &a))
            .map_or(f64::INFINITY, |t| t.duration() + jerk_cost)
    }

    /// A timed path keeping the tool on `target(t)` for `t` in `[0, duration]`, from `q0`
    /// at rest: velocity IK (the seed's Eq. 17, through `reach-ik`) at 100 Hz, each waypoint
    /// a few Newton steps of the tool's pose error, the null space pulling the arm towards
    /// `q0`'s posture; then smoothed for the controller (see [`smooth_follow`]: it starts
    /// and ends at rest, within the acceleration and jerk limits, a few milliseconds behind
    /// the waypoints). Every edge of both is collision checked.
    ///
    /// # Errors
    /// [`TaskError::Unreachable`] if a waypoint leaves the joint limits, a step would be
    /// faster than the (scaled) joint velocity limits or the tool falls behind its target,
    /// or the smoothed path fails the controller's checks,
    /// [`TaskError::Blocked`] if an edge collides.
    pub fn follow(
        &mut self,
        q0: &[f64; ARM_DOF],
        target: &dyn Fn(f64) -> Isometry3<f64>,
        duration: f64,
    ) -> Result<SampledTrajectory, TaskError> {
        let clock = Instant::now();
        let steps = (duration / FOLLOW_DT).ceil().max(1.0) as usize;
        let mut posture = ReferenceConfiguration::new(&self.chain, q0, 0.05)?;
        let (mut times, mut points) = (vec![0.0], vec![*q0]);
        let mut q = *q0;
        let mut dq = [0.0; ARM_DOF];
        for k in 1..=steps {
            let t = (k as f64 * FOLLOW_DT).min(duration);
            let goal = target(t);
            for _ in 0..FOLLOW_ITERATIONS {
                let here = self.tool_pose(&q)?;
                let e = pose_error(&here, &goal);
                let twist =
                    VelocityTarget::new(e.fixed_rows::<3>(0).into(), e.fixed_rows::<3>(3).into());
                self.velocity.solve_with_task(
                    &q,
                    &twist,
                    VelocityMethod::PseudoInverse,
                    &mut posture,
                    &mut dq,
                )?;
                for (qi, d) in q.iter_mut().zip(dq) {
                    *qi += d;
                }
            }
            let e = pose_error(&self.tool_pose(&q)?, &goal);
            if !self.chain.within_limits(&q) || e.norm() > FOLLOW_TOLERANCE {
                return Err(TaskError::Unreachable {
                    what: "followed path",
                });
            }
            let last = &points[points.len() - 1];
            if !self.line_is_free(last, &q) {
                return Err(TaskError::Blocked { what: "followed" });
            }
            // The controller stops an arm commanded past a joint's velocity limit: a path
            // that would is no path (the caller may take it slower).
            let dt = t - times[times.len() - 1];
            let (v, _) = self.limits();
            if (0..ARM_DOF).any(|j| (q[j] - last[j]).abs() > v[j] * dt) {
                return Err(TaskError::Unreachable {
                    what: "followed path within the joint velocity limits",
                });
            }
            times.push(t);
            points.push(q);
        }
        let trajectory = smooth_follow(&times, &points)?;
        let samples = trajectory.samples();
        let mut k = 0;
        while k + 1 < samples.len() {
            let next = (k + FOLLOW_CHECK_EVERY).min(samples.len() - 1);
            if !self.line_is_free(&samples[k], &samples[next]) {
                return Err(TaskError::Blocked { what: "followed" });
            }
            k = next;
        }
        if CommandMonitor::at_rest(*q0).verify(&trajectory).is_err() {
            return Err(TaskError::Unreachable {
                what: "followed path within the joint velocity, acceleration and jerk limits",
            });
        }
        self.remember(MoveKind::Follow, trajectory.duration(), points, clock);
        Ok(trajectory)
    }

    /// Replaces the block obstacles: the fixed layout plus a box for each of `blocks`
    /// (grown by the options' margin). Every object is enabled afterwards.
    ///
    /// # Errors
    /// [`TaskError::Collision`] for a non-finite pose or a duplicate name.
    pub fn set_blocks(&mut self, blocks: &[BlockObstacle]) -> Result<(), TaskError> {
        self.set_moving_blocks(blocks, &[], 0.0)
    }

    /// [`set_blocks`](Self::set_blocks) with `still` blocks and `moving` ones, the moving
    /// ones' boxes grown by `extra` more (m) for their motion during a move.
    ///
    /// # Errors
    /// As [`set_blocks`](Self::set_blocks).
    pub fn set_moving_blocks(
        &mut self,
        still: &[BlockObstacle],
        moving: &[BlockObstacle],
        extra: f64,
    ) -> Result<(), TaskError> {
        let mut scene = self.fixed.clone();
        let half = 0.5 * self.block_size + self.options.block_margin;
        let grown = half + extra.max(0.0);
        let boxes = still
            .iter()
            .map(|b| (b, half))
            .chain(moving.iter().map(|b| (b, grown)));
        for (b, h) in boxes {
            scene.add(&b.name, Primitive::new(Shape::cuboid([h; 3])?, b.pose))?;
        }
        self.narrow.set_scene(scene.clone())?;
        if let Some(closed) = self.closed.as_mut() {
            closed.set_scene(scene.clone())?;
        }
        self.checker.set_scene(scene)?;
        Ok(())
    }

    /// Includes or leaves out one obstacle (the block about to be grasped, the tower's top
    /// while a block is set on it).
    ///
    /// # Errors
    /// [`TaskError::Collision`] if there is no such obstacle.
    pub fn set_enabled(&mut self, name: &str, enabled: bool) -> Result<(), TaskError> {
        self.narrow.set_object_enabled(name, enabled)?;
        if let Some(closed) = self.closed.as_mut() {
            closed.set_object_enabled(name, enabled)?;
        }
        Ok(self.checker.set_object_enabled(name, enabled)?)
    }

    /// Whether the scene has an obstacle of this name.
    pub fn has_obstacle(&self, name: &str) -> bool {
        self.checker.scene().object(name).is_some()
    }

    /// Puts the held block on the robot: a box of `half_extents` at `tool_from_box`,
    /// replacing the one held before, if any.
    ///
    /// # Errors
    /// [`TaskError::Collision`] for a bad pose or size.
    pub fn attach_block(
        &mut self,
        tool_from_box: &Isometry3<f64>,
        half_extents: [f64; 3],
    ) -> Result<(), TaskError> {
        self.detach_block()?;
        let hand_from_tool = Isometry3::translation(0.0, 0.0, robots::PANDA_TCP_OFFSET);
        let hand_from_box = hand_from_tool * tool_from_box;
        let block = Primitive::new(Shape::cuboid(half_extents)?, hand_from_box);
        self.narrow
            .attach(HELD, "panda_hand", vec![block.clone()], &[])?;
        self.checker.attach(HELD, "panda_hand", vec![block], &[])?;
        self.held_box = Some(ObstacleRecord {
            name: HELD.to_string(),
            pose: pose_array(&hand_from_box),
            half_extents,
        });
        Ok(())
    }

    /// Removes the held block from the robot, if there is one.
    ///
    /// # Errors
    /// [`TaskError::Collision`] if the backend cannot be rebuilt.
    pub fn detach_block(&mut self) -> Result<(), TaskError> {
        if self.checker.geometry().body(HELD).is_some() {
            self.checker.detach(HELD)?;
        }
        if self.narrow.geometry().body(HELD).is_some() {
            self.narrow.detach(HELD)?;
        }
        self.held_box = None;
        Ok(())
    }

    /// Whether `q` is collision free in the current model.
    pub fn is_free(&mut self, q: &[f64; ARM_DOF]) -> bool {
        self.active().is_free(q)
    }

    /// Whether the joint-space line `from -> to` is free, checked at states at most 0.01 rad
    /// apart.
    pub fn line_is_free(&mut self, from: &[f64], to: &[f64]) -> bool {
        let longest = from
            .iter()
            .zip(to)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let states = (longest / CHECK_STEP).ceil().max(1.0) as usize;
        self.active().edge_is_free(from, to, states)
    }

    /// A collision-free joint-space move from `from` to `to` (straight where the line is
    /// free, the hybrid planner's detour where it is not), timed at the scaled limits:
    /// time-optimal along the path, blended through its waypoints (each blend checked at
    /// the planning resolution) and jerk-limited, checked as the arm's controller will.
    ///
    /// # Errors
    /// [`TaskError::Plan`] if the planner finds no path (or an end is in collision).
    pub fn plan_joint(
        &mut self,
        from: &[f64; ARM_DOF],
        to: &[f64; ARM_DOF],
    ) -> Result<SmoothTrajectory, TaskError> {
        let clock = Instant::now();
        let problem = Problem::new(self.space.clone(), from.to_vec(), to.to_vec())?;
        let mut stop = Termination::iterations(self.options.plan_iterations);
        let checker = if let Some(closed) = self.closed.as_mut() {
            closed
        } else if self.narrow_on {
            &mut self.narrow
        } else {
            &mut self.checker
        };
        let path = self
            .planner
            .solve(&problem, checker, &mut self.rng, &mut stop)?;
        let (v, a) = self.limits();
        let trajectory = self.time_path(&path, from, &v, &a, "joint move")?;
        let waypoints = path
            .waypoints()
            .filter_map(|w| <[f64; ARM_DOF]>::try_from(w).ok())
            .collect();
        self.last_plan =
            Some(self.planned(MoveKind::Joint, trajectory.duration(), waypoints, clock));
        Ok(trajectory)
    }

    /// Times `path` (starting at `from`, at rest) at velocity and acceleration limits `v`
    /// and `a` and the Panda's jerk limits, blends checked by the active model; retimed
    /// slower if the controller's checks would refuse it.
    fn time_path(
        &mut self,
        path: &Path,
        from: &[f64; ARM_DOF],
        v: &[f64; ARM_DOF],
        a: &[f64; ARM_DOF],
        what: &'static str,
    ) -> Result<SmoothTrajectory, TaskError> {
        let options = TimingOptions {
            resolution: CHECK_STEP,
            ..TimingOptions::default()
        };
        let monitor = CommandMonitor::at_rest(*from);
        let mut scale = 1.0;
        for _ in 0..=RETIMES {
            let limits = JointLimits::new(
                &v.map(|x| x * scale),
                &a.map(|x| x * scale),
                Some(&PANDA_JERK.map(|x| x * scale)),
            )?;
            let checker: &mut dyn StateValidityChecker = self.active();
            let trajectory = SmoothTrajectory::plan(path, &limits, &options, checker)?;
            if monitor.verify(&trajectory).is_ok() {
                return Ok(trajectory);
            }
            scale *= RETIME_FACTOR;
        }
        Err(TaskError::Unreachable { what })
    }

    /// The last motion planned (its query and answer), taken out for the log.
    pub(crate) fn take_plan(&mut self) -> Option<PlannedMove> {
        self.last_plan.take()
    }

    /// Keeps a timed waypoint motion as the last plan.
    fn remember(
        &mut self,
        kind: MoveKind,
        duration: f64,
        waypoints: Vec<[f64; ARM_DOF]>,
        clock: Instant,
    ) {
        let plan = self.planned(kind, duration, waypoints, clock);
        self.last_plan = Some(plan);
    }

    fn planned(
        &self,
        kind: MoveKind,
        duration: f64,
        waypoints: Vec<[f64; ARM_DOF]>,
        clock: Instant,
    ) -> PlannedMove {
        PlannedMove {
            kind,
            duration,
            plan_ms: 1e3 * clock.elapsed().as_secs_f64(),
            waypoints,
            obstacles: self.block_records(),
            attached: self.held_box.clone(),
        }
    }

    /// The block boxes the checker checks against: the scene's objects, the fixed layout
    /// and any left out of the check aside.
    fn block_records(&self) -> Vec<ObstacleRecord> {
        self.checker
            .scene()
            .objects()
            .iter()
            .filter(|o| self.fixed.object(&o.name).is_none())
            .filter(|o| self.checker.object_enabled(&o.name).unwrap_or(false))
            .filter_map(|o| match &o.primitive.shape {
                Shape::Cuboid { half_extents } => Some(ObstacleRecord {
                    name: o.name.clone(),
                    pose: pose_array(&o.primitive.pose),
                    half_extents: (*half_extents).into(),
                }),
                _ => None,
            })
            .collect()
    }

    fn limits(&self) -> ([f64; ARM_DOF], [f64; ARM_DOF]) {
        let o = &self.options;
        (
            PANDA_VELOCITY.map(|v| v * o.velocity_scale),
            PANDA_ACCELERATION.map(|a| a * o.acceleration_scale),
        )
    }

    /// The tool along a straight line from its pose at `from` to `target` (IK step by
    /// step, a joint jump is an error), every step checked; the joints follow a natural
    /// cubic spline through the steps (continuous in acceleration), timed by a time-optimal
    /// jerk-limited profile of the line parameter under `speed` and the scaled joint
    /// limits, sampled at the controller's period and checked as the controller will.
    ///
    /// # Errors
    /// [`TaskError::Ik`] if a step has no solution or the arm would jump,
    /// [`TaskError::Blocked`] if a step collides.
    pub fn plan_line(
        &mut self,
        from: &[f64; ARM_DOF],
        target: &Isometry3<f64>,
        speed: LineSpeed,
        what: &'static str,
    ) -> Result<SampledTrajectory, TaskError> {
        let clock = Instant::now();
        let start = self.tool_pose(from)?;
        let length = (target.translation.vector - start.translation.vector).norm();
        let options = CartesianOptions {
            max_step: 0.01,
            ..Default::default()
        };
        let path = cartesian_path(&mut self.lm, from, target, &options)?;
        let points: Vec<[f64; ARM_DOF]> = path
            .iter()
            .filter_map(|w| <[f64; ARM_DOF]>::try_from(w).ok())
            .collect();
        for pair in points.windows(2) {
            if !self.line_is_free(&pair[0], &pair[1]) {
                return Err(TaskError::Blocked { what });
            }
        }
        let (v, a) = self.limits();
        let spline = Spline::through(&points);
        let monitor = CommandMonitor::at_rest(*from);
        let mut scale = 1.0;
        for _ in 0..=RETIMES {
            let trajectory = time_line(&points, &spline, length, speed, &v, &a, scale)?;
            let samples = trajectory.samples();
            let mut free = true;
            let mut k = 0;
            while free && k + 1 < samples.len() {
                let next = (k + FOLLOW_CHECK_EVERY).min(samples.len() - 1);
                free = self.line_is_free(&samples[k], &samples[next]);
                k = next;
            }
            if !free {
                return Err(TaskError::Blocked { what });
            }
            if monitor.verify(&trajectory).is_ok() {
                self.remember(MoveKind::Line, trajectory.duration(), points, clock);
                return Ok(trajectory);
            }
            scale *= RETIME_FACTOR;
        }
        Err(TaskError::Unreachable { what })
    }
}

/// A natural cubic spline of the joints through `n + 1` points at `s = k / n`: continuous
/// in its second derivative, zero at the ends.
#[derive(Clone, Debug)]
struct Spline {
    points: Vec<[f64; ARM_DOF]>,
    /// Second derivatives at the points.
    m: Vec<[f64; ARM_DOF]>,
}

impl Spline {
    fn through(points: &[[f64; ARM_DOF]]) -> Spline {
        let n = points.len().saturating_sub(1);
        let mut m = vec![[0.0; ARM_DOF]; points.len()];
        if n >= 2 {
            // M[k-1] + 4 M[k] + M[k+1] = 6 n^2 (y[k+1] - 2 y[k] + y[k-1]), M[0] = M[n] = 0:
            // the Thomas algorithm over the inner points.
            let h2 = 6.0 * (n * n) as f64;
            let mut c = vec![0.0; n];
            let mut d = vec![[0.0; ARM_DOF]; n];
            for k in 1..n {
                let denominator = 4.0 - if k > 1 { c[k - 1] } else { 0.0 };
                c[k] = 1.0 / denominator;
                for j in 0..ARM_DOF {
                    let rhs = h2 * (points[k + 1][j] - 2.0 * points[k][j] + points[k - 1][j]);
                    let before = if k > 1 { d[k - 1][j] } else { 0.0 };
                    d[k][j] = (rhs - before) / denominator;
                }
            }
            for k in (1..n).rev() {
                for j in 0..ARM_DOF {
                    m[k][j] = d[k][j] - c[k] * m[k + 1][j];
                }
            }
        }
        Spline {
            points: points.to_vec(),
            m,
        }
    }

    /// The joints at `s` in [0, 1].
    fn at(&self, s: f64) -> [f64; ARM_DOF] {
        let n = self.points.len().saturating_sub(1);
        if n == 0 {
            return self.points.first().copied().unwrap_or([0.0; ARM_DOF]);
        }
        let h = 1.0 / n as f64;
        let x = (s.clamp(0.0, 1.0) * n as f64).min(n as f64);
        let k = (x.floor() as usize).min(n - 1);
        let u = (x - k as f64) * h;
        let (y0, y1, m0, m1) = (
            &self.points[k],
            &self.points[k + 1],
            &self.m[k],
            &self.m[k + 1],
        );
        std::array::from_fn(|j| {
            let b = (y1[j] - y0[j]) / h - h * (2.0 * m0[j] + m1[j]) / 6.0;
            y0[j] + b * u + 0.5 * m0[j] * u * u + (m1[j] - m0[j]) / (6.0 * h) * u * u * u
        })
    }
}

/// Times a tool line of `length` (m) through `points` (evenly spaced along it, joined by
/// `spline`): the time-optimal jerk-limited profile of the line parameter `s` from 0 to 1
/// under the tool's speed and acceleration and each joint's velocity, acceleration and jerk
/// limits (the joints' rates along the line taken from the points), all scaled by `scale`;
/// sampled at the controller's period.
fn time_line(
    points: &[[f64; ARM_DOF]],
    spline: &Spline,
    length: f64,
    speed: LineSpeed,
    vmax: &[f64; ARM_DOF],
    amax: &[f64; ARM_DOF],
    scale: f64,
) -> Result<SampledTrajectory, TaskError> {
    let n = points.len().saturating_sub(1);
    if n == 0 || length <= 0.0 {
        return Ok(SampledTrajectory::new(COMMAND_PERIOD, points.to_vec())?);
    }
    // Largest |dq_j / ds| over the line.
    let mut rate = [0.0f64; ARM_DOF];
    for pair in points.windows(2) {
        for j in 0..ARM_DOF {
            rate[j] = rate[j].max((pair[1][j] - pair[0][j]).abs() * n as f64);
        }
    }
    let bound = |limit: &[f64; ARM_DOF], tool: f64| {
        (0..ARM_DOF)
            .filter(|&j| rate[j] > 0.0)
            .map(|j| limit[j] / rate[j])
            .fold(tool, f64::min)
            * scale
    };
    let v = bound(vmax, speed.speed / length);
    let a = bound(amax, speed.acceleration / length);
    // The jerk at half the joints' limits: the spline's curvature adds to it.
    let j = bound(&PANDA_JERK.map(|x| 0.5 * x), f64::INFINITY);
    let limits = JointLimits::new(&[v], &[a], Some(&[j]))?;
    let unit = Path::from_waypoints(&[[0.0], [1.0]])?;
    let profile = SmoothTrajectory::plan(
        &unit,
        &limits,
        &TimingOptions::default(),
        &mut |_: &[f64]| true,
    )?;
    let steps = (profile.duration() / COMMAND_PERIOD).ceil() as usize;
    let samples = (0..=steps)
        .map(|k| spline.at(profile.path_parameter(k as f64 * COMMAND_PERIOD)))
        .collect();
    Ok(SampledTrajectory::new(COMMAND_PERIOD, samples)?)
}

/// Smooths a followed path (`points` at `times`, from rest at the first) for the
/// controller: positions at every command period along the waypoints' lines, held at the
/// first before and at the last after, then twice averaged over a causal window `w`. The
/// averages keep the arm on the waypoints' path (to `a w^2` where it curves), make it
/// continuous in acceleration with a jerk of at most the largest change of velocity over
/// `w^2`, and lag it by `w`; `w` (10 ms or more) is the shortest that keeps the start from
/// rest, the end at rest and every corner within half the acceleration and jerk limits.
///
/// # Errors
/// [`TaskError::Trajectory`] for empty or non-finite input.
pub fn smooth_follow(
    times: &[f64],
    points: &[[f64; ARM_DOF]],
) -> Result<SampledTrajectory, TaskError> {
    let (Some(&first), Some(&last), Some(&end)) = (points.first(), points.last(), times.last())
    else {
        return Ok(SampledTrajectory::new(COMMAND_PERIOD, vec![])?);
    };
    // The largest change of velocity at a waypoint, at rest before and after.
    let mut jump = [0.0f64; ARM_DOF];
    let mut before = [0.0; ARM_DOF];
    for i in 0..points.len() {
        let after: [f64; ARM_DOF] = match (points.get(i + 1), times.get(i + 1)) {
            (Some(b), Some(tb)) => {
                std::array::from_fn(|j| (b[j] - points[i][j]) / (tb - times[i]).max(1e-9))
            }
            _ => [0.0; ARM_DOF],
        };
        for j in 0..ARM_DOF {
            jump[j] = jump[j].max((after[j] - before[j]).abs());
        }
        before = after;
    }
    let w = (0..ARM_DOF)
        .map(|j| {
            let by_acceleration = jump[j] / (FOLLOW_LIMIT_SHARE * PANDA_ACCELERATION[j]);
            let by_jerk = (jump[j] / (FOLLOW_LIMIT_SHARE * PANDA_JERK[j])).sqrt();
            by_acceleration.max(by_jerk)
        })
        .fold(FOLLOW_MIN_WINDOW, f64::max);
    let m = (w / COMMAND_PERIOD).ceil() as usize;
    let n = (end / COMMAND_PERIOD).ceil() as usize + 2 * m;
    let raw: Vec<[f64; ARM_DOF]> = (0..=n)
        .map(|k| {
            let t = k as f64 * COMMAND_PERIOD;
            let seg = times.partition_point(|&s| s <= t).saturating_sub(1);
            match (points.get(seg + 1), times.get(seg + 1)) {
                (Some(b), Some(&tb)) => {
                    let (a, ta) = (&points[seg], times[seg]);
                    let f = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
                    std::array::from_fn(|j| a[j] + (b[j] - a[j]) * f)
                }
                _ => last,
            }
        })
        .collect();
    let once = causal_average(&raw, first, m);
    let twice = causal_average(&once, first, m);
    Ok(SampledTrajectory::new(COMMAND_PERIOD, twice)?)
}

/// The mean of each sample with the `m - 1` before it (`rest` before the first).
fn causal_average(x: &[[f64; ARM_DOF]], rest: [f64; ARM_DOF], m: usize) -> Vec<[f64; ARM_DOF]> {
    let m = m.max(1);
    let mut sum = rest.map(|r| r * m as f64);
    let mut out = Vec::with_capacity(x.len());
    for (k, q) in x.iter().enumerate() {
        let gone = if k >= m { x[k - m] } else { rest };
        for j in 0..ARM_DOF {
            sum[j] += q[j] - gone[j];
        }
        out.push(sum.map(|s| s / m as f64));
    }
    out
}

/// How far each joint moves from `a` to `b`, at most (rad).
pub fn largest_step(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The Euclidean distance between two joint vectors.
pub fn l2(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// A point `dz` above `p`.
pub fn above(p: &Vector3<f64>, dz: f64) -> Vector3<f64> {
    p + Vector3::z() * dz
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closed_fingers_pass_a_block_the_open_ones_hit() {
        let camera = panda::sim_ee_from_camera();
        let base = Isometry3::identity();
        let options = MotionOptions::default();
        let mut motion = Motion::new(&base, Scene::new(), &camera, 0.0508, options).unwrap();
        let tool = crate::strategy::perception::top_down(&Vector3::new(0.5, 0.0, 0.3), 0.0);
        let q = motion.solve_top_down(&tool).unwrap();
        // The fingers spread along world y (the tool's y at yaw 0). A block 7 cm to the
        // side, its top 8 mm above the tool point (under the hand): its inner face 4.2 cm
        // from the centre line, inside the open fingers' 6 cm, outside the closed ones' 2.
        let block = |name: &str, y: f64| BlockObstacle {
            name: name.to_string(),
            pose: Isometry3::translation(0.5, y, 0.3 - 0.02),
        };
        motion.set_blocks(&[block("beside", 0.07)]).unwrap();
        assert!(!motion.is_free(&q));
        motion.set_closed_fingers(true).unwrap();
        assert!(motion.is_free(&q));
        // The closed model follows the obstacles set while it is on ...
        motion.set_blocks(&[block("under", 0.0)]).unwrap();
        assert!(!motion.is_free(&q));
        motion.set_enabled("under", false).unwrap();
        assert!(motion.is_free(&q));
        // ... and keeps those left out when it is built.
        motion.set_closed_fingers(false).unwrap();
        motion.set_closed_fingers(true).unwrap();
        assert!(motion.is_free(&q));
        // Off again, the open fingers are back.
        motion.set_closed_fingers(false).unwrap();
        motion.set_blocks(&[block("beside", 0.07)]).unwrap();
        assert!(!motion.is_free(&q));
    }

    #[test]
    fn a_smoothed_follow_starts_and_ends_at_rest_within_the_limits() {
        // The tool moving off at 0.3 rad/s on joint 7 at once (the turntable), for 0.5 s.
        let q0 = robots::PANDA_NEUTRAL;
        let times: Vec<f64> = (0..=50).map(|k| k as f64 * 0.01).collect();
        let points: Vec<[f64; 7]> = times
            .iter()
            .map(|t| {
                let mut q = q0;
                q[6] += 0.3 * t;
                q[1] += 0.05 * t * t;
                q
            })
            .collect();
        let t = smooth_follow(&times, &points).unwrap();
        assert!(CommandMonitor::at_rest(q0).verify(&t).is_ok());
        let s = t.samples();
        assert_eq!(s[0], q0);
        let end = s[s.len() - 1];
        for j in 0..7 {
            assert!((end[j] - points[50][j]).abs() < 1e-9);
        }
        // The start's 0.3 rad/s step at half joint 7's 20 rad/s^2 sets the window: 30 ms,
        // the lag of the two averages on the way (15 ms each).
        let mut q = [0.0; 7];
        t.position_into(0.3, &mut q);
        let lag = points[30][6] - q[6];
        assert!((lag - 0.3 * 0.03).abs() < 0.3 * 0.002, "lag {lag}");
    }

    #[test]
    fn the_line_spline_passes_its_points_continuous_in_acceleration() {
        let a = robots::PANDA_NEUTRAL;
        let points: Vec<[f64; 7]> = (0..=10)
            .map(|k| {
                let s = k as f64 / 10.0;
                std::array::from_fn(|j| a[j] + 0.4 * s + 0.1 * (j as f64) * s * s * s)
            })
            .collect();
        let spline = Spline::through(&points);
        for (k, p) in points.iter().enumerate() {
            let q = spline.at(k as f64 / 10.0);
            for j in 0..7 {
                assert!((q[j] - p[j]).abs() < 1e-12);
            }
        }
        // Second differences either side of a knot agree (no acceleration step).
        let h = 1e-4;
        let second = |s: f64| {
            let (a, b, c) = (spline.at(s - h), spline.at(s), spline.at(s + h));
            (a[6] - 2.0 * b[6] + c[6]) / (h * h)
        };
        assert!((second(0.5 - 2.0 * h) - second(0.5 + 2.0 * h)).abs() < 1e-2);
        // A timed line runs within the controller's limits once retimed as plan_line does
        // (the spline's curvature adds to the joints' acceleration), tool speed kept.
        let slow = LineSpeed {
            speed: 0.1,
            acceleration: 1.0,
        };
        let monitor = CommandMonitor::at_rest(points[0]);
        let t = (0..=RETIMES)
            .map(|k| RETIME_FACTOR.powi(k as i32))
            .map(|scale| {
                time_line(
                    &points,
                    &spline,
                    0.1,
                    slow,
                    &PANDA_VELOCITY,
                    &PANDA_ACCELERATION,
                    scale,
                )
                .unwrap()
            })
            .find(|t| monitor.verify(t).is_ok())
            .expect("a timing the controller takes");
        // 0.1 m at 0.1 m/s and 1 m/s^2: at least the trapezoid's 1.1 s.
        assert!(t.duration() >= 1.1 - 1e-9, "{}", t.duration());
    }
}
