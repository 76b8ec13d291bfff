//! The GA's generation step as ask/tell (after argmin's `Solver::next_iter`, split in two so
//! that fitness can come from anywhere): [`GaStep::ask`] breeds the next generation's new
//! individuals from a [`GaState`] and hands out their genomes, [`GaStep::tell`] takes their
//! costs and advances the state. The step never sees a problem; [`crate::Executor`] is one
//! driver (ask, evaluate in parallel, tell, observers, checkpoints, termination), another
//! optimiser, process or machine can be another.
//!
//! One generation: sort by (cost, index); copy the `elitism` best unchanged; fill the rest by
//! tournament-selecting two parents, crossing them with probability `crossover_probability`,
//! mutating both children and repairing them into the bounds (that is [`GaStep::ask`]); take
//! the new individuals' costs and replace the population ([`GaStep::tell`]). Every random
//! number is drawn in `ask`, on the calling thread, from the state's one `ChaCha8Rng`, so a
//! seeded run is byte-identical whoever computes the costs and on how many threads. Buffers
//! are allocated once per step; only [`GaState::history`] grows (one [`GenerationStats`] per
//! generation).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::bounds::{BoundHandling, Bounds};
use crate::check::{at_most, genes_within, invalid};
use crate::cmaes::CmaesSettings;
use crate::de::{DeSettings, ShadeSettings};
use crate::operators::{
    Crossover, CrossoverConfig, Mutation, MutationConfig, Selection, SelectionConfig, Variation,
    VariationSettings,
};
use crate::strategy::{Algorithm, StrategyState};
use crate::GaError;

/// Settings that shape the search (all enter the checkpoint digest).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GaSettings {
    /// Population size (>= 2).
    pub population: usize,
    /// Number of best individuals copied unchanged into the next generation (< population).
    pub elitism: usize,
    /// Probability that a selected pair is crossed (else copied), in [0, 1].
    pub crossover_probability: f64,
    /// Parent selection.
    pub selection: SelectionConfig,
    /// Crossover operator.
    pub crossover: CrossoverConfig,
    /// Mutation operator.
    pub mutation: MutationConfig,
    /// Repair of genes outside the bounds.
    #[serde(default)]
    pub bound_handling: BoundHandling,
    /// Seed of the run's `ChaCha8Rng`.
    pub seed: u64,
    /// The search strategy ([`crate::strategy::Algorithm`]); absent: the GA, configured by
    /// the fields above. The other strategies use `seed` and, unless their own section sets
    /// it, `population`.
    #[serde(default, skip_serializing_if = "Algorithm::is_ga")]
    pub algorithm: Algorithm,
    /// Settings of `"algorithm": "de"` (absent: the defaults of [`DeSettings`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub de: Option<DeSettings>,
    /// Settings of `"algorithm": "shade"` (absent: the defaults of [`ShadeSettings`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shade: Option<ShadeSettings>,
    /// Settings of `"algorithm": "cmaes"` (absent: the defaults of [`CmaesSettings`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cmaes: Option<CmaesSettings>,
}

impl VariationSettings for GaSettings {
    fn variation_settings(&self) -> (&CrossoverConfig, &MutationConfig, BoundHandling, f64) {
        let p = self.crossover_probability;
        (&self.crossover, &self.mutation, self.bound_handling, p)
    }
}

impl Default for GaSettings {
    /// Population 48, 2 elites, SBX (eta 15, p 0.9), polynomial mutation (eta 20, 1/dim),
    /// 2-tournament, reflection at the bounds, seed 1.
    fn default() -> Self {
        GaSettings {
            population: 48,
            elitism: 2,
            crossover_probability: 0.9,
            selection: SelectionConfig::Tournament { size: 2 },
            crossover: CrossoverConfig::sbx(15.0),
            mutation: MutationConfig::default(),
            bound_handling: BoundHandling::Reflect,
            seed: 1,
            algorithm: Algorithm::Ga,
            de: None,
            shade: None,
            cmaes: None,
        }
    }
}

