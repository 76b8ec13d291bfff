//! The text `sfc-tune tune` prints after a run: the tuned controllers against the paper's
//! published ones under the same cost, the inert parameters left out of the search, and the
//! fronts of a multi-objective tune.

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

/// `(a, b, ...)` with at most four decimals.
fn list(v: &[f64]) -> String {
    let items: Vec<String> = v
        .iter()
        .map(|x| sfc::numfmt::general_trimmed(*x, 4))
        .collect();
    format!("({})", items.join(", "))
}

fn print_inert(r: &TuneResult) -> Result<()> {
    if let Some(rb) = r.doc.provenance.as_ref().and_then(|p| p.get("robust")) {
        common::outln!(
            "  tuned {} robust cost ({} over {} plant variants) {:.4}; the table's cost is the nominal scenario's",
            r.kind.name(),
            rb["aggregate"]["kind"].as_str().unwrap_or("aggregate"),
            rb["variants"],
            r.outcome.state.best_cost
        )?;
    }
    for b in &r.near_bounds {
        crate::common::errln!(
            "sfc-tune: warning: tuned {} joint {} {}[{}] = {} sits at its {} search bound {} \
             (within {} % of the range): the bound, not the arm, may have chosen it",
            r.kind.name(),
            b.joint,
            b.field,
            b.index,
            sfc::numfmt::general_trimmed(b.value, 4),
            b.bound,
            b.bound_value,
            sfc_tuning::NEAR_BOUND * 100.0
        );
    }
    if let Some((kp, kv)) = &r.gains {
        let (what, paper) = match r.kind {
            ControllerKind::Sfc => ("local gains at the origin", sfc_docs::fixtures::paper_sfc()),
            ControllerKind::Pd => ("gains", sfc_docs::fixtures::paper_pd_ga()),
        };
        let theirs = sfc_tuning::doc_gains(&paper)
            .filter(|(p, _)| p.len() == kp.len())
            .map(|(p, v)| format!("; the paper's: Kp = {}, Kv = {}", list(&p), list(&v)))
            .unwrap_or_default();
        common::outln!(
            "  {what}: Kp = {} N m/rad, Kv = {} N m s/rad{theirs}",
            list(kp),
            list(kv)
        )?;
    }
    print_inert_list(&r.inert)
}

/// The inert parameters, one line per joint, with the digits that mean something:
/// `joint 1: q~ supports P2 = 11.54 deg, P3 = 27.03 deg; ...`.
fn print_inert_list(inert: &[sfc_tuning::InertParameter]) -> Result<()> {
    if inert.is_empty() {
        return Ok(());
    }
    common::outln!("  inert parameters (cannot change phi, so left out of the search):")?;
    let mut joints: Vec<usize> = inert.iter().map(|i| i.joint).collect();
    joints.dedup();
    for j in joints {
        let mut groups: Vec<(&str, Vec<String>)> = Vec::new();
        for i in inert.iter().filter(|i| i.joint == j) {
            // `index` is 1-based: P_k of a supports field, Y_k of the singletons.
            let (what, sym, unit) = match i.field.as_str() {
                "position_error_supports_deg" => ("q~ supports", "P", "deg"),
                "velocity_error_supports_deg_s" => ("q~' supports", "P", "deg/s"),
                "output_singletons_nm" => ("singletons", "Y", "N m"),
                other => (other, "#", ""),
            };
            let item = format!(
                "{sym}{} = {} {unit}",
                i.index,
                sfc::numfmt::significant(i.value, 4)
            );
            match groups.iter_mut().find(|(w, _)| *w == what) {
                Some((_, items)) => items.push(item),
                None => groups.push((what, vec![item])),
            }
        }
        let text: Vec<String> = groups
            .iter()
            .map(|(w, items)| format!("{w} {}", items.join(", ")))
            .collect();
        common::outln!("    joint {j}: {}", text.join("; "))?;
    }
    Ok(())
}

/// The fronts of a multi-objective tune on standard output: per run, a summary line and one
/// row per member (its objectives, its cost J, the knee marked).
pub(super) fn print_fronts(results: &[sfc_tuning::ParetoResult]) -> Result<()> {
    for res in results {
        let label = match res.kind {
            ControllerKind::Sfc => "SFC+ff",
            ControllerKind::Pd => "PD+ff",
        };
        crate::common::outln!(
            "{label} Pareto front: {} members (NSGA-II, population {}, {} generations, {} evaluations); knee: {}",
            res.members.len(),
            res.state.population.len(),
            res.state.generation,
            res.state.evaluations,
            res.member_file(res.knee)
        )?;
        let mut head = format!("{:>6}", "member");
        for o in &res.names {
            head.push_str(&format!(" {:>16}", o.name()));
        }
        head.push_str(&format!(" {:>12}", "cost J"));
        crate::common::outln!("{head}")?;
        for (i, m) in res.members.iter().enumerate() {
            let mut line = format!("{i:>6}");
            for v in &m.objectives {
                line.push_str(&format!(" {v:>16.6}"));
            }
            line.push_str(&format!(" {:>12.6}", m.cost.total));
            if i == res.knee {
                line.push_str("  knee");
            }
            crate::common::outln!("{line}")?;
        }
    }
    Ok(())
}
