//! `sfc-tune plot`: SVG figures of one joint's SFC (membership functions of both inputs,
//! output singletons, control surface heat maps), drawn by the `sfc-plot` library.

use crate::common::{self, write_in_dir, SfcJoints};
use anyhow::Result;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `sfc-tune plot`.
#[derive(clap::Args)]
pub struct Args {
    /// Controller definition of kind sfc_ff.
    #[arg(long, value_name = "FILE")]
    controller: PathBuf,
    /// Joint number, starting at 1; every joint when omitted.
    #[arg(long, value_name = "J")]
    joint: Option<usize>,
    /// Directory receiving jointJ-membership.svg, jointJ-surface.svg and
    /// jointJ-surface-core.svg (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Replace output files that exist (without it an existing output file is an error,
    /// exit 2, and nothing is written over it).
    #[arg(long)]
    force: bool,
}

/// Runs `sfc-tune plot`; prints the files written.
pub fn run(args: Args) -> Result<ExitCode> {
    let sfcs = SfcJoints::load(
        &args.controller,
        "plot draws fuzzy sets and needs an sfc_ff controller",
    )?;
    let joints: Vec<usize> = match args.joint {
        Some(j) => {
            sfcs.check_joint(j)?;
            vec![j]
        }
        None => (1..=sfcs.specs.len()).collect(),
    };
    for j in joints {
        let sfc = sfcs.sfc(j)?;
        for (name, svg) in sfc_plot::sfc_figures(&sfc, j) {
            let path = write_in_dir(&args.out, &name, svg.as_bytes(), args.force)?;
            common::outln!("wrote {}", path.display())?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
