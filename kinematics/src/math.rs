//! Small numeric kernels on the forward-kinematics hot path.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Unit, UnitQuaternion, Vector3, convert};
use std::f64::consts::FRAC_2_PI;
use wide::f64x4;

// pi/2 split into a 33-bit head and a tail, so that `x - k * pi/2` stays exact for the
// quadrant counts that joint angles produce (|k| well below 2^20).
const PIO2_HI: f64 = 1.570_796_326_734_125_6;
const PIO2_LO: f64 = 6.077_100_506_506_192e-11;
// Adding and subtracting 1.5 * 2^52 rounds to the nearest integer without a libm call
// (baseline x86-64 has no rounding instruction).
const ROUNDER: f64 = 6_755_399_441_055_744.0;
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
/// cheaper than two libm calls and within a couple of ulps of them. Branch-free in the common
/// range, so a loop over joints pipelines.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= REDUCTION_LIMIT {
        sin_cos_reduced(x)
    } else {
        x.sin_cos()
    }
}

/// [`sin_cos`] for `|x| <= REDUCTION_LIMIT`, without a branch, so loops over it vectorise.
#[inline]
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let k = (x * FRAC_2_PI + ROUNDER) - ROUNDER;
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let z = r * r;
    let sin_poly = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5]))));
    let s = r + r * z * sin_poly;
    let cos_poly = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))));
    let c = 1.0 - 0.5 * z + z * z * cos_poly;
    // Quadrant k: odd quadrants swap sine and cosine, quadrants 2 and 3 negate the sine,
    // quadrants 1 and 2 negate the cosine.
    // Selected by arithmetic, not branches: random joint angles land in random quadrants, and
    // mispredicted branches cost more than these exact multiplications by 0, 1 and -1.
    // Only k mod 4 matters. Masking before any arithmetic keeps it overflow-free for the huge
    // values that `sin_cos_all` runs through here before it discards them for libm's answer
    // (`as` saturates at i64::MAX, and `quadrant + 1` overflowed there: issue 13).
    let quadrant = (k as i64) & 3;
    let odd = (quadrant & 1) as f64;
    let even = 1.0 - odd;
    let sin_sign = 1.0 - 2.0 * ((quadrant >> 1) & 1) as f64;
    let cos_sign = 1.0 - 2.0 * (((quadrant + 1) >> 1) & 1) as f64;
    (
        sin_sign * (s * even + c * odd),
        cos_sign * (c * even + s * odd),
    )
}

/// `sin[i], cos[i] = sin_cos(values[i] + offsets[i])`: the branch-free kernel for the whole
/// vector, with one range check at the end rather than a branch per value. (A four-lane SIMD
/// version measured more instructions per call for seven joints, for its packing.)
#[inline]
pub(crate) fn sin_cos_all(values: &[f64], offsets: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    let mut in_range = true;
    let outputs = sin.iter_mut().zip(cos.iter_mut());
    for ((s, c), (v, o)) in outputs.zip(values.iter().zip(offsets)) {
        let x = v + o;
        in_range &= x.abs() <= REDUCTION_LIMIT;
        (*s, *c) = sin_cos_reduced(x);
    }
    if !in_range {
        let outputs = sin.iter_mut().zip(cos.iter_mut());
        for ((s, c), (v, o)) in outputs.zip(values.iter().zip(offsets)) {
            (*s, *c) = sin_cos(v + o);
        }
    }
}

/// A pose as four SIMD columns (the rotation's three, then the translation; lane 3 unused)
/// for the forward-kinematics loop: the three rows of every product advance together, and the
/// running pose stays in registers instead of round-tripping through nalgebra temporaries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Frame {
    pub(crate) c: [f64x4; 3],
    pub(crate) t: f64x4,
}

fn lanes(v: &Vector3<f64>) -> f64x4 {
    f64x4::new([v.x, v.y, v.z, 0.0])
}

