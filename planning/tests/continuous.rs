//! Continuous (unbounded revolute) joints: the short-way metric and interpolation across
//! the +-pi seam (property tests), every planner planning through the seam on a toy space
//! (re-checked at 0.005 rad along the returned, unwrapped segments), the simplifier and the
//! trapezoid timing on unwrapped paths, and a Kinova Gen3-like arm whose joint 1 has to turn
//! through the seam around an obstacle, re-checked by parry.

mod arms;

use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_collision::nalgebra::Isometry3;
use reach_collision::{
    ParryChecker, Primitive, RobotChecker, Scene, Shape, SphereChecker, SphereOptions,
};
use reach_planning::{
    BiRrt, DiscreteMotionValidator, Hybrid, JointSpace, LineBias, LinearPlanner, Path, PlanError,
    Planner, PotentialField, PotentialFieldOptions, Problem, Rrt, RrtConnect, RrtConnectOptions,
    Simplifier, Termination, Trajectory,
};
use std::f64::consts::{PI, TAU};

/// `d` shifted into [-pi, pi] (the test's own, independent of the crate's).
fn wrap(d: f64) -> f64 {
    let r = d.rem_euclid(TAU);
    if r > PI { r - TAU } else { r }
}

fn ring() -> JointSpace {
    JointSpace::new(vec![-1.0; 2], vec![1.0; 2])
        .unwrap()
        .with_continuous(vec![true, false])
        .unwrap()
}

proptest! {
    #[test]
    fn distance_is_the_short_way(a in -20.0..20.0f64, b in -20.0..20.0f64, y in -1.0..1.0f64) {
        let space = ring();
        let d = space.distance(&[a, y], &[b, y]);
        prop_assert!(d <= PI + 1e-12);
        prop_assert!((d - wrap(b - a).abs()).abs() < 1e-9);
        prop_assert!((space.distance(&[b, y], &[a, y]) - d).abs() < 1e-12);
        // A full turn is no distance at all.
        prop_assert!(space.distance(&[a, y], &[a + TAU, y]) < 1e-9);
    }

    #[test]
    fn interpolation_turns_the_short_way(
        a in -PI..PI, b in -PI..PI, t in 0.0..=1.0f64, y0 in -1.0..1.0f64, y1 in -1.0..1.0f64,
    ) {
        let space = ring();
        let (qa, qb) = ([a, y0], [b, y1]);
        let mut out = [0.0; 2];
        space.interpolate(&qa, &qb, 0.0, &mut out);
        prop_assert_eq!(out, qa);
        space.interpolate(&qa, &qb, 1.0, &mut out);
        prop_assert!(wrap(out[0] - b).abs() < 1e-9 && out[1] == y1);
        space.interpolate(&qa, &qb, t, &mut out);
        // On the short arc: a fraction t of the way from a, the rest to b.
        let short = wrap(b - a).abs();
        prop_assert!((wrap(out[0] - a).abs() - t * short).abs() < 1e-9);
        prop_assert!((wrap(b - out[0]).abs() - (1.0 - t) * short).abs() < 1e-9);
        prop_assert!((out[1] - ((1.0 - t) * y0 + t * y1)).abs() < 1e-12);
    }

    #[test]
    fn bounded_spaces_keep_the_plain_metric(a in -1.0..1.0f64, b in -1.0..1.0f64) {
        let space = JointSpace::new(vec![-1.0], vec![1.0]).unwrap();
        prop_assert_eq!(space.distance(&[a], &[b]), (a - b).abs());
        let mut out = [0.0];
        space.interpolate(&[a], &[b], 0.5, &mut out);
        prop_assert_eq!(out[0], 0.5 * a + 0.5 * b);
    }

    #[test]
    fn samples_lie_in_one_period(seed in 0u64..1000) {
        let space = ring();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut q = [0.0; 2];
        space.sample(&mut rng, &mut q);
        prop_assert!((-PI..PI).contains(&q[0]) && (-1.0..1.0).contains(&q[1]));
    }

    #[test]
    fn unwrapped_paths_step_the_short_way(raw in prop::collection::vec(-PI..PI, 2..12)) {
        let space = JointSpace::new(vec![-1.0], vec![1.0]).unwrap().with_continuous(vec![true]).unwrap();
        let mut path = Path::from_flat(1, raw.clone()).unwrap();
        space.unwrap_path(&mut path);
        prop_assert_eq!(path.first(), Some(&raw[..1]));
        for (w, r) in path.waypoints().zip(&raw) {
            prop_assert!(wrap(w[0] - r).abs() < 1e-9); // the same angle
        }
        for (a, b) in path.segments() {
            prop_assert!((b[0] - a[0]).abs() <= PI + 1e-12);
        }
    }
}

