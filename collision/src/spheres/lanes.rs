//! One numeric interface over `f64` and `f32x8`, so every sphere test is written once and
//! runs both on one configuration and on eight at a time.

use std::ops::{Add, Mul, Neg, Sub};
use wide::f32x8;

/// A scalar or a SIMD vector of independent lanes.
pub(crate) trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// Added to every robot radius: zero in f64, and in f32 ten times the worst rounding
    /// of the FK and sphere tests (about 1e-6 m), so f32 lanes stay conservative.
    const MARGIN: f64;
    fn splat(v: f64) -> Self;
    /// A robot sphere's radius, grown by [`Lane::MARGIN`].
    #[inline(always)]
    fn radius(r: f64) -> Self {
        Self::splat(r + Self::MARGIN)
    }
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
}

impl Lane for f64 {
    const MARGIN: f64 = 0.0;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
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

impl Lane for f32x8 {
    const MARGIN: f64 = 1e-5;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        f32x8::splat(v as f32)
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
        f64::from(reduce(a.to_array(), |x, y| if y < x { y } else { x }))
    }
    #[inline(always)]
    fn lane_max(self) -> f64 {
        let a = self.is_nan().select(f32x8::splat(f32::NEG_INFINITY), self);
        f64::from(reduce(a.to_array(), |x, y| if y > x { y } else { x }))
    }
}

/// The mask of all eight lanes.
const LANE_BITS: u32 = 0xff;

/// `op` over eight NaN-free values as a tree of depth three (a fold would be a chain of
/// seven dependent steps, each with NaN fix-ups).
#[inline(always)]
fn reduce(a: [f32; 8], op: impl Fn(f32, f32) -> f32) -> f32 {
    let b = [
        op(a[0], a[4]),
        op(a[1], a[5]),
        op(a[2], a[6]),
        op(a[3], a[7]),
    ];
    op(op(b[0], b[2]), op(b[1], b[3]))
}

/// A point of lanes.
pub(crate) type P3<T> = [T; 3];

#[inline(always)]
pub(crate) fn sub3<T: Lane>(a: P3<T>, b: P3<T>) -> P3<T> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
pub(crate) fn dot3<T: Lane>(a: P3<T>, b: P3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
pub(crate) fn splat3<T: Lane>(v: [f64; 3]) -> P3<T> {
    [T::splat(v[0]), T::splat(v[1]), T::splat(v[2])]
}

/// Whether a scalar excess means contact: `x <= 0`, NaN included (a configuration that produced NaN is reported as colliding).
#[inline(always)]
pub(crate) fn nonpositive(x: f64) -> bool {
    x.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
}
