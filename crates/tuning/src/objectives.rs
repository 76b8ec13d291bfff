//! Multi-objective tuning (docs/tuning.md §8.17): the NSGA-II run of `tune --objectives`
//! ([`ParetoRun`]) over the named objectives of a tuning document's `objectives` section
//! ([`ObjectivesSpec`], in the documents crate): the search, its checkpoint, and the
//! non-dominated set (the external archive, or the final population's first front) as
//! controller documents with their objective values, a CSV, an SVG and the knee point; with
//! a `robust` section, the objective `robust` over its plant variants.

use std::fmt::Write as _;

use ga::pareto::{knee_point, non_dominated_sort, Archive};
use ga::{Nsga2Settings, Nsga2State, Nsga2Step};
use rayon::prelude::*;
use serde_json::{json, Value};
use sfc_docs::{ControllerDoc, LoadedScenario};

use crate::cost::{CostBreakdown, CostEval};
use crate::{score_on, verify, ControllerKind, TuneError, TuneRun};
pub use sfc_docs::tuning::objectives::{
    FrontSet, Objective, ObjectiveInputs, ObjectivesSpec, ParetoCheckpoint, ParetoRunState,
    OBJECTIVES, PARETO_CHECKPOINT_FORMAT,
};

/// One member of the non-dominated set written by `tune --objectives`.
#[derive(Clone, Debug)]
pub struct FrontMember {
    /// Its controller definition, with provenance (objective values, member number, knee).
    pub doc: ControllerDoc,
    /// Its objective values, in the order of the run's objectives.
    pub objectives: Vec<f64>,
    /// Its cost J and terms on the scenario.
    pub cost: CostBreakdown,
}

/// The result of a multi-objective run.
#[derive(Clone, Debug)]
pub struct ParetoResult {
    /// Controller kind.
    pub kind: ControllerKind,
    /// The objectives.
    pub names: Vec<Objective>,
    /// The distinct non-dominated members, sorted by the objectives (lexicographically).
    pub members: Vec<FrontMember>,
    /// Index into `members` of the knee point ([`ga::pareto::knee_point`]).
    pub knee: usize,
    /// The final NSGA-II state.
    pub state: Nsga2State,
    /// The final external archive.
    pub archive: Archive,
}

/// A multi-objective tuning run: a [`TuneRun`] (encoding, cost, scenario) searched by
/// NSGA-II over the objectives of an [`ObjectivesSpec`].
#[derive(Clone, Debug)]
pub struct ParetoRun {
    run: TuneRun,
    names: Vec<Objective>,
    settings: Nsga2Settings,
    generations: u64,
    front: FrontSet,
    digest: String,
}

