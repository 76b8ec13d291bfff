//! Criterion bench: paper simulations (DP5, 2.5 ms, Coulomb friction, SFC+ff) per candidate,
//! scalar `SimPlan::metrics` vs the lockstep `BatchPlan` with K = 2, 4 and 8 lanes (the best
//! SIMD the processor has: AVX-512 for 8 lanes, AVX2 for 4), AVX2 for 8 lanes (two groups
//! of four) and the portable K = 4 loop.
//! Each iteration simulates 8 candidates; divide the time by 8 for one simulation.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sim::batch::BatchPlan;
use sim::SfcFf;

#[allow(dead_code)] // the shared setup also offers PD+ff
mod common;

const N: usize = 8;

fn batch(c: &mut Criterion) {
    let plan = common::paper_plan(true);
    let bp = BatchPlan::new(&plan);
    let base = common::paper_sfc();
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
    c.bench_function("batch/k4_x8_portable", |b| {
        b.iter(|| black_box(portable.metrics_lanes::<4, _>(black_box(&cs))))
    });
    c.bench_function("batch/batch_plan_new", |b| {
        b.iter(|| black_box(BatchPlan::new(black_box(&plan)).is_lockstep()))
    });
}

criterion_group!(benches, batch);
criterion_main!(benches);
