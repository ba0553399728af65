//! The shared stacking queries (`tests/data/stacking_queries.json`) in the built-in stacking
//! scene, as joint goals and as tool-pose goals (their goal configurations' tool poses),
//! for the pose-goal and batch tests and the `pose_goals` example.
#![allow(dead_code, unreachable_pub)]

use reach_collision::nalgebra::Isometry3;
use reach_collision::{
    ParryChecker, RobotChecker, SphereChecker, SphereOptions, panda, stacking_scene,
};
use reach_kinematics::robots::{self, PANDA_LOWER, PANDA_UPPER};
use reach_planning::{JointSpace, StateValidityChecker};

/// Padding of the planners' sphere model (m), as in `panda_worlds.rs`.
pub const PADDING: f64 = 0.005;

/// One query.
#[derive(Debug, Clone)]
pub struct Query {
    pub name: String,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub ignore: Vec<String>,
    pub hard: bool,
}

impl Query {
    /// The goal configuration's tool pose (the Panda's TCP), the pose-goal twin's target.
    pub fn goal_pose(&self) -> Isometry3<f64> {
        let chain = robots::panda();
        chain
            .forward_kinematics(&self.goal, &mut chain.new_data())
            .unwrap()
    }

    /// The padded sphere checker of the planners, with the query's ignored objects off.
    pub fn spheres(&self) -> RobotChecker<SphereChecker> {
        let g = panda::geometry(&Default::default()).unwrap();
        let options = SphereOptions {
            padding: PADDING,
            ..Default::default()
        };
        let mut c = RobotChecker::new(robots::panda(), g, stacking_scene(), options).unwrap();
        for name in &self.ignore {
            c.set_object_enabled(name, false).unwrap();
        }
        c
    }

    /// The exact checker of the re-checks (unpadded parry shapes).
    pub fn parry(&self) -> RobotChecker<ParryChecker> {
        let g = panda::geometry(&Default::default()).unwrap();
        let mut c =
            RobotChecker::new(robots::panda(), g, stacking_scene(), Default::default()).unwrap();
        for name in &self.ignore {
            c.set_object_enabled(name, false).unwrap();
        }
        c
    }
}

/// Every query of the file.
pub fn queries() -> Vec<Query> {
    let d: serde_json::Value =
        serde_json::from_str(include_str!("../data/stacking_queries.json")).unwrap();
    let v = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    d["queries"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| Query {
            name: q["name"].as_str().unwrap().to_owned(),
            start: v(&q["start"]),
            goal: v(&q["goal"]),
            ignore: q["ignore_objects"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s.as_str().unwrap().to_owned())
                .collect(),
            hard: q["hard"].as_bool().unwrap_or(false),
        })
        .collect()
}

pub fn panda_space() -> JointSpace {
    JointSpace::new(PANDA_LOWER.to_vec(), PANDA_UPPER.to_vec()).unwrap()
}

/// The sphere checker as a validity checker whose edges go to the SIMD batch.
pub struct Batch(pub RobotChecker<SphereChecker>);

impl StateValidityChecker for Batch {
    fn is_valid(&mut self, q: &[f64]) -> bool {
        self.0.is_free(q)
    }

    fn is_segment_valid(&mut self, from: &[f64], to: &[f64], n: usize, _: &mut [f64]) -> bool {
        self.0.edge_is_free(from, to, n)
    }
}
