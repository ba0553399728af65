//! The online jerk-limited step's own solver: time optimality against `rsruckig` (an
//! independent implementation of the same problem), limits and consistency at 1 kHz, and
//! reaching static and moving targets.

use proptest::prelude::*;
use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_VELOCITY};
use reach_planning::{JointLimits, MotionState, OnlineStatus, OnlineTrajectory};
use rsruckig::prelude::{
    InputParameter, OutputParameter, Ruckig, Synchronization, ThrowErrorHandler,
};

const PANDA_JERK: [f64; 7] = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0];
const PERIOD: f64 = 0.001;
const REL: f64 = 1e-9;

fn panda() -> JointLimits {
    JointLimits::new(&PANDA_VELOCITY, &PANDA_ACCELERATION, Some(&PANDA_JERK)).unwrap()
}

/// A state inside the limits that can also come to rest acceleration within them: velocity
/// and acceleration as fractions of the limits, the acceleration shrunk where it would
/// carry the velocity past its limit.
fn state(l: &JointLimits, q: &[f64], v: &[f64], a: &[f64]) -> MotionState {
    let mut s = MotionState::at_rest(q);
    for j in 0..l.dof() {
        let (vm, am, jm) = (l.velocity()[j], l.acceleration()[j], l.jerk().unwrap()[j]);
        let v = v[j] * vm;
        // `|v + a |a| / 2J| <= V`: the largest |a| with that sign.
        let room = if a[j] >= 0.0 { vm - v } else { vm + v };
        let amax = (2.0 * jm * room.max(0.0)).sqrt().min(am);
        s.velocity[j] = v;
        s.acceleration[j] = a[j] * amax;
    }
    s
}

fn ruckig_duration(
    l: &JointLimits,
    current: &MotionState,
    target: &MotionState,
    sync: bool,
) -> f64 {
    let dof = l.dof();
    let mut input = InputParameter::new(Some(dof));
    input.max_velocity.copy_from_slice(l.velocity());
    input.max_acceleration.copy_from_slice(l.acceleration());
    input.max_jerk.copy_from_slice(l.jerk().unwrap());
    input.synchronization = if sync {
        Synchronization::Time
    } else {
        Synchronization::None
    };
    input.current_position.copy_from_slice(&current.position);
    input.current_velocity.copy_from_slice(&current.velocity);
    input
        .current_acceleration
        .copy_from_slice(&current.acceleration);
    input.target_position.copy_from_slice(&target.position);
    input.target_velocity.copy_from_slice(&target.velocity);
    let mut otg = Ruckig::<0, ThrowErrorHandler>::new(Some(dof), PERIOD);
    let mut output = OutputParameter::new(Some(dof));
    otg.update(&input, &mut output).unwrap();
    output.trajectory.get_duration()
}

fn within(s: &MotionState, l: &JointLimits) -> Result<(), String> {
    for j in 0..l.dof() {
        let checks = [
            ("v", s.velocity[j], l.velocity()[j]),
            ("a", s.acceleration[j], l.acceleration()[j]),
            ("j", s.jerk[j], l.jerk().unwrap()[j]),
        ];
        for (what, x, m) in checks {
            if x.abs() > m * (1.0 + REL) {
                return Err(format!("{what} joint {j}: {x} past {m}"));
            }
        }
    }
    Ok(())
}

fn unit7() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-1.0f64..1.0, 7)
}

