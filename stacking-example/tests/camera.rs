//! The real camera's errors that do not average out: a viewpoint bias (the mount's
//! calibration error: the same for the same camera pose, different between poses) and
//! occlusion (a block hidden behind another is not reported).

use nalgebra::{Isometry3, Point3, Vector3};
use reach_stacking::hardware::{Arm, BlockDetector, Clock};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::sim::{SimRobot, Simulation};
use reach_stacking::spawn::BlockKind;
use reach_stacking::trajectory::WaypointTrajectory;

fn empty_scene() -> SceneConfig {
    let mut scene = SceneConfig::default();
    scene.blocks.static_per_team = 0;
    scene.blocks.dynamic_count = 0;
    scene
}

/// Where the camera's axis meets the table's top plus half a block (a block's centre there).
fn under_camera(sim: &Simulation) -> Vector3<f64> {
    let camera = sim
        .world()
        .robot_state(Team::Blue)
        .unwrap()
        .world_from_camera;
    let z_at = |d: f64| (camera * Point3::new(0.0, 0.0, d)).z;
    let d = (0.0254 - z_at(0.0)) / (z_at(1.0) - z_at(0.0));
    (camera * Point3::new(0.0, 0.0, d)).coords
}

fn place(sim: &Simulation, at: Vector3<f64>) -> usize {
    let pose = Isometry3::translation(at.x, at.y, at.z + 1e-4);
    sim.world().add_block(&pose, BlockKind::Static(Team::Blue))
}

/// The world error of the detection of `id` as the strategy computes it (the tool pose
/// from the arm, the calibration the detector reports), `None` if not seen.
fn world_error(sim: &Simulation, robot: &mut SimRobot, id: usize) -> Option<Vector3<f64>> {
    let ee_from_camera = robot.detector.ee_from_camera();
    let detections = robot.detector.detections().unwrap();
    let d = detections.iter().find(|d| d.id == id)?;
    let world = sim.world();
    let ee = world.robot_state(Team::Blue).unwrap().world_from_ee;
    let estimate = ee * ee_from_camera * d.camera_from_block;
    let truth = world.block(id).unwrap().pose;
    Some(estimate.translation.vector - truth.translation.vector)
}

#[test]
fn the_viewpoint_bias_is_fixed_for_a_pose_and_changes_with_it() {
    let mut scene = empty_scene();
    scene.camera.viewpoint_bias_m = 0.005;
    scene.camera.viewpoint_bias_deg = 1.0;
    let sim = Simulation::new(&scene, 3).unwrap();
    let id = place(&sim, under_camera(&sim));
    let mut robot = sim.robot(Team::Blue).unwrap();
    robot.clock.wait(0.2).unwrap();
    let first = world_error(&sim, &mut robot, id).unwrap();
    robot.clock.wait(0.1).unwrap();
    let again = world_error(&sim, &mut robot, id).unwrap();
    println!(
        "bias {:.2} mm, again {:.2} mm",
        1e3 * first.norm(),
        1e3 * again.norm()
    );
    // A few mm and a degree at about half a metre: millimetres to a centimetre or two.
    assert!(first.norm() > 1e-3 && first.norm() < 0.02, "{first}");
    assert!((first - again).norm() < 1e-9, "{first} then {again}");
    // The hand turned a quarter turn about its axis: the same block, another error.
    let q0 = robot.arm.state().unwrap().position;
    let mut q1 = q0;
    q1[6] -= std::f64::consts::FRAC_PI_2;
    let turn = WaypointTrajectory::timed(&[q0, q1], 0.5).unwrap();
    robot.arm.execute(Box::new(turn)).unwrap();
    robot.clock.wait(0.2).unwrap();
    let turned = world_error(&sim, &mut robot, id).unwrap();
    println!("after the turn {:.2} mm", 1e3 * turned.norm());
    assert!((turned - first).norm() > 1e-3, "{first} and {turned}");
    // A small motion changes it a little: the bias varies smoothly with the pose.
    let mut q2 = q1;
    q2[6] += 0.01;
    let nudge = WaypointTrajectory::timed(&[q1, q2], 0.3).unwrap();
    robot.arm.execute(Box::new(nudge)).unwrap();
    robot.clock.wait(0.2).unwrap();
    let nudged = world_error(&sim, &mut robot, id).unwrap();
    assert!((nudged - turned).norm() < 1e-3, "{turned} and {nudged}");

    // Without the bias the same chain is exact.
    let exact = Simulation::new(&empty_scene(), 3).unwrap();
    let id = place(&exact, under_camera(&exact));
    let mut robot = exact.robot(Team::Blue).unwrap();
    robot.clock.wait(0.2).unwrap();
    assert!(world_error(&exact, &mut robot, id).unwrap().norm() < 1e-9);
}

#[test]
fn a_block_hidden_behind_another_is_not_reported() {
    for occlusion in [false, true] {
        let mut scene = empty_scene();
        scene.camera.occlusion = occlusion;
        let sim = Simulation::new(&scene, 0).unwrap();
        let at = under_camera(&sim);
        let below = place(&sim, at);
        let on_top = place(&sim, at + Vector3::z() * 0.0508);
        let aside = place(&sim, at + Vector3::new(0.0, 0.1, 0.0));
        let mut robot = sim.robot(Team::Blue).unwrap();
        robot.clock.wait(0.3).unwrap();
        let seen: Vec<usize> = robot
            .detector
            .detections()
            .unwrap()
            .iter()
            .map(|d| d.id)
            .collect();
        println!("occlusion {occlusion}: seen {seen:?}");
        assert!(seen.contains(&on_top) && seen.contains(&aside), "{seen:?}");
        assert_eq!(seen.contains(&below), !occlusion, "{seen:?}");
    }
}
