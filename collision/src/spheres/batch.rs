//! Eight configurations at a time: forward kinematics in `f32x8` lanes (one configuration
//! a lane, joint sines and cosines computed in f64), then the sphere model's tests on the
//! lanes, over a batch or along an edge. Eight f32 lanes do twice the work of four f64
//! lanes per instruction; the f32 rounding (about 1e-6 m) is covered by growing every
//! robot radius by `Lane::MARGIN` (1e-5 m) in these lanes.
//!
//! Two copies of the same generic code: `wide::f32x8` lanes in the default build (two SSE2
//! halves an op; `wide` fixes its width at compile time), and `A8` lanes
//! (one AVX register, each op one instruction) inside a `#[target_feature(enable =
//! "avx2,fma")]` function, chosen once per `Batch` when the CPU has AVX2 and FMA. Everything
//! below that function is `#[inline(always)]` in optimised builds and closure-free where it
//! matters, so it is all compiled with AVX2 (a function or closure left out of line would be
//! compiled for SSE2, and would call `A8`'s instructions one function call each). The check
//! of one group, the bulk of the code, is the exception: one out-of-line copy per lane type
//! ([`GroupCheck`]), the AVX2 one its own `#[target_feature]` function, which the loops call.
//! Builds with debug assertions (the dev and test profiles) leave the larger of those
//! functions to the compiler's own inlining: forced into both copies, they made this crate's
//! opt-level 1 build 11x slower (13 s against 2 min 26 s, without incremental compilation as
//! in CI), and the answers do not depend on it. Both copies do the same IEEE operations in
//! the same order, except that the AVX2 one fuses each multiply-add (`Lane::mul_add`:
//! one rounding where the default build has two), well within the lanes' margin.

// Rows and columns of 3 x 3 frames read clearest as indices.
#![allow(clippy::needless_range_loop)]

#[cfg(not(target_arch = "x86_64"))]
use super::lanes::F8;
use super::lanes::{LANE_BITS, LANES, Lanes8, P3};
use super::model::{Frames, Model, Poses, Radii, Stop};
use super::sweep::{self, Sweep};
use nalgebra::IsometryMatrix3;
use reach_kinematics::{Chain, JointKind, JointSource};

/// The lane type of the default (SSE2) path: `wide`'s, two 128-bit halves an op.
type Narrow = wide::f32x8;
/// The lane type of the AVX2 copy: one AVX register, an instruction an op.
#[cfg(target_arch = "x86_64")]
type Wide = super::avx::A8;
/// Other architectures have no AVX2 copy (the batch's `wide` buffers go unused there).
#[cfg(not(target_arch = "x86_64"))]
type Wide = F8;
const ALL: u32 = LANE_BITS;
/// Edges of at most this many groups are checked as one group spread along the whole edge
/// (which finds nearly every blocked edge), then the rest of their states in order, eight
/// at a time; longer ones as one spread group, then groups of consecutive states coarse to
/// fine along the edge.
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
    /// Set for a signed-permutation origin and a principal-axis turn (nearly every arm
    /// joint): [`LaneJoint::apply`] then runs a copy with the columns it reads fixed at
    /// compile time.
    turn: Option<Turn>,
    /// The origin's translation (zeros included), for [`LaneJoint::turn_frame`].
    translation: [f32; 3],
    /// The joint's offset in `f32`, as the lanes add it.
    offset: f32,
}

/// What [`LaneJoint::turn_frame`] needs beyond its constants.
#[derive(Clone, Copy, Debug)]
struct Turn {
    /// `axis * 6 +` the permutation's index in [`PERMUTATIONS`].
    code: u8,
    /// The origin's column signs.
    sign: [f32; 3],
    /// The sign of the joint axis.
    turn: f32,
}

