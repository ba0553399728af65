//! A closed-form IK for the Franka Emika Panda: every solution for a pose at a given q7, and a
//! q7 sweep for the pose alone.
//!
//! The geometry is that of He and Liu (2021), "Analytical inverse kinematics for Franka Emika
//! Panda": with q7 fixed the flange pose gives frame 6, hence the wrist point W where axes 5
//! and 6 meet. The shoulder point S (where axes 1, 2, 3 meet) is fixed, so |SW| fixes q4
//! (the triangle S, elbow, W has two fixed sides). The elbow then lies on a circle about SW;
//! the angle psi on that circle is fixed by axis 5 having to be perpendicular to axis 6. Frame 4
//! follows from the triangle, q5 and q6 from frame 6 seen from frame 4, and q1, q2, q3 from
//! frame 3 (two shoulder branches). Up to two q4, two psi and two shoulder branches: at most
//! eight solutions per q7. The derivation here is this crate's own (see `docs/ik.md`).

use crate::IkError;
use crate::solver::{IkReport, IkSolver, Limits, Tolerance, check_output, check_target, residuals};
use nalgebra::{Isometry3, IsometryMatrix3, Matrix3, Rotation3, Translation3, Vector2, Vector3};
use reach_kinematics::{Chain, ChainData, JointKind};
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::sync::Arc;

// Franka's modified-DH parameters (m): d1, d3, a4 (= -a5), d5, a7 and the flange offset.
const D1: f64 = 0.333;
const D3: f64 = 0.316;
const A4: f64 = 0.0825;
const D5: f64 = 0.384;
const A7: f64 = 0.088;
const D_FLANGE: f64 = 0.107;

/// Most solutions the Panda has for one pose and one q7: two elbow angles q4, two positions
/// of the elbow on its circle about the shoulder-wrist line, two shoulder branches.
///
/// ```
/// assert_eq!(reach_ik::MAX_PANDA_SOLUTIONS, 2 * 2 * 2);
/// ```
pub const MAX_PANDA_SOLUTIONS: usize = 8;

/// Solutions of the closed-form Panda IK for one pose: a fixed-capacity buffer (no
/// allocation), ordered by [`PandaSolutions::sort_by_distance`] when a seed is known.
///
/// ```
/// let mut s = reach_ik::PandaSolutions::new();
/// assert!(s.is_empty() && s.len() == 0);
/// assert!(s.push([0.0; 7]));
/// assert_eq!(s.first(), Some(&[0.0; 7]));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PandaSolutions {
    q: [[f64; 7]; MAX_PANDA_SOLUTIONS],
    len: usize,
}

impl Default for PandaSolutions {
    fn default() -> Self {
        Self::new()
    }
}

impl PandaSolutions {
    /// An empty buffer.
    ///
    /// ```
    /// assert_eq!(reach_ik::PandaSolutions::new().len(), 0);
    /// ```
    pub fn new() -> Self {
        PandaSolutions {
            q: [[0.0; 7]; MAX_PANDA_SOLUTIONS],
            len: 0,
        }
    }

    /// Number of solutions held.
    ///
    /// ```
    /// let mut s = reach_ik::PandaSolutions::new();
    /// s.push([1.0; 7]);
    /// assert_eq!(s.len(), 1);
    /// ```
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the buffer holds no solution.
    ///
    /// ```
    /// assert!(reach_ik::PandaSolutions::new().is_empty());
    /// ```
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The solutions held.
    ///
    /// ```
    /// let mut s = reach_ik::PandaSolutions::new();
    /// s.push([2.0; 7]);
    /// assert_eq!(s.as_slice(), &[[2.0; 7]]);
    /// ```
    pub fn as_slice(&self) -> &[[f64; 7]] {
        &self.q[..self.len]
    }

    /// The first solution (the nearest to the seed after sorting).
    ///
    /// ```
    /// assert_eq!(reach_ik::PandaSolutions::new().first(), None);
    /// ```
    pub fn first(&self) -> Option<&[f64; 7]> {
        self.as_slice().first()
    }

    /// Empties the buffer.
    ///
    /// ```
    /// let mut s = reach_ik::PandaSolutions::new();
    /// s.push([0.0; 7]);
    /// s.clear();
    /// assert!(s.is_empty());
    /// ```
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Appends a solution; `false` (and nothing stored) when the buffer is full.
    ///
    /// ```
    /// let mut s = reach_ik::PandaSolutions::new();
    /// for _ in 0..reach_ik::MAX_PANDA_SOLUTIONS { assert!(s.push([0.0; 7])); }
    /// assert!(!s.push([0.0; 7]));
    /// ```
    pub fn push(&mut self, q: [f64; 7]) -> bool {
        if self.len == MAX_PANDA_SOLUTIONS {
            return false;
        }
        self.q[self.len] = q;
        self.len += 1;
        true
    }

