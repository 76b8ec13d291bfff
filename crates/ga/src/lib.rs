//! `ga`: a generic optimiser crate: box [`Bounds`], [`operators`], the real-coded GA's
//! generation step as ask/tell ([`GaStep`]), further search strategies behind the same
//! ask/tell interface ([`Strategy`]: differential evolution and SHADE in [`de`], CMA-ES with
//! IPOP restarts in [`cmaes`]), and an [`Executor`] with termination, [`Observer`]s and
//! [`checkpoint`]s that runs any of them, after argmin (the step only advances the state,
//! the executor owns the loop). Multi-objective: NSGA-II ([`nsga2`]) with the Pareto tools
//! of [`pareto`] (non-dominated sort, crowding, exact hypervolume, knee point).
//!
//! The crate knows nothing about robots or simulations: a [`Problem`] is only asked for the
//! costs of genomes, and a driver other than the executor (another optimiser, process or
//! machine) can compute them and hand them to [`GaStep::tell`].

#![warn(missing_docs)]

pub mod bounds;
mod check;
pub mod checkpoint;
pub mod cmaes;
pub mod de;
pub mod driver;
pub mod executor;
pub mod nsga2;
pub mod operators;
pub mod pareto;
pub mod step;
pub mod strategy;

pub use bounds::{BoundHandling, Bounds};
pub use checkpoint::{checkpoint_schema, CheckpointFile, FileCheckpoint, CHECKPOINT_FORMAT};
pub use cmaes::{CmaesSettings, CmaesState, CmaesStep};
pub use de::{
    BudgetPopulation, DeSettings, DeState, DeStep, Initialisation, JsoSettings, PolishSettings,
    ShadeSettings,
};
pub use driver::{Driver, Told};
pub use executor::{
    evaluate, CheckpointSink, Executor, GaOutcome, Observer, ObserverMode, Problem, Termination,
    TerminationReason,
};
pub use nsga2::{run_nsga2, MultiProblem, Nsga2Settings, Nsga2State, Nsga2Step};
pub use step::{GaSettings, GaState, GaStep, GenerationStats};
pub use strategy::{build_strategy, effective_settings, Algorithm, Strategy, StrategyState};

/// Largest population a run accepts ([`GaSettings::validate`]): every generation holds two
/// populations of genomes and their costs, so the size drives allocations made before the
/// first evaluation.
pub const MAX_POPULATION: usize = 100_000;

/// Largest population x genome dimension a run accepts ([`GaStep::new`]): 20 M genes are
/// 160 MB per copy of the population (the step keeps two, a checkpoint one more).
pub const MAX_POPULATION_GENES: usize = 20_000_000;

/// Largest tournament size ([`operators::SelectionConfig::build`]): each selection draws
/// `size` individuals, so one generation costs population x size draws.
pub const MAX_TOURNAMENT_SIZE: usize = 1_000;

/// Largest generation limit ([`Termination::check`]): the history keeps one row per
/// generation (in memory, in the checkpoint and in the history CSV).
pub const MAX_GENERATIONS: u64 = 1_000_000;

/// Largest generations x population of a run ([`Termination::check`]): a bound on the
/// evaluations (and so on the run time and the evaluation counter) of one run.
pub const MAX_EVALUATIONS: u64 = 10_000_000_000;

/// Errors of the GA machinery.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaError {
    /// Bounds that are empty, of different lengths, non-finite or with lo >= hi.
    #[error("invalid bounds: {0}")]
    InvalidBounds(String),
    /// A GA setting out of range.
    #[error("invalid GA setting {field}: {message}")]
    InvalidSettings {
        /// Name of the setting, e.g. "population" or "crossover.eta".
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A restored state that does not fit the run.
    #[error("checkpointed state does not fit this run: {0}")]
    StateMismatch(String),
    /// A [`GaStep::tell`] (or [`GaStep::tell_initial`]) that does not answer the pending
    /// ask: none pending, an ask on another generation, or another number of costs.
    #[error("ask/tell out of step: {0}")]
    AskTell(String),
    /// Reading, writing or matching a checkpoint failed.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}
