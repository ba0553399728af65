//! The binary's printing: a match phase by phase with its summary, and an evaluation's
//! table.

pub(crate) mod demo;
pub(crate) mod faults;

use reach_stacking::figures::SEED_STATIC_S;
use reach_stacking::run::{EvalSummary, RunError, RunReport, Spread};
use reach_stacking::scene::SceneConfig;

/// The seed report's dynamic figures, for comparison.
const SEED_DYNAMIC: &str = "the seed: 52 % a grasp, 71.8 s a cycle";

/// A match as one JSON object: the summary, or for a two-team match both teams' and the
/// winner.
pub(crate) fn match_json(report: &RunReport) -> serde_json::Result<String> {
    match &report.opponent {
        None => serde_json::to_string(&report.summary),
        Some(_) => {
            let teams: Vec<_> = report.teams().iter().map(|r| r.summary.clone()).collect();
            serde_json::to_string(&serde_json::json!({
                "seed": report.summary.seed,
                "teams": teams,
                "winner": report.winner(),
            }))
        }
    }
}

/// A match: for each team one line per phase, then what the ground truth says.
pub(crate) fn print_run(scene: &SceneConfig, report: &RunReport) {
    for r in report.teams() {
        print_team(scene, r);
    }
    if report.opponent.is_some() {
        println!();
        match report.winner() {
            Some(team) => println!("winner: {team}"),
            None => println!("a tie"),
        }
    }
}

fn print_team(scene: &SceneConfig, report: &RunReport) {
    let s = &report.summary;
    println!(
        "reach-stacking: seed {}, {} robot, {} static blocks, dynamic strategy {}",
        s.seed,
        s.team,
        scene.blocks.static_per_team,
        s.dynamic_strategy.name()
    );
    println!(
        "{:<9} {:>5} {:>8} {:>8} {:>7} {:>8}  note",
        "phase", "block", "start s", "end s", "took s", "plan ms"
    );
    for p in &report.log.phases {
        let block = p.block.map_or("-".to_string(), |b| b.to_string());
        println!(
            "{:<9} {:>5} {:>8.3} {:>8.3} {:>7.3} {:>8.3}  {}",
            p.phase.name(),
            block,
            p.start,
            p.end,
            p.end - p.start,
            p.plan_ms,
            p.note
        );
    }
    if let Some(why) = &report.stopped {
        println!("stopped early: {why}");
    }
    for (t, what) in &report.log.events {
        println!("noticed at {t:.2} s: {what}");
    }
    print_phase_totals(report);
    print_summary(scene, report);
}

fn print_phase_totals(report: &RunReport) {
    println!();
    println!(
        "{:<9} {:>5} {:>9} {:>9} {:>9}",
        "phase", "count", "total s", "mean s", "plan ms"
    );
    for (phase, count, seconds, ms) in report.log.per_phase() {
        println!(
            "{:<9} {:>5} {:>9.3} {:>9.3} {:>9.3}",
            phase.name(),
            count,
            seconds,
            seconds / count as f64,
            ms
        );
    }
}

fn print_summary(scene: &SceneConfig, report: &RunReport) {
    let s = &report.summary;
    let rows: Vec<(&str, String)> = vec![
        (
            "static blocks stacked (ground truth)",
            format!("{} of {}", s.static_stacked, scene.blocks.static_per_team),
        ),
        ("dynamic blocks stacked", s.dynamic_stacked.to_string()),
        (
            "dynamic grasps",
            format!(
                "{} of {} held as judged, {} by the width check ({SEED_DYNAMIC})",
                s.judged_dynamic_grasp_successes,
                s.dynamic_grasp_attempts,
                s.dynamic_grasp_successes
            ),
        ),
        (
            "mean dynamic cycle",
            s.mean_dynamic_cycle_s.map_or("-".into(), |c| {
                format!("{c:.2} s over {}", s.dynamic_cycles_s.len())
            }),
        ),
        ("tower height", format!("{:.4} m", s.tower_height_m)),
        ("score", format!("{:.0}", s.score)),
        (
            "static phase (sim time)",
            format!("{:.2} s (the seed: {SEED_STATIC_S} s)", s.static_phase_s),
        ),
        (
            "sim time",
            format!(
                "{:.2} s{}",
                s.sim_time_s,
                if s.time_up { " (time up)" } else { "" }
            ),
        ),
        (
            "wall time",
            format!("{:.2} s ({:.0} x real time)", s.wall_time_s, report.speed),
        ),
        (
            "grasps",
            format!(
                "{} of {} held as judged, {} by the width check",
                s.judged_grasp_successes, s.grasp_attempts, s.grasp_successes
            ),
        ),
        (
            "mean place error",
            s.mean_place_error_m
                .map_or("-".into(), |e| format!("{:.2} mm", 1e3 * e)),
        ),
        ("longest planning", format!("{:.3} ms", s.max_plan_ms)),
        ("env collisions", s.env_collisions.to_string()),
        ("reflex errors", s.reflex_errors.to_string()),
        (
            "computing charged to the clock",
            format!("{:.3} s", s.compute_charged_s),
        ),
    ];
    println!();
    for (what, value) in rows {
        println!("{what:<38} {value}");
    }
    for b in &report.tower.blocks {
        let target = report.log.place_targets.iter().find(|(id, _)| *id == b.id);
        let truth = report.blocks.iter().find(|s| s.id == b.id);
        let off = match (target, truth) {
            (Some((_, t)), Some(s)) => {
                let p = s.pose.translation.vector;
                format!(
                    ", {:.2} mm from its target",
                    1e3 * (p.xy() - nalgebra::Vector2::new(t[0], t[1])).norm()
                )
            }
            _ => String::new(),
        };
        println!(
            "  layer {}: block {} at {:.1} mm{}{off}",
            b.layer,
            b.id,
            b.altitude_mm,
            if b.upright { "" } else { ", not upright" }
        );
    }
    for c in report.contacts.iter().take(5) {
        println!(
            "  env collision at {:.2} s: {} touched {:?}",
            c.time, c.robot_part, c.part
        );
    }
}

