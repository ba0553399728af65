//! Time parameterisation: synchronised trapezoidal velocity profiles through waypoints.

use crate::space::check_len;
use crate::{Path, PlanError};

/// Limits are shrunk by this factor so that rounding never lifts a sampled velocity or
/// acceleration above the caller's limit.
const SAFETY: f64 = 1.0 - 1e-9;

/// A trajectory that follows a path exactly, segment by segment: on each straight
/// segment all joints move along the same scalar trapezoidal profile (accelerate, cruise,
/// decelerate), so they start and stop together and the arm stays on the checked
/// segment. The profile is the fastest one in which no joint exceeds its velocity or
/// acceleration limit. The arm comes to rest at every waypoint, which a piecewise-linear
/// path needs to be followed exactly (turning a corner at speed would take an infinite
/// acceleration); waypoints on a straight line with their neighbours are merged first so
/// it does not stop for nothing.
///
/// ```
/// use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_NEUTRAL, PANDA_VELOCITY};
/// use reach_planning::{Path, Trajectory};
///
/// let mut goal = PANDA_NEUTRAL;
/// goal[0] += 1.0;
/// let path = Path::from_waypoints(&[PANDA_NEUTRAL, goal])?;
/// let traj = Trajectory::new(&path, &PANDA_VELOCITY, &PANDA_ACCELERATION)?;
/// // Joint 1 moves 1 rad at 2.175 rad/s and 15 rad/s^2: 1/2.175 + 2.175/15 s.
/// assert!((traj.duration() - (1.0 / 2.175 + 2.175 / 15.0)).abs() < 1e-6);
/// let mid = traj.sample(traj.duration() / 2.0);
/// assert!((mid.position[0] - (PANDA_NEUTRAL[0] + 0.5)).abs() < 1e-9);
/// assert!(mid.velocity[0] <= 2.175);
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    waypoints: Path,
    /// Time at which the arm is at rest at each waypoint.
    times: Vec<f64>,
    /// Profile of each segment.
    profiles: Vec<Profile>,
}

/// The scalar trapezoid `s: [0, duration] -> [0, 1]` of one segment.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Profile {
    duration: f64,
    /// Length of the acceleration (and of the deceleration) phase.
    ramp: f64,
    accel: f64,
    peak: f64,
}

impl Profile {
    /// The fastest trapezoid over `s` in [0, 1] with `|ds/dt| <= v` and `|d2s/dt2| <= a`.
    fn fastest(v: f64, a: f64) -> Self {
        if v * v >= a {
            // Triangle: the velocity limit is never reached on a unit distance.
            let ramp = (1.0 / a).sqrt();
            Self {
                duration: 2.0 * ramp,
                ramp,
                accel: a,
                peak: a * ramp,
            }
        } else {
            let ramp = v / a;
            Self {
                duration: 1.0 / v + ramp,
                ramp,
                accel: a,
                peak: v,
            }
        }
    }

    /// `(s, ds/dt, d2s/dt2)` at time `t` in [0, duration].
    fn at(&self, t: f64) -> (f64, f64, f64) {
        let Self {
            duration,
            ramp,
            accel,
            peak,
        } = *self;
        if t < ramp {
            (0.5 * accel * t * t, accel * t, accel)
        } else if t <= duration - ramp {
            (0.5 * accel * ramp * ramp + peak * (t - ramp), peak, 0.0)
        } else {
            let r = (duration - t).max(0.0);
            (1.0 - 0.5 * accel * r * r, accel * r, -accel)
        }
    }
}

/// Position, velocity and acceleration of every joint at one instant.
///
/// ```
/// use reach_planning::{Path, Trajectory};
/// let path = Path::from_waypoints(&[[0.0], [1.0]])?;
/// let traj = Trajectory::new(&path, &[1.0], &[1.0])?;
/// let end = traj.sample(traj.duration());
/// assert_eq!(end.position, vec![1.0]);
/// assert_eq!(end.velocity, vec![0.0]);
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryPoint {
    /// Joint positions.
    pub position: Vec<f64>,
    /// Joint velocities.
    pub velocity: Vec<f64>,
    /// Joint accelerations (piecewise constant; at a switching instant, the value of the
    /// phase that starts there).
    pub acceleration: Vec<f64>,
}