fn q7() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-1.5f64..1.5, 7)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// From any admissible state to any target position and velocity, the first step's
    /// motion lasts what `rsruckig` computes: time optimal per joint, and synchronised.
    #[test]
    fn duration_equals_ruckig(q0 in q7(), v0 in unit7(), a0 in unit7(), qf in q7(), vf in unit7(), sync in any::<bool>()) {
        let l = panda();
        let current = state(&l, &q0, &v0, &a0);
        let vf: Vec<f64> = vf.iter().zip(l.velocity()).map(|(f, v)| 0.9 * f * v).collect();
        let mut target = MotionState::at_rest(&qf);
        target.velocity.copy_from_slice(&vf);
        let mut online = OnlineTrajectory::new(&l, PERIOD).unwrap();
        if !sync {
            online = online.unsynchronized();
        }
        let mut next = MotionState::new(7);
        online.step(&current, &target, &mut next).unwrap();
        let reference = ruckig_duration(&l, &current, &target, sync);
        prop_assert!(
            (online.motion_duration() - reference).abs() <= 1e-6 * (1.0 + reference),
            "ours {} vs rsruckig {reference}", online.motion_duration()
        );
        prop_assert!(within(&next, &l).is_ok(), "{:?}", within(&next, &l));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Stepping at 1 kHz towards a target moving at constant velocity: every sample within
    /// the limits, consistent with its neighbours (finite differences), and the target's
    /// moving state reached (within the last period, then moving on at its velocity).
    #[test]
    fn follows_a_moving_target_within_limits(q0 in q7(), v0 in unit7(), a0 in unit7(), qf in q7(), vf in unit7(), sync in any::<bool>()) {
        let l = panda();
        let mut current = state(&l, &q0, &v0, &a0);
        let mut target = MotionState::at_rest(&qf);
        for (t, (f, v)) in target.velocity.iter_mut().zip(vf.iter().zip(l.velocity())) {
            *t = 0.3 * f * v;
        }
        let mut online = OnlineTrajectory::new(&l, PERIOD).unwrap();
        if !sync {
            online = online.unsynchronized();
        }
        let mut next = MotionState::new(7);
        let mut reached_at = None;
        for k in 0..6000 {
            for (p, v) in target.position.iter_mut().zip(&target.velocity) {
                *p += v * PERIOD;
            }
            let status = online.step(&current, &target, &mut next).unwrap();
            prop_assert!(within(&next, &l).is_ok(), "step {k}: {:?}", within(&next, &l));
            for j in 0..7 {
                let dv = next.velocity[j] - current.velocity[j];
                let mean_a = 0.5 * (next.acceleration[j] + current.acceleration[j]);
                prop_assert!((dv - mean_a * PERIOD).abs() <= 0.5 * l.jerk().unwrap()[j] * PERIOD * PERIOD + 1e-9);
                let dq = next.position[j] - current.position[j];
                let mean_v = 0.5 * (next.velocity[j] + current.velocity[j]);
                prop_assert!((dq - mean_v * PERIOD).abs() <= l.acceleration()[j] * PERIOD * PERIOD + 1e-9);
            }
            std::mem::swap(&mut current, &mut next);
            if status == OnlineStatus::Reached {
                reached_at = Some(k);
                break;
            }
        }
        prop_assert!(reached_at.is_some(), "never reached");
        for j in 0..7 {
            // Reached within the last period, then moving on at the target's velocity.
            let lead = target.velocity[j].abs() * PERIOD;
            prop_assert!((current.position[j] - target.position[j]).abs() <= lead + 1e-9);
            prop_assert!((current.velocity[j] - target.velocity[j]).abs() < 1e-9);
            prop_assert!(current.acceleration[j].abs() < 1e-9);
        }
    }
}

/// A joint already at its target, at rest, stays exactly there.
#[test]
fn at_the_target_nothing_moves() {
    let l = panda();
    let here = MotionState::at_rest(&[0.1, -0.2, 0.3, -1.5, 0.0, 1.2, 0.7]);
    let mut online = OnlineTrajectory::new(&l, PERIOD).unwrap();
    let mut next = MotionState::new(7);
    assert_eq!(
        online.step(&here, &here, &mut next).unwrap(),
        OnlineStatus::Reached
    );
    assert_eq!(next, here);
    assert_eq!(online.motion_duration(), 0.0);
}

/// A target acceleration is Ruckig's general problem: still solved (by `rsruckig`), and
/// the state reached.
#[test]
fn target_with_acceleration_is_reached() {
    let l = JointLimits::new(&[2.0], &[10.0], Some(&[5000.0])).unwrap();
    let mut online = OnlineTrajectory::new(&l, PERIOD).unwrap();
    let mut current = MotionState::at_rest(&[0.0]);
    let mut next = MotionState::new(1);
    let mut target = MotionState::at_rest(&[0.5]);
    target.velocity[0] = 0.5;
    target.acceleration[0] = 1.0;
    let mut reached = false;
    for _ in 0..3000 {
        if online.step(&current, &target, &mut next).unwrap() == OnlineStatus::Reached {
            reached = true;
        }
        within(&next, &l).unwrap();
        std::mem::swap(&mut current, &mut next);
        if reached {
            break;
        }
    }
    assert!(reached);
    assert!((current.velocity[0] - 0.5).abs() < 0.01);
}

