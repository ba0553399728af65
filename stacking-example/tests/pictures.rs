//! Pictures of a run: the strategy's log of moves, frames and fits; replay of a record;
//! the eval plots; and (with the `rerun` feature) the rerun recording read back.

use reach_stacking::run::{RunOptions, RunReport, run_match};
use reach_stacking::scene::SceneConfig;
use reach_stacking::strategy::log::{GraspOutcome, MoveKind, Phase};
use std::sync::OnceLock;

/// One full match (static and dynamic blocks) on seed 0, recorded at 20 Hz, shared by the
/// tests.
fn full_match() -> &'static RunReport {
    static REPORT: OnceLock<RunReport> = OnceLock::new();
    REPORT.get_or_init(|| {
        let options = RunOptions {
            record_period: Some(0.05),
            ..RunOptions::default()
        };
        run_match(&SceneConfig::default(), 0, &options).expect("the match runs")
    })
}

#[test]
fn every_move_is_logged_with_its_query() {
    let report = full_match();
    let log = &report.log;
    assert!(log.moves.len() > 20, "{} moves", log.moves.len());
    for m in &log.moves {
        assert_eq!(m.waypoints.first(), Some(&m.start));
        assert_eq!(m.waypoints.last(), Some(&m.goal));
        assert!(m.duration >= 0.0 && m.plan_ms >= 0.0);
        for o in &m.obstacles {
            assert!(o.name.starts_with("block_") || o.name.starts_with("tower_"));
            assert!(o.half_extents.iter().all(|h| *h > 0.025 && *h < 0.04));
        }
    }
    let kinds = |k: MoveKind| log.moves.iter().filter(|m| m.kind == k).count();
    assert!(kinds(MoveKind::Joint) > 0 && kinds(MoveKind::Line) > 0);
    assert_eq!(kinds(MoveKind::Follow), log.dynamic_grasp_attempts);
    // Each descent, transfer and follow is there, the transfers carrying the block.
    let of = |p: Phase| log.moves.iter().filter(move |m| m.phase == p);
    assert_eq!(of(Phase::Transfer).count(), log.grasp_successes);
    assert!(of(Phase::Transfer).all(|m| m.attached.is_some()));
    assert!(of(Phase::Approach).all(|m| m.attached.is_none()));
    assert_eq!(
        of(Phase::Descend).count(),
        log.grasp_attempts - log.dynamic_grasp_attempts
    );
    // The first transfer avoids the static blocks still on the platform.
    let first = of(Phase::Transfer).next().expect("a transfer");
    assert!(first.obstacles.len() >= 3, "{:?}", first.obstacles);
    // Moves follow one another in time, and each starts where the arm was.
    for pair in log.moves.windows(2) {
        assert!(pair[1].start_time >= pair[0].start_time);
    }
    let frames = &report.record;
    for m in log.moves.iter().filter(|m| m.kind == MoveKind::Joint) {
        let Some(f) = frames.iter().find(|f| (f.t - m.start_time).abs() < 1e-6) else {
            continue;
        };
        let q = f.robots[0].joints;
        let step = q
            .iter()
            .zip(&m.start)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            step < 1e-3,
            "move at {} starts {step} rad off",
            m.start_time
        );
    }
}

#[test]
fn camera_frames_fits_and_grasps_are_logged() {
    let log = &full_match().log;
    let detect: Vec<_> = log
        .frames
        .iter()
        .filter(|f| f.phase == Phase::Detect)
        .collect();
    assert!(!detect.is_empty());
    assert!(detect[0].detections.len() >= 4);
    assert!(log.frames.iter().any(|f| f.phase == Phase::Watch));
    for pair in log.frames.windows(2) {
        assert!(pair[1].time >= pair[0].time);
    }
    // The tracker's fits: centre near the layout's turntable, intercepts chosen.
    assert!(!log.fits.is_empty());
    assert!(log.fits.iter().all(|f| f.rate.is_finite() && f.rms < 0.01));
    let intercepts = log.fits.iter().filter(|f| f.intercept.is_some()).count();
    assert!(intercepts >= log.dynamic_grasp_attempts);
    // One grasp record per grasp closed, outcomes matching the counters.
    assert_eq!(log.grasps.len(), log.grasp_attempts);
    let placed = log
        .grasps
        .iter()
        .filter(|g| g.outcome == GraspOutcome::Placed)
        .count();
    assert_eq!(placed, log.placed.len());
    assert_eq!(
        log.grasps.iter().filter(|g| g.dynamic).count(),
        log.dynamic_grasp_attempts
    );
    assert!(log.grasps.iter().all(|g| g.attempt >= 1));
}
