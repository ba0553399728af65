//! Forward kinematics and Jacobians at huge finite joint values (issue 13): the quadrant
//! reduction of the fast sine once overflowed an integer there, a panic in debug builds (the
//! test profile keeps overflow checks on). Such values get libm's exact reduction instead.

use reach_kinematics::nalgebra::{Isometry3, Vector3};
use reach_kinematics::{Chain, JointSpec, robots};

/// A chain of continuous joints, so any finite value is in range.
fn wheels() -> Chain {
    let mut builder = Chain::builder();
    for (i, axis) in [Vector3::z(), Vector3::y(), Vector3::x()]
        .into_iter()
        .enumerate()
    {
        let origin = Isometry3::translation(0.1 * i as f64, 0.0, 0.2);
        builder = builder.joint(JointSpec::continuous(&format!("j{i}"), origin, axis));
    }
    builder
        .tool(Isometry3::translation(0.3, 0.0, 0.0))
        .build()
        .unwrap()
}

#[test]
fn fk_at_huge_values_equals_fk_at_the_libm_reduced_angle() {
    let chain = wheels();
    let mut data = chain.new_data();
    for huge in [1e300, -1e300, f64::MAX, 1e19, -9.3e18, 1e6] {
        let q = [huge, 0.25, huge * 0.5];
        let tool = chain.forward_kinematics(&q, &mut data).unwrap();
        // The same angles as libm reduces them (sin and cos of q), given in [-pi, pi].
        let reduced: Vec<f64> = q.iter().map(|v| v.sin().atan2(v.cos())).collect();
        let expected = chain.forward_kinematics(&reduced, &mut data).unwrap();
        let err = (tool.to_homogeneous() - expected.to_homogeneous())
            .abs()
            .max();
        assert!(err < 1e-12, "{huge:e}: {err:e}");
    }
}

#[test]
fn jacobian_at_huge_values_is_finite_and_matches_the_reduced_angle() {
    let chain = robots::panda();
    let mut data = chain.new_data();
    let q = [1e300, -0.5, 1e300, -1.5, -1e300, 1.0, 1e300];
    let j = chain.jacobian(&q, &mut data).unwrap();
    assert!(j.iter().all(|v| v.is_finite()));
    let reduced: Vec<f64> = q.iter().map(|v| v.sin().atan2(v.cos())).collect();
    let expected = chain.jacobian(&reduced, &mut data).unwrap();
    assert!((j - expected).abs().max() < 1e-12);
}
