//! GA executor tests on cheap analytic problems: convergence to known optima, determinism
//! across thread counts, byte-identical resume from a checkpoint, refusal of a foreign
//! checkpoint, termination rules and flat memory.

use std::cell::RefCell;
use std::rc::Rc;

mod common;

use common::{cube, pool, rastrigin, rosenbrock, sphere};
use ga::checkpoint::{CheckpointFile, FileCheckpoint};
use ga::operators::{CrossoverConfig, MutationConfig};
use ga::{
    Bounds, CheckpointSink, Executor, GaError, GaSettings, GaState, Observer, ObserverMode,
    Termination, TerminationReason,
};

fn run_in_pool(
    threads: usize,
    f: impl Fn(&[f64]) -> f64 + Sync,
    bounds: Bounds,
    settings: GaSettings,
    gens: u64,
    resume: Option<GaState>,
) -> GaState {
    pool(threads).install(|| {
        Executor::new(&f, bounds, settings, Termination::generations(gens))
            .unwrap()
            .run(resume)
            .unwrap()
            .state
    })
}

#[test]
fn finds_the_sphere_optimum() {
    let s = run_in_pool(
        2,
        sphere,
        cube(5, -5.0, 5.0),
        GaSettings::default(),
        150,
        None,
    );
    assert!(s.best_cost < 1e-3, "best {}", s.best_cost);
    for x in &s.best_genome {
        assert!((x - 0.5).abs() < 0.05, "{:?}", s.best_genome);
    }
    // Elitism: the best cost never increases.
    for w in s.history.windows(2) {
        assert!(w[1].best <= w[0].best);
    }
    assert_eq!(s.evaluations, 48 + 150 * 46);
}

#[test]
fn escapes_rastrigin_local_minima() {
    let settings = GaSettings {
        population: 80,
        ..GaSettings::default()
    };
    let s = run_in_pool(2, rastrigin, cube(3, -5.12, 5.12), settings, 200, None);
    // The nearest local minima (one coordinate at +-1) cost about 1; reaching < 0.05 means
    // the global basin was found.
    assert!(s.best_cost < 0.05, "best {}", s.best_cost);
}

#[test]
fn gaussian_and_blend_operators_also_converge() {
    let settings = GaSettings {
        crossover: CrossoverConfig::Blend { alpha: 0.5 },
        mutation: MutationConfig::Gaussian {
            sigma: 0.05,
            rate: None,
        },
        ..GaSettings::default()
    };
    let s = run_in_pool(1, sphere, cube(4, -5.0, 5.0), settings, 150, None);
    assert!(s.best_cost < 1e-2, "best {}", s.best_cost);
}

#[test]
fn identical_for_any_thread_count() {
    let b = cube(4, -2.0, 2.0);
    let one = run_in_pool(1, rosenbrock, b.clone(), GaSettings::default(), 30, None);
    let two = run_in_pool(2, rosenbrock, b.clone(), GaSettings::default(), 30, None);
    let eight = run_in_pool(8, rosenbrock, b, GaSettings::default(), 30, None);
    let j = |s: &GaState| serde_json::to_string(s).unwrap();
    assert_eq!(j(&one), j(&two));
    assert_eq!(j(&one), j(&eight));
}

