//! The simulator's scripted demo (`reach-stacking demo`): builds the scene, lets the blocks
//! drop, drives the arm through a few joint waypoints while the camera looks, closes the
//! hand on nothing, lets the turntable turn, and reports what happened and how fast the
//! simulation ran.

use anyhow::Context;
use reach_stacking::hardware::{Arm, BlockDetector, Clock, Gripper};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::sim::{PartKind, SimRobot, Simulation, Support};
use reach_stacking::spawn::BlockKind;
use reach_stacking::trajectory::WaypointTrajectory;
use std::time::Instant;

/// Runs the demo on `scene` with `seed`; `turntable_seconds` of turntable at the end.
pub(crate) fn run(scene: &SceneConfig, seed: u64, turntable_seconds: f64) -> anyhow::Result<()> {
    let wall = Instant::now();
    let sim = Simulation::new(scene, seed)?;
    let team = *scene.robots.first().context("the scene has no robot")?;
    let mut robot = sim.robot(team)?;
    println!(
        "reach-stacking simulator demo: seed {seed}, robots {:?}, dt {} s",
        scene.robots, scene.physics.dt
    );
    report_drop(&sim, &mut robot)?;
    tour(&sim, &mut robot, team)?;
    hand(&mut robot)?;
    turntable(&sim, &mut robot, turntable_seconds)?;
    summary(&sim, team, wall.elapsed().as_secs_f64())?;
    drop(robot);
    speed(scene, seed)
}

/// Lets the spawned blocks fall and reports where they came to rest.
fn report_drop(sim: &Simulation, robot: &mut SimRobot) -> anyhow::Result<()> {
    robot.clock.wait(1.0)?;
    let world = sim.world();
    let blocks = world.blocks();
    let mut resting = 0;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for b in &blocks {
        let expected = match b.kind {
            BlockKind::Static(team) => PartKind::StaticPlatform(team),
            BlockKind::Dynamic => PartKind::Turntable,
        };
        if world.support(b.id) == Some(Support::Part(expected)) {
            resting += 1;
        }
        lo = lo.min(b.pose.translation.z);
        hi = hi.max(b.pose.translation.z);
    }
    let upright = blocks.iter().filter(|b| b.upright()).count();
    println!(
        "drop: {resting} of {} blocks resting where they belong after 1 s, {upright} face-up, centres at z {lo:.4} to {hi:.4} m",
        blocks.len()
    );
    Ok(())
}

/// Joint waypoints (solved offline for the tool pointing down): 0.5 m high over the static
/// platform, 0.36 m, 0.45 m over the goal platform and over the turntable's ring, back to the start.
fn waypoints(start: [f64; 7]) -> Vec<(&'static str, [f64; 7])> {
    vec![
        (
            "over the static platform",
            [0.068, 0.099, 0.24, -1.506, -0.023, 1.602, 1.093],
        ),
        (
            "lower over it",
            [0.061, 0.098, 0.24, -1.865, -0.025, 1.96, 1.095],
        ),
        (
            "over the goal platform",
            [-0.29, 0.077, -0.003, -1.659, 0.0, 1.736, 0.493],
        ),
        (
            "over the turntable",
            [-0.838, 0.393, -0.66, -1.307, 0.237, 1.623, -0.687],
        ),
        ("back to the start", start),
    ]
}

/// Drives the arm through the waypoints, looking with the camera at each.
fn tour(sim: &Simulation, robot: &mut SimRobot, team: Team) -> anyhow::Result<()> {
    let mut q = robot.arm.state()?.position;
    for (name, goal) in waypoints(q) {
        let trajectory = WaypointTrajectory::timed(&[q, goal], 0.6)?;
        let t0 = robot.clock.now();
        robot.arm.execute(Box::new(trajectory))?;
        let took = robot.clock.now() - t0;
        q = robot.arm.state()?.position;
        let seen = robot.detector.detections()?;
        let ee_from_camera = robot.detector.ee_from_camera();
        // Lock the world only after the last use of the handles.
        let world = sim.world();
        let ee = world.robot_state(team)?.world_from_ee;
        let worst = seen
            .iter()
            .filter_map(|d| {
                let truth = world.block(d.id)?.pose.translation.vector;
                Some(
                    ((ee * ee_from_camera * d.camera_from_block)
                        .translation
                        .vector
                        - truth)
                        .norm(),
                )
            })
            .fold(0.0, f64::max);
        let p = ee.translation.vector;
        println!(
            "arm: {name:<26} in {:.2} s, tool at ({:.3}, {:.3}, {:.3}) m, sees {} blocks (worst position error {:.1} mm)",
            took,
            p.x,
            p.y,
            p.z,
            seen.len(),
            1e3 * worst
        );
    }
    Ok(())
}

