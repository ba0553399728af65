//! The position-IK interface shared by every solver, and the checks every solver runs.

use crate::IkError;
use crate::orientation::{Pose, rotation_angle};
use nalgebra::{Isometry3, IsometryMatrix3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use reach_kinematics::{Chain, KinematicsError};
use std::sync::Arc;

/// Position and angle tolerances of a position-IK solve (m and rad).
///
/// A configuration solves a target when the distance between the tool point and the target
/// position is at most `position`, and the angle of the rotation between the tool and target
/// orientations is at most `angle` (the measures of [`distance_and_angle`](crate::distance_and_angle)).
///
/// ```
/// let t = reach_ik::Tolerance::default();
/// assert_eq!((t.position, t.angle), (1e-5, 1e-5));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Largest position error (m).
    pub position: f64,
    /// Largest angle error (rad).
    pub angle: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            position: 1e-5,
            angle: 1e-5,
        }
    }
}

impl Tolerance {
    /// Whether both errors are within the tolerance.
    ///
    /// ```
    /// let t = reach_ik::Tolerance { position: 1e-3, angle: 1e-2 };
    /// assert!(t.accepts(1e-3, 0.0) && !t.accepts(0.0, 0.011));
    /// ```
    pub fn accepts(&self, position_error: f64, angle_error: f64) -> bool {
        position_error <= self.position && angle_error <= self.angle
    }

    pub(crate) fn check(&self) -> Result<(), IkError> {
        for (name, v) in [
            ("tolerance.position", self.position),
            ("tolerance.angle", self.angle),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(IkError::InvalidOption {
                    name,
                    reason: format!("{v} is not a positive finite number"),
                });
            }
        }
        Ok(())
    }
}

/// What a successful solve reports.
///
/// ```
/// use reach_ik::{IkSolver, LevenbergMarquardt};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let target = chain.forward_kinematics(&robots::PANDA_NEUTRAL, &mut chain.new_data())?;
/// let mut solver = LevenbergMarquardt::new(chain.clone());
/// let mut q = [0.0; 7];
/// let report = solver.solve(&target, &chain.mid_limits(), &mut q)?;
/// assert!(report.position_error <= 1e-5 && report.angle_error <= 1e-5);
/// assert!(report.iterations > 0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkReport {
    /// Iterations spent (numeric steps, or analytic evaluations for the closed-form solver),
    /// over all restarts.
    pub iterations: usize,
    /// Restarts used beyond the first attempt.
    pub restarts: usize,
    /// Final position error (m).
    pub position_error: f64,
    /// Final angle error (rad).
    pub angle_error: f64,
}