#[test]
fn resume_is_byte_identical_to_an_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ck.json");
    let b = cube(3, -2.0, 2.0);
    let full = run_in_pool(2, rosenbrock, b.clone(), GaSettings::default(), 40, None);

    // First leg: 17 generations, checkpoint every 5 (so the file last holds generation 17,
    // written when the run stopped).
    {
        let sink = FileCheckpoint::new(&path, "ros", "d1", CheckpointFile::default());
        let ex = Executor::new(
            &rosenbrock,
            b.clone(),
            GaSettings::default(),
            Termination::generations(17),
        )
        .unwrap()
        .with_checkpoint(5, sink);
        let out = ex.run(None).unwrap();
        assert_eq!(out.reason, TerminationReason::MaxGenerations);
    }
    // Second leg from the file (through JSON bytes, as a real resume would).
    let file = CheckpointFile::load(&path).unwrap();
    let state = file.state_for("ros", "d1", &path).unwrap().unwrap();
    assert_eq!(state.generation, 17);
    let resumed = run_in_pool(1, rosenbrock, b, GaSettings::default(), 40, Some(state));
    assert_eq!(
        serde_json::to_string(&full).unwrap(),
        serde_json::to_string(&resumed).unwrap()
    );

    // A checkpoint of another setup is refused, with a message saying why.
    let err = file.state_for("ros", "other", &path).unwrap_err();
    assert!(matches!(err, GaError::Checkpoint { .. }));
    assert!(err.to_string().contains("different setup"), "{err}");
    // And one of another shape cannot be continued.
    let state = file.state_for("ros", "d1", &path).unwrap().unwrap();
    let err = Executor::new(
        &rosenbrock,
        cube(4, -2.0, 2.0),
        GaSettings::default(),
        Termination::generations(40),
    )
    .unwrap()
    .run(Some(state))
    .unwrap_err();
    assert!(matches!(err, GaError::StateMismatch(_)));
}

#[test]
fn resume_from_an_intermediate_checkpoint() {
    // A checkpoint written mid-run (generation 10 of a 25-generation run, as left by a
    // killed process) continues to the same final state.
    #[derive(Clone)]
    struct Keep(Rc<RefCell<Vec<GaState>>>);
    impl CheckpointSink for Keep {
        fn save(&mut self, s: &GaState) -> Result<(), GaError> {
            self.0.borrow_mut().push(s.clone());
            Ok(())
        }
    }
    let b = cube(3, -2.0, 2.0);
    let kept = Keep(Rc::new(RefCell::new(Vec::new())));
    let full = Executor::new(
        &rosenbrock,
        b.clone(),
        GaSettings::default(),
        Termination::generations(25),
    )
    .unwrap()
    .with_checkpoint(10, kept.clone())
    .run(None)
    .unwrap()
    .state;
    let saved = kept.0.borrow();
    let gens: Vec<u64> = saved.iter().map(|s| s.generation).collect();
    assert_eq!(gens, vec![10, 20, 25]);
    let mid: GaState = serde_json::from_str(&serde_json::to_string(&saved[0]).unwrap()).unwrap();
    let resumed = run_in_pool(2, rosenbrock, b, GaSettings::default(), 25, Some(mid));
    assert_eq!(full, resumed);
}

#[test]
fn stall_and_target_termination() {
    let b = cube(2, -1.0, 1.0);
    // A constant cost never improves: stops after exactly `stall` generations.
    let t = Termination {
        stall_generations: Some(7),
        ..Termination::generations(1000)
    };
    let out = Executor::new(&|_: &[f64]| 1.0, b.clone(), GaSettings::default(), t)
        .unwrap()
        .run(None)
        .unwrap();
    assert_eq!(out.reason, TerminationReason::Stalled);
    assert_eq!(out.state.generation, 7);
    let t = Termination {
        target_cost: Some(1e-2),
        ..Termination::generations(1000)
    };
    let out = Executor::new(&sphere, b, GaSettings::default(), t)
        .unwrap()
        .run(None)
        .unwrap();
    assert_eq!(out.reason, TerminationReason::TargetReached);
    assert!(out.state.best_cost <= 1e-2 && out.state.generation < 1000);
}

