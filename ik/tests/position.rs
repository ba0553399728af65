//! Position IK: round trips through forward kinematics for every solver, the closed-form
//! solver's solution sets, restarts, paths and batches.

use nalgebra::{Isometry3, Vector3};
use proptest::prelude::*;
use reach_ik::{
    BatchSeeds, CartesianOptions, GradientDescent, IkError, IkSolver, LevenbergMarquardt, PandaIk,
    PandaSolutions, PandaSolver, RestartOptions, Restarts, cartesian_path, default_solver,
    distance_and_angle, solve_batch,
};
use reach_kinematics::{Chain, DhConvention, DhRow, JointLimits, robots};
use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

fn in_limits(chain: &Chain) -> impl Strategy<Value = Vec<f64>> + use<> {
    let ranges: Vec<_> = chain
        .lower_limits()
        .iter()
        .zip(chain.upper_limits())
        .map(|(lo, hi)| *lo..*hi)
        .collect();
    ranges
}

fn target_of(chain: &Chain, q: &[f64]) -> Isometry3<f64> {
    chain.forward_kinematics(q, &mut chain.new_data()).unwrap()
}

/// Checks `q` against the target and the limits, as the benchmark does.
fn assert_solves(chain: &Chain, q: &[f64], target: &Isometry3<f64>) -> Result<(), TestCaseError> {
    let (d, a) = distance_and_angle(&target_of(chain, q), target);
    prop_assert!(d <= 1e-5 && a <= 1e-5, "residual {d:e} m, {a:e} rad");
    prop_assert!(chain.within_limits(q), "{q:?} outside the limits");
    Ok(())
}

/// A 7-axis arm unlike the Panda (KUKA iiwa-like, spherical shoulder and wrist).
fn iiwa_like() -> Chain {
    let rows = [
        (0.0, -FRAC_PI_2, 0.36),
        (0.0, FRAC_PI_2, 0.0),
        (0.0, FRAC_PI_2, 0.42),
        (0.0, -FRAC_PI_2, 0.0),
        (0.0, -FRAC_PI_2, 0.4),
        (0.0, FRAC_PI_2, 0.0),
        (0.0, 0.0, 0.126),
    ];
    let limits = [2.96, 2.09, 2.96, 2.09, 2.96, 2.09, 3.05];
    let rows: Vec<DhRow> = rows
        .iter()
        .zip(limits)
        .map(|(&(a, alpha, d), l)| {
            DhRow::revolute(a, alpha, d, 0.0).with_limits(JointLimits::new(-l, l))
        })
        .collect();
    Chain::from_dh(&rows, DhConvention::Standard).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn panda_solver_round_trip(q in in_limits(&robots::panda()), seed in in_limits(&robots::panda())) {
        let chain = Arc::new(robots::panda());
        let target = target_of(&chain, &q);
        let mut solver = PandaSolver::new(chain.clone()).unwrap();
        let mut out = [0.0; 7];
        solver.solve(&target, &seed, &mut out).unwrap();
        assert_solves(&chain, &out, &target)?;
    }

    #[test]
    fn closed_form_solutions_all_reach_the_pose(q in in_limits(&robots::panda_dh())) {
        let chain = robots::panda_dh();
        let target = target_of(&chain, &q);
        let ik = PandaIk::new(chain.clone()).unwrap();
        let mut all = PandaSolutions::new();
        let n = ik.solve_q7(&target, q[6], Some(&q), &mut all).unwrap();
        prop_assert!((1..=8).contains(&n));
        for s in all.as_slice() {
            let (d, a) = distance_and_angle(&target_of(&chain, s), &target);
            // Tens of nanometres at worst, where a branch is badly conditioned (1.5e-8 m
            // seen on one random pose in 20000).
            prop_assert!(d < 1e-7 && a < 1e-7, "{d:e} {a:e}");
        }
        // The configuration the pose came from is one of them, and the nearest to itself;
        // but at joint 2 = 0 exactly joints 1 and 3 share an axis, and only their sum is
        // fixed by the pose (the shrinker finds that case).
        let first = all.first().unwrap();
        if q[1].sin().abs() > 1e-9 {
            prop_assert!(first.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-6), "{first:?} vs {q:?}");
        }
    }

    #[test]
    fn restarted_lm_round_trip_on_another_arm(q in in_limits(&iiwa_like())) {
        let chain = Arc::new(iiwa_like());
        let target = target_of(&chain, &q);
        let options = RestartOptions { time_budget: None, ..Default::default() };
        let mut solver = Restarts::new(LevenbergMarquardt::new(chain.clone()), options).unwrap();
        let mut out = [0.0; 7];
        solver.solve(&target, &chain.mid_limits(), &mut out).unwrap();
        assert_solves(&chain, &out, &target)?;
    }
}