#[test]
fn continuous_joints_accept_any_angle_and_check_input() {
    let space = ring();
    assert!(space.contains(&[100.0, 0.0]));
    assert!(!space.contains(&[f64::NAN, 0.0]));
    assert!(matches!(
        space.check_state("start", &[0.0]),
        Err(PlanError::WrongLength {
            expected: 2,
            got: 1,
            ..
        })
    ));
    let mut q = [f64::INFINITY, 5.0];
    space.clamp(&mut q);
    assert!(q[0].is_finite() && q[1] == 1.0);
    let flags = JointSpace::new(vec![-1.0; 2], vec![1.0; 2])
        .unwrap()
        .with_continuous(vec![true]);
    assert!(matches!(
        flags,
        Err(PlanError::WrongLength {
            what: "continuous flags",
            ..
        })
    ));
    let half_open = JointSpace::from_limits(vec![0.0], vec![f64::INFINITY]);
    assert!(matches!(half_open, Err(PlanError::NonFinite { .. })));
    // The extent counts a continuous joint with its largest distance, pi.
    assert!((space.extent() - (PI * PI + 4.0).sqrt()).abs() < 1e-12);
}

/// The toy world: joint 0 continuous, joint 1 in [-1, 1]. A wall across the whole of joint
/// 1 at angle 0 (so the long way round is blocked), and one at the seam (angle pi) with a
/// gap for joint 1 above 0.5. Planners see the walls grown by `pad`.
fn toy_blocked(q: &[f64], pad: f64) -> bool {
    let a = wrap(q[0]);
    let at_zero = a.abs() < 0.2 + pad;
    let at_seam = (PI - a.abs()) < 0.1 + pad && q[1] < 0.5 + pad;
    at_zero || at_seam
}

const START: [f64; 2] = [2.6, 0.0];
const GOAL: [f64; 2] = [-2.6, 0.0];
/// The short way from START to GOAL turns 2 pi - 5.2 = 1.08 rad; the long way 5.2.
const LONG_WAY: f64 = 5.2;

/// Checks a returned path on the toy world: it starts at the start, ends at the goal
/// modulo 2 pi, is unwrapped, and every plain segment between waypoints is free at 0.005
/// rad of the unpadded walls.
fn check_toy_path(name: &str, path: &Path, goal: &[f64]) {
    assert_eq!(path.first(), Some(&START[..]), "{name}");
    let last = path.last().unwrap();
    assert!(
        wrap(last[0] - goal[0]).abs() < 1e-9 && last[1] == goal[1],
        "{name}: {last:?}"
    );
    let fine = path.resample(0.005).unwrap();
    for (a, b) in path.segments() {
        assert!((b[0] - a[0]).abs() <= PI + 1e-12, "{name}: not unwrapped");
    }
    for w in fine.waypoints() {
        assert!(!toy_blocked(w, 0.0), "{name}: {w:?} is in a wall");
    }
}

