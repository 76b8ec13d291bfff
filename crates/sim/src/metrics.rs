//! Per-joint performance figures of docs/simulation.md §7, accumulated sample by sample (no log needed).

use serde::{Deserialize, Serialize};

use crate::sim::SATURATION_TOLERANCE;

/// docs/simulation.md §7 figures of one joint over the logged samples `t_k = k h`, k = 0..=N.
///
/// Errors are `e_k = qd(t_k) - q(t_k)` in deg; torques are the applied (saturated) ones.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct JointMetrics {
    /// RMS of e over all samples k = 0..=N, deg.
    pub rms_error_deg: f64,
    /// RMS of e over the samples with `t_k >= steady_state_start`, deg.
    pub rms_error_ss_deg: f64,
    /// RMS applied torque over all samples, N m.
    pub rms_torque: f64,
    /// RMS applied torque over the steady-state samples, N m.
    pub rms_torque_ss: f64,
    /// Largest |applied torque| over all samples, N m.
    pub max_abs_torque: f64,
    /// Fraction of samples (0..=1) at which the commanded torque exceeded the limit (by more
    /// than [`crate::sim::SATURATION_TOLERANCE`] relative) and was clipped.
    pub saturated_fraction: f64,
    /// Overshoot MP = max(0, -min_k(e_k sgn e0) / |e0|) * 100, percent (docs/simulation.md §7's
    /// `-min e / e0` for e0 > 0, mirrored for e0 < 0): how far the error goes past zero,
    /// relative to the initial error e0. 0 when e0 = 0 (undefined: no transient to measure).
    pub overshoot_pct: f64,
    /// Rise time (0-100 %): first time the error e reaches 0 (the reference is the desired
    /// trajectory, so e = 0 is q = qd), s, linearly interpolated between the two samples
    /// around the first sign change (or the first sample equal to 0). `None` either when e
    /// never reaches 0 ("never"), or when e0 = 0 ("undefined": the joint starts on the
    /// trajectory; tell them apart by `initial_error_deg`).
    pub rise_time_s: Option<f64>,
    /// Settling time: first time after which |e| stays within the band 2 % of |e0|, s (the
    /// band is relative to the initial error, so e0 is always outside it). It is the time,
    /// linearly interpolated between the last sample outside the band and the next, at which
    /// e crosses the band edge. It can precede the rise time when e enters the band from one
    /// side. `None` either when the last sample is outside the band ("never"), or when
    /// e0 = 0 ("undefined": no band).
    pub settling_time_s: Option<f64>,
    /// The initial error e0 = qd(0) - q(0), deg: the reference of the overshoot, rise and
    /// settling figures (not serialised; documents carry the scenario, which gives it).
    #[serde(skip)]
    #[schemars(skip)]
    pub initial_error_deg: f64,
    /// RMS of the applied torque's increment between consecutive controller samples,
    /// `sqrt(mean_j (tau(t_j) - tau(t_{j-1}))^2)` over the samples j >= 1 of a sampled
    /// controller, N m: the chatter a rig's amplifier sees (docs/rig.md §9.3). Present only
    /// for runs with a rig.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms_torque_increment_nm: Option<f64>,
    /// RMS over all samples of the commanded torque's excess over the limit, relative to the
    /// limit: `sqrt(mean_k max(|u_k| - L, 0)^2) / L`, dimensionless (u the command before
    /// clipping, L the joint's limit; 0 for an infinite limit). A continuous counterpart of
    /// `saturated_fraction` for the tuning cost (docs/tuning.md §8.8); not serialised, so
    /// the metrics documents keep their bytes.
    #[serde(skip)]
    #[schemars(skip)]
    pub rms_excess_ratio: f64,
}

/// docs/simulation.md §7 figures of every joint (`joints.len() == N`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics<const N: usize> {
    /// One entry per joint, in joint order.
    pub joints: Vec<JointMetrics>,
}

/// Relative width of the settling band (2 % of |e0|, docs/simulation.md §7).
pub const SETTLING_BAND: f64 = 0.02;

/// Streaming accumulator of one joint's figures.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct JointAcc {
    sum_e2: f64,
    sum_e2_ss: f64,
    sum_t2: f64,
    sum_t2_ss: f64,
    max_t: f64,
    n_sat: u64,
    /// Sum of max(|u| - L, 0)^2 over the samples, N m^2.
    sum_x2: f64,
    /// The limit L, N m, and the saturation threshold `L (1 + SATURATION_TOLERANCE)`, N m.
    lim: f64,
    sat_at: f64,
    e0: f64,
    min_signed: f64,
    prev_e: f64,
    rise: Option<f64>,
    /// Last sample outside the settling band: (t, e).
    last_out: Option<(f64, f64)>,
    /// First sample after `last_out` (inside the band): (t, e).
    after_out: Option<(f64, f64)>,
}

