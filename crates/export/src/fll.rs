//! The fuzzylite language (FLL) export: one engine per joint, loadable by fuzzylite (C++,
//! 6.0 and later) and pyfuzzylite (7, 8).
//!
//! Choices that make fuzzylite reproduce `phi` exactly (docs/sfc.md §4, (19), (20), (23)):
//! - inputs `e` (q~, deg) and `de` (q~', deg/s) with `Triangle` / `Trapezoid` terms and the
//!   outer sets as `Ramp` terms, which stay at membership 1 beyond the outermost support for
//!   any input, so no value outside the declared range needs clamping (`lock-range: false`);
//! - output `u` (N m) with one `Constant` term per singleton, `WeightedAverage TakagiSugeno`;
//! - conjunction `AlgebraicProduct` (product inference) or `Minimum` (minimum inference);
//! - aggregation `UnboundedSum`: pyfuzzylite 8 groups the activations of one term with the
//!   aggregation operator before the weighted average, and the centre average of (23) sums
//!   the weights of all rules sharing a consequent. fuzzylite 6 ignores it (same result).
//!
//! The declared input ranges are cosmetic (plots in fuzzylite's tools): twice the outermost
//! support.

use crate::shapes::{input_sets, set_labels, Shape};
use crate::{joint_spec, num, plain, ExportError};
use sfc::{Inference, Input, SfcSpec};
use sfc_docs::ControllerDoc;
use std::fmt::Write;

/// The FLL text of joint `joint` (1-based) of an `sfc_ff` definition.
pub fn fll(doc: &ControllerDoc, joint: usize) -> Result<String, ExportError> {
    let spec = joint_spec(doc, joint)?;
    Ok(fll_of_spec(spec, joint, &doc.display_name()))
}

/// The FLL text of one validated SFC; `joint` (1-based) and `title` only name things.
pub fn fll_of_spec(spec: &SfcSpec, joint: usize, title: &str) -> String {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(
        w,
        "#sfc-tune export (fuzzylite language): joint {joint} of {}",
        plain(title)
    );
    let _ = writeln!(
        w,
        "#phi(e, de) of docs/sfc.md §4: zero-order Takagi-Sugeno, centre average (23)"
    );
    let _ = writeln!(w, "Engine: sfc_joint{joint}");
    let _ = writeln!(
        w,
        "  description: sectorial fuzzy controller of joint {joint}, inputs e = q~ (deg), de = q~' (deg/s), output u (N m)"
    );
    for (input, name, what) in [
        (Input::X1, "e", "position error q~ of joint, deg"),
        (Input::X2, "de", "velocity error q~' of joint, deg/s"),
    ] {
        let top = *spec.supports(input).last().unwrap_or(&1.0);
        let range = 2.0 * top;
        let _ = writeln!(w, "InputVariable: {name}");
        let _ = writeln!(w, "  description: {what}");
        let _ = writeln!(w, "  enabled: true");
        let _ = writeln!(w, "  range: {} {}", num(-range), num(range));
        let _ = writeln!(w, "  lock-range: false");
        let labels = set_labels(spec.set_count(input) / 2);
        for (shape, label) in input_sets(spec, input).iter().zip(&labels) {
            let term = match *shape {
                Shape::Triangle(a, b, c) => format!("Triangle {} {} {}", num(a), num(b), num(c)),
                Shape::Trapezoid(a, b, c, d) => {
                    format!("Trapezoid {} {} {} {}", num(a), num(b), num(c), num(d))
                }
                Shape::ShoulderLeft { outer, inner } => {
                    format!("Ramp {} {}", num(inner), num(outer))
                }
                Shape::ShoulderRight { inner, outer } => {
                    format!("Ramp {} {}", num(inner), num(outer))
                }
            };
            let _ = writeln!(w, "  term: {label} {term}");
        }
    }
    let mp = spec.singletons.len();
    let ymax = spec.singletons[mp - 1];
    let out_labels = set_labels(mp);
    let _ = writeln!(w, "OutputVariable: u");
    let _ = writeln!(w, "  description: feedback torque phi, N m");
    let _ = writeln!(w, "  enabled: true");
    let _ = writeln!(w, "  range: {} {}", num(-ymax), num(ymax));
    let _ = writeln!(w, "  lock-range: false");
    let _ = writeln!(w, "  aggregation: UnboundedSum");
    let _ = writeln!(w, "  defuzzifier: WeightedAverage TakagiSugeno");
    let _ = writeln!(w, "  default: nan");
    let _ = writeln!(w, "  lock-previous: false");
    for (r, label) in (-(mp as i64)..=mp as i64).zip(&out_labels) {
        let _ = writeln!(w, "  term: {label} Constant {}", num(singleton(spec, r)));
    }
    let _ = writeln!(w, "RuleBlock: rules");
    let _ = writeln!(
        w,
        "  description: rule table rows = de sets, columns = e sets (docs/sfc.md §4)"
    );
    let _ = writeln!(w, "  enabled: true");
    let conj = match spec.inference {
        Inference::Product => "AlgebraicProduct",
        Inference::Minimum => "Minimum",
    };
    let _ = writeln!(w, "  conjunction: {conj}");
    let _ = writeln!(w, "  disjunction: none");
    let _ = writeln!(w, "  implication: none");
    let _ = writeln!(w, "  activation: General");
    let l1 = set_labels(spec.set_count(Input::X1) / 2);
    let l2 = set_labels(spec.set_count(Input::X2) / 2);
    for (row, rules) in spec.rules.iter().enumerate() {
        for (col, &r) in rules.iter().enumerate() {
            let out = &out_labels[(r + mp as i32) as usize];
            let _ = writeln!(
                w,
                "  rule: if e is {} and de is {} then u is {out}",
                l1[col], l2[row]
            );
        }
    }
    s
}

/// Signed singleton of consequent index r (N m).
pub(crate) fn singleton(spec: &SfcSpec, r: i64) -> f64 {
    match r {
        0 => 0.0,
        r if r > 0 => spec.singletons[r as usize - 1],
        r => -spec.singletons[(-r) as usize - 1],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_joint1_text() {
        let doc = sfc_docs::fixtures::paper_sfc();
        let t = fll(&doc, 1).unwrap();
        assert!(t.contains("  term: NB Ramp -53.77 -125.5\n"), "{t}");
        assert!(t.contains("  term: NS Trapezoid -125.5 -53.77 -6.518 0.0\n"));
        assert!(t.contains("  term: Z Triangle -6.518 0.0 6.518\n"));
        assert!(t.contains("  term: PB Ramp 138.5 871.8\n"));
        assert!(t.contains("  term: NB Constant -204.5\n"));
        assert!(t.contains("  rule: if e is NB and de is NB then u is NB\n"));
        assert!(t.contains("  rule: if e is Z and de is PS then u is PS\n"));
        assert_eq!(t.matches("  rule: ").count(), 25);
        assert_eq!(t, fll(&doc, 1).unwrap(), "deterministic");
    }

    #[test]
    fn pd_and_bad_joint_are_errors() {
        assert_eq!(
            fll(&sfc_docs::fixtures::paper_pd_ga(), 1),
            Err(ExportError::NotSfc)
        );
        let e = fll(&sfc_docs::fixtures::paper_sfc(), 3).unwrap_err();
        assert!(e.to_string().contains("joint 3 does not exist"), "{e}");
    }
}
