//! [`MetricsAccV`]: the streaming accumulator of `MetricsAcc<2>` for K lanes at once, in
//! SIMD registers ([`lanes`]), for the SIMD lockstep loop. Each lane performs the operations
//! of `JointAcc::push` in the same order, so each lane's figures are bitwise those of the
//! scalar accumulator (tested through the simulator). The rise time, found once per lane,
//! is computed lane by lane in scalar code.
//!
//! With a rig it also accumulates the torque increments between controller samples
//! (`MetricsAcc::with_increments`), in the same operations.
//!
//! A lane whose simulation diverged keeps being updated with its dummy state; its figures
//! are never read (the lane's result is the error). Lanes with e0 = 0 likewise update
//! fields that `JointAcc::finish` ignores for them.

use super::{JointAcc, Metrics, SampleClock, SETTLING_BAND};
use crate::sim::SATURATION_TOLERANCE;
use lanes::{Isa, Mask, Vf64};

/// One joint's figures in K lanes (see `JointAcc`).
#[derive(Clone, Copy)]
struct JointAccV<T: Isa<K>, const K: usize> {
    sum_e2: T::V,
    sum_e2_ss: T::V,
    sum_t2: T::V,
    sum_t2_ss: T::V,
    max_t: T::V,
    /// Saturated samples, counted in f64 (exact below 2^53).
    n_sat: T::V,
    /// Sum of max(|u| - L, 0)^2, N m^2.
    sum_x2: T::V,
    /// The limit L and the saturation threshold `L (1 + SATURATION_TOLERANCE)`, N m.
    lim: T::V,
    sat_at: T::V,
    e0: T::V,
    /// `e0.signum()`, constant after the first sample.
    sgn0: T::V,
    /// `SETTLING_BAND * |e0|`, constant after the first sample.
    band: T::V,
    min_signed: T::V,
    prev_e: T::V,
    /// Rise times of the lanes whose bit is set in `rise_set`.
    rise: [f64; K],
    rise_set: u32,
    last_set: T::M,
    last_t: T::V,
    last_e: T::V,
    after_set: T::M,
    after_t: T::V,
    after_e: T::V,
}

impl<T: Isa<K>, const K: usize> JointAccV<T, K> {
    /// Before any sample, for torque limit `lim` (N m; every field as
    /// `JointAcc::with_limit(lim)`).
    #[inline(always)]
    fn empty(v: T, lim: f64) -> Self {
        let zero = v.splat(0.0);
        let none = zero.lt(zero);
        JointAccV {
            sum_e2: zero,
            sum_e2_ss: zero,
            sum_t2: zero,
            sum_t2_ss: zero,
            max_t: zero,
            n_sat: zero,
            sum_x2: zero,
            lim: v.splat(lim),
            sat_at: v.splat(lim * (1.0 + SATURATION_TOLERANCE)),
            e0: zero,
            sgn0: zero,
            band: zero,
            min_signed: zero,
            prev_e: zero,
            rise: [0.0; K],
            rise_set: 0,
            last_set: none,
            last_t: zero,
            last_e: zero,
            after_set: none,
            after_t: zero,
            after_e: zero,
        }
    }

    /// `JointAcc::push` of sample k at time `t` (s) with step `h` (s): error `e` (deg),
    /// applied torque `tau` (N m), commanded torque `u` (N m); `ss`: whether the sample is in the
    /// steady state, `first`: whether k = 0.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // one sample's fields, as the scalar push
    fn push(&mut self, v: T, first: bool, ss: bool, t: f64, h: f64, e: T::V, tau: T::V, u: T::V) {
        let e2 = e.mul(e);
        let t2 = tau.mul(tau);
        self.sum_e2 = self.sum_e2.add(e2);
        self.sum_t2 = self.sum_t2.add(t2);
        if ss {
            self.sum_e2_ss = self.sum_e2_ss.add(e2);
            self.sum_t2_ss = self.sum_t2_ss.add(t2);
        }
        let at = tau.abs();
        self.max_t = v.select(at.gt(self.max_t), at, self.max_t);
        let au = u.abs();
        self.n_sat = self.n_sat.add(v.ones(au.gt(self.sat_at)));
        let zero = v.splat(0.0);
        let x = au.sub(self.lim);
        self.sum_x2 = v.select(x.gt(zero), self.sum_x2.add(x.mul(x)), self.sum_x2);
        let tv = v.splat(t);
        if first {
            self.e0 = e;
            // `e0.signum()`: equal for every non-NaN e, and e0 is never NaN (q0 and the
            // references are validated finite, so their difference is at worst infinite).
            self.sgn0 = v.splat(1.0).copysign(e);
            self.band = v.splat(SETTLING_BAND).mul(e.abs());
            self.min_signed = e.abs();
            self.prev_e = e;
            // `if e != 0 { last_out = Some((t, e)) }`.
            self.last_set = not(v, e.eq(zero));
            self.last_t = tv;
            self.last_e = e;
            return;
        }
        let es = e.mul(self.sgn0);
        self.min_signed = v.select(es.lt(self.min_signed), es, self.min_signed);
        let crossed = zero.ge(es).bits() & !self.rise_set;
        if crossed != 0 {
            let (es, pe) = (es.to_array(), self.prev_e.mul(self.sgn0).to_array());
            for l in 0..K {
                if crossed & (1 << l) != 0 {
                    self.rise[l] = t - h + h * pe[l] / (pe[l] - es[l]);
                }
            }
            self.rise_set |= crossed;
        }
        // Outside the band: the last sample outside, and no sample after it yet; inside:
        // the first sample after the last one outside.
        let out = e.abs().gt(self.band);
        self.last_set = self.last_set.or(out);
        self.last_t = v.select(out, tv, self.last_t);
        self.last_e = v.select(out, e, self.last_e);
        let first_in = not(v, out.or(self.after_set));
        self.after_t = v.select(first_in, tv, self.after_t);
        self.after_e = v.select(first_in, e, self.after_e);
        self.after_set = self.after_set.or(first_in).and_not(out);
        self.prev_e = e;
    }

