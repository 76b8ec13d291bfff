//! `sfc-tune robustness`: controllers over held-out plant variants (docs/rig.md §9.6): the
//! distribution of the tuning cost and of each metric, as a table, `sfc-tune/robustness@1`
//! JSON and a cost histogram SVG.

use crate::common;
use crate::tune::SimdArg;
use anyhow::{anyhow, Result};
use rayon::prelude::*;
use sfc_docs::{ControllerDoc, ControllerRobustness, Distribution, MetricDistribution};
use sfc_docs::{RobustnessDoc, ROBUSTNESS_FORMAT};
use sfc_tuning::{LoadedTuning, Score};
use sim::batch::Simd;
use sim::JointMetrics;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `sfc-tune robustness`.
#[derive(clap::Args)]
#[command(mut_arg("json", |a| a.help("Write `sfc-tune/robustness@1` to FILE, or to standard \
    output with `-`")))]
#[command(mut_arg("plot", |a| a.help("Write the cost histogram `robustness-cost.svg` into DIR")))]
#[command(mut_arg("force", |a| a.help("Replace output files that already exist")))]
pub struct Args {
    /// A controller definition to evaluate; repeat for several, side by side.
    #[arg(long = "controller", value_name = "FILE", required = true)]
    controllers: Vec<PathBuf>,
    /// Scenario; default: the embedded paper scenario with Coulomb friction.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Tuning document whose `cost` scores the runs and whose `robust.parameters` say what
    /// is perturbed and how (required in practice: the embedded default has no robust
    /// section).
    #[arg(long, value_name = "FILE")]
    tuning: Option<PathBuf>,
    /// Number of variants N to draw.
    #[arg(long, default_value_t = 200)]
    variants: usize,
    /// Seed of the variants; use another than the tuning's `robust.seed`, so the variants
    /// are held out from the tuning.
    #[arg(long)]
    seed: u64,
    /// The most SIMD the simulations may use (default: all the processor has): serial-chain
    /// variants run eight (AVX-512) or four (AVX2) at a time in lockstep, 2-DOF variants
    /// eight at a time. The output is
    /// byte-identical with every choice; this is for checking that and for comparing speeds.
    #[arg(long, value_enum, value_name = "SET", default_value_t = SimdArg::Auto)]
    simd: SimdArg,
    /// `--json`, `--plot` (the cost histogram), `--force`.
    #[command(flatten)]
    outputs: common::Outputs,
}

/// One metric of a joint, if the run has it.
type Getter = fn(&JointMetrics) -> Option<f64>;

/// The metrics whose distributions are reported, with their names in `metrics@1`.
const METRICS: [(&str, Getter); 6] = [
    ("rms_error_deg", |m| Some(m.rms_error_deg)),
    ("rms_error_ss_deg", |m| Some(m.rms_error_ss_deg)),
    ("rms_torque", |m| Some(m.rms_torque)),
    ("max_abs_torque", |m| Some(m.max_abs_torque)),
    ("saturated_fraction", |m| Some(m.saturated_fraction)),
    ("rms_torque_increment_nm", |m| m.rms_torque_increment_nm),
];