    /// Keeps only the solutions for which `keep` is true, in order.
    ///
    /// ```
    /// let mut s = reach_ik::PandaSolutions::new();
    /// s.push([1.0; 7]);
    /// s.push([-1.0; 7]);
    /// s.retain(|q| q[0] > 0.0);
    /// assert_eq!(s.as_slice(), &[[1.0; 7]]);
    /// ```
    pub fn retain(&mut self, mut keep: impl FnMut(&[f64; 7]) -> bool) {
        let mut kept = 0;
        for i in 0..self.len {
            if keep(&self.q[i]) {
                self.q[kept] = self.q[i];
                kept += 1;
            }
        }
        self.len = kept;
    }

    /// Orders the solutions by Euclidean joint distance to `seed`, nearest first.
    ///
    /// ```
    /// let mut s = reach_ik::PandaSolutions::new();
    /// s.push([1.0; 7]);
    /// s.push([0.1; 7]);
    /// s.sort_by_distance(&[0.0; 7]);
    /// assert_eq!(s.first(), Some(&[0.1; 7]));
    /// ```
    pub fn sort_by_distance(&mut self, seed: &[f64]) {
        let distance =
            |q: &[f64; 7]| -> f64 { q.iter().zip(seed).map(|(a, b)| (a - b).powi(2)).sum() };
        self.q[..self.len].sort_by(|a, b| distance(a).total_cmp(&distance(b)));
    }
}

/// Options of [`PandaIk`].
///
/// ```
/// let o = reach_ik::PandaIkOptions::default();
/// assert!(o.q7_step > 0.0 && o.q7_step < 0.1);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PandaIkOptions {
    /// The tolerance a solution is checked against (by the chain's own forward kinematics).
    pub tolerance: Tolerance,
    /// Spacing of the q7 sweep (rad): it ends up sampling joint 7's whole range at least
    /// this densely, stopping at the first q7 with a solution within the limits.
    pub q7_step: f64,
    /// Samples at `q7_step`, `2 q7_step`, ... on either side of the seed's q7 tried right
    /// after it, before the sweep spreads over the range: a seed near a solution (tracking)
    /// then gets the solution nearest it.
    pub local_samples: usize,
}

impl Default for PandaIkOptions {
    fn default() -> Self {
        PandaIkOptions {
            tolerance: Tolerance::default(),
            q7_step: 0.05,
            local_samples: 2,
        }
    }
}

/// The closed-form Panda solver: all solutions for a pose at a given q7
/// ([`PandaIk::solve_q7`]) and, as an [`IkSolver`], a q7 sweep that returns the solution
/// nearest the seed at the first q7 (nearest the seed's q7) that has one within the limits.
///
/// It accepts any chain whose forward kinematics is the Panda's between its base transform
/// and some fixed tool transform ([`robots::panda`](reach_kinematics::robots::panda),
/// [`robots::panda_dh`](reach_kinematics::robots::panda_dh), either with another base or
/// tool); other chains are [`IkError::UnsupportedChain`].
///
/// ```
/// use reach_ik::{IkSolver, PandaIk, PandaSolutions};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let q = [0.4, -0.3, 0.5, -2.0, 0.3, 1.9, 0.7];
/// let target = chain.forward_kinematics(&q, &mut chain.new_data())?;
/// let mut ik = PandaIk::new(chain.clone())?;
/// let mut all = PandaSolutions::new();
/// ik.solve_q7(&target, 0.7, Some(&q), &mut all)?;
/// let nearest = all.first().unwrap();
/// assert!(nearest.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9));
/// # Ok::<(), reach_ik::IkError>(())
/// ```
#[derive(Clone, Debug)]
pub struct PandaIk {
    chain: Arc<Chain>,
    limits: Limits,
    options: PandaIkOptions,
    base_inverse: IsometryMatrix3<f64>,
    tool_inverse: IsometryMatrix3<f64>,
    data: ChainData,
    scratch: PandaSolutions,
    near_miss: Option<(f64, [f64; 7])>,
}

