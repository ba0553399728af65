//! Time-optimal, jerk-limited timing of paths that blend through their waypoints, and an
//! online jerk-limited step towards a moving target.
//!
//! **Design.** Three stages, each exact where it can be:
//! 1. [`BlendedPath`]: straight segments joined by C2 quintic blends that the caller's
//!    validity checker has checked at the planning resolution (a colliding blend shrinks,
//!    then falls back to the exact corner).
//! 2. Reachability analysis along the path (the TOPP-RA idea) under the velocity and
//!    acceleration limits: closed form on the straight pieces, a grid on the blends.
//! 3. A moving-average filter in time of width `w` on the path parameter `s(t)`: it keeps
//!    the arm on the path (only `s` is filtered), keeps every average of an admissible
//!    velocity and acceleration on a straight piece admissible, and bounds the jerk by the
//!    largest change of acceleration over `w`, divided by `w`. On a straight segment the
//!    filtered trapezoid is exactly the time-optimal jerk-limited S-curve
//!    (`L/v + v/a + a/j`). `w` is chosen from the profile (a few milliseconds at Franka's
//!    limits, so jerk costs about `w` in total); the curved blends are then verified at
//!    every control period, and a blend whose samples pass a limit is slowed and retimed,
//!    and at last kept as an exact corner, where the arm rests for `w` (provably within
//!    the limits). So the sampled trajectory always passes the checks.
//!
//! [`OnlineTrajectory`] is the online step: from the current position, velocity and
//! acceleration to a target state that may change every cycle (Ruckig's problem): targets
//! at zero acceleration by a per-joint seven-segment solver here (time-optimal, then
//! synchronised to the slowest joint by a slower cruise), the general case through the
//! `rsruckig` crate.

mod blend;
mod jerk;
mod online;
mod profile;
mod topp;

pub use blend::{BlendedPath, CornerBlend};
pub use jerk::SmoothTrajectory;
pub use online::{OnlineStatus, OnlineTrajectory};

use crate::PlanError;
use crate::space::check_len;

/// Franka's control period, and the default sampling period: 1 ms.
pub const CONTROL_PERIOD: f64 = 0.001;

/// Per-joint velocity, acceleration and (optionally) jerk limits, checked finite and
/// positive.
///
/// ```
/// use reach_planning::{JointLimits, PlanError};
/// let limits = JointLimits::new(&[2.0, 2.0], &[10.0, 10.0], Some(&[5000.0, 5000.0]))?;
/// assert_eq!(limits.dof(), 2);
/// assert_eq!(limits.jerk(), Some(&[5000.0, 5000.0][..]));
/// let err = JointLimits::new(&[2.0], &[-1.0], None).unwrap_err();
/// assert!(matches!(err, PlanError::InvalidParameter { name: "max_acceleration", .. }));
/// # Ok::<(), PlanError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    velocity: Vec<f64>,
    acceleration: Vec<f64>,
    jerk: Option<Vec<f64>>,
}