impl Frame {
    #[inline]
    pub(crate) fn from_isometry(pose: &IsometryMatrix3<f64>) -> Self {
        let m = pose.rotation.matrix();
        Frame {
            c: [
                lanes(&m.column(0).into_owned()),
                lanes(&m.column(1).into_owned()),
                lanes(&m.column(2).into_owned()),
            ],
            t: lanes(&pose.translation.vector),
        }
    }

    #[inline]
    pub(crate) fn write_to(&self, pose: &mut IsometryMatrix3<f64>) {
        // Column-major storage: each SIMD column's first three lanes are one column.
        let m = pose.rotation.matrix_mut_unchecked().as_mut_slice();
        for (j, column) in self.c.iter().enumerate() {
            m[3 * j..3 * j + 3].copy_from_slice(&column.to_array()[..3]);
        }
        let t = pose.translation.vector.as_mut_slice();
        t.copy_from_slice(&self.t.to_array()[..3]);
    }

    /// `t <- t + R v`.
    #[inline]
    pub(crate) fn translate_local(&mut self, v: &[f64; 3]) {
        self.t += self.c[0] * v[0] + self.c[1] * v[1] + self.c[2] * v[2];
    }
}

/// A principal axis. Code that matches on it uses fixed column indices in each arm, so the
/// frame's columns stay in registers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Principal {
    X,
    Y,
    Z,
}

impl Principal {
    const ALL: [Principal; 3] = [Principal::X, Principal::Y, Principal::Z];

    fn unit(self) -> Vector3<f64> {
        match self {
            Principal::X => Vector3::x(),
            Principal::Y => Vector3::y(),
            Principal::Z => Vector3::z(),
        }
    }

    /// Index of the column this axis leaves alone under a rotation about it.
    pub(crate) fn index(self) -> usize {
        self as usize
    }
}

/// `c <- c * Rot(axis, angle)` given `(sin angle, cos angle)`: right-multiplying by a rotation
/// about a principal axis mixes the two other columns, `(u, v) <- (c u + s v, c v - s u)`.
#[inline(always)]
fn mix(c: &mut [f64x4; 3], axis: Principal, s: f64, co: f64) {
    let (i, j) = match axis {
        Principal::X => (1, 2),
        Principal::Y => (2, 0),
        Principal::Z => (0, 1),
    };
    let (u, v) = (c[i], c[j]);
    c[i] = u * co + v * s;
    c[j] = v * co - u * s;
}

/// [`mix`] with the axis dispatched to three constant-index copies.
#[inline(always)]
fn mix_about(c: &mut [f64x4; 3], axis: Principal, s: f64, co: f64) {
    match axis {
        Principal::X => mix(c, Principal::X, s, co),
        Principal::Y => mix(c, Principal::Y, s, co),
        Principal::Z => mix(c, Principal::Z, s, co),
    }
}

/// A joint origin's rotation, resolved once at build time: URDF and DH models mostly turn by
/// quarter or half turns about one axis, which cost no more than a joint's own motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum OriginRotation {
    Identity,
    /// A rotation about a principal axis by the angle with this sine and cosine (each 0 or +-1).
    Turn {
        axis: Principal,
        sin: f64,
        cos: f64,
    },
    /// Columns of the rotation.
    General([[f64; 3]; 3]),
}

// Entries this close to 0 or 1 are the rounding of cos(pi/2) and friends, not a real tilt.
const SNAP: f64 = 1e-14;

impl OriginRotation {
    pub(crate) fn classify(rotation: &Rotation3<f64>) -> Self {
        let m = rotation.matrix();
        let near = |r: &Rotation3<f64>| (r.matrix() - m).abs().max() <= SNAP;
        if near(&Rotation3::identity()) {
            return OriginRotation::Identity;
        }
        for axis in Principal::ALL {
            for (sin, cos) in [(1.0, 0.0), (-1.0, 0.0), (0.0, -1.0)] {
                let turn = Rotation3::from_axis_angle(
                    &Unit::new_unchecked(axis.unit()),
                    f64::atan2(sin, cos),
                );
                if near(&turn) {
                    return OriginRotation::Turn { axis, sin, cos };
                }
            }
        }
        OriginRotation::General([0, 1, 2].map(|j| [m[(0, j)], m[(1, j)], m[(2, j)]]))
    }

