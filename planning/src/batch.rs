//! Planning many problems at once, on all cores with the `parallel` feature (rayon).

use std::time::Duration;

use rand::SeedableRng;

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

/// The random generator a batch seeds for each problem: Xoshiro256++, `rand`'s portable
/// small generator (the same stream on every platform and `rand` version), so a batch's
/// solve can be repeated alone with `BatchRng::seed_from_u64(seed)`. A planner draws a
/// few numbers a sample; a stream cipher such as ChaCha8 cost about 7 % of a
/// MotionBenchMaker plan's instructions, this generator a fraction of that.
pub type BatchRng = rand::rngs::Xoshiro256PlusPlus;

/// Solves `problems[i]` with a clone of `planner`, a [`BatchRng`] seeded with `seeds[i]`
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
/// use reach_planning::{BatchBudget, BatchRng, JointSpace, Planner, Problem, RrtConnect, Termination, solve_batch};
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
/// let mut rng = BatchRng::seed_from_u64(seeds[2]);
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

/// Solves `problems[i]` against its own checker `validities[i]` (problems in different
/// scenes: each its own collision world), with a [`BatchRng`] seeded with `seeds[i]` and a
/// fresh [`Termination`] from `budget`, returning the results in problem order.
///
/// With the `parallel` feature the problems are spread over rayon's thread pool, each
/// thread cloning the planner once; the checkers are built beforehand by the caller (a
/// checker's construction is often dearer than an easy solve). As with [`solve_batch`],
/// each result depends only on its problem, seed and checker, parallel or not (unless a
/// time budget cuts a solve short).
///
/// # Errors
/// [`PlanError::WrongLength`] unless there is one checker and one seed per problem; each
/// problem's own failure is in its slot.
///
/// ```
/// use rand::SeedableRng;
/// use reach_planning::{BatchBudget, BatchRng, JointSpace, Planner, Problem, RrtConnect, Termination, solve_batch_each};
///
/// let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])?;
/// let problems: Vec<Problem> = (0..3)
///     .map(|_| Problem::new(space.clone(), vec![-0.8, 0.0], vec![0.8, 0.0]))
///     .collect::<Result<_, _>>()?;
/// // Three scenes: walls at x = -0.4, 0 and 0.4, each with a gap at the top.
/// let wall = |x: f64| move |q: &[f64]| (q[0] - x).abs() > 0.05 || q[1] > 0.6;
/// let mut worlds = [wall(-0.4), wall(0.0), wall(0.4)];
/// let seeds = [7, 8, 9];
/// let paths = solve_batch_each(&RrtConnect::default(), &mut worlds, &problems, &seeds, &BatchBudget::default())?;
/// let mut rng = BatchRng::seed_from_u64(seeds[1]);
/// let alone = RrtConnect::default().solve(&problems[1], &mut wall(0.0), &mut rng, &mut Termination::iterations(100_000));
/// assert_eq!(paths[1], alone);
/// assert!(paths.iter().all(|p| p.as_ref().is_ok_and(|p| p.len() > 2)));
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
pub fn solve_batch_each<P, V>(
    planner: &P,
    validities: &mut [V],
    problems: &[Problem],
    seeds: &[u64],
    budget: &BatchBudget,
) -> Result<Vec<Result<Path, PlanError>>, PlanError>
where
    P: Planner + Clone + Send + Sync,
    V: StateValidityChecker + Send,
{
    crate::space::check_len("validities", problems.len(), validities.len())?;
    crate::space::check_len("seeds", problems.len(), seeds.len())?;
    Ok(run_each(planner, validities, problems, seeds, budget))
}

#[cfg(feature = "parallel")]
fn run_each<P, V>(
    planner: &P,
    validities: &mut [V],
    problems: &[Problem],
    seeds: &[u64],
    budget: &BatchBudget,
) -> Vec<Result<Path, PlanError>>
where
    P: Planner + Clone + Send + Sync,
    V: StateValidityChecker + Send,
{
    use rayon::prelude::*;
    validities
        .par_iter_mut()
        .zip(problems.par_iter().zip(seeds.par_iter()))
        .map_init(
            || planner.clone(),
            |p, (v, (problem, &seed))| solve_one(p, v, problem, seed, budget),
        )
        .collect()
}

#[cfg(not(feature = "parallel"))]
fn run_each<P, V>(
    planner: &P,
    validities: &mut [V],
    problems: &[Problem],
    seeds: &[u64],
    budget: &BatchBudget,
) -> Vec<Result<Path, PlanError>>
where
    P: Planner + Clone + Send + Sync,
    V: StateValidityChecker + Send,
{
    let mut p = planner.clone();
    validities
        .iter_mut()
        .zip(problems.iter().zip(seeds))
        .map(|(v, (problem, &seed))| solve_one(&mut p, v, problem, seed, budget))
        .collect()
}

/// One solve of the batch.
fn solve_one<P: Planner, V: StateValidityChecker>(
    planner: &mut P,
    validity: &mut V,
    problem: &Problem,
    seed: u64,
    budget: &BatchBudget,
) -> Result<Path, PlanError> {
    let mut rng = BatchRng::seed_from_u64(seed);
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
