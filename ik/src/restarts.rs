//! Random restarts around any solver, under an attempt, iteration and wall-time budget.

use crate::IkError;
use crate::solver::{IkReport, IkSolver, Tolerance};
use nalgebra::Isometry3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_kinematics::Chain;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Options of [`Restarts`].
///
/// ```
/// let o = reach_ik::RestartOptions::default();
/// assert_eq!(o.time_budget, Some(std::time::Duration::from_millis(5)));
/// assert!(!o.prefer_nearest);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestartOptions {
    /// Most attempts, the first (from the caller's seed) included.
    pub max_attempts: usize,
    /// Most iterations over all attempts (counted as the inner solver reports them).
    pub max_iterations: usize,
    /// Wall-time budget of one solve, checked between attempts; `None` for no limit (the
    /// result then depends only on the inputs and `rng_seed`).
    pub time_budget: Option<Duration>,
    /// Seed of the random restarts. Each solve reseeds its generator from it, so the same
    /// target and seed give the same answer whatever was solved before.
    pub rng_seed: u64,
    /// Use the whole budget and return, of all solutions found, the one nearest the caller's
    /// seed (Euclidean joint distance), rather than the first one found.
    pub prefer_nearest: bool,
}

impl Default for RestartOptions {
    fn default() -> Self {
        RestartOptions {
            max_attempts: 200,
            max_iterations: 20_000,
            time_budget: Some(Duration::from_millis(5)),
            rng_seed: 0x5EED,
            prefer_nearest: false,
        }
    }
}

/// Wraps a solver with random restarts: if the attempt from the caller's seed fails, the
/// inner solver is run again from uniformly random configurations within the limits until
/// one converges or the budget is spent, and the best configuration found is returned.
///
/// ```
/// use reach_ik::{IkSolver, LevenbergMarquardt, RestartOptions, Restarts};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let target = chain.forward_kinematics(&[2.5, 1.5, -2.5, -0.3, 2.5, 0.2, -2.5], &mut chain.new_data())?;
/// let options = RestartOptions { time_budget: None, ..Default::default() };
/// let mut solver = Restarts::new(LevenbergMarquardt::new(chain.clone()), options)?;
/// let (mut a, mut b) = ([0.0; 7], [0.0; 7]);
/// solver.solve(&target, &chain.mid_limits(), &mut a)?;
/// solver.solve(&target, &chain.mid_limits(), &mut b)?;
/// assert_eq!(a, b); // same seed, same answer
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct Restarts<S> {
    inner: S,
    options: RestartOptions,
    start: Vec<f64>,
    candidate: Vec<f64>,
}

/// The best result so far of a restarted solve.
#[derive(Clone, Copy, Debug)]
struct Best {
    score: f64,
    solved: bool,
    report: IkReport,
}

impl<S: IkSolver> Restarts<S> {
    /// Restarts around `inner` with `options`.
    ///
    /// ```
    /// use reach_ik::{IkError, LevenbergMarquardt, RestartOptions, Restarts};
    /// let lm = LevenbergMarquardt::new(reach_kinematics::robots::panda());
    /// let none = RestartOptions { max_attempts: 0, ..Default::default() };
    /// assert!(matches!(Restarts::new(lm, none), Err(IkError::ZeroBudget { .. })));
    /// ```
    pub fn new(inner: S, options: RestartOptions) -> Result<Self, IkError> {
        let zero = match options {
            RestartOptions {
                max_attempts: 0, ..
            } => Some("max_attempts"),
            RestartOptions {
                max_iterations: 0, ..
            } => Some("max_iterations"),
            RestartOptions {
                time_budget: Some(t),
                ..
            } if t.is_zero() => Some("time_budget"),
            _ => None,
        };
        if let Some(what) = zero {
            return Err(IkError::ZeroBudget { what });
        }
        let n = inner.chain().dof();
        Ok(Restarts {
            inner,
            options,
            start: vec![0.0; n],
            candidate: vec![0.0; n],
        })
    }

