//! The `objectives` section of a tuning document (docs/tuning.md §8.17): the named
//! objectives taken from the cost terms ([`CostBreakdown`]) that a multi-objective search
//! minimises, and the checkpoint document of such a search, `sfc-tune/pareto-checkpoint@1`.
//!
//! Every objective is one term of the tuning document's cost J (§8.8) with the document's
//! weights, summed over joints, so it is dimensionless like J; `total` is J itself. A run
//! whose simulation fails (or whose genome gives no controller) scores `diverged_cost` in
//! every objective, so it is dominated by every completed run.
//!
//! `robust` is the one objective that is not a term of the nominal run: with a `robust`
//! section, it is that section's aggregate of J over the plant variants, the fitness a
//! robust single-objective run minimises (docs/tuning.md §8.17).

use ga::pareto::Archive;
use ga::Nsga2State;
use serde::{Deserialize, Serialize};

use super::cost::{CostBreakdown, CostSpec};
use crate::DocError;

/// One objective: a term of the cost J (docs/tuning.md §8.8), with the document's weights.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// sum_i a_i rms_e_i: RMS tracking error over the whole run (a_i per deg).
    RmsError,
    /// sum_i b_i rms_e_ss_i: steady-state RMS tracking error (b_i per deg).
    RmsErrorSs,
    /// sum_i c_i rms_tau_i / L_i: RMS applied torque relative to the limit.
    RmsTorque,
    /// sum_i d_i rms_dtau_i / L_i: RMS torque increment between controller samples relative
    /// to the limit (a scenario with a rig, and `cost.torque_increment_weight`).
    TorqueIncrement,
    /// sum_i s_i sat_i: the saturated fraction of the samples.
    Saturation,
    /// sum_i p_i max(0, max|tau_i| / L_i - rho): the peak torque above rho L_i.
    PeakTorque,
    /// The gain-cap penalty (`cost.gain_cap`).
    GainCap,
    /// J itself.
    Total,
    /// The `robust` section's aggregate (mean, worst, CVaR or mean + k std) of J over its
    /// plant variants (only with a `robust` section).
    Robust,
    /// sum_i Kp_i, N m/rad: the controller's stiffness at the origin (PD+ff: the gains kp;
    /// SFC+ff: each map's local gain, the larger one-sided slope of phi in q~ at 0).
    #[serde(rename = "local_kp_nm_rad")]
    LocalKp,
    /// sum_i Kv_i, N m s/rad: the damping gain at the origin (PD+ff: kv; SFC+ff: the larger
    /// one-sided slope of phi in q~' at 0), the gain that amplifies velocity noise.
    #[serde(rename = "local_kv_nm_s_rad")]
    LocalKv,
}

/// What an objective row needs beside the nominal run's cost terms ([`Objective::of`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObjectiveInputs {
    /// The robust aggregate (objective `robust`), if computed.
    pub robust: Option<f64>,
    /// (sum_i Kp_i in N m/rad, sum_i Kv_i in N m s/rad), if computed.
    pub gains: Option<(f64, f64)>,
}

/// Every objective, in the order of [`Objective::name`]'s documentation.
pub const OBJECTIVES: [Objective; 11] = [
    Objective::RmsError,
    Objective::RmsErrorSs,
    Objective::RmsTorque,
    Objective::TorqueIncrement,
    Objective::Saturation,
    Objective::PeakTorque,
    Objective::GainCap,
    Objective::Total,
    Objective::Robust,
    Objective::LocalKp,
    Objective::LocalKv,
];

