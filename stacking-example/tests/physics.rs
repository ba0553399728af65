//! Sim sanity, judged from ground truth: resting heights, the turntable, gripper holds.

use nalgebra::{Isometry3, Vector3};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::sim::{PartKind, Support, World};
use reach_stacking::spawn::BlockKind;

/// The default world without spawned blocks, so each test places its own.
fn empty_scene() -> SceneConfig {
    let mut scene = SceneConfig::default();
    scene.blocks.static_per_team = 0;
    scene.blocks.dynamic_count = 0;
    scene
}

#[test]
fn a_dropped_block_rests_on_a_platform_at_0_2254() {
    let mut world = World::new(&empty_scene(), 0).unwrap();
    let [x, y] = world.scene().blue.goal_platform;
    let pose = Isometry3::new(Vector3::new(x, y, 0.23), Vector3::new(0.0, 0.0, 0.4));
    let id = world.add_block(&pose, BlockKind::Static(Team::Blue));
    world.run_for(2.0);
    let block = world.block(id).unwrap();
    let z = block.pose.translation.z;
    println!("resting height {z:.5}");
    assert!((z - 0.2254).abs() < 3e-4, "rests at {z}");
    assert!((block.pose.translation.vector.xy() - nalgebra::Vector2::new(x, y)).norm() < 1e-3);
    assert!(block.upright());
    assert_eq!(
        world.support(id),
        Some(Support::Part(PartKind::GoalPlatform(Team::Blue)))
    );
    assert_eq!(world.tower(Team::Blue).blocks.len(), 1);
}

#[test]
fn the_spawned_blocks_all_come_to_rest_on_their_surfaces() {
    let mut world = World::new(&SceneConfig::default(), 11).unwrap();
    world.run_for(1.5);
    for block in world.blocks() {
        let support = world.support(block.id).unwrap();
        let expected = match block.kind {
            BlockKind::Static(team) => PartKind::StaticPlatform(team),
            BlockKind::Dynamic => PartKind::Turntable,
        };
        assert_eq!(
            support,
            Support::Part(expected),
            "block {} at {:?}",
            block.id,
            block.pose.translation
        );
        assert!(block.upright());
    }
}

#[test]
fn the_turntable_carries_a_block_around_at_its_rate() {
    let mut scene = empty_scene();
    scene.turntable.rate = 0.3; // faster than the match's, so a short test turns far
    let mut world = World::new(&scene, 0).unwrap();
    let r = 0.2413;
    let id = world.add_block(&Isometry3::translation(r, 0.0, 0.23), BlockKind::Dynamic);
    world.run_for(0.5);
    let settled = world.block(id).unwrap().pose.translation.vector;
    let (t0, a0) = (world.time(), settled.y.atan2(settled.x));
    world.run_for(5.0);
    let p = world.block(id).unwrap().pose.translation.vector;
    let turned = p.y.atan2(p.x) - a0;
    let expected = 0.3 * (world.time() - t0);
    println!(
        "turned {turned:.5} rad, expected {expected:.5}; radius {:.5}",
        p.xy().norm()
    );
    assert!(
        (turned - expected).abs() < 2e-3,
        "turned {turned} for {expected}"
    );
    assert!(
        (p.xy().norm() - settled.xy().norm()).abs() < 5e-4,
        "the block slid outwards"
    );
    assert!((world.turntable_angle() - 0.3 * world.time()).abs() < 1e-6);
    assert_eq!(world.support(id), Some(Support::Part(PartKind::Turntable)));
}

#[test]
fn a_tower_of_eight_slightly_offset_blocks_stands() {
    let mut world = World::new(&empty_scene(), 0).unwrap();
    let [x, y] = world.scene().blue.goal_platform;
    let size = world.scene().blocks.size;
    // Each block 2 mm off the one below and turned a little, dropped from 1 mm above it.
    for layer in 0..8 {
        let off = if layer % 2 == 0 { 0.002 } else { -0.002 };
        let z = 0.2 + (layer as f64 + 0.5) * size + 0.001;
        let pose = Isometry3::new(
            Vector3::new(x + off, y - off, z),
            Vector3::new(0.0, 0.0, 0.02 * layer as f64),
        );
        world.add_block(&pose, BlockKind::Dynamic);
        world.run_for(0.3);
    }
    let settled = world.blocks();
    world.run_for(10.0);
    let tower = world.tower(Team::Blue);
    println!("tower {:.4} m high, score {:.0}", tower.height, tower.score);
    assert_eq!(tower.blocks.len(), 8);
    assert_eq!(tower.blocks.iter().map(|b| b.layer).max(), Some(8));
    assert!(
        (tower.height - 8.0 * size).abs() < 1e-3,
        "height {}",
        tower.height
    );
    for (a, b) in settled.iter().zip(world.blocks()) {
        let creep = (a.pose.translation.vector - b.pose.translation.vector).norm();
        assert!(creep < 2e-4, "block {} crept {creep} m in 10 s", b.id);
    }
    // Value 2 x the altitudes 25.4, 76.2, ... mm.
    let expected: f64 = (0..8).map(|k| 2.0 * (25.4 + 50.8 * k as f64)).sum();
    assert!(
        (tower.score - expected).abs() < 10.0,
        "score {} for {expected}",
        tower.score
    );
}
