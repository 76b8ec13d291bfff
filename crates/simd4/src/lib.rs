//! Four `f64` lanes in one AVX2 register ([`F64x4`]) for the lockstep simulation of GA
//! candidates, chosen at run time ([`avx2_detected`]), so one binary runs everywhere.
//!
//! Every operation is the lane-wise IEEE-754 operation of the scalar code it replaces:
//! addition, subtraction, multiplication and division round the same at any vector width,
//! comparisons are the ordered, quiet predicates of Rust's `<`, `>`, `>=`, `==` (false when
//! either side is NaN), a select copies bits, and nothing is fused (no FMA). So a 4-lane
//! computation written operation for operation like its scalar original gives the same bits
//! in every lane, and the simulator's output does not depend on the processor.
//!
//! Vectors are made through an [`Avx2`] token, which exists only once AVX2 is detected, so
//! every method is safe. The methods are `#[inline(always)]` wrappers of the intrinsics;
//! call the code that uses them (itself `#[inline(always)]`) from a function marked
//! `#[target_feature(enable = "avx2")]`, which compiles it all with AVX2 (elsewhere each
//! intrinsic stays an out-of-line call). On other architectures the types
//! do not exist and [`avx2_detected`] is false.

#![warn(missing_docs)]

/// Whether this processor runs the [`F64x4`] code (x86-64 with AVX2; the result is cached
/// by the standard library).
#[inline]
pub fn avx2_detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(target_arch = "x86_64")]
mod x86;
#[cfg(target_arch = "x86_64")]
pub use x86::{transpose, Avx2, F64x4, M64x4};
