//! The search-strategy abstraction: one ask/tell step interface ([`Strategy`]) that the
//! [`crate::Executor`] drives, whatever the algorithm: the GA ([`crate::GaStep`]),
//! differential evolution ([`crate::de::DeStep`]: rand/1/bin, or SHADE's current-to-pbest/1
//! with an archive and success-history adaptation) and CMA-ES with IPOP restarts
//! ([`crate::cmaes::CmaesStep`]).
//!
//! Every strategy keeps the common [`GaState`] (the current population and its costs, the
//! best genome, the stall and evaluation counters, the one `ChaCha8Rng`, one history row per
//! generation), so observers, checkpoints, the history CSV and progress work unchanged; what
//! only one strategy needs (a DE archive and its parameter memories, CMA-ES's mean, step
//! size, covariance and paths) lives in [`GaState::strategy`], which is absent for the GA (so
//! a GA checkpoint keeps its bytes). Every random number is drawn in `ask` or `tell` on the
//! calling thread, never during evaluation, so a seeded run is the same for any number of
//! threads, and a resumed run the same as an uninterrupted one.

use serde::{Deserialize, Serialize};

use crate::bounds::Bounds;
use crate::cmaes::{CmaesSettings, CmaesState, CmaesStep};
use crate::de::{DeSettings, DeState, DeStep, ShadeSettings};
use crate::step::{GaSettings, GaState, GaStep};
use crate::GaError;

/// Which search strategy a run uses (`"algorithm"` of the GA settings).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// The real-coded GA ([`crate::GaStep`]), configured by the GA fields.
    #[default]
    Ga,
    /// Classic differential evolution, rand/1/bin (Storn and Price 1997), configured by
    /// [`GaSettings::de`].
    De,
    /// SHADE (Tanabe and Fukunaga 2013): current-to-pbest/1/bin with an external archive
    /// (JADE, Zhang and Sanderson 2009) and success-history adaptation of F and CR,
    /// configured by [`GaSettings::shade`].
    Shade,
    /// CMA-ES with IPOP restarts (Hansen 2016, arXiv:1604.00772; Auger and Hansen 2005),
    /// configured by [`GaSettings::cmaes`].
    Cmaes,
}

impl Algorithm {
    /// Whether this is the GA (the default, left out when serialising the settings).
    pub fn is_ga(&self) -> bool {
        *self == Algorithm::Ga
    }

    /// The name used in documents: `"ga"`, `"de"`, `"shade"`, `"cmaes"`.
    pub fn name(&self) -> &'static str {
        match self {
            Algorithm::Ga => "ga",
            Algorithm::De => "de",
            Algorithm::Shade => "shade",
            Algorithm::Cmaes => "cmaes",
        }
    }
}

/// The part of a run's state that only one strategy has (in [`GaState::strategy`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StrategyState {
    /// Differential evolution (rand/1/bin or SHADE): archive and parameter memories.
    De(DeState),
    /// CMA-ES: distribution, paths, restart bookkeeping.
    Cmaes(CmaesState),
}

/// One ask/tell search step: advances a [`GaState`] by one generation from the costs of the
/// genomes it handed out, and never sees the problem.
///
/// Protocol (as for [`GaStep`]): [`Strategy::ask_initial`] then [`Strategy::tell_initial`]
/// make the state of generation 0; then, per generation, [`Strategy::ask`] then
/// [`Strategy::tell`]. `ask` leaves the state alone (it draws from a copy of the state's
/// RNG that `tell` commits), so the state stays a consistent checkpoint while costs are
/// computed. A `tell` that does not answer the pending ask is refused with
/// [`GaError::AskTell`]. Genomes handed out always lie within [`Strategy::bounds`].
pub trait Strategy: Send {
    /// The algorithm.
    fn algorithm(&self) -> Algorithm;

    /// A description of the algorithm, its settings and the bounds, stable across runs (for
    /// digests and provenance).
    fn describe(&self) -> String;

    /// The bounds of the genomes.
    fn bounds(&self) -> &Bounds;

    /// How many genomes the initial population has.
    fn initial_len(&self) -> usize;

    /// The largest number of genomes one ask can hand out (CMA-ES's population grows on
    /// restarts; [`crate::Termination::check`] bounds the run with it).
    fn max_batch_len(&self) -> usize;

    /// How many genomes [`Strategy::ask`] on `state` will hand out.
    fn batch_len(&self, state: &GaState) -> usize;

    /// Puts `seeds` (known designs) into the initial population, replacing its first
    /// members; each must lie within the bounds.
    fn set_seeds(&mut self, seeds: Vec<Vec<f64>>) -> Result<(), GaError>;

