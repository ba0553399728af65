//! When a planner gives up: a time budget, an iteration budget, a stop closure.

use std::fmt;
use std::time::{Duration, Instant};

use crate::PlanError;

/// Reading the clock costs about 30 ns; an iteration of a tree planner is a microsecond
/// or more, so the clock is read every few iterations only.
const CLOCK_EVERY: u64 = 8;

/// The stop condition handed to [`Planner::solve`](crate::Planner::solve): any
/// combination of a time budget, an iteration budget and a closure that says stop (a
/// cancel button, a shared flag). The first that fires ends the search with
/// [`PlanError::Timeout`].
///
/// What an iteration is depends on the planner (one sample for RRT, one extend and
/// connect for RRT-Connect, one gradient step for the potential field); the time budget
/// counts from [`start`](Self::start), which `solve` calls.
///
/// ```
/// use std::time::Duration;
/// use reach_planning::Termination;
///
/// let mut stop = Termination::iterations(3).with_time(Duration::from_secs(1));
/// stop.start();
/// assert!(!stop.should_stop());
/// assert!(!stop.should_stop());
/// assert!(!stop.should_stop());
/// assert!(stop.should_stop());
/// assert_eq!(stop.iterations_used(), 3);
/// ```
pub struct Termination<'a> {
    time_budget: Option<Duration>,
    max_iterations: Option<u64>,
    stop: Option<&'a mut dyn FnMut() -> bool>,
    started: Instant,
    used: u64,
}

impl fmt::Debug for Termination<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Termination")
            .field("time_budget", &self.time_budget)
            .field("max_iterations", &self.max_iterations)
            .field("has_stop_closure", &self.stop.is_some())
            .field("iterations_used", &self.used)
            .finish()
    }
}

impl<'a> Termination<'a> {
    fn empty() -> Self {
        Self {
            time_budget: None,
            max_iterations: None,
            stop: None,
            started: Instant::now(),
            used: 0,
        }
    }

    /// Stop after `budget` of wall-clock time.
    ///
    /// ```
    /// use std::time::Duration;
    /// let mut stop = reach_planning::Termination::time(Duration::ZERO);
    /// stop.start();
    /// assert!(stop.should_stop());
    /// ```
    pub fn time(budget: Duration) -> Self {
        Self::empty().with_time(budget)
    }

    /// Stop after `max` iterations.
    ///
    /// ```
    /// let mut stop = reach_planning::Termination::iterations(0);
    /// stop.start();
    /// assert!(stop.should_stop());
    /// ```
    pub fn iterations(max: u64) -> Self {
        Self::empty().with_iterations(max)
    }

    /// Stop once `stop` returns `true` (asked once per iteration).
    ///
    /// ```
    /// use reach_planning::Termination;
    /// let mut calls = 0;
    /// let mut after_two = || { calls += 1; calls > 2 };
    /// let mut stop = Termination::when(&mut after_two);
    /// stop.start();
    /// assert!(!stop.should_stop() && !stop.should_stop() && stop.should_stop());
    /// ```
    pub fn when(stop: &'a mut dyn FnMut() -> bool) -> Self {
        Self::empty().with_stop(stop)
    }

    /// Adds (or replaces) a time budget.
    ///
    /// ```
    /// use std::time::Duration;
    /// let stop = reach_planning::Termination::iterations(10).with_time(Duration::from_millis(5));
    /// assert_eq!(stop.time_budget(), Some(Duration::from_millis(5)));
    /// ```
    pub fn with_time(mut self, budget: Duration) -> Self {
        self.time_budget = Some(budget);
        self
    }

    /// Adds (or replaces) an iteration budget.
    ///
    /// ```
    /// use std::time::Duration;
    /// let stop = reach_planning::Termination::time(Duration::from_secs(1)).with_iterations(50);
    /// assert_eq!(stop.max_iterations(), Some(50));
    /// ```
    pub fn with_iterations(mut self, max: u64) -> Self {
        self.max_iterations = Some(max);
        self
    }

    /// Adds (or replaces) a stop closure.
    ///
    /// ```
    /// let mut never = || false;
    /// let mut stop = reach_planning::Termination::iterations(1).with_stop(&mut never);
    /// stop.start();
    /// assert!(!stop.should_stop());
    /// assert!(stop.should_stop());
    /// ```
    pub fn with_stop(mut self, stop: &'a mut dyn FnMut() -> bool) -> Self {
        self.stop = Some(stop);
        self
    }

    /// The time budget, if any.
    ///
    /// ```
    /// assert_eq!(reach_planning::Termination::iterations(1).time_budget(), None);
    /// ```
    pub fn time_budget(&self) -> Option<Duration> {
        self.time_budget
    }

    /// The iteration budget, if any.
    ///
    /// ```
    /// assert_eq!(reach_planning::Termination::iterations(7).max_iterations(), Some(7));
    /// ```
    pub fn max_iterations(&self) -> Option<u64> {
        self.max_iterations
    }

    /// Restarts the clock and the iteration count. [`Planner::solve`](crate::Planner::solve)
    /// calls it once; a planner built from other planners shares one budget by calling
    /// their inner loops without restarting.
    ///
    /// ```
    /// let mut stop = reach_planning::Termination::iterations(1);
    /// stop.start();
    /// assert!(!stop.should_stop());
    /// stop.start();
    /// assert_eq!(stop.iterations_used(), 0);
    /// ```
    pub fn start(&mut self) {
        self.started = Instant::now();
        self.used = 0;
    }

    /// Counts one iteration about to run and says whether to stop instead.
    ///
    /// ```
    /// let mut stop = reach_planning::Termination::iterations(2);
    /// stop.start();
    /// let mut ran = 0;
    /// while !stop.should_stop() { ran += 1; }
    /// assert_eq!(ran, 2);
    /// ```
    pub fn should_stop(&mut self) -> bool {
        if self.max_iterations.is_some_and(|max| self.used >= max) {
            return true;
        }
        if let Some(budget) = self.time_budget
            && self.used.is_multiple_of(CLOCK_EVERY)
            && self.started.elapsed() >= budget
        {
            return true;
        }
        if let Some(stop) = self.stop.as_mut()
            && stop()
        {
            return true;
        }
        self.used += 1;
        false
    }

    /// Iterations counted since [`start`](Self::start).
    ///
    /// ```
    /// let mut stop = reach_planning::Termination::iterations(5);
    /// stop.start();
    /// stop.should_stop();
    /// assert_eq!(stop.iterations_used(), 1);
    /// ```
    pub fn iterations_used(&self) -> u64 {
        self.used
    }

    /// Time since [`start`](Self::start).
    ///
    /// ```
    /// let mut stop = reach_planning::Termination::iterations(5);
    /// stop.start();
    /// assert!(stop.elapsed() < std::time::Duration::from_secs(60));
    /// ```
    pub fn elapsed(&self) -> Duration {
        self.started.elapsed()
    }

    /// The [`PlanError::Timeout`] to return when [`should_stop`](Self::should_stop) fired.
    ///
    /// ```
    /// use reach_planning::{PlanError, Termination};
    /// let stop = Termination::iterations(5);
    /// assert_eq!(stop.timeout(), PlanError::Timeout { iterations: 0 });
    /// ```
    pub fn timeout(&self) -> PlanError {
        PlanError::Timeout {
            iterations: self.used,
        }
    }
}
