//! Tuning-layer tests: the tuning document (defaults, validation messages), the encodings
//! against the paper's published controllers (docs/paper-values.md §6), validity by construction, inert
//! parameters, and the fitness against an independent scoring path.

use ga::Problem;

mod support;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use sfc::{Sfc, SfcSpec};
use sfc_docs::tuning::{default_tuning_text, GeneScale};
use sfc_docs::{fixtures, ControllerBody};
use sfc_tuning::{
    score_doc, ControllerKind, Encoding, LoadedTuning, Overrides, PdEncoding, SfcEncoding,
    TuneError, TuneRun,
};
use support::parse_err;

#[test]
fn the_default_document_is_valid_and_digested_canonically() {
    let a = LoadedTuning::default_doc();
    assert_eq!(a.doc.format, "sfc-tune/tuning@1");
    // Whitespace does not change the digest; a value does.
    let b = LoadedTuning::parse(&default_tuning_text().replace("\n", "\n  "), "x").unwrap();
    assert_eq!(a.digest, b.digest);
    let c = LoadedTuning::parse(
        &default_tuning_text().replace("\"seed\": 1", "\"seed\": 2"),
        "x",
    )
    .unwrap();
    assert_ne!(a.digest, c.digest);
}

#[test]
fn validation_messages_name_the_field() {
    let t = default_tuning_text();
    // (text replaced, replacement, field the message must name); every occurrence replaced.
    let cases = [
        (
            "\"checkpoint_every\": 10",
            "\"checkpoint_every\": 10, \"colour\": 1",
            "colour",
        ),
        ("\"population\": 40", "\"population\": 1", "ga.population"),
        ("\"eta\": 10.0", "\"eta\": -1.0", "ga.crossover.eta"),
        (
            "[[0.5, 60.0], [1.0, 300.0]]",
            "[[60.0, 0.5], [1.0, 300.0]]",
            "sfc.joints[1].singleton_increments_nm[0]",
        ),
        (
            "\"kp\": [1.0, 1000.0], \"kv\": [0.1, 200.0] },\n      { \"kp\"",
            "\"kp\": [0.0, 1000.0], \"kv\": [0.1, 200.0] },\n      { \"kp\"",
            "pd.joints[0].kp",
        ),
        // A rule table violating Lemma 3 (row 0 = -1 -1 0 0 1 1... here r(1,0) = r(0,0) = 0).
        ("[-1, -1, 0, 1, 1]", "[-1, 0, 0, 0, 1]", "sfc.rules"),
        ("sfc-tune/tuning@1", "sfc-tune/tuning@9", "format"),
        (
            "\"diverged_cost\": 10000.0",
            "\"diverged_cost\": -1",
            "cost.diverged_cost",
        ),
    ];
    for (from, to, field) in cases {
        let e = parse_err(&t.replace(from, to));
        assert!(e.contains(field), "{field}: {e}");
    }
    // Three increments for the q~ input are what the trapezoidal family needs with m1 = 2.
    let e = parse_err(&t.replacen(
        "[[0.5, 45.0], [1.0, 120.0], [1.0, 240.0]]",
        "[[0.5, 45.0], [1.0, 120.0]]",
        1,
    ));
    assert!(
        e.contains("sfc.joints[0].position_error_increments_deg"),
        "{e}"
    );
}

fn sfc_encoding() -> SfcEncoding {
    SfcEncoding::new(&LoadedTuning::default_doc().doc.sfc)
}

fn grid_equal(a: &SfcSpec, b: &SfcSpec) -> bool {
    let (sa, sb) = (Sfc::new(a.clone()).unwrap(), Sfc::new(b.clone()).unwrap());
    (-60..=60).all(|i| {
        (-60..=60).all(|j| {
            let (x1, x2) = (i as f64 * 2.3, j as f64 * 21.7);
            (sa.phi(x1, x2) - sb.phi(x1, x2)).abs() <= 1e-9 * (1.0 + sa.phi(x1, x2).abs())
        })
    })
}