impl GaSettings {
    /// Checks the plain numeric settings, and the sections of the other strategies that are
    /// present; errors name the field (`de.f`, `cmaes.sigma0`, ...).
    pub fn validate(&self) -> Result<(), GaError> {
        if self.population < 2 {
            return Err(invalid("population", "must be at least 2"));
        }
        at_most(
            "population",
            self.population as u64,
            crate::MAX_POPULATION as u64,
            "MAX_POPULATION",
        )?;
        if self.elitism >= self.population {
            return Err(invalid("elitism", "must be smaller than the population"));
        }
        if !(self.crossover_probability.is_finite()
            && (0.0..=1.0).contains(&self.crossover_probability))
        {
            return Err(invalid("crossover_probability", "must be in [0, 1]"));
        }
        if let Some(d) = &self.de {
            d.validate(self.population)?;
        }
        if let Some(d) = &self.shade {
            d.validate(self.population)?;
        }
        if let Some(c) = &self.cmaes {
            c.validate()?;
        }
        Ok(())
    }
}

/// Cost statistics of one generation's population.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GenerationStats {
    /// Generation number (0 = initial population).
    pub generation: u64,
    /// Lowest cost.
    pub best: f64,
    /// Mean cost.
    pub mean: f64,
    /// Median cost (mean of the two middle values for an even population).
    pub median: f64,
    /// Cost evaluations so far, including this generation.
    pub evaluations: u64,
}

/// Everything needed to continue a run (checkpointed), never the problem.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GaState {
    /// Generations done (0 after the initial population).
    pub generation: u64,
    /// Current population, `population` genomes.
    pub population: Vec<Vec<f64>>,
    /// Cost of each individual, index-aligned with `population`.
    pub costs: Vec<f64>,
    /// Best genome seen.
    pub best_genome: Vec<f64>,
    /// Its cost.
    pub best_cost: f64,
    /// Consecutive generations without a strictly lower best cost.
    pub stall: u64,
    /// Cost evaluations done.
    pub evaluations: u64,
    /// The run's random number generator, mid-stream.
    #[schemars(schema_with = "crate::checkpoint::rng_schema")]
    pub rng: ChaCha8Rng,
    /// One entry per generation, 0..=generation.
    pub history: Vec<GenerationStats>,
    /// What only the run's strategy keeps (a DE archive, CMA-ES's distribution); absent for
    /// the GA, whose checkpoints therefore keep their format.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strategy: Option<StrategyState>,
}

impl GaState {
    /// Whether `self` fits a run with this population size and genome dimension.
    pub fn check_shape(&self, population: usize, dim: usize) -> Result<(), GaError> {
        let ok = self.population.len() == population
            && self.costs.len() == population
            && self.population.iter().all(|g| g.len() == dim)
            && self.best_genome.len() == dim
            && self.history.len() as u64 == self.generation + 1;
        if ok {
            Ok(())
        } else {
            Err(GaError::StateMismatch(format!(
                "expected {population} genomes of {dim} genes and one history row per generation"
            )))
        }
    }
}

/// Checks a state (e.g. read from a checkpoint) against the run it claims to continue, the
/// run of `settings` on `bounds`: population and genome sizes, every gene finite and within
/// its bounds, the best cost no higher than the population's, the generation within
/// [`crate::MAX_GENERATIONS`], one history row per generation, and the evaluation counters
/// that a run of this population and elitism reaches at each generation. The error is
/// `(field, rule)` with the field's path inside the state (`population[3][1]`).
pub fn check_state(
    state: &GaState,
    settings: &GaSettings,
    bounds: &Bounds,
) -> Result<(), (String, String)> {
    let (n, e) = (settings.population, settings.elitism);
    let fail = |field: String, rule: String| Err((field, rule));
    if state.strategy.is_some() {
        return fail(
            "strategy".into(),
            "holds the state of another search strategy; a GA run has none".into(),
        );
    }
    crate::strategy::check_population_len(state, n)?;
    crate::strategy::check_members(state, bounds)?;
    crate::strategy::check_costs_len(state)?;
    crate::strategy::check_genes("best_genome", &state.best_genome, bounds)?;
    crate::strategy::check_best_cost(state)?;
    crate::strategy::check_counters(state)?;
    let g = state.generation;
    // A run evaluates the initial population, then population - elitism per generation.
    let evaluations_at = |k: u64| (k as u128) * ((n - e) as u128) + n as u128;
    for (k, h) in state.history.iter().enumerate() {
        if h.generation != k as u64 {
            return fail(
                format!("history[{k}].generation"),
                format!("must be {k}, got {}", h.generation),
            );
        }
        if h.evaluations as u128 != evaluations_at(k as u64) {
            return fail(
                format!("history[{k}].evaluations"),
                format!(
                    "must be {} (population {n}, elitism {e}), got {}",
                    evaluations_at(k as u64),
                    h.evaluations
                ),
            );
        }
    }
    if state.evaluations as u128 != evaluations_at(g) {
        return fail(
            "evaluations".into(),
            format!(
                "must be {} after generation {g} (population {n}, elitism {e}), got {}",
                evaluations_at(g),
                state.evaluations
            ),
        );
    }
    Ok(())
}

