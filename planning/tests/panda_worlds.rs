//! Every planner on the 7-joint Panda with reach-collision's checkers: the course's maps
//! (reach's reconstructions in `tests/data/map*.txt`) and the shared stacking queries. The
//! planners check states with the padded sphere model; every returned edge is re-checked at
//! 0.005 rad, one state at a time, by parry on the same primitives without padding.

mod common;

use common::{panda_space, recheck, rng};
use reach_collision::{
    ParryChecker, Primitive, RobotChecker, Scene, Shape, SphereChecker, SphereOptions, load_map,
    panda, stacking_scene,
};
use reach_kinematics::robots;
use reach_planning::{
    BiRrt, Hybrid, LinearPlanner, PlanError, Planner, PotentialField, PotentialFieldOptions,
    Problem, Rrt, RrtConnect, StateValidityChecker, Termination,
};

/// Padding of the planning model (m): what a robot point moves between the planner's
/// checked states is mostly covered by it and the sphere cover's overshoot; the re-check
/// below is the judge.
const PADDING: f64 = 0.005;
const SEEDS: u64 = 5;

/// The sphere checker as a validity checker whose edges go to the SIMD batch. (With the
/// `planning` feature of reach-collision the checker is one itself; that feature depends
/// on this crate, so its tests live there.)
struct Batch<'a>(&'a mut RobotChecker<SphereChecker>);

impl StateValidityChecker for Batch<'_> {
    fn is_valid(&mut self, q: &[f64]) -> bool {
        self.0.is_free(q)
    }

    fn is_segment_valid(&mut self, from: &[f64], to: &[f64], n: usize, _: &mut [f64]) -> bool {
        self.0.edge_is_free(from, to, n)
    }
}

/// A planning world: a scene, a start and a goal.
struct World {
    name: String,
    scene: Scene,
    start: Vec<f64>,
    goal: Vec<f64>,
    ignore: Vec<String>,
}

fn numbers(text: &str) -> Vec<f64> {
    text.split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect()
}

