//! `sfc-tune eval`: evaluates one joint's SFC map on points read from standard input, so other
//! tools (and exports) can be checked against the reference evaluation.

use crate::common::{SfcJoints, StdoutError};
use anyhow::{bail, Context, Result};
use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `sfc-tune eval`.
#[derive(clap::Args)]
pub struct Args {
    /// Controller definition of kind sfc_ff.
    #[arg(long, value_name = "FILE")]
    controller: PathBuf,
    /// Joint number, starting at 1.
    #[arg(long, value_name = "J")]
    joint: usize,
}

/// Runs `sfc-tune eval`: each input line `x1 x2` (q~ in deg, q~' in deg/s, separated by
/// spaces, tabs or a comma) gives one output line phi (N m) in shortest round-trip form.
/// Blank lines and lines starting with `#` are skipped.
pub fn run(args: Args) -> Result<ExitCode> {
    let joints = SfcJoints::load(&args.controller, "eval needs an sfc_ff controller")?;
    joints.check_joint(args.joint)?;
    let sfc = joints.sfc(args.joint)?;
    let stdin = std::io::stdin().lock();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for (i, line) in stdin.lines().enumerate() {
        let line = line.with_context(|| format!("<stdin>: line {}: cannot read", i + 1))?;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = t
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .collect();
        let parse = |s: &str| -> Option<f64> { s.parse::<f64>().ok().filter(|x| x.is_finite()) };
        match fields.as_slice() {
            [a, b] => match (parse(a), parse(b)) {
                (Some(x1), Some(x2)) => {
                    writeln!(out, "{}", sfc.phi(x1, x2)).map_err(StdoutError)?
                }
                _ => {
                    out.flush().map_err(StdoutError)?;
                    bail!(
                        "<stdin>: line {}: expected two finite numbers \"x1 x2\", got {}",
                        i + 1,
                        quote(t)
                    )
                }
            },
            _ => {
                out.flush().map_err(StdoutError)?;
                bail!(
                    "<stdin>: line {}: expected two numbers \"x1 x2\" (deg, deg/s), got {} fields: {}",
                    i + 1,
                    fields.len(),
                    quote(t)
                )
            }
        }
    }
    out.flush().map_err(StdoutError)?;
    Ok(ExitCode::SUCCESS)
}

/// Longest part of a rejected line quoted in an error message, in characters.
const QUOTE_CHARS: usize = 60;

/// `line` quoted for an error message: whole when short, else its first [`QUOTE_CHARS`]
/// characters and its length (a rejected line may be megabytes long).
fn quote(line: &str) -> String {
    match line.char_indices().nth(QUOTE_CHARS) {
        None => format!("{line:?}"),
        Some((cut, _)) => format!("{:?}... ({} bytes in all)", &line[..cut], line.len()),
    }
}
