//! The README's benchmark table, written from the benchmark binaries' `--json` output and
//! criterion's estimates by one command (`benches/figures.sh`), so that no copied figure goes
//! stale or disagrees with another (issue 16).
//!
//! `benches/figures.sh` runs every benchmark, writes each JSON object into one folder and then
//! calls the `bench_figures` binary, which renders [`rows`] as a markdown table and puts it
//! between [`BEGIN`] and [`END`] in each file named (`--into`), with the date and machine.
//!
//! ```
//! use reach_bench_report::{Row, markdown_table, replace_block};
//! let rows = [Row::new("`panda_fk`", "96.6 ns", "k: 424 ns", "<= 150 ns")];
//! let table = markdown_table(&rows);
//! assert!(table.ends_with("| `panda_fk` | 96.6 ns | k: 424 ns | <= 150 ns |\n"));
//! let doc = "a\n<!-- bench-figures:begin -->\nold\n<!-- bench-figures:end -->\nb\n";
//! assert_eq!(
//!     replace_block(doc, "new\n").unwrap(),
//!     "a\n<!-- bench-figures:begin -->\nnew\n<!-- bench-figures:end -->\nb\n"
//! );
//! ```

use serde_json::Value;
use std::fmt;
use std::path::{Path, PathBuf};

/// The line that opens the generated block.
pub const BEGIN: &str = "<!-- bench-figures:begin -->";
/// The line that closes it.
pub const END: &str = "<!-- bench-figures:end -->";

/// What went wrong, naming the file and the field.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportError(pub String);

impl fmt::Display for ReportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ReportError {}

type Result<T> = std::result::Result<T, ReportError>;

/// One line of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// What is measured, and the command's options.
    pub benchmark: String,
    /// reach's figures.
    pub reach: String,
    /// The peers' figures in the same run (or the published ones, said so).
    pub peer: String,
    /// The issue's goal.
    pub goal: String,
}

impl Row {
    /// A row from its four cells.
    pub fn new(benchmark: &str, reach: &str, peer: &str, goal: &str) -> Row {
        Row {
            benchmark: benchmark.into(),
            reach: reach.into(),
            peer: peer.into(),
            goal: goal.into(),
        }
    }
}

/// The table's markdown, a heading row and one line a row.
pub fn markdown_table(rows: &[Row]) -> String {
    let mut out = String::from("| benchmark | reach | peer | goal |\n|---|---|---|---|\n");
    for r in rows {
        let cells = [&r.benchmark, &r.reach, &r.peer, &r.goal].map(|c| c.replace('|', "\\|"));
        out.push_str(&format!("| {} |\n", cells.join(" | ")));
    }
    out
}

/// `doc` with the lines between [`BEGIN`] and [`END`] replaced by `block`.
pub fn replace_block(doc: &str, block: &str) -> Result<String> {
    let begin = doc
        .find(BEGIN)
        .ok_or_else(|| ReportError(format!("no `{BEGIN}` line")))?;
    let after_begin = begin + BEGIN.len();
    let end = doc[after_begin..]
        .find(END)
        .map(|i| i + after_begin)
        .ok_or_else(|| ReportError(format!("no `{END}` line after `{BEGIN}`")))?;
    Ok(format!("{}\n{block}{}", &doc[..after_begin], &doc[end..]))
}

/// The benchmarks' outputs: JSON files in one folder, criterion's estimates in another.
#[derive(Debug, Clone)]
pub struct Inputs {
    /// Folder of `NAME.json` files (`ik.json`, `planning.json`, `mbm.json`, ...).
    pub dir: PathBuf,
    /// criterion's output folder (`target/criterion`).
    pub criterion: PathBuf,
}

impl Inputs {
    /// The JSON object of `NAME.json`, or `None` when the file does not exist (an optional
    /// benchmark that was not run).
    pub fn optional(&self, name: &str) -> Result<Option<Json>> {
        let path = self.dir.join(format!("{name}.json"));
        match std::fs::read_to_string(&path) {
            Ok(text) => parse(&path, &text).map(Some),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(ReportError(format!("{}: {e}", path.display()))),
        }
    }

    /// The JSON object of `NAME.json`, which must exist.
    pub fn required(&self, name: &str) -> Result<Json> {
        self.optional(name)?.ok_or_else(|| {
            ReportError(format!(
                "{}: missing (run benches/figures.sh)",
                self.dir.join(format!("{name}.json")).display()
            ))
        })
    }