impl PandaIk {
    /// The closed-form solver for a Panda `chain`, with default options.
    ///
    /// ```
    /// assert!(reach_ik::PandaIk::new(reach_kinematics::robots::panda_dh()).is_ok());
    /// ```
    pub fn new(chain: impl Into<Arc<Chain>>) -> Result<Self, IkError> {
        Self::with_options(chain, PandaIkOptions::default())
    }

    /// The closed-form solver with `options`.
    ///
    /// ```
    /// use reach_ik::{IkError, PandaIk, PandaIkOptions};
    /// let bad = PandaIkOptions { q7_step: 0.0, ..Default::default() };
    /// let r = PandaIk::with_options(reach_kinematics::robots::panda(), bad);
    /// assert!(matches!(r, Err(IkError::ZeroBudget { .. })));
    /// ```
    pub fn with_options(
        chain: impl Into<Arc<Chain>>,
        options: PandaIkOptions,
    ) -> Result<Self, IkError> {
        let chain = chain.into();
        options.tolerance.check()?;
        if options.q7_step == 0.0 {
            return Err(IkError::ZeroBudget { what: "q7_step" });
        }
        if !(options.q7_step.is_finite() && options.q7_step > 0.0) {
            return Err(IkError::InvalidOption {
                name: "q7_step",
                reason: format!("{} is not a positive finite number", options.q7_step),
            });
        }
        let (base, tool) = fit_panda(&chain)?;
        Ok(PandaIk {
            limits: Limits::of(&chain),
            options,
            base_inverse: base.inverse(),
            tool_inverse: tool.inverse(),
            data: chain.new_data(),
            scratch: PandaSolutions::new(),
            near_miss: None,
            chain,
        })
    }

