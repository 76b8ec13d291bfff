//! Lockstep simulation of several controllers on one scenario (GA fitness batches).
//!
//! [`SimPlan::metrics_batch`] runs up to [`LANES`] closed loops side by side for the paper's
//! case (fixed-step DP5, continuous controller, the 2-DOF arm): the state is kept as
//! structure-of-arrays `[[f64; K]; 4]`, each stage reference is read once for all lanes,
//! and every lane performs exactly the operations of the scalar specialised loop of
//! [`SimPlan::metrics`] in the same order, so the results are bitwise those of the scalar
//! path (tested). A lane whose state turns non-finite gets its [`SimError::Diverged`] and is
//! masked out; the others continue. Other configurations fall back to [`SimPlan::metrics`].
//!
//! There is one lockstep loop (`batch/lockstep.rs`), written once against the lane traits of
//! [`lanes`]: SFC+ff and PD+ff chunks run it in SIMD registers where the processor allows
//! ([`Simd`]: AVX-512 with eight lanes per register, AVX2 with four); SFC maps are evaluated
//! K at a time by [`sfc::SfcLanes`]. Other laws and processors run [`SimPlan::metrics`] one
//! controller at a time, whose arm dynamics and stage sines and cosines are the one-lane
//! [`lanes::Portable`] case of the same kernels ([`TwoLinkArm::accel_v`],
//! [`robot::fastmath::sin_cos2_near_v`]); all give the same bits.
//!
//! Why no portable K-lane loop: instantiated with [`lanes::Portable`] lanes of K = 2, 4 and 8
//! (plain `[f64; K]`, each vector operation a K-iteration loop), the fully inlined DP5 loop
//! becomes, after LLVM unrolls those loops, a straight-line function of tens of thousands
//! of scalar operations per (K, law, rig) combination; the `sim` batch test binaries then
//! did not finish compiling in 12 minutes (they take about a minute with the SIMD loops
//! alone), for a gain of about 13 % over one-at-a-time on the processors that lack AVX2.
//!
//! Plans with a rig (docs/rig.md §9.3: the 2-DOF arm, DP5, a sampled controller, no friction
//! law) run in lockstep too: the dynamics stages in lanes, and the rig's per-sample work
//! (measurement, with the plan's one seeded noise stream, which every lane's own run would
//! draw; encoder; velocity estimator; delay line; D/A; gain; lag) lane by lane in the scalar
//! code of the plan's 2-DOF rig loop, so each lane is bitwise that loop's
//! [`SimPlan::metrics`], torque increments and position source included (tested).
//!
//! A [`BatchPlan`] borrows the plan's precomputed stage references (no rebuild), so it is
//! cheap to create; it is `Send + Sync` and can be shared between threads.

use crate::integrator::{Dp5Weights, OdeState, State};
use crate::metrics::Metrics;
use crate::sim::rig_loop::RigPlan;
use crate::sim::{ControllerMode, IntegratorKind, Reference, SimError, SimPlan};
use crate::{PdFf, SfcFf};
use lanes::{Isa, Vf64};
use robot::model::{RobotModel, TwoLinkArm};
use robot::Vector;

#[cfg(target_arch = "x86_64")]
mod chain;
mod lockstep;
mod plan;

pub use plan::{metrics_over_plans, plans_in_lockstep, LaneForm, LockstepLaw, PlanBatch};

/// Number of controllers simulated in lockstep by [`SimPlan::metrics_batch`]: one AVX-512
/// register of f64, or two AVX2 registers interleaved.
pub const LANES: usize = 8;

/// The instruction set a [`BatchPlan`] runs SFC+ff and PD+ff chunks with (ordered: each
/// includes the ones before it). The results are bitwise the same with every one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    /// No SIMD: each controller simulated on its own ([`SimPlan::metrics`]).
    Portable,
    /// AVX2, four lanes per register (chunks of 4, or of 8 as two interleaved groups).
    Avx2,
    /// AVX-512F, eight lanes per register (chunks of 8; chunks of 4 take AVX2).
    Avx512,
}

impl Simd {
    /// The best this processor has.
    pub fn detected() -> Simd {
        if lanes::avx512_detected() {
            Simd::Avx512
        } else if lanes::avx2_detected() {
            Simd::Avx2
        } else {
            Simd::Portable
        }
    }
}

/// Desired state and feedforward at one stage time (the plan's table).
type Ref = Reference<2>;