    /// criterion's mean estimate of `group/function`, in ns.
    pub fn criterion_ns(&self, group: &str, function: &str) -> Result<f64> {
        let path = self
            .criterion
            .join(group)
            .join(function)
            .join("new")
            .join("estimates.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| ReportError(format!("{}: {e}", path.display())))?;
        parse(&path, &text)?.num("mean.point_estimate")
    }
}

fn parse(path: &Path, text: &str) -> Result<Json> {
    // Tools print lines before the object (cargo's notes): the object is the last line that
    // starts with `{`, or the whole text.
    let value = serde_json::from_str(text).or_else(|first| {
        text.lines()
            .rev()
            .find(|l| l.trim_start().starts_with('{'))
            .and_then(|l| serde_json::from_str(l).ok())
            .ok_or_else(|| ReportError(format!("{}: not JSON: {first}", path.display())))
    })?;
    Ok(Json {
        file: path.display().to_string(),
        value,
    })
}

/// A JSON value and the file it came from, for errors that name both.
#[derive(Debug, Clone)]
pub struct Json {
    file: String,
    value: Value,
}

impl Json {
    /// A JSON value with `file` as its name in errors.
    pub fn new(file: &str, value: Value) -> Json {
        Json {
            file: file.into(),
            value,
        }
    }

    /// The value at a dotted path (`planners.0.median_plan_ms`), array indices as numbers.
    pub fn get(&self, path: &str) -> Result<Json> {
        let mut v = &self.value;
        for key in path.split('.') {
            v = match key.parse::<usize>() {
                Ok(i) => v.get(i),
                Err(_) => v.get(key),
            }
            .ok_or_else(|| ReportError(format!("{}: no field `{path}`", self.file)))?;
        }
        Ok(Json {
            file: self.file.clone(),
            value: v.clone(),
        })
    }

    /// The number at `path`.
    pub fn num(&self, path: &str) -> Result<f64> {
        self.get(path)?
            .value
            .as_f64()
            .ok_or_else(|| ReportError(format!("{}: `{path}` is not a number", self.file)))
    }

    /// The string at `path`.
    pub fn text(&self, path: &str) -> Result<String> {
        match self.get(path)?.value {
            Value::String(s) => Ok(s),
            _ => Err(ReportError(format!(
                "{}: `{path}` is not a string",
                self.file
            ))),
        }
    }

    /// The first element of the array at `path` whose fields equal `fields`.
    pub fn find(&self, path: &str, fields: &[(&str, &str)]) -> Result<Json> {
        let array = self.get(path)?;
        let items = array
            .value
            .as_array()
            .ok_or_else(|| ReportError(format!("{}: `{path}` is not an array", self.file)))?;
        items
            .iter()
            .find(|item| {
                fields
                    .iter()
                    .all(|(k, v)| item.get(*k).and_then(Value::as_str) == Some(*v))
            })
            .map(|item| Json {
                file: self.file.clone(),
                value: item.clone(),
            })
            .ok_or_else(|| ReportError(format!("{}: no `{path}` entry with {fields:?}", self.file)))
    }

