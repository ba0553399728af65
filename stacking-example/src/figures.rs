//! Figures that cannot go stale: the match tables of the docs written from `eval --json`
//! output by one command (`reach-stacking figures`), as a generated markdown block between
//! two marker lines, stamped with the date and the machine.
//!
//! ```
//! use reach_stacking::figures::{markdown_table, replace_block};
//! let eval = serde_json::json!({
//!     "runs": 100, "static_success_rate": 1.0, "env_collisions": 0, "reflex_errors": 0,
//!     "judged_dynamic_grasp_success_rate": 0.97, "dynamic_grasp_success_rate": 0.98,
//!     "mean_dynamic_stacked": 4.0, "four_dynamic_rate": 1.0,
//!     "mean_dynamic_cycle_s": 9.9, "mean_static_phase_s": 13.6, "mean_score": 2844.0,
//! });
//! let table = markdown_table(&[("default scene".into(), "eval --runs 100".into(), eval)]);
//! assert!(table.contains("| default scene | `eval --runs 100` | 100 | 100.0 % | 0 | 0 | 97.0 % | 98.0 % | 4.00 |"));
//! // A static-only scene: no turntable grasp was tried, so its columns say `-`.
//! let none = serde_json::json!({
//!     "runs": 100, "static_success_rate": 1.0, "env_collisions": 0, "reflex_errors": 0,
//!     "dynamic_grasp_attempts": 0, "dynamic_grasp_success_rate": 0.0,
//!     "mean_static_phase_s": 14.8, "mean_score": 406.0,
//! });
//! let table = markdown_table(&[("static".into(), "eval".into(), none)]);
//! assert!(table.contains("| static | `eval` | 100 | 100.0 % | 0 | 0 | - | - | - | - | - | 14.8 | 406 |"));
//! let doc = "intro\n<!-- figures:begin -->\nold\n<!-- figures:end -->\nrest\n";
//! let new = replace_block(doc, "NEW\n").unwrap();
//! assert_eq!(new, "intro\n<!-- figures:begin -->\nNEW\n<!-- figures:end -->\nrest\n");
//! ```

use serde_json::Value;

/// The line that opens the generated block.
pub const BEGIN: &str = "<!-- figures:begin -->";
/// The line that closes it.
pub const END: &str = "<!-- figures:end -->";

/// The columns: heading, the eval JSON field, and how to print it. The fields after the
/// first [`STATIC_COLUMNS`] describe turntable grasps: `-` where none was tried.
const COLUMNS: [(&str, &str, Format); 11] = [
    ("matches", "runs", Format::Count),
    ("4/4 static", "static_success_rate", Format::Percent),
    ("env collisions", "env_collisions", Format::Count),
    ("reflex errors", "reflex_errors", Format::Count),
    (
        "dynamic grasps held (judged)",
        "judged_dynamic_grasp_success_rate",
        Format::Percent,
    ),
    (
        "... by the width check",
        "dynamic_grasp_success_rate",
        Format::Percent,
    ),
    ("dynamic a match", "mean_dynamic_stacked", Format::Fixed(2)),
    (
        "matches with 4 dynamic",
        "four_dynamic_rate",
        Format::Percent,
    ),
    ("dynamic cycle s", "mean_dynamic_cycle_s", Format::Fixed(1)),
    ("static phase s", "mean_static_phase_s", Format::Fixed(1)),
    ("mean score", "mean_score", Format::Fixed(0)),
];

/// Columns before the turntable's (matches, static, env collisions, reflex errors).
const STATIC_COLUMNS: usize = 4;

#[derive(Clone, Copy)]
enum Format {
    Count,
    Percent,
    Fixed(usize),
}

impl Format {
    fn show(self, v: Option<&Value>) -> String {
        let Some(x) = v.and_then(Value::as_f64) else {
            return "-".into();
        };
        match self {
            Format::Count => format!("{x:.0}"),
            Format::Percent => format!("{:.1} %", 100.0 * x),
            Format::Fixed(digits) => format!("{x:.digits$}"),
        }
    }
}

/// One table row per evaluation: (what it is, the command that made it, its `eval --json`
/// object); a field an object lacks prints as `-`.
pub fn markdown_table(rows: &[(String, String, Value)]) -> String {
    let mut out = String::from("| scene | command |");
    for (heading, ..) in COLUMNS {
        out.push_str(&format!(" {heading} |"));
    }
    out.push_str("\n|---|---|");
    out.push_str(&"---|".repeat(COLUMNS.len()));
    out.push('\n');
    for (name, command, eval) in rows {
        out.push_str(&format!("| {name} | `{command}` |"));
        let no_dynamic = eval.get("dynamic_grasp_attempts").and_then(Value::as_u64) == Some(0);
        for (i, (_, field, format)) in COLUMNS.iter().enumerate() {
            let dynamic = (STATIC_COLUMNS..STATIC_COLUMNS + 5).contains(&i);
            let cell = match no_dynamic && dynamic {
                true => "-".into(),
                false => format.show(eval.get(*field)),
            };
            out.push_str(&format!(" {cell} |"));
        }
        out.push('\n');
    }
    out
}

