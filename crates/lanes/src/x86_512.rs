//! The AVX-512 implementation: [`Avx512`], [`F64x8`], [`U64x8`], [`M64x8`] (AVX-512F, with AVX2 for
//! the 256-bit halves).
//!
//! Soundness: as for [`crate::Avx2`], vectors exist only through a token, which exists only
//! once AVX-512F and AVX2 have been detected.

use crate::{row_out_of_bounds, Isa, Mask, Row8, RowTables, Vf64, Vu64};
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

/// Eight `u64` lanes in a 512-bit register.
#[derive(Clone, Copy, Debug)]
pub struct U64x8(__m512i);

/// The result of a lane-wise comparison of [`F64x8`]: bit l set where lane l holds.
#[derive(Clone, Copy, Debug)]
pub struct M64x8(__mmask8);

impl Isa<8> for Avx512 {
    type V = F64x8;
    type M = M64x8;
    type U = U64x8;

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
    fn load_u64(self, a: &[u64; 8]) -> U64x8 {
        // SAFETY: AVX-512F is present (token); `a` is eight readable u64, loaded unaligned.
        U64x8(unsafe { _mm512_loadu_si512(a.as_ptr().cast()) })
    }

    #[inline(always)]
    fn ones(self, m: M64x8) -> F64x8 {
        // SAFETY: AVX-512F is present (token).
        F64x8(unsafe { _mm512_maskz_mov_pd(m.0, _mm512_set1_pd(1.0)) })
    }

    const PREDICATE_MASKS: bool = true;

    #[inline(always)]
    fn columns_at(self, tables: &RowTables<'_, 8>, idx: U64x8) -> [F64x8; 4] {
        self.check_rows(tables, idx);
        // SAFETY: every idx[l] is below the length of table l (just checked).
        self.columns(unsafe { self.row_refs::<_, 5>(tables, idx) })
    }

    #[inline(always)]
    unsafe fn columns_at_unchecked(self, tables: &RowTables<'_, 8>, idx: U64x8) -> [F64x8; 4] {
        // SAFETY: every idx[l] is below the length of table l (the caller's contract).
        self.columns(unsafe { self.row_refs::<_, 5>(tables, idx) })
    }

    #[inline(always)]
    fn columns8_at(self, tables: &RowTables<'_, 8, Row8>, idx: U64x8) -> [F64x8; 8] {
        self.check_rows(tables, idx);
        // SAFETY: every idx[l] is below the length of table l (just checked).
        unsafe { self.columns8_at_unchecked(tables, idx) }
    }

    /// The four-value halves of the rows, each half as in [`Isa::columns`].
    #[inline(always)]
    unsafe fn columns8_at_unchecked(
        self,
        tables: &RowTables<'_, 8, Row8>,
        idx: U64x8,
    ) -> [F64x8; 8] {
        // SAFETY: every idx[l] is below the length of table l (the caller's contract).
        let rows = unsafe { self.row_refs::<_, 6>(tables, idx) };
        let [a, b, c, d] = self.columns(rows.map(Row8::lo));
        let [e, f, g, h] = self.columns(rows.map(Row8::hi));
        [a, b, c, d, e, f, g, h]
    }

    /// Two rows per register as loaded (rows 2i and 2i + 2 of each group of four, the
    /// upper one inserted straight from memory, which costs a blend rather than a
    /// shuffle), then one in-lane unpack and one 128-bit shuffle per column: three
    /// operations after the loads instead of the four of two 4 x 4 transposes and an
    /// insert.
    #[inline(always)]
    fn columns(self, rows: [&[f64; 4]; 8]) -> [F64x8; 4] {
        // SAFETY: AVX-512F is present (token); each row is four readable f64, loaded
        // unaligned.
        unsafe {
            // Blocks of two f64: z0 = [r0.lo r0.hi r2.lo r2.hi], z1 the same of r1, r3.
            let z0 = pair(rows[0], rows[2]);
            let z1 = pair(rows[1], rows[3]);
            let z2 = pair(rows[4], rows[6]);
            let z3 = pair(rows[5], rows[7]);
            // t0 = [r0[0] r1[0] | r0[2] r1[2] | r2[0] r3[0] | r2[2] r3[2]], t2 of r4..r7.
            let t0 = _mm512_unpacklo_pd(z0, z1);
            let t1 = _mm512_unpackhi_pd(z0, z1);
            let t2 = _mm512_unpacklo_pd(z2, z3);
            let t3 = _mm512_unpackhi_pd(z2, z3);
            // Blocks 0, 2 of a then 0, 2 of b (0x88), or 1, 3 of each (0xdd).
            [
                F64x8(_mm512_shuffle_f64x2::<0x88>(t0, t2)),
                F64x8(_mm512_shuffle_f64x2::<0x88>(t1, t3)),
                F64x8(_mm512_shuffle_f64x2::<0xdd>(t0, t2)),
                F64x8(_mm512_shuffle_f64x2::<0xdd>(t1, t3)),
            ]
        }
    }
}

