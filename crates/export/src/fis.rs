//! The MATLAB Fuzzy Logic Toolbox FIS export: one zero-order Sugeno system per joint with
//! `AndMethod='prod'` (product inference (19); `'min'` for minimum inference (20)),
//! `DefuzzMethod='wtaver'` (the centre average (23)), `trimf` / `trapmf` input sets and
//! `constant` outputs, rules in the numeric `[Rules]` format. Loadable by `readfis` and by
//! fuzzylite's FIS importer.
//!
//! The FIS format has no ramp, so the outer shoulders are `trapmf` whose far vertices sit at
//! the end of the declared input range, and the range is wide: [`RANGE_FACTOR`] times the
//! outermost support. Within that range the system reproduces `phi` exactly; beyond it the
//! outer sets fall to 0 (MATLAB warns about out-of-range inputs), so keep inputs inside it.

use crate::fll::singleton;
use crate::shapes::{input_sets, set_labels, Shape};
use crate::{joint_spec, num, ExportError};
use sfc::{Inference, Input, SfcSpec};
use sfc_docs::ControllerDoc;
use std::fmt::Write;

/// Input range of the FIS = +- this factor times the outermost support of the input.
pub const RANGE_FACTOR: f64 = 100.0;

/// The FIS text of joint `joint` (1-based) of an `sfc_ff` definition.
pub fn fis(doc: &ControllerDoc, joint: usize) -> Result<String, ExportError> {
    let spec = joint_spec(doc, joint)?;
    Ok(fis_of_spec(spec, joint))
}

/// The FIS text of one validated SFC; `joint` (1-based) names the system.
pub fn fis_of_spec(spec: &SfcSpec, joint: usize) -> String {
    let mut s = String::new();
    let w = &mut s;
    let rules = spec.rules.len() * spec.rules[0].len();
    let and = match spec.inference {
        Inference::Product => "prod",
        Inference::Minimum => "min",
    };
    let _ = write!(
        w,
        "[System]
Name='sfc_joint{joint}'
Type='sugeno'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules={rules}
AndMethod='{and}'
OrMethod='probor'
ImpMethod='prod'
AggMethod='sum'
DefuzzMethod='wtaver'
"
    );
    for (i, (input, name)) in [(Input::X1, "e"), (Input::X2, "de")]
        .into_iter()
        .enumerate()
    {
        let top = *spec.supports(input).last().unwrap_or(&1.0);
        let r = RANGE_FACTOR * top;
        let labels = set_labels(spec.set_count(input) / 2);
        let sets = input_sets(spec, input);
        let _ = writeln!(w);
        let _ = writeln!(w, "[Input{}]", i + 1);
        let _ = writeln!(w, "Name='{name}'");
        let _ = writeln!(w, "Range=[{} {}]", num(-r), num(r));
        let _ = writeln!(w, "NumMFs={}", sets.len());
        for (k, (shape, label)) in sets.iter().zip(&labels).enumerate() {
            let (kind, params) = match *shape {
                Shape::Triangle(a, b, c) => ("trimf", vec![a, b, c]),
                Shape::Trapezoid(a, b, c, d) => ("trapmf", vec![a, b, c, d]),
                Shape::ShoulderLeft { outer, inner } => ("trapmf", vec![-r, -r, outer, inner]),
                Shape::ShoulderRight { inner, outer } => ("trapmf", vec![inner, outer, r, r]),
            };
            let p: Vec<String> = params.into_iter().map(num).collect();
            let _ = writeln!(w, "MF{}='{label}':'{kind}',[{}]", k + 1, p.join(" "));
        }
    }
    let mp = spec.singletons.len();
    let ymax = spec.singletons[mp - 1];
    let _ = writeln!(w);
    let _ = writeln!(w, "[Output1]");
    let _ = writeln!(w, "Name='u'");
    let _ = writeln!(w, "Range=[{} {}]", num(-ymax), num(ymax));
    let _ = writeln!(w, "NumMFs={}", 2 * mp + 1);
    for (k, (r, label)) in (-(mp as i64)..=mp as i64).zip(set_labels(mp)).enumerate() {
        let _ = writeln!(
            w,
            "MF{}='{label}':'constant',[{}]",
            k + 1,
            num(singleton(spec, r))
        );
    }
    let _ = writeln!(w);
    let _ = writeln!(w, "[Rules]");
    for (row, cols) in spec.rules.iter().enumerate() {
        for (col, &r) in cols.iter().enumerate() {
            // 1-based MF indices: e set, de set, output set; weight 1; connection 1 = AND.
            let _ = writeln!(
                w,
                "{} {}, {} (1) : 1",
                col + 1,
                row + 1,
                r as i64 + mp as i64 + 1
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_joint2_text() {
        let doc = sfc_docs::fixtures::paper_sfc();
        let t = fis(&doc, 2).unwrap();
        assert!(
            t.starts_with("[System]\nName='sfc_joint2'\nType='sugeno'\n"),
            "{t}"
        );
        assert!(t.contains("AndMethod='prod'\n"));
        assert!(t.contains("DefuzzMethod='wtaver'\n"));
        assert!(t.contains("Range=[-16350.0 16350.0]\n"), "{t}");
        assert!(t.contains("MF1='NB':'trapmf',[-16350.0 -16350.0 -163.5 -36.67]\n"));
        assert!(t.contains("MF3='Z':'trimf',[-153.8 0.0 153.8]\n"));
        assert!(t.contains("MF4='PS':'constant',[15.0]\n"));
        // r(l1 = -2, l2 = -2) = -2 -> output MF 1; r(0, 1) = 1 -> MF 4.
        assert!(t.contains("[Rules]\n1 1, 1 (1) : 1\n"));
        assert!(t.contains("\n3 4, 4 (1) : 1\n"));
        assert_eq!(t.lines().filter(|l| l.ends_with("(1) : 1")).count(), 25);
    }
}
