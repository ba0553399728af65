//! Every planner of reach-planning, and the `rrt` crate's `dual_rrt_connect`, on the shared
//! stacking queries: reach's Panda geometry under the collision crate's sphere checker in the
//! file's scene (each query's `ignore_objects` switched off), edges checked at the file's 32
//! states per radian, S seeds per query. Each call is timed whole (problem set-up and solve;
//! a fresh planner is built inside the timed call on the first seed of each query), every
//! returned edge is re-checked at 0.005 rad by parry (exact primitives, unpadded) and by the
//! unpadded sphere model, and execution time comes from reach's trapezoidal
//! time parameterisation at the Panda's velocity and acceleration limits.
//!
//! ```text
//! cargo run --release --manifest-path benches/Cargo.toml -p reach-bench-planning \
//!     --bin planning_benchmark -- [--queries FILE] [--seeds N] [--json] [--only NAME,..]
//!     [--padding M] [--budget-ms MS] [--per-query] [--maps DIR | --no-maps]
//!     [--moves FILE | --no-moves] [--json-file F]
//! ```
//!
//! `--json` prints one JSON object instead of the tables; `--json-file` writes it as well as
//! printing the tables. The course maps (reach's reconstructions, `planning/tests/data`) run
//! after the shared queries, each in its own scene, and are reported apart (`"maps"`), and
//! so are the stacking task's own joint-space moves of one match
//! (`benches/planning/data/stacking_moves.json`, written by `reach-stacking export-queries`;
//! `"stacking_moves"`).
//! Plan-time statistics are over every call, failures included (a failure costs what it
//! took to give up); path statistics are over the successes.
//!
//! `--queries DIR` (a folder: every `*.json` under it, each its own scene, as
//! `shared/planning/mbm/queries`) runs the MotionBenchMaker mode instead (see
//! `reach_bench_planning::mbm`): RRT-Connect on the Panda as MBM models it
//! (`reach_collision::panda::mbm_geometry`), per family and overall, VAMP's figures beside
//! ours. There `--padding` defaults to 0 (as VAMP), `--limits KEY` plans within the files'
//! `joint_limits.KEY_lower`/`KEY_upper` (`--limits vamp` for MBM; default the Panda's own),
//! `--family NAME,..` and `--problems N` (first N per family) pick a subset, `--shortcuts N`
//! sets the shortcut attempts of the simplification (default 20), `--range R` RRT-Connect's
//! range (default 1 rad: on MBM a tenth of the cage's median time at a fifth of the extent),
//! `--confirm R` the radius (rad) around a start or goal the spheres reject within which the states they reject are
//! checked against the exact geometry (default 0.5; 0: spheres only; see
//! `reach_bench_planning::mbm::PlanningChecker`).
//!
//! `--urdf FILE [--srdf FILE] [--package NAME=DIR]... --base LINK --tip LINK [--overshoot M]
//! [--spheres N]` plans with a robot read from its description files instead of the built-in
//! MBM Panda (spheres fitted to its collision geometry by `reach_collision::RobotSpheres::fit`
//! at M of overshoot, default 0.01, or at most N spheres over the robot; for the built-in
//! MBM Panda `--overshoot` defaults to `mbm::BUILT_IN_OVERSHOOT`, 0.003; the SRDF's allowed-collision matrix; the query files' joint
//! vectors in the chain's joint order; without `--limits`, the chain's own limits);
//! `--batch` also plans every problem and seed as one batch on all cores
//! (`reach_planning::solve_batch_each`, each problem its own checker) and reports
//! `batch_wall_s`.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_bench_planning::{
    Query, QueryFile, invalid_edges, l2, mbm, mean, median, parry_checker, quantile, read_folder,
    read_maps, set_ignored, sphere_checker,
};
use reach_collision::{RobotChecker, SphereChecker};
use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_VELOCITY};
use reach_planning::{
    BiRrt, DiscreteMotionValidator, Hybrid, JointSpace, LinearPlanner, Path, Planner,
    PotentialField, PotentialFieldOptions, Problem, Rrt, RrtConnect, StateValidityChecker,
    Termination, Trajectory,
};
use serde_json::json;
use std::cell::RefCell;
use std::rc::Rc;
use std::time::{Duration, Instant};

/// The seed's Table 3 (seconds per move): planning, execution, total.
const SEED_TABLE3: [(&str, &str, [f64; 3]); 3] = [
    ("APF", "apf", [5.17, 9.32, 14.49]),
    ("RRT", "rrt", [6.48, 10.61, 17.09]),
    ("Ours (hybrid)", "hybrid", [0.89, 10.87, 11.76]),
];

