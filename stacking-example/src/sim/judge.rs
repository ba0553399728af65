//! The judge of grasps: a block counts as held when the simulator's contacts show it
//! between both fingers of one robot and clear of every support (no contact with a table,
//! platform, the turntable or another block) for a while. The strategy's width check is its
//! belief; this is the ground truth set beside it.

use crate::scene::Team;
use crate::sim::world::World;
use crate::sim::{SimError, tag};
use crate::spawn::BlockId;
use rapier3d_f64::prelude::*;

/// How long a block must stay between both fingers and clear of its support before the
/// judge counts a hold (s): a bounce is not a grasp.
pub const HOLD_MIN_S: f64 = 0.1;

/// Distance within which two colliders touch (m), as for the other ground truths.
const TOUCH: f64 = 5e-4;

/// What touches one block, as the judge sees it for one robot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GraspContacts {
    /// Whether each of the robot's two fingers touches the block.
    pub fingers: [bool; 2],
    /// Whether anything that could carry the block touches it: a table, a platform, the
    /// turntable, the floor or another block.
    pub supported: bool,
}

impl GraspContacts {
    /// Held: both fingers touch it and nothing else carries it.
    ///
    /// ```
    /// use reach_stacking::sim::GraspContacts;
    /// let pinched = GraspContacts { fingers: [true, true], supported: false };
    /// assert!(pinched.held());
    /// assert!(!GraspContacts { fingers: [true, false], ..pinched }.held());
    /// assert!(!GraspContacts { supported: true, ..pinched }.held());
    /// ```
    pub fn held(&self) -> bool {
        self.fingers[0] && self.fingers[1] && !self.supported
    }
}

/// A hold the judge saw: block `block` between both fingers and clear of its support from
/// `start` for at least [`HOLD_MIN_S`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JudgedHold {
    /// The block.
    pub block: BlockId,
    /// Match time the hold began (s).
    pub start: f64,
}

/// One robot's holds, step by step.
#[derive(Debug, Default)]
pub(crate) struct GraspJudge {
    /// Per block: when its current run of held steps began, and whether it was counted.
    runs: Vec<Option<(f64, bool)>>,
    holds: Vec<JudgedHold>,
}

impl GraspJudge {
    /// Takes one step's verdicts (`held[id]`) at `time`.
    pub(crate) fn update(&mut self, held: &[bool], time: f64) {
        self.runs.resize(held.len(), None);
        for (id, (&now, run)) in held.iter().zip(&mut self.runs).enumerate() {
            *run = match (*run, now) {
                (_, false) => None,
                (None, true) => Some((time, false)),
                (Some((start, false)), true) if time - start >= HOLD_MIN_S - 1e-9 => {
                    self.holds.push(JudgedHold { block: id, start });
                    Some((start, true))
                }
                (kept, true) => kept,
            };
        }
    }

    pub(crate) fn holds(&self) -> &[JudgedHold] {
        &self.holds
    }
}

impl World {
    /// What touches block `id` as the judge of `team`'s grasps sees it; `None` for an
    /// unknown block or a robot not in the world.
    pub fn grasp_contacts(&self, team: Team, id: BlockId) -> Option<GraspContacts> {
        let block = self.blocks.get(id)?;
        let robot = self.robot(team).ok()?;
        let touches = |a: ColliderHandle| {
            self.physics
                .narrow_phase
                .contact_pair(a, block.collider)
                .is_some_and(touching)
        };
        let [f0, f1] = robot.panda.finger_colliders();
        let fingers = [touches(f0), touches(f1)];
        if !(fingers[0] || fingers[1]) {
            // Not held whatever else touches it: spare the scan of its pairs.
            return Some(GraspContacts {
                fingers,
                supported: true,
            });
        }
        let supported = self
            .physics
            .narrow_phase
            .contact_pairs_with(block.collider)
            .filter(|pair| touching(pair))
            .any(|pair| {
                let other = if pair.collider1 == block.collider {
                    pair.collider2
                } else {
                    pair.collider1
                };
                self.physics
                    .colliders
                    .get(other)
                    .is_some_and(|c| tag::carries(c.user_data))
            });
        Some(GraspContacts { fingers, supported })
    }

    /// Every hold of `team`'s fingers the judge has seen so far, in time order.
    ///
    /// # Errors
    /// [`SimError::NoRobot`] if `team` has no robot in the world.
    pub fn judged_holds(&self, team: Team) -> Result<&[JudgedHold], SimError> {
        Ok(self.robot(team)?.judge.holds())
    }

    /// Each robot's verdicts of this step, handed to its judge.
    pub(crate) fn judge_grasps(&mut self) {
        let time = self.time();
        for index in 0..self.robots.len() {
            let team = self.robots[index].panda.team();
            let held: Vec<bool> = (0..self.blocks.len())
                .map(|id| self.grasp_contacts(team, id).is_some_and(|c| c.held()))
                .collect();
            self.robots[index].judge.update(&held, time);
        }
    }
}

fn touching(pair: &ContactPair) -> bool {
    pair.manifolds()
        .iter()
        .any(|m| m.points.iter().any(|p| p.dist < TOUCH))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hold_counts_once_after_the_minimum_time() {
        let mut judge = GraspJudge::default();
        let dt = 0.02;
        // Block 1 held for 0.06 s (a bounce), then block 0 for 0.3 s.
        for k in 0..4 {
            judge.update(&[false, k < 3], k as f64 * dt);
        }
        assert!(judge.holds().is_empty());
        for k in 0..16 {
            judge.update(&[true, false], 1.0 + k as f64 * dt);
        }
        assert_eq!(
            judge.holds(),
            &[JudgedHold {
                block: 0,
                start: 1.0
            }]
        );
    }
}
