//! The text `sfc-tune tune` prints after a run: the tuned controllers against the paper's
//! published ones under the same cost, and the inert parameters left out of the search.

use crate::common;
use anyhow::Result;
use sfc_docs::{ControllerDoc, LoadedScenario};
use sfc_tuning::{score_doc, ControllerKind, LoadedTuning, Score, TuneResult};

fn row(name: &str, s: &Score) -> String {
    match &s.metrics {
        Some(j) => {
            let mut r = format!("{name:<34} {:>10.4}", s.cost.total);
            for m in j {
                r.push_str(&format!(" {:>9.4}", m.rms_error_deg));
            }
            for m in j {
                r.push_str(&format!(" {:>9.4}", m.rms_error_ss_deg));
            }
            for m in j {
                r.push_str(&format!(" {:>7.3}", 100.0 * m.saturated_fraction));
            }
            r
        }
        None => format!(
            "{name:<34} {:>10.4}  (simulation failed{})",
            s.cost.total,
            s.error
                .as_ref()
                .map(|e| format!(": {e}"))
                .unwrap_or_default()
        ),
    }
}

pub(super) fn print_table(
    scenario: &LoadedScenario,
    tuning: &LoadedTuning,
    results: &[TuneResult],
) -> Result<()> {
    let cost = &tuning.doc.cost;
    common::outln!(
        "Scenario: {}",
        scenario
            .doc
            .name
            .clone()
            .unwrap_or_else(|| scenario.source.clone())
    )?;
    common::outln!(
        "Cost: {} ({})",
        tuning.doc.name.clone().unwrap_or_default(),
        tuning.source
    )?;
    let n = scenario.dof();
    let mut head = format!("{:<34} {:>10}", "controller", "cost");
    let mut units = format!("{:<34} {:>10}", "", "");
    for j in 1..=n {
        head.push_str(&format!(" {:>9}", format!("rms e{j}")));
        units.push_str(&format!(" {:>9}", "deg"));
    }
    for j in 1..=n {
        head.push_str(&format!(" {:>9}", format!("ss e{j}")));
        units.push_str(&format!(" {:>9}", "deg"));
    }
    for j in 1..=n {
        head.push_str(&format!(" {:>7}", format!("sat{j} %")));
    }
    common::outln!("{head}")?;
    common::outln!("{units}")?;
    for r in results {
        let name = match r.kind {
            ControllerKind::Sfc => "tuned SFC+ff",
            ControllerKind::Pd => "tuned PD+ff",
        };
        common::outln!("{}", row(name, &r.score))?;
    }
    if scenario.plan.two_link().is_none() {
        // The paper's controllers are for its 2-DOF arm: nothing to compare with.
        for r in results {
            print_inert(r)?;
        }
        return Ok(());
    }
    let paper: [(&str, ControllerDoc); 3] = [
        (
            "paper SFC+ff (GA, Section 5.2)",
            sfc_docs::fixtures::paper_sfc(),
        ),
        (
            "paper PD+ff (GA, Section 5.2)",
            sfc_docs::fixtures::paper_pd_ga(),
        ),
        (
            "paper PD+ff (retuned on the arm)",
            sfc_docs::fixtures::paper_pd_retuned(),
        ),
    ];
    for (name, doc) in &paper {
        let s = score_doc(scenario, cost, doc)?;
        common::outln!("{}", row(name, &s))?;
    }
    for r in results {
        let paper_doc = match r.kind {
            ControllerKind::Sfc => &paper[0].1,
            ControllerKind::Pd => &paper[1].1,
        };
        let p = score_doc(scenario, cost, paper_doc)?;
        let verdict = if r.score.cost.total <= p.cost.total {
            "<="
        } else {
            ">"
        };
        common::outln!(
            "tuned {} cost {:.4} {verdict} paper {:.4}",
            r.kind.name(),
            r.score.cost.total,
            p.cost.total
        )?;
        print_inert(r)?;
    }
    Ok(())
}

fn print_inert(r: &TuneResult) -> Result<()> {
    {
        if !r.inert.is_empty() {
            let list: Vec<String> = r
                .inert
                .iter()
                .map(|i| {
                    // `index` is 1-based: P_k of a supports field, Y_k of the singletons.
                    let sym = if i.field.contains("singletons") {
                        "Y"
                    } else {
                        "P"
                    };
                    format!(
                        "joint {} {sym}{} of {} = {}",
                        i.joint, i.index, i.field, i.value
                    )
                })
                .collect();
            common::outln!(
                "  inert parameters (cannot change phi): {}",
                list.join("; ")
            )?;
        }
    }
    Ok(())
}