impl JointLimits {
    /// Limits from per-joint maxima (rad/s, rad/s^2, rad/s^3); `jerk: None` leaves the jerk
    /// unbounded (then the trajectory is TOPP-RA's, with steps in acceleration).
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] if the lengths differ, [`PlanError::InvalidParameter`]
    /// for a limit that is not finite and positive.
    ///
    /// ```
    /// use reach_planning::JointLimits;
    /// assert!(JointLimits::new(&[1.0, 1.0], &[1.0], None).is_err());
    /// ```
    pub fn new(
        velocity: &[f64],
        acceleration: &[f64],
        jerk: Option<&[f64]>,
    ) -> Result<Self, PlanError> {
        let dof = velocity.len();
        check_positive("max_velocity", dof, velocity)?;
        check_positive("max_acceleration", dof, acceleration)?;
        if let Some(jerk) = jerk {
            check_positive("max_jerk", dof, jerk)?;
        }
        Ok(Self {
            velocity: velocity.to_vec(),
            acceleration: acceleration.to_vec(),
            jerk: jerk.map(<[f64]>::to_vec),
        })
    }

    /// Number of joints.
    ///
    /// ```
    /// assert_eq!(reach_planning::JointLimits::new(&[1.0], &[1.0], None)?.dof(), 1);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn dof(&self) -> usize {
        self.velocity.len()
    }

    /// Velocity limits.
    ///
    /// ```
    /// assert_eq!(reach_planning::JointLimits::new(&[1.5], &[1.0], None)?.velocity(), &[1.5]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn velocity(&self) -> &[f64] {
        &self.velocity
    }

    /// Acceleration limits.
    ///
    /// ```
    /// assert_eq!(reach_planning::JointLimits::new(&[1.5], &[3.0], None)?.acceleration(), &[3.0]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn acceleration(&self) -> &[f64] {
        &self.acceleration
    }

    /// Jerk limits, if bounded.
    ///
    /// ```
    /// assert_eq!(reach_planning::JointLimits::new(&[1.5], &[3.0], None)?.jerk(), None);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn jerk(&self) -> Option<&[f64]> {
        self.jerk.as_deref()
    }
}

fn check_positive(name: &'static str, dof: usize, limits: &[f64]) -> Result<(), PlanError> {
    check_len(name, dof, limits.len())?;
    match limits.iter().find(|l| !(l.is_finite() && **l > 0.0)) {
        Some(&value) => Err(PlanError::InvalidParameter {
            name,
            value,
            expected: "finite and > 0",
        }),
        None => Ok(()),
    }
}

/// Settings of [`SmoothTrajectory::plan`].
///
/// ```
/// let o = reach_planning::TimingOptions::default();
/// assert_eq!(o.period, 0.001);
/// assert!(o.blend_fraction > 0.0 && o.blend_fraction <= 0.5);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TimingOptions {
    /// Blend distance at each corner, as a fraction (0 to 0.5) of the shorter adjacent
    /// segment; 0 stops at every waypoint.
    pub blend_fraction: f64,
    /// Largest joint-space distance between the checked states of a blend (the planning
    /// resolution, radians).
    pub resolution: f64,
    /// Grid intervals per blend for the reachability analysis (30 by default: at Franka's
    /// limits, durations within 0.2 % of those on a grid of 40, at three quarters of the
    /// cost).
    pub grid_per_blend: usize,
    /// The sampling period at which the limits are verified (the robot's control period).
    pub period: f64,
}

impl Default for TimingOptions {
    fn default() -> Self {
        Self {
            blend_fraction: 0.5,
            resolution: 1.0 / 32.0,
            grid_per_blend: 30,
            period: CONTROL_PERIOD,
        }
    }
}

/// Position, velocity, acceleration and jerk of every joint at one instant.
///
/// ```
/// let s = reach_planning::MotionState::at_rest(&[0.5, 1.0]);
/// assert_eq!(s.position, vec![0.5, 1.0]);
/// assert_eq!(s.jerk, vec![0.0, 0.0]);
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MotionState {
    /// Joint positions.
    pub position: Vec<f64>,
    /// Joint velocities.
    pub velocity: Vec<f64>,
    /// Joint accelerations.
    pub acceleration: Vec<f64>,
    /// Joint jerks.
    pub jerk: Vec<f64>,
}

impl MotionState {
    /// All zeros, `dof` joints.
    ///
    /// ```
    /// assert_eq!(reach_planning::MotionState::new(3).velocity.len(), 3);
    /// ```
    pub fn new(dof: usize) -> Self {
        Self {
            position: vec![0.0; dof],
            velocity: vec![0.0; dof],
            acceleration: vec![0.0; dof],
            jerk: vec![0.0; dof],
        }
    }

    /// At rest at `position`.
    ///
    /// ```
    /// assert_eq!(reach_planning::MotionState::at_rest(&[1.0]).acceleration, vec![0.0]);
    /// ```
    pub fn at_rest(position: &[f64]) -> Self {
        let mut s = Self::new(position.len());
        s.position.copy_from_slice(position);
        s
    }
}
