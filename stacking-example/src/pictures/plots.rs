//! SVG plots of an evaluation (`reach-stacking eval --plots DIR`), drawn with plotters'
//! SVG backend alone: text is SVG `<text>` (the viewer's fonts), so no font file or C
//! library is needed.
//!
//! - `scores.svg`: histogram of the score per run.
//! - `dynamic_cycles.svg`: histogram of the dynamic cycle times.
//! - `grasp_outcomes.svg`: grasps by try number (first try on a block, second, ...), stacked
//!   by what came of them.
//! - `planning_cdf.svg`: the cumulative distribution of planning time per move, one line per
//!   move kind (joint, line, follow).
//! - `prediction_error.svg`: for one run, the tracker's position error over match time:
//!   each fit's blocks where it puts them now, and each intercept where it will be.
//!
//! Bars and points are drawn in fixed colours ([`BAR`], [`OUTCOME_COLOURS`],
//! [`KIND_COLOURS`], [`NOW_POINT`], [`INTERCEPT_POINT`]), so a reader of the SVG can count
//! them.
//!
//! ```
//! use reach_stacking::pictures::plots::{histogram, score_histogram, BAR};
//! let scores = [1200.0, 1500.0, 1510.0, 2800.0];
//! let bins = histogram(&scores, 4);
//! assert_eq!(bins.iter().map(|b| b.count).sum::<usize>(), 4);
//! let svg = score_histogram(&scores)?;
//! let bars = svg.matches(&format!("fill=\"{}\"", reach_stacking::pictures::plots::hex(BAR))).count();
//! assert_eq!(bars, bins.iter().filter(|b| b.count > 0).count());
//! # Ok::<(), reach_stacking::pictures::plots::PlotError>(())
//! ```

use crate::record::Frame;
use crate::run::RunReport;
use crate::strategy::TaskLog;
use crate::strategy::log::{GraspOutcome, GraspRecord, MoveKind, MoveRecord};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a plot could not be drawn or written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PlotError {
    /// Plotters failed to draw.
    #[error("drawing {plot}: {message}")]
    Draw {
        /// Which plot.
        plot: &'static str,
        /// Plotters' message.
        message: String,
    },
    /// A file could not be written.
    #[error("writing {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// The colour of histogram bars.
pub const BAR: RGBColor = RGBColor(0x4C, 0x72, 0xB0);
/// The colour of each grasp outcome's bars, in [`GraspOutcome::ALL`]'s order.
pub const OUTCOME_COLOURS: [RGBColor; 5] = [
    RGBColor(0x2C, 0xA0, 0x2C),
    RGBColor(0x98, 0xDF, 0x8A),
    RGBColor(0xFF, 0x7F, 0x0E),
    RGBColor(0xD6, 0x27, 0x28),
    RGBColor(0x7F, 0x7F, 0x7F),
];
/// The colour of each move kind's line: joint, line, follow.
pub const KIND_COLOURS: [RGBColor; 3] = [
    RGBColor(0x1F, 0x77, 0xB4),
    RGBColor(0xFF, 0x7F, 0x0E),
    RGBColor(0x94, 0x67, 0xBD),
];
/// The move kinds in [`KIND_COLOURS`]' order.
pub const KINDS: [MoveKind; 3] = [MoveKind::Joint, MoveKind::Line, MoveKind::Follow];
/// The colour of a fit's error at its own time.
pub const NOW_POINT: RGBColor = RGBColor(0x1F, 0x77, 0xB4);
/// The colour of an intercept prediction's error.
pub const INTERCEPT_POINT: RGBColor = RGBColor(0xD6, 0x27, 0x28);

/// A colour as the SVG writes it (`#RRGGBB`).
pub fn hex(c: RGBColor) -> String {
    format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
}

/// One bin of a histogram: `[lo, hi)` (the last bin includes `hi`) and its count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bin {
    /// Its lower edge.
    pub lo: f64,
    /// Its upper edge.
    pub hi: f64,
    /// Values in it.
    pub count: usize,
}

