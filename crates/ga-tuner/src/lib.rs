//! `ga-tuner`: a generic real-coded genetic algorithm (operators, executor, observers,
//! checkpoints) and the SFC+ff / PD+ff tuning problems built on the plant simulation.
//!
//! The GA half ([`Executor`], [`Problem`], [`operators`], [`checkpoint`]) knows nothing about
//! robots. The tuning half ([`tuning`]) encodes controllers as genomes (every genome a valid
//! sectorial SFC by construction, docs/sfc.md §4), scores them with one simulation each
//! (`sim::SimPlan::metrics`) under the cost of a tuning document (`sfc-tune/tuning@1`), and
//! turns the best genome back into a controller definition.

#![warn(missing_docs)]

pub mod bounds;
pub mod checkpoint;
pub mod executor;
pub mod operators;
pub mod tuning;

pub use bounds::{BoundHandling, Bounds};
pub use checkpoint::{CheckpointFile, FileCheckpoint, CHECKPOINT_FORMAT};
pub use executor::{
    evaluate, CheckpointSink, Executor, GaOutcome, GaSettings, GaState, GenerationStats, Observer,
    ObserverMode, Problem, Termination, TerminationReason,
};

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
    /// Reading, writing or matching a checkpoint failed.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}
