//! Velocity IK (the seed's Eq. 14 to 17): joint velocities for a desired tool twist, over the
//! constrained components only, with an optional secondary task in the null space.

use crate::IkError;
use crate::linalg::{damped_solve, masked_gram, mul_slice, pinv_solve_sym, transpose_mul_into};
use crate::tasks::SecondaryTask;
use nalgebra::{Matrix6xX, Vector3, Vector6};
use reach_kinematics::{Chain, ChainData};
use std::sync::Arc;

// Eigenvalues of J J^T below this fraction of the largest are treated as zero: singular
// values below 1e-6 of the largest, about where the Gram matrix's own rounding sits.
const PINV_REL_TOL: f64 = 1e-12;

/// A desired tool twist in the chain's base frame, any component of which may be left free.
///
/// Components are ordered `(vx, vy, vz, wx, wy, wz)`: linear velocity of the tool point (m/s)
/// then angular velocity (rad/s), the row order of the chain's Jacobian. A free component is
/// one the solution may violate; only constrained rows enter the solve.
///
/// ```
/// use reach_ik::VelocityTarget;
/// let t = VelocityTarget::from_components([Some(0.1), None, Some(0.0), None, None, Some(1.0)]);
/// assert_eq!(t.mask(), [true, false, true, false, false, true]);
/// assert_eq!(t.constrained(), 3);
/// // The seed's lab code marks free components with NaN:
/// assert_eq!(VelocityTarget::from_nan([0.1, f64::NAN, 0.0, f64::NAN, f64::NAN, 1.0]), t);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityTarget {
    values: Vector6<f64>,
    mask: [bool; 6],
}

impl VelocityTarget {
    /// Every component constrained.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// let t = reach_ik::VelocityTarget::new(Vector3::x(), Vector3::zeros());
    /// assert_eq!(t.constrained(), 6);
    /// ```
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        let values = Vector6::new(
            linear.x, linear.y, linear.z, angular.x, angular.y, angular.z,
        );
        VelocityTarget {
            values,
            mask: [true; 6],
        }
    }

    /// Linear velocity only; the angular velocity is free.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// let t = reach_ik::VelocityTarget::linear(Vector3::x());
    /// assert_eq!(t.mask(), [true, true, true, false, false, false]);
    /// ```
    pub fn linear(linear: Vector3<f64>) -> Self {
        let mut t = VelocityTarget::new(linear, Vector3::zeros());
        t.mask[3..].fill(false);
        t
    }

    /// Angular velocity only; the linear velocity is free.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// let t = reach_ik::VelocityTarget::angular(Vector3::z());
    /// assert_eq!(t.mask(), [false, false, false, true, true, true]);
    /// ```
    pub fn angular(angular: Vector3<f64>) -> Self {
        let mut t = VelocityTarget::new(Vector3::zeros(), angular);
        t.mask[..3].fill(false);
        t
    }

    /// From six optional components; `None` is free.
    ///
    /// ```
    /// let t = reach_ik::VelocityTarget::from_components([None; 6]);
    /// assert_eq!(t.constrained(), 0);
    /// ```
    pub fn from_components(components: [Option<f64>; 6]) -> Self {
        let mut values = Vector6::zeros();
        let mut mask = [false; 6];
        for (i, c) in components.iter().enumerate() {
            if let Some(v) = c {
                values[i] = *v;
                mask[i] = true;
            }
        }
        VelocityTarget { values, mask }
    }

    /// From six components where NaN means free (the seed's convention).
    ///
    /// ```
    /// let t = reach_ik::VelocityTarget::from_nan([f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]);
    /// assert_eq!(t.constrained(), 5);
    /// ```
    pub fn from_nan(components: [f64; 6]) -> Self {
        VelocityTarget::from_components(components.map(|v| (!v.is_nan()).then_some(v)))
    }

    /// Which components are constrained, in Jacobian row order.
    ///
    /// ```
    /// let t = reach_ik::VelocityTarget::from_nan([0.0; 6]);
    /// assert_eq!(t.mask(), [true; 6]);
    /// ```
    pub fn mask(&self) -> [bool; 6] {
        self.mask
    }

    /// The components, with free ones as 0.
    ///
    /// ```
    /// let t = reach_ik::VelocityTarget::from_nan([1.0, f64::NAN, 0.0, 0.0, 0.0, 2.0]);
    /// assert_eq!(t.values()[1], 0.0);
    /// assert_eq!(t.values()[5], 2.0);
    /// ```
    pub fn values(&self) -> Vector6<f64> {
        self.values
    }

    /// Number of constrained components.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// assert_eq!(reach_ik::VelocityTarget::linear(Vector3::x()).constrained(), 3);
    /// ```
    pub fn constrained(&self) -> usize {
        self.mask.iter().filter(|m| **m).count()
    }

    fn check(&self) -> Result<(), IkError> {
        match self.values.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(IkError::InvalidVelocity {
                reason: format!("component {i} is {}", self.values[i]),
            }),
            None => Ok(()),
        }
    }
}

