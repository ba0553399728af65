//! The simulated Panda: arm links as kinematic position-based bodies that follow the
//! commanded joint trajectory through forward kinematics (as the real arm's joint-position
//! controller does), and two dynamic fingers on prismatic impulse joints whose
//! force-limited position motors squeeze whatever is between them. Nothing is ever attached
//! to a block: a grasp holds by contact and friction alone.

use crate::hardware::{ARM_DOF, COMMAND_PERIOD, CommandMonitor, GripperState, JointState, Reflex};
use crate::scene::{GripperConfig, SceneConfig, Team};
use crate::sim::geometry::{self, LinkShapes};
use crate::sim::{SimError, convert, groups, tag};
use crate::trajectory::{JointTrajectory, SampledTrajectory};
use nalgebra::{Isometry3, IsometryMatrix3, Translation3, Vector3};
use rapier3d_f64::prelude::*;
use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_JERK, PANDA_VELOCITY};
use reach_kinematics::{Chain, ChainData, Link};
use reach_planning::{JointLimits, MotionState, OnlineStatus, OnlineTrajectory};

/// Length of a grasp's slow final approach, per finger (m).
const SLOW_ZONE: f64 = 0.005;
/// Commands past a trajectory's end, holding its last position, before it counts as done:
/// enough for the controller's jerk check to see the arm come to rest.
const HOLD_COMMANDS: f64 = 3.0;
/// The longest braking of [`SimPanda::stop`] (commands).
const MAX_BRAKE_COMMANDS: usize = 5_000;
/// Fraction of the limits a braking stop uses.
const BRAKE_SCALE: f64 = 0.95;

/// A trajectory being followed, and when it started.
#[derive(Debug)]
struct Motion {
    trajectory: Box<dyn JointTrajectory>,
    start: f64,
}

/// An arm link's rigid body and where it sits in the chain.
#[derive(Debug)]
pub(crate) struct LinkBody {
    name: &'static str,
    link: Link,
    pub(crate) body: RigidBodyHandle,
    colliders: Vec<ColliderHandle>,
}

/// One finger: body, pad collider, joint, and the sign of its axis along the hand's y.
#[derive(Debug)]
pub(crate) struct Finger {
    pub(crate) body: RigidBodyHandle,
    collider: ColliderHandle,
    joint: ImpulseJointHandle,
    side: f64,
}

/// The fingers' set points, ramped toward the goal at the finger speed. During a grasp each
/// set point stays at most `squeeze` inside its finger, so a finger stopped by an object
/// presses it with `stiffness * squeeze` while a free finger closes on.
#[derive(Clone, Copy, Debug)]
struct FingerControl {
    set_points: [f64; 2],
    goal: f64,
    /// `Some(force / stiffness)` while grasping.
    squeeze: Option<f64>,
    /// Centre of the band, 5 mm either side, where a grasp's approach slows down (the
    /// expected half width).
    slow_around: f64,
    /// Whether each finger is held up by something.
    blocked: [bool; 2],
}

/// One simulated Panda with its hand.
#[derive(Debug)]
pub(crate) struct SimPanda {
    team: Team,
    chain: Chain,
    data: ChainData,
    pub(crate) links: Vec<LinkBody>,
    pub(crate) fingers: [Finger; 2],
    gripper: GripperConfig,
    start_tolerance: f64,
    /// The controller's checks, and the last accepted command.
    monitor: CommandMonitor,
    motion: Option<Motion>,
    fault: Option<Reflex>,
    /// Reflexes so far.
    reflexes: usize,
    control: FingerControl,
    finger_offsets: [f64; 2],
    finger_rates: [f64; 2],
}