    /// The wrapped solver.
    ///
    /// ```
    /// use reach_ik::{LevenbergMarquardt, Restarts};
    /// let r = Restarts::new(LevenbergMarquardt::new(reach_kinematics::robots::panda()), Default::default())?;
    /// assert_eq!(r.inner().options().max_iterations, 100);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn inner(&self) -> &S {
        &self.inner
    }

    /// The wrapped solver, mutably.
    ///
    /// ```
    /// use reach_ik::{IkSolver, LevenbergMarquardt, Restarts};
    /// let mut r = Restarts::new(LevenbergMarquardt::new(reach_kinematics::robots::panda()), Default::default())?;
    /// assert_eq!(r.inner_mut().chain().dof(), 7);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn inner_mut(&mut self) -> &mut S {
        &mut self.inner
    }

    /// The options.
    ///
    /// ```
    /// use reach_ik::{LevenbergMarquardt, Restarts};
    /// let r = Restarts::new(LevenbergMarquardt::new(reach_kinematics::robots::panda()), Default::default())?;
    /// assert_eq!(r.options().max_attempts, 200);
    /// # Ok::<(), reach_ik::IkError>(())
    /// ```
    pub fn options(&self) -> &RestartOptions {
        &self.options
    }

    /// A uniformly random configuration within the inner solver's limits (joints without
    /// finite limits in `[-pi, pi]`).
    fn randomise(&mut self, rng: &mut ChaCha8Rng) {
        let (lower, upper) = (self.inner.lower_limits(), self.inner.upper_limits());
        for (i, v) in self.start.iter_mut().enumerate() {
            let (lo, hi) = (
                lower[i].max(-std::f64::consts::PI),
                upper[i].min(std::f64::consts::PI),
            );
            let (lo, hi) = if lo < hi {
                (lo, hi)
            } else {
                (lower[i], upper[i])
            };
            *v = if lo < hi {
                rng.random_range(lo..=hi)
            } else {
                lo
            };
        }
    }

    /// Scores a result: the larger of the two errors relative to the tolerance (below 1 is
    /// a solution); for a solution with `prefer_nearest`, the distance to the seed instead.
    fn score(&self, result: &Result<IkReport, IkError>, seed: &[f64]) -> Option<Best> {
        let tol = self.inner.tolerance();
        let (report, solved) = match result {
            Ok(r) => (*r, true),
            Err(IkError::NotConverged {
                iterations,
                position_error,
                angle_error,
            }) => (
                IkReport {
                    iterations: *iterations,
                    restarts: 0,
                    position_error: *position_error,
                    angle_error: *angle_error,
                },
                false,
            ),
            Err(_) => return None,
        };
        let score = if solved && self.options.prefer_nearest {
            distance(&self.candidate, seed)
        } else {
            relative_error(&tol, report.position_error, report.angle_error)
        };
        Some(Best {
            score,
            solved,
            report,
        })
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn relative_error(tol: &Tolerance, position: f64, angle: f64) -> f64 {
    let v = (position / tol.position).max(angle / tol.angle);
    if v.is_nan() { f64::INFINITY } else { v }
}

/// Whether `candidate` should replace `best`: a solution beats a non-solution, and among
/// equals the lower score wins.
fn better(candidate: &Best, best: &Option<Best>) -> bool {
    match best {
        None => true,
        Some(b) => (candidate.solved, -candidate.score) > (b.solved, -b.score),
    }
}

impl<S: IkSolver> IkSolver for Restarts<S> {
    fn chain(&self) -> &Arc<Chain> {
        self.inner.chain()
    }

    fn lower_limits(&self) -> &[f64] {
        self.inner.lower_limits()
    }

    fn upper_limits(&self) -> &[f64] {
        self.inner.upper_limits()
    }

    fn set_limits(&mut self, lower: &[f64], upper: &[f64]) -> Result<(), IkError> {
        self.inner.set_limits(lower, upper)
    }

    fn tolerance(&self) -> Tolerance {
        self.inner.tolerance()
    }

    fn solve(
        &mut self,
        target: &Isometry3<f64>,
        seed: &[f64],
        q_out: &mut [f64],
    ) -> Result<IkReport, IkError> {
        crate::solver::check_output(self.inner.chain(), q_out)?;
        let clock = self.options.time_budget.map(|t| (Instant::now(), t));
        let mut rng = ChaCha8Rng::seed_from_u64(self.options.rng_seed);
        let (mut best, mut iterations) = (None::<Best>, 0);
        for attempt in 0..self.options.max_attempts {
            if attempt > 0 {
                self.randomise(&mut rng);
            }
            let start = if attempt == 0 { seed } else { &self.start };
            let result = self.inner.solve(target, start, &mut self.candidate);
            // Bad input fails the first attempt, before any restart.
            let Some(mut scored) = self.score(&result, seed) else {
                return result;
            };
            iterations += scored.report.iterations;
            scored.report.restarts = attempt;
            if better(&scored, &best) {
                best = Some(scored);
                q_out.copy_from_slice(&self.candidate);
            }
            let solved = best.is_some_and(|b| b.solved);
            let out_of_time = clock.is_some_and(|(t0, budget)| t0.elapsed() >= budget);
            if (solved && !self.options.prefer_nearest)
                || iterations >= self.options.max_iterations
                || out_of_time
            {
                break;
            }
        }
        finish(best, iterations)
    }
}

fn finish(best: Option<Best>, iterations: usize) -> Result<IkReport, IkError> {
    match best {
        Some(b) if b.solved => Ok(IkReport {
            iterations,
            ..b.report
        }),
        Some(b) => Err(IkError::NotConverged {
            iterations,
            position_error: b.report.position_error,
            angle_error: b.report.angle_error,
        }),
        // max_attempts >= 1 is checked at construction, so some attempt always ran.
        None => Err(IkError::ZeroBudget {
            what: "max_attempts",
        }),
    }
}
