//! Tests of the search strategies behind the ask/tell interface (DE rand/1/bin, SHADE,
//! CMA-ES-IPOP) run by the executor: known optima of sphere, Rosenbrock (2-D, 10-D),
//! Rastrigin and Ackley within stated budgets and tolerances, determinism for a seed,
//! byte-identical resume from a checkpoint file, independence of the thread count, the
//! evaluation budget, bounds, and validation errors that name the field.

mod common;

use common::{ackley, cube, pool, rastrigin, rosenbrock, sphere};
use ga::checkpoint::{CheckpointFile, FileCheckpoint};
use ga::{
    build_strategy, Algorithm, Bounds, BudgetPopulation, CmaesSettings, DeSettings, Executor,
    GaError, GaSettings, GaState, Initialisation, JsoSettings, PolishSettings, ShadeSettings,
    StrategyState, Termination, TerminationReason,
};

fn settings(algorithm: Algorithm, population: usize, seed: u64) -> GaSettings {
    GaSettings {
        algorithm,
        population,
        elitism: 1,
        seed,
        ..GaSettings::default()
    }
}

fn budget(evaluations: u64) -> Termination {
    Termination {
        max_evaluations: Some(evaluations),
        ..Termination::generations(1_000_000)
    }
}

fn run(
    threads: usize,
    f: impl Fn(&[f64]) -> f64 + Sync,
    bounds: Bounds,
    s: &GaSettings,
    t: Termination,
    resume: Option<GaState>,
) -> GaState {
    let pool = pool(threads);
    let step = build_strategy(bounds, s).unwrap();
    Executor::from_strategy(&f, step, t)
        .with_pool(&pool)
        .run(resume)
        .unwrap()
        .state
}

/// The state a resumed run starts from: `s` on `f` over `bounds` under `t` with its
/// `max_generations` cut to `stop`, checkpointed every `every` generations to a file and
/// loaded back (the last checkpoint is the stop's).
fn checkpointed(
    f: impl Fn(&[f64]) -> f64 + Sync,
    bounds: &Bounds,
    s: &GaSettings,
    t: Termination,
    stop: u64,
    every: u64,
) -> GaState {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ck.json");
    let sink = FileCheckpoint::new(&path, "run", "d", CheckpointFile::default());
    let step = build_strategy(bounds.clone(), s).unwrap();
    let t = Termination {
        max_generations: stop,
        ..t
    };
    let out = Executor::from_strategy(&f, step, t)
        .with_checkpoint(every, sink)
        .run(None)
        .unwrap();
    assert_eq!(out.state.generation, stop);
    let file = CheckpointFile::load(&path).unwrap();
    let state = file.state_for("run", "d", &path).unwrap().unwrap();
    assert_eq!(state.generation, stop);
    state
}

const ALL: [Algorithm; 3] = [Algorithm::De, Algorithm::Shade, Algorithm::Cmaes];

/// Budgets (evaluations) and tolerances on the best cost, per strategy and problem.
fn check(
    alg: Algorithm,
    name: &str,
    f: fn(&[f64]) -> f64,
    b: Bounds,
    pop: usize,
    evals: u64,
    tol: f64,
) {
    let s = settings(alg, pop, 3);
    let st = run(2, f, b, &s, budget(evals), None);
    assert!(
        st.best_cost < tol,
        "{} on {name}: best {} after {} evaluations (tolerance {tol})",
        alg.name(),
        st.best_cost,
        st.evaluations
    );
    assert!(st.evaluations <= evals);
}

#[test]
fn every_strategy_finds_the_sphere_optimum() {
    // 10-D on [-5, 5]^10: 1e-8 within 20,000 evaluations (CMA-ES needs about 2,000).
    for alg in ALL {
        check(alg, "sphere", sphere, cube(10, -5.0, 5.0), 40, 20_000, 1e-8);
    }
}

#[test]
fn every_strategy_finds_the_rosenbrock_optimum_in_2d() {
    for alg in ALL {
        check(
            alg,
            "rosenbrock-2",
            rosenbrock,
            cube(2, -5.0, 5.0),
            20,
            10_000,
            1e-8,
        );
    }
}

#[test]
fn shade_and_cmaes_find_the_rosenbrock_optimum_in_10d() {
    // The 10-D valley: CMA-ES 1e-8 within 20,000 evaluations, SHADE 1e-4 within 200,000.
    check(
        Algorithm::Cmaes,
        "rosenbrock-10",
        rosenbrock,
        cube(10, -5.0, 5.0),
        40,
        20_000,
        1e-8,
    );
    check(
        Algorithm::Shade,
        "rosenbrock-10",
        rosenbrock,
        cube(10, -5.0, 5.0),
        60,
        200_000,
        1e-4,
    );
}

#[test]
fn de_finds_the_rosenbrock_optimum_in_10d() {
    // rand/1/bin with Storn and Price's NP = 10 D: 1e-8 within 250,000 evaluations (with
    // NP = 30 it stagnates, NP = 60 needs about 850,000).
    check(
        Algorithm::De,
        "rosenbrock-10",
        rosenbrock,
        cube(10, -5.0, 5.0),
        100,
        250_000,
        1e-8,
    );
}

