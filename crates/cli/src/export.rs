//! `sfc-tune export`: writes a controller definition in another tool's format (fuzzylite FLL,
//! MATLAB FIS, C99 source); the work is done by the `sfc-export` library.

use crate::common::{self, write_file, write_in_dir};
use anyhow::{anyhow, bail, Result};
use sfc_export::{c_source, COptions, Feedforward};
use std::path::PathBuf;
use std::process::ExitCode;

/// Export formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// fuzzylite language, one engine per joint (fuzzylite, pyfuzzylite).
    Fll,
    /// MATLAB Fuzzy Logic Toolbox FIS, one zero-order Sugeno system per joint.
    Fis,
    /// C99 header and source with every joint (and optionally the feedforward).
    C,
}

/// Arguments of `sfc-tune export`.
#[derive(clap::Args)]
pub struct Args {
    /// Controller definition (sfc_ff for fll and fis; sfc_ff or pd_ff for c).
    #[arg(long, value_name = "FILE")]
    controller: PathBuf,
    /// Output format.
    #[arg(long, value_enum)]
    format: Format,
    /// fll, fis: export this joint only (numbered from 1) and write it to the file --out.
    /// Without it every joint is written into the directory --out as jointJ.fll / jointJ.fis.
    #[arg(long, value_name = "J")]
    joint: Option<usize>,
    /// c: use float instead of double.
    #[arg(long)]
    float: bool,
    /// c: include the feedforward and the full control law with saturation, from this
    /// scenario's controller model (the 2-DOF closed form, or recursive Newton-Euler for a
    /// serial_chain or urdf model) and torque limits (the generated code then needs sin, cos).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// c: file stem of NAME.h / NAME.c and prefix of every C identifier.
    #[arg(long, value_name = "NAME", default_value = "sfc_controller")]
    c_name: String,
    /// Output: a file (fll/fis with --joint) or a directory (fll/fis without --joint, and c:
    /// the directory receives NAME.h and NAME.c). A directory is created if missing (for a
    /// file, standard error says so).
    #[arg(long, value_name = "PATH")]
    out: PathBuf,
    /// Replace output files that exist (without it an existing output file is an error,
    /// exit 2, and nothing is written over it).
    #[arg(long)]
    force: bool,
}

/// Runs `sfc-tune export`; prints the files written.
pub fn run(args: Args) -> Result<ExitCode> {
    let doc = sfc_docs::load_controller(&args.controller)?;
    let source = args.controller.display().to_string();
    let prefix = |e: sfc_export::ExportError| anyhow!("{source}: {e}");
    // (directory, file name) of each output; no directory: the file --out itself.
    let mut written: Vec<(Option<PathBuf>, String, String)> = Vec::new();
    match args.format {
        Format::Fll | Format::Fis => {
            if args.float || args.scenario.is_some() {
                bail!("--float and --scenario apply to --format c only");
            }
            let (ext, one): (&str, fn(&sfc_docs::ControllerDoc, usize) -> _) = match args.format {
                Format::Fll => ("fll", sfc_export::fll),
                _ => ("fis", sfc_export::fis),
            };
            match args.joint {
                Some(j) => written.push((None, String::new(), one(&doc, j).map_err(prefix)?)),
                None => {
                    for j in 1..=doc.joints() {
                        let text = one(&doc, j).map_err(prefix)?;
                        written.push((Some(args.out.clone()), format!("joint{j}.{ext}"), text));
                    }
                }
            }
        }
        Format::C => {
            if args.joint.is_some() {
                bail!("--joint: the C export always holds every joint");
            }
            let feedforward = match &args.scenario {
                Some(p) => {
                    let sc = sfc_docs::load_scenario(Some(p))?;
                    Some(
                        Feedforward::from_scenario(&sc.doc)
                            .map_err(|e| anyhow!("{}: {e}", p.display()))?,
                    )
                }
                None => None,
            };
            let opts = COptions {
                name: args.c_name.clone(),
                float: args.float,
                feedforward,
            };
            let files = c_source(&doc, &opts).map_err(prefix)?;
            written.push((Some(args.out.clone()), files.header_name, files.header));
            written.push((Some(args.out.clone()), files.source_name, files.source));
        }
    }
    for (dir, name, text) in &written {
        let path = match dir {
            Some(d) => write_in_dir(d, name, text.as_bytes(), args.force)?,
            None => {
                write_file(&args.out, text.as_bytes(), args.force)?;
                args.out.clone()
            }
        };
        common::outln!("wrote {}", path.display())?;
    }
    Ok(ExitCode::SUCCESS)
}