    /// Whether the string at `key` contains `part` (false when absent).
    fn contains(&self, key: &str, part: &str) -> bool {
        self.value
            .get(key)
            .and_then(Value::as_str)
            .is_some_and(|s| s.contains(part))
    }
}

/// A duration given in ms, printed in the unit that reads best (ns, us, ms, s), three
/// significant figures.
///
/// ```
/// use reach_bench_report::duration_ms;
/// assert_eq!(duration_ms(0.0000966), "96.6 ns");
/// assert_eq!(duration_ms(0.0521), "52.1 us");
/// assert_eq!(duration_ms(0.238), "0.238 ms");
/// assert_eq!(duration_ms(2.571), "2.57 ms");
/// assert_eq!(duration_ms(1530.0), "1.53 s");
/// ```
pub fn duration_ms(ms: f64) -> String {
    if !ms.is_finite() {
        return "n/a".into();
    }
    let (value, unit) = match ms {
        m if m < 1e-3 => (m * 1e6, "ns"),
        m if m < 0.1 => (m * 1e3, "us"),
        m if m < 1e3 => (m, "ms"),
        m => (m / 1e3, "s"),
    };
    format!("{} {unit}", sig3(value))
}

/// Three significant figures, no trailing exponent.
fn sig3(v: f64) -> String {
    let digits = if v == 0.0 {
        0
    } else {
        (2 - v.abs().log10().floor() as i32).max(0) as usize
    };
    format!("{v:.digits$}")
}

/// A rate as a percentage: `100 %` when every one succeeded, two decimals otherwise.
///
/// ```
/// use reach_bench_report::percent;
/// assert_eq!(percent(1.0), "100 %");
/// assert_eq!(percent(0.99571), "99.57 %");
/// ```
pub fn percent(rate: f64) -> String {
    if rate >= 1.0 {
        "100 %".into()
    } else {
        format!("{:.2} %", rate * 100.0)
    }
}

/// Every row whose inputs exist: the criterion groups, then one row per benchmark binary.
pub fn rows(inputs: &Inputs) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    rows.extend(kinematics_rows(inputs)?);
    rows.extend(ik_rows(&inputs.required("ik")?)?);
    rows.extend(collision_rows(inputs)?);
    rows.push(stacking_planning_row(&inputs.required("planning")?)?);
    rows.push(mbm_row(&inputs.required("mbm")?)?);
    if let Some(avx2) = inputs.optional("mbm_avx2")? {
        rows.push(mbm_avx2_row(&avx2)?);
    }
    if let Some(urdf) = inputs.optional("mbm_urdf")? {
        rows.push(mbm_urdf_row(&urdf)?);
    }
    if let Some(pose) = inputs.optional("pose_goals")? {
        rows.push(pose_goal_row(&pose)?);
    }
    rows.push(trajectory_row(&inputs.required("trajectory")?)?);
    rows.push(robot_model_row(&inputs.required("robot_model")?)?);
    rows.push(description_row(&inputs.required("description")?)?);
    if let Some(python) = inputs.optional("python")? {
        rows.push(python_row(&python)?);
    }
    Ok(rows)
}

fn kinematics_rows(inputs: &Inputs) -> Result<Vec<Row>> {
    let row = |group: &str, label: &str, goal: &str| -> Result<Row> {
        let reach = inputs.criterion_ns(group, "reach")?;
        let k = inputs.criterion_ns(group, "k")?;
        Ok(Row::new(
            &format!("`{group}` ({label})"),
            &duration_ms(reach * 1e-6),
            &format!(
                "k 0.32: {} (reach {:.1}x faster)",
                duration_ms(k * 1e-6),
                k / reach
            ),
            goal,
        ))
    };
    Ok(vec![
        row("panda_fk", "tool pose from q", "<= 150 ns, >= 4x k")?,
        row("panda_jacobian", "6 x 7 at the tool", "<= 300 ns, >= 8x k")?,
    ])
}

fn ik_rows(ik: &Json) -> Result<Vec<Row>> {
    let targets = ik.num("targets")?;
    let label = format!(
        "`ik_benchmark`: IK, {targets} random Panda targets, {:e} m / {:e} rad, {} ms budget",
        ik.num("tolerance_m")?,
        ik.num("tolerance_rad")?,
        ik.num("budget_ms")?
    );
    let mut rows = Vec::new();
    for (seed, goal) in [
        ("mid-limits", ">= 99.95 %, mean <= 25 us, p95 <= 100 us"),
        ("random", ">= 99.9 %"),
    ] {
        let reach = ik.find("solvers", &[("name", "reach"), ("seed", seed)])?;
        // k with reach's tolerance (its own defaults are 1e-3 m).
        let k = ik
            .get("solvers")?
            .value
            .as_array()
            .into_iter()
            .flatten()
            .map(|s| Json::new(&ik.file, s.clone()))
            .find(|s| {
                s.contains("name", "k")
                    && s.contains("seed", seed)
                    && s.contains("settings", "1e-5")
            });
        let peer = match k {
            Some(k) => format!(
                "k 0.32 ({}): {}, mean {}",
                k.text("settings")?,
                percent(k.num("success_rate")?),
                duration_ms(k.num("mean_us")? * 1e-3)
            ),
            None => String::new(),
        };
        rows.push(Row::new(
            &format!("{label}, {seed} seed"),
            &format!(
                "{}, mean {}, p95 {}",
                percent(reach.num("success_rate")?),
                duration_ms(reach.num("mean_us")? * 1e-3),
                duration_ms(reach.num("p95_us")? * 1e-3)
            ),
            &peer,
            goal,
        ));
    }
    Ok(rows)
}

