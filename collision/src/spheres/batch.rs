//! Four configurations at a time: forward kinematics in `f64x4` lanes (one configuration a
//! lane), then the sphere model's tests on lanes, over a batch or along an edge.

// Rows and columns of 3 x 3 frames read clearest as indices.
#![allow(clippy::needless_range_loop)]

use super::lanes::P3;
use super::model::{Frames, Model, Poses, Stop};
use nalgebra::IsometryMatrix3;
use reach_kinematics::{Chain, JointKind};
use wide::f64x4;

const LANES: usize = 4;
const ALL: u32 = (1 << LANES) - 1;
/// Entries this close to 0 or 1 make a rotation a signed permutation (URDF's `rpy` of
/// multiples of pi/2 leave ~6e-17 residues).
const EXACT: f64 = 1e-12;

/// A joint origin's rotation, specialised so most cost nothing.
#[derive(Clone, Copy, Debug)]
enum OriginRotation {
    /// Column `j` of the product is `sign[j]` times column `source[j]` of the parent.
    Permutation { source: [usize; 3], sign: [f64; 3] },
    /// `m[row][col]`.
    General([[f64; 3]; 3]),
}

/// How the joint moves its frame after the origin.
#[derive(Clone, Copy, Debug)]
enum Motion {
    /// Rotation about the principal axis `axis` (0, 1, 2 for x, y, z), the sine multiplied
    /// by `sign` for a negative axis.
    Principal { axis: usize, sign: f64 },
    /// Rotation about a unit axis.
    Axis([f64; 3]),
    /// Translation along a unit axis.
    Slide([f64; 3]),
}

#[derive(Clone, Copy, Debug)]
struct LaneJoint {
    translation: [f64; 3],
    rotation: OriginRotation,
    motion: Motion,
    offset: f64,
}

/// A frame in lanes: `r[col][row]`, translation `t[row]`.
#[derive(Clone, Copy, Debug)]
struct Frame4 {
    r: [[f64x4; 3]; 3],
    t: [f64x4; 3],
}

impl Frame4 {
    fn splat(pose: &IsometryMatrix3<f64>) -> Frame4 {
        let m = pose.rotation.matrix();
        Frame4 {
            r: std::array::from_fn(|c| std::array::from_fn(|r| f64x4::splat(m[(r, c)]))),
            t: std::array::from_fn(|r| f64x4::splat(pose.translation.vector[r])),
        }
    }
}

impl Frames<f64x4> for [Frame4] {
    #[inline(always)]
    fn transform(&self, frame: usize, p: [f64; 3]) -> P3<f64x4> {
        let f = &self[frame];
        std::array::from_fn(|row| {
            f.t[row] + f.r[0][row] * p[0] + f.r[1][row] * p[1] + f.r[2][row] * p[2]
        })
    }
}

fn classify_rotation(m: &nalgebra::Matrix3<f64>) -> OriginRotation {
    let mut source = [0; 3];
    let mut sign = [1.0; 3];
    for col in 0..3 {
        let big: Vec<usize> = (0..3)
            .filter(|&row| (m[(row, col)].abs() - 1.0).abs() < EXACT)
            .collect();
        let small = (0..3).filter(|&row| m[(row, col)].abs() < EXACT).count();
        if big.len() != 1 || small != 2 {
            return OriginRotation::General(std::array::from_fn(|r| {
                std::array::from_fn(|c| m[(r, c)])
            }));
        }
        (source[col], sign[col]) = (big[0], m[(big[0], col)].signum());
    }
    let mut seen = [false; 3];
    source.iter().for_each(|&k| seen[k] = true);
    if seen.iter().all(|&s| s) {
        OriginRotation::Permutation { source, sign }
    } else {
        OriginRotation::General(std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])))
    }
}

fn classify_motion(kind: JointKind, axis: [f64; 3]) -> Motion {
    if kind == JointKind::Prismatic {
        return Motion::Slide(axis);
    }
    for k in 0..3 {
        if (axis[k].abs() - 1.0).abs() < EXACT {
            return Motion::Principal {
                axis: k,
                sign: axis[k].signum(),
            };
        }
    }
    Motion::Axis(axis)
}

