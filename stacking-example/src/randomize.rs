//! `eval --randomize`: each match's scene drawn from ranges around the base scene, seeded
//! by the match's seed, and the figures reported per range bin as well as over all.
//!
//! What is drawn: the turntable's rate (0.03 to 0.08 rad/s) and direction, both platforms'
//! positions (each within 3 cm of the base scene's in x and y, still on the table and within
//! reach), the blocks' friction (0.6 to 1.2) and mass (0.05 to 0.2 kg), the static
//! placement (world.md's grid, or random with centres 8 to 12 cm apart) and the camera's
//! mount calibration error (up to 5 mm and 1 degree). The strategy is told none of it: its
//! turntable prior stays the scene-independent guess.
//!
//! ```
//! use reach_stacking::{randomize::draw, scene::SceneConfig};
//! let base = SceneConfig::default();
//! let (a, drawn) = draw(&base, 4);
//! assert_eq!(draw(&base, 4).0, a); // the seed fixes the scene
//! assert!((0.03..=0.08).contains(&a.turntable.rate.abs()));
//! assert!((a.blue.goal_platform[0] - base.blue.goal_platform[0]).abs() <= 0.03);
//! assert!(a.validate().is_ok());
//! assert_eq!(drawn.bins().len(), 4);
//! ```

use crate::run::{EvalSummary, RunError, RunOptions, RunReport, summarize};
use crate::scene::{SceneConfig, StaticPlacement, Team};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicUsize, Ordering};

/// How far each platform may move from the base scene's place, in x and in y (m).
const PLATFORM_SHIFT: f64 = 0.03;

/// What was drawn for one match.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Drawn {
    /// The turntable's rate (rad/s, signed).
    pub turntable_rate: f64,
    /// The blocks' friction coefficient.
    pub block_friction: f64,
    /// A block's mass (kg).
    pub block_mass: f64,
    /// The static placement.
    pub placement: StaticPlacement,
    /// The least centre distance of a random placement (m).
    pub min_center_distance: f64,
    /// The mount calibration error's size (m, degrees).
    pub mount_error: (f64, f64),
}

impl Drawn {
    /// The range bins this match falls in, one per drawn quantity that is binned.
    pub fn bins(&self) -> Vec<String> {
        let rate = self.turntable_rate;
        vec![
            format!(
                "turntable {} {}",
                if rate >= 0.0 { "ccw" } else { "cw" },
                if rate.abs() < 0.055 {
                    "0.03-0.055"
                } else {
                    "0.055-0.08"
                }
            ),
            format!(
                "block friction {}",
                if self.block_friction < 0.9 {
                    "0.6-0.9"
                } else {
                    "0.9-1.2"
                }
            ),
            format!(
                "block mass {}",
                if self.block_mass < 0.125 {
                    "0.05-0.125 kg"
                } else {
                    "0.125-0.2 kg"
                }
            ),
            match self.placement {
                StaticPlacement::Grid => "static grid".to_string(),
                StaticPlacement::Random => "static random".to_string(),
                StaticPlacement::Listed => "static listed".to_string(),
            },
        ]
    }
}

/// The scene of the match with `seed`: `base` with its ranges drawn (a stream of the seed
/// of its own, so the spawn and the noise are the same as unrandomised).
pub fn draw(base: &SceneConfig, seed: u64) -> (SceneConfig, Drawn) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0DD5_CE7E_0000_0000);
    let mut scene = base.clone();
    let sign = if rng.random_range(0.0..1.0) < 0.5 {
        1.0
    } else {
        -1.0
    };
    scene.turntable.rate = sign * rng.random_range(0.03..=0.08);
    for team in Team::ALL {
        let t = match team {
            Team::Blue => &mut scene.blue,
            Team::Red => &mut scene.red,
        };
        for p in [&mut t.static_platform, &mut t.goal_platform] {
            p[0] += rng.random_range(-PLATFORM_SHIFT..=PLATFORM_SHIFT);
            p[1] += rng.random_range(-PLATFORM_SHIFT..=PLATFORM_SHIFT);
        }
    }
    scene.blocks.friction = rng.random_range(0.6..=1.2);
    scene.blocks.mass = rng.random_range(0.05..=0.2);
    let random = rng.random_range(0.0..1.0) < 0.5;
    scene.blocks.static_placement = if random {
        StaticPlacement::Random
    } else {
        StaticPlacement::Grid
    };
    scene.blocks.static_min_center_distance = rng.random_range(0.08..=0.12);
    scene.camera.viewpoint_bias_m = rng.random_range(0.0..=0.005);
    scene.camera.viewpoint_bias_deg = rng.random_range(0.0..=1.0);
    let drawn = Drawn {
        turntable_rate: scene.turntable.rate,
        block_friction: scene.blocks.friction,
        block_mass: scene.blocks.mass,
        placement: scene.blocks.static_placement,
        min_center_distance: scene.blocks.static_min_center_distance,
        mount_error: (
            scene.camera.viewpoint_bias_m,
            scene.camera.viewpoint_bias_deg,
        ),
    };
    (scene, drawn)
}

