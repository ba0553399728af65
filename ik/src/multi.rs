//! Every solution of a pose: the collision-aware, multi-solution call
//! ([`IkSolver::solve_all`](crate::IkSolver::solve_all)) and pose goals with free yaw or a
//! position-only tolerance ([`PoseGoal`]), whose solutions a planner's goal set takes.

use crate::IkError;
use crate::lm::{LevenbergMarquardt, LmOptions};
use crate::orientation::distance_and_angle;
use crate::solver::{IkSolver, Tolerance, check_target};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_kinematics::{Chain, ChainData};
use std::f64::consts::{PI, TAU};

/// Options of [`IkSolver::solve_all`].
///
/// ```
/// let o = reach_ik::SolveAllOptions::default();
/// assert!(o.max_solutions >= 8 && o.min_separation > 0.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveAllOptions {
    /// Most solutions returned (default 64). The search stops once it has this many, so a
    /// small number is also a time budget.
    pub max_solutions: usize,
    /// Two solutions whose joints all differ by less than this (rad or m; modulo 2 pi on
    /// unbounded joints) are one (default 1e-3).
    pub min_separation: f64,
    /// Numeric solvers: solves from the reference, then from random configurations within
    /// the limits (default 64). The closed-form Panda solver sweeps q7 instead.
    pub attempts: usize,
    /// Seed of the random configurations (each call reseeds: same inputs, same answer).
    pub rng_seed: u64,
}

impl Default for SolveAllOptions {
    fn default() -> Self {
        SolveAllOptions {
            max_solutions: 64,
            min_separation: 1e-3,
            attempts: 64,
            rng_seed: 0x5EED,
        }
    }
}

impl SolveAllOptions {
    pub(crate) fn check(&self) -> Result<(), IkError> {
        if self.max_solutions == 0 {
            return Err(IkError::ZeroBudget {
                what: "max_solutions",
            });
        }
        if self.attempts == 0 {
            return Err(IkError::ZeroBudget { what: "attempts" });
        }
        if !(self.min_separation.is_finite() && self.min_separation >= 0.0) {
            return Err(IkError::InvalidOption {
                name: "min_separation",
                reason: format!(
                    "{} is not a finite non-negative number",
                    self.min_separation
                ),
            });
        }
        Ok(())
    }
}

/// `d` shifted by a multiple of 2 pi into `[-pi, pi]`.
fn wrap(d: f64) -> f64 {
    d - TAU * (d / TAU).round()
}

/// The solutions found so far (flat), with what deciding on a new one needs.
pub(crate) struct Collector<'a> {
    pub(crate) out: &'a mut Vec<f64>,
    reference: &'a [f64],
    lower: &'a [f64],
    upper: &'a [f64],
    options: &'a SolveAllOptions,
}

impl<'a> Collector<'a> {
    /// Checks the common inputs and empties `out`.
    pub(crate) fn new(
        chain: &Chain,
        limits: (&'a [f64], &'a [f64]),
        reference: &'a [f64],
        options: &'a SolveAllOptions,
        out: &'a mut Vec<f64>,
    ) -> Result<Self, IkError> {
        options.check()?;
        chain
            .check_joints(reference)
            .map_err(|source| IkError::InvalidSeed { source })?;
        out.clear();
        Ok(Collector {
            out,
            reference,
            lower: limits.0,
            upper: limits.1,
            options,
        })
    }

