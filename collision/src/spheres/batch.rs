//! Eight configurations at a time: forward kinematics in `f32x8` lanes (one configuration
//! a lane, joint sines and cosines computed in f64), then the sphere model's tests on the
//! lanes, over a batch or along an edge. Eight f32 lanes do twice the work of four f64
//! lanes per instruction; the f32 rounding (about 1e-6 m) is covered by growing every
//! robot radius by `Lane::MARGIN` (1e-5 m) in these lanes.

// Rows and columns of 3 x 3 frames read clearest as indices.
#![allow(clippy::needless_range_loop)]

use super::lanes::P3;
use super::model::{Frames, Model, Poses, Stop};
use super::sweep::{self, Sweep};
use nalgebra::IsometryMatrix3;
use reach_kinematics::{Chain, JointKind, JointSource};
use wide::f32x8;

/// The lane type of the batch.
type V = f32x8;
const LANES: usize = 8;
const ALL: u32 = (1 << LANES) - 1;
/// Edges of at most this many groups are checked in groups spread along the whole edge
/// (a short edge that collides is found in the first group or two); longer ones in
/// groups of consecutive states.
const SPREAD_GROUPS: usize = 4;
/// Entries this close to 0 or 1 make a rotation a signed permutation (URDF's `rpy` of
/// multiples of pi/2 leave ~6e-17 residues).
const EXACT: f64 = 1e-12;

/// A joint origin's rotation, specialised so most cost nothing.
#[derive(Clone, Copy, Debug)]
enum OriginRotation {
    /// Column `j` of the product is `sign[j]` times column `source[j]` of the parent.
    Permutation { source: [usize; 3], sign: [f32; 3] },
    /// `m[row][col]`.
    General([[f32; 3]; 3]),
}

/// How the joint moves its frame after the origin.
#[derive(Clone, Copy, Debug)]
enum Motion {
    /// Rotation about the principal axis `axis` (0, 1, 2 for x, y, z), the sine multiplied
    /// by `sign` for a negative axis.
    Principal { axis: usize, sign: f32 },
    /// Rotation about a unit axis.
    Axis([f32; 3]),
    /// Translation along a unit axis.
    Slide([f32; 3]),
}

#[derive(Clone, Copy, Debug)]
struct LaneJoint {
    /// The nonzero entries of the origin's translation (index, value), `moves` of them:
    /// most joint origins move along one axis or none.
    terms: [(usize, f32); 3],
    moves: usize,
    rotation: OriginRotation,
    motion: Motion,
    offset: f64,
}

impl LaneJoint {
    fn new(origin: &IsometryMatrix3<f64>, kind: JointKind, axis: [f64; 3], offset: f64) -> Self {
        let translation: [f32; 3] = origin.translation.vector.map(|v| v as f32).into();
        let mut terms = [(0, 0.0); 3];
        let mut moves = 0;
        for (k, &v) in translation.iter().enumerate() {
            if v != 0.0 {
                terms[moves] = (k, v);
                moves += 1;
            }
        }
        LaneJoint {
            terms,
            moves,
            rotation: classify_rotation(origin.rotation.matrix()),
            motion: classify_motion(kind, axis),
            offset,
        }
    }
}

/// A frame off the base-to-tip path (a finger): `frames[parent] * origin * motion(value)`,
/// `value = multiplier * source + offset`, the source a chain joint's lane or an extra
/// joint's position (the same in every lane).
#[derive(Clone, Copy, Debug)]
struct LaneExtra {
    joint: LaneJoint,
    parent: usize,
    source: JointSource,
    multiplier: f64,
    offset: f64,
    rotational: bool,
}

/// A frame in lanes: `r[col][row]`, translation `t[row]`.
#[derive(Clone, Copy, Debug)]
struct Frame8 {
    r: [[V; 3]; 3],
    t: [V; 3],
}

impl Frame8 {
    fn splat(pose: &IsometryMatrix3<f64>) -> Frame8 {
        let m = pose.rotation.matrix();
        Frame8 {
            r: std::array::from_fn(|c| std::array::from_fn(|r| V::splat(m[(r, c)] as f32))),
            t: std::array::from_fn(|r| V::splat(pose.translation.vector[r] as f32)),
        }
    }
}

