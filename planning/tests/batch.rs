//! `solve_batch` equals solving each problem alone with its seed (run with and without the
//! `parallel` feature), on the stacking queries with the sphere checker, and checks its input.

mod stacking;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_planning::{
    BatchBudget, PlanError, Planner, Problem, RrtConnect, Termination, solve_batch,
};
use stacking::{Batch, panda_space, queries};

#[test]
fn batch_equals_sequential() {
    // The queries with nothing to ignore share one scene, hence one checker factory.
    let qs: Vec<_> = queries()
        .into_iter()
        .filter(|q| q.ignore.is_empty())
        .collect();
    let template = qs[0].clone();
    let mut problems = Vec::new();
    let mut seeds = Vec::new();
    for (i, q) in qs.iter().enumerate() {
        for s in 0..4u64 {
            problems.push(Problem::new(panda_space(), q.start.clone(), q.goal.clone()).unwrap());
            seeds.push(1000 * i as u64 + s);
        }
    }
    let budget = BatchBudget {
        max_iterations: 50_000,
        time: None,
    };
    let planner = RrtConnect::default();
    let batch = solve_batch(
        &planner,
        || Batch(template.spheres()),
        &problems,
        &seeds,
        &budget,
    )
    .unwrap();
    assert_eq!(batch.len(), problems.len());
    for (i, (problem, &seed)) in problems.iter().zip(&seeds).enumerate() {
        let mut alone = RrtConnect::default();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut valid = Batch(template.spheres());
        let expected = alone.solve(
            problem,
            &mut valid,
            &mut rng,
            &mut Termination::iterations(50_000),
        );
        assert!(expected.is_ok(), "problem {i}");
        assert_eq!(batch[i], expected, "problem {i}");
    }
}

#[test]
fn a_batch_needs_one_seed_per_problem() {
    let q = &queries()[0];
    let problems = vec![Problem::new(panda_space(), q.start.clone(), q.goal.clone()).unwrap()];
    let r = solve_batch(
        &RrtConnect::default(),
        || |_: &[f64]| true,
        &problems,
        &[1, 2],
        &BatchBudget::default(),
    );
    assert_eq!(
        r,
        Err(PlanError::WrongLength {
            what: "seeds",
            expected: 1,
            got: 2
        })
    );
}
