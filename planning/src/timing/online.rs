//! The online step: a jerk-limited, time-optimal move from the current state to a target
//! state that may change every control cycle (Ruckig's problem). Targets at rest
//! acceleration (the usual case: a position with a velocity) are solved here, per joint in
//! closed form plus a bracketed scalar search ([`super::profile`]), allocation-free; a
//! target with a nonzero acceleration, or a duration the joint's family cannot match, goes
//! to the `rsruckig` crate.

use rsruckig::prelude::{
    InputParameter, OutputParameter, Ruckig, RuckigResult, Synchronization, ThrowErrorHandler,
};

use super::profile::{Limits1, Profile, admissible};
use super::{JointLimits, MotionState};
use crate::PlanError;
use crate::space::{check_finite, check_len};

/// What an online step reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum OnlineStatus {
    /// Still on the way to the target.
    Moving,
    /// The target state is reached within this step.
    Reached,
}

/// One cycle at a time towards a moving target: each [`step`](Self::step) takes the
/// current state (position, velocity, acceleration) and the target state, computes the
/// time-optimal jerk-limited motion between them (time-synchronised over the joints,
/// within the velocity, acceleration and jerk limits) and returns its state one period
/// later. A step from exactly the state the previous one returned, towards exactly the
/// same target, continues the motion already solved; otherwise it solves afresh (a few
/// microseconds for seven joints, allocation-free):
/// targets with zero acceleration by this crate's seven-segment solver, the others (and
/// the rare duration its profile family cannot match, see
/// [`used_fallback`](Self::used_fallback)) by `rsruckig`. For following an intercept on
/// the turntable, call it every 1 ms with the latest target.
///
/// ```
/// use reach_planning::{JointLimits, MotionState, OnlineStatus, OnlineTrajectory};
/// let limits = JointLimits::new(&[2.0], &[10.0], Some(&[5000.0]))?;
/// let mut online = OnlineTrajectory::new(&limits, 0.001)?;
/// let mut state = MotionState::at_rest(&[0.0]);
/// let mut next = MotionState::new(1);
/// let mut target = MotionState::at_rest(&[0.5]);
/// for k in 0..2000 {
///     target.position[0] = 0.5 + 0.1 * (k as f64 * 0.001); // drifting at 0.1 rad/s
///     target.velocity[0] = 0.1;
///     online.step(&state, &target, &mut next)?;
///     assert!(next.velocity[0].abs() <= 2.0 && next.jerk[0].abs() <= 5000.0 * (1.0 + 1e-9));
///     std::mem::swap(&mut state, &mut next);
/// }
/// assert!((state.position[0] - target.position[0]).abs() < 1e-3); // caught up
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug)]
pub struct OnlineTrajectory {
    dof: usize,
    period: f64,
    synchronized: bool,
    own_solver: bool,
    limits: Vec<Limits1>,
    profiles: Vec<Profile>,
    duration: f64,
    fallback: bool,
    memo: Memo,
    otg: Ruckig<0, ThrowErrorHandler>,
    input: InputParameter<0>,
    output: OutputParameter<0>,
}

impl OnlineTrajectory {
    /// A step generator at `limits` (jerk limits required) and control `period` seconds.
    ///
    /// # Errors
    /// [`PlanError::InvalidParameter`] without jerk limits or for a period that is not
    /// finite and positive.
    ///
    /// ```
    /// use reach_planning::{JointLimits, OnlineTrajectory};
    /// let no_jerk = JointLimits::new(&[2.0], &[10.0], None)?;
    /// assert!(OnlineTrajectory::new(&no_jerk, 0.001).is_err());
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn new(limits: &JointLimits, period: f64) -> Result<Self, PlanError> {
        let Some(jerk) = limits.jerk() else {
            return Err(PlanError::InvalidParameter {
                name: "max_jerk",
                value: f64::INFINITY,
                expected: "jerk limits for an online step",
            });
        };
        if !(period.is_finite() && period > 0.0) {
            return Err(PlanError::InvalidParameter {
                name: "period",
                value: period,
                expected: "finite and > 0",
            });
        }
        let dof = limits.dof();
        let mut input = InputParameter::new(Some(dof));
        input.max_velocity.copy_from_slice(limits.velocity());
        input
            .max_acceleration
            .copy_from_slice(limits.acceleration());
        input.max_jerk.copy_from_slice(jerk);
        input.synchronization = Synchronization::Time;
        let limits = (0..dof)
            .map(|k| Limits1::new(limits.velocity()[k], limits.acceleration()[k], jerk[k]))
            .collect();
        Ok(Self {
            dof,
            period,
            synchronized: true,
            own_solver: true,
            limits,
            profiles: vec![Profile::default(); dof],
            duration: 0.0,
            fallback: false,
            memo: Memo {
                valid: false,
                state: vec![0.0; 3 * dof],
                target: vec![0.0; 2 * dof],
                elapsed: 0.0,
                total: 0.0,
            },
            otg: Ruckig::new(Some(dof), period),
            input,
            output: OutputParameter::new(Some(dof)),
        })
    }

