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
    /// Write the metrics as JSON to FILE, or to standard output with `-`.
    #[arg(long, value_name = "FILE|-")]
    json: Option<PathBuf>,
    /// Write SVG figures (per joint: desired vs actual position, error with a steady-state
    /// zoom, applied torque with the actuator limits) into DIR.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Replace output files that exist (without it an existing output file is an error,
    /// exit 2, and nothing is written over it).
    #[arg(long)]
    force: bool,
}

/// Runs `sfc-tune simulate` on the scenario's plan (`common::on_plan!`).
pub fn run_on<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    sc: &LoadedScenario,
    args: &Args,
) -> Result<ExitCode> {
    // Output paths are checked before the run, so a bad one does not print a table first.
    if let Some(p) = &args.csv {
        common::check_output("--csv", p, args.force)?;
    }
    if let Some(p) = &args.json {
        common::check_output("--json", p, args.force)?;
    }
    if let Some(d) = &args.plot {
        common::check_output_dir("--plot", d)?;
    }
    let (doc, ctrl) = common::controller::<N>(&args.controller, sc)?;
    let name = doc.display_name();
    let out = match common::simulate(plan, &ctrl, &name) {
        Ok(o) => o,
        Err(e) => {
            crate::common::errln!("sfc-tune: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    let cfg = plan.config();
    let scenario = sc.display_name();
    if !common::json_to_stdout(args.json.as_deref()) {
        common::outln!("{name} on {scenario}")?;
        common::out!(
            "{}",
            sfc_docs::metrics_table(
                std::slice::from_ref(&name),
                &[Some(&out.metrics)],
                cfg.steady_state_start,
                cfg.duration,
                &sc.doc.torque_limits_nm
            )
        )?;
    }
    if let Some(dir) = &args.plot {
        let json_out = common::json_to_stdout(args.json.as_deref());
        common::write_tracking_figures(
            dir,
            "",
            &[(name.as_str(), &out.log)],
            sc,
            args.force,
            json_out,
        )?;
    }
    if let Some(path) = &args.csv {
        common::write_file(path, common::log_csv(&out).as_bytes(), args.force)?;
    }
    if let Some(path) = &args.json {
        let doc = MetricsDoc::new(name, scenario, out.metrics.joints.clone())
            .with_positions(sc.doc.rig.as_ref().map(|r| r.metrics_from));
        common::write_json(path, &doc, args.force)?;
    }
    Ok(ExitCode::SUCCESS)
}
