//! The AVX2 implementation: [`Avx2`], [`F64x4`], [`U64x4`], [`M64x4`].
//!
//! Soundness: an [`F64x4`] can only be made through an [`Avx2`] token, and a token only
//! exists once AVX2 has been detected, so holding a vector proves that its instructions run
//! here; that is what makes the methods safe.

use crate::{row_out_of_bounds, Isa, Mask, Row8, RowTables, Vf64, Vu64};
use std::arch::x86_64::*;

/// Proof that this processor has AVX2 (zero-sized; copy it freely).
#[derive(Clone, Copy, Debug)]
pub struct Avx2(pub(crate) ());

impl Avx2 {
    /// The `target_feature` list to compile this token's code with.
    pub const FEATURES: &'static str = "avx2";

    /// The token, if the processor has AVX2.
    #[inline]
    pub fn new() -> Option<Avx2> {
        crate::avx2_detected().then_some(Avx2(()))
    }
}

/// Four `f64` lanes in a 256-bit register.
#[derive(Clone, Copy, Debug)]
pub struct F64x4(pub(crate) __m256d);

/// Four `u64` lanes in a 256-bit register.
#[derive(Clone, Copy, Debug)]
pub struct U64x4(__m256i);

/// The result of a lane-wise comparison of [`F64x4`]: all bits set in a lane where it holds.
#[derive(Clone, Copy, Debug)]
pub struct M64x4(__m256d);

impl Isa<4> for Avx2 {
    type V = F64x4;
    type M = M64x4;
    type U = U64x4;

    #[inline(always)]
    fn splat(self, x: f64) -> F64x4 {
        // SAFETY: AVX2 is present (token).
        F64x4(unsafe { _mm256_set1_pd(x) })
    }

    #[inline(always)]
    fn load(self, a: &[f64; 4]) -> F64x4 {
        // SAFETY: AVX2 is present (token); `a` is four readable f64, loaded unaligned.
        F64x4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
    }

    #[inline(always)]
    fn load_u64(self, a: &[u64; 4]) -> U64x4 {
        // SAFETY: AVX2 is present (token); `a` is four readable u64, loaded unaligned.
        U64x4(unsafe { _mm256_loadu_si256(a.as_ptr().cast()) })
    }

    #[inline(always)]
    fn ones(self, m: M64x4) -> F64x4 {
        // SAFETY: AVX2 is present (token).
        F64x4(unsafe { _mm256_and_pd(m.0, _mm256_set1_pd(1.0)) })
    }

    #[inline(always)]
    fn columns(self, rows: [&[f64; 4]; 4]) -> [F64x4; 4] {
        transpose4(self, rows)
    }

    #[inline(always)]
    fn columns_at(self, tables: &RowTables<'_, 4>, idx: U64x4) -> [F64x4; 4] {
        check_rows(tables, idx);
        // SAFETY: every idx[l] is below the length of table l (just checked).
        transpose4(self, unsafe { row_refs::<_, 5>(tables, idx) })
    }

    #[inline(always)]
    unsafe fn columns_at_unchecked(self, tables: &RowTables<'_, 4>, idx: U64x4) -> [F64x4; 4] {
        // SAFETY: every idx[l] is below the length of table l (the caller's contract).
        transpose4(self, unsafe { row_refs::<_, 5>(tables, idx) })
    }

    #[inline(always)]
    fn columns8_at(self, tables: &RowTables<'_, 4, Row8>, idx: U64x4) -> [F64x4; 8] {
        check_rows(tables, idx);
        // SAFETY: every idx[l] is below the length of table l (just checked).
        unsafe { self.columns8_at_unchecked(tables, idx) }
    }

