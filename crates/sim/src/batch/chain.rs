//! The lockstep loop of K SFC+ff or PD+ff laws on a serial-chain plan (DP5, a continuous
//! controller, or a rig without friction law: `ChainLoop::run_rig`), in SIMD registers:
//! AVX-512 with K = 8, AVX2 with K = 4 (docs/simulation.md §7.9).
//!
//! Each lane performs the operations of the scalar generic loop of [`SimPlan::metrics`]
//! (`simulate_fixed` with [`dp5_step`]) in the same order: the command at every stage from
//! the stage's reference (read once for all lanes), the chain's forward dynamics in lanes
//! ([`robot::SerialChain::forward_dynamics_v`], bitwise the scalar CRBA + RNEA bias +
//! Cholesky), the DP5 step through the one [`dp5_step`] with this loop's own [`Slopes`]. The
//! metrics are accumulated lane by lane by the scalar accumulator, so each lane's result is
//! bitwise its own [`SimPlan::metrics`]; a lane whose state turns non-finite gets the
//! scalar path's [`SimError::Diverged`] and is masked out (reset to the initial state),
//! the others continue.
//!
//! Everything below the `#[target_feature]` entries is `#[inline(always)]` and free of
//! closures; the dynamics are one non-inlined call per stage
//! (`SerialChain::forward_dynamics_avx2` / `_avx512`), so each chain size compiles its
//! dynamics once per instruction set for both laws.

#![allow(clippy::needless_range_loop)] // index loops: no closures under target_feature

use super::LawV;
use crate::integrator::{dp5_step, Axpy, Dp5Weights, Slopes, State};
use crate::metrics::{Metrics, MetricsAcc};
use crate::rig::PositionSource;
use crate::sim::rig_loop::{RigLanes, RigNoise, RigPlan, Sampler};
use crate::sim::{Reference, SimError};
use lanes::{Avx2, Avx512, Isa, Mask, Vf64};
use robot::{ChainDynV, SerialChain, Vector};

/// What the loop needs of a chain plan (borrowed; cheap to build).
pub(super) struct ChainLoop<'a, const N: usize> {
    pub(super) chain: &'a SerialChain<N>,
    /// The plan's rig (docs/rig.md §9.3), if it has one: then the loop is the generic rig
    /// loop's (`SimPlan::simulate_rig`).
    pub(super) rig: Option<&'a RigPlan<N>>,
    /// Steps per controller sample (1 without a rig).
    pub(super) hold: usize,
    /// The plan's references: five per step plus one at t_N.
    pub(super) refs: &'a [Reference<N>],
    pub(super) n_steps: usize,
    pub(super) h: f64,
    pub(super) w: Dp5Weights,
    pub(super) k_ss: u64,
    pub(super) lim: [f64; N],
    pub(super) q0: [f64; N],
    pub(super) qd0: [f64; N],
}

/// The results of K lanes.
pub(super) type Out<const K: usize, const N: usize> = [Result<Metrics<N>, SimError>; K];

/// An instruction set with a compiled chain dynamics entry.
pub(super) trait ChainIsa<const K: usize>: Isa<K> {
    /// `SimPlan::slope` in lanes: `(q', q'')` of `y` under the torques `tau` (N m), the
    /// accelerations from `chain.forward_dynamics_v` with the lanes' dynamic parameters
    /// `p` through its non-inlined entry for this set.
    fn slope<const N: usize>(
        chain: &SerialChain<N>,
        p: &ChainDynV<Self::V, N>,
        y: &Yv<Self, K, N>,
        tau: &[Self::V; N],
    ) -> Yv<Self, K, N>;
}

/// [`ChainIsa`] for the instruction set `$isa` of `$k` lanes through the chain's entry
/// `$entry`, compiled with that set.
macro_rules! chain_isa {
    ($isa:ty, $k:literal, $entry:ident) => {
        impl ChainIsa<$k> for $isa {
            #[inline(always)]
            fn slope<const N: usize>(
                chain: &SerialChain<N>,
                p: &ChainDynV<Self::V, N>,
                y: &Yv<Self, $k, N>,
                tau: &[Self::V; N],
            ) -> Yv<Self, $k, N> {
                let mut acc = *tau;
                // SAFETY: the token `y.v` proves the entry's instruction set.
                unsafe { chain.$entry(y.v, p, &y.q, &y.qd, tau, &mut acc) };
                Yv {
                    v: y.v,
                    q: y.qd,
                    qd: acc,
                }
            }
        }
    };
}

chain_isa!(Avx2, 4, forward_dynamics_avx2);
chain_isa!(Avx512, 8, forward_dynamics_avx512);

/// The state `(q, q')` of K lanes with its token, for [`dp5_step`].
pub(super) struct Yv<T: Isa<K>, const K: usize, const N: usize> {
    v: T,
    q: [T::V; N],
    qd: [T::V; N],
}