/// What a step has handed out and waits for costs of (every strategy's protocol state).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Pending {
    /// Nothing: the next call is an ask.
    Nothing,
    /// The initial population ([`GaStep::ask_initial`]).
    Initial,
    /// The new individuals bred from the state after this many generations.
    Generation(u64),
}

/// The generation step of the GA: operators, settings and the buffers of one generation, no
/// problem and no loop.
///
/// Protocol: [`GaStep::ask_initial`] then [`GaStep::tell_initial`] create the state of
/// generation 0; then, per generation, [`GaStep::ask`] then [`GaStep::tell`]. `ask` does not
/// change the state (it breeds from a copy of the state's RNG, which `tell` commits), so the
/// state stays a consistent checkpoint while costs are being computed, and asking again
/// before telling hands out the same genomes. A `tell` that does not answer the pending ask
/// is refused with [`GaError::AskTell`].
///
/// ```
/// use ga::{Bounds, GaSettings, GaStep};
///
/// let bounds = Bounds::new(vec![-1.0; 2], vec![1.0; 2]).unwrap();
/// let mut step = GaStep::new(bounds, GaSettings::default()).unwrap();
/// let sphere = |g: &[f64]| g.iter().map(|x| x * x).sum::<f64>();
/// let costs: Vec<f64> = step.ask_initial().iter().map(|g| sphere(g)).collect();
/// let mut state = step.tell_initial(&costs).unwrap();
/// for _ in 0..10 {
///     let costs: Vec<f64> = step.ask(&state).unwrap().iter().map(|g| sphere(g)).collect();
///     step.tell(&mut state, &costs).unwrap();
/// }
/// assert_eq!(state.generation, 10);
/// ```
pub struct GaStep {
    bounds: Bounds,
    settings: GaSettings,
    selection: Box<dyn Selection>,
    variation: Variation,
    /// The population being built: elites, then the individuals handed out by `ask`.
    next: Vec<Vec<f64>>,
    /// Their costs (the elites' copied in `ask`, the others' written by `tell`).
    next_costs: Vec<f64>,
    /// Population indices sorted by (cost, index).
    order: Vec<usize>,
    /// Second child of the last pair when the number of new individuals is odd.
    scratch: Vec<f64>,
    /// Sorted costs, for the statistics.
    sorted: Vec<f64>,
    /// The RNG as the pending ask left it; `tell` moves it into the state.
    rng: ChaCha8Rng,
    pending: Pending,
    /// Genomes that replace the first members of the initial population ([`GaStep::with_seeds`]).
    seeds: Vec<Vec<f64>>,
}

impl std::fmt::Debug for GaStep {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GaStep")
            .field("describe", &self.describe())
            .field("pending", &self.pending)
            .finish_non_exhaustive()
    }
}

impl GaStep {
    /// Validates the settings and builds the configured operators.
    pub fn new(bounds: Bounds, settings: GaSettings) -> Result<GaStep, GaError> {
        settings.validate()?;
        let n = settings.population;
        let dim = bounds.dim();
        genes_within("population", n, dim)?;
        Ok(GaStep {
            selection: settings.selection.build()?,
            variation: settings.variation()?,
            next: vec![vec![0.0; dim]; n],
            next_costs: vec![0.0; n],
            order: (0..n).collect(),
            scratch: vec![0.0; dim],
            sorted: vec![0.0; n],
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
            pending: Pending::Nothing,
            seeds: Vec::new(),
            bounds,
            settings,
        })
    }

    /// Puts `seeds` (e.g. a known design) into the initial population: they replace its first
    /// members, the others are drawn as without seeds (the same draws). Each seed must have the
    /// bounds' dimension and lie within them; at most `population` seeds. With elitism >= 1
    /// the best cost of a run can then never be worse than the best seed's.
    pub fn with_seeds(mut self, seeds: Vec<Vec<f64>>) -> Result<Self, GaError> {
        self.set_seeds(seeds)?;
        Ok(self)
    }

    /// [`GaStep::with_seeds`] in place.
    pub fn set_seeds(&mut self, seeds: Vec<Vec<f64>>) -> Result<(), GaError> {
        crate::strategy::check_seeds(&seeds, self.settings.population, &self.bounds)?;
        self.seeds = seeds;
        Ok(())
    }