/// A course map: its blocks as boxes, and the `# start:` / `# goal:` comment lines.
fn map(name: &str) -> World {
    let path = format!("{}/tests/data/{name}.txt", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(path).unwrap();
    let tagged = |tag: &str| {
        let line = text.lines().find_map(|l| l.strip_prefix(tag)).unwrap();
        numbers(line)
    };
    let mut scene = Scene::new();
    for (i, b) in load_map(&text).unwrap().iter().enumerate() {
        let (lo, hi) = (b.min(), b.max());
        let half: [f64; 3] = std::array::from_fn(|k| 0.5 * (hi[k] - lo[k]));
        let centre: [f64; 3] = std::array::from_fn(|k| lo[k] + half[k]);
        let block = Primitive::at(Shape::cuboid(half).unwrap(), centre);
        scene.add(&format!("block{i}"), block).unwrap();
    }
    World {
        name: name.to_owned(),
        scene,
        start: tagged("# start:"),
        goal: tagged("# goal:"),
        ignore: Vec::new(),
    }
}

/// A query of the shared stacking file, in the built-in stacking scene.
fn stacking(name: &str) -> World {
    let d: serde_json::Value =
        serde_json::from_str(include_str!("data/stacking_queries.json")).unwrap();
    let q = d["queries"]
        .as_array()
        .unwrap()
        .iter()
        .find(|q| q["name"] == name)
        .unwrap();
    let v = |x: &serde_json::Value| -> Vec<f64> {
        let list = x.as_array().unwrap();
        list.iter().map(|v| v.as_f64().unwrap()).collect()
    };
    let ignore = q["ignore_objects"].as_array().unwrap();
    World {
        name: name.to_owned(),
        scene: stacking_scene(),
        start: v(&q["start"]),
        goal: v(&q["goal"]),
        ignore: ignore.iter().map(|v| v.as_str().unwrap().into()).collect(),
    }
}

fn spheres(world: &World, padding: f64) -> RobotChecker<SphereChecker> {
    let g = panda::geometry(&Default::default()).unwrap();
    let options = SphereOptions {
        padding,
        ..Default::default()
    };
    let mut c = RobotChecker::new(robots::panda(), g, world.scene.clone(), options).unwrap();
    for name in &world.ignore {
        c.set_object_enabled(name, false).unwrap();
    }
    c
}

fn parry(world: &World) -> RobotChecker<ParryChecker> {
    let g = panda::geometry(&Default::default()).unwrap();
    let scene = world.scene.clone();
    let mut c = RobotChecker::new(robots::panda(), g, scene, Default::default()).unwrap();
    for name in &world.ignore {
        c.set_object_enabled(name, false).unwrap();
    }
    c
}

/// The planners expected to solve every world: the tree planners, the hybrid, and the
/// potential field repelled by the sphere model's clearance.
fn planners(world: &World) -> Vec<Box<dyn Planner>> {
    let mut clearance = spheres(world, PADDING);
    let distance = move |q: &[f64]| clearance.distance(q).ok().flatten().unwrap_or(0.0);
    let apf = PotentialField::new(PotentialFieldOptions::default(), distance).unwrap();
    vec![
        Box::new(Rrt::default()),
        Box::new(BiRrt::default()),
        Box::new(RrtConnect::default()),
        Box::new(Hybrid::default()),
        Box::new(apf),
    ]
}

/// The world is a real test: start and goal free, the straight line blocked (exact model).
fn check_world(world: &World, hard: bool) {
    let (mut s, mut p) = (spheres(world, PADDING), parry(world));
    for q in [&world.start, &world.goal] {
        assert!(s.is_free(q) && p.is_free(q), "{}: {q:?}", world.name);
    }
    let line_free = p.edge_is_free(&world.start, &world.goal, 1000);
    assert_eq!(line_free, !hard, "{}: straight line free?", world.name);
}

/// Solves `world` with `planner` for a few seeds; every path re-checked by parry.
fn solve_all_seeds(world: &World, planner: &mut dyn Planner) {
    let (mut planning, mut exact) = (spheres(world, PADDING), parry(world));
    let problem = Problem::new(panda_space(), world.start.clone(), world.goal.clone()).unwrap();
    let name = planner.name();
    for seed in 0..SEEDS {
        let mut stop = Termination::iterations(1_000_000);
        let path = planner
            .solve(
                &problem,
                &mut Batch(&mut planning),
                &mut rng(seed),
                &mut stop,
            )
            .unwrap_or_else(|e| panic!("{name} on {} (seed {seed}): {e}", world.name));
        recheck(&path, problem.space(), &world.start, &world.goal, |q| {
            exact.is_free(q)
        })
        .unwrap_or_else(|e| panic!("{name} on {} (seed {seed}): {e}", world.name));
    }
}

fn every_planner_solves(world: &World) {
    for mut planner in planners(world) {
        solve_all_seeds(world, planner.as_mut());
    }
}

fn linear_refuses(world: &World) {
    let mut planning = spheres(world, PADDING);
    let problem = Problem::new(panda_space(), world.start.clone(), world.goal.clone()).unwrap();
    let mut stop = Termination::iterations(1);
    let result =
        LinearPlanner::new().solve(&problem, &mut Batch(&mut planning), &mut rng(0), &mut stop);
    assert_eq!(result, Err(PlanError::NoPath), "{}", world.name);
}

#[test]
fn map1_one_wall() {
    let world = map("map1");
    check_world(&world, true);
    linear_refuses(&world);
    every_planner_solves(&world);
}

#[test]
fn map2_a_gap_between_two_blocks() {
    let world = map("map2");
    check_world(&world, true);
    linear_refuses(&world);
    every_planner_solves(&world);
}

#[test]
fn map3_under_and_over_a_shelf() {
    let world = map("map3");
    check_world(&world, true);
    linear_refuses(&world);
    every_planner_solves(&world);
}

#[test]
fn map4_pillars() {
    let world = map("map4");
    check_world(&world, true);
    linear_refuses(&world);
    every_planner_solves(&world);
}

#[test]
fn stacking_queries_that_need_a_detour() {
    for name in [
        "front_low_static->gap_low",
        "gap_low->preplace",
        "under_tower_far->front_low_static",
    ] {
        let world = stacking(name);
        check_world(&world, true);
        linear_refuses(&world);
        every_planner_solves(&world);
    }
}

#[test]
fn stacking_queries_on_a_straight_line() {
    for name in ["neutral->pregrasp_0", "pregrasp_0->grasp_0"] {
        let world = stacking(name);
        check_world(&world, false);
        let mut planners = planners(&world);
        planners.push(Box::new(LinearPlanner::new()));
        for mut planner in planners {
            solve_all_seeds(&world, planner.as_mut());
        }
    }
}

/// A plain closure over the checker works as well as the batch adapter (states one at a
/// time), and gives the same path: the batch answers what the states answer.
#[test]
fn a_plain_closure_gives_the_same_path() {
    let world = map("map1");
    let (mut a, mut b) = (spheres(&world, PADDING), spheres(&world, PADDING));
    let problem = Problem::new(panda_space(), world.start.clone(), world.goal.clone()).unwrap();
    let mut planner = RrtConnect::default();
    let mut closure = |q: &[f64]| a.is_free(q);
    let by_state = planner
        .solve(
            &problem,
            &mut closure,
            &mut rng(4),
            &mut Termination::iterations(100_000),
        )
        .unwrap();
    let by_batch = planner
        .solve(
            &problem,
            &mut Batch(&mut b),
            &mut rng(4),
            &mut Termination::iterations(100_000),
        )
        .unwrap();
    assert_eq!(by_state, by_batch);
}

/// The re-check is not vacuous: a planner that checks only the end of each edge walks
/// through map1's wall, and the re-check says where.
#[test]
fn the_recheck_catches_an_edge_through_the_wall() {
    let world = map("map1");
    let (mut planning, mut exact) = (spheres(&world, PADDING), parry(&world));
    let problem = Problem::new(panda_space(), world.start.clone(), world.goal.clone()).unwrap();
    let coarse = reach_planning::DiscreteMotionValidator::new(10.0).unwrap();
    let mut planner = LinearPlanner::new().with_motion_validator(coarse);
    let mut stop = Termination::iterations(1);
    let path = planner
        .solve(&problem, &mut Batch(&mut planning), &mut rng(0), &mut stop)
        .unwrap();
    let verdict = recheck(&path, problem.space(), &world.start, &world.goal, |q| {
        exact.is_free(q)
    });
    assert!(verdict.is_err());
}
