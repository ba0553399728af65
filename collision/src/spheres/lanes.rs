//! One numeric interface over `f64` and eight `f32` lanes, so every sphere test is written
//! once and runs both on one configuration and on eight at a time.
//!
//! The eight-lane types: `wide`'s `f32x8` in the default build (two SSE2 halves an op: `wide`
//! fixes its width when the crate is compiled), `A8` (`super::avx`, one AVX register) inside
//! the batch's `#[target_feature(enable = "avx2,fma")]` copy, and [`F8`], plain arrays with
//! element loops, in which the obstacles' constants are stored for both (and which stands
//! for `A8` on other architectures).

// Lanes read clearest as indices.
#![allow(clippy::needless_range_loop)]

use super::world::{Obstacle, World};
use std::ops::{Add, AddAssign, BitOr, Mul, Neg, Sub};
use wide::{f32x4, f32x8};

/// A scalar or a SIMD vector of independent lanes.
pub(crate) trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// Added to every robot radius: zero in f64, and in f32 ten times the worst rounding
    /// of the FK and sphere tests (about 1e-6 m), so f32 lanes stay conservative.
    const MARGIN: f64;
    /// How the obstacles' constants are stored for these lanes: `f64` for one
    /// configuration, eight copies of the `f32` value for the lanes (splatted once, when
    /// the scene is built, so a test reads each as one vector operand).
    type Stored: Copy + std::fmt::Debug;
    fn splat(v: f64) -> Self;
    /// The lanes of a stored constant: `splat(v)` of the `v` it was stored from.
    fn load(s: Self::Stored) -> Self;
    /// The scene's obstacles in this type's stored form.
    fn obstacles(world: &World) -> &[Obstacle<Self::Stored>];
    /// A robot sphere's radius, grown by [`Lane::MARGIN`].
    #[inline(always)]
    fn radius(r: f64) -> Self {
        Self::splat(r + Self::MARGIN)
    }
    /// [`Lane::radius`] of a radius `r`, given also as `r32`, the lanes' `(r + MARGIN) as
    /// f32`: the scalar reads `r`, the lanes broadcast `r32`.
    fn ball_radius(r: impl FnOnce() -> f64, r32: impl FnOnce() -> f32) -> Self;
    /// `self * m + a`. In `f64`, the product and the sum are rounded as written (the scalar
    /// check keeps its values); the lanes round once (a fused multiply-add) where they run
    /// with FMA, in the batch's AVX2 copy: fewer instructions and less rounding.
    fn mul_add(self, m: Self, a: Self) -> Self;
    fn max(self, other: Self) -> Self;
    fn min(self, other: Self) -> Self;
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    /// Bit i set where lane i is at most zero or NaN (a contact, or a configuration that
    /// must be treated as one).
    fn hit_mask(self) -> u32;
    /// Bit i set where lane i is infinite or NaN.
    fn non_finite_mask(self) -> u32;
    /// Smallest lane (NaN lanes ignored).
    fn lane_min(self) -> f64;
    /// Largest lane (NaN lanes ignored).
    fn lane_max(self) -> f64;
    /// Bit i set where box `a` (the same box in every lane) and the `i`-th of the eight
    /// boxes `b` lie apart on some axis (false for NaN), in whatever lanes run fastest
    /// where `Self` runs.
    #[inline(always)]
    fn apart_bits(a: ([F8; 3], [F8; 3]), b: (&[F8; 3], &[F8; 3])) -> u32 {
        super::world::apart_bits(a, b)
    }
}

