//! `reach-stacking`: the Panda block-stacking match in a rapier3d simulation.
//!
//! With no command it plays the static task on the default scene (or `--scene FILE`) and
//! prints each phase and a summary judged from the simulator's ground truth; `--json`
//! prints one JSON object instead. `eval --runs N` plays N seeded matches in parallel and
//! prints rates and times; `demo` is the simulator's scripted demo.

mod cli;

use anyhow::Context;
use clap::{Parser, Subcommand};
use reach_stacking::run::{DynamicStrategy, RunOptions, evaluate, run_match, summarize};
use reach_stacking::scene::{SceneConfig, Team};
use std::io::Write;
use std::path::PathBuf;

/// Command line.
#[derive(Debug, Parser)]
#[command(
    version,
    about = "The Panda block-stacking match in a rapier3d simulation: the static task, judged from ground truth"
)]
struct Cli {
    /// Seed of the blocks' spawn, the camera noise and the planner (eval: the first seed).
    #[arg(long, global = true, default_value_t = 0)]
    seed: u64,
    /// A TOML scene file overriding any of the defaults (see --print-scene).
    #[arg(long, global = true)]
    scene: Option<PathBuf>,
    /// Print one JSON object instead of the tables.
    #[arg(long, global = true)]
    json: bool,
    /// End the match at this simulated time (s; world.md's 180 by default, 0 for none).
    #[arg(long, global = true, default_value_t = reach_stacking::run::MATCH_SECONDS)]
    time_limit: f64,
    /// Let simulated time stand still while the strategy computes (a match reproducible to
    /// the bit); by default its computing is charged to the clock at the measured wall time.
    #[arg(long, global = true)]
    frozen_clock: bool,
    /// What plays the turntable's blocks after the static ones: ours (tracking and
    /// interception), seed (the seed's Algorithm 4), none (the static task alone).
    #[arg(long, global = true, value_enum, default_value_t = DynamicArg::Ours)]
    dynamic_strategy: DynamicArg,
    /// Both robots in one world, sharing the turntable (each its own strategy and thread).
    #[arg(long, global = true)]
    two_team: bool,
    /// Write the world's full state as JSON lines to this file (one match only).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Frames per second of the record.
    #[arg(long, default_value_t = 20.0)]
    record_rate: f64,
    /// Write the match (or, with `replay`, the record) as a rerun recording (.rrd) to this
    /// file; needs the `rerun` feature.
    #[arg(long, global = true)]
    rerun: Option<PathBuf>,
    #[command(flatten)]
    faults: cli::faults::FaultArgs,
    /// Print the scene (every field, TOML) and exit.
    #[arg(long)]
    print_scene: bool,
    #[command(subcommand)]
    command: Option<Command>,
}

/// The `--dynamic-strategy` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum DynamicArg {
    Ours,
    Seed,
    None,
}

