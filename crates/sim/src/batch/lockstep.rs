//! The one lockstep loop of K 2-DOF closed loops, written once against the lane traits of
//! [`lanes`] and run with any of their instruction sets: [`lanes::Portable`] (plain arrays,
//! any K; every processor, and laws without a vector form), AVX2 (K = 4, one or two
//! interleaved groups) and AVX-512 (K = 8). Every per-lane quantity is one vector and every
//! operation is the scalar simulator's, in its order, so each lane's bits are those of
//! [`crate::SimPlan::metrics`] (tested).
//!
//! With a rig (`lockstep_rig_v`, docs/rig.md §9.3), the dynamics stages and the laws run in
//! vectors and the rig's per-sample work lane by lane in the scalar code of the 2-DOF rig
//! loop ([`RigLanes`], one noise stream for all lanes: they run the same plan).
//!
//! Everything below the `#[target_feature]` entries is `#[inline(always)]` and free of
//! closures, so the whole step compiles with the instruction set and each vector method
//! becomes one instruction.

#[cfg(target_arch = "x86_64")]
use super::LawV;
use super::{mask_diverged, BatchPlan, LaneFeedback, Narrow, Ref};
use crate::integrator::{dp5_step, Axpy, Dp5Weights, Slopes};
use crate::metrics::{Metrics, MetricsAccV};
use crate::rig::PositionSource;
use crate::sim::rig_loop::{RigLanes, RigNoise, RigPlan, Sampler};
use crate::sim::SimError;
#[cfg(target_arch = "x86_64")]
use lanes::{Avx2, Avx512};
use lanes::{Isa, Mask, Vf64};
use robot::fastmath::{sin_cos2_near_v, sin_cos2_v};
use robot::model::{ArmV, RobotModel, TwoLinkArm};

/// `[q1, q2, q1', q2']` of the K lanes.
type Yv<V> = [V; 4];

/// Sines and cosines of both joint angles of the K lanes.
type Scv<V> = ([V; 2], [V; 2]);

/// The divergence of every lane of `G` groups of K lanes, if it diverged.
type Errors<const K: usize, const G: usize> = [[Option<SimError>; K]; G];

/// The result of `G` groups of K lanes.
type Out<const K: usize, const G: usize> = [[Result<Metrics<2>, SimError>; K]; G];

