//! One numeric interface over `f64` and `f64x4`, so every sphere test is written once and
//! runs both on one configuration and on four at a time.

use std::ops::{Add, Mul, Neg, Sub};
use wide::f64x4;

/// A scalar or a SIMD vector of independent lanes.
pub(crate) trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    fn splat(v: f64) -> Self;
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

impl Lane for f64x4 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        f64x4::splat(v)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // The fast forms skip NaN fix-ups: lanes with NaN poses are flagged as colliding
        // before any test, and obstacles are validated finite.
        f64x4::fast_max(self, other)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64x4::fast_min(self, other)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64x4::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64x4::sqrt(self)
    }
    #[inline(always)]
    fn hit_mask(self) -> u32 {
        nonpositive_mask(self)
    }
    #[inline(always)]
    fn non_finite_mask(self) -> u32 {
        (!self.is_finite()).to_bitmask()
    }
    #[inline(always)]
    fn lane_min(self) -> f64 {
        self.to_array().into_iter().fold(f64::INFINITY, f64::min)
    }
    #[inline(always)]
    fn lane_max(self) -> f64 {
        self.to_array()
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max)
    }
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

/// Lanes where `x <= 0` as a bit mask (bit i for lane i). NaN lanes count as "<= 0" so a
/// configuration that produced NaN is reported as colliding.
#[inline(always)]
pub(crate) fn nonpositive_mask(x: f64x4) -> u32 {
    let le = x.simd_le(f64x4::ZERO) | x.simd_ne(x);
    le.to_bitmask()
}

/// Whether a scalar excess means contact: `x <= 0`, NaN included (see [`nonpositive_mask`]).
#[inline(always)]
pub(crate) fn nonpositive(x: f64) -> bool {
    x.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
}
