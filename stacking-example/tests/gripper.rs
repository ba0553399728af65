//! The simulated hand holds a block by contact and friction alone, judged from the block's
//! ground-truth pose relative to the tool.

mod common;

use common::{down, ik, line};
use nalgebra::{Isometry3, Vector3};
use reach_kinematics::robots;
use reach_stacking::hardware::{Arm, Clock, Gripper};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::sim::{PartKind, SimError, Simulation, Support};
use reach_stacking::spawn::BlockKind;
use reach_stacking::trajectory::WaypointTrajectory;
use std::f64::consts::FRAC_PI_4;

fn empty_scene() -> SceneConfig {
    let mut scene = SceneConfig::default();
    scene.blocks.static_per_team = 0;
    scene.blocks.dynamic_count = 0;
    scene
}

/// The block's pose in the tool frame.
fn in_hand(sim: &Simulation, id: usize) -> Isometry3<f64> {
    let world = sim.world();
    let tool = world.robot_state(Team::Blue).unwrap().world_from_ee;
    tool.inverse() * world.block(id).unwrap().pose
}

/// Translation (m) and rotation (degrees) between two poses of the block in the hand.
fn slip(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let d = a.inverse() * b;
    (d.translation.vector.norm(), d.rotation.angle().to_degrees())
}

#[test]
fn fingers_hold_a_block_through_a_lift_and_a_fast_move() -> Result<(), SimError> {
    let scene = empty_scene();
    let sim = Simulation::new(&scene, 0)?;
    let [x, y] = scene.blue.static_platform;
    let id = sim.world().add_block(
        &Isometry3::translation(x, y, 0.226),
        BlockKind::Static(Team::Blue),
    );
    let mut robot = sim.robot(Team::Blue)?;
    robot.clock.wait(0.3)?;
    let chain = robots::panda().with_base(Isometry3::translation(0.0, 0.99, 0.0))?;
    let mut data = chain.new_data();
    let block = sim.world().block(id).unwrap().pose.translation.vector;

    // Over the block, then straight down around it, and close.
    let grasp = down(block, 0.0);
    let above = down(block + Vector3::z() * 0.12, 0.0);
    let q0 = robot.arm.state()?.position;
    let q_above = ik(&chain, &mut data, &above, q0);
    robot
        .arm
        .execute(Box::new(WaypointTrajectory::timed(&[q0, q_above], 0.5)?))?;
    robot.gripper.open(0.08)?;
    robot
        .arm
        .execute(Box::new(line(&chain, &above, &grasp, q_above, 0.1)))?;
    let closed = robot.gripper.grasp(0.0508, 40.0)?;
    println!("width when holding: {:.5} m", closed.width());
    assert!(
        (0.038..=0.051).contains(&closed.width()),
        "width {}",
        closed.width()
    );
    let held = in_hand(&sim, id);

    // A 0.3 m lift at up to 0.5 m/s.
    let lifted = down(block + Vector3::z() * 0.3, 0.0);
    let q = robot.arm.state()?.position;
    robot
        .arm
        .execute(Box::new(line(&chain, &grasp, &lifted, q, 0.5)))?;
    let (moved, turned) = slip(&held, &in_hand(&sim, id));
    println!(
        "after the lift: slip {:.3} mm, {turned:.3} deg",
        1e3 * moved
    );
    assert!(moved < 1e-3 && turned < 1.0);
    assert_eq!(sim.world().support(id), Some(Support::Nothing));

    // A fast move across to the goal platform, turning an eighth of a turn on the way (as fast as joint 7 may).
    let [gx, gy] = scene.blue.goal_platform;
    let over_goal = down(Vector3::new(gx, gy, lifted.translation.z), -FRAC_PI_4);
    let q = robot.arm.state()?.position;
    robot
        .arm
        .execute(Box::new(line(&chain, &lifted, &over_goal, q, 0.9)))?;
    let (moved, turned) = slip(&held, &in_hand(&sim, id));
    println!(
        "after the fast move: slip {:.3} mm, {turned:.3} deg",
        1e3 * moved
    );
    assert!(moved < 1.5e-3 && turned < 1.5);

    // Down onto the goal platform, release, back up: a one-block tower, no table touched.
    let place = down(Vector3::new(gx, gy, 0.2254 + 0.002), -FRAC_PI_4);
    let q = robot.arm.state()?.position;
    robot
        .arm
        .execute(Box::new(line(&chain, &over_goal, &place, q, 0.2)))?;
    robot.gripper.open(0.08)?;
    let retreat = down(Vector3::new(gx, gy, 0.35), -FRAC_PI_4);
    let q = robot.arm.state()?.position;
    robot
        .arm
        .execute(Box::new(line(&chain, &place, &retreat, q, 0.3)))?;
    robot.clock.wait(0.5)?;
    let world = sim.world();
    let tower = world.tower(Team::Blue);
    let b = world.block(id).unwrap();
    println!(
        "placed at {:.4?}, tower {tower:?}",
        b.pose.translation.vector
    );
    assert_eq!(
        world.support(id),
        Some(Support::Part(PartKind::GoalPlatform(Team::Blue)))
    );
    assert_eq!(tower.blocks.len(), 1);
    assert!((tower.blocks[0].altitude_mm - 25.4).abs() < 0.5);
    assert!((b.pose.translation.vector.xy() - nalgebra::Vector2::new(gx, gy)).norm() < 3e-3);
    assert!(world.env_contacts(Team::Blue)?.is_empty());
    Ok(())
}