/// A position-IK solver: from a target pose and a seed configuration to a configuration
/// within the joint limits whose tool pose matches the target within the solver's tolerance.
///
/// The trait is object safe, so solvers can be swapped as `Box<dyn IkSolver>`. Every solver
/// owns its chain (in an [`Arc`]), its joint limits (the chain's unless set otherwise) and its
/// scratch buffers, so a solve allocates nothing and solvers for several threads are clones.
///
/// `solve` writes the solution into `q_out`. When it returns
/// [`IkError::NotConverged`], `q_out` holds the best configuration it found (within the
/// limits), whose residuals the error reports; on any other error `q_out` is untouched.
///
/// ```
/// use reach_ik::{IkSolver, default_solver};
/// use reach_kinematics::robots;
/// let chain = std::sync::Arc::new(robots::panda());
/// let mut solver: Box<dyn IkSolver + Send + Sync> = default_solver(chain.clone());
/// let target = chain.forward_kinematics(&[0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.4], &mut chain.new_data())?;
/// let mut q = [0.0; 7];
/// solver.solve(&target, &chain.mid_limits(), &mut q)?;
/// let reached = chain.forward_kinematics(&q, &mut chain.new_data())?;
/// let (d, a) = reach_ik::distance_and_angle(&reached, &target);
/// assert!(d <= 1e-5 && a <= 1e-5 && chain.within_limits(&q));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub trait IkSolver {
    /// The chain the solver works on.
    fn chain(&self) -> &Arc<Chain>;

    /// Lower joint limits the solutions respect.
    fn lower_limits(&self) -> &[f64];

    /// Upper joint limits the solutions respect.
    fn upper_limits(&self) -> &[f64];

    /// Replaces the joint limits (one value per joint each, `lower <= upper`, no NaN).
    fn set_limits(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), IkError>;

    /// The tolerance a solution meets.
    fn tolerance(&self) -> Tolerance;

    /// Solves for `target` (the tool pose in the chain's base frame) from `seed`, writing the
    /// configuration into `q_out`.
    fn solve(
        &mut self,
        target: &Isometry3<f64>,
        seed: &[f64],
        q_out: &mut [f64],
    ) -> Result<IkReport, IkError>;

    /// Every distinct solution for `target` within the limits for which `valid` holds
    /// (collision free, say), written flat (`dof` values each) into `out`, emptied first,
    /// nearest `reference` first (Euclidean joint distance; an unbounded joint is taken at
    /// the turn nearest the reference). Returns how many. At most `options.max_solutions`.
    ///
    /// The default runs [`solve`](Self::solve) from the reference and then from random
    /// configurations ([`SolveAllOptions::attempts`](crate::SolveAllOptions) in all); the
    /// closed-form Panda solvers return every branch over a sweep of q7 instead.
    ///
    /// # Errors
    /// [`IkError::InvalidTarget`], [`IkError::InvalidSeed`] for a bad reference,
    /// [`IkError::ZeroBudget`] or [`IkError::InvalidOption`] for bad options.
    ///
    /// ```
    /// use reach_ik::{IkSolver, LevenbergMarquardt, SolveAllOptions};
    /// use reach_kinematics::robots;
    /// let chain = robots::panda();
    /// let mut data = chain.new_data();
    /// let target = chain.forward_kinematics(&[0.5, 0.2, -0.3, -1.8, 0.4, 2.0, -0.5], &mut data)?;
    /// let mut lm = LevenbergMarquardt::new(chain.clone());
    /// let mut all = Vec::new();
    /// let n = lm.solve_all(&target, &chain.mid_limits(), &SolveAllOptions::default(), &mut |_| true, &mut all)?;
    /// assert!(n >= 2 && all.len() == 7 * n);
    /// for q in all.chunks_exact(7) {
    ///     let (d, a) = reach_ik::distance_and_angle(&chain.forward_kinematics(q, &mut data)?, &target);
    ///     assert!(d <= 1e-5 && a <= 1e-5 && chain.within_limits(q));
    /// }
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    fn solve_all(
        &mut self,
        target: &Isometry3<f64>,
        reference: &[f64],
        options: &crate::SolveAllOptions,
        valid: &mut dyn FnMut(&[f64]) -> bool,
        out: &mut Vec<f64>,
    ) -> Result<usize, IkError> {
        crate::multi::numeric_all(self, target, reference, options, valid, out)
    }
}

impl<S: IkSolver + ?Sized> IkSolver for Box<S> {
    fn chain(&self) -> &Arc<Chain> {
        (**self).chain()
    }
    fn lower_limits(&self) -> &[f64] {
        (**self).lower_limits()
    }
    fn upper_limits(&self) -> &[f64] {
        (**self).upper_limits()
    }
    fn set_limits(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), IkError> {
        (**self).set_limits(lower, upper)
    }
    fn tolerance(&self) -> Tolerance {
        (**self).tolerance()
    }
    fn solve(
        &mut self,
        target: &Isometry3<f64>,
        seed: &[f64],
        q_out: &mut [f64],
    ) -> Result<IkReport, IkError> {
        (**self).solve(target, seed, q_out)
    }
    fn solve_all(
        &mut self,
        target: &Isometry3<f64>,
        reference: &[f64],
        options: &crate::SolveAllOptions,
        valid: &mut dyn FnMut(&[f64]) -> bool,
        out: &mut Vec<f64>,
    ) -> Result<usize, IkError> {
        (**self).solve_all(target, reference, options, valid, out)
    }
}

/// Joint limits a solver enforces, validated once.
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct Limits {
    pub(crate) lower: Vec<f64>,
    pub(crate) upper: Vec<f64>,
}

impl Limits {
    pub(crate) fn of(chain: &Chain) -> Self {
        Limits {
            lower: chain.lower_limits().to_vec(),
            upper: chain.upper_limits().to_vec(),
        }
    }

    pub(crate) fn new(chain: &Chain, lower: &[f64], upper: &[f64]) -> Result<Self, IkError> {
        let bad = |reason: String| IkError::InvalidOption {
            name: "limits",
            reason,
        };
        if lower.len() != chain.dof() || upper.len() != chain.dof() {
            return Err(bad(format!(
                "{} lower and {} upper values for a chain of {} joints",
                lower.len(),
                upper.len(),
                chain.dof()
            )));
        }
        if let Some(i) = (0..lower.len())
            .find(|&i| lower[i].is_nan() || upper[i].is_nan() || lower[i] > upper[i])
        {
            return Err(bad(format!("joint {i}: [{}, {}]", lower[i], upper[i])));
        }
        Ok(Limits {
            lower: lower.to_vec(),
            upper: upper.to_vec(),
        })
    }

