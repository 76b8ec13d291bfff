//! Tests of the ask/tell generation step driven by hand: the initial population against
//! independent draws of the seeded RNG, statistics, elitism and counters against values
//! worked out in the test, the protocol's refusals, and that hand driving, remote driving
//! (through JSON, as another process would) and the executor give the same run, whatever
//! the problem type.

use ga::{
    Bounds, Executor, GaError, GaSettings, GaState, GaStep, Problem, Termination, TerminationReason,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Shifted sphere: minimum 0 at (0.3, -0.2, 0.7).
fn sphere(g: &[f64]) -> f64 {
    const C: [f64; 3] = [0.3, -0.2, 0.7];
    g.iter().zip(C).map(|(x, c)| (x - c) * (x - c)).sum()
}

fn cube(dim: usize) -> Bounds {
    Bounds::new(vec![-1.0; dim], vec![1.0; dim]).unwrap()
}

fn settings(population: usize, elitism: usize) -> GaSettings {
    GaSettings {
        population,
        elitism,
        seed: 7,
        ..GaSettings::default()
    }
}

/// Drives `step` by hand for `gens` generations with costs from `f`.
fn drive(mut step: GaStep, gens: u64, f: impl Fn(&[f64]) -> f64) -> GaState {
    let costs: Vec<f64> = step.ask_initial().iter().map(|g| f(g)).collect();
    let mut state = step.tell_initial(&costs).unwrap();
    for _ in 0..gens {
        let costs: Vec<f64> = step.ask(&state).unwrap().iter().map(|g| f(g)).collect();
        step.tell(&mut state, &costs).unwrap();
    }
    state
}

#[test]
fn the_initial_population_is_uniform_draws_of_the_seeded_rng() {
    let bounds = Bounds::new(vec![-2.0, 0.0, 10.0], vec![2.0, 0.5, 11.0]).unwrap();
    let mut step = GaStep::new(bounds, settings(5, 1)).unwrap();
    let got = step.ask_initial().to_vec();
    // Gene after gene, genome after genome: lo + (hi - lo) u, u from ChaCha8 seeded with 7.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (lo, hi) = ([-2.0, 0.0, 10.0], [2.0, 0.5, 11.0]);
    assert_eq!(got.len(), 5);
    for g in &got {
        for i in 0..3 {
            let want = lo[i] + (hi[i] - lo[i]) * rng.gen::<f64>();
            assert_eq!(g[i], want);
        }
    }
    // Asking again restarts from the seed: the same genomes.
    assert_eq!(step.ask_initial(), &got[..]);
}

#[test]
fn tell_initial_records_costs_best_and_statistics() {
    let mut step = GaStep::new(cube(2), settings(4, 1)).unwrap();
    let genomes = step.ask_initial().to_vec();
    let s = step.tell_initial(&[3.0, 1.0, 4.0, 2.0]).unwrap();
    assert_eq!(s.generation, 0);
    assert_eq!(s.evaluations, 4);
    assert_eq!(s.population, genomes);
    assert_eq!(s.costs, vec![3.0, 1.0, 4.0, 2.0]);
    assert_eq!((s.best_cost, &s.best_genome), (1.0, &genomes[1]));
    // best 1, mean 10 / 4, median (2 + 3) / 2.
    let h = &s.history[0];
    assert_eq!(
        (h.best, h.mean, h.median, h.evaluations),
        (1.0, 2.5, 2.5, 4)
    );
}

#[test]
fn ask_hands_out_the_non_elites_and_leaves_the_state_alone() {
    let mut step = GaStep::new(cube(3), settings(6, 2)).unwrap();
    let costs: Vec<f64> = step.ask_initial().iter().map(|g| sphere(g)).collect();
    let state = step.tell_initial(&costs).unwrap();
    let before = state.clone();
    let batch = step.ask(&state).unwrap().to_vec();
    assert_eq!(batch.len(), 4);
    assert_eq!(step.batch_len(), 4);
    assert_eq!(state, before, "ask changed the state");
    // Asking again before telling gives the same genomes (it breeds from the state's RNG).
    assert_eq!(step.ask(&state).unwrap(), &batch[..]);
    for g in &batch {
        assert!(step.bounds().contains(g), "{g:?} outside the bounds");
    }
}

#[test]
fn tell_keeps_the_elites_and_counts() {
    let mut step = GaStep::new(cube(3), settings(6, 2)).unwrap();
    let init = [5.0, 0.5, 4.0, 0.25, 3.0, 2.0];
    step.ask_initial();
    let mut s = step.tell_initial(&init).unwrap();
    let old = s.population.clone();

    // Children worse than everyone: the two elites (costs 0.25 at index 3, 0.5 at index 1)
    // lead the new population, nothing improves.
    let batch = step.ask(&s).unwrap().to_vec();
    step.tell(&mut s, &[9.0, 8.0, 7.0, 6.0]).unwrap();
    assert_eq!(s.population[0], old[3]);
    assert_eq!(s.population[1], old[1]);
    assert_eq!(&s.population[2..], &batch[..]);
    assert_eq!(s.costs, vec![0.25, 0.5, 9.0, 8.0, 7.0, 6.0]);
    assert_eq!((s.generation, s.evaluations, s.stall), (1, 10, 1));
    assert_eq!((s.best_cost, &s.best_genome), (0.25, &old[3]));
    // mean (0.25 + 0.5 + 30) / 6, median (6 + 7) / 2.
    let h = &s.history[1];
    assert_eq!((h.best, h.mean, h.median), (0.25, 30.75 / 6.0, 6.5));

    // A child better than the best: it becomes the best, the stall counter resets.
    let batch = step.ask(&s).unwrap().to_vec();
    step.tell(&mut s, &[1.0, 0.125, 1.0, 1.0]).unwrap();
    assert_eq!((s.best_cost, &s.best_genome), (0.125, &batch[1]));
    assert_eq!((s.generation, s.evaluations, s.stall), (2, 14, 0));
    assert_eq!(s.history.len(), 3);
}

#[test]
fn non_finite_costs_become_max() {
    let mut step = GaStep::new(cube(1), settings(4, 1)).unwrap();
    step.ask_initial();
    let mut s = step
        .tell_initial(&[f64::NAN, 1.0, f64::INFINITY, 2.0])
        .unwrap();
    assert_eq!(s.costs, vec![f64::MAX, 1.0, f64::MAX, 2.0]);
    step.ask(&s).unwrap();
    step.tell(&mut s, &[f64::NEG_INFINITY, 0.5, f64::NAN])
        .unwrap();
    assert_eq!(s.costs, vec![1.0, f64::MAX, 0.5, f64::MAX]);
    assert_eq!(s.best_cost, 0.5);
}

#[test]
fn tells_out_of_step_are_refused_without_change() {
    let mut step = GaStep::new(cube(2), settings(4, 1)).unwrap();
    // Nothing asked yet.
    assert!(matches!(
        step.tell_initial(&[1.0; 4]),
        Err(GaError::AskTell(_))
    ));
    step.ask_initial();
    // The wrong number of costs.
    let err = step.tell_initial(&[1.0; 3]).unwrap_err();
    assert!(err.to_string().contains("3 costs"), "{err}");
    let mut s = step.tell_initial(&[4.0, 3.0, 2.0, 1.0]).unwrap();
    let kept = s.clone();
    // A tell without an ask, an initial tell now, a second tell after the answered ask,
    // a tell with too few costs: all refused, the state untouched.
    assert!(matches!(
        step.tell(&mut s, &[1.0; 3]),
        Err(GaError::AskTell(_))
    ));
    step.ask(&s).unwrap();
    assert!(matches!(
        step.tell_initial(&[1.0; 4]),
        Err(GaError::AskTell(_))
    ));
    assert!(matches!(
        step.tell(&mut s, &[1.0; 2]),
        Err(GaError::AskTell(_))
    ));
    assert_eq!(s, kept);
    step.tell(&mut s, &[1.0; 3]).unwrap();
    let after = s.clone();
    assert!(matches!(
        step.tell(&mut s, &[1.0; 3]),
        Err(GaError::AskTell(_))
    ));
    assert_eq!(s, after);
    // A tell on a state of another generation than the one asked from.
    step.ask(&kept).unwrap();
    let err = step.tell(&mut s, &[1.0; 3]).unwrap_err();
    assert!(err.to_string().contains("after 0 generations"), "{err}");
    // A state of another shape is refused by ask, not a panic.
    let mut other = GaStep::new(cube(3), settings(4, 1)).unwrap();
    assert!(matches!(other.ask(&s), Err(GaError::StateMismatch(_))));
    let mut bigger = GaStep::new(cube(2), settings(6, 1)).unwrap();
    assert!(matches!(bigger.ask(&s), Err(GaError::StateMismatch(_))));
}

#[test]
fn hand_driving_gives_the_executor_s_run() {
    let bounds = cube(3);
    let by_hand = drive(
        GaStep::new(bounds.clone(), settings(20, 2)).unwrap(),
        40,
        sphere,
    );
    let out = Executor::new(
        &sphere,
        bounds,
        settings(20, 2),
        Termination::generations(40),
    )
    .unwrap()
    .run(None)
    .unwrap();
    assert_eq!(out.reason, TerminationReason::MaxGenerations);
    assert_eq!(
        serde_json::to_string(&by_hand).unwrap(),
        serde_json::to_string(&out.state).unwrap()
    );
    assert_eq!(by_hand.evaluations, 20 + 40 * 18);
}

#[test]
fn the_step_does_not_depend_on_who_computes_the_costs() {
    // The same run from four drivers: the executor with a closure, the executor with a
    // batching problem struct behind `dyn Problem`, the hand driver, and a "remote" driver
    // that ships genomes and costs as JSON text and keeps the state only as a JSON
    // checkpoint between ask and tell (as another process would).
    struct Batched;
    impl Problem for Batched {
        fn cost(&self, g: &[f64]) -> f64 {
            sphere(g)
        }
        fn batch_size(&self) -> usize {
            5
        }
    }
    let bounds = cube(3);
    let closure = Executor::new(
        &sphere,
        bounds.clone(),
        settings(11, 1),
        Termination::generations(25),
    )
    .unwrap()
    .run(None)
    .unwrap()
    .state;
    let dyn_problem: &dyn Problem = &Batched;
    let step = GaStep::new(bounds.clone(), settings(11, 1)).unwrap();
    let batched = Executor::from_step(dyn_problem, step, Termination::generations(25))
        .run(None)
        .unwrap()
        .state;
    let by_hand = drive(
        GaStep::new(bounds.clone(), settings(11, 1)).unwrap(),
        25,
        sphere,
    );

    let remote = |genomes: &[Vec<f64>]| -> Vec<f64> {
        let sent = serde_json::to_string(genomes).unwrap();
        let got: Vec<Vec<f64>> = serde_json::from_str(&sent).unwrap();
        let costs: Vec<f64> = got.iter().map(|g| sphere(g)).collect();
        serde_json::from_str(&serde_json::to_string(&costs).unwrap()).unwrap()
    };
    let mut step = GaStep::new(bounds, settings(11, 1)).unwrap();
    let costs = remote(step.ask_initial());
    let mut checkpoint = serde_json::to_string(&step.tell_initial(&costs).unwrap()).unwrap();
    for _ in 0..25 {
        let asked: GaState = serde_json::from_str(&checkpoint).unwrap();
        let costs = remote(step.ask(&asked).unwrap());
        // Tell a fresh copy read back from the checkpoint, as after a restart.
        let mut state: GaState = serde_json::from_str(&checkpoint).unwrap();
        step.tell(&mut state, &costs).unwrap();
        checkpoint = serde_json::to_string(&state).unwrap();
    }
    let remote_state: GaState = serde_json::from_str(&checkpoint).unwrap();

    assert_eq!(closure, batched);
    assert_eq!(closure, by_hand);
    assert_eq!(
        serde_json::to_string(&closure).unwrap(),
        serde_json::to_string(&remote_state).unwrap()
    );
}

#[test]
fn hand_driven_sphere_converges_to_its_known_minimum() {
    // Independent of the GA's internals: the best cost is the smallest cost ever told, it
    // is the sphere of the best genome, and it lies near the known minimum.
    let mut step = GaStep::new(cube(3), settings(30, 2)).unwrap();
    let costs: Vec<f64> = step.ask_initial().iter().map(|g| sphere(g)).collect();
    let mut lowest = costs.iter().copied().fold(f64::INFINITY, f64::min);
    let mut s = step.tell_initial(&costs).unwrap();
    for _ in 0..120 {
        let costs: Vec<f64> = step.ask(&s).unwrap().iter().map(|g| sphere(g)).collect();
        lowest = costs.iter().copied().fold(lowest, f64::min);
        step.tell(&mut s, &costs).unwrap();
        assert_eq!(s.best_cost, lowest);
    }
    assert_eq!(sphere(&s.best_genome), s.best_cost);
    assert!(s.best_cost < 1e-4, "best {}", s.best_cost);
    for (x, c) in s.best_genome.iter().zip([0.3, -0.2, 0.7]) {
        assert!((x - c).abs() < 0.01, "{:?}", s.best_genome);
    }
}
