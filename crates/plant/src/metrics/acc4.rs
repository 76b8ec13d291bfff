//! [`MetricsAcc4`]: the streaming accumulator of `MetricsAcc<2>` for four lanes at once, in
//! AVX2 registers (x86-64), for the 4-lane lockstep loop. Each lane performs the operations
//! of `JointAcc::push` in the same order, so each lane's figures are bitwise those of the
//! scalar accumulator (tested through the simulator). The rise time, found once per lane,
//! is computed lane by lane in scalar code.
//!
//! A lane whose simulation diverged keeps being updated with its dummy state; its figures
//! are never read (the lane's result is the error). Lanes with e0 = 0 likewise update
//! fields that `JointAcc::finish` ignores for them.

use super::{JointAcc, Metrics, SETTLING_BAND};
use simd4::{Avx2, F64x4, M64x4};

/// One joint's figures in four lanes (see `JointAcc`).
#[derive(Clone, Copy, Debug)]
struct JointAcc4 {
    sum_e2: F64x4,
    sum_e2_ss: F64x4,
    sum_t2: F64x4,
    sum_t2_ss: F64x4,
    max_t: F64x4,
    /// Saturated samples, counted in f64 (exact below 2^53).
    n_sat: F64x4,
    e0: F64x4,
    /// `e0.signum()`, constant after the first sample.
    sgn0: F64x4,
    /// `SETTLING_BAND * |e0|`, constant after the first sample.
    band: F64x4,
    min_signed: F64x4,
    prev_e: F64x4,
    /// Rise times of the lanes whose bit is set in `rise_set`.
    rise: [f64; 4],
    rise_set: u32,
    last_set: M64x4,
    last_t: F64x4,
    last_e: F64x4,
    after_set: M64x4,
    after_t: F64x4,
    after_e: F64x4,
}

impl JointAcc4 {
    /// Before any sample (every field as `JointAcc::default()`).
    #[inline(always)]
    fn empty(v: Avx2) -> JointAcc4 {
        let zero = v.splat(0.0);
        let none = zero.lt(zero);
        JointAcc4 {
            sum_e2: zero,
            sum_e2_ss: zero,
            sum_t2: zero,
            sum_t2_ss: zero,
            max_t: zero,
            n_sat: zero,
            e0: zero,
            sgn0: zero,
            band: zero,
            min_signed: zero,
            prev_e: zero,
            rise: [0.0; 4],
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
    /// applied torque `tau` (N m), saturation `sat`; `ss`: whether the sample is in the
    /// steady state, `first`: whether k = 0.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // one sample's fields, as the scalar push
    fn push(
        &mut self,
        v: Avx2,
        first: bool,
        ss: bool,
        t: f64,
        h: f64,
        e: F64x4,
        tau: F64x4,
        sat: M64x4,
    ) {
        let e2 = e.mul(e);
        let t2 = tau.mul(tau);
        self.sum_e2 = self.sum_e2.add(e2);
        self.sum_t2 = self.sum_t2.add(t2);
        if ss {
            self.sum_e2_ss = self.sum_e2_ss.add(e2);
            self.sum_t2_ss = self.sum_t2_ss.add(t2);
        }
        let at = tau.abs();
        self.max_t = F64x4::select(at.gt(self.max_t), at, self.max_t);
        self.n_sat = self.n_sat.add(sat.ones());
        let zero = v.splat(0.0);
        let tv = v.splat(t);
        if first {
            self.e0 = e;
            // `e0.signum()` (e is finite: the state is).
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
        self.min_signed = F64x4::select(es.lt(self.min_signed), es, self.min_signed);
        let crossed = zero.ge(es).bits() & !self.rise_set;
        if crossed != 0 {
            let (es, pe) = (es.to_array(), self.prev_e.mul(self.sgn0).to_array());
            for l in 0..4 {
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
        self.last_t = F64x4::select(out, tv, self.last_t);
        self.last_e = F64x4::select(out, e, self.last_e);
        let first_in = not(v, out.or(self.after_set));
        self.after_t = F64x4::select(first_in, tv, self.after_t);
        self.after_e = F64x4::select(first_in, e, self.after_e);
        self.after_set = self.after_set.or(first_in).and_not(out);
        self.prev_e = e;
    }

    /// Lane `l` as the scalar accumulator.
    fn lane(&self, l: usize) -> JointAcc {
        let pick = |x: F64x4| x.to_array()[l];
        let bit = |m: M64x4| m.bits() & (1 << l) != 0;
        JointAcc {
            sum_e2: pick(self.sum_e2),
            sum_e2_ss: pick(self.sum_e2_ss),
            sum_t2: pick(self.sum_t2),
            sum_t2_ss: pick(self.sum_t2_ss),
            max_t: pick(self.max_t),
            n_sat: pick(self.n_sat) as u64,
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
fn not(v: Avx2, m: M64x4) -> M64x4 {
    let zero = v.splat(0.0);
    // Every lane holds 0 == 0; take m away.
    zero.eq(zero).and_not(m)
}

/// `MetricsAcc<2>` for four lanes: samples k = 0, 1, 2, ... in order.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MetricsAcc4 {
    joints: [JointAcc4; 2],
    h: f64,
    k_ss: u64,
    n: u64,
    n_ss: u64,
}

impl MetricsAcc4 {
    /// Samples are `t_k = k h`; those with `k >= k_ss` are steady state.
    #[inline(always)]
    pub(crate) fn new(v: Avx2, h: f64, k_ss: u64) -> MetricsAcc4 {
        MetricsAcc4 {
            joints: [JointAcc4::empty(v); 2],
            h,
            k_ss,
            n: 0,
            n_ss: 0,
        }
    }

    /// Sample k of every lane: errors in deg, applied torques in N m, whether each joint's
    /// command was clipped (`MetricsAcc::push`).
    #[inline(always)]
    pub(crate) fn push(&mut self, v: Avx2, e_deg: [F64x4; 2], tau: [F64x4; 2], sat: [M64x4; 2]) {
        let k = self.n;
        let ss = k >= self.k_ss;
        let t = k as f64 * self.h;
        for i in 0..2 {
            self.joints[i].push(v, k == 0, ss, t, self.h, e_deg[i], tau[i], sat[i]);
        }
        self.n += 1;
        self.n_ss += u64::from(ss);
    }

    /// Lane `l`'s figures (`MetricsAcc::finish`).
    pub(crate) fn finish(&self, l: usize) -> Metrics<2> {
        Metrics {
            joints: self
                .joints
                .iter()
                .map(|j| j.lane(l).finish(self.n, self.n_ss))
                .collect(),
        }
    }
}