    /// Replaces the selection operator (e.g. a user-defined one).
    pub fn with_selection(mut self, s: Box<dyn Selection>) -> Self {
        self.selection = s;
        self
    }

    /// The genomes that seed the initial population.
    pub fn seeds(&self) -> &[Vec<f64>] {
        &self.seeds
    }

    /// Replaces the crossover operator.
    pub fn with_crossover(mut self, c: Box<dyn Crossover>) -> Self {
        self.variation.crossover = c;
        self
    }

    /// Replaces the mutation operator.
    pub fn with_mutation(mut self, m: Box<dyn Mutation>) -> Self {
        self.variation.mutation = m;
        self
    }

    /// The bounds of the genomes.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// The settings.
    pub fn settings(&self) -> &GaSettings {
        &self.settings
    }

    /// How many genomes [`GaStep::ask`] hands out per generation (population - elitism).
    pub fn batch_len(&self) -> usize {
        self.settings.population - self.settings.elitism
    }

    /// A description of the operators and settings, stable across runs (for digests and
    /// provenance).
    pub fn describe(&self) -> String {
        format!(
            "population={};elitism={};crossover_probability={:?};selection={};crossover={};mutation={};bounds={:?};{}",
            self.settings.population,
            self.settings.elitism,
            self.settings.crossover_probability,
            self.selection.name(),
            self.variation.crossover.name(),
            self.variation.mutation.name(),
            self.settings.bound_handling,
            describe_run(self.settings.seed, &self.bounds),
        )
    }

    /// The initial population, `population` genomes drawn uniformly in the bounds from a
    /// `ChaCha8Rng` seeded with the settings' seed; answer with [`GaStep::tell_initial`].
    pub fn ask_initial(&mut self) -> &[Vec<f64>] {
        initial_population(
            &mut self.rng,
            self.settings.seed,
            &mut self.next,
            &self.seeds,
            |rng, genomes| sample_uniform(&self.bounds, rng, genomes),
        );
        self.pending = Pending::Initial;
        &self.next
    }

    /// The state of generation 0 from the costs of the genomes [`GaStep::ask_initial`]
    /// handed out (index-aligned); non-finite costs become [`f64::MAX`].
    pub fn tell_initial(&mut self, costs: &[f64]) -> Result<GaState, GaError> {
        self.pending
            .check_initial(costs.len(), self.settings.population)?;
        let state = initial_state(self.next.clone(), costs, &mut self.sorted, &self.rng);
        self.pending = Pending::Nothing;
        Ok(state)
    }

    /// Breeds the next generation from `state` and hands out the genomes that need a cost
    /// ([`GaStep::batch_len`] of them: every individual but the elites); answer with
    /// [`GaStep::tell`] on the same state. `state` is not changed. Errors if the state does
    /// not fit this step's population size and genome dimension.
    pub fn ask(&mut self, state: &GaState) -> Result<&[Vec<f64>], GaError> {
        let n = self.settings.population;
        let e = self.settings.elitism;
        state.check_shape(n, self.bounds.dim())?;
        self.rng.clone_from(&state.rng);
        sort_by_cost(&mut self.order, &state.costs);
        for k in 0..e {
            self.next[k].copy_from_slice(&state.population[self.order[k]]);
            self.next_costs[k] = state.costs[self.order[k]];
        }
        self.variation.breed_pairs(
            &self.bounds,
            &state.population,
            &mut self.next[e..],
            &mut self.scratch,
            &mut self.rng,
            |rng| self.selection.select(&state.costs, rng),
        );
        self.pending = Pending::Generation(state.generation);
        Ok(&self.next[e..])
    }

    /// Advances `state` by one generation with the costs of the genomes the last
    /// [`GaStep::ask`] on it handed out (index-aligned); non-finite costs become
    /// [`f64::MAX`]. Errors, leaving `state` unchanged, if no ask on a state of this
    /// generation is pending or the number of costs differs.
    pub fn tell(&mut self, state: &mut GaState, costs: &[f64]) -> Result<(), GaError> {
        let n = self.settings.population;
        let e = self.settings.elitism;
        self.pending.check_tell(state.generation)?;
        check_batch(costs.len(), n - e)?;
        state.check_shape(n, self.bounds.dim())?;
        for (slot, &c) in self.next_costs[e..].iter_mut().zip(costs) {
            *slot = finite_or_max(c);
        }
        for (p, q) in state.population.iter_mut().zip(self.next.iter_mut()) {
            std::mem::swap(p, q);
        }
        state.costs.copy_from_slice(&self.next_costs);
        std::mem::swap(&mut state.rng, &mut self.rng);
        crate::strategy::record_generation(state, n - e, &mut self.sorted);
        self.pending = Pending::Nothing;
        Ok(())
    }
}

