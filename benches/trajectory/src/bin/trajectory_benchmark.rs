//! reach-planning's jerk-limited time-optimal trajectories on the 40 Panda paths of
//! `benches/trajectory/data/panda_paths.json`, against the peers' durations stored there
//! (TOPP-RA on a spline, our trapezoid at rest at every waypoint), at Franka's velocity,
//! acceleration and jerk limits.
//!
//! ```text
//! CARGO_TARGET_DIR=/work/target-benches cargo run --release --manifest-path benches/Cargo.toml \
//!     -p reach-bench-trajectory --bin trajectory_benchmark -- [--json] [--paths FILE] [--repeats N] [--grid N] [--diag]
//! ```
//!
//! Per path: `SmoothTrajectory::plan` (blends checked by an always-free checker) timed
//! `--repeats` times: `median_compute_ms` is the median over the paths of each path's
//! fastest run (the machine is shared: the fastest run is the least disturbed one), and
//! `median_compute_ms_of_medians` the median of each path's median run; every 1 kHz sample checked against the limits (a sample past
//! any joint's velocity, acceleration or jerk limit by more than 1e-9 relative counts once);
//! each sample's distance to what was checked (the path's segments and the blend states the
//! checker saw); and an online tracking run (`OnlineTrajectory::step` every 1 ms towards a
//! target drifting from the path's goal, so every step recomputes), each step timed, time
//! synchronised (`median_online_step_us`) and per joint (`..._unsynchronized_us`), every
//! step's output checked against the limits (`online_limit_violations`), and the steps the
//! own solver handed to `rsruckig` counted (`online_fallback_steps`); the same synchronised
//! runs with every step by `rsruckig` (`median_online_step_rsruckig_us`), for comparison.

use reach_planning::{
    JointLimits, MotionState, OnlineTrajectory, Path, SmoothTrajectory, TimingOptions, Trajectory,
};
use serde_json::{Value, json};
use std::time::Instant;

const PERIOD: f64 = 0.001;
const ONLINE_STEPS: usize = 400;

struct Row {
    duration: f64,
    toppra: f64,
    /// TOPP-RA's compute time on the path, from the shared file (ms).
    toppra_ms: f64,
    trapezoid: f64,
    compute_ms: f64,
    compute_median_ms: f64,
    violations: usize,
    deviation: f64,
    corner_cut: f64,
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let json_out = args.iter().any(|a| a == "--json");
    let file = arg(&args, "--paths").unwrap_or_else(|| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/data/panda_paths.json").to_string()
    });
    let repeats: usize = arg(&args, "--repeats")
        .and_then(|r| r.parse().ok())
        .unwrap_or(21);
    let data: Value = serde_json::from_str(&std::fs::read_to_string(&file).expect("read paths"))
        .expect("parse paths");
    let lim = |k: &str| floats(&data["limits"][k]);
    let limits = JointLimits::new(&lim("velocity"), &lim("acceleration"), Some(&lim("jerk")))
        .expect("limits");
    let mut options = TimingOptions::default();
    if let Some(g) = arg(&args, "--grid").and_then(|g| g.parse().ok()) {
        options.grid_per_blend = g;
    }
    let mut rows = Vec::new();
    let mut online_us = Vec::new();
    let mut online_unsync_us = Vec::new();
    let mut online_checks = OnlineChecks::default();
    let mut online_ruckig_us = Vec::new();
    for p in data["paths"].as_array().expect("paths") {
        let waypoints: Vec<Vec<f64>> = p["waypoints"]
            .as_array()
            .expect("waypoints")
            .iter()
            .map(floats)
            .collect();
        let path = Path::from_waypoints(&waypoints).expect("path");
        rows.push(run_path(&path, &waypoints, &limits, &options, repeats, p));
        for (unsync, times) in [(false, &mut online_us), (true, &mut online_unsync_us)] {
            let run = online(&limits, &waypoints, unsync, false);
            times.extend(run.times_us);
            online_checks.violations += run.violations;
            online_checks.fallbacks += run.fallbacks;
            online_checks.steps += ONLINE_STEPS;
        }
        online_ruckig_us.extend(online(&limits, &waypoints, false, true).times_us);
    }
    if args.iter().any(|a| a == "--diag") {
        diag(&data, &limits, &options);
    }
    online_checks.rsruckig_median_us = median(&mut online_ruckig_us);
    report(
        &rows,
        &mut online_us,
        &mut online_unsync_us,
        &online_checks,
        json_out,
    );
}