impl Objective {
    /// The name used in documents, on the command line and in the CSV header.
    pub fn name(self) -> &'static str {
        match self {
            Objective::RmsError => "rms_error",
            Objective::RmsErrorSs => "rms_error_ss",
            Objective::RmsTorque => "rms_torque",
            Objective::TorqueIncrement => "torque_increment",
            Objective::Saturation => "saturation",
            Objective::PeakTorque => "peak_torque",
            Objective::GainCap => "gain_cap",
            Objective::Total => "total",
            Objective::Robust => "robust",
            Objective::LocalKp => "local_kp_nm_rad",
            Objective::LocalKv => "local_kv_nm_s_rad",
        }
    }

    /// The objective named `name`, if any.
    pub fn parse(name: &str) -> Option<Objective> {
        OBJECTIVES.into_iter().find(|o| o.name() == name)
    }

    /// Its value for the cost terms `b` of the nominal run under `cost` and the inputs `x`
    /// (the robust aggregate for [`Objective::Robust`], the gain sums for the local gains):
    /// the term (dimensionless; the gains in their units), or `diverged_cost` for a failed
    /// simulation (and where the input it needs is absent).
    pub fn of(self, b: &CostBreakdown, x: &ObjectiveInputs, cost: &CostSpec) -> f64 {
        let missing = cost.diverged_cost;
        match self {
            Objective::Robust => x.robust.unwrap_or(missing),
            _ if b.diverged => missing,
            Objective::LocalKp => x.gains.map_or(missing, |g| g.0),
            Objective::LocalKv => x.gains.map_or(missing, |g| g.1),
            Objective::RmsError => b.rms_error,
            Objective::RmsErrorSs => b.rms_error_ss,
            Objective::RmsTorque => b.rms_torque,
            Objective::TorqueIncrement => b.torque_increment,
            Objective::Saturation => b.saturation,
            Objective::PeakTorque => b.peak_torque,
            Objective::GainCap => b.gain_cap,
            Objective::Total => b.total,
        }
    }

    /// Whether this objective is one of the local gains (computed from the controller, not
    /// from a simulation).
    pub fn is_gain(self) -> bool {
        matches!(self, Objective::LocalKp | Objective::LocalKv)
    }

    /// Why `cost` makes this objective identically 0, if it does (all its weights 0, or no
    /// gain cap).
    fn off_in(self, cost: &CostSpec) -> Option<&'static str> {
        let zero = |w: &[f64]| w.iter().all(|&x| x == 0.0);
        match self {
            Objective::RmsError if zero(&cost.rms_error_weight) => {
                Some("cost.rms_error_weight is 0 on every joint")
            }
            Objective::RmsErrorSs if zero(&cost.rms_error_ss_weight) => {
                Some("cost.rms_error_ss_weight is 0 on every joint")
            }
            Objective::RmsTorque if zero(&cost.rms_torque_weight) => {
                Some("cost.rms_torque_weight is 0 on every joint")
            }
            Objective::TorqueIncrement if zero(&cost.torque_increment_weight) => Some(
                "cost.torque_increment_weight is absent or 0 on every joint (and only a scenario with a rig has torque increments)",
            ),
            Objective::Saturation if zero(&cost.saturation_weight) => {
                Some("cost.saturation_weight is 0 on every joint")
            }
            Objective::PeakTorque if zero(&cost.peak_torque_weight) => {
                Some("cost.peak_torque_weight is 0 on every joint")
            }
            Objective::GainCap if cost.gain_cap.is_none() => Some("the cost has no gain_cap"),
            _ => None,
        }
    }
}

/// The `objectives` section of a tuning document: a multi-objective search with NSGA-II
/// over named cost terms instead of the single-objective search of `ga` (docs/tuning.md
/// §8.17). The operators, crossover probability, bound handling and seed are the `ga`
/// section's; the budget is each kind's `termination` (`max_generations`, and
/// `max_evaluations` when given).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectivesSpec {
    /// The objectives to minimise, 2 to 4 distinct names of [`Objective`].
    pub names: Vec<Objective>,
    /// NSGA-II's population N (even, >= 4); default: `ga.population`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<usize>,
    /// Which designs make the written front; default [`FrontSet::Archive`].
    #[serde(default, skip_serializing_if = "FrontSet::is_archive")]
    pub front: FrontSet,
}

/// The designs a multi-objective run writes as its front (docs/tuning.md §8.17).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum FrontSet {
    /// Every distinct non-dominated design evaluated during the whole run (an external
    /// archive, [`ga::pareto::Archive`]): no design the search found is lost to crowding,
    /// at no extra evaluation.
    #[default]
    Archive,
    /// The distinct non-dominated members of the final population only (at most N), as
    /// NSGA-II alone returns them.
    Population,
}

