//! The serial-chain lockstep (`sim::batch::PlanBatch` on chain plans) equals the scalar
//! `SimPlan::metrics` bit for bit, per candidate: the PUMA 560 (standard DH), the Panda and
//! the UR5 (URDF) and a synthetic 7-joint modified-DH chain, PD+ff and SFC+ff, every
//! instruction set the machine has, chunk remainders, a diverging lane; and the K-lane
//! dynamics equal `RobotModel::forward_dynamics` at random states.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot::urdf::chain_from_urdf;
use robot::{ChainParams, DhConvention, LinkParams, RobotModel, SerialChain, Vector};
use sim::batch::{PlanBatch, Simd};
use sim::testing::{chain_params, chain_plan, chain_sfcs as sfcs, geared_link};
use sim::{Metrics, PdFf, SimError, SimPlan};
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

/// The K-lane dynamics against the scalar forward dynamics at random states, including
/// angles beyond the lanes' reduction range and a NaN lane.
fn kernel<const N: usize>(p: ChainParams, seed: u64) {
    let chain = SerialChain::<N>::new(p).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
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
                chain.forward_dynamics(&col(&q), &col(&qd), &col(&tau))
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
                // SAFETY: the token proves AVX-512F and AVX2.
                unsafe { chain.forward_dynamics_avx512(v, &ld(&q), &ld(&qd), &ld(&tau), &mut out) };
                check_lanes(&out.map(|x| x.to_array()), "AVX-512");
            }
            if let Some(v) = lanes::Avx2::new() {
                let mut got = [[0.0; 8]; N];
                for g in 0..2 {
                    let ld = |a: &[[f64; 8]; N]| {
                        std::array::from_fn(|i| v.load(&a[i][4 * g..4 * g + 4].try_into().unwrap()))
                    };
                    let mut out = ld(&tau);
                    // SAFETY: the token proves AVX2.
                    unsafe {
                        chain.forward_dynamics_avx2(v, &ld(&q), &ld(&qd), &ld(&tau), &mut out)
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

#[test]
fn lane_dynamics_equal_scalar_forward_dynamics() {
    kernel::<6>(puma(), 1);
    kernel::<7>(urdf("panda/panda.urdf", "panda_link0", "panda_link8"), 2);
    kernel::<6>(urdf("ur5/ur5_robot.urdf", "base_link", "wrist_3_link"), 3);
    kernel::<7>(modified7(), 4);
}