impl ParetoRun {
    /// The multi-objective run of `spec` on the single-objective setup `run` (no joint focus,
    /// no `--initial`; a robust section only with the objective `robust`); NSGA-II takes
    /// `ga`'s operators and seed, the population of `spec` (else `ga.population`), and
    /// `generations` generations.
    pub fn new(
        run: TuneRun,
        spec: &ObjectivesSpec,
        generations: u64,
        source: &str,
    ) -> Result<ParetoRun, TuneError> {
        spec.validate(source, run.cost(), run.robust().is_some())?;
        let bad = |field: &str, message: &str| TuneError::Tuning {
            source_name: source.to_string(),
            field: field.to_string(),
            message: message.to_string(),
        };
        if run.joint().is_some() {
            return Err(bad(
                "objectives",
                "a multi-objective run tunes the whole arm: not with --joint",
            ));
        }
        if run.initial.is_some() {
            return Err(bad(
                "objectives",
                "a multi-objective run is not seeded: not with --initial",
            ));
        }
        let ga = run.settings();
        let settings = Nsga2Settings {
            population: spec.population.unwrap_or(ga.population),
            crossover_probability: ga.crossover_probability,
            crossover: ga.crossover.clone(),
            mutation: ga.mutation.clone(),
            bound_handling: ga.bound_handling,
            seed: ga.seed,
        };
        // The step validates the population (with ga.population as the default) and operators.
        Nsga2Step::new(
            run.encoding().bounds().clone(),
            settings.clone(),
            spec.names.len(),
        )
        .map_err(|e| match e {
            ga::GaError::InvalidSettings { field, message } => TuneError::Tuning {
                source_name: source.to_string(),
                field: if field == "population" && spec.population.is_none() {
                    "ga.population".into()
                } else {
                    format!("objectives.{field}")
                },
                message: format!("{message} (NSGA-II)"),
            },
            other => TuneError::Ga(other),
        })?;
        if generations > ga::MAX_GENERATIONS {
            return Err(bad(
                "termination.max_generations",
                &format!(
                    "must be at most {} (ga::MAX_GENERATIONS)",
                    ga::MAX_GENERATIONS
                ),
            ));
        }
        let digest = ga::checkpoint::sha256_hex(
            format!(
                "sfc-tune/pareto-run@1\nrun={}\nobjectives={}\nnsga2={}\n{}",
                run.digest(),
                spec.names
                    .iter()
                    .map(|o| o.name())
                    .collect::<Vec<_>>()
                    .join(","),
                serde_json::to_string(&settings).unwrap_or_default(),
                // The default front (the archive) adds nothing, so digests of runs before
                // the choice existed stay as they were.
                match spec.front {
                    FrontSet::Archive => String::new(),
                    f => format!("front={}\n", f.name()),
                }
            )
            .as_bytes(),
        );
        Ok(ParetoRun {
            run,
            names: spec.names.clone(),
            settings,
            generations,
            front: spec.front,
            digest,
        })
    }

    /// The number of NSGA-II generations for a kind's `termination` with population `n`:
    /// `max_generations`, lowered so that n (1 + generations) <= `max_evaluations` when that
    /// is given.
    pub fn generations_for(termination: &ga::Termination, n: usize) -> u64 {
        let mut g = termination.max_generations;
        if let Some(m) = termination.max_evaluations {
            let n = n.max(1) as u64;
            g = g.min(m.saturating_sub(n) / n);
        }
        g
    }

    /// The single-objective setup underneath.
    pub fn run(&self) -> &TuneRun {
        &self.run
    }

    /// The objectives.
    pub fn names(&self) -> &[Objective] {
        &self.names
    }

    /// NSGA-II's settings.
    pub fn settings(&self) -> &Nsga2Settings {
        &self.settings
    }

    /// Generations to run.
    pub fn generations(&self) -> u64 {
        self.generations
    }

    /// Which designs make the written front.
    pub fn front(&self) -> FrontSet {
        self.front
    }

    /// The setup digest: the single-objective run's, the objectives, NSGA-II's settings and
    /// a non-default front set (not the budget, so a finished run can be resumed with more
    /// generations).
    pub fn digest(&self) -> &str {
        &self.digest
    }

    /// The plant variants of the run's robust section on `scenario` (`None` without one).
    pub fn variants(
        &self,
        scenario: &LoadedScenario,
    ) -> Result<Option<Vec<LoadedScenario>>, TuneError> {
        self.run
            .robust()
            .map(|r| self.run.variants(scenario, r))
            .transpose()
    }

