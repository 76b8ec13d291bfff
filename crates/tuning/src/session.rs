//! Tuning driven from outside: an [`Evaluator`] that scores genomes of a run (the fitness the
//! tuner minimises, bitwise), a [`Session`] that is the tuner as an ask/tell object, and the
//! problem document `sfc-tune/problem@1` that names a run's inputs for `sfc-tune evaluate`
//! and the Python bindings (docs/tuning.md §8.16).
//!
//! A session told the evaluator's costs is the run `sfc-tune tune` makes with the same inputs:
//! both go through [`ga::Driver`], so the generations, the final state and the tuned
//! controller document are byte-identical, whoever computed the costs and on how many
//! threads or machines.

use std::path::Path;

use ga::checkpoint::{CheckpointFile, RunCheckpoint};
use ga::{Driver, GaState, Strategy, Told};
use sfc_docs::{ControllerDoc, LoadedScenario, ProblemDoc, ProblemKind, PROBLEM_FORMAT};

use crate::cost::CostEval;
use crate::{ControllerKind, LoadedTuning, Overrides, Score, TuneError, TuneResult, TuneRun};

impl From<ProblemKind> for ControllerKind {
    fn from(k: ProblemKind) -> ControllerKind {
        match k {
            ProblemKind::Sfc => ControllerKind::Sfc,
            ProblemKind::Pd => ControllerKind::Pd,
        }
    }
}

/// A problem document read and its inputs loaded.
pub struct LoadedProblem {
    /// The scenario.
    pub scenario: LoadedScenario,
    /// The tuning document.
    pub tuning: LoadedTuning,
    /// The controller kind.
    pub kind: ControllerKind,
    /// Joint focus and base controller, as `tune --joint --base` takes them.
    pub overrides: Overrides,
}

impl LoadedProblem {
    /// Reads the problem document at `path` and loads what it names (paths relative to its
    /// folder). Errors name the file and the field.
    pub fn load(path: &Path) -> Result<LoadedProblem, TuneError> {
        let name = path.display().to_string();
        let text = sfc_json::read_document(path).map_err(|e| TuneError::Tuning {
            source_name: name.clone(),
            field: String::new(),
            message: format!("cannot read file: {e}"),
        })?;
        let dir = path.parent().unwrap_or(Path::new(""));
        Self::parse(&text, &name, dir)
    }

    /// Parses a problem document; `source` names it in errors, relative paths are joined to
    /// `dir`.
    pub fn parse(text: &str, source: &str, dir: &Path) -> Result<LoadedProblem, TuneError> {
        let fail = |field: &str, message: String| TuneError::Tuning {
            source_name: source.to_string(),
            field: field.to_string(),
            message,
        };
        let value = sfc_json::parse(text).map_err(|e| fail(&e.field, e.message))?;
        let fmt = value.get("format").and_then(|f| f.as_str());
        if fmt != Some(PROBLEM_FORMAT) {
            return Err(fail(
                "format",
                format!("must be \"{PROBLEM_FORMAT}\", got {fmt:?}"),
            ));
        }
        let doc: ProblemDoc = serde_path_to_error::deserialize(&value).map_err(|e| {
            let path = e.path().to_string();
            let message = e.inner().to_string();
            fail(&sfc_json::serde_field(&path, &message), message)
        })?;
        let at = |p: &Path| {
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                dir.join(p)
            }
        };
        let scenario = sfc_docs::load_scenario(doc.scenario.as_deref().map(at).as_deref())
            .map_err(|e| fail("scenario", e.to_string()))?;
        let tuning = LoadedTuning::load(doc.tuning.as_deref().map(at).as_deref())?;
        let base = match &doc.base {
            Some(p) => {
                Some(sfc_docs::load_controller(&at(p)).map_err(|e| fail("base", e.to_string()))?)
            }
            None => None,
        };
        match (doc.joint, &base) {
            (Some(_), None) => {
                return Err(fail(
                    "base",
                    "a joint-by-joint problem (joint) needs the controller whose other joints stay fixed".into(),
                ))
            }
            (None, Some(_)) => {
                return Err(fail("joint", "a base controller needs the joint to tune".into()))
            }
            _ => {}
        }
        Ok(LoadedProblem {
            scenario,
            tuning,
            kind: doc.controller.into(),
            overrides: Overrides {
                joint: doc.joint,
                base,
                ..Overrides::default()
            },
        })
    }

    /// The tuning run of this problem.
    pub fn run(&self) -> Result<TuneRun, TuneError> {
        TuneRun::new(&self.scenario, &self.tuning, self.kind, &self.overrides)
    }
}

/// The fitness of a tuning run's genomes, owning what it needs (the scenario and, for a
/// robust run, its plant variants): the same costs, bit for bit, as the tuner's.
pub struct Evaluator {
    run: TuneRun,
    scenario: LoadedScenario,
    variants: Option<Vec<LoadedScenario>>,
}