#[test]
fn every_strategy_finds_the_rastrigin_and_ackley_optima() {
    // Rastrigin 5-D on [-5.12, 5.12]^5 (a local minimum costs about 1): below 1e-6 within
    // 100,000 evaluations for DE and SHADE (population 50); CMA-ES-IPOP needs its restarts
    // to reach a population of about 512 (the 7th run, near 160,000 evaluations with this
    // seed), so 300,000. Ackley 10-D on [-32, 32]^10: below 1e-6 within 60,000.
    for alg in ALL {
        let evals = if alg == Algorithm::Cmaes {
            300_000
        } else {
            100_000
        };
        check(
            alg,
            "rastrigin-5",
            rastrigin,
            cube(5, -5.12, 5.12),
            50,
            evals,
            1e-6,
        );
        check(
            alg,
            "ackley-10",
            ackley,
            cube(10, -32.0, 32.0),
            40,
            60_000,
            1e-6,
        );
    }
}

#[test]
fn a_seed_gives_one_run_and_another_seed_another() {
    let j = |s: &GaState| serde_json::to_string(s).unwrap();
    for alg in ALL {
        let b = cube(4, -2.0, 2.0);
        let seeded = |seed| {
            run(
                1,
                rosenbrock,
                b.clone(),
                &settings(alg, 12, seed),
                budget(2_000),
                None,
            )
        };
        let (a, again, other) = (seeded(5), seeded(5), seeded(6));
        assert_eq!(j(&a), j(&again), "{}", alg.name());
        assert_ne!(j(&a), j(&other), "{}", alg.name());
    }
}

#[test]
fn identical_for_any_thread_count() {
    let j = |s: &GaState| serde_json::to_string(s).unwrap();
    for alg in ALL {
        let b = cube(6, -5.12, 5.12);
        let s = settings(alg, 16, 9);
        let one = run(1, rastrigin, b.clone(), &s, budget(3_000), None);
        let two = run(2, rastrigin, b.clone(), &s, budget(3_000), None);
        let eight = run(8, rastrigin, b, &s, budget(3_000), None);
        assert_eq!(j(&one), j(&two), "{}", alg.name());
        assert_eq!(j(&one), j(&eight), "{}", alg.name());
    }
}

#[test]
fn resume_from_a_checkpoint_file_is_byte_identical() {
    // CMA-ES on a 2-D sphere converges (TolFun) and restarts within the run, so the
    // checkpoint carries restart bookkeeping and a grown population.
    for alg in ALL {
        let (b, gens) = (cube(2, -3.0, 3.0), 400);
        let s = settings(alg, 8, 11);
        let full = run(
            2,
            sphere,
            b.clone(),
            &s,
            Termination::generations(gens),
            None,
        );
        let state = checkpointed(sphere, &b, &s, Termination::generations(gens), 170, 50);
        let resumed = run(
            1,
            sphere,
            b,
            &s,
            Termination::generations(gens),
            Some(state),
        );
        assert_eq!(
            serde_json::to_string(&full).unwrap(),
            serde_json::to_string(&resumed).unwrap(),
            "{}",
            alg.name()
        );
        if alg == Algorithm::Cmaes {
            let Some(StrategyState::Cmaes(c)) = &full.strategy else {
                panic!("no CMA-ES state");
            };
            assert!(!c.restarts.is_empty(), "no restart in {gens} generations");
            assert!(c.lambda > 8, "IPOP doubles the population: {}", c.lambda);
            assert!(
                c.restarts.iter().any(|r| r.generation < 170),
                "{:?}",
                c.restarts
            );
        }
    }
}

#[test]
fn a_state_of_another_strategy_or_shape_is_refused() {
    let b = cube(3, -2.0, 2.0);
    let de = run(
        1,
        sphere,
        b.clone(),
        &settings(Algorithm::Shade, 10, 1),
        budget(200),
        None,
    );
    let ga = run(
        1,
        sphere,
        b.clone(),
        &settings(Algorithm::Ga, 10, 1),
        budget(200),
        None,
    );
    for (alg, state) in [
        (Algorithm::Cmaes, de.clone()),
        (Algorithm::Ga, de),
        (Algorithm::Shade, ga),
    ] {
        let step = build_strategy(b.clone(), &settings(alg, 10, 1)).unwrap();
        let e = Executor::from_strategy(&sphere, step, budget(400))
            .run(Some(state))
            .unwrap_err();
        assert!(matches!(e, GaError::StateMismatch(_)), "{e}");
        assert!(e.to_string().contains("strategy"), "{e}");
    }
}

/// Three genes of unequal ranges: [-1, 1] x [0, 0.5] x [10, 11].
fn uneven_box() -> Bounds {
    Bounds::new(vec![-1.0, 0.0, 10.0], vec![1.0, 0.5, 11.0]).unwrap()
}

/// A cost that asserts every genome it is asked for lies within the bounds it holds; its
/// optimum (3, 3, 3) lies outside [`uneven_box`], so the search is pulled onto the bounds.
struct InBounds(Bounds);

impl ga::Problem for InBounds {
    fn cost(&self, g: &[f64]) -> f64 {
        assert!(self.0.contains(g), "{g:?} outside the bounds");
        g.iter().map(|x| (x - 3.0).powi(2)).sum()
    }
}

/// Asserts that `best` is the corner of [`uneven_box`] nearest (3, 3, 3) in its first two
/// genes, (1, 0.5).
fn assert_near_the_corner(best: &[f64]) {
    assert!(
        (best[0] - 1.0).abs() < 1e-3 && (best[1] - 0.5).abs() < 1e-3,
        "{best:?}"
    );
}

