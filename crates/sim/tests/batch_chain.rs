//! The serial-chain lockstep (`sim::batch::PlanBatch` on chain plans) equals the scalar
//! `SimPlan::metrics` bit for bit, per candidate: the PUMA 560 (standard DH), the Panda and
//! the UR5 (URDF) and a synthetic 7-joint modified-DH chain, PD+ff and SFC+ff, every
//! instruction set the machine has, chunk remainders, a diverging lane; and the K-lane
//! dynamics equal `RobotModel::forward_dynamics` at random states.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot::urdf::chain_from_urdf;
use robot::{ChainParams, DhConvention, LinkParams, RobotModel, SerialChain, Vector};
use sim::batch::{metrics_over_plans, plans_in_lockstep, PlanBatch, Simd};
use sim::rig::PositionSource;
use sim::rig::{Encoder, Rounding, VelocityEstimator};
use sim::testing::{
    chain_params, chain_plan, chain_plan_on, chain_rig_plan, chain_sfcs as sfcs, geared_link,
};
use sim::Rig;
use sim::{Controller, Metrics, PdFf, SimError, SimPlan};
use std::f64::consts::FRAC_PI_2;

#[path = "../../robot/tests/common/mod.rs"]
#[allow(dead_code)] // the PUMA is read as parameters here
mod common;

fn puma() -> ChainParams {
    common::fixture("puma560")
}

fn urdf(rel: &str, base: &str, tip: &str) -> ChainParams {
    let path = format!("{}/../../fixtures/{rel}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    chain_from_urdf(&text, base, tip, [0.0, 0.0, -9.81]).expect("URDF chain")
}

/// A 7-joint modified-DH arm with offsets, armature, viscous and Coulomb friction.
fn modified7() -> ChainParams {
    chain_params(DhConvention::ModifiedDh, 7, |i| {
        let m = 6.0 / (1.0 + i as f64);
        LinkParams {
            a_m: if i == 0 { 0.0 } else { 0.2 },
            alpha_rad: [0.0, -FRAC_PI_2, FRAC_PI_2][i % 3],
            d_m: 0.1 + 0.02 * i as f64,
            theta_offset_rad: 0.1 * i as f64,
            mass_kg: m,
            com_m: [0.05, -0.02, 0.1],
            inertia_kg_m2: [0.03 * m, 0.02 * m, 0.025 * m, 0.001, -0.002, 0.003],
            gear_ratio: 40.0,
            viscous_friction_nm_s_rad: 0.8,
            coulomb_friction_nm: 0.3,
            torque_limit_nm: 300.0,
            ..geared_link()
        }
    })
}

/// The chain plan: exp-sine on every joint (w_i = 1.5 + 0.25 i rad/s), DP5 at 2.5 ms over
/// `duration` s, continuous controller, the chain's torque limits capped at `cap` N m
/// (infinite `cap`: no saturation at all), starting 0.1 rad off.
fn plan<const N: usize>(p: ChainParams, duration: f64, cap: f64) -> SimPlan<SerialChain<N>, N> {
    let chain = SerialChain::<N>::new(p).expect("valid chain");
    let lim = if cap.is_finite() {
        chain.torque_limits().map(|l| l.min(cap))
    } else {
        Vector::<N>::repeat(f64::INFINITY)
    };
    chain_plan(chain, |i| 1.5 + 0.25 * i as f64, duration, lim, 0.1)
}

/// `n` PD+ff laws around gains scaled to the arm's diagonal inertia.
fn pds<const N: usize>(plan: &SimPlan<SerialChain<N>, N>, n: usize) -> Vec<PdFf<N>> {
    let m0 = plan.plant().mass_matrix(&Vector::<N>::zeros()).diagonal();
    (0..n)
        .map(|i| {
            let s = 1.0 + 0.37 * i as f64;
            PdFf::new(m0 * (300.0 * s), m0 * (30.0 + 7.0 * i as f64))
        })
        .collect()
}

/// Every f64 of the metrics printed round-trip exact (`{:?}`): equal strings are equal bits.
fn bits<const N: usize>(r: &Result<Metrics<N>, SimError>) -> String {
    format!("{r:?}")
}

fn same<const N: usize>(
    what: &str,
    a: &[Result<Metrics<N>, SimError>],
    b: &[Result<Metrics<N>, SimError>],
) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(bits(x), bits(y), "{what}: candidate {i}");
    }
}

