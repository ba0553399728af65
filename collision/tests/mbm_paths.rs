//! MotionBenchMaker problems (a bookshelf, a tilted box, the cage) planned by RRT-Connect with
//! the sphere model of the MBM Panda, edges at VAMP's 32 states per radian, within VAMP's
//! joint limits: every returned path starts and ends at the problem's states and holds when
//! re-checked at 0.005 rad by parry on the exact primitives.
#![cfg(feature = "planning")]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_collision::{ParryChecker, RobotChecker, Scene, SphereChecker, panda};
use reach_kinematics::robots;
use reach_planning::{
    DiscreteMotionValidator, JointSpace, LineBias, Planner, Problem, RrtConnect, RrtConnectOptions,
    Termination,
};

const RECHECK: f64 = 0.005;

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    serde_json::from_value(v.clone()).expect("an array of numbers")
}

#[test]
fn mbm_paths_hold_when_rechecked_densely_by_parry() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mbm");
    for name in ["bookshelf_small_002", "box_001", "cage_001"] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let scene = Scene::from_json_str(&v["scene"].to_string()).unwrap();
        let geometry = panda::mbm_geometry().unwrap();
        let mut spheres: RobotChecker<SphereChecker> = RobotChecker::new(
            robots::panda(),
            geometry.clone(),
            scene.clone(),
            Default::default(),
        )
        .unwrap();
        let mut exact: RobotChecker<ParryChecker> =
            RobotChecker::new(robots::panda(), geometry, scene, Default::default()).unwrap();
        let limits = &v["joint_limits"];
        let space = JointSpace::new(
            numbers(&limits["vamp_lower"]),
            numbers(&limits["vamp_upper"]),
        )
        .unwrap();
        let query = &v["queries"][0];
        let (start, goal) = (numbers(&query["start"]), numbers(&query["goal"]));
        let problem = Problem::new(space, start.clone(), goal.clone()).unwrap();
        // The benchmark's planner: steps of at most 1 rad (VAMP's range), samples near
        // the start-goal line.
        let options = RrtConnectOptions {
            range: Some(1.0),
            line_bias: Some(LineBias::default()),
            ..Default::default()
        };
        let mut planner = RrtConnect::new(options)
            .unwrap()
            .with_motion_validator(DiscreteMotionValidator::new(1.0 / 32.0).unwrap());
        for seed in 0..3 {
            let path = planner
                .solve(
                    &problem,
                    &mut spheres,
                    &mut ChaCha8Rng::seed_from_u64(seed),
                    &mut Termination::iterations(100_000),
                )
                .unwrap_or_else(|e| panic!("{name} seed {seed}: {e}"));
            assert_eq!(path.first(), Some(&start[..]), "{name}");
            assert_eq!(path.last(), Some(&goal[..]), "{name}");
            let fine = path.resample(RECHECK).unwrap();
            let bad = fine.waypoints().filter(|q| !exact.is_free(q)).count();
            assert_eq!(
                bad,
                0,
                "{name} seed {seed}: {bad} of {} states collide",
                fine.len()
            );
        }
    }
}
