//! MotionBenchMaker (MBM) folders: one scene per file, RRT-Connect per problem and seed,
//! summaries per family and overall in VAMP's terms, VAMP's own figures beside them.
//!
//! Each call is timed whole (problem set-up, solve, and the dense check of a straight-line
//! answer: VAMP's 32 states per radian pass 48 MBM lines that a dense check rejects, so a
//! line counts only if it is free at [`DENSE_RESOLUTION`]; if not, trees are grown at the
//! coarse resolution, and then at the dense one if their path fails the dense check; see
//! [`MbmPlanner`]). Simplification (vertex reduction and shortcuts, then a dense check of the
//! result; if that fails, the dense check of the raw tree path, and a dense solve if that
//! fails too) is timed apart, so every final path is free at [`DENSE_RESOLUTION`] under the
//! planning spheres. Every final path is re-checked at 0.005 rad by parry on the robot's
//! geometry, unpadded. The batch ([`run_batch`]) runs [`MbmPlanner::verified`], which checks
//! every path densely inside the timed solve.

use crate::robot::Robot;
use crate::{QueryFile, invalid_edges, l2, mean, median, quantile};
use rand::SeedableRng;
use reach_collision::{ParryChecker, RobotChecker, SphereChecker};
use reach_planning::{
    BatchBudget, DiscreteMotionValidator, JointSpace, LineBias, Path, Planner, Problem, RrtConnect,
    RrtConnectOptions, Simplifier, StateValidityChecker, Termination, solve_batch_each,
};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

/// RRT-Connect's range in the MBM runs (rad). On 30 problems per family x 4 seeds (built-in
/// model), ranges 0.5 / 0.75 / 1 / 1.5 / 2.6 (a fifth of the extent, the library's default)
/// / 4 gave overall medians 0.189 / 0.174 / 0.161 / 0.167 / 0.212 / 0.266 ms and `cage`
/// medians 1.74 / 2.37 / 1.70 / 2.58 / 16.9 / 24.1 ms.
pub const DEFAULT_RANGE: f64 = 1.0;

/// Radius (rad) around the start and goal of the exact confirmation by default
/// ([`PlanningChecker`]). With samples near the start-goal line, many blocked steps end near
/// a goal the spheres reject, and nearly every one is truly blocked: at 0.3 rad the MBM median
/// was 3 to 5 % shorter than at 0.5 (two interleaved runs of each, 2026-12-22), every problem
/// still solved, with the built-in model and from the description files alike.
pub const DEFAULT_CONFIRM_RADIUS: f64 = 0.3;

/// Shortest length (rad) a random shortcut must save to be checked
/// ([`Simplifier::with_min_gain`]). On all 699 problems x 3 seeds, minimum gains 0 / 0.005 /
/// 0.02 / 0.05 / 0.1 gave simplification medians 0.36 / 0.32 / 0.30 / 0.28 / 0.27 ms and
/// simplified lengths 5.11 / 5.07 / 5.05 / 5.08 / 5.08 rad: the tiny shortcuts cost a full
/// edge check each and add two waypoints, for nothing.
pub const SHORTCUT_MIN_GAIN: f64 = 0.05;

/// Resolution (rad) of the dense edge check of straight lines and simplified paths.
pub const DENSE_RESOLUTION: f64 = 0.005;

/// The overshoot (m) of the built-in MBM Panda's spheres in the MBM runs: spheres that hug
/// the primitives tighter leave the cage's passages wider. On all 699 problems x 4 seeds,
/// overshoots 0.01 / 0.005 / 0.003 / 0.002 (121 / 243 / 337 / 342 spheres) gave `cage`
/// medians 1.16 / 0.96 / 0.87 / 0.92 ms and overall p95s 2.1 / 1.8 / 1.7 / 1.8 ms, the
/// overall median unchanged (0.10 ms).
pub const BUILT_IN_OVERSHOOT: f64 = 0.003;

/// VAMP 0.6.4 RRT-Connect on this kind of machine (`shared/planning/mbm/README.md`): family,
/// success, then (median, p95) ms of cold wall, cold own, warm wall, warm own.
pub const VAMP_HERE: [(&str, f64, [[f64; 2]; 4]); 8] = [
    (
        "bookshelf_small",
        0.999,
        [
            [0.113, 0.619],
            [0.065, 0.528],
            [0.082, 0.580],
            [0.049, 0.528],
        ],
    ),
    (
        "bookshelf_tall",
        1.0,
        [
            [0.103, 0.359],
            [0.056, 0.303],
            [0.082, 0.343],
            [0.044, 0.254],
        ],
    ),
    (
        "bookshelf_thin",
        1.0,
        [
            [0.125, 0.307],
            [0.068, 0.249],
            [0.090, 0.286],
            [0.053, 0.227],
        ],
    ),
    (
        "box",
        1.0,
        [
            [0.206, 0.520],
            [0.124, 0.350],
            [0.160, 0.385],
            [0.115, 0.326],
        ],
    ),
    (
        "cage",
        1.0,
        [
            [0.543, 2.176],
            [0.498, 2.109],
            [0.506, 2.046],
            [0.465, 2.006],
        ],
    ),
    (
        "table_pick",
        1.0,
        [
            [0.073, 0.154],
            [0.035, 0.090],
            [0.076, 0.252],
            [0.034, 0.100],
        ],
    ),
    (
        "table_under_pick",
        1.0,
        [
            [0.104, 0.212],
            [0.063, 0.153],
            [0.094, 0.229],
            [0.059, 0.166],
        ],
    ),
    (
        "all",
        6989.0 / 6990.0,
        [
            [0.121, 0.890],
            [0.072, 0.824],
            [0.104, 0.847],
            [0.062, 0.780],
        ],
    ),
];

