//! The `cost` section of a tuning document: the weights of the tuning cost, one number from a simulation's docs/simulation.md §7 metrics, the same for SFC+ff and
//! PD+ff, lower is better, always finite.
//!
//! ```text
//! J = sum_i [ a_i rms_e_i + b_i rms_e_ss_i + c_i rms_tau_i / L_i
//!             + s_i sat_i + p_i max(0, max|tau_i| / L_i - rho) ]        (simulation completed)
//! J = diverged_cost                                                    (SimError or invalid)
//! ```
//! rms_e, rms_e_ss in deg (all samples / t >= steady-state start), rms_tau and max|tau| the
//! applied torque in N m, L_i the joint's actuator limit (scenario), sat_i the fraction of
//! samples whose commanded torque exceeded L_i (`saturation_measure: "count"`, the default)
//! or, with `"excess_rms"`, the RMS over all samples of the commanded torque's excess over
//! the limit relative to it, `sqrt(mean_k max(|u_k| - L_i, 0)^2) / L_i`, which has no
//! 1/(N+1) steps (docs/tuning.md §8.8).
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
//!
//! Two optional terms for designs that must survive a rig (docs/rig.md §9.6), both off
//! unless given:
//!
//! ```text
//!   + sum_i d_i rms_dtau_i / L_i                                      (torque_increment_weight)
//!   + w sum_i [ max(0, Kp_i / Kp_cap_i - 1) + max(0, Kv_i / Kv_cap_i - 1) ]     (gain_cap)
//! ```
//! rms_dtau_i is the RMS torque increment between controller samples (a scenario with a
//! rig); Kp_i, Kv_i are the PD gains, or the SFC's local gains at the origin (the larger
//! one-sided slope). Suggested values: d = 10 (an increment RMS of 1 % of the limit per
//! sample costs 0.1, as much as 0.1 deg of RMS error), and caps a few times the gains that
//! are known to work on the arm (for the paper's arm Kp 2,000 / 200 N m/rad, Kv 300 / 30
//! N m s/rad, about three times the paper's SFC+ff local gains), with w = 10.

use serde::{Deserialize, Serialize};
use sim::JointMetrics;

use crate::DocError;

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
    /// s_i, per unit of the saturation figure sat_i (`saturation_measure`: by default the
    /// saturated fraction, 0..1, of the samples), per joint.
    pub saturation_weight: Vec<f64>,
    /// p_i, per unit of max |applied torque| / limit above `peak_torque_ratio`, per joint.
    pub peak_torque_weight: Vec<f64>,
    /// rho, the torque ratio above which the peak term starts (0 < rho <= 1).
    pub peak_torque_ratio: f64,
    /// Cost of a simulation that failed (diverged) or a genome that gave no controller.
    pub diverged_cost: f64,
    /// d_i, per unit of RMS torque increment between samples / actuator limit, per joint
    /// (empty: off; scenarios with a rig only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub torque_increment_weight: Vec<f64>,
    /// A penalty on gains above caps (absent: off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_cap: Option<GainCap>,
    /// What sat_i in the saturation term s_i sat_i measures (absent: `count`, not written
    /// then, so default documents and their outputs keep their bytes).
    #[serde(default, skip_serializing_if = "SaturationMeasure::is_count")]
    pub saturation_measure: SaturationMeasure,
}

/// The saturation figure sat_i of the cost's term s_i sat_i (docs/tuning.md §8.8).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum SaturationMeasure {
    /// The fraction (0..=1) of the samples whose commanded torque exceeded the limit
    /// ([`JointMetrics::saturated_fraction`]): a step of 1/(N+1) per saturated sample.
    #[default]
    Count,
    /// The RMS over all samples of the commanded torque's excess over the limit, relative
    /// to the limit, `sqrt(mean_k max(|u_k| - L, 0)^2) / L` (dimensionless,
    /// [`JointMetrics::rms_excess_ratio`]): continuous in the controller's parameters.
    ExcessRms,
}

impl SaturationMeasure {
    /// Whether this is the default, [`SaturationMeasure::Count`].
    pub fn is_count(&self) -> bool {
        *self == SaturationMeasure::Count
    }

