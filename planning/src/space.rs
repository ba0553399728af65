//! The configuration space: joint bounds, distance, interpolation and sampling.

use std::f64::consts::{PI, TAU};

use rand::{Rng, RngExt};

use crate::{Path, PlanError};

/// A box-shaped joint space `[lower, upper]` (radians, or metres for prismatic joints),
/// with optional per-joint weights for the distance, and optional continuous (unbounded
/// revolute) joints.
///
/// **Continuous joints** ([`with_continuous`](Self::with_continuous), or infinite bounds
/// through [`from_limits`](Self::from_limits)) have period 2 pi: their distance is the
/// short way round (at most pi), interpolation turns the short way, samples are drawn from
/// `[-pi, pi)` (what [`lower`](Self::lower) and [`upper`](Self::upper) report for them), and
/// any finite value is inside the space. Paths returned by every planner and by the
/// [`Simplifier`](crate::Simplifier) are **unwrapped** ([`unwrap_path`](Self::unwrap_path)):
/// consecutive waypoints differ by the short way, so values may leave `[-pi, pi]`, and the
/// plain straight segments between waypoints are the motions that were checked. Downstream
/// tools ([`Path::resample`], [`Path::length`], [`Trajectory`](crate::Trajectory)) then need
/// nothing special; the last waypoint equals the goal modulo 2 pi (the same joint angle).
///
/// Built once and checked in the constructor; the hot-path methods (`distance`,
/// `interpolate`, `sample`) then never fail. They iterate over the common length of their
/// arguments, so pass states of [`dof`](Self::dof) entries (check with
/// [`check_state`](Self::check_state) when they come from outside).
///
/// ```
/// use reach_planning::JointSpace;
///
/// let space = JointSpace::new(vec![-1.0, -2.0], vec![1.0, 2.0])?;
/// assert_eq!(space.dof(), 2);
/// assert_eq!(space.distance(&[0.0, 0.0], &[0.3, 0.4]), 0.5);
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpace {
    lower: Vec<f64>,
    upper: Vec<f64>,
    weights: Vec<f64>,
    /// Squared weights, so nearest-neighbour scans skip a multiply and a square root.
    weights_sq: Vec<f64>,
    /// Whether every weight is 1 (scans then skip the weights).
    unit_weights: bool,
    /// Which joints are continuous (all `false` unless set).
    continuous: Vec<bool>,
    /// Whether any joint is: spaces without continuous joints keep the plain loops.
    wraps: bool,
}

impl JointSpace {
    /// A space with the given bounds and unit weights.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] if the vectors differ in length or are empty,
    /// [`PlanError::NonFinite`] for a NaN or infinite bound, and
    /// [`PlanError::InvertedBounds`] where `lower > upper`. Equal bounds are allowed (a
    /// locked joint).
    ///
    /// ```
    /// use reach_planning::{JointSpace, PlanError};
    ///
    /// let err = JointSpace::new(vec![0.0], vec![f64::NAN]).unwrap_err();
    /// assert!(matches!(err, PlanError::NonFinite { what: "upper bounds", index: 0 }));
    /// ```
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Result<Self, PlanError> {
        if lower.is_empty() {
            return Err(PlanError::WrongLength {
                what: "lower bounds",
                expected: 1,
                got: 0,
            });
        }
        check_len("upper bounds", lower.len(), upper.len())?;
        check_finite("lower bounds", &lower)?;
        check_finite("upper bounds", &upper)?;
        for (joint, (&lo, &hi)) in lower.iter().zip(&upper).enumerate() {
            if lo > hi {
                return Err(PlanError::InvertedBounds {
                    joint,
                    lower: lo,
                    upper: hi,
                });
            }
        }
        let dof = lower.len();
        Ok(Self {
            lower,
            upper,
            weights: vec![1.0; dof],
            weights_sq: vec![1.0; dof],
            unit_weights: true,
            continuous: vec![false; dof],
            wraps: false,
        })
    }

