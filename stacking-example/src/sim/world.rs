//! The rapier world: building it from a scene, stepping it, and the controls behind the
//! simulated hardware.

use crate::hardware::Detection;
use crate::scene::{SceneConfig, Team};
use crate::sim::camera::SimCamera;
use crate::sim::faults::FaultTracker;
use crate::sim::judge::GraspJudge;
use crate::sim::panda::SimPanda;
use crate::sim::truth::ContactTracker;
use crate::sim::{SimError, convert, groups, tag};
use crate::spawn::{BlockId, BlockKind, spawn_blocks};
use crate::trajectory::JointTrajectory;
use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::dynamics::SpringCoefficients;
use rapier3d_f64::prelude::*;
use std::f64::consts::FRAC_PI_2;

/// What a fixed (or turning) part of the world is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PartKind {
    /// A team's table.
    Table(Team),
    /// The platform a team's static blocks start on.
    StaticPlatform(Team),
    /// The platform a team builds its tower on.
    GoalPlatform(Team),
    /// The turntable's disc.
    Turntable,
    /// The column under the turntable.
    TurntableSupport,
    /// The floor under everything.
    Floor,
}

/// A part of the environment and its collider.
#[derive(Debug)]
pub(crate) struct EnvPart {
    pub(crate) kind: PartKind,
}

/// A block in the world.
#[derive(Debug)]
pub(crate) struct SimBlock {
    pub(crate) kind: BlockKind,
    pub(crate) body: RigidBodyHandle,
    pub(crate) collider: ColliderHandle,
}

/// A robot with its camera and its record of contacts with the environment.
#[derive(Debug)]
pub(crate) struct RobotSlot {
    pub(crate) panda: SimPanda,
    pub(crate) camera: SimCamera,
    pub(crate) contacts: ContactTracker,
    pub(crate) faults: FaultTracker,
    /// The judge of its grasps.
    pub(crate) judge: GraspJudge,
}

/// The simulated world: environment, blocks and robots in one rapier world, with time.
pub struct World {
    pub(crate) scene: SceneConfig,
    pub(crate) physics: PhysicsWorld,
    pub(crate) steps: u64,
    pub(crate) parts: Vec<EnvPart>,
    pub(crate) blocks: Vec<SimBlock>,
    pub(crate) robots: Vec<RobotSlot>,
    pub(crate) turntable: RigidBodyHandle,
    /// Tower knocks of the fault cues done so far.
    pub(crate) knocks_done: usize,
    observer: Option<(u64, Observer)>,
}

/// A function [`World::set_observer`] calls as the world steps.
pub type Observer = Box<dyn FnMut(&World) + Send>;

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("time", &self.time())
            .field("blocks", &self.blocks.len())
            .field(
                "robots",
                &self
                    .robots
                    .iter()
                    .map(|r| r.panda.team())
                    .collect::<Vec<_>>(),
            )
            .finish_non_exhaustive()
    }
}

impl World {
    /// Builds the world of `scene`, with the blocks spawned from `seed` (not yet dropped:
    /// step the world to let them fall).
    ///
    /// # Errors
    /// [`SimError::Scene`] if the scene does not validate.
    pub fn new(scene: &SceneConfig, seed: u64) -> Result<World, SimError> {
        scene.validate()?;
        let mut physics = PhysicsWorld::new();
        configure(&mut physics, scene);
        let mut world = World {
            scene: scene.clone(),
            physics,
            steps: 0,
            parts: Vec::new(),
            blocks: Vec::new(),
            robots: Vec::new(),
            turntable: RigidBodyHandle::invalid(),
            knocks_done: 0,
            observer: None,
        };
        world.build_environment();
        for spawn in spawn_blocks(scene, seed) {
            world.add_block(&spawn.pose, spawn.kind);
        }
        let mut teams = scene.robots.clone();
        teams.sort();
        teams.dedup();
        for team in teams {
            let panda = SimPanda::new(scene, team, &mut world.physics)?;
            let camera = SimCamera::new(scene, seed, team);
            world.robots.push(RobotSlot {
                panda,
                camera,
                contacts: ContactTracker::default(),
                faults: FaultTracker::default(),
                judge: GraspJudge::default(),
            });
        }
        Ok(world)
    }