/// The instruction sets to compare on this machine (the lockstep ones it has).
fn sets() -> Vec<Simd> {
    [Simd::Avx2, Simd::Avx512]
        .into_iter()
        .filter(|s| *s <= Simd::detected())
        .collect()
}

/// Batches of `laws` of every length in `lens` equal the scalar metrics with every set.
fn check<L: sim::batch::LockstepLaw<N>, const N: usize>(
    what: &str,
    plan: &SimPlan<SerialChain<N>, N>,
    laws: &[L],
    lens: &[usize],
) {
    let scalar: Vec<_> = laws.iter().map(|c| plan.metrics(c)).collect();
    for &len in lens {
        let refs: Vec<&L> = laws[..len].iter().collect();
        for s in sets() {
            let b = PlanBatch::new(plan).with_simd(s);
            assert!(b.is_lockstep(), "{what}: {s:?}");
            same(
                &format!("{what} {s:?} len {len}"),
                &b.metrics_batch(&refs),
                &scalar[..len],
            );
        }
        let portable = PlanBatch::new(plan).with_simd(Simd::Portable);
        assert!(!portable.is_lockstep());
        same(
            &format!("{what} portable len {len}"),
            &portable.metrics_batch(&refs),
            &scalar[..len],
        );
    }
}

#[test]
fn puma_lockstep_equals_scalar_pd_and_sfc() {
    let p = plan::<6>(puma(), 10.0, 1e9);
    check("PUMA PD+ff", &p, &pds(&p, 11), &[11]);
    check("PUMA SFC+ff", &p, &sfcs::<6>(11), &[1, 3, 8, 11]);
}

#[test]
fn seven_joint_chains_equal_scalar() {
    let panda = plan::<7>(
        urdf("panda/panda.urdf", "panda_link0", "panda_link8"),
        2.0,
        80.0,
    );
    check("Panda PD+ff", &panda, &pds(&panda, 9), &[9]);
    check("Panda SFC+ff", &panda, &sfcs::<7>(9), &[2, 9]);
    let m7 = plan::<7>(modified7(), 2.0, 300.0);
    check("modified DH PD+ff", &m7, &pds(&m7, 8), &[5, 8]);
    check("modified DH SFC+ff", &m7, &sfcs::<7>(8), &[8]);
}

#[test]
fn ur5_lockstep_equals_scalar() {
    let ur5 = plan::<6>(
        urdf("ur5/ur5_robot.urdf", "base_link", "wrist_3_link"),
        2.0,
        150.0,
    );
    check("UR5 PD+ff", &ur5, &pds(&ur5, 8), &[8]);
    check("UR5 SFC+ff", &ur5, &sfcs::<6>(6), &[6]);
}

/// A rig exercising every per-sample stage: encoders (both roundings), every velocity
/// estimator, position noise, offsets, a delay of `delay` samples, D/A, gains and a lag.
fn full_rig<const N: usize>(delay: f64, metrics_from: PositionSource) -> Rig<N> {
    let mut rig = Rig::<N> {
        delay_samples: delay,
        noise_seed: 17,
        metrics_from,
        ..Default::default()
    };
    for (i, j) in rig.joints.iter_mut().enumerate() {
        j.encoder = Some(Encoder {
            counts_per_rev: 200_000 + 50_000 * i as u64,
            rounding: if i % 2 == 0 {
                Rounding::Floor
            } else {
                Rounding::Nearest
            },
        });
        j.velocity = match i % 3 {
            0 => VelocityEstimator::FilteredDifference {
                cutoff_rad_s: 150.0,
            },
            1 => VelocityEstimator::BackwardDifference {},
            _ => VelocityEstimator::Exact {},
        };
        j.offset_rad = 1e-3 * i as f64;
        j.noise_std_rad = if i == 1 { 0.0 } else { 2e-5 };
        j.dac_bits = Some(16);
        j.amplifier_gain = 1.0 + 0.01 * i as f64;
        j.lag_time_constant_s = 2e-3;
    }
    rig
}

