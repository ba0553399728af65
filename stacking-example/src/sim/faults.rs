//! Faults injected on cue ([`crate::scene::FaultConfig`]), physically: a missed grasp is a
//! knock that sends the block out of the closing jaws, a slip is the fingers giving way
//! while the hand carries a block, a tower fault is a knock that sends its top block off.
//! Nothing is teleported.

use crate::scene::Team;
use crate::sim::SimError;
use crate::sim::world::World;
use nalgebra::{Vector2, Vector3};

/// Gravity's pull used to size a knock (m/s^2).
const G: f64 = 9.81;

/// One robot's fault cues.
#[derive(Debug, Default)]
pub(crate) struct FaultTracker {
    /// Grasps closed so far.
    grasps: usize,
    /// A slip waiting for the hand to carry its block far enough: where the tool was at
    /// the last step and how far it has gone.
    slip: Option<(Vector3<f64>, f64)>,
}

impl World {
    /// Commands `team`'s fingers (see the gripper), counting grasps for the fault cues: a
    /// missed-grasp cue knocks the block out of the jaws now, a slip cue arms a slip.
    pub(crate) fn command_gripper(
        &mut self,
        team: Team,
        width: f64,
        force: Option<f64>,
    ) -> Result<(), SimError> {
        let robot = self.robot_mut(team)?;
        robot.panda.command_gripper(width, force)?;
        let tcp = robot.panda.tcp_pose().translation.vector;
        let tracker = &mut robot.faults;
        if force.is_none() {
            tracker.slip = None;
            return Ok(());
        }
        tracker.grasps += 1;
        let n = tracker.grasps;
        if self.scene.faults.slips.contains(&n) {
            self.robot_mut(team)?.faults.slip = Some((tcp, 0.0));
        }
        if self.scene.faults.missed_grasps.contains(&n) {
            self.knock_from_jaws(team)?;
        }
        Ok(())
    }

    /// The faults due after a step: slips whose block has been carried far enough, tower
    /// knocks whose time has come.
    pub(crate) fn step_faults(&mut self) -> Result<(), SimError> {
        for team in self.teams() {
            self.step_slip(team)?;
        }
        let due = self
            .scene
            .faults
            .knock_tower_at
            .iter()
            .filter(|t| **t <= self.time() + 1e-9)
            .count();
        while self.knocks_done < due {
            self.knocks_done += 1;
            for team in Team::ALL {
                self.knock_tower(team)?;
            }
        }
        Ok(())
    }

    fn step_slip(&mut self, team: Team) -> Result<(), SimError> {
        let after = self.scene.faults.slip_after;
        let width = self.scene.faults.slip_width;
        let robot = self.robot_mut(team)?;
        let Some((from, carried)) = robot.faults.slip else {
            return Ok(());
        };
        let tcp = robot.panda.tcp_pose().translation.vector;
        let carried = carried + (tcp - from).norm();
        robot.faults.slip = Some((tcp, carried));
        let holding = self.holds_a_block(team);
        if carried >= after && holding {
            let robot = self.robot_mut(team)?;
            robot.faults.slip = None;
            robot.panda.command_gripper(width, None)?;
        }
        Ok(())
    }

    fn holds_a_block(&self, team: Team) -> bool {
        let Ok(robot) = self.robot(team) else {
            return false;
        };
        let fingers = robot.panda.finger_colliders();
        // A block the fingers hold touches both (is_held asks for either).
        (0..self.blocks.len()).any(|id| self.is_held(id) && self.touches_both(fingers, id))
    }

    fn touches_both(&self, fingers: [rapier3d_f64::prelude::ColliderHandle; 2], id: usize) -> bool {
        fingers.iter().all(|f| {
            self.physics
                .narrow_phase
                .contact_pair(*f, self.blocks[id].collider)
                .is_some_and(|pair| {
                    pair.manifolds()
                        .iter()
                        .any(|m| m.points.iter().any(|p| p.dist < 5e-4))
                })
        })
    }

    /// Knocks the block between `team`'s open jaws out along the hand's x, towards the
    /// middle of what it stands on.
    fn knock_from_jaws(&mut self, team: Team) -> Result<(), SimError> {
        let tcp = self.robot(team)?.panda.tcp_pose();
        let hand_x = tcp.rotation * Vector3::x();
        let Some(along) = Vector2::new(hand_x.x, hand_x.y).try_normalize(1e-6) else {
            return Ok(());
        };
        let between = self.blocks().into_iter().find(|b| {
            let local = tcp.inverse() * nalgebra::Point3::from(b.pose.translation.vector);
            local.x.abs() < 0.04 && local.y.abs() < 0.045 && local.z.abs() < 0.05
        });
        let Some(block) = between else {
            return Ok(());
        };
        let p = block.pose.translation.vector.xy();
        let toward = self.support_centre(&p) - p;
        let dir = if toward.dot(&along) >= 0.0 {
            along
        } else {
            -along
        };
        let distance = 0.6 * self.scene.faults.knock_distance;
        self.knock(block.id, &dir, distance, self.friction_under(&p))
    }

    /// Knocks the top block of `team`'s tower (two blocks or more, the top not held) off,
    /// away from the robots.
    fn knock_tower(&mut self, team: Team) -> Result<(), SimError> {
        let tower = self.tower(team);
        if tower.blocks.len() < 2 {
            return Ok(());
        }
        let Some(top) = tower.blocks.iter().max_by_key(|b| b.layer) else {
            return Ok(());
        };
        if self.is_held(top.id) {
            return Ok(());
        }
        let friction = self.scene.blocks.friction;
        let distance = self.scene.faults.knock_distance;
        self.knock(top.id, &Vector2::x(), distance, friction)
    }

    /// A horizontal impulse sending block `id` along `dir` about `distance` on a surface
    /// of friction `friction`.
    fn knock(
        &mut self,
        id: usize,
        dir: &Vector2<f64>,
        distance: f64,
        friction: f64,
    ) -> Result<(), SimError> {
        let speed = (2.0 * friction.max(0.05) * G * distance).sqrt();
        let impulse = Vector3::new(dir.x, dir.y, 0.0) * (speed * self.scene.blocks.mass);
        self.push_block(id, &impulse)
    }

    /// The centre of the platform or turntable nearest `p`.
    fn support_centre(&self, p: &Vector2<f64>) -> Vector2<f64> {
        let s = &self.scene;
        let mut centres = vec![Vector2::from(s.turntable.center)];
        for team in Team::ALL {
            centres.push(Vector2::from(s.team(team).static_platform));
            centres.push(Vector2::from(s.team(team).goal_platform));
        }
        centres
            .into_iter()
            .min_by(|a, b| (a - p).norm().total_cmp(&(b - p).norm()))
            .unwrap_or(*p)
    }

    /// The friction a block at `p` slides with (the smaller of the block's and the
    /// surface's, as the colliders combine them).
    fn friction_under(&self, p: &Vector2<f64>) -> f64 {
        let s = &self.scene;
        let on_turntable = (p - Vector2::from(s.turntable.center)).norm() <= s.turntable.radius;
        let surface = if on_turntable {
            s.turntable.friction
        } else {
            s.platform.friction
        };
        surface.min(s.blocks.friction)
    }
}