    /// The reference configuration the solutions are ordered by.
    pub(crate) fn reference(&self) -> &'a [f64] {
        self.reference
    }

    pub(crate) fn full(&self) -> bool {
        self.len() >= self.options.max_solutions
    }

    fn len(&self) -> usize {
        self.out.len() / self.reference.len().max(1)
    }

    /// Adds `q` if, brought to the turn of each unbounded joint nearest the reference, it is
    /// within the limits, distinct from every solution so far, and `valid`.
    pub(crate) fn offer(&mut self, q: &mut [f64], valid: &mut dyn FnMut(&[f64]) -> bool) {
        if self.admits(q) && valid(q) {
            self.out.extend_from_slice(q);
        }
    }

    /// Brings `q`'s unbounded joints to the turn nearest the reference and says whether it
    /// could still be added: within the limits, room left, distinct from every solution so
    /// far. The cheap half of [`Collector::offer`], for a caller with a costlier test to run
    /// before the validity check (the closed form's residual).
    pub(crate) fn admits(&self, q: &mut [f64]) -> bool {
        for (j, v) in q.iter_mut().enumerate() {
            if self.unbounded(j) {
                *v = self.reference[j] + wrap(*v - self.reference[j]);
            }
        }
        let inside = (0..q.len()).all(|j| q[j] >= self.lower[j] && q[j] <= self.upper[j]);
        if !inside || self.full() {
            return false;
        }
        let dof = q.len();
        let sep = self.options.min_separation;
        !self.out.chunks_exact(dof).any(|s| {
            (0..dof).all(|j| {
                let d = q[j] - s[j];
                let d = if self.unbounded(j) { wrap(d) } else { d };
                d.abs() < sep
            })
        })
    }

    fn unbounded(&self, j: usize) -> bool {
        self.lower[j] == f64::NEG_INFINITY && self.upper[j] == f64::INFINITY
    }

    /// Orders the solutions nearest the reference first (Euclidean joint distance) and
    /// returns how many there are.
    pub(crate) fn finish(self) -> usize {
        let dof = self.reference.len().max(1);
        let distance = |q: &[f64]| -> f64 {
            q.iter()
                .zip(self.reference)
                .map(|(a, b)| (a - b) * (a - b))
                .sum()
        };
        // Insertion sort of the (few) solutions in place: stable, so equal distances keep
        // their order, and no allocation per call.
        let n = self.out.len() / dof;
        for i in 1..n {
            let mut k = i;
            while k > 0 {
                let (head, tail) = self.out.split_at_mut(k * dof);
                let (prev, cur) = (&mut head[(k - 1) * dof..], &mut tail[..dof]);
                if distance(prev) <= distance(cur) {
                    break;
                }
                prev.swap_with_slice(cur);
                k -= 1;
            }
        }
        n
    }
}

/// A configuration drawn uniformly within the limits (unbounded joints in `[-pi, pi]`).
fn random_within(lower: &[f64], upper: &[f64], rng: &mut ChaCha8Rng, q: &mut [f64]) {
    for (j, v) in q.iter_mut().enumerate() {
        let (lo, hi) = (lower[j].max(-PI), upper[j].min(PI));
        let (lo, hi) = if lo < hi {
            (lo, hi)
        } else {
            (lower[j], upper[j])
        };
        *v = if lo < hi {
            rng.random_range(lo..=hi)
        } else {
            lo
        };
    }
}

/// The default [`IkSolver::solve_all`]: `solve` from the reference (clamped into the
/// limits), then from random configurations, keeping every distinct valid solution.
pub(crate) fn numeric_all<S: IkSolver + ?Sized>(
    solver: &mut S,
    target: &Isometry3<f64>,
    reference: &[f64],
    options: &SolveAllOptions,
    valid: &mut dyn FnMut(&[f64]) -> bool,
    out: &mut Vec<f64>,
) -> Result<usize, IkError> {
    check_target(target)?;
    let (lower, upper) = (
        solver.lower_limits().to_vec(),
        solver.upper_limits().to_vec(),
    );
    let chain = solver.chain().clone();
    let mut found = Collector::new(&chain, (&lower, &upper), reference, options, out)?;
    let mut rng = ChaCha8Rng::seed_from_u64(options.rng_seed);
    let mut seed: Vec<f64> = reference.to_vec();
    for ((v, lo), hi) in seed.iter_mut().zip(&lower).zip(&upper) {
        *v = v.clamp(*lo, *hi);
    }
    let mut q = vec![0.0; reference.len()];
    for attempt in 0..options.attempts {
        if attempt > 0 {
            random_within(&lower, &upper, &mut rng, &mut seed);
        }
        match solver.solve(target, &seed, &mut q) {
            Ok(_) => found.offer(&mut q, valid),
            Err(IkError::NotConverged { .. }) => {}
            Err(e) => return Err(e),
        }
        if found.full() {
            break;
        }
    }
    Ok(found.finish())
}

