//! The jerk-limited time-optimal trajectories: limits at 1 kHz, the checked tube,
//! closed-form and numerical optimality references, blend fallback, the online step.

use proptest::prelude::*;
use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_VELOCITY};
use reach_planning::{
    BlendedPath, JointLimits, MotionState, OnlineTrajectory, Path, SmoothTrajectory, TimingOptions,
};

/// Franka's published jerk limits (rad/s^3).
const PANDA_JERK: [f64; 7] = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0];
const PERIOD: f64 = 0.001;
const REL: f64 = 1e-9;

fn panda(jerk: bool) -> JointLimits {
    JointLimits::new(
        &PANDA_VELOCITY,
        &PANDA_ACCELERATION,
        jerk.then_some(&PANDA_JERK[..]),
    )
    .unwrap()
}

fn samples(traj: &SmoothTrajectory) -> Vec<MotionState> {
    let n = (traj.duration() / PERIOD).ceil() as usize;
    (0..=n).map(|k| traj.sample(k as f64 * PERIOD)).collect()
}

/// Every sample's velocity, acceleration and jerk within the limits (relative `REL`).
fn assert_within(states: &[MotionState], limits: &JointLimits) {
    for (k, s) in states.iter().enumerate() {
        for j in 0..limits.dof() {
            assert!(
                s.velocity[j].abs() <= limits.velocity()[j] * (1.0 + REL),
                "v k={k} j={j}: {}",
                s.velocity[j]
            );
            assert!(
                s.acceleration[j].abs() <= limits.acceleration()[j] * (1.0 + REL),
                "a k={k} j={j}: {}",
                s.acceleration[j]
            );
            if let Some(jerk) = limits.jerk() {
                assert!(
                    s.jerk[j].abs() <= jerk[j] * (1.0 + REL),
                    "j k={k} j={j}: {}",
                    s.jerk[j]
                );
            }
        }
    }
}