    /// A space from joint limits as a kinematic chain reports them: a joint whose bounds
    /// are both infinite (`-inf`, `+inf`, what `reach_kinematics` gives continuous joints)
    /// is continuous, every other joint as in [`new`](Self::new).
    ///
    /// # Errors
    /// As [`new`](Self::new); a joint with one infinite bound (an unbounded prismatic
    /// joint, say) is [`PlanError::NonFinite`].
    ///
    /// ```
    /// use reach_planning::JointSpace;
    ///
    /// let space = JointSpace::from_limits(vec![f64::NEG_INFINITY, -1.0], vec![f64::INFINITY, 1.0])?;
    /// assert_eq!(space.continuous(), &[true, false]);
    /// // 3.0 and -3.0 are 0.28 rad apart the short way, through the seam.
    /// assert!((space.distance(&[3.0, 0.0], &[-3.0, 0.0]) - (std::f64::consts::TAU - 6.0)).abs() < 1e-12);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn from_limits(mut lower: Vec<f64>, mut upper: Vec<f64>) -> Result<Self, PlanError> {
        check_len("upper bounds", lower.len(), upper.len())?;
        let continuous: Vec<bool> = lower
            .iter()
            .zip(&upper)
            .map(|(&lo, &hi)| lo == f64::NEG_INFINITY && hi == f64::INFINITY)
            .collect();
        for ((lo, hi), &c) in lower.iter_mut().zip(upper.iter_mut()).zip(&continuous) {
            if c {
                (*lo, *hi) = (-PI, PI);
            }
        }
        Self::new(lower, upper)?.with_continuous(continuous)
    }

    /// The same space with the joints flagged in `continuous` made continuous (period 2 pi,
    /// see the type's docs); their bounds become `[-pi, pi]`, the interval samples come from.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] unless there is one flag per joint.
    ///
    /// ```
    /// use reach_planning::JointSpace;
    ///
    /// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?.with_continuous(vec![true, false])?;
    /// assert!(space.contains(&[7.0, 0.5])); // any angle of a continuous joint
    /// assert!(!space.contains(&[0.0, 1.5]));
    /// let mut mid = [0.0; 2];
    /// space.interpolate(&[3.0, 0.0], &[-3.0, 0.0], 0.5, &mut mid);
    /// assert!((mid[0] - std::f64::consts::PI).abs() < 1e-12); // through the seam
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_continuous(mut self, continuous: Vec<bool>) -> Result<Self, PlanError> {
        check_len("continuous flags", self.dof(), continuous.len())?;
        for (j, &c) in continuous.iter().enumerate() {
            if c {
                (self.lower[j], self.upper[j]) = (-PI, PI);
            }
        }
        self.wraps = continuous.iter().any(|&c| c);
        self.continuous = continuous;
        Ok(self)
    }

    /// Which joints are continuous.
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![-1.0; 3], vec![1.0; 3])?;
    /// assert_eq!(space.continuous(), &[false; 3]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn continuous(&self) -> &[bool] {
        &self.continuous
    }

    /// Whether any joint is continuous.
    ///
    /// ```
    /// use reach_planning::JointSpace;
    /// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
    /// assert!(!space.has_continuous());
    /// assert!(space.with_continuous(vec![false, true])?.has_continuous());
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn has_continuous(&self) -> bool {
        self.wraps
    }

    /// The same space with per-joint distance weights: `distance(a, b) = sqrt(sum_j (w_j
    /// (a_j - b_j))^2)`. Heavier weights on the proximal joints, which move more of the
    /// arm, make nearest-neighbour choices closer to workspace motion.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] or [`PlanError::InvalidParameter`] unless every weight is
    /// finite and positive.
    ///
    /// ```
    /// use reach_planning::JointSpace;
    ///
    /// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?.with_weights(vec![2.0, 1.0])?;
    /// assert_eq!(space.distance(&[0.0, 0.0], &[0.5, 0.0]), 1.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_weights(mut self, weights: Vec<f64>) -> Result<Self, PlanError> {
        check_len("weights", self.dof(), weights.len())?;
        for &w in &weights {
            if !(w.is_finite() && w > 0.0) {
                return Err(PlanError::InvalidParameter {
                    name: "weight",
                    value: w,
                    expected: "finite and > 0",
                });
            }
        }
        self.weights_sq = weights.iter().map(|w| w * w).collect();
        self.unit_weights = self.weights_sq.iter().all(|&w| w == 1.0);
        self.weights = weights;
        Ok(self)
    }

    /// Number of joints.
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![-1.0; 7], vec![1.0; 7])?;
    /// assert_eq!(space.dof(), 7);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn dof(&self) -> usize {
        self.lower.len()
    }

    /// Lower bounds.
    ///
    /// ```
    /// use reach_kinematics::robots::{PANDA_LOWER, PANDA_UPPER};
    /// let space = reach_planning::JointSpace::new(PANDA_LOWER.to_vec(), PANDA_UPPER.to_vec())?;
    /// assert_eq!(space.lower()[5], -0.0175);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// Upper bounds.
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![0.0, -1.0], vec![3.75, 1.0])?;
    /// assert_eq!(space.upper()[0], 3.75);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// Distance weights (all 1 unless set with [`with_weights`](Self::with_weights)).
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![-1.0; 7], vec![1.0; 7])?;
    /// assert_eq!(space.weights(), &[1.0; 7]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Squared weights, as used by [`distance_squared`](Self::distance_squared).
    ///
    /// ```
    /// use reach_planning::JointSpace;
    /// let space = JointSpace::new(vec![0.0], vec![1.0])?.with_weights(vec![3.0])?;
    /// assert_eq!(space.weights_squared(), &[9.0]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn weights_squared(&self) -> &[f64] {
        &self.weights_sq
    }

    /// Whether every weight is 1.
    pub(crate) fn unit_weights(&self) -> bool {
        self.unit_weights
    }

    /// Weighted Euclidean distance, the metric planners use for nearest neighbours and
    /// step sizes.
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![-1.0; 7], vec![1.0; 7])?;
    /// assert_eq!(space.distance(&[0.0; 7], &[0.0; 7]), 0.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        self.distance_squared(a, b).sqrt()
    }

    /// Square of [`distance`](Self::distance) (cheaper; same ordering).
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![-5.0; 2], vec![5.0; 2])?;
    /// assert_eq!(space.distance_squared(&[0.0, 0.0], &[3.0, 4.0]), 25.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn distance_squared(&self, a: &[f64], b: &[f64]) -> f64 {
        if self.wraps {
            weighted_sq_wrapped(a, b, &self.weights_sq, &self.continuous)
        } else {
            weighted_sq(a, b, &self.weights_sq)
        }
    }

    /// Unweighted Euclidean distance in joint units, the short way round for continuous
    /// joints: what motion validation counts its states with.
    ///
    /// ```
    /// use reach_planning::JointSpace;
    /// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?.with_weights(vec![4.0, 1.0])?;
    /// assert_eq!(space.joint_distance(&[0.0, 0.0], &[0.3, 0.4]), 0.5);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn joint_distance(&self, a: &[f64], b: &[f64]) -> f64 {
        if self.wraps {
            a.iter()
                .zip(b)
                .zip(&self.continuous)
                .map(|((x, y), &c)| {
                    let d = if c { wrap(y - x) } else { y - x };
                    d * d
                })
                .sum::<f64>()
                .sqrt()
        } else {
            l2(a, b)
        }
    }

    /// Writes `to - from` into `out`, the short way round (in `[-pi, pi]`) for continuous
    /// joints.
    ///
    /// ```
    /// use reach_planning::JointSpace;
    /// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?.with_continuous(vec![true, false])?;
    /// let mut d = [0.0; 2];
    /// space.difference_into(&[3.0, 0.5], &[-3.0, -0.5], &mut d);
    /// assert!((d[0] - (std::f64::consts::TAU - 6.0)).abs() < 1e-12 && d[1] == -1.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn difference_into(&self, from: &[f64], to: &[f64], out: &mut [f64]) {
        for (j, ((o, &x), &y)) in out.iter_mut().zip(from).zip(to).enumerate() {
            *o = if self.is_continuous(j) {
                wrap(y - x)
            } else {
                y - x
            };
        }
    }

    /// Writes into `out` the state `to` as seen from `from`: continuous joints shifted by a
    /// multiple of 2 pi to within pi of `from`, the others copied. The plain straight line
    /// from `from` to `out` is then the motion [`interpolate`](Self::interpolate) describes.
    ///
    /// ```
    /// use reach_planning::JointSpace;
    /// let space = JointSpace::new(vec![-1.0], vec![1.0])?.with_continuous(vec![true])?;
    /// let mut q = [0.0];
    /// space.unwrap_towards(&[3.0], &[-3.0], &mut q);
    /// assert!((q[0] - (std::f64::consts::TAU - 3.0)).abs() < 1e-12);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn unwrap_towards(&self, from: &[f64], to: &[f64], out: &mut [f64]) {
        for (j, ((o, &x), &y)) in out.iter_mut().zip(from).zip(to).enumerate() {
            *o = if self.is_continuous(j) && (y - x).abs() > PI {
                x + wrap(y - x)
            } else {
                y
            };
        }
    }

    /// Unwraps `path` in place: each waypoint's continuous joints are shifted by multiples
    /// of 2 pi so that they differ from the previous waypoint's by at most pi (the short
    /// way). The first waypoint is kept; a space without continuous joints changes nothing.
    /// Every planner returns its paths unwrapped.
    ///
    /// ```
    /// use reach_planning::{JointSpace, Path};
    /// let space = JointSpace::new(vec![-1.0], vec![1.0])?.with_continuous(vec![true])?;
    /// let mut path = Path::from_waypoints(&[[3.0], [-3.0], [-2.0]])?;
    /// space.unwrap_path(&mut path);
    /// let tau = std::f64::consts::TAU;
    /// assert_eq!(path.first(), Some(&[3.0][..]));
    /// assert!((path.waypoint(1).unwrap()[0] - (tau - 3.0)).abs() < 1e-12);
    /// assert!((path.waypoint(2).unwrap()[0] - (tau - 2.0)).abs() < 1e-12);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn unwrap_path(&self, path: &mut Path) {
        let dof = path.dof();
        if !self.wraps || dof != self.dof() {
            return;
        }
        let flat = path.flat_mut();
        for i in dof..flat.len() {
            let j = i % dof;
            if self.continuous[j] {
                let prev = flat[i - dof];
                let d = flat[i] - prev;
                if d.abs() > PI {
                    flat[i] = prev + wrap(d);
                }
            }
        }
    }

    fn is_continuous(&self, j: usize) -> bool {
        self.wraps && self.continuous.get(j).copied().unwrap_or(false)
    }

    /// Eq. 21 of the seed: `out_j = (1 - t) a_j + t b_j`. Exact at both ends (`t = 0`
    /// gives `a`, `t = 1` gives `b`, bit for bit). A continuous joint more than pi from
    /// `a` turns the short way instead, `a_j + t wrap(b_j - a_j)` (exact at `t = 0`; at
    /// `t = 1` it is `b_j` modulo 2 pi).
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![-5.0; 2], vec![5.0; 2])?;
    /// let mut out = [0.0; 2];
    /// space.interpolate(&[0.0, 1.0], &[2.0, 3.0], 0.25, &mut out);
    /// assert_eq!(out, [0.5, 1.5]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn interpolate(&self, a: &[f64], b: &[f64], t: f64, out: &mut [f64]) {
        lerp_into(a, b, t, out);
        if self.wraps {
            for (j, ((o, &x), &y)) in out.iter_mut().zip(a).zip(b).enumerate() {
                // Only a step over pi needs the short way; shorter ones are already it.
                if self.continuous[j] && (y - x).abs() > PI {
                    *o = x + t * wrap(y - x);
                }
            }
        }
    }

    /// A state drawn uniformly from the bounds, written into `out`.
    ///
    /// ```
    /// use rand::SeedableRng;
    /// use reach_kinematics::robots::{PANDA_LOWER, PANDA_UPPER};
    /// let space = reach_planning::JointSpace::new(PANDA_LOWER.to_vec(), PANDA_UPPER.to_vec())?;
    /// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    /// let mut q = [0.0; 7];
    /// space.sample(&mut rng, &mut q);
    /// assert!(space.contains(&q));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        let n = out.len().min(self.lower.len());
        if n > SAMPLE_WORDS {
            for ((o, &lo), &hi) in out.iter_mut().zip(&self.lower).zip(&self.upper) {
                // `random::<f64>()` is in [0, 1); scaling never panics, even for a locked
                // joint (`random_range` would on an empty range).
                let u: f64 = rng.random();
                *o = lo + u * (hi - lo);
            }
            return;
        }
        // One call for the whole state (through `dyn Rng`, a call a joint cost more than
        // the generator): `fill_bytes` hands out the words `next_u64` would, in order, and
        // each becomes the `f64` that `random::<f64>()` makes of it, so the samples are
        // those of a call a joint.
        let mut bytes = [0u8; 8 * SAMPLE_WORDS];
        rng.fill_bytes(&mut bytes[..8 * n]);
        let bounds = self.lower.iter().zip(&self.upper);
        for ((o, (&lo, &hi)), word) in out.iter_mut().zip(bounds).zip(bytes.chunks_exact(8)) {
            let mut w = [0u8; 8];
            w.copy_from_slice(word);
            *o = lo + unit_f64(u64::from_le_bytes(w)) * (hi - lo);
        }
    }

    /// A state drawn near the straight segment `a` -> `b` (the short way round for
    /// continuous joints), written into `out`: the segment's point at a parameter drawn
    /// uniformly from [0, 1), moved along each joint by an offset drawn uniformly from
    /// [-`spread`, `spread`], then brought into the bounds (clamped; a continuous joint's
    /// angle wrapped into [-pi, pi]). One call to the generator for up to 15 joints.
    ///
    /// With `spread` 0 every state lies on the segment; a NaN entry (from a NaN `spread`
    /// or end) becomes the lower bound, as in [`clamp`](Self::clamp).
    ///
    /// ```
    /// use rand::SeedableRng;
    /// let space = reach_planning::JointSpace::new(vec![-2.0; 2], vec![2.0; 2])?;
    /// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    /// let mut q = [0.0; 2];
    /// space.sample_near_segment(&mut rng, &[-1.0, 0.0], &[1.0, 0.0], 0.25, &mut q);
    /// assert!(q[0] >= -1.25 && q[0] <= 1.25 && q[1].abs() <= 0.25);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn sample_near_segment<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        a: &[f64],
        b: &[f64],
        spread: f64,
        out: &mut [f64],
    ) {
        let n = out.len().min(self.lower.len());
        if n >= SAMPLE_WORDS || self.wraps {
            // A word a call, and the continuous joints' wrapping.
            let t: f64 = rng.random();
            self.interpolate(a, b, t, &mut out[..n]);
            for (j, o) in out[..n].iter_mut().enumerate() {
                *o += spread * (2.0 * rng.random::<f64>() - 1.0);
                if self.is_continuous(j) && o.is_finite() {
                    *o = wrap(*o);
                }
            }
            self.clamp(&mut out[..n]);
            return;
        }
        // One call for the parameter and every offset, the words in `random::<f64>()`'s
        // order; `max` before `min` also takes a NaN to the lower bound.
        let mut bytes = [0u8; 8 * SAMPLE_WORDS];
        rng.fill_bytes(&mut bytes[..8 * (n + 1)]);
        let mut words = bytes.chunks_exact(8).map(|w| {
            let mut x = [0u8; 8];
            x.copy_from_slice(w);
            unit_f64(u64::from_le_bytes(x))
        });
        let t = words.next().unwrap_or(0.0);
        let bounds = self.lower.iter().zip(&self.upper);
        for ((o, (&lo, &hi)), (u, (&x, &y))) in
            out.iter_mut().zip(bounds).zip(words.zip(a.iter().zip(b)))
        {
            let q = (1.0 - t) * x + t * y + spread * (2.0 * u - 1.0);
            *o = q.max(lo).min(hi);
        }
    }

    /// Whether `q` has `dof` finite entries inside the bounds.
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![0.0], vec![1.0])?;
    /// assert!(space.contains(&[1.0]));
    /// assert!(!space.contains(&[1.5]));
    /// assert!(!space.contains(&[f64::NAN]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn contains(&self, q: &[f64]) -> bool {
        self.check_state("state", q).is_ok()
    }

    /// Clamps each entry of `q` into its bounds (NaN entries become the lower bound).
    /// Continuous joints keep any finite value.
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![0.0; 2], vec![1.0; 2])?;
    /// let mut q = [2.0, -1.0];
    /// space.clamp(&mut q);
    /// assert_eq!(q, [1.0, 0.0]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn clamp(&self, q: &mut [f64]) {
        for (j, ((x, &lo), &hi)) in q.iter_mut().zip(&self.lower).zip(&self.upper).enumerate() {
            *x = if x.is_nan() {
                lo
            } else if self.is_continuous(j) {
                // Any finite angle is inside; infinities come back to the seam.
                x.clamp(-f64::MAX, f64::MAX)
            } else {
                x.clamp(lo, hi)
            };
        }
    }

    /// Checks that `q` has `dof` finite entries inside the bounds (any finite value for a
    /// continuous joint); `what` names it in the error.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`], [`PlanError::NonFinite`] or [`PlanError::OutOfBounds`].
    ///
    /// ```
    /// use reach_planning::{JointSpace, PlanError};
    /// let space = JointSpace::new(vec![0.0; 2], vec![1.0; 2])?;
    /// assert!(space.check_state("start", &[0.5, 0.5]).is_ok());
    /// assert!(matches!(
    ///     space.check_state("start", &[0.5]),
    ///     Err(PlanError::WrongLength { expected: 2, got: 1, .. })
    /// ));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn check_state(&self, what: &'static str, q: &[f64]) -> Result<(), PlanError> {
        check_len(what, self.dof(), q.len())?;
        check_finite(what, q)?;
        for (joint, ((&value, &lower), &upper)) in
            q.iter().zip(&self.lower).zip(&self.upper).enumerate()
        {
            if !self.is_continuous(joint) && (value < lower || value > upper) {
                return Err(PlanError::OutOfBounds {
                    what,
                    joint,
                    value,
                    lower,
                    upper,
                });
            }
        }
        Ok(())
    }

    /// Length of the diagonal of the bounds box in the weighted metric, the natural scale
    /// for step sizes. A continuous joint counts with its largest distance, pi.
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![0.0; 2], vec![3.0, 4.0])?;
    /// assert_eq!(space.extent(), 5.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn extent(&self) -> f64 {
        if !self.wraps {
            return self.distance(&self.lower, &self.upper);
        }
        (0..self.dof())
            .map(|j| {
                let span = if self.continuous[j] {
                    PI
                } else {
                    self.upper[j] - self.lower[j]
                };
                self.weights_sq[j] * span * span
            })
            .sum::<f64>()
            .sqrt()
    }
}

