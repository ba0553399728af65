//! Crowded past any grasp: the four static blocks in a tight 2 x 2 cluster, 5 mm between
//! faces (in the platform's middle, in its corner, turned 30 degrees), or in two rows
//! shifted half a block like bricks, 3 to 4 mm apart, so no finger fits between two of
//! them; two of the layouts seen through the real camera too. The strategy pushes blocks
//! apart with the closed gripper first. Judged from the simulator's ground truth: a push is
//! run, no block leaves the platform or tips while pushed, none falls off it later, all
//! four end on the tower, no link touches the environment and the arm's controller never
//! refuses a command.

use reach_stacking::record::Frame;
use reach_stacking::run::{DynamicStrategy, RunOptions, RunReport, run_match};
use reach_stacking::scene::SceneConfig;
use reach_stacking::strategy::log::Phase;

/// How often the ground truth is recorded (s).
const RECORD_PERIOD: f64 = 0.02;

fn scene(toml: &str) -> SceneConfig {
    let mut scene = SceneConfig::from_toml_str(toml).unwrap();
    scene.blocks.dynamic_count = 0;
    scene
}

/// The match times of every push run (its phase follows the descent to the pad's start)
/// until the hand is back above the blocks (the retreat after it).
fn pushes(report: &RunReport) -> Vec<(f64, f64)> {
    let phases = &report.log.phases;
    phases
        .windows(3)
        .filter(|w| w[0].phase == Phase::Descend && w[1].phase == Phase::Nudge)
        .map(|w| (w[1].start, w[2].end))
        .collect()
}

/// The static blocks of a recorded frame: id and centre.
fn static_blocks(frame: &Frame) -> impl Iterator<Item = (usize, [f64; 3])> + '_ {
    frame
        .blocks
        .iter()
        .filter(|b| b.kind == "static_blue")
        .map(|b| (b.id, [b.pose[0], b.pose[1], b.pose[2]]))
}

/// Plays `scene` on `seed` and checks the pushes and the tower against the ground truth.
fn nudged_and_stacked(name: &str, scene: &SceneConfig, seed: u64) {
    let options = RunOptions {
        dynamic: DynamicStrategy::None,
        record_period: Some(RECORD_PERIOD),
        ..RunOptions::default()
    };
    let report = run_match(scene, seed, &options).unwrap();
    let what = format!("{name}, seed {seed}");
    let pushes = pushes(&report);
    println!("{what}: {} pushes run at {pushes:?}", pushes.len());
    assert!(!pushes.is_empty(), "{what}: no push run");
    // The layout needed them: the sequencing found no grasp before the first.
    let first = report
        .log
        .phases
        .iter()
        .find(|p| p.phase == Phase::Sequence);
    assert!(
        first.is_some_and(|p| p.block.is_none() && p.end <= pushes[0].0),
        "{what}: {first:?}"
    );
    let team = &scene.blue;
    let centre = team.static_platform;
    let half = [0.5 * scene.platform.size[0], 0.5 * scene.platform.size[1]];
    let top = scene.platform.size[2];
    let (size, rest) = (
        scene.blocks.size,
        scene.platform.size[2] + 0.5 * scene.blocks.size,
    );
    assert!(report.record.len() > 100, "{what}: too few frames");
    for frame in &report.record {
        let pushing = pushes
            .iter()
            .any(|(start, end)| (*start..=*end).contains(&frame.t));
        for (id, p) in static_blocks(frame) {
            if pushing {
                // Every static block still on the platform, resting there (not tipped onto
                // an edge, not lifted), its centre half a block inside the edges.
                let inside = (0..2).all(|k| (p[k] - centre[k]).abs() <= half[k] - 0.5 * size);
                assert!(inside, "{what}: block {id} at {p:?} at {:.2} s", frame.t);
                assert!(
                    (p[2] - rest).abs() < 3e-3,
                    "{what}: block {id} at {p:?} at {:.2} s",
                    frame.t
                );
            }
            if frame.t >= pushes[0].0 {
                // Nothing falls off a platform onto the table after a push.
                assert!(
                    p[2] > top,
                    "{what}: block {id} fell to {p:?} at {:.2} s",
                    frame.t
                );
            }
        }
    }
    let s = &report.summary;
    assert_eq!(report.stopped, None, "{what}");
    assert_eq!(s.static_stacked, 4, "{what}: {:?}", report.tower);
    assert_eq!(s.env_collisions, 0, "{what}: {:?}", report.contacts);
    assert_eq!(s.reflex_errors, 0, "{what}");
}

#[test]
fn a_tight_cluster_is_pushed_apart_and_stacked() {
    let middle = scene(include_str!("../scenes/crowded_cluster.toml"));
    let corner = scene(include_str!("../scenes/crowded_cluster_corner.toml"));
    let turned = scene(include_str!("../scenes/crowded_cluster_turned.toml"));
    let brick = scene(include_str!("../scenes/crowded_brick.toml"));
    let narrow = scene(include_str!("../scenes/crowded_brick_narrow.toml"));
    // Through world.md's real camera (noise, z bias, dropouts, the mount's calibration
    // error, occlusion) the estimates of blocks 5 mm apart reach into each other and are
    // turned by several degrees: the pushes must be planned all the same.
    let real = |mut scene: SceneConfig| {
        scene.use_real_camera();
        scene
    };
    let corner_real = real(corner.clone());
    let narrow_real = real(narrow.clone());
    let cases = [
        ("middle", &middle, 0),
        ("middle", &middle, 1),
        ("corner", &corner, 2),
        ("turned", &turned, 3),
        ("brick", &brick, 4),
        ("narrow brick", &narrow, 5),
        ("corner, real camera", &corner_real, 1),
        ("narrow brick, real camera", &narrow_real, 2),
    ];
    std::thread::scope(|s| {
        for (name, scene, seed) in cases {
            s.spawn(move || nudged_and_stacked(name, scene, seed));
        }
    });
}
