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
//! let doc = "intro\n<!-- figures:begin -->\nold\n<!-- figures:end -->\nrest\n";
//! let new = replace_block(doc, "NEW\n").unwrap();
//! assert_eq!(new, "intro\n<!-- figures:begin -->\nNEW\n<!-- figures:end -->\nrest\n");
//! ```

use serde_json::Value;

/// The line that opens the generated block.
pub const BEGIN: &str = "<!-- figures:begin -->";
/// The line that closes it.
pub const END: &str = "<!-- figures:end -->";

/// The columns: heading, the eval JSON field, and how to print it.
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
        for (_, field, format) in COLUMNS {
            out.push_str(&format!(" {} |", format.show(eval.get(field))));
        }
        out.push('\n');
    }
    out
}

/// `doc` with the text between its [`BEGIN`] and [`END`] lines replaced by `block`;
/// `None` if the markers are missing or out of order.
pub fn replace_block(doc: &str, block: &str) -> Option<String> {
    let begin = doc.find(BEGIN)? + BEGIN.len();
    let begin = begin + doc[begin..].find('\n')? + 1;
    let end = begin + doc[begin..].find(END)?;
    Some(format!("{}{block}{}", &doc[..begin], &doc[end..]))
}
