//! The problem document `sfc-tune/problem@1`: which tuning run's fitness `sfc-tune
//! evaluate` and the Python bindings score (docs/tuning.md §8.16). Loading it (and what it
//! names) is `sfc_tuning::LoadedProblem`.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// Format tag of problem documents.
pub const PROBLEM_FORMAT: &str = "sfc-tune/problem@1";

/// The problem document: which tuning run's fitness to evaluate. Paths are relative to the
/// document's folder; an absent scenario or tuning document is the embedded default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProblemDoc {
    /// Always `sfc-tune/problem@1`.
    #[schemars(extend("const" = PROBLEM_FORMAT))]
    pub format: String,
    /// Scenario file (sfc-tune/scenario@1); default: the embedded paper scenario.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario: Option<PathBuf>,
    /// Tuning document (sfc-tune/tuning@1): cost, search space and its encoding; default:
    /// the embedded one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tuning: Option<PathBuf>,
    /// The controller kind whose search space the genomes live in: `sfc` or `pd`.
    pub controller: ProblemKind,
    /// Joint-by-joint: the genome holds this joint's parameters only (1-based); the others
    /// come from `base`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint: Option<usize>,
    /// The controller whose other joints stay fixed with `joint`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<PathBuf>,
}

/// The controller kind of a problem document.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ProblemKind {
    /// SFC+ff (the tuning document's `sfc` search space).
    Sfc,
    /// PD+ff (the tuning document's `pd` search space).
    Pd,
}

/// The JSON Schema of [`ProblemDoc`].
pub fn problem_schema() -> serde_json::Value {
    serde_json::to_value(schemars::schema_for!(ProblemDoc)).unwrap_or_default()
}
