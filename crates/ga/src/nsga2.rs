//! NSGA-II as an ask/tell step over several objectives (Deb, Pratap, Agarwal and
//! Meyarivan, "A fast and elitist multiobjective genetic algorithm: NSGA-II", IEEE TEC 6(2),
//! 2002), with the GA's SBX and polynomial mutation ([`crate::operators`]) and bound repair,
//! plus a parallel driver ([`run_nsga2`]).
//!
//! One generation: N offspring from binary tournaments on (rank, then larger crowding
//! distance, then lower index), crossed with probability `crossover_probability`, both
//! children mutated and repaired ([`Nsga2Step::ask`]); parents and offspring (2N) sorted into
//! non-dominated fronts, whole fronts taken while they fit, the last one cut by decreasing
//! crowding distance (ties by index) ([`Nsga2Step::tell`], which takes one row of objective
//! values per offspring). Every random number is drawn in `ask` from the state's
//! `ChaCha8Rng`; the state serialises whole, so a resumed run equals an uninterrupted one.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::bounds::{BoundHandling, Bounds};
use crate::check::{at_most, invalid, within};
use crate::operators::{CrossoverConfig, MutationConfig, Variation, VariationSettings};
use crate::pareto::{crowding_distance, non_dominated_sort};
use crate::step::{finite_or_max, Pending};
use crate::GaError;

/// NSGA-II settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Nsga2Settings {
    /// Population size N (even, >= 4).
    pub population: usize,
    /// Probability that a selected pair is crossed, in [0, 1]; 0.9 (Deb et al.).
    pub crossover_probability: f64,
    /// Crossover operator; SBX with eta 20 (Deb et al.), gene probability 0.5.
    pub crossover: CrossoverConfig,
    /// Mutation operator; polynomial with eta 20, rate 1/n (Deb et al.).
    pub mutation: MutationConfig,
    /// Repair of genes outside the bounds.
    #[serde(default)]
    pub bound_handling: BoundHandling,
    /// Seed of the run's `ChaCha8Rng`.
    pub seed: u64,
}

impl VariationSettings for Nsga2Settings {
    fn variation_settings(&self) -> (&CrossoverConfig, &MutationConfig, BoundHandling, f64) {
        let p = self.crossover_probability;
        (&self.crossover, &self.mutation, self.bound_handling, p)
    }
}

impl Default for Nsga2Settings {
    fn default() -> Self {
        Nsga2Settings {
            population: 100,
            crossover_probability: 0.9,
            crossover: CrossoverConfig::sbx(20.0),
            mutation: MutationConfig::default(),
            bound_handling: BoundHandling::Reflect,
            seed: 1,
        }
    }
}

/// Everything needed to continue an NSGA-II run (checkpointed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Nsga2State {
    /// Generations done (0 after the initial population).
    pub generation: u64,
    /// Current population, N genomes.
    pub population: Vec<Vec<f64>>,
    /// Objective values of each member (one row each, m values).
    pub objectives: Vec<Vec<f64>>,
    /// Non-domination rank of each member (0 = first front).
    pub rank: Vec<usize>,
    /// Crowding distance of each member within its front; the ends of a front (infinite
    /// distance) hold [`f64::MAX`], so the state serialises to JSON.
    pub crowding: Vec<f64>,
    /// Objective evaluations (genomes evaluated) so far.
    pub evaluations: u64,
    /// The run's random number generator, mid-stream.
    #[schemars(schema_with = "crate::checkpoint::rng_schema")]
    pub rng: ChaCha8Rng,
}

impl Nsga2State {
    /// Indices of the current non-dominated members (rank 0), in index order.
    pub fn front(&self) -> Vec<usize> {
        (0..self.rank.len())
            .filter(|&i| self.rank[i] == 0)
            .collect()
    }
}

/// The NSGA-II generation step: operators, settings and one generation's buffers.
pub struct Nsga2Step {
    bounds: Bounds,
    settings: Nsga2Settings,
    objectives: usize,
    variation: Variation,
    rng: ChaCha8Rng,
    offspring: Vec<Vec<f64>>,
    pending: Pending,
}

