//! The tuning cost: one number from a simulation's docs/simulation.md §7 metrics, the same for SFC+ff and
//! PD+ff, lower is better, always finite.
//!
//! ```text
//! J = sum_i [ a_i rms_e_i + b_i rms_e_ss_i + c_i rms_tau_i / L_i
//!             + s_i sat_i + p_i max(0, max|tau_i| / L_i - rho) ]        (simulation completed)
//! J = diverged_cost                                                    (SimError or invalid)
//! ```
//! rms_e, rms_e_ss in deg (all samples / t >= steady-state start), rms_tau and max|tau| the
//! applied torque in N m, L_i the joint's actuator limit (scenario), sat_i the fraction of
//! samples whose commanded torque exceeded L_i.
//!
//! Default weights (fixtures/tuning/default.json) and why:
//! - a = 1 /deg: the total RMS error is dominated by the transient from the 90 deg initial
//!   error, about 10-20 deg for the paper's controllers; it rewards a fast, well-damped
//!   approach within the torque limits.
//! - b = 5 /deg: the steady-state RMS error is what the feedforward + feedback design is for
//!   (the paper's headline figures); it is 10-30 times smaller than the total, so it gets a
//!   larger weight to count about as much.
//! - c = 1: RMS torque relative to the limit (0.3-0.5 for the paper's controllers, mostly
//!   gravity and feedforward) is a mild effort term that discourages gains which buy no
//!   accuracy.
//! - s = 100: 1 % of the run in saturation costs as much as 1 deg of RMS error; the paper's
//!   tuned controllers practically never saturate (docs/tuning.md §8).
//! - p = 0, rho = 1: the peak term is off by default (applied torque never exceeds the limit,
//!   so with rho = 1 it is 0 anyway); set rho < 1 and p > 0 to demand a torque margin.
//! - diverged_cost = 1e4: far above any completed run (which cost tens), finite so the GA's
//!   statistics stay finite.

use serde::{Deserialize, Serialize};
use sim::{JointMetrics, SimError};

use crate::TuneError;

/// Cost weights of a tuning document (see the module docs for the formula and defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CostSpec {
    /// a_i, per deg of RMS position error over the whole run, per joint.
    pub rms_error_weight: Vec<f64>,
    /// b_i, per deg of steady-state RMS position error, per joint.
    pub rms_error_ss_weight: Vec<f64>,
    /// c_i, per unit of RMS applied torque / actuator limit, per joint.
    pub rms_torque_weight: Vec<f64>,
    /// s_i, per unit of saturated fraction (0..1) of the samples, per joint.
    pub saturation_weight: Vec<f64>,
    /// p_i, per unit of max |applied torque| / limit above `peak_torque_ratio`, per joint.
    pub peak_torque_weight: Vec<f64>,
    /// rho, the torque ratio above which the peak term starts (0 < rho <= 1).
    pub peak_torque_ratio: f64,
    /// Cost of a simulation that failed (diverged) or a genome that gave no controller.
    pub diverged_cost: f64,
}

/// The cost and its terms (summed over joints), for reports and provenance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CostBreakdown {
    /// J.
    pub total: f64,
    /// sum a_i rms_e_i.
    pub rms_error: f64,
    /// sum b_i rms_e_ss_i.
    pub rms_error_ss: f64,
    /// sum c_i rms_tau_i / L_i.
    pub rms_torque: f64,
    /// sum s_i sat_i.
    pub saturation: f64,
    /// sum p_i max(0, max|tau_i| / L_i - rho).
    pub peak_torque: f64,
    /// Whether the simulation failed (then `total` = `diverged_cost`, terms 0).
    pub diverged: bool,
}

impl CostSpec {
    /// Checks weights (finite, >= 0), lengths (equal), rho in (0, 1] and a positive finite
    /// divergence cost; errors name the field (prefixed `cost.`).
    pub fn validate(&self, source: &str) -> Result<(), TuneError> {
        let e = |field: &str, message: String| TuneError::Tuning {
            source_name: source.to_string(),
            field: format!("cost.{field}"),
            message,
        };
        let n = self.rms_error_weight.len();
        if n == 0 {
            return Err(e("rms_error_weight", "needs one weight per joint".into()));
        }
        for (name, w) in [
            ("rms_error_weight", &self.rms_error_weight),
            ("rms_error_ss_weight", &self.rms_error_ss_weight),
            ("rms_torque_weight", &self.rms_torque_weight),
            ("saturation_weight", &self.saturation_weight),
            ("peak_torque_weight", &self.peak_torque_weight),
        ] {
            if w.len() != n {
                return Err(e(
                    name,
                    format!("has {} weights but rms_error_weight has {n}", w.len()),
                ));
            }
            if let Some((k, x)) = w
                .iter()
                .enumerate()
                .find(|(_, x)| !(x.is_finite() && **x >= 0.0))
            {
                return Err(e(
                    &format!("{name}[{k}]"),
                    format!("must be finite and >= 0, got {x}"),
                ));
            }
        }
        if !(self.peak_torque_ratio > 0.0 && self.peak_torque_ratio <= 1.0) {
            return Err(e(
                "peak_torque_ratio",
                format!("must be in (0, 1], got {}", self.peak_torque_ratio),
            ));
        }
        if !(self.diverged_cost.is_finite() && self.diverged_cost > 0.0) {
            return Err(e(
                "diverged_cost",
                format!("must be finite and > 0, got {}", self.diverged_cost),
            ));
        }
        Ok(())
    }