/// Rows `a` and `b` in the lower and upper halves of one register (no closure: it is
/// compiled with the caller's features only when inlined).
///
/// # Safety
/// AVX-512F must be present.
#[inline(always)]
unsafe fn pair(a: &[f64; 4], b: &[f64; 4]) -> __m512d {
    // SAFETY: AVX-512F is present (caller); each row is four readable f64, loaded unaligned.
    unsafe {
        _mm512_insertf64x4::<1>(
            _mm512_castpd256_pd512(_mm256_loadu_pd(a.as_ptr())),
            _mm256_loadu_pd(b.as_ptr()),
        )
    }
}

impl Avx512 {
    /// Panics unless every `idx[l]` is below the length of table l.
    #[inline(always)]
    fn check_rows<R>(self, t: &RowTables<'_, 8, R>, idx: U64x8) {
        // SAFETY: AVX-512F is present (token); `len` is eight readable u64.
        unsafe {
            let len = _mm512_loadu_si512(t.len.as_ptr().cast());
            if _mm512_cmplt_epu64_mask(idx.0, len) != 0xff {
                row_out_of_bounds();
            }
        }
    }

    /// The rows `idx` of `t` (the addresses of [`Isa::columns_at`]); rows of `R` are
    /// `1 << SHIFT` bytes apart.
    ///
    /// # Safety
    /// Every `idx[l]` must be below the length of table l.
    #[inline(always)]
    unsafe fn row_refs<'a, R, const SHIFT: u32>(
        self,
        t: &RowTables<'a, 8, R>,
        idx: U64x8,
    ) -> [&'a R; 8] {
        const { assert!(std::mem::size_of::<R>() == 1 << SHIFT) };
        // SAFETY: AVX-512F is present (token); `addr` is eight readable u64.
        let a = unsafe {
            let base = _mm512_loadu_si512(t.addr.as_ptr().cast());
            // Row i starts `i << SHIFT` bytes after row 0.
            U64x8(_mm512_add_epi64(base, _mm512_slli_epi64::<SHIFT>(idx.0))).to_array()
        };
        // SAFETY: a[l] is the address of row idx[l] < len[l] of table l (the caller's
        // contract), which `t` borrows for 'a (the provenance of row 0's address was
        // exposed by `RowTables::new`).
        unsafe {
            let row = |p: u64| &*std::ptr::with_exposed_provenance::<R>(p as usize);
            [
                row(a[0]),
                row(a[1]),
                row(a[2]),
                row(a[3]),
                row(a[4]),
                row(a[5]),
                row(a[6]),
                row(a[7]),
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
    fn xor_where(self, m: M64x8, d: F64x8) -> F64x8 {
        // SAFETY: AVX-512F is present (a vector exists only through a token).
        F64x8(unsafe {
            let s = _mm512_castpd_si512(self.0);
            _mm512_castsi512_pd(_mm512_mask_xor_epi64(s, m.0, s, _mm512_castpd_si512(d.0)))
        })
    }

    #[inline(always)]
    fn at_most(self, hi: F64x8) -> F64x8 {
        // SAFETY: AVX-512F is present (a vector exists only through a token). MINPD
        // returns its second operand unless the first is less: `hi < self ? hi : self`.
        F64x8(unsafe { _mm512_min_pd(hi.0, self.0) })
    }

    #[inline(always)]
    fn at_least(self, lo: F64x8) -> F64x8 {
        // SAFETY: AVX-512F is present (a vector exists only through a token). MAXPD
        // returns its second operand unless the first is greater: `lo > self ? lo : self`.
        F64x8(unsafe { _mm512_max_pd(lo.0, self.0) })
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

impl Vu64<8> for U64x8 {
    type M = M64x8;

    #[inline(always)]
    fn add_where(self, m: M64x8, o: U64x8) -> U64x8 {
        // SAFETY: AVX-512F is present (a vector exists only through a token).
        U64x8(unsafe { _mm512_mask_add_epi64(self.0, m.0, self.0, o.0) })
    }

    #[inline(always)]
    fn to_array(self) -> [u64; 8] {
        // SAFETY: AVX-512F and AVX2 are present (a vector exists only through a token).
        unsafe {
            let lo = _mm512_castsi512_si256(self.0);
            let hi = _mm512_extracti64x4_epi64::<1>(self.0);
            [
                _mm256_extract_epi64::<0>(lo) as u64,
                _mm256_extract_epi64::<1>(lo) as u64,
                _mm256_extract_epi64::<2>(lo) as u64,
                _mm256_extract_epi64::<3>(lo) as u64,
                _mm256_extract_epi64::<0>(hi) as u64,
                _mm256_extract_epi64::<1>(hi) as u64,
                _mm256_extract_epi64::<2>(hi) as u64,
                _mm256_extract_epi64::<3>(hi) as u64,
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
