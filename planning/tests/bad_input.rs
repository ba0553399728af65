//! Bad input is a typed error, never a panic.

mod common;

use common::*;
use reach_kinematics::robots::PANDA_NEUTRAL;
use reach_planning::{
    BiRrt, BiRrtOptions, DiscreteMotionValidator, GoalTolerance, Hybrid, HybridOptions, JointSpace,
    Path, PlanError, PotentialField, PotentialFieldOptions, Problem, Rrt, RrtConnect,
    RrtConnectOptions, RrtOptions, Simplifier, Trajectory,
};

#[test]
fn spaces_reject_bad_bounds_and_weights() {
    assert!(matches!(
        JointSpace::new(vec![], vec![]),
        Err(PlanError::WrongLength { .. })
    ));
    assert!(matches!(
        JointSpace::new(vec![0.0; 2], vec![1.0; 3]),
        Err(PlanError::WrongLength {
            what: "upper bounds",
            expected: 2,
            got: 3
        })
    ));
    assert_eq!(
        JointSpace::new(vec![0.0, 2.0], vec![1.0, 1.0]),
        Err(PlanError::InvertedBounds {
            joint: 1,
            lower: 2.0,
            upper: 1.0
        })
    );
    assert!(matches!(
        JointSpace::new(vec![f64::NEG_INFINITY], vec![1.0]),
        Err(PlanError::NonFinite {
            what: "lower bounds",
            index: 0
        })
    ));
    let space = JointSpace::new(vec![0.0; 2], vec![1.0; 2]).unwrap();
    assert!(space.clone().with_weights(vec![1.0]).is_err());
    assert!(space.clone().with_weights(vec![1.0, 0.0]).is_err());
    assert!(space.with_weights(vec![1.0, f64::NAN]).is_err());
    // A locked joint is fine.
    assert!(JointSpace::new(vec![0.5], vec![0.5]).is_ok());
}

#[test]
fn problems_reject_bad_states() {
    let space = panda_space();
    let ok = PANDA_NEUTRAL.to_vec();
    let short = vec![0.0; 6];
    assert!(matches!(
        Problem::new(space.clone(), short.clone(), ok.clone()),
        Err(PlanError::WrongLength {
            what: "start",
            expected: 7,
            got: 6
        })
    ));
    assert!(matches!(
        Problem::new(space.clone(), ok.clone(), short),
        Err(PlanError::WrongLength {
            what: "goal",
            expected: 7,
            got: 6
        })
    ));
    let mut nan = ok.clone();
    nan[2] = f64::NAN;
    assert!(matches!(
        Problem::new(space.clone(), nan, ok.clone()),
        Err(PlanError::NonFinite {
            what: "start",
            index: 2
        })
    ));
    let mut outside = ok.clone();
    outside[3] = 0.0; // joint 4's upper limit is -0.0698
    assert!(matches!(
        Problem::new(space.clone(), ok.clone(), outside.clone()),
        Err(PlanError::OutOfBounds {
            what: "goal",
            joint: 3,
            ..
        })
    ));
    assert!(matches!(
        Problem::with_region(
            space,
            outside,
            Box::new(GoalTolerance::new(ok, 0.1).unwrap())
        ),
        Err(PlanError::OutOfBounds {
            what: "start",
            joint: 3,
            ..
        })
    ));
    assert!(GoalTolerance::new(vec![f64::NAN], 0.1).is_err());
    assert!(GoalTolerance::new(vec![0.0], f64::NAN).is_err());
}

#[test]
fn an_unreachable_goal_region_is_an_invalid_goal() {
    let space = JointSpace::new(vec![0.0; 2], vec![1.0; 2]).unwrap();
    // The region lies outside the bounds: no sample is ever accepted.
    let region = GoalTolerance::new(vec![5.0, 5.0], 0.1).unwrap();
    let problem = Problem::with_region(space, vec![0.5; 2], Box::new(region)).unwrap();
    let mut free = |_: &[f64]| true;
    for mut planner in tree_planners() {
        let r = planner.solve(&problem, &mut free, &mut rng(0), &mut budget());
        assert_eq!(r, Err(PlanError::InvalidGoal), "{}", planner.name());
    }
}

