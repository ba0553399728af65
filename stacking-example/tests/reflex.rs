//! The simulated arm checks what libfranka checks on every 1 ms command: a trajectory with
//! an acceleration step (a trapezoid) is refused with a reflex naming the joint and the
//! quantity, a jerk-limited one runs, and a trajectory must continue the arm's state (a
//! small jump, or a start at rest while the arm moves, is refused).

use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_JERK, PANDA_NEUTRAL, PANDA_VELOCITY};
use reach_planning::{JointLimits, Path, SmoothTrajectory, TimingOptions, Trajectory};
use reach_stacking::hardware::{Arm, COMMAND_PERIOD, CommandMonitor, Reflex};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::sim::{SimArm, SimError, Simulation};
use reach_stacking::trajectory::{Interpolation, JointTrajectory, WaypointTrajectory};

fn empty_scene() -> SceneConfig {
    let mut scene = SceneConfig::default();
    scene.blocks.static_per_team = 0;
    scene.blocks.dynamic_count = 0;
    scene
}

fn goal() -> [f64; 7] {
    let mut q = PANDA_NEUTRAL;
    q[0] += 0.8;
    q[1] += 0.4;
    q[3] -= 0.3;
    q
}

fn reflexes(sim: &Simulation) -> usize {
    sim.world().reflex_errors(Team::Blue).unwrap()
}

#[test]
fn a_trapezoid_is_refused_on_its_acceleration_step() {
    let sim = Simulation::new(&empty_scene(), 0).unwrap();
    let mut robot = sim.robot(Team::Blue).unwrap();
    let start = robot.arm.state().unwrap().position;
    let path = Path::from_waypoints(&[start, goal()]).unwrap();
    let trapezoid = Trajectory::new(&path, &PANDA_VELOCITY, &PANDA_ACCELERATION).unwrap();
    let err = robot.arm.execute(Box::new(trapezoid)).unwrap_err();
    // An acceleration step seen through the differences takes 2 ms: a jerk of a / 2 ms, at
    // most the limit from rest (Franka's jerk limits allow 2 ms from 0 to the acceleration
    // limit), twice it where the trapezoid switches from +a to -a.
    let reflex = SimArm::reflex(&err).expect("a reflex");
    let Reflex::JerkLimit { joint, jerk, limit } = reflex else {
        panic!("{err}");
    };
    assert!(jerk.abs() > limit, "{reflex}");
    assert_eq!(limit, PANDA_JERK[joint]);
    assert!(err.to_string().contains(&format!("joint {joint}")), "{err}");
    assert!(err.to_string().contains("jerk"), "{err}");
    assert_eq!(reflexes(&sim), 1);
    // The arm stopped on the refused command, on the way.
    let here = robot.arm.state().unwrap();
    assert!(here.position[0] > start[0] && here.position[0] < goal()[0] - 1e-3);
    assert_eq!(here.velocity, [0.0; 7]);
    assert!(!robot.arm.is_moving().unwrap());
}

#[test]
fn a_jerk_limited_trajectory_runs_to_its_goal() {
    let sim = Simulation::new(&empty_scene(), 0).unwrap();
    let mut robot = sim.robot(Team::Blue).unwrap();
    let start = robot.arm.state().unwrap().position;
    let mut back = goal();
    back[2] += 0.5;
    let path = Path::from_waypoints(&[start, goal(), back]).unwrap();
    let limits = JointLimits::new(&PANDA_VELOCITY, &PANDA_ACCELERATION, Some(&PANDA_JERK)).unwrap();
    let smooth = SmoothTrajectory::plan(
        &path,
        &limits,
        &TimingOptions::default(),
        &mut |_: &[f64]| true,
    )
    .unwrap();
    // Not a slow one: the controller sees a joint near one of its limits.
    let mut m = CommandMonitor::at_rest(start);
    let (mut q, mut peak) = ([0.0; 7], 0.0f64);
    for k in 1..=(smooth.duration() / COMMAND_PERIOD) as usize {
        JointTrajectory::position_into(&smooth, k as f64 * COMMAND_PERIOD, &mut q);
        m.command(&q).unwrap();
        let (_, v, a) = m.state();
        for j in 0..7 {
            peak = peak.max(v[j].abs() / PANDA_VELOCITY[j]);
            peak = peak.max(a[j].abs() / PANDA_ACCELERATION[j]);
        }
    }
    assert!(peak > 0.9, "peak {peak} of a limit");
    robot.arm.execute(Box::new(smooth)).unwrap();
    let end = robot.arm.state().unwrap();
    for (q, goal) in end.position.iter().zip(back) {
        assert!((q - goal).abs() < 1e-9);
    }
    assert_eq!(end.velocity, [0.0; 7]);
    assert_eq!(reflexes(&sim), 0);
}