/// What of a tool pose a [`PoseGoal`] fixes.
///
/// ```
/// assert_ne!(reach_ik::PoseFreedom::FreeYaw, reach_ik::PoseFreedom::Fixed);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum PoseFreedom {
    /// Position and orientation.
    Fixed,
    /// Position and the direction of the tool's z axis: any turn about it (a symmetric
    /// grasp, a suction cup, a drill).
    FreeYaw,
    /// Position only: any orientation.
    PositionOnly,
}

/// Options of [`PoseGoal::solutions`].
///
/// ```
/// let o = reach_ik::PoseGoalOptions::default();
/// assert!(o.yaw_samples >= 4);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseGoalOptions {
    /// The multi-solution search (its `max_solutions` caps the total).
    pub solve: SolveAllOptions,
    /// [`PoseFreedom::FreeYaw`]: turns about the tool axis tried (default 8), spread over the
    /// circle coarse to fine from the target's own yaw; each gets an equal share of
    /// `solve.max_solutions`.
    pub yaw_samples: usize,
}

impl Default for PoseGoalOptions {
    fn default() -> Self {
        PoseGoalOptions {
            solve: SolveAllOptions::default(),
            yaw_samples: 8,
        }
    }
}

/// A goal given as a tool pose (in the chain's base frame), with the freedom it leaves and
/// the tolerance a configuration must meet. [`PoseGoal::solutions`] finds its collision-free
/// IK solutions, nearest a reference (the start) first; a planner then plans to any of them
/// (with reach-planning: `GoalSet::new(&space, solutions)` and `Problem::with_region`, which
/// RRT-Connect grows one goal tree from). The planning crate knows nothing of poses, so this
/// is the IK side of the adapter.
///
/// ```
/// use reach_ik::{PandaSolver, PoseFreedom, PoseGoal, PoseGoalOptions, Tolerance};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let target = chain.forward_kinematics(&[0.3, -0.2, 0.1, -2.0, 0.0, 1.9, 0.6], &mut chain.new_data())?;
/// let goal = PoseGoal::new(target, PoseFreedom::FreeYaw, Tolerance::default())?;
/// let mut solver = PandaSolver::new(chain.clone())?;
/// let mut solutions = Vec::new();
/// let mut free = |_: &[f64]| true;
/// let n = goal.solutions(&mut solver, &robots::PANDA_NEUTRAL, &PoseGoalOptions::default(), &mut free, &mut solutions)?;
/// assert!(n > 8); // several branches, and several yaws
/// let mut data = chain.new_data();
/// for q in solutions.chunks_exact(7) {
///     assert!(goal.is_met_by(&chain, q, &mut data)?);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseGoal {
    target: Isometry3<f64>,
    freedom: PoseFreedom,
    tolerance: Tolerance,
}

impl PoseGoal {
    /// The goal of reaching `target` up to `freedom`, within `tolerance`.
    ///
    /// # Errors
    /// [`IkError::InvalidTarget`] for a non-finite pose (NaN), [`IkError::InvalidOption`]
    /// for a tolerance that is not positive and finite.
    ///
    /// ```
    /// use reach_ik::{IkError, PoseFreedom, PoseGoal, Tolerance};
    /// let bad = nalgebra::Isometry3::translation(f64::NAN, 0.0, 0.5);
    /// let err = PoseGoal::new(bad, PoseFreedom::Fixed, Tolerance::default()).unwrap_err();
    /// assert!(matches!(err, IkError::InvalidTarget { .. }));
    /// ```
    pub fn new(
        target: Isometry3<f64>,
        freedom: PoseFreedom,
        tolerance: Tolerance,
    ) -> Result<Self, IkError> {
        check_target(&target)?;
        tolerance.check()?;
        Ok(PoseGoal {
            target,
            freedom,
            tolerance,
        })
    }

