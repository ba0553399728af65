//! Small numeric kernels on the forward-kinematics hot path.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Unit, UnitQuaternion, Vector3, convert};
use std::f64::consts::FRAC_2_PI;

// pi/2 split into a 33-bit head and a tail, so that `x - k * pi/2` stays exact for the
// quadrant counts that joint angles produce (|k| well below 2^20).
const PIO2_HI: f64 = 1.570_796_326_734_125_6;
const PIO2_LO: f64 = 6.077_100_506_506_192e-11;
// Beyond this the two-term reduction loses bits; such angles are rare enough for libm.
const REDUCTION_LIMIT: f64 = 1.0e5;

// Minimax polynomial coefficients of sin and cos on [-pi/4, pi/4] (the classic fdlibm set).
const S: [f64; 6] = [
    -1.666_666_666_666_663_2e-1,
    8.333_333_333_322_49e-3,
    -1.984_126_982_985_795e-4,
    2.755_731_370_707_007e-6,
    -2.505_076_025_340_686_3e-8,
    1.589_690_995_211_55e-10,
];
const C: [f64; 6] = [
    4.166_666_666_666_66e-2,
    -1.388_888_888_887_411e-3,
    2.480_158_728_947_673e-5,
    -2.755_731_435_139_066_3e-7,
    2.087_572_321_298_175e-9,
    -1.135_964_755_778_819_5e-11,
];

/// `(sin x, cos x)` in one pass: one range reduction and two short polynomials, several times
/// cheaper than two libm calls and within a couple of ulps of them.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > REDUCTION_LIMIT || !x.is_finite() {
        return x.sin_cos();
    }
    let k = (x * FRAC_2_PI).round();
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let z = r * r;
    let sin_poly = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5]))));
    let s = r + r * z * sin_poly;
    let cos_poly = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))));
    let c = 1.0 - 0.5 * z + z * z * cos_poly;
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Which axis a joint turns about or slides along, resolved once at build time so the hot
/// loop can use the three-column shortcut for the common principal axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum AxisKind {
    X,
    Y,
    Z,
    NegX,
    NegY,
    NegZ,
    General(Vector3<f64>),
}

impl AxisKind {
    pub(crate) fn classify(axis: &Unit<Vector3<f64>>) -> Self {
        let a = axis.into_inner();
        let exact = |v: Vector3<f64>| a == v;
        match () {
            _ if exact(Vector3::x()) => AxisKind::X,
            _ if exact(Vector3::y()) => AxisKind::Y,
            _ if exact(Vector3::z()) => AxisKind::Z,
            _ if exact(-Vector3::x()) => AxisKind::NegX,
            _ if exact(-Vector3::y()) => AxisKind::NegY,
            _ if exact(-Vector3::z()) => AxisKind::NegZ,
            _ => AxisKind::General(a),
        }
    }
}

/// `m <- m * Rot(axis, angle)`, touching only the columns the rotation mixes.
#[inline]
pub(crate) fn rotate_columns(m: &mut Matrix3<f64>, axis: AxisKind, angle: f64) {
    let (s, c) = sin_cos(angle);
    // Right-multiplying by a rotation about a principal axis mixes two columns:
    // (u, v) <- (c u + s v, c v - s u), with (u, v) the pair that follows the axis cyclically.
    let mut mix = |i: usize, j: usize, s: f64| {
        let u = m.column(i).into_owned();
        let v = m.column(j).into_owned();
        m.set_column(i, &(u * c + v * s));
        m.set_column(j, &(v * c - u * s));
    };
    match axis {
        AxisKind::X => mix(1, 2, s),
        AxisKind::Y => mix(2, 0, s),
        AxisKind::Z => mix(0, 1, s),
        AxisKind::NegX => mix(1, 2, -s),
        AxisKind::NegY => mix(2, 0, -s),
        AxisKind::NegZ => mix(0, 1, -s),
        AxisKind::General(a) => *m *= rodrigues(&a, s, c),
    }
}

/// Rotation matrix about the unit axis `a` by the angle whose sine and cosine are given.
fn rodrigues(a: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let k = a.cross_matrix();
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The quaternion form of a rotation-matrix isometry.
#[inline]
pub(crate) fn to_isometry(pose: &IsometryMatrix3<f64>) -> nalgebra::Isometry3<f64> {
    nalgebra::Isometry3::from_parts(
        pose.translation,
        UnitQuaternion::from_rotation_matrix(&pose.rotation),
    )
}

/// The rotation-matrix form of a quaternion isometry.
#[inline]
pub(crate) fn to_matrix_isometry(pose: &nalgebra::Isometry3<f64>) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        pose.translation,
        convert::<_, Rotation3<f64>>(pose.rotation),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_matches_libm_over_joint_ranges() {
        let mut worst: f64 = 0.0;
        for i in -200_000..=200_000 {
            let x = f64::from(i) * 1.0e-4 + 1.0e-9 * f64::from(i % 7);
            let (s, c) = sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
        }
        assert!(worst < 5.0e-16, "worst deviation {worst:e}");
    }

    #[test]
    fn sin_cos_falls_back_outside_the_reduction_range() {
        for x in [1.0e6, -3.3e7, f64::NAN, f64::INFINITY] {
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            assert!(s == es || (s.is_nan() && es.is_nan()));
            assert!(c == ec || (c.is_nan() && ec.is_nan()));
        }
    }

    #[test]
    fn principal_axis_shortcuts_equal_rodrigues() {
        let base = Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner();
        for (kind, axis) in [
            (AxisKind::X, Vector3::x()),
            (AxisKind::Y, Vector3::y()),
            (AxisKind::Z, Vector3::z()),
            (AxisKind::NegX, -Vector3::x()),
            (AxisKind::NegY, -Vector3::y()),
            (AxisKind::NegZ, -Vector3::z()),
        ] {
            let mut fast = base;
            rotate_columns(&mut fast, kind, 0.77);
            let mut general = base;
            rotate_columns(&mut general, AxisKind::General(axis), 0.77);
            let expected =
                base * Rotation3::from_axis_angle(&Unit::new_normalize(axis), 0.77).into_inner();
            assert!((fast - expected).abs().max() < 1e-15);
            assert!((general - expected).abs().max() < 1e-15);
        }
    }
}