#[test]
fn a_trajectory_must_continue_the_arm_state() {
    let sim = Simulation::new(&empty_scene(), 0).unwrap();
    let mut robot = sim.robot(Team::Blue).unwrap();
    let start = robot.arm.state().unwrap().position;
    // A jump of 15 urad, inside the start tolerance: 15 rad/s^2 (joint 6 allows 20) but
    // 15000 rad/s^3 (it allows 10000) in one command.
    let mut near = start;
    near[5] += 1.5e-5;
    let err = robot
        .arm
        .execute(Box::new(WaypointTrajectory::hold(near, 0.1).unwrap()))
        .unwrap_err();
    assert!(
        matches!(
            SimArm::reflex(&err),
            Some(Reflex::JerkLimit { joint: 5, .. })
        ),
        "{err}"
    );
    // Farther off, the trajectory is refused before it starts.
    let mut far = start;
    far[2] += 0.1;
    let err = robot
        .arm
        .execute(Box::new(WaypointTrajectory::hold(far, 0.1).unwrap()))
        .unwrap_err();
    assert!(
        matches!(err, SimError::TrajectoryStart { joint: 2, .. }),
        "{err}"
    );
    // While the arm moves, a new trajectory starting at rest where the arm is breaks the
    // acceleration or jerk on its first command.
    let quintic =
        WaypointTrajectory::new(vec![0.0, 1.0], vec![start, goal()], Interpolation::Smooth)
            .unwrap();
    robot.arm.start(Box::new(quintic)).unwrap();
    use reach_stacking::hardware::Clock;
    robot.clock.wait(0.3).unwrap();
    let here = robot.arm.state().unwrap().position;
    let again = WaypointTrajectory::timed(&[here, goal()], 1.0).unwrap();
    robot.arm.start(Box::new(again)).unwrap();
    robot.clock.wait(0.01).unwrap();
    let err = robot.arm.is_moving().unwrap_err();
    assert!(
        matches!(
            SimArm::reflex(&err),
            Some(Reflex::AccelerationLimit { .. } | Reflex::JerkLimit { .. })
        ),
        "{err}"
    );
    assert_eq!(reflexes(&sim), 2, "the refused start is no reflex");
}

#[test]
fn a_stop_while_moving_brakes_within_the_limits() {
    let sim = Simulation::new(&empty_scene(), 0).unwrap();
    let mut robot = sim.robot(Team::Blue).unwrap();
    let start = robot.arm.state().unwrap().position;
    let quintic =
        WaypointTrajectory::new(vec![0.0, 1.0], vec![start, goal()], Interpolation::Smooth)
            .unwrap();
    robot.arm.start(Box::new(quintic)).unwrap();
    use reach_stacking::hardware::Clock;
    robot.clock.wait(0.4).unwrap();
    let moving = robot.arm.state().unwrap();
    assert!(moving.velocity[0] > 0.5);
    robot.arm.stop().unwrap();
    let mut waited = 0.0;
    while robot.arm.is_moving().unwrap() {
        robot.clock.wait(0.01).unwrap();
        waited += 0.01;
        assert!(waited < 1.0, "still braking");
    }
    let rest = robot.arm.state().unwrap();
    assert_eq!(rest.velocity, [0.0; 7]);
    // Past where it was: it braked rather than froze.
    assert!(rest.position[0] > moving.position[0] + 0.01);
    assert_eq!(reflexes(&sim), 0);
}

#[test]
fn the_monitor_differences_the_commands_as_libfranka_does() {
    // A constant jerk from rest: positions j t^3 / 6 at each millisecond.
    let mut m = CommandMonitor::at_rest(PANDA_NEUTRAL);
    let jerk = 0.9 * PANDA_JERK[1];
    for k in 1..=3 {
        let t = k as f64 * COMMAND_PERIOD;
        let mut q = PANDA_NEUTRAL;
        q[1] += jerk * t * t * t / 6.0;
        m.command(&q).unwrap();
    }
    let (_, v, a) = m.state();
    // Backward differences of j t^3 / 6 at 3 ms.
    let p = COMMAND_PERIOD;
    let v_expected = jerk * (27.0 - 8.0) * p * p / 6.0;
    assert!((v[1] - v_expected).abs() < 1e-9 * v_expected.max(1.0));
    let a_expected = jerk * ((27.0 - 8.0) - (8.0 - 1.0)) * p / 6.0;
    assert!((a[1] - a_expected).abs() < 1e-6);
    // A single step whose third difference is 1.2 times the limit is refused.
    let mut m = CommandMonitor::at_rest(PANDA_NEUTRAL);
    let mut q = PANDA_NEUTRAL;
    q[1] += 1.2 * PANDA_JERK[1] * p * p * p;
    let err = m.command(&q).unwrap_err();
    assert!(matches!(err, Reflex::JerkLimit { joint: 1, .. }), "{err}");
}