/// Candidates of PD+ff (`n_pd`) and SFC+ff (batches of `sfc_lens`) on the chain `p` with
/// `rig`, the controller sampled every `period` s, limits capped at `cap` N m.
fn rig_check<const N: usize>(
    what: &str,
    p: ChainParams,
    cap: f64,
    period: f64,
    rig: Rig<N>,
    n_pd: usize,
    sfc_lens: &[usize],
) {
    let chain = SerialChain::<N>::new(p).unwrap();
    let lim = chain.torque_limits().map(|l| l.min(cap));
    let rigged = chain_rig_plan((chain.clone(), chain), 2.0, lim, period, rig);
    assert!(rigged.has_rig());
    check(
        &format!("{what} PD+ff"),
        &rigged,
        &pds(&rigged, n_pd),
        &[n_pd],
    );
    let n_sfc = *sfc_lens.iter().max().unwrap();
    check(
        &format!("{what} SFC+ff"),
        &rigged,
        &sfcs::<N>(n_sfc),
        sfc_lens,
    );
}

#[test]
fn chains_with_a_rig_in_lockstep_equal_the_generic_rig_loop() {
    let rig = full_rig::<6>(2.0, PositionSource::Measured);
    rig_check("PUMA rig", puma(), 150.0, 5e-3, rig, 11, &[3, 9]);
    let rig = full_rig::<7>(0.0, PositionSource::True);
    rig_check(
        "modified DH rig",
        modified7(),
        300.0,
        2.5e-3,
        rig,
        8,
        &[5, 8],
    );
}

#[test]
fn laws_without_a_lane_form_run_one_at_a_time_through_every_entry_point() {
    // `dyn Controller` laws (PD+ff and SFC+ff mixed) have no lane form: `PlanBatch` and
    // `metrics_over_plans` simulate each on its own, with the bits of the typed laws'
    // lockstep; on the chain and on the 2-DOF arm.
    let p = plan::<6>(puma(), 1.0, 150.0);
    let (pd, sfc) = (pds(&p, 3), sfcs::<6>(3));
    let mixed: Vec<&dyn Controller<6>> = vec![&pd[0], &sfc[0], &pd[1], &sfc[1], &pd[2], &sfc[2]];
    let scalar: Vec<_> = mixed.iter().map(|c| p.metrics(*c)).collect();
    let typed = PlanBatch::new(&p).metrics_batch(&pd.iter().collect::<Vec<_>>());
    same("typed PD+ff", &typed, &[0, 2, 4].map(|i| scalar[i].clone()));
    for s in sets() {
        let b = PlanBatch::new(&p).with_simd(s);
        same(&format!("dyn {s:?}"), &b.metrics_batch(&mixed), &scalar);
        let over = metrics_over_plans(&[&p, &p, &p], mixed[1], s);
        same(
            &format!("dyn over plans {s:?}"),
            &over,
            &[1, 1, 1].map(|i| scalar[i].clone()),
        );
    }
    let paper = sim::testing::paper_plan(true);
    let (pd2, sfc2) = (sim::testing::paper_pd(), sim::testing::paper_sfc());
    let mixed: Vec<&dyn Controller<2>> = vec![&pd2, &sfc2, &pd2, &sfc2, &pd2, &sfc2, &pd2, &sfc2];
    let scalar: Vec<_> = mixed.iter().map(|c| paper.metrics(*c)).collect();
    same(
        "2-DOF dyn",
        &PlanBatch::new(&paper).metrics_batch(&mixed),
        &scalar,
    );
    let typed = PlanBatch::new(&paper).metrics_batch(&[&sfc2; 8]);
    same(
        "2-DOF typed SFC+ff",
        &typed,
        &[1, 3, 5, 7, 1, 3, 5, 7].map(|i| scalar[i].clone()),
    );
}

