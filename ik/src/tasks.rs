//! Secondary tasks for null-space velocity IK (the seed's Eq. 17 to 19): each proposes a joint
//! velocity `b`, which the solver projects into the Jacobian's null space.

use crate::IkError;
use nalgebra::Matrix6xX;
use reach_kinematics::{Chain, ChainData, manipulability};

/// A secondary objective: the joint velocity `b` it would like at `q`.
///
/// [`VelocityIk::solve_with_task`](crate::VelocityIk::solve_with_task) projects `b` with
/// `I - J^+ J`, so a task never disturbs the primary (tool) motion. Any closure
/// `FnMut(&[f64], &mut [f64])` taking `q` and writing `b` is a task.
///
/// ```
/// use reach_ik::SecondaryTask;
/// let chain = reach_kinematics::robots::panda();
/// // Push joint 1 towards +1 rad, leave the others alone.
/// let mut task = |q: &[f64], b: &mut [f64]| {
///     b.fill(0.0);
///     b[0] = 1.0 - q[0];
/// };
/// let mut b = [0.0; 7];
/// task.joint_velocity(&chain, &[0.0; 7], &mut b);
/// assert_eq!(b[0], 1.0);
/// ```
pub trait SecondaryTask {
    /// Writes the desired joint velocity at `q` into `b` (both one entry per joint of `chain`).
    fn joint_velocity(&mut self, chain: &Chain, q: &[f64], b: &mut [f64]);
}

impl<F: FnMut(&[f64], &mut [f64])> SecondaryTask for F {
    fn joint_velocity(&mut self, _chain: &Chain, q: &[f64], b: &mut [f64]) {
        self(q, b)
    }
}

/// Joint centring (the seed's Eq. 18 and 19): `b = -rate * offset`, with
/// `offset = 2 (q - centre) / (upper - lower)`, which is -1 at the lower limit and +1 at the
/// upper one. Joints without finite limits are left alone.
///
/// ```
/// use reach_ik::{JointCentring, SecondaryTask};
/// let chain = reach_kinematics::robots::panda();
/// let mut q = reach_kinematics::robots::PANDA_UPPER;
/// let mut b = [0.0; 7];
/// JointCentring::new(0.5).joint_velocity(&chain, &q, &mut b);
/// assert!(b.iter().all(|v| (v + 0.5).abs() < 1e-12)); // every joint at its upper limit
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointCentring {
    /// The gain of Eq. 19 (1/s).
    pub rate: f64,
}

impl JointCentring {
    /// Joint centring with the given rate.
    ///
    /// ```
    /// assert_eq!(reach_ik::JointCentring::new(2.0).rate, 2.0);
    /// ```
    pub fn new(rate: f64) -> Self {
        JointCentring { rate }
    }

    /// The seed's Eq. 18 for every joint of `chain`, written into `out` (0 for joints without
    /// finite limits).
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// let mut offset = [1.0; 7];
    /// reach_ik::JointCentring::offset(&chain, &chain.mid_limits(), &mut offset);
    /// assert!(offset.iter().all(|v| v.abs() < 1e-12));
    /// ```
    pub fn offset(chain: &Chain, q: &[f64], out: &mut [f64]) {
        let limits = chain.lower_limits().iter().zip(chain.upper_limits());
        for ((o, &qi), (&lo, &hi)) in out.iter_mut().zip(q).zip(limits) {
            let range = hi - lo;
            *o = if range.is_finite() && range > 0.0 {
                2.0 * (qi - 0.5 * (lo + hi)) / range
            } else {
                0.0
            };
        }
    }
}

impl SecondaryTask for JointCentring {
    fn joint_velocity(&mut self, chain: &Chain, q: &[f64], b: &mut [f64]) {
        JointCentring::offset(chain, q, b);
        for v in b.iter_mut() {
            *v *= -self.rate;
        }
    }
}

/// Attraction to a reference configuration: `b = -gain (q - reference)`, the descent
/// direction of `|q - reference|^2 / 2` (a preferred posture, e.g. the neutral pose).
///
/// ```
/// use reach_ik::{ReferenceConfiguration, SecondaryTask};
/// let chain = reach_kinematics::robots::panda();
/// let mut task = ReferenceConfiguration::new(&chain, &reach_kinematics::robots::PANDA_NEUTRAL, 1.0)?;
/// let mut b = [0.0; 7];
/// task.joint_velocity(&chain, &reach_kinematics::robots::PANDA_NEUTRAL, &mut b);
/// assert!(b.iter().all(|v| *v == 0.0));
/// # Ok::<(), reach_ik::IkError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceConfiguration {
    reference: Vec<f64>,
    gain: f64,
}