impl Trajectory {
    /// Times `path` under per-joint `max_velocity` and `max_acceleration` (units per
    /// second and per second squared; for the Panda `reach_kinematics::robots::PANDA_VELOCITY`
    /// and `PANDA_ACCELERATION`).
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] for an empty path or limits of the wrong length,
    /// [`PlanError::InvalidParameter`] for a limit that is not finite and positive.
    ///
    /// ```
    /// use reach_planning::{Path, PlanError, Trajectory};
    /// let path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 1.0]])?;
    /// let err = Trajectory::new(&path, &[1.0, 0.0], &[1.0, 1.0]).unwrap_err();
    /// assert!(matches!(err, PlanError::InvalidParameter { name: "max_velocity", .. }));
    /// assert!(Trajectory::new(&path, &[1.0], &[1.0, 1.0]).is_err());
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn new(
        path: &Path,
        max_velocity: &[f64],
        max_acceleration: &[f64],
    ) -> Result<Self, PlanError> {
        if path.is_empty() {
            return Err(PlanError::WrongLength {
                what: "path",
                expected: 1,
                got: 0,
            });
        }
        check_limits("max_velocity", path.dof(), max_velocity)?;
        check_limits("max_acceleration", path.dof(), max_acceleration)?;
        let mut waypoints = path.clone();
        waypoints.remove_collinear(1e-12);
        let mut times = vec![0.0];
        let mut profiles = Vec::with_capacity(waypoints.len().saturating_sub(1));
        for (a, b) in waypoints.segments() {
            let profile = segment_profile(a, b, max_velocity, max_acceleration);
            times.push(times.last().copied().unwrap_or(0.0) + profile.duration);
            profiles.push(profile);
        }
        Ok(Self {
            waypoints,
            times,
            profiles,
        })
    }

    /// Total duration in seconds.
    ///
    /// ```
    /// use reach_planning::{Path, Trajectory};
    /// let still = Trajectory::new(&Path::from_waypoints(&[[0.5]])?, &[1.0], &[1.0])?;
    /// assert_eq!(still.duration(), 0.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Number of joints.
    ///
    /// ```
    /// use reach_planning::{Path, Trajectory};
    /// let t = Trajectory::new(&Path::from_waypoints(&[[0.0, 0.0]])?, &[1.0; 2], &[1.0; 2])?;
    /// assert_eq!(t.dof(), 2);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn dof(&self) -> usize {
        self.waypoints.dof()
    }

    /// The waypoints the arm stops at (the path with collinear waypoints merged).
    ///
    /// ```
    /// use reach_planning::{Path, Trajectory};
    /// let path = Path::from_waypoints(&[[0.0], [0.5], [1.0]])?;
    /// let t = Trajectory::new(&path, &[1.0], &[1.0])?;
    /// assert_eq!(t.waypoints().len(), 2);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn waypoints(&self) -> &Path {
        &self.waypoints
    }

    /// The time at which the arm is at each of [`waypoints`](Self::waypoints).
    ///
    /// ```
    /// use reach_planning::{Path, Trajectory};
    /// let t = Trajectory::new(&Path::from_waypoints(&[[0.0], [1.0], [0.0]])?, &[1.0], &[1.0])?;
    /// assert_eq!(t.waypoint_times().len(), 3);
    /// assert_eq!(t.waypoint_times()[2], t.duration());
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn waypoint_times(&self) -> &[f64] {
        &self.times
    }

    /// Position, velocity and acceleration at time `t` (clamped to [0, duration]).
    ///
    /// ```
    /// use reach_planning::{Path, Trajectory};
    /// let t = Trajectory::new(&Path::from_waypoints(&[[0.0], [2.0]])?, &[1.0], &[1.0])?;
    /// assert_eq!(t.sample(-1.0).position, vec![0.0]);
    /// assert!((t.sample(1.5).velocity[0] - 1.0).abs() < 1e-6); // cruising at the limit
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn sample(&self, t: f64) -> TrajectoryPoint {
        let dof = self.dof();
        let mut point = TrajectoryPoint {
            position: vec![0.0; dof],
            velocity: vec![0.0; dof],
            acceleration: vec![0.0; dof],
        };
        self.sample_into(
            t,
            &mut point.position,
            &mut point.velocity,
            &mut point.acceleration,
        );
        point
    }

    /// As [`sample`](Self::sample), writing into caller buffers (no allocation; entries
    /// beyond `dof` are left alone).
    ///
    /// ```
    /// use reach_planning::{Path, Trajectory};
    /// let t = Trajectory::new(&Path::from_waypoints(&[[0.0], [2.0]])?, &[1.0], &[1.0])?;
    /// let (mut q, mut qd, mut qdd) = ([0.0], [0.0], [0.0]);
    /// t.sample_into(0.5, &mut q, &mut qd, &mut qdd);
    /// assert!((q[0] - 0.125).abs() < 1e-6 && (qd[0] - 0.5).abs() < 1e-6 && (qdd[0] - 1.0).abs() < 1e-6);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn sample_into(
        &self,
        t: f64,
        position: &mut [f64],
        velocity: &mut [f64],
        acceleration: &mut [f64],
    ) {
        let t = if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, self.duration())
        };
        // The segment whose start time is the last one at or before `t`.
        let seg = self
            .times
            .partition_point(|&start| start <= t)
            .saturating_sub(1);
        let (Some(profile), Some(a), Some(b)) = (
            self.profiles.get(seg),
            self.waypoints.waypoint(seg),
            self.waypoints.waypoint(seg + 1),
        ) else {
            // At (or past) the last waypoint: at rest there.
            let last = self.waypoints.last().unwrap_or(&[]);
            position.iter_mut().zip(last).for_each(|(p, &x)| *p = x);
            velocity.iter_mut().take(self.dof()).for_each(|v| *v = 0.0);
            acceleration
                .iter_mut()
                .take(self.dof())
                .for_each(|v| *v = 0.0);
            return;
        };
        let (s, sd, sdd) = profile.at(t - self.times[seg]);
        for (j, (&x, &y)) in a.iter().zip(b).enumerate() {
            let delta = y - x;
            if let Some(p) = position.get_mut(j) {
                *p = (1.0 - s) * x + s * y;
            }
            if let Some(v) = velocity.get_mut(j) {
                *v = sd * delta;
            }
            if let Some(acc) = acceleration.get_mut(j) {
                *acc = sdd * delta;
            }
        }
    }
}

/// The profile of segment `a -> b`: the scalar limits are the tightest joint's.
fn segment_profile(a: &[f64], b: &[f64], vmax: &[f64], amax: &[f64]) -> Profile {
    let (mut v, mut acc) = (f64::INFINITY, f64::INFINITY);
    for (((&x, &y), &vj), &aj) in a.iter().zip(b).zip(vmax).zip(amax) {
        let d = (y - x).abs();
        if d > 0.0 {
            v = v.min(vj / d);
            acc = acc.min(aj / d);
        }
    }
    if !(v.is_finite() && acc.is_finite()) {
        // No joint moves (merging leaves no such segment, but stay total).
        return Profile {
            duration: 0.0,
            ramp: 0.0,
            accel: 0.0,
            peak: 0.0,
        };
    }
    Profile::fastest(v * SAFETY, acc * SAFETY)
}

fn check_limits(name: &'static str, dof: usize, limits: &[f64]) -> Result<(), PlanError> {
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
