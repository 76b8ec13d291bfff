//! `sfc-tune report`: one self-contained HTML file (inline CSS and SVG, no scripts, no network)
//! with the scenario, the controllers, their metrics side by side (docs/simulation.md §7, laid out like the
//! paper's Tables 2-7), the tracking / error / torque figures, the SFC figures, and the check
//! results (sectorial validity, properties P1-P6, constants, inert parameters). This module
//! loads the documents and runs the simulations; `sfc_plot::report` builds the page.

use crate::common::{self, write_file};
use anyhow::{Context, Result};
use robot::RobotModel;
use sfc_docs::{ControllerDoc, LoadedScenario};
use sfc_plot::report::{report_html, MapAnalysis, ReportEntry};
use sim::SimPlan;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `sfc-tune report`.
#[derive(clap::Args)]
pub struct Args {
    /// Controller definitions to compare (one or more).
    #[arg(long, value_name = "FILE", num_args = 1.., required = true)]
    controller: Vec<PathBuf>,
    /// Scenario (default: the embedded paper scenario, with Coulomb friction).
    #[arg(long, value_name = "FILE")]
    pub(crate) scenario: Option<PathBuf>,
    /// GA history CSV files written by `sfc-tune tune` (columns generation, best, mean,
    /// median); each becomes a convergence plot.
    #[arg(long, value_name = "FILE", num_args = 1..)]
    history: Vec<PathBuf>,
    /// Title of the report (default: derived from the scenario).
    #[arg(long)]
    title: Option<String>,
    /// Output HTML file (a missing directory is created, and standard error says so).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Replace output files that exist (without it an existing output file is an error,
    /// exit 2, and nothing is written over it).
    #[arg(long)]
    force: bool,
}

/// Runs `sfc-tune report` on the scenario's plan (`common::on_plan!`). Exit 0 when every
/// controller is valid, simulates and passes its property checks; 1 when the report shows a
/// problem (the report is written either way); 2 for unreadable input.
pub fn run_on<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    sc: &LoadedScenario,
    args: &Args,
) -> Result<ExitCode> {
    let mut entries = Vec::new();
    for path in &args.controller {
        let source = path.display().to_string();
        let text =
            sfc_json::read_document(path).with_context(|| format!("{source}: cannot read"))?;
        let (doc, problems) = ControllerDoc::parse_lenient(&text, &source)?;
        let mut name = doc.display_name();
        let dup = entries
            .iter()
            .filter(|e: &&ReportEntry<N>| {
                e.name == name || e.name.starts_with(&format!("{name} ("))
            })
            .count();
        if dup > 0 {
            name = format!("{name} ({})", dup + 1);
        }
        let problems: Vec<String> = problems.iter().map(|p| p.to_string()).collect();
        let run = if problems.is_empty() {
            if doc.joints() != N {
                Some(Err(format!(
                    "the scenario's arm has {N} joints, the controller {}",
                    doc.joints()
                )))
            } else {
                let built = doc.build::<N>(&source)?;
                Some(common::simulate(plan, &built, &name).map_err(|e| e.to_string()))
            }
        } else {
            None
        };
        let maps = MapAnalysis::of_doc(&doc, &problems);
        entries.push(ReportEntry {
            name,
            source,
            doc,
            problems,
            run,
            maps,
        });
    }
    let mut histories = Vec::new();
    for path in &args.history {
        let source = path.display().to_string();
        let text =
            sfc_json::read_document(path).with_context(|| format!("{source}: cannot read"))?;
        let points =
            sfc_plot::parse_history_csv(&text).map_err(|e| anyhow::anyhow!("{source}: {e}"))?;
        histories.push((source, points));
    }
    let (html, all_ok) = report_html(
        sc,
        &entries,
        &histories,
        args.title.as_deref(),
        env!("CARGO_PKG_VERSION"),
    );
    write_file(&args.out, html.as_bytes(), args.force)?;
    common::outln!("wrote {}", args.out.display())?;
    Ok(if all_ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