    /// Number of joints the weights are for.
    pub fn joints(&self) -> usize {
        self.rms_error_weight.len()
    }

    /// J of completed metrics (`joints` in joint order, `limits` in N m).
    pub fn of_metrics(&self, joints: &[JointMetrics], limits: &[f64]) -> f64 {
        self.breakdown(joints, limits).total
    }

    /// J and its terms.
    pub fn breakdown(&self, joints: &[JointMetrics], limits: &[f64]) -> CostBreakdown {
        let mut b = CostBreakdown {
            total: 0.0,
            rms_error: 0.0,
            rms_error_ss: 0.0,
            rms_torque: 0.0,
            saturation: 0.0,
            peak_torque: 0.0,
            diverged: false,
        };
        for (i, m) in joints.iter().enumerate() {
            let l = limits[i];
            // An infinite limit disables the relative torque terms.
            let rel = |x: f64| if l.is_finite() { x / l } else { 0.0 };
            b.rms_error += self.rms_error_weight[i] * m.rms_error_deg;
            b.rms_error_ss += self.rms_error_ss_weight[i] * m.rms_error_ss_deg;
            b.rms_torque += self.rms_torque_weight[i] * rel(m.rms_torque);
            b.saturation += self.saturation_weight[i] * m.saturated_fraction;
            b.peak_torque += self.peak_torque_weight[i]
                * (rel(m.max_abs_torque) - self.peak_torque_ratio).max(0.0);
        }
        b.total = b.rms_error + b.rms_error_ss + b.rms_torque + b.saturation + b.peak_torque;
        if !b.total.is_finite() {
            return self.diverged();
        }
        b
    }

    /// The breakdown of a failed simulation.
    pub fn diverged(&self) -> CostBreakdown {
        CostBreakdown {
            total: self.diverged_cost,
            rms_error: 0.0,
            rms_error_ss: 0.0,
            rms_torque: 0.0,
            saturation: 0.0,
            peak_torque: 0.0,
            diverged: true,
        }
    }

    /// J of a simulation result: metrics, or `diverged_cost` for any [`SimError`].
    pub fn of_result<const N: usize>(
        &self,
        r: &Result<sim::Metrics<N>, SimError>,
        limits: &[f64],
    ) -> f64 {
        match r {
            Ok(m) => self.of_metrics(&m.joints, limits),
            Err(_) => self.diverged_cost,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jm(e: f64, ess: f64, tau: f64, max: f64, sat: f64) -> JointMetrics {
        JointMetrics {
            rms_error_deg: e,
            rms_error_ss_deg: ess,
            rms_torque: tau,
            rms_torque_ss: tau,
            max_abs_torque: max,
            saturated_fraction: sat,
            overshoot_pct: 0.0,
            rise_time_s: None,
            settling_time_s: None,
            rms_torque_increment_nm: None,
        }
    }

    fn spec() -> CostSpec {
        CostSpec {
            rms_error_weight: vec![1.0, 2.0],
            rms_error_ss_weight: vec![5.0, 5.0],
            rms_torque_weight: vec![1.0, 1.0],
            saturation_weight: vec![100.0, 100.0],
            peak_torque_weight: vec![10.0, 10.0],
            peak_torque_ratio: 0.9,
            diverged_cost: 1e4,
        }
    }

    #[test]
    fn hand_computed_cost() {
        // Joint 1: 1*10 + 5*0.5 + 75/150 + 100*0 + 10*max(0, 120/150 - 0.9) = 13.
        // Joint 2: 2*4 + 5*0.2 + 3/15 + 100*0.01 + 10*(15/15 - 0.9) = 11.2.
        let m = [
            jm(10.0, 0.5, 75.0, 120.0, 0.0),
            jm(4.0, 0.2, 3.0, 15.0, 0.01),
        ];
        let b = spec().breakdown(&m, &[150.0, 15.0]);
        assert!((b.total - 24.2).abs() < 1e-12, "{b:?}");
        assert!((b.peak_torque - 1.0).abs() < 1e-12);
        assert!(!b.diverged);
        let r: Result<sim::Metrics<2>, SimError> = Err(SimError::Diverged { t: 1.0, joint: 0 });
        assert_eq!(spec().of_result(&r, &[150.0, 15.0]), 1e4);
    }

    #[test]
    fn validation_names_fields() {
        let mut s = spec();
        s.saturation_weight = vec![1.0];
        let e = s.validate("t.json").unwrap_err().to_string();
        assert!(e.contains("cost.saturation_weight"), "{e}");
        let mut s = spec();
        s.rms_torque_weight[1] = -1.0;
        let e = s.validate("t.json").unwrap_err().to_string();
        assert!(e.contains("cost.rms_torque_weight[1]"), "{e}");
        let mut s = spec();
        s.diverged_cost = f64::INFINITY;
        assert!(s.validate("t").is_err());
    }
}
