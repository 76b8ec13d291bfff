//! `ga`: a generic real-coded genetic algorithm: box [`Bounds`], [`operators`], the
//! generation step as ask/tell ([`GaStep`]), and an [`Executor`] with termination,
//! [`Observer`]s and [`checkpoint`]s, after argmin (the step only advances the state, the
//! executor owns the loop).
//!
//! The crate knows nothing about robots or simulations: a [`Problem`] is only asked for the
//! costs of genomes, and a driver other than the executor (another optimiser, process or
//! machine) can compute them and hand them to [`GaStep::tell`].

#![warn(missing_docs)]

pub mod bounds;
pub mod checkpoint;
pub mod executor;
pub mod operators;
pub mod step;

pub use bounds::{BoundHandling, Bounds};
pub use checkpoint::{CheckpointFile, FileCheckpoint, CHECKPOINT_FORMAT};
pub use executor::{
    evaluate, CheckpointSink, Executor, GaOutcome, Observer, ObserverMode, Problem, Termination,
    TerminationReason,
};
pub use step::{GaSettings, GaState, GaStep, GenerationStats};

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
