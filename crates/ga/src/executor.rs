//! The executor: owns the generational loop, termination, observers and checkpointing
//! (after argmin's `Executor`) for any search [`Strategy`] (the GA's [`GaStep`] by default);
//! the problem is only ever asked for costs.
//!
//! Per generation the executor asks the strategy for the genomes that need a cost,
//! evaluates them in parallel (rayon, into index-aligned slots, in chunks of
//! [`Problem::batch_size`]), tells the step their costs, then calls the observers and the
//! checkpoint sink. Every random number is drawn by the step on the calling thread from the
//! one `ChaCha8Rng` in [`GaState`], so the result is byte-identical for any number of rayon
//! threads. A checkpoint holds the state (population, costs, RNG, history), never the
//! problem.

use crate::check::at_most;
use std::time::Duration;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::bounds::Bounds;
use crate::driver::{Driver, Told};
use crate::operators::{Crossover, Mutation, Selection};
use crate::step::{GaSettings, GaState, GaStep};
use crate::strategy::Strategy;
use crate::GaError;

/// An optimisation problem: the cost of a genome, lower is better.
///
/// Must be a pure function of the genome (the determinism and resume guarantees rest on it)
/// and should be finite; a non-finite cost is replaced by [`f64::MAX`].
pub trait Problem: Sync {
    /// Cost of `genome` (length = the bounds' dimension).
    fn cost(&self, genome: &[f64]) -> f64;

    /// How many genomes [`Problem::cost_batch`] prefers at once (e.g. the lane count of a
    /// simulator that advances several candidates in lockstep with SIMD); 1 by default.
    fn batch_size(&self) -> usize {
        1
    }

    /// Costs of up to [`Problem::batch_size`] genomes into the index-aligned `costs`; by
    /// default one [`Problem::cost`] call each. An override must give the same values as
    /// `cost` (the GA's results must not depend on how genomes are batched).
    fn cost_batch(&self, genomes: &[Vec<f64>], costs: &mut [f64]) {
        for (c, g) in costs.iter_mut().zip(genomes) {
            *c = self.cost(g);
        }
    }
}

impl<F: Fn(&[f64]) -> f64 + Sync> Problem for F {
    fn cost(&self, genome: &[f64]) -> f64 {
        self(genome)
    }
}

/// When to stop. Checked before each generation, in the order target, generations,
/// evaluations, stall, wall clock (and, last, a strategy with nothing left to try).
///
/// The wall-clock limit makes the number of generations depend on the machine's speed, so
/// a run stopped by it is not reproducible byte for byte (everything else is).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Termination {
    /// Stop after this many generations (generation 0 = the initial population).
    pub max_generations: u64,
    /// Stop after this many consecutive generations without a strictly lower best cost.
    #[serde(default)]
    pub stall_generations: Option<u64>,
    /// Stop as soon as the best cost is <= this.
    #[serde(default)]
    pub target_cost: Option<f64>,
    /// Stop when this call of [`Executor::run`] has run this long, s (not reproducible).
    #[serde(default)]
    pub wall_clock_s: Option<f64>,
    /// Stop before a generation whose evaluations would take the run's total above this
    /// (so a run never exceeds it): the budget stated the same way for strategies of
    /// different population sizes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_evaluations: Option<u64>,
}

impl Termination {
    /// Checks the budget against the documented limits for a run of `population` (the
    /// largest batch of the strategy): `max_generations` at most [`crate::MAX_GENERATIONS`],
    /// and the evaluations at most [`crate::MAX_EVALUATIONS`]: `max_evaluations` if given,
    /// else `max_generations` x `population`. The error names the field.
    pub fn check(&self, population: usize) -> Result<(), GaError> {
        let bad = |message: String| GaError::InvalidSettings {
            field: "max_generations".into(),
            message,
        };
        let g = self.max_generations;
        at_most(
            "max_generations",
            g,
            crate::MAX_GENERATIONS,
            "MAX_GENERATIONS",
        )?;
        if let Some(m) = self.max_evaluations {
            at_most(
                "max_evaluations",
                m,
                crate::MAX_EVALUATIONS,
                "MAX_EVALUATIONS",
            )?;
        } else if g.saturating_mul(population as u64) > crate::MAX_EVALUATIONS {
            return Err(bad(format!(
                "generations x population must be at most {} (ga::MAX_EVALUATIONS), got {g} x {population}",
                crate::MAX_EVALUATIONS
            )));
        }
        Ok(())
    }