impl Lane for f64 {
    const MARGIN: f64 = 0.0;
    type Stored = f64;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn load(s: f64) -> Self {
        s
    }
    #[inline(always)]
    fn obstacles(world: &World) -> &[Obstacle] {
        &world.obstacles
    }
    #[inline(always)]
    fn ball_radius(r: impl FnOnce() -> f64, _: impl FnOnce() -> f32) -> Self {
        r()
    }
    #[inline(always)]
    fn mul_add(self, m: Self, a: Self) -> Self {
        // Not f64::mul_add: a library call where the build has no FMA.
        self * m + a
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // Not f64::max: a NaN here must stay NaN so it can be caught, not be dropped.
        if self > other { self } else { other }
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        if self < other { self } else { other }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn hit_mask(self) -> u32 {
        u32::from(nonpositive(self))
    }
    #[inline(always)]
    fn non_finite_mask(self) -> u32 {
        u32::from(!self.is_finite())
    }
    #[inline(always)]
    fn lane_min(self) -> f64 {
        self
    }
    #[inline(always)]
    fn lane_max(self) -> f64 {
        self
    }
}

/// The [`Lane`] items the eight-lane types share: obstacles read splatted, ball radii
/// from the lanes' `f32` copies.
macro_rules! eight_lane_storage {
    () => {
        #[inline(always)]
        fn obstacles(world: &World) -> &[Obstacle<F8>] {
            &world.lanes
        }
        #[inline(always)]
        fn ball_radius(_: impl FnOnce() -> f64, r32: impl FnOnce() -> f32) -> Self {
            Self::splat32(r32())
        }
    };
}
// Used by `super::avx`, which only x86-64 has.
#[cfg_attr(not(target_arch = "x86_64"), allow(unused_imports))]
pub(crate) use eight_lane_storage;

impl Lane for F8 {
    const MARGIN: f64 = 1e-5;
    type Stored = F8;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        F8([v as f32; 8])
    }
    #[inline(always)]
    fn load(s: F8) -> Self {
        s
    }
    eight_lane_storage!();
    #[inline(always)]
    fn mul_add(self, m: Self, a: Self) -> Self {
        // One `vfmadd` where compiled with FMA; elsewhere the library's correctly rounded
        // `fmaf`, so both give the same lanes (and `A8`'s).
        let mut out = [0.0; 8];
        for i in 0..8 {
            out[i] = self.0[i].mul_add(m.0[i], a.0[i]);
        }
        F8(out)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // One `maxps`, no NaN fix-ups (a NaN in either gives `other`, as `maxps` does; an
        // `f32::max` would cost a compare and a blend more): lanes with NaN poses are
        // flagged as colliding before any test, and obstacles are validated finite.
        self.zip(other, |a, b| if a > b { a } else { b })
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        self.zip(other, |a, b| if a < b { a } else { b })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f32::abs)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f32::sqrt)
    }
    #[inline(always)]
    fn hit_mask(self) -> u32 {
        // `!(x > 0)` holds for x <= 0 and for NaN.
        self.simd_gt(F8::ZERO).bitmask() ^ LANE_BITS
    }
    #[inline(always)]
    fn non_finite_mask(self) -> u32 {
        // Finite exactly where |x| < inf (false for NaN).
        self.abs().simd_lt(F8([f32::INFINITY; 8])).bitmask() ^ LANE_BITS
    }
    #[inline(always)]
    fn lane_min(self) -> f64 {
        let a = self.map(|x| if x.is_nan() { f32::INFINITY } else { x });
        f64::from(a.reduce(f32x4::fast_min))
    }
    #[inline(always)]
    fn lane_max(self) -> f64 {
        let a = self.map(|x| if x.is_nan() { f32::NEG_INFINITY } else { x });
        f64::from(a.reduce(f32x4::fast_max))
    }
}

impl Lane for f32x8 {
    const MARGIN: f64 = F8::MARGIN;
    type Stored = F8;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        f32x8::splat(v as f32)
    }
    #[inline(always)]
    fn load(s: F8) -> Self {
        f32x8::from(s.0)
    }
    eight_lane_storage!();
    #[inline(always)]
    fn mul_add(self, m: Self, a: Self) -> Self {
        // Fused where the build has FMA (`-C target-cpu`), a product and a sum otherwise.
        f32x8::mul_add(self, m, a)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // The fast forms skip NaN fix-ups: lanes with NaN poses are flagged as colliding
        // before any test, and obstacles are validated finite.
        f32x8::fast_max(self, other)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f32x8::fast_min(self, other)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32x8::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32x8::sqrt(self)
    }
    #[inline(always)]
    fn hit_mask(self) -> u32 {
        // One compare: `!(x > 0)` holds for x <= 0 and for NaN.
        self.simd_gt(f32x8::ZERO).to_bitmask() ^ LANE_BITS
    }
    #[inline(always)]
    fn non_finite_mask(self) -> u32 {
        (!self.is_finite()).to_bitmask()
    }
    #[inline(always)]
    fn lane_min(self) -> f64 {
        let a = self.is_nan().select(f32x8::splat(f32::INFINITY), self);
        f64::from(F8(a.to_array()).reduce(f32x4::fast_min))
    }
    #[inline(always)]
    fn lane_max(self) -> f64 {
        let a = self.is_nan().select(f32x8::splat(f32::NEG_INFINITY), self);
        f64::from(F8(a.to_array()).reduce(f32x4::fast_max))
    }
}

