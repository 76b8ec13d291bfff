//! The rig between the control law and the arm (docs/rig.md §9.3): the sampled controller's
//! delay, encoders, position noise, velocity estimation, D/A quantisation, amplifier gains,
//! a first-order actuator lag, and friction laws beyond the symmetric Coulomb level of (2).
//!
//! [`Rig`] is what a user describes; [`crate::SimPlan::with_rig`] validates it against the
//! plan (period, step, limits) and the simulation loop of the plan then runs it. Each effect is
//! a small pure function here, so that it can be tested against its closed form.

use robot::model::sgn;
use serde::{Deserialize, Serialize};

/// How an encoder rounds a position to its counts.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Rounding {
    /// `D floor(x / D)`: an incremental encoder counts whole increments (the default).
    #[default]
    Floor,
    /// `D round(x / D)` (half away from zero).
    Nearest,
}

/// An incremental position encoder: `counts_per_rev` counts per revolution of the joint,
/// resolution D = 2 pi / counts rad (docs/rig.md §9.3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Encoder {
    /// Counts per joint revolution (>= 1).
    pub counts_per_rev: u64,
    /// Rounding to counts (default `floor`).
    #[serde(default)]
    pub rounding: Rounding,
}

impl Encoder {
    /// The resolution D = 2 pi / counts, rad.
    pub fn resolution(&self) -> f64 {
        std::f64::consts::TAU / self.counts_per_rev as f64
    }

    /// The reading of the angle `x` (rad, already offset): a whole number of counts times D.
    #[inline]
    pub fn read(&self, x: f64) -> f64 {
        let d = self.resolution();
        let n = match self.rounding {
            Rounding::Floor => (x / d).floor(),
            Rounding::Nearest => (x / d).round(),
        };
        n * d
    }
}

/// How the sampled controller's velocity is obtained (docs/rig.md §9.3).
// The variants without settings are empty struct variants, not unit variants: serde ignores
// the other fields of an internally tagged unit variant, and `{"kind": "exact", "x": 1}`
// must be refused as an unknown field.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum VelocityEstimator {
    /// The true joint velocity q'(t_k) (an ideal tachometer).
    Exact {},
    /// `v_k = (y_k - y_{k-1}) / Ts` from the measured positions.
    BackwardDifference {},
    /// `v_k = a v_{k-1} + (1 - a) (y_k - y_{k-1}) / Ts`, `a = exp(-w_c Ts)`.
    FilteredDifference {
        /// Cutoff w_c, rad/s (> 0).
        cutoff_rad_s: f64,
    },
}

impl Default for VelocityEstimator {
    /// [`VelocityEstimator::Exact`].
    fn default() -> Self {
        VelocityEstimator::Exact {}
    }
}

/// The state of one joint's velocity estimator between samples.
#[derive(Clone, Copy, Debug)]
pub(crate) struct VelocityState {
    /// Filter pole a = exp(-w_c Ts) (0 for the backward difference).
    a: f64,
    /// 1 / Ts, 1/s.
    inv_ts: f64,
    prev_y: f64,
    v: f64,
}

impl VelocityState {
    /// The estimator before the first sample; `v0` is the estimate at k = 0 (the initial
    /// velocity, docs/rig.md §9.3).
    pub(crate) fn new(kind: &VelocityEstimator, ts: f64, v0: f64) -> Self {
        let a = match kind {
            VelocityEstimator::FilteredDifference { cutoff_rad_s } => (-cutoff_rad_s * ts).exp(),
            _ => 0.0,
        };
        VelocityState {
            a,
            inv_ts: 1.0 / ts,
            prev_y: f64::NAN,
            v: v0,
        }
    }

    /// The estimate at sample j from the measured position `y`; at j = 0 it is the initial
    /// velocity.
    #[inline]
    pub(crate) fn update(&mut self, first: bool, y: f64) -> f64 {
        if !first {
            let d = (y - self.prev_y) * self.inv_ts;
            self.v = self.a * self.v + (1.0 - self.a) * d;
        }
        self.prev_y = y;
        self.v
    }
}

/// A friction law beyond the plant's viscous term (docs/rig.md §9.3), per joint:
///
/// ```text
/// f(v) = s(v) [ F(v) + (Fs - F(v)) exp(-(v / vs)^2) ]     (Stribeck, optional)
/// F(v) = Fc+ for v >= 0, Fc- for v < 0                      (asymmetric Coulomb)
/// s(v) = sgn(v), or tanh(v / v_smooth) when smoothed
/// ```
///
/// It is added to the plant's own friction (2); the scenario loader zeroes the plant's Coulomb
/// level when a friction law is given, so that this law replaces it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Coulomb level for q' > 0, N m (>= 0).
    pub coulomb_positive_nm: f64,
    /// Coulomb level (magnitude) for q' < 0, N m (>= 0).
    pub coulomb_negative_nm: f64,
    /// Stribeck term: static level Fs (N m, >= 0) and Stribeck velocity vs (rad/s, > 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stribeck: Option<Stribeck>,
    /// Replace sgn(v) by tanh(v / v_smooth), v_smooth in rad/s (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub smooth_velocity_rad_s: Option<f64>,
}

