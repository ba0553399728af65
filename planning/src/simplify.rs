//! Path simplification: greedy vertex reduction and randomised shortcutting.

use rand::{Rng, RngExt};

use crate::{JointSpace, MotionValidator, Path, StateValidityChecker};

/// Shortens valid paths while keeping them valid: every new segment is checked with the
/// given [`MotionValidator`]. Holds its scratch buffers, so repeated use allocates nothing
/// once they have grown. In a space with continuous joints the result is unwrapped
/// ([`JointSpace::unwrap_path`]).
///
/// ```
/// use reach_planning::{DiscreteMotionValidator, JointSpace, Path, Simplifier};
///
/// let space = JointSpace::new(vec![-2.0; 2], vec![2.0; 2])?;
/// let mut path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [1.5, 0.0]])?;
/// let mut free = |_: &[f64]| true;
/// let mut motion = DiscreteMotionValidator::default();
/// let removed = Simplifier::new().reduce_vertices(&mut path, &space, &mut free, &mut motion);
/// assert_eq!(removed, 2);
/// assert_eq!(path.to_waypoints(), vec![vec![0.0, 0.0], vec![1.5, 0.0]]);
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct Simplifier {
    a: Vec<f64>,
    b: Vec<f64>,
    out: Vec<f64>,
    keep: Vec<usize>,
    /// Shortest length a shortcut must save to be checked (0 by default: any gain).
    min_gain: f64,
}

impl Simplifier {
    /// A simplifier with empty buffers.
    ///
    /// ```
    /// let _ = reach_planning::Simplifier::new();
    /// ```
    pub fn new() -> Self {
        Self::default()
    }

