//! Ground truth: where every block is, what it rests on, the towers and their scores, and
//! the robots' contacts with the environment. Success is judged from these, never from what
//! a strategy believes.

use crate::hardware::{GripperState, JointState};
use crate::scene::Team;
use crate::sim::panda::SimPanda;
use crate::sim::world::{EnvPart, PartKind, World};
use crate::sim::{SimError, convert, tag};
use crate::spawn::{BlockId, BlockKind};
use nalgebra::{Isometry3, Vector3};
use rapier3d_f64::prelude::*;

/// A block's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockState {
    /// Its id.
    pub id: BlockId,
    /// Static (whose) or dynamic.
    pub kind: BlockKind,
    /// Pose of its centre (world frame).
    pub pose: Isometry3<f64>,
    /// Velocity of its centre (m/s).
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity (rad/s).
    pub angular_velocity: Vector3<f64>,
}

impl BlockState {
    /// Whether a face points up (within 10 degrees).
    pub fn upright(&self) -> bool {
        let r = self.pose.rotation.to_rotation_matrix();
        let m = r.matrix();
        (0..3).map(|j| m[(2, j)].abs()).fold(0.0, f64::max) > 10f64.to_radians().cos()
    }

    /// Height of the block's lowest and highest points, for a cube of edge `size`.
    fn z_extent(&self, size: f64) -> (f64, f64) {
        let r = self.pose.rotation.to_rotation_matrix();
        let m = r.matrix();
        let reach = 0.5 * size * (0..3).map(|j| m[(2, j)].abs()).sum::<f64>();
        let z = self.pose.translation.z;
        (z - reach, z + reach)
    }
}

/// What a block rests on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Support {
    /// A fixed or turning part of the world.
    Part(PartKind),
    /// Another block.
    Block(BlockId),
    /// Nothing (it is falling, held, or tipped against something).
    Nothing,
}

/// One block of a tower.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TowerBlock {
    /// The block.
    pub id: BlockId,
    /// Static or dynamic.
    pub kind: BlockKind,
    /// 1 for a block on the platform, 2 for one on such a block, and so on.
    pub layer: usize,
    /// Height of its centre above the platform's top (mm), the score's Altitude.
    pub altitude_mm: f64,
    /// Whether a face points up.
    pub upright: bool,
}

/// The blocks a team's goal platform supports, and the score they make.
#[derive(Clone, Debug, PartialEq)]
pub struct Tower {
    /// The team.
    pub team: Team,
    /// Its blocks, by layer.
    pub blocks: Vec<TowerBlock>,
    /// Height of the highest point above the platform (m).
    pub height: f64,
    /// Sum of Value x Altitude (Value 1 static, 2 dynamic; Altitude in mm).
    pub score: f64,
}

impl Tower {
    /// Number of static and of dynamic blocks in the tower.
    pub fn counts(&self) -> (usize, usize) {
        let dynamic = self
            .blocks
            .iter()
            .filter(|b| b.kind == BlockKind::Dynamic)
            .count();
        (self.blocks.len() - dynamic, dynamic)
    }
}

/// One robot's pose and readings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotState {
    /// The arm's joints.
    pub joints: JointState,
    /// The fingers.
    pub gripper: GripperState,
    /// World pose of the end effector (tool point).
    pub world_from_ee: Isometry3<f64>,
    /// World pose of the camera.
    pub world_from_camera: Isometry3<f64>,
}

/// A robot part touching the environment: the start of one env collision.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvContact {
    /// When it began (s).
    pub time: f64,
    /// The robot's part (a link or finger name).
    pub robot_part: &'static str,
    /// What it touched.
    pub part: PartKind,
}

/// The contacts of one robot with the environment, to count each as it begins.
#[derive(Debug, Default)]
pub(crate) struct ContactTracker {
    touching: Vec<(ColliderHandle, ColliderHandle)>,
    events: Vec<EnvContact>,
}

/// Vertical distance within which a block counts as resting on a surface (m).
const REST_TOLERANCE: f64 = 0.004;
/// Vertical speed below which a block counts as resting (m/s); horizontal motion is
/// allowed, as a block riding the turntable rests on it.
const REST_SPEED: f64 = 0.02;