    /// Each joint moves time-optimally on its own instead of all arriving together:
    /// cheaper per step (no synchronisation) and what Ruckig recommends for tracking a
    /// target that moves every cycle, but the joints reach the target at different times,
    /// so the motion leaves the straight line between the states.
    ///
    /// ```
    /// use reach_planning::{JointLimits, MotionState, OnlineTrajectory};
    /// let limits = JointLimits::new(&[1.0; 2], &[1.0; 2], Some(&[1000.0; 2]))?;
    /// let mut online = OnlineTrajectory::new(&limits, 0.001)?.unsynchronized();
    /// let mut next = MotionState::new(2);
    /// online.step(&MotionState::at_rest(&[0.0, 0.0]), &MotionState::at_rest(&[2.0, 0.1]), &mut next)?;
    /// // Joint 1 takes its own short time, so it is ahead of joint 0 proportionally.
    /// assert!(next.position[1] / 0.1 > next.position[0] / 2.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn unsynchronized(mut self) -> Self {
        self.synchronized = false;
        self.input.synchronization = Synchronization::None;
        self
    }

    /// Every step by `rsruckig` (Ruckig's general solver), never this crate's: for
    /// comparison, or to have Ruckig's exact behaviour.
    ///
    /// ```
    /// use reach_planning::{JointLimits, MotionState, OnlineTrajectory};
    /// let limits = JointLimits::new(&[1.0], &[1.0], Some(&[1000.0]))?;
    /// let mut ours = OnlineTrajectory::new(&limits, 0.001)?;
    /// let mut ruckig = OnlineTrajectory::new(&limits, 0.001)?.with_rsruckig();
    /// let (mut a, mut b) = (MotionState::new(1), MotionState::new(1));
    /// let (start, goal) = (MotionState::at_rest(&[0.0]), MotionState::at_rest(&[2.0]));
    /// ours.step(&start, &goal, &mut a)?;
    /// ruckig.step(&start, &goal, &mut b)?;
    /// assert!(ruckig.used_fallback() && !ours.used_fallback());
    /// assert!((a.position[0] - b.position[0]).abs() < 1e-12);
    /// assert!((ours.motion_duration() - ruckig.motion_duration()).abs() < 1e-9);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn with_rsruckig(mut self) -> Self {
        self.own_solver = false;
        self
    }

    /// From `current` towards `target` (positions, velocities and accelerations are used;
    /// jerks ignored), writes the state one period later into `next` (its vectors need
    /// `dof` entries), including the jerk.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] or [`PlanError::NonFinite`] for a malformed state,
    /// [`PlanError::InvalidParameter`] (`name: "target"`) for a target the limits cannot
    /// hold (a target velocity or acceleration past them).
    ///
    /// ```
    /// use reach_planning::{JointLimits, MotionState, OnlineTrajectory, PlanError};
    /// let limits = JointLimits::new(&[2.0], &[10.0], Some(&[5000.0]))?;
    /// let mut online = OnlineTrajectory::new(&limits, 0.001)?;
    /// let mut next = MotionState::new(1);
    /// let mut too_fast = MotionState::at_rest(&[1.0]);
    /// too_fast.velocity[0] = 3.0;
    /// let err = online.step(&MotionState::at_rest(&[0.0]), &too_fast, &mut next).unwrap_err();
    /// assert!(matches!(err, PlanError::InvalidParameter { name: "target", .. }));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn step(
        &mut self,
        current: &MotionState,
        target: &MotionState,
        next: &mut MotionState,
    ) -> Result<OnlineStatus, PlanError> {
        self.check("current", current)?;
        self.check("target", target)?;
        for (what, v) in [
            ("next", &next.position),
            ("next", &next.velocity),
            ("next", &next.acceleration),
            ("next", &next.jerk),
        ] {
            check_len(what, self.dof, v.len())?;
        }
        self.fallback = false;
        if self.own_solver
            && let Some(status) = self.own_step(current, target, next)
        {
            return Ok(status);
        }
        self.memo.valid = false;
        self.fallback = true;
        self.ruckig_step(current, target, next)
    }

    /// The step by this module's own solver, `None` where it does not apply (a target
    /// acceleration, a state past the limits, a blocked synchronisation).
    fn own_step(
        &mut self,
        current: &MotionState,
        target: &MotionState,
        next: &mut MotionState,
    ) -> Option<OnlineStatus> {
        if target.acceleration.iter().any(|&a| a != 0.0) {
            return None;
        }
        let unchanged = self.memo.matches(current, target);
        if unchanged {
            // The same target from the state the last step returned: the same motion,
            // one period further along.
            self.memo.elapsed += self.period;
        } else {
            self.solve(current, target)?;
            self.memo.elapsed = 0.0;
        }
        let t = self.memo.elapsed + self.period;
        for k in 0..self.dof {
            let p = &self.profiles[k];
            let (q, v, a, j) = if p.duration <= t {
                // Arrived within this step: exactly the target, moving on at its velocity.
                let vf = target.velocity[k];
                (target.position[k] + vf * (t - p.duration), vf, 0.0, 0.0)
            } else {
                p.at(t)
            };
            next.position[k] = q;
            next.velocity[k] = v;
            next.acceleration[k] = a;
            next.jerk[k] = j;
        }
        self.memo.store(next, target);
        self.duration = (self.memo.total - self.memo.elapsed).max(0.0);
        Some(if self.duration <= self.period {
            OnlineStatus::Reached
        } else {
            OnlineStatus::Moving
        })
    }

    /// Every joint's profile from `current` to `target`, synchronised if asked; `None`
    /// where the own solver does not apply.
    fn solve(&mut self, current: &MotionState, target: &MotionState) -> Option<()> {
        let mut duration: f64 = 0.0;
        for k in 0..self.dof {
            let l = self.limits[k];
            let (v0, a0) = (current.velocity[k], current.acceleration[k]);
            if !admissible(v0, a0, l) {
                return None;
            }
            let start = (current.position[k], v0, a0);
            let goal = (target.position[k], target.velocity[k]);
            self.profiles[k] = Profile::time_optimal(start, goal, l)?;
            duration = duration.max(self.profiles[k].duration);
        }
        if self.synchronized {
            for k in 0..self.dof {
                let p = self.profiles[k];
                if p.duration < duration {
                    let start = (
                        current.position[k],
                        current.velocity[k],
                        current.acceleration[k],
                    );
                    let goal = (target.position[k], target.velocity[k]);
                    self.profiles[k] =
                        Profile::with_duration(start, goal, self.limits[k], duration, &p)?;
                }
            }
        }
        self.memo.total = duration;
        Some(())
    }

    /// The step by `rsruckig`.
    fn ruckig_step(
        &mut self,
        current: &MotionState,
        target: &MotionState,
        next: &mut MotionState,
    ) -> Result<OnlineStatus, PlanError> {
        let n = self.dof;
        self.input
            .current_position
            .copy_from_slice(&current.position[..n]);
        self.input
            .current_velocity
            .copy_from_slice(&current.velocity[..n]);
        self.input
            .current_acceleration
            .copy_from_slice(&current.acceleration[..n]);
        self.input
            .target_position
            .copy_from_slice(&target.position[..n]);
        self.input
            .target_velocity
            .copy_from_slice(&target.velocity[..n]);
        self.input
            .target_acceleration
            .copy_from_slice(&target.acceleration[..n]);
        let result = self
            .otg
            .update(&self.input, &mut self.output)
            .map_err(|_| unreachable_target())?;
        next.position[..n].copy_from_slice(&self.output.new_position);
        next.velocity[..n].copy_from_slice(&self.output.new_velocity);
        next.acceleration[..n].copy_from_slice(&self.output.new_acceleration);
        next.jerk[..n].copy_from_slice(&self.output.new_jerk);
        self.duration = self.output.trajectory.get_duration();
        match result {
            RuckigResult::Working => Ok(OnlineStatus::Moving),
            RuckigResult::Finished => Ok(OnlineStatus::Reached),
            _ => Err(unreachable_target()),
        }
    }

    /// Duration of the motion computed by the last step, from its start state to the
    /// target, in seconds.
    ///
    /// ```
    /// use reach_planning::{JointLimits, MotionState, OnlineTrajectory};
    /// let limits = JointLimits::new(&[1.0], &[1.0], Some(&[1000.0]))?;
    /// let mut online = OnlineTrajectory::new(&limits, 0.001)?;
    /// let mut next = MotionState::new(1);
    /// online.step(&MotionState::at_rest(&[0.0]), &MotionState::at_rest(&[2.0]), &mut next)?;
    /// assert!((online.motion_duration() - (2.0 + 1.0 + 0.001)).abs() < 1e-6); // L/v + v/a + a/j
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn motion_duration(&self) -> f64 {
        self.duration
    }

    /// Whether the last step went to `rsruckig` (a target acceleration, a current state
    /// past the limits, a duration the own solver's profile family cannot match, or
    /// [`with_rsruckig`](Self::with_rsruckig)) rather than this crate's solver.
    ///
    /// ```
    /// use reach_planning::{JointLimits, MotionState, OnlineTrajectory};
    /// let limits = JointLimits::new(&[1.0], &[1.0], Some(&[1000.0]))?;
    /// let mut online = OnlineTrajectory::new(&limits, 0.001)?;
    /// let mut next = MotionState::new(1);
    /// online.step(&MotionState::at_rest(&[0.0]), &MotionState::at_rest(&[2.0]), &mut next)?;
    /// assert!(!online.used_fallback());
    /// let mut accelerating = MotionState::at_rest(&[2.0]);
    /// accelerating.acceleration[0] = 0.5;
    /// online.step(&MotionState::at_rest(&[0.0]), &accelerating, &mut next)?;
    /// assert!(online.used_fallback());
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn used_fallback(&self) -> bool {
        self.fallback
    }

    fn check(&self, what: &'static str, s: &MotionState) -> Result<(), PlanError> {
        for v in [&s.position, &s.velocity, &s.acceleration] {
            check_len(what, self.dof, v.len())?;
            check_finite(what, v)?;
        }
        Ok(())
    }
}