impl Frames<V> for [Frame8] {
    #[inline(always)]
    fn transform(&self, frame: usize, p: [f64; 3]) -> P3<V> {
        let f = &self[frame];
        let p = p.map(|v| v as f32);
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
            return general(m);
        }
        (source[col], sign[col]) = (big[0], m[(big[0], col)].signum() as f32);
    }
    let mut seen = [false; 3];
    source.iter().for_each(|&k| seen[k] = true);
    if seen.iter().all(|&s| s) {
        OriginRotation::Permutation { source, sign }
    } else {
        general(m)
    }
}

fn general(m: &nalgebra::Matrix3<f64>) -> OriginRotation {
    OriginRotation::General(std::array::from_fn(|r| {
        std::array::from_fn(|c| m[(r, c)] as f32)
    }))
}

fn classify_motion(kind: JointKind, axis: [f64; 3]) -> Motion {
    let axis32 = axis.map(|v| v as f32);
    if kind == JointKind::Prismatic {
        return Motion::Slide(axis32);
    }
    for k in 0..3 {
        if (axis[k].abs() - 1.0).abs() < EXACT {
            return Motion::Principal {
                axis: k,
                sign: axis[k].signum() as f32,
            };
        }
    }
    Motion::Axis(axis32)
}

impl LaneJoint {
    /// `out <- parent * origin * motion(value)`, where `(s, c)` is the sine and cosine of
    /// `value` (unused for prismatic joints). Writes element by element: whole-frame copies
    /// would go through memcpy.
    #[inline(always)]
    fn apply(&self, p: &Frame8, out: &mut Frame8, value: V, (s, c): (V, V)) {
        out.t = p.t;
        for &(k, o) in &self.terms[..self.moves] {
            for row in 0..3 {
                out.t[row] += p.r[k][row] * o;
            }
        }
        if let (
            OriginRotation::Permutation { source, sign },
            Motion::Principal { axis, sign: turn },
        ) = (self.rotation, self.motion)
        {
            // The permutation and the turn in one pass: columns (u, v) after the axis,
            // u = sign[a] p[source[a]] and v likewise, become (c u + s v, c v - s u).
            let (a, b) = [(1, 2), (2, 0), (0, 1)][axis];
            let (pa, pb, px) = (p.r[source[a]], p.r[source[b]], p.r[source[axis]]);
            let s = s * turn;
            let (ca, sa, cb, sb) = (c * sign[a], s * sign[a], c * sign[b], s * sign[b]);
            for i in 0..3 {
                out.r[a][i] = pa[i] * ca + pb[i] * sb;
                out.r[b][i] = pb[i] * cb - pa[i] * sa;
                out.r[axis][i] = px[i] * sign[axis];
            }
            return;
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
                    let m: [V; 3] = std::array::from_fn(|k| rodrigues(a, s, c, k, col));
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
fn mix<const A: usize, const B: usize>(r: &mut [[V; 3]; 3], s: V, c: V) {
    let (ca, cb) = (r[A], r[B]);
    for i in 0..3 {
        r[A][i] = ca[i] * c + cb[i] * s;
        r[B][i] = cb[i] * c - ca[i] * s;
    }
}

// pi/2 in three f32 parts (Cody and Waite): `x - k pi/2` keeps about 1e-9 rad for |k|
// below a few hundred. Minimax coefficients of sin and cos on [-pi/4, pi/4] (Cephes'
// sinf and cosf, about 1e-7 relative).
const PIO2_1: f32 = 1.570_312_5;
const PIO2_2: f32 = 4.837_513e-4;
const PIO2_3: f32 = 7.549_79e-8;
const SIN: [f32; 3] = [-1.666_665_5e-1, 8.332_161e-3, -1.951_529_6e-4];
const COS: [f32; 3] = [4.166_664_6e-2, -1.388_731_6e-3, 2.443_315_7e-5];
/// Adding and subtracting 1.5 * 2^23 rounds an f32 to the nearest integer with plain adds.
const ROUNDER: f32 = 12_582_912.0;
/// Beyond this the f32 reduction loses accuracy; such lanes go through f64 libm.
const REDUCTION_LIMIT: f32 = 256.0;

#[cold]
#[inline(never)]
fn libm_sin_cos(x: V) -> (V, V) {
    let lanes = x.to_array().map(|v| f64::from(v).sin_cos());
    (
        V::new(lanes.map(|l| l.0 as f32)),
        V::new(lanes.map(|l| l.1 as f32)),
    )
}

#[inline(always)]
fn round(x: V) -> V {
    (x + ROUNDER) - ROUNDER
}

/// `(sin x, cos x)` per lane: one range reduction to [-pi/4, pi/4], two polynomials and a
/// quadrant swap, all in plain vector arithmetic (no integer lanes).
#[inline(always)]
fn sin_cos(x: V) -> (V, V) {
    if x.abs().simd_gt(V::splat(REDUCTION_LIMIT)).any() {
        return libm_sin_cos(x);
    }
    let k = round(x * std::f32::consts::FRAC_2_PI);
    let r = ((x - k * PIO2_1) - k * PIO2_2) - k * PIO2_3;
    let z = r * r;
    let s = r + r * z * (V::splat(SIN[0]) + z * (V::splat(SIN[1]) + z * SIN[2]));
    let c = V::ONE - z * 0.5 + z * z * (V::splat(COS[0]) + z * (V::splat(COS[1]) + z * COS[2]));
    // Quadrant t = k mod 4; k / 4 - 0.375 is never a tie, so it rounds to floor(k / 4).
    let t = k - round(k * 0.25 - 0.375) * 4.0;
    let one = t.simd_eq(V::ONE);
    let three = t.simd_eq(V::splat(3.0));
    let swap = one | three;
    let (sin, cos) = (swap.select(c, s), swap.select(s, c));
    let sin_neg = t.simd_ge(V::splat(2.0));
    let cos_neg = one | t.simd_eq(V::splat(2.0));
    (sin_neg.select(-sin, sin), cos_neg.select(-cos, cos))
}

/// Entry (k, j) of the rotation `I + s K + (1 - c) K^2` about the unit axis `a`.
#[inline(always)]
fn rodrigues(a: [f32; 3], s: V, c: V, k: usize, j: usize) -> V {
    let cross = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
    let k2 = a[k] * a[j] - if k == j { 1.0 } else { 0.0 };
    let identity = if k == j { 1.0 } else { 0.0 };
    V::splat(identity) + s * cross[k][j] + (V::ONE - c) * k2
}

/// The lane FK model of a chain and the buffers of one group.
#[derive(Clone, Debug)]
pub(super) struct Batch {
    joints: Vec<LaneJoint>,
    extras: Vec<LaneExtra>,
    /// Positions of the chain's extra joints (the checker's chain data holds the same).
    extra_positions: Vec<f64>,
    frames: Vec<Frame8>,
    /// Joint values of the group, offsets not yet added.
    q: Vec<V>,
    sin_cos: Vec<(V, V)>,
    poses: Poses<V>,
    pub(super) sweep: Sweep,
}

impl Batch {
    pub(super) fn new(chain: &Chain, model: &Model) -> Batch {
        let joints: Vec<LaneJoint> = chain
            .joints()
            .iter()
            .map(|j| {
                let a = j.axis();
                LaneJoint::new(j.origin(), j.kind(), [a.x, a.y, a.z], j.offset())
            })
            .collect();
        let extras: Vec<LaneExtra> = chain
            .extra_frames()
            .iter()
            .map(|e| {
                let a = e.axis();
                LaneExtra {
                    joint: LaneJoint::new(e.origin(), e.kind(), [a.x, a.y, a.z], 0.0),
                    parent: e.parent_frame(),
                    source: e.source(),
                    multiplier: e.multiplier(),
                    offset: e.offset(),
                    rotational: e.kind().is_rotational(),
                }
            })
            .collect();
        let frames = vec![Frame8::splat(chain.base()); joints.len() + 1 + extras.len()];
        Batch {
            extras,
            extra_positions: chain
                .extra_joints()
                .iter()
                .map(|j| j.default_position())
                .collect(),
            q: vec![V::ZERO; joints.len()],
            sin_cos: vec![(V::ZERO, V::ONE); joints.len()],
            frames,
            poses: Poses::new(model),
            sweep: Sweep::default(),
            joints,
        }
    }

    fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Takes the extra joints' positions (as many as the chain has; others are ignored).
    pub(super) fn set_extra_positions(&mut self, values: &[f64]) {
        for (slot, v) in self.extra_positions.iter_mut().zip(values) {
            *slot = *v;
        }
    }

    /// Frames 1..=dof from `self.q` (frame 0, the base, never changes).
    #[inline]
    fn forward_kinematics(&mut self) {
        // All sines and cosines first: they are independent, so they pipeline, while the
        // frame products below form one dependent chain.
        for ((q, joint), sc) in self.q.iter().zip(&self.joints).zip(&mut self.sin_cos) {
            *sc = sin_cos(*q + joint.offset as f32);
        }
        for (i, joint) in self.joints.iter().enumerate() {
            let (done, rest) = self.frames.split_at_mut(i + 1);
            let value = self.q[i] + joint.offset as f32;
            joint.apply(&done[i], &mut rest[0], value, self.sin_cos[i]);
        }
        if !self.extras.is_empty() {
            self.extra_frames();
        }
    }

    /// The frames off the path, after the chain's (each rides on an earlier frame).
    #[inline(never)]
    fn extra_frames(&mut self) {
        let first = self.dof() + 1;
        for (k, e) in self.extras.iter().enumerate() {
            let value = match e.source {
                JointSource::Chain(i) => self.q[i] * e.multiplier as f32 + e.offset as f32,
                JointSource::Extra(i) => {
                    let v = e.multiplier * self.extra_positions.get(i).copied().unwrap_or(0.0);
                    V::splat((v + e.offset) as f32)
                }
            };
            let sc = if e.rotational {
                sin_cos(value)
            } else {
                (V::ZERO, V::ONE)
            };
            let (done, rest) = self.frames.split_at_mut(first + k);
            e.joint.apply(&done[e.parent], &mut rest[0], value, sc);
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
                let values: [f64; LANES] =
                    std::array::from_fn(|l| configs[(start + l).min(count - 1) * dof + j]);
                invalid |= non_finite(values);
                self.q[j] = V::new(values.map(|v| v as f32));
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
        if let Some(free) = self.swept(model, enabled, from, to, n) {
            return free;
        }
        let groups = n.div_ceil(LANES);
        let fraction = |k: usize| (k.min(n - 1) + 1) as f64 / n as f64;
        if groups <= SPREAD_GROUPS {
            // Group g holds states g + l * groups (0-based): each group samples the whole
            // edge, and the last group, checked first, holds `to`.
            return (0..groups)
                .rev()
                .all(|g| self.states_free(model, enabled, from, to, |l| fraction(g + l * groups)));
        }
        // A long edge: first eight states spread along it (the last is `to`), then groups of
        // eight consecutive states (8 g + 1 ..= 8 g + 8), close configurations whose lanes'
        // boxes stay small, so few obstacles and body pairs come near them; coarse to fine
        // along the edge, so a collision anywhere is found after few groups.
        let spread = |l: usize| fraction(((l + 1) * n).div_ceil(LANES) - 1);
        self.states_free(model, enabled, from, to, spread)
            && coarse_to_fine(groups)
                .all(|g| self.states_free(model, enabled, from, to, |l| fraction(g * LANES + l)))
    }

    /// Whether the eight states `from + t(l) (to - from)` are free.
    #[inline]
    fn states_free(
        &mut self,
        model: &Model,
        enabled: &[bool],
        from: &[f64],
        to: &[f64],
        t: impl Fn(usize) -> f64,
    ) -> bool {
        self.set_states(from, to, std::array::from_fn(t));
        self.group(model, enabled, Stop::Any, 0) == 0
    }

    /// Lane `l` holds `from + t[l] (to - from)`.
    #[inline]
    fn set_states(&mut self, from: &[f64], to: &[f64], t: [f64; LANES]) {
        for j in 0..self.dof() {
            self.q[j] = V::new(t.map(|t| (from[j] + t * (to[j] - from[j])) as f32));
        }
    }

    /// The answer of the plain check of the `n` states of an edge, found by proving
    /// stretches of it free at once ([`sweep`]): `None` where that cannot pay (the model has
    /// no speed bounds, or the states are too far apart for a stretch to stay within
    /// [`sweep::MAX_GROWTH`]).
    fn swept(
        &mut self,
        model: &Model,
        enabled: &[bool],
        from: &[f64],
        to: &[f64],
        n: usize,
    ) -> Option<bool> {
        let rates = model.rates.as_ref()?;
        // Most edges of a search are too coarse to sweep: the bound decides that cheaply.
        sweep::longest_stretch(n, rates.fastest_bound(from, to))?;
        let fastest = self.sweep.set_edge(model, rates, from, to);
        let mut len = sweep::longest_stretch(n, fastest)?;
        let mut stretches = std::mem::take(&mut self.sweep.stretches);
        let mut next = std::mem::take(&mut self.sweep.next);
        stretches.clear();
        stretches.extend(
            (1..=n)
                .step_by(len)
                .map(|a| (a as u32, (a + len - 1).min(n) as u32)),
        );
        let at = |k: u32| f64::from(k) / n as f64;
        let free = loop {
            if len < sweep::MIN_STRETCH {
                break self.stretch_states_free(model, enabled, from, to, &stretches, at);
            }
            self.sweep.grow(model, (len - 1) as f64 / (2 * n) as f64);
            let shorter = len / sweep::SPLIT;
            next.clear();
            for chunk in stretches.chunks(LANES) {
                let mid = |l: usize| {
                    let (a, b) = chunk[l.min(chunk.len() - 1)];
                    0.5 * (at(a) + at(b))
                };
                self.set_states(from, to, std::array::from_fn(mid));
                self.forward_kinematics();
                let radii = &self.sweep.radii;
                let frames = self.frames.as_slice();
                let mask =
                    model.collisions_with(radii, enabled, frames, &mut self.poses, Stop::All, ALL);
                for (l, &(a, b)) in chunk.iter().enumerate() {
                    if mask & (1 << l) == 0 {
                        continue;
                    }
                    if shorter < sweep::MIN_STRETCH {
                        next.push((a, b));
                    } else {
                        let step = shorter as u32;
                        next.extend((a..=b).step_by(shorter).map(|s| (s, (s + step - 1).min(b))));
                    }
                }
            }
            std::mem::swap(&mut stretches, &mut next);
            if stretches.is_empty() {
                break true;
            }
            len = shorter;
        };
        self.sweep.stretches = stretches;
        self.sweep.next = next;
        Some(free)
    }

    /// Whether every state of `stretches` (1-based state indices, state `k` at `at(k)`) is
    /// free, eight at a time.
    fn stretch_states_free(
        &mut self,
        model: &Model,
        enabled: &[bool],
        from: &[f64],
        to: &[f64],
        stretches: &[(u32, u32)],
        at: impl Fn(u32) -> f64,
    ) -> bool {
        let mut t = [0.0; LANES];
        let mut filled = 0;
        for k in stretches.iter().flat_map(|&(a, b)| a..=b) {
            t[filled] = at(k);
            filled += 1;
            if filled == LANES {
                if !self.states_free(model, enabled, from, to, |l| t[l]) {
                    return false;
                }
                filled = 0;
            }
        }
        filled == 0 || self.states_free(model, enabled, from, to, |l| t[l.min(filled - 1)])
    }

    /// Frames of lane `lane` after the last group, for tests against the scalar FK.
    #[cfg(test)]
    fn lane_frame(&self, frame: usize, lane: usize) -> IsometryMatrix3<f64> {
        let f = &self.frames[frame];
        let m = nalgebra::Matrix3::from_fn(|r, c| f64::from(f.r[c][r].to_array()[lane]));
        let t = nalgebra::Vector3::from_fn(|r, _| f64::from(f.t[r].to_array()[lane]));
        IsometryMatrix3::from_parts(t.into(), nalgebra::Rotation3::from_matrix_unchecked(m))
    }
}

/// `groups - 1`, then the others in bit-reversed order (0, a half, the quarters, ...).
fn coarse_to_fine(groups: usize) -> impl Iterator<Item = usize> {
    let p = groups.max(1).next_power_of_two();
    let bits = p.trailing_zeros();
    let reversed = move |i: usize| match bits {
        0 => 0,
        _ => i.reverse_bits() >> (usize::BITS - bits),
    };
    let last = groups.saturating_sub(1);
    std::iter::once(last)
        .filter(move |_| groups > 0)
        .chain((0..p).map(reversed).filter(move |&g| g < last))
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
        if let Some(j) = chain.extra_joints().first() {
            let open = 0.5 * (j.limits().lower + j.limits().upper);
            chain.set_extra_position(&mut data, j.name(), open).unwrap();
            batch.set_extra_positions(data.extra_positions());
        }
        let lanes: Vec<Vec<f64>> = (0..4)
            .map(|l| {
                (0..chain.dof())
                    .map(|j| ((l * 7 + j * 3) as f64 * 0.731).sin() * 2.5)
                    .collect()
            })
            .collect();
        for (j, slot) in batch.q.iter_mut().enumerate() {
            let values: [f64; LANES] =
                std::array::from_fn(|l| lanes[l % 4][j] * if l < 4 { 1.0 } else { -0.5 });
            *slot = V::new(values.map(|v| v as f32));
        }
        batch.forward_kinematics();
        for l in 0..LANES {
            // The lanes hold the f32 joint values; compare with exactly those.
            let q: Vec<f64> = lanes[l % 4]
                .iter()
                .map(|v| f64::from((v * if l < 4 { 1.0 } else { -0.5 }) as f32))
                .collect();
            chain.update_frames(&q, &mut data).unwrap();
            for (f, expected) in data.frames().iter().enumerate() {
                let got = batch.lane_frame(f, l);
                let err = (got.to_homogeneous() - expected.to_homogeneous())
                    .abs()
                    .max();
                // f32 lanes: well within Lane::MARGIN.
                assert!(err < 1e-6, "frame {f} lane {l}: {err:e}");
            }
        }
    }

    #[test]
    fn lane_fk_equals_scalar_fk_for_urdf_and_dh_pandas() {
        check_chain(&robots::panda());
        check_chain(&robots::panda_dh());
    }

    /// Franka's URDF with its prismatic fingers (extra frames driven by an extra joint,
    /// one a mimic) and a revolute link off the path that follows joint 7 (a mimic of a
    /// chain joint, with multiplier and offset).
    #[test]
    fn lane_fk_includes_extra_frames() {
        let xml = robots::PANDA_URDF.replace(
            "</robot>",
            r#"<link name="spinner"/>
               <joint name="spin" type="revolute"><parent link="panda_hand"/><child link="spinner"/>
                 <origin xyz="0.01 0.02 0.03" rpy="0.1 0.2 0.3"/><axis xyz="0 1 0"/>
                 <limit lower="-3" upper="3" effort="1" velocity="1"/>
                 <mimic joint="panda_joint7" multiplier="-0.5" offset="0.25"/></joint>
               </robot>"#,
        );
        let chain = Chain::from_urdf_str(&xml, "panda_link0", "panda_hand_tcp").unwrap();
        assert_eq!(chain.extra_frames().len(), 3);
        check_chain(&chain);
    }

    #[test]
    fn groups_are_visited_once_coarse_to_fine() {
        for groups in 0..40 {
            let order: Vec<usize> = coarse_to_fine(groups).collect();
            let mut sorted = order.clone();
            sorted.sort();
            assert_eq!(sorted, (0..groups).collect::<Vec<_>>(), "{groups}");
            if groups > 2 {
                assert_eq!(order[..2], [groups - 1, 0]);
            }
        }
        assert_eq!(coarse_to_fine(5).collect::<Vec<_>>(), [4, 0, 2, 1, 3]);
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
    use super::V;

    #[test]
    fn lane_sin_cos_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in -20_000..20_000 {
            let base = i as f32 * 1.0e-3;
            let x = V::new([
                base,
                base + 0.25,
                -base * 3.1,
                base * 5.0,
                base * 0.5,
                -base,
                base + 1.0,
                base * 12.0,
            ]);
            let (s, c) = super::sin_cos(x);
            for (l, v) in x.to_array().into_iter().enumerate() {
                let v = f64::from(v);
                worst = worst
                    .max((f64::from(s.to_array()[l]) - v.sin()).abs())
                    .max((f64::from(c.to_array()[l]) - v.cos()).abs());
            }
        }
        assert!(worst < 3e-7, "worst deviation {worst:e}");
        let (s, _) = super::sin_cos(V::new([1.0e7, f32::NAN, 0.0, -0.0, 1.0, 2.0, 3.0, 4.0]));
        assert_eq!(s.to_array()[0], 1.0e7f64.sin() as f32);
        assert!(s.to_array()[1].is_nan());
    }
}