#[test]
fn every_planner_crosses_the_seam() {
    let pad = 1.01 / 32.0;
    let mut validity = |q: &[f64]| !toy_blocked(q, pad);
    let problem = Problem::new(ring(), START.to_vec(), GOAL.to_vec()).unwrap();
    let clearance = |q: &[f64]| {
        let a = wrap(q[0]);
        (a.abs() - 0.2).min(PI - a.abs() - 0.1).max(0.0)
    };
    let apf = PotentialField::new(PotentialFieldOptions::default(), clearance).unwrap();
    let mut planners: Vec<Box<dyn Planner>> = vec![
        Box::new(Rrt::default()),
        Box::new(BiRrt::default()),
        Box::new(RrtConnect::default()),
        Box::new(Hybrid::default()),
        Box::new(apf),
    ];
    for planner in &mut planners {
        for seed in 0..5 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut stop = Termination::iterations(20_000);
            let name = planner.name();
            let Ok(path) = planner.solve(&problem, &mut validity, &mut rng, &mut stop) else {
                // The potential field may stall against the seam wall: it must not go the
                // long way, which is blocked anyway; every sampling planner must succeed.
                assert_eq!(name, "apf", "{name} failed with seed {seed}");
                continue;
            };
            check_toy_path(name, &path, &GOAL);
            assert!(problem.is_goal(path.last().unwrap()), "{name}");
            // Through the seam: joint 0 ends unwrapped at 2 pi - 2.6 (a net turn of
            // +1.08 rad), never having crossed the wall at 0.
            let last = path.last().unwrap();
            assert!((last[0] - (TAU - 2.6)).abs() < 1e-9, "{name}: {last:?}");
        }
    }
}

#[test]
fn straight_lines_and_descents_take_the_seam_when_it_is_free() {
    let problem = Problem::new(ring(), START.to_vec(), GOAL.to_vec()).unwrap();
    let mut free = |_: &[f64]| true;
    let short = TAU - LONG_WAY;
    let apf = PotentialField::new(PotentialFieldOptions::default(), |_: &[f64]| 1.0).unwrap();
    let mut planners: Vec<Box<dyn Planner>> = vec![Box::new(LinearPlanner::new()), Box::new(apf)];
    for planner in &mut planners {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut stop = Termination::iterations(10_000);
        let path = planner
            .solve(&problem, &mut free, &mut rng, &mut stop)
            .unwrap();
        assert!(
            (path.length() - short).abs() < 1e-6,
            "{}: {}",
            planner.name(),
            path.length()
        );
        let last = path.last().unwrap();
        assert!((last[0] - (GOAL[0] + TAU)).abs() < 1e-9, "{last:?}"); // unwrapped past pi
    }
}

#[test]
fn simplified_and_timed_paths_stay_unwrapped() {
    let pad = 1.01 / 32.0;
    let mut validity = |q: &[f64]| !toy_blocked(q, pad);
    let space = ring();
    let problem = Problem::new(space.clone(), START.to_vec(), GOAL.to_vec()).unwrap();
    let mut planner = Rrt::default();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut path = planner
        .solve(
            &problem,
            &mut validity,
            &mut rng,
            &mut Termination::iterations(20_000),
        )
        .unwrap();
    let mut motion = DiscreteMotionValidator::default();
    let mut simplifier = Simplifier::new();
    simplifier.shortcut(&mut path, &space, &mut validity, &mut motion, &mut rng, 100);
    simplifier.reduce_vertices(&mut path, &space, &mut validity, &mut motion);
    check_toy_path("simplified", &path, &GOAL);
    let trajectory = Trajectory::new(&path, &[1.0, 1.0], &[2.0, 2.0]).unwrap();
    // Sampled finely, the timed motion never jumps (it turns through the seam, not back
    // the long way) and stays out of the walls.
    let steps = (trajectory.duration() / 1e-3).ceil() as usize;
    let mut prev = trajectory.sample(0.0).position;
    for k in 1..=steps {
        let q = trajectory.sample(k as f64 * 1e-3).position;
        assert!(
            (q[0] - prev[0]).abs() <= 1e-3 * 1.0 + 1e-9,
            "jump at step {k}"
        );
        assert!(!toy_blocked(&q, 0.0));
        prev = q;
    }
    assert!(wrap(prev[0] - GOAL[0]).abs() < 1e-9);
}

