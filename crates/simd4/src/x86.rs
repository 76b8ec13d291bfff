//! The AVX2 implementation of [`F64x4`] and its comparison masks [`M64x4`].
//!
//! Soundness: an [`F64x4`] can only be made through an [`Avx2`] token, and a token only
//! exists once AVX2 has been detected, so holding a vector proves that its instructions run
//! here; that is what makes the methods safe. They are `#[inline(always)]` wrappers of the
//! intrinsics and must end up inside a function compiled with AVX2, i.e. called (through
//! `#[inline(always)]` code only) from a `#[target_feature(enable = "avx2")]` function,
//! where each intrinsic inlines to one instruction.

use std::arch::x86_64::*;

/// Proof that this processor has AVX2 (zero-sized; copy it freely).
#[derive(Clone, Copy, Debug)]
pub struct Avx2(());

impl Avx2 {
    /// The token, if the processor has AVX2.
    #[inline]
    pub fn new() -> Option<Avx2> {
        crate::avx2_detected().then_some(Avx2(()))
    }

    /// All lanes `v`.
    #[inline(always)]
    pub fn splat(self, v: f64) -> F64x4 {
        // SAFETY: AVX2 is present (token).
        F64x4(unsafe { _mm256_set1_pd(v) })
    }

    /// Lanes `a[0..4]`.
    #[inline(always)]
    pub fn load(self, a: &[f64; 4]) -> F64x4 {
        // SAFETY: AVX2 is present (token); `a` is four readable f64, loaded unaligned.
        F64x4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
    }
}

/// Four `f64` lanes (lane l = element l of the `[f64; 4]` it was loaded from).
#[derive(Clone, Copy, Debug)]
pub struct F64x4(__m256d);

/// The result of a lane-wise comparison: all bits set in a lane where it holds.
#[derive(Clone, Copy, Debug)]
pub struct M64x4(__m256d);

