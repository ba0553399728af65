//! Two robots in one world, each driven from its own thread: simulated time runs in
//! lockstep, so the match is deterministic and each robot's timing is its own.

use reach_stacking::hardware::{Arm, BlockDetector, Clock, Gripper};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::sim::{SimError, SimRobot, Simulation};
use reach_stacking::trajectory::WaypointTrajectory;

/// A little "strategy": move, grasp, wait, open, look, move back; the time after each call.
fn play(mut robot: SimRobot, turn: f64) -> Result<Vec<f64>, SimError> {
    let mut log = Vec::new();
    let start = robot.arm.state()?.position;
    let mut goal = start;
    goal[0] += turn;
    goal[3] += 0.2;
    robot
        .arm
        .execute(Box::new(WaypointTrajectory::timed(&[start, goal], 0.7)?))?;
    log.push(robot.clock.now());
    robot.gripper.grasp(0.05, 20.0)?;
    log.push(robot.clock.now());
    robot.clock.wait(0.37)?;
    log.push(robot.clock.now());
    robot.gripper.open(0.08)?;
    log.push(robot.clock.now());
    log.push(robot.detector.detections()?.len() as f64);
    robot
        .arm
        .execute(Box::new(WaypointTrajectory::timed(&[goal, start], 0.3)?))?;
    log.push(robot.clock.now());
    Ok(log)
}

fn two_team_scene() -> SceneConfig {
    SceneConfig {
        robots: vec![Team::Blue, Team::Red],
        ..Default::default()
    }
}

/// Runs the given teams, each on a thread; returns their logs and the final block poses.
fn run(teams: &[(Team, f64)]) -> (Vec<Vec<f64>>, Vec<[f64; 7]>) {
    let sim = Simulation::new(&two_team_scene(), 3).unwrap();
    // All robots are taken before any plays, or the first would run ahead alone.
    let names: Vec<Team> = teams.iter().map(|(team, _)| *team).collect();
    let robots = sim.robots(&names).unwrap();
    let threads: Vec<_> = robots
        .into_iter()
        .zip(teams)
        .map(|(robot, &(_, turn))| std::thread::spawn(move || play(robot, turn).unwrap()))
        .collect();
    let logs = threads.into_iter().map(|t| t.join().unwrap()).collect();
    let world = sim.world();
    let poses = world
        .blocks()
        .iter()
        .map(|b| {
            let (t, r) = (b.pose.translation.vector, b.pose.rotation);
            [t.x, t.y, t.z, r.i, r.j, r.k, r.w]
        })
        .collect();
    (logs, poses)
}

#[test]
fn a_two_team_match_is_deterministic_and_each_robot_keeps_its_own_time() {
    let both = [(Team::Blue, 0.3), (Team::Red, -0.5)];
    let (logs_a, poses_a) = run(&both);
    let (logs_b, poses_b) = run(&both);
    assert_eq!(
        logs_a, logs_b,
        "same seed, same match, whatever the threads did"
    );
    assert_eq!(poses_a, poses_b);
    // Blue alone in the same world calls back at the same simulated times.
    let (alone, _) = run(&both[..1]);
    assert_eq!(alone[0], logs_a[0]);
    println!("blue {:?}\nred  {:?}", logs_a[0], logs_a[1]);
    assert_ne!(logs_a[0], logs_a[1], "the robots ran different programs");
    // Taking robots that are out, or that the scene lacks, takes none.
    let sim = Simulation::new(&SceneConfig::default(), 0).unwrap();
    assert!(matches!(
        sim.robots(&[Team::Blue, Team::Red]),
        Err(SimError::NoRobot { team: Team::Red })
    ));
    let blue = sim.robots(&[Team::Blue]).unwrap();
    assert!(matches!(
        sim.robot(Team::Blue),
        Err(SimError::RobotInUse { .. })
    ));
    drop(blue);
    assert!(sim.robot(Team::Blue).is_ok());
}