impl From<DynamicArg> for DynamicStrategy {
    fn from(a: DynamicArg) -> Self {
        match a {
            DynamicArg::Ours => DynamicStrategy::Ours,
            DynamicArg::Seed => DynamicStrategy::Seed,
            DynamicArg::None => DynamicStrategy::None,
        }
    }
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Play N seeded matches in parallel and print rates and times.
    Eval {
        /// Matches to play (seeds --seed, --seed + 1, ...).
        #[arg(long, default_value_t = 100)]
        runs: u64,
        /// Write SVG plots of the runs into this folder (scores, dynamic cycles, grasp
        /// outcomes, planning times, one run's turntable prediction error).
        #[arg(long)]
        plots: Option<PathBuf>,
        /// Matches played at once (0: one per core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Draw each match's scene from ranges around the scene (turntable rate and
        /// direction, platform positions, block friction and mass, static placement, camera
        /// calibration error), seeded by the match's seed; figures per range bin too.
        #[arg(long)]
        randomize: bool,
    },
    /// The docs' match table from `eval --json` files: a markdown block, written between
    /// the `<!-- figures:begin -->` and `<!-- figures:end -->` lines of `--into` (or
    /// printed). `stacking-example/figures.sh` runs the evaluations and this.
    Figures {
        /// One table row: `NAME|COMMAND|FILE.json` (the eval's JSON output).
        #[arg(long, required = true)]
        row: Vec<String>,
        /// When and where the evaluations ran (printed above the table).
        #[arg(long)]
        stamp: String,
        /// The markdown file whose block to replace.
        #[arg(long)]
        into: Option<PathBuf>,
    },
    /// Read a --record file back: print its phase timeline and final tower (with --rerun,
    /// write it as a rerun recording too).
    Replay {
        /// The record (JSON lines).
        file: PathBuf,
    },
    /// The simulator's scripted demo: drop, arm tour with detections, hand, turntable, speed.
    Demo {
        /// Simulated seconds of the turntable run at the end.
        #[arg(long, default_value_t = 30.0)]
        turntable_seconds: f64,
    },
    /// Play one match and write its planned joint-space moves as planning queries, in the
    /// format of the shared benchmark set (for `planning_benchmark --queries FILE`).
    ExportQueries {
        /// The JSON file to write.
        file: std::path::PathBuf,
    },
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let mut scene = match &cli.scene {
        Some(path) => SceneConfig::load(path)?,
        None => SceneConfig::default(),
    };
    if cli.two_team {
        scene.robots = vec![Team::Blue, Team::Red];
    }
    cli.faults.apply(&mut scene);
    scene.validate()?;
    if cli.print_scene {
        print!("{}", scene.to_toml_string());
        return Ok(());
    }
    if let (Some(path), false) = (&cli.rerun, cfg!(feature = "rerun")) {
        // Before a match is played for nothing.
        anyhow::bail!(
            "cannot write {}: this reach-stacking was built without the `rerun` feature \
             (cargo run --release -p reach-stacking --features rerun -- ...)",
            path.display()
        );
    }
    let options = RunOptions {
        time_limit: (cli.time_limit > 0.0).then_some(cli.time_limit),
        dynamic: cli.dynamic_strategy.into(),
        record_period: (cli.record.is_some() || cli.rerun.is_some())
            .then(|| 1.0 / cli.record_rate.max(1e-3)),
        compute_time: if cli.frozen_clock {
            reach_stacking::run::ComputeTime::Frozen
        } else {
            reach_stacking::run::ComputeTime::MEASURED
        },
        ..RunOptions::default()
    };
    match cli.command {
        None => play(&cli, &scene, &options),
        Some(Command::Eval {
            runs,
            ref plots,
            threads,
            randomize,
        }) => {
            if threads > 0 {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build_global()
                    .context("setting the eval's threads")?;
            }
            if randomize {
                return eval_randomized(&cli, &scene, &options, runs);
            }
            eval(&cli, &scene, &options, runs, plots.as_deref())
        }
        Some(Command::Figures {
            ref row,
            ref stamp,
            ref into,
        }) => figures(row, stamp, into.as_deref()),
        Some(Command::Replay { ref file }) => {
            cli_pictures::replay(&scene, file, cli.rerun.as_deref())
        }
        Some(Command::ExportQueries { ref file }) => export_queries(&cli, &scene, &options, file),
        Some(Command::Demo { turntable_seconds }) => {
            cli::demo::run(&scene, cli.seed, turntable_seconds)
        }
    }
}

/// One match, printed phase by phase or as JSON.
fn play(cli: &Cli, scene: &SceneConfig, options: &RunOptions) -> anyhow::Result<()> {
    let report = run_match(scene, cli.seed, options).context("setting up the match")?;
    if let Some(path) = &cli.record {
        let file =
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?;
        let mut out = std::io::BufWriter::new(file);
        reach_stacking::record::write_lines(&report.record, &mut out)?;
        out.flush()?;
    }
    if let Some(path) = &cli.rerun {
        cli_pictures::write_rerun(scene, &report, path)?;
    }
    if cli.json {
        println!("{}", cli::match_json(&report)?);
    } else {
        cli::print_run(scene, &report);
    }
    Ok(())
}