    /// The options.
    ///
    /// ```
    /// let ik = reach_ik::PandaIk::new(reach_kinematics::robots::panda())?;
    /// assert_eq!(ik.options().q7_step, 0.05);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn options(&self) -> &PandaIkOptions {
        &self.options
    }

    /// Every solution for `target` with joint 7 at `q7`, written into `out` (emptied first),
    /// nearest to `seed` first when a seed is given. Joint values are shifted by 2 pi into
    /// their limits where that helps; solutions outside the limits are kept (filter them with
    /// [`PandaSolutions::retain`] and [`Chain::within_limits`]). Returns how many there are;
    /// zero when the wrist point is out of reach for this q7.
    ///
    /// ```
    /// use reach_ik::{PandaIk, PandaSolutions};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let target = chain.forward_kinematics(&robots::PANDA_NEUTRAL, &mut chain.new_data())?;
    /// let ik = PandaIk::new(chain.clone())?;
    /// let mut all = PandaSolutions::new();
    /// let n = ik.solve_q7(&target, 0.785, None, &mut all)?;
    /// assert!(n >= 2 && n <= 8);
    /// let mut data = chain.new_data();
    /// for q in all.as_slice() {
    ///     let pose = chain.forward_kinematics(q, &mut data)?;
    ///     let (d, a) = reach_ik::distance_and_angle(&pose, &target);
    ///     assert!(d < 1e-9 && a < 1e-9);
    /// }
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn solve_q7(
        &self,
        target: &Isometry3<f64>,
        q7: f64,
        seed: Option<&[f64]>,
        out: &mut PandaSolutions,
    ) -> Result<usize, IkError> {
        let target = check_target(target)?;
        if !q7.is_finite() {
            return Err(IkError::InvalidOption {
                name: "q7",
                reason: format!("{q7} is not finite"),
            });
        }
        if let Some(seed) = seed {
            self.chain
                .check_joints(seed)
                .map_err(|source| IkError::InvalidSeed { source })?;
        }
        let flange = self.base_inverse * target * self.tool_inverse;
        out.clear();
        solve_flange(&flange, q7, &self.limits, false, out);
        if let Some(seed) = seed {
            out.sort_by_distance(seed);
        }
        Ok(out.len())
    }

    /// The q7 values of the sweep from `q7_seed`: the seed's value, `local_samples` steps on
    /// either side, then a van der Corput sequence over joint 7's range shifted to start at
    /// the seed (half-way round, then the quarters, ...), so that wide feasible q7 intervals
    /// are hit within a few samples and the whole range ends up covered at `q7_step`.
    fn q7_samples(&self, q7_seed: f64) -> impl Iterator<Item = f64> + use<> {
        let (lo, hi) = (self.limits.lower[6], self.limits.upper[6]);
        self.q7_samples_within(q7_seed, lo, hi)
    }

    /// [`PandaIk::q7_samples`] over joint 7's limits `lo..=hi`.
    fn q7_samples_within(
        &self,
        q7_seed: f64,
        lo: f64,
        hi: f64,
    ) -> impl Iterator<Item = f64> + use<> {
        let (range, step) = (hi - lo, self.options.q7_step);
        let count = if range.is_finite() && range > 0.0 {
            ((range / step).ceil() as usize)
                .clamp(1, 1 << 20)
                .next_power_of_two()
        } else {
            1
        };
        let seed = q7_seed.clamp(lo, hi);
        let start = if range > 0.0 {
            (seed - lo) / range
        } else {
            0.0
        };
        let local = (1..=self.options.local_samples)
            .flat_map(move |k| [seed + k as f64 * step, seed - k as f64 * step])
            .filter(move |v| (lo..=hi).contains(v));
        let spread = (1..count).map(move |k| {
            let u = start + radical_inverse(k);
            let u = if u >= 1.0 { u - 1.0 } else { u };
            lo + u * range
        });
        std::iter::once(seed).chain(local).chain(spread)
    }

    /// Runs the sweep: the in-limit solution nearest `seed` at the first q7 that has one,
    /// and how many q7 values were tried. Remembers the nearest miss (the solution with the
    /// smallest limit violation) for [`PandaIk::nearest_miss`].
    fn sweep(&mut self, flange: &IsometryMatrix3<f64>, seed: &[f64]) -> (Option<[f64; 7]>, usize) {
        let mut tried = 0;
        for q7 in self.q7_samples(seed[6]) {
            tried += 1;
            self.scratch.clear();
            solve_flange(flange, q7, &self.limits, true, &mut self.scratch);
            if !self.scratch.is_empty() {
                self.scratch.sort_by_distance(seed);
                return (self.scratch.first().copied(), tried);
            }
        }
        (None, tried)
    }

    /// The geometric solution over the sweep that violates the limits least (a second pass
    /// without pruning, run only after a failed sweep).
    fn find_nearest_miss(&mut self, flange: &IsometryMatrix3<f64>, seed: &[f64]) {
        self.near_miss = None;
        for q7 in self.q7_samples(seed[6]) {
            self.scratch.clear();
            solve_flange(flange, q7, &self.limits, false, &mut self.scratch);
            for q in self.scratch.as_slice() {
                let v = self.limits.violation(q);
                if self.near_miss.is_none_or(|(best, _)| v < best) {
                    self.near_miss = Some((v, *q));
                }
            }
        }
    }

    /// After a failed [`IkSolver::solve`]: the geometric solution, over the whole sweep, that
    /// violates the joint limits least (summed violation in rad; 0 for a solution within the
    /// limits that missed the tolerance near a singularity). The solve leaves it, clamped into
    /// the limits, in its output: a good seed for a numeric solver. `None` when no q7 gave any
    /// solution.
    ///
    /// ```
    /// use reach_ik::{IkSolver, PandaIk};
    /// use nalgebra::Isometry3;
    /// let mut ik = PandaIk::new(reach_kinematics::robots::panda())?;
    /// let far = Isometry3::translation(2.0, 0.0, 0.5); // beyond the arm's reach
    /// let mut q = [0.0; 7];
    /// assert!(ik.solve(&far, &ik.chain().mid_limits(), &mut q).is_err());
    /// assert!(ik.nearest_miss().is_none());
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn nearest_miss(&self) -> Option<(f64, [f64; 7])> {
        self.near_miss
    }
}

impl PandaIk {
    /// [`IkSolver::solve_all`] in closed form: every branch at each q7 of the sweep (the
    /// reference's q7 first, then spreading over the range), nearest the reference first.
    fn solve_all_closed_form(
        &mut self,
        target: &Isometry3<f64>,
        reference: &[f64],
        options: &crate::SolveAllOptions,
        valid: &mut dyn FnMut(&[f64]) -> bool,
        out: &mut Vec<f64>,
    ) -> Result<usize, IkError> {
        let checked = check_target(target)?;
        let flange = self.base_inverse * checked * self.tool_inverse;
        // Taken out for the call (the residuals borrow `self` mutably): no copies per call.
        let limits = std::mem::take(&mut self.limits);
        let chain = self.chain.clone();
        let found = crate::multi::Collector::new(
            &chain,
            (&limits.lower, &limits.upper),
            reference,
            options,
            out,
        );
        let result =
            found.map(|found| self.collect_closed_form(&checked, &flange, &limits, found, valid));
        self.limits = limits;
        result
    }

