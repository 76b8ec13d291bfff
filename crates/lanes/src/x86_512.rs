//! The AVX-512 implementation: [`Avx512`], [`F64x8`], [`M64x8`] (AVX-512F, with AVX2 for
//! the 256-bit halves).
//!
//! Soundness: as for [`crate::Avx2`], vectors exist only through a token, which exists only
//! once AVX-512F and AVX2 have been detected.

use crate::x86::{transpose4, Avx2};
use crate::{Isa, Mask, Vf64};
use std::arch::x86_64::*;

/// Proof that this processor has AVX-512F and AVX2 (zero-sized; copy it freely).
#[derive(Clone, Copy, Debug)]
pub struct Avx512(());

impl Avx512 {
    /// The `target_feature` list to compile this token's code with.
    pub const FEATURES: &'static str = "avx512f,avx2";

    /// The token, if the processor has AVX-512F and AVX2.
    #[inline]
    pub fn new() -> Option<Avx512> {
        crate::avx512_detected().then_some(Avx512(()))
    }
}

/// Eight `f64` lanes in a 512-bit register.
#[derive(Clone, Copy, Debug)]
pub struct F64x8(__m512d);

/// The result of a lane-wise comparison of [`F64x8`]: bit l set where lane l holds.
#[derive(Clone, Copy, Debug)]
pub struct M64x8(__mmask8);

impl Isa<8> for Avx512 {
    type V = F64x8;
    type M = M64x8;

    #[inline(always)]
    fn splat(self, x: f64) -> F64x8 {
        // SAFETY: AVX-512F is present (token).
        F64x8(unsafe { _mm512_set1_pd(x) })
    }

    #[inline(always)]
    fn load(self, a: &[f64; 8]) -> F64x8 {
        // SAFETY: AVX-512F is present (token); `a` is eight readable f64, loaded unaligned.
        F64x8(unsafe { _mm512_loadu_pd(a.as_ptr()) })
    }

    #[inline(always)]
    fn ones(self, m: M64x8) -> F64x8 {
        // SAFETY: AVX-512F is present (token).
        F64x8(unsafe { _mm512_maskz_mov_pd(m.0, _mm512_set1_pd(1.0)) })
    }

    #[inline(always)]
    fn columns(self, rows: [&[f64; 4]; 8]) -> [F64x8; 4] {
        let avx2 = Avx2(());
        let lo = transpose4(avx2, [rows[0], rows[1], rows[2], rows[3]]);
        let hi = transpose4(avx2, [rows[4], rows[5], rows[6], rows[7]]);
        // SAFETY: AVX-512F is present (token).
        unsafe {
            [
                F64x8(_mm512_insertf64x4::<1>(
                    _mm512_castpd256_pd512(lo[0].0),
                    hi[0].0,
                )),
                F64x8(_mm512_insertf64x4::<1>(
                    _mm512_castpd256_pd512(lo[1].0),
                    hi[1].0,
                )),
                F64x8(_mm512_insertf64x4::<1>(
                    _mm512_castpd256_pd512(lo[2].0),
                    hi[2].0,
                )),
                F64x8(_mm512_insertf64x4::<1>(
                    _mm512_castpd256_pd512(lo[3].0),
                    hi[3].0,
                )),
            ]
        }
    }
}

impl Vf64<8> for F64x8 {
    type M = M64x8;

    x86_lane_ops! { F64x8, M64x8, _mm512_cmp_pd_mask, _mm512_add_pd, _mm512_sub_pd, _mm512_mul_pd, _mm512_div_pd }

    #[inline(always)]
    fn sqrt(self) -> F64x8 {
        // SAFETY: AVX-512F is present (a vector exists only through a token).
        F64x8(unsafe { _mm512_sqrt_pd(self.0) })
    }

    #[inline(always)]
    fn abs(self) -> F64x8 {
        // SAFETY: AVX-512F is present (a vector exists only through a token).
        F64x8(unsafe { _mm512_abs_pd(self.0) })
    }

    #[inline(always)]
    fn copysign(self, sign: F64x8) -> F64x8 {
        // SAFETY: AVX-512F is present (a vector exists only through a token).
        F64x8(unsafe {
            let m = _mm512_set1_epi64(i64::MIN);
            let mag = _mm512_andnot_epi64(m, _mm512_castpd_si512(self.0));
            let sgn = _mm512_and_epi64(m, _mm512_castpd_si512(sign.0));
            _mm512_castsi512_pd(_mm512_or_epi64(mag, sgn))
        })
    }

    #[inline(always)]
    fn select(m: M64x8, a: F64x8, b: F64x8) -> F64x8 {
        // SAFETY: AVX-512F is present (a vector exists only through a token).
        F64x8(unsafe { _mm512_mask_blend_pd(m.0, b.0, a.0) })
    }

    #[inline(always)]
    fn to_array(self) -> [f64; 8] {
        let mut out = [0.0; 8];
        // SAFETY: AVX-512F is present; `out` is eight writable f64, stored unaligned.
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }

    #[inline(always)]
    fn to_i32(self) -> [i32; 8] {
        // SAFETY: AVX-512F and AVX2 are present (a vector exists only through a token).
        unsafe {
            let i = _mm512_cvttpd_epi32(self.0);
            [
                _mm256_extract_epi32::<0>(i),
                _mm256_extract_epi32::<1>(i),
                _mm256_extract_epi32::<2>(i),
                _mm256_extract_epi32::<3>(i),
                _mm256_extract_epi32::<4>(i),
                _mm256_extract_epi32::<5>(i),
                _mm256_extract_epi32::<6>(i),
                _mm256_extract_epi32::<7>(i),
            ]
        }
    }
}

impl Mask for M64x8 {
    #[inline(always)]
    fn bits(self) -> u32 {
        u32::from(self.0)
    }

    #[inline(always)]
    fn and(self, o: M64x8) -> M64x8 {
        M64x8(self.0 & o.0)
    }

    #[inline(always)]
    fn or(self, o: M64x8) -> M64x8 {
        M64x8(self.0 | o.0)
    }

    #[inline(always)]
    fn and_not(self, o: M64x8) -> M64x8 {
        M64x8(self.0 & !o.0)
    }
}
