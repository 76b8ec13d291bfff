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
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use ga::checkpoint::{CheckpointFile, FileCheckpoint, RunCheckpoint};
use ga::{Observer, ObserverMode};
use sfc_tuning::{history_csv, ControllerKind, LoadedTuning, Overrides, TuneResult, TuneRun};
use sim::batch::Simd;

mod lock;
mod outset;
mod pareto;
mod progress;
mod table;

use lock::Lock;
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
    /// None: the portable lane-by-lane loop.
    Portable,
    /// At most AVX2 (four lanes per register).
    Avx2,
    /// At most AVX-512 (eight lanes per register).
    Avx512,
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
    /// saturation, peak_torque, gain_cap, total); replaces the document's `objectives`
    /// section. Writes the non-dominated set into --out/front/, front-<kind>.csv and .svg,
    /// and the knee point as <kind>-ff.json (docs/tuning.md §8.17).
    #[arg(long, value_name = "A,B,...")]
    objectives: Option<String>,
}

fn kinds(w: Which) -> Vec<ControllerKind> {
    match w {
        Which::Sfc => vec![ControllerKind::Sfc],
        Which::Pd => vec![ControllerKind::Pd],
        Which::Both => vec![ControllerKind::Sfc, ControllerKind::Pd],
    }
}

fn file_stem(k: ControllerKind) -> &'static str {
    match k {
        ControllerKind::Sfc => "sfc-ff",
        ControllerKind::Pd => "pd-ff",
    }
}