struct Args {
    queries: std::path::PathBuf,
    seeds: u64,
    json: bool,
    only: Option<Vec<String>>,
    padding: f64,
    budget: Duration,
    per_query: bool,
    /// The course maps' directory, `None` to skip them.
    maps: Option<std::path::PathBuf>,
    /// The stacking task's own moves (`reach-stacking export-queries`), `None` to skip them.
    moves: Option<std::path::PathBuf>,
    /// Also write the JSON object here (with the table on stdout).
    json_file: Option<std::path::PathBuf>,
    /// `--padding` given explicitly.
    padding_set: bool,
    /// `joint_limits` key of the MBM mode.
    limits: Option<String>,
    /// MBM mode: only these families.
    families: Option<Vec<String>>,
    /// MBM mode: the first N problems of each family.
    problems: Option<usize>,
    /// MBM mode: shortcut attempts.
    shortcuts: usize,
    /// Seeds given explicitly.
    seeds_set: bool,
    /// MBM mode: a robot from description files instead of the built-in MBM Panda.
    description: Option<reach_bench_planning::robot::Description>,
    /// MBM mode: also plan everything as one batch on all cores.
    batch: bool,
    /// MBM mode: RRT-Connect's range.
    range: Option<f64>,
    /// MBM mode: the sphere model's overshoot (m), if given.
    overshoot: Option<f64>,
    /// MBM mode: radius of the exact confirmation around the goal (rad).
    confirm: f64,
}

fn parse_args() -> Result<Args, String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut args = Args {
        queries: root.join("../shared/planning/stacking_queries.json"),
        seeds: 100,
        json: false,
        only: None,
        padding: 0.005,
        budget: Duration::from_secs(1),
        per_query: false,
        maps: Some(root.join("planning/tests/data")),
        moves: Some(root.join("benches/planning/data/stacking_moves.json")),
        json_file: None,
        padding_set: false,
        limits: None,
        families: None,
        problems: None,
        shortcuts: 20,
        seeds_set: false,
        description: None,
        batch: false,
        range: None,
        overshoot: None,
        confirm: mbm::DEFAULT_CONFIRM_RADIUS,
    };
    let mut d = reach_bench_planning::robot::Description {
        overshoot: 0.01,
        ..Default::default()
    };
    let mut description_args = Vec::new();
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--queries" => args.queries = value()?.into(),
            "--seeds" => {
                args.seeds = value()?.parse().map_err(|e| format!("--seeds: {e}"))?;
                args.seeds_set = true;
            }
            "--limits" => args.limits = Some(value()?),
            "--family" => args.families = Some(value()?.split(',').map(str::to_owned).collect()),
            "--problems" => {
                args.problems = Some(value()?.parse().map_err(|e| format!("--problems: {e}"))?)
            }
            "--shortcuts" => {
                args.shortcuts = value()?.parse().map_err(|e| format!("--shortcuts: {e}"))?
            }
            "--urdf" => d.urdf = value()?.into(),
            "--srdf" => d.srdf = Some(value()?.into()),
            "--package" => d
                .packages
                .push(reach_bench_planning::robot::parse_package(&value()?)?),
            "--base" => d.base = value()?,
            "--tip" => d.tip = value()?,
            "--overshoot" => {
                let m = value()?.parse().map_err(|e| format!("--overshoot: {e}"))?;
                (d.overshoot, args.overshoot) = (m, Some(m));
            }
            "--spheres" => {
                d.spheres = Some(value()?.parse().map_err(|e| format!("--spheres: {e}"))?)
            }
            "--batch" => args.batch = true,
            "--range" => args.range = Some(value()?.parse().map_err(|e| format!("--range: {e}"))?),
            "--confirm" => {
                args.confirm = value()?.parse().map_err(|e| format!("--confirm: {e}"))?
            }
            "--json" => args.json = true,
            "--per-query" => args.per_query = true,
            "--maps" => args.maps = Some(value()?.into()),
            "--no-maps" => args.maps = None,
            "--moves" => args.moves = Some(value()?.into()),
            "--no-moves" => args.moves = None,
            "--json-file" => args.json_file = Some(value()?.into()),
            "--only" => args.only = Some(value()?.split(',').map(str::to_owned).collect()),
            "--padding" => {
                args.padding = value()?.parse().map_err(|e| format!("--padding: {e}"))?;
                args.padding_set = true;
            }
            "--budget-ms" => {
                let ms: u64 = value()?.parse().map_err(|e| format!("--budget-ms: {e}"))?;
                args.budget = Duration::from_millis(ms);
            }
            other => return Err(format!("unknown argument {other}")),
        }
        if matches!(
            a.as_str(),
            "--urdf" | "--srdf" | "--package" | "--base" | "--tip" | "--spheres"
        ) {
            description_args.push(a);
        }
    }
    if !description_args.is_empty() {
        let missing: Vec<&str> = [
            ("--urdf", d.urdf.as_os_str().is_empty()),
            ("--base", d.base.is_empty()),
            ("--tip", d.tip.is_empty()),
        ]
        .iter()
        .filter(|(_, m)| *m)
        .map(|(n, _)| *n)
        .collect();
        if !missing.is_empty() {
            return Err(format!(
                "{} given without {}",
                description_args.join(", "),
                missing.join(", ")
            ));
        }
        args.description = Some(d);
    }
    if (args.description.is_some() || args.batch) && !args.queries.is_dir() {
        return Err(format!(
            "--urdf and --batch plan MotionBenchMaker folders: --queries {} is not a folder",
            args.queries.display()
        ));
    }
    Ok(args)
}

