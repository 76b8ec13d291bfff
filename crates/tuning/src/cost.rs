//! The tuning cost J computed from a simulation's metrics (docs/tuning.md §8.8): the same
//! for SFC+ff and PD+ff, lower is better, always finite. The weights are the tuning
//! document's `cost` section ([`CostSpec`], in the documents crate, whose docs give the
//! formula and the defaults); this module evaluates them.

use sim::{JointMetrics, SimError};

pub use sfc_docs::tuning::cost::{CostBreakdown, CostSpec, GainCap, SaturationMeasure};

/// Every term 0, not diverged: where a breakdown's sums start.
const NO_COST: CostBreakdown = CostBreakdown {
    total: 0.0,
    rms_error: 0.0,
    rms_error_ss: 0.0,
    rms_torque: 0.0,
    saturation: 0.0,
    peak_torque: 0.0,
    torque_increment: 0.0,
    gain_cap: 0.0,
    diverged: false,
};

/// Evaluation of the cost J of a [`CostSpec`] (docs/tuning.md §8.8).
pub trait CostEval {
    /// J of completed metrics (`joints` in joint order, `limits` in N m).
    fn of_metrics(&self, joints: &[JointMetrics], limits: &[f64]) -> f64;

    /// J and its terms.
    fn breakdown(&self, joints: &[JointMetrics], limits: &[f64]) -> CostBreakdown;

    /// The breakdown of a failed simulation.
    fn diverged(&self) -> CostBreakdown;

    /// The gain-cap penalty of gains `kp` (N m/rad) and `kv` (N m s/rad), one per joint; 0
    /// without caps.
    fn gain_penalty(&self, kp: &[f64], kv: &[f64]) -> f64;

    /// The breakdown with the gain-cap penalty `penalty` added (a diverged run stays as it is).
    fn with_gain_penalty(&self, b: CostBreakdown, penalty: f64) -> CostBreakdown;

    /// J of a simulation result: metrics, or `diverged_cost` for any [`SimError`].
    fn of_result<const N: usize>(
        &self,
        r: &Result<sim::Metrics<N>, SimError>,
        limits: &[f64],
    ) -> f64;
}

impl CostEval for CostSpec {
    fn of_metrics(&self, joints: &[JointMetrics], limits: &[f64]) -> f64 {
        self.breakdown(joints, limits).total
    }

    fn breakdown(&self, joints: &[JointMetrics], limits: &[f64]) -> CostBreakdown {
        let mut b = NO_COST;
        for (i, m) in joints.iter().enumerate() {
            let l = limits[i];
            // An infinite limit disables the relative torque terms.
            let rel = |x: f64| if l.is_finite() { x / l } else { 0.0 };
            b.rms_error += self.rms_error_weight[i] * m.rms_error_deg;
            b.rms_error_ss += self.rms_error_ss_weight[i] * m.rms_error_ss_deg;
            b.rms_torque += self.rms_torque_weight[i] * rel(m.rms_torque);
            b.saturation += self.saturation_weight[i] * self.saturation_measure.of(m);
            b.peak_torque += self.peak_torque_weight[i]
                * (rel(m.max_abs_torque) - self.peak_torque_ratio).max(0.0);
            if let (Some(d), Some(x)) = (
                self.torque_increment_weight.get(i),
                m.rms_torque_increment_nm,
            ) {
                b.torque_increment += d * rel(x);
            }
        }
        b.total = b.rms_error
            + b.rms_error_ss
            + b.rms_torque
            + b.saturation
            + b.peak_torque
            + b.torque_increment;
        if !b.total.is_finite() {
            return self.diverged();
        }
        b
    }

    fn diverged(&self) -> CostBreakdown {
        CostBreakdown {
            total: self.diverged_cost,
            diverged: true,
            ..NO_COST
        }
    }

    fn gain_penalty(&self, kp: &[f64], kv: &[f64]) -> f64 {
        let Some(g) = &self.gain_cap else {
            return 0.0;
        };
        let over = |x: f64, cap: f64| (x / cap - 1.0).max(0.0);
        let mut p = 0.0;
        for i in 0..kp.len().min(g.kp_nm_rad.len()) {
            p += over(kp[i], g.kp_nm_rad[i]) + over(kv[i], g.kv_nm_s_rad[i]);
        }
        g.weight * p
    }

    fn with_gain_penalty(&self, mut b: CostBreakdown, penalty: f64) -> CostBreakdown {
        if !b.diverged && penalty > 0.0 {
            b.gain_cap = penalty;
            b.total += penalty;
            if !b.total.is_finite() {
                return self.diverged();
            }
        }
        b
    }

    fn of_result<const N: usize>(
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
            initial_error_deg: 0.0,
            rms_torque_increment_nm: None,
            rms_excess_ratio: 0.0,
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
            torque_increment_weight: Vec::new(),
            gain_cap: None,
            saturation_measure: SaturationMeasure::Count,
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
    fn rig_terms_by_hand() {
        // d = (2, 4): joint 1 2 * 3/150 = 0.04, joint 2 4 * 0.3/15 = 0.08.
        let mut s = spec();
        s.torque_increment_weight = vec![2.0, 4.0];
        let mut m = [jm(1.0, 0.0, 0.0, 0.0, 0.0), jm(1.0, 0.0, 0.0, 0.0, 0.0)];
        m[0].rms_torque_increment_nm = Some(3.0);
        m[1].rms_torque_increment_nm = Some(0.3);
        let b = s.breakdown(&m, &[150.0, 15.0]);
        assert!((b.torque_increment - 0.12).abs() < 1e-15, "{b:?}");
        assert!((b.total - (3.0 + 0.12)).abs() < 1e-12);
        // Caps 100 / 10 on Kp and 5 / 1 on Kv, w = 10: Kp1 = 150 exceeds by 50 %, Kv2 = 3 by
        // 200 %: 10 * (0.5 + 2) = 25; gains under their caps cost nothing.
        s.gain_cap = Some(GainCap {
            kp_nm_rad: vec![100.0, 10.0],
            kv_nm_s_rad: vec![5.0, 1.0],
            weight: 10.0,
        });
        assert_eq!(s.gain_penalty(&[150.0, 9.0], &[4.0, 3.0]), 25.0);
        assert_eq!(s.gain_penalty(&[50.0, 9.0], &[4.0, 1.0]), 0.0);
        let with = s.with_gain_penalty(b.clone(), 25.0);
        assert_eq!(with.total, b.total + 25.0);
        assert_eq!(s.with_gain_penalty(s.diverged(), 25.0).total, 1e4);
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