/// VAMP's published figures for this set (Ryzen 9 7950X, one core, its own timer): median,
/// mean and p95 in ms.
pub const VAMP_PUBLISHED_MS: [f64; 3] = [0.035, 0.076, 0.343];

/// What one MBM run uses.
#[derive(Debug, Clone)]
pub struct MbmOptions {
    /// Seeds per problem.
    pub seeds: u64,
    /// Sphere padding of the planning checker (m).
    pub padding: f64,
    /// `joint_limits` key (`vamp` reads `vamp_lower` / `vamp_upper`); `None`: the robot's.
    pub limits: Option<String>,
    /// Time budget of one solve.
    pub budget: Duration,
    /// Random shortcut attempts after the vertex reduction.
    pub shortcut_attempts: usize,
    /// RRT-Connect's range (`None`: its default, a fifth of the space's extent).
    pub range: Option<f64>,
    /// States within this distance (rad) of a start or goal the spheres reject that the spheres
    /// also reject get the exact
    /// check ([`PlanningChecker`]); 0: spheres only.
    pub confirm_radius: f64,
}

/// One solve of one problem.
#[derive(Debug, Clone)]
pub struct Sample {
    /// Index of the problem in the folder.
    pub problem: usize,
    /// Whole solve (ms).
    pub plan_ms: f64,
    /// Simplification and its dense check (ms).
    pub simplify_ms: f64,
    /// Whether a path came back.
    pub solved: bool,
    /// Whether the coarse straight line failed the dense check and the problem was solved
    /// again densely.
    pub dense_retry: bool,
    /// Joint-space length before and after simplification (rad).
    pub length: [f64; 2],
    /// Edges of the final path.
    pub edges: usize,
    /// Edges not free at 0.005 rad under parry.
    pub invalid_exact: usize,
    /// Why the solve failed (empty on success).
    pub error: String,
    /// States the solve handed to the checker (an edge's states all count, though the
    /// SIMD check stops at its first colliding group of eight).
    pub states: u64,
    /// Checker calls of the solve (states and edges).
    pub checks: u64,
}

/// The planning checker, counting what it is asked.
struct Counting<'a> {
    checker: &'a mut PlanningChecker,
    states: u64,
    calls: u64,
}

impl StateValidityChecker for Counting<'_> {
    fn is_valid(&mut self, q: &[f64]) -> bool {
        self.states += 1;
        self.calls += 1;
        self.checker.is_valid(q)
    }

    fn is_segment_valid(&mut self, from: &[f64], to: &[f64], n: usize, _: &mut [f64]) -> bool {
        self.states += n.max(1) as u64;
        self.calls += 1;
        self.checker.is_segment_valid(from, to, n, &mut [])
    }
}

/// Step (rad) along each joint at which [`PlanningChecker::set_ends`] probes an end's
/// neighbourhood.
const PROBE_STEP: f64 = 0.05;

/// The planning check: the sphere model, and where it calls a state within `radius` (rad)
/// of the start or the goal in collision, the exact geometry, around those of the two that
/// the spheres reject or hem in (around an end they accept with room about it, the states
/// they reject are nearly all truly blocked, and an exact check each only confirmed that:
/// 20 % of the run's time). The spheres cover the robot with up to a
/// centimetre to spare, so goals that touch obstacles (MBM's grasps; VAMP's own spheres are
/// not conservative) are in collision for them; the exact check accepts only states free
/// of the exact geometry, so every state it accepts is free, and only the goal's
/// neighbourhoods pay for it.
pub struct PlanningChecker {
    spheres: RobotChecker<SphereChecker>,
    exact: Option<RobotChecker<ParryChecker>>,
    /// The start and goal (those the spheres reject), flat.
    ends: Vec<f64>,
    radius: f64,
    q: Vec<f64>,
    /// States the exact check accepted after the spheres rejected them.
    pub confirmed: u64,
}

impl PlanningChecker {
    /// Spheres only (`exact` `None` or `radius` 0), or confirmed by `exact` within
    /// `radius` of the start or goal.
    pub fn new(
        spheres: RobotChecker<SphereChecker>,
        exact: Option<RobotChecker<ParryChecker>>,
        radius: f64,
    ) -> PlanningChecker {
        PlanningChecker {
            exact: exact.filter(|_| radius > 0.0),
            spheres,
            ends: Vec::new(),
            radius,
            q: Vec::new(),
            confirmed: 0,
        }
    }

    /// The start and goal whose neighbourhoods get the exact check: of the two, those the
    /// spheres reject, or accept but hem in ([`PlanningChecker::hemmed_in`]). An end the
    /// spheres accept with room around it needs no rescue near it, and states near it that
    /// the spheres reject would mostly cost an exact check only to fail it.
    pub fn set_ends(&mut self, start: &[f64], goal: &[f64]) {
        self.ends.clear();
        for end in [start, goal] {
            if self.exact.is_some() && (!self.spheres.is_free(end) || self.hemmed_in(end)) {
                self.ends.extend_from_slice(end);
            }
        }
    }