/// `values` (the finite ones) in `bins` equal bins over their range (a range of one value
/// widened to 1 around it); none for no finite value.
pub fn histogram(values: &[f64], bins: usize) -> Vec<Bin> {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let (Some(min), Some(max)) = (
        finite.iter().copied().reduce(f64::min),
        finite.iter().copied().reduce(f64::max),
    ) else {
        return Vec::new();
    };
    let (lo, hi) = if max - min < 1e-12 {
        (min - 0.5, max + 0.5)
    } else {
        (min, max)
    };
    let n = bins.max(1);
    let width = (hi - lo) / n as f64;
    let mut out: Vec<Bin> = (0..n)
        .map(|k| Bin {
            lo: lo + k as f64 * width,
            hi: lo + (k + 1) as f64 * width,
            count: 0,
        })
        .collect();
    for v in finite {
        let k = (((v - lo) / width) as usize).min(n - 1);
        out[k].count += 1;
    }
    out
}

/// The bins the histograms use for `n` values: about the square root of `n`, 5 to 20.
pub fn bins_for(n: usize) -> usize {
    ((n as f64).sqrt().ceil() as usize).clamp(5, 20)
}

fn draw_error<E: std::fmt::Debug>(plot: &'static str) -> impl Fn(E) -> PlotError {
    move |e| PlotError::Draw {
        plot,
        message: format!("{e:?}"),
    }
}

/// A blank 800 x 500 SVG canvas drawn by `f` into a string.
fn svg(
    plot: &'static str,
    f: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (800, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error(plot))?;
        f(&root)?;
        root.present().map_err(draw_error(plot))?;
    }
    Ok(out)
}

/// A histogram of `values` titled `title`, its axes `x` and `y`.
fn histogram_svg(
    plot: &'static str,
    values: &[f64],
    title: &str,
    x: &str,
    y: &str,
) -> Result<String, PlotError> {
    let bins = histogram(values, bins_for(values.len()));
    let (lo, hi) = match (bins.first(), bins.last()) {
        (Some(a), Some(b)) => (a.lo, b.hi),
        _ => (0.0, 1.0),
    };
    let top = bins.iter().map(|b| b.count).max().unwrap_or(0).max(1) as f64 * 1.1;
    svg(plot, |root| {
        let e = draw_error(plot);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(&e)?;
        chart
            .configure_mesh()
            .x_desc(x)
            .y_desc(y)
            .disable_x_mesh()
            .draw()
            .map_err(&e)?;
        chart
            .draw_series(bins.iter().filter(|b| b.count > 0).map(|b| {
                let inset = 0.02 * (b.hi - b.lo);
                Rectangle::new(
                    [(b.lo + inset, 0.0), (b.hi - inset, b.count as f64)],
                    BAR.filled(),
                )
            }))
            .map_err(&e)?;
        Ok(())
    })
}

/// The score per run, as a histogram.
///
/// # Errors
/// [`PlotError::Draw`] if plotters fails.
pub fn score_histogram(scores: &[f64]) -> Result<String, PlotError> {
    let title = format!("Score per run ({} runs)", scores.len());
    histogram_svg(
        "scores",
        scores,
        &title,
        "score (Value x Altitude, mm)",
        "runs",
    )
}

/// The dynamic cycle times (s), as a histogram.
///
/// # Errors
/// [`PlotError::Draw`] if plotters fails.
pub fn cycle_histogram(cycles: &[f64]) -> Result<String, PlotError> {
    let title = format!("Dynamic cycle time ({} cycles)", cycles.len());
    histogram_svg(
        "dynamic_cycles",
        cycles,
        &title,
        "cycle time, end of one place to the end of the next (s)",
        "cycles",
    )
}

/// Grasps counted by try number and outcome: `counts[try - 1][outcome]`, outcomes in
/// [`GraspOutcome::ALL`]'s order.
pub fn grasp_counts(grasps: &[GraspRecord]) -> Vec<[usize; 5]> {
    let tries = grasps.iter().map(|g| g.attempt).max().unwrap_or(0);
    let mut counts = vec![[0usize; 5]; tries];
    for g in grasps.iter().filter(|g| g.attempt >= 1) {
        if let Some(k) = GraspOutcome::ALL.iter().position(|o| *o == g.outcome) {
            counts[g.attempt - 1][k] += 1;
        }
    }
    counts
}