/// The permutations of three columns, in the order of [`LaneJoint::turn`]'s codes.
const PERMUTATIONS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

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
        let rotation = classify_rotation(origin.rotation.matrix());
        let motion = classify_motion(kind, axis);
        let turn = match (rotation, motion) {
            (
                OriginRotation::Permutation { source, sign },
                Motion::Principal { axis, sign: turn },
            ) => PERMUTATIONS
                .iter()
                .position(|p| *p == source)
                .map(|p| Turn {
                    code: (axis * 6 + p) as u8,
                    sign,
                    turn,
                }),
            _ => None,
        };
        LaneJoint {
            terms,
            moves,
            rotation,
            motion,
            turn,
            translation,
            offset: offset as f32,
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
struct Frame8<V> {
    r: [[V; 3]; 3],
    t: [V; 3],
}

impl<V: Lanes8> Frame8<V> {
    fn splat(pose: &IsometryMatrix3<f64>) -> Frame8<V> {
        let m = pose.rotation.matrix();
        Frame8 {
            r: std::array::from_fn(|c| std::array::from_fn(|r| V::splat32(m[(r, c)] as f32))),
            t: std::array::from_fn(|r| V::splat32(pose.translation.vector[r] as f32)),
        }
    }
}

impl<V: Lanes8> Frames<V> for [Frame8<V>] {
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn transform(&self, frame: usize, _: [f64; 3], p: [f32; 3], out: &mut P3<V>) {
        let f = &self[frame];
        // Written out, not `array::from_fn`: its closure is not always inlined, and this
        // must be inlined all the way into the AVX2 copy.
        let p = p.map(V::splat32);
        for row in 0..3 {
            out[row] = column_sum(&f.r, row, p, f.t[row]);
        }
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
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn apply<V: Lanes8>(&self, p: &Frame8<V>, out: &mut Frame8<V>, value: V, (s, c): (V, V)) {
        if let Some(Turn { code, sign, turn }) = self.turn {
            // One arm per axis and permutation: the columns are constants in each.
            macro_rules! turns {
                ($($code:literal => $ax:literal, $p0:literal, $p1:literal, $p2:literal;)*) => {
                    match code {
                        $($code => return self.turn_frame::<V, $ax, $p0, $p1, $p2>(
                            p, out, (sign, turn), (s, c)
                        ),)*
                        _ => {}
                    }
                };
            }
            turns! {
                0 => 0, 0, 1, 2; 1 => 0, 0, 2, 1; 2 => 0, 1, 0, 2;
                3 => 0, 1, 2, 0; 4 => 0, 2, 0, 1; 5 => 0, 2, 1, 0;
                6 => 1, 0, 1, 2; 7 => 1, 0, 2, 1; 8 => 1, 1, 0, 2;
                9 => 1, 1, 2, 0; 10 => 1, 2, 0, 1; 11 => 1, 2, 1, 0;
                12 => 2, 0, 1, 2; 13 => 2, 0, 2, 1; 14 => 2, 1, 0, 2;
                15 => 2, 1, 2, 0; 16 => 2, 2, 0, 1; 17 => 2, 2, 1, 0;
            }
        }
        out.t = p.t;
        for &(k, o) in &self.terms[..self.moves] {
            let o = V::splat32(o);
            for row in 0..3 {
                out.t[row] = p.r[k][row].mul_add(o, out.t[row]);
            }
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
                    let m = [m[0][col], m[1][col], m[2][col]].map(V::splat32);
                    for row in 0..3 {
                        out.r[col][row] = row_times(&p.r, row, m);
                    }
                }
            }
        }
        match self.motion {
            Motion::Principal { axis, sign } => {
                let s = s * sign;
                // Columns (u, v) after the axis, cyclically, become (c u + s v, c v - s u).
                match axis {
                    0 => mix::<V, 1, 2>(&mut out.r, s, c),
                    1 => mix::<V, 2, 0>(&mut out.r, s, c),
                    _ => mix::<V, 0, 1>(&mut out.r, s, c),
                }
            }
            Motion::Axis(a) => {
                let r = out.r;
                for col in 0..3 {
                    let m = [
                        rodrigues(a, s, c, 0, col),
                        rodrigues(a, s, c, 1, col),
                        rodrigues(a, s, c, 2, col),
                    ];
                    for row in 0..3 {
                        out.r[col][row] = row_times(&r, row, m);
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

impl LaneJoint {
    /// [`LaneJoint::apply`] for a signed-permutation origin (column `j` of the product is
    /// `sign[j]` times the parent's column `[P0, P1, P2][j]`) and a turn about principal
    /// axis `AXIS`, in one pass: columns (u, v) after the axis, u = sign[a] p[P_a] and v
    /// likewise, become (c u + s v, c v - s u). Every column index is a constant, so none is
    /// computed or checked at run time. The values are the general path's (a product by a
    /// sign of 1 or -1 is exact in any order), and so is the translation, added as all
    /// three terms (a zero term adds exactly zero).
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn turn_frame<
        V: Lanes8,
        const AXIS: usize,
        const P0: usize,
        const P1: usize,
        const P2: usize,
    >(
        &self,
        p: &Frame8<V>,
        out: &mut Frame8<V>,
        (sign, turn): ([f32; 3], f32),
        (s, c): (V, V),
    ) {
        let source = [P0, P1, P2];
        let (a, b) = [(1, 2), (2, 0), (0, 1)][AXIS];
        let o = self.translation.map(V::splat32);
        for row in 0..3 {
            out.t[row] = column_sum(&p.r, row, o, p.t[row]);
        }
        let (pa, pb, px) = (p.r[source[a]], p.r[source[b]], p.r[source[AXIS]]);
        let s = s * turn;
        let (ca, sa, cb, sb) = (c * sign[a], s * sign[a], c * sign[b], s * sign[b]);
        for i in 0..3 {
            out.r[a][i] = pa[i].mul_add(ca, pb[i] * sb);
            out.r[b][i] = (-pa[i]).mul_add(sa, pb[i] * cb);
            out.r[AXIS][i] = px[i] * sign[AXIS];
        }
    }
}

#[cfg_attr(not(debug_assertions), inline(always))]
fn mix<V: Lanes8, const A: usize, const B: usize>(r: &mut [[V; 3]; 3], s: V, c: V) {
    let (ca, cb) = (r[A], r[B]);
    for i in 0..3 {
        r[A][i] = ca[i].mul_add(c, cb[i] * s);
        r[B][i] = (-ca[i]).mul_add(s, cb[i] * c);
    }
}

/// `t + r[0][row] p[0] + r[1][row] p[1] + r[2][row] p[2]` (row `row` of `t + r p`, `r`
/// by columns), in fused steps where the lanes have them.
#[cfg_attr(not(debug_assertions), inline(always))]
fn column_sum<V: Lanes8>(r: &[[V; 3]; 3], row: usize, p: [V; 3], t: V) -> V {
    r[2][row].mul_add(p[2], r[1][row].mul_add(p[1], r[0][row].mul_add(p[0], t)))
}

/// Row `row` of `r p` (`r` by columns): [`column_sum`] without the `t`.
#[cfg_attr(not(debug_assertions), inline(always))]
fn row_times<V: Lanes8>(r: &[[V; 3]; 3], row: usize, p: [V; 3]) -> V {
    r[2][row].mul_add(p[2], r[1][row].mul_add(p[1], r[0][row] * p[0]))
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
fn libm_sin_cos<V: Lanes8>(x: V) -> (V, V) {
    let lanes = x.to_array().map(|v| f64::from(v).sin_cos());
    (
        V::from_array(lanes.map(|l| l.0 as f32)),
        V::from_array(lanes.map(|l| l.1 as f32)),
    )
}

/// `(sin x, cos x)` per lane: one range reduction to [-pi/4, pi/4], two polynomials, and
/// the quadrant's swap and signs taken from the bits of the rounded multiple of pi/2
/// ([`Lanes8::quadrant`]: a few integer operations, where comparisons and selects cost
/// three times as many instructions in the `F8` copy).
#[cfg_attr(not(debug_assertions), inline(always))]
fn sin_cos<V: Lanes8>(x: V) -> (V, V) {
    if V::any(x.abs().simd_gt(V::splat32(REDUCTION_LIMIT))) {
        return libm_sin_cos(x);
    }
    // `y - ROUNDER` is `x 2/pi` rounded to the nearest integer k, and `y`'s low bits are k's.
    let c32 = V::splat32;
    let y = x.mul_add(c32(std::f32::consts::FRAC_2_PI), c32(ROUNDER));
    let k = y - ROUNDER;
    let minus_k = -k;
    let r = minus_k.mul_add(
        c32(PIO2_3),
        minus_k.mul_add(c32(PIO2_2), minus_k.mul_add(c32(PIO2_1), x)),
    );
    let z = r * r;
    let s = (r * z).mul_add(
        z.mul_add(z.mul_add(c32(SIN[2]), c32(SIN[1])), c32(SIN[0])),
        r,
    );
    let c = (z * z).mul_add(
        z.mul_add(z.mul_add(c32(COS[2]), c32(COS[1])), c32(COS[0])),
        z.mul_add(c32(-0.5), V::ONE),
    );
    V::quadrant(y, s, c)
}

/// Entry (k, j) of the rotation `I + s K + (1 - c) K^2` about the unit axis `a`.
#[cfg_attr(not(debug_assertions), inline(always))]
fn rodrigues<V: Lanes8>(a: [f32; 3], s: V, c: V, k: usize, j: usize) -> V {
    let cross = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
    let k2 = a[k] * a[j] - if k == j { 1.0 } else { 0.0 };
    let identity = if k == j { 1.0 } else { 0.0 };
    V::splat32(identity) + s * cross[k][j] + (V::ONE - c) * k2
}

/// The lane FK model of a chain.
#[derive(Clone, Debug)]
struct LaneChain {
    joints: Vec<LaneJoint>,
    extras: Vec<LaneExtra>,
    /// Positions of the chain's extra joints (the checker's chain data holds the same).
    extra_positions: Vec<f64>,
}

/// The buffers of one group in lanes of type `V`.
#[derive(Clone, Debug)]
struct Group<V> {
    frames: Vec<Frame8<V>>,
    /// Joint values of the group, offsets not yet added.
    q: Vec<V>,
    sin_cos: Vec<(V, V)>,
    poses: Poses<V>,
}

impl<V: Lanes8> Group<V> {
    fn new(chain: &Chain, model: &Model, lane_chain: &LaneChain) -> Group<V> {
        let dof = lane_chain.joints.len();
        Group {
            frames: vec![Frame8::splat(chain.base()); dof + 1 + lane_chain.extras.len()],
            q: vec![V::ZERO; dof],
            sin_cos: vec![(V::ZERO, V::ONE); dof],
            poses: Poses::new(model),
        }
    }
}

/// The lane FK model of a chain and the buffers of one group, for either lane type.
#[derive(Clone, Debug)]
pub(super) struct Batch {
    chain: LaneChain,
    narrow: Group<Narrow>,
    // Used by the AVX2 copies only, which other architectures do not have.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    wide: Group<Wide>,
    /// Whether the CPU has AVX2 and FMA (asked once, here): then the checks run their
    /// AVX2 copies, in `wide` lanes.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    avx2: bool,
    /// The buffers of swept dense edges ([`sweep`]).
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
        let lane_chain = LaneChain {
            joints,
            extras,
            extra_positions: chain
                .extra_joints()
                .iter()
                .map(|j| j.default_position())
                .collect(),
        };
        Batch {
            narrow: Group::new(chain, model, &lane_chain),
            wide: Group::new(chain, model, &lane_chain),
            chain: lane_chain,
            // Built for AVX2 already (`-C target-cpu`), `wide`'s lanes are 256-bit and
            // faster than the copy's.
            avx2: !cfg!(target_feature = "avx2") && avx2_fma_detected(),
            sweep: Sweep::default(),
        }
    }

    /// Takes the extra joints' positions (as many as the chain has; others are ignored).
    pub(super) fn set_extra_positions(&mut self, values: &[f64]) {
        for (slot, v) in self.chain.extra_positions.iter_mut().zip(values) {
            *slot = *v;
        }
    }

    /// Index of the first colliding configuration (see `SphereChecker::first_collision`),
    /// on the AVX2 copy where the CPU has it.
    // The one unsafe operation: calling the AVX2 copy after the CPU check.
    #[allow(unsafe_code)]
    pub(super) fn first_collision(
        &mut self,
        model: &Model,
        enabled: &[bool],
        configs: &[f64],
    ) -> Option<usize> {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is true only where the running CPU was found to have AVX2 and
            // FMA (`avx2_fma_detected`), all the copy needs.
            return unsafe {
                first_collision_avx2(&self.chain, &mut self.wide, model, enabled, configs)
            };
        }
        self.chain
            .first_collision(&mut self.narrow, model, enabled, configs)
    }

    /// Whether the edge's states are free (see `SphereChecker::edge_is_free`), on the AVX2
    /// copy where the CPU has it.
    // The one unsafe operation: calling the AVX2 copy after the CPU check.
    #[allow(unsafe_code)]
    pub(super) fn edge_is_free(
        &mut self,
        model: &Model,
        enabled: &[bool],
        from: &[f64],
        to: &[f64],
        states: usize,
    ) -> bool {
        let edge = Edge { from, to, states };
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: as in `first_collision`.
            return unsafe {
                edge_is_free_avx2(
                    &self.chain,
                    &mut self.wide,
                    &mut self.sweep,
                    model,
                    enabled,
                    edge,
                )
            };
        }
        self.chain
            .edge_is_free(&mut self.narrow, &mut self.sweep, model, enabled, edge)
    }

    /// Frames of lane `lane` after the last group, for tests against the scalar FK.
    #[cfg(test)]
    fn lane_frame(&self, frame: usize, lane: usize) -> IsometryMatrix3<f64> {
        match self.avx2 {
            true => frame_of_lane(&self.wide.frames[frame], lane),
            false => frame_of_lane(&self.narrow.frames[frame], lane),
        }
    }
}

#[cfg(test)]
fn frame_of_lane<V: Lanes8>(f: &Frame8<V>, lane: usize) -> IsometryMatrix3<f64> {
    let m = nalgebra::Matrix3::from_fn(|r, c| f64::from(f.r[c][r].to_array()[lane]));
    let t = nalgebra::Vector3::from_fn(|r, _| f64::from(f.t[r].to_array()[lane]));
    IsometryMatrix3::from_parts(t.into(), nalgebra::Rotation3::from_matrix_unchecked(m))
}

/// An edge to check: `states` states after `from` up to `to`.
#[derive(Clone, Copy)]
struct Edge<'a> {
    from: &'a [f64],
    to: &'a [f64],
    states: usize,
}

/// The check of one group of lanes, forward kinematics and the model's tests, compiled
/// once per lane type and called, not inlined, from the edge and batch loops: inlined
/// at each of their call sites it made one function of 185 KB of machine code, so
/// a solve alternating between the loops (spread states, consecutive groups, swept
/// stretches) kept missing the instruction cache.
trait GroupCheck: Lanes8 {
    fn check(
        chain: &LaneChain,
        g: &mut Group<Self>,
        model: &Model,
        radii: &Radii,
        enabled: &[bool],
        stop: Stop,
    ) -> u32;
}

impl GroupCheck for Narrow {
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn check(
        chain: &LaneChain,
        g: &mut Group<Narrow>,
        model: &Model,
        radii: &Radii,
        enabled: &[bool],
        stop: Stop,
    ) -> u32 {
        check_plain(chain, g, model, radii, enabled, stop)
    }
}

impl GroupCheck for Wide {
    // The one unsafe operation: calling the AVX2 copy after the CPU check.
    #[allow(unsafe_code)]
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn check(
        chain: &LaneChain,
        g: &mut Group<Wide>,
        model: &Model,
        radii: &Radii,
        enabled: &[bool],
        stop: Stop,
    ) -> u32 {
        // `A8` lanes are only ever checked inside the AVX2 copies, which the batch enters
        // after finding AVX2 and FMA (`Batch::avx2`): no other copy can run them.
        #[cfg(target_arch = "x86_64")]
        {
            assert!(
                avx2_fma_detected(),
                "AVX2 lanes checked on a CPU without AVX2"
            );
            // SAFETY: the running CPU has AVX2 and FMA, all the copy needs (the answer is
            // cached by the standard library: a load and a test).
            unsafe { check_avx2(chain, g, model, radii, enabled, stop) }
        }
        // Elsewhere `F8` lanes, which nothing runs (there is no AVX2 copy).
        #[cfg(not(target_arch = "x86_64"))]
        check_plain(chain, g, model, radii, enabled, stop)
    }
}

/// [`LaneChain::check_group`] out of line, as the AVX2 copy is, for the default lanes (and
/// for `F8` lanes on other architectures, where nothing runs them).
#[inline(never)]
fn check_plain<V: Lanes8>(
    chain: &LaneChain,
    g: &mut Group<V>,
    model: &Model,
    radii: &Radii,
    enabled: &[bool],
    stop: Stop,
) -> u32 {
    chain.check_group(g, model, radii, enabled, stop)
}

/// [`LaneChain::check_group`] compiled with AVX2 and FMA: everything below it inlines
/// here in optimised builds, so every lane op is one 256-bit instruction.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
fn check_avx2(
    chain: &LaneChain,
    g: &mut Group<Wide>,
    model: &Model,
    radii: &Radii,
    enabled: &[bool],
    stop: Stop,
) -> u32 {
    chain.check_group(g, model, radii, enabled, stop)
}

/// [`LaneChain::first_collision`] compiled with AVX2 and FMA: all of it is inlined here
/// in optimised builds (every function below it is `#[inline(always)]` there, and loops
/// stand where closures would not be inlined), so every lane op is one 256-bit instruction.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn first_collision_avx2(
    chain: &LaneChain,
    group: &mut Group<Wide>,
    model: &Model,
    enabled: &[bool],
    configs: &[f64],
) -> Option<usize> {
    chain.first_collision(group, model, enabled, configs)
}

/// [`LaneChain::edge_is_free`] compiled with AVX2 and FMA (as [`first_collision_avx2`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn edge_is_free_avx2(
    chain: &LaneChain,
    group: &mut Group<Wide>,
    sweep: &mut Sweep,
    model: &Model,
    enabled: &[bool],
    edge: Edge<'_>,
) -> bool {
    chain.edge_is_free(group, sweep, model, enabled, edge)
}

impl LaneChain {
    fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Frames 1..=dof from `g.q` (frame 0, the base, never changes).
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn forward_kinematics<V: Lanes8>(&self, g: &mut Group<V>) {
        // All sines and cosines first: they are independent, so they pipeline, while the
        // frame products below form one dependent chain.
        for ((q, joint), sc) in g.q.iter().zip(&self.joints).zip(&mut g.sin_cos) {
            *sc = sin_cos(*q + joint.offset);
        }
        let values = g.q.iter().zip(&g.sin_cos);
        for (i, (joint, (&q, &sc))) in self.joints.iter().zip(values).enumerate() {
            if let [done, next, ..] = &mut g.frames[i..] {
                joint.apply(done, next, q + joint.offset, sc);
            }
        }
        if !self.extras.is_empty() {
            self.extra_frames(g);
        }
    }

    /// The frames off the path, after the chain's (each rides on an earlier frame).
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn extra_frames<V: Lanes8>(&self, g: &mut Group<V>) {
        let first = self.dof() + 1;
        for (k, e) in self.extras.iter().enumerate() {
            let value = match e.source {
                JointSource::Chain(i) => g.q[i] * e.multiplier as f32 + e.offset as f32,
                JointSource::Extra(i) => {
                    let v = e.multiplier * self.extra_positions.get(i).copied().unwrap_or(0.0);
                    V::splat32((v + e.offset) as f32)
                }
            };
            let sc = if e.rotational {
                sin_cos(value)
            } else {
                (V::ZERO, V::ONE)
            };
            let (done, rest) = g.frames.split_at_mut(first + k);
            e.joint.apply(&done[e.parent], &mut rest[0], value, sc);
        }
    }

    /// Bit mask of the lanes of `g.q` in collision (see [`Stop`]), `invalid` ones
    /// included, with the model's own radii.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn group<V: GroupCheck>(
        &self,
        g: &mut Group<V>,
        model: &Model,
        enabled: &[bool],
        stop: Stop,
        invalid: u32,
    ) -> u32 {
        invalid | V::check(self, g, model, &model.radii, enabled, stop)
    }

    /// Forward kinematics of `g.q`, then the model's tests with the balls' radii `radii`:
    /// the body of [`GroupCheck::check`].
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn check_group<V: Lanes8>(
        &self,
        g: &mut Group<V>,
        model: &Model,
        radii: &Radii,
        enabled: &[bool],
        stop: Stop,
    ) -> u32 {
        self.forward_kinematics(g);
        model.collisions_with(radii, enabled, g.frames.as_slice(), &mut g.poses, stop, ALL)
    }

    #[cfg_attr(not(debug_assertions), inline(always))]
    fn first_collision<V: GroupCheck>(
        &self,
        g: &mut Group<V>,
        model: &Model,
        enabled: &[bool],
        configs: &[f64],
    ) -> Option<usize> {
        let dof = self.dof();
        let count = configs.len() / dof;
        for start in (0..count).step_by(LANES) {
            let mut invalid = 0;
            for j in 0..dof {
                let mut lanes = [0.0; LANES];
                for l in 0..LANES {
                    let v = configs[(start + l).min(count - 1) * dof + j];
                    invalid |= u32::from(!v.is_finite()) << l;
                    lanes[l] = v as f32;
                }
                g.q[j] = V::from_array(lanes);
            }
            let mask = self.group(g, model, enabled, Stop::First, invalid);
            if mask != 0 {
                return Some(start + mask.trailing_zeros() as usize);
            }
        }
        (!configs.len().is_multiple_of(dof)).then_some(count)
    }

    #[cfg_attr(not(debug_assertions), inline(always))]
    fn edge_is_free<V: GroupCheck>(
        &self,
        g: &mut Group<V>,
        sweep: &mut Sweep,
        model: &Model,
        enabled: &[bool],
        Edge { from, to, states }: Edge<'_>,
    ) -> bool {
        let dof = self.dof();
        if from.len() != dof || to.len() != dof || !from.iter().chain(to).all(|v| v.is_finite()) {
            return false;
        }
        let n = states.max(1);
        if let Some(free) = self.swept(g, sweep, model, enabled, from, to, n) {
            return free;
        }
        let groups = n.div_ceil(LANES);
        let fraction = |k: usize| (k.min(n - 1) + 1) as f64 / n as f64;
        if groups <= SPREAD_GROUPS {
            // First the states k + l * groups (0-based) for k = groups - 1: eight states
            // spread along the whole edge, `to` among them, which find nearly every
            // blocked edge. Then the others in order, eight at a time: neighbouring
            // states, whose lanes' boxes stay small. Loops, not `Iterator::all`: a
            // closure around the group check would not be inlined into the AVX2 copy, so
            // it would run without AVX2.
            let last = groups - 1;
            let t = lane_fractions(|l| fraction(last + l * groups));
            if !self.states_free(g, model, enabled, from, to, t) {
                return false;
            }
            let mut gather = Gather::default();
            // `k % groups`, counted rather than divided (a division a state costs more
            // cycles than the rest of the loop).
            let mut r = 0;
            for k in 0..n {
                let spread = r == last;
                r = if r == last { 0 } else { r + 1 };
                if spread {
                    continue;
                }
                if let Some(t) = gather.push(fraction(k))
                    && !self.states_free(g, model, enabled, from, to, t)
                {
                    return false;
                }
            }
            return match gather.rest() {
                Some(t) => self.states_free(g, model, enabled, from, to, t),
                None => true,
            };
        }
        // A long edge: first eight states spread along it (the last is `to`), then the
        // others in groups of eight consecutive ones (skipping the spread states), close
        // configurations whose lanes' boxes stay small, so few obstacles and body pairs
        // come near them; coarse to fine along the edge, so a collision anywhere is found
        // after few groups.
        let spread: [usize; LANES] = std::array::from_fn(|l| ((l + 1) * n).div_ceil(LANES) - 1);
        let t = lane_fractions(|l| fraction(spread[l]));
        if !self.states_free(g, model, enabled, from, to, t) {
            return false;
        }
        // The state of the j-th of the others (the spread indices are increasing).
        let other = |j: usize| {
            let mut k = j;
            for &s in &spread {
                k += usize::from(s <= k);
            }
            k
        };
        let rest = n - LANES;
        for c in coarse_to_fine(rest.div_ceil(LANES)) {
            let t = lane_fractions(|l| fraction(other((c * LANES + l).min(rest - 1))));
            if !self.states_free(g, model, enabled, from, to, t) {
                return false;
            }
        }
        true
    }

    /// Whether the eight states `from + t[l] (to - from)` are free.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn states_free<V: GroupCheck>(
        &self,
        g: &mut Group<V>,
        model: &Model,
        enabled: &[bool],
        from: &[f64],
        to: &[f64],
        t: [f64; LANES],
    ) -> bool {
        self.set_states(g, from, to, t);
        self.group(g, model, enabled, Stop::Any, 0) == 0
    }

    /// Lane `l` holds `from + t[l] (to - from)`.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn set_states<V: Lanes8>(&self, g: &mut Group<V>, from: &[f64], to: &[f64], t: [f64; LANES]) {
        for j in 0..self.dof() {
            let mut lanes = [0.0; LANES];
            for l in 0..LANES {
                lanes[l] = (from[j] + t[l] * (to[j] - from[j])) as f32;
            }
            g.q[j] = V::from_array(lanes);
        }
    }

    /// The answer of the plain check of the `n` states of an edge, found by proving
    /// stretches of it free at once ([`sweep`]): `None` where that cannot pay (the model has
    /// no speed bounds, or the states are too far apart for a stretch to stay within
    /// [`sweep::MAX_GROWTH`]). Loops, not closures, so it inlines into the AVX2 copy.
    #[cfg_attr(not(debug_assertions), inline(always))]
    #[allow(clippy::too_many_arguments)]
    fn swept<V: GroupCheck>(
        &self,
        g: &mut Group<V>,
        sweep: &mut Sweep,
        model: &Model,
        enabled: &[bool],
        from: &[f64],
        to: &[f64],
        n: usize,
    ) -> Option<bool> {
        let rates = model.rates.as_ref()?;
        // Most edges of a search are too coarse to sweep: the bound decides that cheaply.
        sweep::longest_stretch(n, rates.fastest_bound(from, to))?;
        let fastest = sweep.set_edge(model, rates, from, to);
        let mut len = sweep::longest_stretch(n, fastest)?;
        let mut stretches = std::mem::take(&mut sweep.stretches);
        let mut next = std::mem::take(&mut sweep.next);
        stretches.clear();
        let mut a = 1;
        while a <= n {
            stretches.push((a as u32, (a + len - 1).min(n) as u32));
            a += len;
        }
        let free = loop {
            if len < sweep::MIN_STRETCH {
                break self.stretch_states_free(g, model, enabled, from, to, &stretches, n);
            }
            sweep.grow(model, (len - 1) as f64 / (2 * n) as f64);
            let shorter = len / sweep::SPLIT;
            next.clear();
            for chunk in stretches.chunks(LANES) {
                let mut t = [0.0; LANES];
                for (l, slot) in t.iter_mut().enumerate() {
                    let (a, b) = chunk[l.min(chunk.len() - 1)];
                    *slot = 0.5 * f64::from(a + b) / n as f64;
                }
                self.set_states(g, from, to, t);
                let mask = V::check(self, g, model, &sweep.radii, enabled, Stop::All);
                for (l, &(a, b)) in chunk.iter().enumerate() {
                    if mask & (1 << l) == 0 {
                        continue;
                    }
                    if shorter < sweep::MIN_STRETCH {
                        next.push((a, b));
                        continue;
                    }
                    let mut s = a;
                    while s <= b {
                        next.push((s, (s + shorter as u32 - 1).min(b)));
                        s += shorter as u32;
                    }
                }
            }
            std::mem::swap(&mut stretches, &mut next);
            if stretches.is_empty() {
                break true;
            }
            len = shorter;
        };
        sweep.stretches = stretches;
        sweep.next = next;
        Some(free)
    }

    /// Whether every state of `stretches` (1-based indices of the edge's `n` states) is
    /// free, eight at a time.
    #[cfg_attr(not(debug_assertions), inline(always))]
    #[allow(clippy::too_many_arguments)]
    fn stretch_states_free<V: GroupCheck>(
        &self,
        g: &mut Group<V>,
        model: &Model,
        enabled: &[bool],
        from: &[f64],
        to: &[f64],
        stretches: &[(u32, u32)],
        n: usize,
    ) -> bool {
        let mut gather = Gather::default();
        for &(a, b) in stretches {
            for k in a..=b {
                if let Some(t) = gather.push(f64::from(k) / n as f64)
                    && !self.states_free(g, model, enabled, from, to, t)
                {
                    return false;
                }
            }
        }
        match gather.rest() {
            Some(t) => self.states_free(g, model, enabled, from, to, t),
            None => true,
        }
    }
}

