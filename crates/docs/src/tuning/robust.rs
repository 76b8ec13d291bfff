//! The `robust` section of a tuning document (docs/rig.md §9.6): a candidate's cost over K
//! plant variants drawn once (common random numbers: every candidate of every generation
//! sees the same variants), aggregated into one number.

use crate::variants::Perturbation;
use crate::DocError;
use serde::{Deserialize, Serialize};

/// How the K costs of one candidate become one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Aggregate {
    // `Mean` and `Worst` are empty struct variants, not unit variants, so that another field
    // beside `kind` is refused (serde ignores those of a unit variant).
    /// The mean cost.
    Mean {},
    /// The largest cost.
    Worst {},
    /// Conditional value at risk: the mean of the worst `(1 - level)` fraction of the costs
    /// (at least one), `0 <= level < 1`; 0 is the mean, near 1 the worst.
    Cvar {
        /// Quantile level alpha.
        level: f64,
    },
    /// `mean + factor * std` (population standard deviation), `factor >= 0`.
    MeanPlusStd {
        /// Weight of the standard deviation.
        factor: f64,
    },
}

impl Aggregate {
    /// The aggregate of `costs` (not empty); `scratch` is reused for sorting.
    pub fn of(&self, costs: &[f64], scratch: &mut Vec<f64>) -> f64 {
        let n = costs.len() as f64;
        let mean = costs.iter().sum::<f64>() / n;
        match *self {
            Aggregate::Mean {} => mean,
            Aggregate::Worst {} => costs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            Aggregate::Cvar { level } => {
                scratch.clear();
                scratch.extend_from_slice(costs);
                scratch.sort_by(|a, b| b.total_cmp(a));
                let m = (((1.0 - level) * n).ceil() as usize).clamp(1, costs.len());
                scratch[..m].iter().sum::<f64>() / m as f64
            }
            Aggregate::MeanPlusStd { factor } => {
                let var = costs.iter().map(|c| (c - mean) * (c - mean)).sum::<f64>() / n;
                mean + factor * var.sqrt()
            }
        }
    }
}

/// Largest number of plant variants of a robust tuning (each one is a full simulation per
/// candidate and a precomputed plan of about 1 MB for the paper's protocol).
pub const MAX_VARIANTS: usize = 4096;

/// The `robust` section of a tuning document.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobustSpec {
    /// K, the number of drawn plant variants (1..=4096).
    pub variants: usize,
    /// Seed of the variant generator (independent of the GA's seed).
    pub seed: u64,
    /// Also score every candidate on the unperturbed scenario (K + 1 costs).
    #[serde(default)]
    pub include_nominal: bool,
    /// How the costs are aggregated.
    pub aggregate: Aggregate,
    /// The perturbed parameters and their distributions.
    pub parameters: Vec<Perturbation>,
}

impl RobustSpec {
    /// Checks counts and the aggregate's parameter (the perturbations are checked against
    /// the scenario's joints when the variants are drawn).
    pub fn validate(&self, source: &str) -> Result<(), DocError> {
        let e = crate::error::in_section(source, "robust");
        if !(1..=MAX_VARIANTS).contains(&self.variants) {
            return Err(e(
                "variants",
                format!("must be in 1..={MAX_VARIANTS}, got {}", self.variants),
            ));
        }
        match self.aggregate {
            Aggregate::Cvar { level } if !(0.0..1.0).contains(&level) => Err(e(
                "aggregate.level",
                format!("must be in [0, 1), got {level}"),
            )),
            Aggregate::MeanPlusStd { factor } if !(factor.is_finite() && factor >= 0.0) => Err(e(
                "aggregate.factor",
                format!("must be finite and >= 0, got {factor}"),
            )),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aggregates_by_hand() {
        let c = [4.0, 1.0, 3.0, 2.0, 10.0];
        let mut s = Vec::new();
        assert_eq!(Aggregate::Mean {}.of(&c, &mut s), 4.0);
        assert_eq!(Aggregate::Worst {}.of(&c, &mut s), 10.0);
        // Worst 40 % of 5 costs: the two largest, 10 and 4.
        assert_eq!(Aggregate::Cvar { level: 0.6 }.of(&c, &mut s), 7.0);
        assert_eq!(Aggregate::Cvar { level: 0.0 }.of(&c, &mut s), 4.0);
        assert_eq!(Aggregate::Cvar { level: 0.99 }.of(&c, &mut s), 10.0);
        // Population variance: (0 + 9 + 1 + 4 + 36) / 5 = 10.
        let m = Aggregate::MeanPlusStd { factor: 2.0 }.of(&c, &mut s);
        assert!((m - (4.0 + 2.0 * 10f64.sqrt())).abs() < 1e-12);
    }
}