/// Grasps by try number, each bar stacked by outcome (one rectangle per non-zero try and
/// outcome).
///
/// # Errors
/// [`PlotError::Draw`] if plotters fails.
pub fn grasp_outcomes(grasps: &[GraspRecord]) -> Result<String, PlotError> {
    const PLOT: &str = "grasp_outcomes";
    let counts = grasp_counts(grasps);
    let tries = counts.len().max(1);
    let top = counts
        .iter()
        .map(|c| c.iter().sum::<usize>())
        .max()
        .unwrap_or(0)
        .max(1) as f64
        * 1.15;
    let title = format!(
        "Grasp outcomes per try on a block ({} grasps)",
        grasps.len()
    );
    svg(PLOT, |root| {
        let e = draw_error(PLOT);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.5..tries as f64 + 0.5, 0.0..top)
            .map_err(&e)?;
        chart
            .configure_mesh()
            .x_desc("try on the block (1 = first grasp of it)")
            .y_desc("grasps")
            .x_labels(tries.min(10))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .disable_x_mesh()
            .draw()
            .map_err(&e)?;
        for (k, outcome) in GraspOutcome::ALL.iter().enumerate() {
            let colour = OUTCOME_COLOURS[k];
            let bars = counts.iter().enumerate().filter_map(|(i, c)| {
                let below: usize = c[..k].iter().sum();
                (c[k] > 0).then(|| {
                    let x = (i + 1) as f64;
                    Rectangle::new(
                        [(x - 0.3, below as f64), (x + 0.3, (below + c[k]) as f64)],
                        colour.filled(),
                    )
                })
            });
            chart
                .draw_series(bars)
                .map_err(&e)?
                .label(outcome.name())
                .legend(move |(x, y)| Circle::new((x + 8, y), 5, colour.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .draw()
            .map_err(&e)?;
        Ok(())
    })
}

/// Each move kind's planning times (ms), sorted: the points of its CDF.
pub fn plan_times(moves: &[MoveRecord], kind: MoveKind) -> Vec<f64> {
    let mut t: Vec<f64> = moves
        .iter()
        .filter(|m| m.kind == kind)
        .map(|m| m.plan_ms)
        .filter(|v| v.is_finite())
        .collect();
    t.sort_by(f64::total_cmp);
    t
}

/// The planning time CDF per move kind: one polyline per kind with moves, a vertex per
/// move.
///
/// # Errors
/// [`PlotError::Draw`] if plotters fails.
pub fn plan_time_cdf(moves: &[MoveRecord]) -> Result<String, PlotError> {
    const PLOT: &str = "planning_cdf";
    let series: Vec<(usize, Vec<f64>)> = KINDS
        .iter()
        .enumerate()
        .map(|(k, kind)| (k, plan_times(moves, *kind)))
        .filter(|(_, t)| !t.is_empty())
        .collect();
    let longest = series
        .iter()
        .filter_map(|(_, t)| t.last().copied())
        .fold(0.0, f64::max)
        .max(1e-3)
        * 1.05;
    let title = format!(
        "Planning time per move, CDF by kind ({} moves)",
        moves.len()
    );
    svg(PLOT, |root| {
        let e = draw_error(PLOT);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..longest, 0.0..1.05)
            .map_err(&e)?;
        chart
            .configure_mesh()
            .x_desc("planning time of one move (ms, wall clock)")
            .y_desc("fraction of moves planned within")
            .draw()
            .map_err(&e)?;
        for (k, times) in &series {
            let colour = KIND_COLOURS[*k];
            let n = times.len() as f64;
            let points = times
                .iter()
                .enumerate()
                .map(|(i, t)| (*t, (i + 1) as f64 / n));
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                .map_err(&e)?
                .label(format!("{} ({} moves)", KINDS[*k].name(), times.len()))
                .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 16, y + 4)], colour));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .draw()
            .map_err(&e)?;
        Ok(())
    })
}

/// A block's true centre at `t`, linearly between the frames around it; `None` outside
/// the frames or for an unknown block.
pub fn true_position(frames: &[Frame], id: usize, t: f64) -> Option<[f64; 3]> {
    let after = frames.partition_point(|f| f.t < t);
    let at = |i: usize| -> Option<(f64, [f64; 3])> {
        let f = frames.get(i)?;
        let b = f.blocks.iter().find(|b| b.id == id)?;
        Some((f.t, [b.pose[0], b.pose[1], b.pose[2]]))
    };
    let (t1, p1) = at(after)?;
    if (t1 - t).abs() < 1e-9 || after == 0 {
        return ((t1 - t).abs() < 1e-9).then_some(p1);
    }
    let (t0, p0) = at(after - 1)?;
    let s = (t - t0) / (t1 - t0).max(1e-12);
    Some(std::array::from_fn(|k| p0[k] + s * (p1[k] - p0[k])))
}

/// Points of a plot: (match time in s, error in mm).
pub type Errors = Vec<(f64, f64)>;

