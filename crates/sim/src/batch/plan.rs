//! One batch entry point for any plan ([`PlanBatch`]): the 2-DOF lockstep ([`BatchPlan`]),
//! the serial-chain lockstep (`batch/chain.rs`) or one [`SimPlan::metrics`] per law, chosen
//! from the plan, bitwise equal to [`SimPlan::metrics`] whichever runs (docs/simulation.md
//! §7.9).

#[cfg(target_arch = "x86_64")]
use super::chain::ChainLoop;
#[cfg(target_arch = "x86_64")]
use super::LawV;
use super::{BatchPlan, Simd, LANES};
use crate::metrics::Metrics;
use crate::sim::{ControllerMode, IntegratorKind, SimError, SimPlan};
use crate::{Controller, PdFf, SfcFf};
use robot::{RobotModel, TwoLinkArm};
use std::any::Any;

/// A control law [`PlanBatch::metrics_batch`] can run in lockstep: its lane form.
pub trait LockstepLaw<const N: usize>: Controller<N> + Sized + 'static {
    /// What the lockstep loops evaluate of this law.
    fn lane_form(&self) -> LaneForm<'_, N>;
}

/// The laws the lockstep loops know ([`LockstepLaw::lane_form`]).
#[derive(Clone, Copy, Debug)]
pub enum LaneForm<'a, const N: usize> {
    /// PD+ff gains.
    Pd(&'a PdFf<N>),
    /// SFC+ff maps.
    Sfc(&'a SfcFf<N>),
}

impl<const N: usize> LockstepLaw<N> for PdFf<N> {
    fn lane_form(&self) -> LaneForm<'_, N> {
        LaneForm::Pd(self)
    }
}

impl<const N: usize> LockstepLaw<N> for SfcFf<N> {
    fn lane_form(&self) -> LaneForm<'_, N> {
        LaneForm::Sfc(self)
    }
}

/// Which simulator a [`PlanBatch`] runs.
enum Route<'a, const N: usize> {
    /// The 2-DOF arm's lockstep.
    TwoLink(BatchPlan<'a, TwoLinkArm>),
    /// The serial chain's lockstep.
    #[cfg(target_arch = "x86_64")]
    Chain(ChainLoop<'a, N>),
    /// One simulation per law.
    Scalar,
}

/// A [`SimPlan`] with the lockstep simulator that fits it, if any: the paper's 2-DOF arm
/// ([`BatchPlan`]), or a serial chain (DP5, continuous controller, no rig) with SFC+ff or
/// PD+ff laws in AVX-512 (8 lanes) or AVX2 (4 lanes) registers; otherwise every law is
/// simulated on its own. Cheap to build (it borrows the plan's references); `Send + Sync`.
pub struct PlanBatch<'a, P: RobotModel<N> + 'static, const N: usize> {
    plan: &'a SimPlan<P, N>,
    route: Route<'a, N>,
    simd: Simd,
}

impl<'a, P: RobotModel<N> + 'static, const N: usize> PlanBatch<'a, P, N> {
    /// The batch simulator of `plan`, with all the SIMD the processor has.
    pub fn new(plan: &'a SimPlan<P, N>) -> Self {
        let route = if let Some(p) = (plan as &dyn Any).downcast_ref::<SimPlan<TwoLinkArm, 2>>() {
            Route::TwoLink(BatchPlan::new(p))
        } else {
            #[cfg(target_arch = "x86_64")]
            {
                chain_loop(plan).map_or(Route::Scalar, Route::Chain)
            }
            #[cfg(not(target_arch = "x86_64"))]
            {
                Route::Scalar
            }
        };
        PlanBatch {
            plan,
            route,
            simd: Simd::detected(),
        }
    }

    /// This batch with at most the instruction set `max`: the same bits, for tests and
    /// comparisons ([`Simd::Portable`]: the chain's laws one at a time).
    pub fn with_simd(mut self, max: Simd) -> Self {
        self.simd = max.min(Simd::detected());
        if let Route::TwoLink(bp) = self.route {
            self.route = Route::TwoLink(bp.with_simd(max));
        }
        self
    }

    /// Whether [`PlanBatch::metrics_batch`] runs a lockstep loop (else one
    /// [`SimPlan::metrics`] per law).
    pub fn is_lockstep(&self) -> bool {
        match &self.route {
            Route::TwoLink(bp) => bp.is_lockstep(),
            #[cfg(target_arch = "x86_64")]
            Route::Chain(_) => self.simd >= Simd::Avx2,
            Route::Scalar => false,
        }
    }

    /// How many laws a call should bring at once to fill the lanes ([`LANES`]).
    pub fn lanes(&self) -> usize {
        LANES
    }

    /// `cs[i]`'s metrics at index i, bitwise equal to `plan.metrics(cs[i])`; any length
    /// (remainders of the lane count run as one chunk padded with copies of the last law).
    pub fn metrics_batch<C: LockstepLaw<N>>(&self, cs: &[&C]) -> Vec<Result<Metrics<N>, SimError>> {
        match &self.route {
            Route::TwoLink(bp) if bp.is_lockstep() => {
                if let Some(out) = two_link::<C, PdFf<2>, N>(bp, cs) {
                    return out;
                }
                if let Some(out) = two_link::<C, SfcFf<2>, N>(bp, cs) {
                    return out;
                }
            }
            #[cfg(target_arch = "x86_64")]
            Route::Chain(lp) => {
                if let Some(out) = self.chain_batch(lp, cs) {
                    return out;
                }
            }
            _ => {}
        }
        cs.iter().map(|c| self.plan.metrics(*c)).collect()
    }

    /// The chain lockstep over chunks of the lane count, or `None` without AVX2.
    #[cfg(target_arch = "x86_64")]
    fn chain_batch<C: LockstepLaw<N>>(
        &self,
        lp: &ChainLoop<'_, N>,
        cs: &[&C],
    ) -> Option<Vec<Result<Metrics<N>, SimError>>> {
        {
            let k = match self.simd {
                Simd::Avx512 => 8,
                Simd::Avx2 => 4,
                Simd::Portable => return None,
            };
            let mut out = Vec::with_capacity(cs.len());
            for chunk in cs.chunks(k) {
                if chunk.len() == 1 {
                    out.push(self.plan.metrics(chunk[0]));
                    continue;
                }
                let lane = |l: usize| chunk[l.min(chunk.len() - 1)].lane_form();
                let r: Vec<Result<Metrics<N>, SimError>> = if k == 8 {
                    let v = lanes::Avx512::new()?;
                    let law = chain_law::<8, N>(std::array::from_fn(lane));
                    // SAFETY: the token was just obtained.
                    unsafe { lp.run_avx512(v, &law) }.into()
                } else {
                    let v = lanes::Avx2::new()?;
                    let law = chain_law::<4, N>(std::array::from_fn(lane));
                    // SAFETY: the token was just obtained.
                    unsafe { lp.run_avx2(v, &law) }.into()
                };
                out.extend(r.into_iter().take(chunk.len()));
            }
            Some(out)
        }
    }
}