#[test]
fn observers_see_init_iterations_and_final() {
    #[derive(Default)]
    struct Log(Rc<RefCell<Vec<String>>>);
    impl Observer for Log {
        fn observe_init(&mut self, s: &GaState, t: &Termination) {
            self.0
                .borrow_mut()
                .push(format!("init {} {}", s.generation, t.max_generations));
        }
        fn observe_iter(&mut self, s: &GaState) {
            self.0.borrow_mut().push(format!("iter {}", s.generation));
        }
        fn observe_final(&mut self, s: &GaState, r: TerminationReason) {
            self.0
                .borrow_mut()
                .push(format!("final {} {r:?}", s.generation));
        }
    }
    let log = Rc::new(RefCell::new(Vec::new()));
    Executor::new(
        &sphere,
        cube(2, -1.0, 1.0),
        GaSettings::default(),
        Termination::generations(9),
    )
    .unwrap()
    .with_observer(Log(log.clone()), ObserverMode::Every(4))
    .run(None)
    .unwrap();
    assert_eq!(
        *log.borrow(),
        vec!["init 0 9", "iter 4", "iter 8", "final 9 MaxGenerations"]
    );
}

#[test]
fn memory_is_flat_over_generations() {
    // The only growing structure is the history: a long run's state has the same population
    // and buffer sizes as a short one, and its serialised size grows only by history rows.
    let b = cube(3, -2.0, 2.0);
    let short = run_in_pool(1, rosenbrock, b.clone(), GaSettings::default(), 10, None);
    let long = run_in_pool(1, rosenbrock, b, GaSettings::default(), 110, None);
    assert_eq!(short.population.len(), long.population.len());
    assert_eq!(long.history.len(), 111);
    let row = serde_json::to_string(&long.history[50]).unwrap().len() + 1;
    let grow = serde_json::to_string(&long).unwrap().len() as f64
        - serde_json::to_string(&short).unwrap().len() as f64;
    assert!(grow < 100.0 * row as f64 * 1.5, "grew {grow} bytes");
}

#[test]
fn nan_costs_are_replaced() {
    let out = Executor::new(
        &|g: &[f64]| if g[0] > 0.0 { f64::NAN } else { g[0] },
        cube(1, -1.0, 1.0),
        GaSettings::default(),
        Termination::generations(5),
    )
    .unwrap()
    .run(None)
    .unwrap();
    assert!(out.state.costs.iter().all(|c| c.is_finite()));
    assert!(out.state.best_cost < -0.5, "{}", out.state.best_cost);
}

#[test]
fn wall_clock_limit_stops_the_run() {
    // A cost that takes 1 ms: a 5 ms budget cannot reach 1000 generations.
    let slow = |g: &[f64]| {
        std::thread::sleep(std::time::Duration::from_millis(1));
        sphere(g)
    };
    let t = Termination {
        wall_clock_s: Some(0.005),
        ..Termination::generations(1000)
    };
    let settings = GaSettings {
        population: 4,
        ..GaSettings::default()
    };
    let out = Executor::new(&slow, cube(2, -1.0, 1.0), settings, t)
        .unwrap()
        .run(None)
        .unwrap();
    assert_eq!(out.reason, TerminationReason::WallClock);
    assert!(out.state.generation < 1000);
}

#[test]
fn batched_evaluation_gives_the_same_run() {
    // A problem that evaluates 3 genomes per call (as a lockstep simulator would) must give
    // the same run as one genome per call.
    struct Batched;
    impl ga::Problem for Batched {
        fn cost(&self, g: &[f64]) -> f64 {
            rosenbrock(g)
        }
        fn batch_size(&self) -> usize {
            3
        }
        fn cost_batch(&self, genomes: &[Vec<f64>], costs: &mut [f64]) {
            assert!(genomes.len() <= 3 && genomes.len() == costs.len());
            for (c, g) in costs.iter_mut().zip(genomes) {
                *c = rosenbrock(g);
            }
        }
    }
    let b = cube(3, -2.0, 2.0);
    let plain = run_in_pool(2, rosenbrock, b.clone(), GaSettings::default(), 12, None);
    let batched = Executor::new(
        &Batched,
        b,
        GaSettings::default(),
        Termination::generations(12),
    )
    .unwrap()
    .run(None)
    .unwrap()
    .state;
    assert_eq!(plain, batched);
}
