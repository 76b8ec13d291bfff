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
//! SFC+ff and PD+ff chunks run in SIMD registers where the processor allows ([`Simd`]:
//! AVX-512 with eight lanes per register, AVX2 with four; `batch/simd.rs`), other laws and
//! processors in the portable loop; all give the same bits. SFC maps are evaluated K at a
//! time by [`sfc::SfcLanes`].
//!
//! Plans with a rig (docs/rig.md §9.3: the 2-DOF arm, DP5, a sampled controller, no friction
//! law) run in lockstep too (`batch/rig.rs`): the dynamics stages in lanes (portable or SIMD),
//! and the rig's per-sample work (measurement, with the plan's one seeded noise stream, which
//! every lane's own run would draw; encoder; velocity estimator; delay line; D/A; gain;
//! lag) lane by lane in the scalar code of the plan's 2-DOF rig loop, so each lane is
//! bitwise that loop's [`SimPlan::metrics`], torque increments and position source
//! included (tested).
//!
//! A [`BatchPlan`] borrows the plan's precomputed stage references (no rebuild), so it is
//! cheap to create; it is `Send + Sync` and can be shared between threads.

use crate::integrator::{dp5_step, Dp5Weights, OdeState, Slopes, State};
use crate::metrics::{Metrics, MetricsAcc};
use crate::sim::rig_loop::RigPlan;
use crate::sim::{clip, ControllerMode, IntegratorKind, Reference, SimError, SimPlan};
use crate::{Controller, PdFf, SfcFf};
use robot::fastmath::{sin_cos2, sin_cos2_near_lanes, SinCosLanes};
use robot::model::{RobotModel, TwoLinkArm};
use robot::Vector;

#[cfg(target_arch = "x86_64")]
mod chain;
mod plan;
mod rig;
#[cfg(target_arch = "x86_64")]
mod simd;

pub use plan::{LaneForm, LockstepLaw, PlanBatch};

/// Number of controllers simulated in lockstep by [`SimPlan::metrics_batch`]: one AVX-512
/// register of f64, two AVX2 registers interleaved, or eight portable lanes.
pub const LANES: usize = 8;