impl LaneJoint {
    /// `out <- parent * origin * motion(value)`, where `(s, c)` is the sine and cosine of
    /// `value` (unused for prismatic joints). Writes element by element: whole-frame copies
    /// would go through memcpy.
    #[inline(always)]
    fn apply(&self, p: &Frame4, out: &mut Frame4, value: f64x4, (s, c): (f64x4, f64x4)) {
        let o = self.translation;
        for row in 0..3 {
            out.t[row] = p.t[row] + p.r[0][row] * o[0] + p.r[1][row] * o[1] + p.r[2][row] * o[2];
        }
        match self.rotation {
            OriginRotation::Permutation { source, sign } => {
                for col in 0..3 {
                    for row in 0..3 {
                        out.r[col][row] = p.r[source[col]][row] * sign[col];
                    }
                }
            }
            OriginRotation::General(m) => {
                for col in 0..3 {
                    for row in 0..3 {
                        out.r[col][row] = p.r[0][row] * m[0][col]
                            + p.r[1][row] * m[1][col]
                            + p.r[2][row] * m[2][col];
                    }
                }
            }
        }
        match self.motion {
            Motion::Principal { axis, sign } => {
                let s = s * sign;
                // Columns (u, v) after the axis, cyclically, become (c u + s v, c v - s u).
                match axis {
                    0 => mix::<1, 2>(&mut out.r, s, c),
                    1 => mix::<2, 0>(&mut out.r, s, c),
                    _ => mix::<0, 1>(&mut out.r, s, c),
                }
            }
            Motion::Axis(a) => {
                let r = out.r;
                for col in 0..3 {
                    let m: [f64x4; 3] = std::array::from_fn(|k| rodrigues(a, s, c, k, col));
                    for row in 0..3 {
                        out.r[col][row] = r[0][row] * m[0] + r[1][row] * m[1] + r[2][row] * m[2];
                    }
                }
            }
            Motion::Slide(a) => {
                for row in 0..3 {
                    let r = &out.r;
                    let step = (r[0][row] * a[0] + r[1][row] * a[1] + r[2][row] * a[2]) * value;
                    out.t[row] += step;
                }
            }
        }
    }
}

#[inline(always)]
fn mix<const U: usize, const V: usize>(r: &mut [[f64x4; 3]; 3], s: f64x4, c: f64x4) {
    let (cu, cv) = (r[U], r[V]);
    for i in 0..3 {
        r[U][i] = cu[i] * c + cv[i] * s;
        r[V][i] = cv[i] * c - cu[i] * s;
    }
}

// pi/2 split into a 33-bit head and a tail (exact `x - k pi/2` for |k| < 2^20), and the
// fdlibm minimax coefficients of sin and cos on [-pi/4, pi/4], as in reach-kinematics.
const PIO2_HI: f64 = 1.570_796_326_734_125_6;
const PIO2_LO: f64 = 6.077_100_506_506_192e-11;
const SIN: [f64; 6] = [
    -1.666_666_666_666_663_2e-1,
    8.333_333_333_322_49e-3,
    -1.984_126_982_985_795e-4,
    2.755_731_370_707_007e-6,
    -2.505_076_025_340_686_3e-8,
    1.589_690_995_211_55e-10,
];
const COS: [f64; 6] = [
    4.166_666_666_666_66e-2,
    -1.388_888_888_887_411e-3,
    2.480_158_728_947_673e-5,
    -2.755_731_435_139_066_3e-7,
    2.087_572_321_298_175e-9,
    -1.135_964_755_778_819_5e-11,
];
/// Adding and subtracting 1.5 * 2^52 rounds to the nearest integer with plain SSE2 adds.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
/// Beyond this the two-term reduction loses bits; such lanes go to libm.
const REDUCTION_LIMIT: f64 = 1.0e5;

#[cold]
#[inline(never)]
fn libm_sin_cos(x: f64x4) -> (f64x4, f64x4) {
    let lanes = x.to_array().map(f64::sin_cos);
    (
        f64x4::new(lanes.map(|l| l.0)),
        f64x4::new(lanes.map(|l| l.1)),
    )
}

#[inline(always)]
fn round(x: f64x4) -> f64x4 {
    (x + ROUNDER) - ROUNDER
}