#[test]
fn a_diverging_lane_fails_alone_as_in_the_scalar_loop() {
    // Huge gains without saturation blow up (explicit DP5); the other lanes carry on.
    let p = plan::<6>(puma(), 2.0, f64::INFINITY);
    let mut laws = pds(&p, 8);
    laws[3] = PdFf::new(laws[3].kp * 1e9, laws[3].kv * 1e9);
    let scalar: Vec<_> = laws.iter().map(|c| p.metrics(c)).collect();
    assert!(
        matches!(scalar[3], Err(SimError::Diverged { .. })),
        "{:?}",
        scalar[3]
    );
    assert!(scalar.iter().filter(|r| r.is_ok()).count() == 7);
    check("PUMA diverging", &p, &laws, &[8, 5]);
}

/// `p` with every link's mass, centre of mass, inertia and friction scaled by factors in
/// [0.7, 1.3] drawn from `rng` (what plant variants change).
fn perturbed(p: &ChainParams, rng: &mut ChaCha8Rng) -> ChainParams {
    let mut p = p.clone();
    for l in &mut p.links {
        let mut f = || rng.gen_range(0.7..1.3);
        l.mass_kg *= f();
        let c = f();
        l.com_m.iter_mut().for_each(|x| *x *= c);
        let i = f();
        l.inertia_kg_m2.iter_mut().for_each(|x| *x *= i);
        l.viscous_friction_nm_s_rad *= f();
        l.coulomb_friction_nm *= f();
    }
    p
}

/// The K-lane dynamics against the scalar forward dynamics at random states, including
/// angles beyond the lanes' reduction range and a NaN lane; lane 0 is the chain of `p`,
/// lanes 1..8 plant variants of it (each lane against its own chain).
fn kernel<const N: usize>(p: ChainParams, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let chains: Vec<SerialChain<N>> = (0..8)
        .map(|l| {
            let q = if l == 0 {
                p.clone()
            } else {
                perturbed(&p, &mut rng)
            };
            SerialChain::<N>::new(q).unwrap()
        })
        .collect();
    let chain = &chains[0];
    assert!(chains.iter().all(|c| chain.same_kinematics(c)));
    assert_ne!(chains[0], chains[1], "the variants differ");
    let plants: [&SerialChain<N>; 8] = std::array::from_fn(|l| &chains[l]);
    for trial in 0..200 {
        let mut q = [[0.0; 8]; N];
        let mut qd = [[0.0; 8]; N];
        let mut tau = [[0.0; 8]; N];
        for i in 0..N {
            for l in 0..8 {
                q[i][l] = rng.gen_range(-7.0..7.0);
                qd[i][l] = rng.gen_range(-6.0..6.0);
                tau[i][l] = rng.gen_range(-50.0..50.0);
            }
        }
        if trial == 0 {
            q[0][1] = 3.0e5;
            qd[1][2] = 0.0;
            qd[2][3] = -0.0;
            q[1][4] = f64::NAN;
        }
        let want: Vec<Vector<N>> = (0..8)
            .map(|l| {
                let col = |a: &[[f64; 8]; N]| Vector::<N>::from_fn(|i, _| a[i][l]);
                chains[l].forward_dynamics(&col(&q), &col(&qd), &col(&tau))
            })
            .collect();
        let check_lanes = |got: &[[f64; 8]; N], isa: &str| {
            for l in 0..8 {
                for i in 0..N {
                    let (g, w) = (got[i][l], want[l][i]);
                    assert!(
                        g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan()),
                        "{isa} trial {trial} lane {l} joint {i}: {g:e} vs {w:e}"
                    );
                }
            }
        };
        #[cfg(target_arch = "x86_64")]
        {
            use lanes::{Isa, Vf64};
            if let Some(v) = lanes::Avx512::new() {
                let ld = |a: &[[f64; 8]; N]| std::array::from_fn(|i| v.load(&a[i]));
                let mut out = ld(&tau);
                let dynv = SerialChain::dynamics_lanes(v, &plants);
                // SAFETY: the token proves AVX-512F and AVX2.
                unsafe {
                    chain.forward_dynamics_avx512(v, &dynv, &ld(&q), &ld(&qd), &ld(&tau), &mut out)
                };
                check_lanes(&out.map(|x| x.to_array()), "AVX-512");
            }
            if let Some(v) = lanes::Avx2::new() {
                let mut got = [[0.0; 8]; N];
                for g in 0..2 {
                    let ld = |a: &[[f64; 8]; N]| {
                        std::array::from_fn(|i| v.load(&a[i][4 * g..4 * g + 4].try_into().unwrap()))
                    };
                    let mut out = ld(&tau);
                    let four: [&SerialChain<N>; 4] = std::array::from_fn(|l| plants[4 * g + l]);
                    let dynv = SerialChain::dynamics_lanes(v, &four);
                    // SAFETY: the token proves AVX2.
                    unsafe {
                        chain.forward_dynamics_avx2(
                            v,
                            &dynv,
                            &ld(&q),
                            &ld(&qd),
                            &ld(&tau),
                            &mut out,
                        )
                    };
                    for i in 0..N {
                        got[i][4 * g..4 * g + 4].copy_from_slice(&out[i].to_array());
                    }
                }
                check_lanes(&got, "AVX2");
            }
        }
    }
}

