//! `sfc-tune init`: writes a starting tuning document for a scenario's arm, with search bounds
//! scaled from its torque limits and desired trajectory (docs/tuning.md §8.15), so a user does
//! not adapt another arm's file by hand.

use crate::common::{self, write_file};
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

/// Which controllers the document is meant to tune.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// SFC+ff.
    Sfc,
    /// PD+ff.
    Pd,
    /// Both.
    Both,
}

/// Arguments of `sfc-tune init`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario whose arm the document is for (default: the embedded paper scenario).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// The controllers to tune; the document always holds both search spaces (tuning@1
    /// requires them), this picks the `tune --controller` the next step suggests.
    #[arg(long, value_enum, default_value_t = Which::Both)]
    controller: Which,
    /// Write the document to FILE (default: standard output).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Replace an output file that exists (without it, exit 2 and nothing is written).
    #[arg(long)]
    force: bool,
}

/// Runs `sfc-tune init`.
pub fn run(args: Args) -> Result<ExitCode> {
    let sc = common::scenario(args.scenario.as_ref())?;
    let doc = sfc_tuning::init::init_tuning(&sc);
    let mut text = serde_json::to_string_pretty(&doc)?;
    text.push('\n');
    // What `tune` will read back: the document must pass its own validation.
    sfc_tuning::LoadedTuning::parse(&text, "<init output>")
        .map_err(|e| anyhow::anyhow!("init wrote a document tune refuses (a bug): {e}"))?;
    let controller = match args.controller {
        Which::Sfc => "sfc",
        Which::Pd => "pd",
        Which::Both => "both",
    };
    match &args.out {
        None => common::out!("{text}")?,
        Some(path) => {
            write_file(path, text.as_bytes(), args.force)?;
            common::outln!("wrote {}", path.display())?;
            let scenario = args
                .scenario
                .as_ref()
                .map(|s| format!(" --scenario {}", s.display()))
                .unwrap_or_default();
            common::outln!(
                "next: sfc-tune tune{scenario} --tuning {} --controller {controller} --out DIR",
                path.display()
            )?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
