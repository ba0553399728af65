//! Position and orientation errors between poses (the seed's Eq. 5 to 9), computed so they
//! stay accurate near a zero angle and near a half turn.
//!
//! The seed's angle `acos((tr R - 1) / 2)` loses about half the digits near 0 and near pi (the
//! slope of `acos` is infinite at +-1): an angle of 1e-9 rad comes out as 0. Here the angle is
//! `atan2(|vee(R - R^T)| / 2, (tr R - 1) / 2)`, whose two arguments are the sine and the cosine,
//! each accurate to a few ulps, so the angle is accurate to a few ulps everywhere. The rotation
//! vector (axis times angle) switches near pi to the symmetric part of R, where the skew part
//! that carries the axis vanishes.

use nalgebra::{Isometry3, IsometryMatrix3, Matrix3, Vector3, Vector6};

/// A rigid pose these functions can read: a quaternion [`Isometry3`] or a rotation-matrix
/// [`IsometryMatrix3`] (what [`reach_kinematics::ChainData::tool_pose`] returns).
///
/// ```
/// use nalgebra::{Isometry3, IsometryMatrix3, Vector3};
/// use reach_ik::Pose;
/// let q = Isometry3::new(Vector3::new(1.0, 2.0, 3.0), Vector3::z() * 0.5);
/// let m: IsometryMatrix3<f64> = IsometryMatrix3::new(Vector3::new(1.0, 2.0, 3.0), Vector3::z() * 0.5);
/// assert_eq!(q.position(), m.position());
/// assert!((q.rotation_matrix() - m.rotation_matrix()).amax() < 1e-15);
/// ```
pub trait Pose {
    /// The position (m).
    fn position(&self) -> Vector3<f64>;
    /// The orientation as a rotation matrix.
    fn rotation_matrix(&self) -> Matrix3<f64>;
}

impl Pose for Isometry3<f64> {
    fn position(&self) -> Vector3<f64> {
        self.translation.vector
    }
    fn rotation_matrix(&self) -> Matrix3<f64> {
        self.rotation.to_rotation_matrix().into_inner()
    }
}

impl Pose for IsometryMatrix3<f64> {
    fn position(&self) -> Vector3<f64> {
        self.translation.vector
    }
    fn rotation_matrix(&self) -> Matrix3<f64> {
        *self.rotation.matrix()
    }
}

/// The seed's Eq. 5: the rotation from `current` to `target` in `current`'s frame,
/// `R_error = R_current^T R_target`.
///
/// ```
/// use nalgebra::{Rotation3, Vector3};
/// let a = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.2).into_inner();
/// let b = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.5).into_inner();
/// let e = reach_ik::rotation_error(&a, &b);
/// assert!((reach_ik::rotation_angle(&e) - 0.3).abs() < 1e-15);
/// ```
pub fn rotation_error(current: &Matrix3<f64>, target: &Matrix3<f64>) -> Matrix3<f64> {
    current.transpose() * target
}

/// The seed's Eq. 6 and 7: the vector of the skew-symmetric part `(R - R^T) / 2`, which is the
/// rotation axis scaled by `sin(angle)`.
///
/// ```
/// use nalgebra::{Rotation3, Vector3};
/// let r = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.4).into_inner();
/// let a = reach_ik::skew_axis(&r);
/// assert!((a - Vector3::y() * 0.4f64.sin()).norm() < 1e-15);
/// ```
pub fn skew_axis(r: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
}

/// The angle of a rotation matrix in `[0, pi]`, accurate near 0 and near pi (unlike the trace
/// formula of the seed's Eq. 9).
///
/// ```
/// use nalgebra::{Rotation3, Vector3};
/// use std::f64::consts::PI;
/// for angle in [0.0, 1e-9, 0.7, PI - 1e-9, PI] {
///     let r = Rotation3::from_axis_angle(&Vector3::x_axis(), angle).into_inner();
///     assert!((reach_ik::rotation_angle(&r) - angle).abs() < 1e-15);
/// }
/// ```
pub fn rotation_angle(r: &Matrix3<f64>) -> f64 {
    let sin = skew_axis(r).norm();
    let cos = 0.5 * (r.trace() - 1.0);
    sin.atan2(cos)
}