    /// sat_i of joint metrics `m` under this measure (dimensionless).
    pub fn of(&self, m: &JointMetrics) -> f64 {
        match self {
            SaturationMeasure::Count => m.saturated_fraction,
            SaturationMeasure::ExcessRms => m.rms_excess_ratio,
        }
    }
}

/// Caps on the PD gains or the SFC's local gains at the origin, with the penalty weight.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GainCap {
    /// Kp caps, N m/rad, per joint (> 0).
    pub kp_nm_rad: Vec<f64>,
    /// Kv caps, N m s/rad, per joint (> 0).
    pub kv_nm_s_rad: Vec<f64>,
    /// w, per unit of relative excess over a cap (>= 0).
    pub weight: f64,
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
    /// sum d_i rms_dtau_i / L_i (written only when not 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub torque_increment: f64,
    /// The gain-cap penalty (written only when not 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub gain_cap: f64,
    /// Whether the simulation failed (then `total` = `diverged_cost`, terms 0).
    pub diverged: bool,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl CostSpec {
    /// Checks weights (finite, >= 0), lengths (equal), rho in (0, 1] and a positive finite
    /// divergence cost; errors name the field (prefixed `cost.`).
    pub fn validate(&self, source: &str) -> Result<(), DocError> {
        let e = crate::error::in_section(source, "cost");
        // `Ok` if `ok`, else the error of `field`: `must be {rule}, got {x}`.
        let require = |ok: bool, field: &str, rule: &str, x: f64| {
            if ok {
                Ok(())
            } else {
                Err(e(field, format!("must be {rule}, got {x}")))
            }
        };
        let n = self.rms_error_weight.len();
        if n == 0 {
            return Err(e("rms_error_weight", "needs one weight per joint".into()));
        }
        // The optional torque-increment weights are checked like the others when given.
        let inc = (!self.torque_increment_weight.is_empty())
            .then_some(("torque_increment_weight", &self.torque_increment_weight));
        for (name, w) in [
            ("rms_error_weight", &self.rms_error_weight),
            ("rms_error_ss_weight", &self.rms_error_ss_weight),
            ("rms_torque_weight", &self.rms_torque_weight),
            ("saturation_weight", &self.saturation_weight),
            ("peak_torque_weight", &self.peak_torque_weight),
        ]
        .into_iter()
        .chain(inc)
        {
            if w.len() != n {
                return Err(e(
                    name,
                    format!("has {} weights but rms_error_weight has {n}", w.len()),
                ));
            }
            for (k, &x) in w.iter().enumerate() {
                require(
                    x.is_finite() && x >= 0.0,
                    &format!("{name}[{k}]"),
                    "finite and >= 0",
                    x,
                )?;
            }
        }
        let rho = self.peak_torque_ratio;
        require(
            rho > 0.0 && rho <= 1.0,
            "peak_torque_ratio",
            "in (0, 1]",
            rho,
        )?;
        if let Some(g) = &self.gain_cap {
            for (name, caps) in [("kp_nm_rad", &g.kp_nm_rad), ("kv_nm_s_rad", &g.kv_nm_s_rad)] {
                if caps.len() != n {
                    return Err(e(
                        &format!("gain_cap.{name}"),
                        format!("has {} caps but rms_error_weight has {n}", caps.len()),
                    ));
                }
                for (k, &x) in caps.iter().enumerate() {
                    let field = format!("gain_cap.{name}[{k}]");
                    require(x.is_finite() && x > 0.0, &field, "finite and > 0", x)?;
                }
            }
            let w = g.weight;
            require(
                w.is_finite() && w >= 0.0,
                "gain_cap.weight",
                "finite and >= 0",
                w,
            )?;
        }
        let d = self.diverged_cost;
        require(
            d.is_finite() && d > 0.0,
            "diverged_cost",
            "finite and > 0",
            d,
        )?;
        Ok(())
    }

    /// Number of joints the weights are for.
    pub fn joints(&self) -> usize {
        self.rms_error_weight.len()
    }
}