#[inline(always)]
fn poly(z: f64x4, k: &[f64; 6]) -> f64x4 {
    f64x4::splat(k[0])
        + z * (f64x4::splat(k[1])
            + z * (f64x4::splat(k[2])
                + z * (f64x4::splat(k[3]) + z * (f64x4::splat(k[4]) + z * k[5]))))
}

/// `(sin x, cos x)` per lane: one range reduction to [-pi/4, pi/4], two polynomials and a
/// quadrant swap, all in plain vector arithmetic (no integer lanes, which SSE2 lacks).
#[inline(always)]
fn sin_cos(x: f64x4) -> (f64x4, f64x4) {
    if x.abs().simd_gt(f64x4::splat(REDUCTION_LIMIT)).any() {
        return libm_sin_cos(x);
    }
    let k = round(x * std::f64::consts::FRAC_2_PI);
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let z = r * r;
    let s = r + r * z * poly(z, &SIN);
    let c = f64x4::ONE - z * 0.5 + z * z * poly(z, &COS);
    // Quadrant t = k mod 4; k / 4 - 0.375 is never a tie, so it rounds to floor(k / 4).
    let t = k - round(k * 0.25 - 0.375) * 4.0;
    let one = t.simd_eq(f64x4::ONE);
    let three = t.simd_eq(f64x4::splat(3.0));
    let swap = one | three;
    let (sin, cos) = (swap.select(c, s), swap.select(s, c));
    let sin_neg = t.simd_ge(f64x4::splat(2.0));
    let cos_neg = one | t.simd_eq(f64x4::splat(2.0));
    (sin_neg.select(-sin, sin), cos_neg.select(-cos, cos))
}

/// Entry (k, j) of the rotation `I + s K + (1 - c) K^2` about the unit axis `a`.
#[inline(always)]
fn rodrigues(a: [f64; 3], s: f64x4, c: f64x4, k: usize, j: usize) -> f64x4 {
    let cross = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
    let k2 = a[k] * a[j] - if k == j { 1.0 } else { 0.0 };
    let identity = if k == j { 1.0 } else { 0.0 };
    f64x4::splat(identity) + s * cross[k][j] + (f64x4::splat(1.0) - c) * k2
}

/// The lane FK model of a chain and the buffers of one group.
#[derive(Clone, Debug)]
pub(super) struct Batch {
    joints: Vec<LaneJoint>,
    frames: Vec<Frame4>,
    /// Joint values of the group.
    q: Vec<f64x4>,
    sin_cos: Vec<(f64x4, f64x4)>,
    poses: Poses<f64x4>,
}

impl Batch {
    pub(super) fn new(chain: &Chain, model: &Model) -> Batch {
        let joints: Vec<LaneJoint> = chain
            .joints()
            .iter()
            .map(|j| {
                let a = j.axis();
                LaneJoint {
                    translation: j.origin().translation.vector.into(),
                    rotation: classify_rotation(j.origin().rotation.matrix()),
                    motion: classify_motion(j.kind(), [a.x, a.y, a.z]),
                    offset: j.offset(),
                }
            })
            .collect();
        let frames = vec![Frame4::splat(chain.base()); joints.len() + 1];
        Batch {
            q: vec![f64x4::ZERO; joints.len()],
            sin_cos: vec![(f64x4::ZERO, f64x4::ONE); joints.len()],
            frames,
            poses: Poses::new(model),
            joints,
        }
    }

    fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Frames 1..=dof from `self.q` (frame 0, the base, never changes).
    #[inline]
    fn forward_kinematics(&mut self) {
        // All sines and cosines first: they are independent, so they pipeline, while the
        // frame products below form one dependent chain.
        for ((q, joint), sc) in self.q.iter().zip(&self.joints).zip(&mut self.sin_cos) {
            *sc = sin_cos(*q + joint.offset);
        }
        for (i, joint) in self.joints.iter().enumerate() {
            let (done, rest) = self.frames.split_at_mut(i + 1);
            joint.apply(
                &done[i],
                &mut rest[0],
                self.q[i] + joint.offset,
                self.sin_cos[i],
            );
        }
    }

    fn group(&mut self, model: &Model, enabled: &[bool], stop: Stop, invalid: u32) -> u32 {
        self.forward_kinematics();
        invalid | model.collisions(enabled, self.frames.as_slice(), &mut self.poses, stop, ALL)
    }