impl SimPanda {
    /// Builds the robot of `team` at `scene.arm.start`, fingers open.
    pub(crate) fn new(
        scene: &SceneConfig,
        team: Team,
        world: &mut PhysicsWorld,
    ) -> Result<Self, SimError> {
        let base = Isometry3::from(Translation3::from(Vector3::from(scene.team(team).base)));
        let chain = reach_kinematics::robots::panda().with_base(base)?;
        let mut data = chain.new_data();
        let q = scene.arm.start;
        chain.update_frames(&q, &mut data)?;
        let ee_from_camera = crate::scene::isometry_from_rows(&scene.camera.ee_from_camera);
        let links = geometry::panda_link_shapes(&ee_from_camera)?
            .into_iter()
            .map(|shapes| build_link(&chain, &data, team, shapes, world))
            .collect::<Result<Vec<_>, _>>()?;
        let hand = links
            .last()
            .map(|l| l.body)
            .ok_or(SimError::Internal("the hand has no body"))?;
        let hand_pose = *world.bodies[hand].position();
        let g = &scene.gripper;
        let [left, right] =
            [1.0, -1.0].map(|side| build_finger(g, team, side, hand, &hand_pose, world));
        let fingers = [left?, right?];
        let travel = g.finger_travel;
        Ok(SimPanda {
            team,
            chain,
            data,
            links,
            fingers,
            gripper: g.clone(),
            start_tolerance: scene.arm.start_tolerance,
            monitor: CommandMonitor::at_rest(q),
            motion: None,
            fault: None,
            reflexes: 0,
            control: FingerControl {
                set_points: [travel; 2],
                goal: travel,
                squeeze: None,
                slow_around: 0.0,
                blocked: [false; 2],
            },
            finger_offsets: [travel; 2],
            finger_rates: [0.0; 2],
        })
    }

    /// The team this robot plays for.
    pub(crate) fn team(&self) -> Team {
        self.team
    }

    /// Commanded (and, the links being kinematic, actual) joint state.
    pub(crate) fn joint_state(&self) -> JointState {
        let (position, velocity, _) = self.monitor.state();
        JointState { position, velocity }
    }

    /// How many times the controller has stopped the arm on a reflex.
    pub(crate) fn reflex_count(&self) -> usize {
        self.reflexes
    }

    /// Whether a trajectory is being followed.
    pub(crate) fn is_moving(&self) -> bool {
        self.motion.is_some()
    }

    /// The fault that stopped the arm, if any, clearing it.
    pub(crate) fn take_fault(&mut self) -> Option<Reflex> {
        self.fault.take()
    }

