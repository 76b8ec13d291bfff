//! `sfc-tune simulate`: one controller on one scenario; prints the docs/simulation.md §7 metrics, optionally
//! writes them as JSON and the time series as CSV.

use crate::common;
use anyhow::Result;
use robot::RobotModel;
use sfc_docs::{LoadedScenario, MetricsDoc};
use sim::SimPlan;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `sfc-tune simulate`.
#[derive(clap::Args)]
pub struct Args {
    /// Controller definition (sfc-tune/controller@1).
    #[arg(long, value_name = "FILE")]
    controller: PathBuf,
    /// Scenario (sfc-tune/scenario@1); default: the embedded paper scenario with Coulomb friction.
    #[arg(long, value_name = "FILE")]
    pub(crate) scenario: Option<PathBuf>,
    /// Write the time series (t, per joint qd, q, error in deg, applied torque in N m) as CSV.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// `--json`, `--plot`, `--force`.
    #[command(flatten)]
    outputs: common::Outputs,
}

/// Runs `sfc-tune simulate` on the scenario's plan (`common::on_plan!`).
pub fn run_on<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    sc: &LoadedScenario,
    args: &Args,
) -> Result<ExitCode> {
    // Output paths are checked before the run, so a bad one does not print a table first.
    let outputs = &args.outputs;
    if let Some(p) = &args.csv {
        common::check_output("--csv", p, outputs.force)?;
    }
    outputs.check()?;
    let (doc, ctrl) = common::controller::<N>(&args.controller, sc)?;
    let name = doc.display_name();
    let out = match common::simulate(plan, &ctrl, &name) {
        Ok(o) => o,
        Err(e) => {
            crate::common::errln!("sfc-tune: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    let scenario = sc.display_name();
    common::print_metrics(
        outputs,
        &format!("{name} on {scenario}"),
        std::slice::from_ref(&name),
        &[Some(&out.metrics)],
        plan,
        sc,
    )?;
    outputs.tracking_figures("", &[(name.as_str(), &out.log)], sc)?;
    if let Some(path) = &args.csv {
        common::write_file(path, common::log_csv(&out).as_bytes(), outputs.force)?;
    }
    outputs.write_json(|| {
        MetricsDoc::new(name, scenario, out.metrics.joints.clone())
            .with_positions(sc.doc.rig.as_ref().map(|r| r.metrics_from))
    })?;
    Ok(ExitCode::SUCCESS)
}