/// The instruction set a [`BatchPlan`] runs SFC+ff and PD+ff chunks with (ordered: each
/// includes the ones before it). The results are bitwise the same with every one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    /// Plain Rust, lane by lane.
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

    /// This plan without SIMD: every chunk runs the portable lockstep loop.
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
    pub fn metrics_batch<C: BatchController + ?Sized>(
        &self,
        cs: &[&C],
    ) -> Vec<Result<Metrics<2>, SimError>> {
        self.metrics_lanes::<LANES, C>(cs)
    }

    /// [`BatchPlan::metrics_batch`] with an explicit lane count `K` (1..=8), for benchmarks.
    pub fn metrics_lanes<const K: usize, C: BatchController + ?Sized>(
        &self,
        cs: &[&C],
    ) -> Vec<Result<Metrics<2>, SimError>> {
        assert!((1..=8).contains(&K), "lane count {K} outside 1..=8");
        let arm = match self.plan.plant().as_two_link() {
            Some(arm) if self.is_lockstep() && K > 1 => arm,
            _ => return cs.iter().map(|c| self.plan.metrics(*c)).collect(),
        };
        let mut out = Vec::with_capacity(cs.len());
        let mut chunks = cs.chunks_exact(K);
        for chunk in &mut chunks {
            if let Some(r) = self.simd_chunk(arm, chunk) {
                out.extend(r);
                continue;
            }
            let lanes: [&C; K] = std::array::from_fn(|l| chunk[l]);
            let law = C::lanes(&lanes);
            match self.rig {
                Some(rp) => out.extend(self.lockstep_rig(arm, rp, &law)),
                None => out.extend(self.lockstep(arm, &law)),
            }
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

    /// The SIMD loop for a chunk of 4 or 8 laws that have a SIMD form, or `None` (other
    /// lengths, laws, architectures, or [`Simd::Portable`]).
    fn simd_chunk<C: BatchController + ?Sized>(
        &self,
        arm: &TwoLinkArm,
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
    fn simd_chunk_x86<C: BatchController + ?Sized>(
        &self,
        arm: &TwoLinkArm,
        chunk: &[&C],
    ) -> Option<Vec<Result<Metrics<2>, SimError>>> {
        let four = |g: usize| -> Option<LawV<'_, 4>> {
            let cs: [&C; 4] = std::array::from_fn(|l| chunk[4 * g + l]);
            C::lanes_simd(&cs).map(|law| law.0)
        };
        // SAFETY (each call): the token was just obtained, so the processor has the
        // instruction set.
        let rig = self.rig;
        let out = match (self.simd, chunk.len()) {
            (Simd::Avx512, 8) => {
                let v = lanes::Avx512::new()?;
                let cs: [&C; 8] = std::array::from_fn(|l| chunk[l]);
                let laws = [C::lanes_simd(&cs)?.0];
                match rig {
                    Some(rp) => unsafe { self.lockstep_rig_avx512(v, arm, rp, &laws) }.concat(),
                    None => unsafe { self.lockstep_avx512(v, arm, &laws) }.concat(),
                }
            }
            (Simd::Avx2 | Simd::Avx512, 4) => {
                let v = lanes::Avx2::new()?;
                let laws = [four(0)?];
                match rig {
                    Some(rp) => unsafe { self.lockstep_rig_avx2(v, arm, rp, &laws) }.concat(),
                    None => unsafe { self.lockstep_avx2(v, arm, &laws) }.concat(),
                }
            }
            (Simd::Avx2, 8) => {
                let v = lanes::Avx2::new()?;
                let laws = [four(0)?, four(1)?];
                match rig {
                    Some(rp) => unsafe { self.lockstep_rig_avx2(v, arm, rp, &laws) }.concat(),
                    None => unsafe { self.lockstep_avx2(v, arm, &laws) }.concat(),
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
            [cfg.q0[0], cfg.q0[1], cfg.qd0[0], cfg.qd0[1]],
        )
    }

    /// The lockstep loop of `K` controllers: the scalar specialised DP5 loop, lane by lane
    /// in the same operation order.
    #[inline(always)]
    fn lockstep<const K: usize, F: LaneFeedback<K>>(
        &self,
        arm: &TwoLinkArm,
        cs: &F,
    ) -> [Result<Metrics<2>, SimError>; K] {
        let (h, n, w, lim, y0) = self.loop_params();
        let mut y: Lanes<K> = std::array::from_fn(|i| [y0[i]; K]);
        let mut acc = [MetricsAcc::<2>::new(h, self.k_ss, &lim); K];
        let mut err: [Option<SimError>; K] = std::array::from_fn(|_| None);
        let mut live = K;
        for k in 0..=n {
            if k == n {
                let r0 = &self.refs[k * 5];
                let (_, tau, u) = stage(arm, cs, lim, r0, &y, &sin_cos_lanes(&y));
                observe(&mut acc, &err, r0, &y, &tau, &u);
                break;
            }
            let (yn, tau, u) = self.step(arm, cs, &w, lim, k, &y);
            observe(&mut acc, &err, &self.refs[k * 5], &y, &tau, &u);
            y = yn;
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

    /// One DP5 step of all lanes from `y` at t_k (as the scalar `dp5_two_link_step`).
    #[inline(always)]
    fn step<const K: usize, F: LaneFeedback<K>>(
        &self,
        arm: &TwoLinkArm,
        cs: &F,
        w: &Dp5Weights,
        lim: [f64; 2],
        k: usize,
        y: &Lanes<K>,
    ) -> (Lanes<K>, [[f64; K]; 2], [[f64; K]; 2]) {
        let r = &self.refs[k * 5..k * 5 + 6];
        let q0 = [y[0], y[1]];
        let sc0 = sin_cos_lanes(y);
        let (k1, tau, u) = stage(arm, cs, lim, &r[0], y, &sc0);
        let mut st = StagesLanes {
            arm,
            cs,
            lim,
            r,
            q0,
            sc0,
        };
        (dp5_step(w, y, &k1, &mut st), tau, u)
    }
}

impl<P: RobotModel<2>> SimPlan<P, 2> {
    /// `cs[i]`'s metrics at index i, equal to [`SimPlan::metrics`]`(cs[i])` (bitwise for
    /// the lockstep path, tested); any slice length. Builds a [`BatchPlan`] per call (cheap: it borrows the
    /// plan's references).
    pub fn metrics_batch<C: BatchController + ?Sized>(
        &self,
        cs: &[&C],
    ) -> Vec<Result<Metrics<2>, SimError>> {
        if cs.len() < LANES {
            return cs.iter().map(|c| self.metrics(*c)).collect();
        }
        BatchPlan::new(self).metrics_batch(cs)
    }
}

/// `[q1, q2, q1', q2']`, each component for K lanes.
type Lanes<const K: usize> = [[f64; K]; 4];

/// Stages 2..=6 of one step of all lanes (angles rotated from the step's start): a struct
/// rather than a closure, so that every stage is inlined into the step.
struct StagesLanes<'a, F, const K: usize> {
    arm: &'a TwoLinkArm,
    cs: &'a F,
    lim: [f64; 2],
    /// The step's six stage references.
    r: &'a [Ref],
    q0: [[f64; K]; 2],
    sc0: SinCosLanes<K>,
}

impl<F: LaneFeedback<K>, const K: usize> Slopes<Lanes<K>> for StagesLanes<'_, F, K> {
    #[inline(always)]
    fn slope(&mut self, i: usize, y: &Lanes<K>) -> Lanes<K> {
        let sc = sin_cos2_near_lanes(&[y[0], y[1]], &self.q0, &self.sc0);
        stage(self.arm, self.cs, self.lim, &self.r[i], y, &sc).0
    }
}

/// One stage of all lanes: slopes, applied torques and commands (as the scalar `stage2`).
#[inline(always)]
fn stage<const K: usize, F: LaneFeedback<K>>(
    arm: &TwoLinkArm,
    cs: &F,
    lim: [f64; 2],
    r: &Ref,
    y: &Lanes<K>,
    sc: &SinCosLanes<K>,
) -> (Lanes<K>, [[f64; K]; 2], [[f64; K]; 2]) {
    // Plain loops throughout: `array::map` / `from_fn` closures may stay out of line, and
    // then outside the AVX2 version of the loop.
    let mut e = [[0.0; K]; 2];
    let mut ed = [[0.0; K]; 2];
    for i in 0..2 {
        for l in 0..K {
            e[i][l] = r.q[i] - y[i][l];
            ed[i][l] = r.v[i] - y[2 + i][l];
        }
    }
    let fb = cs.feedback_lanes(&e, &ed);
    let mut u = [[0.0; K]; 2];
    let mut tau = [[0.0; K]; 2];
    for i in 0..2 {
        for l in 0..K {
            u[i][l] = fb[i][l] + r.ff[i];
            tau[i][l] = clip(u[i][l], lim[i]);
        }
    }
    let acc = arm.accel_sc_lanes(sc, &[y[2], y[3]], &tau);
    ([y[2], y[3], acc[0], acc[1]], tau, u)
}

/// `sin_cos2` of each lane's joint angles `[y[0][l], y[1][l]]`, `[angle][lane]`.
#[inline(always)]
fn sin_cos_lanes<const K: usize>(y: &Lanes<K>) -> SinCosLanes<K> {
    let mut s = [[0.0; K]; 2];
    let mut c = [[0.0; K]; 2];
    for l in 0..K {
        let (sl, cl) = sin_cos2([y[0][l], y[1][l]]);
        for i in 0..2 {
            s[i][l] = sl[i];
            c[i][l] = cl[i];
        }
    }
    (s, c)
}

/// Pushes sample k of every live lane into its accumulator.
#[inline(always)]
fn observe<const K: usize>(
    acc: &mut [MetricsAcc<2>; K],
    err: &[Option<SimError>; K],
    r0: &Ref,
    y: &Lanes<K>,
    tau: &[[f64; K]; 2],
    u: &[[f64; K]; 2],
) {
    for l in 0..K {
        if err[l].is_none() {
            let e = [
                (r0.q[0] - y[0][l]).to_degrees(),
                (r0.q[1] - y[1][l]).to_degrees(),
            ];
            acc[l].push(&e, &[tau[0][l], tau[1][l]], &[u[0][l], u[1][l]]);
        }
    }
}

/// Records [`SimError::Diverged`] (at time `t`, s) for every live lane of `y` whose state
/// is not finite, and resets such lanes to `y0` (a finite dummy state keeps a masked-out
/// lane off slow paths).
#[inline(always)]
fn mask_diverged<const K: usize>(
    y: &mut Lanes<K>,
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
fn state<const K: usize>(y: &Lanes<K>, l: usize) -> State<2> {
    State {
        q: Vector::<2>::new(y[0][l], y[1][l]),
        v: Vector::<2>::new(y[2][l], y[3][l]),
    }
}

/// Feedback of K controllers at once, lane l = controller l: what the lockstep loop calls at
/// every stage. Errors `[joint][lane]` in rad and rad/s (`e = qd - q`), feedback in N m;
/// lane l must equal `Controller::feedback` of controller l bitwise.
pub trait LaneFeedback<const K: usize> {
    /// Feedback torques `[joint][lane]`, N m.
    fn feedback_lanes(&self, e: &[[f64; K]; 2], ed: &[[f64; K]; 2]) -> [[f64; K]; 2];
}

/// A 2-DOF control law the lockstep loop can batch: how K of them become one
/// [`LaneFeedback`] (built once per chunk of K simulations). Implemented for [`SfcFf`]
/// (4-lane AVX2 phi, [`sfc::SfcLanes`]), [`PdFf`] and `dyn Controller<2>` (lane by lane; use
/// it for any other law).
pub trait BatchController: Controller<2> {
    /// The lane view of `cs` (lane l = `cs[l]`).
    fn lanes<'a, const K: usize>(cs: &[&'a Self; K]) -> impl LaneFeedback<K> + 'a;

    /// The K-lane SIMD form of `cs` (K = 4 or 8), if this law has one (default: none, and
    /// the portable lockstep loop runs).
    fn lanes_simd<'a, const K: usize>(cs: &[&'a Self; K]) -> Option<LanesV<'a, K>> {
        let _ = cs;
        None
    }
}

