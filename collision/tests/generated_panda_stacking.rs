//! The Panda from its description files (VAMP's `vamp_panda`: URDF, OBJ meshes, SRDF) with
//! spheres generated at run time, on the shared stacking queries (copied into
//! `fixtures/stacking`): every start and goal is free for it, and rrt-connect plans the hard
//! queries with paths the exact mesh check (parry triangle meshes) accepts at a finer
//! resolution.
//!
//! Two choices a user of these files has to make, as for the built-in model: the base
//! (`panda_link0`, which never moves) is not checked against the world (the table around it;
//! its generated spheres reach up to 5 cm past the mesh, into the table top), and the two
//! pairs VAMP's SRDF leaves enabled although their meshes overlap at q = 0 are allowed (see
//! `fixtures/vamp_panda/README.md`).
#![cfg(feature = "planning")]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_collision::{
    PackageMap, ParryChecker, RobotChecker, RobotModel, RobotSpheres, Scene, SphereChecker,
    SphereFitOptions, SphereFitTarget, SphereOptions,
};
use reach_planning::{
    DiscreteMotionValidator, JointSpace, Planner, Problem, RrtConnect, Termination,
};
use serde_json::Value;
use std::path::Path;

fn fixtures() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures"))
}

fn model() -> RobotModel {
    let dir = fixtures().join("vamp_panda");
    let packages = PackageMap::new().with("meshes", dir.join("meshes"));
    let mut model = RobotModel::from_urdf_file(
        dir.join("panda.urdf"),
        &packages,
        "panda_link0",
        "panda_hand",
    )
    .unwrap()
    .with_srdf(dir.join("panda.srdf"))
    .unwrap();
    let g = model.geometry_mut();
    g.set_world_check("panda_link0", false).unwrap();
    g.allow("panda_link5", "panda_link7").unwrap();
    g.allow("panda_hand", "panda_link5").unwrap();
    model
}

struct Query {
    name: String,
    start: Vec<f64>,
    goal: Vec<f64>,
    ignore: Vec<String>,
    hard: bool,
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn stacking() -> (Scene, Vec<f64>, Vec<f64>, Vec<Query>) {
    let text = std::fs::read_to_string(fixtures().join("stacking/stacking_queries.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    let scene = Scene::from_json_str(&v["scene"].to_string()).unwrap();
    let queries = v["queries"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| Query {
            name: q["name"].as_str().unwrap().to_owned(),
            start: numbers(&q["start"]),
            goal: numbers(&q["goal"]),
            ignore: q["ignore_objects"]
                .as_array()
                .unwrap()
                .iter()
                .map(|o| o.as_str().unwrap().to_owned())
                .collect(),
            hard: q["hard"].as_bool().unwrap(),
        })
        .collect();
    let limits = &v["joint_limits"];
    (
        scene,
        numbers(&limits["franka_lower"]),
        numbers(&limits["franka_upper"]),
        queries,
    )
}

fn set_ignored<B: reach_collision::Backend>(c: &mut RobotChecker<B>, q: &Query, ignored: bool) {
    for name in &q.ignore {
        c.set_object_enabled(name, !ignored).unwrap();
    }
}

#[test]
fn generated_panda_accepts_every_stacking_start_and_goal_and_plans_the_hard_queries() {
    let model = model();
    let fit = SphereFitOptions {
        target: SphereFitTarget::TotalSpheres(80),
        ..Default::default()
    };
    let (spheres, reports) = RobotSpheres::fit(model.geometry(), &fit).unwrap();
    assert!(spheres.sphere_count() <= 80);
    assert!(reports.iter().all(|r| r.vertex_misses == 0));
    let (scene, lower, upper, queries) = stacking();
    let options = SphereOptions {
        spheres: Some(spheres),
        ..Default::default()
    };
    let mut checker = model
        .checker::<SphereChecker>(scene.clone(), options)
        .unwrap();
    let mut exact = model
        .checker::<ParryChecker>(scene, Default::default())
        .unwrap();
    for q in &queries {
        set_ignored(&mut checker, q, true);
        set_ignored(&mut exact, q, true);
        for (what, state) in [("start", &q.start), ("goal", &q.goal)] {
            assert!(
                exact.is_free(state),
                "{} {what}: the meshes collide",
                q.name
            );
            assert!(
                checker.is_free(state),
                "{} {what}: the spheres collide",
                q.name
            );
        }
        set_ignored(&mut checker, q, false);
        set_ignored(&mut exact, q, false);
    }
    let space = JointSpace::new(lower, upper).unwrap();
    let motion = DiscreteMotionValidator::new(1.0 / 32.0).unwrap();
    let hard: Vec<&Query> = queries.iter().filter(|q| q.hard).collect();
    assert!(!hard.is_empty());
    for q in hard {
        set_ignored(&mut checker, q, true);
        set_ignored(&mut exact, q, true);
        let problem = Problem::new(space.clone(), q.start.clone(), q.goal.clone()).unwrap();
        let mut planner = RrtConnect::default().with_motion_validator(motion.clone());
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let path = planner
            .solve(
                &problem,
                &mut checker,
                &mut rng,
                &mut Termination::iterations(200_000),
            )
            .unwrap_or_else(|e| panic!("{}: {e}", q.name));
        assert_eq!(
            (path.first(), path.last()),
            (Some(&q.start[..]), Some(&q.goal[..]))
        );
        for (a, b) in path.segments() {
            let len = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt();
            let states = (len / 0.005).ceil() as usize;
            assert!(
                exact.edge_is_free(a, b, states),
                "{}: an edge the meshes hit",
                q.name
            );
        }
        set_ignored(&mut checker, q, false);
        set_ignored(&mut exact, q, false);
    }
}
