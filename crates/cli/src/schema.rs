//! `sfc-tune schema`: prints the JSON Schema of a document kind, generated from the Rust types.

use crate::common;
use anyhow::Result;
use std::process::ExitCode;

/// Which document's schema to print.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Which {
    /// Controller definition, sfc-tune/controller@1.
    Controller,
    /// Scenario, sfc-tune/scenario@1.
    Scenario,
    /// Tuning document, sfc-tune/tuning@1.
    Tuning,
    /// Problem document of `evaluate`, sfc-tune/problem@1.
    Problem,
    /// Metrics of one controller (`simulate --json`), sfc-tune/metrics@1.
    Metrics,
    /// Metrics of several controllers (`compare --json`), sfc-tune/comparison@1.
    Comparison,
    /// Design report of a controller (`check --json`), sfc-tune/check@1.
    Check,
    /// Rigid-body terms at one state (`dynamics --json`), sfc-tune/dynamics@1.
    Dynamics,
    /// Controllers over plant variants (`robustness --json`), sfc-tune/robustness@1.
    Robustness,
}

/// Arguments of `sfc-tune schema`.
#[derive(clap::Args)]
pub struct Args {
    /// The document kind.
    #[arg(value_enum)]
    which: Which,
}

/// Runs `sfc-tune schema`.
pub fn run(args: Args) -> Result<ExitCode> {
    let v = match args.which {
        Which::Controller => sfc_docs::controller_schema(),
        Which::Scenario => sfc_docs::scenario_schema(),
        Which::Tuning => sfc_tuning::tuning_schema(),
        Which::Problem => sfc_tuning::problem_schema(),
        Which::Metrics => sfc_docs::metrics_schema(),
        Which::Comparison => sfc_docs::comparison_schema(),
        Which::Check => sfc_docs::check_schema(),
        Which::Dynamics => sfc_docs::dynamics_schema(),
        Which::Robustness => sfc_docs::robustness_schema(),
    };
    common::outln!("{}", serde_json::to_string_pretty(&v)?)?;
    Ok(ExitCode::SUCCESS)
}