/// Lane-wise binary operations on the register type.
macro_rules! binary {
    ($($(#[$doc:meta])* $name:ident => $intr:ident;)*) => {
        $(
            $(#[$doc])*
            #[inline(always)]
            pub fn $name(self, o: F64x4) -> F64x4 {
                // SAFETY: AVX2 is present (a vector exists only through a token).
                F64x4(unsafe { $intr(self.0, o.0) })
            }
        )*
    };
}

/// Lane-wise comparisons (ordered, quiet: false when either side is NaN).
macro_rules! compare {
    ($($(#[$doc:meta])* $name:ident => $pred:ident;)*) => {
        $(
            $(#[$doc])*
            #[inline(always)]
            pub fn $name(self, o: F64x4) -> M64x4 {
                // SAFETY: AVX2 is present (a vector exists only through a token).
                M64x4(unsafe { _mm256_cmp_pd::<$pred>(self.0, o.0) })
            }
        )*
    };
}

// Named methods rather than operator traits: every operation in the simulator's 4-lane code
// reads as the scalar expression it mirrors, operation by operation, in the same order.
#[allow(clippy::should_implement_trait)]
impl F64x4 {
    binary! {
        /// `self + o` lane-wise.
        add => _mm256_add_pd;
        /// `self - o` lane-wise.
        sub => _mm256_sub_pd;
        /// `self * o` lane-wise.
        mul => _mm256_mul_pd;
        /// `self / o` lane-wise.
        div => _mm256_div_pd;
    }

    compare! {
        /// `self >= o` lane-wise.
        ge => _CMP_GE_OQ;
        /// `self > o` lane-wise.
        gt => _CMP_GT_OQ;
        /// `self < o` lane-wise.
        lt => _CMP_LT_OQ;
        /// `self == o` lane-wise (-0 == +0).
        eq => _CMP_EQ_OQ;
    }

    /// The lanes as an array.
    #[inline(always)]
    pub fn to_array(self) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: AVX2 is present; `out` is four writable f64, stored unaligned.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }

    /// The lanes truncated to `i32` (`x as i32` for |x| < 2^31; out of range gives
    /// `i32::MIN`), straight from the register: no round trip through memory, whose
    /// store-to-load forwarding from a 256-bit store to 64-bit loads stalls.
    #[inline(always)]
    pub fn to_i32(self) -> [i32; 4] {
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

    /// `f64::abs` lane-wise (clears the sign bit).
    #[inline(always)]
    pub fn abs(self) -> F64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token).
        F64x4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }

    /// `f64::copysign(self, sign)` lane-wise.
    #[inline(always)]
    pub fn copysign(self, sign: F64x4) -> F64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token).
        F64x4(unsafe {
            let m = _mm256_set1_pd(-0.0);
            _mm256_or_pd(_mm256_andnot_pd(m, self.0), _mm256_and_pd(m, sign.0))
        })
    }

    /// `if m { a } else { b }` lane-wise (bit copies).
    #[inline(always)]
    pub fn select(m: M64x4, a: F64x4, b: F64x4) -> F64x4 {
        // SAFETY: AVX2 is present (a vector exists only through a token).
        F64x4(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
    }
}

impl M64x4 {
    /// Bit l set where lane l holds.
    #[inline(always)]
    pub fn bits(self) -> u32 {
        // SAFETY: AVX2 is present (a mask exists only through a vector).
        unsafe { _mm256_movemask_pd(self.0) as u32 }
    }

    /// 1.0 where the lane holds, 0.0 elsewhere.
    #[inline(always)]
    pub fn ones(self) -> F64x4 {
        // SAFETY: AVX2 is present (a mask exists only through a vector).
        F64x4(unsafe { _mm256_and_pd(self.0, _mm256_set1_pd(1.0)) })
    }

    /// Lane-wise and.
    #[inline(always)]
    pub fn and(self, o: M64x4) -> M64x4 {
        // SAFETY: AVX2 is present (a mask exists only through a vector).
        M64x4(unsafe { _mm256_and_pd(self.0, o.0) })
    }

    /// Lane-wise or.
    #[inline(always)]
    pub fn or(self, o: M64x4) -> M64x4 {
        // SAFETY: AVX2 is present (a mask exists only through a vector).
        M64x4(unsafe { _mm256_or_pd(self.0, o.0) })
    }

    /// Lane-wise `self and not o`.
    #[inline(always)]
    pub fn and_not(self, o: M64x4) -> M64x4 {
        // SAFETY: AVX2 is present (a mask exists only through a vector).
        M64x4(unsafe { _mm256_andnot_pd(o.0, self.0) })
    }
}

/// Rows `r[i]` -> columns: `out[j]` lane i is `r[i]` lane j (a 4x4 transpose).
#[inline(always)]
pub fn transpose(r: [F64x4; 4]) -> [F64x4; 4] {
    // SAFETY: AVX2 is present (vectors exist only through a token).
    unsafe {
        let t0 = _mm256_unpacklo_pd(r[0].0, r[1].0); // r0[0] r1[0] r0[2] r1[2]
        let t1 = _mm256_unpackhi_pd(r[0].0, r[1].0); // r0[1] r1[1] r0[3] r1[3]
        let t2 = _mm256_unpacklo_pd(r[2].0, r[3].0);
        let t3 = _mm256_unpackhi_pd(r[2].0, r[3].0);
        [
            F64x4(_mm256_permute2f128_pd::<0x20>(t0, t2)),
            F64x4(_mm256_permute2f128_pd::<0x20>(t1, t3)),
            F64x4(_mm256_permute2f128_pd::<0x31>(t0, t2)),
            F64x4(_mm256_permute2f128_pd::<0x31>(t1, t3)),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bitwise equal, any NaN matching any NaN (payloads differ between constant folding
    /// and the processor's default NaN, and nothing downstream reads them).
    fn same(a: [f64; 4], b: [f64; 4]) {
        for (x, y) in a.iter().zip(b) {
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{a:?} vs {b:?}"
            );
        }
    }

    #[test]
    fn lanes_match_scalar_operations() {
        let Some(t) = Avx2::new() else {
            eprintln!("no AVX2 here: nothing to compare");
            return;
        };
        let a = [1.5, -0.0, f64::NAN, -3.25e-300];
        let b = [0.1, 0.0, 2.0, f64::INFINITY];
        {
            let (x, y) = (t.load(&a), t.load(&b));
            let f = |op: fn(f64, f64) -> f64| std::array::from_fn(|l| op(a[l], b[l]));
            same(x.add(y).to_array(), f(|p, q| p + q));
            same(x.sub(y).to_array(), f(|p, q| p - q));
            same(x.mul(y).to_array(), f(|p, q| p * q));
            same(x.div(y).to_array(), f(|p, q| p / q));
            same(x.abs().to_array(), a.map(f64::abs));
            same(y.copysign(x).to_array(), f(|p, q| q.copysign(p)));
            let pick = |m: M64x4| F64x4::select(m, x, y).to_array();
            same(pick(x.ge(y)), f(|p, q| if p >= q { p } else { q }));
            same(pick(x.gt(y)), f(|p, q| if p > q { p } else { q }));
            same(pick(x.lt(y)), f(|p, q| if p < q { p } else { q }));
            same(pick(x.eq(y)), f(|p, q| if p == q { p } else { q }));
            assert_eq!(x.eq(y).bits(), 0b0010);
            same(x.eq(y).ones().to_array(), [0.0, 1.0, 0.0, 0.0]);
            assert_eq!(x.ge(y).and(x.eq(y)).bits(), 0b0010);
            assert_eq!(x.ge(y).bits(), 0b0011);
            assert_eq!(x.ge(y).or(x.lt(y)).bits(), 0b1011);
            assert_eq!(x.ge(y).and_not(x.eq(y)).bits(), 0b0001);
            same(t.splat(2.5).to_array(), [2.5; 4]);
            let ints = [3.0, -7.9, 1e10, 65.0];
            assert_eq!(t.load(&ints).to_i32(), [3, -7, i32::MIN, 65]);
            let rows = [0, 1, 2, 3].map(|i| t.load(&[0, 1, 2, 3].map(|j| (4 * i + j) as f64)));
            let cols = transpose(rows).map(|c| c.to_array());
            for (j, c) in cols.iter().enumerate() {
                same(*c, [0, 1, 2, 3].map(|i| (4 * i + j) as f64));
            }
        }
    }
}
