//! Criterion bench: one DP5 step of the paper's closed loop (six stages: errors, feedback,
//! precomputed feedforward, saturation, forward dynamics), SFC+ff and PD+ff.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use robot::Vector;
use sim::State;

use sim::testing;

fn sim_step(c: &mut Criterion) {
    let plan = testing::paper_plan(true);
    let sfc = testing::paper_sfc();
    let pd = testing::paper_pd();
    let y = State {
        q: Vector::<2>::new(1.2, 0.9),
        v: Vector::<2>::new(0.3, -0.5),
    };
    c.bench_function("sim_step/sfc_ff", |b| {
        b.iter(|| {
            black_box(
                plan.step_from(black_box(&sfc), 1000, black_box(&y))
                    .unwrap(),
            )
        })
    });
    c.bench_function("sim_step/pd_ff", |b| {
        b.iter(|| black_box(plan.step_from(black_box(&pd), 1000, black_box(&y)).unwrap()))
    });
}

criterion_group!(benches, sim_step);
criterion_main!(benches);
