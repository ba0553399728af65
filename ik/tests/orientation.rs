//! Orientation and pose errors against hand-computed cases, including angles near pi.

use nalgebra::{Isometry3, Matrix3, Rotation3, Unit, Vector3};
use reach_ik::{
    displacement_and_axis, distance_and_angle, pose_error, rotation_angle, rotation_error,
    rotation_vector, skew_axis,
};
use std::f64::consts::{FRAC_PI_2, PI};

fn rot(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).into_inner()
}

#[test]
fn quarter_turn_about_z_by_hand() {
    // Rz(pi/2) = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]: skew part (0, 0, 1), trace 1.
    let r = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    assert_eq!(skew_axis(&r), Vector3::new(0.0, 0.0, 1.0));
    assert!((rotation_angle(&r) - FRAC_PI_2).abs() < 1e-15);
    assert!((rotation_vector(&r) - Vector3::new(0.0, 0.0, FRAC_PI_2)).norm() < 1e-15);
}

#[test]
fn half_turn_about_x_by_hand() {
    // Rx(pi) = diag(1, -1, -1): no skew part at all, the axis comes from the symmetric part.
    let r = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    assert_eq!(skew_axis(&r), Vector3::zeros());
    assert!((rotation_angle(&r) - PI).abs() < 1e-15);
    let v = rotation_vector(&r);
    assert!((v.x.abs() - PI).abs() < 1e-15 && v.y == 0.0 && v.z == 0.0);
}

#[test]
fn half_turn_about_a_diagonal_axis() {
    // R = 2 a a^T - I for a = (1, 1, 0)/sqrt 2: [[0, 1, 0], [1, 0, 0], [0, 0, -1]].
    let r = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
    let v = rotation_vector(&r);
    let expected = Vector3::new(1.0, 1.0, 0.0).normalize() * PI;
    assert!((v - expected).norm() < 1e-15 || (v + expected).norm() < 1e-15);
}

#[test]
fn angles_just_below_pi_keep_their_digits_and_sign() {
    let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
    for gap in [1e-4, 1e-7, 1e-10, 1e-13] {
        let r = rot(axis, PI - gap);
        assert!((rotation_angle(&r) - (PI - gap)).abs() < 1e-14, "gap {gap}");
        // Just below pi the sign of the axis matters: -axis would be a turn of pi + gap.
        let v = rotation_vector(&r);
        assert!((v - axis * (PI - gap)).norm() < 1e-10, "gap {gap}: {v:?}");
    }
}

#[test]
fn small_angles_where_the_trace_formula_fails() {
    let axis = Vector3::new(1.0, 2.0, -2.0) / 3.0;
    for angle in [1e-6, 1e-9, 1e-12] {
        let r = rot(axis, angle);
        // The seed's Eq. 9 returns exactly 0 for angles this small.
        let trace_angle = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
        if angle <= 1e-9 {
            assert!((trace_angle - angle).abs() > 0.1 * angle);
        }
        assert!((rotation_angle(&r) - angle).abs() < 1e-3 * angle);
        assert!((rotation_vector(&r) - axis * angle).norm() < 1e-3 * angle);
    }
    assert_eq!(rotation_vector(&Matrix3::identity()), Vector3::zeros());
}

#[test]
fn rotation_error_is_relative_to_the_current_frame() {
    let current = rot(Vector3::x(), FRAC_PI_2);
    let target = current * rot(Vector3::z(), 0.3);
    let e = rotation_error(&current, &target);
    assert!((e - rot(Vector3::z(), 0.3)).amax() < 1e-15);
}

#[test]
fn displacement_and_axis_by_hand() {
    // Current frame rotated +90 deg about world z; target turns 0.5 rad about the current
    // frame's x, which is the world's y.
    let current = Isometry3::new(Vector3::new(1.0, 2.0, 3.0), Vector3::z() * FRAC_PI_2);
    let target = Isometry3::new(Vector3::new(1.5, 2.0, 2.0), Vector3::zeros())
        * Isometry3::rotation(Vector3::z() * FRAC_PI_2)
        * Isometry3::rotation(Vector3::x() * 0.5);
    let (d, axis) = displacement_and_axis(&current, &target);
    assert!((d - Vector3::new(0.5, 0.0, -1.0)).norm() < 1e-15);
    assert!((axis - Vector3::new(0.0, 0.5f64.sin(), 0.0)).norm() < 1e-15);
    let (distance, angle) = distance_and_angle(&current, &target);
    assert!((distance - 1.25f64.sqrt()).abs() < 1e-15 && (angle - 0.5).abs() < 1e-15);
    let e = pose_error(&current, &target);
    assert!((e.fixed_rows::<3>(3) - Vector3::new(0.0, 0.5, 0.0)).norm() < 1e-15);
}

#[test]
fn rotation_vector_inverts_exp_over_the_whole_range() {
    let axes = [
        Vector3::x(),
        Vector3::new(1.0, 1.0, 1.0),
        Vector3::new(-0.2, 0.9, 0.4),
    ];
    for axis in axes {
        let axis = axis.normalize();
        for k in 0..=100 {
            let angle = PI * k as f64 / 100.0 * 0.999_999;
            let v = rotation_vector(&rot(axis, angle));
            assert!((v - axis * angle).norm() < 1e-9, "{axis:?} {angle}");
        }
    }
}