impl ReferenceConfiguration {
    /// Attraction to `reference` (one finite value per joint of `chain`) with `gain` (1/s).
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// assert!(reach_ik::ReferenceConfiguration::new(&chain, &[0.0; 6], 1.0).is_err());
    /// ```
    pub fn new(chain: &Chain, reference: &[f64], gain: f64) -> Result<Self, IkError> {
        chain.check_joints(reference)?;
        check_gain("gain", gain)?;
        Ok(ReferenceConfiguration {
            reference: reference.to_vec(),
            gain,
        })
    }

    /// The reference configuration.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// let t = reach_ik::ReferenceConfiguration::new(&chain, &[0.5; 7], 1.0)?;
    /// assert_eq!(t.reference(), &[0.5; 7]);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn reference(&self) -> &[f64] {
        &self.reference
    }
}

impl SecondaryTask for ReferenceConfiguration {
    fn joint_velocity(&mut self, _chain: &Chain, q: &[f64], b: &mut [f64]) {
        for ((v, qi), r) in b.iter_mut().zip(q).zip(&self.reference) {
            *v = -self.gain * (qi - r);
        }
    }
}

/// Ascent of Yoshikawa's manipulability `sqrt(det(J J^T))`: `b = gain * grad w(q)`, by central
/// differences (two Jacobians per joint), which steers the arm away from singularities.
///
/// ```
/// use reach_ik::{ManipulabilityGradient, SecondaryTask};
/// let chain = reach_kinematics::robots::panda();
/// let mut task = ManipulabilityGradient::new(&chain, 1.0)?;
/// let q = [0.0, 0.3, 0.0, -0.3, 0.0, 1.0, 0.0];
/// let mut b = [0.0; 7];
/// task.joint_velocity(&chain, &q, &mut b);
/// // A small step along b raises the manipulability.
/// let stepped: Vec<f64> = q.iter().zip(&b).map(|(q, b)| q + 0.01 * b).collect();
/// let w = |q: &[f64]| chain.manipulability(q, &mut chain.new_data());
/// assert!(w(&stepped)? > w(&q)?);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct ManipulabilityGradient {
    gain: f64,
    step: f64,
    data: ChainData,
    jacobian: Matrix6xX<f64>,
    probe: Vec<f64>,
}

impl ManipulabilityGradient {
    /// Manipulability ascent for `chain` with `gain`.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// assert!(reach_ik::ManipulabilityGradient::new(&chain, f64::NAN).is_err());
    /// ```
    pub fn new(chain: &Chain, gain: f64) -> Result<Self, IkError> {
        check_gain("gain", gain)?;
        Ok(ManipulabilityGradient {
            gain,
            step: 1e-6,
            data: chain.new_data(),
            jacobian: Matrix6xX::zeros(chain.dof()),
            probe: vec![0.0; chain.dof()],
        })
    }

    fn value(&mut self, chain: &Chain) -> f64 {
        match chain.jacobian_into(&self.probe, &mut self.data, &mut self.jacobian) {
            Ok(()) => manipulability(&self.jacobian),
            Err(_) => 0.0,
        }
    }
}

impl SecondaryTask for ManipulabilityGradient {
    fn joint_velocity(&mut self, chain: &Chain, q: &[f64], b: &mut [f64]) {
        if self.probe.len() != q.len() || self.jacobian.ncols() != chain.dof() {
            // Used with another chain than it was made for: re-size the scratch once. A `q`
            // of the wrong length then makes every probe fail, and `b` comes out zero.
            self.data = chain.new_data();
            self.jacobian = Matrix6xX::zeros(chain.dof());
            self.probe = vec![0.0; q.len()];
        }
        self.probe.copy_from_slice(q);
        for i in 0..q.len().min(b.len()) {
            self.probe[i] = q[i] + self.step;
            let up = self.value(chain);
            self.probe[i] = q[i] - self.step;
            let down = self.value(chain);
            self.probe[i] = q[i];
            b[i] = self.gain * (up - down) / (2.0 * self.step);
        }
    }
}

fn check_gain(name: &'static str, gain: f64) -> Result<(), IkError> {
    if gain.is_finite() {
        Ok(())
    } else {
        Err(IkError::InvalidOption {
            name,
            reason: format!("{gain} is not finite"),
        })
    }
}
