//! The in-project fuzzer of sfc-tune (issue 12): structural mutations ([`mutate`]) of every
//! fixture under `fixtures/` (and of a checkpoint made by a tiny tune), run in-process
//! through every document loader and the library entry points of the commands
//! ([`targets`]), deterministically for a seed.
//!
//! `cargo test --release -p sfc-fuzz --test fuzz` runs it (and so does the workspace's test
//! command, which CI runs): 100,000 documents by default. It fails on a panic (with the seed
//! and case number to reproduce it), on a case whose live allocations exceed the limit, and
//! on a rejection that does not name the file or, for a document that parses as JSON, the
//! field. Environment: `SFC_FUZZ_CASES` (number of documents), `SFC_FUZZ_SEED` (default 12),
//! `SFC_FUZZ_CASE` (run that one case only, printing the document; `SFC_FUZZ_OUT=FILE` writes
//! it whole to FILE), `SFC_FUZZ_THREADS` (default 2). The `cargo fuzz` target in `fuzz/` drives the loaders for longer runs.

pub mod mutate;
pub mod targets;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One generated case: which seed document, the mutated text, and whether the slower
/// follow-ups run.
pub struct Case {
    /// Index into [`targets::Context::seeds`].
    pub seed: usize,
    /// The mutated document.
    pub text: String,
    /// Which follow-ups run ([`targets::Context::run`]): 2 in one case of 50, 1 in one of
    /// 8, else 0.
    pub depth: u8,
}

/// Case number `case` of the run with seed `seed`: a function of the two only, so any case
/// can be reproduced alone.
pub fn make_case(ctx: &targets::Context, seed: u64, case: u64) -> Case {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ case.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    // Every seed document in turn, so each fixture gets its share.
    let s = (case % ctx.seeds.len() as u64) as usize;
    let depth = if rng.gen_ratio(1, 50) {
        2
    } else if rng.gen_ratio(1, 8) {
        1
    } else {
        0
    };
    let seed_doc = &ctx.seeds[s];
    let value = match &seed_doc.full {
        Some(full) if rng.gen_ratio(1, 40) => full,
        _ => &seed_doc.value,
    };
    let text = if rng.gen_ratio(1, 100) {
        // Now and then the document unmutated (it must be accepted).
        value.to_string()
    } else {
        mutate::Mutator::new(&mut rng, &ctx.kinds, &ctx.donors).mutate(value)
    };
    Case {
        seed: s,
        text,
        depth,
    }
}