    /// The objective rows of `genomes` on `scenario` (and, for `robust`, on the plant
    /// `variants` of [`ParetoRun::variants`]), evaluated on the current rayon pool in index
    /// order (the result does not depend on its thread count): in lockstep chunks where the
    /// plan has a lockstep simulator, else one simulation per genome; the cost terms as
    /// `score` computes them either way (bitwise those of `sfc-tune evaluate --metrics`), and
    /// `robust` the section's aggregate of each variant's J (`total`).
    pub fn objective_rows(
        &self,
        scenario: &LoadedScenario,
        variants: Option<&[LoadedScenario]>,
        genomes: &[Vec<f64>],
    ) -> Vec<Vec<f64>> {
        let cost = self.run.cost();
        let nominal = if self.names.iter().any(|&o| o != Objective::Robust) {
            self.breakdowns(scenario, genomes)
        } else {
            vec![cost.diverged(); genomes.len()]
        };
        let robust: Vec<Option<f64>> = match (self.run.robust(), variants) {
            (Some(r), Some(vs)) if self.names.contains(&Objective::Robust) => {
                let per: Vec<Vec<CostBreakdown>> =
                    vs.iter().map(|v| self.breakdowns(v, genomes)).collect();
                let mut scratch = Vec::new();
                (0..genomes.len())
                    .map(|g| {
                        let totals: Vec<f64> = per
                            .iter()
                            .map(|bs| {
                                Objective::Total.of(&bs[g], &ObjectiveInputs::default(), cost)
                            })
                            .collect();
                        Some(r.aggregate.of(&totals, &mut scratch))
                    })
                    .collect()
            }
            _ => vec![None; genomes.len()],
        };
        let gains: Vec<Option<(f64, f64)>> = if self.names.iter().any(|o| o.is_gain()) {
            genomes
                .par_iter()
                .map(|g| gain_sums(&self.run.body(g)))
                .collect()
        } else {
            vec![None; genomes.len()]
        };
        nominal
            .iter()
            .zip(robust)
            .zip(gains)
            .map(|((b, robust), gains)| {
                let x = ObjectiveInputs { robust, gains };
                self.names.iter().map(|o| o.of(b, &x, cost)).collect()
            })
            .collect()
    }

    /// The cost terms of `genomes` on `scenario`, index-aligned: in lockstep chunks where the
    /// plan has a lockstep simulator, else one simulation per genome.
    fn breakdowns(&self, scenario: &LoadedScenario, genomes: &[Vec<f64>]) -> Vec<CostBreakdown> {
        let batched = sfc_docs::with_plan!(&scenario.plan, |p| crate::breakdowns_on(
            p, &self.run, genomes
        ));
        batched.unwrap_or_else(|| {
            genomes
                .par_iter()
                .map(|g| self.breakdown(scenario, g))
                .collect()
        })
    }

    /// The cost terms of `genome` on `scenario`.
    fn breakdown(&self, scenario: &LoadedScenario, genome: &[f64]) -> CostBreakdown {
        let doc = ControllerDoc {
            name: None,
            description: None,
            body: self.run.body(genome),
            provenance: None,
        };
        let cost = self.run.cost();
        sfc_docs::with_plan!(&scenario.plan, |p| score_on(p, cost, &doc))
            .map_or_else(|_| cost.diverged(), |s| s.cost)
    }

    /// Checks a checkpointed state against this run: population size, genes within the
    /// bounds, one row of objectives per member, counters.
    pub fn check_state(&self, s: &Nsga2State) -> Result<(), (String, String)> {
        let n = self.settings.population;
        let m = self.names.len();
        let bounds = self.run.encoding().bounds();
        if s.population.len() != n {
            return Err((
                "population".into(),
                format!(
                    "has {} members, the run's population is {n}",
                    s.population.len()
                ),
            ));
        }
        if let Some(i) = s.population.iter().position(|g| !bounds.contains(g)) {
            return Err((
                format!("population[{i}]"),
                "is not a genome within the run's bounds".into(),
            ));
        }
        for (field, len) in [
            ("objectives", s.objectives.len()),
            ("rank", s.rank.len()),
            ("crowding", s.crowding.len()),
        ] {
            if len != n {
                return Err((field.into(), format!("has {len} entries, expected {n}")));
            }
        }
        if let Some(i) = s.objectives.iter().position(|r| r.len() != m) {
            return Err((
                format!("objectives[{i}]"),
                format!("must hold {m} values, one per objective"),
            ));
        }
        if s.evaluations != (s.generation + 1) * n as u64 {
            return Err((
                "evaluations".into(),
                format!(
                    "must be population x (generation + 1) = {}, got {}",
                    (s.generation + 1) * n as u64,
                    s.evaluations
                ),
            ));
        }
        Ok(())
    }