/// Where the compute goes: blending alone, timing with verification at 1 s (nearly none),
/// and the blends the verification slowed.
fn diag(data: &Value, limits: &JointLimits, options: &TimingOptions) {
    let (mut blend, mut topp, mut full, mut slowed) = (Vec::new(), Vec::new(), Vec::new(), 0);
    let coarse = TimingOptions {
        period: 1.0,
        ..options.clone()
    };
    for p in data["paths"].as_array().expect("paths") {
        let waypoints: Vec<Vec<f64>> = p["waypoints"]
            .as_array()
            .expect("waypoints")
            .iter()
            .map(floats)
            .collect();
        let path = Path::from_waypoints(&waypoints).expect("path");
        for _ in 0..11 {
            let t0 = Instant::now();
            let b = reach_planning::BlendedPath::new(
                &path,
                options.blend_fraction,
                options.resolution,
                &mut |_: &[f64]| true,
            )
            .expect("blend");
            blend.push(t0.elapsed().as_secs_f64() * 1e3);
            let t0 = Instant::now();
            let _ = SmoothTrajectory::from_blended(b.clone(), limits, &coarse).expect("coarse");
            topp.push(t0.elapsed().as_secs_f64() * 1e3);
            let t0 = Instant::now();
            let t = SmoothTrajectory::from_blended(b, limits, options).expect("full");
            full.push(t0.elapsed().as_secs_f64() * 1e3);
            slowed = t.blend_scales().iter().filter(|s| **s < 1.0).count();
        }
        print!("{slowed} ");
    }
    println!();
    println!(
        "median ms: blend {:.4} timing(coarse verify) {:.4} timing(1 kHz verify) {:.4}",
        median(&mut blend),
        median(&mut topp),
        median(&mut full)
    );
}

fn run_path(
    path: &Path,
    waypoints: &[Vec<f64>],
    limits: &JointLimits,
    options: &TimingOptions,
    repeats: usize,
    p: &Value,
) -> Row {
    let mut times = Vec::new();
    let mut traj = None;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let t = SmoothTrajectory::plan(path, limits, options, &mut |_: &[f64]| true).expect("plan");
        times.push(t0.elapsed().as_secs_f64() * 1e3);
        traj = Some(t);
    }
    let traj = traj.expect("one run");
    let mut checked = Vec::new();
    let mut record = |q: &[f64]| {
        checked.push(q.to_vec());
        true
    };
    SmoothTrajectory::plan(path, limits, options, &mut record).expect("plan");
    let trapezoid =
        Trajectory::new(path, limits.velocity(), limits.acceleration()).expect("trapezoid");
    let n = (traj.duration() / PERIOD).ceil() as usize;
    let (mut violations, mut deviation, mut corner_cut) = (0, 0.0f64, 0.0f64);
    let mut s = MotionState::new(path.dof());
    for k in 0..=n {
        traj.sample_into(k as f64 * PERIOD, &mut s);
        violations += usize::from(!within(&s, limits));
        let seg = waypoints
            .windows(2)
            .map(|w| dist_to_segment(&s.position, &w[0], &w[1]))
            .fold(f64::INFINITY, f64::min);
        let pts = checked
            .iter()
            .map(|c| dist(&s.position, c))
            .fold(f64::INFINITY, f64::min);
        deviation = deviation.max(seg.min(pts));
        corner_cut = corner_cut.max(seg);
    }
    Row {
        duration: traj.duration(),
        toppra: p["toppra_spline_s"].as_f64().expect("toppra_spline_s"),
        toppra_ms: p["toppra_ms"].as_f64().unwrap_or(f64::NAN),
        trapezoid: trapezoid.duration(),
        compute_ms: times.iter().copied().fold(f64::INFINITY, f64::min),
        compute_median_ms: median(&mut times),
        violations,
        deviation,
        corner_cut,
    }
}

/// What the online runs measured: each step's time, the steps whose output passed a
/// limit, and those that went to the `rsruckig` fallback.
struct OnlineRun {
    times_us: Vec<f64>,
    violations: usize,
    fallbacks: usize,
}

/// Totals over all online runs.
#[derive(Default)]
struct OnlineChecks {
    steps: usize,
    violations: usize,
    fallbacks: usize,
    /// The same synchronised runs, every step by `rsruckig`.
    rsruckig_median_us: f64,
}