    /// The closed form's sweep over q7 into `found`, until it is full.
    fn collect_closed_form(
        &mut self,
        checked: &IsometryMatrix3<f64>,
        flange: &IsometryMatrix3<f64>,
        limits: &Limits,
        mut found: crate::multi::Collector<'_>,
        valid: &mut dyn FnMut(&[f64]) -> bool,
    ) -> usize {
        let tolerance = self.options.tolerance;
        let q7_seed = found.reference().get(6).copied().unwrap_or(0.0);
        let (lo, hi) = (limits.lower[6], limits.upper[6]);
        for q7 in self.q7_samples_within(q7_seed, lo, hi) {
            self.scratch.clear();
            solve_flange(flange, q7, limits, true, &mut self.scratch);
            let branches = self.scratch;
            for q in branches.as_slice() {
                let mut q = *q;
                // The limits and repeats first: they cost no forward kinematics.
                if !found.admits(&mut q) {
                    continue;
                }
                // Near a singularity a branch can miss the pose: keep only exact ones.
                let (d, a) = self.residuals(checked, &q);
                if tolerance.accepts(d, a) {
                    found.offer(&mut q, valid);
                }
            }
            if found.full() {
                break;
            }
        }
        found.finish()
    }
}

impl IkSolver for PandaIk {
    fn chain(&self) -> &Arc<Chain> {
        &self.chain
    }

    fn lower_limits(&self) -> &[f64] {
        &self.limits.lower
    }

    fn upper_limits(&self) -> &[f64] {
        &self.limits.upper
    }

    fn set_limits(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), IkError> {
        self.limits = Limits::new(&self.chain, lower, upper)?;
        Ok(())
    }

    fn tolerance(&self) -> Tolerance {
        self.options.tolerance
    }

    fn solve_all(
        &mut self,
        target: &Isometry3<f64>,
        reference: &[f64],
        options: &crate::SolveAllOptions,
        valid: &mut dyn FnMut(&[f64]) -> bool,
        out: &mut Vec<f64>,
    ) -> Result<usize, IkError> {
        self.solve_all_closed_form(target, reference, options, valid, out)
    }

    fn solve(
        &mut self,
        target: &Isometry3<f64>,
        seed: &[f64],
        q_out: &mut [f64],
    ) -> Result<IkReport, IkError> {
        let target = check_target(target)?;
        self.limits.check_seed(&self.chain, seed)?;
        check_output(&self.chain, q_out)?;
        let flange = self.base_inverse * target * self.tool_inverse;
        self.near_miss = None;
        let (found, tried) = self.sweep(&flange, seed);
        match found {
            // In the limits but, near a singularity, not within tolerance: still the best
            // candidate to hand on.
            Some(q) => self.near_miss = Some((0.0, q)),
            None => self.find_nearest_miss(&flange, seed),
        }
        let q = match self.near_miss.map(|(_, q)| q) {
            Some(q) => q,
            None => {
                q_out.copy_from_slice(seed);
                return Err(self.not_converged(&target, q_out, tried));
            }
        };
        q_out.copy_from_slice(&q);
        self.limits.clamp(q_out);
        let (position_error, angle_error) = self.residuals(&target, q_out);
        if found.is_some() && self.options.tolerance.accepts(position_error, angle_error) {
            return Ok(IkReport {
                iterations: tried,
                restarts: 0,
                position_error,
                angle_error,
            });
        }
        Err(IkError::NotConverged {
            iterations: tried,
            position_error,
            angle_error,
        })
    }
}

impl PandaIk {
    fn residuals(&mut self, target: &IsometryMatrix3<f64>, q: &[f64]) -> (f64, f64) {
        match self.chain.update_frames(q, &mut self.data) {
            Ok(()) => residuals(self.data.tool_pose(), target),
            Err(_) => (f64::INFINITY, f64::INFINITY),
        }
    }

    fn not_converged(&mut self, target: &IsometryMatrix3<f64>, q: &[f64], tried: usize) -> IkError {
        let (position_error, angle_error) = self.residuals(target, q);
        IkError::NotConverged {
            iterations: tried,
            position_error,
            angle_error,
        }
    }
}

impl Limits {
    /// Summed distance of `q` outside the limits (0 within them).
    pub(crate) fn contains_one(&self, i: usize, v: f64) -> bool {
        v >= self.lower[i] && v <= self.upper[i]
    }