fn collision_rows(inputs: &Inputs) -> Result<Vec<Row>> {
    let ns = |f: &str| inputs.criterion_ns("panda_collision", f);
    let batch = ns("spheres_batch64")?;
    Ok(vec![
        Row::new(
            "`panda_collision/spheres` (FK + world + self check)",
            &duration_ms(ns("spheres")? * 1e-6),
            "",
            "<= 500 ns",
        ),
        Row::new(
            "`panda_collision/spheres_batch64` (64 states of an edge)",
            &format!(
                "{} ({} a state)",
                duration_ms(batch * 1e-6),
                duration_ms(batch / 64.0 * 1e-6)
            ),
            "",
            "<= 6.4 us",
        ),
        Row::new(
            "`panda_collision/parry`",
            &duration_ms(ns("parry")? * 1e-6),
            "",
            "<= 10 us",
        ),
    ])
}

/// VAMP's published figures on the shared stacking queries (`../shared/planning/README.md`).
const VAMP_STACKING: &str = "VAMP (published, same queries): 0.07 ms, hard 0.10 to 0.23 ms";

fn stacking_planning_row(planning: &Json) -> Result<Row> {
    let ours = planning.find("planners", &[("name", "rrt-connect")])?;
    let peer = match planning.find("planners", &[("name", "rrt-crate")]) {
        Ok(rrt) => format!(
            "{VAMP_STACKING}; `rrt` 0.7 in the same run: {}",
            duration_ms(rrt.num("median_plan_ms")?)
        ),
        Err(_) => VAMP_STACKING.into(),
    };
    Ok(Row::new(
        &format!(
            "`planning_benchmark`: RRT-Connect on the {} shared stacking queries ({} hard), {} seeds",
            planning.num("queries")?,
            planning.num("hard_queries")?,
            planning.num("seeds")?
        ),
        &format!(
            "{}, median {}, hard median {}, {} invalid edges at 0.005 rad",
            percent(ours.num("success_rate")?),
            duration_ms(ours.num("median_plan_ms")?),
            duration_ms(ours.num("hard_median_plan_ms")?),
            ours.num("invalid_edges_exact")?
        ),
        &peer,
        "success 100 %, median <= 0.15 ms, hard <= 0.3 ms",
    ))
}

fn mbm_figures(mbm: &Json) -> Result<String> {
    let ours = mbm.get("planners.0")?;
    let cage = mbm.num("families.cage.planners.0.median_plan_ms");
    let mut text = format!(
        "{} of plans, {} of {} problems; median {}, p95 {}",
        percent(ours.num("success_rate")?),
        ours.num("problems_solved")?,
        ours.num("problems")?,
        duration_ms(ours.num("median_plan_ms")?),
        duration_ms(ours.num("p95_plan_ms")?),
    );
    if let Ok(cage) = cage {
        text.push_str(&format!(", `cage` {}", duration_ms(cage)));
    }
    text.push_str(&format!(
        "; plan + simplify median {}",
        duration_ms(ours.num("median_plan_simplify_ms")?)
    ));
    if let Ok(wall) = mbm.num("batch_wall_s") {
        let threads = mbm.num("batch.threads").unwrap_or(f64::NAN);
        text.push_str(&format!(
            "; the batch on {threads} threads {}",
            duration_ms(wall * 1e3)
        ));
    }
    text.push_str(&format!(
        "; {} invalid edges re-checked by parry at {} rad",
        ours.num("invalid_edges_exact")?,
        mbm.num("dense_resolution_rad")?
    ));
    Ok(text)
}

