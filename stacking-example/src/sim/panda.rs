//! The simulated Panda: arm links as kinematic position-based bodies that follow the
//! commanded joint trajectory through forward kinematics (as the real arm's joint-position
//! controller does), and two dynamic fingers on prismatic impulse joints whose
//! force-limited position motors squeeze whatever is between them. Nothing is ever attached
//! to a block: a grasp holds by contact and friction alone.

use crate::hardware::{ARM_DOF, GripperState, JointState};
use crate::scene::{GripperConfig, SceneConfig, Team};
use crate::sim::geometry::{self, LinkShapes};
use crate::sim::{SimError, convert, groups, tag};
use crate::trajectory::JointTrajectory;
use nalgebra::{Isometry3, IsometryMatrix3, Translation3, Vector3};
use rapier3d_f64::prelude::*;
use reach_kinematics::robots::{PANDA_LOWER, PANDA_UPPER, PANDA_VELOCITY};
use reach_kinematics::{Chain, ChainData, Link};

/// Length of a grasp's slow final approach, per finger (m).
const SLOW_ZONE: f64 = 0.005;

/// Why the simulated controller stopped the arm (Franka calls these reflexes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArmFault {
    /// A commanded position beyond a joint limit.
    PositionLimit {
        /// Joint index, 0 to 6.
        joint: usize,
        /// The commanded position (rad).
        position: f64,
    },
    /// A commanded velocity above a joint's limit.
    VelocityLimit {
        /// Joint index, 0 to 6.
        joint: usize,
        /// The commanded velocity (rad/s).
        velocity: f64,
    },
}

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
    velocity_tolerance: f64,
    q: [f64; ARM_DOF],
    qd: [f64; ARM_DOF],
    motion: Option<Motion>,
    fault: Option<ArmFault>,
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
            velocity_tolerance: scene.arm.velocity_tolerance,
            q,
            qd: [0.0; ARM_DOF],
            motion: None,
            fault: None,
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
        JointState {
            position: self.q,
            velocity: self.qd,
        }
    }

    /// Whether a trajectory is being followed.
    pub(crate) fn is_moving(&self) -> bool {
        self.motion.is_some()
    }

    /// The fault that stopped the arm, if any, clearing it.
    pub(crate) fn take_fault(&mut self) -> Option<ArmFault> {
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
        let off = |j: usize| (q0[j] - self.q[j]).abs();
        if let Some(j) = (0..ARM_DOF).find(|&j| off(j).is_nan() || off(j) > self.start_tolerance) {
            return Err(SimError::TrajectoryStart {
                joint: j,
                trajectory: q0[j],
                arm: self.q[j],
            });
        }
        self.fault = None;
        self.motion = Some(Motion {
            trajectory,
            start: now,
        });
        Ok(())
    }

    /// Stops where the arm is.
    pub(crate) fn stop(&mut self) {
        self.motion = None;
        self.qd = [0.0; ARM_DOF];
    }

    /// Advances the arm's set point to `t_next` and places the links there for the coming
    /// step; a commanded limit violation stops the arm instead (a reflex).
    pub(crate) fn command_arm(&mut self, t_next: f64, dt: f64, bodies: &mut RigidBodySet) {
        let Some(motion) = &self.motion else {
            self.qd = [0.0; ARM_DOF];
            return;
        };
        let elapsed = t_next - motion.start;
        let mut q = [0.0; ARM_DOF];
        motion.trajectory.position_into(elapsed, &mut q);
        let finished = elapsed >= motion.trajectory.duration();
        if let Some(fault) = self.check_limits(&q, dt) {
            self.fault = Some(fault);
            self.stop();
            return;
        }
        for ((qd, new), old) in self.qd.iter_mut().zip(q).zip(self.q) {
            *qd = (new - old) / dt;
        }
        self.q = q;
        if finished {
            self.motion = None;
        }
        self.place_links(bodies);
    }

    fn check_limits(&self, q: &[f64; ARM_DOF], dt: f64) -> Option<ArmFault> {
        const SLACK: f64 = 1e-6;
        for j in 0..ARM_DOF {
            if !(q[j] >= PANDA_LOWER[j] - SLACK && q[j] <= PANDA_UPPER[j] + SLACK) {
                return Some(ArmFault::PositionLimit {
                    joint: j,
                    position: q[j],
                });
            }
            let velocity = (q[j] - self.q[j]) / dt;
            if velocity.abs() > PANDA_VELOCITY[j] * (1.0 + self.velocity_tolerance) {
                return Some(ArmFault::VelocityLimit { joint: j, velocity });
            }
        }
        None
    }

    /// Sets every link's next kinematic pose from forward kinematics at the set point.
    fn place_links(&mut self, bodies: &mut RigidBodySet) {
        // The set point passed the limit check, so it is finite and the right length.
        if self.chain.update_frames(&self.q, &mut self.data).is_err() {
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