/// Many matches in parallel, a progress line on stderr, then the table (or JSON).
fn eval(
    cli: &Cli,
    scene: &SceneConfig,
    options: &RunOptions,
    runs: u64,
    plots: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    let seeds: Vec<u64> = (cli.seed..cli.seed + runs).collect();
    let progress = |done: usize, total: usize| {
        let mut err = std::io::stderr().lock();
        let _ = write!(err, "\reval: {done}/{total} matches");
        if done == total {
            let _ = writeln!(err);
        }
    };
    let wall = std::time::Instant::now();
    let reports = evaluate(scene, &seeds, options, &progress);
    let summary = summarize(&reports, scene.blocks.static_per_team);
    if cli.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        cli::print_eval(scene, &summary, &reports, wall.elapsed().as_secs_f64());
    }
    if let Some(dir) = plots {
        cli_pictures::plots(scene, options, &reports, dir)?;
    }
    Ok(())
}

/// Many matches on randomised scenes: the table (or JSON) and each bin's figures.
fn eval_randomized(
    cli: &Cli,
    scene: &SceneConfig,
    options: &RunOptions,
    runs: u64,
) -> anyhow::Result<()> {
    use reach_stacking::randomize::{evaluate_randomized, summarize_randomized};
    let seeds: Vec<u64> = (cli.seed..cli.seed + runs).collect();
    let progress = |done: usize, total: usize| {
        let mut err = std::io::stderr().lock();
        let _ = write!(err, "\reval --randomize: {done}/{total} matches");
        if done == total {
            let _ = writeln!(err);
        }
    };
    let wall = std::time::Instant::now();
    let (reports, drawn) = evaluate_randomized(scene, &seeds, options, &progress);
    let summary = summarize_randomized(&reports, &drawn, scene.blocks.static_per_team);
    if cli.json {
        println!("{}", serde_json::to_string(&summary)?);
        return Ok(());
    }
    cli::print_eval(scene, &summary.all, &reports, wall.elapsed().as_secs_f64());
    println!();
    println!(
        "{:<28} {:>5} {:>11} {:>10} {:>15} {:>5} {:>6}",
        "bin", "runs", "4/4 static", "dynamic", "dyn held judged", "env", "reflex"
    );
    for b in &summary.bins {
        println!(
            "{:<28} {:>5} {:>10.1}% {:>10.2} {:>14.1}% {:>5} {:>6}",
            b.bin,
            b.runs,
            100.0 * b.static_success_rate,
            b.mean_dynamic_stacked,
            100.0 * b.judged_dynamic_grasp_success_rate,
            b.env_collisions,
            b.reflex_errors
        );
    }
    Ok(())
}