impl<P: RobotModel<2>> BatchPlan<'_, P> {
    /// [`BatchPlan::lockstep_v`] compiled with AVX2: `G` groups of four lanes.
    ///
    /// # Safety
    /// The processor must have AVX2 (holding `v` proves it).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn lockstep_avx2<const G: usize>(
        &self,
        v: Avx2,
        arms: &[[&TwoLinkArm; 4]; G],
        laws: &[LawV<'_, 4, 2>; G],
    ) -> Out<4, G> {
        self.lockstep_v(v, &arms_v(v, arms), laws)
    }

    /// [`BatchPlan::lockstep_v`] compiled with AVX-512: `G` groups of eight lanes.
    ///
    /// # Safety
    /// The processor must have AVX-512F and AVX2 (holding `v` proves it).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2")]
    pub(super) unsafe fn lockstep_avx512<const G: usize>(
        &self,
        v: Avx512,
        arms: &[[&TwoLinkArm; 8]; G],
        laws: &[LawV<'_, 8, 2>; G],
    ) -> Out<8, G> {
        self.lockstep_v(v, &arms_v(v, arms), laws)
    }

    /// The metrics of `G` groups of K lanes (lane l of group g = law l of `laws[g]` on the
    /// arm of lane l of `arms[g]`), equal to [`crate::SimPlan::metrics`] per law (of the
    /// plan whose plant is that arm). The groups are independent chains of
    /// dependent operations, interleaved stage by stage. Narrow SFC laws (the paper's maps)
    /// run a copy of the loop compiled for them ([`Narrow`]).
    #[inline(always)]
    pub(super) fn lockstep_v<T: Isa<K>, F: LaneFeedback<K>, const K: usize, const G: usize>(
        &self,
        v: T,
        arms: &[ArmV<T::V>; G],
        laws: &[F; G],
    ) -> Out<K, G> {
        if laws.iter().all(F::is_narrow) {
            let narrow: [Narrow<'_, F>; G] = std::array::from_fn(|g| Narrow(&laws[g]));
            return self.lockstep_loop(v, arms, &narrow);
        }
        self.lockstep_loop(v, arms, laws)
    }

    /// [`BatchPlan::lockstep_v`] with the laws as they are.
    #[inline(always)]
    fn lockstep_loop<T: Isa<K>, F: LaneFeedback<K>, const K: usize, const G: usize>(
        &self,
        v: T,
        arms: &[ArmV<T::V>; G],
        laws: &[F; G],
    ) -> Out<K, G> {
        let (h, n, w, lim, y0) = self.loop_params();
        let (mut y, mut err) = start_groups::<T, K, G>(v, y0);
        let mut acc = [MetricsAccV::<T, K>::new(v, h, self.k_ss, lim); G];
        let mut live = K * G;
        let z = v.splat(0.0);
        let mut tau = [[z; 2]; G];
        for k in 0..=n {
            let r0 = &self.refs[k * 5];
            for g in 0..G {
                let (t, u) = command(v, &laws[g], lim, r0, &y[g]);
                tau[g] = t;
                observe(v, &mut acc[g], r0, [y[g][0], y[g][1]], t, u);
            }
            if k == n {
                break;
            }
            let src = LawTorques {
                laws,
                lim,
                r: &self.refs[k * 5..k * 5 + 6],
            };
            y = step_groups(v, arms, &w, &y, &tau, &src);
            for g in 0..G {
                mask_diverged_v(v, &mut y[g], y0, &mut err[g], &mut live, (k + 1) as f64 * h);
            }
            if live == 0 {
                break;
            }
        }
        finish_groups(&mut err, &acc)
    }
}

/// The lanes' arms of every group, as vectors.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // index loops: no closures under target_feature
fn arms_v<T: Isa<K>, const K: usize, const G: usize>(
    v: T,
    arms: &[[&TwoLinkArm; K]; G],
) -> [ArmV<T::V>; G] {
    let mut out = [ArmV::splat(v, arms[0][0]); G];
    for g in 0..G {
        out[g] = ArmV::of(v, &arms[g]);
    }
    out
}

/// Every group at the initial state `y0` (`[q1, q2, q1', q2']`) before step 0, and no lane
/// diverged.
#[inline(always)]
fn start_groups<T: Isa<K>, const K: usize, const G: usize>(
    v: T,
    y0: [f64; 4],
) -> ([Yv<T::V>; G], Errors<K, G>) {
    let start: Yv<T::V> = [
        v.splat(y0[0]),
        v.splat(y0[1]),
        v.splat(y0[2]),
        v.splat(y0[3]),
    ];
    let err = std::array::from_fn(|_| [const { None }; K]);
    ([start; G], err)
}

/// Where the stages of a step take their applied torques from: the laws at the stage
/// references (continuous controller, [`LawTorques`]) or the rig's lagged commands
/// ([`RigTorques`]).
trait StageTorques<T: Isa<K>, const K: usize> {
    /// The applied torques (N m) of group `g` at stage `i` (0..6) of the step, in state `y`.
    fn torques(&self, v: T, g: usize, i: usize, y: &Yv<T::V>) -> [T::V; 2];
}

/// The laws of every group at the step's six stage references `r`, saturated at `lim`.
struct LawTorques<'s, F, const G: usize> {
    laws: &'s [F; G],
    lim: [f64; 2],
    r: &'s [Ref],
}

impl<T: Isa<K>, F: LaneFeedback<K>, const K: usize, const G: usize> StageTorques<T, K>
    for LawTorques<'_, F, G>
{
    #[inline(always)]
    fn torques(&self, v: T, g: usize, i: usize, y: &Yv<T::V>) -> [T::V; 2] {
        command(v, &self.laws[g], self.lim, &self.r[i], y).0
    }
}

/// The rig's applied torques of every stage of the step, `[group][stage][joint]`.
struct RigTorques<'s, V, const G: usize>(&'s StageTaus<V, G>);

impl<T: Isa<K>, const K: usize, const G: usize> StageTorques<T, K> for RigTorques<'_, T::V, G> {
    #[inline(always)]
    fn torques(&self, _: T, g: usize, i: usize, _: &Yv<T::V>) -> [T::V; 2] {
        self.0[g][i]
    }
}

