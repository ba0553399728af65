//! Solving many targets at once, in parallel with the `parallel` feature (rayon).

use crate::IkError;
use crate::solver::{IkReport, IkSolver};
use nalgebra::Isometry3;
use reach_kinematics::KinematicsError;

/// The seeds of a batch: one for every target, or one per target.
///
/// ```
/// let mid = reach_kinematics::robots::panda().mid_limits();
/// let same = reach_ik::BatchSeeds::Same(&mid);
/// assert_eq!(same, reach_ik::BatchSeeds::Same(&mid[..]));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BatchSeeds<'a> {
    /// The same seed for every target (`dof` values).
    Same(&'a [f64]),
    /// One seed per target, flat: `dof` values per target, in target order.
    PerTarget(&'a [f64]),
}

impl BatchSeeds<'_> {
    fn get(&self, i: usize, dof: usize) -> &[f64] {
        match self {
            BatchSeeds::Same(s) => s,
            BatchSeeds::PerTarget(s) => &s[i * dof..(i + 1) * dof],
        }
    }

    fn check(&self, targets: usize, dof: usize) -> Result<(), IkError> {
        let (expected, got) = match self {
            BatchSeeds::Same(s) => (dof, s.len()),
            BatchSeeds::PerTarget(s) => (targets * dof, s.len()),
        };
        if expected == got {
            Ok(())
        } else {
            Err(IkError::InvalidSeed {
                source: KinematicsError::WrongLength { expected, got },
            })
        }
    }
}

/// Solves every target, writing solution `i` into `q_out[i * dof..(i + 1) * dof]` and
/// returning each solve's result in target order. With the `parallel` feature the targets are
/// spread over rayon's thread pool, each thread with its own clone of `solver`; since every
/// solver in this crate reseeds its random generator per solve, the results are those of a
/// sequential run (unless a wall-time budget cuts a solve short).
///
/// The outer error is for buffers of the wrong size; per-target failures are in the vector.
///
/// ```
/// use reach_ik::{BatchSeeds, PandaSolver, solve_batch};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let mut data = chain.new_data();
/// let targets: Vec<_> = [robots::PANDA_NEUTRAL, [0.5, 0.3, -0.2, -1.5, 0.2, 2.0, 0.1]]
///     .iter()
///     .map(|q| chain.forward_kinematics(q, &mut data))
///     .collect::<Result<_, _>>()?;
/// let solver = PandaSolver::new(chain.clone())?;
/// let mut q = vec![0.0; 2 * 7];
/// let results = solve_batch(&solver, &targets, BatchSeeds::Same(&chain.mid_limits()), &mut q)?;
/// assert!(results.iter().all(|r| r.is_ok()));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn solve_batch<S>(
    solver: &S,
    targets: &[Isometry3<f64>],
    seeds: BatchSeeds<'_>,
    q_out: &mut [f64],
) -> Result<Vec<Result<IkReport, IkError>>, IkError>
where
    S: IkSolver + Clone + Send + Sync,
{
    let dof = solver.chain().dof();
    seeds.check(targets.len(), dof)?;
    if q_out.len() != targets.len() * dof {
        return Err(KinematicsError::WrongBufferShape {
            expected: targets.len() * dof,
            got: q_out.len(),
        }
        .into());
    }
    if dof == 0 {
        return Ok(Vec::new());
    }
    Ok(run(solver, targets, seeds, q_out, dof))
}

#[cfg(feature = "parallel")]
fn run<S>(
    solver: &S,
    targets: &[Isometry3<f64>],
    seeds: BatchSeeds<'_>,
    q_out: &mut [f64],
    dof: usize,
) -> Vec<Result<IkReport, IkError>>
where
    S: IkSolver + Clone + Send + Sync,
{
    use rayon::prelude::*;
    q_out
        .par_chunks_mut(dof)
        .zip(targets.par_iter())
        .enumerate()
        .map_init(
            || solver.clone(),
            |s, (i, (q, target))| s.solve(target, seeds.get(i, dof), q),
        )
        .collect()
}

#[cfg(not(feature = "parallel"))]
fn run<S>(
    solver: &S,
    targets: &[Isometry3<f64>],
    seeds: BatchSeeds<'_>,
    q_out: &mut [f64],
    dof: usize,
) -> Vec<Result<IkReport, IkError>>
where
    S: IkSolver + Clone + Send + Sync,
{
    let mut s = solver.clone();
    q_out
        .chunks_mut(dof)
        .zip(targets)
        .enumerate()
        .map(|(i, (q, target))| s.solve(target, seeds.get(i, dof), q))
        .collect()
}
