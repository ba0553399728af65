//! Property tests: trajectory limits, interpolation, path tools, random worlds.
#![allow(clippy::needless_range_loop)] // joint indices read clearer in these checks

mod common;

use common::*;
use proptest::prelude::*;
use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_LOWER, PANDA_UPPER, PANDA_VELOCITY};
use reach_planning::{
    DiscreteMotionValidator, JointSpace, Path, PlanError, Planner, Problem, RrtConnect, Simplifier,
    StateValidityChecker, Termination, Trajectory,
};

fn panda_state() -> impl Strategy<Value = Vec<f64>> {
    (0..7usize)
        .map(|j| PANDA_LOWER[j]..=PANDA_UPPER[j])
        .collect::<Vec<_>>()
}

fn panda_path() -> impl Strategy<Value = Path> {
    // Repeat some waypoints so zero-length segments are exercised too.
    (
        prop::collection::vec(panda_state(), 1..6),
        prop::collection::vec(any::<bool>(), 6),
    )
        .prop_map(|(mut waypoints, repeat)| {
            let n = waypoints.len();
            for (i, r) in repeat.iter().enumerate().take(n) {
                if *r && i > 0 && i % 2 == 0 {
                    waypoints[i] = waypoints[i - 1].clone();
                }
            }
            Path::from_waypoints(&waypoints).unwrap()
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn trajectory_respects_limits_and_hits_waypoints(path in panda_path(), scale in 0.2f64..2.0) {
        let vmax: Vec<f64> = PANDA_VELOCITY.iter().map(|v| v * scale).collect();
        let amax: Vec<f64> = PANDA_ACCELERATION.iter().map(|a| a * scale).collect();
        let traj = Trajectory::new(&path, &vmax, &amax).unwrap();
        let total = traj.duration();
        prop_assert!(total.is_finite() && total >= 0.0);
        let begin = traj.sample(0.0);
        prop_assert_eq!(begin.position.as_slice(), path.first().unwrap());
        let end = traj.sample(total);
        prop_assert_eq!(end.position.as_slice(), path.last().unwrap());
        prop_assert!(end.velocity.iter().all(|v| *v == 0.0));

        let n = 400;
        let h = total / n as f64;
        let mut prev = traj.sample(0.0);
        for k in 1..=n {
            let t = k as f64 * h;
            let p = traj.sample(t);
            for j in 0..7 {
                prop_assert!(p.velocity[j].abs() <= vmax[j], "v[{}] = {} at t = {}", j, p.velocity[j], t);
                prop_assert!(p.acceleration[j].abs() <= amax[j], "a[{}] = {} at t = {}", j, p.acceleration[j], t);
                prop_assert!(p.position[j] >= PANDA_LOWER[j] - 1e-9 && p.position[j] <= PANDA_UPPER[j] + 1e-9);
                // Continuity: the state moves no faster than the limits allow.
                let slack = 1e-9 * (1.0 + total);
                prop_assert!((p.position[j] - prev.position[j]).abs() <= vmax[j] * h + slack);
                prop_assert!((p.velocity[j] - prev.velocity[j]).abs() <= amax[j] * h + slack);
            }
            prev = p;
        }
        // The arm is at rest at each waypoint it stops at.
        for (w, &t) in traj.waypoints().waypoints().zip(traj.waypoint_times()) {
            let p = traj.sample(t);
            for j in 0..7 {
                prop_assert!((p.position[j] - w[j]).abs() < 1e-9);
                prop_assert!(p.velocity[j].abs() < 1e-9);
            }
        }
    }

    #[test]
    fn trajectory_stays_on_the_path(path in panda_path()) {
        let traj = Trajectory::new(&path, &PANDA_VELOCITY, &PANDA_ACCELERATION).unwrap();
        let times = traj.waypoint_times();
        for k in 0..=100 {
            let t = traj.duration() * k as f64 / 100.0;
            let q = traj.sample(t).position;
            let seg = times.partition_point(|&s| s <= t).saturating_sub(1).min(times.len().saturating_sub(2));
            if let (Some(a), Some(b)) = (traj.waypoints().waypoint(seg), traj.waypoints().waypoint(seg + 1)) {
                prop_assert!(distance_to_segment(&q, a, b) < 1e-9);
            }
        }
    }

    #[test]
    fn interpolation_is_exact_at_the_ends_and_stays_between(a in panda_state(), b in panda_state(), t in 0.0f64..=1.0) {
        let space = panda_space();
        let mut out = vec![0.0; 7];
        space.interpolate(&a, &b, 0.0, &mut out);
        prop_assert_eq!(&out, &a);
        space.interpolate(&a, &b, 1.0, &mut out);
        prop_assert_eq!(&out, &b);
        space.interpolate(&a, &b, t, &mut out);
        for j in 0..7 {
            let (lo, hi) = (a[j].min(b[j]), a[j].max(b[j]));
            prop_assert!(out[j] >= lo - 1e-12 && out[j] <= hi + 1e-12);
        }
        let d = space.distance(&a, &b);
        prop_assert!((space.distance(&a, &out) - t * d).abs() < 1e-9);
    }

    #[test]
    fn segment_checks_visit_every_state_at_the_resolution(a in panda_state(), b in panda_state(), res in 0.01f64..0.5) {
        let space = panda_space();
        let mut visited = Vec::new();
        let mut record = |q: &[f64]| { visited.push(q.to_vec()); true };
        let mut motion = DiscreteMotionValidator::new(res).unwrap();
        prop_assert!(reach_planning::MotionValidator::is_motion_valid(&mut motion, &space, &mut record, &a, &b));
        prop_assert_eq!(visited.first().unwrap(), &b);
        let mut ts: Vec<f64> = visited.iter().map(|q| {
            let d = space.distance(&a, &b);
            if d == 0.0 { 1.0 } else { space.distance(&a, q) / d }
        }).collect();
        ts.sort_by(f64::total_cmp);
        let d = space.distance(&a, &b);
        let mut prev = 0.0;
        for t in ts {
            prop_assert!((t - prev) * d <= res + 1e-9);
            prev = t;
        }
    }

    #[test]
    fn resampling_keeps_the_path_and_bounds_the_spacing(path in panda_path(), res in 0.05f64..1.0) {
        let fine = path.resample(res).unwrap();
        prop_assert!((fine.length() - path.length()).abs() < 1e-9);
        prop_assert_eq!(fine.first(), path.first());
        prop_assert_eq!(fine.last(), path.last());
        for (a, b) in fine.segments() {
            let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
            prop_assert!(d <= res + 1e-9);
        }
        // The original waypoints are kept, in order.
        let mut it = fine.waypoints();
        for w in path.waypoints() {
            prop_assert!(it.any(|f| f == w));
        }
    }

    #[test]
    fn removing_collinear_waypoints_keeps_the_geometry(path in panda_path(), res in 0.05f64..1.0) {
        let mut fine = path.resample(res).unwrap();
        fine.remove_collinear(1e-9);
        prop_assert!(fine.len() <= path.len().max(1));
        prop_assert!((fine.length() - path.length()).abs() < 1e-6);
        prop_assert_eq!(fine.first(), path.first());
        prop_assert_eq!(fine.last(), path.last());
    }

    #[test]
    fn random_disc_worlds_give_valid_paths_or_timeouts(
        discs in prop::collection::vec((-2.5f64..2.5, -2.5f64..2.5, 0.1f64..0.8), 1..8),
        seed in any::<u64>(),
    ) {
        let space = JointSpace::new(vec![-3.0; 2], vec![3.0; 2]).unwrap();
        let (start, goal) = (vec![-2.8, -2.8], vec![2.8, 2.8]);
        let blocked = |q: &[f64], pad: f64| discs.iter().any(|(x, y, r)| (q[0] - x).hypot(q[1] - y) < r + pad);
        prop_assume!(!blocked(&start, JOINT_PAD) && !blocked(&goal, JOINT_PAD));
        let problem = Problem::new(space.clone(), start.clone(), goal.clone()).unwrap();
        for mut planner in tree_planners() {
            let mut valid = |q: &[f64]| !blocked(q, JOINT_PAD);
            match planner.solve(&problem, &mut valid, &mut rng(seed), &mut Termination::iterations(3000)) {
                Ok(path) => {
                    let verdict = recheck(&path, &space, &start, &goal, |q| !blocked(q, 0.0));
                    prop_assert!(verdict.is_ok(), "{}: {:?}", planner.name(), verdict);
                }
                Err(e) => prop_assert!(matches!(e, PlanError::Timeout { .. }), "{}: {}", planner.name(), e),
            }
        }
    }

    #[test]
    fn simplification_keeps_paths_valid_and_never_longer(seed in any::<u64>(), attempts in 0usize..60) {
        let world = maze();
        let problem = world.problem();
        let options = reach_planning::RrtConnectOptions { simplify: false, ..Default::default() };
        let mut planner = RrtConnect::new(options).unwrap();
        let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
        let raw = planner.solve(&problem, &mut valid, &mut rng(seed), &mut budget()).unwrap();
        let mut path = raw.clone();
        let mut tools = Simplifier::new();
        let mut motion = DiscreteMotionValidator::default();
        let checker: &mut dyn StateValidityChecker = &mut valid;
        tools.reduce_vertices(&mut path, &world.space, checker, &mut motion);
        let reduced = path.length();
        prop_assert!(reduced <= raw.length() + 1e-9);
        tools.shortcut(&mut path, &world.space, checker, &mut motion, &mut rng(seed ^ 1), attempts);
        prop_assert!(path.length() <= reduced + 1e-9);
        let verdict = recheck(&path, &world.space, &world.start, &world.goal, |q| !world.blocked(q, 0.0));
        prop_assert!(verdict.is_ok(), "{:?}", verdict);
    }

    #[test]
    fn same_seed_same_path(seed in any::<u64>()) {
        let world = door7();
        let problem = world.problem();
        let mut valid = |q: &[f64]| !world.blocked(q, JOINT_PAD);
        let a = RrtConnect::default().solve(&problem, &mut valid, &mut rng(seed), &mut budget()).unwrap();
        let b = RrtConnect::default().solve(&problem, &mut valid, &mut rng(seed), &mut budget()).unwrap();
        prop_assert_eq!(a, b);
    }
}

fn distance_to_segment(p: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let ab: f64 = a.iter().zip(b).map(|(x, y)| (y - x) * (y - x)).sum();
    let ap: f64 = p
        .iter()
        .zip(a)
        .zip(b)
        .map(|((p, x), y)| (p - x) * (y - x))
        .sum();
    let t = if ab > 0.0 {
        (ap / ab).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.iter()
        .zip(a)
        .zip(b)
        .map(|((p, x), y)| (p - (x + t * (y - x))).powi(2))
        .sum::<f64>()
        .sqrt()
}
