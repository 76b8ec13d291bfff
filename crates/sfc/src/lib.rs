//! Sectorial fuzzy controller (SFC) maps of docs/sfc.md §4: membership families, rule tables,
//! a validated [`Sfc`] with an allocation-free four-rule evaluation of `phi`, and
//! ([`analysis`]) the per-map checks of properties P1..P6 and the stability constants.
//!
//! Units: the inputs of [`Sfc::phi`] are the position error `x1` in degrees and the velocity
//! error `x2` in degrees per second (docs/control-laws.md §3, Decision "units"); the output is in N m.
//! The analysis module converts to SI (rad, rad/s) as docs/stability.md §5 decides.
//!
//! Entry points: [`SfcSpec`] (plain data) -> [`Sfc::new`] (validates every sectorial
//! condition, or returns an [`SfcError`] naming condition, field, input and values; use
//! [`check_spec`] for the full list) -> [`Sfc::phi`] (or [`SfcLanes::phi`] for K maps at once). [`analysis::analyse`] bundles the
//! property checks, constants, inert parameters and local gains of one SFC; its parts
//! ([`analysis::check_properties`], [`analysis::constants`], ...) also accept a
//! [`analysis::Probe`] built from an unvalidated spec or any closure.

#![warn(missing_docs)]

pub mod analysis;
mod error;
mod lanes;
mod map;
pub mod numfmt;
mod spec;
#[cfg(test)]
mod test_rng;

pub use error::SfcError;
pub use lanes::SfcLanes;
pub use map::Sfc;
pub use spec::{check_spec, paper_rule_table, set_labels, Family, Inference, Input, SfcSpec};
