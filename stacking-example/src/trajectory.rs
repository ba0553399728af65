//! Timed joint trajectories: what a strategy hands to [`crate::hardware::Arm::execute`].
//!
//! Anything that can say where the joints should be at time `t` is a [`JointTrajectory`]; the
//! planners' time-parameterised paths (`reach_planning::Trajectory`) are one, and
//! [`WaypointTrajectory`] is a small one of our own (timed waypoints, linear or smooth
//! between them).
//!
//! ```
//! use reach_stacking::trajectory::{JointTrajectory, WaypointTrajectory};
//! use reach_kinematics::robots::PANDA_NEUTRAL;
//! let mut goal = PANDA_NEUTRAL;
//! goal[0] += 0.5;
//! let t = WaypointTrajectory::timed(&[PANDA_NEUTRAL, goal], 1.0)?;
//! let mut q = [0.0; 7];
//! t.position_into(t.duration(), &mut q);
//! assert_eq!(q, goal);
//! t.position_into(0.5 * t.duration(), &mut q);
//! assert!((q[0] - 0.25).abs() < 1e-12); // halfway at half time (a symmetric profile)
//! # Ok::<(), reach_stacking::trajectory::TrajectoryError>(())
//! ```

use crate::hardware::ARM_DOF;
use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_JERK, PANDA_VELOCITY};
use thiserror::Error;

/// Joint positions as a function of time, from `t = 0` to [`duration`](Self::duration).
pub trait JointTrajectory: Send + std::fmt::Debug {
    /// Length in time (s).
    fn duration(&self) -> f64;

    /// Writes the joint positions at `t` into `q`; `t` outside `[0, duration]` gives the
    /// nearest end.
    fn position_into(&self, t: f64, q: &mut [f64; ARM_DOF]);
}

/// Why a trajectory could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// No waypoints.
    #[error("a trajectory needs at least one waypoint")]
    Empty,
    /// Not one time per waypoint.
    #[error("{times} times for {points} waypoints")]
    LengthMismatch {
        /// Number of times.
        times: usize,
        /// Number of waypoints.
        points: usize,
    },
    /// Times must start at 0 and increase strictly.
    #[error("waypoint {index}: times must start at 0 and increase")]
    Times {
        /// The first bad waypoint.
        index: usize,
    },
    /// A NaN or infinite value.
    #[error("waypoint {index} is not finite")]
    NotFinite {
        /// The bad waypoint.
        index: usize,
    },
    /// A speed scale outside (0, 1].
    #[error("speed scale {0} is not in (0, 1]")]
    Speed(f64),
}

/// How the joints move between two waypoints.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// At constant velocity (for densely sampled paths).
    Linear,
    /// Along a quintic that starts and stops with zero velocity and acceleration.
    Smooth,
}

/// Timed waypoints, joined linearly or smoothly.
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointTrajectory {
    times: Vec<f64>,
    points: Vec<[f64; ARM_DOF]>,
    interpolation: Interpolation,
}

/// Peak velocity and acceleration of the quintic `10 s^3 - 15 s^4 + 6 s^5` over a unit
/// step in unit time.
const QUINTIC_PEAK_VELOCITY: f64 = 1.875;
const QUINTIC_PEAK_ACCELERATION: f64 = 5.773_502_691_896_258;
/// Peak jerk of the same quintic (at its ends).
const QUINTIC_PEAK_JERK: f64 = 60.0;

impl WaypointTrajectory {
    /// The arm at `points[i]` at `times[i]`; times start at 0 and increase.
    ///
    /// # Errors
    /// [`TrajectoryError`] for empty input, mismatched lengths, bad times or NaN.
    pub fn new(
        times: Vec<f64>,
        points: Vec<[f64; ARM_DOF]>,
        interpolation: Interpolation,
    ) -> Result<Self, TrajectoryError> {
        if points.is_empty() {
            return Err(TrajectoryError::Empty);
        }
        if times.len() != points.len() {
            return Err(TrajectoryError::LengthMismatch {
                times: times.len(),
                points: points.len(),
            });
        }
        if let Some(index) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(TrajectoryError::NotFinite { index });
        }
        let bad_time = |i: usize| {
            let t = times[i];
            !t.is_finite() || if i == 0 { t != 0.0 } else { t <= times[i - 1] }
        };
        if let Some(index) = (0..times.len()).find(|&i| bad_time(i)) {
            return Err(TrajectoryError::Times { index });
        }
        Ok(WaypointTrajectory {
            times,
            points,
            interpolation,
        })
    }

    /// Smooth motion through `points`, stopping at each, every segment as fast as the
    /// Panda's velocity, acceleration and jerk limits scaled by `speed` (in (0, 1]) allow.
    ///
    /// # Errors
    /// As [`new`](Self::new), and [`TrajectoryError::Speed`].
    pub fn timed(points: &[[f64; ARM_DOF]], speed: f64) -> Result<Self, TrajectoryError> {
        if !(speed > 0.0 && speed <= 1.0) {
            return Err(TrajectoryError::Speed(speed));
        }
        let mut times = Vec::with_capacity(points.len());
        let mut t = 0.0;
        for (i, p) in points.iter().enumerate() {
            if i > 0 {
                t += segment_time(&points[i - 1], p, speed);
            }
            times.push(t);
        }
        Self::new(times, points.to_vec(), Interpolation::Smooth)
    }

    /// Standing still at `q` for `duration` seconds.
    ///
    /// # Errors
    /// [`TrajectoryError::NotFinite`] or [`TrajectoryError::Times`] for a bad input.
    pub fn hold(q: [f64; ARM_DOF], duration: f64) -> Result<Self, TrajectoryError> {
        Self::new(vec![0.0, duration], vec![q, q], Interpolation::Linear)
    }

    /// The waypoints.
    pub fn points(&self) -> &[[f64; ARM_DOF]] {
        &self.points
    }

    /// The time of each waypoint.
    pub fn times(&self) -> &[f64] {
        &self.times
    }
}

