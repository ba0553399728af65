//! A second robot end to end: a UR5-class arm loaded from `kinematics/robots/ur5.urdf`, its
//! collision geometry from primitives (`ur5_collision.toml`), IK to a grasp pose above a
//! block, RRT-Connect around a box, and the path timed at the arm's velocity and acceleration
//! limits. `tests/ur5_pick.rs` checks the same run: every edge re-checked by parry at
//! 0.002 rad, the last waypoint's tool pose within 1e-6 m of the target.
//!
//! `cargo run --release -p reach-planning --example ur5_pick`

mod scenario;

use reach_collision::{ParryChecker, ParryOptions, RobotChecker};
use reach_ik::distance_and_angle;
use scenario::{ACCELERATION, PADDING, RESOLUTION, Robot, START};
use std::error::Error;
use std::time::Instant;

fn main() -> Result<(), Box<dyn Error>> {
    let robot = Robot::load()?;
    let chain = robot.chain.clone();
    println!(
        "{}: {} joints, {} collision bodies, scene: {}",
        chain.name(),
        chain.dof(),
        robot.geometry.bodies().len(),
        robot
            .scene
            .objects()
            .iter()
            .map(|o| o.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );

    let clock = Instant::now();
    let pick = scenario::pick(&robot)?;
    let elapsed = clock.elapsed();

    let t = pick.target.translation.vector;
    println!(
        "target: fingertips at ({:.3}, {:.3}, {:.3}) m, pointing down",
        t.x, t.y, t.z
    );
    let reached = chain.forward_kinematics(&pick.goal, &mut chain.new_data())?;
    let (metres, radians) = distance_and_angle(&reached, &pick.target);
    println!(
        "IK (Levenberg-Marquardt with restarts): {} iterations, {} restarts, \
         FK of the solution {metres:.1e} m / {radians:.1e} rad from the target",
        pick.ik.iterations, pick.ik.restarts
    );
    println!("  start {START:+.4?}\n  goal  {:+.4?}", pick.goal);
    let line = if pick.straight_line_free {
        "free"
    } else {
        "blocked by the box"
    };
    println!("straight joint-space line: {line}");
    println!(
        "RRT-Connect ({PADDING} m padded sphere model, edges at {RESOLUTION:.4} rad): \
         {} waypoints, {:.3} rad",
        pick.path.len(),
        pick.path.length()
    );
    for (i, q) in pick.path.waypoints().enumerate() {
        println!("  {i}: {q:+.4?}");
    }

    // The independent check the test makes: parry, no padding, every edge at 0.002 rad.
    let mut exact = RobotChecker::<ParryChecker>::new(
        (*chain).clone(),
        robot.geometry.clone(),
        robot.scene.clone(),
        ParryOptions::default(),
    )?;
    let mut clearance = f64::INFINITY;
    let mut checked = 0;
    let mut q = vec![0.0; chain.dof()];
    for (a, b) in pick.path.segments() {
        let distance = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt();
        let states = (distance / 0.002).ceil().max(1.0) as usize;
        for k in 0..=states {
            let s = k as f64 / states as f64;
            q.iter_mut()
                .zip(a.iter().zip(b))
                .for_each(|(q, (x, y))| *q = x + s * (y - x));
            clearance = clearance.min(exact.distance(&q)?.unwrap_or(0.0));
            checked += 1;
        }
    }
    println!(
        "re-checked by parry at 0.002 rad: {checked} states, least clearance {clearance:.4} m"
    );

    let trajectory = &pick.trajectory;
    let velocity = robot.velocity_limits()?;
    let (mut peak_v, mut peak_a) = (vec![0.0f64; chain.dof()], vec![0.0f64; chain.dof()]);
    let samples = 2000;
    for k in 0..=samples {
        let point = trajectory.sample(trajectory.duration() * k as f64 / samples as f64);
        for j in 0..chain.dof() {
            peak_v[j] = peak_v[j].max(point.velocity[j].abs() / velocity[j]);
            peak_a[j] = peak_a[j].max(point.acceleration[j].abs() / ACCELERATION[j]);
        }
    }
    println!(
        "trajectory at the limits (velocity {velocity:?} rad/s, acceleration {ACCELERATION:?} \
         rad/s^2): {:.3} s",
        trajectory.duration()
    );
    println!("  peak |velocity| / limit per joint:     {peak_v:.3?}");
    println!("  peak |acceleration| / limit per joint: {peak_a:.3?}");
    println!("planned and timed in {:.2} ms", elapsed.as_secs_f64() * 1e3);
    Ok(())
}