/// Targets at rest acceleration from admissible states are this crate's solver's: over
/// many random cases almost none go to the `rsruckig` fallback (a duration the seven-segment
/// family cannot match), and those that do still match its duration.
#[test]
fn own_solver_handles_nearly_every_case() {
    use proptest::strategy::ValueTree;
    let l = panda();
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let cases = (q7(), unit7(), unit7(), q7(), unit7());
    let (mut fallbacks, n) = (0, 400);
    for _ in 0..n {
        let (q0, v0, a0, qf, vf) = cases.new_tree(&mut runner).unwrap().current();
        let current = state(&l, &q0, &v0, &a0);
        let mut target = MotionState::at_rest(&qf);
        for (t, (f, v)) in target.velocity.iter_mut().zip(vf.iter().zip(l.velocity())) {
            *t = 0.9 * f * v;
        }
        let mut online = OnlineTrajectory::new(&l, PERIOD).unwrap();
        let mut next = MotionState::new(7);
        online.step(&current, &target, &mut next).unwrap();
        fallbacks += usize::from(online.used_fallback());
    }
    assert!(fallbacks * 50 <= n, "{fallbacks} of {n} fell back");
}

/// Towards a target that does not change, stepping from the returned states continues the
/// motion solved first; solving afresh every step (a new generator each time) gives the
/// same samples per joint (every tail of a time-optimal motion is time optimal) and, when
/// synchronised, the same remaining duration (the slowest joint's), within the limits.
#[test]
fn continuing_equals_solving_afresh() {
    let l = panda();
    let start = state(
        &l,
        &[0.0, 0.2, -0.3, -1.5, 0.1, 1.0, 0.4],
        &[0.2, -0.1, 0.0, 0.3, 0.0, -0.2, 0.1],
        &[0.5, 0.0, -0.5, 0.2, 0.0, 0.0, 0.9],
    );
    // At rest: a joint that arrives early stays there either way.
    let target = MotionState::at_rest(&[0.6, -0.2, 0.3, -1.0, 0.4, 1.4, -0.2]);
    for sync in [false, true] {
        let make = || {
            let o = OnlineTrajectory::new(&l, PERIOD).unwrap();
            if sync { o } else { o.unsynchronized() }
        };
        let mut kept = make();
        let (mut a, mut b) = (start.clone(), start.clone());
        let (mut na, mut nb) = (MotionState::new(7), MotionState::new(7));
        let mut reached = false;
        for k in 0..2000 {
            let sa = kept.step(&a, &target, &mut na).unwrap();
            let mut fresh = make();
            let sb = fresh.step(&b, &target, &mut nb).unwrap();
            assert!(!kept.used_fallback() && !fresh.used_fallback());
            within(&na, &l).unwrap();
            let (dk, df) = (kept.motion_duration(), fresh.motion_duration());
            assert!((dk - df).abs() < 1e-6, "step {k}: {dk} vs {df}");
            if !sync {
                assert_eq!(sa, sb, "step {k}");
                for j in 0..7 {
                    let d = [
                        na.position[j] - nb.position[j],
                        na.velocity[j] - nb.velocity[j],
                        na.acceleration[j] - nb.acceleration[j],
                    ];
                    assert!(
                        d[0].abs() < 1e-9 && d[1].abs() < 1e-7 && d[2].abs() < 1e-5,
                        "step {k} joint {j}: {d:?}"
                    );
                }
            }
            std::mem::swap(&mut a, &mut na);
            std::mem::swap(&mut b, &mut nb);
            if sa == OnlineStatus::Reached {
                reached = true;
                break;
            }
        }
        assert!(reached, "sync {sync}");
        assert_eq!(a, target);
    }
}