    /// The target pose.
    ///
    /// ```
    /// use reach_ik::{PoseFreedom, PoseGoal, Tolerance};
    /// let t = nalgebra::Isometry3::translation(0.5, 0.0, 0.3);
    /// assert_eq!(PoseGoal::new(t, PoseFreedom::Fixed, Tolerance::default())?.target(), &t);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn target(&self) -> &Isometry3<f64> {
        &self.target
    }

    /// The freedom left.
    ///
    /// ```
    /// use reach_ik::{PoseFreedom, PoseGoal, Tolerance};
    /// let g = PoseGoal::new(nalgebra::Isometry3::identity(), PoseFreedom::PositionOnly, Tolerance::default())?;
    /// assert_eq!(g.freedom(), PoseFreedom::PositionOnly);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn freedom(&self) -> PoseFreedom {
        self.freedom
    }

    /// The tolerance (m, rad).
    ///
    /// ```
    /// use reach_ik::{PoseFreedom, PoseGoal, Tolerance};
    /// let g = PoseGoal::new(nalgebra::Isometry3::identity(), PoseFreedom::Fixed, Tolerance::default())?;
    /// assert_eq!(g.tolerance(), Tolerance::default());
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn tolerance(&self) -> Tolerance {
        self.tolerance
    }

    /// Whether a tool pose meets the goal: the position within `tolerance.position`, and the
    /// orientation (all of it, the tool axis alone, or nothing) within `tolerance.angle`.
    ///
    /// ```
    /// use nalgebra::{Isometry3, UnitQuaternion, Vector3};
    /// use reach_ik::{PoseFreedom, PoseGoal, Tolerance};
    /// let target = Isometry3::translation(0.5, 0.0, 0.3);
    /// let turned = target * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.0);
    /// let fixed = PoseGoal::new(target, PoseFreedom::Fixed, Tolerance::default())?;
    /// let free = PoseGoal::new(target, PoseFreedom::FreeYaw, Tolerance::default())?;
    /// assert!(!fixed.is_met(&turned) && free.is_met(&turned));
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn is_met(&self, tool: &Isometry3<f64>) -> bool {
        let (distance, angle) = distance_and_angle(tool, &self.target);
        let angle = match self.freedom {
            PoseFreedom::Fixed => angle,
            PoseFreedom::FreeYaw => {
                let (a, b) = (
                    tool.rotation * Vector3::z(),
                    self.target.rotation * Vector3::z(),
                );
                a.cross(&b).norm().atan2(a.dot(&b))
            }
            PoseFreedom::PositionOnly => 0.0,
        };
        distance <= self.tolerance.position && angle <= self.tolerance.angle
    }

    /// Whether configuration `q` of `chain` meets the goal (its forward kinematics, in `data`).
    ///
    /// # Errors
    /// [`IkError::Kinematics`] for a `q` of the wrong length or with NaN.
    ///
    /// ```
    /// use reach_ik::{PoseFreedom, PoseGoal, Tolerance};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// let target = chain.forward_kinematics(&robots::PANDA_NEUTRAL, &mut data)?;
    /// let goal = PoseGoal::new(target, PoseFreedom::Fixed, Tolerance::default())?;
    /// assert!(goal.is_met_by(&chain, &robots::PANDA_NEUTRAL, &mut data)?);
    /// assert!(goal.is_met_by(&chain, &[0.0; 6], &mut data).is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn is_met_by(
        &self,
        chain: &Chain,
        q: &[f64],
        data: &mut ChainData,
    ) -> Result<bool, IkError> {
        let tool = chain.forward_kinematics(q, data)?;
        Ok(self.is_met(&tool))
    }

    /// The goal's distinct IK solutions within `solver`'s limits for which `valid` holds
    /// (collision free, say), written flat into `out` (emptied first) nearest `reference`
    /// first; returns how many. Every one is checked against the goal by forward kinematics
    /// (for a fixed pose, the solver's own check when its tolerance is at least as tight). Fixed poses go to [`IkSolver::solve_all`] (closed-form branches where
    /// the solver has them); free yaw tries `yaw_samples` turns about the tool axis;
    /// position only runs Levenberg-Marquardt on the position alone, with restarts.
    ///
    /// # Errors
    /// [`IkError::InvalidSeed`] for a reference of the wrong length or with NaN,
    /// [`IkError::ZeroBudget`] or [`IkError::InvalidOption`] for bad options.
    ///
    /// ```
    /// use reach_ik::{IkError, PandaSolver, PoseFreedom, PoseGoal, PoseGoalOptions, Tolerance};
    /// let chain = reach_kinematics::robots::panda();
    /// let goal = PoseGoal::new(nalgebra::Isometry3::translation(0.5, 0.0, 0.4), PoseFreedom::PositionOnly, Tolerance::default())?;
    /// let mut solver = PandaSolver::new(chain)?;
    /// let err = goal.solutions(&mut solver, &[0.0; 6], &PoseGoalOptions::default(), &mut |_| true, &mut Vec::new());
    /// assert!(matches!(err, Err(IkError::InvalidSeed { .. })));
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn solutions(
        &self,
        solver: &mut dyn IkSolver,
        reference: &[f64],
        options: &PoseGoalOptions,
        valid: &mut dyn FnMut(&[f64]) -> bool,
        out: &mut Vec<f64>,
    ) -> Result<usize, IkError> {
        let (own, goal) = (solver.tolerance(), self.tolerance);
        let tight = own.position <= goal.position && own.angle <= goal.angle;
        if self.freedom == PoseFreedom::Fixed && tight {
            // The solver's own forward-kinematics check is at least as strict: no second
            // one, and no chain data to set up for it.
            return solver.solve_all(&self.target, reference, &options.solve, valid, out);
        }
        let chain = solver.chain().clone();
        let mut data = chain.new_data();
        let mut checked = |q: &[f64]| {
            chain
                .forward_kinematics(q, &mut data)
                .is_ok_and(|tool| self.is_met(&tool))
                && valid(q)
        };
        match self.freedom {
            PoseFreedom::Fixed => {
                solver.solve_all(&self.target, reference, &options.solve, &mut checked, out)
            }
            PoseFreedom::FreeYaw => self.free_yaw(solver, reference, options, &mut checked, out),
            PoseFreedom::PositionOnly => {
                self.position_only(solver, reference, &options.solve, &mut checked, out)
            }
        }
    }

    fn free_yaw(
        &self,
        solver: &mut dyn IkSolver,
        reference: &[f64],
        options: &PoseGoalOptions,
        valid: &mut dyn FnMut(&[f64]) -> bool,
        out: &mut Vec<f64>,
    ) -> Result<usize, IkError> {
        let (lower, upper) = (
            solver.lower_limits().to_vec(),
            solver.upper_limits().to_vec(),
        );
        let chain = solver.chain().clone();
        let mut found = Collector::new(&chain, (&lower, &upper), reference, &options.solve, out)?;
        let mut per_yaw = Vec::new();
        let dof = reference.len();
        let yaws = options.yaw_samples.max(1);
        // Each turn gets its share of the solutions, so all turns are represented, and of
        // the numeric attempts, so turns the closed form cannot reach (a solver's numeric
        // fallback) cost one call's restarts in all rather than one call's each.
        let share = SolveAllOptions {
            max_solutions: options.solve.max_solutions.div_ceil(yaws),
            attempts: options.solve.attempts.div_ceil(yaws),
            ..options.solve
        };
        for k in 0..yaws {
            // 0, 1/2, 1/4, 3/4, ... of a turn: coarse to fine round the circle.
            let yaw = TAU * radical_inverse(k as u64);
            let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
            let target = self.target * turn;
            solver.solve_all(&target, reference, &share, valid, &mut per_yaw)?;
            for q in per_yaw.chunks_exact_mut(dof) {
                // Already valid: the collector only needs to drop repeats.
                found.offer(q, &mut |_| true);
            }
            if found.full() {
                break;
            }
        }
        Ok(found.finish())
    }

    fn position_only(
        &self,
        solver: &mut dyn IkSolver,
        reference: &[f64],
        options: &SolveAllOptions,
        valid: &mut dyn FnMut(&[f64]) -> bool,
        out: &mut Vec<f64>,
    ) -> Result<usize, IkError> {
        // The orientation weighs next to nothing and any angle is accepted (a half turn is
        // pi), so the solve fits the position alone.
        let lm_options = LmOptions {
            rotation_weight: 1e-6,
            tolerance: Tolerance {
                position: self.tolerance.position,
                angle: 4.0,
            },
            ..Default::default()
        };
        let mut lm = LevenbergMarquardt::with_options(solver.chain().clone(), lm_options)?;
        lm.set_limits(solver.lower_limits(), solver.upper_limits())?;
        numeric_all(&mut lm, &self.target, reference, options, valid, out)
    }
}

/// The van der Corput sequence in base 2.
fn radical_inverse(mut k: u64) -> f64 {
    let (mut v, mut scale) = (0.0, 0.5);
    while k > 0 {
        if k & 1 == 1 {
            v += scale;
        }
        k >>= 1;
        scale *= 0.5;
    }
    v
}
