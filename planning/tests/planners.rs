//! Every planner on every world: valid paths, same seed same path, the typed failures.

mod common;

use std::time::Duration;

use common::*;
use reach_planning::{
    GoalTolerance, Hybrid, HybridOptions, LinearPlanner, PlanError, Planner, PotentialFieldOptions,
    Problem, RrtConnect, Termination,
};

fn solve_and_recheck(
    planner: &mut dyn Planner,
    problem: &Problem,
    planner_valid: &mut dyn FnMut(&[f64]) -> bool,
    raw_valid: &mut dyn FnMut(&[f64]) -> bool,
    seed: u64,
) -> reach_planning::Path {
    let name = planner.name();
    let path = planner
        .solve(
            problem,
            &mut &mut *planner_valid,
            &mut rng(seed),
            &mut budget(),
        )
        .unwrap_or_else(|e| panic!("{name} (seed {seed}): {e}"));
    let goal = problem.goal_state().unwrap();
    recheck(&path, problem.space(), problem.start(), goal, raw_valid)
        .unwrap_or_else(|e| panic!("{name} (seed {seed}): {e}"));
    path
}

#[test]
fn every_tree_planner_solves_the_maze() {
    let world = maze();
    let problem = world.problem();
    for mut planner in tree_planners() {
        for seed in 0..3 {
            let path = solve_and_recheck(
                planner.as_mut(),
                &problem,
                &mut |q| !world.blocked(q, JOINT_PAD),
                &mut |q| !world.blocked(q, 0.0),
                seed,
            );
            // The S-maze needs at least two turns.
            assert!(
                path.len() >= 4,
                "{}: {} waypoints",
                planner.name(),
                path.len()
            );
        }
    }
}

#[test]
fn linear_planner_refuses_the_maze() {
    let world = maze();
    let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
    let result =
        LinearPlanner::new().solve(&world.problem(), &mut valid, &mut rng(0), &mut budget());
    assert_eq!(result, Err(PlanError::NoPath));
}

#[test]
fn linear_planner_takes_a_free_corridor_of_the_maze() {
    let world = maze();
    let (start, goal) = (vec![-2.5, -2.5], vec![-2.0, 2.8]);
    let problem = Problem::new(world.space.clone(), start.clone(), goal.clone()).unwrap();
    let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
    let path = LinearPlanner::new()
        .solve(&problem, &mut valid, &mut rng(0), &mut budget())
        .unwrap();
    assert_eq!(path.len(), 2);
    recheck(&path, &world.space, &start, &goal, |q| {
        !world.blocked(q, 0.0)
    })
    .unwrap();
}

#[test]
fn every_planner_solves_the_seven_dof_door() {
    let world = door7();
    let problem = world.problem();
    let apf = PotentialFieldOptions {
        influence: 0.3,
        repulsive_gain: 0.05,
        ..Default::default()
    };
    let planners = all_planners(|q| world.clearance(q), apf);
    for mut planner in planners.into_iter().skip(1) {
        for seed in 0..3 {
            solve_and_recheck(
                planner.as_mut(),
                &problem,
                &mut |q| !world.blocked(q, JOINT_PAD),
                &mut |q| !world.blocked(q, 0.0),
                seed,
            );
        }
    }
}

#[test]
fn every_planner_solves_the_planar_arm() {
    let arm = PlanarArm::new();
    let problem = arm.problem();
    let apf = PotentialFieldOptions {
        influence: 0.15,
        repulsive_gain: 0.02,
        ..Default::default()
    };
    let planners = all_planners(|q| arm.clearance(q) - ARM_PAD, apf);
    for mut planner in planners.into_iter().skip(1) {
        for seed in 0..3 {
            solve_and_recheck(
                planner.as_mut(),
                &problem,
                &mut |q| arm.valid(q, ARM_PAD),
                &mut |q| arm.valid(q, 0.0),
                seed,
            );
        }
    }
}