/// One DP5 step of every group from `y` at t_k with the stage torques of `src`, `tau0` at
/// stage 1 (the scalar `dp5_two_link_step` of `sim.rs` and the 2-DOF rig loop's step,
/// lane-wise, group after group at each stage).
#[inline(always)]
fn step_groups<T: Isa<K>, S: StageTorques<T, K>, const K: usize, const G: usize>(
    v: T,
    arms: &[ArmV<T::V>; G],
    w: &Dp5Weights,
    y: &[Yv<T::V>; G],
    tau0: &[[T::V; 2]; G],
    src: &S,
) -> [Yv<T::V>; G] {
    let z = v.splat(0.0);
    let mut sc0 = [([z; 2], [z; 2]); G];
    let mut k1 = [[z; 4]; G];
    for g in 0..G {
        sc0[g] = sin_cos2_v(v, [y[g][0], y[g][1]]);
        k1[g] = slope(v, &arms[g], &y[g], &sc0[g], tau0[g]);
    }
    let mut slopes = StagesV {
        arms,
        src,
        y0: y,
        sc0: &sc0,
    };
    dp5_step(w, &Groups { v, y: *y }, &Groups { v, y: k1 }, &mut slopes).y
}

/// The states of `G` groups of K lanes, with the token that makes their vectors: the
/// lockstep loop's state for [`dp5_step`].
struct Groups<T: Isa<K>, const K: usize, const G: usize> {
    v: T,
    y: [Yv<T::V>; G],
}

impl<T: Isa<K>, const K: usize, const G: usize> Clone for Groups<T, K, G> {
    #[inline(always)]
    fn clone(&self) -> Self {
        *self
    }
}

impl<T: Isa<K>, const K: usize, const G: usize> Copy for Groups<T, K, G> {}

impl<T: Isa<K>, const K: usize, const G: usize> Axpy for Groups<T, K, G> {
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // index loops: no closures under target_feature
    fn axpy(&self, k: &Self, a: f64) -> Self {
        let v = self.v;
        let a = v.splat(a);
        let mut y = self.y;
        for g in 0..G {
            for c in 0..4 {
                y[g][c] = self.y[g][c].add(k.y[g][c].mul(a));
            }
        }
        Groups { v, y }
    }
}

/// The stages 2..=6 of one step of every group with the torques of `src` (angles near those
/// of the step's start `y0`, sines and cosines by rotation from `sc0`).
struct StagesV<'s, T: Isa<K>, S, const K: usize, const G: usize> {
    arms: &'s [ArmV<T::V>; G],
    src: &'s S,
    y0: &'s [Yv<T::V>; G],
    sc0: &'s [Scv<T::V>; G],
}

impl<T: Isa<K>, S: StageTorques<T, K>, const K: usize, const G: usize> Slopes<Groups<T, K, G>>
    for StagesV<'_, T, S, K, G>
{
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // index loops: no closures under target_feature
    fn slope(&mut self, i: usize, y: &Groups<T, K, G>) -> Groups<T, K, G> {
        let v = y.v;
        let mut out = y.y;
        for g in 0..G {
            let yg = &y.y[g];
            let y0 = &self.y0[g];
            let sc = sin_cos2_near_v(v, [yg[0], yg[1]], [y0[0], y0[1]], self.sc0[g]);
            let tau = self.src.torques(v, g, i, yg);
            out[g] = slope(v, &self.arms[g], yg, &sc, tau);
        }
        Groups { v, y: out }
    }
}

/// The slope `[q1', q2', q1'', q2'']` of the K lanes in state `y` (`sc`: the sines and
/// cosines of its angles) under the applied torques `tau` (N m).
#[inline(always)]
fn slope<T: Isa<K>, const K: usize>(
    v: T,
    arm: &ArmV<T::V>,
    y: &Yv<T::V>,
    sc: &Scv<T::V>,
    tau: [T::V; 2],
) -> Yv<T::V> {
    let a = arm.accel(v, *sc, [y[2], y[3]], tau);
    [y[2], y[3], a[0], a[1]]
}