    /// `frame.c <- frame.c * self`.
    #[inline]
    pub(crate) fn apply(&self, frame: &mut Frame) {
        match *self {
            OriginRotation::Identity => {}
            OriginRotation::Turn { axis, sin, cos } => mix_about(&mut frame.c, axis, sin, cos),
            OriginRotation::General(o) => frame.c = mul_columns(&frame.c, &o),
        }
    }
}

/// The product of two rotations given by their columns.
#[inline]
fn mul_columns(a: &[f64x4; 3], b: &[[f64; 3]; 3]) -> [f64x4; 3] {
    let column = |col: &[f64; 3]| a[0] * col[0] + a[1] * col[1] + a[2] * col[2];
    [column(&b[0]), column(&b[1]), column(&b[2])]
}

/// How a joint turns, resolved once at build time: about a principal axis (`sign` -1 for a
/// negative one), or about any other unit axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum AxisKind {
    Principal { axis: Principal, sign: f64 },
    General(Vector3<f64>),
}

impl AxisKind {
    pub(crate) fn classify(axis: &Unit<Vector3<f64>>) -> Self {
        let a = axis.into_inner();
        for p in Principal::ALL {
            for sign in [1.0, -1.0] {
                if a == p.unit() * sign {
                    return AxisKind::Principal { axis: p, sign };
                }
            }
        }
        AxisKind::General(a)
    }
}

/// `frame.c <- frame.c * Rot(axis, angle)` given `(sin angle, cos angle)`.
#[inline]
pub(crate) fn rotate_columns(frame: &mut Frame, axis: AxisKind, (s, c): (f64, f64)) {
    match axis {
        AxisKind::Principal { axis, sign } => mix_about(&mut frame.c, axis, s * sign, c),
        AxisKind::General(a) => {
            let m = rodrigues(&a, s, c);
            let cols = [0, 1, 2].map(|j| [m[(0, j)], m[(1, j)], m[(2, j)]]);
            frame.c = mul_columns(&frame.c, &cols);
        }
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
        quaternion_from_matrix(pose.rotation.matrix()),
    )
}