    /// The initial population, drawn from a `ChaCha8Rng` seeded with the settings' seed.
    fn ask_initial(&mut self) -> &[Vec<f64>];

    /// The state of generation 0 from the costs of the initial population (index-aligned);
    /// non-finite costs become [`f64::MAX`].
    fn tell_initial(&mut self, costs: &[f64]) -> Result<GaState, GaError>;

    /// The genomes of the next generation that need a cost; `state` is not changed.
    fn ask(&mut self, state: &GaState) -> Result<&[Vec<f64>], GaError>;

    /// Advances `state` by one generation with the costs of the genomes the last ask handed
    /// out (index-aligned); non-finite costs become [`f64::MAX`].
    fn tell(&mut self, state: &mut GaState, costs: &[f64]) -> Result<(), GaError>;

    /// Checks a state (e.g. read from a checkpoint) against the run this strategy makes; the
    /// error is `(field, rule)` with the field's path inside the state.
    fn check_state(&self, state: &GaState) -> Result<(), (String, String)>;

    /// Tells the strategy the run's evaluation budget (`termination.max_evaluations`) before
    /// the first ask ([`crate::Driver::new`] calls it, so [`crate::Executor::run`] does). A
    /// strategy whose schedule needs the budget (SHADE with population reduction,
    /// docs/tuning.md §8.12) refuses `None` unless its settings state one; the others ignore
    /// it, and it never enters [`Strategy::describe`] (the digest does not cover the budget).
    fn set_budget(&mut self, _max_evaluations: Option<u64>) -> Result<(), GaError> {
        Ok(())
    }

    /// Whether the strategy has nothing more to try (CMA-ES after its last allowed restart);
    /// the executor then stops with [`crate::TerminationReason::Converged`].
    fn finished(&self, _state: &GaState) -> bool {
        false
    }
}

impl<S: Strategy + ?Sized> Strategy for Box<S> {
    fn algorithm(&self) -> Algorithm {
        (**self).algorithm()
    }
    fn describe(&self) -> String {
        (**self).describe()
    }
    fn bounds(&self) -> &Bounds {
        (**self).bounds()
    }
    fn initial_len(&self) -> usize {
        (**self).initial_len()
    }
    fn max_batch_len(&self) -> usize {
        (**self).max_batch_len()
    }
    fn batch_len(&self, state: &GaState) -> usize {
        (**self).batch_len(state)
    }
    fn set_seeds(&mut self, seeds: Vec<Vec<f64>>) -> Result<(), GaError> {
        (**self).set_seeds(seeds)
    }
    fn ask_initial(&mut self) -> &[Vec<f64>] {
        (**self).ask_initial()
    }
    fn tell_initial(&mut self, costs: &[f64]) -> Result<GaState, GaError> {
        (**self).tell_initial(costs)
    }
    fn ask(&mut self, state: &GaState) -> Result<&[Vec<f64>], GaError> {
        (**self).ask(state)
    }
    fn tell(&mut self, state: &mut GaState, costs: &[f64]) -> Result<(), GaError> {
        (**self).tell(state, costs)
    }
    fn check_state(&self, state: &GaState) -> Result<(), (String, String)> {
        (**self).check_state(state)
    }
    fn set_budget(&mut self, max_evaluations: Option<u64>) -> Result<(), GaError> {
        (**self).set_budget(max_evaluations)
    }
    fn finished(&self, state: &GaState) -> bool {
        (**self).finished(state)
    }
}

impl Strategy for GaStep {
    fn algorithm(&self) -> Algorithm {
        Algorithm::Ga
    }
    fn describe(&self) -> String {
        GaStep::describe(self)
    }
    fn bounds(&self) -> &Bounds {
        GaStep::bounds(self)
    }
    fn initial_len(&self) -> usize {
        self.settings().population
    }
    fn max_batch_len(&self) -> usize {
        self.settings().population
    }
    fn batch_len(&self, _state: &GaState) -> usize {
        GaStep::batch_len(self)
    }
    fn set_seeds(&mut self, seeds: Vec<Vec<f64>>) -> Result<(), GaError> {
        GaStep::set_seeds(self, seeds)
    }
    fn ask_initial(&mut self) -> &[Vec<f64>] {
        GaStep::ask_initial(self)
    }
    fn tell_initial(&mut self, costs: &[f64]) -> Result<GaState, GaError> {
        GaStep::tell_initial(self, costs)
    }
    fn ask(&mut self, state: &GaState) -> Result<&[Vec<f64>], GaError> {
        GaStep::ask(self, state)
    }
    fn tell(&mut self, state: &mut GaState, costs: &[f64]) -> Result<(), GaError> {
        GaStep::tell(self, state, costs)
    }
    fn check_state(&self, state: &GaState) -> Result<(), (String, String)> {
        crate::step::check_state(state, self.settings(), GaStep::bounds(self))
    }
}