    fn build_environment(&mut self) {
        let s = &self.scene;
        let [tx, ty, tz] = s.table.size;
        let [px, py, ph] = s.platform.size;
        let mut fixed = Vec::new();
        for team in Team::ALL {
            let t = s.team(team);
            let table =
                Isometry3::translation(t.table_center[0], t.table_center[1], t.table_center[2]);
            fixed.push((
                PartKind::Table(team),
                ColliderBuilder::cuboid(0.5 * tx, 0.5 * ty, 0.5 * tz),
                table,
                s.table.friction,
            ));
            for (kind, [x, y]) in [
                (PartKind::StaticPlatform(team), t.static_platform),
                (PartKind::GoalPlatform(team), t.goal_platform),
            ] {
                let pose = Isometry3::translation(x, y, 0.5 * ph);
                fixed.push((
                    kind,
                    ColliderBuilder::cuboid(0.5 * px, 0.5 * py, 0.5 * ph),
                    pose,
                    s.platform.friction,
                ));
            }
        }
        let tt = &s.turntable;
        let column = 0.5 * (tt.top_z - tt.thickness);
        let column_pose = upright_cylinder(tt.center, column);
        fixed.push((
            PartKind::TurntableSupport,
            ColliderBuilder::cylinder(column, tt.support_radius),
            column_pose,
            tt.friction,
        ));
        let floor = Isometry3::translation(0.0, 0.0, s.floor_z - 0.05);
        fixed.push((
            PartKind::Floor,
            ColliderBuilder::cuboid(5.0, 5.0, 0.05),
            floor,
            0.6,
        ));
        for (kind, builder, pose, friction) in fixed {
            let collider = self
                .env_collider(builder, friction)
                .position(convert::pose(&pose));
            self.physics.insert_collider(collider, None);
            self.parts.push(EnvPart { kind });
        }
        self.build_turntable();
    }

    /// The disc: a kinematic body turning about +z at the scene's rate.
    fn build_turntable(&mut self) {
        let tt = self.scene.turntable.clone();
        let centre = Vector::new(tt.center[0], tt.center[1], tt.top_z - 0.5 * tt.thickness);
        let body = RigidBodyBuilder::kinematic_velocity_based()
            .translation(centre)
            .angvel(Vector::new(0.0, 0.0, tt.rate))
            .can_sleep(false);
        let body = self.physics.insert_body(body);
        // Parry's cylinder axis is its local y: turn it onto z.
        let disc = self
            .env_collider(
                ColliderBuilder::cylinder(0.5 * tt.thickness, tt.radius),
                tt.friction,
            )
            .rotation(Vector::new(FRAC_PI_2, 0.0, 0.0));
        self.physics.insert_collider(disc, Some(body));
        self.parts.push(EnvPart {
            kind: PartKind::Turntable,
        });
        self.turntable = body;
    }

    fn env_collider(&self, builder: ColliderBuilder, friction: f64) -> ColliderBuilder {
        builder
            .friction(friction)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(groups::env())
            .user_data(tag::env(self.parts.len()))
    }

    /// Adds a block of `kind` at `pose` (it falls from there when the world steps); returns
    /// its id. For experiments and fault injection; the scene's blocks are spawned by
    /// [`World::new`].
    pub fn add_block(&mut self, pose: &Isometry3<f64>, kind: BlockKind) -> BlockId {
        let b = &self.scene.blocks;
        let id = self.blocks.len();
        let body = self
            .physics
            .insert_body(RigidBodyBuilder::dynamic().pose(convert::pose(pose)));
        let h = 0.5 * b.size;
        let collider = ColliderBuilder::cuboid(h, h, h)
            .mass(b.mass)
            .friction(b.friction)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution(0.0)
            .collision_groups(groups::block())
            .user_data(tag::block(id));
        let collider = self.physics.insert_collider(collider, Some(body));
        self.blocks.push(SimBlock {
            kind,
            body,
            collider,
        });
        id
    }