#[test]
fn closing_on_nothing_reads_a_closed_hand_and_opening_reads_open() -> Result<(), SimError> {
    let sim = Simulation::new(&empty_scene(), 0)?;
    let mut robot = sim.robot(Team::Blue)?;
    let start = robot.clock.now();
    let closed = robot.gripper.grasp(0.05, 30.0)?;
    assert!(
        closed.width() < 1e-3,
        "closed on nothing at {}",
        closed.width()
    );
    // 0.015 m of travel per finger at 0.1 m/s, then the settling.
    assert!(robot.clock.now() - start > 0.15);
    let open = robot.gripper.open(0.08)?;
    assert!((open.width() - 0.08).abs() < 1e-3);
    assert!(robot.gripper.open(0.2).is_err());
    assert!(robot.gripper.grasp(0.05, f64::NAN).is_err());
    Ok(())
}

/// A downward hand passing -90 degrees of yaw crosses the point where converting its
/// rotation matrix to a quaternion flips the sign; the simulator keeps each link's
/// quaternion on the side of its last one, else rapier reads the flip as a full turn in one
/// step and the "spinning" hand flings the block 0.35 m (found by the static task's
/// evaluation: a placement ending at that yaw lost its block).
#[test]
fn a_block_held_through_minus_ninety_degrees_of_yaw_stays_in_the_hand() -> Result<(), SimError> {
    let scene = empty_scene();
    let sim = Simulation::new(&scene, 0)?;
    let [x, y] = scene.blue.goal_platform;
    let id = sim.world().add_block(
        &Isometry3::new(Vector3::new(x, y, 0.226), Vector3::z() * 0.4),
        BlockKind::Static(Team::Blue),
    );
    let mut robot = sim.robot(Team::Blue)?;
    robot.clock.wait(0.3)?;
    let chain = robots::panda().with_base(Isometry3::translation(0.0, 0.99, 0.0))?;
    let mut data = chain.new_data();
    let block = sim.world().block(id).unwrap().pose.translation.vector;
    // Grasped a little off the yaw, then turned through it on the way up.
    let yaw = -std::f64::consts::FRAC_PI_2;
    let up = Vector3::z() * 0.1;
    let (over, grasp) = (down(block + up, yaw + 0.4), down(block, yaw + 0.4));
    let above = down(block + up, yaw - 0.3);
    let q0 = robot.arm.state()?.position;
    let q_over = ik(&chain, &mut data, &over, q0);
    robot
        .arm
        .execute(Box::new(WaypointTrajectory::timed(&[q0, q_over], 0.5)?))?;
    robot
        .arm
        .execute(Box::new(line(&chain, &over, &grasp, q_over, 0.2)))?;
    let width = robot.gripper.grasp(0.0508, 40.0)?.width();
    assert!((0.038..=0.051).contains(&width), "width {width}");
    let held = in_hand(&sim, id);
    let q = robot.arm.state()?.position;
    robot
        .arm
        .execute(Box::new(line(&chain, &grasp, &above, q, 0.3)))?;
    robot.clock.wait(0.3)?;
    let (moved, turned) = slip(&held, &in_hand(&sim, id));
    assert!(moved < 1e-3 && turned < 1.0, "slip {moved} m, {turned} deg");
    Ok(())
}
