//! The plain description of one SFC ([`SfcSpec`]), its enums, and the validation of every
//! sectorial condition of docs/sfc.md §4 ([`check_spec`]).

use serde::{Deserialize, Serialize};

use crate::error::SfcError;

/// Membership-function family of docs/sfc.md §4 (Decision "membership functions").
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// The paper's family: triangle Z on (-P1, 0, P1); set k (1 <= k < m) is
    /// trapezoid(P_{2k-2}, P_{2k-1}, P_{2k}, P_{2k+1}); set m is the shoulder rising on
    /// [P_{2m-2}, P_{2m-1}]. Needs 2m-1 support values.
    #[default]
    Trapezoidal,
    /// Triangles peaking at P_k (P0 = 0): set k is triangle(P_{k-1}, P_k, P_{k+1}); set m is the
    /// shoulder rising on [P_{m-1}, P_m]. Needs m support values.
    Triangular,
}

impl Family {
    /// Number of positive support values the family needs for `m` positive sets (M = 2m+1).
    pub fn supports_needed(self, m: usize) -> usize {
        match self {
            Family::Trapezoidal => (2 * m).saturating_sub(1),
            Family::Triangular => m,
        }
    }

    /// Lower-case name, as in the JSON documents.
    pub fn words(self) -> &'static str {
        match self {
            Family::Trapezoidal => "trapezoidal",
            Family::Triangular => "triangular",
        }
    }
}

/// Inference t-norm (docs/sfc.md §4, (19)-(20)); the defuzzifier is always the centre average.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Inference {
    /// Product inference (19)/(23), the paper's: phi is bilinear on every cell of the
    /// breakpoint grid.
    #[default]
    Product,
    /// Minimum inference (20).
    Minimum,
}

/// One of the two inputs of an SFC.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Input {
    /// x1 = position error q~, degrees; the columns of the rule table.
    X1,
    /// x2 = velocity error q~', degrees per second; the rows of the rule table.
    X2,
}

impl Input {
    /// The input in words, as used in messages: `"q~"` or `"q~'"`.
    pub fn words(self) -> &'static str {
        match self {
            Input::X1 => "q~",
            Input::X2 => "q~'",
        }
    }

    /// The [`SfcSpec`] field holding this input's supports.
    pub fn supports_field(self) -> &'static str {
        match self {
            Input::X1 => "x1_supports",
            Input::X2 => "x2_supports",
        }
    }

    /// Which axis of the rule table holds this input's sets: `"columns"` or `"rows"`.
    pub fn table_axis(self) -> &'static str {
        match self {
            Input::X1 => "columns",
            Input::X2 => "rows",
        }
    }

    /// Unit of the input as given to [`Sfc::phi`](crate::Sfc::phi).
    pub fn unit(self) -> &'static str {
        match self {
            Input::X1 => "deg",
            Input::X2 => "deg/s",
        }
    }
}

/// Plain description of one SFC (what the controller document holds per joint), docs/sfc.md §4.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SfcSpec {
    /// Membership family of both inputs.
    pub family: Family,
    /// Inference t-norm.
    pub inference: Inference,
    /// Positive support values P1 < P2 < ... of the q~ input, deg (P0 = 0 implicit).
    pub x1_supports: Vec<f64>,
    /// Positive support values of the q~' input, deg/s (P0 = 0 implicit).
    pub x2_supports: Vec<f64>,
    /// Positive output singletons Y1 < ... < Ym', N m (Y0 = 0 implicit, negatives mirrored).
    pub singletons: Vec<f64>,
    /// `rules[row][col]`: row = x2 set l2 = -m2..m2 (top row l2 = -m2), col = x1 set
    /// l1 = -m1..m1; entry = consequent index r in -m'..m'.
    pub rules: Vec<Vec<i32>>,
}

impl SfcSpec {
    /// Number of sets (2m+1) of `input` according to the rule table (columns for q~, rows
    /// for q~'); 0 for an empty table. Not validated.
    pub fn set_count(&self, input: Input) -> usize {
        match input {
            Input::X1 => self.rules.first().map_or(0, Vec::len),
            Input::X2 => self.rules.len(),
        }
    }

    /// Supports of `input`.
    pub fn supports(&self, input: Input) -> &[f64] {
        match input {
            Input::X1 => &self.x1_supports,
            Input::X2 => &self.x2_supports,
        }
    }