#[test]
fn default_solver_is_closed_form_for_the_panda_and_numeric_otherwise() {
    let panda = Arc::new(robots::panda());
    let q = [1.0, -0.5, 0.3, -2.2, 0.7, 1.4, -1.9];
    let target = target_of(&panda, &q);
    let mut solver = default_solver(panda.clone());
    let mut out = [0.0; 7];
    let report = solver
        .solve(&target, &panda.mid_limits(), &mut out)
        .unwrap();
    assert!(report.position_error < 1e-9 && report.iterations < 130);
    let other = Arc::new(iiwa_like());
    let mut solver = default_solver(other.clone());
    let target = target_of(&other, &[0.3, 0.5, -0.2, -1.0, 0.4, 0.8, 0.1]);
    solver
        .solve(&target, &other.mid_limits(), &mut out)
        .unwrap();
}

#[test]
fn closed_form_follows_a_moved_base_and_tool() {
    let base = Isometry3::new(Vector3::new(0.5, -0.2, 0.8), Vector3::new(0.0, 0.0, 1.0));
    let tool = Isometry3::new(Vector3::new(0.0, 0.02, 0.05), Vector3::new(0.3, 0.0, 0.0));
    let chain = robots::panda()
        .with_base(base)
        .unwrap()
        .with_tool(tool)
        .unwrap();
    let q = [-0.4, 0.9, 1.3, -1.0, -2.0, 2.5, 0.6];
    let target = target_of(&chain, &q);
    let mut ik = PandaIk::new(chain.clone()).unwrap();
    let mut out = [0.0; 7];
    ik.solve(&target, &q, &mut out).unwrap();
    // Seeded with the answer, the sweep's first q7 is the answer's, and the nearest of its
    // solutions is the answer itself.
    assert!(
        out.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-7),
        "{out:?}"
    );
}

#[test]
fn closed_form_rejects_other_chains() {
    let r = PandaIk::new(iiwa_like());
    assert!(matches!(r, Err(IkError::UnsupportedChain { .. })));
}

#[test]
fn lm_respects_narrowed_limits() {
    let chain = Arc::new(robots::panda());
    let q = [0.2, 0.3, 0.1, -1.8, 0.2, 1.9, 0.3];
    let target = target_of(&chain, &q);
    let mut lm = LevenbergMarquardt::new(chain.clone());
    // Joint 1 may not go below 0.15: the solution must use the redundancy to stay there.
    let mut lower = chain.lower_limits().to_vec();
    lower[0] = 0.15;
    lm.set_limits(&lower, chain.upper_limits()).unwrap();
    let mut solver = Restarts::new(
        lm,
        RestartOptions {
            time_budget: None,
            ..Default::default()
        },
    )
    .unwrap();
    let mut out = [0.0; 7];
    solver
        .solve(&target, &[0.5, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0], &mut out)
        .unwrap();
    assert!(out[0] >= 0.15);
    let (d, a) = distance_and_angle(&target_of(&chain, &out), &target);
    assert!(d <= 1e-5 && a <= 1e-5);
}

#[test]
fn restarts_prefer_the_solution_nearest_the_seed() {
    let chain = Arc::new(robots::panda());
    let target = target_of(&chain, &[0.1, 0.4, -0.1, -1.2, 0.3, 1.6, -0.2]);
    let seed = [-1.5, -1.0, 1.5, -2.5, -1.0, 3.0, 2.0];
    let distance = |q: &[f64]| {
        q.iter()
            .zip(&seed)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
    };
    let mut first = [0.0; 7];
    let mut nearest = [0.0; 7];
    let base = RestartOptions {
        time_budget: None,
        max_attempts: 30,
        ..Default::default()
    };
    let mut a = Restarts::new(LevenbergMarquardt::new(chain.clone()), base).unwrap();
    a.solve(&target, &seed, &mut first).unwrap();
    let prefer = RestartOptions {
        prefer_nearest: true,
        ..base
    };
    let mut b = Restarts::new(LevenbergMarquardt::new(chain.clone()), prefer).unwrap();
    let report = b.solve(&target, &seed, &mut nearest).unwrap();
    assert!(distance(&nearest) <= distance(&first));
    assert!(report.restarts > 0 && report.position_error <= 1e-5);
}

#[test]
fn seed_gradient_descent_solves_nearby_targets() {
    let chain = Arc::new(robots::panda());
    let start = robots::PANDA_SEED_CONFIGURATION;
    let goal = [0.2, 0.1, -0.1, -1.7, 0.1, 1.7, 0.9];
    let target = target_of(&chain, &goal);
    let mut out = [0.0; 7];
    let report = GradientDescent::new(chain.clone())
        .solve(&target, &start, &mut out)
        .unwrap();
    assert!(report.iterations > 5);
    let (d, a) = distance_and_angle(&target_of(&chain, &out), &target);
    assert!(d <= 1e-5 && a <= 1e-5);
}