/// Eight `f32` lanes with what the batch's forward kinematics needs beyond [`Lane`]: `wide`'s
/// `f32x8` on the default path, `A8` in the AVX2 copy.
pub(crate) trait Lanes8:
    Lane
    + std::fmt::Debug
    + AddAssign
    + Add<f32, Output = Self>
    + Sub<f32, Output = Self>
    + Mul<f32, Output = Self>
{
    /// Lane masks (all bits set where true).
    type Mask: Copy + BitOr<Output = Self::Mask>;
    const ZERO: Self;
    const ONE: Self;
    fn splat32(v: f32) -> Self;
    fn from_array(a: [f32; 8]) -> Self;
    fn to_array(self) -> [f32; 8];
    fn simd_gt(self, other: Self) -> Self::Mask;
    fn any(mask: Self::Mask) -> bool;
    /// `(sin x, cos x)` from the sine `s` and cosine `c` of `x - k pi/2` and from `y`,
    /// the f32 `x 2/pi + 1.5 2^23`, whose two lowest bits are the quadrant `k mod 4`
    /// (its unit in the last place is 1): the two swap where `k` is odd, and each changes
    /// sign (its sign bit flipped, as negation does) in the quadrants where it is negative.
    fn quadrant(y: Self, s: Self, c: Self) -> (Self, Self);
}

/// [`Lanes8::quadrant`] for one lane, on the bits.
#[inline(always)]
fn quadrant_bits(t: u32, s: u32, c: u32) -> (u32, u32) {
    let swap = 0u32.wrapping_sub(t & 1);
    let (sin, cos) = ((s & !swap) | (c & swap), (c & !swap) | (s & swap));
    (
        sin ^ ((t & 2) << 30),
        cos ^ (((t.wrapping_add(1)) & 2) << 30),
    )
}