    /// Two 4 x 4 transposes, of the rows' halves.
    #[inline(always)]
    unsafe fn columns8_at_unchecked(
        self,
        tables: &RowTables<'_, 4, Row8>,
        idx: U64x4,
    ) -> [F64x4; 8] {
        // SAFETY: every idx[l] is below the length of table l (the caller's contract).
        let rows = unsafe { row_refs::<_, 6>(tables, idx) };
        let [a, b, c, d] = transpose4(self, rows.map(Row8::lo));
        let [e, f, g, h] = transpose4(self, rows.map(Row8::hi));
        [a, b, c, d, e, f, g, h]
    }
}

/// Panics unless every `idx[l]` is below the length of table l.
#[inline(always)]
fn check_rows<R>(tables: &RowTables<'_, 4, R>, idx: U64x4) {
    // SAFETY: AVX2 is present (a vector exists only through a token); `len` is four
    // readable u64.
    unsafe {
        // Unsigned idx < len as a signed comparison with both sign bits flipped.
        let flip = _mm256_set1_epi64x(i64::MIN);
        let len = _mm256_loadu_si256(tables.len.as_ptr().cast());
        let ok = _mm256_cmpgt_epi64(_mm256_xor_si256(len, flip), _mm256_xor_si256(idx.0, flip));
        if _mm256_movemask_pd(_mm256_castsi256_pd(ok)) != 0xf {
            row_out_of_bounds();
        }
    }
}

/// The rows `idx` of `tables` (the addresses of [`Isa::columns_at`]); rows of `R` are
/// `1 << SHIFT` bytes apart.
///
/// # Safety
/// Every `idx[l]` must be below the length of table l.
#[inline(always)]
unsafe fn row_refs<'a, R, const SHIFT: i32>(
    tables: &RowTables<'a, 4, R>,
    idx: U64x4,
) -> [&'a R; 4] {
    const { assert!(std::mem::size_of::<R>() == 1 << SHIFT) };
    // SAFETY: AVX2 is present (a vector exists only through a token); `addr` is four
    // readable u64.
    let a = unsafe {
        let base = _mm256_loadu_si256(tables.addr.as_ptr().cast());
        // Row i starts `i << SHIFT` bytes after row 0.
        U64x4(_mm256_add_epi64(base, _mm256_slli_epi64::<SHIFT>(idx.0))).to_array()
    };
    // SAFETY: a[l] is the address of row idx[l] < len[l] of table l (the caller's
    // contract), which `tables` borrows (the provenance of row 0's address was exposed by
    // `RowTables::new`).
    unsafe {
        let row = |p: u64| &*std::ptr::with_exposed_provenance::<R>(p as usize);
        [row(a[0]), row(a[1]), row(a[2]), row(a[3])]
    }
}

/// Rows -> columns of a 4 x 4 block: `out[j]` lane i is `rows[i][j]`.
#[inline(always)]
pub(crate) fn transpose4(_: Avx2, rows: [&[f64; 4]; 4]) -> [F64x4; 4] {
    // SAFETY: AVX2 is present (token); each row is four readable f64, loaded unaligned.
    unsafe {
        let r = [
            _mm256_loadu_pd(rows[0].as_ptr()),
            _mm256_loadu_pd(rows[1].as_ptr()),
            _mm256_loadu_pd(rows[2].as_ptr()),
            _mm256_loadu_pd(rows[3].as_ptr()),
        ];
        let t0 = _mm256_unpacklo_pd(r[0], r[1]); // r0[0] r1[0] r0[2] r1[2]
        let t1 = _mm256_unpackhi_pd(r[0], r[1]); // r0[1] r1[1] r0[3] r1[3]
        let t2 = _mm256_unpacklo_pd(r[2], r[3]);
        let t3 = _mm256_unpackhi_pd(r[2], r[3]);
        [
            F64x4(_mm256_permute2f128_pd::<0x20>(t0, t2)),
            F64x4(_mm256_permute2f128_pd::<0x20>(t1, t3)),
            F64x4(_mm256_permute2f128_pd::<0x31>(t0, t2)),
            F64x4(_mm256_permute2f128_pd::<0x31>(t1, t3)),
        ]
    }
}

impl Vf64<4> for F64x4 {
    type M = M64x4;

