//! State validity and motion validation.

use crate::space::lerp_into;
use crate::{JointSpace, PlanError};

/// Decides whether one joint state is valid (collision free, within extra constraints).
///
/// Every `FnMut(&[f64]) -> bool` is a checker, so a closure over a collision world is all
/// a caller needs. Planners take it as `&mut dyn StateValidityChecker`: one indirect call
/// costs about a nanosecond against the 100 ns or more of a collision check, and a user
/// swaps checkers without touching the planner's type.
///
/// ```
/// use reach_planning::StateValidityChecker;
///
/// let mut inside_unit_disc = |q: &[f64]| q[0] * q[0] + q[1] * q[1] < 1.0;
/// assert!(inside_unit_disc.is_valid(&[0.5, 0.5]));
/// assert!(!inside_unit_disc.is_valid(&[1.0, 0.5]));
/// ```
pub trait StateValidityChecker {
    /// Whether `q` is valid. Called with states of the problem's `dof` entries.
    fn is_valid(&mut self, q: &[f64]) -> bool;

    /// Whether the `states` evenly spaced states after `from` on the straight segment to
    /// `to` are all valid: state `k` (1..=`states`) is `from + k / states * (to - from)`,
    /// so `to` is included and `from` (already known valid) is not.
    ///
    /// This is the batch hook: the default checks `to` first and then the interior in
    /// bisection (van der Corput) order, one [`is_valid`](Self::is_valid) call at a time,
    /// writing each state into `scratch` (at least `from.len()` entries; a shorter buffer
    /// makes it answer `false`). A checker that tests many configurations at once (SIMD
    /// lanes over 8 or 64 states, a GPU) overrides it and may ignore `scratch`; every
    /// planner in this crate validates edges only through this method, via a
    /// [`MotionValidator`].
    ///
    /// ```
    /// use reach_planning::StateValidityChecker;
    ///
    /// let mut calls = 0;
    /// let mut below_one = |q: &[f64]| { calls += 1; q[0] < 1.0 };
    /// let mut scratch = [0.0];
    /// // States 0.2, 0.4, ..., 2.0: `to` = 2.0 is checked first and fails at once.
    /// assert!(!below_one.is_segment_valid(&[0.0], &[2.0], 10, &mut scratch));
    /// assert_eq!(calls, 1);
    /// ```
    fn is_segment_valid(
        &mut self,
        from: &[f64],
        to: &[f64],
        states: usize,
        scratch: &mut [f64],
    ) -> bool {
        let Some(buf) = scratch.get_mut(..from.len()) else {
            return false;
        };
        BisectionOrder::new(states).all(|k| {
            lerp_into(from, to, k as f64 / states as f64, buf);
            self.is_valid(buf)
        })
    }
}

impl<F: FnMut(&[f64]) -> bool + ?Sized> StateValidityChecker for F {
    fn is_valid(&mut self, q: &[f64]) -> bool {
        self(q)
    }
}

/// The order in which [`StateValidityChecker::is_segment_valid`] visits states `1..=n`:
/// `n` first, then the interior coarse to fine (the midpoint, then the quarter points, and
/// so on), so that an obstacle anywhere on an edge is hit after few checks.
///
/// Allocation free: interior index `k` is the image of a dyadic fraction `v / P` (`P` the
/// power of two at or above `n`), visited at its first preimage.
///
/// ```
/// use reach_planning::BisectionOrder;
///
/// let order: Vec<usize> = BisectionOrder::new(8).collect();
/// assert_eq!(order, [8, 4, 2, 6, 1, 3, 5, 7]);
/// let mut five: Vec<usize> = BisectionOrder::new(5).collect();
/// assert_eq!(five[0], 5);
/// five.sort();
/// assert_eq!(five, [1, 2, 3, 4, 5]);
/// ```
#[derive(Debug, Clone)]
pub struct BisectionOrder {
    n: usize,
    p: usize,
    /// `log2(p)`: dividing by `p` is a shift (a 128-bit division would cost more than the
    /// interpolation it serves).
    shift: u32,
    stride: usize,
    v: usize,
    started: bool,
}