    /// Starts `trajectory` at `now`, replacing any motion, after checking it starts here.
    pub(crate) fn start(
        &mut self,
        trajectory: Box<dyn JointTrajectory>,
        now: f64,
    ) -> Result<(), SimError> {
        let duration = trajectory.duration();
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(SimError::InvalidArgument {
                what: "trajectory duration",
                value: duration,
            });
        }
        let mut q0 = [0.0; ARM_DOF];
        trajectory.position_into(0.0, &mut q0);
        // A NaN start is as far off as any.
        let (q, _, _) = self.monitor.state();
        let off = |j: usize| (q0[j] - q[j]).abs();
        if let Some(j) = (0..ARM_DOF).find(|&j| off(j).is_nan() || off(j) > self.start_tolerance) {
            return Err(SimError::TrajectoryStart {
                joint: j,
                trajectory: q0[j],
                arm: q[j],
            });
        }
        self.fault = None;
        self.motion = Some(Motion {
            trajectory,
            start: now,
        });
        Ok(())
    }

    /// Stops: a moving arm brakes (jerk-limited, at 95 % of the limits, each joint on
    /// its own, as the robot's own stop does) from its commanded state at `now`, then
    /// holds.
    pub(crate) fn stop(&mut self, now: f64) {
        self.motion = None;
        let (q, v, a) = self.monitor.state();
        if v.iter().chain(&a).all(|x| *x == 0.0) {
            return;
        }
        match brake(q, v, a) {
            Some(trajectory) => {
                self.motion = Some(Motion {
                    trajectory: Box::new(trajectory),
                    start: now,
                });
            }
            // No braking found: the arm halts where it is (as after a reflex).
            None => self.monitor = CommandMonitor::at_rest(q),
        }
    }

    /// Sends the controller its commands up to `t_next` (one per millisecond; `dt`, the
    /// physics step, is a whole number of them) and places the links at the last for the
    /// coming step. A command past a limit stops the arm where it is instead (a reflex).
    pub(crate) fn command_arm(&mut self, t_next: f64, dt: f64, bodies: &mut RigidBodySet) {
        let n = ((dt / COMMAND_PERIOD).round() as usize).max(1);
        for k in 0..n {
            let t = t_next - dt * (n - 1 - k) as f64 / n as f64;
            self.command_once(t);
        }
        self.place_links(bodies);
    }

    /// One command: the trajectory's position at `t` (or the arm's, holding), checked.
    fn command_once(&mut self, t: f64) {
        let (mut q, _, _) = self.monitor.state();
        let mut finished = false;
        if let Some(motion) = &self.motion {
            let elapsed = t - motion.start;
            motion.trajectory.position_into(elapsed, &mut q);
            let end = motion.trajectory.duration() + HOLD_COMMANDS * COMMAND_PERIOD;
            finished = elapsed >= end - 1e-9;
        }
        match self.monitor.command(&q) {
            Ok(()) if finished => self.motion = None,
            Ok(()) => {}
            Err(reflex) => {
                self.fault = Some(reflex);
                self.reflexes += 1;
                self.motion = None;
                let (here, _, _) = self.monitor.state();
                self.monitor = CommandMonitor::at_rest(here);
            }
        }
    }

    /// Sets every link's next kinematic pose from forward kinematics at the set point.
    fn place_links(&mut self, bodies: &mut RigidBodySet) {
        // The set point passed the limit check, so it is finite and the right length.
        let (q, _, _) = self.monitor.state();
        if self.chain.update_frames(&q, &mut self.data).is_err() {
            return;
        }
        for link in &self.links {
            let Ok(pose) = self.chain.link_pose(&link.link, &self.data) else {
                continue;
            };
            if let Some(body) = bodies.get_mut(link.body) {
                let next = convert::pose_from_matrix(&pose);
                body.set_next_kinematic_position(same_hemisphere(next, body.position()));
            }
        }
    }

    /// Sets the fingers' goal: without a force, to the opening `width`; with one, closed
    /// until something stops them, then squeezing it with `force`, slowing down for the last
    /// 5 mm either side of `width` (the expected object width).
    pub(crate) fn command_gripper(
        &mut self,
        width: f64,
        force: Option<f64>,
    ) -> Result<(), SimError> {
        let max_width = 2.0 * self.gripper.finger_travel;
        if !(0.0..=max_width).contains(&width) {
            return Err(SimError::InvalidArgument {
                what: "gripper width",
                value: width,
            });
        }
        let c = &mut self.control;
        c.blocked = [false; 2];
        match force {
            None => {
                c.goal = 0.5 * width;
                c.squeeze = None;
            }
            Some(f) if f.is_finite() && f >= 0.0 => {
                // Held below the motor's limit: a motor pressing at its limit lets the cube slide.
                let squeeze = f.min(0.9 * self.gripper.max_force) / self.gripper.stiffness;
                c.goal = -squeeze;
                c.squeeze = Some(squeeze);
                c.slow_around = 0.5 * width;
            }
            Some(f) => {
                return Err(SimError::InvalidArgument {
                    what: "grasp force",
                    value: f,
                });
            }
        }
        Ok(())
    }

    /// Moves each finger's set point toward the goal at the finger speed (a quarter of it
    /// within 5 mm of a grasp's expected width, for a gentle touch), keeping it within the
    /// squeeze of a finger that is held up.
    pub(crate) fn command_fingers(&mut self, dt: f64, joints: &mut ImpulseJointSet) {
        let (k, d) = (self.gripper.stiffness, self.gripper.damping);
        for i in 0..2 {
            let c = &mut self.control;
            let old = c.set_points[i];
            let slow = c.squeeze.is_some() && (old - c.slow_around).abs() < SLOW_ZONE;
            let step = self.gripper.speed * dt * if slow { 0.25 } else { 1.0 };
            let mut new = if (c.goal - old).abs() <= step {
                c.goal
            } else {
                old + step * (c.goal - old).signum()
            };
            if let Some(squeeze) = c.squeeze {
                let floor = self.finger_offsets[i] - squeeze;
                c.blocked[i] = new < floor;
                new = new.max(floor);
            }
            c.set_points[i] = new;
            if new == old {
                continue;
            }
            if let Some(joint) = joints.get_mut(self.fingers[i].joint, true) {
                joint.data.set_motor_position(JointAxis::LinX, new, k, d);
            }
        }
    }

    /// Reads each finger's offset in the hand frame after a step, and how fast it moves.
    pub(crate) fn measure_fingers(&mut self, dt: f64, bodies: &RigidBodySet) {
        let hand = convert::isometry(bodies[self.hand_body()].position());
        for (i, finger) in self.fingers.iter().enumerate() {
            let f = convert::vector3(bodies[finger.body].translation());
            let local = hand.inverse_transform_point(&f.into());
            let offset = finger.side * local.y;
            self.finger_rates[i] = (offset - self.finger_offsets[i]) / dt;
            self.finger_offsets[i] = offset;
        }
    }

    /// The measured finger positions.
    pub(crate) fn gripper_state(&self) -> GripperState {
        GripperState {
            finger_positions: self.finger_offsets,
        }
    }

    /// Whether each finger has arrived (or is held up by an object) and has stopped.
    pub(crate) fn gripper_settled(&self) -> bool {
        const STILL: f64 = 0.002;
        let c = &self.control;
        (0..2).all(|i| {
            (c.set_points[i] == c.goal || c.blocked[i]) && self.finger_rates[i].abs() < STILL
        })
    }

    /// Longest time for the set points to reach their goal (s).
    pub(crate) fn gripper_travel_time(&self) -> f64 {
        let c = &self.control;
        let far = c
            .set_points
            .iter()
            .map(|p| (c.goal - p).abs())
            .fold(0.0, f64::max);
        // The slow band (10 mm) takes four times as long.
        (far + 6.0 * SLOW_ZONE) / self.gripper.speed
    }

    /// The longest a gripper command waits for the fingers to settle after the set point
    /// arrives (s).
    pub(crate) fn gripper_settle_timeout(&self) -> f64 {
        self.gripper.settle_timeout
    }

    fn hand_body(&self) -> RigidBodyHandle {
        // `new` fails unless the hand (the last link) exists.
        self.links[self.links.len() - 1].body
    }

    /// World pose of the tool point (the end effector) at the set point.
    pub(crate) fn tcp_pose(&self) -> Isometry3<f64> {
        convert::isometry_from_matrix(self.data.tool_pose())
    }

    /// World pose of a named link at the set point.
    pub(crate) fn link_pose(&self, name: &str) -> Option<IsometryMatrix3<f64>> {
        let link = self.chain.link(name)?;
        self.chain.link_pose(link, &self.data).ok()
    }

    /// Every collider of the robot with the name of its part, link 0 excluded (it is bolted
    /// to the table).
    pub(crate) fn moving_colliders(
        &self,
    ) -> impl Iterator<Item = (&'static str, ColliderHandle)> + '_ {
        let links = self
            .links
            .iter()
            .skip(1)
            .flat_map(|l| l.colliders.iter().map(|c| (l.name, *c)));
        let fingers = self
            .fingers
            .iter()
            .zip(["panda_leftfinger", "panda_rightfinger"])
            .map(|(f, n)| (n, f.collider));
        links.chain(fingers)
    }

    /// The two finger pads.
    pub(crate) fn finger_colliders(&self) -> [ColliderHandle; 2] {
        [self.fingers[0].collider, self.fingers[1].collider]
    }
}