    pub(super) fn first_collision(
        &mut self,
        model: &Model,
        enabled: &[bool],
        configs: &[f64],
    ) -> Option<usize> {
        let dof = self.dof();
        let count = configs.len() / dof;
        for start in (0..count).step_by(LANES) {
            let mut invalid = 0;
            for j in 0..dof {
                let lane = |l: usize| configs[(start + l).min(count - 1) * dof + j];
                let values = [lane(0), lane(1), lane(2), lane(3)];
                invalid |= non_finite(values);
                self.q[j] = f64x4::new(values);
            }
            let mask = self.group(model, enabled, Stop::First, invalid);
            if mask != 0 {
                return Some(start + mask.trailing_zeros() as usize);
            }
        }
        (!configs.len().is_multiple_of(dof)).then_some(count)
    }

    pub(super) fn edge_is_free(
        &mut self,
        model: &Model,
        enabled: &[bool],
        from: &[f64],
        to: &[f64],
        states: usize,
    ) -> bool {
        let dof = self.dof();
        if from.len() != dof || to.len() != dof || !from.iter().chain(to).all(|v| v.is_finite()) {
            return false;
        }
        let n = states.max(1);
        let groups = n.div_ceil(LANES);
        // Group g holds states g + l * groups (0-based): each group samples the whole
        // edge, and the last group, checked first, holds `to`.
        for g in (0..groups).rev() {
            let t: [f64; LANES] =
                std::array::from_fn(|l| ((g + l * groups).min(n - 1) + 1) as f64 / n as f64);
            let t = f64x4::new(t);
            for j in 0..dof {
                self.q[j] = f64x4::splat(from[j]) + t * (to[j] - from[j]);
            }
            if self.group(model, enabled, Stop::Any, 0) != 0 {
                return false;
            }
        }
        true
    }

    /// Frames of lane `lane` after the last group, for tests against the scalar FK.
    #[cfg(test)]
    fn lane_frame(&self, frame: usize, lane: usize) -> IsometryMatrix3<f64> {
        let f = &self.frames[frame];
        let m = nalgebra::Matrix3::from_fn(|r, c| f.r[c][r].to_array()[lane]);
        let t = nalgebra::Vector3::from_fn(|r, _| f.t[r].to_array()[lane]);
        IsometryMatrix3::from_parts(t.into(), nalgebra::Rotation3::from_matrix_unchecked(m))
    }
}

fn non_finite(values: [f64; LANES]) -> u32 {
    values
        .iter()
        .enumerate()
        .filter(|(_, v)| !v.is_finite())
        .fold(0, |m, (l, _)| m | 1 << l)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scene;
    use reach_kinematics::robots;

    fn check_chain(chain: &Chain) {
        let ball = crate::Primitive::at(crate::Shape::sphere(0.1).unwrap(), [0.0; 3]);
        let mut geometry = crate::RobotGeometry::new();
        geometry
            .add_body(crate::Body::new(
                "tip",
                chain.links().last().unwrap().name(),
                vec![ball],
            ))
            .unwrap();
        let model = Model::build(chain, &geometry, &Scene::new(), &Default::default()).unwrap();
        let mut batch = Batch::new(chain, &model);
        let mut data = chain.new_data();
        let lanes: Vec<Vec<f64>> = (0..4)
            .map(|l| {
                (0..chain.dof())
                    .map(|j| ((l * 7 + j * 3) as f64 * 0.731).sin() * 2.5)
                    .collect()
            })
            .collect();
        for (j, slot) in batch.q.iter_mut().enumerate() {
            *slot = f64x4::new(std::array::from_fn(|l| lanes[l][j]));
        }
        batch.forward_kinematics();
        for (l, q) in lanes.iter().enumerate() {
            chain.update_frames(q, &mut data).unwrap();
            for (f, expected) in data.frames().iter().enumerate() {
                let got = batch.lane_frame(f, l);
                let err = (got.to_homogeneous() - expected.to_homogeneous())
                    .abs()
                    .max();
                assert!(err < 1e-12, "frame {f} lane {l}: {err:e}");
            }
        }
    }

    #[test]
    fn lane_fk_equals_scalar_fk_for_urdf_and_dh_pandas() {
        check_chain(&robots::panda());
        check_chain(&robots::panda_dh());
    }

    #[test]
    fn origin_rotations_are_classified() {
        let quarter = nalgebra::Rotation3::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
        assert!(matches!(
            classify_rotation(quarter.matrix()),
            OriginRotation::Permutation { .. }
        ));
        let odd = nalgebra::Rotation3::from_euler_angles(0.3, 0.0, 0.0);
        assert!(matches!(
            classify_rotation(odd.matrix()),
            OriginRotation::General(_)
        ));
        assert!(
            matches!(classify_motion(JointKind::Revolute, [0.0, 0.0, -1.0]), Motion::Principal { axis: 2, sign } if sign < 0.0)
        );
    }
}

