//! Criterion benchmark: one GA generation of the SFC+ff tuning problem on the paper scenario
//! (population 64, elitism 2: 62 closed-loop simulations of 10 s, DP5 at 2.5 ms, Coulomb
//! friction) on 1 and 2 threads. Throughput is reported in simulations per second; with one
//! thread that is simulations/s/core, and parallel efficiency = (t_1 / t_2) / 2.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use ga::{Executor, Problem, Termination};
use sfc_tuning::{ControllerKind, LoadedTuning, Overrides, TuneRun};
use std::time::Duration;

fn generation(c: &mut Criterion) {
    let scenario = sfc_docs::load_scenario(None).expect("embedded scenario");
    let tuning = LoadedTuning::default_doc();
    let overrides = Overrides {
        population: Some(64),
        ..Overrides::default()
    };
    let run = TuneRun::new(&scenario, &tuning, ControllerKind::Sfc, &overrides).unwrap();
    // The paper's arm: the problem's batches run in the lockstep SIMD simulator.
    let problem = run.problem(scenario.plan.two_link().unwrap());
    let bounds = run.encoding().bounds().clone();
    // Generation 0 (the initial population), evaluated once outside the measurement.
    let initial = Executor::new(
        &problem,
        bounds.clone(),
        run.settings().clone(),
        Termination::generations(0),
    )
    .unwrap()
    .run(None)
    .unwrap()
    .state;
    let per_gen = (run.settings().population - run.settings().elitism) as u64;

    let mut g = c.benchmark_group("ga_generation_sfc_pop64");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(8))
        .throughput(Throughput::Elements(per_gen));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_with_input(BenchmarkId::new("threads", threads), &threads, |b, _| {
            b.iter(|| {
                Executor::new(
                    &problem,
                    bounds.clone(),
                    run.settings().clone(),
                    Termination::generations(1),
                )
                .unwrap()
                .with_pool(&pool)
                .run(Some(initial.clone()))
                .unwrap()
                .state
                .best_cost
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("fitness_evaluation_sfc");
    g.sample_size(20).throughput(Throughput::Elements(1));
    let genome = initial.best_genome.clone();
    g.bench_function("one_simulation", |b| b.iter(|| problem.cost(&genome)));
    g.finish();
}

criterion_group!(benches, generation);
criterion_main!(benches);
