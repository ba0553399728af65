//! The multi-solution call and pose goals: every returned solution re-checked by forward
//! kinematics, within the limits, accepted by the validity closure, pairwise distinct and
//! ordered nearest the reference first; free-yaw and position-only goals; bad input.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use reach_ik::{
    IkError, IkSolver, LevenbergMarquardt, PandaIk, PandaSolver, PoseFreedom, PoseGoal,
    PoseGoalOptions, SolveAllOptions, Tolerance, distance_and_angle,
};
use reach_kinematics::{Chain, robots};

fn target_of(chain: &Chain, q: &[f64]) -> Isometry3<f64> {
    chain.forward_kinematics(q, &mut chain.new_data()).unwrap()
}

/// Checks the solutions of `target` against everything the call promises.
fn check_solutions(
    chain: &Chain,
    target: &Isometry3<f64>,
    all: &[f64],
    reference: &[f64],
    sep: f64,
) {
    let dof = chain.dof();
    let mut data = chain.new_data();
    let mut last = 0.0;
    for (i, q) in all.chunks_exact(dof).enumerate() {
        let tool = chain.forward_kinematics(q, &mut data).unwrap();
        let (d, a) = distance_and_angle(&tool, target);
        assert!(d <= 1e-5 && a <= 1e-5, "solution {i}: {d} m, {a} rad");
        assert!(chain.within_limits(q), "solution {i} outside the limits");
        let dist: f64 = q
            .iter()
            .zip(reference)
            .map(|(x, y)| (x - y) * (x - y))
            .sum();
        assert!(dist >= last - 1e-12, "not nearest first at {i}");
        last = dist;
        for (k, p) in all.chunks_exact(dof).enumerate().take(i) {
            let apart = q
                .iter()
                .zip(p)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(apart >= sep, "solutions {k} and {i} are the same ({apart})");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn panda_closed_form_returns_distinct_valid_solutions(
        q in prop::array::uniform7(-1.0..1.0f64),
    ) {
        let chain = robots::panda();
        let mut goal = q;
        goal[3] = -1.2 - 0.8 * q[3].abs(); // joint 4 inside its range
        goal[5] = 1.8 + 0.5 * q[5];
        let target = target_of(&chain, &goal);
        let mut ik = PandaIk::new(chain.clone()).unwrap();
        let options = SolveAllOptions::default();
        // The validity closure: joint 1 must be below 0.5 (a wall, say).
        let mut valid = |q: &[f64]| q[0] < 0.5;
        let mut all = Vec::new();
        let n = ik.solve_all(&target, &goal, &options, &mut valid, &mut all).unwrap();
        prop_assert_eq!(all.len(), 7 * n);
        prop_assert!(n <= options.max_solutions);
        check_solutions(&chain, &target, &all, &goal, options.min_separation);
        prop_assert!(all.chunks_exact(7).all(|q| q[0] < 0.5));
        if goal[0] < 0.5 {
            // The configuration the target came from is a solution, and the nearest.
            prop_assert!(n >= 1);
            let first = &all[..7];
            prop_assert!(first.iter().zip(&goal).all(|(a, b)| (a - b).abs() < 1e-6), "{:?}", first);
        }
    }
}

#[test]
fn panda_solver_finds_several_branches() {
    let chain = robots::panda();
    let goal = [0.3, -0.4, 0.2, -2.1, 0.1, 1.9, 0.5];
    let target = target_of(&chain, &goal);
    let mut solver: Box<dyn IkSolver> = Box::new(PandaSolver::new(chain.clone()).unwrap());
    let mut all = Vec::new();
    let options = SolveAllOptions {
        max_solutions: 200,
        ..Default::default()
    };
    let n = solver
        .solve_all(
            &target,
            &robots::PANDA_NEUTRAL,
            &options,
            &mut |_| true,
            &mut all,
        )
        .unwrap();
    // Several branches at each of many q7 values (a redundant arm's self-motion).
    assert!(n >= 20, "{n}");
    check_solutions(
        &chain,
        &target,
        &all,
        &robots::PANDA_NEUTRAL,
        options.min_separation,
    );
    let q7s: Vec<f64> = all.chunks_exact(7).map(|q| q[6]).collect();
    let spread =
        q7s.iter().cloned().fold(f64::MIN, f64::max) - q7s.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread > 1.0, "q7 spread {spread}");
}

#[test]
fn numeric_restarts_return_distinct_valid_solutions() {
    let chain = robots::panda();
    let goal = [-0.6, 0.3, 0.4, -1.7, -0.3, 2.2, 0.9];
    let target = target_of(&chain, &goal);
    let mut lm = LevenbergMarquardt::new(chain.clone());
    let mut all = Vec::new();
    let options = SolveAllOptions {
        attempts: 40,
        ..Default::default()
    };
    let mut valid = |q: &[f64]| q[2] > -1.0;
    let n = lm
        .solve_all(&target, &goal, &options, &mut valid, &mut all)
        .unwrap();
    assert!(n >= 2, "{n}");
    check_solutions(&chain, &target, &all, &goal, options.min_separation);
    assert!(all.chunks_exact(7).all(|q| q[2] > -1.0));
    // Same options, same answer.
    let mut again = Vec::new();
    lm.solve_all(&target, &goal, &options, &mut valid, &mut again)
        .unwrap();
    assert_eq!(all, again);
}

#[test]
fn free_yaw_and_position_only_goals_are_met() {
    let chain = robots::panda();
    let target = target_of(&chain, &[0.2, 0.1, -0.1, -2.0, 0.0, 2.1, 0.8]);
    let mut solver = PandaSolver::new(chain.clone()).unwrap();
    let mut data = chain.new_data();
    let tolerance = Tolerance {
        position: 1e-4,
        angle: 1e-4,
    };
    for freedom in [
        PoseFreedom::Fixed,
        PoseFreedom::FreeYaw,
        PoseFreedom::PositionOnly,
    ] {
        let goal = PoseGoal::new(target, freedom, tolerance).unwrap();
        let mut out = Vec::new();
        let options = PoseGoalOptions::default();
        let n = goal
            .solutions(
                &mut solver,
                &robots::PANDA_NEUTRAL,
                &options,
                &mut |_| true,
                &mut out,
            )
            .unwrap();
        assert!(n >= 2, "{freedom:?}: {n}");
        for q in out.chunks_exact(7) {
            assert!(goal.is_met_by(&chain, q, &mut data).unwrap(), "{freedom:?}");
            assert!(chain.within_limits(q));
            let tool = chain.forward_kinematics(q, &mut data).unwrap();
            let (d, _) = distance_and_angle(&tool, &target);
            assert!(d <= 1e-4);
            if freedom == PoseFreedom::FreeYaw {
                let z = (tool.rotation * Vector3::z()).dot(&(target.rotation * Vector3::z()));
                assert!(z > 1.0 - 1e-8);
            }
        }
        if freedom != PoseFreedom::Fixed {
            // Some solution turns the tool away from the target's own orientation.
            let turned = out.chunks_exact(7).any(|q| {
                let tool = chain.forward_kinematics(q, &mut data).unwrap();
                distance_and_angle(&tool, &target).1 > 0.1
            });
            assert!(turned, "{freedom:?}");
        }
    }
    // A turn about the tool axis meets a free-yaw goal and not a fixed one.
    let turned = target * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 2.0);
    assert!(
        PoseGoal::new(target, PoseFreedom::FreeYaw, tolerance)
            .unwrap()
            .is_met(&turned)
    );
    assert!(
        !PoseGoal::new(target, PoseFreedom::Fixed, tolerance)
            .unwrap()
            .is_met(&turned)
    );
}

