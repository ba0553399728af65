//! Velocity IK: the constrained rows are met, null-space steps leave the tool still, and the
//! secondary tasks do what they say.

use nalgebra::{DVector, Matrix6xX, Vector3, Vector6};
use proptest::prelude::*;
use reach_ik::{
    IkError, JointCentring, ManipulabilityGradient, ReferenceConfiguration, SecondaryTask,
    VelocityIk, VelocityMethod, VelocityTarget,
};
use reach_kinematics::{Chain, robots};

fn in_limits(chain: &Chain) -> impl Strategy<Value = Vec<f64>> {
    let ranges: Vec<_> = chain
        .lower_limits()
        .iter()
        .zip(chain.upper_limits())
        .map(|(lo, hi)| *lo..*hi)
        .collect();
    ranges
}

fn jacobian(chain: &Chain, q: &[f64]) -> Matrix6xX<f64> {
    chain.jacobian(q, &mut chain.new_data()).unwrap()
}

fn twist(chain: &Chain, q: &[f64], dq: &[f64]) -> Vector6<f64> {
    let v = jacobian(chain, q) * DVector::from_column_slice(dq);
    Vector6::from_iterator(v.iter().copied())
}

// Keep away from singular configurations, where J+ is exact only in the least-squares sense.
fn well_conditioned(chain: &Chain, q: &[f64]) -> bool {
    let svd = jacobian(chain, q).svd(false, false);
    svd.singular_values.min() > 0.05
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn pseudo_inverse_meets_the_constrained_rows(
        q in in_limits(&robots::panda()),
        v in proptest::array::uniform6(-1.0..1.0f64),
        mask in proptest::array::uniform6(any::<bool>()),
    ) {
        let chain = robots::panda();
        prop_assume!(well_conditioned(&chain, &q));
        let components: [Option<f64>; 6] = std::array::from_fn(|i| mask[i].then_some(v[i]));
        let target = VelocityTarget::from_components(components);
        let mut ik = VelocityIk::new(chain.clone());
        let mut dq = vec![0.0; 7];
        ik.solve(&q, &target, VelocityMethod::PseudoInverse, &mut dq).unwrap();
        let achieved = twist(&chain, &q, &dq);
        for i in 0..6 {
            if mask[i] {
                prop_assert!((achieved[i] - v[i]).abs() < 1e-9, "row {i}: {} vs {}", achieved[i], v[i]);
            }
        }
    }

    #[test]
    fn null_space_step_leaves_the_tool_still(
        q in in_limits(&robots::panda()),
        b in proptest::collection::vec(-2.0..2.0f64, 7),
        v in proptest::array::uniform6(-1.0..1.0f64),
    ) {
        let chain = robots::panda();
        prop_assume!(well_conditioned(&chain, &q));
        let mut ik = VelocityIk::new(chain.clone());
        let target = VelocityTarget::new(Vector3::new(v[0], v[1], v[2]), Vector3::new(v[3], v[4], v[5]));
        let (mut plain, mut with_task) = (vec![0.0; 7], vec![0.0; 7]);
        ik.solve(&q, &target, VelocityMethod::PseudoInverse, &mut plain).unwrap();
        let mut task = |_: &[f64], out: &mut [f64]| out.copy_from_slice(&b);
        ik.solve_with_task(&q, &target, VelocityMethod::PseudoInverse, &mut task, &mut with_task).unwrap();
        // (I - J+ J) b is the difference of the two solutions.
        let projected: Vec<f64> = with_task.iter().zip(&plain).map(|(a, p)| a - p).collect();
        prop_assert!(twist(&chain, &q, &projected).norm() < 1e-9);
        prop_assert!((twist(&chain, &q, &with_task) - Vector6::from_row_slice(&v)).norm() < 1e-9);
    }
}

#[test]
fn transpose_is_j_transpose_v_on_the_constrained_rows() {
    let chain = robots::panda();
    let q = robots::PANDA_NEUTRAL;
    let target = VelocityTarget::from_nan([0.1, f64::NAN, -0.2, 0.3, f64::NAN, f64::NAN]);
    let mut dq = [0.0; 7];
    VelocityIk::new(chain.clone())
        .solve(&q, &target, VelocityMethod::Transpose, &mut dq)
        .unwrap();
    let j = jacobian(&chain, &q);
    let v = Vector6::new(0.1, 0.0, -0.2, 0.3, 0.0, 0.0);
    let expected = j.transpose() * v;
    assert!((DVector::from_column_slice(&dq) - expected).norm() < 1e-14);
    // A descent direction for the constrained error.
    assert!(twist(&chain, &q, &dq).dot(&v) > 0.0);
}

#[test]
fn damped_least_squares_stays_bounded_at_a_singularity() {
    let chain = robots::panda();
    let q = [0.0, 0.0, 0.0, -0.0698, 0.0, 0.5, 0.0]; // nearly stretched
    let target = VelocityTarget::linear(Vector3::new(0.0, 0.0, 1.0)); // further out
    let mut ik = VelocityIk::new(chain.clone());
    let (mut pinv, mut dls) = ([0.0; 7], [0.0; 7]);
    ik.solve(&q, &target, VelocityMethod::PseudoInverse, &mut pinv)
        .unwrap();
    ik.solve(
        &q,
        &target,
        VelocityMethod::DampedLeastSquares { damping: 0.1 },
        &mut dls,
    )
    .unwrap();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(norm(&dls) < norm(&pinv));
    assert!(norm(&dls) < 1.0 / 0.1);
}