/// The strategy `settings.algorithm` names, on `bounds`, with the settings' seed: the GA
/// ([`GaStep`]), DE or SHADE ([`DeStep`], settings [`GaSettings::de`] /
/// [`GaSettings::shade`], defaults when absent) or CMA-ES ([`CmaesStep`], settings
/// [`GaSettings::cmaes`]). Errors name the offending field (`de.f`, `cmaes.sigma0`, ...).
pub fn build_strategy(bounds: Bounds, settings: &GaSettings) -> Result<Box<dyn Strategy>, GaError> {
    settings.validate()?;
    Ok(match settings.algorithm {
        Algorithm::Ga => Box::new(GaStep::new(bounds, settings.clone())?),
        Algorithm::De => Box::new(DeStep::rand1bin(
            bounds,
            &settings.de.clone().unwrap_or_default(),
            settings.population,
            settings.seed,
        )?),
        Algorithm::Shade => Box::new(DeStep::shade(
            bounds,
            &settings.shade.clone().unwrap_or_default(),
            settings.population,
            settings.seed,
        )?),
        Algorithm::Cmaes => Box::new(CmaesStep::new(
            bounds,
            &settings.cmaes.clone().unwrap_or_default(),
            settings.seed,
        )?),
    })
}

/// The effective settings of the algorithm `settings.algorithm` names, as JSON (defaults
/// filled in, the population resolved, `max_evaluations` being the run's budget for a
/// population that follows it): for provenance. `None` for the GA, whose settings are the GA
/// fields themselves.
pub fn effective_settings(
    settings: &GaSettings,
    dim: usize,
    max_evaluations: Option<u64>,
) -> Option<serde_json::Value> {
    let with_population = |mut v: serde_json::Value, p: usize| {
        if let Some(o) = v.as_object_mut() {
            o.insert("population".into(), p.into());
        }
        v
    };
    match settings.algorithm {
        Algorithm::Ga => None,
        Algorithm::De => {
            let s: DeSettings = settings.de.clone().unwrap_or_default();
            let p = s.population.unwrap_or(settings.population);
            Some(with_population(serde_json::to_value(&s).ok()?, p))
        }
        Algorithm::Shade => {
            let s: ShadeSettings = settings.shade.clone().unwrap_or_default();
            let p = s.resolved_population_for(settings.population, dim, max_evaluations);
            Some(with_population(serde_json::to_value(&s).ok()?, p))
        }
        Algorithm::Cmaes => {
            let s: CmaesSettings = settings.cmaes.clone().unwrap_or_default();
            let p = s.initial_population(dim);
            Some(with_population(serde_json::to_value(&s).ok()?, p))
        }
    }
}

/// Common bookkeeping of a `tell` for strategies other than the GA: the best genome, the
/// stall counter (strictly lower best cost resets it), the generation and evaluation
/// counters and the history row. `state.population` and `state.costs` must already hold the
/// new generation.
pub(crate) fn record_generation(state: &mut GaState, evaluated: usize, sorted: &mut Vec<f64>) {
    state.generation += 1;
    state.evaluations += evaluated as u64;
    let b = crate::step::argmin(&state.costs);
    if state.costs[b] < state.best_cost {
        state.best_cost = state.costs[b];
        state.best_genome.clone_from(&state.population[b]);
        state.stall = 0;
    } else {
        state.stall += 1;
    }
    sorted.resize(state.costs.len(), 0.0);
    let row = crate::step::stats(state.generation, &state.costs, sorted, state.evaluations);
    state.history.push(row);
}

/// Checks the parts of a state every strategy shares: genes finite and within the bounds,
/// one cost per genome, the best cost no higher than the population's, the generation and
/// stall counters, and one history row per generation whose evaluation counts grow and end
/// at `state.evaluations`.
pub(crate) fn check_common(
    state: &GaState,
    bounds: &Bounds,
    population: Option<usize>,
) -> Result<(), (String, String)> {
    let fail = |field: String, rule: String| Err((field, rule));
    if let Some(n) = population {
        check_population_len(state, n)?;
    }
    if state.population.is_empty() {
        return fail("population".into(), "is empty".into());
    }
    check_genes("best_genome", &state.best_genome, bounds)?;
    check_members(state, bounds)?;
    check_costs_len(state)?;
    check_counters(state)?;
    let mut last = 0;
    for (k, h) in state.history.iter().enumerate() {
        if h.generation != k as u64 {
            return fail(
                format!("history[{k}].generation"),
                format!("must be {k}, got {}", h.generation),
            );
        }
        if h.evaluations <= last {
            return fail(
                format!("history[{k}].evaluations"),
                format!("must grow, got {} after {last}", h.evaluations),
            );
        }
        last = h.evaluations;
    }
    if state.evaluations != last {
        return fail(
            "evaluations".into(),
            format!(
                "must be {last}, the count of the last history row, got {}",
                state.evaluations
            ),
        );
    }
    check_best_cost(state)
}

