//! The simulated camera: the visibility rule, exact poses without noise, and a seeded,
//! deterministic noise model.

use nalgebra::{Isometry3, Point3, Vector3};
use reach_stacking::hardware::{BlockDetector, Detection};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::sim::Simulation;
use reach_stacking::spawn::BlockKind;

fn empty_scene() -> SceneConfig {
    let mut scene = SceneConfig::default();
    scene.blocks.static_per_team = 0;
    scene.blocks.dynamic_count = 0;
    scene
}

/// Where on the table (block centre at z = 0.0254) the camera sees the point `x` metres
/// right of its axis in the image.
fn on_table_at(camera: &Isometry3<f64>, x: f64) -> Vector3<f64> {
    let z_at = |d: f64| (camera * Point3::new(x, 0.0, d)).z;
    // z is affine in the depth d along the camera ray.
    let (z0, z1) = (z_at(0.0), z_at(1.0));
    let d = (0.0254 - z0) / (z1 - z0);
    (camera * Point3::new(x, 0.0, d)).coords
}

/// The image's right edge at depth `d`, in metres from the camera axis.
fn half_width_at(d: f64) -> f64 {
    d * 400.0 / (400.0 / 39f64.to_radians().tan())
}

fn place(sim: &Simulation, at: Vector3<f64>) -> usize {
    let pose = Isometry3::translation(at.x, at.y, at.z + 1e-4);
    sim.world().add_block(&pose, BlockKind::Static(Team::Blue))
}

#[test]
fn only_blocks_in_the_field_of_view_are_detected_and_poses_are_exact() {
    let sim = Simulation::new(&empty_scene(), 0).unwrap();
    let camera = sim
        .world()
        .robot_state(Team::Blue)
        .unwrap()
        .world_from_camera;
    let centre = place(&sim, on_table_at(&camera, 0.0));
    // Depth of the table under the camera, for the edge of the image there.
    let depth = (camera.inverse() * Point3::from(on_table_at(&camera, 0.0))).z;
    let edge = half_width_at(depth);
    let inside = place(&sim, on_table_at(&camera, edge - 0.025 - 0.005));
    let corner_out = place(&sim, on_table_at(&camera, edge - 0.025 + 0.005)); // centre in view
    let far = place(&sim, Vector3::new(0.562, -1.159, 0.2254)); // red's platform
    let behind = place(&sim, Vector3::new(-0.3, 0.99, 0.0254));
    let mut robot = sim.robot(Team::Blue).unwrap();
    let seen: Vec<usize> = robot
        .detector
        .detections()
        .unwrap()
        .iter()
        .map(|d| d.id)
        .collect();
    println!("depth {depth:.3}, edge {edge:.3}, seen {seen:?}");
    assert!(seen.contains(&centre) && seen.contains(&inside));
    for id in [corner_out, far, behind] {
        assert!(!seen.contains(&id), "block {id} is out of view");
    }
    // Without noise, the detection chain gives the true pose. (Detect before locking the
    // world: the handles lock it too.)
    let detections = robot.detector.detections().unwrap();
    let world = sim.world();
    let ee = world.robot_state(Team::Blue).unwrap().world_from_ee;
    for d in detections {
        let estimate = ee * robot.detector.ee_from_camera() * d.camera_from_block;
        let truth = world.block(d.id).unwrap().pose;
        assert!(
            (estimate.to_homogeneous() - truth.to_homogeneous())
                .abs()
                .max()
                < 1e-9
        );
    }
}

fn noisy_scene() -> SceneConfig {
    let mut scene = empty_scene();
    scene.noise.depth_sigma = 0.01;
    scene.noise.lateral_sigma = 0.002;
    scene.noise.angle_sigma_deg = 5.0;
    scene.noise.depth_bias = 0.02;
    scene.noise.dropout = 0.3;
    scene
}

/// 200 rounds of detections of one block under the camera.
fn detect_many(seed: u64) -> (Vec<Vec<Detection>>, Isometry3<f64>, Isometry3<f64>) {
    let sim = Simulation::new(&noisy_scene(), seed).unwrap();
    let camera = sim
        .world()
        .robot_state(Team::Blue)
        .unwrap()
        .world_from_camera;
    let id = place(&sim, on_table_at(&camera, 0.0));
    let truth = camera.inverse() * sim.world().block(id).unwrap().pose;
    let mut robot = sim.robot(Team::Blue).unwrap();
    let rounds = (0..200)
        .map(|_| robot.detector.detections().unwrap())
        .collect();
    (rounds, truth, camera)
}

#[test]
fn the_noise_model_is_seeded_and_has_the_configured_size() {
    let (a, truth, _) = detect_many(5);
    let (b, _, _) = detect_many(5);
    let (c, _, _) = detect_many(6);
    assert_eq!(a, b, "same seed, same detections");
    assert_ne!(a, c, "another seed, other noise");
    let seen: Vec<&Detection> = a.iter().flatten().collect();
    let rate = seen.len() as f64 / a.len() as f64;
    assert!((rate - 0.7).abs() < 0.1, "kept {rate}, dropout 0.3");
    let ray = truth.translation.vector.normalize();
    let along: Vec<f64> = seen
        .iter()
        .map(|d| (d.camera_from_block.translation.vector - truth.translation.vector).dot(&ray))
        .collect();
    let mean = along.iter().sum::<f64>() / along.len() as f64;
    let sd = (along.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / along.len() as f64).sqrt();
    let angle = seen
        .iter()
        .map(|d| d.camera_from_block.rotation.angle_to(&truth.rotation))
        .sum::<f64>()
        / seen.len() as f64;
    println!(
        "depth error mean {mean:.4} sd {sd:.4}, mean angle error {:.2} deg",
        angle.to_degrees()
    );
    assert!((mean - 0.02).abs() < 0.003 && (sd - 0.01).abs() < 0.003);
    // The angle of a rotation with N(0, s) components averages s * sqrt(8 / pi) = 8 degrees.
    assert!((angle.to_degrees() - 8.0).abs() < 1.5);
}

#[test]
fn a_world_z_bias_lifts_every_detection() {
    let mut scene = empty_scene();
    scene.noise.z_bias = 0.02;
    let sim = Simulation::new(&scene, 1).unwrap();
    let camera = sim
        .world()
        .robot_state(Team::Blue)
        .unwrap()
        .world_from_camera;
    let id = place(&sim, on_table_at(&camera, 0.05));
    let mut robot = sim.robot(Team::Blue).unwrap();
    let d = robot.detector.detections().unwrap()[0];
    let seen = camera * d.camera_from_block;
    let truth = sim.world().block(id).unwrap().pose;
    let error = seen.translation.vector - truth.translation.vector;
    assert!(
        (error - Vector3::new(0.0, 0.0, 0.02)).norm() < 1e-9,
        "error {error}"
    );
}

#[test]
fn a_handle_used_while_the_world_is_locked_is_an_error_not_a_deadlock() {
    let sim = Simulation::new(&empty_scene(), 0).unwrap();
    let mut robot = sim.robot(Team::Blue).unwrap();
    let world = sim.world();
    assert!(matches!(
        robot.detector.detections(),
        Err(reach_stacking::sim::SimError::WorldLocked)
    ));
    drop(world);
    assert!(robot.detector.detections().is_ok());
    let world = sim.world();
    drop(robot); // retiring the robot while holding the world must not hang either
    drop(world);
    assert!(sim.robot(Team::Blue).is_ok());
}
