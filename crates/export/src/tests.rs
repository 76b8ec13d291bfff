//! Whole-text exports of a tiny hand-made SFC (one set each side of Z on both inputs,
//! triangular family, two singletons), compared with text written by hand from the formats:
//! fuzzylite's FLL (`Ramp start end` is 0 at start and 1 at end) and MATLAB's FIS (rules
//! `e-MF de-MF, out-MF (weight) : AND`, 1-based), plus the shared number format.

use crate::{fis::fis_of_spec, fll::fll_of_spec, num, plain};
use sfc::{Family, Inference, Sfc, SfcSpec};

/// q~ supports {2 deg}, q~' supports {4 deg/s}, singletons {3, 5 N m}; the rule table
/// (rows de = N, Z, P; columns e = N, Z, P) is non-decreasing, antisymmetric and every
/// entry off the Z column differs from its row's Z entry (Lemma 3).
fn tiny(inference: Inference) -> SfcSpec {
    let spec = SfcSpec {
        family: Family::Triangular,
        inference,
        x1_supports: vec![2.0],
        x2_supports: vec![4.0],
        singletons: vec![3.0, 5.0],
        rules: vec![vec![-2, -1, 0], vec![-1, 0, 1], vec![0, 1, 2]],
    };
    Sfc::new(spec.clone()).expect("the tiny SFC satisfies the sectorial conditions");
    spec
}

/// The nine rules in table order (rows de, columns e), as FLL rule lines.
/// (The string starts on its first line: a backslash continuation would eat the indentation.)
const FLL_RULES: &str = "  rule: if e is N and de is N then u is NB
  rule: if e is Z and de is N then u is NS
  rule: if e is P and de is N then u is Z
  rule: if e is N and de is Z then u is NS
  rule: if e is Z and de is Z then u is Z
  rule: if e is P and de is Z then u is PS
  rule: if e is N and de is P then u is Z
  rule: if e is Z and de is P then u is PS
  rule: if e is P and de is P then u is PB
";

#[test]
fn fll_of_the_tiny_sfc() {
    let expected = format!(
        "\
#sfc-tune export (fuzzylite language): joint 1 of tiny_ SFC
#phi(e, de) of docs/sfc.md §4: zero-order Takagi-Sugeno, centre average (23)
Engine: sfc_joint1
  description: sectorial fuzzy controller of joint 1, inputs e = q~ (deg), de = q~' (deg/s), output u (N m)
InputVariable: e
  description: position error q~ of joint, deg
  enabled: true
  range: -4.0 4.0
  lock-range: false
  term: N Ramp 0.0 -2.0
  term: Z Triangle -2.0 0.0 2.0
  term: P Ramp 0.0 2.0
InputVariable: de
  description: velocity error q~' of joint, deg/s
  enabled: true
  range: -8.0 8.0
  lock-range: false
  term: N Ramp 0.0 -4.0
  term: Z Triangle -4.0 0.0 4.0
  term: P Ramp 0.0 4.0
OutputVariable: u
  description: feedback torque phi, N m
  enabled: true
  range: -5.0 5.0
  lock-range: false
  aggregation: UnboundedSum
  defuzzifier: WeightedAverage TakagiSugeno
  default: nan
  lock-previous: false
  term: NB Constant -5.0
  term: NS Constant -3.0
  term: Z Constant 0.0
  term: PS Constant 3.0
  term: PB Constant 5.0
RuleBlock: rules
  description: rule table rows = de sets, columns = e sets (docs/sfc.md §4)
  enabled: true
  conjunction: AlgebraicProduct
  disjunction: none
  implication: none
  activation: General
{FLL_RULES}"
    );
    // The quote in the title is not allowed in an FLL comment: it becomes `_`.
    assert_eq!(
        fll_of_spec(&tiny(Inference::Product), 1, "tiny\" SFC"),
        expected
    );
    let min = fll_of_spec(&tiny(Inference::Minimum), 1, "tiny");
    assert!(min.contains("\n  conjunction: Minimum\n"), "{min}");
}

/// The FIS section of input `k`, `name`, with one set each side of Z on the support `s`
/// and the range end `r` (100 s): shoulders as trapezoids out to the range ends.
fn fis_input(k: usize, name: &str, s: &str, r: &str) -> String {
    format!(
        "[Input{k}]
Name='{name}'
Range=[-{r} {r}]
NumMFs=3
MF1='N':'trapmf',[-{r} -{r} -{s} 0.0]
MF2='Z':'trimf',[-{s} 0.0 {s}]
MF3='P':'trapmf',[0.0 {s} {r} {r}]
"
    )
}

#[test]
fn fis_of_the_tiny_sfc() {
    // Ranges are 100 times the outermost support; the outer shoulders become trapezoids
    // whose far vertices sit at the range ends.
    let expected = format!(
        "\
[System]
Name='sfc_joint2'
Type='sugeno'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=9
AndMethod='min'
OrMethod='probor'
ImpMethod='prod'
AggMethod='sum'
DefuzzMethod='wtaver'

{}
{}
[Output1]
Name='u'
Range=[-5.0 5.0]
NumMFs=5
MF1='NB':'constant',[-5.0]
MF2='NS':'constant',[-3.0]
MF3='Z':'constant',[0.0]
MF4='PS':'constant',[3.0]
MF5='PB':'constant',[5.0]

[Rules]
1 1, 1 (1) : 1
2 1, 2 (1) : 1
3 1, 3 (1) : 1
1 2, 2 (1) : 1
2 2, 3 (1) : 1
3 2, 4 (1) : 1
1 3, 3 (1) : 1
2 3, 4 (1) : 1
3 3, 5 (1) : 1
",
        fis_input(1, "e", "2.0", "200.0"),
        fis_input(2, "de", "4.0", "400.0")
    );
    assert_eq!(fis_of_spec(&tiny(Inference::Minimum), 2), expected);
    let prod = fis_of_spec(&tiny(Inference::Product), 2);
    assert!(prod.contains("\nAndMethod='prod'\n"), "{prod}");
}

#[test]
fn numbers_and_names_are_safe_for_every_target() {
    assert_eq!(num(-0.0), "0.0");
    assert_eq!(num(125.5), "125.5");
    assert_eq!(num(2.5e-8), "2.5e-8");
    assert_eq!(plain("a 'b' \"c\" *d* #e é"), "a _b_ _c_ _d_ _e _");
}
