//! The lockstep batch path equals the scalar `SimPlan::metrics` per candidate.

use robot::TwoLinkArm;
use sim::batch::{BatchPlan, Simd, LANES};
use sim::testing::{
    assert_same, diverging_mix_metrics, diverging_pd_mix, nan_pd, paper_pd, scaled_sfc, Blows,
};
use sim::{
    Controller, ControllerMode, IntegratorKind, Metrics, PdFf, SfcFf, SimConfig, SimError, SimPlan,
};

fn plan_with(coulomb: bool, cfg: SimConfig<2>) -> SimPlan<TwoLinkArm, 2> {
    sim::testing::plan_with(coulomb, cfg).unwrap()
}

fn candidates(n: usize) -> Vec<SfcFf<2>> {
    (0..n).map(|i| scaled_sfc(0.6 + 0.07 * i as f64)).collect()
}

fn same(a: &[Result<Metrics<2>, SimError>], b: &[Result<Metrics<2>, SimError>]) {
    assert_same(a, b, "lockstep vs scalar");
}

#[test]
fn sfc_batches_equal_scalar_metrics_for_every_length() {
    let plan = plan_with(true, SimConfig::paper());
    let bp = BatchPlan::new(&plan);
    assert!(bp.is_lockstep());
    let cands = candidates(7);
    let scalar: Vec<_> = cands.iter().map(|c| plan.metrics(c)).collect();
    for len in 0..=cands.len() {
        let refs: Vec<&SfcFf<2>> = cands[..len].iter().collect();
        same(&plan.metrics_batch(&refs), &scalar[..len]);
        same(&plan.metrics_batch::<SfcFf<2>>(&refs), &scalar[..len]);
        same(&bp.metrics_lanes::<2, _>(&refs), &scalar[..len]);
        same(&bp.metrics_lanes::<4, _>(&refs), &scalar[..len]);
        same(&bp.metrics_lanes::<8, _>(&refs), &scalar[..len]);
        // Every instruction set the processor has (AVX2: 8 lanes as two groups of 4).
        for isa in [Simd::Portable, Simd::Avx2, Simd::Avx512] {
            let p = BatchPlan::new(&plan).with_simd(isa);
            assert!(p.simd() <= isa);
            same(&p.metrics_lanes::<4, _>(&refs), &scalar[..len]);
            same(&p.metrics_lanes::<8, _>(&refs), &scalar[..len]);
            same(&p.metrics_batch(&refs), &scalar[..len]);
        }
    }
    // The best loop runs whenever the processor has it.
    assert_eq!(bp.simd(), Simd::detected());
    assert_eq!(Simd::detected() >= Simd::Avx2, lanes::avx2_detected());
    // Deterministic: a second run is identical.
    let refs: Vec<&SfcFf<2>> = cands.iter().collect();
    same(&bp.metrics_batch(&refs), &bp.metrics_batch(&refs));
    assert!((1..=8).contains(&LANES));
}

#[test]
fn mixed_dyn_controllers_and_no_coulomb() {
    let plan = plan_with(false, SimConfig::paper());
    let pd = paper_pd();
    let s = scaled_sfc(1.0);
    let s2 = scaled_sfc(0.8);
    let cs: Vec<&dyn Controller<2>> = vec![&pd, &s, &s2, &pd, &s];
    let scalar: Vec<_> = cs.iter().map(|c| plan.metrics(*c)).collect();
    same(&plan.metrics_batch(&cs), &scalar);
    same(&BatchPlan::new(&plan).metrics_lanes::<4, _>(&cs), &scalar);
}

/// Saturation keeps every finite law bounded, so divergence is a NaN law: here later.
fn unstable() -> Blows {
    Blows(0.01)
}

#[test]
fn diverging_lanes_are_masked_and_the_others_continue() {
    let plan = plan_with(true, SimConfig::paper());
    let good = paper_pd();
    let nan = Blows(0.05);
    let big = unstable();
    let cs: Vec<&dyn Controller<2>> = vec![&good, &nan, &big, &good, &nan, &good, &big, &good];
    let scalar: Vec<_> = cs.iter().map(|c| plan.metrics(*c)).collect();
    assert!(scalar[0].is_ok(), "{:?}", scalar[0]);
    assert!(
        scalar[1].is_err() && scalar[2].is_err(),
        "{:?}",
        &scalar[1..3]
    );
    assert_ne!(scalar[1], scalar[2]);
    let bp = BatchPlan::new(&plan);
    same(&bp.metrics_lanes::<2, _>(&cs), &scalar);
    same(&bp.metrics_lanes::<4, _>(&cs), &scalar);
    // Every lane of a chunk diverging ends the chunk early.
    let all: Vec<&dyn Controller<2>> = vec![&nan, &big, &nan, &big];
    let scalar: Vec<_> = all.iter().map(|c| plan.metrics(*c)).collect();
    same(&bp.metrics_lanes::<4, _>(&all), &scalar);
}

#[test]
fn pd_batches_and_diverging_lanes_in_every_loop() {
    // A NaN gain gives NaN commands, so those lanes diverge at once; the
    // others must go on unchanged, in the AVX2 loop (4 and 8 lanes) and without SIMD.
    let plan = plan_with(true, SimConfig::paper());
    let laws = diverging_pd_mix(&paper_pd());
    let cs: Vec<&PdFf<2>> = laws.iter().collect();
    let scalar = diverging_mix_metrics(&plan, &cs);
    let bp = BatchPlan::new(&plan);
    same(&bp.metrics_lanes::<4, _>(&cs), &scalar);
    same(&bp.metrics_lanes::<8, _>(&cs), &scalar);
    same(&bp.metrics_batch(&cs), &scalar);
    same(
        &BatchPlan::new(&plan).portable().metrics_lanes::<4, _>(&cs),
        &scalar,
    );
    // A chunk whose lanes all diverge ends early.
    let nan = nan_pd();
    let all = [&nan; 8];
    let scalar: Vec<_> = all.iter().map(|c| plan.metrics(*c)).collect();
    same(&bp.metrics_lanes::<4, _>(&all), &scalar);
    same(&bp.metrics_lanes::<8, _>(&all), &scalar);
}

#[test]
fn other_configurations_fall_back_to_scalar() {
    let s = scaled_sfc(1.0);
    let s2 = scaled_sfc(0.9);
    let cs = [&s, &s2, &s];
    let mut rk4 = SimConfig::paper();
    rk4.integrator = IntegratorKind::Rk4;
    rk4.duration = 2.0;
    rk4.steady_state_start = 1.0;
    let mut sampled = SimConfig::paper();
    sampled.mode = ControllerMode::Sampled { period: 5e-3 };
    sampled.duration = 2.0;
    sampled.steady_state_start = 1.0;
    for cfg in [rk4, sampled] {
        let plan = plan_with(true, cfg);
        assert!(!BatchPlan::new(&plan).is_lockstep());
        let scalar: Vec<_> = cs.iter().map(|c| plan.metrics(*c)).collect();
        same(&plan.metrics_batch(&cs), &scalar);
    }
}