/// The Stribeck part of a [`Friction`] law.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Stribeck {
    /// Static (breakaway) level Fs, N m.
    pub static_nm: f64,
    /// Stribeck velocity vs, rad/s.
    pub velocity_rad_s: f64,
}

impl Friction {
    /// The friction torque at joint velocity `v` (rad/s), N m.
    #[inline]
    pub fn torque(&self, v: f64) -> f64 {
        let mut level = if v >= 0.0 {
            self.coulomb_positive_nm
        } else {
            self.coulomb_negative_nm
        };
        if let Some(s) = self.stribeck {
            let r = v / s.velocity_rad_s;
            level += (s.static_nm - level) * (-r * r).exp();
        }
        let dir = match self.smooth_velocity_rad_s {
            Some(vs) => (v / vs).tanh(),
            None => sgn(v),
        };
        dir * level
    }
}

/// D/A quantisation of a command `u` (N m) with `bits` bits spanning `[-limit, limit]`: the
/// command is clipped to the range and rounded to the nearest of the levels
/// `limit * n / 2^(bits-1)`, n = -2^(bits-1)..=2^(bits-1) (docs/rig.md §9.3).
#[inline]
pub fn dac(u: f64, limit: f64, bits: u32) -> f64 {
    let half = (1u64 << (bits - 1)) as f64;
    let lsb = limit / half;
    let c = crate::sim::clip(u, limit);
    (c / lsb).round() * lsb
}

/// Where the metrics' positions come from when a rig measures them.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum PositionSource {
    /// The measured positions y_k, as the rig's platform logs them (the default).
    #[default]
    Measured,
    /// The true positions q(t_k).
    True,
}

/// One joint's sensing and actuation (all defaults: an ideal joint). Also the document form
/// of a scenario's `rig.joints[i]` (every field optional).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct JointRig {
    /// Position encoder; `None`: the position is read exactly.
    pub encoder: Option<Encoder>,
    /// Zero offset, rad: the measurement is of `q - offset` (the arm powered up away from 0).
    pub offset_rad: f64,
    /// Standard deviation of Gaussian position noise added before the encoder, rad (>= 0).
    pub noise_std_rad: f64,
    /// Velocity estimation.
    pub velocity: VelocityEstimator,
    /// D/A converter bits over `[-limit, limit]` (1..=52); `None`: no quantisation.
    pub dac_bits: Option<u32>,
    /// Amplifier gain: delivered torque = gain x command (> 0; the model does not know it).
    pub amplifier_gain: f64,
    /// First-order actuator lag time constant, s (>= 0; 0 = none).
    pub lag_time_constant_s: f64,
    /// Friction law added to the plant's (see [`Friction`]); `None`: none.
    pub friction: Option<Friction>,
}

impl Default for JointRig {
    fn default() -> Self {
        JointRig {
            encoder: None,
            offset_rad: 0.0,
            noise_std_rad: 0.0,
            velocity: VelocityEstimator::Exact {},
            dac_bits: None,
            amplifier_gain: 1.0,
            lag_time_constant_s: 0.0,
            friction: None,
        }
    }
}

impl JointRig {
    /// Whether the joint needs measurements at the controller's samples (a sampled
    /// controller): anything but exact, noise-free, offset-free reading and no lag.
    pub fn needs_sampling(&self) -> bool {
        self.encoder.is_some()
            || self.offset_rad != 0.0
            || self.noise_std_rad != 0.0
            || self.velocity != VelocityEstimator::Exact {}
            || self.lag_time_constant_s != 0.0
    }
}

/// The rig of a scenario (docs/rig.md §9.3).
#[derive(Clone, Debug, PartialEq)]
pub struct Rig<const N: usize> {
    /// Delay between sampling and applying the command, in controller samples (>= 0); the
    /// command computed from the measurements at t_k is applied from t_k + delay Ts.
    /// `delay Ts` must be a whole number of integration steps.
    pub delay_samples: f64,
    /// Seed of the position-noise generator.
    pub noise_seed: u64,
    /// Per joint.
    pub joints: [JointRig; N],
    /// Positions the metrics (and the log) use.
    pub metrics_from: PositionSource,
}

impl<const N: usize> Default for Rig<N> {
    fn default() -> Self {
        Rig {
            delay_samples: 0.0,
            noise_seed: 0,
            joints: [JointRig::default(); N],
            metrics_from: PositionSource::Measured,
        }
    }
}

