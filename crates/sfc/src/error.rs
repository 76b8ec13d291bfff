//! The error enum of SFC validation: one variant per violated rule, each naming the field, the
//! input in words (q~ / q~'), the offending values and the sectorial condition of docs/sfc.md §4.

use crate::spec::{Family, Input};

/// Why an [`SfcSpec`](crate::SfcSpec) is not a valid sectorial fuzzy controller.
///
/// Every variant belongs to one sectorial condition of docs/sfc.md §4 (see
/// [`SfcError::condition`]) and one field of the spec (see [`SfcError::field`]). Rule
/// indices `l1`, `l2`, `r` are the signed set indices of docs/sfc.md §4 (`-m..m`), not row/column
/// positions. Conditions 3 (complementary convex sets, triangle at zero) and 6 (centre-average
/// defuzzifier, product or minimum inference) hold by construction of the families and of
/// [`Inference`](crate::Inference); condition 3 can only fail through floating-point
/// degeneracy ([`SfcError::TransitionTooNarrow`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SfcError {
    /// The rule table has no rows, or a row has no entries (condition 1).
    #[error("rules: the rule table is empty, it needs at least 3 rows and 3 columns (sectorial condition 1)")]
    EmptyRules,
    /// Row `row` (0-based, top row is l2 = -m2) has `found` entries, the first row has `expected`.
    #[error("rules: row {row} (l2 = {l2}) has {found} entries, row 0 has {expected}: the table must be rectangular (sectorial condition 1)")]
    RaggedRules {
        /// 0-based row position.
        row: usize,
        /// Signed set index of that row, if the row count is odd (else the position minus half).
        l2: i64,
        /// Entries expected (length of the first row).
        expected: usize,
        /// Entries found.
        found: usize,
    },
    /// An input has an even number of sets (columns for q~, rows for q~').
    #[error("input {} (rules): the number of sets must be odd, the rule table has {count} {} (sectorial condition 1)", .input.words(), .input.table_axis())]
    EvenSetCount {
        /// The input whose set count is even.
        input: Input,
        /// Number of sets found.
        count: usize,
    },
    /// An input has fewer than 3 sets (Lemma 3 needs the sets -1, 0, +1).
    #[error("input {} (rules): at least 3 sets are needed, the rule table has {count} {} (sectorial condition 1)", .input.words(), .input.table_axis())]
    TooFewSets {
        /// The input concerned.
        input: Input,
        /// Number of sets found.
        count: usize,
    },
    /// The supports vector does not have the length the family needs for the set count.
    #[error("input {} ({}): the {} family with {sets} sets needs {expected} support values, found {found} (sectorial condition 1)", .input.words(), .input.supports_field(), .family.words())]
    SupportCount {
        /// The input concerned.
        input: Input,
        /// The membership family of the spec.
        family: Family,
        /// Number of sets of that input (2m+1) from the rule table.
        sets: usize,
        /// Support values needed (2m-1 trapezoidal, m triangular).
        expected: usize,
        /// Support values given.
        found: usize,
    },
    /// No positive output singleton given.
    #[error("singletons: at least one positive output singleton is needed, found none (sectorial condition 1)")]
    NoSingletons,
    /// A consequent index is outside -m'..m'.
    #[error("rules: consequent r({l1},{l2}) = {r} is outside -{max}..{max} (the output has {} singletons) (sectorial condition 1)", 2 * .max + 1)]
    ConsequentOutOfRange {
        /// Set index of q~.
        l1: i64,
        /// Set index of q~'.
        l2: i64,
        /// The offending consequent index.
        r: i32,
        /// m' = number of positive singletons.
        max: usize,
    },
    /// A support value is NaN or infinite.
    #[error("input {} ({}): support value P{} must be finite, found {value} (sectorial condition 2)", .input.words(), .input.supports_field(), .index + 1)]
    NonFiniteSupport {
        /// The input concerned.
        input: Input,
        /// 0-based position in the supports vector (P_{index+1}).
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A support value is zero or negative (P0 = 0 is implicit).
    #[error("input {} ({}): support value P{} must be positive, found {value} (sectorial condition 2)", .input.words(), .input.supports_field(), .index + 1)]
    NonPositiveSupport {
        /// The input concerned.
        input: Input,
        /// 0-based position in the supports vector.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// Two consecutive support values are not strictly increasing.
    #[error("input {} ({}): support values must be strictly increasing: {prev} then {next} (sectorial condition 2)", .input.words(), .input.supports_field())]
    SupportsNotIncreasing {
        /// The input concerned.
        input: Input,
        /// 0-based position of `next`.
        index: usize,
        /// P_index.
        prev: f64,
        /// P_{index+1}.
        next: f64,
    },
    /// An output singleton is NaN or infinite.
    #[error("singletons: output singleton Y{} must be finite, found {value} (sectorial condition 2)", .index + 1)]
    NonFiniteSingleton {
        /// 0-based position (Y_{index+1}).
        index: usize,
        /// The value found.
        value: f64,
    },
    /// An output singleton is zero or negative (Y0 = 0 is implicit, negatives are mirrored).
    #[error("singletons: output singleton Y{} must be positive, found {value} (sectorial condition 2)", .index + 1)]
    NonPositiveSingleton {
        /// 0-based position.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// Two consecutive singletons are not strictly increasing.
    #[error("singletons: output singletons must be strictly increasing: {prev} then {next} (sectorial condition 2)")]
    SingletonsNotIncreasing {
        /// 0-based position of `next`.
        index: usize,
        /// Y_index.
        prev: f64,
        /// Y_{index+1}.
        next: f64,
    },
    /// A transition between two sets is too narrow (or too wide) to be evaluated in floating
    /// point, so the sets would not be complementary numerically.
    #[error("input {} ({}): the transition between {lo} and {hi} is too narrow to evaluate, adjacent sets would not be complementary (sectorial condition 3)", .input.words(), .input.supports_field())]
    TransitionTooNarrow {
        /// The input concerned.
        input: Input,
        /// Start of the transition.
        lo: f64,
        /// End of the transition.
        hi: f64,
    },
    /// A row decreases from left to right.
    #[error("rules: consequents must be non-decreasing left to right: row l2 = {l2} has r({l1},{l2}) = {left} then r({},{l2}) = {right} (sectorial condition 4)", .l1 + 1)]
    RowNotMonotone {
        /// Row set index (q~').
        l2: i64,
        /// Column set index of `left` (q~); `right` is at l1 + 1.
        l1: i64,
        /// r(l1, l2).
        left: i32,
        /// r(l1 + 1, l2).
        right: i32,
    },
    /// A column decreases from top to bottom.
    #[error("rules: consequents must be non-decreasing top to bottom: column l1 = {l1} has r({l1},{l2}) = {upper} then r({l1},{}) = {lower} (sectorial condition 4)", .l2 + 1)]
    ColumnNotMonotone {
        /// Column set index (q~).
        l1: i64,
        /// Row set index of `upper` (q~'); `lower` is at l2 + 1.
        l2: i64,
        /// r(l1, l2).
        upper: i32,
        /// r(l1, l2 + 1).
        lower: i32,
    },
    /// r(0,0) is not 0.
    #[error("rules: r(0,0) must be 0, found {found} (sectorial condition 4)")]
    CentreNotZero {
        /// The consequent index found at the centre.
        found: i32,
    },
    /// r(-l1,-l2) != -r(l1,l2).
    #[error("rules: the table must be antisymmetric, r(-l1,-l2) = -r(l1,l2): r({l1},{l2}) = {r} but r({},{}) = {mirror} (sectorial condition 4)", -.l1, -.l2)]
    NotAntisymmetric {
        /// Column set index.
        l1: i64,
        /// Row set index.
        l2: i64,
        /// r(l1, l2).
        r: i32,
        /// r(-l1, -l2).
        mirror: i32,
    },
    /// Lemma 3 distinctness (42) fails: r(+-1, l2) == r(0, l2).
    #[error("rules: Lemma 3 distinctness (42) needs r({l1},{l2}) != r(0,{l2}), both are {r} (sectorial condition 5)")]
    Lemma3Distinctness {
        /// +1 or -1.
        l1: i64,
        /// Row set index.
        l2: i64,
        /// The common consequent index.
        r: i32,
    },
}

impl SfcError {
    /// The spec field the error is about: `"x1_supports"`, `"x2_supports"`, `"singletons"`
    /// or `"rules"`.
    pub fn field(&self) -> &'static str {
        use SfcError::*;
        match self {
            SupportCount { input, .. }
            | NonFiniteSupport { input, .. }
            | NonPositiveSupport { input, .. }
            | SupportsNotIncreasing { input, .. }
            | TransitionTooNarrow { input, .. } => input.supports_field(),
            NoSingletons
            | NonFiniteSingleton { .. }
            | NonPositiveSingleton { .. }
            | SingletonsNotIncreasing { .. } => "singletons",
            EmptyRules
            | RaggedRules { .. }
            | EvenSetCount { .. }
            | TooFewSets { .. }
            | ConsequentOutOfRange { .. }
            | RowNotMonotone { .. }
            | ColumnNotMonotone { .. }
            | CentreNotZero { .. }
            | NotAntisymmetric { .. }
            | Lemma3Distinctness { .. } => "rules",
        }
    }

    /// The sectorial condition (1..=6) of docs/sfc.md §4 that is violated.
    pub fn condition(&self) -> u8 {
        use SfcError::*;
        match self {
            EmptyRules
            | RaggedRules { .. }
            | EvenSetCount { .. }
            | TooFewSets { .. }
            | SupportCount { .. }
            | NoSingletons
            | ConsequentOutOfRange { .. } => 1,
            NonFiniteSupport { .. }
            | NonPositiveSupport { .. }
            | SupportsNotIncreasing { .. }
            | NonFiniteSingleton { .. }
            | NonPositiveSingleton { .. }
            | SingletonsNotIncreasing { .. } => 2,
            TransitionTooNarrow { .. } => 3,
            RowNotMonotone { .. }
            | ColumnNotMonotone { .. }
            | CentreNotZero { .. }
            | NotAntisymmetric { .. } => 4,
            Lemma3Distinctness { .. } => 5,
        }
    }

    /// The input the error is about, if it concerns one input.
    pub fn input(&self) -> Option<Input> {
        use SfcError::*;
        match self {
            EvenSetCount { input, .. }
            | TooFewSets { input, .. }
            | SupportCount { input, .. }
            | NonFiniteSupport { input, .. }
            | NonPositiveSupport { input, .. }
            | SupportsNotIncreasing { input, .. }
            | TransitionTooNarrow { input, .. } => Some(*input),
            _ => None,
        }
    }
}