    /// Checks a seed: right length, finite, within these limits.
    pub(crate) fn check_seed(&self, chain: &Chain, seed: &[f64]) -> Result<(), IkError> {
        chain
            .check_joints(seed)
            .map_err(|source| IkError::InvalidSeed { source })?;
        for (index, &value) in seed.iter().enumerate() {
            let (lower, upper) = (self.lower[index], self.upper[index]);
            if !(lower..=upper).contains(&value) {
                let source = KinematicsError::OutOfLimits {
                    index,
                    value,
                    lower,
                    upper,
                };
                return Err(IkError::InvalidSeed { source });
            }
        }
        Ok(())
    }

    pub(crate) fn clamp(&self, q: &mut [f64]) {
        for ((v, lo), hi) in q.iter_mut().zip(&self.lower).zip(&self.upper) {
            *v = v.clamp(*lo, *hi);
        }
    }
}

/// Checks `q_out`'s length.
pub(crate) fn check_output(chain: &Chain, q_out: &[f64]) -> Result<(), IkError> {
    if q_out.len() == chain.dof() {
        Ok(())
    } else {
        Err(KinematicsError::WrongLength {
            expected: chain.dof(),
            got: q_out.len(),
        }
        .into())
    }
}

// A quaternion further than this from unit length is not taken for a rotation; within it, it
// is renormalised (what six printed digits of a quaternion give).
const UNIT_TOLERANCE: f64 = 1e-6;

/// Checks a target pose and returns it in rotation-matrix form with an exactly unit rotation.
pub(crate) fn check_target(target: &Isometry3<f64>) -> Result<IsometryMatrix3<f64>, IkError> {
    let t = target.translation.vector;
    let q = target.rotation.as_ref().coords;
    if !t.iter().chain(q.iter()).all(|v| v.is_finite()) {
        return Err(IkError::InvalidTarget {
            reason: format!("non-finite entry in translation {t:?} or rotation {q:?}"),
        });
    }
    let norm = q.norm();
    if (norm - 1.0).abs() > UNIT_TOLERANCE {
        return Err(IkError::InvalidTarget {
            reason: format!("the rotation quaternion has norm {norm}, not 1"),
        });
    }
    let unit = nalgebra::UnitQuaternion::new_normalize(*target.rotation.as_ref());
    Ok(IsometryMatrix3::from_parts(
        Translation3::from(t),
        unit.to_rotation_matrix(),
    ))
}

/// Checks a rotation-matrix target: finite and orthonormal within 1e-6.
///
/// ```
/// use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3};
/// let skewed = Rotation3::from_matrix_unchecked(Matrix3::new(1.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0));
/// let pose = IsometryMatrix3::from_parts(Translation3::identity(), skewed);
/// assert!(matches!(reach_ik::target_from_matrix(&pose), Err(reach_ik::IkError::InvalidTarget { .. })));
/// ```
pub fn target_from_matrix(pose: &IsometryMatrix3<f64>) -> Result<Isometry3<f64>, IkError> {
    let m: &Matrix3<f64> = pose.rotation.matrix();
    let t = pose.translation.vector;
    if !m.iter().chain(t.iter()).all(|v| v.is_finite()) {
        return Err(IkError::InvalidTarget {
            reason: "non-finite entry".into(),
        });
    }
    let defect = (m.transpose() * m - Matrix3::identity()).amax();
    if defect > UNIT_TOLERANCE || m.determinant() <= 0.0 {
        return Err(IkError::InvalidTarget {
            reason: format!("the rotation is not orthonormal (|R^T R - I| = {defect:e})"),
        });
    }
    // Closed form (Shepperd's method, then normalised): within the orthonormality tolerance
    // checked above it differs from the nearest rotation by about that tolerance, at a tenth of
    // the cost of nalgebra's iterative `Rotation3::from_matrix`.
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m));
    Ok(Isometry3::from_parts(Translation3::from(t), q))
}

/// Residuals of the tool pose in `pose` against `target`.
pub(crate) fn residuals(pose: &IsometryMatrix3<f64>, target: &IsometryMatrix3<f64>) -> (f64, f64) {
    let d = (pose.position() - target.position()).norm();
    let r = pose.rotation.matrix().transpose() * target.rotation.matrix();
    (d, rotation_angle(&r))
}