    pub(crate) fn violation(&self, q: &[f64]) -> f64 {
        q.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(v, (lo, hi))| (lo - v).max(v - hi).max(0.0))
            .sum()
    }
}

/// The Panda's flange pose (`panda_link8` in `panda_link0`) by Franka's modified DH table.
fn flange_pose(q: &[f64]) -> IsometryMatrix3<f64> {
    // (alpha_{i-1}, a_{i-1}, d_i) per joint, then the flange.
    const TABLE: [(f64, f64, f64); 7] = [
        (0.0, 0.0, D1),
        (-FRAC_PI_2, 0.0, 0.0),
        (FRAC_PI_2, 0.0, D3),
        (FRAC_PI_2, A4, 0.0),
        (-FRAC_PI_2, -A4, D5),
        (FRAC_PI_2, 0.0, 0.0),
        (FRAC_PI_2, A7, 0.0),
    ];
    let mut pose = IsometryMatrix3::identity();
    for (&(alpha, a, d), &theta) in TABLE.iter().zip(q) {
        pose *= IsometryMatrix3::from_parts(
            Translation3::identity(),
            Rotation3::from_axis_angle(&Vector3::x_axis(), alpha),
        ) * Translation3::new(a, 0.0, 0.0)
            * Rotation3::from_axis_angle(&Vector3::z_axis(), theta)
            * Translation3::new(0.0, 0.0, d);
    }
    pose * Translation3::new(0.0, 0.0, D_FLANGE)
}

/// Checks that `chain` is a Panda between its base transform and a fixed tool transform, and
/// returns both: `chain FK(q) = base * flange(q) * tool`.
fn fit_panda(chain: &Chain) -> Result<(IsometryMatrix3<f64>, IsometryMatrix3<f64>), IkError> {
    let unsupported = |reason: String| IkError::UnsupportedChain { reason };
    if chain.dof() != 7
        || chain
            .joints()
            .iter()
            .any(|j| j.kind() == JointKind::Prismatic)
    {
        return Err(unsupported(format!(
            "the Panda has 7 revolute joints; `{}` has {} joints",
            chain.name(),
            chain.dof()
        )));
    }
    let mut data = chain.new_data();
    let base = *chain.base();
    let reference = [0.0, 0.0, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, 0.0];
    chain.update_frames(&reference, &mut data)?;
    let tool = flange_pose(&reference).inverse() * base.inverse() * data.tool_pose();
    let probes = [
        [0.3, -0.7, 1.1, -2.0, -0.4, 1.2, 0.9],
        [-1.9, 1.2, -0.6, -0.8, 2.1, 3.1, -2.2],
        [2.5, 0.1, 2.4, -2.9, -2.6, 0.3, 1.7],
    ];
    for q in &probes {
        chain.update_frames(q, &mut data)?;
        let model = base * flange_pose(q) * tool;
        let gap = (model.to_homogeneous() - data.tool_pose().to_homogeneous()).amax();
        if gap > 1e-9 {
            return Err(unsupported(format!(
                "`{}` differs from the Panda's kinematics by {gap:e} at q = {q:?}",
                chain.name()
            )));
        }
    }
    Ok((base, tool))
}

/// The base-2 radical inverse of `k` (the van der Corput sequence): 0, 1/2, 1/4, 3/4, ...
fn radical_inverse(k: usize) -> f64 {
    (k as u64).reverse_bits() as f64 * (1.0 / 18_446_744_073_709_551_616.0)
}

/// Shifts `q` by a turn into `[lo, hi]` when that brings it inside.
#[inline]
fn wrap_into(q: f64, lo: f64, hi: f64) -> f64 {
    if q < lo && q + TAU <= hi {
        q + TAU
    } else if q > hi && q - TAU >= lo {
        q - TAU
    } else {
        q
    }
}

/// The fixed triangle S, elbow, W in frame 4 (2-D, in the plane normal to axis 4): the
/// elbow-to-shoulder vector at q4 = 0 and the elbow-to-wrist vector.
const ELBOW_TO_SHOULDER: Vector2<f64> = Vector2::new(-A4, -D3);
const ELBOW_TO_WRIST: Vector2<f64> = Vector2::new(-A4, D5);