/// The applied torques and the commands (N m) of the K lanes of `law` at reference `r` and
/// state `y` (the scalar `stage2` of `sim.rs` before the dynamics, lane-wise).
#[inline(always)]
fn command<T: Isa<K>, F: LaneFeedback<K>, const K: usize>(
    v: T,
    law: &F,
    lim: [f64; 2],
    r: &Ref,
    y: &Yv<T::V>,
) -> ([T::V; 2], [T::V; 2]) {
    let e = [v.splat(r.q[0]).sub(y[0]), v.splat(r.q[1]).sub(y[1])];
    let ed = [v.splat(r.v[0]).sub(y[2]), v.splat(r.v[1]).sub(y[3])];
    let fb = law.feedback_v(v, e, ed);
    let u = [fb[0].add(v.splat(r.ff[0])), fb[1].add(v.splat(r.ff[1]))];
    ([clip(v, u[0], lim[0]), clip(v, u[1], lim[1])], u)
}

/// Pushes sample k of the K lanes: the error of the positions `q` the metrics use (rad;
/// the true ones, or with a rig the measured ones if it says so), the applied torques and
/// the law's output `u` (N m). A diverged lane's figures are updated too, and never read.
#[inline(always)]
fn observe<T: Isa<K>, const K: usize>(
    v: T,
    acc: &mut MetricsAccV<T, K>,
    r0: &Ref,
    q: [T::V; 2],
    tau: [T::V; 2],
    u: [T::V; 2],
) {
    let deg = v.splat(1.0f64.to_degrees());
    let e = [
        v.splat(r0.q[0]).sub(q[0]).mul(deg),
        v.splat(r0.q[1]).sub(q[1]).mul(deg),
    ];
    acc.push(v, e, tau, u);
}

/// `sim::clip` lane-wise: `u` limited to `[-lim, lim]` (NaN passes through).
#[inline(always)]
fn clip<T: Isa<K>, const K: usize>(v: T, u: T::V, lim: f64) -> T::V {
    let (lo, hi) = (v.splat(-lim), v.splat(lim));
    u.at_least(lo).at_most(hi)
}

/// [`mask_diverged`] on one group of vectors, tested without leaving the registers first:
/// every lane is finite iff `sum - sum == 0` (inf - inf and NaN are NaN).
#[inline(always)]
fn mask_diverged_v<T: Isa<K>, const K: usize>(
    v: T,
    yg: &mut Yv<T::V>,
    y0: [f64; 4],
    err: &mut [Option<SimError>; K],
    live: &mut usize,
    t: f64,
) {
    let all = (1_u32 << K) - 1;
    let sum = yg[0].add(yg[1]).add(yg[2]).add(yg[3]);
    if sum.sub(sum).eq(v.splat(0.0)).bits() != all {
        let mut ya = arrays(yg);
        mask_diverged(&mut ya, y0, err, live, t);
        for (yi, a) in yg.iter_mut().zip(&ya) {
            *yi = v.load(a);
        }
    }
}

/// Every lane's result: its divergence, else its metrics.
fn finish_groups<T: Isa<K>, const K: usize, const G: usize>(
    err: &mut Errors<K, G>,
    acc: &[MetricsAccV<T, K>; G],
) -> Out<K, G> {
    std::array::from_fn(|g| {
        std::array::from_fn(|l| match err[g][l].take() {
            Some(e) => Err(e),
            None => Ok(acc[g].finish(l)),
        })
    })
}

/// The lanes of `x` as `[component][lane]` arrays.
#[inline(always)]
fn arrays<V: Vf64<K>, const K: usize, const M: usize>(x: &[V; M]) -> [[f64; K]; M] {
    let mut out = [[0.0; K]; M];
    for (o, xi) in out.iter_mut().zip(x) {
        *o = xi.to_array();
    }
    out
}

/// The torques of every stage of a step, `[stage][joint]`, per group.
type StageTaus<V, const G: usize> = [[[V; 2]; 6]; G];