    /// Checks a checkpointed archive against this run: present when the front is the
    /// archive, and a valid archive of the run's objectives ([`Archive::check`]).
    pub fn check_archive(&self, a: Option<&Archive>) -> Result<(), (String, String)> {
        match a {
            None if self.front == FrontSet::Archive => Err((
                "archive".into(),
                "is missing (the checkpoint was written before sfc-tune kept an archive of the run): a run whose front is the archive cannot continue it; start the run again".into(),
            )),
            None => Ok(()),
            Some(a) => {
                a.check(self.names.len())
                    .map_err(|(f, m)| (format!("archive.{f}"), m))?;
                let bounds = self.run.encoding().bounds();
                match a.genomes.iter().position(|g| !bounds.contains(g)) {
                    Some(i) => Err((
                        format!("archive.genomes[{i}]"),
                        "is not a genome within the run's bounds".into(),
                    )),
                    None => Ok(()),
                }
            }
        }
    }

    /// Runs NSGA-II (continuing `resume`, a state and its archive, if given) on `pool` (else
    /// the current rayon pool); `checkpoint(state, archive)` is called every `every`
    /// generations and after the last, `progress(state, archive)` after every generation.
    /// The result does not depend on the pool's thread count. Every member of the front is
    /// checked as `sfc-tune check` checks it ([`TuneError::Unverified`] names the member if
    /// one fails).
    pub fn execute(
        &self,
        scenario: &LoadedScenario,
        pool: Option<&rayon::ThreadPool>,
        resume: Option<(Nsga2State, Option<Archive>)>,
        every: u64,
        mut checkpoint: impl FnMut(&Nsga2State, &Archive) -> Result<(), TuneError>,
        mut progress: impl FnMut(&Nsga2State, &Archive),
    ) -> Result<ParetoResult, TuneError> {
        let variants = self.variants(scenario)?;
        let eval = |genomes: &[Vec<f64>]| {
            let rows = || self.objective_rows(scenario, variants.as_deref(), genomes);
            match pool {
                Some(p) => p.install(rows),
                None => rows(),
            }
        };
        let mut step = Nsga2Step::new(
            self.run.encoding().bounds().clone(),
            self.settings.clone(),
            self.names.len(),
        )?;
        let (mut state, mut archive) = match resume {
            Some((s, a)) => {
                let a = a.unwrap_or_else(|| Archive::of(&s.population, &s.objectives));
                (s, a)
            }
            None => {
                let genomes = step.ask_initial().to_vec();
                let rows = eval(&genomes);
                (step.tell_initial(&rows)?, Archive::of(&genomes, &rows))
            }
        };
        progress(&state, &archive);
        let mut saved = None;
        while state.generation < self.generations {
            let genomes = step.ask(&state)?.to_vec();
            let rows = eval(&genomes);
            step.tell(&mut state, &rows)?;
            archive.offer_all(&genomes, &rows);
            progress(&state, &archive);
            if state.generation % every.max(1) == 0 {
                checkpoint(&state, &archive)?;
                saved = Some(state.generation);
            }
        }
        if saved != Some(state.generation) {
            checkpoint(&state, &archive)?;
        }
        match pool {
            Some(p) => p.install(|| self.finish(scenario, state, archive)),
            None => self.finish(scenario, state, archive),
        }
    }

