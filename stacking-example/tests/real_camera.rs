//! The full match with world.md's real camera (noise, a 2 cm z bias, dropouts, the mount's
//! calibration error that biases every detection by viewpoint, occlusion), judged from the
//! simulator's ground truth.
//!
//! Under the viewpoint bias a turntable grasp closes a few mm off where it was planned,
//! often further from the base, and the turntable's near stretch is at the edge of the
//! Panda's reach: there going straight up takes the wrist away from the shoulder, so the
//! straight lift has no IK and (on main before this test) the block was let go. The lift
//! then goes up and a little towards the base instead.

use reach_stacking::run::{RunOptions, RunReport, run_match};
use reach_stacking::scene::SceneConfig;

fn real_camera_match(seed: u64) -> RunReport {
    let mut scene = SceneConfig::default();
    scene.use_real_camera();
    run_match(&scene, seed, &RunOptions::default()).unwrap()
}

/// Seed 18 grasps a turntable block off centre at the edge of reach: its straight lift
/// has no IK (the strategy notes the slanted lift it took instead), and still every
/// turntable grasp holds as the judge sees it, four turntable blocks stand on the tower,
/// and nothing touches the tables, platforms or turntable.
#[test]
fn an_off_centre_grasp_at_the_edge_of_reach_lifts_slanted_and_holds() {
    let report = real_camera_match(18);
    let s = &report.summary;
    let events: Vec<&str> = report.log.events.iter().map(|(_, e)| e.as_str()).collect();
    assert!(
        events
            .iter()
            .any(|e| e.starts_with("lift") && e.contains("inwards")),
        "the straight lift was out of reach once: {events:?}"
    );
    assert!(
        !events.iter().any(|e| e.contains("recovering")),
        "no step failed: {events:?}"
    );
    assert_eq!(s.static_stacked, 4, "{s:?}");
    assert_eq!(s.dynamic_stacked, 4, "{s:?}");
    assert_eq!(
        s.judged_dynamic_grasp_successes, s.dynamic_grasp_attempts,
        "every turntable grasp held, judged from the physics: {s:?}"
    );
    assert_eq!((s.env_collisions, s.reflex_errors), (0, 0), "{s:?}");
}
