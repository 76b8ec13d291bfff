//! The robustness document `sfc-tune/robustness@1` (`robustness --json`): the distribution of
//! the tuning cost and of each metric of several controllers over held-out plant variants
//! (docs/rig.md §9.6).

use schemars::JsonSchema;
use serde::Serialize;

/// Format tag of [`RobustnessDoc`].
pub const ROBUSTNESS_FORMAT: &str = "sfc-tune/robustness@1";

/// Summary statistics of one quantity over the variants.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Distribution {
    /// Arithmetic mean.
    pub mean: f64,
    /// Median (mean of the two middle values for an even count).
    pub median: f64,
    /// 90th percentile, nearest rank: the `ceil(0.9 n)`-th smallest value.
    pub p90: f64,
    /// Largest value.
    pub worst: f64,
}

impl Distribution {
    /// The statistics of `values` (not empty; non-finite values sort last).
    pub fn of(values: &[f64]) -> Distribution {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let rank = ((0.9 * n as f64).ceil() as usize).clamp(1, n);
        Distribution {
            mean: v.iter().sum::<f64>() / n as f64,
            median: ga::step::median_of_sorted(&v),
            p90: v[rank - 1],
            worst: v[n - 1],
        }
    }
}

/// One metric of one joint over the variants that completed.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MetricDistribution {
    /// Joint, 1-based.
    pub joint: usize,
    /// Metric name as in `sfc-tune/metrics@1` (e.g. `rms_error_ss_deg`).
    pub metric: String,
    /// Its distribution.
    pub distribution: Distribution,
}

/// One controller over the variants.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerRobustness {
    /// Controller name.
    pub controller: String,
    /// The definition's path as given.
    pub file: String,
    /// The cost of every variant, in variant order (a diverged run costs the tuning
    /// document's `diverged_cost`).
    pub costs: Vec<f64>,
    /// Variants whose simulation failed.
    pub diverged: usize,
    /// The cost's distribution.
    pub cost: Distribution,
    /// Each metric's distribution over the completed variants.
    pub metrics: Vec<MetricDistribution>,
}

/// `sfc-tune/robustness@1`.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RobustnessDoc {
    /// Format tag, [`ROBUSTNESS_FORMAT`].
    #[schemars(extend("const" = ROBUSTNESS_FORMAT))]
    pub format: &'static str,
    /// Scenario name or source.
    pub scenario: String,
    /// Tuning document (cost and perturbations) source.
    pub tuning: String,
    /// Number of variants.
    pub variants: usize,
    /// Seed the variants were drawn with.
    pub seed: u64,
    /// One entry per controller, in command-line order.
    pub controllers: Vec<ControllerRobustness>,
}

impl RobustnessDoc {
    /// The text report of `robustness` (without `--json`): one column per controller,
    /// mean / median / p90 / worst of the cost and of each metric, and the diverged count.
    pub fn table(&self) -> String {
        let d = self;
        let names: Vec<&str> = d
            .controllers
            .iter()
            .map(|c| c.controller.as_str())
            .collect();
        let w = names
            .iter()
            .map(|n| n.chars().count())
            .max()
            .unwrap_or(8)
            .max(12);
        let mut s = format!(
        "Robustness of {} controller(s) over {} plant variants (seed {}) of {}\ncost and perturbations: {}\n{:<12}",
        names.len(),
        d.variants,
        d.seed,
        d.scenario,
        d.tuning,
        ""
    );
        for n in &names {
            s.push_str(&format!("  {n:>w$}"));
        }
        s.push('\n');
        let stat_rows =
            |s: &mut String, title: &str, dists: Vec<Option<&Distribution>>, dec: usize| {
                s.push_str(title);
                s.push('\n');
                for (label, get) in [
                    (
                        "mean",
                        (|x: &Distribution| x.mean) as fn(&Distribution) -> f64,
                    ),
                    ("median", |x| x.median),
                    ("p90", |x| x.p90),
                    ("worst", |x| x.worst),
                ] {
                    s.push_str(&format!("  {label:<10}"));
                    for dist in &dists {
                        let cell = dist.map_or("-".to_string(), |x| format!("{:.dec$}", get(x)));
                        s.push_str(&format!("  {cell:>w$}"));
                    }
                    s.push('\n');
                }
            };
        stat_rows(
            &mut s,
            "cost",
            d.controllers.iter().map(|c| Some(&c.cost)).collect(),
            4,
        );
        s.push_str(&format!("  {:<10}", "diverged"));
        for c in &d.controllers {
            s.push_str(&format!("  {:>w$}", c.diverged));
        }
        s.push('\n');
        let first = d
            .controllers
            .first()
            .map(|c| c.metrics.as_slice())
            .unwrap_or(&[]);
        for m in first {
            let dists = d
                .controllers
                .iter()
                .map(|c| {
                    c.metrics
                        .iter()
                        .find(|x| x.joint == m.joint && x.metric == m.metric)
                        .map(|x| &x.distribution)
                })
                .collect();
            stat_rows(&mut s, &format!("{} joint {}", m.metric, m.joint), dists, 4);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distribution_by_hand() {
        let d = Distribution::of(&[5.0, 1.0, 4.0, 2.0, 3.0, 10.0, 7.0, 6.0, 9.0, 8.0]);
        assert_eq!(d.mean, 5.5);
        assert_eq!(d.median, 5.5);
        assert_eq!(d.p90, 9.0);
        assert_eq!(d.worst, 10.0);
        let odd = Distribution::of(&[3.0, 1.0, 2.0]);
        assert_eq!((odd.median, odd.p90, odd.worst), (2.0, 3.0, 3.0));
    }
}
