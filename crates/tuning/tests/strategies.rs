//! The search strategy of a tuning document (`ga.algorithm`): parsing and validation with
//! errors naming the field, the default document unchanged, distinct run digests, and a
//! SHADE and a CMA-ES tune of the paper arm's PD problem that resume from a checkpoint file
//! byte-identical to an uninterrupted run, on any thread count, with the algorithm recorded
//! in the provenance.

mod support;
use ga::checkpoint::{CheckpointFile, FileCheckpoint};
use sfc_docs::default_tuning_text;
use sfc_tuning::{ControllerKind, LoadedTuning, Overrides, TuneRun};
use support::parse_err;

/// The GA tuning document (`fixtures/tuning/ga.json`: the embedded default before it became
/// SHADE, kept byte for byte so that its runs and checkpoints resume).
fn ga_text() -> &'static str {
    include_str!("../../../fixtures/tuning/ga.json")
}

/// The GA document with `extra` added to its `ga` section.
fn with_ga(extra: &str) -> String {
    ga_text().replace("\"seed\": 1\n", &format!("\"seed\": 1, {extra}\n"))
}

#[test]
fn the_algorithm_and_its_settings_are_validated_naming_the_field() {
    let ok = LoadedTuning::parse(&with_ga("\"algorithm\": \"shade\""), "t.json").unwrap();
    assert_eq!(ok.doc.ga.algorithm, ga::Algorithm::Shade);
    let ok = LoadedTuning::parse(
        &with_ga("\"algorithm\": \"cmaes\", \"cmaes\": {\"sigma0\": 0.2}"),
        "t.json",
    )
    .unwrap();
    assert_eq!(ok.doc.ga.cmaes.unwrap().sigma0, 0.2);
    let cases = [
        ("\"algorithm\": \"pso\"", "ga.algorithm"),
        ("\"cmaes\": {\"sigma0\": 0.2}", "ga.cmaes"),
        (
            "\"algorithm\": \"shade\", \"shade\": {\"memory_size\": 0}",
            "ga.shade.memory_size",
        ),
        ("\"algorithm\": \"de\", \"de\": {\"cr\": 1.5}", "ga.de.cr"),
        (
            "\"algorithm\": \"cmaes\", \"cmaes\": {\"sigma0\": 0.2, \"colour\": 1}",
            "colour",
        ),
        (
            "\"algorithm\": \"cmaes\", \"cmaes\": {\"population_factor\": 0.5}",
            "ga.cmaes.population_factor",
        ),
        (
            "\"algorithm\": \"shade\", \"shade\": {\"population\": 20, \"min_population\": 30}",
            "ga.shade.min_population",
        ),
        (
            "\"algorithm\": \"shade\", \"shade\": {\"schedule_evaluations\": 1000}",
            "ga.shade.schedule_evaluations",
        ),
        (
            "\"algorithm\": \"shade\", \"shade\": {\"initialisation\": \"sobol\"}",
            "initialisation",
        ),
    ];
    for (extra, field) in cases {
        let e = parse_err(&with_ga(extra));
        assert!(e.contains(field), "{field}: {e}");
    }
    // The GA document has no algorithm and serialises its GA settings without one.
    let d = LoadedTuning::parse(ga_text(), "ga.json").unwrap();
    assert!(d.doc.ga.algorithm.is_ga());
    assert!(!serde_json::to_string(&d.doc.ga)
        .unwrap()
        .contains("algorithm"));
}

/// The embedded default is the strategy measured as `jso-a1-r7` (docs/tuning.md §8.13): its
/// search section, cost and bounds equal that fixture's, its budgets are the GA document's
/// evaluations (40 + 100 x 38 and 40 + 50 x 38), and the GA document differs from it only in
/// the search, its budgets and its name and description.
#[test]
fn the_embedded_default_is_the_measured_jso_setting_at_the_ga_s_budget() {
    let json = |t: &str| serde_json::from_str::<serde_json::Value>(t).unwrap();
    let d = json(default_tuning_text());
    let measured = json(include_str!(
        "../../../fixtures/tuning/strategies/jso-a1-r7-x1.json"
    ));
    let ga = json(ga_text());
    assert_eq!(d["ga"], measured["ga"]);
    assert_eq!(d["ga"]["algorithm"], "shade");
    for part in ["cost", "checkpoint_every", "format"] {
        assert_eq!(d[part], measured[part], "{part}");
        assert_eq!(d[part], ga[part], "{part}");
    }
    for (kind, generations) in [("sfc", 100u64), ("pd", 50)] {
        let mut a = d[kind].clone();
        let mut b = measured[kind].clone();
        let mut c = ga[kind].clone();
        assert_eq!(a["termination"], b["termination"], "{kind}");
        assert_eq!(c["termination"]["max_generations"], generations, "{kind}");
        assert_eq!(
            a["termination"]["max_evaluations"],
            40 + generations * 38,
            "{kind}"
        );
        for x in [&mut a, &mut b, &mut c] {
            x.as_object_mut().unwrap().remove("termination");
        }
        assert_eq!(a, b, "{kind}");
        assert_eq!(a, c, "{kind}");
    }
    let t = LoadedTuning::default_doc();
    assert_eq!(t.doc.ga.algorithm, ga::Algorithm::Shade);
}