impl Lanes8 for f32x8 {
    type Mask = f32x8;
    const ZERO: Self = f32x8::ZERO;
    const ONE: Self = f32x8::ONE;
    #[inline(always)]
    fn splat32(v: f32) -> Self {
        f32x8::splat(v)
    }
    #[inline(always)]
    fn from_array(a: [f32; 8]) -> Self {
        f32x8::new(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 8] {
        f32x8::to_array(self)
    }
    #[inline(always)]
    fn simd_gt(self, other: Self) -> f32x8 {
        f32x8::simd_gt(self, other)
    }
    #[inline(always)]
    fn any(mask: f32x8) -> bool {
        mask.any()
    }
    #[inline(always)]
    fn quadrant(y: Self, s: Self, c: Self) -> (Self, Self) {
        let (t, s, c) = (y.to_bits(), s.to_bits(), c.to_bits());
        let (one, two) = (wide::u32x8::splat(1), wide::u32x8::splat(2));
        let swap = wide::u32x8::ZERO - (t & one);
        let keep = !swap;
        let (sin, cos) = ((s & keep) | (c & swap), (c & keep) | (s & swap));
        (
            f32x8::from_bits(sin ^ ((t & two) << 30)),
            f32x8::from_bits(cos ^ (((t + one) & two) << 30)),
        )
    }
}

impl Lanes8 for F8 {
    type Mask = M8;
    const ZERO: Self = F8([0.0; 8]);
    const ONE: Self = F8([1.0; 8]);
    #[inline(always)]
    fn splat32(v: f32) -> Self {
        F8([v; 8])
    }
    #[inline(always)]
    fn from_array(a: [f32; 8]) -> Self {
        F8(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 8] {
        self.0
    }
    #[inline(always)]
    fn simd_gt(self, other: Self) -> M8 {
        self.compare(other, |a, b| a > b)
    }
    #[inline(always)]
    fn any(mask: M8) -> bool {
        mask.bitmask() != 0
    }
    #[inline(always)]
    fn quadrant(y: Self, s: Self, c: Self) -> (Self, Self) {
        let (mut sin, mut cos) = ([0.0; 8], [0.0; 8]);
        for i in 0..8 {
            let (u, v) = quadrant_bits(y.0[i].to_bits(), s.0[i].to_bits(), c.0[i].to_bits());
            (sin[i], cos[i]) = (f32::from_bits(u), f32::from_bits(v));
        }
        (F8(sin), F8(cos))
    }
}

/// Lanes of a vector: configurations a group checks, obstacles a flat chunk holds.
pub(crate) const LANES: usize = 8;

/// The mask of all eight lanes.
pub(crate) const LANE_BITS: u32 = (1 << LANES) - 1;

/// A point of lanes.
pub(crate) type P3<T> = [T; 3];

#[inline(always)]
pub(crate) fn sub3<T: Lane>(a: P3<T>, b: P3<T>) -> P3<T> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
pub(crate) fn dot3<T: Lane>(a: P3<T>, b: P3<T>) -> T {
    // (a0 b0 + a1 b1) + a2 b2, as `f64` rounds it.
    a[2].mul_add(b[2], a[1].mul_add(b[1], a[0] * b[0]))
}

#[inline(always)]
pub(crate) fn splat3<T: Lane>(v: [f64; 3]) -> P3<T> {
    [T::splat(v[0]), T::splat(v[1]), T::splat(v[2])]
}

#[inline(always)]
pub(crate) fn load3<T: Lane>(v: [T::Stored; 3]) -> P3<T> {
    [T::load(v[0]), T::load(v[1]), T::load(v[2])]
}

/// Whether a scalar excess means contact: `x <= 0`, NaN included (a configuration that produced NaN is reported as colliding).
#[inline(always)]
pub(crate) fn nonpositive(x: f64) -> bool {
    x.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
}

/// Eight `f32` lanes. Every op is an element loop, always inlined: it compiles to the widest
/// vector instructions its caller is compiled with.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct F8(pub(crate) [f32; 8]);

/// Eight lane masks: all bits set where true (`u32::MAX`), none where false.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(C, align(32))]
pub(crate) struct M8([u32; 8]);

impl F8 {
    #[inline(always)]
    pub(crate) fn map(self, f: impl Fn(f32) -> f32) -> F8 {
        let mut out = [0.0; 8];
        for i in 0..8 {
            out[i] = f(self.0[i]);
        }
        F8(out)
    }

    #[inline(always)]
    pub(crate) fn zip(self, other: F8, f: impl Fn(f32, f32) -> f32) -> F8 {
        let mut out = [0.0; 8];
        for i in 0..8 {
            out[i] = f(self.0[i], other.0[i]);
        }
        F8(out)
    }

    /// `op` (`f32x4`'s `fast_min` or `fast_max`) over eight NaN-free lanes in three
    /// halvings: lanes 0..4 against 4..8, then the pairs, then the two left. On `wide`'s
    /// 128-bit vectors, so each step is one shuffle and one `minps` or `maxps`: LLVM splits
    /// the same steps written as element loops into pieces of two lanes.
    #[inline(always)]
    fn reduce(self, op: impl Fn(f32x4, f32x4) -> f32x4) -> f32 {
        let v = self.0;
        let lanes = f32x4::new;
        let m = op(
            lanes([v[0], v[1], v[2], v[3]]),
            lanes([v[4], v[5], v[6], v[7]]),
        )
        .to_array();
        let m = op(lanes(m), lanes([m[2], m[3], m[2], m[3]])).to_array();
        op(lanes(m), lanes([m[1]; 4])).to_array()[0]
    }

