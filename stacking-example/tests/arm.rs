//! The simulated arm's controller: it refuses jumps, stops on limit violations, runs
//! trajectories in the background, and every touch of the environment is counted.

mod common;

use nalgebra::{Isometry3, Vector3};
use reach_kinematics::robots;
use reach_stacking::hardware::{Arm, Clock, Gripper};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::sim::{ArmFault, PartKind, SimError, Simulation};
use reach_stacking::trajectory::{Interpolation, WaypointTrajectory};

fn empty_scene() -> SceneConfig {
    let mut scene = SceneConfig::default();
    scene.blocks.static_per_team = 0;
    scene.blocks.dynamic_count = 0;
    scene
}

#[test]
fn a_trajectory_must_start_where_the_arm_is() {
    let sim = Simulation::new(&empty_scene(), 0).unwrap();
    let mut robot = sim.robot(Team::Blue).unwrap();
    let mut elsewhere = robot.arm.state().unwrap().position;
    elsewhere[2] += 0.1;
    let traj = WaypointTrajectory::hold(elsewhere, 1.0).unwrap();
    let err = robot.arm.execute(Box::new(traj)).unwrap_err();
    assert!(
        matches!(err, SimError::TrajectoryStart { joint: 2, .. }),
        "{err}"
    );
    assert_eq!(robot.clock.now(), 0.0, "a refused trajectory takes no time");
}

#[test]
fn a_too_fast_trajectory_trips_the_velocity_reflex_and_the_arm_stops() {
    let sim = Simulation::new(&empty_scene(), 0).unwrap();
    let mut robot = sim.robot(Team::Blue).unwrap();
    let start = robot.arm.state().unwrap().position;
    let mut goal = start;
    goal[0] += 1.0; // in 0.1 s: 10 rad/s, Franka allows 2.175
    let traj =
        WaypointTrajectory::new(vec![0.0, 0.1], vec![start, goal], Interpolation::Linear).unwrap();
    let err = robot.arm.execute(Box::new(traj)).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::Reflex(ArmFault::VelocityLimit { joint: 0, .. })
        ),
        "{err}"
    );
    let state = robot.arm.state().unwrap();
    assert_eq!(state.position, start, "stopped before the first step moved");
    assert!(!robot.arm.is_moving().unwrap());
    // Past the fault, the arm takes commands again.
    goal[0] = start[0] + 0.2;
    robot
        .arm
        .execute(Box::new(
            WaypointTrajectory::timed(&[start, goal], 1.0).unwrap(),
        ))
        .unwrap();
    assert_eq!(robot.arm.state().unwrap().position, goal);
}

#[test]
fn a_started_trajectory_runs_while_the_strategy_waits() {
    let sim = Simulation::new(&empty_scene(), 0).unwrap();
    let mut robot = sim.robot(Team::Blue).unwrap();
    let start = robot.arm.state().unwrap().position;
    let mut goal = start;
    goal[0] += 0.5;
    // A quintic: continuous acceleration, as the controller requires.
    let traj =
        WaypointTrajectory::new(vec![0.0, 1.0], vec![start, goal], Interpolation::Smooth).unwrap();
    robot.arm.start(Box::new(traj)).unwrap();
    robot.clock.wait(0.5).unwrap();
    assert!(robot.arm.is_moving().unwrap());
    let mid = robot.arm.state().unwrap();
    assert!((mid.position[0] - (start[0] + 0.25)).abs() < 1e-9);
    // The quintic's peak, 1.875 x 0.5 rad/s, less the backward difference's lag.
    assert!(
        (mid.velocity[0] - 0.9375).abs() < 1e-3,
        "{}",
        mid.velocity[0]
    );
    // The hand closes while the arm keeps moving.
    robot.gripper.grasp(0.05, 20.0).unwrap();
    robot.clock.wait(1.0).unwrap();
    assert!(!robot.arm.is_moving().unwrap());
    assert_eq!(robot.arm.state().unwrap().position, goal);
    assert_eq!(robot.arm.state().unwrap().velocity, [0.0; 7]);
}

#[test]
fn driving_the_fingers_into_a_platform_counts_as_an_env_collision() {
    let scene = empty_scene();
    let sim = Simulation::new(&scene, 0).unwrap();
    let mut robot = sim.robot(Team::Blue).unwrap();
    let chain = robots::panda()
        .with_base(Isometry3::translation(0.0, 0.99, 0.0))
        .unwrap();
    let mut data = chain.new_data();
    let [x, y] = scene.blue.static_platform;
    let above = common::down(Vector3::new(x, y, 0.35), 0.0);
    let into = common::down(Vector3::new(x, y, 0.19), 0.0); // fingertips 1 cm into the top
    let q0 = robot.arm.state().unwrap().position;
    let q_above = common::ik(&chain, &mut data, &above, q0);
    robot
        .arm
        .execute(Box::new(
            WaypointTrajectory::timed(&[q0, q_above], 0.5).unwrap(),
        ))
        .unwrap();
    assert!(sim.world().env_contacts(Team::Blue).unwrap().is_empty());
    robot
        .arm
        .execute(Box::new(common::line(&chain, &above, &into, q_above, 0.1)))
        .unwrap();
    robot.clock.wait(0.2).unwrap();
    let world = sim.world();
    let contacts = world.env_contacts(Team::Blue).unwrap();
    println!("{contacts:?}");
    assert!(!contacts.is_empty());
    assert!(
        contacts
            .iter()
            .all(|c| c.part == PartKind::StaticPlatform(Team::Blue))
    );
    assert!(contacts.iter().any(|c| c.robot_part.ends_with("finger")));
}