/// A jerk-limited stop from the commanded state `(q, v, a)` (finite differences): 1 kHz
/// samples from `q` to rest, or `None` if the online step fails.
fn brake(q: [f64; ARM_DOF], v: [f64; ARM_DOF], a: [f64; ARM_DOF]) -> Option<SampledTrajectory> {
    let scaled = |l: &[f64; ARM_DOF]| l.map(|x| x * BRAKE_SCALE);
    let (vmax, amax, jmax) = (
        scaled(&PANDA_VELOCITY),
        scaled(&PANDA_ACCELERATION),
        scaled(&PANDA_JERK),
    );
    let limits = JointLimits::new(&vmax, &amax, Some(&jmax)).ok()?;
    let mut online = OnlineTrajectory::new(&limits, COMMAND_PERIOD)
        .ok()?
        .unsynchronized();
    // The backward difference lags the velocity by half a period of acceleration.
    let mut state = MotionState::at_rest(&q);
    for j in 0..ARM_DOF {
        state.velocity[j] = (v[j] + 0.5 * a[j] * COMMAND_PERIOD).clamp(-vmax[j], vmax[j]);
        state.acceleration[j] = a[j].clamp(-amax[j], amax[j]);
    }
    // Rest about where a braking at the acceleration limit would end.
    let target_q: Vec<f64> = (0..ARM_DOF)
        .map(|j| q[j] + state.velocity[j] * state.velocity[j].abs() / (2.0 * amax[j]))
        .collect();
    let target = MotionState::at_rest(&target_q);
    let mut next = MotionState::new(ARM_DOF);
    let mut samples = vec![q];
    for _ in 0..MAX_BRAKE_COMMANDS {
        let status = online.step(&state, &target, &mut next).ok()?;
        samples.push(std::array::from_fn(|j| next.position[j]));
        std::mem::swap(&mut state, &mut next);
        if status == OnlineStatus::Reached {
            return SampledTrajectory::new(COMMAND_PERIOD, samples).ok();
        }
    }
    None
}

