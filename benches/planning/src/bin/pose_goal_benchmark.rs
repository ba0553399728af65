//! Pose goals beside their joint-goal twins (issue 14): each shared stacking query's goal given
//! as its tool pose (the forward kinematics of the goal configuration), solved by RRT-Connect to
//! the goal region of its collision-free IK solutions (`PoseGoal::solutions` with the
//! closed-form Panda solver, then `GoalSet`), timed whole (IK included), next to the same query
//! with the joint goal, same checker, same seeds. The IK's solutions go to the planner
//! unchecked (the planner checks the goal states it uses, lazily: the nearest first, the
//! others only if the line to it is blocked); only if none is free is the collision-aware
//! call made and the query planned again. Every pose-goal path's end is checked against
//! the pose's tolerance and by parry (unpadded), and its edges at 0.005 rad.
//!
//!   cargo run --release --manifest-path benches/Cargo.toml --bin pose_goal_benchmark -- [--seeds N] [--json]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_bench_planning::{
    QueryFile, RECHECK_RESOLUTION, invalid_edges, median, parry_checker, quantile, set_ignored,
    sphere_checker,
};
use reach_collision::{RobotChecker, SphereChecker};
use reach_ik::{PandaSolver, PoseFreedom, PoseGoal, PoseGoalOptions, SolveAllOptions, Tolerance};
use reach_kinematics::robots;
use reach_planning::{
    DiscreteMotionValidator, GoalSet, JointSpace, Path, PlanError, Planner, Problem, RrtConnect,
    Termination,
};
use serde_json::json;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The planners' padding on the stacking scene (as `planning_benchmark`).
const PADDING: f64 = 0.005;

struct Args {
    seeds: u64,
    json: bool,
    queries: PathBuf,
}

fn args() -> Result<Args, String> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut out = Args {
        seeds: 20,
        json: false,
        queries: root.join("../shared/planning/stacking_queries.json"),
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seeds" => out.seeds = it.next().and_then(|s| s.parse().ok()).ok_or("--seeds N")?,
            "--queries" => out.queries = it.next().ok_or("--queries FILE")?.into(),
            "--json" => out.json = true,
            other => return Err(format!("unknown argument {other}")),
        }
    }
    Ok(out)
}

/// Times of one kind of goal over every query and seed.
#[derive(Default)]
struct Runs {
    ms: Vec<f64>,
    solved: usize,
    tries: usize,
    /// Pose goals: ends off the pose, ends or edges that parry rejects.
    bad: usize,
    /// Pose goals: the IK part of each time (ms).
    ik_ms: Vec<f64>,
}

impl Runs {
    fn summary(&self) -> serde_json::Value {
        json!({
            "success_rate": self.solved as f64 / self.tries.max(1) as f64,
            "median_plan_ms": median(&self.ms),
            "p95_plan_ms": quantile(&self.ms, 0.95),
            "bad_paths": self.bad,
            "median_ik_ms": median(&self.ik_ms),
        })
    }
}

type Spheres = RobotChecker<SphereChecker>;

/// RRT-Connect from `start` to the goal set `solutions` (flat), one second's budget.
fn plan_to_set(
    planner: &mut RrtConnect,
    space: &JointSpace,
    start: &[f64],
    solutions: &[f64],
    spheres: &mut Spheres,
    seed: u64,
) -> Result<Path, PlanError> {
    let set = GoalSet::new(space, solutions.to_vec())?;
    let problem = Problem::with_region(space.clone(), start.to_vec(), Box::new(set))?;
    planner.solve(
        &problem,
        spheres,
        &mut ChaCha8Rng::seed_from_u64(seed),
        &mut Termination::time(Duration::from_secs(1)),
    )
}