impl<T: Isa<K>, const K: usize, const N: usize> Clone for Yv<T, K, N> {
    #[inline(always)]
    fn clone(&self) -> Self {
        *self
    }
}

impl<T: Isa<K>, const K: usize, const N: usize> Copy for Yv<T, K, N> {}

impl<T: Isa<K>, const K: usize, const N: usize> Axpy for Yv<T, K, N> {
    /// `State`'s `y + k a`, componentwise.
    #[inline(always)]
    fn axpy(&self, k: &Self, a: f64) -> Self {
        let a = self.v.splat(a);
        let mut out = *self;
        for i in 0..N {
            out.q[i] = self.q[i].add(k.q[i].mul(a));
            out.qd[i] = self.qd[i].add(k.qd[i].mul(a));
        }
        out
    }
}

/// Stages 2..=6 of one step with a rig: the six stage torques of the lag, fixed for the
/// step.
struct RigStagesV<'s, T: Isa<K>, const K: usize, const N: usize> {
    chain: &'s SerialChain<N>,
    p: &'s ChainDynV<T::V, N>,
    tau: &'s [[T::V; N]; 6],
}

impl<T: ChainIsa<K>, const K: usize, const N: usize> Slopes<Yv<T, K, N>>
    for RigStagesV<'_, T, K, N>
{
    #[inline(always)]
    fn slope(&mut self, i: usize, y: &Yv<T, K, N>) -> Yv<T, K, N> {
        T::slope(self.chain, self.p, y, &self.tau[i])
    }
}

/// Stages 2..=6 of one step: the step's six references.
struct StagesV<'s, 'l, T: Isa<K>, const K: usize, const N: usize> {
    lp: &'s ChainLoop<'s, N>,
    p: &'s ChainDynV<T::V, N>,
    law: &'s LawV<'l, K, N>,
    r: &'s [Reference<N>],
    _t: std::marker::PhantomData<T>,
}

impl<T: ChainIsa<K>, const K: usize, const N: usize> Slopes<Yv<T, K, N>>
    for StagesV<'_, '_, T, K, N>
{
    #[inline(always)]
    fn slope(&mut self, i: usize, y: &Yv<T, K, N>) -> Yv<T, K, N> {
        let (tau, _) = command(y.v, self.law, &self.lp.lim, &self.r[i], y);
        T::slope(self.lp.chain, self.p, y, &tau)
    }
}

/// `SimPlan::command` in lanes: applied torques and the commands before clipping, N m.
#[inline(always)]
fn command<T: Isa<K>, const K: usize, const N: usize>(
    v: T,
    law: &LawV<'_, K, N>,
    lim: &[f64; N],
    r: &Reference<N>,
    y: &Yv<T, K, N>,
) -> ([T::V; N], [T::V; N]) {
    let z = v.splat(0.0);
    let mut e = [z; N];
    let mut ed = [z; N];
    for i in 0..N {
        e[i] = v.splat(r.q[i]).sub(y.q[i]);
        ed[i] = v.splat(r.v[i]).sub(y.qd[i]);
    }
    let mut u = law.feedback_v(v, e, ed);
    let mut tau = [z; N];
    for i in 0..N {
        u[i] = u[i].add(v.splat(r.ff[i]));
        // `f64::clamp(-lim, lim)`: NaN passes through.
        let (lo, hi) = (v.splat(-lim[i]), v.splat(lim[i]));
        let t = v.select(u[i].lt(lo), lo, u[i]);
        tau[i] = v.select(t.gt(hi), hi, t);
    }
    (tau, u)
}

