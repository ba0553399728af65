//! The full match with world.md's real camera (noise, a 2 cm z bias, dropouts, the mount's
//! calibration error that biases every detection by viewpoint, occlusion), judged from the
//! simulator's ground truth.
//!
//! Under the viewpoint bias a turntable grasp closes a few mm off where it was planned,
//! often further from the base, and the turntable's near stretch is at the edge of the
//! Panda's reach: there going straight up takes the wrist away from the shoulder, so the
//! straight lift has no IK and (on main before this test) the block was let go. The lift
//! then goes up and a little towards the base instead.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use reach_stacking::record::Frame;
use reach_stacking::run::{DynamicStrategy, RunOptions, RunReport, run_match};
use reach_stacking::scene::SceneConfig;

fn real_camera_match(seed: u64) -> RunReport {
    let mut scene = SceneConfig::default();
    scene.use_real_camera();
    run_match(&scene, seed, &RunOptions::default()).unwrap()
}

/// Seed 2 grasps a turntable block off centre at the edge of reach (seed 18 did, before
/// the places were checked and blocks moved over the one below, which shifted the
/// intercepts): its straight lift has no IK (the strategy notes the slanted lift it took
/// instead), and still every
/// turntable grasp holds as the judge sees it, four turntable blocks stand on the tower,
/// and nothing touches the tables, platforms or turntable.
#[test]
fn an_off_centre_grasp_at_the_edge_of_reach_lifts_slanted_and_holds() {
    let report = real_camera_match(2);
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

/// A recorded pose `[x, y, z, qx, qy, qz, qw]` as an isometry.
fn pose(p: [f64; 7]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(p[0], p[1], p[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(p[6], p[3], p[4], p[5])),
    )
}

/// Where block `id` sits in the tool frame in `frame`, from the ground truth (the tool
/// point 0.103 m down the hand's z).
fn truth_in_tool(frame: &Frame, id: usize) -> Option<Isometry3<f64>> {
    let hand = pose(frame.robots.first()?.link("panda_hand")?);
    let block = pose(frame.blocks.iter().find(|b| b.id == id)?.pose);
    Some((hand * Isometry3::translation(0.0, 0.0, 0.103)).inverse() * block)
}

/// The numbers of a "block N held at (x, y) mm in the tool (camera: c mm across the
/// jaws)" note: block, believed y, the camera's y.
fn held_note(note: &str) -> Option<(usize, f64, f64)> {
    let rest = note.strip_prefix("block ")?;
    let (id, rest) = rest.split_once(" held at (")?;
    let (_, rest) = rest.split_once(", ")?;
    let (y, rest) = rest.split_once(") mm in the tool (camera: ")?;
    let (camera, _) = rest.split_once(" mm")?;
    Some((id.parse().ok()?, y.parse().ok()?, camera.parse().ok()?))
}

/// Seed 85 under the real camera, on a platform the blocks do not slide on when the jaws
/// meet them (3 kg blocks, friction 20): the viewpoint bias puts each block a few mm off
/// where the camera sees it, the hand closes over the estimate, and the first finger to
/// touch stops at the block instead of pushing it to the middle, so the block sits off
/// centre across the jaws. On main before this test the place took the camera's estimate
/// (the block centred in the hand, where the hand was sent) and set blocks down that far
/// off. After every grasp the strategy's offset across the jaws is the fingers' reading:
/// within 1 mm of the block in the hand as the ground truth has it, where the camera's was
/// off by more than 4 mm at least once; four blocks stand, nothing touches the tables.
#[test]
fn the_offset_across_the_jaws_comes_from_the_fingers() {
    let mut scene = SceneConfig::default();
    scene.use_real_camera();
    scene.blocks.mass = 3.0;
    scene.platform.friction = 20.0;
    let options = RunOptions {
        record_period: Some(0.05),
        dynamic: DynamicStrategy::None,
        ..RunOptions::default()
    };
    let report = run_match(&scene, 85, &options).unwrap();
    let mut camera_off = 0.0f64;
    let mut grasps = 0;
    for (time, note) in &report.log.events {
        let Some((id, believed, camera)) = held_note(note) else {
            continue;
        };
        let frame = report.record.iter().find(|f| f.t >= *time).unwrap();
        let truth = 1e3 * truth_in_tool(frame, id).unwrap().translation.y;
        assert!(
            (believed - truth).abs() < 1.0,
            "block {id} at {time:.2} s: believed {believed:.1} mm across the jaws, truly {truth:.1}"
        );
        camera_off = camera_off.max((camera - truth).abs());
        grasps += 1;
    }
    assert_eq!(grasps, 4, "a note for every grasp that held");
    assert!(
        camera_off > 4.0,
        "the camera's estimate was off: {camera_off:.1} mm"
    );
    let s = &report.summary;
    assert_eq!(s.static_stacked, 4, "{s:?}");
    assert_eq!((s.env_collisions, s.reflex_errors), (0, 0), "{s:?}");
}

/// Seed 85 under the real camera: the turntable's fit puts blocks up to 2 cm off along the
/// jaws' pads, where the closing does not centre them, so the hand holds them that far off
/// centre (on main before this test, dynamic blocks went down up to 23 mm off the axis and
/// about 20 mm off the block below). The tower's top seen from the look pose before the
/// place, and the block just placed seen from the same pose after it, share the
/// viewpoint's bias: a block found off the one below is picked up and set over it. Judged
/// from the ground truth: four static and four dynamic blocks, every dynamic block within
/// 10 mm of the block below it, at least one moved.
#[test]
fn a_block_set_down_off_the_one_below_is_moved_over_it() {
    let report = real_camera_match(85);
    let s = &report.summary;
    assert_eq!((s.static_stacked, s.dynamic_stacked), (4, 4), "{s:?}");
    assert_eq!((s.env_collisions, s.reflex_errors), (0, 0), "{s:?}");
    let events: Vec<&str> = report.log.events.iter().map(|(_, e)| e.as_str()).collect();
    assert!(
        events
            .iter()
            .any(|e| e.contains("moved") && e.contains("over the one below")),
        "a block was moved: {events:?}"
    );
    let centres: Vec<_> = report
        .tower
        .blocks
        .iter()
        .map(|b| {
            let state = report.blocks.iter().find(|x| x.id == b.id).unwrap();
            state.pose.translation.vector.xy()
        })
        .collect();
    for (below, pair) in centres.windows(2).enumerate().skip(3) {
        let step = 1e3 * (pair[1] - pair[0]).norm();
        assert!(
            step < 10.0,
            "layer {} is {step:.1} mm off the one below",
            below + 2
        );
    }
}
