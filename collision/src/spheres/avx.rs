//! Eight `f32` lanes in one 256-bit register ([`A8`]): the lane type of the batch's AVX2
//! and FMA copy, each operation one AVX, AVX2 or FMA instruction.
//!
//! [`F8`]'s element loops compile to 256-bit instructions in that copy too, but not all of
//! them to one instruction: a lane mask's bits take two 128-bit sign masks and a merge
//! (LLVM does not recognise the loop as `vmovmskps`), and comparisons, selects and the
//! sines' quadrant bits take extra steps. Here every operation is the instruction itself.
//! Both types do the same IEEE operations in the same order, with the same fused
//! multiply-adds, so they give the same lanes bit for bit.

// Every operation on an `A8` runs AVX, AVX2 or FMA instructions: the one unsafe thing the
// type does, under its contract below.
#![allow(unsafe_code)]
// Lanes read clearest as indices.
#![allow(clippy::needless_range_loop)]

use super::lanes::{F8, Lane, Lanes8, eight_lane_storage};
use super::world::{Obstacle, World};
use std::arch::x86_64::*;
use std::ops::{Add, BitOr, Mul, Neg, Sub};

/// Eight `f32` lanes in one AVX register.
///
/// **Contract:** making an `A8` and reading its lanes is plain memory, valid on any CPU
/// (`Batch::new` builds its AVX2 buffers everywhere), but every other operation runs AVX,
/// AVX2 or FMA instructions. They may only run where the CPU has AVX2 and FMA: in the
/// batch's `#[target_feature(enable = "avx2,fma")]` copies, which the batch enters only
/// after `is_x86_feature_detected!` found both, or in a test that asked first.
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(crate) struct A8(__m256);

/// Runs an SSE, AVX, AVX2 or FMA intrinsic on `A8` lanes or their halves.
macro_rules! avx {
    ($e:expr) => {
        // SAFETY: operations on an `A8` run only where the CPU has AVX2 and FMA (the
        // type's contract), which imply the SSE levels; the intrinsics need nothing else.
        unsafe { $e }
    };
}

impl A8 {
    /// The lanes of `a` (no instruction: a reinterpretation of the same 32 bytes).
    #[inline(always)]
    const fn new(a: [f32; 8]) -> A8 {
        // SAFETY: `__m256` is 32 bytes of eight `f32` lanes, any bits valid.
        A8(unsafe { std::mem::transmute::<[f32; 8], __m256>(a) })
    }

    #[inline(always)]
    fn bits(self) -> __m256i {
        avx!(_mm256_castps_si256(self.0))
    }

    /// Bit i set where lane i's sign bit is (a compare's lanes: all bits set where true).
    #[inline(always)]
    fn sign_bits(self) -> u32 {
        avx!(_mm256_movemask_ps(self.0)) as u32
    }

    /// The mask of the lanes where `x < y` (false for NaN), from stored lanes.
    #[inline(always)]
    fn below(x: F8, y: F8) -> A8 {
        avx!(A8(_mm256_cmp_ps::<_CMP_LT_OQ>(
            A8::load(x).0,
            A8::load(y).0
        )))
    }

    /// Lane i of `self` where lane i of `mask` is true (its sign bit set), else of `other`.
    #[inline(always)]
    fn select(mask: A8, yes: A8, no: A8) -> A8 {
        avx!(A8(_mm256_blendv_ps(no.0, yes.0, mask.0)))
    }

    /// As [`F8`]'s reduction with `f32x4::fast_min` (`min` true) or `fast_max`: lanes
    /// 0..4 against 4..8, then the pairs, then the two left, each step one `minps` or
    /// `maxps` on 128-bit halves (`a` where `a < b`, or `a > b`, else `b`). No closure, so
    /// that it inlines into the AVX2 copy.
    #[inline(always)]
    fn reduce(self, min: bool) -> f32 {
        avx!({
            let (lo, hi) = (
                _mm256_castps256_ps128(self.0),
                _mm256_extractf128_ps::<1>(self.0),
            );
            let m = half_step(min, lo, hi);
            let m = half_step(min, m, _mm_movehl_ps(m, m));
            _mm_cvtss_f32(half_step(min, m, _mm_shuffle_ps::<0b01_01_01_01>(m, m)))
        })
    }

    /// The bits of `self` with the sign flipped where bit 1 of `v` is set.
    #[inline(always)]
    fn flip_by_bit1(self, v: __m256i) -> A8 {
        avx!({
            let bit1 = _mm256_and_si256(v, _mm256_set1_epi32(2));
            let flip = _mm256_slli_epi32::<30>(bit1);
            A8(_mm256_castsi256_ps(_mm256_xor_si256(self.bits(), flip)))
        })
    }
}

/// `minps` (`min`) or `maxps` on 128-bit lanes.
#[inline(always)]
fn half_step(min: bool, a: __m128, b: __m128) -> __m128 {
    match min {
        true => avx!(_mm_min_ps(a, b)),
        false => avx!(_mm_max_ps(a, b)),
    }
}