#[test]
fn every_planner_takes_the_straight_line_when_it_is_free() {
    let world = door7();
    let mut free = |_: &[f64]| true;
    let planners = all_planners(|_| 10.0, PotentialFieldOptions::default());
    for mut planner in planners {
        let path = planner
            .solve(&world.problem(), &mut free, &mut rng(0), &mut budget())
            .unwrap();
        recheck(&path, &world.space, &world.start, &world.goal, |_| true).unwrap();
        // The potential field walks the line in steps, which simplification merges.
        assert!(
            path.len() <= 3,
            "{}: {} waypoints",
            planner.name(),
            path.len()
        );
    }
}

#[test]
fn same_seed_same_path_for_every_planner() {
    let world = door7();
    let problem = world.problem();
    let apf = PotentialFieldOptions {
        influence: 0.3,
        repulsive_gain: 0.05,
        ..Default::default()
    };
    let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
    let mut first = all_planners(|q| world.clearance(q), apf);
    let mut again = all_planners(|q| world.clearance(q), apf);
    for (a, b) in first.iter_mut().zip(&mut again).skip(1) {
        let p1 = a
            .solve(&problem, &mut valid, &mut rng(7), &mut budget())
            .unwrap();
        // A planner reused after another query must not carry anything over.
        let _ = a.solve(
            &maze().problem(),
            &mut |_: &[f64]| true,
            &mut rng(1),
            &mut budget(),
        );
        let p2 = a
            .solve(&problem, &mut valid, &mut rng(7), &mut budget())
            .unwrap();
        let p3 = b
            .solve(&problem, &mut valid, &mut rng(7), &mut budget())
            .unwrap();
        assert_eq!(p1, p2, "{} reused", a.name());
        assert_eq!(p1, p3, "{} fresh", a.name());
        let other = (8..12).map(|s| {
            a.solve(&problem, &mut valid, &mut rng(s), &mut budget())
                .unwrap()
        });
        assert!(
            other.into_iter().any(|p| p != p1),
            "{}: seeds make no difference",
            a.name()
        );
    }
}

#[test]
fn exhausted_budgets_are_timeouts() {
    let world = enclosed_goal();
    let problem = world.problem();
    let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
    let planners = all_planners(|q| world.clearance(q), PotentialFieldOptions::default());
    for mut planner in planners.into_iter().skip(1) {
        let name = planner.name();
        let by_count = planner.solve(
            &problem,
            &mut valid,
            &mut rng(0),
            &mut Termination::iterations(300),
        );
        assert_eq!(
            by_count,
            Err(PlanError::Timeout { iterations: 300 }),
            "{name}"
        );
        let mut by_time = Termination::time(Duration::from_millis(20));
        let result = planner.solve(&problem, &mut valid, &mut rng(0), &mut by_time);
        assert!(
            matches!(result, Err(PlanError::Timeout { .. })),
            "{name}: {result:?}"
        );
        let mut cancel = || true;
        let result = planner.solve(
            &problem,
            &mut valid,
            &mut rng(0),
            &mut Termination::when(&mut cancel),
        );
        assert_eq!(result, Err(PlanError::Timeout { iterations: 0 }), "{name}");
    }
}

#[test]
fn start_or_goal_in_collision_is_reported() {
    let world = maze();
    let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
    let inside_wall = vec![-1.0, 0.0];
    let bad_start =
        Problem::new(world.space.clone(), inside_wall.clone(), world.goal.clone()).unwrap();
    let bad_goal = Problem::new(world.space.clone(), world.start.clone(), inside_wall).unwrap();
    for mut planner in all_planners(|q| world.clearance(q), PotentialFieldOptions::default()) {
        let name = planner.name();
        let r = planner.solve(&bad_start, &mut valid, &mut rng(0), &mut budget());
        assert_eq!(r, Err(PlanError::InvalidStart), "{name}");
        let r = planner.solve(&bad_goal, &mut valid, &mut rng(0), &mut budget());
        assert_eq!(r, Err(PlanError::InvalidGoal), "{name}");
    }
}