/// How [`VelocityIk::solve`] maps a twist to joint velocities.
///
/// ```
/// use nalgebra::Vector3;
/// use reach_ik::{VelocityIk, VelocityMethod, VelocityTarget};
/// let mut ik = VelocityIk::new(reach_kinematics::robots::panda());
/// let q = reach_kinematics::robots::PANDA_NEUTRAL;
/// let target = VelocityTarget::linear(Vector3::new(0.1, 0.0, 0.0));
/// let (mut exact, mut damped) = ([0.0; 7], [0.0; 7]);
/// ik.solve(&q, &target, VelocityMethod::PseudoInverse, &mut exact)?;
/// ik.solve(&q, &target, VelocityMethod::DampedLeastSquares { damping: 0.05 }, &mut damped)?;
/// let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
/// assert!(norm(&damped) <= norm(&exact)); // damping shortens the step
/// # Ok::<(), reach_ik::IkError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum VelocityMethod {
    /// `dq = J_c^+ v_c` (Eq. 14): the least-norm joint velocity that meets the constrained
    /// components exactly (least squares at a singularity).
    PseudoInverse,
    /// `dq = J_c^T v_c` (Eq. 15): cheap and stable, but only a descent direction; its
    /// result is not the twist asked for.
    Transpose,
    /// `dq = J_c^T (J_c J_c^T + damping^2 I)^-1 v_c`: damped least squares, bounded near
    /// singularities at the price of a small tracking error.
    DampedLeastSquares {
        /// The damping factor (in the units of the singular values; 0.01 to 0.1 is typical).
        damping: f64,
    },
}

/// Velocity IK for one chain, with its scratch buffers (nothing is allocated per call).
///
/// ```
/// use nalgebra::Vector3;
/// use reach_ik::{VelocityIk, VelocityMethod, VelocityTarget};
/// use reach_kinematics::robots;
///
/// let chain = robots::panda();
/// let mut ik = VelocityIk::new(chain.clone());
/// let q = robots::PANDA_NEUTRAL;
/// let target = VelocityTarget::linear(Vector3::new(0.0, 0.0, 0.1)); // 10 cm/s up, any rotation
/// let mut dq = [0.0; 7];
/// ik.solve(&q, &target, VelocityMethod::PseudoInverse, &mut dq)?;
/// let twist = chain.jacobian(&q, &mut chain.new_data())? * nalgebra::DVector::from_column_slice(&dq);
/// assert!((twist.fixed_rows::<3>(0) - Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-12);
/// # Ok::<(), reach_ik::IkError>(())
/// ```
#[derive(Clone, Debug)]
pub struct VelocityIk {
    chain: Arc<Chain>,
    data: ChainData,
    jacobian: Matrix6xX<f64>,
    task: Vec<f64>,
}

impl VelocityIk {
    /// Velocity IK for `chain` (a `Chain` or an `Arc<Chain>`).
    ///
    /// ```
    /// let ik = reach_ik::VelocityIk::new(reach_kinematics::robots::panda());
    /// assert_eq!(ik.chain().dof(), 7);
    /// ```
    pub fn new(chain: impl Into<Arc<Chain>>) -> Self {
        let chain = chain.into();
        let n = chain.dof();
        VelocityIk {
            data: chain.new_data(),
            jacobian: Matrix6xX::zeros(n),
            task: vec![0.0; n],
            chain,
        }
    }

    /// The chain.
    ///
    /// ```
    /// let ik = reach_ik::VelocityIk::new(reach_kinematics::robots::panda_dh());
    /// assert_eq!(ik.chain().name(), "panda_dh");
    /// ```
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    pub(crate) fn chain_arc(&self) -> &Arc<Chain> {
        &self.chain
    }