/// The 2-DOF lockstep of `cs` if every law is a `L` (then N = 2), with the metrics as
/// `Metrics<N>`.
fn two_link<C: LockstepLaw<N>, L: super::BatchController + 'static, const N: usize>(
    bp: &BatchPlan<'_, TwoLinkArm>,
    cs: &[&C],
) -> Option<Vec<Result<Metrics<N>, SimError>>> {
    let laws: Vec<&L> = cs
        .iter()
        .map(|c| (*c as &dyn Any).downcast_ref::<L>())
        .collect::<Option<_>>()?;
    Some(
        bp.metrics_batch(&laws)
            .into_iter()
            .map(|r| r.map(|m| Metrics { joints: m.joints }))
            .collect(),
    )
}

#[cfg(target_arch = "x86_64")]
/// The K laws' lane form (all PD+ff or all SFC+ff; a mixed chunk takes the kind of lane
/// 0, with lane 0's law in the other lanes, and is never built: a batch holds one law type).
fn chain_law<const K: usize, const N: usize>(forms: [LaneForm<'_, N>; K]) -> LawV<'_, K, N> {
    match forms[0] {
        LaneForm::Pd(first) => LawV::pd(forms.map(|f| match f {
            LaneForm::Pd(p) => p,
            LaneForm::Sfc(_) => first,
        })),
        LaneForm::Sfc(first) => LawV::sfc(forms.map(|f| match f {
            LaneForm::Sfc(s) => s,
            LaneForm::Pd(_) => first,
        })),
    }
}

#[cfg(target_arch = "x86_64")]
/// The chain loop of `plan`, if the chain lockstep applies: a serial-chain plant, DP5, a
/// continuous controller, no rig.
fn chain_loop<P: RobotModel<N>, const N: usize>(plan: &SimPlan<P, N>) -> Option<ChainLoop<'_, N>> {
    let cfg = plan.config();
    let chain = plan.plant().as_serial_chain()?;
    let (refs, slots) = plan.refs();
    let applies = cfg.integrator == IntegratorKind::Dp5
        && cfg.mode == ControllerMode::Continuous
        && plan.hold() == 0
        && !plan.has_rig()
        && slots == 5
        && refs.len() == plan.n_steps() * 5 + 1;
    applies.then(|| ChainLoop {
        chain,
        refs,
        n_steps: plan.n_steps(),
        h: cfg.step,
        w: *plan.dp5_weights(),
        k_ss: plan.k_ss(),
        lim: std::array::from_fn(|i| cfg.torque_limits[i]),
        q0: std::array::from_fn(|i| cfg.q0[i]),
        qd0: std::array::from_fn(|i| cfg.qd0[i]),
    })
}

impl<P: RobotModel<N> + 'static, const N: usize> SimPlan<P, N> {
    /// This plan's batch simulator ([`PlanBatch`]): the lockstep loop that fits it, or one
    /// simulation per law.
    pub fn batch(&self) -> PlanBatch<'_, P, N> {
        PlanBatch::new(self)
    }
}
