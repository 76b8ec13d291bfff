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
    /// GA state of `tune --checkpoint`, sfc-tune/checkpoint@1.
    Checkpoint,
    /// NSGA-II state of `tune --objectives --checkpoint`, sfc-tune/pareto-checkpoint@1.
    ParetoCheckpoint,
}

/// Arguments of `sfc-tune schema`.
#[derive(clap::Args)]
pub struct Args {
    /// The document kind.
    #[arg(value_enum)]
    which: Which,
}

/// Runs `sfc-tune schema`: the schema of the kind of the same name in `sfc_docs::KINDS`.
pub fn run(args: Args) -> Result<ExitCode> {
    use clap::ValueEnum;
    let name = args
        .which
        .to_possible_value()
        .expect("every kind has a name")
        .get_name()
        .to_string();
    let kind = sfc_docs::kind(&name)
        .ok_or_else(|| anyhow::anyhow!("no document kind {name} (sfc_docs::KINDS)"))?;
    common::outln!("{}", serde_json::to_string_pretty(&(kind.schema)())?)?;
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::Which;
    use clap::ValueEnum;

    #[test]
    fn the_command_covers_every_document_kind() {
        let names: Vec<String> = Which::value_variants()
            .iter()
            .map(|w| w.to_possible_value().unwrap().get_name().to_string())
            .collect();
        let kinds: Vec<String> = sfc_docs::KINDS.iter().map(|k| k.name.to_string()).collect();
        assert_eq!(names, kinds);
    }
}