fn mbm_row(mbm: &Json) -> Result<Row> {
    let vamp = mbm.get("vamp")?;
    let peer = format!(
        "VAMP 0.6.4 here (`../shared/planning/mbm/README.md`): median {} cold wall, p95 {}{}; published (Ryzen 9 7950X, own timer): median {}, p95 {}",
        vamp_cell(&vamp, "cold_wall", 0)?,
        vamp_cell(&vamp, "cold_wall", 1)?,
        match mbm.get("families.cage.vamp") {
            Ok(cage) => format!(", `cage` {}", vamp_cell(&cage, "cold_wall", 0)?),
            Err(_) => String::new(),
        },
        duration_ms(mbm.num("vamp_published_ms.median")?),
        duration_ms(mbm.num("vamp_published_ms.p95")?),
    );
    Ok(Row::new(
        &format!(
            "`planning_benchmark --queries mbm/queries --limits vamp --batch --seeds {}`: MotionBenchMaker's {} Panda problems, RRT-Connect{}; robot: {}; limits: {}",
            mbm.num("seeds")?,
            mbm.num("queries")?,
            match mbm.text("sampling") {
                Ok(s) => format!(" ({s})"),
                Err(_) => String::new(),
            },
            robot_text(mbm)?,
            mbm.text("limits").unwrap_or_else(|_| "the robot's".into()),
        ),
        &mbm_figures(mbm)?,
        &peer,
        ">= 99.9 %, every problem; median <= 35 us, p95 <= 343 us, `cage` <= 0.25 ms; plan + simplify <= 99 us; batch <= 0.2 s",
    ))
}

/// The robot model a planning figure used, from the JSON's `robot` (a string or an object).
fn robot_text(json: &Json) -> Result<String> {
    let robot = json.get("robot")?;
    Ok(match &robot.value {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    })
}

/// VAMP's `[median, p95]` entry `which` (`cold_wall`, `warm_wall`, ...: the JSON's
/// `cold_wall_ms`, ...) in ms.
fn vamp_cell(vamp: &Json, which: &str, index: usize) -> Result<String> {
    Ok(duration_ms(vamp.num(&format!("{which}_ms.{index}"))?))
}

/// The MBM run again from a build for AVX2 and FMA: VAMP's vectors need AVX2, so this is
/// its like-for-like instruction set; the row above is the default x86-64 target's.
fn mbm_avx2_row(mbm: &Json) -> Result<Row> {
    Ok(Row::new(
        &format!(
            "the same built for AVX2 and FMA (`RUSTFLAGS='-C target-cpu=x86-64-v3'`, the \
             instruction set VAMP's vectors need), `--seeds {}`; robot: {}",
            mbm.num("seeds")?,
            robot_text(mbm)?
        ),
        &mbm_figures(mbm)?,
        "",
        "",
    ))
}

fn mbm_urdf_row(mbm: &Json) -> Result<Row> {
    Ok(Row::new(
        &format!(
            "the same from description files (`--urdf ... --srdf ... --seeds {}`); robot: {}",
            mbm.num("seeds")?,
            robot_text(mbm)?
        ),
        &mbm_figures(mbm)?,
        "",
        "",
    ))
}

fn pose_goal_row(pose: &Json) -> Result<Row> {
    Ok(Row::new(
        &format!(
            "pose goals on the stacking scene (`pose_goal_benchmark`, {} queries x {} seeds)",
            pose.num("queries")?,
            pose.num("seeds")?
        ),
        &format!(
            "pose goal {} of plans, median {} (IK included); joint goal median {}: {:.2}x",
            percent(pose.num("pose_success_rate")?),
            duration_ms(pose.num("pose_median_plan_ms")?),
            duration_ms(pose.num("joint_median_plan_ms")?),
            pose.num("ratio")?
        ),
        "",
        "<= 2x the joint-goal twin",
    ))
}

fn trajectory_row(t: &Json) -> Result<Row> {
    Ok(Row::new(
        &format!(
            "`trajectory_benchmark`: {} Panda paths of 6 waypoints, Franka's velocity, acceleration and jerk limits",
            t.num("paths")?
        ),
        &format!(
            "{:.3} s mean, jerk-limited, {} violations at 1 kHz; {} a path; online step {} (7 joints, synchronised; {} violations over {} steps)",
            t.num("mean_duration_s")?,
            t.num("limit_violations")?,
            duration_ms(t.num("median_compute_ms")?),
            duration_ms(t.num("median_online_step_us")? * 1e-3),
            t.num("online_limit_violations")?,
            t.num("online_steps")?
        ),
        &format!(
            "TOPP-RA (spline, no jerk limit) {:.3} s, {} a path as `../shared/trajectories` recorded it (a loaded run; issue 15 gives 7 to 9 ms idle): reach {:.2}x its duration; trapezoid at rest at every waypoint {:.3} s: {:.2}x; rsruckig in the same run {} a step",
            t.num("mean_toppra_s")?,
            duration_ms(t.num("median_toppra_compute_ms").unwrap_or(f64::NAN)),
            t.num("mean_ratio_to_toppra")?,
            t.num("mean_trapezoid_s")?,
            t.num("mean_ratio_to_trapezoid")?,
            duration_ms(t.num("median_online_step_rsruckig_us")? * 1e-3)
        ),
        "<= 1.02x TOPP-RA, <= 0.2 ms, <= 5 us a step",
    ))
}

