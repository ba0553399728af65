//! The dynamic task and the full match on the simulator, judged from ground truth: the
//! turntable's motion recovered from noisy sightings and predicted by Eq. 22, turntable
//! blocks on the tower, faults survived, the seed's Algorithm 4, both teams in one world,
//! and the same seed playing the same match.

use nalgebra::{UnitQuaternion, Vector2, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_stacking::run::{DynamicStrategy, RunOptions, RunReport, run_match};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::sim::World;
use reach_stacking::spawn::BlockKind;
use reach_stacking::strategy::tracking::{TrackOptions, TurntableTracker};
use reach_stacking::strategy::{DynamicOptions, Phase, UNKNOWN_BLOCK};

/// A standard normal sample (Box-Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u: f64 = rng.random_range(f64::EPSILON..1.0);
    let v: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// The tower the physics says stands: one block a layer from 1 up, each upright.
fn assert_tower_stands(report: &RunReport, what: &str) {
    let mut layers: Vec<usize> = report.tower.blocks.iter().map(|b| b.layer).collect();
    layers.sort();
    let expected: Vec<usize> = (1..=layers.len()).collect();
    assert_eq!(layers, expected, "{what}: {:?}", report.tower);
    for b in &report.tower.blocks {
        assert!(b.upright, "{what}: {b:?}");
        let altitude = 25.4 + 50.8 * (b.layer - 1) as f64;
        assert!((b.altitude_mm - altitude).abs() < 2.0, "{what}: {b:?}");
    }
}

fn dynamic_on_tower(report: &RunReport) -> usize {
    report
        .tower
        .blocks
        .iter()
        .filter(|b| b.kind == BlockKind::Dynamic)
        .count()
}

/// Sightings of the sim's turntable blocks with 3 mm of noise in x and y (what is left
/// of the camera's error once a sighting is put on the disc's plane), 5 degrees in yaw,
/// and one in twenty a gross outlier 5 cm off: the fit recovers the disc's centre within
/// 5 mm and its rate within 2 %, and Eq. 22 then predicts where every block is 10 s
/// after the last sighting, against the physics. So it does from the strategy's priors
/// when they are wrong (the centre 5 cm off, the rate's sign reversed, the rate doubled):
/// centre and rate come from what is seen.
#[test]
fn the_turntable_fit_recovers_centre_and_rate_and_predicts_ten_seconds_ahead() {
    let scene = SceneConfig::default();
    let mut world = World::new(&scene, 21).unwrap();
    world.run_for(1.5);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let centre = Vector2::from(scene.turntable.center);
    let rate = scene.turntable.rate;
    let strategy = DynamicOptions::default();
    let rest = 0.2254;
    let priors = [
        (
            "no prior",
            TrackOptions {
                rest_z: rest,
                ..TrackOptions::default()
            },
        ),
        ("true priors", strategy.track_options(centre, rate, rest)),
        (
            "centre 5 cm off",
            strategy.track_options(centre + Vector2::new(0.05, 0.0), rate, rest),
        ),
        ("rate reversed", strategy.track_options(centre, -rate, rest)),
        (
            "rate doubled",
            strategy.track_options(centre, 2.0 * rate, rest),
        ),
        (
            "all wrong",
            strategy.track_options(centre + Vector2::new(-0.03, 0.04), -2.0 * rate, rest),
        ),
    ];
    let mut trackers: Vec<_> = priors
        .iter()
        .map(|(_, o)| TurntableTracker::new(o.clone()))
        .collect();
    let (mut seen, mut outliers) = (0, 0);
    for _ in 0..120 {
        let t = world.time();
        for b in world.blocks() {
            if b.kind != BlockKind::Dynamic {
                continue;
            }
            let mut p = b.pose.translation.vector;
            if rng.random_range(0.0..1.0) < 0.05 {
                let a = rng.random_range(0.0..std::f64::consts::TAU);
                p += Vector3::new(a.cos(), a.sin(), 0.0) * 0.05;
                outliers += 1;
            } else {
                p += Vector3::new(normal(&mut rng), normal(&mut rng), 0.0) * 0.003;
            }
            let turn = UnitQuaternion::from_axis_angle(
                &Vector3::z_axis(),
                normal(&mut rng) * 5f64.to_radians(),
            );
            for tracker in &mut trackers {
                tracker.observe(t, b.id, &p, &(turn * b.pose.rotation));
            }
            seen += 1;
        }
        world.run_for(0.05);
    }
    assert!(
        seen > 900 && outliers > 20,
        "{seen} sightings, {outliers} outliers"
    );
    for ((what, _), tracker) in priors.iter().zip(&mut trackers) {
        let fit = tracker.fit().unwrap().clone();
        println!(
            "{what}: centre ({:.5}, {:.5}) for ({:.5}, {:.5}), rate {:.6} for {rate}",
            fit.centre.x, fit.centre.y, centre.x, centre.y, fit.rate
        );
        assert!((fit.centre - centre).norm() < 0.005, "{what}: {fit:?}");
        assert!(((fit.rate - rate) / rate).abs() < 0.02, "{what}: {fit:?}");
    }
    world.run_for(10.0);
    let t = world.time();
    for ((what, _), tracker) in priors.iter().zip(&trackers) {
        let mut worst: f64 = 0.0;
        for b in world
            .blocks()
            .iter()
            .filter(|b| b.kind == BlockKind::Dynamic)
        {
            let predicted = tracker.predict(b.id, t).unwrap();
            let error = (predicted.position.xy() - b.pose.translation.vector.xy()).norm();
            worst = worst.max(error);
        }
        println!(
            "{what}: worst prediction error 10 s ahead: {:.2} mm",
            1e3 * worst
        );
        assert!(worst < 0.005, "{what}: worst prediction error {worst} m");
    }
}

/// The README's match: static blocks, then the turntable's, until time is up. The README
/// claims 4 static and 4 dynamic blocks on the tower (the arm's reach) on its seeds; seed 0
/// is the first of them.
#[test]
fn a_default_match_stacks_turntable_blocks_on_the_static_ones() {
    let report = run_match(&SceneConfig::default(), 0, &RunOptions::default()).unwrap();
    let s = &report.summary;
    assert_eq!(report.stopped, None);
    assert_eq!(s.env_collisions, 0, "{:?}", report.contacts);
    assert_eq!(s.static_stacked, 4, "{:?}", report.tower);
    assert_eq!(dynamic_on_tower(&report), 4, "{:?}", report.tower);
    // The judge saw every dynamic block on the tower held (its own grasp of it).
    assert!(s.judged_dynamic_grasp_successes >= 4, "{s:?}");
    assert!(s.judged_grasp_successes >= 8, "{s:?}");
    assert_eq!(s.dynamic_stacked, dynamic_on_tower(&report));
    assert_tower_stands(&report, "default match");
    // The static layers come first: every dynamic block stands above every static one.
    let top_static = report
        .tower
        .blocks
        .iter()
        .filter(|b| b.kind != BlockKind::Dynamic)
        .map(|b| b.layer)
        .max()
        .unwrap();
    assert_eq!(top_static, 4);
    assert!(s.dynamic_grasp_successes >= s.dynamic_stacked);
    assert_eq!(s.dynamic_cycles_s.len(), s.dynamic_stacked);
    assert!(
        s.score > 406.0,
        "a dynamic block adds to the static tower's score"
    );
}

/// The seed's competition failure: every detection 2 cm too high. The camera's error is
/// learnt from blocks at rest, so the static blocks are still all stacked and no link
/// touches a table, a platform or the turntable, the dynamic part included.
#[test]
fn a_two_centimetre_z_bias_still_stacks_the_static_blocks_without_env_collisions() {
    let mut scene = SceneConfig::default();
    scene.noise.z_bias = 0.02;
    std::thread::scope(|s| {
        for seed in [1, 8] {
            let scene = &scene;
            s.spawn(move || {
                let report = run_match(scene, seed, &RunOptions::default()).unwrap();
                let what = format!("seed {seed}");
                assert_eq!(
                    report.summary.static_stacked, 4,
                    "{what}: {:?}",
                    report.tower
                );
                assert_eq!(
                    report.summary.env_collisions, 0,
                    "{what}: {:?}",
                    report.contacts
                );
                assert!(dynamic_on_tower(&report) >= 1, "{what}: {:?}", report.tower);
                assert_tower_stands(&report, &what);
            });
        }
    });
}

/// Faults on cue: grasps knocked out of the closing jaws (a static one and a turntable
/// one), a block slipping out on the way, the tower's top block knocked off. The task
/// notices each (the width, the tower seen from above), tries again and builds on the
/// tower as it stands.
#[test]
fn missed_grasps_a_slip_and_a_knocked_tower_are_survived() {
    let mut scene = SceneConfig::default();
    scene.faults.missed_grasps = vec![2, 6];
    scene.faults.slips = vec![7];
    scene.faults.knock_tower_at = vec![40.0];
    let report = run_match(&scene, 0, &RunOptions::default()).unwrap();
    let s = &report.summary;
    assert_eq!(report.stopped, None);
    assert_eq!(s.env_collisions, 0, "{:?}", report.contacts);
    assert_tower_stands(&report, "faults");
    assert_eq!(
        s.static_stacked + s.dynamic_stacked,
        report.tower.blocks.len()
    );
    assert!(s.dynamic_stacked >= 2, "{:?}", report.tower);
    let missed = report
        .log
        .phases
        .iter()
        .filter(|p| p.phase == Phase::Grasp && p.note.contains("missed"))
        .count();
    assert!(missed >= 2, "both knocked grasps read as misses");
    assert!(s.grasp_attempts > s.grasp_successes);
    // The knocked block was seen missing: a look at the tower found fewer layers than
    // believed.
    let fewer = report.log.phases.iter().any(|p| {
        p.phase == Phase::Verify && p.start > 40.0 && {
            let seen: Option<usize> = p.note.split(' ').next().and_then(|n| n.parse().ok());
            let believed: Option<usize> = p
                .note
                .rsplit("believed ")
                .next()
                .and_then(|n| n.trim_end_matches(')').parse().ok());
            matches!((seen, believed), (Some(a), Some(b)) if a < b)
        }
    });
    assert!(fewer, "the knock was noticed: {:?}", report.log.phases);
}

/// `--dynamic-strategy seed`: Algorithm 4 at its fixed, tilted grab pose, closing until
/// the width says a block, sleeping 7 s between tries; its grasps and cycles are counted
/// the seed's way (a grasp per close), and it touches no table, platform or turntable.
#[test]
fn the_seeds_algorithm_4_plays_as_a_strategy() {
    let options = RunOptions {
        dynamic: DynamicStrategy::Seed,
        ..RunOptions::default()
    };
    // Seed 2: Algorithm 4 sets whatever its blind closes pinched on the tower unchecked, so
    // where its closes fall decides whether a block pinched off centre knocks the tower and
    // leaves no pre-place pose: on seed 0 after the jerk-limited timings of issue 15, on
    // seed 1 after the static places took the fingers' offset across the jaws.
    let report = run_match(&SceneConfig::default(), 2, &options).unwrap();
    let s = &report.summary;
    assert_eq!(s.static_stacked, 4);
    assert_eq!(s.env_collisions, 0, "{:?}", report.contacts);
    assert!(s.time_up, "it waits for blocks until time is up");
    assert!(s.dynamic_grasp_attempts >= 5, "{s:?}");
    assert!(s.dynamic_grasp_successes <= s.dynamic_grasp_attempts);
    let waits: Vec<_> = report
        .log
        .phases
        .iter()
        .filter(|p| p.phase == Phase::Wait)
        .collect();
    assert!(!waits.is_empty());
    for w in &waits {
        assert!(w.end - w.start >= 7.0, "the seed sleeps 7 s: {w:?}");
        assert_eq!(w.block, None, "the seed does not know its blocks");
    }
    assert!(
        report
            .log
            .dynamic_cycles
            .iter()
            .all(|(id, ..)| *id == UNKNOWN_BLOCK)
    );
    assert!(report.log.phases.iter().all(|p| p.phase != Phase::Watch));
}

/// The two-team match: both arms in one world, each its own strategy on its own thread,
/// sharing the turntable; each stacks on its own goal platform and the winner is the one
/// the scoring rules pick.
#[test]
fn both_teams_play_in_one_world_sharing_the_turntable() {
    let scene = SceneConfig {
        robots: vec![Team::Blue, Team::Red],
        ..SceneConfig::default()
    };
    let report = run_match(&scene, 4, &RunOptions::default()).unwrap();
    let teams = report.teams();
    assert_eq!(teams.len(), 2);
    let mut dynamic_ids = Vec::new();
    for r in &teams {
        let what = format!("{}", r.summary.team);
        assert_eq!(r.tower.team, r.summary.team);
        assert_eq!(r.summary.static_stacked, 4, "{what}: {:?}", r.tower);
        assert!(r.summary.dynamic_stacked >= 1, "{what}: {:?}", r.tower);
        assert_eq!(r.summary.env_collisions, 0, "{what}: {:?}", r.contacts);
        assert_tower_stands(r, &what);
        for b in &r.tower.blocks {
            match b.kind {
                BlockKind::Static(team) => assert_eq!(team, r.summary.team),
                BlockKind::Dynamic => dynamic_ids.push(b.id),
            }
        }
    }
    let n = dynamic_ids.len();
    dynamic_ids.sort();
    dynamic_ids.dedup();
    assert_eq!(
        dynamic_ids.len(),
        n,
        "a turntable block is in one tower only"
    );
    let (a, b) = (&teams[0].summary, &teams[1].summary);
    let expected = if (a.score, a.tower_height_m) > (b.score, b.tower_height_m) {
        Some(a.team)
    } else if (a.score, a.tower_height_m) < (b.score, b.tower_height_m) {
        Some(b.team)
    } else {
        None
    };
    if a.score != b.score || a.tower_height_m != b.tower_height_m {
        assert_eq!(report.winner(), expected);
    }
}

/// Same seed, same match: the full match with a noisy camera twice, every phase at the
/// same time and every body where it was, to the bit.
#[test]
fn the_same_seed_plays_the_same_full_match() {
    let mut scene = SceneConfig::default();
    scene.noise.depth_sigma = 0.01;
    scene.noise.lateral_sigma = 0.003;
    scene.noise.angle_sigma_deg = 5.0;
    scene.noise.z_bias = 0.02;
    scene.noise.dropout = 0.1;
    let options = RunOptions {
        time_limit: Some(60.0),
        ..RunOptions::default()
    };
    let (a, b) = std::thread::scope(|s| {
        let one = s.spawn(|| run_match(&scene, 3, &options).unwrap());
        let two = s.spawn(|| run_match(&scene, 3, &options).unwrap());
        (one.join().unwrap(), two.join().unwrap())
    });
    let times = |r: &RunReport| {
        r.log
            .phases
            .iter()
            .map(|p| (p.phase, p.block, p.start, p.end, p.note.clone()))
            .collect::<Vec<_>>()
    };
    assert!(
        a.summary.dynamic_grasp_attempts > 0,
        "it reached the turntable"
    );
    assert_eq!(times(&a), times(&b));
    assert_eq!(a.blocks, b.blocks);
}

/// `--record`: the world's state at the record's rate, every block and link, the phase
/// the strategy was in; the last frame is the ground truth at the end.
#[test]
fn a_record_holds_every_body_at_its_rate() {
    let options = RunOptions {
        time_limit: Some(20.0),
        record_period: Some(0.1),
        ..RunOptions::default()
    };
    let report = run_match(&SceneConfig::default(), 2, &options).unwrap();
    let frames = &report.record;
    assert!(frames.len() >= 195, "{} frames", frames.len());
    for w in frames.windows(2) {
        assert!(
            (w[1].t - w[0].t - 0.1).abs() < 1e-3,
            "{} then {}",
            w[0].t,
            w[1].t
        );
    }
    for f in frames {
        assert_eq!(f.blocks.len(), 16);
        assert_eq!(f.robots.len(), 1);
        assert_eq!(f.robots[0].links.len(), 11);
    }
    let phased = frames
        .iter()
        .filter(|f| f.robots[0].phase.is_some())
        .count();
    assert!(
        phased > frames.len() / 2,
        "{phased} of {} frames",
        frames.len()
    );
    let last = frames.last().unwrap();
    for b in &report.blocks {
        let recorded = last.blocks.iter().find(|r| r.id == b.id).unwrap();
        let p = b.pose.translation.vector;
        let moved = (Vector3::new(recorded.pose[0], recorded.pose[1], recorded.pose[2]) - p).norm();
        // The last frame is at most one period before the end.
        assert!(moved < 0.01, "block {} {moved} m from its final pose", b.id);
    }
}