/// The planning checker, counting the states it is asked about.
struct Counting<'a> {
    checker: &'a mut RobotChecker<SphereChecker>,
    states: u64,
}

impl StateValidityChecker for Counting<'_> {
    fn is_valid(&mut self, q: &[f64]) -> bool {
        self.states += 1;
        self.checker.is_free(q)
    }

    fn is_segment_valid(&mut self, from: &[f64], to: &[f64], n: usize, _: &mut [f64]) -> bool {
        // The SIMD batch stops at its first colliding group; count what it was given.
        self.states += n.max(1) as u64;
        self.checker.edge_is_free(from, to, n)
    }
}

/// What a contender returns: reach's path, or the `rrt` crate's waypoints.
enum Output {
    Reach(Path),
    Raw(Vec<Vec<f64>>),
}

impl Output {
    fn waypoints(self) -> Vec<Vec<f64>> {
        match self {
            Output::Reach(path) => path.to_waypoints(),
            Output::Raw(w) => w,
        }
    }
}

/// Each contender's name and samples.
type Runs = Vec<(&'static str, Vec<Sample>)>;

/// Everything one call needs besides the contender.
struct Call<'a> {
    space: &'a JointSpace,
    query: &'a Query,
    seed: u64,
    /// First seed of the query: build a fresh planner inside the timed call.
    fresh: bool,
    budget: Duration,
    resolution: f64,
}

type MakePlanner = Box<dyn Fn() -> Box<dyn Planner>>;

enum Contender {
    Reach {
        make: MakePlanner,
        planner: Box<dyn Planner>,
    },
    RrtCrate,
}

impl Contender {
    fn reach(make: MakePlanner) -> Contender {
        let planner = make();
        Contender::Reach { make, planner }
    }

    /// One timed call: problem set-up and solve.
    fn run(&mut self, call: &Call<'_>, validity: &mut Counting<'_>) -> Option<Output> {
        let mut rng = ChaCha8Rng::seed_from_u64(call.seed);
        match self {
            Contender::Reach { make, planner } => {
                if call.fresh {
                    *planner = make();
                }
                let q = call.query;
                let problem =
                    Problem::new(call.space.clone(), q.start.clone(), q.goal.clone()).ok()?;
                let mut stop = Termination::time(call.budget);
                let path = planner
                    .solve(&problem, validity, &mut rng, &mut stop)
                    .ok()?;
                Some(Output::Reach(path))
            }
            Contender::RrtCrate => rrt_crate(call, validity, rng).map(Output::Raw),
        }
    }
}

/// The `rrt` crate's RRT-Connect on the same state check. It checks only the states it
/// adds, so its step is the edge resolution: every edge it returns is then checked as
/// densely as reach's. It cannot be stopped, so past the budget the check answers
/// "blocked" and the search runs out of tries.
fn rrt_crate(
    call: &Call<'_>,
    validity: &mut Counting<'_>,
    rng: ChaCha8Rng,
) -> Option<Vec<Vec<f64>>> {
    let deadline = Instant::now() + call.budget;
    let (lower, upper) = (call.space.lower(), call.space.upper());
    let rng = RefCell::new(rng);
    let sample = || -> Vec<f64> {
        let mut rng = rng.borrow_mut();
        lower
            .iter()
            .zip(upper)
            .map(|(lo, hi)| lo + rng.random::<f64>() * (hi - lo))
            .collect()
    };
    let is_free = |q: &[f64]| Instant::now() < deadline && validity.is_valid(q);
    let q = call.query;
    rrt::dual_rrt_connect(
        &q.start,
        &q.goal,
        is_free,
        sample,
        call.resolution,
        1_000_000,
    )
    .ok()
}

