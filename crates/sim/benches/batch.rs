//! Criterion bench: paper simulations (DP5, 2.5 ms, Coulomb friction, SFC+ff) per candidate,
//! scalar `SimPlan::metrics` vs the lockstep `BatchPlan` with K = 2, 4 and 8 lanes (the best
//! SIMD the processor has: AVX-512 for 8 lanes, AVX2 for 4), AVX2 for 8 lanes (two groups
//! of four) and without SIMD (each candidate on its own, as on a processor without AVX2).
//! The paper rig (fixtures/paper-rig/scenario.json: sampled 2.5 ms, encoders, filtered
//! differences, joint-1 Coulomb 17.925 N m) likewise: `batch/rig_scalar` is one scalar rig
//! simulation, `batch/rig_*_x8` eight in lockstep at each instruction set, and
//! `batch/rig_variant_*` a robust variant (noise, a delay of one sample, amplifier gains
//! 0.93 and 1.07).
//! Each `_x8` iteration simulates 8 candidates; divide the time by 8 for one simulation.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sim::batch::{BatchPlan, Simd};
use sim::SfcFf;

use sim::testing;

const N: usize = 8;

fn batch(c: &mut Criterion) {
    let plan = testing::paper_plan(true);
    let bp = BatchPlan::new(&plan);
    let base = testing::paper_sfc();
    let cands: Vec<SfcFf<2>> = (0..N).map(|_| base.clone()).collect();
    let cs: Vec<&SfcFf<2>> = cands.iter().collect();
    c.bench_function("batch/scalar_x8", |b| {
        b.iter(|| {
            black_box(
                cs.iter()
                    .map(|c| plan.metrics(black_box(*c)))
                    .collect::<Vec<_>>(),
            )
        })
    });
    c.bench_function("batch/k2_x8", |b| {
        b.iter(|| black_box(bp.metrics_lanes::<2, _>(black_box(&cs))))
    });
    c.bench_function("batch/k4_x8", |b| {
        b.iter(|| black_box(bp.metrics_lanes::<4, _>(black_box(&cs))))
    });
    c.bench_function("batch/k8_x8", |b| {
        b.iter(|| black_box(bp.metrics_lanes::<8, _>(black_box(&cs))))
    });
    let avx2 = BatchPlan::new(&plan).with_simd(sim::batch::Simd::Avx2);
    c.bench_function("batch/k8_x8_avx2", |b| {
        b.iter(|| black_box(avx2.metrics_lanes::<8, _>(black_box(&cs))))
    });
    let portable = BatchPlan::new(&plan).portable();
    c.bench_function("batch/x8_no_simd", |b| {
        b.iter(|| black_box(portable.metrics_lanes::<4, _>(black_box(&cs))))
    });
    c.bench_function("batch/batch_plan_new", |b| {
        b.iter(|| black_box(BatchPlan::new(black_box(&plan)).is_lockstep()))
    });
}

fn rig(c: &mut Criterion) {
    let base = testing::paper_sfc();
    let cands: Vec<SfcFf<2>> = (0..N).map(|_| base.clone()).collect();
    let cs: Vec<&SfcFf<2>> = cands.iter().collect();
    let plan = testing::rig_plan(2.5e-3, testing::paper_rig());
    c.bench_function("batch/rig_scalar", |b| {
        b.iter(|| black_box(plan.metrics(black_box(&base))))
    });
    for (name, isa, k8) in [
        ("batch/rig_k8_x8_avx512", Simd::Avx512, true),
        ("batch/rig_k8_x8_avx2", Simd::Avx2, true),
        ("batch/rig_x8_no_simd", Simd::Portable, true),
    ] {
        if isa > Simd::detected() {
            continue;
        }
        let bp = BatchPlan::new(&plan).with_simd(isa);
        assert!(bp.is_lockstep());
        c.bench_function(name, |b| {
            b.iter(|| {
                if k8 {
                    black_box(bp.metrics_lanes::<8, _>(black_box(&cs)))
                } else {
                    black_box(bp.metrics_lanes::<4, _>(black_box(&cs)))
                }
            })
        });
    }
    let mut variant = testing::paper_rig();
    variant.delay_samples = 1.0;
    variant.noise_seed = 7;
    for (j, gain) in variant.joints.iter_mut().zip([0.93, 1.07]) {
        j.amplifier_gain = gain;
        j.noise_std_rad = 2e-5;
    }
    let plan = testing::rig_plan(2.5e-3, variant);
    c.bench_function("batch/rig_variant_scalar", |b| {
        b.iter(|| black_box(plan.metrics(black_box(&base))))
    });
    let bp = BatchPlan::new(&plan);
    c.bench_function("batch/rig_variant_k8_x8", |b| {
        b.iter(|| black_box(bp.metrics_lanes::<8, _>(black_box(&cs))))
    });
}

criterion_group!(benches, batch, rig);
criterion_main!(benches);