impl JointAcc {
    /// Before any sample, for a joint with torque limit `lim`, N m.
    fn with_limit(lim: f64) -> Self {
        JointAcc {
            lim,
            sat_at: lim * (1.0 + SATURATION_TOLERANCE),
            ..JointAcc::default()
        }
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // one sample's fields, called from one place
    fn push(&mut self, first: bool, ss: bool, t: f64, h: f64, e: f64, tau: f64, u: f64) {
        let e2 = e * e;
        let t2 = tau * tau;
        self.sum_e2 += e2;
        self.sum_t2 += t2;
        if ss {
            self.sum_e2_ss += e2;
            self.sum_t2_ss += t2;
        }
        // Explicit comparisons rather than `f64::max` / `min`, whose choice between +0 and -0
        // is unspecified: the SIMD accumulator (`metrics/simd.rs`) makes the same choice.
        let at = tau.abs();
        if at > self.max_t {
            self.max_t = at;
        }
        // Counted as saturated when clipped by more than rounding (1e-9 relative): the
        // paper's joint-2 SFC commands exactly its 15 N m limit plus g2(qd(0)) ~ 1e-16.
        let au = u.abs();
        self.n_sat += u64::from(au > self.sat_at);
        let x = au - self.lim;
        if x > 0.0 {
            self.sum_x2 += x * x;
        }
        if first {
            self.e0 = e;
            self.min_signed = e.abs();
            self.prev_e = e;
            if e != 0.0 {
                self.last_out = Some((t, e));
            }
            return;
        }
        if self.e0 == 0.0 {
            return;
        }
        let sgn0 = self.e0.signum();
        let es = e * sgn0;
        if es < self.min_signed {
            self.min_signed = es;
        }
        if self.rise.is_none() && es <= 0.0 {
            let pe = self.prev_e * sgn0;
            // pe > 0 here (otherwise the rise would have been found at the previous sample).
            self.rise = Some(t - h + h * pe / (pe - es));
        }
        if e.abs() > SETTLING_BAND * self.e0.abs() {
            self.last_out = Some((t, e));
            self.after_out = None;
        } else if self.after_out.is_none() {
            self.after_out = Some((t, e));
        }
        self.prev_e = e;
    }

    fn finish(&self, n: u64, n_ss: u64) -> JointMetrics {
        let rms = |s: f64, n: u64| if n == 0 { 0.0 } else { (s / n as f64).sqrt() };
        let (overshoot, rise, settle) = if self.e0 == 0.0 {
            (0.0, None, None)
        } else {
            let band = SETTLING_BAND * self.e0.abs();
            let settle = match (self.last_out, self.after_out) {
                (Some((t0, e0)), Some((t1, e1))) => {
                    let edge = band * e0.signum();
                    Some(t0 + (t1 - t0) * (e0 - edge) / (e0 - e1))
                }
                _ => None,
            };
            (
                (-self.min_signed / self.e0.abs()).max(0.0) * 100.0,
                self.rise,
                settle,
            )
        };
        JointMetrics {
            rms_error_deg: rms(self.sum_e2, n),
            rms_error_ss_deg: rms(self.sum_e2_ss, n_ss),
            rms_torque: rms(self.sum_t2, n),
            rms_torque_ss: rms(self.sum_t2_ss, n_ss),
            max_abs_torque: self.max_t,
            saturated_fraction: if n == 0 {
                0.0
            } else {
                self.n_sat as f64 / n as f64
            },
            overshoot_pct: overshoot,
            rise_time_s: rise,
            settling_time_s: settle,
            initial_error_deg: self.e0,
            rms_torque_increment_nm: None,
            rms_excess_ratio: rms(self.sum_x2, n) / self.lim,
        }
    }
}

#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))] // used by the x86-64 SIMD loop
mod simd;
#[cfg(target_arch = "x86_64")]
pub(crate) use simd::MetricsAccV;

/// The sample count and controller-sample countdown of an accumulator of all joints
/// ([`MetricsAcc`], and the lockstep's `MetricsAccV`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct SampleClock {
    h: f64,
    k_ss: u64,
    /// Samples pushed, and those in the steady state.
    n: u64,
    n_ss: u64,
    /// Controller samples every this many logged samples (0: no increment figure).
    every: u64,
    /// Samples until the next controller sample (`k % every` without a division).
    left: u64,
    /// Torque increments accumulated.
    n_d: u64,
}