    /// Only a generation limit.
    pub fn generations(n: u64) -> Termination {
        Termination {
            max_generations: n,
            stall_generations: None,
            target_cost: None,
            wall_clock_s: None,
            max_evaluations: None,
        }
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminationReason {
    /// `max_generations` reached.
    MaxGenerations,
    /// `max_evaluations` would be exceeded by the next generation.
    MaxEvaluations,
    /// The strategy has nothing left to try (CMA-ES after its last allowed restart).
    Converged,
    /// `stall_generations` without improvement.
    Stalled,
    /// `target_cost` reached.
    TargetReached,
    /// `wall_clock_s` used up.
    WallClock,
}

/// Called by the executor at the start, after generations, and at the end (on the calling
/// thread).
pub trait Observer {
    /// Once, after the initial population is evaluated (or a checkpoint is restored).
    fn observe_init(&mut self, _state: &GaState, _termination: &Termination) {}
    /// After a generation, as selected by the [`ObserverMode`].
    fn observe_iter(&mut self, _state: &GaState) {}
    /// Once, when the run stops.
    fn observe_final(&mut self, _state: &GaState, _reason: TerminationReason) {}
}

/// Which generations an observer sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObserverMode {
    /// Every generation.
    Always,
    /// Generations that are multiples of n.
    Every(u64),
    /// Generations that lowered the best cost.
    NewBest,
    /// None (only init and final).
    Never,
}

/// Receives the state to checkpoint.
pub trait CheckpointSink {
    /// Stores `state` (e.g. [`crate::checkpoint::FileCheckpoint`]).
    fn save(&mut self, state: &GaState) -> Result<(), GaError>;
}

/// Result of a run.
#[derive(Clone, Debug)]
pub struct GaOutcome {
    /// Final state (best genome, history, ...).
    pub state: GaState,
    /// Why it stopped.
    pub reason: TerminationReason,
    /// Wall time of this call, excluding nothing.
    pub elapsed: Duration,
}

/// The run loop over a [`Strategy`] (the GA by default). Build it, attach observers and a
/// checkpoint sink, call [`Executor::run`].
pub struct Executor<'a, P: Problem + ?Sized, S: Strategy = GaStep> {
    problem: &'a P,
    step: S,
    termination: Termination,
    observers: Vec<(Box<dyn Observer + 'a>, ObserverMode)>,
    checkpoint: Option<(u64, Box<dyn CheckpointSink + 'a>)>,
    pool: Option<&'a rayon::ThreadPool>,
}

impl<'a, P: Problem + ?Sized> Executor<'a, P, GaStep> {
    /// Validates the settings and builds the configured operators.
    pub fn new(
        problem: &'a P,
        bounds: Bounds,
        settings: GaSettings,
        termination: Termination,
    ) -> Result<Self, GaError> {
        Ok(Executor::from_step(
            problem,
            GaStep::new(bounds, settings)?,
            termination,
        ))
    }

    /// Drives an already built step (e.g. one with user-defined operators).
    pub fn from_step(problem: &'a P, step: GaStep, termination: Termination) -> Self {
        Executor::from_strategy(problem, step, termination)
    }

    /// Replaces the selection operator (e.g. a user-defined one).
    pub fn with_selection(mut self, s: Box<dyn Selection>) -> Self {
        self.step = self.step.with_selection(s);
        self
    }

    /// Replaces the crossover operator.
    pub fn with_crossover(mut self, c: Box<dyn Crossover>) -> Self {
        self.step = self.step.with_crossover(c);
        self
    }

    /// Replaces the mutation operator.
    pub fn with_mutation(mut self, m: Box<dyn Mutation>) -> Self {
        self.step = self.step.with_mutation(m);
        self
    }
}

impl<'a, P: Problem + ?Sized, S: Strategy> Executor<'a, P, S> {
    /// Drives any strategy (e.g. the one [`crate::strategy::build_strategy`] chose).
    pub fn from_strategy(problem: &'a P, step: S, termination: Termination) -> Self {
        Executor {
            problem,
            step,
            termination,
            observers: Vec::new(),
            checkpoint: None,
            pool: None,
        }
    }

    /// Seeds the initial population ([`Strategy::set_seeds`], [`GaStep::with_seeds`]).
    pub fn with_seeds(mut self, seeds: Vec<Vec<f64>>) -> Result<Self, GaError> {
        self.step.set_seeds(seeds)?;
        Ok(self)
    }

    /// Adds an observer.
    pub fn with_observer(mut self, o: impl Observer + 'a, mode: ObserverMode) -> Self {
        self.observers.push((Box::new(o), mode));
        self
    }

    /// Checkpoints every `every` generations (>= 1) and when the run stops.
    pub fn with_checkpoint(mut self, every: u64, sink: impl CheckpointSink + 'a) -> Self {
        self.checkpoint = Some((every.max(1), Box::new(sink)));
        self
    }

    /// Evaluates costs on `pool` (else on the current rayon pool). Only the evaluations run
    /// there; the loop, the RNG, observers and checkpoints stay on the calling thread.
    pub fn with_pool(mut self, pool: &'a rayon::ThreadPool) -> Self {
        self.pool = Some(pool);
        self
    }

    /// A description of the operators and settings, stable across runs (for digests and
    /// provenance); that of the step, [`Strategy::describe`] ([`GaStep::describe`]).
    pub fn describe(&self) -> String {
        self.step.describe()
    }

    /// Evaluates the initial population (or continues `resume`) until termination: the
    /// ask/tell loop of [`Driver`] with parallel evaluation, observers and checkpoints.
    pub fn run(mut self, resume: Option<GaState>) -> Result<GaOutcome, GaError> {
        let (problem, pool) = (self.problem, self.pool);
        let resumed = resume.is_some();
        let mut driver = Driver::new(self.step, self.termination.clone(), resume)?;
        if !resumed {
            let genomes = driver.ask()?.unwrap_or_default();
            let mut costs = vec![0.0; genomes.len()];
            evaluate_on(pool, problem, genomes, &mut costs);
            driver.tell(&costs)?;
        }
        if let Some(s) = driver.state() {
            for (o, _) in &mut self.observers {
                o.observe_init(s, &self.termination);
            }
        }
        let mut costs = Vec::new();
        while let Some(genomes) = driver.ask()? {
            costs.resize(genomes.len(), 0.0);
            evaluate_on(pool, problem, genomes, &mut costs);
            let told = driver.tell(&costs)?;
            let improved = told == Told::Generation { improved: true };
            let Some(state) = driver.state() else { break };
            for (o, mode) in &mut self.observers {
                let show = match *mode {
                    ObserverMode::Always => true,
                    ObserverMode::Every(k) => k > 0 && state.generation % k == 0,
                    ObserverMode::NewBest => improved,
                    ObserverMode::Never => false,
                };
                if show {
                    o.observe_iter(state);
                }
            }
            if let Some((every, sink)) = &mut self.checkpoint {
                if state.generation % *every == 0 {
                    sink.save(state)?;
                }
            }
        }
        let outcome = driver.outcome()?;
        if let Some((_, sink)) = &mut self.checkpoint {
            sink.save(&outcome.state)?;
        }
        for (o, _) in &mut self.observers {
            o.observe_final(&outcome.state, outcome.reason);
        }
        Ok(outcome)
    }
}

/// [`evaluate`] on `pool`, or on the current rayon pool.
fn evaluate_on<P: Problem + ?Sized>(
    pool: Option<&rayon::ThreadPool>,
    problem: &P,
    genomes: &[Vec<f64>],
    costs: &mut [f64],
) {
    match pool {
        Some(p) => p.install(|| evaluate(problem, genomes, costs)),
        None => evaluate(problem, genomes, costs),
    }
}

/// Evaluates `genomes` in parallel on the current rayon pool into the index-aligned `costs`,
/// in chunks of [`Problem::batch_size`]; non-finite costs become [`f64::MAX`].
pub fn evaluate<P: Problem + ?Sized>(problem: &P, genomes: &[Vec<f64>], costs: &mut [f64]) {
    let b = problem.batch_size().max(1);
    costs
        .par_chunks_mut(b)
        .zip(genomes.par_chunks(b))
        .with_max_len(1)
        .for_each(|(c, g)| {
            problem.cost_batch(g, c);
            for v in c.iter_mut() {
                if !v.is_finite() {
                    *v = f64::MAX;
                }
            }
        });
}