/// The match table from eval JSON files, into a markdown file's block or printed.
fn figures(rows: &[String], stamp: &str, into: Option<&std::path::Path>) -> anyhow::Result<()> {
    use reach_stacking::figures;
    let mut table = Vec::new();
    for row in rows {
        let parts: Vec<&str> = row.splitn(3, '|').collect();
        let [name, command, file] = parts[..] else {
            anyhow::bail!("--row {row:?}: expected NAME|COMMAND|FILE.json");
        };
        let text = std::fs::read_to_string(file).with_context(|| format!("reading {file}"))?;
        let eval: serde_json::Value =
            serde_json::from_str(&text).with_context(|| format!("parsing {file}"))?;
        table.push((name.to_string(), command.to_string(), eval));
    }
    let block = format!(
        "_Generated by `stacking-example/figures.sh` from `eval --json`, {stamp}; do not edit by hand._\n\n{}",
        reach_stacking::figures::markdown_table(&table)
    );
    let Some(path) = into else {
        print!("{block}");
        return Ok(());
    };
    let doc =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let new = reach_stacking::figures::replace_block(&doc, &block).with_context(|| {
        format!(
            "{} has no {} ... {} block",
            path.display(),
            reach_stacking::figures::BEGIN,
            reach_stacking::figures::END
        )
    })?;
    // The comparison with the seed report, where the file has its block: the default
    // scene's row, with the real camera's beside it.
    let named = |prefix: &str| table.iter().find(|(n, ..)| n.starts_with(prefix));
    let new = match (new.contains(figures::SEED_BEGIN), named("default scene")) {
        (true, Some((.., default))) => {
            let camera = named("real camera").map(|(.., eval)| eval);
            let block = format!(
                "_Generated by `stacking-example/figures.sh` from `eval --json`, {stamp}; do not edit by hand._\n\n{}",
                figures::seed_table(default, camera)
            );
            figures::replace_between(&new, figures::SEED_BEGIN, figures::SEED_END, &block)
                .with_context(|| {
                    format!(
                        "{}: {} without {}",
                        path.display(),
                        figures::SEED_BEGIN,
                        figures::SEED_END
                    )
                })?
        }
        _ => new,
    };
    std::fs::write(path, new).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// One match; its planned moves as queries in `path`.
fn export_queries(
    cli: &Cli,
    scene: &SceneConfig,
    options: &RunOptions,
    path: &std::path::Path,
) -> anyhow::Result<()> {
    let report = run_match(scene, cli.seed, options).context("playing the match")?;
    let file = reach_stacking::queries::from_report(scene, &report)?;
    let text = serde_json::to_string_pretty(&file)?;
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    let queries = file["queries"].as_array().map_or(0, Vec::len);
    println!(
        "{queries} queries from seed {} in {}",
        cli.seed,
        path.display()
    );
    Ok(())
}

/// The pictures' commands: `--rerun`, `replay`, `eval --plots`.
mod cli_pictures {
    use anyhow::Context;
    use reach_stacking::pictures::{plots, replay::Replay};
    use reach_stacking::run::{RunError, RunOptions, RunReport, run_match};
    use reach_stacking::scene::SceneConfig;
    use std::path::Path;

    /// Writes a match just played as a rerun recording.
    pub(crate) fn write_rerun(
        scene: &SceneConfig,
        report: &RunReport,
        path: &Path,
    ) -> anyhow::Result<()> {
        let replay = Replay::from_frames(report.record.clone())?;
        let end = (report.summary.sim_time_s, report.blocks.as_slice());
        rerun_file(scene, &replay, Some(end), path)
    }

    /// `replay FILE`: the timeline and tower printed, and with `--rerun` the recording.
    pub(crate) fn replay(
        scene: &SceneConfig,
        file: &Path,
        rerun: Option<&Path>,
    ) -> anyhow::Result<()> {
        let replay = Replay::open(file).with_context(|| format!("reading {}", file.display()))?;
        replay.print(&mut std::io::stdout().lock())?;
        if let Some(path) = rerun {
            rerun_file(scene, &replay, None, path)?;
        }
        Ok(())
    }

    #[cfg(feature = "rerun")]
    fn rerun_file(
        scene: &SceneConfig,
        replay: &Replay,
        end: Option<(f64, &[reach_stacking::sim::BlockState])>,
        path: &Path,
    ) -> anyhow::Result<()> {
        reach_stacking::pictures::rrd::write(path, scene, replay, end)
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!(
            "rerun recording in {} (open: rerun {})",
            path.display(),
            path.display()
        );
        Ok(())
    }

    #[cfg(not(feature = "rerun"))]
    fn rerun_file(
        _scene: &SceneConfig,
        _replay: &Replay,
        _end: Option<(f64, &[reach_stacking::sim::BlockState])>,
        path: &Path,
    ) -> anyhow::Result<()> {
        anyhow::bail!(
            "cannot write {}: this reach-stacking was built without the `rerun` feature \
             (cargo run --release -p reach-stacking --features rerun -- ...)",
            path.display()
        )
    }

    /// `eval --plots DIR`: the plots of `reports`, and one more match of the first seed,
    /// recorded, for the turntable prediction error.
    pub(crate) fn plots(
        scene: &SceneConfig,
        options: &RunOptions,
        reports: &[Result<RunReport, RunError>],
        dir: &Path,
    ) -> anyhow::Result<()> {
        let ok: Vec<&RunReport> = reports
            .iter()
            .filter_map(|r| r.as_ref().ok())
            .flat_map(|r| r.teams())
            .collect();
        let tracked = match ok.first() {
            Some(first) => {
                let recorded = RunOptions {
                    record_period: Some(0.05),
                    ..options.clone()
                };
                Some(run_match(scene, first.summary.seed, &recorded)?)
            }
            None => None,
        };
        let written = plots::write_eval_plots(dir, &ok, tracked.as_ref())?;
        for path in written {
            eprintln!("plot: {}", path.display());
        }
        Ok(())
    }
}