#[test]
fn default_bounds_contain_the_papers_sfc() {
    let enc = sfc_encoding();
    let paper = fixtures::paper_sfc();
    let specs = match &paper.body {
        ControllerBody::SfcFf(s) => s.clone(),
        _ => unreachable!(),
    };
    let g = enc
        .encode(&specs)
        .expect("the paper's SFC lies in the default search space");
    assert!(enc.bounds().contains(&g));
    // The genome reproduces phi of every joint (inert supports aside).
    for (a, b) in enc.specs(&g).iter().zip(&specs) {
        assert!(grid_equal(a, b));
        assert!((a.x1_supports[0] - b.x1_supports[0]).abs() < 1e-12);
    }
    // Table 1: 4 genes per joint (P1 of both inputs, Y1, Y2); P2, P3 fixed and listed.
    assert_eq!(enc.bounds().dim(), 8);
    let inert = enc.inert(&g);
    assert_eq!(inert.len(), 8);
    assert!(inert.iter().all(|p| p.index == 2 || p.index == 3));
}

#[test]
fn default_bounds_contain_the_papers_pd_gains() {
    let enc = PdEncoding::new(&LoadedTuning::default_doc().doc.pd);
    for doc in [fixtures::paper_pd_ga(), fixtures::paper_pd_retuned()] {
        let (kp, kv) = match &doc.body {
            ControllerBody::PdFf { kp, kv } => (kp.clone(), kv.clone()),
            _ => unreachable!(),
        };
        let g = enc.encode(&kp, &kv).unwrap();
        let (kp2, kv2) = enc.gains(&g);
        for (a, b) in kp.iter().chain(&kv).zip(kp2.iter().chain(&kv2)) {
            assert!((a - b).abs() <= 1e-12 * a);
        }
    }
}

#[test]
fn search_rules_mode_only_yields_valid_controllers() {
    let mut doc = LoadedTuning::default_doc().doc;
    doc.sfc.search_rules = true;
    doc.sfc.gene_scale = GeneScale::Linear;
    // With m' = 2 singletons Table 1 is the only 5 x 5 table that passes P3 (every column
    // must step up from row 0 into row 1), so give the search a third singleton.
    for jt in &mut doc.sfc.joints {
        jt.singleton_increments_nm.push([1.0, 50.0]);
        jt.singleton_max_nm += 50.0;
    }
    doc.validate("t.json").unwrap();
    let enc = SfcEncoding::new(&doc.sfc);
    // Every support and singleton is searched, plus 12 rule genes per joint.
    assert_eq!(enc.bounds().dim(), 2 * (3 + 3 + 3 + 12));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut tables = std::collections::BTreeSet::new();
    for _ in 0..500 {
        let g: Vec<f64> = enc
            .bounds()
            .lo()
            .iter()
            .zip(enc.bounds().hi())
            .map(|(l, h)| rng.gen_range(*l..=*h))
            .collect();
        for s in enc.specs(&g) {
            tables.insert(s.rules.clone());
            Sfc::new(s).expect("valid by construction");
        }
        enc.controller::<2>(&g).unwrap();
    }
    // The mode explores many different tables, not one.
    assert!(tables.len() > 50, "{} tables", tables.len());
}

#[test]
fn search_rules_refuses_one_singleton_and_minimum_inference() {
    let mut doc = LoadedTuning::default_doc().doc;
    doc.sfc.search_rules = true;
    doc.validate("t.json").unwrap();
    let mut one = doc.clone();
    one.sfc.joints[1].singleton_increments_nm.truncate(1);
    let e = one.validate("t.json").unwrap_err().to_string();
    assert!(
        e.starts_with("t.json: sfc.joints[1].singleton_increments_nm: search_rules needs at least 2 singletons, got 1"),
        "{e}"
    );
    let mut min = doc.clone();
    min.sfc.inference = sfc::Inference::Minimum;
    let e = min.validate("t.json").unwrap_err().to_string();
    assert!(
        e.starts_with("t.json: sfc.inference: search_rules needs product inference"),
        "{e}"
    );
}