impl BisectionOrder {
    /// The order over states `1..=n` (empty for `n = 0`).
    ///
    /// ```
    /// assert_eq!(reach_planning::BisectionOrder::new(0).count(), 0);
    /// ```
    pub fn new(n: usize) -> Self {
        let p = n.max(1).next_power_of_two();
        Self {
            n,
            p,
            shift: p.trailing_zeros(),
            stride: p,
            v: p,
            started: false,
        }
    }

    fn index(&self, v: usize) -> usize {
        // u128 keeps `v * n` exact for any edge length.
        ((v as u128 * self.n as u128) >> self.shift) as usize
    }
}

impl Iterator for BisectionOrder {
    type Item = usize;

    fn next(&mut self) -> Option<usize> {
        if !self.started {
            self.started = true;
            return (self.n > 0).then_some(self.n);
        }
        loop {
            self.v += self.stride * 2;
            if self.v >= self.p {
                self.stride /= 2;
                if self.stride == 0 {
                    return None;
                }
                self.v = self.stride;
            }
            let k = self.index(self.v);
            // Visit each interior index once: only at its smallest preimage `v`.
            if k > 0 && self.index(self.v - 1) != k {
                return Some(k);
            }
        }
    }
}

/// Decides whether the straight joint-space motion between two states is valid.
///
/// The planners hold one and call it for every edge; `from` is always a state already
/// known valid. The default is [`DiscreteMotionValidator`]. A checker that can test a
/// whole edge at once does not need a new motion validator: it overrides
/// [`StateValidityChecker::is_segment_valid`], which the discrete validator calls with the
/// edge's end points and number of states. Implement this trait for other strategies
/// (continuous collision checking with clearance bounds, resolution from a workspace
/// bound, ...).
///
/// ```
/// use reach_planning::{DiscreteMotionValidator, JointSpace, MotionValidator};
///
/// let space = JointSpace::new(vec![-2.0], vec![2.0])?;
/// let mut wall = |q: &[f64]| (q[0] - 0.5).abs() > 0.01;
/// let mut motion = DiscreteMotionValidator::new(0.005)?;
/// assert!(motion.is_motion_valid(&space, &mut wall, &[0.0], &[0.4]));
/// assert!(!motion.is_motion_valid(&space, &mut wall, &[0.0], &[1.0]));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
pub trait MotionValidator: std::fmt::Debug {
    /// Whether every state on the segment `from -> to` is valid (`from` assumed valid).
    fn is_motion_valid(
        &mut self,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
        from: &[f64],
        to: &[f64],
    ) -> bool;
}

/// Upper bound on the states of one edge (about 1e12).
const MAX_STATES: usize = 1 << 40;

/// Checks an edge at states no further apart than `resolution` (joint units, the plain
/// Euclidean norm, so each joint moves at most `resolution` between checked states).
///
/// The edge of length `d` gets `ceil(d / resolution)` states (at least one, `to`), handed
/// to [`StateValidityChecker::is_segment_valid`]. In a space with continuous joints the
/// edge is the short way round: the checker gets `to` unwrapped towards `from`
/// ([`JointSpace::unwrap_towards`]), so its plain interpolation follows it. Note that a discrete check can step over
/// an obstacle thinner than the resolution: pad the collision geometry by the distance a
/// robot point can move in `resolution / 2` of joint motion.
///
/// ```
/// use reach_planning::DiscreteMotionValidator;
///
/// let motion = DiscreteMotionValidator::default();
/// assert_eq!(motion.resolution(), 1.0 / 32.0);
/// assert_eq!(motion.states_for(1.0), 32);
/// ```
#[derive(Debug, Clone)]
pub struct DiscreteMotionValidator {
    resolution: f64,
    scratch: Vec<f64>,
    /// `to` unwrapped towards `from` when the space has continuous joints.
    to: Vec<f64>,
}