/// Shortest smooth-segment time within the scaled Panda limits (at least 10 ms). A quintic
/// is continuous in acceleration, so its only jerk steps are at rest, bounded as well.
fn segment_time(a: &[f64; ARM_DOF], b: &[f64; ARM_DOF], speed: f64) -> f64 {
    (0..ARM_DOF)
        .map(|j| {
            let step = (b[j] - a[j]).abs();
            let by_velocity = QUINTIC_PEAK_VELOCITY * step / (PANDA_VELOCITY[j] * speed);
            let by_acceleration =
                (QUINTIC_PEAK_ACCELERATION * step / (PANDA_ACCELERATION[j] * speed)).sqrt();
            let by_jerk = (QUINTIC_PEAK_JERK * step / (PANDA_JERK[j] * speed)).cbrt();
            by_velocity.max(by_acceleration).max(by_jerk)
        })
        .fold(0.01, f64::max)
}

impl JointTrajectory for WaypointTrajectory {
    fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    fn position_into(&self, t: f64, q: &mut [f64; ARM_DOF]) {
        let t = if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, self.duration())
        };
        // The segment whose start is the last time at or before t.
        let seg = self.times.partition_point(|&s| s <= t).saturating_sub(1);
        let (Some(a), Some(b)) = (self.points.get(seg), self.points.get(seg + 1)) else {
            *q = self.points[self.points.len() - 1];
            return;
        };
        let tau = (t - self.times[seg]) / (self.times[seg + 1] - self.times[seg]);
        let s = match self.interpolation {
            Interpolation::Linear => tau,
            Interpolation::Smooth => tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau),
        };
        for j in 0..ARM_DOF {
            q[j] = a[j] + (b[j] - a[j]) * s;
        }
    }
}

/// Joint positions sampled at a fixed period from `t = 0` (what a controller streams),
/// joined linearly: exact at every multiple of the period.
///
/// ```
/// use reach_stacking::trajectory::{JointTrajectory, SampledTrajectory};
/// let t = SampledTrajectory::new(0.001, vec![[0.0; 7], [0.001; 7], [0.002; 7]])?;
/// assert!((t.duration() - 0.002).abs() < 1e-15);
/// let mut q = [0.0; 7];
/// t.position_into(0.0015, &mut q);
/// assert!((q[3] - 0.0015).abs() < 1e-15);
/// # Ok::<(), reach_stacking::trajectory::TrajectoryError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SampledTrajectory {
    period: f64,
    samples: Vec<[f64; ARM_DOF]>,
}

impl SampledTrajectory {
    /// Sample `k` at `k * period`.
    ///
    /// # Errors
    /// [`TrajectoryError::Empty`] without samples, [`TrajectoryError::Times`] for a period
    /// that is not finite and positive, [`TrajectoryError::NotFinite`] for a NaN sample.
    pub fn new(period: f64, samples: Vec<[f64; ARM_DOF]>) -> Result<Self, TrajectoryError> {
        if samples.is_empty() {
            return Err(TrajectoryError::Empty);
        }
        if !(period.is_finite() && period > 0.0) {
            return Err(TrajectoryError::Times { index: 1 });
        }
        if let Some(index) = samples
            .iter()
            .position(|p| p.iter().any(|v| !v.is_finite()))
        {
            return Err(TrajectoryError::NotFinite { index });
        }
        Ok(SampledTrajectory { period, samples })
    }

    /// The samples.
    pub fn samples(&self) -> &[[f64; ARM_DOF]] {
        &self.samples
    }

    /// The sampling period (s).
    pub fn period(&self) -> f64 {
        self.period
    }
}

impl JointTrajectory for SampledTrajectory {
    fn duration(&self) -> f64 {
        (self.samples.len() - 1) as f64 * self.period
    }

