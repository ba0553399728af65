//! Every bad input is a typed error, never a panic; an unreachable target is `NotConverged`
//! with the closest residual, inside the budget.

use nalgebra::{
    Isometry3, IsometryMatrix3, Matrix3, Quaternion, Rotation3, Translation3, UnitQuaternion,
    Vector3,
};
use reach_ik::{
    CartesianOptions, GradientDescent, GradientDescentOptions, IkError, IkSolver,
    LevenbergMarquardt, LmOptions, PandaIk, PandaIkOptions, PandaSolver, RestartOptions, Restarts,
    Tolerance, cartesian_path, target_from_matrix,
};
use reach_kinematics::{KinematicsError, robots};
use std::sync::Arc;
use std::time::{Duration, Instant};

fn solvers() -> Vec<Box<dyn IkSolver>> {
    let chain = Arc::new(robots::panda());
    vec![
        Box::new(LevenbergMarquardt::new(chain.clone())),
        Box::new(GradientDescent::new(chain.clone())),
        Box::new(PandaIk::new(chain.clone()).unwrap()),
        Box::new(PandaSolver::new(chain.clone()).unwrap()),
        Box::new(Restarts::new(LevenbergMarquardt::new(chain), RestartOptions::default()).unwrap()),
    ]
}

fn reachable() -> Isometry3<f64> {
    let chain = robots::panda();
    chain
        .forward_kinematics(&robots::PANDA_NEUTRAL, &mut chain.new_data())
        .unwrap()
}

#[test]
fn non_finite_targets_are_invalid_targets() {
    let mid = robots::panda().mid_limits();
    let mut nan = reachable();
    nan.translation.vector.x = f64::NAN;
    let mut inf = reachable();
    inf.translation.vector.z = f64::INFINITY;
    let bad_rotation = Isometry3::from_parts(
        Translation3::new(0.3, 0.0, 0.5),
        UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0)),
    );
    for mut solver in solvers() {
        for target in [nan, inf, bad_rotation] {
            let mut q = [0.0; 7];
            let r = solver.solve(&target, &mid, &mut q);
            assert!(matches!(r, Err(IkError::InvalidTarget { .. })), "{r:?}");
        }
    }
}

