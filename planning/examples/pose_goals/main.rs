//! Pose goals against their joint-goal twins on the shared stacking queries: each query's
//! goal is also given as its tool pose (the goal configuration's forward kinematics, fixed
//! orientation), solved by reach-ik's multi-solution IK (closed-form Panda branches over a
//! q7 sweep, nearest the start first) into a `GoalSet` that RRT-Connect plans to. The
//! pose-goal time includes the IK. Same planner, same padded sphere model (5 mm), Franka's
//! limits, 32 states per radian.
//!
//! Four pose-goal variants: collision-aware IK keeping 8 or 4 solutions (each checked by
//! the sphere model inside the IK call), and "lazy" with 8 or 4: solutions checked by forward
//! kinematics only, the planner checking each goal's collisions when it first uses it (the
//! nearest first; the others only if the straight line to it is blocked).
//!
//! `cargo run --release -p reach-planning --example pose_goals [-- REPEATS]`

#[path = "../../tests/stacking/mod.rs"]
mod stacking;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_ik::{PandaSolver, PoseFreedom, PoseGoal, PoseGoalOptions, SolveAllOptions, Tolerance};
use reach_kinematics::robots;
use reach_planning::{GoalSet, Planner, Problem, RrtConnect, Termination};
use stacking::{Batch, Query, panda_space, queries};
use std::time::Instant;

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Microseconds of one joint-goal solve.
fn joint_goal(query: &Query, planner: &mut RrtConnect, valid: &mut Batch, seed: u64) -> f64 {
    let t0 = Instant::now();
    let problem = Problem::new(panda_space(), query.start.clone(), query.goal.clone()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    planner
        .solve(
            &problem,
            valid,
            &mut rng,
            &mut Termination::iterations(100_000),
        )
        .unwrap();
    t0.elapsed().as_secs_f64() * 1e6
}

struct Variant {
    max_solutions: usize,
    collision_aware: bool,
}

/// Microseconds of one pose-goal solve: IK solutions, goal set, plan.
fn pose_goal(
    query: &Query,
    goal: &PoseGoal,
    solver: &mut PandaSolver,
    planner: &mut RrtConnect,
    valid: &mut Batch,
    (variant, seed): (&Variant, u64),
) -> f64 {
    let options = PoseGoalOptions {
        solve: SolveAllOptions {
            max_solutions: variant.max_solutions,
            ..Default::default()
        },
        ..Default::default()
    };
    let t0 = Instant::now();
    let mut solutions = Vec::with_capacity(8 * 7);
    let checker = &mut valid.0;
    let aware = variant.collision_aware;
    let mut check = |q: &[f64]| !aware || checker.is_free(q);
    goal.solutions(solver, &query.start, &options, &mut check, &mut solutions)
        .unwrap();
    let space = panda_space();
    let set = GoalSet::new(&space, solutions).unwrap();
    let problem = Problem::with_region(space, query.start.clone(), Box::new(set)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    planner
        .solve(
            &problem,
            valid,
            &mut rng,
            &mut Termination::iterations(100_000),
        )
        .unwrap();
    t0.elapsed().as_secs_f64() * 1e6
}

fn main() {
    let repeats: u64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(50);
    let mut planner = RrtConnect::default();
    let mut solver = PandaSolver::new(robots::panda()).unwrap();
    let variants = [
        Variant {
            max_solutions: 8,
            collision_aware: true,
        },
        Variant {
            max_solutions: 4,
            collision_aware: true,
        },
        Variant {
            max_solutions: 8,
            collision_aware: false,
        },
        Variant {
            max_solutions: 4,
            collision_aware: false,
        },
    ];
    println!(
        "{:<34} {:>5} {:>9} {:>9} {:>9} {:>9} {:>9}   (median us over {repeats} seeds)",
        "query", "hard", "joint", "pose 8", "pose 4", "lazy 8", "lazy 4"
    );
    let mut medians: Vec<Vec<f64>> = vec![Vec::new(); 5];
    for query in queries() {
        let target = query.goal_pose();
        let goal = PoseGoal::new(target, PoseFreedom::Fixed, Tolerance::default()).unwrap();
        let mut valid = Batch(query.spheres());
        let mut times: Vec<Vec<f64>> = vec![Vec::new(); 5];
        for seed in 0..repeats {
            times[0].push(joint_goal(&query, &mut planner, &mut valid, seed));
            for (k, v) in variants.iter().enumerate() {
                let t = pose_goal(
                    &query,
                    &goal,
                    &mut solver,
                    &mut planner,
                    &mut valid,
                    (v, seed),
                );
                times[k + 1].push(t);
            }
        }
        let m: Vec<f64> = times.iter_mut().map(|t| median(t)).collect();
        println!(
            "{:<34} {:>5} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
            query.name, query.hard, m[0], m[1], m[2], m[3], m[4]
        );
        for (all, x) in medians.iter_mut().zip(m) {
            all.push(x);
        }
    }
    let m: Vec<f64> = medians.iter_mut().map(|t| median(t)).collect();
    println!(
        "median over queries: joint {:.1} us; pose 8 {:.1} us ({:.2}x), pose 4 {:.1} us ({:.2}x), lazy 8 {:.1} us ({:.2}x), lazy 4 {:.1} us ({:.2}x)",
        m[0],
        m[1],
        m[1] / m[0],
        m[2],
        m[2] / m[0],
        m[3],
        m[3] / m[0],
        m[4],
        m[4] / m[0]
    );
}