/// The Gen3 world: a box where the tool passes when joint 1 turns through the seam with
/// the arm reaching out, so the short way needs a detour over or round it.
fn gen3_world(start: &[f64]) -> Scene {
    let chain = arms::gen3();
    let mut seam = start.to_vec();
    seam[0] = PI;
    let tool = chain
        .forward_kinematics(&seam, &mut chain.new_data())
        .unwrap();
    let c = tool.translation.vector;
    let mut scene = Scene::new();
    let block = Primitive::new(
        Shape::cuboid([0.08, 0.08, 0.08]).unwrap(),
        Isometry3::translation(c.x, c.y, c.z),
    );
    scene.add("block", block).unwrap();
    scene
}

#[test]
fn gen3_plans_through_the_seam() {
    let chain = arms::gen3();
    let start = [2.6, 0.8, 0.0, 1.3, 0.0, 0.9, 0.0];
    let mut goal = start;
    goal[0] = -2.6;
    let scene = gen3_world(&start);
    let resolution = 1.0 / 128.0;
    let options = SphereOptions {
        padding: 0.02,
        ..Default::default()
    };
    let mut spheres = RobotChecker::<SphereChecker>::new(
        chain.clone(),
        arms::gen3_geometry(),
        scene.clone(),
        options,
    )
    .unwrap();
    let mut exact = RobotChecker::<ParryChecker>::new(
        chain.clone(),
        arms::gen3_geometry(),
        scene,
        Default::default(),
    )
    .unwrap();
    assert!(exact.is_free(&start) && exact.is_free(&goal));
    let space =
        JointSpace::from_limits(chain.lower_limits().to_vec(), chain.upper_limits().to_vec())
            .unwrap();
    assert_eq!(space.continuous(), &arms::CONTINUOUS);
    // The short way straight through the seam hits the box.
    let mut through = [0.0; 7];
    space.interpolate(&start, &goal, 0.5, &mut through);
    assert!((through[0] - PI).abs() < 1e-9 && !exact.is_free(&through));

    let problem = Problem::new(space, start.to_vec(), goal.to_vec()).unwrap();
    let motion = DiscreteMotionValidator::new(resolution).unwrap();
    // Uniform samples, and samples near the line through the seam (its short way).
    for line_bias in [None, Some(LineBias::default())] {
        let options = RrtConnectOptions {
            shortcut_attempts: 50,
            line_bias,
            ..Default::default()
        };
        let mut planner = RrtConnect::new(options)
            .unwrap()
            .with_motion_validator(motion.clone());
        for seed in 0..3 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut valid = |q: &[f64]| spheres.is_free(q);
            let path = planner
                .solve(
                    &problem,
                    &mut valid,
                    &mut rng,
                    &mut Termination::iterations(20_000),
                )
                .unwrap();
            assert_eq!(path.first(), Some(&start[..]));
            assert!(problem.is_goal(path.last().unwrap()));
            // Unwrapped: joint 1 runs from 2.6 on past pi to 2 pi - 2.6.
            assert!((path.last().unwrap()[0] - (TAU - 2.6)).abs() < 1e-9);
            // Well under the long way round (5.2 rad of joint 1 alone): joint 1 turns little
            // more than the short 1.08 rad.
            let turn: f64 = path.segments().map(|(a, b)| (b[0] - a[0]).abs()).sum();
            assert!(turn < 0.4 * LONG_WAY, "joint 1 turns {turn}");
            assert!(path.length() < LONG_WAY, "length {}", path.length());
            let fine = path.resample(0.005).unwrap();
            let bad = fine.waypoints().filter(|q| !exact.is_free(q)).count();
            assert_eq!(bad, 0, "seed {seed}: {bad} states in collision");
            let trajectory = Trajectory::new(&path, &arms::VELOCITY, &arms::ACCELERATION).unwrap();
            let end = trajectory.sample(trajectory.duration()).position;
            assert!(problem.is_goal(&end));
        }
    }
}