/// A [`SimPlan`] with the stage references the lockstep loop reads (built once, reusable
/// from many threads: `Send + Sync`).
pub struct BatchPlan<'a, P: RobotModel<2>> {
    plan: &'a SimPlan<P, 2>,
    /// The plan's references (five per step plus one at t_N); empty when the lockstep path
    /// does not apply.
    refs: &'a [Ref],
    k_ss: u64,
    /// The plan's rig, when the lockstep loop runs it.
    rig: Option<&'a RigPlan<2>>,
    /// The instruction set of SIMD chunks (see [`BatchPlan::with_simd`]).
    simd: Simd,
}

impl<P: RobotModel<2>> std::fmt::Debug for BatchPlan<'_, P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BatchPlan")
            .field("plan", self.plan)
            .field("lockstep", &self.is_lockstep())
            .finish_non_exhaustive()
    }
}

impl<'a, P: RobotModel<2>> BatchPlan<'a, P> {
    /// Borrows the plan's references for the lockstep loop (2-DOF arm, DP5, and either a
    /// continuous controller without rig or a rig without friction law); for other
    /// configurations every call falls back to [`SimPlan::metrics`].
    pub fn new(plan: &'a SimPlan<P, 2>) -> Self {
        let cfg = plan.config();
        let k_ss = plan.k_ss();
        let rig = plan.rig_two_link().map(|(_, rp)| rp);
        let applies = cfg.integrator == IntegratorKind::Dp5
            && plan.plant().as_two_link().is_some()
            && ((cfg.mode == ControllerMode::Continuous && !plan.has_rig()) || rig.is_some());
        let (all, slots) = plan.refs();
        let refs: &'a [Ref] = if applies && slots == 5 && all.len() == plan.n_steps() * 5 + 1 {
            all
        } else {
            &[]
        };
        BatchPlan {
            plan,
            refs,
            k_ss,
            rig: rig.filter(|_| applies),
            simd: Simd::detected(),
        }
    }

    /// This plan with at most the instruction set `max` (what the processor lacks is never
    /// used): the same bits, for tests and comparisons.
    pub fn with_simd(mut self, max: Simd) -> Self {
        self.simd = max.min(Simd::detected());
        self
    }

    /// This plan without SIMD: every controller is simulated on its own.
    pub fn portable(self) -> Self {
        self.with_simd(Simd::Portable)
    }

    /// The instruction set chunks of [`SfcFf`] and [`PdFf`] laws run with
    /// ([`Simd::Portable`] when the lockstep loop does not apply).
    pub fn simd(&self) -> Simd {
        if self.is_lockstep() {
            self.simd
        } else {
            Simd::Portable
        }
    }

    /// The plan this batch plan reads.
    pub fn plan(&self) -> &'a SimPlan<P, 2> {
        self.plan
    }

    /// Whether [`BatchPlan::metrics_batch`] runs the lockstep loop (otherwise it calls
    /// [`SimPlan::metrics`] per controller).
    pub fn is_lockstep(&self) -> bool {
        !self.refs.is_empty()
    }

    /// `cs[i]`'s metrics at index i, equal to `plan.metrics(cs[i])`: chunks of [`LANES`]
    /// controllers in lockstep, the remainder one by one (or, in SIMD, as one chunk padded
    /// with copies of its last law).
    pub fn metrics_batch<C: LockstepLaw<2> + ?Sized>(
        &self,
        cs: &[&C],
    ) -> Vec<Result<Metrics<2>, SimError>> {
        self.metrics_lanes::<LANES, C>(cs)
    }

    /// [`BatchPlan::metrics_batch`] with an explicit lane count `K` (1..=8), for benchmarks.
    pub fn metrics_lanes<const K: usize, C: LockstepLaw<2> + ?Sized>(
        &self,
        cs: &[&C],
    ) -> Vec<Result<Metrics<2>, SimError>> {
        assert!((1..=8).contains(&K), "lane count {K} outside 1..=8");
        let arms = match self.plan.plant().as_two_link() {
            Some(arm) if self.is_lockstep() && K > 1 => [arm; 8],
            _ => return cs.iter().map(|c| self.plan.metrics(*c)).collect(),
        };
        let arm = &arms;
        let mut out = Vec::with_capacity(cs.len());
        let mut chunks = cs.chunks_exact(K);
        for chunk in &mut chunks {
            if let Some(r) = self.simd_chunk(arm, chunk) {
                out.extend(r);
                continue;
            }
            // No SIMD form for this law, length or processor: one at a time (see the module
            // documentation for why there is no portable K-lane loop).
            out.extend(chunk.iter().map(|c| self.plan.metrics(*c)));
        }
        let rest = chunks.remainder();
        if rest.len() >= 2 {
            // One padded SIMD chunk costs about one simulation per lane-group, less than the
            // remaining simulations one by one; the padding lanes' results are dropped.
            let padded: Vec<&C> = (0..K).map(|l| rest[l.min(rest.len() - 1)]).collect();
            if let Some(r) = self.simd_chunk(arm, &padded) {
                out.extend(r.into_iter().take(rest.len()));
                return out;
            }
        }
        out.extend(rest.iter().map(|c| self.plan.metrics(*c)));
        out
    }

    /// The SIMD loop for a chunk of 4 or 8 laws that have a SIMD form, lane l = law
    /// `chunk[l]` on the arm `arm[l]`, or `None` (other lengths, laws, architectures, or
    /// [`Simd::Portable`]).
    pub(crate) fn simd_chunk<C: LockstepLaw<2> + ?Sized>(
        &self,
        arm: &[&TwoLinkArm; 8],
        chunk: &[&C],
    ) -> Option<Vec<Result<Metrics<2>, SimError>>> {
        #[cfg(target_arch = "x86_64")]
        {
            self.simd_chunk_x86(arm, chunk)
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (arm, chunk);
            None
        }
    }

    #[cfg(target_arch = "x86_64")]
    fn simd_chunk_x86<C: LockstepLaw<2> + ?Sized>(
        &self,
        arm: &[&TwoLinkArm; 8],
        chunk: &[&C],
    ) -> Option<Vec<Result<Metrics<2>, SimError>>> {
        let arm4 = |g: usize| -> [&TwoLinkArm; 4] { std::array::from_fn(|l| arm[4 * g + l]) };
        let four = |g: usize| -> Option<LawV<'_, 4, 2>> {
            let cs: [&C; 4] = std::array::from_fn(|l| chunk[4 * g + l]);
            LawV::of(cs)
        };
        // SAFETY (each call): the token was just obtained, so the processor has the
        // instruction set.
        let rig = self.rig;
        let out = match (self.simd, chunk.len()) {
            (Simd::Avx512, 8) => {
                let v = lanes::Avx512::new()?;
                let cs: [&C; 8] = std::array::from_fn(|l| chunk[l]);
                let laws = [LawV::of(cs)?];
                let arms = [*arm];
                match rig {
                    Some(rp) => unsafe { self.lockstep_rig_avx512(v, &arms, rp, &laws) }.concat(),
                    None => unsafe { self.lockstep_avx512(v, &arms, &laws) }.concat(),
                }
            }
            (Simd::Avx2 | Simd::Avx512, 4) => {
                let v = lanes::Avx2::new()?;
                let laws = [four(0)?];
                let arms = [arm4(0)];
                match rig {
                    Some(rp) => unsafe { self.lockstep_rig_avx2(v, &arms, rp, &laws) }.concat(),
                    None => unsafe { self.lockstep_avx2(v, &arms, &laws) }.concat(),
                }
            }
            (Simd::Avx2, 8) => {
                let v = lanes::Avx2::new()?;
                let laws = [four(0)?, four(1)?];
                let arms = [arm4(0), arm4(1)];
                match rig {
                    Some(rp) => unsafe { self.lockstep_rig_avx2(v, &arms, rp, &laws) }.concat(),
                    None => unsafe { self.lockstep_avx2(v, &arms, &laws) }.concat(),
                }
            }
            _ => return None,
        };
        Some(out)
    }

    /// The step h (s), the step count, the DP5 weights, the torque limits (N m) and the
    /// initial state `[q1, q2, q1', q2']` of every lockstep loop.
    fn loop_params(&self) -> (f64, usize, Dp5Weights, [f64; 2], [f64; 4]) {
        let cfg = self.plan.config();
        let h = cfg.step;
        (
            h,
            self.plan.n_steps(),
            *self.plan.dp5_weights(),
            [cfg.torque_limits[0], cfg.torque_limits[1]],
            self.plan.start2(),
        )
    }
}

