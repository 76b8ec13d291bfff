//! `sfc-tune tune`: tunes SFC+ff and/or PD+ff controllers with the GA of `ga`, writes
//! the tuned definitions and per-generation histories into `--out`, and prints a table that
//! compares them with the paper's published controllers under the same cost.
//!
//! Output files (byte-identical for the same inputs, seed and settings, whatever
//! `--threads`, and after `--resume`): `sfc-ff.json`, `pd-ff.json` (controller definitions
//! with provenance) and `history-sfc.csv`, `history-pd.csv`
//! (`generation,evaluations,best,mean,median`). Timing goes to standard error only. The
//! files of one invocation are staged and put in place as a set ([`outset`]): a failure
//! leaves the previous complete set or the new one.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Result;
use ga::checkpoint::{FileCheckpoint, RunCheckpoint};
use ga::{Observer, ObserverMode};
use sfc_tuning::{ControllerKind, LoadedTuning, TuneResult, TuneRun};
use sim::batch::Simd;

mod claim;
mod files;
mod lock;
mod outset;
mod pareto;
mod progress;
mod setup;
mod table;

use outset::OutputSet;
use progress::Progress;
use table::print_table;

/// Which controllers to tune.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// SFC + feedforward only.
    Sfc,
    /// PD + feedforward only.
    Pd,
    /// Both (SFC first).
    Both,
}

/// The most SIMD the batched fitness evaluations may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SimdArg {
    /// Everything the processor has.
    Auto,
    /// None: each candidate simulated on its own.
    Portable,
    /// At most AVX2 (four lanes per register).
    Avx2,
    /// At most AVX-512 (eight lanes per register).
    Avx512,
}

impl SimdArg {
    /// The instruction set this caps the simulations at (`None`: no cap).
    pub fn max(self) -> Option<Simd> {
        match self {
            SimdArg::Auto => None,
            SimdArg::Portable => Some(Simd::Portable),
            SimdArg::Avx2 => Some(Simd::Avx2),
            SimdArg::Avx512 => Some(Simd::Avx512),
        }
    }
}

/// Tune SFC+ff and/or PD+ff controllers with a genetic algorithm on a scenario; writes the
/// tuned controller definitions and per-generation histories into --out and compares them
/// with the paper's published controllers under the same cost.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario (sfc-tune/scenario@1); default: the embedded paper scenario with Coulomb friction.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Tuning document (sfc-tune/tuning@1: cost, GA settings, search spaces); default: the
    /// embedded one.
    #[arg(long, value_name = "FILE")]
    tuning: Option<PathBuf>,
    /// Which controllers to tune.
    #[arg(long, value_enum, default_value_t = Which::Both)]
    controller: Which,
    /// GA seed (overrides ga.seed of the tuning document).
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// Population size (overrides ga.population).
    #[arg(long, value_name = "N")]
    population: Option<usize>,
    /// Generation limit of every run (overrides termination.max_generations).
    #[arg(long, value_name = "N")]
    generations: Option<u64>,
    /// Worker threads for the fitness evaluations (default: all cores). Results do not
    /// depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "sfc-tune-out")]
    out: PathBuf,
    /// Write a checkpoint to FILE every `--checkpoint-every` generations and at the end of
    /// each run (default with --resume: the resumed file).
    #[arg(long, value_name = "FILE")]
    checkpoint: Option<PathBuf>,
    /// Checkpoint period in generations (overrides checkpoint_every of the tuning document).
    #[arg(long, value_name = "N")]
    checkpoint_every: Option<u64>,
    /// Continue the runs saved in a checkpoint file; the scenario, tuning document, seed
    /// and population must be those of the checkpointed run.
    #[arg(long, value_name = "FILE")]
    resume: Option<PathBuf>,
    /// No progress bar and no timing lines.
    #[arg(long)]
    quiet: bool,
    /// The most SIMD the fitness evaluations may use (default: all the processor has).
    /// The output is byte-identical with every choice; this is for checking that and for
    /// comparing speeds.
    #[arg(long, value_enum, value_name = "SET", default_value_t = SimdArg::Auto)]
    simd: SimdArg,
    /// Joint-by-joint tuning: search only joint J's parameters (1-based); every other joint
    /// keeps the values of the --base controller. The cost is the tuning document's, on the
    /// whole arm. Needs --base and a single --controller kind (sfc or pd) matching it.
    #[arg(long, value_name = "J", requires = "base")]
    joint: Option<usize>,
    /// The controller definition whose other joints stay fixed with --joint.
    #[arg(long, value_name = "FILE", requires = "joint")]
    base: Option<PathBuf>,
    /// Seed the initial population of the run of its kind with this controller definition
    /// (it must lie in the tuning document's search space); the result is then never worse
    /// than it (elitism). Not with --joint (the --base seeds that run).
    #[arg(long, value_name = "FILE", conflicts_with = "joint")]
    initial: Option<PathBuf>,
    /// Replace the outputs of another run in --out and an existing --checkpoint file (without
    /// it they are an error, exit 2). The outputs of the same run (same run digest in the
    /// controller file's provenance: same scenario, tuning document, seed and settings) are
    /// always replaced, as a resumed run does.
    #[arg(long)]
    force: bool,
    /// Multi-objective tuning: NSGA-II over these comma-separated objectives, terms of the
    /// tuning document's cost (rms_error, rms_error_ss, rms_torque, torque_increment,
    /// saturation, peak_torque, gain_cap, total; with a robust section, robust, its aggregate
    /// over the plant variants), or the controller's gains at the origin summed over joints
    /// (local_kp_nm_rad, local_kv_nm_s_rad); replaces the document's `objectives` section. Writes the
    /// non-dominated set into --out/front/, front-<kind>.csv and .svg, and the knee point as
    /// <kind>-ff.json (docs/tuning.md §8.17).
    #[arg(long, value_name = "A,B,...")]
    objectives: Option<String>,
    /// With objectives: which designs make the written front, `archive` (every distinct
    /// non-dominated design evaluated in the run, the default) or `population` (the final
    /// population's non-dominated members); replaces the objectives section's `front`.
    #[arg(long, value_name = "SET")]
    front: Option<FrontArg>,
}

