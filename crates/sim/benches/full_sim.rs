//! Criterion bench: one full 10 s paper simulation (DP5, 2.5 ms, Coulomb friction), via the
//! streaming `SimPlan::metrics`, for SFC+ff (docs/paper-values.md §6) and PD+ff.

use criterion::{black_box, criterion_group, criterion_main, Criterion};

use sim::testing;

fn full_sim(c: &mut Criterion) {
    let plan = testing::paper_plan(true);
    let sfc = testing::paper_sfc();
    let pd = testing::paper_pd();
    c.bench_function("full_sim/sfc_ff_coulomb", |b| {
        b.iter(|| black_box(plan.metrics(black_box(&sfc)).unwrap()))
    });
    c.bench_function("full_sim/pd_ff_coulomb", |b| {
        b.iter(|| black_box(plan.metrics(black_box(&pd)).unwrap()))
    });
    c.bench_function("full_sim/plan_new", |b| {
        b.iter(|| black_box(testing::paper_plan(true)))
    });
}

criterion_group!(benches, full_sim);
criterion_main!(benches);
