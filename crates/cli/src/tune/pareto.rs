//! `sfc-tune tune --objectives a,b,c` (or an `objectives` section in the tuning document):
//! NSGA-II over named cost terms (docs/tuning.md §8.17). Writes into `--out`, as one staged
//! set ([`super::outset`]): `front/<kind>-ff-NNN.json` (every distinct non-dominated member,
//! its objective values in `provenance.pareto`), `front-<kind>.csv`
//! (`member,file,<objectives>,cost,knee`), `front-<kind>.svg` (parallel coordinates and
//! scatter plots) and the knee point as `<kind>-ff.json`. Checkpoints are
//! `sfc-tune/pareto-checkpoint@1` files; a resumed run ends byte-identical to an
//! uninterrupted one, whatever `--threads`.

use std::io::IsTerminal;
use std::path::Path;

use anyhow::{bail, Context, Result};
use ga::pareto::Archive;
use sfc_docs::LoadedScenario;
use sfc_tuning::objectives::stem;
use sfc_tuning::{
    ControllerKind, LoadedTuning, ObjectivesSpec, ParetoCheckpoint, ParetoResult, ParetoRun,
    ParetoRunState, TuneRun, PARETO_CHECKPOINT_FORMAT,
};

use super::outset::OutputSet;
use super::Args;
use crate::common::errln;