impl DiscreteMotionValidator {
    /// A validator at `resolution` joint units (radians) between checked states.
    ///
    /// # Errors
    /// [`PlanError::InvalidParameter`] unless `resolution` is finite and positive.
    ///
    /// ```
    /// use reach_planning::DiscreteMotionValidator;
    /// assert!(DiscreteMotionValidator::new(0.01).is_ok());
    /// assert!(DiscreteMotionValidator::new(0.0).is_err());
    /// ```
    pub fn new(resolution: f64) -> Result<Self, PlanError> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(PlanError::InvalidParameter {
                name: "resolution",
                value: resolution,
                expected: "finite and > 0",
            });
        }
        Ok(Self {
            resolution,
            scratch: Vec::new(),
            to: Vec::new(),
        })
    }

    /// Largest joint-space distance between consecutive checked states.
    ///
    /// ```
    /// let m = reach_planning::DiscreteMotionValidator::new(0.02)?;
    /// assert_eq!(m.resolution(), 0.02);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// States checked on an edge of length `distance`: `ceil(distance / resolution)`, at
    /// least 1.
    ///
    /// ```
    /// let m = reach_planning::DiscreteMotionValidator::new(0.1)?;
    /// assert_eq!(m.states_for(0.0), 1);
    /// assert_eq!(m.states_for(0.25), 3);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn states_for(&self, distance: f64) -> usize {
        // A tiny relative slack keeps an edge of exactly k resolutions at k states despite
        // rounding in the distance.
        let n = (distance / self.resolution * (1.0 - 1e-12)).ceil();
        // The cap keeps absurd edges (a huge distance over a tiny resolution) countable.
        if n.is_finite() && n >= 1.0 {
            (n as usize).min(MAX_STATES)
        } else {
            1
        }
    }
}

impl Default for DiscreteMotionValidator {
    /// 32 states per radian, the density of the shared stacking benchmark.
    fn default() -> Self {
        Self {
            resolution: 1.0 / 32.0,
            scratch: Vec::new(),
            to: Vec::new(),
        }
    }
}

impl MotionValidator for DiscreteMotionValidator {
    fn is_motion_valid(
        &mut self,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
        from: &[f64],
        to: &[f64],
    ) -> bool {
        if self.scratch.len() < from.len() {
            // Grows once per dof; every later edge reuses it.
            self.scratch.resize(from.len(), 0.0);
        }
        let states = self.states_for(space.joint_distance(from, to));
        if !space.has_continuous() {
            return validity.is_segment_valid(from, to, states, &mut self.scratch);
        }
        // The checker interpolates plainly: hand it `to` unwrapped, so its straight line
        // is the short way round (the unwrapped end is the same joint angle).
        let mut end = std::mem::take(&mut self.to);
        end.resize(from.len(), 0.0);
        space.unwrap_towards(from, to, &mut end);
        let valid = validity.is_segment_valid(from, &end, states, &mut self.scratch);
        self.to = end;
        valid
    }
}

impl<M: MotionValidator + ?Sized> MotionValidator for &mut M {
    fn is_motion_valid(
        &mut self,
        space: &JointSpace,
        validity: &mut dyn StateValidityChecker,
        from: &[f64],
        to: &[f64],
    ) -> bool {
        (**self).is_motion_valid(space, validity, from, to)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_order_visits_each_state_once() {
        for n in 0..200 {
            let mut seen: Vec<usize> = BisectionOrder::new(n).collect();
            assert_eq!(seen.first().copied(), (n > 0).then_some(n));
            seen.sort_unstable();
            assert_eq!(seen, (1..=n).collect::<Vec<_>>(), "n = {n}");
        }
    }

    #[test]
    fn bisection_order_starts_near_the_middle() {
        let order: Vec<usize> = BisectionOrder::new(100).collect();
        assert!((40..=60).contains(&order[1]), "{}", order[1]);
    }

    #[test]
    fn segment_check_covers_the_end_and_respects_resolution() {
        let mut visited = Vec::new();
        let mut record = |q: &[f64]| {
            visited.push(q[0]);
            true
        };
        let mut m = DiscreteMotionValidator::new(0.1).unwrap();
        let space = JointSpace::new(vec![0.0], vec![1.0]).unwrap();
        assert!(m.is_motion_valid(&space, &mut record, &[0.0], &[0.95]));
        visited.sort_by(f64::total_cmp);
        assert_eq!(*visited.last().unwrap(), 0.95);
        let mut prev = 0.0;
        for x in visited {
            assert!(x - prev <= 0.1 + 1e-12);
            prev = x;
        }
    }
}
