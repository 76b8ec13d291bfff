//! The versioned JSON documents of sfc-tune. Inputs (controller definitions, scenarios,
//! tuning documents, problem documents): parsing with unknown fields rejected, validation
//! that names the file, the field and the violated rule, and construction of the library
//! objects (`sfc::Sfc`, `sim::SimPlan`) they describe. Outputs (`metrics@1`,
//! `comparison@1`, `check@1`, `dynamics@1`, `robustness@1`, the checkpoints): the one type
//! each command serialises, with its JSON Schema and its text form where it has one.
//! [`KINDS`] lists every kind with its format tag and schema.

mod anyplan;
mod certify;
mod check;
mod controller;
mod dynamics;
mod error;
pub mod fixtures;
mod metrics;
mod parse;
mod problem;
mod robustness;
mod scenario;
mod schema;
pub mod tuning;
pub mod variants;

pub use anyplan::{AnyPlan, PlanVisitor, MAX_DOF};
pub use certify::{certify_design, check_design};
pub use check::{unsupported_text, CheckDoc, JointCheck, Violation, CHECK_FORMAT};
pub use controller::{
    load_controller, AnyController, ControllerBody, ControllerDoc, CONTROLLER_FORMAT,
};
pub use dynamics::{DynamicsDoc, DYNAMICS_FORMAT};
pub use error::DocError;
/// The GA's checkpoint file, `sfc-tune/checkpoint@1`: typed in the `ga` crate (which must
/// stand alone, checkpoints included), listed here with the other kinds.
pub use ga::checkpoint::{checkpoint_schema, CheckpointFile, RunCheckpoint, CHECKPOINT_FORMAT};
pub use metrics::{
    has_increments, metric_notes, metric_rows, metrics_table, ComparisonDoc, ComparisonEntry,
    MetricRow, MetricsDoc, RowKind, COMPARISON_FORMAT, METRICS_FORMAT,
};
pub use parse::canonical_digest;
pub use problem::{problem_schema, ProblemDoc, ProblemKind, PROBLEM_FORMAT};
pub use robustness::{
    ControllerRobustness, Distribution, MetricDistribution, RobustnessDoc, ROBUSTNESS_FORMAT,
};
pub use scenario::{
    load_scenario, ArmParamsDoc, ChainDoc, InitialStateDoc, IntegratorDoc, LoadedScenario, ModeDoc,
    ModelDoc, ModelParams, PlantDoc, QuinticJointDoc, ScenarioDoc, SimulationDoc, TrajectoryDoc,
    TrajectoryJointDoc, SCENARIO_FORMAT,
};
pub use schema::{
    check_schema, comparison_schema, controller_schema, dynamics_schema, kind, metrics_schema,
    robustness_schema, scenario_schema, DocumentKind, KINDS,
};
pub use tuning::cost::{CostBreakdown, CostSpec, GainCap, SaturationMeasure};
pub use tuning::objectives::{
    pareto_checkpoint_schema, FrontSet, Objective, ObjectiveInputs, ObjectivesSpec,
    ParetoCheckpoint, ParetoRunState, OBJECTIVES, PARETO_CHECKPOINT_FORMAT,
};
pub use tuning::robust::{Aggregate, RobustSpec, MAX_VARIANTS};
pub use tuning::{
    default_tuning_text, tuning_schema, GeneScale, LoadedTuning, PdJointSpace, PdSpace, Range,
    SfcJointSpace, SfcSpace, TuningDoc, DEFAULT_TUNING_NAME, TUNING_FORMAT,
};

/// Maps a field of `sfc::SfcSpec` to the name it has in controller documents
/// (`x1_supports` is `position_error_supports_deg`, ...); other names are returned as given.
pub fn doc_field(sfc_field: &str) -> &str {
    match sfc_field {
        "x1_supports" => "position_error_supports_deg",
        "x2_supports" => "velocity_error_supports_deg_s",
        "singletons" => "output_singletons_nm",
        other => other,
    }
}

#[cfg(test)]
mod tests;