#[cfg(test)]
mod sin_cos_tests {
    #[test]
    fn lane_sin_cos_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in -20_000..20_000 {
            let base = f64::from(i) * 1.0e-3;
            let x = wide::f64x4::new([base, base + 0.25, -base * 3.1, base * 50.0]);
            let (s, c) = super::sin_cos(x);
            for (l, v) in x.to_array().into_iter().enumerate() {
                worst = worst
                    .max((s.to_array()[l] - v.sin()).abs())
                    .max((c.to_array()[l] - v.cos()).abs());
            }
        }
        assert!(worst < 1e-15, "worst deviation {worst:e}");
        let (s, _) = super::sin_cos(wide::f64x4::new([1.0e7, f64::NAN, 0.0, -0.0]));
        assert_eq!(s.to_array()[0], 1.0e7f64.sin());
        assert!(s.to_array()[1].is_nan());
    }
}

#[cfg(test)]
mod timing {
    use super::*;

    #[inline(never)]
    fn lane_fk(batch: &mut Batch) {
        batch.forward_kinematics();
    }

    #[inline(never)]
    fn lane_collisions(batch: &mut Batch, model: &Model, enabled: &[bool]) -> u32 {
        model.collisions(
            enabled,
            batch.frames.as_slice(),
            &mut batch.poses,
            Stop::Any,
            ALL,
        )
    }

    #[inline(never)]
    fn scalar_collisions(
        model: &Model,
        enabled: &[bool],
        frames: &[IsometryMatrix3<f64>],
        poses: &mut Poses<f64>,
    ) -> u32 {
        model.collisions(enabled, frames, poses, Stop::Any, 1)
    }

    #[test]
    #[ignore]
    fn time_parts() {
        let chain = reach_kinematics::robots::panda();
        let geometry = crate::panda::geometry(&Default::default()).unwrap();
        let scene = crate::stacking_scene();
        let model = Model::build(&chain, &geometry, &scene, &Default::default()).unwrap();
        let mut batch = Batch::new(&chain, &model);
        let enabled = vec![true; scene.objects().len()];
        let from = reach_kinematics::robots::PANDA_NEUTRAL;
        let to = [-0.0518, -0.1349, 0.2504, -2.1594, 0.0372, 2.0284, 0.9654];
        let at = |t: f64, j: usize| from[j] + t * (to[j] - from[j]);
        for j in 0..7 {
            batch.q[j] = f64x4::new([at(0.25, j), at(0.5, j), at(0.75, j), at(1.0, j)]);
        }
        let n: u32 = std::env::var("N")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(200_000);
        let t = std::time::Instant::now();
        for _ in 0..n {
            lane_fk(&mut batch);
        }
        println!(
            "lane fk {:.1} ns per group",
            t.elapsed().as_nanos() as f64 / f64::from(n)
        );
        let t = std::time::Instant::now();
        for _ in 0..n {
            std::hint::black_box(lane_collisions(&mut batch, &model, &enabled));
        }
        println!(
            "lane collisions {:.1} ns per group",
            t.elapsed().as_nanos() as f64 / f64::from(n)
        );
        let mut poses = Poses::<f64>::new(&model);
        let mut data = chain.new_data();
        let mid: Vec<f64> = (0..7).map(|j| at(0.5, j)).collect();
        chain.update_frames(&mid, &mut data).unwrap();
        let t = std::time::Instant::now();
        for _ in 0..n {
            std::hint::black_box(scalar_collisions(
                &model,
                &enabled,
                data.frames(),
                &mut poses,
            ));
        }
        println!(
            "scalar collisions {:.1} ns",
            t.elapsed().as_nanos() as f64 / f64::from(n)
        );
    }
}
