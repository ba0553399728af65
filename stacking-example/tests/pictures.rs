//! Pictures of a run: the strategy's log of moves, frames and fits; replay of a record;
//! the eval plots; and (with the `rerun` feature) the rerun recording read back.

use reach_stacking::pictures::plots::{self, hex};
use reach_stacking::pictures::replay::{RecordError, Replay};
use reach_stacking::run::{RunOptions, RunReport, run_match};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::strategy::log::{GraspOutcome, MoveKind, Phase};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// A fresh folder for one test's files, removed when the test passes (kept to look at
/// when it fails).
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("reach-pictures-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a scratch folder");
    Scratch(dir)
}

/// The full match's record written as `--record` writes it.
fn record_file(dir: &Path) -> PathBuf {
    let path = dir.join("run.jsonl");
    let mut out = Vec::new();
    reach_stacking::record::write_lines(&full_match().record, &mut out).expect("written");
    std::fs::write(&path, out).expect("saved");
    path
}

fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reach-stacking"))
}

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

#[test]
fn replay_reproduces_the_phase_list_and_the_final_tower() {
    let report = full_match();
    let dir = scratch("replay");
    let replay = Replay::open(&record_file(&dir)).expect("the record reads back");
    assert_eq!(replay.frames(), report.record.as_slice());
    let log = replay.log(Team::Blue);
    assert_eq!(log.phases, report.log.phases);
    assert_eq!(log.moves, report.log.moves);
    assert_eq!(log.grasps, report.log.grasps);
    assert_eq!(log.events, report.log.events);
    let tower = replay.final_tower(Team::Blue).expect("a tower");
    let truth: Vec<(usize, usize, bool)> = report
        .tower
        .blocks
        .iter()
        .map(|b| (b.id, b.layer, b.upright))
        .collect();
    let replayed: Vec<(usize, usize, bool)> = tower
        .blocks
        .iter()
        .map(|b| (b.id, b.layer, b.upright))
        .collect();
    assert_eq!(replayed, truth);
    assert!(truth.len() >= 5, "the match built a tower: {truth:?}");
    assert!((tower.score - report.tower.score).abs() < 1e-6);

    // The command prints the same: a line per phase, then the tower layer by layer.
    let out = binary()
        .arg("replay")
        .arg(dir.join("run.jsonl"))
        .output()
        .expect("replay runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let phase_lines: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("blue phases:"))
        .skip(2)
        .take_while(|l| !l.is_empty() && !l.starts_with("event"))
        .collect();
    assert_eq!(phase_lines.len(), report.log.phases.len());
    for (line, p) in phase_lines.iter().zip(&report.log.phases) {
        let cells: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(cells[2], p.phase.name(), "{line}");
        assert_eq!(cells[0], format!("{:.3}", p.start), "{line}");
        assert!(line.ends_with(p.note.as_str()), "{line}");
    }
    let layers: Vec<(usize, usize)> = text
        .lines()
        .skip_while(|l| !l.starts_with("blue tower at"))
        .skip(2)
        .map(|l| {
            let c: Vec<usize> = l
                .split_whitespace()
                .take(2)
                .map(|v| v.parse().expect("layer and block"))
                .collect();
            (c[0], c[1])
        })
        .collect();
    let expected: Vec<(usize, usize)> = report
        .tower
        .blocks
        .iter()
        .map(|b| (b.layer, b.id))
        .collect();
    assert_eq!(layers, expected);
    assert!(text.contains(&format!("score {:.1}", report.tower.score)));
}

#[test]
fn a_truncated_or_corrupt_record_is_an_error_naming_its_line() {
    let dir = scratch("bad");
    let good = std::fs::read_to_string(record_file(&dir)).expect("read");
    let lines: Vec<&str> = good.lines().collect();
    // Cut in the middle of line 5.
    let mut truncated = lines[..4].join("\n");
    truncated.push('\n');
    truncated.push_str(&lines[4][..lines[4].len() / 2]);
    match Replay::read(truncated.as_bytes()) {
        Err(RecordError::Json { line: 5, .. }) => {}
        other => panic!("{other:?}"),
    }
    // Garbage on line 3.
    let corrupt = format!("{}\n{}\nnot json\n{}\n", lines[0], lines[1], lines[3]);
    let err = Replay::read(corrupt.as_bytes()).unwrap_err();
    assert!(matches!(err, RecordError::Json { line: 3, .. }), "{err}");
    assert!(err.to_string().starts_with("line 3:"), "{err}");
    // A frame of the wrong shape (a pose that is not 7 numbers) on line 2.
    let wrong = lines[1].replacen("\"pose\":[", "\"pose\":[\"x\",", 1);
    let err = Replay::read(format!("{}\n{wrong}\n", lines[0]).as_bytes()).unwrap_err();
    assert!(matches!(err, RecordError::Json { line: 2, .. }), "{err}");
    // Time going backwards, and nothing at all.
    let back = format!("{}\n{}\n", lines[1], lines[0]);
    assert!(matches!(
        Replay::read(back.as_bytes()),
        Err(RecordError::Order { line: 2, .. })
    ));
    assert!(matches!(
        Replay::read(&b"\n\n"[..]),
        Err(RecordError::Empty)
    ));
    // The command says so and fails, without a panic.
    let path = dir.join("truncated.jsonl");
    std::fs::write(&path, &truncated).expect("saved");
    let out = binary().arg("replay").arg(&path).output().expect("runs");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("line 5"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// The SVG's texts (titles, axis labels, tick labels).
fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect()
}

/// Elements `tag` whose `attribute` is `value`.
fn count(doc: &roxmltree::Document<'_>, tag: &str, attribute: &str, value: &str) -> usize {
    doc.descendants()
        .filter(|n| n.has_tag_name(tag) && n.attribute(attribute) == Some(value))
        .count()
}

#[test]
fn eval_plots_are_svg_with_titles_labels_and_one_mark_per_datum() {
    let second = run_match(&SceneConfig::default(), 1, &RunOptions::default()).expect("a match");
    let reports = [full_match(), &second];
    let dir = scratch("plots");
    let written = plots::write_eval_plots(&dir, &reports, Some(full_match())).expect("plots");
    assert_eq!(written.len(), 5);
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).expect(name);
    let check = |text: &str, title: &str, units: &[&str]| {
        let doc = roxmltree::Document::parse(text).expect("valid XML");
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let t = texts(&doc);
        assert!(
            t.iter().any(|s| s.starts_with(title)),
            "no title {title}: {t:?}"
        );
        for unit in units {
            assert!(
                t.iter().any(|s| s.contains(unit)),
                "no label with {unit}: {t:?}"
            );
        }
    };

    let scores = read("scores.svg");
    check(
        &scores,
        "Score per run (2 runs)",
        &["score (Value x Altitude, mm)", "runs"],
    );
    let values: Vec<f64> = reports.iter().map(|r| r.summary.score).collect();
    let bins = plots::histogram(&values, plots::bins_for(2));
    let doc = roxmltree::Document::parse(&scores).expect("xml");
    let bars = count(&doc, "rect", "fill", &hex(plots::BAR));
    assert_eq!(bars, bins.iter().filter(|b| b.count > 0).count());
    assert_eq!(bins.iter().map(|b| b.count).sum::<usize>(), 2);

    let cycles: Vec<f64> = reports
        .iter()
        .flat_map(|r| r.summary.dynamic_cycles_s.iter().copied())
        .collect();
    assert!(!cycles.is_empty());
    let text = read("dynamic_cycles.svg");
    check(
        &text,
        &format!("Dynamic cycle time ({} cycles)", cycles.len()),
        &["(s)", "cycles"],
    );
    let doc = roxmltree::Document::parse(&text).expect("xml");
    let bins = plots::histogram(&cycles, plots::bins_for(cycles.len()));
    assert_eq!(
        count(&doc, "rect", "fill", &hex(plots::BAR)),
        bins.iter().filter(|b| b.count > 0).count()
    );

    let grasps: Vec<_> = reports
        .iter()
        .flat_map(|r| r.log.grasps.iter().cloned())
        .collect();
    let text = read("grasp_outcomes.svg");
    check(
        &text,
        "Grasp outcomes per try",
        &["try on the block", "grasps"],
    );
    let doc = roxmltree::Document::parse(&text).expect("xml");
    let counts = plots::grasp_counts(&grasps);
    assert_eq!(
        counts.iter().flatten().sum::<usize>(),
        reports
            .iter()
            .map(|r| r.summary.grasp_attempts)
            .sum::<usize>()
    );
    for (k, colour) in plots::OUTCOME_COLOURS.iter().enumerate() {
        let cells = counts.iter().filter(|c| c[k] > 0).count();
        assert_eq!(
            count(&doc, "rect", "fill", &hex(*colour)),
            cells,
            "outcome {k}"
        );
    }

    let moves: Vec<_> = reports
        .iter()
        .flat_map(|r| r.log.moves.iter().cloned())
        .collect();
    let text = read("planning_cdf.svg");
    check(
        &text,
        "Planning time per move",
        &["(ms, wall clock)", "fraction of moves"],
    );
    let doc = roxmltree::Document::parse(&text).expect("xml");
    for (kind, colour) in plots::KINDS.iter().zip(plots::KIND_COLOURS) {
        let n = plots::plan_times(&moves, *kind).len();
        assert!(n > 0, "{kind:?}");
        let lines: Vec<usize> = doc
            .descendants()
            .filter(|e| e.has_tag_name("polyline") && e.attribute("stroke") == Some(&hex(colour)))
            .map(|e| {
                e.attribute("points")
                    .unwrap_or("")
                    .split_whitespace()
                    .count()
            })
            .collect();
        assert_eq!(lines, vec![n], "{kind:?}");
    }

    let text = read("prediction_error.svg");
    check(
        &text,
        "Turntable prediction error over time (seed 0)",
        &["match time (s)", "(mm)"],
    );
    let doc = roxmltree::Document::parse(&text).expect("xml");
    let (now, intercepts) = plots::prediction_errors(&full_match().log, &full_match().record);
    assert!(now.len() > 10 && intercepts.len() >= full_match().log.dynamic_grasp_attempts);
    assert_eq!(
        count(&doc, "circle", "fill", &hex(plots::NOW_POINT)),
        now.len()
    );
    assert_eq!(
        count(&doc, "circle", "fill", &hex(plots::INTERCEPT_POINT)),
        intercepts.len()
    );
    // The tracker is good to a few millimetres once it has a fit.
    let mut errors: Vec<f64> = now.iter().map(|(_, e)| *e).collect();
    errors.sort_by(f64::total_cmp);
    assert!(
        errors[errors.len() / 2] < 5.0,
        "median {} mm",
        errors[errors.len() / 2]
    );
}

#[test]
fn eval_plots_from_the_command_line() {
    let dir = scratch("eval-cli");
    let out = binary()
        .args(["eval", "--runs", "1", "--time-limit", "20", "--plots"])
        .arg(&*dir)
        .output()
        .expect("eval runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in [
        "scores",
        "dynamic_cycles",
        "grasp_outcomes",
        "planning_cdf",
        "prediction_error",
    ] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.svg"))).expect(name);
        roxmltree::Document::parse(&text).expect("valid XML");
    }
}

