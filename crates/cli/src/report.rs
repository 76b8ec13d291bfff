//! `sfc-tune report`: one self-contained HTML file (inline CSS and SVG, no scripts, no network)
//! with the scenario, the controllers, their metrics side by side (docs/simulation.md §7, laid out like the
//! paper's Tables 2-7), the tracking / error / torque figures, the SFC figures, and the check
//! results (sectorial validity, properties P1-P6, constants, inert parameters). This module
//! loads the documents and runs the simulations; `sfc_plot::report` builds the page.

use crate::common::{self, write_file};
use anyhow::{Context, Result};
use robot::RobotModel;
use sfc_docs::{ControllerDoc, LoadedScenario};
use sfc_plot::report::{report_html, FrontSection, MapAnalysis, ReportEntry, TuningInfo};
use sfc_tuning::{LoadedTuning, Objective, DEFAULT_TUNING_NAME};
use sim::SimPlan;
use stability::SamplingSettings;
use std::path::{Path, PathBuf};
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
    /// GA history CSV files written by `sfc-tune tune` (columns generation, evaluations,
    /// best, mean, median; only generation, best, mean and median are read); each becomes a
    /// convergence plot. A tuned controller's own history-<kind>.csv beside it is found
    /// without this option.
    #[arg(long, value_name = "FILE", num_args = 1..)]
    history: Vec<PathBuf>,
    /// Pareto front CSV files written by `tune --objectives` (front-<kind>.csv): each gets a
    /// figure with the report's designs marked and a table of where each sits on it (on the
    /// front, dominated by a member, or not dominated), their objectives computed on this
    /// scenario with the cost of --tuning (docs/tuning.md §8.17).
    #[arg(long, value_name = "FILE", num_args = 1..)]
    front: Vec<PathBuf>,
    /// The tuning document whose cost defines the --front objectives: the one the front was
    /// tuned with (default: the embedded one).
    #[arg(long, value_name = "FILE", requires = "front")]
    tuning: Option<PathBuf>,
    /// Fractional bound on deviations of masses and inertias for the sensitivity bound (110)
    /// of the certificate section (0.1 = +-10 %).
    #[arg(long, value_name = "FRACTION", default_value_t = 0.1)]
    uncertainty: f64,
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
    if !(args.uncertainty.is_finite() && (0.0..1.0).contains(&args.uncertainty)) {
        anyhow::bail!(
            "--uncertainty {}: must be a fraction in [0, 1), e.g. 0.1 for +-10 %",
            args.uncertainty
        );
    }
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
                    "the controller has {} joints but the scenario's arm has {N} ({})",
                    doc.joints(),
                    sc.arm_hint()
                )))
            } else {
                let built = doc.build::<N>(&source)?;
                Some(common::simulate(plan, &built, &name).map_err(|e| e.to_string()))
            }
        } else {
            None
        };
        let maps = MapAnalysis::of_doc(&doc, &problems);
        let certificate = (!maps.is_empty()).then(|| {
            let constants: Vec<_> = maps.iter().map(|m| &m.constants).collect();
            sfc_docs::certify_design(
                sc,
                &source,
                &constants,
                Some(args.uncertainty),
                &SamplingSettings::default(),
            )
        });
        let tuning = tuning_info(&doc, path);
        entries.push(ReportEntry {
            name,
            source,
            doc,
            problems,
            run,
            maps,
            certificate,
            tuning,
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
    let fronts = fronts(plan, sc, args, &entries)?;
    let (html, all_ok) = report_html(
        sc,
        &entries,
        &histories,
        &fronts,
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

/// The `--front` sections: each front CSV with the objective values of the report's valid,
/// completed designs on `plan` under the cost of `--tuning` (and `robust` over the plant
/// variants of its robust section).
fn fronts<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    sc: &LoadedScenario,
    args: &Args,
    entries: &[ReportEntry<N>],
) -> Result<Vec<FrontSection>> {
    if args.front.is_empty() {
        return Ok(Vec::new());
    }
    let tuning = LoadedTuning::load(args.tuning.as_deref())?;
    let cost = &tuning.doc.cost;
    let mut scores = Vec::new();
    for e in entries {
        if e.problems.is_empty() && e.doc.joints() == N {
            let s = sfc_tuning::score_on(plan, cost, &e.doc)?;
            if s.metrics.is_some() {
                scores.push((e.name.clone(), &e.doc, s));
            }
        }
    }
    let mut out = Vec::new();
    for path in &args.front {
        let source = path.display().to_string();
        let text =
            sfc_json::read_document(path).with_context(|| format!("{source}: cannot read"))?;
        let csv = sfc_tuning::objectives::parse_front_csv(&text)
            .map_err(|e| anyhow::anyhow!("{source}: {e}"))?;
        let robust = match (csv.names.contains(&Objective::Robust), &tuning.doc.robust) {
            (false, _) => None,
            (true, None) => anyhow::bail!(
                "{source}: the front has the objective \"robust\", and the tuning document {} has no robust section to compute it for the designs: give --tuning the front's tuning document",
                tuning.source
            ),
            (true, Some(r)) => Some((
                r,
                sfc_docs::variants::variants(
                    sc,
                    &r.parameters,
                    r.variants,
                    r.seed,
                    r.include_nominal,
                )
                .map_err(|e| anyhow::anyhow!("{}: robust.{e}", tuning.source))?,
            )),
        };
        let designs: Vec<sfc_plot::MarkedDesign> = scores
            .iter()
            .map(|(name, doc, s)| {
                let rv = robust
                    .as_ref()
                    .map(|(r, vs)| sfc_tuning::objectives::robust_objective(vs, cost, r, doc));
                let x = sfc_tuning::ObjectiveInputs {
                    robust: rv,
                    gains: csv
                        .names
                        .iter()
                        .any(|o| o.is_gain())
                        .then(|| sfc_tuning::objectives::gain_sums(&doc.body))
                        .flatten(),
                };
                sfc_plot::MarkedDesign {
                    name: name.clone(),
                    objectives: csv.names.iter().map(|o| o.of(&s.cost, &x, cost)).collect(),
                }
            })
            .collect();
        let positions = designs
            .iter()
            .map(|d| position(&csv.members, &d.objectives))
            .collect();
        out.push(FrontSection {
            source,
            names: csv.names.iter().map(|o| o.name().to_string()).collect(),
            members: csv.members,
            knee: csv.knee,
            designs,
            positions,
        });
    }
    Ok(out)
}

/// Where objective values `x` sit against a front's `members` (all minimised): on the
/// front (equal to a member), dominated (by the first member that dominates it, in the
/// CSV's order) or not dominated.
fn position(members: &[(String, Vec<f64>)], x: &[f64]) -> String {
    if let Some((file, _)) = members.iter().find(|(_, m)| m.as_slice() == x) {
        return format!("on the front ({file})");
    }
    match members.iter().find(|(_, m)| ga::pareto::dominates(m, x)) {
        Some((file, _)) => format!("dominated by {file}"),
        None => "not dominated by any member".into(),
    }
}

/// What the report can add to a tuned controller's provenance: its tuning document's cost
/// (read again, and shown only when its digest is the one recorded) and the history CSV that
/// `tune` wrote beside it. `None` when the controller does not come from `tune`.
fn tuning_info(doc: &ControllerDoc, path: &Path) -> Option<TuningInfo> {
    let p = doc.provenance.as_ref()?;
    if p.get("command").and_then(|c| c.as_str()) != Some("tune") {
        return None;
    }
    let recorded = p.get("tuning");
    let source = recorded
        .and_then(|t| t.get("source"))
        .and_then(|s| s.as_str());
    let digest = recorded
        .and_then(|t| t.get("digest"))
        .and_then(|s| s.as_str());
    let cost = match (source, digest) {
        (Some(src), Some(digest)) => {
            let loaded = if src == DEFAULT_TUNING_NAME {
                Ok(LoadedTuning::default_doc())
            } else {
                LoadedTuning::load(Some(Path::new(src))).map_err(|e| e.to_string())
            };
            match loaded {
                Ok(t) if t.digest == digest => {
                    serde_json::to_value(&t.doc.cost).map_err(|e| e.to_string())
                }
                Ok(t) => Err(format!(
                    "{src} now has sha256 {}, not the recorded {digest}",
                    t.digest
                )),
                Err(e) => Err(format!("cannot read the tuning document: {e}")),
            }
        }
        _ => Err("the provenance names no tuning document".into()),
    };
    let kind = p.get("controller").and_then(|c| c.as_str()).unwrap_or("");
    let history = path
        .parent()
        .map(|d| d.join(format!("history-{kind}.csv")))
        .filter(|h| !kind.is_empty() && h.is_file())
        .and_then(|h| {
            let text = std::fs::read_to_string(&h).ok()?;
            let points = sfc_plot::parse_history_csv(&text).ok()?;
            Some((h.display().to_string(), points))
        });
    Some(TuningInfo { cost, history })
}