/// `doc` with the text between its [`BEGIN`] and [`END`] lines replaced by `block`;
/// `None` if the markers are missing or out of order.
pub fn replace_block(doc: &str, block: &str) -> Option<String> {
    replace_between(doc, BEGIN, END, block)
}

/// `doc` with the text between the lines `begin` and `end` replaced by `block`; `None` if
/// the markers are missing or out of order.
pub fn replace_between(doc: &str, begin: &str, end: &str, block: &str) -> Option<String> {
    let from = doc.find(begin)? + begin.len();
    let from = from + doc[from..].find('\n')? + 1;
    let to = from + doc[from..].find(end)?;
    Some(format!("{}{block}{}", &doc[..from], &doc[to..]))
}

/// The line that opens the generated comparison with the seed report.
pub const SEED_BEGIN: &str = "<!-- seed-figures:begin -->";
/// The line that closes it.
pub const SEED_END: &str = "<!-- seed-figures:end -->";

/// The seed report's static phase in simulation (s).
pub const SEED_STATIC_S: f64 = 167.7;
/// The seed report's dynamic grasps held per attempt.
pub const SEED_GRASP_RATE: f64 = 0.52;
/// The seed report's mean cycle per dynamic block (s).
pub const SEED_CYCLE_S: f64 = 71.8;

/// The comparison with the seed report: figure, reach (the default scene's `eval --json`,
/// with the real camera's beside it where given), the seed's.
///
/// ```
/// use reach_stacking::figures::seed_table;
/// let default = serde_json::json!({
///     "static_success_rate": 1.0, "mean_static_phase_s": 14.7, "mean_dynamic_cycle_s": 9.8,
///     "judged_dynamic_grasp_success_rate": 1.0, "mean_dynamic_stacked": 4.0,
///     "four_dynamic_rate": 1.0, "env_collisions": 0, "reflex_errors": 0,
/// });
/// let camera = serde_json::json!({"static_success_rate": 1.0, "judged_dynamic_grasp_success_rate": 0.857});
/// let table = seed_table(&default, Some(&camera));
/// assert!(table.contains("| dynamic grasps held per attempt, judged from the physics | 100.0 % (85.7 % with the real camera) | 52 % |"));
/// assert!(table.contains("| static phase | 14.7 s of sim time (planning time charged to the clock) | 167.7 s |"));
/// ```
pub fn seed_table(default: &Value, camera: Option<&Value>) -> String {
    let show = |v: &Value, field: &str, format: Format| format.show(v.get(field));
    let with_camera = |field: &str, format: Format| match camera {
        Some(c) => format!(
            "{} ({} with the real camera)",
            show(default, field, format),
            show(c, field, format)
        ),
        None => show(default, field, format),
    };
    let rows = [
        (
            "static blocks, 4 of 4 stacked".to_string(),
            with_camera("static_success_rate", Format::Percent),
            "100 % in the lab; the competition lost to a 2 cm z error".to_string(),
        ),
        (
            "static phase".into(),
            format!(
                "{} s of sim time (planning time charged to the clock)",
                show(default, "mean_static_phase_s", Format::Fixed(1))
            ),
            format!("{SEED_STATIC_S} s"),
        ),
        (
            "dynamic grasps held per attempt, judged from the physics".into(),
            with_camera("judged_dynamic_grasp_success_rate", Format::Percent),
            format!("{:.0} %", SEED_GRASP_RATE * 100.0),
        ),
        (
            "mean cycle per dynamic block".into(),
            format!(
                "{} s",
                show(default, "mean_dynamic_cycle_s", Format::Fixed(1))
            ),
            format!("{SEED_CYCLE_S} s"),
        ),
        (
            "dynamic blocks on the tower a match".into(),
            format!(
                "{} (4 in {} of matches)",
                show(default, "mean_dynamic_stacked", Format::Fixed(2)),
                show(default, "four_dynamic_rate", Format::Percent)
            ),
            "2 in 297 s".into(),
        ),
        (
            "env collisions (links against tables, platforms, turntable)".into(),
            show(default, "env_collisions", Format::Count),
            String::new(),
        ),
        (
            "reflex errors (libfranka's per-command limit checks in the simulated arm)".into(),
            show(default, "reflex_errors", Format::Count),
            String::new(),
        ),
    ];
    let mut out = String::from("| figure | reach | the seed |\n|---|---|---|\n");
    for (figure, reach, seed) in rows {
        out.push_str(&format!("| {figure} | {reach} | {seed} |\n"));
    }
    out
}