#[cfg(not(feature = "rerun"))]
#[test]
fn without_the_feature_rerun_output_is_a_clear_error() {
    let dir = scratch("no-rerun");
    let out = binary()
        .arg("replay")
        .arg(record_file(&dir))
        .arg("--rerun")
        .arg(dir.join("x.rrd"))
        .output()
        .expect("runs");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("without the `rerun` feature"), "{stderr}");
}

#[cfg(feature = "rerun")]
mod rerun_recordings {
    use super::*;
    use reach_stacking::pictures::rrd;
    use rerun::external::arrow::array::{Array, Float64Array};
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    use std::collections::BTreeMap;

    /// Every chunk of an .rrd file, decoded by rerun's own decoder.
    fn chunks(path: &Path) -> Vec<Chunk> {
        let file = std::io::BufReader::new(std::fs::File::open(path).expect("the recording"));
        DecoderApp::decode_lazy(file)
            .map(|msg| msg.expect("a valid message"))
            .filter_map(|msg| match msg {
                LogMsg::ArrowMsg(_, arrow) => Some(Chunk::from_arrow_msg(&arrow).expect("a chunk")),
                _ => None,
            })
            .collect()
    }

    /// Each entity's full-precision poses by sim time (ns).
    fn poses(chunks: &[Chunk]) -> BTreeMap<String, Vec<(i64, [f64; 7])>> {
        let mut out: BTreeMap<String, Vec<(i64, [f64; 7])>> = BTreeMap::new();
        for chunk in chunks {
            let Some(list) = chunk.components().get_array(rrd::POSE.into()) else {
                continue;
            };
            let timeline = rerun::time::TimelineName::from(rrd::TIMELINE);
            let Some(time) = chunk.timelines().get(&timeline) else {
                continue;
            };
            for (row, t) in time.times_raw().iter().enumerate() {
                let values = list.value(row);
                let values = values.as_any().downcast_ref::<Float64Array>().expect("f64");
                let pose: [f64; 7] = std::array::from_fn(|k| values.value(k));
                out.entry(chunk.entity_path().to_string())
                    .or_default()
                    .push((*t, pose));
            }
        }
        for v in out.values_mut() {
            v.sort_by_key(|(t, _)| *t);
        }
        out
    }

