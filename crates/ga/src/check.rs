//! Range checks of search settings with one wording for every field: an
//! [`GaError::InvalidSettings`] naming the field and the interval, `must be in (0, 1], got 0`.

use crate::GaError;

/// [`GaError::InvalidSettings`] for `field` with `message`.
pub(crate) fn invalid(field: &str, message: impl Into<String>) -> GaError {
    GaError::InvalidSettings {
        field: field.into(),
        message: message.into(),
    }
}

/// `Ok` if `v` lies in `interval`, written as the error states it: `"(0, 1]"`, `"[0, 100]"`,
/// `"(0, 1e6]"` (a parenthesis excludes its bound, a bracket includes it; both bounds finite).
/// NaN and infinities lie in no such interval. Otherwise the error is
/// `must be in {interval}, got {v}`. The bounds are read from the text, so the check and its
/// message cannot disagree.
pub(crate) fn within(field: &str, v: f64, interval: &str) -> Result<(), GaError> {
    let (lo, lo_open, hi, hi_open) = parse_interval(interval);
    let above = if lo_open { v > lo } else { v >= lo };
    let below = if hi_open { v < hi } else { v <= hi };
    if above && below {
        Ok(())
    } else {
        Err(invalid(field, format!("must be in {interval}, got {v}")))
    }
}

/// `Ok` if the count `v` lies in `lo..=hi`; otherwise `must be in {lo}..={hi}, got {v}`.
pub(crate) fn count_within(field: &str, v: usize, lo: usize, hi: usize) -> Result<(), GaError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(invalid(field, format!("must be in {lo}..={hi}, got {v}")))
    }
}

/// `Ok` if `v` is at most the crate's limit `max`, named `limit` (`"MAX_POPULATION"`);
/// otherwise `must be at most {max} (ga::{limit}), got {v}`.
pub(crate) fn at_most(field: &str, v: u64, max: u64, limit: &str) -> Result<(), GaError> {
    if v <= max {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be at most {max} (ga::{limit}), got {v}"),
        ))
    }
}

/// `Ok` unless a population of `np` genomes of `dim` genes exceeds
/// [`crate::MAX_POPULATION_GENES`] genes; then [`too_many_genes`].
pub(crate) fn genes_within(field: &str, np: usize, dim: usize) -> Result<(), GaError> {
    if np.saturating_mul(dim) > crate::MAX_POPULATION_GENES {
        Err(too_many_genes(field, np, dim))
    } else {
        Ok(())
    }
}

/// The error of a population of `np` genomes of `dim` genes over
/// [`crate::MAX_POPULATION_GENES`] genes.
pub(crate) fn too_many_genes(field: &str, np: usize, dim: usize) -> GaError {
    invalid(
        field,
        format!(
            "population x genome dimension must be at most {} (ga::MAX_POPULATION_GENES), got {np} x {dim}",
            crate::MAX_POPULATION_GENES
        ),
    )
}

/// The bounds of an interval written `(a, b]` and so on: `(lo, lo_open, hi, hi_open)`. The
/// texts are this crate's constants; a malformed one is a programming error.
fn parse_interval(text: &str) -> (f64, bool, f64, bool) {
    let lo_open = text.starts_with('(');
    let hi_open = text.ends_with(')');
    let inner = &text[1..text.len() - 1];
    let (lo, hi) = inner
        .split_once(", ")
        .unwrap_or_else(|| panic!("interval {text:?} is not written \"(a, b]\""));
    let bound = |s: &str| -> f64 {
        s.parse()
            .unwrap_or_else(|_| panic!("interval {text:?}: {s:?} is not a number"))
    };
    debug_assert!(text.starts_with(['(', '[']) && text.ends_with([')', ']']));
    (bound(lo), lo_open, bound(hi), hi_open)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(r: Result<(), GaError>) -> String {
        match r {
            Err(GaError::InvalidSettings { field, message }) => format!("{field}: {message}"),
            other => panic!("expected an InvalidSettings error, got {other:?}"),
        }
    }

    #[test]
    fn open_and_closed_bounds_are_told_apart() {
        assert!(within("x", 0.0, "[0, 1]").is_ok());
        assert!(within("x", 1.0, "[0, 1]").is_ok());
        assert!(within("x", 1.0, "(0, 1]").is_ok());
        assert_eq!(
            message(within("x", 0.0, "(0, 1]")),
            "x: must be in (0, 1], got 0"
        );
        assert_eq!(
            message(within("x", 1.0, "(0, 1)")),
            "x: must be in (0, 1), got 1"
        );
        assert_eq!(
            message(within("x", -0.5, "[0, 100]")),
            "x: must be in [0, 100], got -0.5"
        );
        assert!(within("x", 1e6, "(0, 1e6]").is_ok());
        assert_eq!(
            message(within("x", 1000000.5, "(0, 1e6]")),
            "x: must be in (0, 1e6], got 1000000.5"
        );
    }

    #[test]
    fn non_finite_values_lie_in_no_interval() {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(within("x", v, "[0, 1]").is_err(), "{v}");
            assert!(within("x", v, "(0, 2]").is_err(), "{v}");
        }
        assert_eq!(
            message(within("x", f64::NAN, "[0, 1]")),
            "x: must be in [0, 1], got NaN"
        );
    }

    #[test]
    fn counts_include_both_ends() {
        assert!(count_within("m", 1, 1, 1000).is_ok());
        assert!(count_within("m", 1000, 1, 1000).is_ok());
        assert_eq!(
            message(count_within("m", 0, 1, 1000)),
            "m: must be in 1..=1000, got 0"
        );
        assert_eq!(
            message(count_within("m", 1001, 1, 1000)),
            "m: must be in 1..=1000, got 1001"
        );
    }
}
