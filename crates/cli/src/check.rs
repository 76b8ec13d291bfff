//! `sfc-tune check`: the design report of a controller definition: sectorial conditions
//! (docs/sfc.md §4), numeric verification of properties P1-P6, the constants alpha, beta, zeta, rho,
//! delta, inert parameters, local PD gains, the robot constants of the scenario's nominal arm,
//! the Theorem 1 verdict with margins and the sensitivity bound (110) (docs/stability.md §5).
//! Exit 0 valid and properties hold; 1 a condition or property fails (or, with
//! `--require-certificate`, Theorem 1 is not met); 2 unreadable input.

use crate::common;
use anyhow::Result;
use sfc_docs::ControllerDoc;
use stability::SamplingSettings;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `sfc-tune check`.
#[derive(clap::Args)]
pub struct Args {
    /// Controller definition to check (or give it with `--controller`).
    #[arg(value_name = "FILE", required_unless_present = "controller")]
    file: Option<PathBuf>,
    /// Controller definition to check (the same as the argument; the form the other
    /// commands take).
    #[arg(long, value_name = "FILE", conflicts_with = "file")]
    controller: Option<PathBuf>,
    /// Scenario whose nominal arm and trajectory the stability analysis uses; default: the
    /// embedded paper scenario.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Fractional bound on deviations of masses and inertias (e.g. 0.1 for +-10 %) for the
    /// sensitivity bound k_sup of (110).
    #[arg(long, value_name = "FRACTION")]
    uncertainty: Option<f64>,
    /// Write the full report as JSON to FILE, or to standard output with `-`.
    #[arg(long, value_name = "FILE|-")]
    json: Option<PathBuf>,
    /// Exit 1 unless the conditions of Theorem 1 are met.
    #[arg(long)]
    require_certificate: bool,
    /// Random samples for the robot constants (estimates, seeded).
    #[arg(long, value_name = "N", default_value_t = SamplingSettings::default().samples)]
    samples: usize,
    /// Replace output files that exist (without it an existing output file is an error,
    /// exit 2, and nothing is written over it).
    #[arg(long)]
    force: bool,
}

/// Runs `sfc-tune check`.
pub fn run(args: Args) -> Result<ExitCode> {
    let file = match args.file.as_ref().or(args.controller.as_ref()) {
        Some(f) => f.clone(),
        None => anyhow::bail!("give the controller definition to check: check FILE"),
    };
    let source = file.display().to_string();
    let text = sfc_json::read_document(&file)
        .map_err(|e| anyhow::anyhow!("{source}: cannot read file: {e}"))?;
    let (doc, problems) = match ControllerDoc::parse_lenient(&text, &source) {
        Ok(x) => x,
        // An unsupported inference or family is a violated sectorial condition (6, resp. 3),
        // not an unreadable document.
        Err(e) if e.field.ends_with(".inference") || e.field.ends_with(".family") => {
            let condition = if e.field.ends_with(".inference") {
                6
            } else {
                3
            };
            common::out!(
                "{}",
                sfc_docs::unsupported_text(&source, condition, &e.field, &e.message)
            )?;
            crate::common::errln!("sfc-tune: {e}");
            return Ok(ExitCode::from(1));
        }
        Err(e) => return Err(e.into()),
    };
    if let Some(u) = args.uncertainty {
        if !(u.is_finite() && u > 0.0 && u < 1.0) {
            anyhow::bail!("--uncertainty {u}: must be a fraction in (0, 1), e.g. 0.1 for +-10 %");
        }
    }
    if args.samples == 0 {
        anyhow::bail!("--samples 0: at least one sample is needed");
    }
    // A scenario given is read and validated whatever the controller (an unreadable one is
    // exit 2 for a PD+ff or an invalid SFC too); the embedded one only when it is needed.
    let mut given_scenario = match &args.scenario {
        Some(p) => Some(common::scenario(Some(p))?),
        None => None,
    };

    let settings = SamplingSettings {
        samples: args.samples,
        ..SamplingSettings::default()
    };
    let report = sfc_docs::check_design(
        &doc,
        &problems,
        &source,
        || match given_scenario.take() {
            Some(sc) => Ok(sc),
            None => common::scenario(None).map_err(|e| format!("{e:#}")),
        },
        args.uncertainty,
        &settings,
        args.require_certificate,
    )
    .map_err(|e| anyhow::anyhow!(e))?;
    let exit_code = report.exit_code;
    if !common::json_to_stdout(args.json.as_deref()) {
        common::out!("{}", report.text(args.require_certificate))?;
    }
    if let Some(path) = &args.json {
        common::write_json(path, &report, args.force)?;
    }
    Ok(ExitCode::from(exit_code))
}
