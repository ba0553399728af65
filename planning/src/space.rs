//! The configuration space: joint bounds, distance, interpolation and sampling.

use rand::{Rng, RngExt};

use crate::PlanError;

/// A box-shaped joint space `[lower, upper]` (radians, or metres for prismatic joints),
/// with optional per-joint weights for the distance.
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
        })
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
        weighted_sq(a, b, &self.weights_sq)
    }

    /// Eq. 21 of the seed: `out_j = (1 - t) a_j + t b_j`. Exact at both ends (`t = 0`
    /// gives `a`, `t = 1` gives `b`, bit for bit).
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
        for ((o, &lo), &hi) in out.iter_mut().zip(&self.lower).zip(&self.upper) {
            // `random::<f64>()` is in [0, 1); scaling never panics, even for a locked joint
            // (`random_range` would on an empty range).
            let u: f64 = rng.random();
            *o = lo + u * (hi - lo);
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
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![0.0; 2], vec![1.0; 2])?;
    /// let mut q = [2.0, -1.0];
    /// space.clamp(&mut q);
    /// assert_eq!(q, [1.0, 0.0]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn clamp(&self, q: &mut [f64]) {
        for ((x, &lo), &hi) in q.iter_mut().zip(&self.lower).zip(&self.upper) {
            *x = if x.is_nan() { lo } else { x.clamp(lo, hi) };
        }
    }

    /// Checks that `q` has `dof` finite entries inside the bounds; `what` names it in the
    /// error.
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
            if value < lower || value > upper {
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
    /// for step sizes.
    ///
    /// ```
    /// let space = reach_planning::JointSpace::new(vec![0.0; 2], vec![3.0, 4.0])?;
    /// assert_eq!(space.extent(), 5.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn extent(&self) -> f64 {
        self.distance(&self.lower, &self.upper)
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