    fn position_into(&self, t: f64, q: &mut [f64; ARM_DOF]) {
        let last = self.samples.len() - 1;
        let x = if t.is_nan() { 0.0 } else { t / self.period };
        let x = x.clamp(0.0, last as f64);
        let k = (x.floor() as usize).min(last.saturating_sub(1));
        let Some(b) = self.samples.get(k + 1) else {
            *q = self.samples[last];
            return;
        };
        let (a, f) = (&self.samples[k], x - k as f64);
        for j in 0..ARM_DOF {
            q[j] = a[j] + (b[j] - a[j]) * f;
        }
    }
}

/// The time-optimal, jerk-limited trajectories of `reach-planning` (blended through the
/// waypoints): what the stacking strategy sends. Positions come from the path parameter
/// and the blended path, without allocating.
///
/// ```
/// use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_JERK, PANDA_NEUTRAL, PANDA_VELOCITY};
/// use reach_planning::{JointLimits, Path, SmoothTrajectory, TimingOptions};
/// use reach_stacking::hardware::CommandMonitor;
/// use reach_stacking::trajectory::JointTrajectory;
/// let mut goal = PANDA_NEUTRAL;
/// goal[0] += 1.0;
/// let limits = JointLimits::new(&PANDA_VELOCITY, &PANDA_ACCELERATION, Some(&PANDA_JERK))?;
/// let path = Path::from_waypoints(&[PANDA_NEUTRAL, goal])?;
/// let t = SmoothTrajectory::plan(&path, &limits, &TimingOptions::default(), &mut |_: &[f64]| true)?;
/// let mut q = [0.0; 7];
/// JointTrajectory::position_into(&t, t.duration(), &mut q);
/// assert!((q[0] - goal[0]).abs() < 1e-12);
/// assert!(CommandMonitor::at_rest(PANDA_NEUTRAL).verify(&t).is_ok()); // the arm takes it
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
impl JointTrajectory for reach_planning::SmoothTrajectory {
    fn duration(&self) -> f64 {
        reach_planning::SmoothTrajectory::duration(self)
    }

    fn position_into(&self, t: f64, q: &mut [f64; ARM_DOF]) {
        let s = self.path_parameter(t);
        if self.dof() == ARM_DOF {
            self.path().position_into(s, q);
        }
    }
}

/// The planners' timed paths: synchronised trapezoids through the waypoints, stopping at
/// each (`reach_planning::Trajectory::new(&path, &PANDA_VELOCITY, &PANDA_ACCELERATION)`).
/// A trajectory of other than seven joints fills only the joints it has.
///
/// ```
/// use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_NEUTRAL, PANDA_VELOCITY};
/// use reach_planning::{Path, Trajectory};
/// use reach_stacking::trajectory::JointTrajectory;
/// let mut goal = PANDA_NEUTRAL;
/// goal[0] += 1.0;
/// let t = Trajectory::new(&Path::from_waypoints(&[PANDA_NEUTRAL, goal])?, &PANDA_VELOCITY, &PANDA_ACCELERATION)?;
/// let mut q = [0.0; 7];
/// JointTrajectory::position_into(&t, t.duration(), &mut q);
/// assert_eq!(q, goal);
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
impl JointTrajectory for reach_planning::Trajectory {
    fn duration(&self) -> f64 {
        reach_planning::Trajectory::duration(self)
    }

    fn position_into(&self, t: f64, q: &mut [f64; ARM_DOF]) {
        let (mut velocity, mut acceleration) = ([0.0; ARM_DOF], [0.0; ARM_DOF]);
        self.sample_into(t, q, &mut velocity, &mut acceleration);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use reach_kinematics::robots::PANDA_NEUTRAL;

    #[test]
    fn timed_segments_respect_the_scaled_limits() {
        let mut goal = PANDA_NEUTRAL;
        goal[1] += 0.8;
        goal[6] -= 1.2;
        let traj = WaypointTrajectory::timed(&[PANDA_NEUTRAL, goal, PANDA_NEUTRAL], 0.5).unwrap();
        let dt = 1e-3;
        let (mut a, mut b) = ([0.0; 7], [0.0; 7]);
        let mut t = 0.0;
        while t < traj.duration() {
            traj.position_into(t, &mut a);
            traj.position_into(t + dt, &mut b);
            for j in 0..7 {
                assert!((b[j] - a[j]).abs() / dt <= 0.5 * PANDA_VELOCITY[j] * 1.001);
            }
            t += dt;
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let q = PANDA_NEUTRAL;
        assert_eq!(
            WaypointTrajectory::new(vec![], vec![], Interpolation::Linear),
            Err(TrajectoryError::Empty)
        );
        assert!(matches!(
            WaypointTrajectory::new(vec![0.0, 0.0], vec![q, q], Interpolation::Linear),
            Err(TrajectoryError::Times { index: 1 })
        ));
        let mut nan = q;
        nan[3] = f64::NAN;
        assert!(matches!(
            WaypointTrajectory::new(vec![0.0, 1.0], vec![q, nan], Interpolation::Smooth),
            Err(TrajectoryError::NotFinite { index: 1 })
        ));
        assert!(WaypointTrajectory::timed(&[q], 0.0).is_err());
        assert!(WaypointTrajectory::hold(q, -1.0).is_err());
    }
}