#[test]
fn the_evaluation_budget_is_never_exceeded_and_genomes_stay_in_bounds() {
    let b = uneven_box();
    for alg in ALL {
        let step = build_strategy(b.clone(), &settings(alg, 10, 2)).unwrap();
        let out = Executor::from_strategy(&InBounds(b.clone()), step, budget(1_234))
            .run(None)
            .unwrap();
        assert_eq!(
            out.reason,
            TerminationReason::MaxEvaluations,
            "{}",
            alg.name()
        );
        assert!(out.state.evaluations <= 1_234);
        let next = match &out.state.strategy {
            Some(StrategyState::Cmaes(c)) => c.lambda as u64,
            _ => 10,
        };
        assert!(out.state.evaluations + next > 1_234);
        assert_near_the_corner(&out.state.best_genome);
    }
}

#[test]
fn a_budget_below_the_initial_population_is_refused() {
    for alg in [
        Algorithm::Ga,
        Algorithm::De,
        Algorithm::Shade,
        Algorithm::Cmaes,
    ] {
        let step = build_strategy(cube(8, -1.0, 1.0), &settings(alg, 12, 1)).unwrap();
        let e = Executor::from_strategy(&sphere, step, budget(5))
            .run(None)
            .unwrap_err();
        match e {
            GaError::InvalidSettings { field, message } => {
                assert_eq!(field, "max_evaluations");
                assert!(message.contains("initial population"), "{message}");
            }
            other => panic!("{other}"),
        }
    }
}

#[test]
fn cmaes_stops_after_its_last_restart() {
    let s = GaSettings {
        cmaes: Some(CmaesSettings {
            max_restarts: Some(1),
            ..CmaesSettings::default()
        }),
        ..settings(Algorithm::Cmaes, 6, 4)
    };
    let step = build_strategy(cube(2, -1.0, 1.0), &s).unwrap();
    let out = Executor::from_strategy(&sphere, step, Termination::generations(100_000))
        .run(None)
        .unwrap();
    assert_eq!(out.reason, TerminationReason::Converged);
    let Some(StrategyState::Cmaes(c)) = &out.state.strategy else {
        panic!("no CMA-ES state");
    };
    assert_eq!(c.restarts.len(), 1);
    assert_eq!(c.lambda, 12);
    assert!(out.state.best_cost < 1e-12, "{}", out.state.best_cost);
}

#[test]
fn invalid_settings_name_the_field() {
    let b = cube(2, -1.0, 1.0);
    let cases: Vec<(GaSettings, &str)> = vec![
        (
            GaSettings {
                de: Some(DeSettings {
                    f: 0.0,
                    ..DeSettings::default()
                }),
                ..settings(Algorithm::De, 10, 1)
            },
            "de.f",
        ),
        (
            GaSettings {
                shade: Some(ShadeSettings {
                    memory_size: 0,
                    ..ShadeSettings::default()
                }),
                ..settings(Algorithm::Shade, 10, 1)
            },
            "shade.memory_size",
        ),
        (settings(Algorithm::Shade, 3, 1), "shade.population"),
        (
            GaSettings {
                cmaes: Some(CmaesSettings {
                    sigma0: 2.0,
                    ..CmaesSettings::default()
                }),
                ..settings(Algorithm::Cmaes, 10, 1)
            },
            "cmaes.sigma0",
        ),
    ];
    for (s, field) in cases {
        let e = build_strategy(b.clone(), &s).err().expect("refused");
        match e {
            GaError::InvalidSettings { field: f, .. } => assert_eq!(f, field),
            other => panic!("{other}"),
        }
    }
}

#[test]
fn the_ga_through_the_strategy_interface_is_the_ga() {
    // build_strategy("ga") driven by from_strategy gives exactly Executor::new's run, and its
    // state has no strategy part (the checkpoint format is unchanged).
    let b = cube(3, -2.0, 2.0);
    let s = GaSettings::default();
    let direct = Executor::new(
        &rosenbrock,
        b.clone(),
        s.clone(),
        Termination::generations(20),
    )
    .unwrap()
    .run(None)
    .unwrap()
    .state;
    let via = run(1, rosenbrock, b, &s, Termination::generations(20), None);
    assert_eq!(direct, via);
    assert!(via.strategy.is_none());
    assert!(!serde_json::to_string(&via).unwrap().contains("strategy"));
}

// ---- SHADE with L-SHADE's linear population size reduction (docs/tuning.md §8.12) ----

/// SHADE from `population` down to `min` over the run's budget, L-SHADE's archive rate 2.6,
/// Latin hypercube initialisation when `lhs`.
fn lshade(population: usize, min: usize, seed: u64, lhs: bool) -> GaSettings {
    GaSettings {
        shade: Some(ShadeSettings {
            min_population: Some(min),
            archive_rate: 2.6,
            initialisation: if lhs {
                Initialisation::LatinHypercube
            } else {
                Initialisation::Uniform
            },
            ..ShadeSettings::default()
        }),
        ..settings(Algorithm::Shade, population, seed)
    }
}

/// The population size L-SHADE's schedule gives after `evaluations` of `budget`.
fn scheduled(n0: usize, min: usize, evaluations: u64, budget: u64) -> usize {
    let f = (evaluations as f64 / budget as f64).min(1.0);
    ((n0 as f64 + (min as f64 - n0 as f64) * f).round() as usize).max(min)
}

