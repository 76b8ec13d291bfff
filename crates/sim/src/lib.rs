//! Closed-loop simulation of robot arms under PD+ff and SFC+ff control (docs/control-laws.md,
//! docs/simulation.md).
//!
//! All quantities are SI (rad, rad/s, N m, s) unless a name ends in `_deg`. The arms and
//! trajectories come from the `robot` crate.
//!
//! - [`tableau`] and [`integrator`]: Butcher tableaux and explicit Runge-Kutta steps
//!   (fixed-step Dormand-Prince 5 "ode5", RK4, adaptive Dormand-Prince 4(5)).
//! - [`controller`]: the feedback parts of (11) and (16) behind [`Controller`].
//! - [`sim`]: [`SimPlan`], the precomputed, shareable simulation of one scenario.
//! - [`batch`]: several controllers of one plan simulated in lockstep (GA fitness).
//! - [`metrics`]: the per-joint figures of docs/simulation.md.
//! - [`rig`]: sensing, actuation and friction between the sampled law and the arm
//!   (docs/rig.md §9.3).
//! - `testing` (hidden): the fixtures this crate's tests and benches share.

#![warn(missing_docs)]

pub mod batch;
pub mod controller;
pub mod integrator;
pub mod metrics;
pub mod rig;
pub mod sim;
pub mod tableau;
/// Fixtures for tests and benches (the `testing` feature; not part of the API).
#[cfg(any(test, feature = "testing"))]
#[doc(hidden)]
pub mod testing;

pub use controller::{Controller, PdFf, SfcFf};
pub use integrator::State;
pub use metrics::{JointMetrics, Metrics};
pub use rig::{JointRig, Rig};
pub use sim::{ControllerMode, IntegratorKind, SimConfig, SimError, SimLog, SimOutput, SimPlan};