impl SampleClock {
    /// Samples are `t_k = k h`; those with `k >= k_ss` are steady state.
    #[inline(always)]
    fn new(h: f64, k_ss: u64) -> Self {
        SampleClock {
            h,
            k_ss,
            n: 0,
            n_ss: 0,
            every: 0,
            left: 0,
            n_d: 0,
        }
    }

    /// Controller samples every `every` (>= 1) logged samples, with the increment figure.
    #[inline(always)]
    fn with_increments(mut self, every: u64) -> Self {
        self.every = every.max(1);
        self
    }

    /// The sample being pushed: k (= the samples pushed so far), whether it is in the
    /// steady state, and t_k (s).
    #[inline(always)]
    fn sample(&self) -> (u64, bool, f64) {
        let k = self.n;
        (k, k >= self.k_ss, k as f64 * self.h)
    }

    /// With the increment figure, at sample `k`: whether it is a controller sample (`k %
    /// every == 0`), then whether it has an increment to the last one (k > 0, counted).
    #[inline(always)]
    fn controller_sample(&mut self, k: u64) -> Option<bool> {
        if self.every == 0 {
            return None;
        }
        let due = self.left == 0;
        self.left = if due { self.every - 1 } else { self.left - 1 };
        if !due {
            return None;
        }
        self.n_d += u64::from(k > 0);
        Some(k > 0)
    }

    /// Moves to the next sample, `ss` that of the one pushed.
    #[inline(always)]
    fn advance(&mut self, ss: bool) {
        self.n += 1;
        self.n_ss += u64::from(ss);
    }

    /// A joint's figures from its accumulator `j`, with the RMS torque increment (N m) of
    /// the squared increments `sum_d2` (N m^2) if the figure is on.
    fn finish(&self, j: &JointAcc, sum_d2: f64) -> JointMetrics {
        let mut m = j.finish(self.n, self.n_ss);
        if self.every > 0 {
            m.rms_torque_increment_nm = Some(if self.n_d == 0 {
                0.0
            } else {
                (sum_d2 / self.n_d as f64).sqrt()
            });
        }
        m
    }
}

/// Streaming accumulator of all joints; samples must be pushed for k = 0, 1, 2, ... in order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MetricsAcc<const N: usize> {
    joints: [JointAcc; N],
    clock: SampleClock,
    /// Torque at the last controller sample, the sum of squared increments.
    last_tau: [f64; N],
    sum_d2: [f64; N],
}

impl<const N: usize> MetricsAcc<N> {
    /// Samples are `t_k = k h`; those with `k >= k_ss` are steady state; `lim` are the
    /// joints' torque limits, N m (> 0, +inf allowed).
    pub(crate) fn new(h: f64, k_ss: u64, lim: &[f64; N]) -> Self {
        MetricsAcc {
            joints: std::array::from_fn(|i| JointAcc::with_limit(lim[i])),
            clock: SampleClock::new(h, k_ss),
            last_tau: [0.0; N],
            sum_d2: [0.0; N],
        }
    }

    /// Also accumulates the torque increment between controller samples, which fall every
    /// `every` (>= 1) logged samples ([`JointMetrics::rms_torque_increment_nm`]).
    pub(crate) fn with_increments(mut self, every: u64) -> Self {
        self.clock = self.clock.with_increments(every);
        self
    }

    /// Sample k (= number of samples pushed so far): error in deg, applied torque in N m,
    /// commanded torque (the law's output before clipping) in N m.
    #[inline(always)]
    pub(crate) fn push(&mut self, e_deg: &[f64; N], tau: &[f64; N], u: &[f64; N]) {
        let (k, ss, t) = self.clock.sample();
        let h = self.clock.h;
        for i in 0..N {
            self.joints[i].push(k == 0, ss, t, h, e_deg[i], tau[i], u[i]);
        }
        if let Some(increment) = self.clock.controller_sample(k) {
            if increment {
                for ((s, t), l) in self.sum_d2.iter_mut().zip(tau).zip(&self.last_tau) {
                    let d = t - l;
                    *s += d * d;
                }
            }
            self.last_tau = *tau;
        }
        self.clock.advance(ss);
    }

