//! Support shared by the tuning crate's integration tests (`mod support;`).
#![allow(dead_code)]

use ga::Problem;
use rand::Rng;
use robot::RobotModel;
use sfc_docs::LoadedScenario;
use sfc_tuning::{ControllerKind, LoadedTuning, Overrides, TuneRun};
use sim::SimPlan;

/// For both controller kinds of `tuning` on `scenario` (whose plan must have a lockstep
/// simulator on this machine, `sim::batch::PlanBatch::is_lockstep`): the problem batches in
/// lockstep (at least 8 lanes), and the costs of `n` random genomes evaluated in batches of 8
/// are bitwise those of one simulation per genome.
pub fn assert_lockstep_costs_are_single_costs(
    scenario: &LoadedScenario,
    tuning: &LoadedTuning,
    n: usize,
    rng: &mut impl Rng,
) {
    for kind in [ControllerKind::Sfc, ControllerKind::Pd] {
        let run = TuneRun::new(scenario, tuning, kind, &Overrides::default()).unwrap();
        sfc_docs::with_plan!(&scenario.plan, |p| lockstep_equals_single(
            &run, p, kind, n, rng
        ));
    }
}

fn lockstep_equals_single<P: RobotModel<N> + 'static, const N: usize>(
    run: &TuneRun,
    plan: &SimPlan<P, N>,
    kind: ControllerKind,
    n: usize,
    rng: &mut impl Rng,
) {
    {
        let problem = run.problem(plan);
        assert!(
            problem.batch_size() >= 8,
            "{kind:?}: {}",
            problem.batch_size()
        );
        let b = run.encoding().bounds();
        let genomes: Vec<Vec<f64>> = (0..n)
            .map(|_| {
                b.lo()
                    .iter()
                    .zip(b.hi())
                    .map(|(l, h)| l + (h - l) * rng.gen::<f64>())
                    .collect()
            })
            .collect();
        let mut batched = vec![0.0; genomes.len()];
        for (g, c) in genomes.chunks(8).zip(batched.chunks_mut(8)) {
            problem.cost_batch(g, c);
        }
        for (g, c) in genomes.iter().zip(&batched) {
            assert_eq!(problem.cost(g).to_bits(), c.to_bits(), "{kind:?}");
        }
    }
}

/// The error text of a tuning document that must not load.
#[allow(dead_code)]
pub fn parse_err(text: &str) -> String {
    match sfc_tuning::LoadedTuning::parse(text, "t.json") {
        Ok(_) => panic!("accepted an invalid document"),
        Err(e) => e.to_string(),
    }
}