    /// Whether the spheres reject at least a third of the states [`PROBE_STEP`] from `end`
    /// along each joint, both ways: an end their overshoot hems in, which a tree grown
    /// from it may not leave (MBM's `table_pick_056` with spheres fitted to the URDF's
    /// meshes: 5 of its 14 blocked, unsolved without the exact check; 102 of the 1386
    /// ends the built-in spheres accept have 5 or more).
    fn hemmed_in(&mut self, end: &[f64]) -> bool {
        self.q.clear();
        self.q.extend_from_slice(end);
        let mut blocked = 0;
        for (i, &value) in end.iter().enumerate() {
            for step in [-PROBE_STEP, PROBE_STEP] {
                self.q[i] = value + step;
                blocked += usize::from(!self.spheres.is_free(&self.q));
            }
            self.q[i] = value;
        }
        3 * blocked >= 2 * end.len()
    }

    fn near(&self, q: &[f64]) -> bool {
        self.exact.is_some()
            && !q.is_empty()
            && self
                .ends
                .chunks_exact(q.len())
                .any(|e| l2(q, e) <= self.radius)
    }

    fn state_free(&mut self, q: &[f64]) -> bool {
        if self.spheres.is_free(q) {
            return true;
        }
        if !self.near(q) {
            return false;
        }
        let free = self.exact.as_mut().is_some_and(|exact| exact.is_free(q));
        self.confirmed += u64::from(free);
        free
    }
}

impl StateValidityChecker for PlanningChecker {
    fn is_valid(&mut self, q: &[f64]) -> bool {
        self.state_free(q)
    }

    fn is_segment_valid(&mut self, from: &[f64], to: &[f64], n: usize, _: &mut [f64]) -> bool {
        if self.spheres.edge_is_free(from, to, n) {
            return true;
        }
        if !(self.near(from) || self.near(to)) {
            return false;
        }
        // State by state, so the exact check sees the states the spheres reject.
        let mut q = std::mem::take(&mut self.q);
        q.resize(from.len(), 0.0);
        let n = n.max(1);
        let free = reach_planning::BisectionOrder::new(n).all(|k| {
            let t = k as f64 / n as f64;
            for ((o, a), b) in q.iter_mut().zip(from).zip(to) {
                *o = a + t * (b - a);
            }
            self.state_free(&q)
        });
        self.q = q;
        free
    }
}

/// The runs' line bias: [`LineBias::default`], or none (uniform samples) with
/// `MBM_NO_LINE_BIAS` set.
pub fn line_bias() -> Option<LineBias> {
    match std::env::var_os("MBM_NO_LINE_BIAS") {
        Some(_) => None,
        None => Some(LineBias::default()),
    }
}

/// How the runs sample, for the output's header and its JSON `sampling`.
pub fn sampling_text() -> String {
    match line_bias() {
        Some(b) => format!(
            "{:.0} % of samples within {} rad a joint of the start-goal line, the rest uniform",
            b.probability * 100.0,
            b.spread
        ),
        None => "uniform samples".into(),
    }
}

/// The planner of the MBM runs: RRT-Connect with edges at VAMP's resolution, whose
/// straight-line answer counts only if it is also free at [`DENSE_RESOLUTION`] (VAMP's 32
/// states per radian pass 48 MBM lines that a dense check rejects); if it is not, trees are
/// grown at the coarse resolution without the line, and if their path is not free at the
/// dense resolution either, the problem is solved again with every edge at that resolution.
#[derive(Debug, Clone)]
pub struct MbmPlanner {
    coarse: RrtConnect,
    /// The coarse planner without the straight-line try.
    trees: RrtConnect,
    dense: RrtConnect,
    coarse_motion: DiscreteMotionValidator,
    /// Whether the last solve needed the dense retry.
    dense_retry: bool,
    /// Whether every edge of the last path was checked at [`DENSE_RESOLUTION`] (or grown at
    /// it), so the simplification need not check those edges again.
    dense_verified: bool,
    simplifier: Simplifier,
    scratch: Vec<f64>,
    /// Check every returned path densely ([`MbmPlanner::verified`]).
    verify: bool,
}

impl MbmPlanner {
    /// The planner for files at `states_per_rad`.
    ///
    /// # Errors
    /// A resolution the validator rejects.
    pub fn new(states_per_rad: f64, range: Option<f64>) -> Result<MbmPlanner, String> {
        let mut options = RrtConnectOptions {
            simplify: false,
            range,
            line_bias: line_bias(),
            ..Default::default()
        };
        if std::env::var_os("MBM_NO_DD").is_some() {
            options.dynamic_domain = None;
        }
        if std::env::var_os("MBM_NO_BALANCE").is_some() {
            options.balance = false;
        }
        let e = |e: reach_planning::PlanError| e.to_string();
        let coarse_motion = DiscreteMotionValidator::new(1.0 / states_per_rad).map_err(e)?;
        let dense_motion = DiscreteMotionValidator::new(DENSE_RESOLUTION).map_err(e)?;
        Ok(MbmPlanner {
            coarse: RrtConnect::new(options)
                .map_err(e)?
                .with_motion_validator(coarse_motion.clone()),
            trees: RrtConnect::new(RrtConnectOptions {
                try_direct: false,
                ..options
            })
            .map_err(e)?
            .with_motion_validator(coarse_motion.clone()),
            dense: RrtConnect::new(options)
                .map_err(e)?
                .with_motion_validator(dense_motion),
            coarse_motion,
            dense_retry: false,
            dense_verified: false,
            simplifier: Simplifier::new().with_min_gain(SHORTCUT_MIN_GAIN),
            scratch: Vec::new(),
            verify: false,
        })
    }

