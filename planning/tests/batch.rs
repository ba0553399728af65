//! `solve_batch` equals solving each problem alone with its seed (run with and without the
//! `parallel` feature), on the stacking queries with the sphere checker, and checks its input.

mod stacking;

use rand::SeedableRng;
use reach_planning::{
    BatchBudget, BatchRng, PlanError, Planner, Problem, RrtConnect, Termination, solve_batch,
    solve_batch_each,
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
        let mut rng = BatchRng::seed_from_u64(seed);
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

#[test]
fn batch_each_uses_each_problems_own_world() {
    // Every query in its own world (its ignored objects switched off), as MBM's problems.
    let qs = queries();
    let problems: Vec<Problem> = qs
        .iter()
        .map(|q| Problem::new(panda_space(), q.start.clone(), q.goal.clone()).unwrap())
        .collect();
    let mut worlds: Vec<Batch> = qs.iter().map(|q| Batch(q.spheres())).collect();
    let seeds: Vec<u64> = (0..qs.len() as u64).map(|i| 77 + i).collect();
    let budget = BatchBudget {
        max_iterations: 50_000,
        time: None,
    };
    let planner = RrtConnect::default();
    let batch = solve_batch_each(&planner, &mut worlds, &problems, &seeds, &budget).unwrap();
    for (i, q) in qs.iter().enumerate() {
        let mut rng = BatchRng::seed_from_u64(seeds[i]);
        let expected = RrtConnect::default().solve(
            &problems[i],
            &mut Batch(q.spheres()),
            &mut rng,
            &mut Termination::iterations(50_000),
        );
        assert!(expected.is_ok(), "query {i}");
        assert_eq!(batch[i], expected, "query {i}");
        // Each path is free in its own world, re-checked state by state at 0.005 rad.
        let mut parry = q.parry();
        let path = batch[i].as_ref().unwrap();
        for (a, b) in path.segments() {
            let d = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y) * (x - y))
                .sum::<f64>()
                .sqrt();
            let n = (d / 0.005).ceil().max(1.0) as usize;
            assert!(parry.edge_is_free(a, b, n), "query {i}");
        }
    }
    let short = solve_batch_each(&planner, &mut worlds[..1], &problems, &seeds, &budget);
    assert_eq!(
        short,
        Err(PlanError::WrongLength {
            what: "validities",
            expected: problems.len(),
            got: 1
        })
    );
}