#[test]
fn options_are_checked_when_planners_are_built() {
    assert!(
        Rrt::new(RrtOptions {
            goal_bias: -0.1,
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        Rrt::new(RrtOptions {
            goal_bias: f64::NAN,
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        Rrt::new(RrtOptions {
            step_size: Some(0.0),
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        BiRrt::new(BiRrtOptions {
            step_size: Some(f64::INFINITY),
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        RrtConnect::new(RrtConnectOptions {
            range: Some(-1.0),
            ..Default::default()
        })
        .is_err()
    );
    for (probability, spread) in [
        (1.5, 1.0),
        (-0.1, 1.0),
        (f64::NAN, 1.0),
        (0.5, -1.0),
        (0.5, f64::INFINITY),
        (0.5, f64::NAN),
    ] {
        let r = RrtConnect::new(RrtConnectOptions {
            line_bias: Some(reach_planning::LineBias {
                probability,
                spread,
            }),
            ..Default::default()
        });
        let name = match r {
            Err(PlanError::InvalidParameter { name, .. }) => name,
            other => panic!("({probability}, {spread}): {other:?}"),
        };
        let expected = if (0.0..=1.0).contains(&probability) {
            "line_bias.spread"
        } else {
            "line_bias.probability"
        };
        assert_eq!(name, expected);
    }
    assert!(
        Hybrid::new(HybridOptions {
            end_fraction: 0.0,
            ..Default::default()
        })
        .is_err()
    );
    let connect = RrtConnectOptions {
        range: Some(f64::NAN),
        ..Default::default()
    };
    assert!(
        Hybrid::new(HybridOptions {
            connect,
            ..Default::default()
        })
        .is_err()
    );
    for bad in [
        PotentialFieldOptions {
            repulsive_gain: 0.0,
            ..Default::default()
        },
        PotentialFieldOptions {
            influence: f64::NAN,
            ..Default::default()
        },
        PotentialFieldOptions {
            gradient_delta: -1.0,
            ..Default::default()
        },
        PotentialFieldOptions {
            connect_radius: 0.0,
            ..Default::default()
        },
        PotentialFieldOptions {
            attractive_gain: f64::INFINITY,
            ..Default::default()
        },
    ] {
        assert!(
            PotentialField::new(bad, |_: &[f64]| 1.0).is_err(),
            "{bad:?}"
        );
    }
    assert!(DiscreteMotionValidator::new(f64::NAN).is_err());
    assert!(DiscreteMotionValidator::new(-0.1).is_err());
}

#[test]
fn paths_and_trajectories_reject_bad_input() {
    assert!(Path::from_waypoints::<Vec<f64>>(&[]).is_err());
    assert!(Path::from_waypoints(&[vec![0.0, f64::NAN]]).is_err());
    assert!(Path::from_flat(0, vec![]).is_err());
    assert!(Path::from_flat(3, vec![0.0; 4]).is_err());
    let path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 1.0]]).unwrap();
    assert!(path.resample(0.0).is_err());
    assert!(path.resample(f64::NAN).is_err());
    assert!(matches!(
        path.check_in(&panda_space()),
        Err(PlanError::WrongLength {
            expected: 7,
            got: 2,
            ..
        })
    ));
    assert!(matches!(
        Trajectory::new(&Path::new(2), &[1.0; 2], &[1.0; 2]),
        Err(PlanError::WrongLength { .. })
    ));
    assert!(matches!(
        Trajectory::new(&path, &[1.0; 3], &[1.0; 2]),
        Err(PlanError::WrongLength { .. })
    ));
    assert!(matches!(
        Trajectory::new(&path, &[1.0; 2], &[1.0, f64::NAN]),
        Err(PlanError::InvalidParameter {
            name: "max_acceleration",
            ..
        })
    ));
    assert!(Trajectory::new(&path, &[-1.0; 2], &[1.0; 2]).is_err());
}

#[test]
fn hot_path_methods_do_not_panic_on_mismatched_slices() {
    let space = panda_space();
    let mut out = [0.0; 3];
    space.interpolate(&[0.0; 7], &[1.0; 2], 0.5, &mut out);
    assert_eq!(out, [0.5, 0.5, 0.0]);
    assert!(space.distance(&[0.0; 7], &[1.0; 1]).is_finite());
    let mut q = [f64::NAN; 7];
    space.clamp(&mut q);
    assert!(space.contains(&q));
    // A too-short scratch buffer makes the default batch check answer "invalid".
    let mut free = |_: &[f64]| true;
    let checker: &mut dyn reach_planning::StateValidityChecker = &mut free;
    assert!(!checker.is_segment_valid(&[0.0; 3], &[1.0; 3], 4, &mut [0.0; 2]));
    let traj = Trajectory::new(
        &Path::from_waypoints(&[[0.0, 0.0], [1.0, 1.0]]).unwrap(),
        &[1.0; 2],
        &[1.0; 2],
    )
    .unwrap();
    let (mut p, mut v, mut a) = ([0.0; 1], [0.0; 5], [0.0; 0]);
    traj.sample_into(f64::NAN, &mut p, &mut v, &mut a);
    traj.sample_into(f64::INFINITY, &mut p, &mut v, &mut a);
    assert_eq!(p, [1.0]);
    // Simplifying a path of another dimension than the space is harmless.
    let mut short = Path::from_waypoints(&[[0.0], [0.5], [1.0]]).unwrap();
    let mut motion = DiscreteMotionValidator::default();
    Simplifier::new().reduce_vertices(&mut short, &space, &mut free, &mut motion);
    assert_eq!(short.first(), Some(&[0.0][..]));
}
