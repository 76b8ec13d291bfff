//! SVG figures of sfc-tune, written directly as text (no external programs, no font files:
//! text uses the viewer's generic sans-serif). Every figure is a pure function of its data:
//! same input, same bytes.
//!
//! - [`tracking_figures`]: per joint, desired vs actual position, position error (full run and
//!   a second panel zoomed on the steady state), applied torque with the actuator limits; one
//!   curve per controller (the paper's Figures 13 to 24).
//! - [`sfc_figures`]: one joint's SFC: membership functions of both inputs, output
//!   singletons, and the control surface phi(x1, x2) as a heat map with a colour bar.
//! - [`convergence_svg`]: a GA history (generation vs best / mean / median cost, log y).
//! - [`pareto_svg`]: a Pareto front of `tune --objectives` (parallel coordinates, scatter plots).
//! - [`chart`]: the small line-chart engine underneath (axes, ticks, legends, heat maps).

#![warn(missing_docs)]

pub mod chart;
mod figures;
pub mod html;
pub mod pareto;
pub mod report;

pub use chart::{Figure, HLine, Heat, Panel, Series, SeriesKind};
pub use figures::{
    convergence_svg, histogram_svg, parse_history_csv, sfc_figures, tracking_figures,
    ConvergencePoint, PlotError, PALETTE,
};
pub use pareto::{pareto_svg, MarkedDesign};

#[cfg(test)]
mod tests;