    pub(crate) fn finish(&self) -> super::Metrics<N> {
        super::Metrics {
            joints: self
                .joints
                .iter()
                .zip(&self.sum_d2)
                .map(|(j, s)| self.clock.finish(j, *s))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The figures of errors `e` and applied torques `tau` commanded as they are applied,
    /// with a limit of 9.5 N m (so only the 10 N m sample counts as saturated).
    fn run(h: f64, k_ss: u64, e: &[f64], tau: &[f64]) -> JointMetrics {
        let mut acc = MetricsAcc::<1>::new(h, k_ss, &[9.5]);
        for (e, t) in e.iter().zip(tau) {
            acc.push(&[*e], &[*t], &[*t]);
        }
        acc.finish().joints[0].clone()
    }

    #[test]
    fn excess_over_the_limit_by_hand() {
        // Limit 8 N m; commands 10, -12, 8, 0, 7, 8 (1 + 1e-12) N m: excesses 2, 4, 0, 0, 0
        // and 8e-12 (below the 1e-9 relative tolerance of the count, but an excess), so
        // sqrt((4 + 16 + 64e-24) / 6) / 8 and 2 of 6 samples saturated.
        let mut acc = MetricsAcc::<1>::new(0.1, 0, &[8.0]);
        for u in [10.0_f64, -12.0, 8.0, 0.0, 7.0, 8.0 * (1.0 + 1e-12)] {
            let tau = u.clamp(-8.0, 8.0);
            acc.push(&[0.0], &[tau], &[u]);
        }
        let m = &acc.finish().joints[0];
        assert!((m.rms_excess_ratio - (20.0_f64 / 6.0).sqrt() / 8.0).abs() < 1e-15);
        assert_eq!(m.saturated_fraction, 2.0 / 6.0);
        // An infinite limit has no excess.
        let mut acc = MetricsAcc::<1>::new(0.1, 0, &[f64::INFINITY]);
        acc.push(&[0.0], &[1e300], &[1e300]);
        let m = &acc.finish().joints[0];
        assert_eq!((m.rms_excess_ratio, m.saturated_fraction), (0.0, 0.0));
    }

    #[test]
    fn hand_computed_figures() {
        // e: 10, 6, 2, -1, -0.5, 0.1, 0.1 (deg) at h = 0.5 s; steady state from k = 4.
        let e = [10.0, 6.0, 2.0, -1.0, -0.5, 0.1, 0.1];
        let tau = [10.0, -4.0, 2.0, 0.0, 1.0, 1.0, -2.0];
        let m = run(0.5, 4, &e, &tau);
        let se2: f64 = e.iter().map(|x| x * x).sum();
        assert!((m.rms_error_deg - (se2 / 7.0).sqrt()).abs() < 1e-12);
        assert!((m.rms_error_ss_deg - ((0.25 + 0.01 + 0.01) / 3.0_f64).sqrt()).abs() < 1e-12);
        assert!((m.rms_torque - (126.0_f64 / 7.0).sqrt()).abs() < 1e-12);
        assert!((m.rms_torque_ss - (6.0_f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(m.max_abs_torque, 10.0);
        assert!((m.saturated_fraction - 1.0 / 7.0).abs() < 1e-12);
        assert!((m.overshoot_pct - 10.0).abs() < 1e-12);
        // Zero crossing between t = 1.0 (e = 2) and t = 1.5 (e = -1): t = 1 + 0.5 * 2/3.
        assert!((m.rise_time_s.unwrap() - (1.0 + 1.0 / 3.0)).abs() < 1e-12);
        // Band 0.2: last sample outside is t = 2.0 (e = -0.5), next t = 2.5 (e = 0.1);
        // e crosses -0.2 at 2.0 + 0.5 * 0.3/0.6 = 2.25.
        assert!((m.settling_time_s.unwrap() - 2.25).abs() < 1e-12);
    }

    #[test]
    fn negative_initial_error_and_never_settling() {
        let m = run(1.0, 0, &[-4.0, -2.0, 0.0, 1.0, -1.0], &[0.0; 5]);
        assert_eq!(m.rise_time_s, Some(2.0));
        assert!((m.overshoot_pct - 25.0).abs() < 1e-12);
        assert_eq!(m.settling_time_s, None);
        let z = run(1.0, 0, &[0.0, 1.0, 0.0], &[0.0; 3]);
        assert_eq!(
            (z.overshoot_pct, z.rise_time_s, z.settling_time_s),
            (0.0, None, None)
        );
        let never = run(1.0, 0, &[4.0, 3.0, 2.0], &[0.0; 3]);
        assert_eq!((never.rise_time_s, never.overshoot_pct), (None, 0.0));
    }
}