    fn short_match() -> RunReport {
        let options = RunOptions {
            time_limit: Some(20.0),
            record_period: Some(0.05),
            ..RunOptions::default()
        };
        run_match(&SceneConfig::default(), 0, &options).expect("a match")
    }

    #[test]
    fn a_recording_holds_blocks_and_links_and_the_final_truth() {
        let report = short_match();
        let dir = scratch("rrd");
        let path = dir.join("run.rrd");
        let replay = Replay::from_frames(report.record.clone()).expect("frames");
        let end = (report.summary.sim_time_s, report.blocks.as_slice());
        rrd::write(&path, &SceneConfig::default(), &replay, Some(end)).expect("written");
        let chunks = chunks(&path);
        let entities: std::collections::BTreeSet<String> =
            chunks.iter().map(|c| c.entity_path().to_string()).collect();
        for b in &report.blocks {
            assert!(
                entities.contains(&format!("/{}", rrd::block_entity(b.id))),
                "block {}",
                b.id
            );
        }
        for link in reach_stacking::record::LINKS
            .iter()
            .chain(&["panda_leftfinger", "panda_rightfinger"])
        {
            let e = format!("/{}", rrd::link_entity(Team::Blue, link));
            assert!(entities.contains(&e), "{e}");
            assert!(
                entities
                    .iter()
                    .any(|x| x.starts_with(&format!("{e}/geometry"))),
                "{e}"
            );
        }
        for e in [
            "/world/blue/plan",
            "/world/blue/detections",
            "/log/blue",
            "/world/turntable",
        ] {
            assert!(entities.contains(e), "{e} in {entities:?}");
        }
        assert!(
            entities
                .iter()
                .any(|e| e.starts_with("/plots/blue/plan_ms/"))
        );
        // Each block's last logged pose is the ground truth the match was judged on.
        let poses = poses(&chunks);
        let end_ns = (report.summary.sim_time_s * 1e9).round() as i64;
        for b in &report.blocks {
            let logged = &poses[&format!("/{}", rrd::block_entity(b.id))];
            let (t, last) = logged.last().expect("poses");
            assert!(
                (t - end_ns).abs() <= 1,
                "last pose at {t} ns, the end at {end_ns}"
            );
            let truth = reach_stacking::strategy::log::pose_array(&b.pose);
            for k in 0..7 {
                assert!(
                    (last[k] - truth[k]).abs() <= 1e-9,
                    "block {} {k}: {last:?} {truth:?}",
                    b.id
                );
            }
            // One pose per frame before it.
            assert_eq!(logged.len(), report.record.len() + 1);
        }
    }

    #[test]
    fn the_command_line_writes_recordings_of_a_match_and_of_a_record() {
        let dir = scratch("rrd-cli");
        let live = dir.join("live.rrd");
        let out = binary()
            .args(["--time-limit", "15", "--rerun"])
            .arg(&live)
            .output()
            .expect("runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let replayed = dir.join("replayed.rrd");
        let out = binary()
            .arg("replay")
            .arg(record_file(&dir))
            .arg("--rerun")
            .arg(&replayed)
            .output()
            .expect("runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        for path in [live, replayed] {
            let chunks = chunks(&path);
            let entities: std::collections::BTreeSet<String> =
                chunks.iter().map(|c| c.entity_path().to_string()).collect();
            assert!(entities.contains("/world/blocks/0"), "{entities:?}");
            assert!(entities.contains("/world/blue/panda_hand"), "{entities:?}");
        }
    }
}
