//! 2-DOF plant variants (docs/rig.md §9.6: the paper arm with other masses, inertias and
//! friction, one law) run in the 2-DOF lockstep, one variant per lane, through
//! `metrics_over_plans`, bitwise equal to each variant's own scalar simulation: continuous
//! and on a rig with noise and a delay, PD+ff and SFC+ff, every chunk remainder, every
//! instruction set; a variant whose loop differs (another torque limit, another noise seed)
//! sends its chunk back to one plan at a time.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot::{ExpSine, TwoLinkArm, TwoLinkParams, Vector};
use sim::batch::{metrics_over_plans, plans_in_lockstep, LockstepLaw, Simd};
use sim::testing::{assert_same, paper_pd, paper_rig, paper_sfc};
use sim::{ControllerMode, Rig, SimConfig, SimPlan};

/// The paper arm with masses, inertias, viscous and Coulomb friction drawn within +-10 %
/// and x0.5 to x2.5 (the ranges of fixtures/paper-rig/tuning-robust.json).
fn variant(rng: &mut ChaCha8Rng) -> TwoLinkParams {
    let mut p = TwoLinkParams::paper();
    let mut r = |x: &mut f64, lo: f64, hi: f64| *x *= 1.0 + rng.gen_range(lo..hi);
    r(&mut p.m1, -0.1, 0.1);
    r(&mut p.m2, -0.1, 0.1);
    r(&mut p.i1, -0.1, 0.1);
    r(&mut p.i2, -0.1, 0.1);
    r(&mut p.fv[0], -0.1, 0.1);
    r(&mut p.fv[1], -0.1, 0.1);
    r(&mut p.fc[0], -0.5, 1.5);
    r(&mut p.fc[1], -0.5, 1.5);
    p
}

/// A plan of the paper's trajectory and protocol on the plant `p` (the nominal arm for the
/// feedforward), with the torque limits `lim` (N m) and, if given, the rig (controller
/// sampled every step).
fn plan(p: TwoLinkParams, lim: [f64; 2], rig: Option<Rig<2>>) -> SimPlan<TwoLinkArm, 2> {
    let mut cfg = SimConfig::paper();
    cfg.torque_limits = Vector::<2>::new(lim[0], lim[1]);
    if rig.is_some() {
        cfg.mode = ControllerMode::Sampled { period: cfg.step };
    }
    let plan = SimPlan::new(
        TwoLinkArm::new(p),
        Box::new(TwoLinkArm::new(TwoLinkParams::paper())),
        Box::new(ExpSine::paper()),
        cfg,
    )
    .unwrap();
    match rig {
        Some(r) => plan.with_rig(r).unwrap(),
        None => plan,
    }
}

/// A rig with seeded noise and a delay of one sample on top of the paper rig's encoders.
fn noisy_rig(seed: u64) -> Rig<2> {
    let mut rig = paper_rig();
    rig.delay_samples = 1.0;
    rig.noise_seed = seed;
    for j in &mut rig.joints {
        j.noise_std_rad = 2e-5;
    }
    rig
}

/// `n` variants of `law` (with `rig`): lockstep counts and bits against the scalar loop for
/// every instruction set, then again with variant 9 on another loop (without a rig, a
/// torque limit 1 % lower; with one, the rig `other`).
fn check<L: LockstepLaw<2>>(what: &str, law: &L, n: usize, rig: Option<Rig<2>>, other: Rig<2>) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let lim = SimConfig::<2>::paper().torque_limits;
    let lim = [lim[0], lim[1]];
    let params: Vec<TwoLinkParams> = (0..n).map(|_| variant(&mut rng)).collect();
    let mut plans: Vec<SimPlan<TwoLinkArm, 2>> = params
        .iter()
        .map(|p| plan(p.clone(), lim, rig.clone()))
        .collect();
    // The variants differ: the arm is not one arm splatted across the lanes.
    let scalar = |plans: &[SimPlan<TwoLinkArm, 2>]| -> Vec<_> {
        plans.iter().map(|p| p.metrics(law)).collect()
    };
    let want = scalar(&plans);
    assert!(want.iter().all(|r| r.is_ok()), "{what}: {want:?}");
    let rms = |i: usize| want[i].as_ref().unwrap().joints[1].rms_error_deg;
    assert!((1..n).all(|i| rms(i) != rms(0)), "{what}: variants alike");
    // Chunks of 8 lanes (one AVX-512 group or two AVX2 groups); a chunk of one runs alone.
    let expected = |misfit: Option<usize>| {
        (0..n)
            .step_by(8)
            .map(|a| a..(a + 8).min(n))
            .filter(|c| c.len() > 1 && !misfit.is_some_and(|m| c.contains(&m)))
            .map(|c| c.len())
            .sum::<usize>()
    };
    for round in 0..2 {
        let misfit = (round == 1).then_some(9);
        let refs: Vec<&SimPlan<TwoLinkArm, 2>> = plans.iter().collect();
        let want = scalar(&plans);
        assert_eq!(plans_in_lockstep(&refs, Simd::Portable), 0, "{what}");
        for s in [Simd::Portable, Simd::Avx2, Simd::Avx512] {
            if s != Simd::Portable && s <= Simd::detected() {
                assert_eq!(
                    plans_in_lockstep(&refs, s),
                    expected(misfit),
                    "{what} {s:?} misfit {misfit:?}"
                );
            }
            assert_same(
                &metrics_over_plans(&refs, law, s),
                &want,
                &format!("{what} {s:?} misfit {misfit:?}"),
            );
        }
        // Variant 9 on another loop: a torque limit 1 % lower without a rig, another
        // noise seed with one.
        let mut l9 = lim;
        if rig.is_none() {
            l9[1] *= 0.99;
        }
        let r9 = rig.as_ref().map(|_| other.clone());
        plans[9] = plan(params[9].clone(), l9, r9);
    }
}

#[test]
fn two_link_plant_variants_run_in_lockstep_bitwise_equal_to_their_own_simulations() {
    let other = noisy_rig(43);
    // 10: a chunk of 8 and one of 2; 11: of 8 and 3; 17: two of 8 and one plan alone.
    for n in [10, 11, 17] {
        check(&format!("PD n={n}"), &paper_pd(), n, None, other.clone());
        check(&format!("SFC n={n}"), &paper_sfc(), n, None, other.clone());
        let rig = Some(noisy_rig(42));
        check(
            &format!("PD rig n={n}"),
            &paper_pd(),
            n,
            rig.clone(),
            other.clone(),
        );
        check(
            &format!("SFC rig n={n}"),
            &paper_sfc(),
            n,
            rig,
            other.clone(),
        );
    }
}
