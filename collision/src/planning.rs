//! The bridge to `reach-planning` (feature `planning`): a [`RobotChecker`] is a state
//! validity checker whose edge checks go to its backend's batch query.

use crate::checker::{Backend, RobotChecker};
use reach_planning::StateValidityChecker;

/// `is_valid` is [`RobotChecker::is_free`]; `is_segment_valid` is
/// [`RobotChecker::edge_is_free`], which has the same meaning (states `k = 1..=states` at
/// `from + k / states * (to - from)`), so every planner, the path simplifier and the
/// discrete motion validator check edges through the backend's
/// [`Backend::segment_is_free`]: eight states per SIMD group with [`crate::SphereChecker`],
/// one at a time (coarse to fine) with the others. The planner's `scratch` is not needed.
///
/// ```
/// use rand::SeedableRng;
/// use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
/// use reach_kinematics::robots;
/// use reach_planning::{JointSpace, Planner, Problem, RrtConnect, StateValidityChecker, Termination};
///
/// let g = panda::geometry(&Default::default())?;
/// let mut checker = RobotChecker::<SphereChecker>::new(robots::panda(), g, stacking_scene(), Default::default())?;
/// let space = JointSpace::new(robots::PANDA_LOWER.to_vec(), robots::PANDA_UPPER.to_vec())?;
/// let mut goal = robots::PANDA_NEUTRAL;
/// goal[0] = 1.0;
/// let problem = Problem::new(space, robots::PANDA_NEUTRAL.to_vec(), goal.to_vec())?;
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
/// let path = RrtConnect::default().solve(&problem, &mut checker, &mut rng, &mut Termination::iterations(1000))?;
/// assert_eq!(path.len(), 2); // the straight line is free
/// assert!(!checker.is_valid(&[0.0, 1.7, 0.0, -0.3, 0.0, 2.0, 0.0])); // the hand in the table
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
impl<B: Backend> StateValidityChecker for RobotChecker<B> {
    fn is_valid(&mut self, q: &[f64]) -> bool {
        self.is_free(q)
    }

    fn is_segment_valid(
        &mut self,
        from: &[f64],
        to: &[f64],
        states: usize,
        _scratch: &mut [f64],
    ) -> bool {
        self.edge_is_free(from, to, states)
    }
}
