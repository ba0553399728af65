//! The stacking task's own moves as planning queries, in the format of the shared
//! benchmark set (`shared/planning/stacking_queries.json`), so the planning benchmark runs
//! them beside the published queries (`reach-stacking export-queries FILE`, then
//! `planning_benchmark --queries FILE`).
//!
//! Every joint-space move a match planned becomes a query: its start and goal, and the
//! world it was planned in. The format has one scene for all queries, so the scene holds
//! the fixed world once (tables, platforms, turntable and the keep-out box of the
//! strategy's layout) and every move's block boxes under names of their own
//! (`m7/block_3`, `m7/tower_0`), each query ignoring every other move's boxes. Frames and
//! units are the shared file's: the team's base frame, metres, radians. A block held in
//! the hand is not in the format (it has no attached objects); the query's robot carries
//! nothing. A query is `hard` when the strategy's own planner could not take the straight
//! joint-space line.
//!
//! ```
//! use reach_stacking::{queries, run::{RunOptions, run_match}, scene::SceneConfig};
//! let scene = SceneConfig::default();
//! let options = RunOptions { time_limit: Some(8.0), ..RunOptions::default() };
//! let report = run_match(&scene, 0, &options)?;
//! let file = queries::from_report(&scene, &report)?;
//! assert!(file["queries"].as_array().unwrap().len() >= 2);
//! assert_eq!(file["validity"]["vamp_motion_resolution_per_rad"], 32);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::run::RunReport;
use crate::scene::SceneConfig;
use crate::strategy::log::{MoveKind, ObstacleRecord};
use crate::strategy::{Layout, TaskError};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use reach_collision::{CollisionError, ObjectDescription};
use reach_kinematics::robots::{PANDA_LOWER, PANDA_UPPER};
use serde_json::{Value, json};
use thiserror::Error;

/// Why the moves could not be exported.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum QueryExportError {
    /// The team's layout could not be built from the scene.
    #[error("the layout: {0}")]
    Layout(#[from] TaskError),
    /// A recorded box is not a valid shape.
    #[error("a recorded box: {0}")]
    Shape(#[from] CollisionError),
    /// The fixed world could not be written as JSON.
    #[error("the scene as JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A recorded pose has a zero or non-finite quaternion.
    #[error("move {index}: the box {name} has no valid orientation")]
    BadPose {
        /// The move's index among the exported ones.
        index: usize,
        /// The box's name.
        name: String,
    },
}

/// The planned joint-space moves of `report`'s team (its first team in a two-team
/// match) as one JSON document in the shared queries format.
///
/// # Errors
/// [`QueryExportError`] if the team's layout cannot be built or a recorded box is invalid.
pub fn from_report(scene: &SceneConfig, report: &RunReport) -> Result<Value, QueryExportError> {
    let team = report.summary.team;
    let layout = Layout::new(scene, team)?;
    let base_from_world = layout.world_from_base.inverse();
    let mut objects: Vec<Value> = layout
        .obstacles
        .transformed(&base_from_world)
        .description()
        .objects
        .iter()
        .map(|o| object_json(o, "fixed"))
        .collect::<Result<_, _>>()?;
    let moves: Vec<_> = report
        .log
        .moves
        .iter()
        .filter(|m| m.kind == MoveKind::Joint)
        .collect();
    let mut own: Vec<Vec<String>> = Vec::new();
    for (index, m) in moves.iter().enumerate() {
        let mut names = Vec::new();
        for o in &m.obstacles {
            let name = format!("m{index}/{}", o.name);
            objects.push(box_json(&name, &(base_from_world * pose(o, index)?), o));
            names.push(name);
        }
        own.push(names);
    }
    let all: Vec<&String> = own.iter().flatten().collect();
    let queries: Vec<Value> = moves
        .iter()
        .enumerate()
        .map(|(index, m)| {
            let block = m.block.map_or("-".to_string(), |b| b.to_string());
            let ignore: Vec<&String> = all
                .iter()
                .copied()
                .filter(|n| !own[index].contains(n))
                .collect();
            json!({
                "name": format!("m{index}:{}:{block}@{:.2}s", m.phase.name(), m.start_time),
                "start": m.start,
                "goal": m.goal,
                "ignore_objects": ignore,
                "hard": m.waypoints.len() > 2,
                "carries_block": m.attached.is_some(),
                "planned_path": m.waypoints,
            })
        })
        .collect();
    Ok(json!({
        "schema": "anchors/stacking_queries/v1",
        "units": "m, rad",
        "source": format!(
            "reach-stacking export-queries: the {team} robot's planned joint-space moves of seed {}",
            report.summary.seed
        ),
        "tool_point": "reach's Panda tool frame (flange + 0.1034 m along z, rotated -45 deg about z)",
        "joint_limits": {"franka_lower": PANDA_LOWER, "franka_upper": PANDA_UPPER},
        "validity": {
            "vamp_motion_resolution_per_rad": 32,
            "note": "the strategy checked edges with reach's sphere model padded by 5 mm, blocks grown by 3 mm (included in their half extents)"
        },
        "scene": {
            "frame": format!("the {team} Panda's base frame, z up, metres"),
            "note": "fixed: the strategy's layout (tables, platforms, turntable, keep-out box); m<k>/...: the block boxes of move k, ignored by every other query",
            "objects": objects,
        },
        "queries": queries,
        "notes": {
            "held_block": "a block held in the hand is not modelled (carries_block marks those moves)",
            "hard": "hard = the strategy's planner could not take the straight joint-space line"
        },
    }))
}

fn pose(o: &ObstacleRecord, index: usize) -> Result<Isometry3<f64>, QueryExportError> {
    let [x, y, z, qx, qy, qz, qw] = o.pose;
    let q = Quaternion::new(qw, qx, qy, qz);
    let norm = q.norm();
    if !norm.is_finite() || norm < 1e-9 || ![x, y, z].iter().all(|v| v.is_finite()) {
        return Err(QueryExportError::BadPose {
            index,
            name: o.name.clone(),
        });
    }
    Ok(Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_quaternion(q),
    ))
}

fn box_json(name: &str, base_from_box: &Isometry3<f64>, o: &ObstacleRecord) -> Value {
    let (r, p, y) = base_from_box.rotation.euler_angles();
    let c = base_from_box.translation.vector;
    json!({
        "name": name,
        "type": "box",
        "center": [c.x, c.y, c.z],
        "half_extents": o.half_extents,
        "euler_xyz": [r, p, y],
        "role": "block",
    })
}

fn object_json(o: &ObjectDescription, role: &str) -> Result<Value, serde_json::Error> {
    let mut v = serde_json::to_value(o)?;
    if let Some(map) = v.as_object_mut() {
        map.entry("role").or_insert_with(|| json!(role));
    }
    Ok(v)
}