fn robot_model_row(m: &Json) -> Result<Row> {
    let panda = m.find("robots", &[("name", "panda")])?;
    let ur5 = m.find("robots", &[("name", "ur5")]);
    Ok(Row::new(
        "`robot_model_bench`: the Panda from its URDF, OBJ meshes and SRDF",
        &format!(
            "load {}; exact check (convex hulls, FK and self pairs included) {}{}; triangle meshes {}",
            duration_ms(panda.num("load_ms")?),
            duration_ms(panda.num("hull_check_us")? * 1e-3),
            match ur5 {
                Ok(ur5) => format!(" (UR5 {})", duration_ms(ur5.num("hull_check_us")? * 1e-3)),
                Err(_) => String::new(),
            },
            duration_ms(panda.num("trimesh_check_us")? * 1e-3),
        ),
        "",
        "load <= 100 ms, check <= 20 us",
    ))
}

fn description_row(d: &Json) -> Result<Row> {
    let robot = d.get("robots.0")?;
    Ok(Row::new(
        "`description_benchmark`: spheres fitted to the Panda's meshes",
        &format!(
            "load {}; {} spheres, {} vertex misses, accepts {:.2} % of what VAMP's 59 hand-made spheres accept over {} MBM configurations and {} that the exact meshes reject (VAMP's accept {}); fitting {}; sphere check {} a call ({} back to back), exact world check (hulls) {}; the stacking queries with the fitted model {}, median {} (built-in {}, same run)",
            duration_ms(robot.num("load_ms")?),
            robot.num("spheres")?,
            robot.num("vertex_misses")?,
            d.num("tightness.generated_accepts_of_vamp_accepted")? * 100.0,
            d.num("tightness.configs")?,
            d.num("tightness.generated_accepts_where_exact_collides")?,
            d.num("tightness.vamp_accepts_where_exact_collides")?,
            duration_ms(robot.num("sphere_gen_ms")?),
            duration_ms(robot.num("sphere_check_ns")? * 1e-6),
            duration_ms(robot.num("sphere_check_loop_ns")? * 1e-6),
            duration_ms(robot.num("exact_check_us")? * 1e-3),
            percent(d.num("panda_stacking.success_rate")?),
            duration_ms(d.num("panda_stacking.median_plan_ms")?),
            duration_ms(d.num("panda_stacking.builtin_median_plan_ms")?),
        ),
        "VAMP's 59 spheres leave 5 to 78 % of each link's surface points outside",
        "<= 80 spheres, >= 97 %, <= 1 s, <= 500 ns, <= 20 us",
    ))
}

