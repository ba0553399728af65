//! The static task end to end on the simulator, judged from ground truth: every static
//! block in the tower, upright, one on another, and no robot part touching a table, a
//! platform or the turntable.

use nalgebra::Vector3;
use reach_stacking::run::{DynamicStrategy, RunOptions, run_match};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::spawn::{BlockKind, spawn_blocks};

/// The static task alone.
fn static_only() -> RunOptions {
    RunOptions {
        dynamic: DynamicStrategy::None,
        ..RunOptions::default()
    }
}

/// Plays one seed and checks the tower from the physics.
fn stacks_all_four(scene: &SceneConfig, seed: u64) {
    let report = run_match(scene, seed, &static_only()).unwrap();
    let s = &report.summary;
    assert_eq!(report.stopped, None, "seed {seed}: the strategy stopped");
    assert_eq!(s.static_stacked, 4, "seed {seed}: tower {:?}", report.tower);
    assert_eq!(s.env_collisions, 0, "seed {seed}: {:?}", report.contacts);
    let team = scene.robots[0];
    let mut layers: Vec<usize> = report.tower.blocks.iter().map(|b| b.layer).collect();
    layers.sort();
    assert_eq!(layers, vec![1, 2, 3, 4], "seed {seed}: one block a layer");
    for b in &report.tower.blocks {
        assert!(
            b.upright && b.kind == BlockKind::Static(team),
            "seed {seed}: {b:?}"
        );
        let expected = 25.4 + 50.8 * (b.layer - 1) as f64;
        assert!((b.altitude_mm - expected).abs() < 1.0, "seed {seed}: {b:?}");
    }
    assert!(s.mean_place_error_m.unwrap() < 5e-3, "seed {seed}: {s:?}");
    assert_eq!((s.grasp_attempts, s.grasp_successes), (4, 4), "seed {seed}");
}

/// A few seeds on parallel threads; among their blocks some lie on a side face.
#[test]
fn the_static_task_stacks_four_of_four_on_several_seeds() {
    let scene = SceneConfig::default();
    let seeds = [0, 1, 3, 14];
    let on_a_side = seeds
        .iter()
        .flat_map(|&seed| spawn_blocks(&scene, seed))
        .filter(|b| b.kind == BlockKind::Static(Team::Blue))
        .filter(|b| (b.pose.rotation * Vector3::z()).z.abs() < 0.5)
        .count();
    assert!(on_a_side > 0);
    std::thread::scope(|s| {
        for seed in seeds {
            let scene = &scene;
            s.spawn(move || stacks_all_four(scene, seed));
        }
    });
}

#[test]
fn the_red_robot_stacks_on_its_own_side() {
    let mut scene = SceneConfig {
        robots: vec![Team::Red],
        ..SceneConfig::default()
    };
    scene.blocks.dynamic_count = 0;
    stacks_all_four(&scene, 5);
}

#[test]
fn the_same_seed_plays_the_same_match() {
    let scene = SceneConfig::default();
    let play = || run_match(&scene, 2, &static_only()).unwrap();
    let (a, b) = (play(), play());
    let times = |r: &reach_stacking::run::RunReport| {
        r.log
            .phases
            .iter()
            .map(|p| (p.phase, p.block, p.start, p.end))
            .collect::<Vec<_>>()
    };
    assert_eq!(times(&a), times(&b));
    assert_eq!(a.blocks, b.blocks, "every block where it was, to the bit");
}

/// A detector that drops three detections in ten: blocks seen once are remembered and
/// looked for again, so none is left behind.
#[test]
fn dropped_detections_leave_no_block_behind() {
    let mut scene = SceneConfig::default();
    scene.noise.dropout = 0.3;
    for seed in [4, 6] {
        stacks_all_four(&scene, seed);
    }
}