#[test]
fn joint_centring_lowers_the_offset_of_eq_18() {
    let chain = robots::panda();
    let mut ik = VelocityIk::new(chain.clone());
    let mut q = vec![2.5, 1.2, -2.4, -2.8, 2.2, 3.2, -2.5];
    let offset_norm = |q: &[f64]| {
        let mut o = [0.0; 7];
        JointCentring::offset(&chain, q, &mut o);
        o.iter().map(|v| v * v).sum::<f64>()
    };
    let hold = VelocityTarget::from_nan([0.0; 6]);
    let start_pose = chain.forward_kinematics(&q, &mut chain.new_data()).unwrap();
    let before = offset_norm(&q);
    let mut dq = vec![0.0; 7];
    for _ in 0..50 {
        ik.solve_with_task(
            &q,
            &hold,
            VelocityMethod::PseudoInverse,
            &mut JointCentring::new(1.0),
            &mut dq,
        )
        .unwrap();
        for (v, d) in q.iter_mut().zip(&dq) {
            *v += 0.02 * d;
        }
    }
    assert!(
        offset_norm(&q) < 0.9 * before,
        "{} -> {}",
        before,
        offset_norm(&q)
    );
    // The tool drifted only by the integration error of the small steps.
    let end_pose = chain.forward_kinematics(&q, &mut chain.new_data()).unwrap();
    assert!((end_pose.translation.vector - start_pose.translation.vector).norm() < 5e-3);
}

#[test]
fn joint_centring_by_hand() {
    let chain = robots::panda();
    let mut q = chain.mid_limits();
    q[0] = 2.8973 / 2.0; // half-way to the upper limit: offset 0.5
    let mut b = [0.0; 7];
    JointCentring::new(2.0).joint_velocity(&chain, &q, &mut b);
    assert!((b[0] + 1.0).abs() < 1e-12);
    assert!(b[1..].iter().all(|v| v.abs() < 1e-12));
}

#[test]
fn reference_configuration_pulls_towards_the_reference() {
    let chain = robots::panda();
    let reference = robots::PANDA_NEUTRAL;
    let mut task = ReferenceConfiguration::new(&chain, &reference, 0.5).unwrap();
    let q = [0.5, 0.0, 0.0, -1.5, 0.0, 1.0, 0.0];
    let mut b = [0.0; 7];
    task.joint_velocity(&chain, &q, &mut b);
    for i in 0..7 {
        assert!((b[i] + 0.5 * (q[i] - reference[i])).abs() < 1e-15);
    }
}

#[test]
fn manipulability_gradient_climbs() {
    let chain = robots::panda();
    let mut task = ManipulabilityGradient::new(&chain, 1.0).unwrap();
    let mut q = vec![0.3, 0.2, -0.2, -0.4, 0.3, 0.8, 0.0];
    let w = |q: &[f64]| chain.manipulability(q, &mut chain.new_data()).unwrap();
    let before = w(&q);
    let mut b = vec![0.0; 7];
    for _ in 0..20 {
        task.joint_velocity(&chain, &q, &mut b);
        for (v, d) in q.iter_mut().zip(&b) {
            *v += 0.05 * d;
        }
    }
    assert!(w(&q) > before * 1.05, "{before} -> {}", w(&q));
}

#[test]
fn bad_velocity_inputs_are_typed_errors() {
    let chain = robots::panda();
    let mut ik = VelocityIk::new(chain.clone());
    let q = robots::PANDA_NEUTRAL;
    let mut dq = [0.0; 7];
    let inf = VelocityTarget::new(Vector3::new(f64::INFINITY, 0.0, 0.0), Vector3::zeros());
    let r = ik.solve(&q, &inf, VelocityMethod::PseudoInverse, &mut dq);
    assert!(matches!(r, Err(IkError::InvalidVelocity { .. })));
    let ok = VelocityTarget::linear(Vector3::x());
    let r = ik.solve(&[0.0; 6], &ok, VelocityMethod::PseudoInverse, &mut dq);
    assert!(matches!(r, Err(IkError::Kinematics(_))));
    let r = ik.solve(&q, &ok, VelocityMethod::PseudoInverse, &mut [0.0; 3]);
    assert!(matches!(r, Err(IkError::Kinematics(_))));
    let r = ik.solve(
        &q,
        &ok,
        VelocityMethod::DampedLeastSquares { damping: f64::NAN },
        &mut dq,
    );
    assert!(matches!(r, Err(IkError::InvalidOption { .. })));
    let mut nan_task = |_: &[f64], b: &mut [f64]| b.fill(f64::NAN);
    let r = ik.solve_with_task(
        &q,
        &ok,
        VelocityMethod::PseudoInverse,
        &mut nan_task,
        &mut dq,
    );
    assert!(matches!(r, Err(IkError::InvalidVelocity { .. })));
    assert!(matches!(
        ReferenceConfiguration::new(&chain, &[0.0; 7], f64::INFINITY),
        Err(IkError::InvalidOption { .. })
    ));
}