/// An evaluation: rates, then means and spreads, then the failures.
pub(crate) fn print_eval(
    scene: &SceneConfig,
    e: &EvalSummary,
    reports: &[Result<RunReport, RunError>],
    wall: f64,
) {
    println!(
        "reach-stacking eval: {} matches, {} static blocks each, {wall:.1} s wall on {} thread{}",
        e.runs,
        scene.blocks.static_per_team,
        rayon::current_num_threads(),
        if rayon::current_num_threads() == 1 {
            ""
        } else {
            "s"
        }
    );
    let pct = |x: f64| format!("{:.1} %", 100.0 * x);
    println!(
        "{:<40} {}",
        "all static blocks stacked",
        pct(e.static_success_rate)
    );
    println!(
        "{:<40} {}",
        "... and no env collision",
        pct(e.clean_success_rate)
    );
    println!(
        "{:<40} {:.2}",
        "mean static blocks stacked", e.mean_static_stacked
    );
    println!(
        "{:<40} {} (judged: {})",
        "grasps held (width check)",
        pct(e.grasp_success_rate),
        pct(e.judged_grasp_success_rate)
    );
    println!(
        "{:<40} {} in {} matches",
        "env collisions", e.env_collisions, e.runs_with_env_collisions
    );
    println!("{:<40} {}", "reflex errors", e.reflex_errors);
    println!("{:<40} {:.0}", "mean score", e.mean_score);
    println!(
        "{:<40} {} ({SEED_DYNAMIC})",
        "dynamic grasps held (judged)",
        pct(e.judged_dynamic_grasp_success_rate)
    );
    println!(
        "{:<40} {}",
        "... by the width check (belief)",
        pct(e.dynamic_grasp_success_rate)
    );
    println!(
        "{:<40} {:.2}",
        "mean dynamic blocks stacked", e.mean_dynamic_stacked
    );
    println!(
        "{:<40} {}",
        "matches with 4 or more dynamic",
        pct(e.four_dynamic_rate)
    );
    println!(
        "{:<40} {:.2} s",
        "mean dynamic cycle", e.mean_dynamic_cycle_s
    );
    println!(
        "{:<40} {:.0} x real time",
        "simulation speed per thread", e.sim_speed
    );
    println!();
    println!("{:<28} {:>10} {:>10} {:>10}", "", "mean", "p5", "p95");
    let row = |what: &str, s: &Spread, scale: f64, unit: &str| {
        println!(
            "{:<28} {:>10.3} {:>10.3} {:>10.3}  {unit}",
            what,
            s.mean * scale,
            s.p5 * scale,
            s.p95 * scale
        );
    };
    row("static phase (sim)", &e.static_phase_s, 1.0, "s");
    row("dynamic blocks stacked", &e.dynamic_stacked, 1.0, "");
    row("score", &e.score, 1.0, "");
    row("wall time per match", &e.wall_time_s, 1.0, "s");
    row("mean place error", &e.place_error_m, 1e3, "mm");
    row("longest planning", &e.max_plan_ms, 1.0, "ms");
    println!();
    println!(
        "{:<10} {:>10} {:>14} {:>12} {:>14}",
        "phase", "per match", "s per match", "mean s", "max plan ms"
    );
    for f in &e.phases {
        println!(
            "{:<10} {:>10.2} {:>14.3} {:>12.3} {:>14.3}",
            f.phase.name(),
            f.per_match,
            f.seconds_per_match,
            f.mean_s,
            f.max_plan_ms
        );
    }
    if !e.failed_seeds.is_empty() {
        println!();
        println!(
            "seeds not fully stacked or touching the environment: {:?}",
            e.failed_seeds
        );
        for r in reports.iter().filter_map(|r| r.as_ref().ok()) {
            if e.failed_seeds.contains(&r.summary.seed) {
                println!(
                    "  seed {}: {} static and {} dynamic stacked, {} env collisions{}",
                    r.summary.seed,
                    r.summary.static_stacked,
                    r.summary.dynamic_stacked,
                    r.summary.env_collisions,
                    r.stopped
                        .as_ref()
                        .map_or(String::new(), |w| format!(", stopped: {w}"))
                );
            }
        }
    }
    for error in &e.errors {
        println!("could not run: {error}");
    }
}