/// K laws in the form the SIMD lockstep loop evaluates (see
/// [`BatchController::lanes_simd`]); opaque.
pub struct LanesV<'a, const K: usize>(LawV<'a, K>);

/// The laws the SIMD loop knows.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
#[allow(clippy::large_enum_variant)] // built once per chunk, on the stack
enum LawV<'a, const K: usize> {
    /// One K-lane SFC per joint.
    Sfc([sfc::SfcLanes<'a, K>; 2]),
    /// Gains `[joint][lane]`.
    Pd(PdFfLanes<K>),
}

/// Any controllers, lane by lane through [`Controller::feedback`].
struct PerLane<'a, C: ?Sized, const K: usize>([&'a C; K]);

impl<C: Controller<2> + ?Sized, const K: usize> LaneFeedback<K> for PerLane<'_, C, K> {
    #[inline(always)]
    fn feedback_lanes(&self, e: &[[f64; K]; 2], ed: &[[f64; K]; 2]) -> [[f64; K]; 2] {
        let mut out = [[0.0; K]; 2];
        for (l, c) in self.0.iter().enumerate() {
            let f = c.feedback(
                &Vector::<2>::new(e[0][l], e[1][l]),
                &Vector::<2>::new(ed[0][l], ed[1][l]),
            );
            out[0][l] = f[0];
            out[1][l] = f[1];
        }
        out
    }
}