    /// Lane `l` as the scalar accumulator.
    fn lane(&self, l: usize) -> JointAcc {
        let pick = |x: T::V| x.to_array()[l];
        let bit = |m: T::M| m.bits() & (1 << l) != 0;
        JointAcc {
            sum_e2: pick(self.sum_e2),
            sum_e2_ss: pick(self.sum_e2_ss),
            sum_t2: pick(self.sum_t2),
            sum_t2_ss: pick(self.sum_t2_ss),
            max_t: pick(self.max_t),
            n_sat: pick(self.n_sat) as u64,
            sum_x2: pick(self.sum_x2),
            lim: pick(self.lim),
            sat_at: pick(self.sat_at),
            e0: pick(self.e0),
            min_signed: pick(self.min_signed),
            prev_e: pick(self.prev_e),
            rise: (self.rise_set & (1 << l) != 0).then_some(self.rise[l]),
            last_out: bit(self.last_set).then(|| (pick(self.last_t), pick(self.last_e))),
            after_out: bit(self.after_set).then(|| (pick(self.after_t), pick(self.after_e))),
        }
    }
}

/// Lane-wise not.
#[inline(always)]
fn not<T: Isa<K>, const K: usize>(v: T, m: T::M) -> T::M {
    let zero = v.splat(0.0);
    // Every lane holds 0 == 0; take m away.
    zero.eq(zero).and_not(m)
}

/// `MetricsAcc<2>` for K lanes: samples k = 0, 1, 2, ... in order.
#[derive(Clone, Copy)]
pub(crate) struct MetricsAccV<T: Isa<K>, const K: usize> {
    joints: [JointAccV<T, K>; 2],
    clock: SampleClock,
    /// Torque at the last controller sample and the sums of squared increments (N m,
    /// N m^2) per joint.
    last_tau: [T::V; 2],
    sum_d2: [T::V; 2],
}

impl<T: Isa<K>, const K: usize> MetricsAccV<T, K> {
    /// Samples are `t_k = k h`; those with `k >= k_ss` are steady state; `lim` the joints'
    /// torque limits, N m.
    #[inline(always)]
    pub(crate) fn new(v: T, h: f64, k_ss: u64, lim: [f64; 2]) -> Self {
        MetricsAccV {
            joints: [JointAccV::empty(v, lim[0]), JointAccV::empty(v, lim[1])],
            clock: SampleClock::new(h, k_ss),
            last_tau: [v.splat(0.0); 2],
            sum_d2: [v.splat(0.0); 2],
        }
    }

    /// Also accumulates the torque increments between controller samples every `every`
    /// (>= 1) logged samples (`MetricsAcc::with_increments`).
    #[inline(always)]
    pub(crate) fn with_increments(mut self, every: u64) -> Self {
        self.clock = self.clock.with_increments(every);
        self
    }

    /// Sample k of every lane: errors in deg, applied torques in N m, commanded torques
    /// (before clipping) in N m (`MetricsAcc::push`).
    #[inline(always)]
    pub(crate) fn push(&mut self, v: T, e_deg: [T::V; 2], tau: [T::V; 2], u: [T::V; 2]) {
        let (k, ss, t) = self.clock.sample();
        let h = self.clock.h;
        for i in 0..2 {
            self.joints[i].push(v, k == 0, ss, t, h, e_deg[i], tau[i], u[i]);
        }
        if let Some(increment) = self.clock.controller_sample(k) {
            if increment {
                for ((s, t), l) in self.sum_d2.iter_mut().zip(tau).zip(self.last_tau) {
                    let d = t.sub(l);
                    *s = s.add(d.mul(d));
                }
            }
            self.last_tau = tau;
        }
        self.clock.advance(ss);
    }

    /// Lane `l`'s figures (`MetricsAcc::finish`).
    pub(crate) fn finish(&self, l: usize) -> Metrics<2> {
        Metrics {
            joints: self
                .joints
                .iter()
                .zip(&self.sum_d2)
                .map(|(j, s)| self.clock.finish(&j.lane(l), s.to_array()[l]))
                .collect(),
        }
    }
}