    /// Consequent index r(l1, l2), if inside the table (signed set indices of docs/sfc.md §4).
    pub fn rule(&self, l1: i64, l2: i64) -> Option<i32> {
        let m1 = (self.set_count(Input::X1) / 2) as i64;
        let m2 = (self.set_count(Input::X2) / 2) as i64;
        let row = usize::try_from(l2.checked_add(m2)?).ok()?;
        let col = usize::try_from(l1.checked_add(m1)?).ok()?;
        self.rules.get(row)?.get(col).copied()
    }
}

/// The paper's Table 1 rule table (5 x 5, rows l2 = -2..2 of q~', columns l1 = -2..2 of q~).
pub fn paper_rule_table() -> Vec<Vec<i32>> {
    vec![
        vec![-2, -2, -1, 0, 0],
        vec![-2, -2, -1, 0, 0],
        vec![-1, -1, 0, 1, 1],
        vec![0, 0, 1, 2, 2],
        vec![0, 0, 1, 2, 2],
    ]
}

/// Every violated sectorial condition of `spec`, in the order: table shape (1), singletons
/// (1, 2), supports (1, 2, 3), consequents (1, 4, 5). Empty means valid; [`Sfc::new`]
/// returns the first entry. Checks that depend on a well-formed table are skipped when the
/// shape is wrong.
///
/// [`Sfc::new`]: crate::Sfc::new
pub fn check_spec(spec: &SfcSpec) -> Vec<SfcError> {
    let mut errs = Vec::new();
    let shape_ok = check_shape(spec, &mut errs);
    check_singletons(&spec.singletons, &mut errs);
    if shape_ok {
        for input in [Input::X1, Input::X2] {
            let m = spec.set_count(input) / 2;
            check_supports(spec.family, input, m, spec.supports(input), &mut errs);
        }
        check_rules(spec, &mut errs);
    }
    errs
}

/// Condition 1 on the table: non-empty, rectangular, odd set counts of at least 3.
fn check_shape(spec: &SfcSpec, errs: &mut Vec<SfcError>) -> bool {
    let rows = spec.rules.len();
    let cols = spec.rules.first().map_or(0, Vec::len);
    if rows == 0 || cols == 0 {
        errs.push(SfcError::EmptyRules);
        return false;
    }
    let mut ok = true;
    for (row, r) in spec.rules.iter().enumerate() {
        if r.len() != cols {
            errs.push(SfcError::RaggedRules {
                row,
                l2: row as i64 - (rows / 2) as i64,
                expected: cols,
                found: r.len(),
            });
            ok = false;
        }
    }
    for (input, count) in [(Input::X1, cols), (Input::X2, rows)] {
        if count % 2 == 0 {
            errs.push(SfcError::EvenSetCount { input, count });
            ok = false;
        } else if count < 3 {
            errs.push(SfcError::TooFewSets { input, count });
            ok = false;
        }
    }
    ok
}

fn check_singletons(ys: &[f64], errs: &mut Vec<SfcError>) {
    if ys.is_empty() {
        errs.push(SfcError::NoSingletons);
        return;
    }
    let mut all_ok = true;
    for (index, &value) in ys.iter().enumerate() {
        if !value.is_finite() {
            errs.push(SfcError::NonFiniteSingleton { index, value });
            all_ok = false;
        } else if value <= 0.0 {
            errs.push(SfcError::NonPositiveSingleton { index, value });
            all_ok = false;
        }
    }
    if all_ok {
        for (i, w) in ys.windows(2).enumerate() {
            if w[1] <= w[0] {
                errs.push(SfcError::SingletonsNotIncreasing {
                    index: i + 1,
                    prev: w[0],
                    next: w[1],
                });
            }
        }
    }
}

