//! The lockstep batch with a rig (docs/rig.md §9.3) equals the scalar `SimPlan::metrics`
//! (the 2-DOF rig fast path) per candidate, bitwise: paper-rig-like rigs with noise, a
//! delay, amplifier gains != 1, a D/A converter and a lag; both position sources; controller
//! periods of one and two steps; SFC+ff, PD+ff and per-lane laws; diverging lanes; every
//! instruction set the processor has, 2, 4 and 8 lanes, every chunk remainder.

use robot::TwoLinkArm;
use sim::batch::{BatchPlan, Simd};
use sim::rig::{Friction, PositionSource, VelocityEstimator};
use sim::testing::{
    assert_same, diverging_mix_metrics, diverging_pd_mix, nan_pd, paper_rig, rig_pd, rig_plan,
    scaled_sfc, Blows,
};
use sim::{Controller, Metrics, PdFf, Rig, SfcFf, SimError, SimPlan};

/// A robust variant of the paper rig: seeded noise, a delay of one sample, amplifier gains
/// 0.93 and 1.07, a 16-bit D/A converter on joint 1, a 1 ms lag on joint 2.
fn busy_rig() -> Rig<2> {
    let mut rig = paper_rig();
    rig.delay_samples = 1.0;
    rig.noise_seed = 42;
    for j in &mut rig.joints {
        j.noise_std_rad = 2e-5;
    }
    rig.joints[0].amplifier_gain = 0.93;
    rig.joints[1].amplifier_gain = 1.07;
    rig.joints[0].dac_bits = Some(16);
    rig.joints[1].lag_time_constant_s = 1e-3;
    rig
}

/// The other branches: true positions for the metrics, an offset, exact velocity on
/// joint 2, lags on both joints, a D/A converter on joint 2.
fn true_source_rig() -> Rig<2> {
    let mut rig = busy_rig();
    rig.metrics_from = PositionSource::True;
    rig.delay_samples = 0.5;
    rig.joints[0].offset_rad = 0.01;
    rig.joints[1].encoder = None;
    rig.joints[1].velocity = VelocityEstimator::Exact {};
    rig.joints[0].lag_time_constant_s = 4e-3;
    rig.joints[1].dac_bits = Some(12);
    rig
}

/// The plans: (period, rig).
fn plans() -> Vec<SimPlan<TwoLinkArm, 2>> {
    vec![
        rig_plan(2.5e-3, paper_rig()),
        rig_plan(2.5e-3, busy_rig()),
        // delay 0.5 samples of two steps: one step.
        rig_plan(5e-3, true_source_rig()),
    ]
}

/// Every lockstep entry point on `cs[..len]` for every length, lane count and instruction
/// set, against `scalar`.
fn check_all<C: sim::batch::LockstepLaw<2> + ?Sized>(
    plan: &SimPlan<TwoLinkArm, 2>,
    cs: &[&C],
    scalar: &[Result<Metrics<2>, SimError>],
) {
    for len in 0..=cs.len() {
        let refs = &cs[..len];
        assert_same(&plan.metrics_batch(refs), &scalar[..len], "metrics_batch");
        for isa in [Simd::Portable, Simd::Avx2, Simd::Avx512] {
            let p = BatchPlan::new(plan).with_simd(isa);
            assert!(p.is_lockstep() && p.simd() <= isa);
            let what = format!("{isa:?}, length {len}");
            assert_same(&p.metrics_lanes::<2, _>(refs), &scalar[..len], &what);
            assert_same(&p.metrics_lanes::<4, _>(refs), &scalar[..len], &what);
            assert_same(&p.metrics_lanes::<8, _>(refs), &scalar[..len], &what);
            assert_same(&p.metrics_batch(refs), &scalar[..len], &what);
        }
    }
}

#[test]
fn rig_batches_equal_scalar_metrics_bitwise() {
    let cands: Vec<SfcFf<2>> = (0..9).map(|i| scaled_sfc(0.6 + 0.07 * i as f64)).collect();
    let refs: Vec<&SfcFf<2>> = cands.iter().collect();
    for plan in plans() {
        let bp = BatchPlan::new(&plan);
        assert!(bp.is_lockstep());
        assert_eq!(bp.simd(), Simd::detected());
        let scalar: Vec<_> = cands.iter().map(|c| plan.metrics(c)).collect();
        for m in &scalar {
            let m = m.as_ref().unwrap();
            assert!(m
                .joints
                .iter()
                .all(|j| j.rms_torque_increment_nm.unwrap() > 0.0));
        }
        // The candidates differ, so lanes cannot be swapped unnoticed.
        assert_ne!(scalar[0], scalar[1]);
        check_all(&plan, &refs, &scalar);
    }
}

#[test]
fn rig_batches_of_pd_laws_with_diverging_lanes() {
    // A NaN gain gives NaN commands: those lanes diverge once the command arrives, the
    // others go on unchanged.
    let laws = diverging_pd_mix(&rig_pd());
    let cs: Vec<&PdFf<2>> = laws.iter().collect();
    let nan = nan_pd();
    for plan in plans() {
        let scalar = diverging_mix_metrics(&plan, &cs);
        check_all(&plan, &cs, &scalar);
        // A chunk whose lanes all diverge ends early.
        let all = [&nan; 8];
        let scalar: Vec<_> = all.iter().map(|c| plan.metrics(*c)).collect();
        check_all(&plan, &all, &scalar);
    }
}

#[test]
fn rig_batches_of_mixed_laws_lane_by_lane() {
    let pd = rig_pd();
    let s = scaled_sfc(1.0);
    let s2 = scaled_sfc(0.8);
    let late = Blows(0.05);
    let cs: Vec<&dyn Controller<2>> = vec![&pd, &s, &late, &s2, &pd, &s];
    for plan in plans() {
        let scalar: Vec<_> = cs.iter().map(|c| plan.metrics(*c)).collect();
        assert!(
            matches!(scalar[2], Err(SimError::Diverged { t, .. }) if t > 0.1),
            "{:?}",
            scalar[2]
        );
        check_all(&plan, &cs, &scalar);
    }
}

#[test]
fn rigs_with_friction_laws_fall_back_to_scalar() {
    let mut rig = busy_rig();
    rig.joints[0].friction = Some(Friction {
        coulomb_positive_nm: 17.0,
        coulomb_negative_nm: 19.0,
        stribeck: None,
        smooth_velocity_rad_s: None,
    });
    let plan = rig_plan(2.5e-3, rig);
    assert!(!BatchPlan::new(&plan).is_lockstep());
    let cands: Vec<SfcFf<2>> = (0..3).map(|i| scaled_sfc(0.8 + 0.1 * i as f64)).collect();
    let refs: Vec<&SfcFf<2>> = cands.iter().collect();
    let scalar: Vec<_> = cands.iter().map(|c| plan.metrics(c)).collect();
    assert_same(&plan.metrics_batch(&refs), &scalar, "fallback");
}
