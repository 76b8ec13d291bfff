//! `sfc-tune compare`: several controllers on one scenario, metrics side by side (the layout of
//! the paper's Tables 2 to 7).

use crate::common;
use anyhow::Result;
use robot::RobotModel;
use sfc_docs::{ComparisonDoc, ComparisonEntry, LoadedScenario};
use sim::SimPlan;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `sfc-tune compare`.
#[derive(clap::Args)]
#[command(mut_arg("json", |a| a.help("Write the metrics of every controller as JSON to FILE, \
    or to standard output with `-`")))]
#[command(mut_arg("plot", |a| a.help("Write SVG figures with one curve per controller \
    (position, error, torque per joint) into DIR, named compare-jointJ-{position,error,torque}.svg")))]
pub struct Args {
    /// Controller definitions to compare (at least one), as arguments or after
    /// `--controller` (the form the other commands take).
    #[arg(value_name = "FILE", required_unless_present = "controller")]
    controllers: Vec<PathBuf>,
    /// Controller definitions to compare (the same as giving them as arguments).
    #[arg(long, value_name = "FILE", num_args = 1..)]
    controller: Vec<PathBuf>,
    /// Scenario; default: the embedded paper scenario with Coulomb friction.
    #[arg(long, value_name = "FILE")]
    pub(crate) scenario: Option<PathBuf>,
    /// `--json`, `--plot` (one curve per controller), `--force`.
    #[command(flatten)]
    outputs: common::Outputs,
}

/// Runs `sfc-tune compare` on the scenario's plan (`common::on_plan!`).
pub fn run_on<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    sc: &LoadedScenario,
    args: &Args,
) -> Result<ExitCode> {
    // Load everything first: a bad document is reported before any simulation runs.
    let out = &args.outputs;
    out.check()?;
    let mut loaded = Vec::new();
    for path in args.controllers.iter().chain(&args.controller) {
        loaded.push((path, common::controller::<N>(path, sc)?));
    }
    let mut names = Vec::new();
    let mut results = Vec::new();
    let mut logs = Vec::new();
    let mut failed = false;
    for (path, (doc, ctrl)) in &loaded {
        let name = doc.display_name();
        // The full log is only needed for figures; metrics alone stream without it.
        let r = if out.plot.is_some() {
            plan.run(ctrl).map(|o| {
                logs.push((name.clone(), o.log));
                o.metrics
            })
        } else {
            plan.metrics(ctrl)
        };
        if let Err(e) = &r {
            crate::common::errln!(
                "sfc-tune: simulation of {name} ({}) failed: {e}",
                path.display()
            );
            failed = true;
        }
        names.push(name);
        results.push(r);
    }
    let scenario = sc.display_name();
    let ms: Vec<_> = results.iter().map(|r| r.as_ref().ok()).collect();
    common::print_metrics(out, &format!("Scenario: {scenario}"), &names, &ms, plan, sc)?;
    let runs: Vec<(&str, &sim::SimLog<N>)> = logs.iter().map(|(n, l)| (n.as_str(), l)).collect();
    out.tracking_figures("compare-", &runs, sc)?;
    out.write_json(|| {
        let entries: Vec<ComparisonEntry> = loaded
            .iter()
            .zip(&names)
            .zip(&results)
            .map(|(((p, _), n), r)| ComparisonEntry {
                controller: n.clone(),
                file: p.display().to_string(),
                joints: r.as_ref().ok().map(|m| m.joints.clone()),
                error: r.as_ref().err().map(|e| e.to_string()),
            })
            .collect();
        ComparisonDoc::new(scenario, entries).to_value()
    })?;
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
