//! `reach-stacking`: the Panda block-stacking match in a rapier3d simulation.
//!
//! With no command it plays the static task on the default scene (or `--scene FILE`) and
//! prints each phase and a summary judged from the simulator's ground truth; `--json`
//! prints one JSON object instead. `eval --runs N` plays N seeded matches in parallel and
//! prints rates and times; `demo` is the simulator's scripted demo.

mod cli;

use anyhow::Context;
use clap::{Parser, Subcommand};
use reach_stacking::run::{RunOptions, evaluate, run_match, summarize};
use reach_stacking::scene::SceneConfig;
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
    /// End the match at this simulated time (s).
    #[arg(long, global = true)]
    time_limit: Option<f64>,
    /// Print the scene (every field, TOML) and exit.
    #[arg(long)]
    print_scene: bool,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Play N seeded matches in parallel and print rates and times.
    Eval {
        /// Matches to play (seeds --seed, --seed + 1, ...).
        #[arg(long, default_value_t = 100)]
        runs: u64,
    },
    /// The simulator's scripted demo: drop, arm tour with detections, hand, turntable, speed.
    Demo {
        /// Simulated seconds of the turntable run at the end.
        #[arg(long, default_value_t = 30.0)]
        turntable_seconds: f64,
    },
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let scene = match &cli.scene {
        Some(path) => SceneConfig::load(path)?,
        None => SceneConfig::default(),
    };
    if cli.print_scene {
        print!("{}", scene.to_toml_string());
        return Ok(());
    }
    let options = RunOptions {
        time_limit: cli.time_limit,
        ..RunOptions::default()
    };
    match cli.command {
        None => play(&cli, &scene, &options),
        Some(Command::Eval { runs }) => eval(&cli, &scene, &options, runs),
        Some(Command::Demo { turntable_seconds }) => {
            cli::demo::run(&scene, cli.seed, turntable_seconds)
        }
    }
}

/// One match, printed phase by phase or as JSON.
fn play(cli: &Cli, scene: &SceneConfig, options: &RunOptions) -> anyhow::Result<()> {
    let report = run_match(scene, cli.seed, options).context("setting up the match")?;
    if cli.json {
        println!("{}", serde_json::to_string(&report.summary)?);
    } else {
        cli::print_run(scene, &report);
    }
    Ok(())
}

/// Many matches in parallel, a progress line on stderr, then the table (or JSON).
fn eval(cli: &Cli, scene: &SceneConfig, options: &RunOptions, runs: u64) -> anyhow::Result<()> {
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
    Ok(())
}
