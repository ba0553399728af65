//! The strategy's motion toolbox: top-down IK, the collision model of the world as the
//! strategy believes it, joint-space moves through the hybrid planner, and straight tool
//! lines through `reach-ik`, every one collision-checked and timed at the Panda's limits.
//!
//! The checker is reach-collision's sphere model of the Panda (fingers open, the wrist
//! camera, a held block when there is one) in the world frame, against the fixed layout
//! plus boxes for the blocks the camera saw and the tower the strategy built. All of it is
//! planned from the arm's measured joints; nothing here touches the hardware.

use crate::hardware::ARM_DOF;
use crate::strategy::TaskError;
use crate::strategy::log::{MoveKind, MoveRecord, ObstacleRecord, Phase, pose_array};
use crate::strategy::perception::{tool_yaw, wrap_angle};
use crate::trajectory::{Interpolation, WaypointTrajectory};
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
    self, PANDA_ACCELERATION, PANDA_FINGER_TRAVEL, PANDA_LOWER, PANDA_UPPER, PANDA_VELOCITY,
};
use reach_kinematics::{Chain, ChainData};
use reach_planning::{Hybrid, JointSpace, Path, Planner, Problem, Termination, Trajectory};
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

    /// Whether checks and plans use the narrow fingers.
    pub fn narrow_fingers(&self) -> bool {
        self.narrow_on
    }

    /// The collision model in use.
    fn active(&mut self) -> &mut RobotChecker<SphereChecker> {
        if self.narrow_on {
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
    /// limits (s): the time the planner's straight line would take.
    pub fn travel_time(&self, from: &[f64; ARM_DOF], to: &[f64; ARM_DOF]) -> f64 {
        let (v, a) = self.limits();
        Path::from_waypoints(&[*from, *to])
            .and_then(|path| Trajectory::new(&path, &v, &a))
            .map_or(f64::INFINITY, |t| t.duration())
    }

    /// A timed path keeping the tool on `target(t)` for `t` in `[0, duration]`, from `q0`:
    /// velocity IK (the seed's Eq. 17, through `reach-ik`) at 100 Hz, each waypoint a few
    /// Newton steps of the tool's pose error, the null space pulling the arm towards `q0`'s
    /// posture. Every edge is collision checked.
    ///
    /// # Errors
    /// [`TaskError::Unreachable`] if a waypoint leaves the joint limits, a step would be
    /// faster than the (scaled) joint velocity limits or the tool falls behind its target,
    /// [`TaskError::Blocked`] if an edge collides.
    pub fn follow(
        &mut self,
        q0: &[f64; ARM_DOF],
        target: &dyn Fn(f64) -> Isometry3<f64>,
        duration: f64,
    ) -> Result<WaypointTrajectory, TaskError> {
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
        let trajectory = WaypointTrajectory::new(times, points, Interpolation::Linear)?;
        self.remember(MoveKind::Follow, &trajectory, clock);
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
    /// free, the hybrid planner's detour where it is not), timed at the scaled limits.
    ///
    /// # Errors
    /// [`TaskError::Plan`] if the planner finds no path (or an end is in collision).
    pub fn plan_joint(
        &mut self,
        from: &[f64; ARM_DOF],
        to: &[f64; ARM_DOF],
    ) -> Result<Trajectory, TaskError> {
        let clock = Instant::now();
        let problem = Problem::new(self.space.clone(), from.to_vec(), to.to_vec())?;
        let mut stop = Termination::iterations(self.options.plan_iterations);
        let checker = if self.narrow_on {
            &mut self.narrow
        } else {
            &mut self.checker
        };
        let path = self
            .planner
            .solve(&problem, checker, &mut self.rng, &mut stop)?;
        let (v, a) = self.limits();
        let trajectory = Trajectory::new(&path, &v, &a)?;
        let waypoints = path
            .waypoints()
            .filter_map(|w| <[f64; ARM_DOF]>::try_from(w).ok())
            .collect();
        self.last_plan =
            Some(self.planned(MoveKind::Joint, trajectory.duration(), waypoints, clock));
        Ok(trajectory)
    }

    /// The last motion planned (its query and answer), taken out for the log.
    pub(crate) fn take_plan(&mut self) -> Option<PlannedMove> {
        self.last_plan.take()
    }

    /// Keeps a timed waypoint motion as the last plan.
    fn remember(&mut self, kind: MoveKind, trajectory: &WaypointTrajectory, clock: Instant) {
        use crate::trajectory::JointTrajectory;
        let plan = self.planned(
            kind,
            trajectory.duration(),
            trajectory.points().to_vec(),
            clock,
        );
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
    /// step, a joint jump is an error), every step checked, timed with a trapezoid in tool
    /// distance under `speed` and the scaled joint limits.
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
    ) -> Result<WaypointTrajectory, TaskError> {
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
        let trajectory = time_line(&points, length, speed, &v, &a)?;
        self.remember(MoveKind::Line, &trajectory, clock);
        Ok(trajectory)
    }
}

/// Times waypoints evenly spaced along a tool line of `length` (m): one trapezoid in the
/// line parameter, under the tool's speed and acceleration and each joint's velocity and
/// acceleration limit (the joints' rates along the line taken from the waypoints).
fn time_line(
    points: &[[f64; ARM_DOF]],
    length: f64,
    speed: LineSpeed,
    vmax: &[f64; ARM_DOF],
    amax: &[f64; ARM_DOF],
) -> Result<WaypointTrajectory, crate::trajectory::TrajectoryError> {
    let n = points.len().saturating_sub(1);
    if n == 0 || length <= 0.0 {
        return WaypointTrajectory::new(vec![0.0], points.to_vec(), Interpolation::Linear);
    }
    // Largest |dq_j / ds| over the line, s in [0, 1].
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
            .fold(tool / length, f64::min)
    };
    let profile = Trapezoid::new(bound(vmax, speed.speed), bound(amax, speed.acceleration));
    let times = (0..=n)
        .map(|k| profile.time_at(k as f64 / n as f64))
        .collect::<Vec<_>>();
    WaypointTrajectory::new(times, points.to_vec(), Interpolation::Linear)
}

/// The fastest trapezoid of `s` from 0 to 1 with `|ds/dt| <= v`, `|d2s/dt2| <= a`.
#[derive(Clone, Copy, Debug)]
struct Trapezoid {
    v: f64,
    a: f64,
    /// Length of each ramp in s.
    ramp: f64,
    duration: f64,
}

impl Trapezoid {
    fn new(v: f64, a: f64) -> Self {
        // A unit distance too short to reach v is a triangle with the peak it can reach.
        let v = v.min(a.sqrt());
        let ramp = 0.5 * v * v / a;
        Trapezoid {
            v,
            a,
            ramp,
            duration: 2.0 * v / a + (1.0 - 2.0 * ramp) / v,
        }
    }

    /// The time at which the profile reaches `s`; 0 at 0, strictly increasing.
    fn time_at(&self, s: f64) -> f64 {
        if s <= self.ramp {
            (2.0 * s / self.a).sqrt()
        } else if s <= 1.0 - self.ramp {
            self.v / self.a + (s - self.ramp) / self.v
        } else {
            self.duration - (2.0 * (1.0 - s).max(0.0) / self.a).sqrt()
        }
    }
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
    use crate::trajectory::JointTrajectory;

    #[test]
    fn a_trapezoid_starts_at_zero_and_ends_at_its_duration() {
        for (v, a) in [(0.5, 4.0), (10.0, 1.0), (0.1, 100.0)] {
            let t = Trapezoid::new(v, a);
            assert_eq!(t.time_at(0.0), 0.0);
            assert!((t.time_at(1.0) - t.duration).abs() < 1e-12);
            let mut last = 0.0;
            for k in 1..=100 {
                let now = t.time_at(k as f64 / 100.0);
                assert!(now > last);
                // No stretch of s faster than the peak.
                assert!(0.01 / (now - last) <= t.v * (1.0 + 1e-9));
                last = now;
            }
        }
    }

    #[test]
    fn a_timed_line_respects_the_joint_velocity_limits() {
        let a = robots::PANDA_NEUTRAL;
        let mut b = a;
        b[1] += 0.4;
        b[3] += 0.3;
        let points: Vec<[f64; 7]> = (0..=20)
            .map(|k| {
                let s = k as f64 / 20.0;
                std::array::from_fn(|j| a[j] + s * (b[j] - a[j]))
            })
            .collect();
        let fast = LineSpeed {
            speed: 50.0,
            acceleration: 500.0,
        };
        let t = time_line(&points, 0.1, fast, &PANDA_VELOCITY, &PANDA_ACCELERATION).unwrap();
        let (mut q0, mut q1) = ([0.0; 7], [0.0; 7]);
        let dt = 0.002;
        let mut time = 0.0;
        while time < t.duration() {
            t.position_into(time, &mut q0);
            t.position_into(time + dt, &mut q1);
            for j in 0..7 {
                assert!((q1[j] - q0[j]).abs() / dt <= PANDA_VELOCITY[j] * 1.0001);
            }
            time += dt;
        }
    }
}