#[test]
fn cartesian_path_stays_on_the_line() {
    let chain = Arc::new(robots::panda());
    let start = robots::PANDA_NEUTRAL;
    let from = target_of(&chain, &start);
    let to = Isometry3::new(Vector3::new(0.1, 0.15, -0.2), Vector3::z() * 0.4) * from;
    let mut lm = LevenbergMarquardt::new(chain.clone());
    let options = CartesianOptions::default();
    let path = cartesian_path(&mut lm, &start, &to, &options).unwrap();
    assert_eq!(path.get(0).unwrap(), &start[..]);
    let (a, b) = (from.translation.vector, to.translation.vector);
    let mut data = chain.new_data();
    for w in path.iter() {
        let p = chain
            .forward_kinematics(w, &mut data)
            .unwrap()
            .translation
            .vector;
        // Distance from the segment a-b.
        let s = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
        assert!((p - (a + (b - a) * s)).norm() < 1.1e-5);
    }
    for pair in path
        .as_flat()
        .chunks_exact(7)
        .collect::<Vec<_>>()
        .windows(2)
    {
        let jump = pair[0]
            .iter()
            .zip(pair[1])
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(jump <= options.max_joint_jump);
    }
    let (d, ang) = distance_and_angle(&target_of(&chain, path.last().unwrap()), &to);
    assert!(d <= 1e-5 && ang <= 1e-5);
}

#[test]
fn cartesian_path_reports_a_joint_jump_above_the_threshold() {
    let chain = Arc::new(robots::panda());
    let start = robots::PANDA_NEUTRAL;
    let from = target_of(&chain, &start);
    let to = Isometry3::translation(0.0, 0.0, -0.05) * from;
    let mut lm = LevenbergMarquardt::new(chain.clone());
    // 5 mm steps move some joint by far more than 1e-4 rad.
    let options = CartesianOptions {
        max_joint_jump: 1e-4,
        ..Default::default()
    };
    let r = cartesian_path(&mut lm, &start, &to, &options);
    assert!(
        matches!(r, Err(IkError::JointJump { step: 1, .. })),
        "{r:?}"
    );
}

#[test]
fn batch_equals_one_by_one() {
    let chain = Arc::new(robots::panda());
    let configurations = [
        [0.1, 0.2, 0.3, -1.0, 0.5, 1.0, 0.2],
        [-2.0, 1.0, 2.0, -2.5, -1.0, 2.0, -1.0],
        [2.5, -1.5, -2.5, -0.5, 2.5, 0.5, 2.5],
    ];
    let targets: Vec<_> = configurations
        .iter()
        .map(|q| target_of(&chain, q))
        .collect();
    let solver = PandaSolver::new(chain.clone()).unwrap();
    let mid = chain.mid_limits();
    let mut batch = vec![0.0; 21];
    let results = solve_batch(&solver, &targets, BatchSeeds::Same(&mid), &mut batch).unwrap();
    let mut one = solver.clone();
    for (i, target) in targets.iter().enumerate() {
        let mut q = [0.0; 7];
        one.solve(target, &mid, &mut q).unwrap();
        assert!(results[i].is_ok());
        assert_eq!(&batch[i * 7..(i + 1) * 7], &q[..]);
    }
    let per_target: Vec<f64> = configurations.concat();
    let results = solve_batch(
        &solver,
        &targets,
        BatchSeeds::PerTarget(&per_target),
        &mut batch,
    )
    .unwrap();
    assert!(results.iter().all(|r| r.is_ok()));
    let bad = solve_batch(&solver, &targets, BatchSeeds::PerTarget(&mid), &mut batch);
    assert!(matches!(bad, Err(IkError::InvalidSeed { .. })));
    let bad = solve_batch(&solver, &targets, BatchSeeds::Same(&mid), &mut batch[..20]);
    assert!(matches!(bad, Err(IkError::Kinematics(_))));
}

#[test]
fn panda_solver_falls_back_to_numeric_when_the_sweep_misses() {
    use rand::{RngExt, SeedableRng};
    // A one-sample "sweep" (only the seed's q7) misses many targets; the solver must still
    // solve them through the numeric stages.
    let chain = Arc::new(robots::panda());
    let coarse = reach_ik::PandaIkOptions {
        q7_step: 10.0,
        local_samples: 0,
        ..Default::default()
    };
    let options = reach_ik::PandaSolverOptions {
        analytic: coarse,
        restarts: RestartOptions {
            time_budget: None,
            ..Default::default()
        },
        ..Default::default()
    };
    let mut analytic = PandaIk::with_options(chain.clone(), coarse).unwrap();
    let mut solver = PandaSolver::with_options(chain.clone(), options).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut seed = chain.mid_limits();
    seed[6] = 2.8; // far from most targets' q7
    let mut missed = 0;
    for _ in 0..20 {
        let q: Vec<f64> = (0..7)
            .map(|i| rng.random_range(chain.lower_limits()[i]..chain.upper_limits()[i]))
            .collect();
        let target = target_of(&chain, &q);
        let mut out = [0.0; 7];
        if analytic.solve(&target, &seed, &mut out).is_err() {
            missed += 1;
        }
        solver.solve(&target, &seed, &mut out).unwrap();
        let (d, a) = distance_and_angle(&target_of(&chain, &out), &target);
        assert!(d <= 1e-5 && a <= 1e-5 && chain.within_limits(&out));
    }
    assert!(
        missed >= 3,
        "only {missed} misses: the fallback was hardly exercised"
    );
}
