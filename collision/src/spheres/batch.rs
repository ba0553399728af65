//! Four configurations at a time: forward kinematics in `f64x4` lanes (one configuration a
//! lane), then the sphere model's tests on lanes, over a batch or along an edge.

use super::lanes::P3;
use super::{Frames, Model, Poses, Stop};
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
    /// Rotation about a principal axis: columns `(u, v)` become `(c u + s v, c v - s u)`
    /// with `s` multiplied by `sign`.
    Principal { u: usize, v: usize, sign: f64 },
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
    OriginRotation::Permutation { source, sign }
}

fn classify_motion(kind: JointKind, axis: [f64; 3]) -> Motion {
    if kind == JointKind::Prismatic {
        return Motion::Slide(axis);
    }
    // The pair of columns a rotation about axis k mixes, in cyclic order.
    for (k, (u, v)) in [(0, (1, 2)), (1, (2, 0)), (2, (0, 1))] {
        if (axis[k].abs() - 1.0).abs() < EXACT {
            return Motion::Principal {
                u,
                v,
                sign: axis[k].signum(),
            };
        }
    }
    Motion::Axis(axis)
}

impl LaneJoint {
    #[inline(always)]
    fn apply(&self, parent: &Frame4, value: f64x4) -> Frame4 {
        let p = parent;
        let o = self.translation;
        let t = std::array::from_fn(|row| {
            p.t[row] + p.r[0][row] * o[0] + p.r[1][row] * o[1] + p.r[2][row] * o[2]
        });
        let mut r = match self.rotation {
            OriginRotation::Permutation { source, sign } => {
                std::array::from_fn(|c| p.r[source[c]].map(|x| x * sign[c]))
            }
            OriginRotation::General(m) => mat_mul(&p.r, |k, c| f64x4::splat(m[k][c])),
        };
        let mut frame = Frame4 { r, t };
        match self.motion {
            Motion::Principal { u, v, sign } => {
                let (s, c) = value.sin_cos();
                let s = s * sign;
                let (cu, cv) = (r[u], r[v]);
                r[u] = std::array::from_fn(|i| cu[i] * c + cv[i] * s);
                r[v] = std::array::from_fn(|i| cv[i] * c - cu[i] * s);
                frame.r = r;
            }
            Motion::Axis(a) => {
                let (s, c) = value.sin_cos();
                frame.r = mat_mul(&r, |k, j| rodrigues(a, s, c, k, j));
            }
            Motion::Slide(a) => {
                for (row, t) in frame.t.iter_mut().enumerate() {
                    *t += (r[0][row] * a[0] + r[1][row] * a[1] + r[2][row] * a[2]) * value;
                }
            }
        }
        frame
    }
}

/// `r * m` with `r[col][row]` and `m(k, col)` given entry by entry.
#[inline(always)]
fn mat_mul(r: &[[f64x4; 3]; 3], m: impl Fn(usize, usize) -> f64x4) -> [[f64x4; 3]; 3] {
    std::array::from_fn(|c| {
        let (m0, m1, m2) = (m(0, c), m(1, c), m(2, c));
        std::array::from_fn(|row| r[0][row] * m0 + r[1][row] * m1 + r[2][row] * m2)
    })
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
    q: Vec<f64x4>,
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
        for (i, joint) in self.joints.iter().enumerate() {
            let value = self.q[i] + joint.offset;
            self.frames[i + 1] = joint.apply(&self.frames[i], value);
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
            matches!(classify_motion(JointKind::Revolute, [0.0, 0.0, -1.0]), Motion::Principal { u: 0, v: 1, sign } if sign < 0.0)
        );
    }
}