impl<const N: usize> Rig<N> {
    /// Whether anything of the rig needs a sampled controller.
    pub fn needs_sampling(&self) -> bool {
        self.delay_samples != 0.0 || self.joints.iter().any(JointRig::needs_sampling)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoder_counts_match_integer_arithmetic() {
        // q = (m + f) D with an integer count m and a fraction f: floor reads m D, nearest
        // reads (m + [f >= 1/2]) D; D = 2 pi / counts.
        for counts in [1_024_000u64, 655_360, 4096, 7] {
            let e = Encoder {
                counts_per_rev: counts,
                rounding: Rounding::Floor,
            };
            let n = Encoder {
                rounding: Rounding::Nearest,
                ..e
            };
            let d = std::f64::consts::TAU / counts as f64;
            for m in [-300_000i64, -17, -1, 0, 1, 2, 999, 511_999] {
                for f in [0.1, 0.25, 0.4, 0.6, 0.9] {
                    let q = (m as f64 + f) * d;
                    assert_eq!(e.read(q), m as f64 * d, "counts {counts} m {m} f {f}");
                    let nearest = m + i64::from(f > 0.5);
                    assert_eq!(n.read(q), nearest as f64 * d);
                }
            }
        }
    }

    #[test]
    fn dac_levels_are_exact_multiples_of_the_lsb() {
        // 4 bits over +-8 N m: levels n * 1 N m, n = -8..=8 (limit / 2^(bits-1) = 1).
        for (u, want) in [
            (0.49, 0.0),
            (0.51, 1.0),
            (-2.6, -3.0),
            (7.4, 7.0),
            (100.0, 8.0),
            (-9.0, -8.0),
        ] {
            assert_eq!(dac(u, 8.0, 4), want, "{u}");
        }
        // 16 bits over 150 N m: LSB = 150 / 32768; every output is an integer count.
        let lsb = 150.0 / 32768.0;
        for u in [-149.99, -3.3, 0.001, 42.42, 149.999] {
            let y = dac(u, 150.0, 16);
            let n = y / lsb;
            assert_eq!(n, n.round());
            assert!((y - u).abs() <= lsb / 2.0 + 1e-12);
        }
    }

    #[test]
    fn filtered_difference_ramp_response_is_the_closed_form() {
        // Measured ramp y_k = r k Ts: the difference is r at every sample, so
        // v_k = a v_{k-1} + (1 - a) r, v_0 = v0 gives v_k = r + (v0 - r) a^k.
        let (ts, wc, r, v0) = (2.5e-3, 200.0, 0.7, -0.3);
        let mut s = VelocityState::new(
            &VelocityEstimator::FilteredDifference { cutoff_rad_s: wc },
            ts,
            v0,
        );
        let a = (-wc * ts).exp();
        for k in 0..400 {
            let v = s.update(k == 0, r * k as f64 * ts);
            let want = r + (v0 - r) * a.powi(k);
            assert!((v - want).abs() < 1e-12, "k {k}: {v} vs {want}");
        }
        // Backward difference: exactly the slope from k = 1 on.
        let mut b = VelocityState::new(&VelocityEstimator::BackwardDifference {}, ts, v0);
        assert_eq!(b.update(true, 0.0), v0);
        for k in 1..50 {
            let v = b.update(false, r * k as f64 * ts);
            assert!((v - r).abs() < 1e-12);
        }
    }

    #[test]
    fn friction_hand_values() {
        let asym = Friction {
            coulomb_positive_nm: 2.0,
            coulomb_negative_nm: 3.0,
            stribeck: None,
            smooth_velocity_rad_s: None,
        };
        assert_eq!(asym.torque(0.5), 2.0);
        assert_eq!(asym.torque(-0.5), -3.0);
        assert_eq!(asym.torque(0.0), 0.0);
        // Stribeck: at v = vs the level is Fc + (Fs - Fc) e^-1.
        let st = Friction {
            stribeck: Some(Stribeck {
                static_nm: 5.0,
                velocity_rad_s: 0.1,
            }),
            ..asym
        };
        let e1 = (-1.0f64).exp();
        assert!((st.torque(0.1) - (2.0 + 3.0 * e1)).abs() < 1e-15);
        assert!((st.torque(-0.1) + (3.0 + 2.0 * e1)).abs() < 1e-15);
        assert!((st.torque(-0.2) + (3.0 + 2.0 * (-4.0f64).exp())).abs() < 1e-15);
        assert!((st.torque(10.0) - 2.0).abs() < 1e-15);
        // Smooth: tanh(v / vs) times the level; tanh(1) = 0.7615941559557649.
        let sm = Friction {
            smooth_velocity_rad_s: Some(0.01),
            ..asym
        };
        assert!((sm.torque(0.01) - 2.0 * 0.761_594_155_955_764_9).abs() < 1e-15);
        assert!((sm.torque(-0.01) + 3.0 * 0.761_594_155_955_764_9).abs() < 1e-15);
    }
}