#[test]
fn non_rotations_are_invalid_targets() {
    let mid = robots::panda().mid_limits();
    // A quaternion of norm 2 is no rotation.
    let scaled = Isometry3::from_parts(
        Translation3::new(0.3, 0.0, 0.5),
        UnitQuaternion::new_unchecked(Quaternion::new(2.0, 0.0, 0.0, 0.0)),
    );
    for mut solver in solvers() {
        let r = solver.solve(&scaled, &mid, &mut [0.0; 7]);
        assert!(matches!(r, Err(IkError::InvalidTarget { .. })), "{r:?}");
    }
    // A sheared or mirrored matrix is not either.
    let sheared = Matrix3::new(1.0, 0.2, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    let mirrored = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    for m in [sheared, mirrored] {
        let pose = IsometryMatrix3::from_parts(
            Translation3::identity(),
            Rotation3::from_matrix_unchecked(m),
        );
        assert!(matches!(
            target_from_matrix(&pose),
            Err(IkError::InvalidTarget { .. })
        ));
    }
    let fine = IsometryMatrix3::from_parts(
        Translation3::new(1.0, 2.0, 3.0),
        Rotation3::from_euler_angles(0.1, 0.2, 0.3),
    );
    let back = target_from_matrix(&fine).unwrap();
    assert!((back.to_homogeneous() - fine.to_homogeneous()).amax() < 1e-12);
}

#[test]
fn bad_seeds_are_invalid_seeds() {
    let target = reachable();
    let mut out_of_limits = robots::panda().mid_limits();
    out_of_limits[3] = 0.5; // joint 4's upper limit is -0.0698
    let mut nan = robots::panda().mid_limits();
    nan[2] = f64::NAN;
    for mut solver in solvers() {
        let mut q = [0.0; 7];
        let r = solver.solve(&target, &[0.0; 6], &mut q);
        assert!(
            matches!(
                r,
                Err(IkError::InvalidSeed {
                    source: KinematicsError::WrongLength { .. }
                })
            ),
            "{r:?}"
        );
        let r = solver.solve(&target, &out_of_limits, &mut q);
        assert!(
            matches!(
                r,
                Err(IkError::InvalidSeed {
                    source: KinematicsError::OutOfLimits { index: 3, .. }
                })
            ),
            "{r:?}"
        );
        let r = solver.solve(&target, &nan, &mut q);
        assert!(
            matches!(
                r,
                Err(IkError::InvalidSeed {
                    source: KinematicsError::NonFiniteJoint { index: 2, .. }
                })
            ),
            "{r:?}"
        );
        // An output buffer of the wrong length.
        let r = solver.solve(&target, &robots::panda().mid_limits(), &mut [0.0; 8]);
        assert!(
            matches!(
                r,
                Err(IkError::Kinematics(KinematicsError::WrongLength { .. }))
            ),
            "{r:?}"
        );
    }
}

#[test]
fn zero_budgets_are_zero_budget_errors() {
    let chain = Arc::new(robots::panda());
    let zero =
        |r: Result<(), IkError>| assert!(matches!(r, Err(IkError::ZeroBudget { .. })), "{r:?}");
    zero(
        LevenbergMarquardt::with_options(
            chain.clone(),
            LmOptions {
                max_iterations: 0,
                ..Default::default()
            },
        )
        .map(drop),
    );
    zero(
        GradientDescent::with_options(
            chain.clone(),
            GradientDescentOptions {
                max_iterations: 0,
                ..Default::default()
            },
        )
        .map(drop),
    );
    zero(
        PandaIk::with_options(
            chain.clone(),
            PandaIkOptions {
                q7_step: 0.0,
                ..Default::default()
            },
        )
        .map(drop),
    );
    let lm = LevenbergMarquardt::new(chain.clone());
    for options in [
        RestartOptions {
            max_attempts: 0,
            ..Default::default()
        },
        RestartOptions {
            max_iterations: 0,
            ..Default::default()
        },
        RestartOptions {
            time_budget: Some(Duration::ZERO),
            ..Default::default()
        },
    ] {
        zero(Restarts::new(lm.clone(), options).map(drop));
    }
    let mut lm = LevenbergMarquardt::new(chain.clone());
    let options = CartesianOptions {
        max_step: 0.0,
        ..Default::default()
    };
    zero(cartesian_path(&mut lm, &robots::PANDA_NEUTRAL, &reachable(), &options).map(drop));
}

#[test]
fn invalid_options_and_limits_are_rejected() {
    let chain = Arc::new(robots::panda());
    let bad_tolerance = Tolerance {
        position: -1.0,
        angle: 1e-5,
    };
    let r = LevenbergMarquardt::with_options(
        chain.clone(),
        LmOptions {
            tolerance: bad_tolerance,
            ..Default::default()
        },
    );
    assert!(matches!(
        r,
        Err(IkError::InvalidOption {
            name: "tolerance.position",
            ..
        })
    ));
    let r = LevenbergMarquardt::with_options(
        chain.clone(),
        LmOptions {
            damping: f64::NAN,
            ..Default::default()
        },
    );
    assert!(matches!(
        r,
        Err(IkError::InvalidOption {
            name: "damping",
            ..
        })
    ));
    let mut lm = LevenbergMarquardt::new(chain.clone());
    let r = lm.set_limits(chain.upper_limits(), chain.lower_limits());
    assert!(matches!(
        r,
        Err(IkError::InvalidOption { name: "limits", .. })
    ));
    let r = lm.set_limits(&[0.0; 3], &[1.0; 3]);
    assert!(matches!(
        r,
        Err(IkError::InvalidOption { name: "limits", .. })
    ));
}

#[test]
fn unreachable_targets_end_not_converged_with_the_closest_residual() {
    let chain = Arc::new(robots::panda());
    // 1.5 m from the shoulder: beyond the arm's reach of about 1.1 m.
    let far = Isometry3::translation(1.5, 0.0, 0.333);
    let budget = Duration::from_millis(20);
    let options = RestartOptions {
        time_budget: Some(budget),
        ..Default::default()
    };
    let mut solvers: Vec<Box<dyn IkSolver>> = vec![
        Box::new(
            PandaSolver::with_options(
                chain.clone(),
                reach_ik::PandaSolverOptions {
                    restarts: options,
                    ..Default::default()
                },
            )
            .unwrap(),
        ),
        Box::new(Restarts::new(LevenbergMarquardt::new(chain.clone()), options).unwrap()),
    ];
    for solver in solvers.iter_mut() {
        let mut q = [0.0; 7];
        let t0 = Instant::now();
        let r = solver.solve(&far, &chain.mid_limits(), &mut q);
        // Generous slack for a loaded machine; the point is that it stops.
        assert!(t0.elapsed() < budget * 50);
        let Err(IkError::NotConverged {
            position_error,
            iterations,
            ..
        }) = r
        else {
            panic!("{r:?}");
        };
        assert!(iterations > 0);
        // No configuration gets within 1.5 m minus the sum of the link lengths, and the
        // best is much closer than the seed was.
        assert!(position_error > 1.5 - 1.1, "{position_error}");
        let at_seed = chain
            .forward_kinematics(&chain.mid_limits(), &mut chain.new_data())
            .unwrap();
        let (seed_distance, _) = reach_ik::distance_and_angle(&at_seed, &far);
        assert!(
            position_error < 0.8 * seed_distance,
            "{position_error} vs {seed_distance}"
        );
        // q holds the best configuration, within the limits, with that residual.
        assert!(chain.within_limits(&q));
        let reached = chain.forward_kinematics(&q, &mut chain.new_data()).unwrap();
        let (d, _) = reach_ik::distance_and_angle(&reached, &far);
        assert!((d - position_error).abs() < 1e-9);
    }
}

#[test]
fn path_failures_are_typed() {
    let chain = Arc::new(robots::panda());
    let mut lm = LevenbergMarquardt::new(chain.clone());
    let start = robots::PANDA_NEUTRAL;
    let far = Isometry3::translation(2.0, 0.0, 0.5);
    let r = cartesian_path(&mut lm, &start, &far, &CartesianOptions::default());
    assert!(matches!(r, Err(IkError::PathStep { .. })), "{r:?}");
    let r = cartesian_path(
        &mut lm,
        &[9.0; 7],
        &reachable(),
        &CartesianOptions::default(),
    );
    assert!(matches!(r, Err(IkError::InvalidSeed { .. })), "{r:?}");
}

proptest::proptest! {
    /// The closed-form conversion returns the matrix it was given, at any rotation (half turns,
    /// where a quaternion's largest component switches, included) and for a matrix off
    /// orthonormal by less than the tolerance.
    #[test]
    fn matrix_targets_round_trip(
        axis in proptest::array::uniform3(-1.0f64..1.0),
        angle in -std::f64::consts::PI..=std::f64::consts::PI,
        half_turn in proptest::bool::ANY,
        skew in -4e-7f64..4e-7,
    ) {
        let axis = Vector3::from(axis);
        proptest::prop_assume!(axis.norm() > 1e-3);
        let angle = if half_turn { std::f64::consts::PI } else { angle };
        let r = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        let mut m = *r.matrix();
        m[(0, 1)] += skew;
        let pose = IsometryMatrix3::from_parts(
            Translation3::new(0.1, -0.2, 0.3),
            Rotation3::from_matrix_unchecked(m),
        );
        let back = target_from_matrix(&pose).unwrap();
        let err = (back.to_homogeneous() - pose.to_homogeneous()).amax();
        proptest::prop_assert!(err < 1e-6, "{err:e}");
        let exact = (back.rotation.to_rotation_matrix().matrix() - r.matrix()).amax();
        proptest::prop_assert!(exact < 1e-6, "{exact:e}");
    }
}