impl<P: RobotModel<2>> SimPlan<P, 2> {
    /// `cs[i]`'s metrics at index i, equal to [`SimPlan::metrics`]`(cs[i])` (bitwise for
    /// the lockstep path, tested); any slice length. Builds a [`BatchPlan`] per call (cheap: it borrows the
    /// plan's references).
    pub fn metrics_batch<C: LockstepLaw<2> + ?Sized>(
        &self,
        cs: &[&C],
    ) -> Vec<Result<Metrics<2>, SimError>> {
        if cs.len() < LANES {
            return cs.iter().map(|c| self.metrics(*c)).collect();
        }
        BatchPlan::new(self).metrics_batch(cs)
    }
}

/// Records [`SimError::Diverged`] (at time `t`, s) for every live lane of `y` whose state
/// is not finite, and resets such lanes to `y0` (a finite dummy state keeps a masked-out
/// lane off slow paths).
#[inline(always)]
fn mask_diverged<const K: usize>(
    y: &mut [[f64; K]; 4],
    y0: [f64; 4],
    err: &mut [Option<SimError>; K],
    live: &mut usize,
    t: f64,
) {
    for l in 0..K {
        if !(y[0][l] + y[1][l] + y[2][l] + y[3][l]).is_finite() {
            if let Some(joint) = state(y, l).first_non_finite() {
                if err[l].is_none() {
                    err[l] = Some(SimError::Diverged { t, joint });
                    *live -= 1;
                }
                for (yi, v) in y.iter_mut().zip(y0) {
                    yi[l] = v;
                }
            }
        }
    }
}

