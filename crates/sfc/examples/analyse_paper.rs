//! Prints the analysis (JSON) of the paper's two SFCs (docs/paper-values.md §6).

use sfc::{analysis::analyse, paper_rule_table, Family, Inference, Sfc, SfcSpec};

fn main() {
    let joints = [
        ([6.518, 53.77, 125.5], [122.2, 138.5, 871.8], [82.29, 204.5]),
        ([5.982, 36.67, 163.5], [153.8, 318.7, 1016.0], [15.0, 180.0]),
    ];
    for (i, (p1, p2, y)) in joints.iter().enumerate() {
        let sfc = Sfc::new(SfcSpec {
            family: Family::Trapezoidal,
            inference: Inference::Product,
            x1_supports: p1.to_vec(),
            x2_supports: p2.to_vec(),
            singletons: y.to_vec(),
            rules: paper_rule_table(),
        })
        .expect("paper SFC is valid");
        let a = analyse(&sfc);
        println!(
            "joint {}:\n{}",
            i + 1,
            serde_json::to_string_pretty(&a).unwrap()
        );
    }
}