#[test]
fn a_goal_region_is_reached() {
    let world = maze();
    let region = GoalTolerance::new(world.goal.clone(), 0.2).unwrap();
    let problem = Problem::with_region(
        world.space.clone(),
        world.start.clone(),
        Box::new(region.clone()),
    )
    .unwrap();
    for mut planner in tree_planners() {
        let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
        let path = planner
            .solve(&problem, &mut valid, &mut rng(5), &mut budget())
            .unwrap();
        let end = path.last().unwrap().to_vec();
        assert!(problem.is_goal(&end), "{}: ends at {end:?}", planner.name());
        recheck(&path, &world.space, &world.start, &end, |q| {
            !world.blocked(q, 0.0)
        })
        .unwrap();
    }
}

#[test]
fn hybrid_uses_given_control_points_and_rejects_bad_ones() {
    let world = maze();
    let problem = world.problem();
    let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
    // Through the two gaps: the stretches between them are straight and free.
    let via = vec![
        vec![-2.0, 2.5],
        vec![-0.5, 2.5],
        vec![-0.7, -2.5],
        vec![2.0, -2.5],
    ];
    let options = HybridOptions {
        control_points: via.clone(),
        ..Default::default()
    };
    let path = Hybrid::new(options)
        .unwrap()
        .solve(&problem, &mut valid, &mut rng(0), &mut budget())
        .unwrap();
    recheck(&path, &world.space, &world.start, &world.goal, |q| {
        !world.blocked(q, 0.0)
    })
    .unwrap();
    assert_eq!(path.len(), via.len() + 2);

    let wrong = HybridOptions {
        control_points: vec![vec![0.0]],
        ..Default::default()
    };
    let r = Hybrid::new(wrong)
        .unwrap()
        .solve(&problem, &mut valid, &mut rng(0), &mut budget());
    assert!(
        matches!(
            r,
            Err(PlanError::WrongLength {
                expected: 2,
                got: 1,
                ..
            })
        ),
        "{r:?}"
    );
    let outside = HybridOptions {
        control_points: vec![vec![0.0, 9.0]],
        ..Default::default()
    };
    let r = Hybrid::new(outside)
        .unwrap()
        .solve(&problem, &mut valid, &mut rng(0), &mut budget());
    assert!(
        matches!(r, Err(PlanError::OutOfBounds { joint: 1, .. })),
        "{r:?}"
    );
}

#[test]
fn rrt_connect_with_shortcuts_is_no_longer_than_without() {
    let world = maze();
    let problem = world.problem();
    let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
    let plain = RrtConnect::default()
        .solve(&problem, &mut valid, &mut rng(3), &mut budget())
        .unwrap();
    let options = reach_planning::RrtConnectOptions {
        shortcut_attempts: 100,
        ..Default::default()
    };
    let mut planner = RrtConnect::new(options).unwrap();
    let short = planner
        .solve(&problem, &mut valid, &mut rng(3), &mut budget())
        .unwrap();
    recheck(&short, &world.space, &world.start, &world.goal, |q| {
        !world.blocked(q, 0.0)
    })
    .unwrap();
    assert!(short.length() <= plain.length() + 1e-9);
}

#[test]
fn the_recheck_catches_a_planner_that_checks_too_coarsely() {
    use reach_planning::DiscreteMotionValidator;
    let world = maze();
    let coarse = DiscreteMotionValidator::new(3.0).unwrap();
    let mut planner = LinearPlanner::new().with_motion_validator(coarse);
    let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
    // Three states on a 7 rad line step over both walls.
    let path = planner
        .solve(&world.problem(), &mut valid, &mut rng(0), &mut budget())
        .unwrap();
    let verdict = recheck(&path, &world.space, &world.start, &world.goal, |q| {
        !world.blocked(q, 0.0)
    });
    assert!(verdict.is_err());
}
