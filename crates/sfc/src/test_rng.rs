//! Test support of the crate's unit tests: a seeded generator of test points (the 64-bit
//! linear congruential generator of Knuth's MMIX), so the tests need no RNG crate.

/// Numbers in [-1, 1) from the generator x -> 6364136223846793005 x + 1442695040888963407
/// (mod 2^64) started at `seed`: each step's top 53 bits, scaled.
pub(crate) fn uniform_pm1(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