    /// The same simplifier, checking a random shortcut only if it would save at least
    /// `gain` (the space's metric; negative or NaN counts as 0). Most successful random
    /// shortcuts on a path after [`Simplifier::reduce_vertices`] save almost nothing: on
    /// the MBM Panda problems half of them saved under 0.005 rad, 0.7 % of the length all
    /// shortcuts saved, yet each cost a full edge check.
    ///
    /// ```
    /// use rand::SeedableRng;
    /// use reach_planning::{DiscreteMotionValidator, JointSpace, Path, Simplifier};
    ///
    /// let space = JointSpace::new(vec![-2.0; 2], vec![2.0; 2])?;
    /// // A corner that cutting saves at most about 0.6 rad.
    /// let path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])?;
    /// let mut free = |_: &[f64]| true;
    /// let mut motion = DiscreteMotionValidator::default();
    /// let mut fussy = Simplifier::new().with_min_gain(1.0);
    /// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    /// let mut kept = path.clone();
    /// assert_eq!(fussy.shortcut(&mut kept, &space, &mut free, &mut motion, &mut rng, 20), 0);
    /// assert_eq!(kept, path);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_min_gain(self, gain: f64) -> Self {
        Self {
            min_gain: if gain > 0.0 { gain } else { 0.0 },
            ..self
        }
    }

    /// Greedy vertex reduction: from each kept waypoint, jump to the furthest later
    /// waypoint reachable in a straight valid motion (the last one if it is, otherwise a
    /// binary search over the later waypoints, so a long path costs a few edge checks per
    /// kept waypoint). Returns the number removed. The start and end stay, and every new
    /// segment is checked.
    ///
    /// ```
    /// use reach_planning::{DiscreteMotionValidator, JointSpace, Path, Simplifier};
    ///
    /// let space = JointSpace::new(vec![-2.0; 2], vec![2.0; 2])?;
    /// // A wall on x = 0.5 for y < 0.8: the path must keep going over it.
    /// let mut wall = |q: &[f64]| !((q[0] - 0.5).abs() < 0.05 && q[1] < 0.8);
    /// let mut path = Path::from_waypoints(&[[0.0, 0.0], [0.0, 1.0], [0.5, 1.0], [1.0, 1.0], [1.0, 0.0]])?;
    /// let mut motion = DiscreteMotionValidator::new(0.01)?;
    /// Simplifier::new().reduce_vertices(&mut path, &space, &mut wall, &mut motion);
    /// assert!(path.len() >= 3 && path.len() < 5);
    /// assert_eq!(path.first(), Some(&[0.0, 0.0][..]));
    /// assert_eq!(path.last(), Some(&[1.0, 0.0][..]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn reduce_vertices(
        &mut self,
        path: &mut Path,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
        motion: &mut dyn MotionValidator,
    ) -> usize {
        let (dof, n) = (path.dof(), path.len());
        if n < 3 {
            return 0;
        }
        let flat = path.flat_mut();
        let mut valid = |i: usize, j: usize| {
            let (head, tail) = flat.split_at(j * dof);
            motion.is_motion_valid(space, validity, &head[i * dof..(i + 1) * dof], &tail[..dof])
        };
        // Indices of the waypoints kept, in order; compacted afterwards.
        let mut keep = std::mem::take(&mut self.keep);
        keep.clear();
        keep.push(0);
        let mut i = 0;
        while i + 1 < n {
            let next = if i + 2 >= n || valid(i, n - 1) {
                n - 1
            } else {
                // (i, lo) is an edge of the path, so valid; (i, hi) is not.
                let (mut lo, mut hi) = (i + 1, n - 1);
                while hi - lo > 1 {
                    let mid = lo + (hi - lo) / 2;
                    if valid(i, mid) { lo = mid } else { hi = mid }
                }
                lo
            };
            keep.push(next);
            i = next;
        }
        for (slot, &k) in keep.iter().enumerate() {
            flat.copy_within(k * dof..(k + 1) * dof, slot * dof);
        }
        flat.truncate(keep.len() * dof);
        let removed = n - keep.len();
        self.keep = keep;
        // A new segment between unwrapped waypoints may be the short way the other way round.
        space.unwrap_path(path);
        removed
    }

    /// Randomised shortcutting: `attempts` times, pick two random points on the path
    /// (on different segments), and if the straight motion between them is valid and
    /// shorter, replace the stretch between them. Returns the number of shortcuts made.
    /// Seeded by `rng`: the same seed gives the same path.
    ///
    /// ```
    /// use rand::SeedableRng;
    /// use reach_planning::{DiscreteMotionValidator, JointSpace, Path, Simplifier};
    ///
    /// let space = JointSpace::new(vec![-2.0; 2], vec![2.0; 2])?;
    /// let mut path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])?;
    /// let before = path.length();
    /// let mut free = |_: &[f64]| true;
    /// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    /// let mut motion = DiscreteMotionValidator::default();
    /// Simplifier::new().shortcut(&mut path, &space, &mut free, &mut motion, &mut rng, 20);
    /// assert!(path.length() < before);
    /// assert_eq!(path.last(), Some(&[2.0, 0.0][..]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn shortcut(
        &mut self,
        path: &mut Path,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
        motion: &mut dyn MotionValidator,
        rng: &mut dyn Rng,
        attempts: usize,
    ) -> usize {
        let dof = path.dof();
        self.a.resize(dof, 0.0);
        self.b.resize(dof, 0.0);
        let mut made = 0;
        for _ in 0..attempts {
            let segments = path.len().saturating_sub(1);
            if segments < 2 {
                break;
            }
            let mut i = rng.random_range(0..segments);
            let mut j = rng.random_range(0..segments - 1);
            // Two distinct segments, `i` before `j`.
            if j >= i {
                j += 1;
            } else {
                std::mem::swap(&mut i, &mut j);
            }
            let (s, t): (f64, f64) = (rng.random(), rng.random());
            if self.try_shortcut(path, space, validity, motion, (i, s), (j, t)) {
                made += 1;
                space.unwrap_path(path);
            }
        }
        made
    }

    /// Replaces the stretch from point `s` of segment `i` to point `t` of segment `j` by a
    /// straight motion if it is valid and shorter.
    fn try_shortcut(
        &mut self,
        path: &mut Path,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
        motion: &mut dyn MotionValidator,
        (i, s): (usize, f64),
        (j, t): (usize, f64),
    ) -> bool {
        let dof = path.dof();
        let w = |k: usize| &path.as_flat()[k * dof..(k + 1) * dof];
        space.interpolate(w(i), w(i + 1), s, &mut self.a);
        space.interpolate(w(j), w(j + 1), t, &mut self.b);
        let old = space.distance(&self.a, w(i + 1))
            + (i + 1..j)
                .map(|k| space.distance(w(k), w(k + 1)))
                .sum::<f64>()
            + space.distance(w(j), &self.b);
        let new = space.distance(&self.a, &self.b);
        let gain = self.min_gain.max(1e-9);
        if new > old - gain || !motion.is_motion_valid(space, validity, &self.a, &self.b) {
            return false;
        }
        let flat = path.as_flat();
        self.out.clear();
        self.out.extend_from_slice(&flat[..(i + 1) * dof]);
        self.out.extend_from_slice(&self.a);
        self.out.extend_from_slice(&self.b);
        self.out.extend_from_slice(&flat[(j + 1) * dof..]);
        std::mem::swap(path.flat_mut(), &mut self.out);
        true
    }
}
