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
#[cfg(target_arch = "x86_64")]
use crate::sim::rig_loop::RigPlan;
#[cfg(target_arch = "x86_64")]
use crate::sim::Reference;
use crate::sim::{ControllerMode, IntegratorKind, SimError, SimPlan};
use crate::{Controller, PdFf, SfcFf};
use robot::{RobotModel, TwoLinkArm};
use std::any::Any;

/// A control law the batch entry points ([`PlanBatch::metrics_batch`],
/// [`BatchPlan::metrics_batch`], [`metrics_over_plans`]) take: its lane form, if the
/// lockstep loops know it. Implemented for [`PdFf`] and [`SfcFf`], and for
/// `dyn Controller<N>` (no lane form: each law is simulated on its own; use it for any
/// other law).
pub trait LockstepLaw<const N: usize>: Controller<N> {
    /// What the lockstep loops evaluate of this law (default: nothing, and the law is
    /// simulated on its own).
    fn lane_form(&self) -> Option<LaneForm<'_, N>> {
        None
    }
}

impl<const N: usize> LockstepLaw<N> for dyn Controller<N> + '_ {}

/// The laws the lockstep loops know ([`LockstepLaw::lane_form`]).
#[derive(Clone, Copy, Debug)]
pub enum LaneForm<'a, const N: usize> {
    /// PD+ff gains.
    Pd(&'a PdFf<N>),
    /// SFC+ff maps.
    Sfc(&'a SfcFf<N>),
}

impl<'a, const N: usize> LaneForm<'a, N> {
    /// The PD+ff law, if this is one.
    pub fn pd(self) -> Option<&'a PdFf<N>> {
        match self {
            LaneForm::Pd(p) => Some(p),
            LaneForm::Sfc(_) => None,
        }
    }

    /// The SFC+ff law, if this is one.
    pub fn sfc(self) -> Option<&'a SfcFf<N>> {
        match self {
            LaneForm::Sfc(s) => Some(s),
            LaneForm::Pd(_) => None,
        }
    }
}

impl<const N: usize> LockstepLaw<N> for PdFf<N> {
    fn lane_form(&self) -> Option<LaneForm<'_, N>> {
        Some(LaneForm::Pd(self))
    }
}