#[test]
fn lshade_finds_the_sphere_rastrigin_and_ackley_optima() {
    for (name, f, b, pop, evals, tol) in [
        (
            "sphere-10",
            sphere as fn(&[f64]) -> f64,
            cube(10, -5.0, 5.0),
            80,
            20_000,
            1e-8,
        ),
        (
            "rastrigin-5",
            rastrigin,
            cube(5, -5.12, 5.12),
            90,
            60_000,
            1e-6,
        ),
        ("ackley-10", ackley, cube(10, -32.0, 32.0), 80, 60_000, 1e-6),
        (
            "rosenbrock-2",
            rosenbrock,
            cube(2, -5.0, 5.0),
            40,
            10_000,
            1e-8,
        ),
    ] {
        for lhs in [false, true] {
            let st = run(
                2,
                f,
                b.clone(),
                &lshade(pop, 4, 3, lhs),
                budget(evals),
                None,
            );
            assert!(
                st.best_cost < tol,
                "L-SHADE (lhs {lhs}) on {name}: best {} after {} evaluations",
                st.best_cost,
                st.evaluations
            );
            assert!(st.evaluations <= evals);
        }
    }
}

#[test]
fn lshade_shrinks_the_population_on_its_linear_schedule() {
    // Driven generation by generation: after every generation the population is the
    // schedule's size for the evaluations so far, and the run ends at the smallest size.
    let (n0, min, evals) = (30, 5, 3_000);
    let step = build_strategy(cube(4, -2.0, 2.0), &lshade(n0, min, 7, false)).unwrap();
    let mut d = ga::Driver::new(step, budget(evals), None).unwrap();
    let mut sizes = Vec::new();
    while let Some(g) = d.ask().unwrap() {
        let g = g.to_vec();
        let c: Vec<f64> = g.iter().map(|x| rastrigin(x)).collect();
        d.tell(&c).unwrap();
        let s = d.state().unwrap();
        let want = if s.generation == 0 {
            n0
        } else {
            scheduled(n0, min, s.evaluations, evals)
        };
        assert_eq!(s.population.len(), want, "generation {}", s.generation);
        assert_eq!(s.costs.len(), want);
        let Some(StrategyState::De(de)) = &s.strategy else {
            panic!("no DE state")
        };
        assert!(de.archive.len() <= (2.6 * want as f64).round() as usize);
        sizes.push(want);
    }
    assert!(sizes.windows(2).all(|w| w[1] <= w[0]), "{sizes:?}");
    assert_eq!(*sizes.last().unwrap(), min, "{sizes:?}");
    let st = d.outcome().unwrap().state;
    assert!(st.evaluations <= evals && st.evaluations + min as u64 > evals);
    // The worst members were dropped: the best genome seen is still in the population.
    assert!(st.population.contains(&st.best_genome));
}

#[test]
fn lshade_is_deterministic_thread_independent_and_resumes_byte_identically() {
    let j = |s: &GaState| serde_json::to_string(s).unwrap();
    let b = cube(5, -5.12, 5.12);
    for lhs in [false, true] {
        let s = lshade(24, 4, 9, lhs);
        let one = run(1, rastrigin, b.clone(), &s, budget(4_000), None);
        let two = run(2, rastrigin, b.clone(), &s, budget(4_000), None);
        let eight = run(8, rastrigin, b.clone(), &s, budget(4_000), None);
        assert_eq!(j(&one), j(&two));
        assert_eq!(j(&one), j(&eight));
        let other = run(
            1,
            rastrigin,
            b.clone(),
            &lshade(24, 4, 10, lhs),
            budget(4_000),
            None,
        );
        assert_ne!(j(&one), j(&other));
        assert_eq!(one.population.len(), 4);

        // Checkpoint mid-reduction (generation 60: the population has shrunk but not to 4),
        // stop there, resume from the file under the same budget.
        let state = checkpointed(rastrigin, &b, &s, budget(4_000), 60, 25);
        assert!(
            (5..24).contains(&state.population.len()),
            "{}",
            state.population.len()
        );
        let resumed = run(2, rastrigin, b.clone(), &s, budget(4_000), Some(state));
        assert_eq!(j(&one), j(&resumed), "lhs {lhs}");
    }
}

#[test]
fn lshade_budget_bounds_and_its_own_schedule_budget() {
    let b = uneven_box();
    for lhs in [false, true] {
        let step = build_strategy(b.clone(), &lshade(20, 4, 2, lhs)).unwrap();
        let out = Executor::from_strategy(&InBounds(b.clone()), step, budget(1_234))
            .run(None)
            .unwrap();
        assert_eq!(out.reason, TerminationReason::MaxEvaluations);
        assert!(out.state.evaluations <= 1_234 && out.state.evaluations + 4 > 1_234);
        assert_near_the_corner(&out.state.best_genome);
    }
    // Without max_evaluations the reduction needs its own budget...
    let step = build_strategy(b.clone(), &lshade(20, 4, 2, false)).unwrap();
    let e = Executor::from_strategy(&sphere, step, Termination::generations(50))
        .run(None)
        .unwrap_err();
    match e {
        GaError::InvalidSettings { field, message } => {
            assert_eq!(field, "shade.schedule_evaluations");
            assert!(message.contains("budget"), "{message}");
        }
        other => panic!("{other}"),
    }
    // ...which then sets the schedule: 20 -> 4 over 600 evaluations, 4 afterwards.
    let mut s = lshade(20, 4, 2, false);
    s.shade.as_mut().unwrap().schedule_evaluations = Some(600);
    let step = build_strategy(b.clone(), &s).unwrap();
    let out = Executor::from_strategy(&sphere, step, Termination::generations(100))
        .run(None)
        .unwrap();
    let h = &out.state.history;
    let at = h.iter().position(|r| r.evaluations >= 600).unwrap();
    assert!(h[at + 1..]
        .windows(2)
        .all(|w| w[1].evaluations - w[0].evaluations == 4));
    assert_eq!(out.state.population.len(), 4);
}