/// All solutions for the flange pose (in the arm's base frame) at `q7`, appended to `out`.
/// With `prune`, branches are dropped as soon as one joint is known to be outside the limits
/// (what the sweep wants); without, every geometric solution is kept.
fn solve_flange(
    flange: &IsometryMatrix3<f64>,
    q7: f64,
    limits: &Limits,
    prune: bool,
    out: &mut PandaSolutions,
) {
    let r7 = flange.rotation.matrix();
    let (x7, y7, z7) = (
        r7.column(0).into_owned(),
        r7.column(1).into_owned(),
        r7.column(2).into_owned(),
    );
    let o7 = flange.translation.vector - z7 * D_FLANGE;
    let (s7, c7) = q7.sin_cos();
    // Frame 6 from frame 7: R_06 = R_07 Rz(-q7) Rx(-pi/2).
    let x6 = x7 * c7 - y7 * s7;
    let z6 = x7 * s7 + y7 * c7;
    let wrist = o7 - x6 * A7;
    let shoulder = Vector3::new(0.0, 0.0, D1);
    let sw = wrist - shoulder;
    let d = sw.norm();
    let (l1, l2) = (ELBOW_TO_SHOULDER.norm(), ELBOW_TO_WRIST.norm());
    let cos_gamma = (l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2);
    if !(d > 1e-9 && cos_gamma.abs() <= 1.0) {
        return;
    }
    let gamma = cos_gamma.acos();
    let beta =
        ELBOW_TO_SHOULDER.y.atan2(ELBOW_TO_SHOULDER.x) - ELBOW_TO_WRIST.y.atan2(ELBOW_TO_WRIST.x);
    let arm = Arm::new(&sw, d, l1, l2);
    let wrist = Wrist {
        z6,
        x6,
        q7,
        limits,
        prune,
    };
    for q4 in [beta - gamma, beta + gamma] {
        let q4 = wrap_into(wrap_into(q4, -PI, PI), limits.lower[3], limits.upper[3]);
        if !prune || limits.contains_one(3, q4) {
            arm.solve_elbow(q4, &wrist, out);
        }
    }
}

/// What the wrist and shoulder steps need besides frame 4.
struct Wrist<'a> {
    z6: Vector3<f64>,
    x6: Vector3<f64>,
    q7: f64,
    limits: &'a Limits,
    prune: bool,
}

impl Wrist<'_> {
    /// `q` wrapped into joint `i`'s limits, or `None` when pruning and it is outside them.
    #[inline]
    fn joint(&self, i: usize, q: f64) -> Option<f64> {
        let v = wrap_into(q, self.limits.lower[i], self.limits.upper[i]);
        (!self.prune || self.limits.contains_one(i, v)).then_some(v)
    }
}

/// The shoulder-to-wrist geometry shared by both q4 branches.
struct Arm {
    u: Vector3<f64>,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    d: f64,
    t: f64,
    r: f64,
}

impl Arm {
    fn new(sw: &Vector3<f64>, d: f64, l1: f64, l2: f64) -> Self {
        let u = sw / d;
        // Any basis of the plane normal to u, built from the world axis least aligned with it.
        let helper = if u.x.abs() < 0.6 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = u.cross(&helper).normalize();
        let e2 = u.cross(&e1);
        // The elbow's foot on SW and the radius of its circle about SW.
        let t = (l1 * l1 - l2 * l2 + d * d) / (2.0 * d);
        let r = (l1 * l1 - t * t).max(0.0).sqrt();
        Arm { u, e1, e2, d, t, r }
    }