/// Lane `l` as a [`State`].
fn state<const K: usize>(y: &[[f64; K]; 4], l: usize) -> State<2> {
    State {
        q: Vector::<2>::new(y[0][l], y[1][l]),
        v: Vector::<2>::new(y[2][l], y[3][l]),
    }
}

/// Feedback of K controllers at once, lane l = controller l: what the lockstep loop calls at
/// every stage, with any instruction set `T`. Errors per joint in rad and rad/s
/// (`e = qd - q`), feedback per joint in N m; lane l must equal `Controller::feedback` of
/// controller l bitwise.
pub(crate) trait LaneFeedback<const K: usize> {
    /// Feedback torques per joint, N m.
    fn feedback_v<T: Isa<K>>(&self, v: T, e: [T::V; 2], ed: [T::V; 2]) -> [T::V; 2];

    /// Whether this is an SFC law whose maps all have width 1..=3 ([`sfc::SfcLanes::width`]:
    /// the paper's five-set trapezoidal inputs), for which the lockstep loop is compiled
    /// once more with [`LaneFeedback::feedback_narrow_v`] ([`Narrow`]).
    fn is_narrow(&self) -> bool {
        false
    }

    /// [`LaneFeedback::feedback_v`] of a law of which [`LaneFeedback::is_narrow`] holds,
    /// without the dispatch on the maps' widths (the same bits; panics for other laws).
    #[inline(always)]
    fn feedback_narrow_v<T: Isa<K>>(&self, v: T, e: [T::V; 2], ed: [T::V; 2]) -> [T::V; 2] {
        self.feedback_v(v, e, ed)
    }
}

/// A law of which [`LaneFeedback::is_narrow`] holds, evaluated by
/// [`LaneFeedback::feedback_narrow_v`]: in the loop compiled for it, no SFC evaluation
/// branches on its width or calls the general path, so fewer values are kept on the stack
/// across the evaluations.
pub(crate) struct Narrow<'l, F>(pub(crate) &'l F);

impl<F: LaneFeedback<K>, const K: usize> LaneFeedback<K> for Narrow<'_, F> {
    #[inline(always)]
    fn feedback_v<T: Isa<K>>(&self, v: T, e: [T::V; 2], ed: [T::V; 2]) -> [T::V; 2] {
        self.0.feedback_narrow_v(v, e, ed)
    }
}