#[test]
fn bad_input_is_a_typed_error() {
    let chain = robots::panda();
    let mut ik = PandaIk::new(chain.clone()).unwrap();
    let mut out = Vec::new();
    let options = SolveAllOptions::default();
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.4);
    let r = ik.solve_all(
        &nan,
        &robots::PANDA_NEUTRAL,
        &options,
        &mut |_| true,
        &mut out,
    );
    assert!(matches!(r, Err(IkError::InvalidTarget { .. })));
    let ok = target_of(&chain, &robots::PANDA_NEUTRAL);
    let r = ik.solve_all(&ok, &[0.0; 6], &options, &mut |_| true, &mut out);
    assert!(matches!(r, Err(IkError::InvalidSeed { .. })));
    let none = SolveAllOptions {
        max_solutions: 0,
        ..Default::default()
    };
    let r = ik.solve_all(&ok, &robots::PANDA_NEUTRAL, &none, &mut |_| true, &mut out);
    assert!(matches!(
        r,
        Err(IkError::ZeroBudget {
            what: "max_solutions"
        })
    ));
    let mut lm = LevenbergMarquardt::new(chain.clone());
    let r = lm.solve_all(
        &nan,
        &robots::PANDA_NEUTRAL,
        &options,
        &mut |_| true,
        &mut out,
    );
    assert!(matches!(r, Err(IkError::InvalidTarget { .. })));
    let r = PoseGoal::new(nan, PoseFreedom::FreeYaw, Tolerance::default());
    assert!(matches!(r, Err(IkError::InvalidTarget { .. })));
    let r = PoseGoal::new(
        ok,
        PoseFreedom::Fixed,
        Tolerance {
            position: -1.0,
            angle: 1e-3,
        },
    );
    assert!(matches!(r, Err(IkError::InvalidOption { .. })));
    // Nothing valid: no solution, no error.
    let n = ik
        .solve_all(
            &ok,
            &robots::PANDA_NEUTRAL,
            &options,
            &mut |_| false,
            &mut out,
        )
        .unwrap();
    assert_eq!((n, out.len()), (0, 0));
}
