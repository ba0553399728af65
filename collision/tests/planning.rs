//! The `planning` feature's bridge: a `RobotChecker` of any backend is a
//! `reach_planning::StateValidityChecker`, its edge checks go to the backend's
//! `segment_is_free`, and planners driven by it return paths that an independent exact
//! check accepts.
#![cfg(feature = "planning")]

use nalgebra::IsometryMatrix3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_collision::{
    Backend, Checker, CollisionError, ParryChecker, RobotChecker, RobotGeometry, Scene,
    SphereChecker, SphereOptions, panda, stacking_scene,
};
use reach_kinematics::Chain;
use reach_kinematics::robots::{self, PANDA_LOWER, PANDA_NEUTRAL, PANDA_UPPER};
use reach_planning::{
    DiscreteMotionValidator, JointSpace, MotionValidator, Planner, Problem, RrtConnect,
    StateValidityChecker, Termination,
};

/// A backend that only counts: "in collision" when the tool point is below `floor`, and
/// every query recorded, so the default `segment_is_free` can be watched.
#[derive(Debug, Default)]
struct Floor {
    floor: f64,
    heights: Vec<f64>,
}

impl Checker for Floor {
    fn in_collision(&mut self, frames: &[IsometryMatrix3<f64>]) -> bool {
        let z = frames.last().map_or(f64::NAN, |f| f.translation.vector.z);
        self.heights.push(z);
        z.is_nan() || z < self.floor
    }
}

impl Backend for Floor {
    type Options = f64;

    fn build(_: &Chain, _: &RobotGeometry, _: &Scene, floor: &f64) -> Result<Self, CollisionError> {
        Ok(Floor {
            floor: *floor,
            heights: Vec::new(),
        })
    }

    fn set_object_enabled(&mut self, _: usize, _: bool) {}
}

fn floor_checker(floor: f64) -> RobotChecker<Floor> {
    RobotChecker::new(robots::panda(), RobotGeometry::new(), Scene::new(), floor).unwrap()
}

fn spheres(options: SphereOptions) -> RobotChecker<SphereChecker> {
    let g = panda::geometry(&Default::default()).unwrap();
    RobotChecker::new(robots::panda(), g, stacking_scene(), options).unwrap()
}

fn parry() -> RobotChecker<ParryChecker> {
    let g = panda::geometry(&Default::default()).unwrap();
    RobotChecker::new(robots::panda(), g, stacking_scene(), Default::default()).unwrap()
}

fn random_config(rng: &mut ChaCha8Rng) -> Vec<f64> {
    (0..7)
        .map(|i| rng.random_range(PANDA_LOWER[i]..PANDA_UPPER[i]))
        .collect()
}

fn lerp(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    a.iter()
        .zip(b)
        .map(|(x, y)| (1.0 - t) * x + t * y)
        .collect()
}

/// The default edge check visits exactly the states `k / n` for `k = 1..=n`, `to` first,
/// and stops at the first collision.
#[test]
fn default_segment_check_visits_every_state_once_far_end_first() {
    let mut c = floor_checker(f64::NEG_INFINITY);
    let mut to = PANDA_NEUTRAL;
    to[1] += 0.9;
    let n = 13;
    assert!(StateValidityChecker::is_segment_valid(
        &mut c,
        &PANDA_NEUTRAL,
        &to,
        n,
        &mut []
    ));
    let seen = std::mem::take(&mut c.backend_mut().heights);
    let chain = robots::panda();
    let mut data = chain.new_data();
    let mut expected: Vec<f64> = (1..=n)
        .map(|k| {
            let q = lerp(&PANDA_NEUTRAL, &to, k as f64 / n as f64);
            chain.update_frames(&q, &mut data).unwrap();
            data.frames().last().unwrap().translation.vector.z
        })
        .collect();
    assert_eq!(seen.len(), n);
    assert_eq!(seen[0], expected[n - 1], "`to` is checked first");
    let mut sorted = seen.clone();
    sorted.sort_by(f64::total_cmp);
    expected.sort_by(f64::total_cmp);
    assert_eq!(sorted, expected);

    // A floor the far end is below: one state checked, then the answer.
    let floor = expected[0] - 1e-9;
    let mut c = floor_checker(floor);
    let mut low = PANDA_NEUTRAL;
    low[1] = 1.7;
    low[3] = -0.3;
    assert!(!c.edge_is_free(&PANDA_NEUTRAL, &low, n));
    assert_eq!(c.backend().heights.len(), 1);
}

#[test]
fn default_segment_check_rejects_bad_end_points() {
    let mut c = floor_checker(f64::NEG_INFINITY);
    let mut nan = PANDA_NEUTRAL;
    nan[4] = f64::NAN;
    assert!(!c.edge_is_free(&PANDA_NEUTRAL, &nan, 8));
    assert!(!c.edge_is_free(&PANDA_NEUTRAL, &[0.0; 6], 8));
    assert!(!c.is_valid(&nan));
    assert!(
        c.backend().heights.is_empty(),
        "nothing reached the backend"
    );
    assert!(c.is_valid(&PANDA_NEUTRAL));
    // Zero states still checks `to`, as the sphere batch does.
    assert!(c.edge_is_free(&PANDA_NEUTRAL, &PANDA_NEUTRAL, 0));
    assert_eq!(c.backend().heights.len(), 2);
}