/// Plain (unweighted) Euclidean distance in joint units; motion validation counts its
/// states with this so a resolution in radians means radians whatever the weights.
pub(crate) fn l2(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

pub(crate) fn weighted_sq(a: &[f64], b: &[f64], w_sq: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(w_sq)
        .map(|((x, y), w)| w * (x - y) * (x - y))
        .sum()
}

/// As [`weighted_sq`], the short way round for the joints flagged in `continuous`.
pub(crate) fn weighted_sq_wrapped(a: &[f64], b: &[f64], w_sq: &[f64], continuous: &[bool]) -> f64 {
    a.iter()
        .zip(b)
        .zip(w_sq)
        .zip(continuous)
        .map(|(((x, y), w), &c)| {
            let d = if c { wrap(x - y) } else { x - y };
            w * d * d
        })
        .sum()
}

/// `d` shifted by a multiple of 2 pi into `[-pi, pi]`.
pub(crate) fn wrap(d: f64) -> f64 {
    d - TAU * (d / TAU).round()
}

/// States of at most this many joints are sampled with one call to the generator.
const SAMPLE_WORDS: usize = 16;

/// The `f64` in [0, 1) that `rand`'s `random::<f64>()` makes of the word `x`: its top 53
/// bits over 2^53.
fn unit_f64(x: u64) -> f64 {
    (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

pub(crate) fn lerp_into(a: &[f64], b: &[f64], t: f64, out: &mut [f64]) {
    for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
        // This form is exact at t = 0 and t = 1, unlike `x + t * (y - x)` at t = 1.
        *o = (1.0 - t) * x + t * y;
    }
}

pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), PlanError> {
    if expected == got {
        Ok(())
    } else {
        Err(PlanError::WrongLength {
            what,
            expected,
            got,
        })
    }
}

pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<(), PlanError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(PlanError::NonFinite { what, index }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::{RngExt, SeedableRng};

    /// `sample` draws what one `random::<f64>()` a joint would, from either generator, also
    /// after a 32-bit draw and across the generators' blocks.
    #[test]
    fn one_call_samples_equal_a_call_a_joint() {
        fn check(rng_a: &mut dyn Rng, rng_b: &mut dyn Rng, dof: usize) {
            let space = JointSpace::new(vec![-2.0; dof], vec![3.0; dof]).unwrap();
            let mut q = vec![0.0; dof];
            for round in 0..100 {
                if round == 37 {
                    rng_a.next_u32();
                    rng_b.next_u32();
                }
                space.sample(rng_a, &mut q);
                let expected: Vec<f64> = (0..dof)
                    .map(|_| -2.0 + rng_b.random::<f64>() * 5.0)
                    .collect();
                assert_eq!(q, expected, "dof {dof}, round {round}");
            }
        }
        for dof in [1, 7, SAMPLE_WORDS, SAMPLE_WORDS + 3] {
            check(
                &mut rand_chacha::ChaCha8Rng::seed_from_u64(3),
                &mut rand_chacha::ChaCha8Rng::seed_from_u64(3),
                dof,
            );
            check(
                &mut crate::BatchRng::seed_from_u64(3),
                &mut crate::BatchRng::seed_from_u64(3),
                dof,
            );
        }
    }

    /// A state near a segment is the segment's point at the first word's parameter, moved
    /// by one word a joint, clamped: drawn with one call, and inside the bounds.
    #[test]
    fn near_segment_samples_follow_their_words_and_stay_inside() {
        let mut runner = proptest::test_runner::TestRunner::default();
        let strategy = (1usize..=SAMPLE_WORDS + 3, 0.0..2.0f64, any::<u64>());
        runner
            .run(&strategy, |(dof, spread, seed)| {
                let lower: Vec<f64> = (0..dof).map(|j| -1.0 - 0.1 * j as f64).collect();
                let upper: Vec<f64> = (0..dof).map(|j| 1.5 + 0.2 * j as f64).collect();
                let space = JointSpace::new(lower.clone(), upper.clone()).unwrap();
                let mut draw = crate::BatchRng::seed_from_u64(seed);
                let (mut a, mut b) = (vec![0.0; dof], vec![0.0; dof]);
                space.sample(&mut draw, &mut a);
                space.sample(&mut draw, &mut b);
                let mut rng = crate::BatchRng::seed_from_u64(seed ^ 1);
                let mut words = crate::BatchRng::seed_from_u64(seed ^ 1);
                let mut q = vec![0.0; dof];
                for _ in 0..20 {
                    space.sample_near_segment(&mut rng, &a, &b, spread, &mut q);
                    let t: f64 = words.random();
                    for j in 0..dof {
                        let point = (1.0 - t) * a[j] + t * b[j];
                        let offset = spread * (2.0 * words.random::<f64>() - 1.0);
                        let expected = (point + offset).clamp(lower[j], upper[j]);
                        prop_assert_eq!(q[j], expected, "joint {}", j);
                        let (lo, hi) = (a[j].min(b[j]), a[j].max(b[j]));
                        prop_assert!(q[j] >= lo - spread && q[j] <= hi + spread);
                    }
                    prop_assert!(space.contains(&q));
                }
                Ok(())
            })
            .unwrap();
    }

    /// Across the seam, the states lie near the short arc; with no spread, on it.
    #[test]
    fn near_segment_samples_take_the_short_way_round() {
        let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])
            .unwrap()
            .with_continuous(vec![true, false])
            .unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut q = [0.0; 2];
        for spread in [0.0, 0.1] {
            for _ in 0..200 {
                space.sample_near_segment(&mut rng, &[3.0, 0.5], &[-3.0, 0.5], spread, &mut q);
                // The short arc from 3 to -3 passes pi: within 0.14 of it.
                let from_pi = wrap(q[0] - PI).abs();
                assert!(from_pi <= PI - 3.0 + spread + 1e-12, "{q:?}");
                assert!((-PI..=PI).contains(&q[0]), "{q:?}");
                assert!((q[1] - 0.5).abs() <= spread + 1e-12, "{q:?}");
                assert!(space.contains(&q));
            }
        }
        // NaN ends or spreads come out at the lower bound, not NaN.
        space.sample_near_segment(&mut rng, &[0.0, 0.0], &[0.0, 0.0], f64::NAN, &mut q);
        assert_eq!(q, [-PI, -1.0]);
    }
}