/// Runs `sfc-tune tune`.
pub fn run(args: Args) -> Result<ExitCode> {
    let t0 = Instant::now();
    let scenario = sfc_docs::load_scenario(args.scenario.as_deref())?;
    let tuning = LoadedTuning::load(args.tuning.as_deref())?;
    if args.population.is_some_and(|p| p < 2) {
        bail!("--population must be at least 2");
    }
    if let Some(p) = args.population.filter(|&p| p > ga::MAX_POPULATION) {
        bail!(
            "--population {p}: must be at most {} (ga::MAX_POPULATION)",
            ga::MAX_POPULATION
        );
    }
    if let Some(g) = args.generations {
        let population = args.population.unwrap_or(tuning.doc.ga.population);
        if let Err(ga::GaError::InvalidSettings { message, .. }) =
            ga::Termination::generations(g).check(population)
        {
            bail!("--generations {g}: {message}");
        }
    }
    if args.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    if args.checkpoint_every == Some(0) {
        bail!("--checkpoint-every must be at least 1");
    }
    let base = match &args.base {
        Some(p) => {
            if args.controller == Which::Both {
                bail!("--joint/--base tune one controller kind: give --controller sfc or --controller pd");
            }
            let base = sfc_docs::load_controller(p)?;
            if base.joints() != scenario.dof() {
                bail!(
                    "--base {}: the controller has {} joint{}, the arm of scenario {} has {}",
                    p.display(),
                    base.joints(),
                    if base.joints() == 1 { "" } else { "s" },
                    scenario.source,
                    scenario.dof()
                );
            }
            Some(base)
        }
        None => None,
    };
    let overrides = Overrides {
        seed: args.seed,
        population: args.population,
        generations: args.generations,
        joint: args.joint,
        base,
        initial: match &args.initial {
            Some(p) => {
                let c = sfc_docs::load_controller(p)?;
                let fits = match args.controller {
                    Which::Both => true,
                    Which::Sfc => c.kind() == "sfc_ff",
                    Which::Pd => c.kind() == "pd_ff",
                };
                if !fits {
                    bail!(
                        "--initial {}: a {} controller cannot seed the run of --controller {}",
                        p.display(),
                        c.kind(),
                        if args.controller == Which::Sfc {
                            "sfc"
                        } else {
                            "pd"
                        }
                    );
                }
                Some(c)
            }
            None => None,
        },
        simd: match args.simd {
            SimdArg::Auto => None,
            SimdArg::Portable => Some(Simd::Portable),
            SimdArg::Avx2 => Some(Simd::Avx2),
            SimdArg::Avx512 => Some(Simd::Avx512),
        },
    };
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
    if let Some(spec) = &objectives {
        return pareto::run(&args, &scenario, &tuning, runs, spec, t0);
    }

    let resume = match &args.resume {
        Some(p) => {
            let file = CheckpointFile::load(p)?;
            if !runs.iter().any(|r| file.runs.contains_key(r.kind().name())) {
                bail!(
                    "checkpoint {}: it holds no run of this invocation (it has {:?}; --controller asks for {:?})",
                    p.display(),
                    file.runs.keys().collect::<Vec<_>>(),
                    runs.iter().map(|r| r.kind().name()).collect::<Vec<_>>()
                );
            }
            for name in file.runs.keys() {
                if !["sfc", "pd"].contains(&name.as_str()) {
                    bail!(
                        "checkpoint {}: runs.{name}: unknown run; a checkpoint holds the runs \
                         \"sfc\" and \"pd\" only",
                        p.display()
                    );
                }
            }
            // Refuse a foreign checkpoint before any work is done.
            for r in &runs {
                resumed_state(r, &file, p)?;
            }
            Some((p.clone(), file))
        }
        None => None,
    };
    let ck_path = args
        .checkpoint
        .clone()
        .or_else(|| resume.as_ref().map(|(p, _)| p.clone()));
    let ck_every = args.checkpoint_every.unwrap_or(tuning.doc.checkpoint_every);

    let (pool, threads) = crate::common::worker_pool(args.threads)?;
    // Held until the end of the run: a second tune on the same outputs exits 2.
    let _locks = claim_outputs(
        &args,
        ck_path.as_deref(),
        resume.as_ref().map(|(p, _)| p.as_path()),
    )?;
    if !args.force {
        for r in &runs {
            check_other_run(&args.out, r)?;
        }
    }
    let show_bar = !args.quiet && std::io::stderr().is_terminal();
    // Every output file is staged here and put in place together at the end.
    let mut set = OutputSet::new(&args.out)?;

    let mut results: Vec<TuneResult> = Vec::new();
    let mut carried = resume.as_ref().map(|(_, f)| f.clone()).unwrap_or_default();
    for r in &runs {
        let state = match &resume {
            Some((p, file)) => resumed_state(r, file, p)?,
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
        let label = match r.kind() {
            ControllerKind::Sfc => "SFC+ff",
            ControllerKind::Pd => "PD+ff ",
        };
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
        let stem = file_stem(r.kind());
        set.stage(&format!("{stem}.json"), res.doc.to_json_pretty().as_bytes())?;
        set.stage(
            &format!("history-{}.csv", r.kind().name()),
            history_csv(&res.outcome.state).as_bytes(),
        )?;
        // The convergence plot beside the CSV (log-scale cost per generation).
        let points: Vec<sfc_plot::ConvergencePoint> = res
            .outcome
            .state
            .history
            .iter()
            .map(|h| sfc_plot::ConvergencePoint {
                generation: h.generation,
                best: h.best,
                mean: h.mean,
                median: h.median,
            })
            .collect();
        set.stage(
            &format!("history-{}.svg", r.kind().name()),
            sfc_plot::convergence_svg(&points, &format!("GA convergence: {label}")).as_bytes(),
        )?;
        if !args.quiet {
            let s = &res.outcome.state;
            let secs = res.outcome.elapsed.as_secs_f64();
            crate::common::errln!(
                "{label}: {} generations (stopped: {}), {} evaluations, {:.2} s in this call, {:.0} evaluations/s on {threads} thread(s), cost {:.6}",
                s.generation,
                serde_json::to_value(res.outcome.reason)
                    .ok()
                    .and_then(|v| v.as_str().map(|w| w.replace('_', " ")))
                    .unwrap_or_default(),
                s.evaluations,
                secs,
                (s.evaluations - evals0) as f64 / secs.max(1e-9),
                res.score.cost.total
            );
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

/// The state of run `r` in the checkpoint `file` (read from `path`), if it holds one: of
/// the same setup (digest), and valid for that setup field by field (sizes, genes within
/// their bounds, generation and evaluation counters, history).
fn resumed_state(r: &TuneRun, file: &CheckpointFile, path: &Path) -> Result<Option<ga::GaState>> {
    let Some(state) = r.resume_state(file, path)? else {
        return Ok(None);
    };
    if let Err((field, rule)) = r.check_state(&state) {
        bail!(
            "checkpoint {}: runs.{}.state.{field}: {rule}",
            path.display(),
            r.kind().name()
        );
    }
    Ok(Some(state))
}

/// Creates `--out` and takes the locks of it and of the checkpoint file `ck` (held while the
/// returned locks live); refuses a `ck` that exists and is not the `resumed` file, unless
/// `--force`.
fn claim_outputs(args: &Args, ck: Option<&Path>, resumed: Option<&Path>) -> Result<Vec<Lock>> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output directory {}", args.out.display()))?;
    let locks = take_locks(&args.out, ck)?;
    if let Some(ck) = ck {
        if resumed != Some(ck) && !args.force && std::fs::symlink_metadata(ck).is_ok() {
            bail!(
                "--checkpoint {}: exists; give --resume {} to continue it, or --force to \
                 replace it",
                ck.display(),
                ck.display()
            );
        }
    }
    Ok(locks)
}

/// The locks of `--out` and of the checkpoint file, in that order.
fn take_locks(out: &Path, checkpoint: Option<&Path>) -> Result<Vec<Lock>> {
    let mut locks = vec![Lock::acquire(
        &out.join(".sfc-tune.lock"),
        &format!("--out {}", out.display()),
    )?];
    if let Some(ck) = checkpoint {
        locks.push(Lock::acquire(
            &lock::checkpoint_lock_path(ck),
            &format!("--checkpoint {}", ck.display()),
        )?);
    }
    Ok(locks)
}

/// The files run `r` writes into `out`.
fn outputs(out: &Path, r: &TuneRun) -> [PathBuf; 3] {
    let k = r.kind().name();
    [
        out.join(format!("{}.json", file_stem(r.kind()))),
        out.join(format!("history-{k}.csv")),
        out.join(format!("history-{k}.svg")),
    ]
}

/// Refuses to write run `r`'s outputs over those of another run: files there whose
/// controller definition does not carry `r`'s run digest (`provenance.run_digest`).
fn check_other_run(out: &Path, r: &TuneRun) -> Result<()> {
    let files = outputs(out, r);
    let Some(present) = files.iter().find(|f| std::fs::symlink_metadata(f).is_ok()) else {
        return Ok(());
    };
    let digest = sfc_json::read_document(&files[0])
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["provenance"]["run_digest"].as_str().map(String::from));
    match digest {
        Some(d) if d == r.digest() => Ok(()),
        Some(d) => bail!(
            "--out {}: {} holds the outputs of another run (run digest {}, this run {}); give \
             --force to replace them or choose another --out",
            out.display(),
            files[0].display(),
            d.chars().take(12).collect::<String>(),
            &r.digest()[..12]
        ),
        None => bail!(
            "--out {}: {} exists and is not an output of this run; give --force to replace it \
             or choose another --out",
            out.display(),
            present.display()
        ),
    }
}