/// Closes the hand on nothing, then opens it.
fn hand(robot: &mut SimRobot) -> anyhow::Result<()> {
    let t0 = robot.clock.now();
    let closed = robot.gripper.grasp(0.0508, 40.0)?;
    let t1 = robot.clock.now();
    let open = robot.gripper.open(0.08)?;
    let holds = (0.038..=0.051).contains(&closed.width());
    println!(
        "hand: grasp on nothing reads {:.1} mm in {:.2} s (holding a block: {holds}), open reads {:.1} mm in {:.2} s",
        1e3 * closed.width().max(0.0),
        t1 - t0,
        1e3 * open.width(),
        robot.clock.now() - t1
    );
    Ok(())
}

/// Lets the turntable turn and compares the blocks' motion with the ideal rotation.
fn turntable(sim: &Simulation, robot: &mut SimRobot, seconds: f64) -> anyhow::Result<()> {
    let before = sim.world().blocks();
    let t0 = robot.clock.now();
    robot.clock.wait(seconds)?;
    let world = sim.world();
    let rate = world.scene().turntable.rate;
    let angle = rate * (world.time() - t0);
    let rotation = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), angle);
    let [cx, cy] = world.scene().turntable.center;
    let centre = nalgebra::Vector3::new(cx, cy, 0.0);
    let drift = before
        .iter()
        .filter(|b| b.kind == BlockKind::Dynamic)
        .filter_map(|b| {
            let ideal = rotation * (b.pose.translation.vector - centre) + centre;
            Some((world.block(b.id)?.pose.translation.vector - ideal).norm())
        })
        .fold(0.0, f64::max);
    println!(
        "turntable: turned {angle:.3} rad in {seconds} s; the blocks followed the ideal rotation within {:.2} mm",
        1e3 * drift
    );
    Ok(())
}

/// Ground truth at the end.
fn summary(sim: &Simulation, team: Team, wall: f64) -> anyhow::Result<()> {
    let world = sim.world();
    let tower = world.tower(team);
    let contacts = world.env_contacts(team)?;
    println!(
        "end: sim time {:.1} s in {wall:.2} s wall; {team} tower {} blocks (score {:.0}); env collisions {}",
        world.time(),
        tower.blocks.len(),
        tower.score.abs(),
        contacts.len()
    );
    for c in contacts.iter().take(5) {
        println!(
            "  env collision at {:.2} s: {} touched {:?}",
            c.time, c.robot_part, c.part
        );
    }
    Ok(())
}

/// The full world (arm moving, every block, the turntable) stepped flat out on this thread.
fn speed(scene: &SceneConfig, seed: u64) -> anyhow::Result<()> {
    let sim = Simulation::new(scene, seed)?;
    let team = *scene.robots.first().context("the scene has no robot")?;
    let mut robot = sim.robot(team)?;
    let start = robot.arm.state()?.position;
    let points: Vec<[f64; 7]> = std::iter::once(start)
        .chain(waypoints(start).into_iter().map(|(_, q)| q))
        .collect();
    let trajectory = WaypointTrajectory::timed(&points, 0.6)?;
    let wall = Instant::now();
    let steps0 = sim.world().steps();
    robot.arm.start(Box::new(trajectory))?;
    robot.clock.wait(20.0)?;
    let seconds = wall.elapsed().as_secs_f64();
    let steps = sim.world().steps() - steps0;
    let dt = scene.physics.dt;
    println!(
        "speed: {steps} steps ({:.1} s simulated) in {seconds:.3} s: {:.0} steps/s, {:.0} us a step, {:.1} x real time on one thread",
        steps as f64 * dt,
        steps as f64 / seconds,
        1e6 * seconds / steps as f64,
        steps as f64 * dt / seconds
    );
    Ok(())
}