impl Evaluator {
    /// The evaluator of `run` on `scenario` (the plant variants of a robust run are drawn
    /// here, once).
    pub fn new(run: TuneRun, scenario: LoadedScenario) -> Result<Evaluator, TuneError> {
        let variants = match run.robust() {
            Some(r) => Some(run.variants(&scenario, r)?),
            None => None,
        };
        Ok(Evaluator {
            run,
            scenario,
            variants,
        })
    }

    /// The run.
    pub fn run(&self) -> &TuneRun {
        &self.run
    }

    /// The nominal scenario.
    pub fn scenario(&self) -> &LoadedScenario {
        &self.scenario
    }

    /// Checks that `genome` has the run's dimension, finite genes and lies within the bounds;
    /// the error names the gene (0-based) and its bounds.
    pub fn check_genome(&self, genome: &[f64]) -> Result<(), String> {
        let b = self.run.encoding().bounds();
        if genome.len() != b.dim() {
            return Err(format!(
                "has {} genes, the problem has {}",
                genome.len(),
                b.dim()
            ));
        }
        for (i, ((&g, &lo), &hi)) in genome.iter().zip(b.lo()).zip(b.hi()).enumerate() {
            if !g.is_finite() {
                return Err(format!("gene {i} is not finite: {g}"));
            }
            if !(lo..=hi).contains(&g) {
                return Err(format!(
                    "gene {i} = {g} lies outside its bounds [{lo}, {hi}]"
                ));
            }
        }
        Ok(())
    }

    /// The costs of `genomes` (index-aligned; each within the bounds), evaluated as the tuner
    /// does: in lockstep batches where the plan has them, in parallel on `pool` (else the
    /// current rayon pool), non-finite costs as [`f64::MAX`]. Independent of the thread count.
    pub fn costs(&self, genomes: &[Vec<f64>], pool: Option<&rayon::ThreadPool>) -> Vec<f64> {
        let mut costs = vec![0.0; genomes.len()];
        self.run
            .with_problem(&self.scenario, self.variants.as_deref(), |p| match pool {
                Some(pool) => pool.install(|| ga::evaluate(p, genomes, &mut costs)),
                None => ga::evaluate(p, genomes, &mut costs),
            });
        costs
    }

    /// The cost of one genome on the nominal scenario with its terms and metrics (for a
    /// robust run the GA minimises the aggregate of [`Evaluator::costs`] instead).
    pub fn score(&self, genome: &[f64]) -> Score {
        let doc = self.controller(genome);
        crate::score_doc(&self.scenario, self.run.cost(), &doc).unwrap_or_else(|_| Score {
            cost: self.run.cost().diverged(),
            metrics: None,
            error: None,
        })
    }

    /// The controller definition a genome decodes to (without provenance).
    pub fn controller(&self, genome: &[f64]) -> ControllerDoc {
        ControllerDoc {
            name: None,
            description: None,
            body: self.run.body(genome),
            provenance: None,
        }
    }

    /// The problem `sfc-tune evaluate --describe` prints: kind, dimension, bounds, the run
    /// digest and what one cost means.
    pub fn describe(&self) -> serde_json::Value {
        let b = self.run.encoding().bounds();
        serde_json::json!({
            "format": "sfc-tune/problem-description@1",
            "controller": self.run.kind().name(),
            "dimension": b.dim(),
            "lower": b.lo(),
            "upper": b.hi(),
            "encoding": self.run.encoding().describe(),
            "scenario": { "source": self.scenario.source, "digest": self.scenario.digest },
            "run_digest": self.run.digest(),
            "robust_variants": self.variants.as_ref().map(|v| v.len()),
            "diverged_cost": self.run.cost().diverged_cost,
        })
    }
}

/// The tuner as an ask/tell object: [`Session::ask`] hands out genomes, [`Session::tell`]
/// takes their costs, [`Session::finish`] writes the tuned controller document as
/// `sfc-tune tune` does.
pub struct Session {
    run: TuneRun,
    driver: Driver<Box<dyn Strategy>>,
}

impl Session {
    /// A new session of `run`, or the continuation of a checkpointed `resume` state (checked
    /// against the run).
    pub fn new(run: TuneRun, resume: Option<GaState>) -> Result<Session, TuneError> {
        let mut driver = Driver::new(run.strategy()?, run.termination().clone(), resume)?;
        if let Some(seed) = run.seed_genome() {
            driver.set_seeds(vec![seed])?;
        }
        Ok(Session { run, driver })
    }

    /// A session continuing the run of this kind held by a checkpoint file's text (as
    /// [`Session::checkpoint`] or `tune --checkpoint` wrote it); refuses another setup's.
    pub fn resume(run: TuneRun, checkpoint: &str, source: &str) -> Result<Session, TuneError> {
        let file = CheckpointFile::parse(checkpoint, source)?;
        let state =
            run.resume_state(&file, Path::new(source))?
                .ok_or_else(|| TuneError::Tuning {
                    source_name: source.to_string(),
                    field: "runs".into(),
                    message: format!("holds no {} run", run.kind().name()),
                })?;
        Session::new(run, Some(state))
    }

