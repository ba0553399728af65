//! Shared helpers of the planning benchmarks: the shared queries file, the checkers built
//! from its scene, the independent re-check of returned paths, and summary statistics.

use reach_collision::{
    CollisionError, ParryChecker, Primitive, RobotChecker, Scene, Shape, SphereChecker,
    SphereOptions, load_map, panda,
};
pub mod mbm;
pub mod robot;
use reach_kinematics::robots;
use serde_json::Value;
use std::path::Path;

/// The resolution of the independent re-check of every returned edge (rad).
pub const RECHECK_RESOLUTION: f64 = 0.005;

/// One query of the shared file.
#[derive(Debug, Clone)]
pub struct Query {
    /// `start->goal` names.
    pub name: String,
    /// Start configuration (rad).
    pub start: Vec<f64>,
    /// Goal configuration (rad).
    pub goal: Vec<f64>,
    /// Scene objects that are not obstacles for this query (the block being grasped).
    pub ignore_objects: Vec<String>,
    /// Whether the straight line collides (a detour is needed).
    pub hard: bool,
}

/// The shared queries file: scene, limits, edge density and queries.
#[derive(Debug, Clone)]
pub struct QueryFile {
    /// The scene, in the Panda's base frame.
    pub scene: Scene,
    /// Lower joint limits (Franka's).
    pub lower: Vec<f64>,
    /// Upper joint limits (Franka's).
    pub upper: Vec<f64>,
    /// Edge-check density the published figures used (states per radian).
    pub states_per_rad: f64,
    /// The queries.
    pub queries: Vec<Query>,
    /// Every `joint_limits` entry of the file by key (`franka_lower`, `vamp_upper`, ...).
    pub limits: std::collections::BTreeMap<String, Vec<f64>>,
    /// The scene family (`source.family`, else the file's folder name).
    pub family: String,
}

fn numbers(v: &Value, what: &str) -> Result<Vec<f64>, String> {
    v.as_array()
        .ok_or_else(|| format!("{what}: not an array"))?
        .iter()
        .map(|x| x.as_f64().ok_or_else(|| format!("{what}: not a number")))
        .collect()
}

fn query(v: &Value) -> Result<Query, String> {
    let name = v["name"].as_str().unwrap_or("?").to_owned();
    let ignore_objects = match v["ignore_objects"].as_array() {
        Some(list) => list
            .iter()
            .map(|o| {
                o.as_str()
                    .map(str::to_owned)
                    .ok_or("ignore_objects: not a string")
            })
            .collect::<Result<_, _>>()?,
        None => Vec::new(),
    };
    Ok(Query {
        start: numbers(&v["start"], &format!("{name}: start"))?,
        goal: numbers(&v["goal"], &format!("{name}: goal"))?,
        hard: v["hard"].as_bool().unwrap_or(false),
        ignore_objects,
        name,
    })
}

impl QueryFile {
    /// Reads a file in the format of `shared/planning/stacking_queries.json`. Limits default
    /// to the Panda's and the density to 32 states per radian when the file has none.
    ///
    /// # Errors
    /// A message naming what is missing or malformed.
    pub fn read(path: &Path) -> Result<QueryFile, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let v: Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let scene = Scene::from_json_str(&v["scene"].to_string())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let limits = &v["joint_limits"];
        let mut all_limits = std::collections::BTreeMap::new();
        for (key, value) in limits.as_object().into_iter().flatten() {
            all_limits.insert(key.clone(), numbers(value, key)?);
        }
        let family = v["source"]["family"]
            .as_str()
            .map(str::to_owned)
            .or_else(|| {
                let parent = path.parent()?.file_name()?.to_str()?;
                Some(parent.to_owned())
            })
            .unwrap_or_default();
        let or_panda = |key: &str, panda: [f64; 7]| match limits.get(key) {
            Some(l) => numbers(l, key),
            None => Ok(panda.to_vec()),
        };
        let queries = v["queries"]
            .as_array()
            .ok_or("no queries")?
            .iter()
            .map(query)
            .collect::<Result<_, _>>()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(QueryFile {
            scene,
            lower: or_panda("franka_lower", robots::PANDA_LOWER)?,
            upper: or_panda("franka_upper", robots::PANDA_UPPER)?,
            states_per_rad: v["validity"]["vamp_motion_resolution_per_rad"]
                .as_f64()
                .unwrap_or(32.0),
            queries,
            limits: all_limits,
            family,
        })
    }

    /// The limits `KEY_lower` and `KEY_upper` of the file's `joint_limits`.
    ///
    /// # Errors
    /// A key the file does not have.
    pub fn limits_named(&self, key: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
        let get = |side: &str| {
            self.limits
                .get(&format!("{key}_{side}"))
                .cloned()
                .ok_or(format!("no joint_limits.{key}_{side}"))
        };
        Ok((get("lower")?, get("upper")?))
    }
}