impl Pending {
    /// The error of a `call` (ask or tell) that does not fit this pending state.
    pub(crate) fn out_of_turn(self, call: &str) -> GaError {
        GaError::AskTell(match self {
            Pending::Nothing => format!("{call} without a pending ask"),
            Pending::Initial => {
                format!("{call} while the initial population is pending (tell_initial)")
            }
            Pending::Generation(g) => format!(
                "{call} does not answer the pending ask, which was on the state after {g} generations"
            ),
        })
    }

    /// Checks that a `tell_initial` with `got` costs answers a pending ask for the `n`
    /// genomes of the initial population.
    pub(crate) fn check_initial(self, got: usize, n: usize) -> Result<(), GaError> {
        if self != Pending::Initial {
            return Err(self.out_of_turn("tell_initial"));
        }
        if got != n {
            return Err(GaError::AskTell(format!(
                "{got} costs for the {n} genomes of the initial population"
            )));
        }
        Ok(())
    }

    /// Checks that a `tell` answers the pending ask on the state after `generation`
    /// generations.
    pub(crate) fn check_tell(self, generation: u64) -> Result<(), GaError> {
        if self != Pending::Generation(generation) {
            return Err(self.out_of_turn("tell"));
        }
        Ok(())
    }
}

/// Checks that a `tell` brings `got` costs for the `n` genomes the ask handed out.
pub(crate) fn check_batch(got: usize, n: usize) -> Result<(), GaError> {
    if got != n {
        return Err(GaError::AskTell(format!(
            "{got} costs for the {n} genomes handed out"
        )));
    }
    Ok(())
}

/// The initial population of every strategy: `rng` restarts from `seed`, `draw` fills
/// `genomes` from it, then `seeds` replace their first members (the draws stay those of a
/// run without seeds).
pub(crate) fn initial_population(
    rng: &mut ChaCha8Rng,
    seed: u64,
    genomes: &mut [Vec<f64>],
    seeds: &[Vec<f64>],
    draw: impl FnOnce(&mut ChaCha8Rng, &mut [Vec<f64>]),
) {
    *rng = ChaCha8Rng::seed_from_u64(seed);
    draw(rng, genomes);
    for (g, s) in genomes.iter_mut().zip(seeds) {
        g.copy_from_slice(s);
    }
}

/// Draws every genome of `genomes` uniformly in `bounds`, one after the other.
pub(crate) fn sample_uniform(bounds: &Bounds, rng: &mut ChaCha8Rng, genomes: &mut [Vec<f64>]) {
    for g in genomes {
        bounds.sample_into(rng, g);
    }
}

/// The state of generation 0 of every strategy from the initial `population` and its
/// `costs` (index-aligned; non-finite costs become [`f64::MAX`]), with `rng` as the ask
/// left it and no strategy part.
pub(crate) fn initial_state(
    population: Vec<Vec<f64>>,
    costs: &[f64],
    sorted: &mut Vec<f64>,
    rng: &ChaCha8Rng,
) -> GaState {
    let costs: Vec<f64> = costs.iter().map(|&c| finite_or_max(c)).collect();
    let n = costs.len();
    sorted.resize(n, 0.0);
    let row = stats(0, &costs, sorted, n as u64);
    let b = argmin(&costs);
    GaState {
        generation: 0,
        best_genome: population[b].clone(),
        best_cost: costs[b],
        population,
        costs,
        stall: 0,
        evaluations: n as u64,
        rng: rng.clone(),
        history: vec![row],
        strategy: None,
    }
}

/// Fills `order` with the indices of `costs` sorted by (cost, index).
pub(crate) fn sort_by_cost(order: &mut Vec<usize>, costs: &[f64]) {
    order.clear();
    order.extend(0..costs.len());
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]).then(a.cmp(&b)));
}

/// The end of every strategy's description: `seed=..;dim=..;lo=[..];hi=[..]`.
pub(crate) fn describe_run(seed: u64, bounds: &Bounds) -> String {
    format!(
        "seed={seed};dim={};lo={:?};hi={:?}",
        bounds.dim(),
        bounds.lo(),
        bounds.hi()
    )
}