    /// Applies an impulse (N s, world frame) at a block's centre: a knock, for fault
    /// injection.
    ///
    /// # Errors
    /// [`SimError::UnknownBlock`] or [`SimError::InvalidArgument`] for a non-finite impulse.
    pub fn push_block(&mut self, id: BlockId, impulse: &Vector3<f64>) -> Result<(), SimError> {
        if !impulse.iter().all(|v| v.is_finite()) {
            return Err(SimError::InvalidArgument {
                what: "impulse",
                value: impulse.norm(),
            });
        }
        let block = self.blocks.get(id).ok_or(SimError::UnknownBlock(id))?;
        let body = self
            .physics
            .bodies
            .get_mut(block.body)
            .ok_or(SimError::Internal("block body missing"))?;
        body.apply_impulse(convert::vector(impulse), true);
        Ok(())
    }

    /// Advances the world by one time step: the arms' set points and finger motors first,
    /// then physics, then the measurements.
    pub fn step(&mut self) {
        let dt = self.dt();
        let t_next = (self.steps + 1) as f64 * dt;
        for robot in &mut self.robots {
            robot
                .panda
                .command_arm(t_next, dt, &mut self.physics.bodies);
            robot
                .panda
                .command_fingers(dt, &mut self.physics.impulse_joints);
        }
        self.physics.step();
        self.steps += 1;
        let time = self.time();
        for robot in &mut self.robots {
            robot.panda.measure_fingers(dt, &self.physics.bodies);
            robot
                .contacts
                .update(&robot.panda, &self.physics, &self.parts, time);
        }
        self.judge_grasps();
        // Only a robot missing from the world fails here, and every team stepped is there.
        let _ = self.step_faults();
        self.observe();
    }

    /// Calls `observer` with the world every `period` seconds of simulated time (rounded to
    /// whole steps, at least every step), after the step; `None` removes it. For recording a
    /// run (every body's pose, the joints, the fingers) or for injecting faults on cue.
    ///
    /// ```
    /// use std::sync::{Arc, Mutex};
    /// let mut world = reach_stacking::sim::World::new(&Default::default(), 0)?;
    /// let times = Arc::new(Mutex::new(Vec::new()));
    /// let log = times.clone();
    /// world.set_observer(0.1, Some(Box::new(move |w| log.lock().unwrap().push(w.time()))));
    /// world.run_for(0.5);
    /// assert_eq!(times.lock().unwrap().len(), 5);
    /// # Ok::<(), reach_stacking::sim::SimError>(())
    /// ```
    pub fn set_observer(&mut self, period: f64, observer: Option<Observer>) {
        let every = (period / self.dt()).round();
        let every = if every.is_finite() && every >= 1.0 {
            every as u64
        } else {
            1
        };
        self.observer = observer.map(|f| (every, f));
    }

    fn observe(&mut self) {
        // Taken out for the call, as the observer reads the world it lives in.
        if let Some((every, mut f)) = self.observer.take() {
            if self.steps.is_multiple_of(every) {
                f(self);
            }
            self.observer = Some((every, f));
        }
    }

    /// Steps for `seconds` of simulated time (rounded up to whole steps).
    pub fn run_for(&mut self, seconds: f64) {
        let end = self.time() + seconds;
        while self.time() < end - 1e-9 {
            self.step();
        }
    }