/// A plan of a plant variant for [`variants_check`]: `(plant, nominal model, torque
/// limits, misfit)`; a misfit plan must not share its chunk's loop.
type MakeVariant<const N: usize> =
    dyn Fn(SerialChain<N>, SerialChain<N>, Vector<N>, bool) -> SimPlan<SerialChain<N>, N>;

/// A continuous 2 s plan of the variant; the misfit lasts 1 s.
fn continuous<const N: usize>(
    plant: SerialChain<N>,
    nominal: SerialChain<N>,
    lim: Vector<N>,
    misfit: bool,
) -> SimPlan<SerialChain<N>, N> {
    let w = |i: usize| 1.5 + 0.25 * i as f64;
    chain_plan_on(plant, nominal, w, if misfit { 1.0 } else { 2.0 }, lim, 0.1)
}

/// One law on `n` plant variants of `p` (each under the nominal model's feedforward, plans
/// from `make`), in lockstep over the variants, equals each variant's own simulation with
/// every set; a plan that does not fit its chunk (`make`'s misfit) runs on its own, and so
/// does its chunk.
fn variants_check<L: sim::batch::LockstepLaw<N>, const N: usize>(
    what: &str,
    p: &ChainParams,
    law: &L,
    n: usize,
    make: &MakeVariant<N>,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let nominal = SerialChain::<N>::new(p.clone()).unwrap();
    let lim = nominal.torque_limits().map(|l| l.min(150.0));
    let mut plans: Vec<SimPlan<SerialChain<N>, N>> = (0..n)
        .map(|_| {
            let plant = SerialChain::<N>::new(perturbed(p, &mut rng)).unwrap();
            make(plant, nominal.clone(), lim, false)
        })
        .collect();
    let refs: Vec<&SimPlan<SerialChain<N>, N>> = plans.iter().collect();
    let scalar: Vec<_> = refs.iter().map(|p| p.metrics(law)).collect();
    assert!(scalar.iter().all(|r| r.is_ok()), "{what}: {scalar:?}");
    // Chunks of k plans (8 for AVX-512, 4 for AVX2) run in lockstep, but a chunk of one
    // plan, or one holding plan `misfit`, runs alone.
    let expected = |s: Simd, misfit: Option<usize>| {
        let k = if s == Simd::Avx512 { 8 } else { 4 };
        (0..n)
            .step_by(k)
            .map(|a| a..(a + k).min(n))
            .filter(|c| c.len() > 1 && !misfit.is_some_and(|m| c.contains(&m)))
            .map(|c| c.len())
            .sum::<usize>()
    };
    assert_eq!(plans_in_lockstep(&refs, Simd::Portable), 0, "{what}");
    for s in [Simd::Portable, Simd::Avx2, Simd::Avx512] {
        if s != Simd::Portable && s <= Simd::detected() {
            assert_eq!(
                plans_in_lockstep(&refs, s),
                expected(s, None),
                "{what} {s:?}"
            );
        }
        same(
            &format!("{what} {s:?}"),
            &metrics_over_plans(&refs, law, s),
            &scalar,
        );
    }
    // Plan 2 as a misfit does not share its chunk's loop.
    let plant = plans[2].plant().clone();
    plans[2] = make(plant, nominal.clone(), lim, true);
    let refs: Vec<&SimPlan<SerialChain<N>, N>> = plans.iter().collect();
    let scalar: Vec<_> = refs.iter().map(|p| p.metrics(law)).collect();
    for s in sets() {
        assert_eq!(
            plans_in_lockstep(&refs, s),
            expected(s, Some(2)),
            "{what} {s:?}"
        );
        same(
            &format!("{what} {s:?}, one misfit"),
            &metrics_over_plans(&refs, law, s),
            &scalar,
        );
    }
}