    /// The same planner, checking every path it returns at [`DENSE_RESOLUTION`] (not only
    /// straight lines), falling back to trees grown at that resolution: what the batch
    /// runs, whose paths are not simplified afterwards. A tree's path comes back with its
    /// vertices reduced ([`Simplifier::reduce_vertices`]) when that shorter path is densely
    /// free, which costs less to check than the tree's own.
    pub fn verified(self) -> MbmPlanner {
        MbmPlanner {
            verify: true,
            ..self
        }
    }

    /// `path` if every edge is free at [`DENSE_RESOLUTION`], else a path solved with every
    /// edge at that resolution.
    ///
    /// # Errors
    /// The dense solve's failure.
    pub fn densely_valid(
        &mut self,
        path: Path,
        problem: &Problem,
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn rand::Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, reach_planning::PlanError> {
        if dense_free(validity, &path, &mut self.scratch) {
            return Ok(path);
        }
        self.dense_retry = true;
        self.dense.solve(problem, validity, rng, stop)
    }
}

impl Planner for MbmPlanner {
    fn name(&self) -> &'static str {
        "rrt-connect"
    }

    fn solve(
        &mut self,
        problem: &Problem,
        validity: &mut dyn StateValidityChecker,
        rng: &mut dyn rand::Rng,
        stop: &mut Termination<'_>,
    ) -> Result<Path, reach_planning::PlanError> {
        self.dense_retry = false;
        // Every path below is densely checked or densely grown, but a coarse tree's path
        // when not verifying.
        self.dense_verified = true;
        let path = self.coarse.solve(problem, validity, rng, stop)?;
        if path.len() > 2 {
            self.dense_verified = self.verify;
            if !self.verify {
                return Ok(path);
            }
            // The tree's path with its detours cut (a few coarse edge checks) is shorter to
            // check densely; if the shorter one fails, the tree's own path is tried.
            let mut reduced = path.clone();
            let space = problem.space();
            let motion = &mut self.coarse_motion;
            self.simplifier
                .reduce_vertices(&mut reduced, space, validity, motion);
            if reduced.len() < path.len() && dense_free(validity, &reduced, &mut self.scratch) {
                return Ok(reduced);
            }
            return self.densely_valid(path, problem, validity, rng, stop);
        }
        if dense_free(validity, &path, &mut self.scratch) {
            return Ok(path);
        }
        self.dense_retry = true;
        let path = self.trees.solve(problem, validity, rng, stop)?;
        if dense_free(validity, &path, &mut self.scratch) {
            return Ok(path);
        }
        let path = self.dense.solve(problem, validity, rng, stop)?;
        match dense_free(validity, &path, &mut self.scratch) {
            true => Ok(path),
            false => Err(reach_planning::PlanError::NoPath),
        }
    }
}

/// Whether every edge of `path` is free at [`DENSE_RESOLUTION`] under `checker`.
fn dense_free(checker: &mut dyn StateValidityChecker, path: &Path, scratch: &mut Vec<f64>) -> bool {
    dense_free_beyond(checker, path, None, scratch)
}

/// Whether every edge of `path` that is not an edge of `checked` (a path already free at
/// [`DENSE_RESOLUTION`]) is free at that resolution under `checker`.
fn dense_free_beyond(
    checker: &mut dyn StateValidityChecker,
    path: &Path,
    checked: Option<&Path>,
    scratch: &mut Vec<f64>,
) -> bool {
    path.segments().all(|(a, b)| {
        let known = checked.is_some_and(|c| c.segments().any(|(x, y)| x == a && y == b));
        known || {
            scratch.resize(a.len(), 0.0);
            let states = (l2(a, b) / DENSE_RESOLUTION).ceil().max(1.0) as usize;
            checker.is_segment_valid(a, b, states, scratch)
        }
    })
}

/// The limits a run plans within: the file's `KEY_lower`/`KEY_upper`, else the robot's.
fn limits(
    file: &QueryFile,
    key: Option<&str>,
    robot: &Robot,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (lower, upper) = match key {
        Some(k) => file.limits_named(k)?,
        None => (
            robot.chain().lower_limits().to_vec(),
            robot.chain().upper_limits().to_vec(),
        ),
    };
    let dof = robot.chain().dof();
    if lower.len() != dof || upper.len() != dof {
        return Err(format!(
            "joint limits have {} and {} entries, the robot {dof} joints",
            lower.len(),
            upper.len()
        ));
    }
    Ok((lower, upper))
}

/// One MBM problem ready to plan: its space and its checkers.
pub struct Prepared {
    /// The joint space (the run's limits).
    pub space: JointSpace,
    /// The planning checker.
    pub checker: PlanningChecker,
    /// The exact re-check.
    pub exact: RobotChecker<ParryChecker>,
}

/// The space and checkers of one file, its queries' lengths checked against the robot.
///
/// # Errors
/// A message naming the file: bad limits, scene, or a query of the wrong length.
pub fn prepare(
    path: &std::path::Path,
    file: &QueryFile,
    opts: &MbmOptions,
    robot: &Robot,
) -> Result<Prepared, String> {
    let named = |e: String| format!("{}: {e}", path.display());
    let (lower, upper) = limits(file, opts.limits.as_deref(), robot).map_err(named)?;
    let dof = robot.chain().dof();
    for q in &file.queries {
        if q.start.len() != dof || q.goal.len() != dof {
            return Err(named(format!(
                "query {}: start has {} and goal {} joints, the robot (chain order) {dof}",
                q.name,
                q.start.len(),
                q.goal.len()
            )));
        }
    }
    Ok(Prepared {
        space: JointSpace::new(lower, upper).map_err(|e| named(e.to_string()))?,
        checker: PlanningChecker::new(
            robot.sphere_checker(&file.scene).map_err(named)?,
            match opts.confirm_radius > 0.0 {
                true => Some(robot.exact_checker(&file.scene).map_err(named)?),
                false => None,
            },
            opts.confirm_radius,
        ),
        exact: robot.exact_checker(&file.scene).map_err(named)?,
    })
}