/// `c`, or [`f64::MAX`] if it is not finite.
pub(crate) fn finite_or_max(c: f64) -> f64 {
    if c.is_finite() {
        c
    } else {
        f64::MAX
    }
}

pub(crate) fn argmin(costs: &[f64]) -> usize {
    let mut b = 0;
    for (i, &c) in costs.iter().enumerate() {
        if c < costs[b] {
            b = i;
        }
    }
    b
}

/// The median of `sorted` (ascending, not empty): the middle value, or the mean of the two
/// middle values for an even count.
pub fn median_of_sorted(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

pub(crate) fn stats(
    generation: u64,
    costs: &[f64],
    sorted: &mut [f64],
    evaluations: u64,
) -> GenerationStats {
    sorted.copy_from_slice(costs);
    sorted.sort_by(f64::total_cmp);
    GenerationStats {
        generation,
        best: sorted[0],
        mean: costs.iter().sum::<f64>() / sorted.len() as f64,
        median: median_of_sorted(sorted),
        evaluations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_replace_the_first_members_and_nothing_else() {
        let bounds = Bounds::new(vec![-1.0; 3], vec![1.0; 3]).unwrap();
        let mut plain = GaStep::new(bounds.clone(), GaSettings::default()).unwrap();
        let a = plain.ask_initial().to_vec();
        let seed = vec![0.25, -0.5, 0.0];
        let mut seeded = GaStep::new(bounds.clone(), GaSettings::default())
            .unwrap()
            .with_seeds(vec![seed.clone()])
            .unwrap();
        let b = seeded.ask_initial().to_vec();
        assert_eq!(b[0], seed);
        assert_eq!(a[1..], b[1..]);
        // The optimum of the sphere as a seed: the run's best is exactly 0 from generation 0.
        let sphere = |g: &[f64]| g.iter().map(|x| x * x).sum::<f64>();
        let mut s = GaStep::new(bounds.clone(), GaSettings::default())
            .unwrap()
            .with_seeds(vec![vec![0.0; 3]])
            .unwrap();
        let costs: Vec<f64> = s.ask_initial().iter().map(|g| sphere(g)).collect();
        let mut state = s.tell_initial(&costs).unwrap();
        for _ in 0..3 {
            let c: Vec<f64> = s.ask(&state).unwrap().iter().map(|g| sphere(g)).collect();
            s.tell(&mut state, &c).unwrap();
            assert_eq!(state.best_cost, 0.0);
        }
        let bad = GaStep::new(bounds, GaSettings::default()).unwrap();
        assert!(bad.with_seeds(vec![vec![2.0, 0.0, 0.0]]).is_err());
    }

    #[test]
    fn stats_of_a_known_population() {
        let mut sorted = [0.0; 4];
        let s = stats(3, &[4.0, 1.0, 3.0, 2.0], &mut sorted, 10);
        assert_eq!((s.best, s.mean, s.median), (1.0, 2.5, 2.5));
        let mut sorted = [0.0; 3];
        let s = stats(0, &[5.0, 1.0, 3.0], &mut sorted, 3);
        assert_eq!(s.median, 3.0);
    }

    #[test]
    fn sizes_beyond_the_limits_are_refused_before_allocating() {
        let huge = GaSettings {
            population: usize::MAX / 2,
            ..GaSettings::default()
        };
        let e = huge.validate().unwrap_err().to_string();
        assert!(e.contains("population") && e.contains("100000"), "{e}");
        // Within MAX_POPULATION, but 100000 x 1000 genes is over MAX_POPULATION_GENES.
        let wide = GaSettings {
            population: crate::MAX_POPULATION,
            ..GaSettings::default()
        };
        let bounds = Bounds::new(vec![0.0; 1000], vec![1.0; 1000]).unwrap();
        let e = GaStep::new(bounds, wide).unwrap_err().to_string();
        assert!(e.contains("MAX_POPULATION_GENES"), "{e}");
        let e = crate::Termination::generations(u64::MAX)
            .check(2)
            .unwrap_err();
        assert!(e.to_string().contains("max_generations"), "{e}");
        assert!(crate::Termination::generations(1000).check(1000).is_ok());
    }

    #[test]
    fn settings_validation_names_the_field() {
        let s = GaSettings {
            elitism: 48,
            ..GaSettings::default()
        };
        assert!(s.validate().unwrap_err().to_string().contains("elitism"));
    }
}