/// Finite differences of consecutive samples agree with the reported derivatives (the
/// reported values are those of the curve actually sampled).
fn assert_consistent(states: &[MotionState], limits: &JointLimits) {
    for w in states.windows(2) {
        for j in 0..limits.dof() {
            let fd = (w[1].position[j] - w[0].position[j]) / PERIOD;
            let mean = 0.5 * (w[0].velocity[j] + w[1].velocity[j]);
            assert!(
                (fd - mean).abs() <= 0.5 * PERIOD * limits.acceleration()[j] * (1.0 + 1e-6) + 1e-9
            );
            let fa = (w[1].velocity[j] - w[0].velocity[j]) / PERIOD;
            assert!(
                fa.abs() <= limits.acceleration()[j] * (1.0 + 1e-6),
                "fd acceleration {fa}"
            );
        }
    }
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

fn dist_to_segment(p: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let ab: f64 = a.iter().zip(b).map(|(x, y)| (y - x) * (y - x)).sum();
    let t = if ab > 0.0 {
        (p.iter()
            .zip(a)
            .zip(b)
            .map(|((p, x), y)| (p - x) * (y - x))
            .sum::<f64>()
            / ab)
            .clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect();
    dist(p, &q)
}

/// Distance from `q` to what was checked: the planner's segments and the blend states
/// the validity checker saw.
fn tube_distance(q: &[f64], waypoints: &[Vec<f64>], checked: &[Vec<f64>]) -> f64 {
    let seg = waypoints
        .windows(2)
        .map(|w| dist_to_segment(q, &w[0], &w[1]));
    let pts = checked.iter().map(|c| dist(q, c));
    seg.chain(pts).fold(f64::INFINITY, f64::min)
}

fn random_path() -> impl Strategy<Value = Vec<Vec<f64>>> {
    (3usize..7)
        .prop_flat_map(|n| prop::collection::vec(prop::collection::vec(-0.6f64..0.6, 7), n))
        .prop_map(|steps| {
            let mut q = vec![0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.5];
            let mut out = vec![q.clone()];
            for step in steps {
                for (x, d) in q.iter_mut().zip(step) {
                    *x += d;
                }
                out.push(q.clone());
            }
            out
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn sampled_within_limits_and_tube(waypoints in random_path()) {
        let path = Path::from_waypoints(&waypoints).unwrap();
        let limits = panda(true);
        let options = TimingOptions::default();
        let mut checked = Vec::new();
        let mut record = |q: &[f64]| { checked.push(q.to_vec()); true };
        let traj = SmoothTrajectory::plan(&path, &limits, &options, &mut record).unwrap();
        let states = samples(&traj);
        assert_within(&states, &limits);
        assert_consistent(&states, &limits);
        // Starts at rest at the start, ends at rest at the goal.
        prop_assert_eq!(&states[0], &MotionState::at_rest(&waypoints[0]));
        let last = states.last().unwrap();
        prop_assert!(dist(&last.position, waypoints.last().unwrap()) < 1e-9);
        prop_assert!(last.velocity.iter().chain(&last.acceleration).all(|v| v.abs() < 1e-9));
        for s in &states {
            let d = tube_distance(&s.position, &waypoints, &checked);
            prop_assert!(d <= options.resolution / 2.0 + 1e-9, "sample {} off the checked tube", d);
        }
    }
}

#[test]
fn straight_segment_equals_closed_form() {
    // Joint 2 limits the move: v = 2.175 / 1, a = 7.5 / 1 (its direction is 1 of 1.5 rad).
    let mut goal = [0.0; 7];
    goal[1] = 1.5;
    goal[0] = 0.3;
    let path = Path::from_waypoints(&[[0.0; 7], goal]).unwrap();
    let len = dist(&[0.0; 7], &goal);
    let u: Vec<f64> = goal.iter().map(|g| g / len).collect();
    let scalar = |lim: &[f64]| {
        u.iter()
            .zip(lim)
            .filter(|(d, _)| d.abs() > 0.0)
            .map(|(d, l)| l / d.abs())
            .fold(f64::INFINITY, f64::min)
    };
    let (v, a, j) = (
        scalar(&PANDA_VELOCITY),
        scalar(&PANDA_ACCELERATION),
        scalar(&PANDA_JERK),
    );
    assert!(v * v / a < len, "the velocity limit is reached");
    let free = &mut |_: &[f64]| true;
    let opts = TimingOptions::default();
    let va = SmoothTrajectory::plan(&path, &panda(false), &opts, free).unwrap();
    assert!(
        (va.duration() - (len / v + v / a)).abs() < 1e-6 * va.duration(),
        "{}",
        va.duration()
    );
    let vaj = SmoothTrajectory::plan(&path, &panda(true), &opts, free).unwrap();
    assert!(
        (vaj.duration() - (len / v + v / a + a / j)).abs() < 1e-6 * vaj.duration(),
        "{}",
        vaj.duration()
    );
    // Short: a triangle without jerk limits, 2 sqrt(L / a).
    let short = Path::from_waypoints(&[[0.0; 7], [0.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0]]).unwrap();
    let t = SmoothTrajectory::plan(&short, &panda(false), &opts, free).unwrap();
    assert!((t.duration() - 2.0 * (0.2f64 / 7.5).sqrt()).abs() < 1e-9);
    // With jerk: no faster than the jerk-limited optimum, and at most a / j above the triangle.
    let tj = SmoothTrajectory::plan(&short, &panda(true), &opts, free).unwrap();
    assert!(
        tj.duration() >= t.duration() && tj.duration() <= t.duration() + 2.0 * 7.5 / 3750.0 + 1e-9
    );
    assert_within(&samples(&vaj), &panda(true));
}

/// Fine-grid numerical integration of the same velocity and acceleration limits along the
/// same geometric path: the fastest profile below the velocity limit curve, forward at
/// the largest and backward at the smallest admissible path acceleration.
fn reference_duration(path: &BlendedPath, limits: &JointLimits, n: usize) -> f64 {
    let dof = path.dof();
    let len = path.length();
    let h = len / n as f64;
    let (mut q, mut d1, mut d2, mut d3) = (
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
        vec![0.0; dof],
    );
    let mut geo = Vec::with_capacity(n + 1);
    for i in 0..=n {
        path.derivatives_into(i as f64 * h, &mut q, &mut d1, &mut d2, &mut d3);
        geo.push((d1.clone(), d2.clone()));
    }
    let bounds = |i: usize, x: f64| -> (f64, f64, f64) {
        let (d1, d2) = &geo[i];
        let (mut lo, mut hi, mut cap) = (f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY);
        for j in 0..dof {
            let (v, a) = (limits.velocity()[j], limits.acceleration()[j]);
            if d1[j].abs() > 1e-9 {
                cap = cap.min((v / d1[j]).powi(2));
                let (b1, b2) = ((-a - d2[j] * x) / d1[j], (a - d2[j] * x) / d1[j]);
                lo = lo.max(b1.min(b2));
                hi = hi.min(b1.max(b2));
            } else if d2[j].abs() > 0.0 {
                cap = cap.min(a / d2[j].abs());
            }
        }
        (lo, hi, cap)
    };
    // Velocity limit curve, including the acceleration limit (bisection on x).
    let mvc: Vec<f64> = (0..=n)
        .map(|i| {
            let cap = bounds(i, 0.0).2;
            let (mut a, mut b) = (0.0, cap.min(1e3));
            if bounds(i, b).0 <= bounds(i, b).1 {
                return b;
            }
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                let (lo, hi, _) = bounds(i, m);
                if lo <= hi { a = m } else { b = m }
            }
            a
        })
        .collect();
    let mut fwd = vec![0.0; n + 1];
    for i in 0..n {
        let (_, hi, _) = bounds(i, fwd[i]);
        fwd[i + 1] = (fwd[i] + 2.0 * h * hi).clamp(0.0, mvc[i + 1]);
    }
    let mut bwd = vec![0.0; n + 1];
    for i in (0..n).rev() {
        let (lo, _, _) = bounds(i + 1, bwd[i + 1]);
        bwd[i] = (bwd[i + 1] - 2.0 * h * lo).clamp(0.0, mvc[i]);
    }
    let x: Vec<f64> = fwd.iter().zip(&bwd).map(|(a, b)| a.min(*b)).collect();
    x.windows(2)
        .map(|w| 2.0 * h / (w[0].sqrt() + w[1].sqrt()).max(1e-12))
        .sum()
}

#[test]
fn multi_waypoint_duration_within_two_percent_of_reference() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    for _ in 0..8 {
        let waypoints = random_path().new_tree(&mut runner).unwrap().current();
        let path = Path::from_waypoints(&waypoints).unwrap();
        let free = &mut |_: &[f64]| true;
        let opts = TimingOptions::default();
        for jerk in [false, true] {
            let traj = SmoothTrajectory::plan(&path, &panda(jerk), &opts, free).unwrap();
            let reference = reference_duration(traj.path(), &panda(false), 40_000);
            let ratio = traj.duration() / reference;
            assert!(
                (ratio - 1.0).abs() <= 0.02,
                "jerk {jerk}: {} vs reference {reference}",
                traj.duration()
            );
        }
    }
}

#[test]
fn colliding_blend_falls_back_and_the_result_is_valid() {
    // A square corner in joints 0 and 1; an obstacle ball at the inside of corner 1 only.
    let waypoints = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [2.0, 1.0, 0.0],
    ];
    let path = Path::from_waypoints(&waypoints).unwrap();
    let ball = [0.93, 0.07, 0.0];
    let mut validity = |q: &[f64]| dist(q, &ball) > 0.06;
    let limits = JointLimits::new(&[2.0; 3], &[10.0; 3], Some(&[5000.0; 3])).unwrap();
    let opts = TimingOptions {
        resolution: 0.005,
        ..TimingOptions::default()
    };
    let traj = SmoothTrajectory::plan(&path, &limits, &opts, &mut validity).unwrap();
    let corners = traj.path().corners();
    assert!(
        corners[0].used < corners[0].requested,
        "the blend at the ball shrinks"
    );
    assert_eq!(
        corners[1].used, corners[1].requested,
        "the free corner keeps its blend"
    );
    let states = samples(&traj);
    assert_within(&states, &limits);
    for s in &states {
        assert!(validity(&s.position), "sample {:?} collides", s.position);
    }
    // A wall everywhere off the straight segments: exact corners, the arm stops there.
    let mut on_segments = |q: &[f64]| {
        waypoints
            .windows(2)
            .any(|w| dist_to_segment(q, &w[0], &w[1]) < 1e-12)
    };
    let traj = SmoothTrajectory::plan(&path, &limits, &opts, &mut on_segments).unwrap();
    assert!(traj.path().corners().iter().all(|c| c.used == 0.0));
    let states = samples(&traj);
    assert_within(&states, &limits);
    assert!(states.iter().all(|s| on_segments(&s.position)));
}

#[test]
fn online_step_follows_a_moving_target_within_limits() {
    let limits = panda(true);
    let mut online = OnlineTrajectory::new(&limits, PERIOD).unwrap();
    let mut state = MotionState::at_rest(&[0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.5]);
    let mut next = MotionState::new(7);
    let mut target = MotionState::new(7);
    let mut prev_acc = state.acceleration.clone();
    for k in 0..3000 {
        let t = k as f64 * PERIOD;
        // A target circling on joints 0 and 2 (a turntable-like intercept point).
        let w = 0.5;
        target.position.copy_from_slice(&[
            0.6 * (w * t).cos(),
            -0.3,
            0.6 * (w * t).sin(),
            -1.8,
            0.1,
            1.6,
            0.4,
        ]);
        target.velocity.fill(0.0);
        target.velocity[0] = -0.6 * w * (w * t).sin();
        target.velocity[2] = 0.6 * w * (w * t).cos();
        target.acceleration.fill(0.0);
        target.acceleration[0] = -0.6 * w * w * (w * t).cos();
        target.acceleration[2] = -0.6 * w * w * (w * t).sin();
        online.step(&state, &target, &mut next).unwrap();
        for j in 0..7 {
            assert!(next.velocity[j].abs() <= PANDA_VELOCITY[j] * (1.0 + REL));
            assert!(next.acceleration[j].abs() <= PANDA_ACCELERATION[j] * (1.0 + REL));
            // The acceleration changes by at most jerk x period per step.
            assert!(
                (next.acceleration[j] - prev_acc[j]).abs() <= PANDA_JERK[j] * PERIOD * (1.0 + 1e-6)
            );
        }
        prev_acc.copy_from_slice(&next.acceleration);
        std::mem::swap(&mut state, &mut next);
    }
    assert!(
        dist(&state.position, &target.position) < 1e-3,
        "caught up with the target"
    );
}