/// Shepperd's conversion without unpredictable branches. Row `i` of the symmetric matrix `k`
/// below is `4 q_i (w, x, y, z)`; the row with the largest diagonal entry is the best
/// conditioned, and scaling it by `1 / (2 sqrt(k_ii))` gives the unit quaternion.
#[inline]
fn quaternion_from_matrix(m: &Matrix3<f64>) -> UnitQuaternion<f64> {
    let (m00, m11, m22) = (m[(0, 0)], m[(1, 1)], m[(2, 2)]);
    let t = [
        1.0 + m00 + m11 + m22,
        1.0 + m00 - m11 - m22,
        1.0 - m00 + m11 - m22,
        1.0 - m00 - m11 + m22,
    ];
    let a = m[(2, 1)] - m[(1, 2)];
    let b = m[(0, 2)] - m[(2, 0)];
    let c = m[(1, 0)] - m[(0, 1)];
    let d = m[(0, 1)] + m[(1, 0)];
    let e = m[(0, 2)] + m[(2, 0)];
    let f = m[(1, 2)] + m[(2, 1)];
    let k = [
        [t[0], a, b, c],
        [a, t[1], d, e],
        [b, d, t[2], f],
        [c, e, f, t[3]],
    ];
    let i01 = usize::from(t[1] > t[0]);
    let i23 = 2 + usize::from(t[3] > t[2]);
    let i = if t[i23] > t[i01] { i23 } else { i01 };
    let scale = 0.5 / t[i].sqrt();
    let [w, x, y, z] = k[i].map(|v| v * scale);
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(w, x, y, z))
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
    fn vector_sin_cos_matches_libm() {
        let values: Vec<f64> = (-4000..4000)
            .map(|i| f64::from(i) * 2.5e-3 + 1e-7)
            .collect();
        let offsets: Vec<f64> = values.iter().map(|v| (v * 7.0).sin()).collect();
        for n in [1, 3, 4, 7, 8, 9] {
            for start in (0..values.len() - n).step_by(97) {
                let (v, o) = (&values[start..start + n], &offsets[start..start + n]);
                let (mut s, mut c) = (vec![0.0; n], vec![0.0; n]);
                sin_cos_all(v, o, &mut s, &mut c);
                for i in 0..n {
                    let x = v[i] + o[i];
                    assert!(
                        (s[i] - x.sin()).abs() < 5e-16 && (c[i] - x.cos()).abs() < 5e-16,
                        "{x}"
                    );
                }
            }
        }
        let (mut s, mut c) = ([0.0; 2], [0.0; 2]);
        sin_cos_all(&[1.0e7, 0.5], &[0.0, 0.0], &mut s, &mut c);
        assert_eq!((s[0], c[1]), (1.0e7f64.sin(), 0.5f64.cos()));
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
    fn matrix_to_quaternion_round_trips_in_every_branch() {
        let angles = [
            0.0,
            1e-9,
            0.3,
            1.5,
            3.0,
            std::f64::consts::PI - 1e-9,
            std::f64::consts::PI,
        ];
        for axis in [
            Vector3::x(),
            Vector3::y(),
            Vector3::z(),
            Vector3::new(1.0, -2.0, 0.5),
        ] {
            for &angle in &angles {
                let r = Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle);
                let q = quaternion_from_matrix(r.matrix());
                assert!((q.norm() - 1.0).abs() < 1e-15);
                assert!((q.to_rotation_matrix().matrix() - r.matrix()).abs().max() < 1e-15);
            }
        }
    }

    #[test]
    fn principal_axis_shortcuts_equal_rodrigues() {
        let base = Rotation3::from_euler_angles(0.3, -1.1, 2.0);
        let start = Frame::from_isometry(&IsometryMatrix3::from_parts(
            nalgebra::Translation3::identity(),
            base,
        ));
        for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
            for axis in [axis, -axis] {
                let kind = AxisKind::classify(&Unit::new_normalize(axis));
                assert!(matches!(kind, AxisKind::Principal { .. }), "{kind:?}");
                let expected = base * Rotation3::from_axis_angle(&Unit::new_normalize(axis), 0.77);
                for kind in [kind, AxisKind::General(axis)] {
                    let mut frame = start;
                    rotate_columns(&mut frame, kind, sin_cos(0.77));
                    let mut pose = IsometryMatrix3::identity();
                    frame.write_to(&mut pose);
                    assert!((pose.rotation.matrix() - expected.matrix()).abs().max() < 1e-15);
                }
            }
        }
    }

    #[test]
    fn origin_rotations_classify_and_apply_exactly() {
        let cases = [
            Rotation3::identity(),
            Rotation3::from_euler_angles(-std::f64::consts::FRAC_PI_2, 0.0, 0.0),
            Rotation3::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.0),
            Rotation3::from_euler_angles(0.0, 0.0, std::f64::consts::PI),
            Rotation3::from_euler_angles(0.0, 0.0, -std::f64::consts::FRAC_PI_2),
            Rotation3::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, std::f64::consts::PI),
            Rotation3::from_euler_angles(0.1, 0.2, 0.3),
        ];
        let parent = Rotation3::from_euler_angles(0.5, 0.4, -0.9);
        for (i, o) in cases.iter().enumerate() {
            let kind = OriginRotation::classify(o);
            assert_eq!(
                matches!(kind, OriginRotation::General(_)),
                i >= 5,
                "{kind:?}"
            );
            let mut frame = Frame::from_isometry(&IsometryMatrix3::from_parts(
                nalgebra::Translation3::identity(),
                parent,
            ));
            kind.apply(&mut frame);
            let mut pose = IsometryMatrix3::identity();
            frame.write_to(&mut pose);
            assert!((pose.rotation.matrix() - (parent * o).matrix()).abs().max() < 1e-15);
        }
    }
}