impl std::fmt::Debug for A8 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_tuple("A8").field(&self.to_array()).finish()
    }
}

impl Lane for A8 {
    const MARGIN: f64 = F8::MARGIN;
    type Stored = F8;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        A8::new([v as f32; 8])
    }
    #[inline(always)]
    fn load(s: F8) -> Self {
        A8::new(s.0)
    }
    eight_lane_storage!();
    #[inline(always)]
    fn mul_add(self, m: Self, a: Self) -> Self {
        avx!(A8(_mm256_fmadd_ps(self.0, m.0, a.0)))
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // `self` where `self > other`, else `other` (NaN in either: `other`), as `F8`'s.
        avx!(A8(_mm256_max_ps(self.0, other.0)))
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        avx!(A8(_mm256_min_ps(self.0, other.0)))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        avx!(A8(_mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0)))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        avx!(A8(_mm256_sqrt_ps(self.0)))
    }
    #[inline(always)]
    fn hit_mask(self) -> u32 {
        // Not greater than zero, or unordered: x <= 0 or NaN.
        avx!(A8(_mm256_cmp_ps::<_CMP_NGT_UQ>(
            self.0,
            _mm256_setzero_ps()
        )))
        .sign_bits()
    }
    #[inline(always)]
    fn non_finite_mask(self) -> u32 {
        // Not below infinity in magnitude, or unordered: infinite or NaN.
        let inf = A8::splat32(f32::INFINITY);
        avx!(A8(_mm256_cmp_ps::<_CMP_NLT_UQ>(self.abs().0, inf.0))).sign_bits()
    }
    #[inline(always)]
    fn lane_min(self) -> f64 {
        let nan = avx!(A8(_mm256_cmp_ps::<_CMP_UNORD_Q>(self.0, self.0)));
        let a = A8::select(nan, A8::splat32(f32::INFINITY), self);
        f64::from(a.reduce(true))
    }
    #[inline(always)]
    fn lane_max(self) -> f64 {
        let nan = avx!(A8(_mm256_cmp_ps::<_CMP_UNORD_Q>(self.0, self.0)));
        let a = A8::select(nan, A8::splat32(f32::NEG_INFINITY), self);
        f64::from(a.reduce(false))
    }
    #[inline(always)]
    fn apart_bits(a: ([F8; 3], [F8; 3]), b: (&[F8; 3], &[F8; 3])) -> u32 {
        let ((alo, ahi), (blo, bhi)) = (a, b);
        let mut apart = A8::below(ahi[0], blo[0]) | A8::below(bhi[0], alo[0]);
        for k in 1..3 {
            apart = apart | A8::below(ahi[k], blo[k]) | A8::below(bhi[k], alo[k]);
        }
        apart.sign_bits()
    }
}

impl Lanes8 for A8 {
    type Mask = A8;
    const ZERO: Self = A8::new([0.0; 8]);
    const ONE: Self = A8::new([1.0; 8]);
    #[inline(always)]
    fn splat32(v: f32) -> Self {
        A8::new([v; 8])
    }
    #[inline(always)]
    fn from_array(a: [f32; 8]) -> Self {
        A8::new(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 8] {
        // SAFETY: as in `A8::new`, the other way.
        unsafe { std::mem::transmute::<__m256, [f32; 8]>(self.0) }
    }
    #[inline(always)]
    fn simd_gt(self, other: Self) -> A8 {
        avx!(A8(_mm256_cmp_ps::<_CMP_GT_OQ>(self.0, other.0)))
    }
    #[inline(always)]
    fn any(mask: A8) -> bool {
        mask.sign_bits() != 0
    }
    #[inline(always)]
    fn quadrant(y: Self, s: Self, c: Self) -> (Self, Self) {
        // As `quadrant_bits` lane by lane: swap where bit 0 of `y` is set (moved to the
        // sign bit, which is all the blend reads), then flip the sign of each where bit 1
        // of `y`, or of `y + 1` for the cosine, is set.
        let t = y.bits();
        let (swap, next) = avx!((
            A8(_mm256_castsi256_ps(_mm256_slli_epi32::<31>(t))),
            _mm256_add_epi32(t, _mm256_set1_epi32(1))
        ));
        let (sin, cos) = (A8::select(swap, c, s), A8::select(swap, s, c));
        (sin.flip_by_bit1(t), cos.flip_by_bit1(next))
    }
}

/// `A8 op A8` and `A8 op f32` (the scalar in every lane).
macro_rules! binary {
    ($trait:ident, $method:ident, $assign:ident, $assign_method:ident, $intrinsic:ident) => {
        impl $trait for A8 {
            type Output = A8;
            #[inline(always)]
            fn $method(self, other: A8) -> A8 {
                avx!(A8($intrinsic(self.0, other.0)))
            }
        }
        impl $trait<f32> for A8 {
            type Output = A8;
            #[inline(always)]
            fn $method(self, other: f32) -> A8 {
                self.$method(A8::splat32(other))
            }
        }
        impl std::ops::$assign for A8 {
            #[inline(always)]
            fn $assign_method(&mut self, other: A8) {
                *self = self.$method(other);
            }
        }
    };
}

binary!(Add, add, AddAssign, add_assign, _mm256_add_ps);
binary!(Sub, sub, SubAssign, sub_assign, _mm256_sub_ps);
binary!(Mul, mul, MulAssign, mul_assign, _mm256_mul_ps);

impl Neg for A8 {
    type Output = A8;
    #[inline(always)]
    fn neg(self) -> A8 {
        avx!(A8(_mm256_xor_ps(self.0, _mm256_set1_ps(-0.0))))
    }
}

impl BitOr for A8 {
    type Output = A8;
    #[inline(always)]
    fn bitor(self, other: A8) -> A8 {
        avx!(A8(_mm256_or_ps(self.0, other.0)))
    }
}

/// Whether this CPU can run `A8`'s operations (the tests below skip them elsewhere).
#[cfg(test)]
pub(crate) fn supported() -> bool {
    is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
}

#[cfg(test)]
mod tests {
    use super::super::lanes::LANE_BITS;
    use super::super::lanes::tests::lane;
    use super::*;
    use proptest::prelude::*;

