//! The `ur5_pick` example's run, checked independently of the models it planned with: the
//! path re-checked by parry on the unpadded primitives at 0.002 rad, its end at the IK
//! solution whose forward kinematics is the target pose, the trajectory within the limits.

#[path = "../examples/ur5_pick/scenario.rs"]
mod scenario;

use reach_collision::{ParryChecker, ParryOptions, RobotChecker};
use reach_ik::distance_and_angle;
use reach_kinematics::nalgebra::Vector3;
use scenario::{ACCELERATION, Pick, Robot, START};

/// The re-check's resolution (rad): consecutive checked states at most this far apart.
const RECHECK: f64 = 0.002;

fn run() -> (Robot, Pick) {
    let robot = Robot::load().expect("the UR5 files load");
    let pick = scenario::pick(&robot).expect("the pick is planned");
    (robot, pick)
}

/// Exact distances (parry), no padding.
fn exact(robot: &Robot) -> RobotChecker<ParryChecker> {
    RobotChecker::new(
        (*robot.chain).clone(),
        robot.geometry.clone(),
        robot.scene.clone(),
        ParryOptions::default(),
    )
    .unwrap()
}

/// The states along `a -> b`, ends included, at most `RECHECK` apart.
fn states(a: &[f64], b: &[f64]) -> Vec<Vec<f64>> {
    let distance = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let n = (distance / RECHECK).ceil().max(1.0) as usize;
    (0..=n)
        .map(|k| {
            let s = k as f64 / n as f64;
            a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
        })
        .collect()
}

/// The first state of the polyline through `waypoints` that parry finds in collision.
fn first_collision(
    checker: &mut RobotChecker<ParryChecker>,
    waypoints: &[Vec<f64>],
) -> Option<Vec<f64>> {
    waypoints
        .windows(2)
        .flat_map(|w| states(&w[0], &w[1]))
        .find(|q| !checker.is_free(q))
}

#[test]
fn the_path_ends_at_the_ik_solution_of_the_target_pose() {
    let (robot, pick) = run();
    let chain = &robot.chain;
    assert_eq!(pick.path.first(), Some(&START[..]));
    assert_eq!(pick.path.last(), Some(&pick.goal[..]));
    let reached = chain
        .forward_kinematics(&pick.goal, &mut chain.new_data())
        .unwrap();
    let (metres, radians) = distance_and_angle(&reached, &pick.target);
    assert!(
        metres <= 1e-6 && radians <= 1e-6,
        "{metres:e} m, {radians:e} rad"
    );
    assert!(pick.ik.position_error <= 1e-6 && chain.within_limits(&pick.goal));
    // The target is the grasp pose: fingertips 0.1 m above the block, pointing down.
    let block = robot
        .scene
        .object("block")
        .unwrap()
        .primitive
        .pose
        .translation
        .vector;
    let above = reached.translation.vector - block;
    assert!(
        above.xy().norm() < 1e-6 && (above.z - 0.125).abs() < 1e-6,
        "{above}"
    );
    assert!((reached.rotation * Vector3::z()).z < -1.0 + 1e-9);
}

#[test]
fn the_path_goes_around_the_box_and_is_free_at_fine_resolution() {
    let (robot, pick) = run();
    let mut checker = exact(&robot);
    // The straight line is blocked, in the planner's model and in the exact one: the path
    // had to go around, and the re-check does find collisions where there are some.
    assert!(!pick.straight_line_free);
    let line = [START.to_vec(), pick.goal.clone()];
    let hit = first_collision(&mut checker, &line).expect("the straight line collides");
    assert!(hit != START && hit != pick.goal);
    assert!(pick.path.len() >= 3, "{} waypoints", pick.path.len());

    let waypoints = pick.path.to_waypoints();
    assert_eq!(first_collision(&mut checker, &waypoints), None);
    let clearance = waypoints
        .windows(2)
        .flat_map(|w| states(&w[0], &w[1]))
        .map(|q| checker.distance(&q).unwrap().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(clearance > 0.0, "{clearance}");
    assert!(pick.path.check_in(&robot_space(&robot)).is_ok());
}

fn robot_space(robot: &Robot) -> reach_planning::JointSpace {
    let chain = &robot.chain;
    reach_planning::JointSpace::new(chain.lower_limits().to_vec(), chain.upper_limits().to_vec())
        .unwrap()
}

#[test]
fn the_trajectory_follows_the_path_within_the_limits_and_reaches_them() {
    let (robot, pick) = run();
    let trajectory = &pick.trajectory;
    let velocity = robot.velocity_limits().unwrap();
    let duration = trajectory.duration();
    assert!(duration > 0.0);
    let mut checker = exact(&robot);
    let (mut peak_velocity, mut peak_acceleration) = (0.0f64, 0.0f64);
    let samples = 2000;
    for k in 0..=samples {
        let point = trajectory.sample(duration * k as f64 / samples as f64);
        for j in 0..6 {
            let (v, a) = (point.velocity[j].abs(), point.acceleration[j].abs());
            assert!(
                v <= velocity[j] * (1.0 + 1e-9),
                "joint {j}: {v} rad/s at sample {k}"
            );
            assert!(
                a <= ACCELERATION[j] * (1.0 + 1e-9),
                "joint {j}: {a} rad/s^2"
            );
            peak_velocity = peak_velocity.max(v / velocity[j]);
            peak_acceleration = peak_acceleration.max(a / ACCELERATION[j]);
        }
        assert!(checker.is_free(&point.position), "sample {k} collides");
    }
    // Timed at the limits, not below them: some joint reaches its velocity or acceleration limit.
    assert!(peak_velocity.max(peak_acceleration) > 0.999);
    let (start, end) = (trajectory.sample(0.0), trajectory.sample(duration));
    let gap = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    assert!(gap(&start.position, &START) < 1e-12);
    assert!(gap(&end.position, &pick.goal) < 1e-12);
    assert!(end.velocity.iter().all(|v| v.abs() < 1e-12));
}

#[test]
fn the_run_is_deterministic() {
    let (_, a) = run();
    let (_, b) = run();
    assert_eq!(a.goal, b.goal);
    assert_eq!(a.path.as_flat(), b.path.as_flat());
    assert_eq!(a.trajectory.duration(), b.trajectory.duration());
}