/// Fractions along an edge gathered eight at a time, a group of lanes each.
#[derive(Default)]
struct Gather {
    t: [f64; LANES],
    filled: usize,
}

impl Gather {
    /// Adds `f`; the eight fractions when they fill a group.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn push(&mut self, f: f64) -> Option<[f64; LANES]> {
        self.t[self.filled] = f;
        self.filled += 1;
        if self.filled < LANES {
            return None;
        }
        self.filled = 0;
        Some(self.t)
    }

    /// The last group, filled out with copies of its last fraction (`None` if empty).
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn rest(mut self) -> Option<[f64; LANES]> {
        let last = *self.t.get(self.filled.checked_sub(1)?)?;
        self.t[self.filled..].fill(last);
        Some(self.t)
    }
}

/// The fractions along the edge of the eight lanes.
#[cfg_attr(not(debug_assertions), inline(always))]
fn lane_fractions(t: impl Fn(usize) -> f64) -> [f64; LANES] {
    let mut out = [0.0; LANES];
    for (l, slot) in out.iter_mut().enumerate() {
        *slot = t(l);
    }
    out
}

/// Whether the running CPU has AVX2 and FMA.
fn avx2_fma_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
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
        // Eight configurations one after another, the lanes of one group.
        let configs: Vec<f64> = (0..LANES)
            .flat_map(|l| {
                lanes[l % 4]
                    .iter()
                    .map(move |v| v * if l < 4 { 1.0 } else { -0.5 })
            })
            .collect();
        for avx2 in paths() {
            batch.avx2 = avx2;
            // No obstacles, no pairs: the group is free, its frames stay in the buffers.
            assert_eq!(batch.first_collision(&model, &[], &configs), None);
            for l in 0..LANES {
                // The lanes hold the f32 joint values; compare with exactly those.
                let q: Vec<f64> = configs[l * chain.dof()..(l + 1) * chain.dof()]
                    .iter()
                    .map(|v| f64::from(*v as f32))
                    .collect();
                chain.update_frames(&q, &mut data).unwrap();
                for (f, expected) in data.frames().iter().enumerate() {
                    let got = batch.lane_frame(f, l);
                    let err = (got.to_homogeneous() - expected.to_homogeneous())
                        .abs()
                        .max();
                    // f32 lanes: well within Lane::MARGIN.
                    assert!(err < 1e-6, "avx2 {avx2}: frame {f} lane {l}: {err:e}");
                }
            }
        }
    }

    /// The paths this CPU can run: the default one, and the AVX2 copy where it has AVX2.
    fn paths() -> Vec<bool> {
        let mut paths = vec![false];
        if avx2_fma_detected() {
            paths.push(true);
        }
        paths
    }

    /// Both paths give the same answers as each other, and never miss a collision the
    /// scalar f64 check finds, over random configurations and edges of the Panda in the
    /// stacking scene.
    #[test]
    fn both_paths_agree_with_each_other_and_the_scalar_check() {
        let chain = robots::panda();
        let geometry = crate::panda::geometry(&Default::default()).unwrap();
        let scene = crate::stacking_scene();
        let model = Model::build(&chain, &geometry, &scene, &Default::default()).unwrap();
        let enabled = vec![true; scene.objects().len()];
        let mut batch = Batch::new(&chain, &model);
        let mut poses = Poses::<f64>::new(&model);
        let mut data = chain.new_data();
        let (lo, hi) = (chain.lower_limits(), chain.upper_limits());
        // A fixed LCG: the same configurations every run.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut random = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut config = || -> Vec<f64> {
            (0..chain.dof())
                .map(|j| lo[j] + random() * (hi[j] - lo[j]))
                .collect()
        };
        let mut scalar_hit = |q: &[f64]| {
            chain.update_frames(q, &mut data).unwrap();
            model.collisions(&enabled, data.frames(), &mut poses, Stop::Any, 1) != 0
        };
        let (mut hits, mut free_edges) = (0, 0);
        for _ in 0..60 {
            let configs: Vec<f64> = (0..13).flat_map(|_| config()).collect();
            let first = paths().into_iter().map(|avx2| {
                batch.avx2 = avx2;
                batch.first_collision(&model, &enabled, &configs)
            });
            let first: Vec<Option<usize>> = first.collect();
            assert!(first.windows(2).all(|w| w[0] == w[1]), "{first:?}");
            let scalar = configs.chunks(chain.dof()).position(&mut scalar_hit);
            // Conservative: never later than the exact first hit (earlier only within the
            // lanes' margin, which random configurations essentially never are).
            assert_eq!(first[0], scalar);
            hits += usize::from(scalar.is_some());
            let (from, to) = (config(), config());
            let free: Vec<bool> = paths()
                .into_iter()
                .map(|avx2| {
                    batch.avx2 = avx2;
                    batch.edge_is_free(&model, &enabled, &from, &to, 40)
                })
                .collect();
            assert!(free.windows(2).all(|w| w[0] == w[1]), "{free:?}");
            let states_free = (1..=40).all(|k| {
                let t = k as f64 / 40.0;
                let q: Vec<f64> = from.iter().zip(&to).map(|(a, b)| a + t * (b - a)).collect();
                !scalar_hit(&q)
            });
            assert_eq!(free[0], states_free);
            free_edges += usize::from(states_free);
        }
        // The random cases cover both answers.
        assert!(hits > 5 && hits < 60, "{hits}");
        assert!(free_edges > 0 && free_edges < 60, "{free_edges}");
    }

    #[test]
    fn lane_fk_equals_scalar_fk_for_urdf_and_dh_pandas() {
        check_chain(&robots::panda());
        check_chain(&robots::panda_dh());
    }

    /// Every form of joint the lanes specialise, against the scalar chain.
    #[test]
    fn lane_fk_covers_every_joint_form() {
        // Permutation origins with turns about x, y (negative) and z, a general origin, an
        // axis off the principal ones, and a slide.
        let joint = |i: usize, kind: &str, rpy: &str, axis: &str| {
            format!(
                r#"<link name="l{j}"/>
                   <joint name="j{j}" type="{kind}"><parent link="l{i}"/><child link="l{j}"/>
                     <origin xyz="0.1 -0.05 0.2" rpy="{rpy}"/><axis xyz="{axis}"/>
                     <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>"#,
                j = i + 1
            )
        };
        let half_pi = std::f64::consts::FRAC_PI_2;
        let joints = [
            joint(0, "revolute", &format!("{half_pi} 0 0"), "0 0 1"),
            joint(1, "revolute", &format!("0 {half_pi} 0"), "1 0 0"),
            joint(2, "revolute", &format!("0 0 -{half_pi}"), "0 -1 0"),
            joint(3, "revolute", "0.3 0.2 0.1", "0 0 1"),
            joint(4, "revolute", "0 0 0", "0.6 0.8 0"),
            joint(5, "prismatic", "0 0 0", "0 0 1"),
        ];
        let xml = format!(
            r#"<robot name="forms"><link name="l0"/>{}</robot>"#,
            joints.concat()
        );
        let chain = Chain::from_urdf_str(&xml, "l0", "l6").unwrap();
        let ball = crate::Primitive::at(crate::Shape::sphere(0.1).unwrap(), [0.0; 3]);
        let mut geometry = crate::RobotGeometry::new();
        geometry
            .add_body(crate::Body::new("tip", "l6", vec![ball]))
            .unwrap();
        let model = Model::build(&chain, &geometry, &Scene::new(), &Default::default()).unwrap();
        let turns: Vec<bool> = Batch::new(&chain, &model)
            .chain
            .joints
            .iter()
            .map(|j| j.turn.is_some())
            .collect();
        assert_eq!(turns, [true, true, true, false, false, false]);
        check_chain(&chain);
        // The Panda's joints all take the constant-column copy.
        let panda = robots::panda();
        let model = Model::build(
            &panda,
            &crate::panda::mbm_geometry().unwrap(),
            &Scene::new(),
            &Default::default(),
        )
        .unwrap();
        assert!(
            Batch::new(&panda, &model)
                .chain
                .joints
                .iter()
                .all(|j| j.turn.is_some())
        );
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
    use super::super::lanes::F8;
    use super::{Lanes8, Narrow};

    fn check<V: Lanes8>() {
        let mut worst: f64 = 0.0;
        for i in -20_000..20_000 {
            let base = i as f32 * 1.0e-3;
            let x = V::from_array([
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
        let x = V::from_array([1.0e7, f32::NAN, 0.0, -0.0, 1.0, 2.0, 3.0, 4.0]);
        let (s, _) = super::sin_cos(x);
        assert_eq!(s.to_array()[0], 1.0e7f64.sin() as f32);
        assert!(s.to_array()[1].is_nan());
    }

    #[test]
    fn lane_sin_cos_matches_libm() {
        check::<Narrow>();
        check::<F8>();
        #[cfg(target_arch = "x86_64")]
        if super::super::avx::supported() {
            check::<super::Wide>();
        }
    }
}
