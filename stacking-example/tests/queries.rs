//! The stacking task's moves exported as planning queries: the file reads back as the
//! shared format's scene and queries, and every move's own planned path is collision free
//! in the exported world (each query's ignored objects off), re-checked at 0.005 rad with
//! reach's unpadded sphere model of the Panda.

use reach_collision::{RobotChecker, Scene, SphereChecker, SphereOptions, panda};
use reach_kinematics::robots;
use reach_stacking::queries;
use reach_stacking::run::{RunOptions, run_match};
use reach_stacking::scene::SceneConfig;

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn l2(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn exported_moves_are_valid_queries_in_their_own_world() {
    let scene = SceneConfig::default();
    let options = RunOptions {
        time_limit: Some(30.0),
        ..RunOptions::default()
    };
    let report = run_match(&scene, 1, &options).unwrap();
    let file = queries::from_report(&scene, &report).unwrap();
    let text = serde_json::to_string(&file).unwrap();
    let file: serde_json::Value = serde_json::from_str(&text).unwrap();
    let world = Scene::from_json_str(&file["scene"].to_string()).unwrap();
    for fixed in ["turntable_disc", "table_blue"] {
        assert!(
            world.objects().iter().any(|o| o.name.contains(fixed)),
            "{fixed} missing: {:?}",
            world.objects().iter().map(|o| &o.name).collect::<Vec<_>>()
        );
    }
    let geometry = panda::geometry(&Default::default()).unwrap();
    let mut checker: RobotChecker<SphereChecker> = RobotChecker::new(
        robots::panda(),
        geometry,
        world.clone(),
        SphereOptions::default(),
    )
    .unwrap();
    let list = file["queries"].as_array().unwrap();
    // Search, approach and transfer for each static block, then the turntable's moves.
    assert!(list.len() >= 12, "{} queries", list.len());
    let (lower, upper) = (robots::PANDA_LOWER, robots::PANDA_UPPER);
    let mut with_blocks = 0;
    for q in list {
        let name = q["name"].as_str().unwrap();
        let (start, goal) = (numbers(&q["start"]), numbers(&q["goal"]));
        for s in [&start, &goal] {
            assert_eq!(s.len(), 7);
            assert!(
                s.iter()
                    .zip(lower.iter().zip(upper))
                    .all(|(x, (lo, hi))| (*lo..=hi).contains(x))
            );
        }
        let path: Vec<Vec<f64>> = q["planned_path"]
            .as_array()
            .unwrap()
            .iter()
            .map(numbers)
            .collect();
        assert!(l2(&path[0], &start) < 1e-9 && l2(path.last().unwrap(), &goal) < 1e-9);
        let ignored: Vec<&str> = q["ignore_objects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap())
            .collect();
        for n in &ignored {
            checker.set_object_enabled(n, false).unwrap();
        }
        let own = world
            .objects()
            .iter()
            .filter(|o| o.name.starts_with('m') && !ignored.contains(&o.name.as_str()))
            .count();
        with_blocks += usize::from(own > 0);
        for w in path.windows(2) {
            let states = (l2(&w[0], &w[1]) / 0.005).ceil().max(1.0) as usize + 1;
            assert!(
                checker.edge_is_free(&w[0], &w[1], states),
                "{name}: the planned path collides in the exported world"
            );
        }
        for n in &ignored {
            checker.set_object_enabled(n, true).unwrap();
        }
    }
    assert!(with_blocks >= 6, "most moves have blocks around them");
}