impl<const N: usize> LockstepLaw<N> for SfcFf<N> {
    fn lane_form(&self) -> Option<LaneForm<'_, N>> {
        Some(LaneForm::Sfc(self))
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
/// ([`BatchPlan`]), or a serial chain (DP5, a continuous controller or a rig without
/// friction law) with SFC+ff or PD+ff laws in AVX-512 (8 lanes) or AVX2 (4 lanes)
/// registers; otherwise every law is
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
    pub fn metrics_batch<C: LockstepLaw<N> + ?Sized>(
        &self,
        cs: &[&C],
    ) -> Vec<Result<Metrics<N>, SimError>> {
        match &self.route {
            Route::TwoLink(bp) if bp.is_lockstep() => {
                if let Some(out) = two_link(bp, cs) {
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
    fn chain_batch<C: LockstepLaw<N> + ?Sized>(
        &self,
        lp: &ChainLoop<'_, N>,
        cs: &[&C],
    ) -> Option<Vec<Result<Metrics<N>, SimError>>> {
        {
            let k = chain_width(self.simd)?;
            let mut out = Vec::with_capacity(cs.len());
            for chunk in cs.chunks(k) {
                if chunk.len() == 1 {
                    out.push(self.plan.metrics(chunk[0]));
                    continue;
                }
                let lanes: [&C; 8] = std::array::from_fn(|l| chunk[l.min(chunk.len() - 1)]);
                let r = chain_chunk(lp, k, lanes, &[lp.chain; 8])?;
                out.extend(r.into_iter().take(chunk.len()));
            }
            Some(out)
        }
    }
}

/// The lanes of one chain lockstep chunk with the instruction set `s` (`None`: no lockstep).
#[cfg(target_arch = "x86_64")]
fn chain_width(s: Simd) -> Option<usize> {
    match s {
        Simd::Avx512 => Some(8),
        Simd::Avx2 => Some(4),
        Simd::Portable => None,
    }
}

#[cfg(target_arch = "x86_64")]
/// The chain lockstep of one chunk of `k` (8: AVX-512, else 4: AVX2) lanes, lane l = law
/// `laws[l]` on plant `plants[l]` (the first `k` of each), or `None` without the
/// instruction set or a lane form of the laws ([`LawV::of`]).
fn chain_chunk<C: LockstepLaw<N> + ?Sized, const N: usize>(
    lp: &ChainLoop<'_, N>,
    k: usize,
    laws: [&C; 8],
    plants: &[&robot::SerialChain<N>; 8],
) -> Option<Vec<Result<Metrics<N>, SimError>>> {
    Some(if k == 8 {
        let v = lanes::Avx512::new()?;
        let law = LawV::<8, N>::of(laws)?;
        // SAFETY: the token was just obtained.
        unsafe { lp.run_avx512(v, &law, plants) }.into()
    } else {
        let v = lanes::Avx2::new()?;
        let law = LawV::<4, N>::of(std::array::from_fn(|l| laws[l]))?;
        let four = std::array::from_fn(|l| plants[l]);
        // SAFETY: the token was just obtained.
        unsafe { lp.run_avx2(v, &law, &four) }.into()
    })
}

/// `law`'s metrics on each of `plans` at index i, bitwise equal to `plans[i].metrics(law)`,
/// with at most the instruction set `max`. Plans that differ only in their plant's
/// parameters (plant variants, docs/rig.md §9.6: masses, centres of mass, inertias and
/// friction; the same kinematics, step, references, limits and initial state) run in
/// lockstep, one plan per lane, led by the first plan of their chunk: serial chains in
/// chunks of eight (AVX-512) or four (AVX2), the 2-DOF arm in chunks of eight (one AVX-512
/// group or two AVX2 groups). A chunk with a plan that does not fit its first (with a rig:
/// a rig that is not the same bit for bit, such as another noise seed), and every plan
/// without a lockstep loop (a rig friction law, another integrator), is simulated one plan
/// at a time.
pub fn metrics_over_plans<
    P: RobotModel<N> + 'static,
    C: LockstepLaw<N> + ?Sized,
    const N: usize,
>(
    plans: &[&SimPlan<P, N>],
    law: &C,
    max: Simd,
) -> Vec<Result<Metrics<N>, SimError>> {
    #[cfg(target_arch = "x86_64")]
    if let Some(out) = two_link_variants(plans, law, max) {
        return out;
    }
    #[cfg(target_arch = "x86_64")]
    if let Some(k) = chain_width(max.min(Simd::detected())) {
        let mut out = Vec::with_capacity(plans.len());
        for chunk in plans.chunks(k) {
            out.extend(variant_chunk(chunk, law, k));
        }
        return out;
    }
    let _ = max;
    plans.iter().map(|p| p.metrics(law)).collect()
}

#[cfg(target_arch = "x86_64")]
/// [`metrics_over_plans`] when `plans` are 2-DOF plans and `law` has a lane form (else
/// `None`): chunks of [`LANES`] arm variants in the 2-DOF lockstep ([`arm_chunk`]).
fn two_link_variants<P: RobotModel<N> + 'static, C: LockstepLaw<N> + ?Sized, const N: usize>(
    plans: &[&SimPlan<P, N>],
    law: &C,
    max: Simd,
) -> Option<Vec<Result<Metrics<N>, SimError>>> {
    let plans: Vec<&SimPlan<TwoLinkArm, 2>> = plans
        .iter()
        .map(|p| (*p as &dyn Any).downcast_ref::<SimPlan<TwoLinkArm, 2>>())
        .collect::<Option<_>>()?;
    /// `law` as the 2-DOF law `L`, if it is one.
    fn typed<L: 'static, T: 'static>(law: Option<&T>) -> Option<&L> {
        (law? as &dyn Any).downcast_ref::<L>()
    }
    let form = law.lane_form()?;
    let out = match form {
        LaneForm::Pd(_) => arm_variants(&plans, typed::<PdFf<2>, _>(form.pd())?, max),
        LaneForm::Sfc(_) => arm_variants(&plans, typed::<SfcFf<2>, _>(form.sfc())?, max),
    };
    Some(
        out.into_iter()
            .map(|r| r.map(|m| Metrics { joints: m.joints }))
            .collect(),
    )
}

#[cfg(target_arch = "x86_64")]
/// `law` on each 2-DOF plan of `plans`, chunk by chunk of [`LANES`].
fn arm_variants<C: LockstepLaw<2> + ?Sized>(
    plans: &[&SimPlan<TwoLinkArm, 2>],
    law: &C,
    max: Simd,
) -> Vec<Result<Metrics<2>, SimError>> {
    let mut out = Vec::with_capacity(plans.len());
    for chunk in plans.chunks(LANES) {
        match arm_chunk(chunk, law, max) {
            Some(r) => out.extend(r),
            None => out.extend(chunk.iter().map(|p| p.metrics(law))),
        }
    }
    out
}

#[cfg(target_arch = "x86_64")]
/// The 2-DOF lockstep of `law` on a chunk of plans ([`arm_lanes`]), or `None`.
fn arm_chunk<C: LockstepLaw<2> + ?Sized>(
    chunk: &[&SimPlan<TwoLinkArm, 2>],
    law: &C,
    max: Simd,
) -> Option<Vec<Result<Metrics<2>, SimError>>> {
    let (lead, arms) = arm_lanes(chunk, max)?;
    let r = lead.simd_chunk(&arms, &[law; 8])?;
    Some(r.into_iter().take(chunk.len()).collect())
}

#[cfg(target_arch = "x86_64")]
/// The lockstep plan of a chunk of 2 to [`LANES`] 2-DOF plans (led by the first, with at
/// most the instruction set `max`) and the arm of every lane (padding lanes repeat the
/// last plan's), if every plan's loop is its first's but for the arm ([`same_arm_loop`]).
fn arm_lanes<'a>(
    chunk: &[&'a SimPlan<TwoLinkArm, 2>],
    max: Simd,
) -> Option<(BatchPlan<'a, TwoLinkArm>, [&'a TwoLinkArm; 8])> {
    if !(2..=LANES).contains(&chunk.len()) {
        return None;
    }
    let lead = BatchPlan::new(chunk[0]).with_simd(max);
    if !lead.is_lockstep() {
        return None;
    }
    let mut arms = [chunk[0].plant(); 8];
    for (l, p) in chunk.iter().enumerate().skip(1) {
        if !same_arm_loop(&lead, &BatchPlan::new(p)) {
            return None;
        }
        arms[l] = p.plant();
    }
    for l in chunk.len()..8 {
        arms[l] = arms[chunk.len() - 1];
    }
    Some((lead, arms))
}

#[cfg(target_arch = "x86_64")]
/// Whether the 2-DOF lockstep loops of `a` and `b` differ at most in their arms: bit for
/// bit the same step, step count, DP5 weights, steady-state start, limits, initial state,
/// hold, references and rig (both in lockstep).
fn same_arm_loop(a: &BatchPlan<'_, TwoLinkArm>, b: &BatchPlan<'_, TwoLinkArm>) -> bool {
    let (ha, na, wa, la, ya) = a.loop_params();
    let (hb, nb, wb, lb, yb) = b.loop_params();
    b.is_lockstep()
        && ha.to_bits() == hb.to_bits()
        && na == nb
        && wa == wb
        && same_bits(&la, &lb)
        && same_bits(&ya, &yb)
        && a.k_ss == b.k_ss
        && a.plan.hold() == b.plan.hold()
        && same_rig(a.rig, b.rig)
        && same_refs(a.refs, b.refs)
}

#[cfg(target_arch = "x86_64")]
/// [`metrics_over_plans`] of one chunk of at most `k` plans.
fn variant_chunk<P: RobotModel<N> + 'static, C: LockstepLaw<N> + ?Sized, const N: usize>(
    chunk: &[&SimPlan<P, N>],
    law: &C,
    k: usize,
) -> Vec<Result<Metrics<N>, SimError>> {
    let one_by_one = || chunk.iter().map(|p| p.metrics(law)).collect();
    let Some((lead, plants)) = variant_lanes(chunk) else {
        return one_by_one();
    };
    match chain_chunk(&lead, k, [law; 8], &plants) {
        Some(r) => r.into_iter().take(chunk.len()).collect(),
        None => one_by_one(),
    }
}

#[cfg(target_arch = "x86_64")]
/// The chain loop of a chunk of 2 to 8 plant variants (led by the first) and the plant of
/// every lane (padding lanes repeat the last plan's), if they can run in lockstep.
#[allow(clippy::type_complexity)]
fn variant_lanes<'a, P: RobotModel<N> + 'static, const N: usize>(
    chunk: &[&'a SimPlan<P, N>],
) -> Option<(ChainLoop<'a, N>, [&'a robot::SerialChain<N>; 8])> {
    if !(2..=8).contains(&chunk.len()) {
        return None;
    }
    let lead = chain_loop(chunk[0])?;
    let mut plants = [lead.chain; 8];
    for (l, p) in chunk.iter().enumerate().skip(1) {
        let lp = chain_loop(p).filter(|lp| same_loop(&lead, lp))?;
        plants[l] = lp.chain;
    }
    for l in chunk.len()..8 {
        plants[l] = plants[chunk.len() - 1];
    }
    Some((lead, plants))
}

/// How many of `plans` [`metrics_over_plans`] with at most the instruction set `max`
/// simulates in lockstep (the rest one at a time).
pub fn plans_in_lockstep<P: RobotModel<N> + 'static, const N: usize>(
    plans: &[&SimPlan<P, N>],
    max: Simd,
) -> usize {
    #[cfg(target_arch = "x86_64")]
    {
        let Some(k) = chain_width(max.min(Simd::detected())) else {
            return 0;
        };
        let two_link: Option<Vec<&SimPlan<TwoLinkArm, 2>>> = plans
            .iter()
            .map(|p| (*p as &dyn Any).downcast_ref::<SimPlan<TwoLinkArm, 2>>())
            .collect();
        if let Some(two_link) = two_link {
            return two_link
                .chunks(LANES)
                .filter(|c| arm_lanes(c, max).is_some())
                .map(|c| c.len())
                .sum();
        }
        plans
            .chunks(k)
            .filter(|c| variant_lanes(c).is_some())
            .map(|c| c.len())
            .sum()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = (plans, max);
        0
    }
}