/// Every seed of every problem of `files` (each file one scene and its queries).
///
/// # Errors
/// A file whose scene, limits or query the checkers or planner reject (named).
pub fn run(
    files: &[(std::path::PathBuf, QueryFile)],
    opts: &MbmOptions,
    robot: &Robot,
) -> Result<Vec<Sample>, String> {
    let mut samples = Vec::new();
    let mut reused: Option<(f64, MbmPlanner)> = None;
    for (problem, (path, file)) in files.iter().enumerate() {
        let mut p = prepare(path, file, opts, robot)?;
        // One planner for every file of a resolution: its trees and buffers keep their
        // capacity (a cold solve of each problem, but no allocation as its trees grow).
        let planner = match &mut reused {
            Some((states, planner)) if *states == file.states_per_rad => planner,
            slot => {
                let planner = MbmPlanner::new(file.states_per_rad, opts.range)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                &mut slot.insert((file.states_per_rad, planner)).1
            }
        };
        for query in &file.queries {
            p.checker.set_ends(&query.start, &query.goal);
            for seed in 0..opts.seeds {
                let (mut s, waypoints) =
                    solve_once(planner, &mut p.checker, &p.space, query, seed, opts);
                s.problem = problem;
                // MBM_NO_RECHECK: profiling the planner alone.
                if let Some(waypoints) =
                    waypoints.filter(|_| std::env::var_os("MBM_NO_RECHECK").is_none())
                {
                    s.invalid_exact = invalid_edges(&waypoints, |q| p.exact.is_free(q));
                }
                if !s.solved && std::env::var_os("MBM_DEBUG").is_some() {
                    eprintln!("{}: seed {seed} failed: {}", path.display(), s.error);
                }
                samples.push(s);
            }
        }
    }
    Ok(samples)
}

/// What a `--batch` run measured.
#[derive(Debug, Clone)]
pub struct BatchRun {
    /// Wall time of each batch solve (s): one batch per seed, every problem once.
    pub walls_s: Vec<f64>,
    /// Wall time of building every problem's checkers beforehand (s).
    pub setup_s: f64,
    /// Solves.
    pub plans: usize,
    /// Solves that returned a path.
    pub solved: usize,
    /// Edges of the returned paths.
    pub edges: usize,
    /// Of those, edges not free at 0.005 rad under the exact re-check.
    pub invalid_exact: usize,
    /// Threads of rayon's pool (its default: the cores available).
    pub threads: usize,
}