fn contenders(
    motion: &DiscreteMotionValidator,
    clearance: &Rc<RefCell<RobotChecker<SphereChecker>>>,
) -> Vec<(&'static str, Contender)> {
    let m = motion.clone();
    let mut list: Vec<(&'static str, Contender)> = Vec::new();
    let m1 = m.clone();
    list.push((
        "linear",
        Contender::reach(Box::new(move || {
            Box::new(LinearPlanner::new().with_motion_validator(m1.clone()))
        })),
    ));
    let m2 = m.clone();
    list.push((
        "rrt",
        Contender::reach(Box::new(move || {
            Box::new(Rrt::default().with_motion_validator(m2.clone()))
        })),
    ));
    let m3 = m.clone();
    list.push((
        "birrt",
        Contender::reach(Box::new(move || {
            Box::new(BiRrt::default().with_motion_validator(m3.clone()))
        })),
    ));
    let m4 = m.clone();
    list.push((
        "rrt-connect",
        Contender::reach(Box::new(move || {
            Box::new(RrtConnect::default().with_motion_validator(m4.clone()))
        })),
    ));
    let (m5, c) = (m.clone(), clearance.clone());
    list.push((
        "apf",
        Contender::reach(Box::new(move || {
            let c = c.clone();
            // The sphere model's distance is a lower bound on the true clearance.
            let distance = move |q: &[f64]| -> f64 {
                c.borrow_mut().distance(q).ok().flatten().unwrap_or(0.0)
            };
            let apf = PotentialField::new(PotentialFieldOptions::default(), distance)
                .expect("default options are valid")
                .with_motion_validator(m5.clone());
            Box::new(apf)
        })),
    ));
    let m6 = m;
    list.push((
        "hybrid",
        Contender::reach(Box::new(move || {
            Box::new(Hybrid::default().with_motion_validator(m6.clone()))
        })),
    ));
    list.push(("rrt-crate", Contender::RrtCrate));
    list
}

/// One call's outcome.
#[derive(Debug, Clone)]
struct Sample {
    query: usize,
    first: bool,
    ms: f64,
    states: u64,
    /// Present on success.
    path: Option<PathStats>,
}

#[derive(Debug, Clone)]
struct PathStats {
    waypoints: usize,
    length: f64,
    exec_s: f64,
    edges: usize,
    invalid_exact: usize,
    invalid_spheres: usize,
}

/// The checkers of one run: planning (padded spheres), clearance for the potential field,
/// and the two unpadded re-checks.
struct Checkers {
    planning: RobotChecker<SphereChecker>,
    clearance: Rc<RefCell<RobotChecker<SphereChecker>>>,
    exact: RobotChecker<reach_collision::ParryChecker>,
    spheres: RobotChecker<SphereChecker>,
}

impl Checkers {
    fn new(file: &QueryFile, padding: f64) -> Result<Checkers, String> {
        let e = |e: reach_collision::CollisionError| e.to_string();
        Ok(Checkers {
            planning: sphere_checker(&file.scene, padding).map_err(e)?,
            clearance: Rc::new(RefCell::new(
                sphere_checker(&file.scene, padding).map_err(e)?,
            )),
            exact: parry_checker(&file.scene).map_err(e)?,
            spheres: sphere_checker(&file.scene, 0.0).map_err(e)?,
        })
    }

    fn ignore(&mut self, query: &Query, ignored: bool) -> Result<(), String> {
        let e = |e: reach_collision::CollisionError| e.to_string();
        set_ignored(&mut self.planning, query, ignored).map_err(e)?;
        set_ignored(&mut *self.clearance.borrow_mut(), query, ignored).map_err(e)?;
        set_ignored(&mut self.exact, query, ignored).map_err(e)?;
        set_ignored(&mut self.spheres, query, ignored).map_err(e)
    }

    fn path_stats(&mut self, waypoints: &[Vec<f64>]) -> PathStats {
        let length = waypoints.windows(2).map(|w| l2(&w[0], &w[1])).sum();
        let exec_s = Path::from_waypoints(waypoints)
            .and_then(|p| Trajectory::new(&p, &PANDA_VELOCITY, &PANDA_ACCELERATION))
            .map_or(f64::NAN, |t| t.duration());
        PathStats {
            waypoints: waypoints.len(),
            length,
            exec_s,
            edges: waypoints.len().saturating_sub(1),
            invalid_exact: invalid_edges(waypoints, |q| self.exact.is_free(q)),
            invalid_spheres: invalid_edges(waypoints, |q| self.spheres.is_free(q)),
        }
    }
}

/// Every seed of every query for one contender.
fn run_contender(
    contender: &mut Contender,
    file: &QueryFile,
    checkers: &mut Checkers,
    args: &Args,
) -> Result<Vec<Sample>, String> {
    let space =
        JointSpace::new(file.lower.clone(), file.upper.clone()).map_err(|e| e.to_string())?;
    let resolution = 1.0 / file.states_per_rad;
    let mut samples = Vec::new();
    for (qi, query) in file.queries.iter().enumerate() {
        checkers.ignore(query, true)?;
        for seed in 0..args.seeds {
            let call = Call {
                space: &space,
                query,
                seed,
                fresh: seed == 0,
                budget: args.budget,
                resolution,
            };
            let mut validity = Counting {
                checker: &mut checkers.planning,
                states: 0,
            };
            let t0 = Instant::now();
            let out = contender.run(&call, &mut validity);
            let ms = t0.elapsed().as_secs_f64() * 1e3;
            let states = validity.states;
            let path = out.map(|o| checkers.path_stats(&o.waypoints()));
            samples.push(Sample {
                query: qi,
                first: seed == 0,
                ms,
                states,
                path,
            });
        }
        checkers.ignore(query, false)?;
    }
    Ok(samples)
}

/// The summary of one contender, as in the JSON.
fn summarise(name: &str, samples: &[Sample], file: &QueryFile) -> serde_json::Value {
    let hard = |s: &&Sample| file.queries[s.query].hard;
    let ms = |it: &mut dyn Iterator<Item = &Sample>| it.map(|s| s.ms).collect::<Vec<_>>();
    let rate = |it: &mut dyn Iterator<Item = &Sample>| {
        let (mut n, mut ok) = (0, 0);
        for s in it {
            n += 1;
            ok += usize::from(s.path.is_some());
        }
        ok as f64 / n.max(1) as f64
    };
    let solved: Vec<&PathStats> = samples.iter().filter_map(|s| s.path.as_ref()).collect();
    let of = |f: fn(&PathStats) -> f64| solved.iter().map(|p| f(p)).collect::<Vec<_>>();
    let all_ms = ms(&mut samples.iter());
    let hard_ms = ms(&mut samples.iter().filter(hard));
    let first_ms = ms(&mut samples.iter().filter(|s| s.first));
    let repeat_ms = ms(&mut samples.iter().filter(|s| !s.first));
    let sum = |f: fn(&PathStats) -> usize| solved.iter().map(|p| f(p)).sum::<usize>();
    json!({
        "name": name,
        "success_rate": rate(&mut samples.iter()),
        "median_plan_ms": median(&all_ms),
        "p95_plan_ms": quantile(&all_ms, 0.95),
        "median_exec_s": median(&of(|p| p.exec_s)),
        "median_path_length_rad": median(&of(|p| p.length)),
        "hard_median_plan_ms": median(&hard_ms),
        "hard_success_rate": rate(&mut samples.iter().filter(hard)),
        "hard_p95_plan_ms": quantile(&hard_ms, 0.95),
        "easy_median_plan_ms": median(&ms(&mut samples.iter().filter(|s| !hard(s)))),
        "first_call_median_ms": median(&first_ms),
        "repeat_median_ms": median(&repeat_ms),
        "mean_plan_s": mean(&all_ms) / 1e3,
        "mean_exec_s": mean(&of(|p| p.exec_s)),
        "median_waypoints": median(&of(|p| p.waypoints as f64)),
        "median_states_checked": median(&samples.iter().map(|s| s.states as f64).collect::<Vec<_>>()),
        "edges": sum(|p| p.edges),
        "invalid_edges_exact": sum(|p| p.invalid_exact),
        "invalid_edges_spheres": sum(|p| p.invalid_spheres),
    })
}

fn per_query_table(name: &str, samples: &[Sample], file: &QueryFile) {
    println!("\n{name}, per query (medians over seeds):");
    println!(
        "{:<38} {:>5} {:>8} {:>9} {:>9} {:>8} {:>7}",
        "query", "hard", "success", "plan ms", "first ms", "exec s", "states"
    );
    for (qi, q) in file.queries.iter().enumerate() {
        let mine: Vec<&Sample> = samples.iter().filter(|s| s.query == qi).collect();
        let ok = mine.iter().filter(|s| s.path.is_some()).count();
        let ms: Vec<f64> = mine.iter().map(|s| s.ms).collect();
        let first = mine.iter().find(|s| s.first).map_or(f64::NAN, |s| s.ms);
        let exec: Vec<f64> = mine
            .iter()
            .filter_map(|s| s.path.as_ref())
            .map(|p| p.exec_s)
            .collect();
        let states: Vec<f64> = mine.iter().map(|s| s.states as f64).collect();
        println!(
            "{:<38} {:>5} {:>7.0}% {:>9.4} {:>9.4} {:>8.3} {:>7.0}",
            q.name,
            if q.hard { "yes" } else { "" },
            100.0 * ok as f64 / mine.len().max(1) as f64,
            median(&ms),
            first,
            median(&exec),
            median(&states)
        );
    }
}

fn print_table(rows: &[serde_json::Value]) {
    println!(
        "\n{:<12} {:>8} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8} {:>9} {:>7}",
        "planner",
        "success",
        "hard ok",
        "median ms",
        "p95 ms",
        "hard ms",
        "first ms",
        "repeat ms",
        "exec s",
        "len rad",
        "bad edges",
        "states"
    );
    for r in rows {
        let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        println!(
            "{:<12} {:>7.1}% {:>7.1}% {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>8.3} {:>8.3} {:>4}/{:<4} {:>7.0}",
            r["name"].as_str().unwrap_or("?"),
            100.0 * f("success_rate"),
            100.0 * f("hard_success_rate"),
            f("median_plan_ms"),
            f("p95_plan_ms"),
            f("hard_median_plan_ms"),
            f("first_call_median_ms"),
            f("repeat_median_ms"),
            f("median_exec_s"),
            f("median_path_length_rad"),
            r["invalid_edges_exact"],
            r["invalid_edges_spheres"],
            f("median_states_checked"),
        );
    }
    println!("(bad edges: invalid when re-checked at 0.005 rad, exact parry / unpadded spheres)");
}

fn table3(rows: &[serde_json::Value]) -> Vec<serde_json::Value> {
    SEED_TABLE3
        .iter()
        .filter_map(|(label, name, seed)| {
            let r = rows.iter().find(|r| r["name"] == *name)?;
            let (plan, exec) = (r["mean_plan_s"].as_f64()?, r["mean_exec_s"].as_f64()?);
            Some(json!({
                "algorithm": label, "planner": name,
                "seed_plan_s": seed[0], "seed_exec_s": seed[1], "seed_total_s": seed[2],
                "plan_s": plan, "exec_s": exec, "total_s": plan + exec,
            }))
        })
        .collect()
}

fn print_table3(rows: &[serde_json::Value]) {
    println!("\nThe seed's Table 3 (mean seconds per move) beside reach's:");
    println!(
        "{:<14} {:>10} {:>10} {:>10}   {:>12} {:>10} {:>10}",
        "algorithm",
        "seed plan",
        "seed exec",
        "seed total",
        "reach plan",
        "reach exec",
        "reach total"
    );
    for r in rows {
        let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        println!(
            "{:<14} {:>10.2} {:>10.2} {:>10.2}   {:>12.6} {:>10.3} {:>10.3}",
            r["algorithm"].as_str().unwrap_or("?"),
            f("seed_plan_s"),
            f("seed_exec_s"),
            f("seed_total_s"),
            f("plan_s"),
            f("exec_s"),
            f("total_s")
        );
    }
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

/// Every selected contender on every query of `file`.
fn run_file(file: &QueryFile, args: &Args) -> Result<Runs, String> {
    let mut checkers = Checkers::new(file, args.padding)?;
    let motion =
        DiscreteMotionValidator::new(1.0 / file.states_per_rad).map_err(|e| e.to_string())?;
    let mut all = Vec::new();
    for (name, mut contender) in contenders(&motion, &checkers.clearance) {
        if args
            .only
            .as_ref()
            .is_some_and(|o| !o.iter().any(|n| n == name))
        {
            continue;
        }
        all.push((
            name,
            run_contender(&mut contender, file, &mut checkers, args)?,
        ));
    }
    Ok(all)
}

/// The course maps, each in its own scene, as one list of queries and samples.
fn run_maps(
    dir: &std::path::Path,
    like: &QueryFile,
    args: &Args,
) -> Result<(QueryFile, Runs), String> {
    let mut merged: Runs = Vec::new();
    let mut queries = Vec::new();
    for (scene, query) in read_maps(dir)? {
        let file = QueryFile {
            scene,
            queries: vec![query.clone()],
            ..like.clone()
        };
        for (name, samples) in run_file(&file, args)? {
            let shifted = samples.into_iter().map(|s| Sample {
                query: queries.len(),
                ..s
            });
            match merged.iter_mut().find(|(n, _)| *n == name) {
                Some((_, list)) => list.extend(shifted),
                None => merged.push((name, shifted.collect())),
            }
        }
        queries.push(query);
    }
    let file = QueryFile {
        queries,
        ..like.clone()
    };
    Ok((file, merged))
}

fn summaries(all: &Runs, file: &QueryFile) -> Vec<serde_json::Value> {
    all.iter()
        .map(|(name, samples)| summarise(name, samples, file))
        .collect()
}

/// The MotionBenchMaker mode: a folder of one-scene query files.
fn run_folder(args: &Args) -> Result<(), String> {
    let mut files = read_folder(&args.queries)?;
    if let Some(keep) = &args.families {
        files.retain(|(_, f)| keep.contains(&f.family));
    }
    if let Some(n) = args.problems {
        let mut seen: std::collections::BTreeMap<String, usize> = Default::default();
        files.retain(|(_, f)| {
            let count = seen.entry(f.family.clone()).or_default();
            *count += 1;
            *count <= n
        });
    }
    let opts = mbm::MbmOptions {
        seeds: if args.seeds_set { args.seeds } else { 10 },
        padding: if args.padding_set { args.padding } else { 0.0 },
        limits: args.limits.clone(),
        budget: args.budget,
        shortcut_attempts: args.shortcuts,
        range: Some(args.range.unwrap_or(mbm::DEFAULT_RANGE)),
        confirm_radius: args.confirm,
    };
    let robot = match &args.description {
        Some(d) => reach_bench_planning::robot::Robot::from_description(d, opts.padding)?,
        None => reach_bench_planning::robot::Robot::built_in(
            opts.padding,
            args.overshoot.unwrap_or(mbm::BUILT_IN_OVERSHOOT),
        )?,
    };
    let load_before = load();
    let samples = mbm::run(&files, &opts, &robot)?;
    let batch = match args.batch {
        true => Some(mbm::run_batch(&files, &opts, &robot)?),
        false => None,
    };
    let mut families: Vec<String> = files.iter().map(|(_, f)| f.family.clone()).collect();
    families.dedup();
    let rows: Vec<(String, serde_json::Value)> = families
        .iter()
        .map(|fam| {
            let row = mbm::summary(&samples, |p| files[p].1.family == *fam);
            (fam.clone(), row)
        })
        .chain(std::iter::once((
            "all".to_owned(),
            mbm::summary(&samples, |_| true),
        )))
        .collect();
    let all = rows.last().map(|(_, r)| r.clone()).unwrap_or_default();
    let limits = match &opts.limits {
        Some(k) => format!("the files' joint_limits.{k}_lower/{k}_upper"),
        None => "the robot's own joint limits (the chain's)".into(),
    };
    let robot = format!(
        "{}; re-checked at 0.005 rad; planning check: {}",
        robot.label(),
        match opts.confirm_radius > 0.0 {
            true => format!(
                "the spheres; within {} rad of a start or goal they reject, states they reject \
                 checked by parry on the exact geometry (--confirm; 0 for spheres only)",
                opts.confirm_radius
            ),
            false => "the spheres only".to_owned(),
        }
    );
    let family_json: serde_json::Map<String, serde_json::Value> = rows
        .iter()
        .filter(|(f, _)| f != "all")
        .map(|(f, r)| {
            let n = files.iter().filter(|(_, x)| x.family == *f).count();
            (
                f.clone(),
                json!({"queries": n, "planners": [r], "vamp": mbm::vamp_row(f)}),
            )
        })
        .collect();
    let states = files.first().map_or(32.0, |(_, f)| f.states_per_rad);
    let out = json!({
        "queries": files.len(),
        "seeds": opts.seeds,
        "robot": robot,
        "sampling": mbm::sampling_text(),
        "padding_m": opts.padding,
        "limits": limits,
        "states_per_rad": states,
        "dense_resolution_rad": mbm::DENSE_RESOLUTION,
        "budget_ms": opts.budget.as_secs_f64() * 1e3,
        "load_before": load_before,
        "load_after": load(),
        "planners": [all],
        "families": family_json,
        "vamp": mbm::vamp_row("all"),
        "vamp_published_ms": {"median": mbm::VAMP_PUBLISHED_MS[0], "mean": mbm::VAMP_PUBLISHED_MS[1], "p95": mbm::VAMP_PUBLISHED_MS[2]},
    });
    let mut out = out;
    if let Some(b) = &batch {
        out["batch_wall_s"] = json!(median(&b.walls_s));
        out["batch"] = json!({
            "wall_s": median(&b.walls_s), "walls_s": b.walls_s, "problems": files.len(),
            "setup_s": b.setup_s, "plans": b.plans, "solved": b.solved,
            "threads": b.threads, "edges": b.edges, "invalid_edges_exact": b.invalid_exact,
        });
    }
    if let Some(path) = &args.json_file {
        std::fs::write(path, format!("{out}\n")).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if args.json {
        println!("{out}");
        return Ok(());
    }
    println!(
        "{} problems, {} seeds each, rrt-connect ({}), one thread; edges at {states} states/rad, straight lines and simplified paths densely at {} rad",
        files.len(),
        opts.seeds,
        mbm::sampling_text(),
        mbm::DENSE_RESOLUTION
    );
    println!("robot: {robot}");
    println!("limits: {limits}");
    println!(
        "load (1, 5, 15 min): before {load_before}, after {}",
        load()
    );
    mbm::print_table(&rows);
    if let Some(b) = &batch {
        println!(
            "batch (solve_batch_each, {} threads): all {} problems in {:.4} s wall (median of {} \
             batches, one per seed; {:.3} s to build the checkers before), {}/{} plans solved, \
             {} of {} edges invalid under parry at 0.005 rad",
            b.threads,
            files.len(),
            median(&b.walls_s),
            b.walls_s.len(),
            b.setup_s,
            b.solved,
            b.plans,
            b.invalid_exact,
            b.edges
        );
    }
    Ok(())
}

fn main() -> Result<(), String> {
    let args = parse_args()?;
    if args.queries.is_dir() {
        return run_folder(&args);
    }
    let file = QueryFile::read(&args.queries)?;
    let load_before = load();
    let all = run_file(&file, &args)?;
    let rows = summaries(&all, &file);
    let maps = match &args.maps {
        Some(dir) => Some(run_maps(dir, &file, &args)?),
        None => None,
    };
    let map_rows = maps.as_ref().map(|(f, all)| summaries(all, f));
    let moves = match &args.moves {
        Some(path) => {
            let moves = QueryFile::read(path)?;
            let all = run_file(&moves, &args)?;
            Some((moves, all))
        }
        None => None,
    };
    let move_rows = moves.as_ref().map(|(f, all)| summaries(all, f));
    let t3 = table3(&rows);
    let spheres = sphere_checker(&file.scene, args.padding)
        .map_err(|e| e.to_string())?
        .backend()
        .sphere_count();
    let robot = format!(
        "reach's Panda geometry (Franka's capsules, open fingers, camera), sphere model of \
         {spheres} spheres (1 cm overshoot), padding {} m; re-check: parry on the same \
         primitives unpadded, and the unpadded sphere model",
        args.padding
    );
    let out = json!({
            "queries": file.queries.len(),
            "hard_queries": file.queries.iter().filter(|q| q.hard).count(),
            "seeds": args.seeds,
            "robot": robot,
            "padding_m": args.padding,
            "states_per_rad": file.states_per_rad,
            "budget_ms": args.budget.as_secs_f64() * 1e3,
            "load_before": load_before,
            "load_after": load(),
            "planners": rows,
            "table3": t3,
            "maps": map_rows.as_ref().map(|rows| json!({
                "queries": maps.as_ref().map_or(0, |(f, _)| f.queries.len()),
                "planners": rows,
            })),
            "stacking_moves": move_rows.as_ref().map(|rows| json!({
                "queries": moves.as_ref().map_or(0, |(f, _)| f.queries.len()),
                "hard_queries": moves.as_ref().map_or(0, |(f, _)| f.queries.iter().filter(|q| q.hard).count()),
                "planners": rows,
            })),
    });
    if let Some(path) = &args.json_file {
        std::fs::write(path, format!("{out}\n")).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    if args.json {
        println!("{out}");
        return Ok(());
    }
    println!(
        "{} queries ({} hard), {} seeds each, edges at {} states/rad, budget {:?} per call",
        file.queries.len(),
        file.queries.iter().filter(|q| q.hard).count(),
        args.seeds,
        file.states_per_rad,
        args.budget
    );
    println!("robot: {robot}");
    println!(
        "load (1, 5, 15 min): before {load_before}, after {}",
        load()
    );
    print_table(&rows);
    print_table3(&t3);
    if let (Some((map_file, map_all)), Some(map_rows)) = (&maps, &map_rows) {
        println!(
            "\nThe course maps ({} reconstructions, straight line blocked in each):",
            map_file.queries.len()
        );
        print_table(map_rows);
        if args.per_query {
            map_all
                .iter()
                .for_each(|(n, s)| per_query_table(n, s, map_file));
        }
    }
    if let (Some((move_file, move_all)), Some(move_rows)) = (&moves, &move_rows) {
        println!(
            "\nThe stacking task's own moves ({} joint-space moves of one match, {} hard):",
            move_file.queries.len(),
            move_file.queries.iter().filter(|q| q.hard).count()
        );
        print_table(move_rows);
        if args.per_query {
            move_all
                .iter()
                .for_each(|(n, s)| per_query_table(n, s, move_file));
        }
    }
    if args.per_query {
        for (name, samples) in &all {
            per_query_table(name, samples, &file);
        }
    }
    Ok(())
}