/// Every `*.json` file under `dir` (recursively, in path order), each read as its own
/// query file.
///
/// # Errors
/// An unreadable folder, no JSON file at all, or a malformed file (the message names it).
pub fn read_folder(dir: &Path) -> Result<Vec<(std::path::PathBuf, QueryFile)>, String> {
    let mut paths = Vec::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(d) = pending.pop() {
        let entries = std::fs::read_dir(&d).map_err(|e| format!("{}: {e}", d.display()))?;
        for entry in entries {
            let path = entry.map_err(|e| format!("{}: {e}", d.display()))?.path();
            if path.is_dir() {
                pending.push(path);
            } else if path.extension().is_some_and(|e| e == "json") {
                paths.push(path);
            }
        }
    }
    paths.sort();
    if paths.is_empty() {
        return Err(format!("{}: no .json query files", dir.display()));
    }
    paths
        .into_iter()
        .map(|p| QueryFile::read(&p).map(|f| (p, f)))
        .collect()
}

/// The boxes of a course map as a scene (`block0`, `block1`, ...).
///
/// # Errors
/// A malformed map line.
pub fn map_scene(text: &str) -> Result<Scene, CollisionError> {
    let mut scene = Scene::new();
    for (i, b) in load_map(text)?.iter().enumerate() {
        let (lo, hi) = (b.min(), b.max());
        let half: [f64; 3] = std::array::from_fn(|k| 0.5 * (hi[k] - lo[k]));
        let centre: [f64; 3] = std::array::from_fn(|k| lo[k] + half[k]);
        scene.add(
            &format!("block{i}"),
            Primitive::at(Shape::cuboid(half)?, centre),
        )?;
    }
    Ok(scene)
}

/// One query per course map file (`map*.txt` in `dir`, in name order), each with its own
/// scene: the map's blocks, the start and goal of its `# start:` and `# goal:` comment lines
/// (the fixtures of reach-planning's tests). Each is marked hard: its straight line is
/// blocked by construction.
///
/// # Errors
/// An unreadable directory or file, a malformed line, a missing start or goal.
pub fn read_maps(dir: &Path) -> Result<Vec<(Scene, Query)>, String> {
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            name.starts_with("map") && name.ends_with(".txt")
        })
        .collect();
    paths.sort();
    paths.iter().map(|p| map_query(p)).collect()
}

fn map_query(path: &Path) -> Result<(Scene, Query), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let tagged = |tag: &str| -> Result<Vec<f64>, String> {
        let line = text
            .lines()
            .find_map(|l| l.strip_prefix(tag))
            .ok_or(format!("{}: no `{tag}` line", path.display()))?;
        line.split_whitespace()
            .map(|x| {
                x.parse::<f64>()
                    .map_err(|e| format!("{}: {e}", path.display()))
            })
            .collect()
    };
    let name = path.file_stem().and_then(|n| n.to_str()).unwrap_or("?");
    let query = Query {
        name: name.to_owned(),
        start: tagged("# start:")?,
        goal: tagged("# goal:")?,
        ignore_objects: Vec::new(),
        hard: true,
    };
    Ok((map_scene(&text).map_err(|e| e.to_string())?, query))
}

/// The sphere checker of reach's Panda geometry (fingers open, camera) in `scene`.
///
/// # Errors
/// A bad padding or scene.
pub fn sphere_checker(
    scene: &Scene,
    padding: f64,
) -> Result<RobotChecker<SphereChecker>, CollisionError> {
    let options = SphereOptions {
        padding,
        ..Default::default()
    };
    let geometry = panda::geometry(&Default::default())?;
    RobotChecker::new(robots::panda(), geometry, scene.clone(), options)
}

/// The exact (parry) checker of the same primitives, unpadded.
///
/// # Errors
/// A bad scene.
pub fn parry_checker(scene: &Scene) -> Result<RobotChecker<ParryChecker>, CollisionError> {
    let geometry = panda::geometry(&Default::default())?;
    RobotChecker::new(robots::panda(), geometry, scene.clone(), Default::default())
}