/// Every problem of `files` as one batch on all cores ([`solve_batch_each`], feature
/// `parallel`), each with its own checker, once per seed; the paths are re-checked
/// afterwards.
///
/// # Errors
/// A file the checkers reject (named), or a batch of inconsistent lengths.
pub fn run_batch(
    files: &[(std::path::PathBuf, QueryFile)],
    opts: &MbmOptions,
    robot: &Robot,
) -> Result<BatchRun, String> {
    let t0 = Instant::now();
    let (mut problems, mut checkers, mut exact) = (vec![], vec![], vec![]);
    for (path, file) in files {
        for query in &file.queries {
            // One checker per problem: a problem's solves run one after another.
            let mut p = prepare(path, file, opts, robot)?;
            p.checker.set_ends(&query.start, &query.goal);
            let problem = Problem::new(p.space.clone(), query.start.clone(), query.goal.clone())
                .map_err(|e| format!("{}: {e}", path.display()))?;
            problems.push(problem);
            checkers.push(p.checker);
            exact.push(p.exact);
        }
    }
    let states = files.first().map_or(32.0, |(_, f)| f.states_per_rad);
    let planner = MbmPlanner::new(states, opts.range)?.verified();
    let budget = BatchBudget {
        max_iterations: u64::MAX,
        time: Some(opts.budget),
    };
    let mut run = BatchRun {
        walls_s: Vec::new(),
        setup_s: t0.elapsed().as_secs_f64(),
        plans: 0,
        solved: 0,
        edges: 0,
        invalid_exact: 0,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    for seed in 0..opts.seeds {
        let seeds = vec![seed; problems.len()];
        let t1 = Instant::now();
        let paths = solve_batch_each(&planner, &mut checkers, &problems, &seeds, &budget)
            .map_err(|e| e.to_string())?;
        run.walls_s.push(t1.elapsed().as_secs_f64());
        run.plans += paths.len();
        for (path, exact) in paths.iter().zip(&mut exact) {
            if let Ok(path) = path {
                let waypoints = path.to_waypoints();
                run.solved += 1;
                run.edges += waypoints.len().saturating_sub(1);
                run.invalid_exact += invalid_edges(&waypoints, |q| exact.is_free(q));
            }
        }
    }
    Ok(run)
}

/// One timed solve and simplification; the final waypoints come back for the re-check.
fn solve_once(
    planner: &mut MbmPlanner,
    checker: &mut PlanningChecker,
    space: &JointSpace,
    query: &crate::Query,
    seed: u64,
    opts: &MbmOptions,
) -> (Sample, Option<Vec<Vec<f64>>>) {
    let mut rng = reach_planning::BatchRng::seed_from_u64(seed);
    let mut counted = [0, 0];
    let t0 = Instant::now();
    let result = Problem::new(space.clone(), query.start.clone(), query.goal.clone())
        .map_err(|e| e.to_string())
        .and_then(|problem| {
            let mut stop = Termination::time(opts.budget);
            let mut counting = Counting {
                checker: &mut *checker,
                states: 0,
                calls: 0,
            };
            let r = planner
                .solve(&problem, &mut counting, &mut rng, &mut stop)
                .map_err(|e| e.to_string());
            counted = [counting.states, counting.calls];
            r
        });
    let plan_ms = t0.elapsed().as_secs_f64() * 1e3;
    let mut sample = Sample {
        problem: 0,
        plan_ms,
        simplify_ms: 0.0,
        solved: result.is_ok(),
        dense_retry: planner.dense_retry,
        length: [f64::NAN; 2],
        edges: 0,
        invalid_exact: 0,
        error: String::new(),
        states: counted[0],
        checks: counted[1],
    };
    let raw = match result {
        Ok(raw) => raw,
        Err(e) => {
            sample.error = e;
            return (sample, None);
        }
    };
    // MBM_PLAN_ONLY: profiling the timed solve alone (no simplification, no dense check
    // after it, no re-check), so a profiler sees only what the plan time measures.
    if std::env::var_os("MBM_PLAN_ONLY").is_some() {
        sample.length = [raw.length(); 2];
        return (sample, None);
    }
    let t1 = Instant::now();
    let mut path = raw.clone();
    let simplifier = &mut planner.simplifier;
    let motion = &mut planner.coarse_motion;
    simplifier.reduce_vertices(&mut path, space, checker, motion);
    simplifier.shortcut(
        &mut path,
        space,
        checker,
        motion,
        &mut rng,
        opts.shortcut_attempts,
    );
    let checked = planner.dense_verified.then_some(&raw);
    if !dense_free_beyond(checker, &path, checked, &mut planner.scratch) {
        // The tree's path was checked at VAMP's resolution only: check it densely too, and
        // solve densely if it fails (counted in the simplification's time).
        let problem = Problem::new(space.clone(), query.start.clone(), query.goal.clone());
        let mut stop = Termination::time(opts.budget);
        let valid = problem.and_then(|problem| {
            planner.densely_valid(raw.clone(), &problem, checker, &mut rng, &mut stop)
        });
        match valid {
            Ok(valid) => path = valid,
            Err(e) => {
                sample.solved = false;
                sample.error = format!("no densely valid path: {e}");
                return (sample, None);
            }
        }
    }
    sample.simplify_ms = t1.elapsed().as_secs_f64() * 1e3;
    sample.length = [raw.length(), path.length()];
    sample.edges = path.len().saturating_sub(1);
    (sample, Some(path.to_waypoints()))
}

/// The summary of `samples` (one planner) over the problems `keep` selects, with the
/// top-level field names of the planning benchmark's JSON.
pub fn summary(samples: &[Sample], keep: impl Fn(usize) -> bool) -> Value {
    let mine: Vec<&Sample> = samples.iter().filter(|s| keep(s.problem)).collect();
    let plan: Vec<f64> = mine.iter().map(|s| s.plan_ms).collect();
    let solved: Vec<&&Sample> = mine.iter().filter(|s| s.solved).collect();
    let simplify: Vec<f64> = solved.iter().map(|s| s.simplify_ms).collect();
    let both: Vec<f64> = solved.iter().map(|s| s.plan_ms + s.simplify_ms).collect();
    let before: Vec<f64> = solved.iter().map(|s| s.length[0]).collect();
    let after: Vec<f64> = solved.iter().map(|s| s.length[1]).collect();
    let mut problems: Vec<usize> = mine.iter().map(|s| s.problem).collect();
    problems.dedup();
    let mut solved_problems: Vec<usize> = solved.iter().map(|s| s.problem).collect();
    solved_problems.dedup();
    json!({
        "name": "rrt-connect",
        "plans": mine.len(),
        "problems": problems.len(),
        "problems_solved": solved_problems.len(),
        "success_rate": solved.len() as f64 / mine.len().max(1) as f64,
        "mean_plan_ms": mean(&plan),
        "median_plan_ms": median(&plan),
        "p95_plan_ms": quantile(&plan, 0.95),
        "max_plan_ms": plan.iter().copied().fold(f64::NAN, f64::max),
        "median_simplify_ms": median(&simplify),
        "median_plan_simplify_ms": median(&both),
        "median_length_before_rad": median(&before),
        "median_length_after_rad": median(&after),
        "dense_retries": mine.iter().filter(|s| s.dense_retry).count(),
        "median_states_checked": median(&mine.iter().map(|s| s.states as f64).collect::<Vec<_>>()),
        "median_checker_calls": median(&mine.iter().map(|s| s.checks as f64).collect::<Vec<_>>()),
        "edges": solved.iter().map(|s| s.edges).sum::<usize>(),
        "invalid_edges_exact": solved.iter().map(|s| s.invalid_exact).sum::<usize>(),
    })
}

/// VAMP's figures for `family` (or `all`) as JSON.
pub fn vamp_row(family: &str) -> Value {
    VAMP_HERE
        .iter()
        .find(|(f, _, _)| *f == family)
        .map_or(Value::Null, |(_, success, ms)| {
            json!({
                "success_rate": success,
                "cold_wall_ms": ms[0], "cold_own_ms": ms[1],
                "warm_wall_ms": ms[2], "warm_own_ms": ms[3],
            })
        })
}

/// The per-family and overall table, VAMP's warm and cold wall figures beside ours.
pub fn print_table(rows: &[(String, Value)]) {
    println!(
        "\n{:<17} {:>8} {:>7} {:>8} {:>8} {:>8} {:>8} {:>8} {:>9} {:>7} {:>7} {:>6} {:>7}   {:>15} {:>15}",
        "family",
        "success",
        "solved",
        "mean ms",
        "med ms",
        "p95 ms",
        "max ms",
        "simp ms",
        "plan+simp",
        "len0",
        "len1",
        "bad",
        "states",
        "VAMP warm wall",
        "VAMP cold wall",
    );
    for (family, r) in rows {
        let f = |k: &str| r[k].as_f64().unwrap_or(f64::NAN);
        let v = vamp_row(family);
        let pair = |k: &str| {
            let a = &v[k];
            format!(
                "{:.3}/{:.3}",
                a[0].as_f64().unwrap_or(f64::NAN),
                a[1].as_f64().unwrap_or(f64::NAN)
            )
        };
        println!(
            "{:<17} {:>7.2}% {:>3}/{:<3} {:>8.4} {:>8.4} {:>8.4} {:>8.3} {:>8.4} {:>9.4} {:>7.2} {:>7.2} {:>6} {:>7.0}   {:>15} {:>15}",
            family,
            100.0 * f("success_rate"),
            r["problems_solved"],
            r["problems"],
            f("mean_plan_ms"),
            f("median_plan_ms"),
            f("p95_plan_ms"),
            f("max_plan_ms"),
            f("median_simplify_ms"),
            f("median_plan_simplify_ms"),
            f("median_length_before_rad"),
            f("median_length_after_rad"),
            r["invalid_edges_exact"],
            f("median_states_checked"),
            pair("warm_wall_ms"),
            pair("cold_wall_ms"),
        );
    }
    println!(
        "(ms per plan, wall time of the whole solve; VAMP columns: median/p95 of VAMP 0.6.4 RRT-Connect \
         on this kind of machine, its 59-sphere Panda, VAMP's joint limits, no padding; VAMP published \
         (Ryzen 9 7950X, own timer): median {:.3}, mean {:.3}, p95 {:.3} ms; bad: edges invalid under \
         parry at 0.005 rad; states: median states handed to the checker per solve)",
        VAMP_PUBLISHED_MS[0], VAMP_PUBLISHED_MS[1], VAMP_PUBLISHED_MS[2]
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;

    fn sample(problem: usize, plan_ms: f64, solved: bool) -> Sample {
        Sample {
            problem,
            plan_ms,
            simplify_ms: 1.0,
            solved,
            dense_retry: false,
            length: [2.0, 1.0],
            edges: 2,
            invalid_exact: 0,
            error: String::new(),
            states: 10,
            checks: 2,
        }
    }

    fn file(start: &str) -> QueryFile {
        let text = format!(
            r#"{{"scene": {{"objects": [{{"name": "b", "type": "box", "center": [2, 0, 0],
            "half_extents": [0.1, 0.1, 0.1], "quat_xyzw": [0, 0, 0, 1]}}]}},
            "joint_limits": {{"vamp_lower": [-2, -1.7, -2, -3, -2, 0, -2],
                             "vamp_upper": [2, 1.7, 2, 0, 2, 3.7, 2], "short_lower": [-1], "short_upper": [1]}},
            "queries": [{{"name": "q", "start": {start}, "goal": [0, 0, 0, -1.5, 0, 1.5, 0]}}]}}"#
        );
        let dir = std::env::temp_dir().join(format!("reach-mbm-prep-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("cage_007.json");
        std::fs::write(&path, text).unwrap();
        let f = QueryFile::read(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        f
    }

    #[test]
    fn the_planning_check_accepts_only_exactly_free_states_near_ends_the_spheres_reject() {
        use rand::RngExt;
        let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../collision/tests/fixtures/mbm");
        let robot = Robot::built_in(0.0, BUILT_IN_OVERSHOOT).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut confirmed, mut rejected) = (0, 0);
        for name in ["cage_001.json", "table_pick_001.json"] {
            let file = QueryFile::read(&fixtures.join(name)).unwrap();
            let mut planning = PlanningChecker::new(
                robot.sphere_checker(&file.scene).unwrap(),
                Some(robot.exact_checker(&file.scene).unwrap()),
                0.5,
            );
            let mut spheres = robot.sphere_checker(&file.scene).unwrap();
            let mut exact = robot.exact_checker(&file.scene).unwrap();
            // These goals are free for the spheres too, so nothing near them is confirmed.
            let start = &file.queries[0].start;
            assert!(spheres.is_free(&file.queries[0].goal));
            planning.set_ends(start, &file.queries[0].goal);
            assert!(!planning.near(&file.queries[0].goal));
            // An end that touches an obstacle as MBM's grasps do: free of the exact
            // geometry, rejected by the spheres (a state near the goal).
            let goal = &(0..20_000)
                .map(|_| {
                    let g = &file.queries[0].goal;
                    g.iter()
                        .map(|g| g + 0.6 * (rng.random::<f64>() - 0.5))
                        .collect::<Vec<f64>>()
                })
                .find(|q| !spheres.is_free(q) && exact.is_free(q))
                .expect("a state the spheres reject and the exact geometry accepts");
            planning.set_ends(start, goal);
            assert!(planning.near(goal) && planning.is_valid(goal));
            for i in 0..400 {
                // Half the states within 0.5 rad of the goal, half up to 1.5 rad away.
                let scale = if i % 2 == 0 { 0.18 } else { 0.6 };
                let q: Vec<f64> = goal
                    .iter()
                    .map(|g| g + scale * (rng.random::<f64>() - 0.5))
                    .collect();
                let ok = planning.is_valid(&q);
                if ok {
                    assert!(exact.is_free(&q), "{name}: accepted a colliding state");
                }
                if l2(&q, goal) > 0.5 {
                    assert_eq!(ok, spheres.is_free(&q), "{name}: far from the ends");
                }
                rejected += usize::from(!ok);
                // Edges from the goal: accepted only if their 16 states are exactly free.
                if planning.is_segment_valid(goal, &q, 16, &mut []) {
                    for k in 1..=16 {
                        let t = k as f64 / 16.0;
                        let s: Vec<f64> =
                            goal.iter().zip(&q).map(|(a, b)| a + t * (b - a)).collect();
                        assert!(exact.is_free(&s), "{name}: accepted a colliding edge");
                    }
                }
            }
            confirmed += planning.confirmed;
        }
        // Both outcomes occur: the test sees states the exact check rescued and rejected.
        assert!(confirmed > 0 && rejected > 0, "{confirmed} {rejected}");
    }

    #[test]
    fn a_straight_line_counts_only_if_densely_free() {
        use reach_planning::MotionValidator;
        // A wall 1 cm thick between two of the line's coarse states (32 per rad), open
        // above q1 = 0.6: the coarse check passes the line, the dense one does not.
        let mut wall = |q: &[f64]| (q[0] - 0.0154).abs() >= 0.005 || q[1] > 0.6;
        let space = JointSpace::new(vec![-1.0; 2], vec![1.0; 2]).unwrap();
        let problem = Problem::new(space.clone(), vec![-0.8, 0.0], vec![0.8, 0.0]).unwrap();
        let mut coarse = DiscreteMotionValidator::new(1.0 / 32.0).unwrap();
        assert!(coarse.is_motion_valid(&space, &mut wall, &[-0.8, 0.0], &[0.8, 0.0]));
        let mut planner = MbmPlanner::new(32.0, Some(DEFAULT_RANGE)).unwrap();
        for seed in 0..5 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut stop = Termination::iterations(100_000);
            let path = planner
                .solve(&problem, &mut wall, &mut rng, &mut stop)
                .unwrap();
            assert!(planner.dense_retry && path.len() > 2, "seed {seed}");
            // Densely checked: its edges need no second check.
            assert!(planner.dense_verified, "seed {seed}");
            let mut calls = 0;
            let mut counting = |q: &[f64]| {
                calls += 1;
                wall(q)
            };
            let mut scratch = Vec::new();
            assert!(dense_free_beyond(
                &mut counting,
                &path,
                Some(&path),
                &mut scratch
            ));
            assert_eq!(calls, 0);
            let waypoints = path.to_waypoints();
            assert_eq!(invalid_edges(&waypoints, |q| wall(q)), 0, "seed {seed}");
        }
        // Without the wall the line itself comes back.
        let mut free = |_: &[f64]| true;
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut stop = Termination::iterations(100);
        let path = planner
            .solve(&problem, &mut free, &mut rng, &mut stop)
            .unwrap();
        assert!(!planner.dense_retry && planner.dense_verified && path.len() == 2);
    }

    #[test]
    fn prepare_checks_queries_and_limits_against_the_robot() {
        let robot = Robot::built_in(0.0, BUILT_IN_OVERSHOOT).unwrap();
        let opts = MbmOptions {
            seeds: 1,
            padding: 0.0,
            limits: Some("vamp".into()),
            budget: Duration::from_millis(100),
            shortcut_attempts: 0,
            range: Some(DEFAULT_RANGE),
            confirm_radius: 0.0,
        };
        let path = std::path::Path::new("mbm/cage/cage_007.json");
        let good = file("[0, 0, 0, -1.0, 0, 1.5, 0]");
        let p = prepare(path, &good, &opts, &robot).unwrap();
        assert_eq!(p.space.upper()[3], 0.0);
        // A six-joint start for the seven-joint chain: named with the file and the query.
        let err = prepare(path, &file("[0, 0, 0, -1.0, 0, 1.5]"), &opts, &robot)
            .err()
            .unwrap();
        assert!(
            err.contains("cage_007.json") && err.contains("query q"),
            "{err}"
        );
        let short = MbmOptions {
            limits: Some("short".into()),
            ..opts.clone()
        };
        let err = prepare(path, &good, &short, &robot).err().unwrap();
        assert!(
            err.contains("cage_007.json") && err.contains("7 joints"),
            "{err}"
        );
        let missing = MbmOptions {
            limits: Some("franka".into()),
            ..opts
        };
        let err = prepare(path, &good, &missing, &robot).err().unwrap();
        assert!(err.contains("joint_limits.franka_lower"), "{err}");
    }

    #[test]
    fn summary_counts_problems_solved_by_some_seed() {
        let samples = [
            sample(0, 1.0, false),
            sample(0, 3.0, true),
            sample(1, 2.0, false),
            sample(2, 5.0, true),
        ];
        let all = summary(&samples, |_| true);
        assert_eq!(all["problems"], 3);
        assert_eq!(all["problems_solved"], 2);
        assert_eq!(all["success_rate"], 0.5);
        assert_eq!(all["median_plan_ms"], 2.5);
        assert_eq!(all["max_plan_ms"], 5.0);
        assert_eq!(all["median_plan_simplify_ms"], 5.0);
        let first = summary(&samples, |p| p == 0);
        assert_eq!(
            (first["problems"].as_u64(), first["plans"].as_u64()),
            (Some(1), Some(2))
        );
    }
}