/// Reads a multi-objective checkpoint file.
fn load_checkpoint(p: &Path) -> Result<ParetoCheckpoint> {
    let text = sfc_json::read_document(p)
        .with_context(|| format!("cannot read checkpoint {}", p.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .with_context(|| format!("checkpoint {}: not JSON", p.display()))?;
    let fmt = v.get("format").and_then(|f| f.as_str()).unwrap_or("");
    if fmt != PARETO_CHECKPOINT_FORMAT {
        bail!(
            "checkpoint {}: format: must be \"{PARETO_CHECKPOINT_FORMAT}\" for a run with objectives, got {fmt:?} (a checkpoint of a single-objective tune cannot continue a multi-objective one)",
            p.display()
        );
    }
    serde_json::from_value(v).map_err(|e| anyhow::anyhow!("checkpoint {}: {e}", p.display()))
}

/// The resumed state and archive of `r` in `file`, if it holds them: same setup digest, and
/// valid for it.
fn resumed(
    r: &ParetoRun,
    file: &ParetoCheckpoint,
    p: &Path,
) -> Result<Option<(ga::Nsga2State, Option<Archive>)>> {
    let name = r.run().kind().name();
    let Some(s) = file.runs.get(name) else {
        return Ok(None);
    };
    if s.digest != r.digest() {
        bail!(
            "checkpoint {}: runs.{name}: is of another setup (run digest {}, this run {}): the scenario, tuning document, objectives, seed and population must be those of the checkpointed run",
            p.display(),
            s.digest.chars().take(12).collect::<String>(),
            &r.digest()[..12]
        );
    }
    if let Err((field, rule)) = r.check_state(&s.state) {
        bail!(
            "checkpoint {}: runs.{name}.state.{field}: {rule}",
            p.display()
        );
    }
    if let Err((field, rule)) = r.check_archive(s.archive.as_ref()) {
        bail!("checkpoint {}: runs.{name}.{field}: {rule}", p.display());
    }
    Ok(Some((s.state.clone(), s.archive.clone())))
}

/// Runs the multi-objective tune of `runs` (one per controller kind) with `spec`.
pub(super) fn run(
    args: &Args,
    scenario: &LoadedScenario,
    tuning: &LoadedTuning,
    runs: Vec<TuneRun>,
    spec: &ObjectivesSpec,
    t0: std::time::Instant,
) -> Result<std::process::ExitCode> {
    let source = if args.objectives.is_some() {
        "--objectives".to_string()
    } else {
        tuning.source.clone()
    };
    let pruns: Vec<ParetoRun> = runs
        .into_iter()
        .map(|r| {
            let n = spec.population.unwrap_or(r.settings().population);
            let g = ParetoRun::generations_for(r.termination(), n);
            ParetoRun::new(r, spec, g, &source)
        })
        .collect::<Result<_, _>>()?;
    let resume = match &args.resume {
        Some(p) => {
            let file = load_checkpoint(p)?;
            if !pruns
                .iter()
                .any(|r| file.runs.contains_key(r.run().kind().name()))
            {
                bail!(
                    "checkpoint {}: it holds no run of this invocation (it has {:?})",
                    p.display(),
                    file.runs.keys().collect::<Vec<_>>()
                );
            }
            for r in &pruns {
                resumed(r, &file, p)?;
            }
            Some((p.clone(), file))
        }
        None => None,
    };
    let super::claim::Claimed {
        ck_path,
        ck_every,
        pool,
        locks: _locks,
        ..
    } = super::claim::claim_run(args, tuning, resume.as_ref().map(|(p, _)| p.as_path()))?;
    if !args.force {
        for r in &pruns {
            let k = r.run().kind();
            let files = [
                args.out.join(format!("{}.json", stem(k))),
                args.out.join(format!("front-{}.csv", k.name())),
            ];
            super::claim::check_other_run(&args.out, &files, r.digest())?;
        }
    }
    let mut set = OutputSet::new(&args.out)?;
    // The other kind's members of an earlier invocation stay in front/.
    let stems: Vec<String> = pruns
        .iter()
        .map(|r| format!("{}-", stem(r.run().kind())))
        .collect();
    set.keep_from_previous("front", |name| {
        !stems.iter().any(|s| name.starts_with(s.as_str()))
    })?;
    let mut carried = resume
        .as_ref()
        .map(|(_, f)| f.clone())
        .unwrap_or_else(|| ParetoCheckpoint {
            format: PARETO_CHECKPOINT_FORMAT.into(),
            runs: Default::default(),
        });
    let mut results: Vec<ParetoResult> = Vec::new();
    for r in &pruns {
        let name = r.run().kind().name().to_string();
        let state = match &resume {
            Some((p, file)) => resumed(r, file, p)?,
            None => None,
        };
        let started = std::time::Instant::now();
        let label = match r.run().kind() {
            ControllerKind::Sfc => "SFC+ff",
            ControllerKind::Pd => "PD+ff",
        };
        let show = !args.quiet && std::io::stderr().is_terminal();
        let mut bar = super::progress::FrontProgress::new(label, r.generations(), show);
        let res = r.execute(
            scenario,
            Some(&pool),
            state,
            ck_every,
            |s, a| {
                let Some(ck) = &ck_path else {
                    return Ok(());
                };
                carried.runs.insert(
                    name.clone(),
                    ParetoRunState {
                        digest: r.digest().to_string(),
                        state: s.clone(),
                        archive: Some(a.clone()),
                    },
                );
                let text = serde_json::to_string(&carried).unwrap_or_default() + "\n";
                ga::checkpoint::write_file(ck, text.as_bytes(), ga::checkpoint::Existing::Replace)
                    .map_err(|e| {
                        sfc_tuning::TuneError::Ga(ga::GaError::Checkpoint {
                            path: ck.display().to_string(),
                            message: format!("cannot write it: {e}"),
                        })
                    })
            },
            |s, a| bar.update(s, a.len()),
        );
        bar.finish();
        let res = res?;
        let k = r.run().kind();
        for (i, m) in res.members.iter().enumerate() {
            let file = res.member_file(i);
            let file = file.trim_start_matches("front/");
            set.stage_in("front", file, m.doc.to_json_pretty().as_bytes())?;
        }
        set.stage(&format!("front-{}.csv", k.name()), res.csv().as_bytes())?;
        let names: Vec<&str> = res.names.iter().map(|o| o.name()).collect();
        let rows: Vec<Vec<f64>> = res.members.iter().map(|m| m.objectives.clone()).collect();
        set.stage(
            &format!("front-{}.svg", k.name()),
            sfc_plot::pareto_svg(
                &names,
                &rows,
                Some(res.knee),
                &[],
                &format!(
                    "Pareto front: {label}, NSGA-II (seed {})",
                    r.settings().seed
                ),
            )
            .as_bytes(),
        )?;
        set.stage(
            &format!("{}.json", stem(k)),
            res.members[res.knee].doc.to_json_pretty().as_bytes(),
        )?;
        if !args.quiet {
            errln!(
                "{label}: NSGA-II, {} generations, {} evaluations, {:.2} s in this call, {} members on the front",
                res.state.generation,
                res.state.evaluations,
                started.elapsed().as_secs_f64(),
                res.members.len()
            );
        }
        results.push(res);
    }
    set.commit()?;
    super::table::print_fronts(&results)?;
    if !args.quiet {
        errln!(
            "wrote {} in {:.2} s",
            args.out.display(),
            t0.elapsed().as_secs_f64()
        );
    }
    Ok(std::process::ExitCode::SUCCESS)
}