/// The sphere checker of the Panda as MotionBenchMaker models it
/// ([`panda::mbm_geometry`]: no camera, fingers 6.5 cm apart) in `scene`.
///
/// # Errors
/// A bad padding or scene.
pub fn mbm_sphere_checker(
    scene: &Scene,
    padding: f64,
) -> Result<RobotChecker<SphereChecker>, CollisionError> {
    let options = SphereOptions {
        padding,
        ..Default::default()
    };
    RobotChecker::new(
        robots::panda(),
        panda::mbm_geometry()?,
        scene.clone(),
        options,
    )
}

/// The exact (parry) checker of the MBM Panda's primitives, unpadded.
///
/// # Errors
/// A bad scene.
pub fn mbm_parry_checker(scene: &Scene) -> Result<RobotChecker<ParryChecker>, CollisionError> {
    RobotChecker::new(
        robots::panda(),
        panda::mbm_geometry()?,
        scene.clone(),
        Default::default(),
    )
}

/// Switches the query's ignored objects off (or back on) in a checker.
///
/// # Errors
/// An ignored object the scene does not have.
pub fn set_ignored<B: reach_collision::Backend>(
    checker: &mut RobotChecker<B>,
    query: &Query,
    ignored: bool,
) -> Result<(), CollisionError> {
    for name in &query.ignore_objects {
        checker.set_object_enabled(name, !ignored)?;
    }
    Ok(())
}

/// Euclidean joint distance.
pub fn l2(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Number of edges of `waypoints` on which some state, sampled at most
/// [`RECHECK_RESOLUTION`] apart (both ends included), is not free under `free`.
pub fn invalid_edges(waypoints: &[Vec<f64>], mut free: impl FnMut(&[f64]) -> bool) -> usize {
    let mut q = vec![0.0; waypoints.first().map_or(0, Vec::len)];
    waypoints
        .windows(2)
        .filter(|w| {
            let (a, b) = (&w[0], &w[1]);
            let n = (l2(a, b) / RECHECK_RESOLUTION).ceil().max(1.0) as usize;
            !(0..=n).all(|k| {
                let t = k as f64 / n as f64;
                for ((o, x), y) in q.iter_mut().zip(a).zip(b) {
                    *o = (1.0 - t) * x + t * y;
                }
                free(&q)
            })
        })
        .count()
}

/// The `p`-quantile (0..=1) of `values` by the nearest-rank method; NaN when empty.
pub fn quantile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let rank = (p * sorted.len() as f64).ceil().max(1.0) as usize;
    sorted[rank.min(sorted.len()) - 1]
}

/// The median of `values` (the mean of the middle two for an even count); NaN when empty.
pub fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

/// The arithmetic mean; NaN when empty.
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0], 0.95), 4.0);
        assert_eq!(
            quantile(&(1..=100).map(f64::from).collect::<Vec<_>>(), 0.95),
            95.0
        );
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn folder_with_a_malformed_file_names_it() {
        let dir = std::env::temp_dir().join(format!("reach-mbm-{}", std::process::id()));
        let sub = dir.join("cage");
        std::fs::create_dir_all(&sub).unwrap();
        let good = r#"{"scene": {"objects": [{"name": "b", "type": "box", "center": [2, 0, 0],
            "half_extents": [0.1, 0.1, 0.1], "quat_xyzw": [0, 0, 0, 1]}]},
            "joint_limits": {"vamp_lower": [-1], "vamp_upper": [1]},
            "queries": [{"name": "q", "start": [0], "goal": [0.5]}]}"#;
        std::fs::write(sub.join("cage_001.json"), good).unwrap();
        let files = read_folder(&dir).unwrap();
        assert_eq!(files.len(), 1);
        assert_eq!(files[0].1.family, "cage");
        assert_eq!(
            files[0].1.limits_named("vamp").unwrap(),
            (vec![-1.0], vec![1.0])
        );
        assert!(files[0].1.limits_named("franka").is_err());
        std::fs::write(sub.join("cage_002.json"), "{ not json").unwrap();
        let err = read_folder(&dir).unwrap_err();
        assert!(err.contains("cage_002.json"), "{err}");
        let shape = good.replace("\"box\"", "\"torus\"");
        std::fs::write(sub.join("cage_002.json"), shape).unwrap();
        let err = read_folder(&dir).unwrap_err();
        assert!(
            err.contains("cage_002.json") && err.contains("torus"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn recheck_counts_blocked_edges() {
        let path = vec![vec![0.0], vec![1.0], vec![2.0]];
        assert_eq!(invalid_edges(&path, |q| q[0] < 1.5), 1);
        assert_eq!(invalid_edges(&path, |_| true), 0);
        // A wall thinner than a planner's step but thicker than the re-check's.
        assert_eq!(invalid_edges(&path, |q| (q[0] - 0.5).abs() > 0.004), 1);
    }
}