#[test]
fn latin_hypercube_puts_one_member_in_every_stratum_of_every_gene() {
    let (np, b) = (16, uneven_box());
    let mut step = build_strategy(b.clone(), &lshade(np, 4, 5, true)).unwrap();
    let pop = step.ask_initial().to_vec();
    assert_eq!(pop.len(), np);
    for j in 0..3 {
        let (lo, hi) = (b.lo()[j], b.hi()[j]);
        let mut strata: Vec<usize> = pop
            .iter()
            .map(|g| {
                (((g[j] - lo) / (hi - lo)) * np as f64)
                    .floor()
                    .min(np as f64 - 1.0) as usize
            })
            .collect();
        strata.sort();
        assert_eq!(strata, (0..np).collect::<Vec<_>>(), "gene {j}");
    }
    // Uniform sampling (the default) is not stratified for this seed.
    let mut step = build_strategy(b.clone(), &lshade(np, 4, 5, false)).unwrap();
    let pop = step.ask_initial().to_vec();
    let mut strata: Vec<usize> = pop
        .iter()
        .map(|g| (((g[0] + 1.0) / 2.0) * np as f64).floor() as usize)
        .collect();
    strata.sort();
    assert_ne!(strata, (0..np).collect::<Vec<_>>());
}

#[test]
fn lshade_settings_are_validated_and_shade_without_them_is_unchanged() {
    let b = cube(2, -1.0, 1.0);
    let with = |f: &dyn Fn(&mut ShadeSettings)| {
        let mut s = lshade(10, 4, 1, false);
        f(s.shade.as_mut().unwrap());
        s
    };
    for (s, field) in [
        (
            with(&|s| s.min_population = Some(3)),
            "shade.min_population",
        ),
        (
            with(&|s| s.min_population = Some(11)),
            "shade.min_population",
        ),
        (
            with(&|s| {
                s.min_population = None;
                s.schedule_evaluations = Some(100)
            }),
            "shade.schedule_evaluations",
        ),
        (
            with(&|s| s.schedule_evaluations = Some(9)),
            "shade.schedule_evaluations",
        ),
    ] {
        match build_strategy(b.clone(), &s).err().expect("refused") {
            GaError::InvalidSettings { field: f, .. } => assert_eq!(f, field),
            other => panic!("{other}"),
        }
    }
    // Plain SHADE describes itself as before the reduction existed (its digests stand), and
    // its settings serialise without the new fields.
    let plain = build_strategy(b.clone(), &settings(Algorithm::Shade, 10, 1)).unwrap();
    assert!(
        plain
            .describe()
            .ends_with("repair=midpoint);population=10;seed=1;dim=2;lo=[-1.0, -1.0];hi=[1.0, 1.0]"),
        "{}",
        plain.describe()
    );
    let v = serde_json::to_string(&ShadeSettings::default()).unwrap();
    assert!(
        !v.contains("min_population") && !v.contains("initialisation"),
        "{v}"
    );
    let reduced = build_strategy(b, &lshade(10, 4, 1, true)).unwrap();
    assert!(
        reduced
            .describe()
            .contains("reduction=linear(min=4,evaluations=termination),init=latin_hypercube"),
        "{}",
        reduced.describe()
    );
}

// ---- SHADE's CMA-ES polish and the per-gene population (docs/tuning.md §8.12) ----

/// [`lshade`] with a CMA-ES polish from `at` of the budget.
fn lshade_polish(population: usize, seed: u64, at: f64) -> GaSettings {
    let mut s = lshade(population, 4, seed, false);
    s.shade.as_mut().unwrap().polish = Some(PolishSettings {
        at,
        population: 10,
        sigma0: 0.05,
    });
    s
}

#[test]
fn the_polish_switches_to_cmaes_from_the_best_genome_at_its_fraction_of_the_budget() {
    let (n0, evals) = (40, 4_000);
    let b = cube(5, -5.12, 5.12);
    let step = build_strategy(b.clone(), &lshade_polish(n0, 3, 0.6)).unwrap();
    let mut d = ga::Driver::new(step, budget(evals), None).unwrap();
    let mut switched_at = None;
    let mut best_at_switch = Vec::new();
    while let Some(g) = d.ask().unwrap() {
        let g = g.to_vec();
        let before = d.state().map(|s| (s.best_genome.clone(), s.evaluations));
        let c: Vec<f64> = g.iter().map(|x| rastrigin(x)).collect();
        d.tell(&c).unwrap();
        let s = d.state().unwrap();
        match (&s.strategy, switched_at) {
            (Some(StrategyState::De(_)), None) => {
                assert!((s.evaluations as f64) < 0.6 * evals as f64)
            }
            (Some(StrategyState::Cmaes(c)), None) => {
                // The DE generation that reached 60 % hands over a fresh CMA-ES at its best.
                assert!(s.evaluations as f64 >= 0.6 * evals as f64);
                assert!(before.unwrap().1 as f64 <= 0.6 * evals as f64);
                assert_eq!(c.lambda, 10);
                assert_eq!(c.sigma, 0.05);
                for (i, m) in c.mean.iter().enumerate() {
                    let want = (s.best_genome[i] + 5.12) / 10.24;
                    assert!((m - want).abs() < 1e-12, "{m} {want}");
                }
                switched_at = Some(s.generation);
                best_at_switch = s.best_genome.clone();
            }
            (Some(StrategyState::Cmaes(_)), Some(_)) => {
                // CMA-ES's lambda, doubled by each IPOP restart (Rastrigin's local minima).
                assert!(g.len() % 10 == 0 && g.len() >= 10, "{}", g.len());
            }
            (other, _) => panic!("{other:?} after the switch"),
        }
    }
    assert!(switched_at.is_some(), "never polished");
    let st = d.outcome().unwrap().state;
    assert!(st.evaluations <= evals);
    assert!(st.best_cost <= rastrigin(&best_at_switch));
    assert!(matches!(st.strategy, Some(StrategyState::Cmaes(_))));
}

