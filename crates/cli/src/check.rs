//! `sfc-tune check`: the design report of a controller definition: sectorial conditions
//! (docs/sfc.md §4), numeric verification of properties P1-P6, the constants alpha, beta, zeta, rho,
//! delta, inert parameters, local PD gains, the robot constants of the scenario's nominal arm,
//! the Theorem 1 verdict with margins and the sensitivity bound (110) (docs/stability.md §5).
//! Exit 0 valid and properties hold; 1 a condition or property fails (or, with
//! `--require-certificate`, Theorem 1 is not met); 2 unreadable input.

use crate::common;
use anyhow::Result;
use sfc::analysis::{self, Constants};
use sfc::{Sfc, SfcSpec};
use sfc_docs::{CheckDoc, ControllerBody, ControllerDoc, JointCheck, Violation};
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

    let mut joints = Vec::new();
    match &doc.body {
        ControllerBody::SfcFf(specs) => {
            for (i, spec) in specs.iter().enumerate() {
                joints.push(sfc_joint(i, spec));
            }
        }
        ControllerBody::PdFf { kp, kv } => {
            for (i, (p, v)) in kp.iter().zip(kv).enumerate() {
                let violations: Vec<Violation> = problems
                    .iter()
                    .filter(|e| e.field.starts_with(&format!("joints[{i}]")))
                    .map(|e| Violation {
                        condition: 0,
                        field: e.field.clone(),
                        message: e.message.clone(),
                    })
                    .collect();
                joints.push(JointCheck {
                    joint: i + 1,
                    valid: violations.is_empty(),
                    violations,
                    analysis: None,
                    kp: Some(*p),
                    kv: Some(*v),
                });
            }
        }
    }
    let conditions_hold = joints.iter().all(|j| j.valid);
    let properties_hold = joints
        .iter()
        .all(|j| j.analysis.as_ref().is_none_or(|a| a.properties_hold));

    // The robot half needs the scenario; only meaningful for a complete, valid SFC+ff.
    let mut certificate = None;
    let mut scenario_name = None;
    let is_sfc = matches!(doc.body, ControllerBody::SfcFf(_));
    if is_sfc && conditions_hold {
        let sc = match given_scenario.take() {
            Some(sc) => sc,
            None => common::scenario(None)?,
        };
        scenario_name = Some(sc.display_name());
        // Every joint is valid here, so every joint has its analysis.
        let constants: Vec<&Constants> = joints
            .iter()
            .filter_map(|j| j.analysis.as_ref().map(|a| &a.constants))
            .collect();
        let settings = SamplingSettings {
            samples: args.samples,
            ..SamplingSettings::default()
        };
        certificate = Some(
            sfc_docs::certify_design(&sc, &source, &constants, args.uncertainty, &settings)
                .map_err(|e| anyhow::anyhow!(e))?,
        );
    }
    let certified = certificate.as_ref().map(|c| c.theorem.certified);
    let fails = !conditions_hold
        || !properties_hold
        || (args.require_certificate && certified != Some(true));
    let exit_code: u8 = if fails { 1 } else { 0 };

    let report = CheckDoc {
        format: sfc_docs::CHECK_FORMAT,
        file: source.clone(),
        kind: doc.kind(),
        joints,
        certificate,
        scenario: scenario_name,
        sectorial_conditions_hold: conditions_hold,
        properties_hold,
        certified,
        exit_code,
    };
    if !common::json_to_stdout(args.json.as_deref()) {
        common::out!("{}", report.text(args.require_certificate))?;
    }
    if let Some(path) = &args.json {
        common::write_json(path, &report, args.force)?;
    }
    Ok(ExitCode::from(exit_code))
}

fn sfc_joint(i: usize, spec: &SfcSpec) -> JointCheck {
    let errors = sfc::check_spec(spec);
    let violations: Vec<Violation> = errors
        .iter()
        .map(|e| Violation {
            condition: e.condition(),
            field: format!("joints[{i}].{}", sfc_docs::doc_field(e.field())),
            message: e.to_string(),
        })
        .collect();
    let analysis = if violations.is_empty() {
        Sfc::new(spec.clone()).ok().map(|s| analysis::analyse(&s))
    } else {
        None
    };
    JointCheck {
        joint: i + 1,
        valid: violations.is_empty() && analysis.is_some(),
        violations,
        analysis,
        kp: None,
        kv: None,
    }
}