/// K laws of one kind for N joints in the form both lockstep loops (the 2-DOF one and the
/// serial chain's) evaluate.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
#[allow(clippy::large_enum_variant)] // built once per chunk, on the stack
pub(crate) enum LawV<'a, const K: usize, const N: usize> {
    /// One K-lane SFC per joint.
    Sfc([sfc::SfcLanes<'a, K>; N]),
    /// PD gains `[joint][lane]`, N m/rad and N m s/rad.
    Pd {
        kp: [[f64; K]; N],
        kv: [[f64; K]; N],
    },
}

impl<'a, const K: usize, const N: usize> LawV<'a, K, N> {
    /// The gains of the PD+ff laws `cs`, lane l = law l.
    pub(crate) fn pd(cs: [&PdFf<N>; K]) -> Self {
        LawV::Pd {
            kp: std::array::from_fn(|i| cs.map(|c| c.kp[i])),
            kv: std::array::from_fn(|i| cs.map(|c| c.kv[i])),
        }
    }

    /// The K-lane maps of the SFC+ff laws `cs`, lane l = law l.
    pub(crate) fn sfc(cs: [&'a SfcFf<N>; K]) -> Self {
        LawV::Sfc(std::array::from_fn(|i| {
            sfc::SfcLanes::new(cs.map(|c| &c.sfcs()[i]))
        }))
    }

    /// The lane form of `cs` (lane l = law l), if every law has one and all are of one
    /// kind (all PD+ff or all SFC+ff); otherwise each is simulated on its own.
    pub(crate) fn of<C: LockstepLaw<N> + ?Sized>(cs: [&'a C; K]) -> Option<Self> {
        let forms = cs.map(|c| c.lane_form());
        /// Every lane's law of the kind `pick` takes, or `None`.
        fn all<'a, T, const K: usize, const N: usize>(
            forms: [Option<LaneForm<'a, N>>; K],
            pick: fn(LaneForm<'a, N>) -> Option<&'a T>,
        ) -> Option<[&'a T; K]> {
            let laws = forms.map(|f| f.and_then(pick));
            laws.iter()
                .all(Option::is_some)
                .then(|| laws.map(Option::unwrap))
        }
        Some(match forms[0]? {
            LaneForm::Pd(_) => LawV::pd(all(forms, LaneForm::pd)?),
            LaneForm::Sfc(_) => LawV::sfc(all(forms, LaneForm::sfc)?),
        })
    }

    /// The feedback torques (N m) of the K lanes per joint for the errors `e` (rad) and
    /// `ed` (rad/s) per joint, lane l bitwise `Controller::feedback` of law l: a loop over
    /// the joints, for the chain loop (the 2-DOF loop's [`LaneFeedback`] writes its two
    /// joints out: a two-iteration loop around the inlined SFC maps is not unrolled, and
    /// made that loop about 5 % slower).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // index loops: no closures under target_feature
    pub(crate) fn feedback_v<T: Isa<K>>(&self, v: T, e: [T::V; N], ed: [T::V; N]) -> [T::V; N] {
        let mut u = e;
        match self {
            LawV::Pd { kp, kv } => {
                for i in 0..N {
                    u[i] = pd_v(v, kp[i], kv[i], e[i], ed[i]);
                }
            }
            LawV::Sfc(maps) => {
                let deg = v.splat(1.0f64.to_degrees());
                for i in 0..N {
                    u[i] = maps[i].phi_v(v, e[i].mul(deg), ed[i].mul(deg));
                }
            }
        }
        u
    }
}

/// `PdFf::feedback` of one joint in K lanes: `Kp e + Kv ed` with the gains `kp`, `kv`.
#[inline(always)]
fn pd_v<T: Isa<K>, const K: usize>(v: T, kp: [f64; K], kv: [f64; K], e: T::V, ed: T::V) -> T::V {
    v.load(&kp).mul(e).add(v.load(&kv).mul(ed))
}

impl<const K: usize> LaneFeedback<K> for LawV<'_, K, 2> {
    #[inline(always)]
    fn feedback_v<T: Isa<K>>(&self, v: T, e: [T::V; 2], ed: [T::V; 2]) -> [T::V; 2] {
        match self {
            LawV::Sfc(maps) => {
                // `f64::to_degrees` is `x * (180 / pi)`; 1.0.to_degrees() is that constant.
                let deg = v.splat(1.0f64.to_degrees());
                [
                    maps[0].phi_v(v, e[0].mul(deg), ed[0].mul(deg)),
                    maps[1].phi_v(v, e[1].mul(deg), ed[1].mul(deg)),
                ]
            }
            LawV::Pd { kp, kv } => [
                pd_v(v, kp[0], kv[0], e[0], ed[0]),
                pd_v(v, kp[1], kv[1], e[1], ed[1]),
            ],
        }
    }

    fn is_narrow(&self) -> bool {
        match self {
            LawV::Sfc(maps) => maps.iter().all(|m| (1..=3).contains(&m.width())),
            LawV::Pd { .. } => false,
        }
    }

    #[inline(always)]
    fn feedback_narrow_v<T: Isa<K>>(&self, v: T, e: [T::V; 2], ed: [T::V; 2]) -> [T::V; 2] {
        match self {
            LawV::Sfc(maps) => {
                let deg = v.splat(1.0f64.to_degrees());
                [
                    maps[0].phi_narrow_v::<T, 3>(v, e[0].mul(deg), ed[0].mul(deg)),
                    maps[1].phi_narrow_v::<T, 3>(v, e[1].mul(deg), ed[1].mul(deg)),
                ]
            }
            LawV::Pd { .. } => self.feedback_v(v, e, ed),
        }
    }
}