    /// The run.
    pub fn run(&self) -> &TuneRun {
        &self.run
    }

    /// The genomes that need a cost next, or `None` when the run has stopped.
    pub fn ask(&mut self) -> Result<Option<&[Vec<f64>]>, TuneError> {
        Ok(self.driver.ask()?)
    }

    /// The costs of the genomes the last ask handed out (index-aligned).
    pub fn tell(&mut self, costs: &[f64]) -> Result<Told, TuneError> {
        Ok(self.driver.tell(costs)?)
    }

    /// The state (`None` before the initial population's costs are told).
    pub fn state(&self) -> Option<&GaState> {
        self.driver.state()
    }

    /// Whether the run has stopped (the last ask handed out nothing).
    pub fn done(&self) -> bool {
        self.driver.reason().is_some()
    }

    /// The checkpoint file (format `sfc-tune/checkpoint@1`) holding this run's state, as
    /// `tune --checkpoint` writes it; `tune --resume` and [`Session::resume`] continue it.
    pub fn checkpoint(&self) -> Option<CheckpointFile> {
        let state = self.driver.state()?;
        let mut file = CheckpointFile::default();
        file.runs.insert(
            self.run.kind().name().to_string(),
            RunCheckpoint {
                digest: self.run.digest().to_string(),
                state: state.clone(),
            },
        );
        Some(file)
    }

    /// The result of a stopped run: the tuned controller with provenance (checked as `tune`
    /// checks it), its score and the outcome.
    pub fn finish(&self, scenario: &LoadedScenario) -> Result<TuneResult, TuneError> {
        let outcome = self.driver.outcome()?;
        self.run.finish_checked(scenario, outcome)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(kind: ControllerKind, generations: u64) -> (LoadedScenario, TuneRun) {
        let scenario = sfc_docs::load_scenario(None).unwrap();
        let tuning = LoadedTuning::default_doc();
        let o = Overrides {
            generations: Some(generations),
            population: Some(12),
            ..Overrides::default()
        };
        let r = TuneRun::new(&scenario, &tuning, kind, &o).unwrap();
        (scenario, r)
    }

    #[test]
    fn a_session_told_the_evaluators_costs_is_the_tuners_run() {
        for kind in [ControllerKind::Sfc, ControllerKind::Pd] {
            let (scenario, r) = run(kind, 3);
            let tuned = r.run(&scenario, None, None, None, Vec::new()).unwrap();
            let ev = Evaluator::new(r.clone(), sfc_docs::load_scenario(None).unwrap()).unwrap();
            let mut s = Session::new(r, None).unwrap();
            while let Some(g) = s.ask().unwrap() {
                let g = g.to_vec();
                let c = ev.costs(&g, None);
                s.tell(&c).unwrap();
            }
            let res = s.finish(&scenario).unwrap();
            assert_eq!(res.doc.to_json_pretty(), tuned.doc.to_json_pretty());
            assert_eq!(res.outcome.state, tuned.outcome.state);
        }
    }

    #[test]
    fn a_session_resumed_from_its_checkpoint_ends_where_the_whole_run_ends() {
        let (scenario, r) = run(ControllerKind::Pd, 4);
        let ev = Evaluator::new(r.clone(), sfc_docs::load_scenario(None).unwrap()).unwrap();
        let drive = |s: &mut Session, stop_after: Option<u64>| {
            while let Some(g) = s.ask().unwrap() {
                let g = g.to_vec();
                s.tell(&ev.costs(&g, None)).unwrap();
                if stop_after.is_some_and(|n| s.state().unwrap().generation >= n) {
                    break;
                }
            }
        };
        let mut whole = Session::new(r.clone(), None).unwrap();
        drive(&mut whole, None);
        let mut first = Session::new(r.clone(), None).unwrap();
        drive(&mut first, Some(2));
        let text = serde_json::to_string(&first.checkpoint().unwrap()).unwrap();
        let mut second = Session::resume(r, &text, "<bytes>").unwrap();
        drive(&mut second, None);
        assert_eq!(
            second.finish(&scenario).unwrap().doc.to_json_pretty(),
            whole.finish(&scenario).unwrap().doc.to_json_pretty()
        );
    }

    #[test]
    fn genomes_outside_the_bounds_or_of_another_length_are_named() {
        let (scenario, r) = run(ControllerKind::Pd, 1);
        let ev = Evaluator::new(r, scenario).unwrap();
        let b = ev.run().encoding().bounds().clone();
        assert!(ev.check_genome(b.lo()).is_ok());
        assert!(ev
            .check_genome(&b.lo()[1..])
            .unwrap_err()
            .contains("genes, the problem has"));
        let mut g = b.hi().to_vec();
        g[1] += 1.0;
        assert!(ev.check_genome(&g).unwrap_err().starts_with("gene 1 = "));
        g[1] = f64::NAN;
        assert!(ev.check_genome(&g).unwrap_err().contains("not finite"));
    }
}