    x86_lane_ops! { F64x4, M64x4, _mm256_cmp_pd, _mm256_add_pd, _mm256_sub_pd, _mm256_mul_pd, _mm256_div_pd }

    #[inline(always)]
    fn sqrt(self) -> F64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token).
        F64x4(unsafe { _mm256_sqrt_pd(self.0) })
    }

    #[inline(always)]
    fn abs(self) -> F64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token).
        F64x4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }

    #[inline(always)]
    fn copysign(self, sign: F64x4) -> F64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token).
        F64x4(unsafe {
            let m = _mm256_set1_pd(-0.0);
            _mm256_or_pd(_mm256_andnot_pd(m, self.0), _mm256_and_pd(m, sign.0))
        })
    }

    #[inline(always)]
    fn select(m: M64x4, a: F64x4, b: F64x4) -> F64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token).
        F64x4(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
    }

    #[inline(always)]
    fn xor_where(self, m: M64x4, d: F64x4) -> F64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token).
        F64x4(unsafe { _mm256_xor_pd(self.0, _mm256_and_pd(m.0, d.0)) })
    }

    #[inline(always)]
    fn at_most(self, hi: F64x4) -> F64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token). MINPD returns
        // its second operand unless the first is less: `hi < self ? hi : self`.
        F64x4(unsafe { _mm256_min_pd(hi.0, self.0) })
    }

    #[inline(always)]
    fn at_least(self, lo: F64x4) -> F64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token). MAXPD returns
        // its second operand unless the first is greater: `lo > self ? lo : self`.
        F64x4(unsafe { _mm256_max_pd(lo.0, self.0) })
    }

    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: AVX2 is present; `out` is four writable f64, stored unaligned.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }

    #[inline(always)]
    fn to_i32(self) -> [i32; 4] {
        // SAFETY: AVX2 is present (a vector exists only through a token).
        unsafe {
            let i = _mm256_cvttpd_epi32(self.0);
            [
                _mm_cvtsi128_si32(i),
                _mm_extract_epi32::<1>(i),
                _mm_extract_epi32::<2>(i),
                _mm_extract_epi32::<3>(i),
            ]
        }
    }
}

impl Vu64<4> for U64x4 {
    type M = M64x4;

    #[inline(always)]
    fn add_where(self, m: M64x4, o: U64x4) -> U64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token). The mask lanes
        // are all ones or all zeros: `o & m` is `o` or 0.
        U64x4(unsafe { _mm256_add_epi64(self.0, _mm256_and_si256(_mm256_castpd_si256(m.0), o.0)) })
    }

    #[inline(always)]
    fn to_array(self) -> [u64; 4] {
        // SAFETY: AVX2 is present (a vector exists only through a token).
        unsafe {
            [
                _mm256_extract_epi64::<0>(self.0) as u64,
                _mm256_extract_epi64::<1>(self.0) as u64,
                _mm256_extract_epi64::<2>(self.0) as u64,
                _mm256_extract_epi64::<3>(self.0) as u64,
            ]
        }
    }
}

impl Mask for M64x4 {
    #[inline(always)]
    fn bits(self) -> u32 {
        // SAFETY: AVX2 is present (a mask exists only through a vector).
        unsafe { _mm256_movemask_pd(self.0) as u32 }
    }

    #[inline(always)]
    fn and(self, o: M64x4) -> M64x4 {
        // SAFETY: AVX2 is present (a mask exists only through a vector).
        M64x4(unsafe { _mm256_and_pd(self.0, o.0) })
    }

    #[inline(always)]
    fn or(self, o: M64x4) -> M64x4 {
        // SAFETY: AVX2 is present (a mask exists only through a vector).
        M64x4(unsafe { _mm256_or_pd(self.0, o.0) })
    }

    #[inline(always)]
    fn and_not(self, o: M64x4) -> M64x4 {
        // SAFETY: AVX2 is present (a mask exists only through a vector).
        M64x4(unsafe { _mm256_andnot_pd(o.0, self.0) })
    }
}