#[test]
fn a_budget_below_the_initial_population_names_its_field() {
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let text = ga_text().replace(
        "\"termination\": { \"max_generations\": 50 }",
        "\"termination\": { \"max_generations\": 50, \"max_evaluations\": 39 }",
    );
    let t = LoadedTuning::parse(&text, "t.json").unwrap();
    let e = TuneRun::new(&scenario, &t, ControllerKind::Pd, &Overrides::default())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("pd.termination.max_evaluations") && e.contains("(40)"),
        "{e}"
    );
}

#[test]
fn run_digests_separate_the_algorithms_and_keep_the_ga_s() {
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let digest = |text: &str| {
        let t = LoadedTuning::parse(text, "t.json").unwrap();
        TuneRun::new(&scenario, &t, ControllerKind::Sfc, &Overrides::default())
            .unwrap()
            .digest()
            .to_string()
    };
    let ga = digest(ga_text());
    let explicit = digest(&with_ga("\"algorithm\": \"ga\""));
    let shade = digest(&with_ga("\"algorithm\": \"shade\""));
    let cmaes = digest(&with_ga("\"algorithm\": \"cmaes\""));
    // The explicit "ga" document differs in bytes (so in the tuning digest), not in the search.
    assert_ne!(ga, explicit);
    assert_ne!(shade, cmaes);
    assert_ne!(ga, shade);
    let t = LoadedTuning::parse(ga_text(), "ga.json").unwrap();
    let r = TuneRun::new(&scenario, &t, ControllerKind::Sfc, &Overrides::default()).unwrap();
    assert!(r
        .strategy()
        .unwrap()
        .describe()
        .starts_with("population=40;elitism=2"));
}

/// A short PD tune of `algorithm` (480 evaluations), optionally checkpointed after 6
/// generations and resumed; the tuned controller document's JSON.
fn tune(algorithm: &str, threads: usize, interrupt: bool) -> (String, serde_json::Value) {
    tune_with(
        &format!("\"algorithm\": \"{algorithm}\""),
        threads,
        interrupt,
    )
}

/// The controller of a [`tune_with`] `extra` run on two threads, after checking that the
/// run interrupted by a checkpoint and resumed on one thread writes the same bytes.
fn resumes_byte_identical(extra: &str) -> serde_json::Value {
    let (full, v) = tune_with(extra, 2, false);
    let (resumed, _) = tune_with(extra, 1, true);
    assert_eq!(full, resumed);
    v
}

/// Plain SHADE's provenance settings have none of `keys` (settings it does not use).
fn assert_plain_shade_lacks(keys: &[&str]) {
    let (_, plain) = tune("shade", 2, false);
    let ps = &plain["provenance"]["algorithm"]["settings"];
    for k in keys {
        assert!(ps.get(k).is_none(), "{k}");
    }
}

/// [`tune`] with `extra` in the `ga` section (the algorithm and its section).
fn tune_with(extra: &str, threads: usize, interrupt: bool) -> (String, serde_json::Value) {
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let text = with_ga(extra).replace(
        "\"termination\": { \"max_generations\": 50 }",
        "\"termination\": { \"max_generations\": 100000, \"max_evaluations\": 480 }",
    );
    let tuning = LoadedTuning::parse(&text, "t.json").unwrap();
    let run = TuneRun::new(
        &scenario,
        &tuning,
        ControllerKind::Pd,
        &Overrides::default(),
    )
    .unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ck.json");
    let resume = if interrupt {
        let short = Overrides {
            generations: Some(6),
            ..Overrides::default()
        };
        let first = TuneRun::new(&scenario, &tuning, ControllerKind::Pd, &short).unwrap();
        // The budget is not part of the setup digest, so the longer run may resume it.
        assert_eq!(first.digest(), run.digest());
        let sink = FileCheckpoint::new(&path, "pd", first.digest(), CheckpointFile::default());
        first
            .run(&scenario, Some(&pool), None, Some((5, sink)), Vec::new())
            .unwrap();
        let file = CheckpointFile::load(&path).unwrap();
        let state = run.resume_state(&file, &path).unwrap().unwrap();
        assert_eq!(state.generation, 6);
        run.check_state(&state).unwrap();
        Some(state)
    } else {
        None
    };
    let res = run
        .run(&scenario, Some(&pool), resume, None, Vec::new())
        .unwrap();
    let doc = res.doc.to_json_pretty();
    let v: serde_json::Value = serde_json::from_str(&doc).unwrap();
    (doc, v)
}