/// `next` with its quaternion on the same side as `current`'s. A rotation has two
/// quaternions, q and -q; rapier derives a kinematic body's velocity from the quaternion
/// between its poses as given, so a sign flip between two steps reads as a full turn in one
/// step (the hand "spins" at 3000 rad/s for a step and flings the block it holds). A
/// downward tool sits exactly where the conversion from a matrix flips the sign.
fn same_hemisphere(mut next: Pose, current: &Pose) -> Pose {
    if next.rotation.dot(current.rotation) < 0.0 {
        next.rotation = -next.rotation;
    }
    next
}

/// A kinematic body for one link, at its forward-kinematics pose, with its shapes.
fn build_link(
    chain: &Chain,
    data: &ChainData,
    team: Team,
    shapes: LinkShapes,
    world: &mut PhysicsWorld,
) -> Result<LinkBody, SimError> {
    let link = chain
        .link(shapes.link)
        .ok_or(SimError::Internal("a Panda link is missing"))?
        .clone();
    let pose = chain.link_pose(&link, data)?;
    let body = world.insert_body(
        RigidBodyBuilder::kinematic_position_based().pose(convert::pose_from_matrix(&pose)),
    );
    let is_base = shapes.link == "panda_link0";
    let groups = groups::robot(team, !is_base);
    let colliders = shapes
        .shapes
        .iter()
        .map(|shape| {
            let collider = geometry::collider(shape)?
                .collision_groups(groups)
                .friction(1.0)
                .friction_combine_rule(CoefficientCombineRule::Min)
                // Kinematic links must see fixed and kinematic parts to report table contacts.
                .active_collision_types(ActiveCollisionTypes::all())
                .user_data(tag::robot(team));
            Ok(world.insert_collider(collider, Some(body)))
        })
        .collect::<Result<Vec<_>, SimError>>()?;
    Ok(LinkBody {
        name: shapes.link,
        link,
        body,
        colliders,
    })
}

/// A dynamic finger on a prismatic joint of the hand, at its open position.
fn build_finger(
    g: &GripperConfig,
    team: Team,
    side: f64,
    hand: RigidBodyHandle,
    hand_pose: &Pose,
    world: &mut PhysicsWorld,
) -> Result<Finger, SimError> {
    let open = g.finger_travel;
    // The finger's frame sits at the middle of its pad, so the grip's contact forces act
    // near the joint's anchor and barely twist the finger.
    let mid = g.finger_base + 0.5 * g.finger_size[2];
    let local = Pose::from_translation(Vector::new(0.0, side * open, mid));
    let body = world.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(*hand_pose * local)
            .can_sleep(false),
    );
    let pad = geometry::collider(&geometry::finger_pad(g.finger_size, side)?)?
        .mass(g.finger_mass)
        .friction(g.friction)
        .friction_combine_rule(CoefficientCombineRule::Min)
        .collision_groups(groups::robot(team, true))
        .active_collision_types(ActiveCollisionTypes::all())
        .user_data(tag::robot(team));
    let collider = world.insert_collider(pad, Some(body));
    let joint = PrismaticJointBuilder::new(Vector::new(0.0, side, 0.0))
        .local_anchor1(Vector::new(0.0, 0.0, mid))
        .local_anchor2(Vector::ZERO)
        .limits([0.0, g.finger_travel])
        .motor_model(MotorModel::ForceBased)
        .motor_position(open, g.stiffness, g.damping)
        .motor_max_force(g.max_force)
        .contacts_enabled(false);
    let joint = world.insert_impulse_joint(hand, body, joint);
    Ok(Finger {
        body,
        collider,
        joint,
        side,
    })
}