impl Nsga2Step {
    /// A step for `objectives` (>= 1) objectives on `bounds`; errors name the field.
    pub fn new(
        bounds: Bounds,
        settings: Nsga2Settings,
        objectives: usize,
    ) -> Result<Nsga2Step, GaError> {
        let n = settings.population;
        check_population(n).map_err(|m| invalid("population", m))?;
        if n.saturating_mul(bounds.dim()) > crate::MAX_POPULATION_GENES {
            return Err(invalid(
                "population",
                format!(
                    "population x genome dimension must be at most {} (ga::MAX_POPULATION_GENES)",
                    crate::MAX_POPULATION_GENES
                ),
            ));
        }
        let p = settings.crossover_probability;
        within("crossover_probability", p, "[0, 1]")?;
        if objectives == 0 {
            return Err(invalid("objectives", "needs at least one objective"));
        }
        Ok(Nsga2Step {
            variation: settings.variation()?,
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
            offspring: vec![vec![0.0; bounds.dim()]; n],
            pending: Pending::Nothing,
            objectives,
            bounds,
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &Nsga2Settings {
        &self.settings
    }

    /// The initial population, N genomes uniform in the bounds; answer with
    /// [`Nsga2Step::tell_initial`].
    pub fn ask_initial(&mut self) -> &[Vec<f64>] {
        crate::step::initial_population(
            &mut self.rng,
            self.settings.seed,
            &mut self.offspring,
            &[],
            |rng, genomes| crate::step::sample_uniform(&self.bounds, rng, genomes),
        );
        self.pending = Pending::Initial;
        &self.offspring
    }

    fn check_rows(&self, rows: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, GaError> {
        let n = self.settings.population;
        if rows.len() != n {
            return Err(GaError::AskTell(format!(
                "{} rows of objectives for the {n} genomes handed out",
                rows.len()
            )));
        }
        if let Some(i) = rows.iter().position(|r| r.len() != self.objectives) {
            return Err(GaError::AskTell(format!(
                "row {i} has {} objective values, the run has {}",
                rows[i].len(),
                self.objectives
            )));
        }
        Ok(rows
            .iter()
            .map(|r| r.iter().map(|&v| finite_or_max(v)).collect())
            .collect())
    }

    /// The state of generation 0 from the objective rows of the initial population
    /// (non-finite values become [`f64::MAX`]).
    pub fn tell_initial(&mut self, objectives: &[Vec<f64>]) -> Result<Nsga2State, GaError> {
        if self.pending != Pending::Initial {
            return Err(GaError::AskTell(
                "tell_initial without a pending ask_initial".into(),
            ));
        }
        let objectives = self.check_rows(objectives)?;
        let population = self.offspring.clone();
        let n = population.len();
        let (rank, crowding) = rank_and_crowding(&objectives, &(0..n).collect::<Vec<_>>());
        let crowding = crowding.into_iter().map(finite_or_max).collect();
        self.pending = Pending::Nothing;
        Ok(Nsga2State {
            generation: 0,
            population,
            objectives,
            rank,
            crowding,
            evaluations: n as u64,
            rng: self.rng.clone(),
        })
    }

    fn better(state: &Nsga2State, a: usize, b: usize) -> usize {
        let (ra, rb) = (state.rank[a], state.rank[b]);
        if ra != rb {
            return if ra < rb { a } else { b };
        }
        let (ca, cb) = (state.crowding[a], state.crowding[b]);
        if ca != cb {
            return if ca > cb { a } else { b };
        }
        a.min(b)
    }

    /// N offspring of `state` (tournaments, SBX, mutation, repair); `state` is not changed.
    pub fn ask(&mut self, state: &Nsga2State) -> Result<&[Vec<f64>], GaError> {
        let n = self.settings.population;
        if state.population.len() != n || state.rank.len() != n || state.crowding.len() != n {
            return Err(GaError::StateMismatch(format!(
                "expected {n} members with ranks and crowding distances"
            )));
        }
        self.rng.clone_from(&state.rng);
        // A binary tournament per parent; N is even, so every pair has two children.
        self.variation.breed_pairs(
            &self.bounds,
            &state.population,
            &mut self.offspring,
            &mut [],
            &mut self.rng,
            |rng| {
                let a = rng.gen_range(0..n);
                let b = rng.gen_range(0..n);
                Self::better(state, a, b)
            },
        );
        self.pending = Pending::Generation(state.generation);
        Ok(&self.offspring)
    }

    /// Environmental selection of parents and the offspring of the last ask, with one row of
    /// objective values per offspring (index-aligned).
    pub fn tell(&mut self, state: &mut Nsga2State, objectives: &[Vec<f64>]) -> Result<(), GaError> {
        if self.pending != Pending::Generation(state.generation) {
            return Err(GaError::AskTell(
                "tell does not answer a pending ask on this state".into(),
            ));
        }
        let rows = self.check_rows(objectives)?;
        let n = self.settings.population;
        let mut all_g: Vec<Vec<f64>> = state.population.clone();
        all_g.extend(self.offspring.iter().cloned());
        let mut all_o: Vec<Vec<f64>> = state.objectives.clone();
        all_o.extend(rows);
        let mut chosen: Vec<usize> = Vec::with_capacity(n);
        let mut rank = Vec::with_capacity(n);
        let mut crowd = Vec::with_capacity(n);
        for (r, front) in non_dominated_sort(&all_o).into_iter().enumerate() {
            if chosen.len() == n {
                break;
            }
            let d = crowding_distance(&all_o, &front);
            if chosen.len() + front.len() <= n {
                chosen.extend(&front);
                rank.resize(rank.len() + front.len(), r);
                crowd.extend(d);
            } else {
                let mut idx: Vec<usize> = (0..front.len()).collect();
                idx.sort_by(|&a, &b| d[b].total_cmp(&d[a]).then(front[a].cmp(&front[b])));
                for &k in idx.iter().take(n - chosen.len()) {
                    chosen.push(front[k]);
                    rank.push(r);
                    crowd.push(d[k]);
                }
            }
        }
        state.population = chosen.iter().map(|&i| all_g[i].clone()).collect();
        state.objectives = chosen.iter().map(|&i| all_o[i].clone()).collect();
        state.rank = rank;
        state.crowding = crowd.into_iter().map(finite_or_max).collect();
        state.generation += 1;
        state.evaluations += n as u64;
        std::mem::swap(&mut state.rng, &mut self.rng);
        self.pending = Pending::Nothing;
        Ok(())
    }
}

/// Ranks and crowding distances of the members `idx` of `objectives`.
fn rank_and_crowding(objectives: &[Vec<f64>], idx: &[usize]) -> (Vec<usize>, Vec<f64>) {
    let sub: Vec<Vec<f64>> = idx.iter().map(|&i| objectives[i].clone()).collect();
    let mut rank = vec![0; sub.len()];
    let mut crowd = vec![0.0; sub.len()];
    for (r, front) in non_dominated_sort(&sub).into_iter().enumerate() {
        let d = crowding_distance(&sub, &front);
        for (k, &i) in front.iter().enumerate() {
            rank[i] = r;
            crowd[i] = d[k];
        }
    }
    (rank, crowd)
}

/// A problem with several objectives to minimise.
pub trait MultiProblem: Sync {
    /// Number of objectives m.
    fn objectives(&self) -> usize;
    /// The m objective values of `genome` into `out`; must be a pure function of the genome.
    fn evaluate(&self, genome: &[f64], out: &mut [f64]);
}

/// `Ok` if `n` can be NSGA-II's population N: even and in 4..=[`crate::MAX_POPULATION`];
/// otherwise the rule with the value, `must be even and in 4..=100000 (ga::MAX_POPULATION),
/// got 5` (the tuning document's `objectives.population` is checked with it too).
pub fn check_population(n: usize) -> Result<(), String> {
    if n < 4 || n % 2 == 1 || n > crate::MAX_POPULATION {
        return Err(format!(
            "must be even and in 4..={} (ga::MAX_POPULATION), got {n}",
            crate::MAX_POPULATION
        ));
    }
    Ok(())
}

/// Runs NSGA-II for `generations` generations on `problem` (continuing `resume` if given),
/// evaluating each batch in parallel on the current rayon pool (the result does not depend
/// on its thread count); `checkpoint` is called with the state after every generation.
pub fn run_nsga2<P: MultiProblem + ?Sized>(
    problem: &P,
    bounds: Bounds,
    settings: Nsga2Settings,
    generations: u64,
    resume: Option<Nsga2State>,
    mut checkpoint: impl FnMut(&Nsga2State),
) -> Result<Nsga2State, GaError> {
    at_most(
        "generations",
        generations,
        crate::MAX_GENERATIONS,
        "MAX_GENERATIONS",
    )?;
    let m = problem.objectives();
    let mut step = Nsga2Step::new(bounds, settings, m)?;
    let eval = |genomes: &[Vec<f64>]| -> Vec<Vec<f64>> {
        genomes
            .par_iter()
            .map(|g| {
                let mut o = vec![0.0; m];
                problem.evaluate(g, &mut o);
                o
            })
            .collect()
    };
    let mut state = match resume {
        Some(s) => s,
        None => {
            let rows = eval(step.ask_initial());
            step.tell_initial(&rows)?
        }
    };
    while state.generation < generations {
        let rows = eval(step.ask(&state)?);
        step.tell(&mut state, &rows)?;
        checkpoint(&state);
    }
    Ok(state)
}
