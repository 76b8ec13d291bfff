//! The portable lockstep loop of K controllers on a plan with a rig (docs/rig.md §9.3):
//! the 2-DOF rig fast path of `sim/rig_loop.rs` with the dynamics stages in `[component][lane]`
//! arrays, and the rig's per-sample work done by the same [`RigLanes`] code for K lanes
//! (one noise stream for all lanes: they run the same plan). Bitwise equal to
//! [`crate::SimPlan::metrics`] per lane (tested).

use super::{mask_diverged, sin_cos_lanes, BatchPlan, LaneFeedback, Lanes, Ref};
use crate::integrator::{dp5_step, Slopes};
use crate::metrics::{Metrics, MetricsAcc};
use crate::rig::PositionSource;
use crate::sim::rig_loop::{RigLanes, RigNoise, RigPlan, Sampler};
use crate::sim::SimError;
use robot::fastmath::{sin_cos2_near_lanes, SinCosLanes};
use robot::model::{RobotModel, TwoLinkArm};

impl<P: RobotModel<2>> BatchPlan<'_, P> {
    /// The lockstep loop of `K` controllers with the plan's rig `rp`: the scalar 2-DOF rig
    /// loop, lane by lane in the same operation order.
    #[inline(always)]
    pub(super) fn lockstep_rig<const K: usize, F: LaneFeedback<K>>(
        &self,
        arm: &TwoLinkArm,
        rp: &RigPlan<2>,
        cs: &F,
    ) -> [Result<Metrics<2>, SimError>; K] {
        let (h, n, w, lim, y0) = self.loop_params();
        let hold = self.plan.hold().max(1);
        let cfg = self.plan.config();
        let mut y: Lanes<K> = std::array::from_fn(|i| [y0[i]; K]);
        let mut acc = [MetricsAcc::<2>::new(h, self.k_ss, &lim).with_increments(hold as u64); K];
        let mut err: [Option<SimError>; K] = std::array::from_fn(|_| None);
        let mut live = K;
        let mut noise = RigNoise::new(&rp.rig);
        let mut rig = RigLanes::<2, K>::new(rp, hold as f64 * h, &cfg.qd0);
        let mut sampler = Sampler::new(hold);
        let measured = rp.rig.metrics_from == PositionSource::Measured;
        for k in 0..=n {
            let r0 = &self.refs[k * 5];
            let ym = rig.measure(&[y[0], y[1]], &noise.draw());
            if sampler.due() {
                let (e, ed) = rig.errors(k == 0, r0, &ym, &[y[2], y[3]]);
                let fb = cs.feedback_lanes(&e, &ed);
                let mut u = [[0.0; K]; 2];
                for i in 0..2 {
                    for l in 0..K {
                        u[i][l] = fb[i][l] + r0.ff[i];
                    }
                }
                rig.command(k, &u, &lim);
            }
            rig.apply(k);
            let tau = rig.torque(0, &lim);
            let qm = if measured { ym } else { [y[0], y[1]] };
            observe_rig(&mut acc, &err, r0, &qm, &tau, &rig.applied_u);
            if k == n {
                break;
            }
            let sc0 = sin_cos_lanes(&y);
            let a = arm.accel_sc_lanes(&sc0, &[y[2], y[3]], &tau);
            let k1 = [y[2], y[3], a[0], a[1]];
            let mut st = RigStagesLanes {
                arm,
                tau: std::array::from_fn(|i| if i == 0 { tau } else { rig.torque(i, &lim) }),
                q0: [y[0], y[1]],
                sc0,
            };
            y = dp5_step(&w, &y, &k1, &mut st);
            rig.advance();
            mask_diverged(&mut y, y0, &mut err, &mut live, (k + 1) as f64 * h);
            if live == 0 {
                break;
            }
        }
        std::array::from_fn(|l| match err[l].take() {
            Some(e) => Err(e),
            None => Ok(acc[l].finish()),
        })
    }
}

/// Stages 2..=6 of one step of all lanes with the rig's stage torques (angles rotated from
/// the step's start).
struct RigStagesLanes<'a, const K: usize> {
    arm: &'a TwoLinkArm,
    /// Applied torque at each stage, `[stage][joint][lane]`, N m.
    tau: [[[f64; K]; 2]; 6],
    q0: [[f64; K]; 2],
    sc0: SinCosLanes<K>,
}

impl<const K: usize> Slopes<Lanes<K>> for RigStagesLanes<'_, K> {
    #[inline(always)]
    fn slope(&mut self, i: usize, y: &Lanes<K>) -> Lanes<K> {
        let sc = sin_cos2_near_lanes(&[y[0], y[1]], &self.q0, &self.sc0);
        let a = self.arm.accel_sc_lanes(&sc, &[y[2], y[3]], &self.tau[i]);
        [y[2], y[3], a[0], a[1]]
    }
}

/// Pushes sample k of every live lane into its accumulator: the error of the positions
/// `qm` the metrics use (rad), the applied torques (N m) and the law's output the applied
/// command came from (N m).
#[inline(always)]
fn observe_rig<const K: usize>(
    acc: &mut [MetricsAcc<2>; K],
    err: &[Option<SimError>; K],
    r0: &Ref,
    qm: &[[f64; K]; 2],
    tau: &[[f64; K]; 2],
    u: &[[f64; K]; 2],
) {
    for l in 0..K {
        if err[l].is_none() {
            let e = [
                (r0.q[0] - qm[0][l]).to_degrees(),
                (r0.q[1] - qm[1][l]).to_degrees(),
            ];
            acc[l].push(&e, &[tau[0][l], tau[1][l]], &[u[0][l], u[1][l]]);
        }
    }
}