/// Through the trait, each backend answers what its own queries answer, and the sphere
/// model's SIMD edge check is never more permissive than parry's state-by-state one.
#[test]
fn the_trait_routes_to_the_backends() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut s, mut p) = (spheres(Default::default()), parry());
    let (mut edges_blocked, mut edges_free) = (0, 0);
    for _ in 0..150 {
        let (a, b) = (random_config(&mut rng), random_config(&mut rng));
        assert_eq!(StateValidityChecker::is_valid(&mut s, &a), s.is_free(&a));
        assert_eq!(StateValidityChecker::is_valid(&mut p, &a), p.is_free(&a));
        if !(s.is_free(&a) && p.is_free(&a)) {
            continue;
        }
        let states = rng.random_range(1..64);
        let sphere_edge = s.is_segment_valid(&a, &b, states, &mut []);
        assert_eq!(sphere_edge, s.edge_is_free(&a, &b, states));
        assert_eq!(
            sphere_edge,
            s.backend_mut().edge_is_free(&a, &b, states),
            "the sphere backend uses its SIMD batch"
        );
        let parry_edge = p.is_segment_valid(&a, &b, states, &mut []);
        let one_by_one = (1..=states).all(|k| p.is_free(&lerp(&a, &b, k as f64 / states as f64)));
        assert_eq!(parry_edge, one_by_one);
        assert!(
            parry_edge || !sphere_edge,
            "spheres missed a contact parry found"
        );
        if parry_edge {
            edges_free += 1;
        } else {
            edges_blocked += 1;
        }
    }
    assert!(
        edges_free > 5 && edges_blocked > 5,
        "{edges_free} free, {edges_blocked} blocked"
    );
}

/// The discrete motion validator hands its edges to the checker's batch hook.
#[test]
fn the_motion_validator_uses_the_batch_hook() {
    let space = JointSpace::new(PANDA_LOWER.to_vec(), PANDA_UPPER.to_vec()).unwrap();
    let mut c = floor_checker(f64::NEG_INFINITY);
    let mut to = PANDA_NEUTRAL;
    to[0] += 1.0;
    let mut motion = DiscreteMotionValidator::default();
    assert!(motion.is_motion_valid(&space, &mut c, &PANDA_NEUTRAL, &to));
    assert_eq!(c.backend().heights.len(), 32, "32 states per radian");
}

fn query(name: &str) -> (Vec<f64>, Vec<f64>, Vec<String>) {
    let d: serde_json::Value =
        serde_json::from_str(include_str!("data/stacking_queries.json")).unwrap();
    let q = d["queries"]
        .as_array()
        .unwrap()
        .iter()
        .find(|q| q["name"] == name)
        .unwrap();
    let v = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let ignore = q["ignore_objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_owned())
        .collect();
    (v(&q["start"]), v(&q["goal"]), ignore)
}

/// RRT-Connect driven by the sphere checker itself (no closure) solves the hard shared
/// queries, and every edge holds when re-checked by parry at 0.005 rad.
#[test]
fn rrt_connect_with_the_checker_solves_hard_queries() {
    let space = JointSpace::new(PANDA_LOWER.to_vec(), PANDA_UPPER.to_vec()).unwrap();
    let padded = SphereOptions {
        padding: 0.005,
        ..Default::default()
    };
    let (mut planning, mut exact) = (spheres(padded), parry());
    let mut planner = RrtConnect::default();
    for name in [
        "front_low_static->gap_low",
        "under_tower_far->front_low_static",
    ] {
        let (start, goal, ignore) = query(name);
        assert!(ignore.is_empty());
        let problem = Problem::new(space.clone(), start.clone(), goal.clone()).unwrap();
        assert!(!exact.edge_is_free(&start, &goal, 1000), "{name} is hard");
        for seed in 0..5 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let path = planner
                .solve(
                    &problem,
                    &mut planning,
                    &mut rng,
                    &mut Termination::iterations(100_000),
                )
                .unwrap_or_else(|e| panic!("{name}, seed {seed}: {e}"));
            assert_eq!(
                (path.first(), path.last()),
                (Some(&start[..]), Some(&goal[..]))
            );
            for (a, b) in path.segments() {
                let len = a
                    .iter()
                    .zip(b)
                    .map(|(x, y)| (x - y).powi(2))
                    .sum::<f64>()
                    .sqrt();
                let states = (len / 0.005).ceil() as usize;
                assert!(exact.edge_is_free(a, b, states), "{name}, seed {seed}");
            }
        }
    }
}