#[test]
fn plant_variants_in_lockstep_equal_their_own_simulations() {
    let puma = puma();
    let pd = pds(&plan::<6>(puma.clone(), 1.0, 150.0), 1).remove(0);
    variants_check::<_, 6>("PUMA PD+ff", &puma, &pd, 11, &continuous);
    variants_check::<_, 6>("PUMA SFC+ff", &puma, &sfcs::<6>(1)[0], 9, &continuous);
    let panda = urdf("panda/panda.urdf", "panda_link0", "panda_link8");
    variants_check::<_, 7>("Panda SFC+ff", &panda, &sfcs::<7>(1)[0], 8, &continuous);
    variants_check::<_, 7>(
        "modified DH PD+ff",
        &modified7(),
        &pds(&plan::<7>(modified7(), 1.0, 300.0), 1)[0],
        5,
        &continuous,
    );
}

#[test]
fn plant_variants_on_one_rig_in_lockstep_equal_the_generic_rig_loop() {
    // Every variant on the same rig (every per-sample stage, noise seed 17); the misfit's rig
    // draws another noise stream (seed 18), which its chunk cannot share.
    fn on_rig<const N: usize>(
        delay: f64,
        from: PositionSource,
        period: f64,
    ) -> impl Fn(SerialChain<N>, SerialChain<N>, Vector<N>, bool) -> SimPlan<SerialChain<N>, N>
    {
        move |plant, nominal, lim, misfit| {
            let mut rig = full_rig::<N>(delay, from);
            rig.noise_seed += misfit as u64;
            chain_rig_plan((plant, nominal), 1.0, lim, period, rig)
        }
    }
    let puma = puma();
    let rig6 = on_rig::<6>(2.0, PositionSource::Measured, 5e-3);
    let pd = pds(&plan::<6>(puma.clone(), 1.0, 150.0), 1).remove(0);
    variants_check::<_, 6>("PUMA rig PD+ff", &puma, &pd, 11, &rig6);
    variants_check::<_, 6>("PUMA rig SFC+ff", &puma, &sfcs::<6>(1)[0], 9, &rig6);
    let rig7 = on_rig::<7>(0.0, PositionSource::True, 2.5e-3);
    let law = &sfcs::<7>(1)[0];
    variants_check::<_, 7>("modified DH rig SFC+ff", &modified7(), law, 6, &rig7);
}

#[test]
fn lane_dynamics_equal_scalar_forward_dynamics() {
    kernel::<6>(puma(), 1);
    kernel::<7>(urdf("panda/panda.urdf", "panda_link0", "panda_link8"), 2);
    kernel::<6>(urdf("ur5/ur5_robot.urdf", "base_link", "wrist_3_link"), 3);
    kernel::<7>(modified7(), 4);
}