#[test]
fn shade_and_cmaes_tunes_resume_byte_identical_on_any_thread_count() {
    for algorithm in ["shade", "cmaes"] {
        let (full, v) = tune(algorithm, 2, false);
        let (resumed, _) = tune(algorithm, 1, true);
        assert_eq!(full, resumed, "{algorithm}");
        let p = &v["provenance"];
        assert_eq!(p["algorithm"]["name"], algorithm);
        assert_eq!(p["termination_reason"], "max_evaluations");
        assert!(p["evaluations"].as_u64().unwrap() <= 480);
        assert!(p["algorithm"]["settings"]["population"].as_u64().unwrap() >= 4);
        assert!(
            v["name"].as_str().unwrap().contains(algorithm),
            "{}",
            v["name"]
        );
    }
}

#[test]
fn an_lshade_tune_shrinks_its_population_and_resumes_byte_identical() {
    // SHADE 20 -> 4 over the 480 evaluations (docs/tuning.md §8.12), Latin hypercube start:
    // checkpointed after 6 generations (population already below 20), resumed on one thread.
    let extra = "\"algorithm\": \"shade\", \"shade\": {\"population\": 20, \"min_population\": 4, \"archive_rate\": 2.6, \"initialisation\": \"latin_hypercube\"}";
    let v = resumes_byte_identical(extra);
    let p = &v["provenance"];
    assert_eq!(p["algorithm"]["name"], "shade");
    let s = &p["algorithm"]["settings"];
    assert_eq!(s["population"], 20);
    assert_eq!(s["min_population"], 4);
    assert_eq!(s["initialisation"], "latin_hypercube");
    assert_eq!(p["termination_reason"], "max_evaluations");
    // More generations than a constant population of 20 could have had in 480 evaluations.
    let gens = p["generations"].as_u64().unwrap();
    assert!(gens > 480 / 20, "{gens}");
    assert!(p["evaluations"].as_u64().unwrap() <= 480);
    assert_plain_shade_lacks(&["min_population", "initialisation"]);
}

#[test]
fn a_jso_tune_with_a_budget_population_resumes_byte_identical() {
    // jSO's weighted mutation, decreasing p and CR floors, NP_0 = 0.8892 n B^(1/4) =
    // round(0.8892 x 4 x 480^(1/4)) = 17 (docs/tuning.md §8.12), checkpointed after 6
    // generations and resumed on one thread.
    let extra = "\"algorithm\": \"shade\", \"shade\": {\"population_budget\": {\"coefficient\": 0.8892, \"exponent\": 0.25, \"per_gene\": true}, \"min_population\": 4, \"archive_rate\": 1.0, \"jso\": {\"f_cap\": false, \"fixed_slot\": false, \"memory_averaging\": false}}";
    let v = resumes_byte_identical(extra);
    let p = &v["provenance"];
    let s = &p["algorithm"]["settings"];
    assert_eq!(s["population"], 17);
    assert_eq!(s["population_budget"]["exponent"], 0.25);
    assert_eq!(s["jso"]["cr_floors"], true);
    assert_eq!(s["jso"]["f_cap"], false);
    assert_eq!(p["termination_reason"], "max_evaluations");
    assert!(p["evaluations"].as_u64().unwrap() <= 480);
    assert_plain_shade_lacks(&["jso", "population_budget"]);
}

#[test]
fn the_command_line_population_replaces_a_per_gene_or_budget_shade_population() {
    // `--population` (Overrides::population) is SHADE's NP_0 even where the document states
    // it per gene (7 x 4 genes = 28 on the PD problem) or by the budget (0.8892 x 4 x
    // 480^(1/4) = 17, as above): the command line wins (docs/tuning.md §8.12).
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let sections = [
        ("{\"population_per_gene\": 7, \"min_population\": 4}", 28),
        ("{\"population_budget\": {\"coefficient\": 0.8892, \"exponent\": 0.25, \"per_gene\": true}, \"min_population\": 4}", 17),
    ];
    for (section, own) in sections {
        let text = with_ga(&format!("\"algorithm\": \"shade\", \"shade\": {section}")).replace(
            "\"termination\": { \"max_generations\": 50 }",
            "\"termination\": { \"max_generations\": 100000, \"max_evaluations\": 480 }",
        );
        let tuning = LoadedTuning::parse(&text, "t.json").unwrap();
        for (population, want) in [(None, own), (Some(10), 10)] {
            let o = Overrides {
                population,
                generations: Some(1),
                ..Overrides::default()
            };
            let run = TuneRun::new(&scenario, &tuning, ControllerKind::Pd, &o).unwrap();
            let res = run.run(&scenario, None, None, None, Vec::new()).unwrap();
            let v: serde_json::Value = serde_json::from_str(&res.doc.to_json_pretty()).unwrap();
            let p = &v["provenance"];
            assert_eq!(
                p["algorithm"]["settings"]["population"], want,
                "{section} {population:?}"
            );
            // The initial population and one generation of as many trials.
            assert_eq!(p["evaluations"], 2 * want, "{section} {population:?}");
        }
    }
}