    /// Simulated time since the start (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt()
    }

    /// The time step (s).
    pub fn dt(&self) -> f64 {
        self.scene.physics.dt
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The scene the world was built from.
    pub fn scene(&self) -> &SceneConfig {
        &self.scene
    }

    /// The teams that have a robot, in order.
    pub fn teams(&self) -> Vec<Team> {
        self.robots.iter().map(|r| r.panda.team()).collect()
    }

    pub(crate) fn robot(&self, team: Team) -> Result<&RobotSlot, SimError> {
        self.robots
            .iter()
            .find(|r| r.panda.team() == team)
            .ok_or(SimError::NoRobot { team })
    }

    pub(crate) fn robot_mut(&mut self, team: Team) -> Result<&mut RobotSlot, SimError> {
        self.robots
            .iter_mut()
            .find(|r| r.panda.team() == team)
            .ok_or(SimError::NoRobot { team })
    }

    /// Starts a trajectory on `team`'s arm now.
    pub(crate) fn start_trajectory(
        &mut self,
        team: Team,
        trajectory: Box<dyn JointTrajectory>,
    ) -> Result<(), SimError> {
        let now = self.time();
        self.robot_mut(team)?.panda.start(trajectory, now)
    }

    /// What `team`'s camera sees now.
    pub(crate) fn detect(&mut self, team: Team) -> Result<Vec<Detection>, SimError> {
        let poses: Vec<(BlockId, Isometry3<f64>)> = (0..self.blocks.len())
            .map(|id| {
                (
                    id,
                    convert::isometry(self.physics.bodies[self.blocks[id].body].position()),
                )
            })
            .collect();
        let robot = self.robot_mut(team)?;
        let world_from_ee = robot.panda.tcp_pose();
        let mut seen = robot.camera.detect(&world_from_ee, &poses);
        let eye = robot
            .camera
            .world_from_camera(&world_from_ee)
            .translation
            .vector;
        if robot.camera.occludes() {
            seen.retain(|d| !self.hidden(&eye, d.id));
        }
        Ok(seen)
    }

    /// Whether block `id`'s centre is hidden from a camera at `eye` (world): the first
    /// collider its ray meets is not the block's own. Colliders the eye is inside (the hand
    /// the camera is mounted in) do not hide anything.
    pub fn hidden(&self, eye: &Vector3<f64>, id: BlockId) -> bool {
        let Some(block) = self.blocks.get(id) else {
            return false;
        };
        let Some(body) = self.physics.bodies.get(block.body) else {
            return false;
        };
        let to = convert::vector3(body.translation()) - eye;
        let distance = to.norm();
        if distance < 1e-9 {
            return false;
        }
        let origin = convert::vector(eye);
        let ray = Ray::new(origin, convert::vector(&(to / distance)));
        let outside =
            |_: ColliderHandle, c: &Collider| !c.shape().contains_point(c.position(), origin);
        let filter = QueryFilter::default().predicate(&outside);
        self.physics
            .cast_ray(&ray, distance, true, filter)
            .is_some_and(|(hit, _)| hit != block.collider)
    }
}

/// Gravity along -z and the integration parameters that keep held cubes from slipping and
/// turntable blocks from creeping (DESIGN.md, "Simulation facts").
fn configure(physics: &mut PhysicsWorld, scene: &SceneConfig) {
    let p = &scene.physics;
    physics.gravity = Vector::new(0.0, 0.0, p.gravity);
    let ip = &mut physics.integration_parameters;
    ip.dt = p.dt;
    ip.num_solver_iterations = p.solver_iterations;
    ip.contact_recycling = p.contact_recycling;
    ip.contact_softness = SpringCoefficients::new(p.contact_frequency, p.contact_damping_ratio);
    ip.static_contact_softness =
        SpringCoefficients::new(p.static_contact_frequency, p.contact_damping_ratio);
}

/// Pose of a parry cylinder (axis along its local y) standing on z = 0 with half height `half`.
fn upright_cylinder(center: [f64; 2], half: f64) -> Isometry3<f64> {
    Isometry3::new(
        Vector3::new(center[0], center[1], half),
        Vector3::new(FRAC_PI_2, 0.0, 0.0),
    )
}