    /// The front (of the archive, or of `state`'s population) as controller documents,
    /// sorted, with the knee.
    fn finish(
        &self,
        scenario: &LoadedScenario,
        state: Nsga2State,
        archive: Archive,
    ) -> Result<ParetoResult, TuneError> {
        let (genomes, objectives) = match self.front {
            FrontSet::Archive => (&archive.genomes, &archive.objectives),
            FrontSet::Population => (&state.population, &state.objectives),
        };
        // The distinct rank-0 objective rows (the lowest index of each; the whole archive),
        // sorted by the objectives, then by index.
        let mut idx: Vec<usize> = Vec::new();
        let fronts = non_dominated_sort(objectives);
        for &i in fronts.first().map_or(&[][..], |f| &f[..]) {
            if !idx.iter().any(|&k| objectives[k] == objectives[i]) {
                idx.push(i);
            }
        }
        idx.sort_by(|&a, &b| {
            let (oa, ob) = (&objectives[a], &objectives[b]);
            oa.iter()
                .zip(ob)
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(a.cmp(&b))
        });
        let rows: Vec<Vec<f64>> = idx.iter().map(|&i| objectives[i].clone()).collect();
        let knee = knee_point(&rows).unwrap_or(0);
        let kind_label = match self.run.kind() {
            ControllerKind::Sfc => "SFC+ff",
            ControllerKind::Pd => "PD+ff",
        };
        let total = idx.len();
        // Each member is checked and scored on its own (in parallel: an archive front can
        // hold hundreds); the first failure in member order is the one reported.
        let member = |(k, &i): (usize, &usize)| -> Result<FrontMember, TuneError> {
            let genome = &genomes[i];
            let mut doc = ControllerDoc {
                name: Some(format!(
                    "{kind_label} Pareto member {k:03} of {total} (seed {}, NSGA-II over {}){}",
                    self.settings.seed,
                    self.names
                        .iter()
                        .map(|o| o.name())
                        .collect::<Vec<_>>()
                        .join(", "),
                    if k == knee { ", the knee" } else { "" }
                )),
                description: None,
                body: self.run.body(genome),
                provenance: None,
            };
            verify(&doc).map_err(|e| match e {
                TuneError::Unverified { joint, message } => TuneError::Unverified {
                    joint,
                    message: format!("Pareto member {k:03}: {message}"),
                },
                other => other,
            })?;
            let score = crate::score_doc(scenario, self.run.cost(), &doc).unwrap_or_else(|_| {
                crate::Score {
                    cost: self.run.cost().diverged(),
                    metrics: None,
                    error: None,
                }
            });
            let gains = crate::doc_gains(&doc);
            doc.provenance =
                Some(self.provenance(&state, k, total, k == knee, &rows[k], &score, gains));
            Ok(FrontMember {
                doc,
                objectives: rows[k].clone(),
                cost: score.cost,
            })
        };
        let members = idx
            .par_iter()
            .enumerate()
            .map(member)
            .collect::<Vec<_>>()
            .into_iter()
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ParetoResult {
            kind: self.run.kind(),
            names: self.names.clone(),
            members,
            knee,
            state,
            archive,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn provenance(
        &self,
        state: &Nsga2State,
        member: usize,
        total: usize,
        knee: bool,
        values: &[f64],
        score: &crate::Score,
        gains: Option<(Vec<f64>, Vec<f64>)>,
    ) -> Value {
        let r = &self.run;
        let objectives: serde_json::Map<String, Value> = self
            .names
            .iter()
            .zip(values)
            .map(|(o, v)| (o.name().to_string(), json!(v)))
            .collect();
        json!({
            "tool": "sfc-tune",
            "version": env!("CARGO_PKG_VERSION"),
            "command": "tune",
            "controller": r.kind().name(),
            "seed": self.settings.seed,
            "algorithm": { "name": "nsga2", "settings": self.settings },
            "generations": state.generation,
            "evaluations": state.evaluations,
            "scenario": { "source": r.scenario_source, "digest": r.scenario_digest },
            "tuning": { "source": r.tuning_source, "digest": r.tuning_digest },
            "run_digest": self.digest,
            "pareto": {
                "objectives": objectives,
                "member": member,
                "front_size": total,
                "front": self.front.name(),
                "knee": knee,
            },
            "robust": r.robust().map(|rs| json!({
                "variants": rs.variants,
                "seed": rs.seed,
                "include_nominal": rs.include_nominal,
                "aggregate": rs.aggregate,
            })),
            "cost": score.cost.total,
            "cost_terms": score.cost,
            "metrics": score.metrics.clone().unwrap_or_default(),
            "gains": gains.map(|(kp, kv)| json!({
                "kind": match r.kind() {
                    ControllerKind::Sfc => "local gains of the SFCs at the origin",
                    ControllerKind::Pd => "PD gains",
                },
                "kp_nm_rad": kp,
                "kv_nm_s_rad": kv,
            })),
        })
    }
}

/// (sum_i Kp_i, sum_i Kv_i) of a controller body ([`crate::body_gains`]: the PD gains, or the
/// SFCs' local gains at the origin), N m/rad and N m s/rad; `None` for an invalid SFC.
pub fn gain_sums(body: &sfc_docs::ControllerBody) -> Option<(f64, f64)> {
    crate::body_gains(body).map(|(kp, kv)| (kp.iter().sum(), kv.iter().sum()))
}

/// The objective `robust` of a controller document: the aggregate of `robust` over the J
/// (`total`, under `cost`) of `doc` on each plant variant (the variants of
/// [`ParetoRun::variants`] for the same scenario and section), as a multi-objective run
/// computes it for its members.
pub fn robust_objective(
    variants: &[LoadedScenario],
    cost: &sfc_docs::CostSpec,
    robust: &sfc_docs::RobustSpec,
    doc: &ControllerDoc,
) -> f64 {
    let totals: Vec<f64> = variants
        .par_iter()
        .map(|v| {
            let b = crate::score_doc(v, cost, doc).map_or_else(|_| cost.diverged(), |s| s.cost);
            Objective::Total.of(&b, &ObjectiveInputs::default(), cost)
        })
        .collect();
    robust.aggregate.of(&totals, &mut Vec::new())
}

impl ParetoResult {
    /// The file of member `k` inside the output directory, `front/<stem>-NNN.json`.
    pub fn member_file(&self, k: usize) -> String {
        format!("front/{}-{k:03}.json", stem(self.kind))
    }

    /// The front as CSV: `member,file,<objectives...>,cost,knee` (values in shortest
    /// round-trip form, so the bytes are deterministic).
    pub fn csv(&self) -> String {
        let mut s = String::from("member,file,");
        for o in &self.names {
            let _ = write!(s, "{},", o.name());
        }
        s.push_str("cost,knee\n");
        for (k, m) in self.members.iter().enumerate() {
            let _ = write!(s, "{k},{},", self.member_file(k));
            for v in &m.objectives {
                let _ = write!(s, "{v},");
            }
            let _ = writeln!(s, "{},{}", m.cost.total, u8::from(k == self.knee));
        }
        s
    }
}

/// The file stem of a kind's controller documents.
pub fn stem(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Sfc => "sfc-ff",
        ControllerKind::Pd => "pd-ff",
    }
}

/// A front CSV written by `tune --objectives` ([`ParetoResult::csv`]), as read back.
#[derive(Clone, Debug, PartialEq)]
pub struct FrontCsv {
    /// The objectives, in the file's column order.
    pub names: Vec<Objective>,
    /// Per member: its file and its objective values.
    pub members: Vec<(String, Vec<f64>)>,
    /// The member marked as the knee, if any.
    pub knee: Option<usize>,
}

/// Reads a front CSV written by `tune --objectives` ([`ParetoResult::csv`]): the objective
/// names and, per member, its file, objective values and knee mark (errors name the line).
pub fn parse_front_csv(text: &str) -> Result<FrontCsv, String> {
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().ok_or("empty file")?.split(',').collect();
    if head.len() < 5
        || head[0] != "member"
        || head[1] != "file"
        || head[head.len() - 2..] != ["cost", "knee"]
    {
        return Err("line 1: expected the header member,file,<objectives...>,cost,knee".into());
    }
    let names = head[2..head.len() - 2]
        .iter()
        .map(|n| Objective::parse(n).ok_or(format!("line 1: unknown objective \"{n}\"")))
        .collect::<Result<Vec<_>, _>>()?;
    let mut members = Vec::new();
    let mut knee = None;
    for (i, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        if f.len() != head.len() {
            return Err(format!(
                "line {}: {} fields, the header has {}",
                i + 2,
                f.len(),
                head.len()
            ));
        }
        let v = f[2..2 + names.len()]
            .iter()
            .map(|x| {
                x.parse::<f64>()
                    .map_err(|_| format!("line {}: \"{x}\" is not a number", i + 2))
            })
            .collect::<Result<Vec<_>, _>>()?;
        match f[f.len() - 1] {
            "0" => {}
            "1" if knee.is_none() => knee = Some(members.len()),
            "1" => return Err(format!("line {}: a second knee", i + 2)),
            k => return Err(format!("line {}: knee must be 0 or 1, got \"{k}\"", i + 2)),
        }
        members.push((f[1].to_string(), v));
    }
    if members.is_empty() {
        return Err("no members".into());
    }
    Ok(FrontCsv {
        names,
        members,
        knee,
    })
}