/// The tracker's errors against the ground truth (match time, mm): each fit's tracked
/// blocks at the fit's time, and each chosen intercept at its time.
pub fn prediction_errors(log: &TaskLog, frames: &[Frame]) -> (Errors, Errors) {
    let error = |p: &crate::strategy::log::PredictionRecord| {
        let truth = true_position(frames, p.id, p.time)?;
        let d: f64 = (0..3).map(|k| (p.position[k] - truth[k]).powi(2)).sum();
        Some((p.time, 1e3 * d.sqrt()))
    };
    let now = log
        .fits
        .iter()
        .flat_map(|f| f.predictions.iter())
        .filter_map(error)
        .collect();
    let intercepts = log
        .fits
        .iter()
        .filter_map(|f| f.intercept.as_ref())
        .filter_map(error)
        .collect();
    (now, intercepts)
}

/// The tracker's position errors over match time for one run (seed `seed`): a point per
/// tracked block per fit, and one per chosen intercept.
///
/// # Errors
/// [`PlotError::Draw`] if plotters fails.
pub fn prediction_error(
    seed: u64,
    now: &[(f64, f64)],
    intercepts: &[(f64, f64)],
) -> Result<String, PlotError> {
    const PLOT: &str = "prediction_error";
    let all = || now.iter().chain(intercepts);
    let (t0, t1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (t, _)| {
        (a.min(*t), b.max(*t))
    });
    let (t0, t1) = if t0.is_finite() {
        (t0 - 1.0, t1 + 1.0)
    } else {
        (0.0, 1.0)
    };
    let top = all().map(|(_, e)| *e).fold(0.0, f64::max).max(1.0) * 1.1;
    let title = format!("Turntable prediction error over time (seed {seed})");
    svg(PLOT, |root| {
        let e = draw_error(PLOT);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, 0.0..top)
            .map_err(&e)?;
        chart
            .configure_mesh()
            .x_desc("match time (s)")
            .y_desc("distance from the true centre (mm)")
            .draw()
            .map_err(&e)?;
        let series = [
            (now, NOW_POINT, "tracked block at the fit's time"),
            (intercepts, INTERCEPT_POINT, "chosen intercept, at its time"),
        ];
        for (points, colour, label) in series {
            chart
                .draw_series(
                    points
                        .iter()
                        .map(|(t, err)| Circle::new((*t, *err), 3, colour.filled())),
                )
                .map_err(&e)?
                .label(format!("{label} ({})", points.len()))
                .legend(move |(x, y)| Rectangle::new([(x, y - 4), (x + 16, y + 4)], colour));
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.9))
            .draw()
            .map_err(&e)?;
        Ok(())
    })
}

/// Writes the five plots into `dir` (created if missing) from `reports` (every team of
/// every match) and `tracked`, one run with a record for the prediction error (none: that
/// plot is left out). Returns the files written.
///
/// # Errors
/// [`PlotError`] if a plot cannot be drawn or written.
pub fn write_eval_plots(
    dir: &Path,
    reports: &[&RunReport],
    tracked: Option<&RunReport>,
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|source| PlotError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let scores: Vec<f64> = reports.iter().map(|r| r.summary.score).collect();
    let cycles: Vec<f64> = reports
        .iter()
        .flat_map(|r| r.summary.dynamic_cycles_s.iter().copied())
        .collect();
    let grasps: Vec<GraspRecord> = reports
        .iter()
        .flat_map(|r| r.log.grasps.iter().cloned())
        .collect();
    let moves: Vec<MoveRecord> = reports
        .iter()
        .flat_map(|r| r.log.moves.iter().cloned())
        .collect();
    let mut plots = vec![
        ("scores.svg", score_histogram(&scores)?),
        ("dynamic_cycles.svg", cycle_histogram(&cycles)?),
        ("grasp_outcomes.svg", grasp_outcomes(&grasps)?),
        ("planning_cdf.svg", plan_time_cdf(&moves)?),
    ];
    if let Some(run) = tracked {
        let (now, intercepts) = prediction_errors(&run.log, &run.record);
        let svg = prediction_error(run.summary.seed, &now, &intercepts)?;
        plots.push(("prediction_error.svg", svg));
    }
    let mut written = Vec::new();
    for (name, text) in plots {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|source| PlotError::Io {
            path: path.clone(),
            source,
        })?;
        written.push(path);
    }
    Ok(written)
}