/// Conditions 1 (count), 2 (finite, positive, strictly increasing), 3 (transitions wide
/// enough that 1/width is finite, so adjacent sets stay complementary in floating point).
fn check_supports(family: Family, input: Input, m: usize, ps: &[f64], errs: &mut Vec<SfcError>) {
    let expected = family.supports_needed(m);
    if ps.len() != expected {
        errs.push(SfcError::SupportCount {
            input,
            family,
            sets: 2 * m + 1,
            expected,
            found: ps.len(),
        });
        return;
    }
    let mut values_ok = true;
    for (index, &value) in ps.iter().enumerate() {
        if !value.is_finite() {
            errs.push(SfcError::NonFiniteSupport {
                input,
                index,
                value,
            });
            values_ok = false;
        } else if value <= 0.0 {
            errs.push(SfcError::NonPositiveSupport {
                input,
                index,
                value,
            });
            values_ok = false;
        }
    }
    if !values_ok {
        return;
    }
    let mut increasing = true;
    for (i, w) in ps.windows(2).enumerate() {
        if w[1] <= w[0] {
            errs.push(SfcError::SupportsNotIncreasing {
                input,
                index: i + 1,
                prev: w[0],
                next: w[1],
            });
            increasing = false;
        }
    }
    if !increasing {
        return;
    }
    let mut lo = 0.0;
    for &hi in ps {
        let w: f64 = hi - lo;
        if !(w > 0.0 && (1.0 / w).is_finite()) {
            errs.push(SfcError::TransitionTooNarrow { input, lo, hi });
        }
        lo = hi;
    }
}

/// Conditions 1 (consequent range), 4 (monotone rows and columns, r(0,0) = 0,
/// antisymmetry) and 5 (Lemma 3 distinctness (42)). The table shape is already valid.
fn check_rules(spec: &SfcSpec, errs: &mut Vec<SfcError>) {
    let rows = spec.rules.len();
    let cols = spec.rules[0].len();
    let m1 = (cols / 2) as i64;
    let m2 = (rows / 2) as i64;
    let mp = spec.singletons.len();
    let r = |l1: i64, l2: i64| spec.rules[(l2 + m2) as usize][(l1 + m1) as usize];
    for l2 in -m2..=m2 {
        for l1 in -m1..=m1 {
            let v = r(l1, l2);
            if (v as i64).unsigned_abs() > mp as u64 {
                errs.push(SfcError::ConsequentOutOfRange {
                    l1,
                    l2,
                    r: v,
                    max: mp,
                });
            }
        }
    }
    for l2 in -m2..=m2 {
        for l1 in -m1..m1 {
            let (left, right) = (r(l1, l2), r(l1 + 1, l2));
            if right < left {
                errs.push(SfcError::RowNotMonotone {
                    l2,
                    l1,
                    left,
                    right,
                });
            }
        }
    }
    for l1 in -m1..=m1 {
        for l2 in -m2..m2 {
            let (upper, lower) = (r(l1, l2), r(l1, l2 + 1));
            if lower < upper {
                errs.push(SfcError::ColumnNotMonotone {
                    l1,
                    l2,
                    upper,
                    lower,
                });
            }
        }
    }
    let centre = r(0, 0);
    if centre != 0 {
        errs.push(SfcError::CentreNotZero { found: centre });
    }
    // Each mirrored pair once: the half with l2 > 0, or l2 == 0 and l1 > 0.
    for l2 in 0..=m2 {
        for l1 in -m1..=m1 {
            if l2 == 0 && l1 <= 0 {
                continue;
            }
            let (v, mirror) = (r(l1, l2), r(-l1, -l2));
            if mirror as i64 != -(v as i64) {
                errs.push(SfcError::NotAntisymmetric {
                    l1,
                    l2,
                    r: v,
                    mirror,
                });
            }
        }
    }
    for l2 in -m2..=m2 {
        let c = r(0, l2);
        for l1 in [1, -1] {
            if r(l1, l2) == c {
                errs.push(SfcError::Lemma3Distinctness { l1, l2, r: c });
            }
        }
    }
}

/// Linguistic labels of 2m+1 sets ordered l = -m..m: `N Z P` (m = 1), `NB NS Z PS PB`
/// (m = 2, the paper's), `NB NM NS Z PS PM PB` (m = 3), else `N4 .. N1 Z P1 .. P4`.
pub fn set_labels(m: usize) -> Vec<String> {
    let positive: Vec<String> = match m {
        1 => vec!["P".into()],
        2 => vec!["PS".into(), "PB".into()],
        3 => vec!["PS".into(), "PM".into(), "PB".into()],
        _ => (1..=m).map(|k| format!("P{k}")).collect(),
    };
    let mut out: Vec<String> = positive
        .iter()
        .rev()
        .map(|s| s.replacen('P', "N", 1))
        .collect();
    out.push("Z".into());
    out.extend(positive);
    out
}