/// Checks that the state has `n` genomes.
pub(crate) fn check_population_len(state: &GaState, n: usize) -> Result<(), (String, String)> {
    if state.population.len() != n {
        return Err((
            "population".into(),
            format!(
                "has {} genomes, this run has a population of {n}",
                state.population.len()
            ),
        ));
    }
    Ok(())
}

/// Checks every genome of the population with [`check_genes`].
pub(crate) fn check_members(state: &GaState, bounds: &Bounds) -> Result<(), (String, String)> {
    for (i, g) in state.population.iter().enumerate() {
        check_genes(&format!("population[{i}]"), g, bounds)?;
    }
    Ok(())
}

/// Checks that the state has one cost per genome.
pub(crate) fn check_costs_len(state: &GaState) -> Result<(), (String, String)> {
    if state.costs.len() != state.population.len() {
        return Err((
            "costs".into(),
            format!(
                "has {} costs for {} genomes",
                state.costs.len(),
                state.population.len()
            ),
        ));
    }
    Ok(())
}

/// Checks that the best cost is not NaN and no higher than the population's lowest.
pub(crate) fn check_best_cost(state: &GaState) -> Result<(), (String, String)> {
    let lowest = state.costs.iter().copied().fold(f64::INFINITY, f64::min);
    if state.best_cost.is_nan() || state.best_cost > lowest {
        return Err((
            "best_cost".into(),
            format!(
                "{} is above the population's lowest cost {lowest}",
                state.best_cost
            ),
        ));
    }
    Ok(())
}

/// Checks the counters every state carries: the generation within
/// [`crate::MAX_GENERATIONS`], the stall count no larger than it, one history row per
/// generation.
pub(crate) fn check_counters(state: &GaState) -> Result<(), (String, String)> {
    let fail = |field: String, rule: String| Err((field, rule));
    let g = state.generation;
    if g > crate::MAX_GENERATIONS {
        return fail(
            "generation".into(),
            format!(
                "must be at most {} (ga::MAX_GENERATIONS), got {g}",
                crate::MAX_GENERATIONS
            ),
        );
    }
    if state.stall > g {
        return fail(
            "stall".into(),
            format!(
                "{} generations without improvement in {g} generations",
                state.stall
            ),
        );
    }
    if state.history.len() as u64 != g + 1 {
        return fail(
            "history".into(),
            format!(
                "has {} rows, generation {g} needs one per generation ({})",
                state.history.len(),
                g + 1
            ),
        );
    }
    Ok(())
}

/// Checks that `g` has the bounds' dimension and every gene is finite and inside.
pub(crate) fn check_genes(field: &str, g: &[f64], bounds: &Bounds) -> Result<(), (String, String)> {
    if g.len() != bounds.dim() {
        return Err((
            field.to_string(),
            format!(
                "has {} genes, this run's genomes have {}",
                g.len(),
                bounds.dim()
            ),
        ));
    }
    for (k, &x) in g.iter().enumerate() {
        let (lo, hi) = (bounds.lo()[k], bounds.hi()[k]);
        if !(x.is_finite() && lo <= x && x <= hi) {
            return Err((
                format!("{field}[{k}]"),
                format!("gene {x:?} is outside its bounds [{lo:?}, {hi:?}]"),
            ));
        }
    }
    Ok(())
}

/// Checks `seeds` for a population of `population` on `bounds` (the rules of
/// [`GaStep::with_seeds`]).
pub(crate) fn check_seeds(
    seeds: &[Vec<f64>],
    population: usize,
    bounds: &Bounds,
) -> Result<(), GaError> {
    let bad = |message: String| GaError::InvalidSettings {
        field: "seeds".into(),
        message,
    };
    if seeds.len() > population {
        return Err(bad(format!(
            "{} seeds for a population of {population}",
            seeds.len()
        )));
    }
    for (i, g) in seeds.iter().enumerate() {
        if g.len() != bounds.dim() {
            return Err(bad(format!(
                "seed {i} has {} genes, the bounds {}",
                g.len(),
                bounds.dim()
            )));
        }
        if !bounds.contains(g) {
            return Err(bad(format!("seed {i} lies outside the bounds")));
        }
    }
    Ok(())
}
