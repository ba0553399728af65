//! The seed's sequencing algorithm (section 3.1, Fig. 4): for every block and each of its
//! four grasp yaws, a cost `Cost = mu * 0.5 * |q_current - q_target|` with `mu = -1` when
//! the gripper, seen from above as circles, would hit a neighbour; the block and yaw with the
//! cheapest collision-free grasp go first.
//!
//! Read literally, `mu = -1` makes a colliding grasp the cheapest of all. What the seed
//! means (and what [`rank`] does) is: collision-free grasps first, cheapest first; the
//! colliding ones only when nothing else is left, fewest hits first.

use reach_collision::{BlockCircle, GripperCircles};

/// The seed's cost of moving from `q_current` to `q_target`: half the joint-space distance,
/// negated when the grasp collides.
///
/// ```
/// use reach_stacking::strategy::sequencing::sequencing_cost;
/// assert_eq!(sequencing_cost(&[0.0, 0.0], &[3.0, 4.0], true), 2.5);
/// assert_eq!(sequencing_cost(&[0.0, 0.0], &[3.0, 4.0], false), -2.5);
/// ```
pub fn sequencing_cost(q_current: &[f64], q_target: &[f64], collision_free: bool) -> f64 {
    let distance = q_current
        .iter()
        .zip(q_target)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let mu = if collision_free { 1.0 } else { -1.0 };
    mu * 0.5 * distance
}

/// One way to grasp one block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspCandidate {
    /// The block.
    pub block: usize,
    /// The tool's yaw (see [`crate::strategy::perception::top_down`]).
    pub yaw: f64,
    /// Joints above the block, where the descent starts.
    pub q_pregrasp: [f64; 7],
    /// Joints at the grasp.
    pub q_grasp: [f64; 7],
    /// Gripper circles that hit a neighbour (the seed's 2-D check).
    pub circle_hits: usize,
    /// Whether the 3-D checker finds the pre-grasp, the grasp and the line between free.
    pub clear_3d: bool,
    /// The seed's cost from where the arm is ([`sequencing_cost`]).
    pub cost: f64,
    /// Whether the checks are those of the fingers opened only a little wider than the
    /// block (the grasp between close neighbours); `false`: opened fully.
    pub narrow: bool,
    /// Height of the tool above the block's centre at the grasp (m): a higher grasp keeps
    /// the hand above the neighbours' tops (the fingers hold the block's upper half).
    pub height: f64,
}

impl GraspCandidate {
    /// Collision free by both checks.
    pub fn collision_free(&self) -> bool {
        self.circle_hits == 0 && self.clear_3d
    }
}

/// Orders candidates best first: collision-free ones by cost, then the others by fewest
/// circle hits and smallest distance.
///
/// ```
/// use reach_stacking::strategy::sequencing::{rank, GraspCandidate};
/// let c = |block, hits, cost: f64| GraspCandidate {
///     block, yaw: 0.0, q_pregrasp: [0.0; 7], q_grasp: [0.0; 7],
///     circle_hits: hits, clear_3d: true, cost: if hits == 0 { cost } else { -cost },
///     narrow: false, height: 0.003,
/// };
/// let mut all = vec![c(0, 2, 0.1), c(1, 0, 0.9), c(2, 0, 0.4), c(3, 1, 0.2)];
/// rank(&mut all);
/// assert_eq!(all.iter().map(|c| c.block).collect::<Vec<_>>(), vec![2, 1, 3, 0]);
/// ```
pub fn rank(candidates: &mut [GraspCandidate]) {
    candidates.sort_by(|a, b| {
        // Free grasps first, fully open fingers before narrow ones (more room for the
        // perception's error), deep grasps before high ones (more finger on the block),
        // then the seed's order.
        let key = |c: &GraspCandidate| (!c.collision_free(), c.narrow, c.circle_hits, !c.clear_3d);
        key(a)
            .cmp(&key(b))
            .then(a.height.total_cmp(&b.height))
            .then(a.cost.abs().total_cmp(&b.cost.abs()))
    });
}

/// The seed's circles for the other blocks: each block as the circle around its footprint
/// (half its horizontal diagonal).
pub fn neighbour_circles(
    blocks: &[(usize, [f64; 2], f64)],
    block_size: f64,
    except: usize,
) -> Vec<BlockCircle> {
    let radius = 0.5 * block_size * std::f64::consts::SQRT_2;
    blocks
        .iter()
        .filter(|(id, _, _)| *id != except)
        .map(|(_, [x, y], yaw)| BlockCircle::from([*x, *y, radius, *yaw]))
        .collect()
}

/// Gripper circles at `(x, y, yaw)` that hit one of `neighbours`, the fingers open at
/// `width`. The circles' frame has y along the closing axis, as the tool of
/// [`crate::strategy::perception::top_down`] at the same yaw (its footprint is symmetric, so
/// the mirror image seen from above does not matter).
pub fn circle_hits(
    gripper: &GripperCircles,
    x: f64,
    y: f64,
    yaw: f64,
    neighbours: &[BlockCircle],
) -> usize {
    gripper.hits(x, y, yaw, neighbours)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cost_is_half_the_joint_distance_signed_by_the_collision_check() {
        let a = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
        let mut b = a;
        b[0] += 0.6;
        b[6] -= 0.8;
        assert!((sequencing_cost(&a, &b, true) - 0.5).abs() < 1e-12);
        assert!((sequencing_cost(&a, &b, false) + 0.5).abs() < 1e-12);
        assert_eq!(sequencing_cost(&a, &a, true), 0.0);
    }

    #[test]
    fn a_free_grasp_beats_a_cheaper_colliding_one() {
        let candidate = |block, hits: usize, distance: f64| GraspCandidate {
            block,
            yaw: 0.0,
            q_pregrasp: [0.0; 7],
            q_grasp: [0.0; 7],
            circle_hits: hits,
            clear_3d: true,
            cost: if hits == 0 { distance } else { -distance },
            narrow: false,
            height: 0.003,
        };
        // Literally the seed's cost would pick block 0 (cost -0.1).
        let mut all = vec![candidate(0, 3, 0.1), candidate(1, 0, 1.5)];
        rank(&mut all);
        assert_eq!(all[0].block, 1);
        // A grasp the 3-D check rejects ranks after every clear one.
        let mut blocked = candidate(2, 0, 0.05);
        blocked.clear_3d = false;
        let mut all = vec![blocked, candidate(1, 0, 1.5)];
        rank(&mut all);
        assert_eq!(all[0].block, 1);
    }

    #[test]
    fn the_circles_see_a_neighbour_on_the_closing_axis_only() {
        let gripper = GripperCircles::panda(0.08).unwrap();
        let blocks = [(0, [0.5, 1.0], 0.0), (1, [0.5, 1.085], 0.0)];
        let neighbours = neighbour_circles(&blocks, 0.0508, 0);
        assert_eq!(neighbours.len(), 1);
        // Tool x along world x: the fingers close along world y, towards block 1.
        assert!(circle_hits(&gripper, 0.5, 1.0, 0.0, &neighbours) > 0);
        assert_eq!(
            circle_hits(&gripper, 0.5, 1.0, std::f64::consts::FRAC_PI_2, &neighbours),
            0
        );
    }
}
