//! The versioned JSON documents of sfc-tune (controller definitions, scenarios): parsing with
//! unknown fields rejected, validation that names the file, the field and the violated rule,
//! and construction of the library objects (`sfc::Sfc`, `sim::SimPlan`) they describe.

mod anyplan;
mod controller;
mod error;
pub mod fixtures;
mod parse;
mod scenario;
mod schema;

pub use anyplan::{AnyPlan, PlanVisitor, MAX_DOF};
pub use controller::{
    load_controller, AnyController, ControllerBody, ControllerDoc, CONTROLLER_FORMAT,
};
pub use error::DocError;
pub use parse::canonical_digest;
pub use scenario::{
    load_scenario, ArmParamsDoc, ChainDoc, ConventionDoc, InitialStateDoc, IntegratorDoc, LinkDoc,
    LoadedScenario, ModeDoc, ModelDoc, ModelParams, PaperPlan, PlantDoc, QuinticJointDoc,
    ScenarioDoc, SimulationDoc, TrajectoryDoc, TrajectoryJointDoc, SCENARIO_FORMAT,
};
pub use schema::{controller_schema, scenario_schema};
