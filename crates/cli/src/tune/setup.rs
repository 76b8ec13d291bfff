//! The setup of `sfc-tune tune` from its arguments, checked before any work: the numeric
//! options, the `--base`/`--initial` controllers and `--simd` as the run's [`Overrides`], and
//! the `--resume` checkpoint (refused when it holds no run of this invocation, or a run of
//! another setup).

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use ga::checkpoint::CheckpointFile;
use sfc_docs::LoadedScenario;
use sfc_tuning::{LoadedTuning, Overrides, TuneRun};

use super::{Args, Which};

/// The run overrides of `args` (seed, population, generations, joint, base, initial, simd),
/// after checking each against the scenario and the tuning document.
pub(super) fn overrides(
    args: &Args,
    scenario: &LoadedScenario,
    tuning: &LoadedTuning,
) -> Result<Overrides> {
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
    Ok(Overrides {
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
        simd: args.simd.max(),
    })
}

/// The checkpoint of `--resume` and its path, checked against `runs` before any work is
/// done: it must hold a run of this invocation, only known runs, and each of this
/// invocation's runs it holds must be of the same setup.
pub(super) fn resume(args: &Args, runs: &[TuneRun]) -> Result<Option<(PathBuf, CheckpointFile)>> {
    Ok(match &args.resume {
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
            for r in runs {
                resumed_state(r, &file, p)?;
            }
            Some((p.clone(), file))
        }
        None => None,
    })
}

/// The state of run `r` in the checkpoint `file` (read from `path`), if it holds one: of
/// the same setup (digest), and valid for that setup field by field (sizes, genes within
/// their bounds, generation and evaluation counters, history).
pub(super) fn resumed_state(
    r: &TuneRun,
    file: &CheckpointFile,
    path: &Path,
) -> Result<Option<ga::GaState>> {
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