    /// The Jacobian at the configuration of the last solve (zeros before the first).
    ///
    /// ```
    /// use reach_ik::{VelocityIk, VelocityMethod, VelocityTarget};
    /// let mut ik = VelocityIk::new(reach_kinematics::robots::panda());
    /// let mut dq = [0.0; 7];
    /// ik.solve(&[0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0], &VelocityTarget::from_nan([0.0; 6]),
    ///          VelocityMethod::PseudoInverse, &mut dq)?;
    /// assert!(ik.jacobian().norm() > 0.0);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn jacobian(&self) -> &Matrix6xX<f64> {
        &self.jacobian
    }

    /// Joint velocities `dq` (written into `dq`, one per joint) that produce `target` on its
    /// constrained components, by `method`.
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use reach_ik::{VelocityIk, VelocityMethod, VelocityTarget};
    /// let mut ik = VelocityIk::new(reach_kinematics::robots::panda());
    /// let q = reach_kinematics::robots::PANDA_NEUTRAL;
    /// let mut dq = [0.0; 7];
    /// let spin = VelocityTarget::angular(Vector3::new(0.0, 0.0, 0.5));
    /// ik.solve(&q, &spin, VelocityMethod::Transpose, &mut dq)?;
    /// assert!(dq.iter().any(|v| *v != 0.0));
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn solve(
        &mut self,
        q: &[f64],
        target: &VelocityTarget,
        method: VelocityMethod,
        dq: &mut [f64],
    ) -> Result<(), IkError> {
        self.prepare(q, target, dq)?;
        let y = primary(&self.jacobian, target, method)?;
        transpose_mul_into(&self.jacobian, &y, dq);
        Ok(())
    }

    /// Null-space velocity IK (Eq. 17): `dq = J_c^+ v_c + (I - J_c^+ J_c) b`, with `b` the
    /// joint velocity the secondary `task` asks for at `q`. The task moves the joints only in
    /// ways that leave the constrained components of the tool twist unchanged. `method` sets
    /// the primary term; the projector is always the exact pseudo-inverse one.
    ///
    /// ```
    /// use reach_ik::{JointCentring, VelocityIk, VelocityMethod, VelocityTarget};
    /// let mut ik = VelocityIk::new(reach_kinematics::robots::panda());
    /// let q = [2.0, 0.5, -2.0, -1.0, 2.0, 3.0, 2.0];
    /// let mut dq = [0.0; 7];
    /// let hold = VelocityTarget::from_nan([0.0; 6]); // keep the tool still
    /// ik.solve_with_task(&q, &hold, VelocityMethod::PseudoInverse, &mut JointCentring::new(1.0), &mut dq)?;
    /// assert!(dq.iter().any(|v| v.abs() > 1e-3)); // the arm still moves towards its centre
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn solve_with_task(
        &mut self,
        q: &[f64],
        target: &VelocityTarget,
        method: VelocityMethod,
        task: &mut dyn SecondaryTask,
        dq: &mut [f64],
    ) -> Result<(), IkError> {
        self.prepare(q, target, dq)?;
        task.joint_velocity(&self.chain, q, &mut self.task);
        if let Some(i) = self.task.iter().position(|v| !v.is_finite()) {
            return Err(IkError::InvalidVelocity {
                reason: format!("the secondary task gave {} for joint {i}", self.task[i]),
            });
        }
        let y = primary(&self.jacobian, target, method)?;
        transpose_mul_into(&self.jacobian, &y, dq);
        let mask = target.mask();
        let mut jb = mul_slice(&self.jacobian, &self.task);
        for (v, m) in jb.iter_mut().zip(mask) {
            if !m {
                *v = 0.0;
            }
        }
        let gram = masked_gram(&self.jacobian, &mask);
        let z = pinv_solve_sym(&gram, &jb, PINV_REL_TOL);
        for (i, d) in dq.iter_mut().enumerate() {
            *d += self.task[i] - self.jacobian.column(i).dot(&z);
        }
        Ok(())
    }

    fn prepare(&mut self, q: &[f64], target: &VelocityTarget, dq: &[f64]) -> Result<(), IkError> {
        target.check()?;
        if dq.len() != self.chain.dof() {
            return Err(reach_kinematics::KinematicsError::WrongLength {
                expected: self.chain.dof(),
                got: dq.len(),
            }
            .into());
        }
        self.chain
            .jacobian_into(q, &mut self.data, &mut self.jacobian)?;
        Ok(())
    }
}

/// The 6-vector y with `dq = J^T y` for the primary task.
fn primary(
    j: &Matrix6xX<f64>,
    target: &VelocityTarget,
    method: VelocityMethod,
) -> Result<Vector6<f64>, IkError> {
    let mask = target.mask();
    let v = target.values();
    match method {
        VelocityMethod::Transpose => Ok(v),
        VelocityMethod::PseudoInverse => {
            Ok(pinv_solve_sym(&masked_gram(j, &mask), &v, PINV_REL_TOL))
        }
        VelocityMethod::DampedLeastSquares { damping } => {
            if !(damping.is_finite() && damping >= 0.0) {
                return Err(IkError::InvalidOption {
                    name: "damping",
                    reason: format!("{damping} is not a finite non-negative number"),
                });
            }
            let d = Vector6::from_fn(|i, _| if mask[i] { damping * damping } else { 0.0 });
            Ok(damped_solve(&masked_gram(j, &mask), &d, &v)
                .unwrap_or_else(|| pinv_solve_sym(&masked_gram(j, &mask), &v, PINV_REL_TOL)))
        }
    }
}