impl<P: RobotModel<2>> BatchPlan<'_, P> {
    /// [`BatchPlan::lockstep_rig_v`] compiled with AVX2: `G` groups of four lanes.
    ///
    /// # Safety
    /// The processor must have AVX2 (holding `v` proves it).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn lockstep_rig_avx2<const G: usize>(
        &self,
        v: Avx2,
        arms: &[[&TwoLinkArm; 4]; G],
        rp: &RigPlan<2>,
        laws: &[LawV<'_, 4, 2>; G],
    ) -> Out<4, G> {
        self.lockstep_rig_v(v, &arms_v(v, arms), rp, laws)
    }

    /// [`BatchPlan::lockstep_rig_v`] compiled with AVX-512: `G` groups of eight lanes.
    ///
    /// # Safety
    /// The processor must have AVX-512F and AVX2 (holding `v` proves it).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2")]
    pub(super) unsafe fn lockstep_rig_avx512<const G: usize>(
        &self,
        v: Avx512,
        arms: &[[&TwoLinkArm; 8]; G],
        rp: &RigPlan<2>,
        laws: &[LawV<'_, 8, 2>; G],
    ) -> Out<8, G> {
        self.lockstep_rig_v(v, &arms_v(v, arms), rp, laws)
    }

    /// The metrics of `G` groups of K lanes with the plan's rig `rp`, equal to
    /// [`crate::SimPlan::metrics`] per law:
    /// the laws and the dynamics stages in vectors, the rig's per-sample work lane by lane
    /// ([`RigLanes`], one per group, one noise stream for all).
    #[inline(always)]
    pub(super) fn lockstep_rig_v<T: Isa<K>, F: LaneFeedback<K>, const K: usize, const G: usize>(
        &self,
        v: T,
        arms: &[ArmV<T::V>; G],
        rp: &RigPlan<2>,
        laws: &[F; G],
    ) -> Out<K, G> {
        let (h, n, w, lim, y0) = self.loop_params();
        let hold = self.plan.hold().max(1);
        let qd0 = self.plan.config().qd0;
        let (mut y, mut err) = start_groups::<T, K, G>(v, y0);
        let mut acc =
            [MetricsAccV::<T, K>::new(v, h, self.k_ss, lim).with_increments(hold as u64); G];
        let mut live = K * G;
        let zero = v.splat(0.0);
        let mut noise = RigNoise::new(&rp.rig);
        let mut rig: [RigLanes<'_, 2, K>; G] =
            std::array::from_fn(|_| RigLanes::new(rp, hold as f64 * h, &qd0));
        let mut sampler = Sampler::new(hold);
        let measured = rp.rig.metrics_from == PositionSource::Measured;
        let decay = rp.decay();
        let mut taus: StageTaus<T::V, G> = [[[zero; 2]; 6]; G];
        let mut tau0 = [[zero; 2]; G];
        for k in 0..=n {
            let r0 = &self.refs[k * 5];
            let nz = noise.draw();
            let due = sampler.due();
            for g in 0..G {
                let rg = &mut rig[g];
                let ym = rg.measure(&arrays(&[y[g][0], y[g][1]]), &nz);
                if due {
                    let (e, ed) = rg.errors(k == 0, r0, &ym, &arrays(&[y[g][2], y[g][3]]));
                    let fb = laws[g].feedback_v(
                        v,
                        [v.load(&e[0]), v.load(&e[1])],
                        [v.load(&ed[0]), v.load(&ed[1])],
                    );
                    let u = [
                        fb[0].add(v.splat(r0.ff[0])).to_array(),
                        fb[1].add(v.splat(r0.ff[1])).to_array(),
                    ];
                    rg.command(k, &u, &lim);
                }
                rg.apply(k);
                // `RigLanes::torque` of every stage, in vectors.
                let ap = [v.load(&rg.applied[0]), v.load(&rg.applied[1])];
                let ac = [v.load(&rg.act()[0]), v.load(&rg.act()[1])];
                for s in 0..6 {
                    for j in 0..2 {
                        let d = v.splat(decay[s][j]);
                        taus[g][s][j] = clip(v, ap[j].add(ac[j].sub(ap[j]).mul(d)), lim[j]);
                    }
                }
                let qm = if measured {
                    [v.load(&ym[0]), v.load(&ym[1])]
                } else {
                    [y[g][0], y[g][1]]
                };
                let u = [v.load(&rg.applied_u[0]), v.load(&rg.applied_u[1])];
                tau0[g] = taus[g][0];
                observe(v, &mut acc[g], r0, qm, tau0[g], u);
            }
            if k == n {
                break;
            }
            y = step_groups(v, arms, &w, &y, &tau0, &RigTorques(&taus));
            for (g, rg) in rig.iter_mut().enumerate() {
                rg.advance();
                mask_diverged_v(v, &mut y[g], y0, &mut err[g], &mut live, (k + 1) as f64 * h);
            }
            if live == 0 {
                break;
            }
        }
        finish_groups(&mut err, &acc)
    }
}