/// The values of `--front`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum FrontArg {
    Archive,
    Population,
}

fn kinds(w: Which) -> Vec<ControllerKind> {
    match w {
        Which::Sfc => vec![ControllerKind::Sfc],
        Which::Pd => vec![ControllerKind::Pd],
        Which::Both => vec![ControllerKind::Sfc, ControllerKind::Pd],
    }
}

/// Runs `sfc-tune tune`.
pub fn run(args: Args) -> Result<ExitCode> {
    let t0 = Instant::now();
    let scenario = sfc_docs::load_scenario(args.scenario.as_deref())?;
    let tuning = LoadedTuning::load(args.tuning.as_deref())?;
    let overrides = setup::overrides(&args, &scenario, &tuning)?;
    let runs: Vec<TuneRun> = kinds(args.controller)
        .into_iter()
        .map(|k| TuneRun::new(&scenario, &tuning, k, &overrides))
        .collect::<Result<_, _>>()?;
    let objectives = match &args.objectives {
        Some(list) => Some(
            sfc_tuning::ObjectivesSpec::from_list(list)
                .map_err(|e| anyhow::anyhow!("--objectives {list}: {e}"))?,
        ),
        None => tuning.doc.objectives.clone(),
    };
    let objectives = match (objectives, args.front) {
        (Some(mut spec), Some(f)) => {
            spec.front = match f {
                FrontArg::Archive => sfc_tuning::FrontSet::Archive,
                FrontArg::Population => sfc_tuning::FrontSet::Population,
            };
            Some(spec)
        }
        (None, Some(_)) => anyhow::bail!(
            "--front: only a multi-objective run writes a front: give --objectives or a tuning document with an objectives section"
        ),
        (o, None) => o,
    };
    if let Some(spec) = &objectives {
        return pareto::run(&args, &scenario, &tuning, runs, spec, t0);
    }
    let resume = setup::resume(&args, &runs)?;
    // The locks are held until the end of the run: a second tune on the same outputs exits 2.
    let claim::Claimed {
        ck_path,
        ck_every,
        pool,
        threads,
        locks: _locks,
    } = claim::claim_run(&args, &tuning, resume.as_ref().map(|(p, _)| p.as_path()))?;
    if !args.force {
        for r in &runs {
            claim::check_other_run(&args.out, &files::outputs(&args.out, r), r.digest())?;
        }
    }
    let show_bar = !args.quiet && std::io::stderr().is_terminal();
    // Every output file is staged here and put in place together at the end.
    let mut set = OutputSet::new(&args.out)?;

    let mut results: Vec<TuneResult> = Vec::new();
    let mut carried = resume.as_ref().map(|(_, f)| f.clone()).unwrap_or_default();
    for r in &runs {
        let state = match &resume {
            Some((p, file)) => setup::resumed_state(r, file, p)?,
            None => None,
        };
        // The file keeps the other runs: those of the resumed file, and the runs this
        // invocation has finished (the SFC run while the PD run is checkpointed).
        let sink = ck_path.as_ref().map(|p| {
            (
                ck_every,
                FileCheckpoint::new(p, r.kind().name(), r.digest(), carried.clone()),
            )
        });
        let label = label(r.kind());
        let evals0 = state.as_ref().map_or(0, |s| s.evaluations);
        let observers: Vec<(Box<dyn Observer>, ObserverMode)> = if show_bar {
            vec![(Box::new(Progress::new(label)), ObserverMode::Always)]
        } else {
            Vec::new()
        };
        let res = r
            .run(&scenario, Some(&pool), state, sink, observers)
            .map_err(|e| match (&e, &resume) {
                // The state came from the resumed file: name it and the run.
                (sfc_tuning::TuneError::Ga(ga::GaError::StateMismatch(why)), Some((p, _))) => {
                    anyhow::anyhow!(
                        "checkpoint {}: runs.{}.state: does not fit this run: {why}",
                        p.display(),
                        r.kind().name()
                    )
                }
                _ => anyhow::Error::new(e),
            })?;
        carried.runs.insert(
            r.kind().name().to_string(),
            RunCheckpoint {
                digest: r.digest().to_string(),
                state: res.outcome.state.clone(),
            },
        );
        files::stage_outputs(&mut set, r, &res, label)?;
        if !args.quiet {
            progress::print_timing(label, &res, evals0, threads);
        }
        results.push(res);
    }

    set.commit()?;
    print_table(&scenario, &tuning, &results)?;
    if !args.quiet {
        crate::common::errln!(
            "wrote {} in {:.2} s",
            args.out.display(),
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The run's label in progress and timing lines (padded to the width of "SFC+ff").
fn label(k: ControllerKind) -> &'static str {
    match k {
        ControllerKind::Sfc => "SFC+ff",
        ControllerKind::Pd => "PD+ff ",
    }
}