    /// The bits of each lane, so that NaN lanes compare equal.
    fn bits(v: [f32; 8]) -> [u32; 8] {
        v.map(f32::to_bits)
    }

    proptest! {
        /// Every operation gives `F8`'s lanes and masks bit for bit.
        #[test]
        fn every_operation_is_f8s(
            a in prop::array::uniform8(lane()),
            b in prop::array::uniform8(lane()),
            c in prop::array::uniform8(lane()),
            s in -1e3f32..1e3,
        ) {
            prop_assume!(supported());
            let (fa, fb, fc) = (F8(a), F8(b), F8(c));
            let (xa, xb, xc) = (A8::new(a), A8::new(b), A8::new(c));
            let same = |f: F8, x: A8| bits(f.0) == bits(x.to_array());
            prop_assert!(same(fa + fb, xa + xb));
            prop_assert!(same(fa - fb, xa - xb));
            prop_assert!(same(fa * fb, xa * xb));
            prop_assert!(same(fa + s, xa + s));
            prop_assert!(same(fa - s, xa - s));
            prop_assert!(same(fa * s, xa * s));
            prop_assert!(same(-fa, -xa));
            prop_assert!(same(fa.mul_add(fb, fc), xa.mul_add(xb, xc)));
            prop_assert!(same(Lane::max(fa, fb), Lane::max(xa, xb)));
            prop_assert!(same(Lane::min(fa, fb), Lane::min(xa, xb)));
            prop_assert!(same(Lane::abs(fa), Lane::abs(xa)));
            prop_assert!(same(Lane::sqrt(fa), Lane::sqrt(xa)));
            let (mut f, mut x) = (fa, xa);
            f += fb;
            x += xb;
            prop_assert!(same(f, x));
            prop_assert_eq!(fa.hit_mask(), xa.hit_mask());
            prop_assert_eq!(fa.non_finite_mask(), xa.non_finite_mask());
            prop_assert_eq!(F8::any(fa.simd_gt(fb)), A8::any(xa.simd_gt(xb)));
            prop_assert_eq!(
                fa.simd_gt(fb).bitmask() | fb.simd_gt(fc).bitmask(),
                (xa.simd_gt(xb) | xb.simd_gt(xc)).sign_bits()
            );
            prop_assert_eq!(fa.lane_min().to_bits(), xa.lane_min().to_bits());
            prop_assert_eq!(fa.lane_max().to_bits(), xa.lane_max().to_bits());
            prop_assert!(fa.hit_mask() <= LANE_BITS);
            let boxes = ([fa, fb, fc], [fb, fc, fa]);
            let query = ([F8([s; 8]), fb, fc], [F8([-s; 8]), fc, fa]);
            prop_assert_eq!(
                <F8 as Lane>::apart_bits(query, (&boxes.0, &boxes.1)),
                A8::apart_bits(query, (&boxes.0, &boxes.1))
            );
        }

        /// The quadrant step swaps and signs as `F8`'s does, for every quadrant's bits.
        #[test]
        fn quadrant_is_f8s(
            k in prop::array::uniform8(-1000i32..1000),
            s in prop::array::uniform8(-1f32..1.0),
            c in prop::array::uniform8(-1f32..1.0),
        ) {
            prop_assume!(supported());
            // `y`'s low bits are k's, as in `sin_cos`.
            let y = k.map(|k| k as f32 + 1.5 * 8_388_608.0);
            let (fs, fc) = F8::quadrant(F8(y), F8(s), F8(c));
            let (xs, xc) = A8::quadrant(A8::new(y), A8::new(s), A8::new(c));
            prop_assert_eq!(bits(fs.0), bits(xs.to_array()));
            prop_assert_eq!(bits(fc.0), bits(xc.to_array()));
        }
    }
}