impl ContactTracker {
    /// Records the robot's contacts after a step; a pair that was not touching before is a
    /// new env collision.
    pub(crate) fn update(
        &mut self,
        panda: &SimPanda,
        physics: &PhysicsWorld,
        parts: &[EnvPart],
        time: f64,
    ) {
        let mut now = Vec::new();
        for (name, collider) in panda.moving_colliders() {
            for pair in physics.narrow_phase.contact_pairs_with(collider) {
                let other = if pair.collider1 == collider {
                    pair.collider2
                } else {
                    pair.collider1
                };
                let Some(index) = physics
                    .colliders
                    .get(other)
                    .and_then(|c| tag::as_env(c.user_data))
                else {
                    continue;
                };
                if !penetrating(pair) {
                    continue;
                }
                if !self.touching.contains(&(collider, other)) {
                    let part = parts[index].kind;
                    self.events.push(EnvContact {
                        time,
                        robot_part: name,
                        part,
                    });
                }
                now.push((collider, other));
            }
        }
        self.touching = now;
    }

    /// Every env collision so far.
    pub(crate) fn events(&self) -> &[EnvContact] {
        &self.events
    }
}

/// Distance within which two colliders touch (m).
const TOUCH: f64 = 5e-4;

fn touching(pair: &ContactPair) -> bool {
    pair.manifolds()
        .iter()
        .any(|m| m.points.iter().any(|p| p.dist < TOUCH))
}

fn penetrating(pair: &ContactPair) -> bool {
    pair.manifolds()
        .iter()
        .any(|m| m.points.iter().any(|p| p.dist < 0.0))
}

impl World {
    /// Every block's state, by id.
    pub fn blocks(&self) -> Vec<BlockState> {
        (0..self.blocks.len())
            .filter_map(|id| self.block(id))
            .collect()
    }

    /// One block's state.
    pub fn block(&self, id: BlockId) -> Option<BlockState> {
        let block = self.blocks.get(id)?;
        let body = self.physics.bodies.get(block.body)?;
        Some(BlockState {
            id,
            kind: block.kind,
            pose: convert::isometry(body.position()),
            linear_velocity: convert::vector3(body.linvel()),
            angular_velocity: convert::vector3(body.angvel()),
        })
    }

    /// What block `id` rests on: the first surface whose top is at the block's bottom
    /// (within 4 mm) under its centre, provided the block is not moving up or down and no
    /// finger touches it.
    pub fn support(&self, id: BlockId) -> Option<Support> {
        let block = self.block(id)?;
        if block.linear_velocity.z.abs() > REST_SPEED || self.is_held(id) {
            return Some(Support::Nothing);
        }
        let size = self.scene.blocks.size;
        let (bottom, _) = block.z_extent(size);
        let c = block.pose.translation.vector;
        if let Some(kind) = self.part_under(c.x, c.y, bottom) {
            return Some(Support::Part(kind));
        }
        let under = self.blocks().into_iter().find(|other| {
            let (_, top) = other.z_extent(size);
            let d = other.pose.translation.vector - c;
            other.id != id && (top - bottom).abs() < REST_TOLERANCE && d.xy().norm() < 0.75 * size
        });
        Some(under.map_or(Support::Nothing, |b| Support::Block(b.id)))
    }

    /// The part whose top is at height `z` (within the tolerance) under the point (x, y).
    fn part_under(&self, x: f64, y: f64, z: f64) -> Option<PartKind> {
        let s = &self.scene;
        let near = |top: f64| (z - top).abs() < REST_TOLERANCE;
        let in_box = |cx: f64, cy: f64, sx: f64, sy: f64| {
            (x - cx).abs() <= 0.5 * sx && (y - cy).abs() <= 0.5 * sy
        };
        let [px, py, ph] = s.platform.size;
        for team in Team::ALL {
            let t = s.team(team);
            let [sx, sy] = t.static_platform;
            let [gx, gy] = t.goal_platform;
            if near(ph) && in_box(sx, sy, px, py) {
                return Some(PartKind::StaticPlatform(team));
            }
            if near(ph) && in_box(gx, gy, px, py) {
                return Some(PartKind::GoalPlatform(team));
            }
            let top = t.table_center[2] + 0.5 * s.table.size[2];
            if near(top)
                && in_box(
                    t.table_center[0],
                    t.table_center[1],
                    s.table.size[0],
                    s.table.size[1],
                )
            {
                return Some(PartKind::Table(team));
            }
        }
        let tt = &s.turntable;
        let r = ((x - tt.center[0]).powi(2) + (y - tt.center[1]).powi(2)).sqrt();
        if near(tt.top_z) && r <= tt.radius {
            return Some(PartKind::Turntable);
        }
        near(s.floor_z).then_some(PartKind::Floor)
    }