    /// Both elbow positions on the circle for this q4, then q5, q6 and the shoulder.
    fn solve_elbow(&self, q4: f64, wrist: &Wrist<'_>, out: &mut PandaSolutions) {
        let z6 = &wrist.z6;
        let (s4, c4) = q4.sin_cos();
        // Frame 4's x and y as combinations of the elbow-to-shoulder and elbow-to-wrist vectors.
        let a = ELBOW_TO_SHOULDER;
        let v_s = Vector2::new(c4 * a.x + s4 * a.y, -s4 * a.x + c4 * a.y);
        let v_w = ELBOW_TO_WRIST;
        let det = v_s.x * v_w.y - v_w.x * v_s.y;
        if det.abs() < 1e-9 {
            return; // shoulder, elbow and wrist in line: psi is free, leave it to the sweep
        }
        let (ax1, ax2) = (v_w.y / det, -v_s.y / det);
        let (ay1, ay2) = (-v_w.x / det, v_s.x / det);
        // In the world: V_S = -t u - r n, V_W = (d - t) u - r n, with n the unit normal to u
        // pointing from the circle's centre to the elbow.
        let (px, qx) = (
            ax2 * (self.d - self.t) - ax1 * self.t,
            -(ax1 + ax2) * self.r,
        );
        let (py, qy) = (
            ay2 * (self.d - self.t) - ay1 * self.t,
            -(ay1 + ay2) * self.r,
        );
        // Axis 5 (= y4) must be normal to axis 6: K cos psi + L sin psi = M.
        let k = qy * z6.dot(&self.e1);
        let l = qy * z6.dot(&self.e2);
        let m = -py * z6.dot(&self.u);
        let rho = k.hypot(l);
        if rho < 1e-12 || m.abs() > rho {
            return;
        }
        let psi0 = l.atan2(k);
        let delta = (m / rho).clamp(-1.0, 1.0).acos();
        for psi in [psi0 + delta, psi0 - delta] {
            let (sp, cp) = psi.sin_cos();
            let n = self.e1 * cp + self.e2 * sp;
            let x4 = self.u * px + n * qx;
            let y4 = self.u * py + n * qy;
            let z4 = x4.cross(&y4);
            let frame4 = Matrix3::from_columns(&[x4, y4, z4]);
            wrist_and_shoulder(&frame4, q4, wrist, out);
            if delta == 0.0 {
                break;
            }
        }
    }
}

/// q5 and q6 from frame 4 and frame 6, then the two shoulder branches from frame 3.
fn wrist_and_shoulder(frame4: &Matrix3<f64>, q4: f64, wrist: &Wrist<'_>, out: &mut PandaSolutions) {
    let (x4, y4, z4) = (frame4.column(0), frame4.column(1), frame4.column(2));
    let (z6, x6) = (&wrist.z6, &wrist.x6);
    let Some(q5) = wrist.joint(4, z6.dot(&x4).atan2(z6.dot(&z4))) else {
        return;
    };
    let (s5, c5) = q5.sin_cos();
    let x5 = x4 * c5 - z4 * s5;
    let Some(q6) = wrist.joint(5, x6.dot(&y4).atan2(x6.dot(&x5))) else {
        return;
    };
    let (s4, c4) = q4.sin_cos();
    let x3 = x4 * c4 - y4 * s4;
    let z3 = x4 * s4 + y4 * c4;
    let lateral = z3.x.hypot(z3.y);
    for sign in [1.0, -1.0] {
        let Some(q2) = wrist.joint(1, (sign * lateral).atan2(z3.z)) else {
            continue;
        };
        let Some(q1) = wrist.joint(0, (sign * z3.y).atan2(sign * z3.x)) else {
            continue;
        };
        let (s1, c1) = q1.sin_cos();
        let (s2, c2) = q2.sin_cos();
        let r02_x = Vector3::new(c1 * c2, s1 * c2, -s2);
        let r02_z = Vector3::new(-s1, c1, 0.0);
        let Some(q3) = wrist.joint(2, x3.dot(&r02_z).atan2(x3.dot(&r02_x))) else {
            continue;
        };
        out.push([q1, q2, q3, q4, q5, q6, wrist.q7]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use reach_kinematics::robots;

    #[test]
    fn flange_model_matches_the_urdf_chain() {
        let chain = robots::panda();
        let (base, tool) = fit_panda(&chain).unwrap();
        assert!((base.to_homogeneous() - nalgebra::Matrix4::identity()).amax() < 1e-12);
        // The tool is the hand's -pi/4 turn and the 0.103 m TCP offset.
        assert!((tool.translation.vector - Vector3::new(0.0, 0.0, 0.103)).norm() < 1e-12);
    }

    #[test]
    fn samples_cover_the_range_from_the_seed_outwards() {
        let ik = PandaIk::new(robots::panda()).unwrap();
        let mut samples: Vec<f64> = ik.q7_samples(2.8).collect();
        assert_eq!(samples[0], 2.8);
        assert!(samples.iter().all(|v| (-2.8973..=2.8973).contains(v)));
        // Then the neighbours within joint 7's range, then half-way round the range.
        assert!((samples[1] - 2.85).abs() < 1e-12 && (samples[2] - 2.75).abs() < 1e-12);
        assert!((samples[3] - 2.7).abs() < 1e-12);
        assert!((samples[4] - (2.8 - 2.8973)).abs() < 1e-12);
        samples.sort_by(f64::total_cmp);
        let widest = samples.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        assert!(widest <= ik.options().q7_step + 1e-12);
        assert!(samples.len() >= 116);
    }
}
