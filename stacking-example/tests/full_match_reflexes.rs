//! The whole match against the controller's checks (position, velocity, acceleration and
//! jerk of every 1 ms command) with the strategy's computing charged to the clock: no
//! reflex on the test seeds, the static blocks and four turntable blocks stacked as before.

use reach_stacking::run::{ComputeTime, RunOptions, run_match};
use reach_stacking::scene::SceneConfig;

#[test]
fn full_matches_trigger_no_reflex_with_computing_charged() {
    let options = RunOptions {
        compute_time: ComputeTime::MEASURED,
        ..RunOptions::default()
    };
    for seed in [0, 1, 2] {
        let report = run_match(&SceneConfig::default(), seed, &options).unwrap();
        let s = &report.summary;
        assert_eq!(s.reflex_errors, 0, "seed {seed}: {:?}", report.stopped);
        assert!(
            report.stopped.is_none(),
            "seed {seed}: {:?}",
            report.stopped
        );
        assert_eq!(s.static_stacked, 4, "seed {seed}");
        assert!(
            s.dynamic_stacked >= 4,
            "seed {seed}: {} dynamic",
            s.dynamic_stacked
        );
        assert!(
            s.compute_charged_s > 0.0,
            "seed {seed}: the clock was charged"
        );
        assert_eq!(s.env_collisions, 0, "seed {seed}");
    }
}