#[test]
fn the_polish_is_deterministic_thread_independent_and_resumes_across_the_switch() {
    let j = |s: &GaState| serde_json::to_string(s).unwrap();
    let b = cube(5, -5.12, 5.12);
    let s = lshade_polish(24, 9, 0.5);
    let one = run(1, rastrigin, b.clone(), &s, budget(4_000), None);
    let eight = run(8, rastrigin, b.clone(), &s, budget(4_000), None);
    assert_eq!(j(&one), j(&eight));
    let other = run(
        1,
        rastrigin,
        b.clone(),
        &lshade_polish(24, 10, 0.5),
        budget(4_000),
        None,
    );
    assert_ne!(j(&one), j(&other));
    // Checkpoints before the switch (DE state) and after it (CMA-ES state); both resume.
    for stop in [40, 150] {
        let state = checkpointed(rastrigin, &b, &s, budget(4_000), stop, 7);
        let polishing = matches!(state.strategy, Some(StrategyState::Cmaes(_)));
        assert_eq!(
            polishing,
            stop == 150,
            "generation {stop}: {}",
            state.evaluations
        );
        let resumed = run(2, rastrigin, b.clone(), &s, budget(4_000), Some(state));
        assert_eq!(j(&one), j(&resumed), "stop {stop}");
    }
}

#[test]
fn polish_and_per_gene_population_settings_are_validated() {
    let b = cube(3, -1.0, 1.0);
    let polish = |f: &dyn Fn(&mut PolishSettings)| {
        let mut s = lshade_polish(10, 1, 0.5);
        f(s.shade.as_mut().unwrap().polish.as_mut().unwrap());
        s
    };
    let mut per_gene = lshade(10, 4, 1, false);
    per_gene.shade.as_mut().unwrap().population = None;
    per_gene.shade.as_mut().unwrap().population_per_gene = Some(1.0); // 3 genes: NP 4...
    per_gene.shade.as_mut().unwrap().min_population = Some(5); // ...below min_population
    let mut bad_rate = per_gene.clone();
    bad_rate.shade.as_mut().unwrap().population_per_gene = Some(-2.0);
    for (s, field) in [
        (polish(&|p| p.at = 1.0), "shade.polish.at"),
        (polish(&|p| p.population = 2), "shade.polish.population"),
        (polish(&|p| p.sigma0 = 0.0), "shade.polish.sigma0"),
        (per_gene, "shade.min_population"),
        (bad_rate, "shade.population_per_gene"),
    ] {
        match build_strategy(b.clone(), &s).err().expect("refused") {
            GaError::InvalidSettings { field: f, .. } => assert_eq!(f, field),
            other => panic!("{other}"),
        }
    }
    // NP = round(r n): 10 x 3 genes = 30, whatever the GA's population; an explicit
    // population wins.
    let mut s = lshade(10, 4, 1, false);
    s.shade.as_mut().unwrap().population = None;
    s.shade.as_mut().unwrap().population_per_gene = Some(10.0);
    assert_eq!(build_strategy(b.clone(), &s).unwrap().initial_len(), 30);
    let eff = ga::effective_settings(&s, 3, None).unwrap();
    assert_eq!(eff["population"], 30);
    s.shade.as_mut().unwrap().population = Some(12);
    assert_eq!(build_strategy(b.clone(), &s).unwrap().initial_len(), 12);
    // The polish alone (no reduction) also needs a budget.
    let mut s = settings(Algorithm::Shade, 10, 1);
    s.shade = Some(ShadeSettings {
        polish: Some(PolishSettings::default()),
        ..ShadeSettings::default()
    });
    let step = build_strategy(b, &s).unwrap();
    let e = Executor::from_strategy(&sphere, step, Termination::generations(50))
        .run(None)
        .unwrap_err();
    assert!(e.to_string().contains("shade.schedule_evaluations"), "{e}");
}

// ---- jSO's rules and a population that follows the budget (docs/tuning.md §8.12) ----