/// What the last own step solved and returned: a step from exactly that state towards
/// exactly that target continues the same motion instead of solving again.
#[derive(Debug, Clone)]
struct Memo {
    valid: bool,
    /// Position, velocity and acceleration returned, `dof` each.
    state: Vec<f64>,
    /// Target position and velocity, `dof` each.
    target: Vec<f64>,
    /// Time along the motion at the start of the last step.
    elapsed: f64,
    /// Duration of the motion from where it was solved.
    total: f64,
}

impl Memo {
    fn matches(&self, current: &MotionState, target: &MotionState) -> bool {
        let n = self.target.len() / 2;
        self.valid
            && self.state[..n] == current.position[..n]
            && self.state[n..2 * n] == current.velocity[..n]
            && self.state[2 * n..] == current.acceleration[..n]
            && self.target[..n] == target.position[..n]
            && self.target[n..] == target.velocity[..n]
    }

    fn store(&mut self, next: &MotionState, target: &MotionState) {
        let n = self.target.len() / 2;
        self.state[..n].copy_from_slice(&next.position[..n]);
        self.state[n..2 * n].copy_from_slice(&next.velocity[..n]);
        self.state[2 * n..].copy_from_slice(&next.acceleration[..n]);
        self.target[..n].copy_from_slice(&target.position[..n]);
        self.target[n..].copy_from_slice(&target.velocity[..n]);
        self.valid = true;
    }
}

fn unreachable_target() -> PlanError {
    PlanError::InvalidParameter {
        name: "target",
        value: f64::NAN,
        expected: "a state the velocity and acceleration limits can hold",
    }
}