    /// Whether a finger of any robot touches block `id` (a contact point within half a
    /// millimetre: rapier keeps points of pairs merely near each other, up to its
    /// prediction distance, among the "active" ones).
    pub fn is_held(&self, id: BlockId) -> bool {
        let Some(block) = self.blocks.get(id) else {
            return false;
        };
        self.robots
            .iter()
            .flat_map(|r| r.panda.finger_colliders())
            .any(|finger| {
                self.physics
                    .narrow_phase
                    .contact_pair(finger, block.collider)
                    .is_some_and(touching)
            })
    }

    /// The blocks `team`'s goal platform supports, layer by layer, with their score.
    pub fn tower(&self, team: Team) -> Tower {
        let supports: Vec<Option<Support>> =
            (0..self.blocks.len()).map(|id| self.support(id)).collect();
        let mut layers: Vec<Option<usize>> = supports
            .iter()
            .map(|s| (*s == Some(Support::Part(PartKind::GoalPlatform(team)))).then_some(1))
            .collect();
        // Each pass adds the blocks resting on the last layer; a tower has at most one
        // layer per block.
        for layer in 1..self.blocks.len() {
            for id in 0..self.blocks.len() {
                if let Some(Support::Block(under)) = supports[id]
                    && layers[under] == Some(layer)
                    && layers[id].is_none()
                {
                    layers[id] = Some(layer + 1);
                }
            }
        }
        self.score_tower(team, &layers)
    }

    fn score_tower(&self, team: Team, layers: &[Option<usize>]) -> Tower {
        let top = self.scene.platform.size[2];
        let size = self.scene.blocks.size;
        let mut blocks = Vec::new();
        let mut height: f64 = 0.0;
        for (id, layer) in layers.iter().enumerate() {
            let (Some(layer), Some(state)) = (layer, self.block(id)) else {
                continue;
            };
            height = height.max(state.z_extent(size).1 - top);
            blocks.push(TowerBlock {
                id,
                kind: state.kind,
                layer: *layer,
                altitude_mm: 1000.0 * (state.pose.translation.z - top),
                upright: state.upright(),
            });
        }
        blocks.sort_by_key(|b| (b.layer, b.id));
        let score = blocks.iter().map(|b| b.kind.value() * b.altitude_mm).sum();
        Tower {
            team,
            blocks,
            height,
            score,
        }
    }

    /// `team`'s robot: joints, fingers, tool and camera poses.
    ///
    /// # Errors
    /// [`SimError::NoRobot`] if the team has no robot.
    pub fn robot_state(&self, team: Team) -> Result<RobotState, SimError> {
        let robot = self.robot(team)?;
        let world_from_ee = robot.panda.tcp_pose();
        Ok(RobotState {
            joints: robot.panda.joint_state(),
            gripper: robot.panda.gripper_state(),
            world_from_ee,
            world_from_camera: robot.camera.world_from_camera(&world_from_ee),
        })
    }

    /// Every contact `team`'s robot (link 0 aside) began with a table, platform, the
    /// turntable or the floor.
    ///
    /// # Errors
    /// [`SimError::NoRobot`] if the team has no robot.
    pub fn env_contacts(&self, team: Team) -> Result<&[EnvContact], SimError> {
        Ok(self.robot(team)?.contacts.events())
    }

    /// How many times `team`'s arm controller refused a command and stopped the arm (a
    /// reflex: a joint past its position, velocity, acceleration or jerk limit).
    ///
    /// # Errors
    /// [`SimError::NoRobot`] if the team has no robot.
    pub fn reflex_errors(&self, team: Team) -> Result<usize, SimError> {
        Ok(self.robot(team)?.panda.reflex_count())
    }

    /// The turntable's angle from its start, in (-pi, pi] (rad).
    pub fn turntable_angle(&self) -> f64 {
        let Some(body) = self.physics.bodies.get(self.turntable) else {
            return 0.0;
        };
        let x = *body.rotation() * Vector::X;
        x.y.atan2(x.x)
    }

    /// World poses of `team`'s two fingers (left, right), from the physics.
    pub fn finger_poses(&self, team: Team) -> Option<[Isometry3<f64>; 2]> {
        let robot = self.robot(team).ok()?;
        let pose = |i: usize| {
            let body = self.physics.bodies.get(robot.panda.fingers[i].body)?;
            Some(convert::isometry(body.position()))
        };
        Some([pose(0)?, pose(1)?])
    }

    /// World pose of a named link of `team`'s robot (`panda_link0` to `panda_hand_tcp`).
    pub fn link_pose(&self, team: Team, link: &str) -> Option<Isometry3<f64>> {
        let pose = self.robot(team).ok()?.panda.link_pose(link)?;
        Some(convert::isometry_from_matrix(&pose))
    }
}
