//! Cost of the sphere checks on MotionBenchMaker's problems, apart from planning: per
//! problem, the path RRT-Connect finds (seed 0, simplified) is checked densely (0.005 rad,
//! the free states a final path's check pays for) and its raw tree edges at 32 states per
//! radian, each `--reps` times; prints ns per state (median over problems) per family.
//!
//! ```text
//! cargo run --release --manifest-path benches/Cargo.toml -p reach-bench-planning \
//!     --bin mbm_check_cost -- --queries DIR [--limits vamp] [--reps N]
//! ```

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_bench_planning::{l2, mbm, median, read_folder, robot::Robot};
use reach_planning::{Planner, Problem, StateValidityChecker, Termination};
use std::time::{Duration, Instant};

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let (mut queries, mut limits, mut reps) = (None, None, 20usize);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a}: missing value"));
        match a.as_str() {
            "--queries" => queries = Some(std::path::PathBuf::from(value()?)),
            "--limits" => limits = Some(value()?),
            "--reps" => reps = value()?.parse().map_err(|e| format!("--reps: {e}"))?,
            _ => return Err(format!("unknown argument {a}")),
        }
    }
    let files = read_folder(&queries.ok_or("--queries DIR")?)?;
    let robot = Robot::built_in(0.0, reach_bench_planning::mbm::BUILT_IN_OVERSHOOT)?;
    let opts = mbm::MbmOptions {
        seeds: 1,
        padding: 0.0,
        limits,
        budget: Duration::from_secs(1),
        shortcut_attempts: 20,
        range: Some(mbm::DEFAULT_RANGE),
        confirm_radius: 0.0,
    };
    let mut rows: std::collections::BTreeMap<String, [Vec<f64>; 2]> = Default::default();
    for (path, file) in &files {
        let mut p = mbm::prepare(path, file, &opts, &robot)?;
        let q = &file.queries[0];
        p.checker.set_ends(&q.start, &q.goal);
        let problem = Problem::new(p.space.clone(), q.start.clone(), q.goal.clone())
            .map_err(|e| e.to_string())?;
        let mut planner = mbm::MbmPlanner::new(file.states_per_rad, opts.range)?;
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let Ok(raw) = planner.solve(
            &problem,
            &mut p.checker,
            &mut rng,
            &mut Termination::time(opts.budget),
        ) else {
            continue;
        };
        let waypoints = raw.to_waypoints();
        let mut cost = |res: f64, require_free: bool| -> Option<f64> {
            let edges: Vec<(&[f64], &[f64], usize)> = waypoints
                .windows(2)
                .map(|w| {
                    (
                        &w[0][..],
                        &w[1][..],
                        (l2(&w[0], &w[1]) * res).ceil().max(1.0) as usize,
                    )
                })
                .collect();
            let states: usize = edges.iter().map(|e| e.2).sum();
            let mut times = Vec::new();
            for _ in 0..reps {
                let t = Instant::now();
                let free = edges
                    .iter()
                    .all(|(a, b, n)| p.checker.is_segment_valid(a, b, *n, &mut []));
                times.push(t.elapsed().as_secs_f64() * 1e9 / states as f64);
                if require_free && !free {
                    return None;
                }
            }
            Some(median(&times))
        };
        let dense = cost(1.0 / mbm::DENSE_RESOLUTION, true);
        let coarse = cost(file.states_per_rad, true);
        let row = rows.entry(file.family.clone()).or_default();
        row[0].extend(dense);
        row[1].extend(coarse);
    }
    println!(
        "{:<17} {:>14} {:>14}",
        "family", "dense ns/state", "32/rad ns/st"
    );
    let mut all = [Vec::new(), Vec::new()];
    for (family, r) in &rows {
        println!(
            "{family:<17} {:>14.1} {:>14.1}",
            median(&r[0]),
            median(&r[1])
        );
        all[0].extend(&r[0]);
        all[1].extend(&r[1]);
    }
    println!(
        "{:<17} {:>14.1} {:>14.1}",
        "all",
        median(&all[0]),
        median(&all[1])
    );
    Ok(())
}