fn python_row(p: &Json) -> Result<Row> {
    let peer = match p.num("rtb_fk_us") {
        Ok(fk) => format!(
            "roboticstoolbox-python in the same run: FK {}, `ik_LM` {} ({})",
            duration_ms(fk * 1e-3),
            duration_ms(p.num("rtb_ik_us")? * 1e-3),
            percent(p.num("rtb_ik_success_rate")?)
        ),
        Err(_) => "roboticstoolbox-python not installed".into(),
    };
    Ok(Row::new(
        "`python/bench.py` (numpy in and out)",
        &format!(
            "FK {} a call, `fk_batch` of 10,000 {}, IK {} a solve ({}), `ik_batch` of 10,000 {}; stacking plan median {}",
            duration_ms(p.num("fk_us")? * 1e-3),
            duration_ms(p.num("fk_batch_10k_ms")?),
            duration_ms(p.num("ik_us")? * 1e-3),
            percent(p.num("ik_success_rate")?),
            duration_ms(p.num("ik_batch_10k_ms")?),
            duration_ms(p.num("plan_stacking_median_ms")?),
        ),
        &peer,
        "FK <= 1 us, `fk_batch` <= 2 ms, IK <= 5 us, `ik_batch` <= 20 ms",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_missing_field_names_the_file_and_the_path() {
        let j = Json::new("mbm.json", json!({"planners": [{"median_plan_ms": 0.2}]}));
        assert_eq!(j.num("planners.0.median_plan_ms").unwrap(), 0.2);
        let e = j.num("planners.0.p95_plan_ms").unwrap_err();
        assert_eq!(e.0, "mbm.json: no field `planners.0.p95_plan_ms`");
        let e = j.num("planners").unwrap_err();
        assert!(e.0.contains("is not a number"), "{e}");
    }

    #[test]
    fn the_mbm_row_reads_the_benchmarks_fields() {
        let j = Json::new(
            "mbm.json",
            json!({
                "queries": 699, "seeds": 10, "robot": "built-in", "padding_m": 0.0,
                "limits": "vamp", "dense_resolution_rad": 0.005, "batch_wall_s": 1.53,
                "batch": {"threads": 2},
                "planners": [{"success_rate": 0.9957, "problems_solved": 696, "problems": 699,
                    "median_plan_ms": 0.238, "p95_plan_ms": 7.48,
                    "median_plan_simplify_ms": 0.994, "invalid_edges_exact": 0}],
                "families": {"cage": {"planners": [{"median_plan_ms": 2.57}],
                    "vamp": {"cold_wall_ms": [0.543, 2.176]}}},
                "vamp": {"cold_wall_ms": [0.121, 0.89]},
                "vamp_published_ms": {"median": 0.035, "p95": 0.343},
            }),
        );
        let row = mbm_row(&j).unwrap();
        assert_eq!(
            row.reach,
            "99.57 % of plans, 696 of 699 problems; median 0.238 ms, p95 7.48 ms, `cage` 2.57 ms; \
             plan + simplify median 0.994 ms; the batch on 2 threads 1.53 s; \
             0 invalid edges re-checked by parry at 0.005 rad"
        );
        assert!(
            row.peer
                .contains("median 0.121 ms cold wall, p95 0.890 ms, `cage` 0.543 ms")
        );
        assert!(
            row.peer.contains("median 35.0 us, p95 0.343 ms"),
            "{}",
            row.peer
        );
    }

    #[test]
    fn the_avx2_row_names_its_build_and_reads_the_same_fields() {
        let j = Json::new(
            "mbm_avx2.json",
            json!({
                "seeds": 10, "robot": "built-in MBM Panda", "dense_resolution_rad": 0.005,
                "planners": [{"success_rate": 1.0, "problems_solved": 699, "problems": 699,
                    "median_plan_ms": 0.11, "p95_plan_ms": 1.9,
                    "median_plan_simplify_ms": 0.4, "invalid_edges_exact": 0}],
            }),
        );
        let row = mbm_avx2_row(&j).unwrap();
        assert!(row.benchmark.contains("x86-64-v3"), "{}", row.benchmark);
        assert!(row.benchmark.contains("robot: built-in MBM Panda"));
        assert_eq!(
            row.reach,
            "100 % of plans, 699 of 699 problems; median 0.110 ms, p95 1.90 ms; \
             plan + simplify median 0.400 ms; 0 invalid edges re-checked by parry at 0.005 rad"
        );
    }

    #[test]
    fn replace_block_needs_both_markers() {
        assert!(replace_block("no markers", "x").is_err());
        assert!(replace_block(&format!("{BEGIN}\nopen"), "x").is_err());
        let twice = replace_block(&format!("a\n{BEGIN}\nold\n{END}\n"), "x\n").unwrap();
        assert_eq!(replace_block(&twice, "x\n").unwrap(), twice);
    }

    #[test]
    fn durations_pick_their_unit() {
        assert_eq!(duration_ms(f64::NAN), "n/a");
        assert_eq!(duration_ms(0.0), "0 ns");
        assert_eq!(duration_ms(0.000_445), "445 ns");
        assert_eq!(duration_ms(0.0061), "6.10 us");
        assert_eq!(duration_ms(7.48), "7.48 ms");
    }
}