impl<'d> BatchController for dyn Controller<2> + 'd {
    fn lanes<'a, const K: usize>(cs: &[&'a Self; K]) -> impl LaneFeedback<K> + 'a {
        PerLane(*cs)
    }
}

impl BatchController for SfcFf<2> {
    /// Lane by lane: [`sfc::Sfc::phi`]'s indexed location beats the portable
    /// [`sfc::SfcLanes::phi`] when the lanes do not share SIMD registers.
    fn lanes<'a, const K: usize>(cs: &[&'a Self; K]) -> impl LaneFeedback<K> + 'a {
        PerLane(*cs)
    }

    fn lanes_simd<'a, const K: usize>(cs: &[&'a Self; K]) -> Option<LanesV<'a, K>> {
        let joint = |i: usize| sfc::SfcLanes::new(cs.map(|c| &c.sfcs()[i]));
        Some(LanesV(LawV::Sfc([joint(0), joint(1)])))
    }
}

/// K PD+ff laws: gains `[joint][lane]`.
struct PdFfLanes<const K: usize> {
    kp: [[f64; K]; 2],
    kv: [[f64; K]; 2],
}

impl<const K: usize> LaneFeedback<K> for PdFfLanes<K> {
    #[inline(always)]
    fn feedback_lanes(&self, e: &[[f64; K]; 2], ed: &[[f64; K]; 2]) -> [[f64; K]; 2] {
        // `PdFf::feedback`: Kp e + Kv ed, componentwise.
        let mut out = [[0.0; K]; 2];
        for i in 0..2 {
            for l in 0..K {
                out[i][l] = self.kp[i][l] * e[i][l] + self.kv[i][l] * ed[i][l];
            }
        }
        out
    }
}

impl BatchController for PdFf<2> {
    fn lanes<'a, const K: usize>(cs: &[&'a Self; K]) -> impl LaneFeedback<K> + 'a {
        pd_lanes(cs)
    }

    fn lanes_simd<'a, const K: usize>(cs: &[&'a Self; K]) -> Option<LanesV<'a, K>> {
        Some(LanesV(LawV::Pd(pd_lanes(cs))))
    }
}

/// The gains of `cs`, `[joint][lane]`.
fn pd_lanes<const K: usize>(cs: &[&PdFf<2>; K]) -> PdFfLanes<K> {
    PdFfLanes {
        kp: [0, 1].map(|i| cs.map(|c| c.kp[i])),
        kv: [0, 1].map(|i| cs.map(|c| c.kv[i])),
    }
}