/// The rotation vector (unit axis times angle in `[0, pi]`) of a rotation matrix: the
/// logarithm map, sound at 0 and near pi.
///
/// ```
/// use nalgebra::{Rotation3, Vector3};
/// use std::f64::consts::PI;
/// let axis = Vector3::new(1.0, 2.0, 2.0) / 3.0;
/// for angle in [1e-12, 0.5, 3.0, PI - 1e-10] {
///     let r = Rotation3::new(axis * angle).into_inner();
///     assert!((reach_ik::rotation_vector(&r) - axis * angle).norm() < 1e-12);
/// }
/// ```
pub fn rotation_vector(r: &Matrix3<f64>) -> Vector3<f64> {
    let s = skew_axis(r);
    let sin = s.norm();
    let cos = 0.5 * (r.trace() - 1.0);
    let angle = sin.atan2(cos);
    // Below about 154 degrees the skew part carries the axis with at least sin = 0.43.
    if cos > -0.9 {
        return if sin > 0.0 { s * (angle / sin) } else { s };
    }
    // Near pi: (R + R^T) / 2 - cos I = (1 - cos) a a^T; its largest diagonal entry gives the
    // best-conditioned column of a a^T, and the skew part (tiny, but of the right sign) picks
    // between a and -a.
    let b = 0.5 * (r + r.transpose()) - Matrix3::identity() * cos;
    let i = b.diagonal().imax();
    let scale = ((1.0 - cos) * b[(i, i)]).max(f64::MIN_POSITIVE).sqrt();
    let mut axis = b.column(i) / scale;
    axis /= axis.norm().max(f64::MIN_POSITIVE);
    if axis.dot(&s) < 0.0 {
        axis = -axis;
    }
    axis * angle
}

/// The seed's `IK.distance_and_angle`: the distance between the positions of `a` and `b` (m)
/// and the angle of the rotation between them (rad, in `[0, pi]`).
///
/// These are the error measures of every position-IK tolerance in this crate.
///
/// ```
/// use nalgebra::{Isometry3, Vector3};
/// let a = Isometry3::translation(1.0, 0.0, 0.0);
/// let b = Isometry3::new(Vector3::new(1.0, 3.0, 4.0), Vector3::z() * 0.25);
/// let (distance, angle) = reach_ik::distance_and_angle(&a, &b);
/// assert!((distance - 5.0).abs() < 1e-15 && (angle - 0.25).abs() < 1e-15);
/// ```
pub fn distance_and_angle<A: Pose + ?Sized, B: Pose + ?Sized>(a: &A, b: &B) -> (f64, f64) {
    let distance = (b.position() - a.position()).norm();
    let angle = rotation_angle(&rotation_error(&a.rotation_matrix(), &b.rotation_matrix()));
    (distance, angle)
}

/// The seed's `IK.displacement_and_axis`: the displacement from `current`'s position to
/// `target`'s (world frame, m), and the rotation axis from `current` to `target` scaled by the
/// sine of the angle, expressed in the world frame (Eq. 5 to 8).
///
/// The sine scaling is the seed's; it shrinks to zero at a half turn. Use [`pose_error`] for an
/// error whose rotational part grows with the angle all the way to pi.
///
/// ```
/// use nalgebra::{Isometry3, Vector3};
/// let current = Isometry3::new(Vector3::zeros(), Vector3::x() * std::f64::consts::FRAC_PI_2);
/// let target = current * Isometry3::new(Vector3::zeros(), Vector3::z() * 0.5);
/// let (d, axis) = reach_ik::displacement_and_axis(&current, &target);
/// // The rotation is about the current frame's z, which is the world's -y.
/// assert!(d.norm() < 1e-15 && (axis - Vector3::new(0.0, -0.5f64.sin(), 0.0)).norm() < 1e-15);
/// ```
pub fn displacement_and_axis<A: Pose + ?Sized, B: Pose + ?Sized>(
    current: &A,
    target: &B,
) -> (Vector3<f64>, Vector3<f64>) {
    let r_current = current.rotation_matrix();
    let local = skew_axis(&rotation_error(&r_current, &target.rotation_matrix()));
    (target.position() - current.position(), r_current * local)
}

/// The 6-vector error from `current` to `target` in the world frame: the displacement (m)
/// on top, the rotation vector of `R_target R_current^T` (rad) below. It is the twist that
/// moves `current` onto `target` in unit time, the residual the numeric solvers drive to zero.
///
/// ```
/// use nalgebra::{Isometry3, Vector3};
/// let current = Isometry3::translation(0.1, 0.0, 0.0);
/// let target = Isometry3::new(Vector3::new(0.1, 0.2, 0.0), Vector3::z() * 3.0);
/// let e = reach_ik::pose_error(&current, &target);
/// assert!((e.fixed_rows::<3>(0) - Vector3::new(0.0, 0.2, 0.0)).norm() < 1e-15);
/// assert!((e.fixed_rows::<3>(3) - Vector3::new(0.0, 0.0, 3.0)).norm() < 1e-12);
/// ```
pub fn pose_error<A: Pose + ?Sized, B: Pose + ?Sized>(current: &A, target: &B) -> Vector6<f64> {
    let omega =
        rotation_vector(&(target.rotation_matrix() * current.rotation_matrix().transpose()));
    let d = target.position() - current.position();
    Vector6::new(d.x, d.y, d.z, omega.x, omega.y, omega.z)
}