/// A problem, its bounds, the initial population, the budget and the tolerance.
type OptimumCase = (&'static str, fn(&[f64]) -> f64, Bounds, usize, u64, f64);

/// Turns one jSO rule on.
type JsoRule = fn(&mut JsoSettings);

/// [`lshade`] with jSO's rules (all of them: `JsoSettings::default()`).
fn jso(population: usize, seed: u64) -> GaSettings {
    let mut s = lshade(population, 4, seed, false);
    s.shade.as_mut().unwrap().jso = Some(JsoSettings::default());
    s
}

#[test]
fn jso_finds_the_sphere_rastrigin_and_ackley_optima() {
    let cases: [OptimumCase; 3] = [
        ("sphere-10", sphere, cube(10, -5.0, 5.0), 60, 20_000, 1e-8),
        (
            "rastrigin-5",
            rastrigin,
            cube(5, -5.12, 5.12),
            50,
            60_000,
            1e-6,
        ),
        (
            "ackley-10",
            ackley,
            cube(10, -32.0, 32.0),
            100,
            60_000,
            1e-6,
        ),
    ];
    for (name, f, b, np, evals, tol) in cases {
        let st = run(2, f, b, &jso(np, 3), budget(evals), None);
        assert!(st.best_cost < tol, "jSO on {name}: best {}", st.best_cost);
        assert!(st.evaluations <= evals);
    }
}

#[test]
fn jso_is_deterministic_thread_independent_and_resumes_byte_identically() {
    let j = |s: &GaState| serde_json::to_string(s).unwrap();
    let b = cube(5, -5.12, 5.12);
    let s = jso(24, 9);
    let one = run(1, rastrigin, b.clone(), &s, budget(4_000), None);
    let two = run(2, rastrigin, b.clone(), &s, budget(4_000), None);
    let eight = run(8, rastrigin, b.clone(), &s, budget(4_000), None);
    assert_eq!(j(&one), j(&two));
    assert_eq!(j(&one), j(&eight));
    assert_ne!(
        j(&one),
        j(&run(
            1,
            rastrigin,
            b.clone(),
            &jso(24, 10),
            budget(4_000),
            None
        ))
    );
    // Plain L-SHADE differs (the rules change the search).
    assert_ne!(
        j(&one),
        j(&run(
            1,
            rastrigin,
            b.clone(),
            &lshade(24, 4, 9, false),
            budget(4_000),
            None
        ))
    );
    // The last memory slot stays jSO's 0.9, 0.9 and is never the next to update.
    let Some(StrategyState::De(de)) = &one.strategy else {
        panic!("no DE state")
    };
    assert_eq!((de.memory_f[5], de.memory_cr[5]), (0.9, 0.9));
    assert!(de.memory_index < 5);
    assert!(
        de.memory_f[..5].iter().any(|&f| f != 0.5),
        "{:?}",
        de.memory_f
    );

    // Checkpoint at generation 60 (past the CR floors' first quarter), resume from the file.
    let state = checkpointed(rastrigin, &b, &s, budget(4_000), 60, 25);
    assert!(state.evaluations > 1_000, "{}", state.evaluations);
    let resumed = run(
        2,
        rastrigin,
        b.clone(),
        &s,
        budget(4_000),
        Some(state.clone()),
    );
    assert_eq!(j(&one), j(&resumed));
    // A state whose fixed slot was changed is refused.
    let mut bad = state;
    if let Some(StrategyState::De(de)) = &mut bad.strategy {
        de.memory_f[5] = 0.5;
    }
    let step = build_strategy(b, &s).unwrap();
    let e = ga::Driver::new(step, budget(4_000), Some(bad))
        .err()
        .expect("refused");
    assert!(e.to_string().contains("strategy.memory_f[5]"), "{e}");
}

#[test]
fn every_jso_rule_alone_changes_the_run_and_the_description_says_which() {
    let j = |s: &GaState| serde_json::to_string(s).unwrap();
    let b = cube(4, -5.12, 5.12);
    let base = run(
        1,
        rastrigin,
        b.clone(),
        &lshade(20, 4, 4, false),
        budget(2_000),
        None,
    );
    let none = JsoSettings {
        weighted_mutation: false,
        p_decrease: false,
        cr_floors: false,
        f_cap: false,
        fixed_slot: false,
        memory_averaging: false,
    };
    // Every rule off is L-SHADE exactly (only the description differs).
    let mut s = lshade(20, 4, 4, false);
    s.shade.as_mut().unwrap().jso = Some(none.clone());
    assert_eq!(
        j(&base),
        j(&run(1, rastrigin, b.clone(), &s, budget(2_000), None))
    );
    let rules: [(&str, JsoRule); 6] = [
        ("w", |r| r.weighted_mutation = true),
        ("p", |r| r.p_decrease = true),
        ("cr", |r| r.cr_floors = true),
        ("fcap", |r| r.f_cap = true),
        ("slot", |r| r.fixed_slot = true),
        ("avg", |r| r.memory_averaging = true),
    ];
    for (name, on) in rules {
        let mut r = none.clone();
        on(&mut r);
        let mut s = lshade(20, 4, 4, false);
        s.shade.as_mut().unwrap().jso = Some(r);
        assert_ne!(
            j(&base),
            j(&run(1, rastrigin, b.clone(), &s, budget(2_000), None)),
            "{name}"
        );
        let d = build_strategy(b.clone(), &s).unwrap().describe();
        assert!(
            d.contains(&format!(",jso({name})(evaluations=termination)")),
            "{d}"
        );
    }
    let d = build_strategy(b.clone(), &jso(20, 4)).unwrap().describe();
    assert!(
        d.contains(",jso(w+p+cr+fcap+slot+avg)(evaluations=termination)"),
        "{d}"
    );
}

#[test]
fn jso_and_budget_population_settings_are_validated() {
    let b = cube(2, -1.0, 1.0);
    let with = |f: &dyn Fn(&mut ShadeSettings)| {
        let mut s = jso(10, 1);
        f(s.shade.as_mut().unwrap());
        s
    };
    let rule = |c: f64, e: f64| BudgetPopulation {
        coefficient: c,
        exponent: e,
        per_gene: false,
    };
    for (s, field) in [
        (with(&|s| s.memory_size = 1), "shade.jso.fixed_slot"),
        (
            with(&|s| s.population_budget = Some(rule(0.0, 0.5))),
            "shade.population_budget.coefficient",
        ),
        (
            with(&|s| s.population_budget = Some(rule(1.0, 1.5))),
            "shade.population_budget.exponent",
        ),
        (
            with(&|s| {
                s.population_budget = Some(rule(1.0, 0.5));
                s.population_per_gene = Some(5.0)
            }),
            "shade.population_budget",
        ),
    ] {
        match build_strategy(b.clone(), &s).err().expect("refused") {
            GaError::InvalidSettings { field: f, .. } => assert_eq!(f, field),
            other => panic!("{other}"),
        }
    }
    // jSO alone may have its own schedule budget; without any budget it is refused.
    let mut s = settings(Algorithm::Shade, 10, 1);
    s.shade = Some(ShadeSettings {
        jso: Some(JsoSettings::default()),
        schedule_evaluations: Some(500),
        ..ShadeSettings::default()
    });
    let st = run(1, sphere, b.clone(), &s, Termination::generations(20), None);
    assert_eq!(st.evaluations, 210);
    s.shade.as_mut().unwrap().schedule_evaluations = None;
    let step = build_strategy(b.clone(), &s).unwrap();
    match Executor::from_strategy(&sphere, step, Termination::generations(20))
        .run(None)
        .unwrap_err()
    {
        GaError::InvalidSettings { field, .. } => assert_eq!(field, "shade.schedule_evaluations"),
        other => panic!("{other}"),
    }
    // A budget population without a budget is refused naming it; too large a one too.
    let mut s = lshade(10, 4, 1, false);
    s.shade.as_mut().unwrap().population_budget = Some(rule(1.0, 0.5));
    s.shade.as_mut().unwrap().min_population = None;
    let step = build_strategy(b.clone(), &s).unwrap();
    match Executor::from_strategy(&sphere, step, Termination::generations(20))
        .run(None)
        .unwrap_err()
    {
        GaError::InvalidSettings { field, .. } => assert_eq!(field, "shade.population_budget"),
        other => panic!("{other}"),
    }
    // 10 x sqrt(1e9) = 316,228 members, above ga::MAX_POPULATION.
    s.shade.as_mut().unwrap().population_budget = Some(rule(10.0, 0.5));
    let step = build_strategy(b.clone(), &s).unwrap();
    match Executor::from_strategy(&sphere, step, budget(1_000_000_000))
        .run(None)
        .unwrap_err()
    {
        GaError::InvalidSettings { field, .. } => assert_eq!(field, "shade.population_budget"),
        other => panic!("{other}"),
    }
    // The defaults serialise without the new fields.
    let v = serde_json::to_string(&ShadeSettings::default()).unwrap();
    assert!(
        !v.contains("jso") && !v.contains("population_budget"),
        "{v}"
    );
}

#[test]
fn a_budget_population_follows_the_budget_and_resumes_byte_identically() {
    let j = |s: &GaState| serde_json::to_string(s).unwrap();
    let b = cube(4, -5.12, 5.12);
    // NP_0 = round(0.4 x 4 x B^(1/3)), per gene: 25 at 3,840 (15.66), 40 at 15,360 (24.86).
    let mut s = lshade(10, 4, 6, false);
    s.shade.as_mut().unwrap().population_budget = Some(BudgetPopulation {
        coefficient: 0.4,
        exponent: 1.0 / 3.0,
        per_gene: true,
    });
    for (evals, np0) in [(3_840u64, 25usize), (15_360, 40)] {
        let st = run(1, rastrigin, b.clone(), &s, budget(evals), None);
        assert_eq!(st.history[0].evaluations, np0 as u64, "budget {evals}");
        assert_eq!(st.population.len(), 4);
        assert!(st.evaluations <= evals);
        let eff = ga::effective_settings(&s, 4, Some(evals)).unwrap();
        assert_eq!(eff["population"], np0);
    }
    // The description (digest) holds the resolved population once the budget is known.
    let mut step = build_strategy(b.clone(), &s).unwrap();
    step.set_budget(Some(3_840)).unwrap();
    assert_eq!(step.initial_len(), 25);
    let d = step.describe();
    assert!(
        d.contains(",np0=budget(coefficient=0.4,exponent=0.3333333333333333,per_gene=true)")
            && d.contains(";population=25;"),
        "{d}"
    );
    // schedule_evaluations is the rule's budget when set.
    let mut own = s.clone();
    own.shade.as_mut().unwrap().schedule_evaluations = Some(15_360);
    let st = run(1, rastrigin, b.clone(), &own, budget(3_840), None);
    assert_eq!(st.history[0].evaluations, 40);
    // Thread-independent, and a checkpoint mid-run resumes byte-identically.
    let one = run(1, rastrigin, b.clone(), &s, budget(3_840), None);
    assert_eq!(
        j(&one),
        j(&run(8, rastrigin, b.clone(), &s, budget(3_840), None))
    );
    let state = checkpointed(rastrigin, &b, &s, budget(3_840), 40, 15);
    let resumed = run(2, rastrigin, b, &s, budget(3_840), Some(state));
    assert_eq!(j(&one), j(&resumed));
}
