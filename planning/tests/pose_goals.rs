//! Pose goals on the stacking scene: each shared query's goal given as its tool pose
//! (fixed, and with free yaw), solved through reach-ik's collision-aware multi-solution IK
//! into a `GoalSet` that RRT-Connect grows one goal tree from. Every returned path ends at a
//! configuration whose tool pose meets the goal's tolerance and is collision free (parry,
//! unpadded), and every edge is re-checked at 0.005 rad. Bad input is a typed error.

mod stacking;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_ik::{PandaSolver, PoseFreedom, PoseGoal, PoseGoalOptions, SolveAllOptions, Tolerance};
use reach_kinematics::robots;
use reach_planning::{GoalSet, PlanError, Planner, Problem, RrtConnect, Termination};
use stacking::{Batch, Query, panda_space, queries};

const RECHECK: f64 = 0.005;

fn pose_goal_options() -> PoseGoalOptions {
    PoseGoalOptions {
        solve: SolveAllOptions {
            max_solutions: 8,
            ..Default::default()
        },
        ..Default::default()
    }
}

/// The pose-goal problem of a query: its goal pose's collision-free IK solutions (in the
/// planners' model), nearest the start first, as a goal set.
fn pose_problem(query: &Query, freedom: PoseFreedom) -> (PoseGoal, Problem) {
    let goal = PoseGoal::new(query.goal_pose(), freedom, Tolerance::default()).unwrap();
    let mut solver = PandaSolver::new(robots::panda()).unwrap();
    let mut spheres = query.spheres();
    let mut solutions = Vec::new();
    let n = goal
        .solutions(
            &mut solver,
            &query.start,
            &pose_goal_options(),
            &mut |q| spheres.is_free(q),
            &mut solutions,
        )
        .unwrap();
    assert!(n >= 1, "{}: no collision-free IK solution", query.name);
    let space = panda_space();
    let set = GoalSet::new(&space, solutions).unwrap();
    (
        goal,
        Problem::with_region(space, query.start.clone(), Box::new(set)).unwrap(),
    )
}

#[test]
fn pose_goal_paths_end_at_the_pose_and_are_collision_free() {
    let chain = robots::panda();
    let mut data = chain.new_data();
    let mut planner = RrtConnect::default();
    for query in queries() {
        for freedom in [PoseFreedom::Fixed, PoseFreedom::FreeYaw] {
            let (goal, problem) = pose_problem(&query, freedom);
            let mut exact = query.parry();
            for seed in 0..3 {
                let mut valid = Batch(query.spheres());
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let path = planner
                    .solve(
                        &problem,
                        &mut valid,
                        &mut rng,
                        &mut Termination::iterations(50_000),
                    )
                    .unwrap_or_else(|e| panic!("{} {freedom:?}: {e}", query.name));
                let name = &query.name;
                assert_eq!(path.first(), Some(&query.start[..]), "{name}");
                let end = path.last().unwrap();
                assert!(
                    goal.is_met_by(&chain, end, &mut data).unwrap(),
                    "{name} {freedom:?}"
                );
                assert!(
                    problem.is_goal(end) && exact.is_free(end),
                    "{name} {freedom:?}"
                );
                let fine = path.resample(RECHECK).unwrap();
                let bad = fine.waypoints().filter(|q| !exact.is_free(q)).count();
                assert_eq!(
                    bad, 0,
                    "{name} {freedom:?} seed {seed}: {bad} states in collision"
                );
            }
        }
    }
}

#[test]
fn hard_pose_goal_paths_end_exactly_at_a_solution_of_the_set() {
    // A hard query: its straight line collides, so RRT-Connect grows a goal tree rooted at
    // every solution; the path ends, bit for bit, at one of them.
    let query = queries().into_iter().find(|q| q.hard).unwrap();
    let (_, problem) = pose_problem(&query, PoseFreedom::FreeYaw);
    let reference = match problem.goal() {
        reach_planning::Goal::Region(r) => r.goal_states().to_vec(),
        _ => unreachable!(),
    };
    assert!(reference.len() >= 2 * 7, "several solutions");
    let mut ends = Vec::new();
    for seed in 0..8 {
        let mut valid = Batch(query.spheres());
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let path = RrtConnect::default()
            .solve(
                &problem,
                &mut valid,
                &mut rng,
                &mut Termination::iterations(50_000),
            )
            .unwrap();
        let end = path.last().unwrap().to_vec();
        let which = reference.chunks_exact(7).position(|s| s == &end[..]);
        assert!(
            which.is_some(),
            "seed {seed} ends at {end:?}, not a solution of the set"
        );
        ends.extend(which);
    }
    assert_eq!(ends.len(), 8);
}

#[test]
fn bad_pose_goal_input_is_a_typed_error() {
    let space = panda_space();
    let mut state = robots::PANDA_NEUTRAL.to_vec();
    assert!(matches!(
        GoalSet::new(&space, state[..6].to_vec()),
        Err(PlanError::WrongLength {
            what: "goal states",
            ..
        })
    ));
    state[2] = f64::NAN;
    assert!(matches!(
        GoalSet::new(&space, state.clone()),
        Err(PlanError::NonFinite {
            what: "goal state",
            index: 2
        })
    ));
    assert!(matches!(
        Problem::new(space.clone(), vec![0.0; 6], robots::PANDA_NEUTRAL.to_vec()),
        Err(PlanError::WrongLength {
            what: "start",
            expected: 7,
            got: 6
        })
    ));
    let nan = reach_ik::nalgebra::Isometry3::translation(0.5, f64::NAN, 0.3);
    assert!(matches!(
        PoseGoal::new(nan, PoseFreedom::Fixed, Tolerance::default()),
        Err(reach_ik::IkError::InvalidTarget { .. })
    ));
}