impl FrontSet {
    /// Whether this is the default, [`FrontSet::Archive`].
    pub fn is_archive(&self) -> bool {
        *self == FrontSet::Archive
    }

    /// Its name in documents and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            FrontSet::Archive => "archive",
            FrontSet::Population => "population",
        }
    }
}

impl ObjectivesSpec {
    /// Checks the names (2 to 4, distinct, not identically 0 under `cost`; `robust` exactly
    /// when the document has a robust section, `robust`) and the population; errors name the
    /// field (prefixed `objectives.`).
    pub fn validate(&self, source: &str, cost: &CostSpec, robust: bool) -> Result<(), DocError> {
        let e = crate::error::in_section(source, "objectives");
        if !(2..=4).contains(&self.names.len()) {
            return Err(e(
                "names",
                format!(
                    "needs 2 to 4 objectives (of {}), got {}",
                    OBJECTIVES.map(|o| o.name()).join(", "),
                    self.names.len()
                ),
            ));
        }
        for (i, o) in self.names.iter().enumerate() {
            if self.names[..i].contains(o) {
                return Err(e(
                    &format!("names[{i}]"),
                    format!("\"{}\" is given twice", o.name()),
                ));
            }
            if *o == Objective::Robust && !robust {
                return Err(e(
                    &format!("names[{i}]"),
                    "\"robust\" is the aggregate over the plant variants of a robust section, and the tuning document has none: add a robust section or choose another objective".into(),
                ));
            }
            if let Some(why) = o.off_in(cost) {
                return Err(e(
                    &format!("names[{i}]"),
                    format!(
                        "\"{}\" is 0 for every design: {why}; give it weights or choose another objective",
                        o.name()
                    ),
                ));
            }
        }
        if robust && !self.names.contains(&Objective::Robust) {
            return Err(e(
                "names",
                "the tuning document has a robust section, which a multi-objective run uses through the objective \"robust\": name it among the objectives, or remove the section".into(),
            ));
        }
        if let Some(p) = self.population {
            ga::nsga2::check_population(p).map_err(|m| e("population", m))?;
        }
        Ok(())
    }

    /// Parses `a,b,c` (the `--objectives` flag) into a section with the default population.
    pub fn from_list(list: &str) -> Result<ObjectivesSpec, String> {
        let names = list
            .split(',')
            .map(|s| {
                let s = s.trim();
                Objective::parse(s).ok_or_else(|| {
                    format!(
                        "unknown objective \"{s}\"; the objectives are {}",
                        OBJECTIVES.map(|o| o.name()).join(", ")
                    )
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(ObjectivesSpec {
            names,
            population: None,
            front: FrontSet::Archive,
        })
    }
}

/// The checkpoint file format of multi-objective runs.
pub const PARETO_CHECKPOINT_FORMAT: &str = "sfc-tune/pareto-checkpoint@1";

/// A multi-objective checkpoint file: per controller kind, the setup digest and the
/// NSGA-II state.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParetoCheckpoint {
    /// Always [`PARETO_CHECKPOINT_FORMAT`].
    #[schemars(extend("const" = PARETO_CHECKPOINT_FORMAT))]
    pub format: String,
    /// `"sfc"` / `"pd"` to their run.
    pub runs: std::collections::BTreeMap<String, ParetoRunState>,
}

/// The JSON Schema of multi-objective checkpoint files, generated from [`ParetoCheckpoint`].
pub fn pareto_checkpoint_schema() -> serde_json::Value {
    crate::schema::titled::<ParetoCheckpoint>(&format!(
        "sfc-tune multi-objective checkpoint ({PARETO_CHECKPOINT_FORMAT})"
    ))
}

/// One checkpointed multi-objective run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParetoRunState {
    /// The run's setup digest (`sfc_tuning::ParetoRun::digest`).
    pub digest: String,
    /// The NSGA-II state after the last completed generation.
    pub state: Nsga2State,
    /// The external archive after that generation: every distinct non-dominated design
    /// evaluated so far (absent in checkpoints written before the archive existed, which
    /// cannot resume a run whose front is the archive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub archive: Option<Archive>,
}