/// The figures of a randomised evaluation: over all matches, and per range bin.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RandomizedSummary {
    /// Every match.
    #[serde(flatten)]
    pub all: EvalSummary,
    /// Each bin's figures (the matches that fell in it), by bin name.
    pub bins: Vec<BinSummary>,
    /// What was drawn for each match, by seed.
    pub drawn: Vec<(u64, Drawn)>,
}

/// One range bin's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BinSummary {
    /// The bin (`"turntable cw 0.055-0.08"`, `"static random"`).
    pub bin: String,
    /// Matches in it.
    pub runs: usize,
    /// Fraction with every static block stacked.
    pub static_success_rate: f64,
    /// Mean dynamic blocks on the tower.
    pub mean_dynamic_stacked: f64,
    /// Turntable grasps held as judged, over those closed.
    pub judged_dynamic_grasp_success_rate: f64,
    /// Env collisions in its matches.
    pub env_collisions: usize,
    /// Reflexes of the arm's controller in its matches.
    pub reflex_errors: usize,
}

/// Each match's report, or why it could not be set up.
pub type Reports = Vec<Result<RunReport, RunError>>;

/// Plays `seeds` on randomised scenes drawn around `base`, in parallel, calling
/// `progress(done, total)` after each match.
pub fn evaluate_randomized(
    base: &SceneConfig,
    seeds: &[u64],
    options: &RunOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> (Reports, Vec<(u64, Drawn)>) {
    let done = AtomicUsize::new(0);
    let out: Vec<_> = seeds
        .par_iter()
        .map(|&seed| {
            let (scene, drawn) = draw(base, seed);
            let report = crate::run::run_match(&scene, seed, options);
            progress(done.fetch_add(1, Ordering::SeqCst) + 1, seeds.len());
            (report, (seed, drawn))
        })
        .collect();
    out.into_iter().unzip()
}

/// The figures over all matches and per bin.
pub fn summarize_randomized(
    reports: &[Result<RunReport, RunError>],
    drawn: &[(u64, Drawn)],
    static_blocks: usize,
) -> RandomizedSummary {
    let all = summarize(reports, static_blocks);
    let mut names: Vec<String> = drawn.iter().flat_map(|(_, d)| d.bins()).collect();
    names.sort();
    names.dedup();
    let bins = names
        .into_iter()
        .map(|bin| {
            let seeds: Vec<u64> = drawn
                .iter()
                .filter(|(_, d)| d.bins().contains(&bin))
                .map(|(s, _)| *s)
                .collect();
            let runs: Vec<_> = all
                .per_run
                .iter()
                .filter(|r| seeds.contains(&r.seed))
                .collect();
            let n = runs.len().max(1) as f64;
            let attempts: usize = runs.iter().map(|r| r.dynamic_grasp_attempts).sum();
            let judged: usize = runs.iter().map(|r| r.judged_dynamic_grasp_successes).sum();
            BinSummary {
                bin,
                runs: runs.len(),
                static_success_rate: runs
                    .iter()
                    .filter(|r| r.static_stacked >= static_blocks)
                    .count() as f64
                    / n,
                mean_dynamic_stacked: runs.iter().map(|r| r.dynamic_stacked as f64).sum::<f64>()
                    / n,
                judged_dynamic_grasp_success_rate: judged as f64 / attempts.max(1) as f64,
                env_collisions: runs.iter().map(|r| r.env_collisions).sum(),
                reflex_errors: runs.iter().map(|r| r.reflex_errors).sum(),
            }
        })
        .collect();
    RandomizedSummary {
        all,
        bins,
        drawn: drawn.to_vec(),
    }
}