/// Online steps towards the path's goal drifting at 0.2 rad/s on every joint: the target
/// changes each cycle, so each step is a full recomputation.
fn online(limits: &JointLimits, waypoints: &[Vec<f64>], unsync: bool, ruckig: bool) -> OnlineRun {
    let dof = limits.dof();
    let mut otg = OnlineTrajectory::new(limits, PERIOD).expect("online");
    if unsync {
        otg = otg.unsynchronized();
    }
    if ruckig {
        otg = otg.with_rsruckig();
    }
    let mut state = MotionState::at_rest(&waypoints[0]);
    let mut next = MotionState::new(dof);
    let mut target = MotionState::at_rest(waypoints.last().expect("goal"));
    target.velocity.fill(0.2);
    let mut run = OnlineRun {
        times_us: Vec::with_capacity(ONLINE_STEPS),
        violations: 0,
        fallbacks: 0,
    };
    for _ in 0..ONLINE_STEPS {
        for x in &mut target.position {
            *x += 0.2 * PERIOD;
        }
        let t0 = Instant::now();
        otg.step(&state, &target, &mut next).expect("online step");
        run.times_us.push(t0.elapsed().as_secs_f64() * 1e6);
        run.violations += usize::from(!within(&next, limits));
        run.fallbacks += usize::from(otg.used_fallback());
        std::mem::swap(&mut state, &mut next);
    }
    run
}

fn report(
    rows: &[Row],
    online_us: &mut [f64],
    online_unsync_us: &mut [f64],
    online: &OnlineChecks,
    json_out: bool,
) {
    let n = rows.len() as f64;
    let mean = |f: &dyn Fn(&Row) -> f64| rows.iter().map(f).sum::<f64>() / n;
    let mut compute: Vec<f64> = rows.iter().map(|r| r.compute_ms).collect();
    let summary = json!({
        "paths": rows.len(),
        "mean_duration_s": mean(&|r| r.duration),
        "mean_ratio_to_toppra": mean(&|r| r.duration / r.toppra),
        "mean_ratio_to_trapezoid": mean(&|r| r.duration / r.trapezoid),
        "median_compute_ms": median(&mut compute),
        "median_online_step_us": median(online_us),
        "median_online_step_unsynchronized_us": median(online_unsync_us),
        "online_steps": online.steps,
        "online_limit_violations": online.violations,
        "online_fallback_steps": online.fallbacks,
        "median_online_step_rsruckig_us": online.rsruckig_median_us,
        "median_compute_ms_of_medians": median(&mut rows.iter().map(|r| r.compute_median_ms).collect::<Vec<_>>()),
        "limit_violations": rows.iter().map(|r| r.violations).sum::<usize>(),
        "max_deviation_rad": rows.iter().map(|r| r.deviation).fold(0.0, f64::max),
        "max_corner_cut_rad": rows.iter().map(|r| r.corner_cut).fold(0.0, f64::max),
        "mean_toppra_s": mean(&|r| r.toppra),
        "median_toppra_compute_ms": median(&mut rows.iter().map(|r| r.toppra_ms).collect::<Vec<_>>()),
        "mean_trapezoid_s": mean(&|r| r.trapezoid),
    });
    if json_out {
        println!("{summary}");
        return;
    }
    println!(
        "{:>4} {:>9} {:>9} {:>9} {:>8} {:>8} {:>10} {:>5}",
        "path", "ours_s", "toppra_s", "trap_s", "/toppra", "/trap", "compute_ms", "viol"
    );
    for (i, r) in rows.iter().enumerate() {
        println!(
            "{i:>4} {:>9.4} {:>9.4} {:>9.4} {:>8.4} {:>8.4} {:>10.4} {:>5}",
            r.duration,
            r.toppra,
            r.trapezoid,
            r.duration / r.toppra,
            r.duration / r.trapezoid,
            r.compute_ms,
            r.violations
        );
    }
    println!("{}", serde_json::to_string_pretty(&summary).expect("json"));
}

fn within(s: &MotionState, l: &JointLimits) -> bool {
    let ok = |x: &[f64], m: &[f64]| x.iter().zip(m).all(|(x, m)| x.abs() <= m * (1.0 + 1e-9));
    ok(&s.velocity, l.velocity())
        && ok(&s.acceleration, l.acceleration())
        && l.jerk().is_none_or(|j| ok(&s.jerk, j))
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

fn dist_to_segment(p: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let ab: f64 = a.iter().zip(b).map(|(x, y)| (y - x) * (y - x)).sum();
    let t = if ab > 0.0 {
        (p.iter()
            .zip(a)
            .zip(b)
            .map(|((p, x), y)| (p - x) * (y - x))
            .sum::<f64>()
            / ab)
            .clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect();
    dist(p, &q)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}