#[cfg(target_arch = "x86_64")]
/// Whether the chain loops `a` and `b` differ at most in their plants' dynamic parameters
/// (bit for bit the same step, weights, references, limits and initial state, and
/// [`robot::SerialChain::same_kinematics`]).
fn same_loop<const N: usize>(a: &ChainLoop<'_, N>, b: &ChainLoop<'_, N>) -> bool {
    a.n_steps == b.n_steps
        && a.hold == b.hold
        && same_rig(a.rig, b.rig)
        && a.h.to_bits() == b.h.to_bits()
        && a.w == b.w
        && a.k_ss == b.k_ss
        && same_bits(&a.lim, &b.lim)
        && same_bits(&a.q0, &b.q0)
        && same_bits(&a.qd0, &b.qd0)
        && a.chain.same_kinematics(b.chain)
        && same_refs(a.refs, b.refs)
}

#[cfg(target_arch = "x86_64")]
/// Whether `x` and `y` hold the same numbers bit for bit.
fn same_bits(x: &[f64], y: &[f64]) -> bool {
    x.len() == y.len() && x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits())
}

#[cfg(target_arch = "x86_64")]
/// Whether two reference tables (desired states and feedforward per stage) are the same
/// table or equal bit for bit.
fn same_refs<const N: usize>(a: &[Reference<N>], b: &[Reference<N>]) -> bool {
    std::ptr::eq(a, b)
        || (a.len() == b.len()
            && a.iter().zip(b).all(|(r, s)| {
                same_bits(r.q.as_slice(), s.q.as_slice())
                    && same_bits(r.v.as_slice(), s.v.as_slice())
                    && same_bits(r.ff.as_slice(), s.ff.as_slice())
            }))
}

