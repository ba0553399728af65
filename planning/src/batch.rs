//! Planning many problems at once, on all cores with the `parallel` feature (rayon).

use std::time::Duration;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::{Path, PlanError, Planner, Problem, StateValidityChecker, Termination};

/// The budget of each solve of a batch: an iteration cap and an optional time limit.
///
/// Only the iteration cap keeps a batch deterministic: a time limit can cut a solve short
/// on a busy machine.
///
/// ```
/// let budget = reach_planning::BatchBudget::default();
/// assert_eq!((budget.max_iterations, budget.time), (100_000, None));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BatchBudget {
    /// Iterations of one solve (default 100 000).
    pub max_iterations: u64,
    /// Wall-clock limit of one solve (default none).
    pub time: Option<Duration>,
}

impl Default for BatchBudget {
    fn default() -> Self {
        Self {
            max_iterations: 100_000,
            time: None,
        }
    }
}

impl BatchBudget {
    fn termination(&self) -> Termination<'static> {
        let stop = Termination::iterations(self.max_iterations);
        match self.time {
            Some(t) => stop.with_time(t),
            None => stop,
        }
    }
}

/// Solves `problems[i]` with a clone of `planner`, a `ChaCha8Rng` seeded with `seeds[i]`
/// and a fresh [`Termination`] from `budget`, returning the results in problem order.
///
/// With the `parallel` feature the problems are spread over rayon's thread pool; each
/// thread clones the planner once and builds its own validity checker with
/// `make_validity` (collision checkers own scratch buffers, so they are built per thread,
/// not shared). Every solve depends only on its problem, its seed and the checker, so the
/// batch gives what solving each problem alone with its seed gives, in parallel or not
/// (unless a time budget cuts a solve short).
///
/// # Errors
/// [`PlanError::WrongLength`] unless there is one seed per problem; each problem's own
/// failure is in its slot.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{BatchBudget, JointSpace, Planner, Problem, RrtConnect, Termination, solve_batch};
///
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// let problems: Vec<Problem> = (0..4)
///     .map(|i| Problem::new(space.clone(), vec![-0.8, 0.0], vec![0.8, 0.2 * i as f64 - 0.3]))
///     .collect::<Result<_, _>>()?;
/// let wall = || |q: &[f64]| q[0].abs() > 0.05 || q[1] > 0.6;
/// let seeds = [1, 2, 3, 4];
/// let planner = RrtConnect::default();
/// let paths = solve_batch(&planner, wall, &problems, &seeds, &BatchBudget::default())?;
/// // The same as solving each alone with its seed.
/// let mut alone = RrtConnect::default();
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seeds[2]);
/// let third = alone.solve(&problems[2], &mut wall(), &mut rng, &mut Termination::iterations(100_000));
/// assert_eq!(paths[2], third);
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
pub fn solve_batch<P, V, F>(
    planner: &P,
    make_validity: F,
    problems: &[Problem],
    seeds: &[u64],
    budget: &BatchBudget,
) -> Result<Vec<Result<Path, PlanError>>, PlanError>
where
    P: Planner + Clone + Send + Sync,
    V: StateValidityChecker,
    F: Fn() -> V + Sync,
{
    crate::space::check_len("seeds", problems.len(), seeds.len())?;
    Ok(run(planner, &make_validity, problems, seeds, budget))
}

/// One solve of the batch.
fn solve_one<P: Planner, V: StateValidityChecker>(
    planner: &mut P,
    validity: &mut V,
    problem: &Problem,
    seed: u64,
    budget: &BatchBudget,
) -> Result<Path, PlanError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    planner.solve(problem, validity, &mut rng, &mut budget.termination())
}

#[cfg(feature = "parallel")]
fn run<P, V, F>(
    planner: &P,
    make_validity: &F,
    problems: &[Problem],
    seeds: &[u64],
    budget: &BatchBudget,
) -> Vec<Result<Path, PlanError>>
where
    P: Planner + Clone + Send + Sync,
    V: StateValidityChecker,
    F: Fn() -> V + Sync,
{
    use rayon::prelude::*;
    problems
        .par_iter()
        .zip(seeds.par_iter())
        .map_init(
            || (planner.clone(), make_validity()),
            |(p, v), (problem, &seed)| solve_one(p, v, problem, seed, budget),
        )
        .collect()
}

#[cfg(not(feature = "parallel"))]
fn run<P, V, F>(
    planner: &P,
    make_validity: &F,
    problems: &[Problem],
    seeds: &[u64],
    budget: &BatchBudget,
) -> Vec<Result<Path, PlanError>>
where
    P: Planner + Clone + Send + Sync,
    V: StateValidityChecker,
    F: Fn() -> V + Sync,
{
    let (mut p, mut v) = (planner.clone(), make_validity());
    problems
        .iter()
        .zip(seeds)
        .map(|(problem, &seed)| solve_one(&mut p, &mut v, problem, seed, budget))
        .collect()
}