/// Runs `sfc-tune robustness`.
pub fn run(args: Args) -> Result<ExitCode> {
    let sc = common::scenario(args.scenario.as_ref())?;
    let tuning = LoadedTuning::load(args.tuning.as_deref())?;
    let robust = tuning.doc.robust.as_ref().ok_or_else(|| {
        anyhow!(
            "{}: robust: this tuning document has no robust section, so nothing says which \
             plant parameters vary; give --tuning FILE with one (see fixtures/paper-rig/)",
            tuning.source
        )
    })?;
    let max = sfc_docs::MAX_VARIANTS;
    if !(1..=max).contains(&args.variants) {
        return Err(anyhow!(
            "--variants: must be in 1..={max}, got {}",
            args.variants
        ));
    }
    if args.seed == robust.seed {
        crate::common::errln!(
            "sfc-tune: warning: --seed {} is the tuning's robust.seed: these are the variants \
             the design was tuned on, not held-out ones",
            args.seed
        );
    }
    let docs: Vec<(PathBuf, ControllerDoc)> = args
        .controllers
        .iter()
        .map(|p| Ok((p.clone(), sfc_docs::load_controller(p)?)))
        .collect::<Result<_>>()?;
    let variants =
        sfc_docs::variants::variants(&sc, &robust.parameters, args.variants, args.seed, false)
            .map_err(|e| anyhow!("{}: robust.{e}", tuning.source))?;
    crate::common::errln!(
        "sfc-tune: {} controller(s) on {} plant variants ({} simulations)",
        docs.len(),
        variants.len(),
        docs.len() * variants.len()
    );
    let cost = &tuning.doc.cost;
    let simd = args.simd.max().unwrap_or(Simd::Avx512);
    // [controller][variant], in chunks of eight variants (the lockstep's lane count); a
    // document that does not fit the arm fails on the first chunk.
    let plans: Vec<&sfc_docs::AnyPlan> = variants.iter().map(|v| &v.plan).collect();
    let by_controller: Vec<Vec<Score>> = docs
        .iter()
        .map(|(_, d)| {
            let chunks = plans
                .par_chunks(sim::batch::LANES)
                .map(|c| sfc_tuning::score_variants(c, cost, d, simd))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(chunks.concat())
        })
        .collect::<Result<_, sfc_docs::DocError>>()?;
    let entries: Vec<ControllerRobustness> = docs
        .iter()
        .zip(&by_controller)
        .map(|((path, doc), scores)| summary(path, doc, scores))
        .collect();
    let diverged = entries.iter().any(|e| e.diverged > 0);
    let out = RobustnessDoc {
        format: ROBUSTNESS_FORMAT,
        scenario: sc.display_name(),
        tuning: tuning.source.clone(),
        variants: args.variants,
        seed: args.seed,
        controllers: entries,
    };
    let outputs = &args.outputs;
    if !outputs.json_to_stdout() {
        common::out!("{}", out.table())?;
    }
    if let Some(dir) = &outputs.plot {
        let sets: Vec<(&str, &[f64])> = out
            .controllers
            .iter()
            .map(|e| (e.controller.as_str(), e.costs.as_slice()))
            .collect();
        let svg = sfc_plot::histogram_svg(
            &sets,
            20,
            "cost",
            &format!(
                "Cost over {} plant variants (seed {})",
                out.variants, out.seed
            ),
        );
        common::write_file(
            &dir.join("robustness-cost.svg"),
            svg.as_bytes(),
            outputs.force,
        )?;
    }
    outputs.write_json(|| &out)?;
    Ok(if diverged {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// A controller's costs and metric distributions over the variants, from its `scores`
/// (one per variant).
fn summary(path: &std::path::Path, doc: &ControllerDoc, scores: &[Score]) -> ControllerRobustness {
    let costs: Vec<f64> = scores.iter().map(|s| s.cost.total).collect();
    let done: Vec<&Vec<JointMetrics>> = scores.iter().filter_map(|s| s.metrics.as_ref()).collect();
    let joints = done.first().map_or(0, |m| m.len());
    let mut metrics = Vec::new();
    for (name, get) in METRICS {
        for j in 0..joints {
            let v: Vec<f64> = done.iter().filter_map(|m| get(&m[j])).collect();
            if !v.is_empty() {
                metrics.push(MetricDistribution {
                    joint: j + 1,
                    metric: name.to_string(),
                    distribution: Distribution::of(&v),
                });
            }
        }
    }
    ControllerRobustness {
        controller: doc.display_name(),
        file: path.display().to_string(),
        diverged: scores.len() - done.len(),
        cost: Distribution::of(&costs),
        costs,
        metrics,
    }
}