#[cfg(target_arch = "x86_64")]
/// Whether two chain loops' rigs are the same bit for bit (or both absent): the lanes of a
/// rig lockstep share one noise stream and one rig configuration, so variants whose rigs
/// differ (another gain, delay or noise seed, docs/rig.md §9.6) run one at a time. The
/// derived `Debug` prints every `f64` in its shortest round-trip form (-0 as `-0.0`), so
/// equal texts are equal bits; a rig plan holds no NaN (validated at `SimPlan::with_rig`).
fn same_rig<const N: usize>(a: Option<&RigPlan<N>>, b: Option<&RigPlan<N>>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => std::ptr::eq(a, b) || format!("{a:?}") == format!("{b:?}"),
        _ => false,
    }
}

/// The 2-DOF lockstep of `cs` (then N = 2) if every law has a lane form of one kind, with
/// the metrics as `Metrics<N>`.
fn two_link<C: LockstepLaw<N> + ?Sized, const N: usize>(
    bp: &BatchPlan<'_, TwoLinkArm>,
    cs: &[&C],
) -> Option<Vec<Result<Metrics<N>, SimError>>> {
    /// Every law of `forms` as an `L` (`pick` its kind), or `None`.
    fn typed<'l, L: 'static, T: 'static, const N: usize>(
        forms: &[LaneForm<'l, N>],
        pick: fn(LaneForm<'l, N>) -> Option<&'l T>,
    ) -> Option<Vec<&'l L>> {
        forms
            .iter()
            .map(|f| (pick(*f)? as &dyn Any).downcast_ref::<L>())
            .collect()
    }
    let forms: Vec<LaneForm<'_, N>> = cs.iter().map(|c| c.lane_form()).collect::<Option<_>>()?;
    let out = match forms.first()? {
        LaneForm::Pd(_) => bp.metrics_batch(&typed::<PdFf<2>, _, N>(&forms, LaneForm::pd)?),
        LaneForm::Sfc(_) => bp.metrics_batch(&typed::<SfcFf<2>, _, N>(&forms, LaneForm::sfc)?),
    };
    Some(
        out.into_iter()
            .map(|r| r.map(|m| Metrics { joints: m.joints }))
            .collect(),
    )
}

#[cfg(target_arch = "x86_64")]
/// The chain loop of `plan`, if the chain lockstep applies: a serial-chain plant, DP5, a
/// continuous controller without rig, or a rig without friction law.
fn chain_loop<P: RobotModel<N>, const N: usize>(plan: &SimPlan<P, N>) -> Option<ChainLoop<'_, N>> {
    let cfg = plan.config();
    let chain = plan.plant().as_serial_chain()?;
    let (refs, slots) = plan.refs();
    let rig = plan.rig_chain();
    let continuous = cfg.mode == ControllerMode::Continuous && plan.hold() == 0;
    let applies = cfg.integrator == IntegratorKind::Dp5
        && ((continuous && !plan.has_rig()) || rig.is_some())
        && slots == 5
        && refs.len() == plan.n_steps() * 5 + 1;
    applies.then(|| ChainLoop {
        chain,
        rig,
        hold: plan.hold().max(1),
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