impl<const N: usize> ChainLoop<'_, N> {
    /// The metrics of K laws (lane l = law l of `law`) on K plants of this loop's
    /// kinematics (lane l = `plants[l]`: this loop's chain, or plant variants of it,
    /// [`SerialChain::same_kinematics`]), each bitwise its [`crate::SimPlan::metrics`].
    #[inline(always)]
    fn run<T: ChainIsa<K>, const K: usize>(
        &self,
        v: T,
        law: &LawV<'_, K, N>,
        plants: &[&SerialChain<N>; K],
    ) -> Out<K, N> {
        if let Some(rp) = self.rig {
            return self.run_rig(v, law, plants, rp);
        }
        let p = SerialChain::dynamics_lanes(v, plants);
        let start = self.start(v);
        let mut y = start;
        let mut acc = [MetricsAcc::<N>::new(self.h, self.k_ss, &self.lim); K];
        let mut err: [Option<SimError>; K] = std::array::from_fn(|_| None);
        let mut live = K;
        let deg = v.splat(1.0f64.to_degrees());
        for k in 0..=self.n_steps {
            let base = k * 5;
            let r0 = &self.refs[base];
            let (tau, u) = command(v, law, &self.lim, r0, &y);
            // The scalar observe, lane by lane: errors in deg, torques, commands.
            let mut ea = [[0.0; K]; N];
            let mut ta = [[0.0; K]; N];
            let mut ua = [[0.0; K]; N];
            for i in 0..N {
                ea[i] = v.splat(r0.q[i]).sub(y.q[i]).mul(deg).to_array();
                ta[i] = tau[i].to_array();
                ua[i] = u[i].to_array();
            }
            push_lanes(&mut acc, &err, &ea, &ta, &ua);
            if k == self.n_steps {
                break;
            }
            let k1 = T::slope(self.chain, &p, &y, &tau);
            let mut stages = StagesV {
                lp: self,
                p: &p,
                law,
                r: &self.refs[base..base + 6],
                _t: std::marker::PhantomData,
            };
            y = dp5_step(&self.w, &y, &k1, &mut stages);
            self.mask_diverged(&mut y, &start, &mut err, &mut live, (k + 1) as f64 * self.h);
            if live == 0 {
                break;
            }
        }
        finish_lanes(&mut err, &acc)
    }

    /// [`ChainLoop::run`] with the rig `rp`: the generic rig loop (`SimPlan::simulate_rig`,
    /// DP5) in lanes. The law and the dynamics stages run in vectors; the rig's per-sample
    /// work (measurement with the plan's one noise stream, which every lane's own run would
    /// draw; encoder; velocity estimator; D/A; gain; delay line; lag) lane by lane in the
    /// scalar code of [`RigLanes`], in the generic loop's operations and order.
    #[inline(always)]
    fn run_rig<T: ChainIsa<K>, const K: usize>(
        &self,
        v: T,
        law: &LawV<'_, K, N>,
        plants: &[&SerialChain<N>; K],
        rp: &RigPlan<N>,
    ) -> Out<K, N> {
        let p = SerialChain::dynamics_lanes(v, plants);
        let z = v.splat(0.0);
        let start = self.start(v);
        let mut y = start;
        let acc0 =
            MetricsAcc::<N>::new(self.h, self.k_ss, &self.lim).with_increments(self.hold as u64);
        let mut acc = [acc0; K];
        let mut err: [Option<SimError>; K] = std::array::from_fn(|_| None);
        let mut live = K;
        let qd0 = Vector::<N>::from_fn(|i, _| self.qd0[i]);
        let mut noise = RigNoise::new(&rp.rig);
        let mut rig = RigLanes::<N, K>::new(rp, self.hold as f64 * self.h, &qd0);
        let mut sampler = Sampler::new(self.hold);
        let measured = rp.rig.metrics_from == PositionSource::Measured;
        let mut taus = [[z; N]; 6];
        for k in 0..=self.n_steps {
            let r0 = &self.refs[k * 5];
            let mut qa = [[0.0; K]; N];
            for i in 0..N {
                qa[i] = y.q[i].to_array();
            }
            let ym = rig.measure(&qa, &noise.draw());
            if sampler.due() {
                let mut va = [[0.0; K]; N];
                for i in 0..N {
                    va[i] = y.qd[i].to_array();
                }
                let (e, ed) = rig.errors(k == 0, r0, &ym, &va);
                let mut ev = [z; N];
                let mut edv = [z; N];
                for i in 0..N {
                    ev[i] = v.load(&e[i]);
                    edv[i] = v.load(&ed[i]);
                }
                let fb = law.feedback_v(v, ev, edv);
                let mut u = [[0.0; K]; N];
                for i in 0..N {
                    u[i] = fb[i].add(v.splat(r0.ff[i])).to_array();
                }
                rig.command(k, &u, &self.lim);
            }
            rig.apply(k);
            for s in 0..6 {
                let t = rig.torque(s, &self.lim);
                for i in 0..N {
                    taus[s][i] = v.load(&t[i]);
                }
            }
            // The scalar observe, lane by lane: errors in deg of the metrics' positions,
            // applied torques, the law's output behind the applied command.
            let qm = if measured { ym } else { qa };
            let mut ea = [[0.0; K]; N];
            let mut ta = [[0.0; K]; N];
            for i in 0..N {
                for l in 0..K {
                    ea[i][l] = (r0.q[i] - qm[i][l]).to_degrees();
                }
                ta[i] = taus[0][i].to_array();
            }
            push_lanes(&mut acc, &err, &ea, &ta, &rig.applied_u);
            if k == self.n_steps {
                break;
            }
            let k1 = T::slope(self.chain, &p, &y, &taus[0]);
            let mut stages = RigStagesV {
                chain: self.chain,
                p: &p,
                tau: &taus,
            };
            y = dp5_step(&self.w, &y, &k1, &mut stages);
            rig.advance();
            self.mask_diverged(&mut y, &start, &mut err, &mut live, (k + 1) as f64 * self.h);
            if live == 0 {
                break;
            }
        }
        finish_lanes(&mut err, &acc)
    }

    /// Every lane at the plan's initial state.
    #[inline(always)]
    fn start<T: Isa<K>, const K: usize>(&self, v: T) -> Yv<T, K, N> {
        let z = v.splat(0.0);
        let mut y = Yv {
            v,
            q: [z; N],
            qd: [z; N],
        };
        for i in 0..N {
            y.q[i] = v.splat(self.q0[i]);
            y.qd[i] = v.splat(self.qd0[i]);
        }
        y
    }

    /// Records [`SimError::Diverged`] (at `t`, s; the joint the scalar loop names) for every
    /// live lane whose state is not finite, and resets such lanes to the initial state.
    #[inline(always)]
    fn mask_diverged<T: Isa<K>, const K: usize>(
        &self,
        y: &mut Yv<T, K, N>,
        start: &Yv<T, K, N>,
        err: &mut [Option<SimError>; K],
        live: &mut usize,
        t: f64,
    ) {
        let v = y.v;
        let mut sum = v.splat(0.0);
        for i in 0..N {
            sum = sum.add(y.q[i]).add(y.qd[i]);
        }
        // Every lane is finite iff sum - sum == 0 (inf - inf and NaN are NaN).
        if sum.sub(sum).eq(v.splat(0.0)).bits() == (1_u32 << K) - 1 {
            return;
        }
        let mut qa = [[0.0; K]; N];
        let mut va = [[0.0; K]; N];
        for i in 0..N {
            qa[i] = y.q[i].to_array();
            va[i] = y.qd[i].to_array();
        }
        let mut reset = [false; K];
        for l in 0..K {
            let s = State {
                q: Vector::<N>::from_fn(|i, _| qa[i][l]),
                v: Vector::<N>::from_fn(|i, _| va[i][l]),
            };
            if let Some(joint) = crate::integrator::OdeState::first_non_finite(&s) {
                if err[l].is_none() {
                    err[l] = Some(SimError::Diverged { t, joint });
                    *live -= 1;
                }
                reset[l] = true;
            }
        }
        let (q0, v0) = (start.q, start.qd);
        for i in 0..N {
            let (mut qi, mut vi) = (qa[i], va[i]);
            let (a, b) = (q0[i].to_array(), v0[i].to_array());
            for l in 0..K {
                if reset[l] {
                    qi[l] = a[l];
                    vi[l] = b[l];
                }
            }
            y.q[i] = v.load(&qi);
            y.qd[i] = v.load(&vi);
        }
    }

    /// [`ChainLoop::run`] compiled with AVX2: four lanes.
    ///
    /// # Safety
    /// The processor must have AVX2 (holding `v` proves it).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn run_avx2(
        &self,
        v: Avx2,
        law: &LawV<'_, 4, N>,
        plants: &[&SerialChain<N>; 4],
    ) -> Out<4, N> {
        self.run(v, law, plants)
    }

    /// [`ChainLoop::run`] compiled with AVX-512: eight lanes.
    ///
    /// # Safety
    /// The processor must have AVX-512F and AVX2 (holding `v` proves it).
    #[target_feature(enable = "avx512f,avx2")]
    pub(super) unsafe fn run_avx512(
        &self,
        v: Avx512,
        law: &LawV<'_, 8, N>,
        plants: &[&SerialChain<N>; 8],
    ) -> Out<8, N> {
        self.run(v, law, plants)
    }
}

/// Pushes one sample of every live lane into its scalar accumulator: errors `e` (deg),
/// applied torques `tau` and the law's outputs `u` (N m), `[joint][lane]`.
#[inline(always)]
fn push_lanes<const K: usize, const N: usize>(
    acc: &mut [MetricsAcc<N>; K],
    err: &[Option<SimError>; K],
    e: &[[f64; K]; N],
    tau: &[[f64; K]; N],
    u: &[[f64; K]; N],
) {
    for l in 0..K {
        if err[l].is_none() {
            let (el, tl, ul) = (e.map(|x| x[l]), tau.map(|x| x[l]), u.map(|x| x[l]));
            acc[l].push(&el, &tl, &ul);
        }
    }
}

/// Every lane's result: its divergence, else its metrics.
fn finish_lanes<const K: usize, const N: usize>(
    err: &mut [Option<SimError>; K],
    acc: &[MetricsAcc<N>; K],
) -> Out<K, N> {
    std::array::from_fn(|l| match err[l].take() {
        Some(e) => Err(e),
        None => Ok(acc[l].finish()),
    })
}