fn main() -> Result<(), String> {
    let args = args()?;
    let file = QueryFile::read(&args.queries)?;
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let space = JointSpace::new(file.lower.clone(), file.upper.clone()).map_err(|x| e(&x))?;
    let motion = DiscreteMotionValidator::new(1.0 / file.states_per_rad).map_err(|x| e(&x))?;
    let mut planner = RrtConnect::default().with_motion_validator(motion);
    let mut spheres = sphere_checker(&file.scene, PADDING).map_err(|x| e(&x))?;
    let mut exact = parry_checker(&file.scene).map_err(|x| e(&x))?;
    let chain = robots::panda();
    let mut data = chain.new_data();
    let mut solver = PandaSolver::new(chain.clone()).map_err(|x| e(&x))?;
    let options = PoseGoalOptions {
        solve: SolveAllOptions {
            max_solutions: 4,
            ..Default::default()
        },
        ..Default::default()
    };
    let budget = Duration::from_secs(1);
    let (mut joint, mut fixed, mut free_yaw) = (Runs::default(), Runs::default(), Runs::default());
    let mut hard = [Vec::new(), Vec::new()];
    let mut solutions = Vec::new();
    for query in &file.queries {
        set_ignored(&mut spheres, query, true).map_err(|x| e(&x))?;
        set_ignored(&mut exact, query, true).map_err(|x| e(&x))?;
        let pose = chain
            .forward_kinematics(&query.goal, &mut data)
            .map_err(|x| e(&x))?;
        for seed in 0..args.seeds {
            // The joint-goal twin.
            let t0 = Instant::now();
            let problem = Problem::new(space.clone(), query.start.clone(), query.goal.clone())
                .map_err(|x| e(&x))?;
            let out = planner.solve(
                &problem,
                &mut spheres,
                &mut ChaCha8Rng::seed_from_u64(seed),
                &mut Termination::time(budget),
            );
            let joint_ms = t0.elapsed().as_secs_f64() * 1e3;
            joint.tries += 1;
            joint.solved += usize::from(out.is_ok());
            joint.ms.push(joint_ms);
            for (freedom, runs) in [
                (PoseFreedom::Fixed, &mut fixed),
                (PoseFreedom::FreeYaw, &mut free_yaw),
            ] {
                let t0 = Instant::now();
                let goal = PoseGoal::new(pose, freedom, Tolerance::default()).map_err(|x| e(&x))?;
                let mut plan = |solutions: &[f64], spheres: &mut Spheres| {
                    plan_to_set(&mut planner, &space, &query.start, solutions, spheres, seed)
                };
                // The IK's solutions unchecked: the planner checks each goal state it
                // uses (the first, and the others only when the line to it is blocked), so
                // an easy query pays for one goal check. Only if none of them is free is
                // the collision-aware call made.
                let ik_ms = Instant::now();
                let found = goal
                    .solutions(
                        &mut solver,
                        &query.start,
                        &options,
                        &mut |_| true,
                        &mut solutions,
                    )
                    .map_err(|x| e(&x))?;
                let mut ik_ms = ik_ms.elapsed().as_secs_f64() * 1e3;
                let mut out = (found > 0).then(|| plan(&solutions, &mut spheres));
                if matches!(out, Some(Err(PlanError::InvalidGoal)) | None) {
                    let t = Instant::now();
                    let found = goal
                        .solutions(
                            &mut solver,
                            &query.start,
                            &options,
                            &mut |q| spheres.is_free(q),
                            &mut solutions,
                        )
                        .map_err(|x| e(&x))?;
                    ik_ms += t.elapsed().as_secs_f64() * 1e3;
                    out = (found > 0).then(|| plan(&solutions, &mut spheres));
                }
                runs.ik_ms.push(ik_ms);
                let out = out.and_then(Result::ok);
                let ms = t0.elapsed().as_secs_f64() * 1e3;
                runs.tries += 1;
                runs.ms.push(ms);
                if freedom == PoseFreedom::Fixed && query.hard {
                    hard[0].push(joint_ms);
                    hard[1].push(ms);
                }
                if let Some(path) = out {
                    runs.solved += 1;
                    let waypoints: Vec<Vec<f64>> = path.waypoints().map(<[f64]>::to_vec).collect();
                    let end = waypoints.last().map_or(&query.start[..], |q| &q[..]);
                    let at_pose = goal.is_met_by(&chain, end, &mut data).unwrap_or(false);
                    let fine = path.resample(RECHECK_RESOLUTION).map_err(|x| e(&x))?;
                    let fine: Vec<Vec<f64>> = fine.waypoints().map(<[f64]>::to_vec).collect();
                    let bad_edges = invalid_edges(&fine, |q| exact.is_free(q));
                    runs.bad += usize::from(!at_pose || bad_edges > 0 || !exact.is_free(end));
                }
            }
        }
        set_ignored(&mut spheres, query, false).map_err(|x| e(&x))?;
        set_ignored(&mut exact, query, false).map_err(|x| e(&x))?;
    }
    let ratio = median(&fixed.ms) / median(&joint.ms);
    let hard_ratio = median(&hard[1]) / median(&hard[0]);
    let out = json!({
        "queries": file.queries.len(),
        "hard_queries": file.queries.iter().filter(|q| q.hard).count(),
        "seeds": args.seeds,
        "robot": "built-in Panda (reach's geometry, camera), sphere model, padding 0.005 m; PandaSolver, at most 4 IK solutions a goal, checked lazily by the planner",
        "joint": joint.summary(),
        "pose_fixed": fixed.summary(),
        "pose_free_yaw": free_yaw.summary(),
        "joint_median_plan_ms": median(&joint.ms),
        "pose_median_plan_ms": median(&fixed.ms),
        "pose_success_rate": fixed.solved as f64 / fixed.tries.max(1) as f64,
        "ratio": ratio,
        "hard_ratio": hard_ratio,
    });
    if args.json {
        println!("{out}");
        return Ok(());
    }
    println!(
        "{} stacking queries ({} hard) x {} seeds, RRT-Connect, one thread, IK included in the pose-goal time",
        file.queries.len(),
        out["hard_queries"],
        args.seeds
    );
    println!(
        "{:12} {:>8} {:>10} {:>10} {:>5} {:>10}",
        "goal", "success", "median ms", "p95 ms", "bad", "IK ms"
    );
    for (name, runs) in [
        ("joint", &joint),
        ("pose", &fixed),
        ("pose, yaw", &free_yaw),
    ] {
        println!(
            "{name:12} {:>7.2}% {:>10.4} {:>10.4} {:>5} {:>10.4}",
            100.0 * runs.solved as f64 / runs.tries.max(1) as f64,
            median(&runs.ms),
            quantile(&runs.ms, 0.95),
            runs.bad,
            median(&runs.ik_ms)
        );
    }
    println!("pose / joint median: {ratio:.2}x overall, {hard_ratio:.2}x on the hard queries");
    Ok(())
}