    #[inline(always)]
    fn compare(self, other: F8, f: impl Fn(f32, f32) -> bool) -> M8 {
        let mut out = [0; 8];
        for i in 0..8 {
            out[i] = if f(self.0[i], other.0[i]) {
                u32::MAX
            } else {
                0
            };
        }
        M8(out)
    }

    #[inline(always)]
    pub(crate) fn simd_lt(self, other: F8) -> M8 {
        self.compare(other, |a, b| a < b)
    }
}

impl M8 {
    /// Bit i set where lane i is.
    #[inline(always)]
    pub(crate) fn bitmask(self) -> u32 {
        // Through `wide`'s 4-lane sign mask (`movmskps`, SSE: in every x86-64 build), one
        // a half: LLVM does not recognise a loop of shifted sign bits as that instruction.
        let half = |k: usize| {
            let lanes = [0, 1, 2, 3].map(|i| f32::from_bits(self.0[4 * k + i]));
            wide::f32x4::new(lanes).to_bitmask()
        };
        half(0) | half(1) << 4
    }
}

impl std::ops::BitOr for M8 {
    type Output = M8;
    #[inline(always)]
    fn bitor(self, other: M8) -> M8 {
        let mut out = [0; 8];
        for i in 0..8 {
            out[i] = self.0[i] | other.0[i];
        }
        M8(out)
    }
}

/// `F8 op F8` and `F8 op f32` (the scalar in every lane).
macro_rules! binary {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident, $op:tt) => {
        impl $trait for F8 {
            type Output = F8;
            #[inline(always)]
            fn $method(self, other: F8) -> F8 {
                self.zip(other, |a, b| a $op b)
            }
        }
        impl $trait<f32> for F8 {
            type Output = F8;
            #[inline(always)]
            fn $method(self, other: f32) -> F8 {
                self.map(|a| a $op other)
            }
        }
        impl std::ops::$assign for F8 {
            #[inline(always)]
            fn $assign_method(&mut self, other: F8) {
                *self = *self $op other;
            }
        }
    };
}

binary!(Add, add, AddAssign, add_assign, +);
binary!(Sub, sub, SubAssign, sub_assign, -);
binary!(Mul, mul, MulAssign, mul_assign, *);

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        self.map(|a| -a)
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A lane value: mostly finite, sometimes NaN, infinite or a signed zero.
    pub(in super::super) fn lane() -> impl Strategy<Value = f32> {
        prop_oneof![
            8 => -1e3f32..1e3,
            1 => Just(f32::NAN),
            1 => prop_oneof![Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
            1 => prop_oneof![Just(0.0f32), Just(-0.0f32)],
        ]
    }

    proptest! {
        /// The lanes' smallest and largest values are those of the finite and infinite
        /// lanes, NaN ones ignored (all NaN: the empty min and max, +inf and -inf), in both
        /// eight-lane types.
        #[test]
        fn lane_min_and_max_skip_nan(v in prop::array::uniform8(lane())) {
            let kept = v.iter().copied().filter(|x| !x.is_nan());
            let min = kept.clone().fold(f32::INFINITY, f32::min);
            let max = kept.fold(f32::NEG_INFINITY, f32::max);
            prop_assert_eq!(F8(v).lane_min(), f64::from(min));
            prop_assert_eq!(F8(v).lane_max(), f64::from(max));
            prop_assert_eq!(f32x8::from(v).lane_min(), f64::from(min));
            prop_assert_eq!(f32x8::from(v).lane_max(), f64::from(max));
        }

        /// `F8`'s multiply-add rounds once, lane by lane; `f64`'s is the product and the sum
        /// rounded as written.
        #[test]
        fn mul_add_rounds_as_documented(
            a in prop::array::uniform8(-1e3f32..1e3),
            b in prop::array::uniform8(-1e3f32..1e3),
            c in prop::array::uniform8(-1e3f32..1e3),
        ) {
            let fused = F8(a).mul_add(F8(b), F8(c));
            for i in 0..8 {
                prop_assert_eq!(fused.0[i], a[i].mul_add(b[i], c[i]));
                let (x, y, z) = (f64::from(a[i]), f64::from(b[i]), f64::from(c[i]));
                prop_assert_eq!(Lane::mul_add(x, y, z), x * y + z);
            }
        }
    }
}