#[test]
fn tune_refuses_to_ship_a_design_that_fails_check() {
    // A fixed 3 x 3 table whose rows are all [-1, 0, 1]: it meets every sectorial condition
    // (Sfc::new accepts it) but phi does not depend on q~', so (22) of P3 fails everywhere.
    let mut doc = LoadedTuning::default_doc().doc;
    doc.sfc.rules = vec![vec![-1, 0, 1]; 3];
    for jt in &mut doc.sfc.joints {
        jt.position_error_increments_deg.truncate(1);
        jt.velocity_error_increments_deg_s.truncate(1);
    }
    let text = serde_json::to_string(&doc).unwrap();
    let tuning = LoadedTuning::parse(&text, "t.json").unwrap();
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let o = Overrides {
        population: Some(4),
        generations: Some(1),
        ..Default::default()
    };
    let run = TuneRun::new(&scenario, &tuning, ControllerKind::Sfc, &o).unwrap();
    match run.run(&scenario, None, None, None, Vec::new()) {
        Err(TuneError::Unverified { joint, message }) => {
            assert_eq!(joint, 1);
            assert!(message.starts_with("property P3 (22)"), "{message}");
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("tune shipped a design that fails check"),
    }
}

#[test]
fn search_rules_decodes_pass_every_check_of_sfc_tune_check() {
    // Seeded random genomes of the default space in rule-search mode (2 and 3 singletons),
    // on both gene scales: every decoded joint must pass what `sfc-tune check` tests (the
    // sectorial conditions, then `analyse` with every property P1..P6 holding).
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    for (scale, extra) in [
        (GeneScale::Linear, false),
        (GeneScale::Log, true),
        (GeneScale::Linear, true),
    ] {
        let mut doc = LoadedTuning::default_doc().doc;
        doc.sfc.search_rules = true;
        doc.sfc.gene_scale = scale;
        if extra {
            // A third singleton: many tables instead of Table 1 alone.
            for jt in &mut doc.sfc.joints {
                jt.singleton_increments_nm.push([1.0, 50.0]);
                jt.singleton_max_nm += 50.0;
            }
        }
        let enc = SfcEncoding::new(&doc.sfc);
        for _ in 0..40 {
            let g: Vec<f64> = enc
                .bounds()
                .lo()
                .iter()
                .zip(enc.bounds().hi())
                .map(|(l, h)| rng.gen_range(*l..=*h))
                .collect();
            for (j, s) in enc.specs(&g).into_iter().enumerate() {
                assert!(sfc::check_spec(&s).is_empty(), "joint {j}: {:?}", s.rules);
                let a = sfc::analysis::analyse(&Sfc::new(s.clone()).unwrap());
                if let Some(c) = a.properties.iter().find(|c| !c.passed) {
                    panic!(
                        "joint {j}, {scale:?}, extra singleton {extra}: {:?} {} fails (worst {} at {:?}) for {:?}",
                        c.property, c.clause, c.worst, c.at, s.rules
                    );
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn every_genome_in_bounds_is_a_valid_sfc(u in proptest::collection::vec(0.0f64..=1.0, 8)) {
        let enc = sfc_encoding();
        let b = enc.bounds();
        let g: Vec<f64> = u.iter().enumerate().map(|(i, t)| b.lo()[i] + t * (b.hi()[i] - b.lo()[i])).collect();
        let doc = LoadedTuning::default_doc().doc;
        for (j, s) in enc.specs(&g).into_iter().enumerate() {
            prop_assert!(s.singletons.last().unwrap() <= &doc.sfc.joints[j].singleton_max_nm);
            prop_assert!(Sfc::new(s).is_ok());
        }
    }
}

#[test]
fn the_fitness_equals_the_independent_score_of_the_decoded_controller() {
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let tuning = LoadedTuning::default_doc();
    for kind in [ControllerKind::Sfc, ControllerKind::Pd] {
        let run = TuneRun::new(&scenario, &tuning, kind, &Overrides::default()).unwrap();
        let paper = match kind {
            ControllerKind::Sfc => fixtures::paper_sfc(),
            ControllerKind::Pd => fixtures::paper_pd_ga(),
        };
        let g = run.encoding().encode(&paper).unwrap();
        let fitness = run.problem(scenario.plan.two_link().unwrap()).cost(&g);
        let decoded = sfc_docs::ControllerDoc::pd_ff(vec![], vec![], None, None);
        let decoded = sfc_docs::ControllerDoc {
            body: run.encoding().body(&g),
            ..decoded
        };
        let score = score_doc(&scenario, run.cost(), &decoded).unwrap();
        assert_eq!(fitness, score.cost.total, "{kind:?}");
        // The decoded genome behaves like the paper's controller (same phi up to inert
        // supports and ulp-level log/exp round trips).
        let paper_score = score_doc(&scenario, run.cost(), &paper).unwrap();
        let (a, b) = (
            score.metrics.as_ref().unwrap(),
            paper_score.metrics.unwrap(),
        );
        for (x, y) in a.iter().zip(&b) {
            assert!((x.rms_error_deg - y.rms_error_deg).abs() < 1e-6 * y.rms_error_deg);
            assert!((x.rms_error_ss_deg - y.rms_error_ss_deg).abs() < 1e-6 * y.rms_error_ss_deg);
        }
        // The cost is the documented sum of the metric terms.
        let m = score.metrics.unwrap();
        let lim = [150.0, 15.0];
        let by_hand: f64 = m
            .iter()
            .zip(lim)
            .map(|(j, l)| {
                j.rms_error_deg
                    + 5.0 * j.rms_error_ss_deg
                    + j.rms_torque / l
                    + 100.0 * j.saturated_fraction
            })
            .sum();
        assert!((by_hand - score.cost.total).abs() < 1e-9);
    }
}

#[test]
fn digests_separate_setups_but_not_budgets() {
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let tuning = LoadedTuning::default_doc();
    let d = |o: Overrides, k| {
        TuneRun::new(&scenario, &tuning, k, &o)
            .unwrap()
            .digest()
            .to_string()
    };
    let base = d(Overrides::default(), ControllerKind::Sfc);
    assert_eq!(
        base,
        d(
            Overrides {
                generations: Some(999),
                ..Default::default()
            },
            ControllerKind::Sfc
        )
    );
    assert_ne!(
        base,
        d(
            Overrides {
                seed: Some(2),
                ..Default::default()
            },
            ControllerKind::Sfc
        )
    );
    assert_ne!(
        base,
        d(
            Overrides {
                population: Some(30),
                ..Default::default()
            },
            ControllerKind::Sfc
        )
    );
    assert_ne!(base, d(Overrides::default(), ControllerKind::Pd));
    let other = sfc_docs::LoadedScenario::parse(
        sfc_docs::fixtures::paper_scenario_no_coulomb_text(),
        "no-coulomb",
    )
    .unwrap();
    assert_ne!(
        base,
        TuneRun::new(&other, &tuning, ControllerKind::Sfc, &Overrides::default())
            .unwrap()
            .digest()
    );
}

#[test]
fn a_document_for_another_arm_is_refused() {
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let mut tuning = LoadedTuning::default_doc();
    tuning.doc.pd.joints.pop();
    match TuneRun::new(
        &scenario,
        &tuning,
        ControllerKind::Pd,
        &Overrides::default(),
    ) {
        Err(TuneError::Mismatch { message, .. }) => assert!(message.contains("pd.joints")),
        other => panic!("{other:?}"),
    }
    let _ = Encoding::Pd(PdEncoding::new(&tuning.doc.pd));
}

#[test]
fn batched_costs_equal_single_simulations_for_the_paper_arm_and_chains() {
    // The lockstep dispatch: on the two_link_arm plan (DP5, continuous) a batch of 8 runs in
    // lockstep, and its costs are bitwise those of one simulation per genome; a joint-by-joint
    // run simulates one genome at a time; a serial-chain plan of the same arm and the PUMA 560
    // run in lockstep where the processor has AVX2 (else one genome at a time).
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let tuning = LoadedTuning::default_doc();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    support::assert_lockstep_costs_are_single_costs(&scenario, &tuning, 11, &mut rng);
    let focus = Overrides {
        joint: Some(1),
        base: Some(fixtures::paper_sfc()),
        ..Overrides::default()
    };
    let run = TuneRun::new(&scenario, &tuning, ControllerKind::Sfc, &focus).unwrap();
    assert_eq!(
        run.problem(scenario.plan.two_link().unwrap()).batch_size(),
        1
    );
    let dh = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/paper-dh/scenario.json");
    let chain = sfc_docs::load_scenario(Some(dh.as_path())).unwrap();
    let run = TuneRun::new(&chain, &tuning, ControllerKind::Pd, &Overrides::default()).unwrap();
    let batch = sfc_docs::with_plan!(&chain.plan, |p| run.problem(p).batch_size());
    if sim::batch::Simd::detected() < sim::batch::Simd::Avx2 {
        assert_eq!(batch, 1);
        return;
    }
    assert_eq!(batch, 8);
    support::assert_lockstep_costs_are_single_costs(&chain, &tuning, 11, &mut rng);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/puma560");
    let puma = sfc_docs::load_scenario(Some(dir.join("scenario.json").as_path())).unwrap();
    let puma_tuning = LoadedTuning::load(Some(dir.join("tuning.json").as_path())).unwrap();
    support::assert_lockstep_costs_are_single_costs(&puma, &puma_tuning, 9, &mut rng);
}
