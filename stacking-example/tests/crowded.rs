//! Crowded platforms (the seed's Table 2): the four static blocks at random on their
//! platform, any yaw, centres at least 7, 8 or 9 cm apart (gaps down to 1.9 cm between
//! faces, narrower than the fully open fingers need): all four are stacked, no link touches
//! the environment (ground truth). Among the 7 cm seeds are layouts whose grasps need the
//! hand above the neighbours' tops and a lift beside a block a few millimetres away.

use reach_stacking::run::{DynamicStrategy, RunOptions, run_match};
use reach_stacking::scene::{SceneConfig, StaticPlacement};

#[test]
fn random_placements_seven_to_nine_centimetres_apart_are_all_stacked() {
    let options = RunOptions {
        dynamic: DynamicStrategy::None,
        ..RunOptions::default()
    };
    for (distance, seed) in [
        (0.07, 0),
        (0.07, 3),
        (0.07, 17),
        (0.08, 0),
        (0.08, 1),
        (0.09, 2),
    ] {
        let mut scene = SceneConfig::default();
        scene.blocks.dynamic_count = 0;
        scene.blocks.static_placement = StaticPlacement::Random;
        scene.blocks.static_min_center_distance = distance;
        let report = run_match(&scene, seed, &options).unwrap();
        let s = &report.summary;
        let narrow = report
            .log
            .phases
            .iter()
            .filter(|p| p.note.contains("narrow"))
            .count();
        println!(
            "{distance} m, seed {seed}: {} stacked, {narrow} narrow grasps",
            s.static_stacked
        );
        assert_eq!(
            s.static_stacked, 4,
            "{distance} m, seed {seed}: {:?}",
            report.tower
        );
        assert_eq!(s.env_collisions, 0, "{:?}", report.contacts);
        assert_eq!(report.stopped, None);
    }
}
