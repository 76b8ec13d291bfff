//! The cost's `saturation_measure` option (docs/tuning.md §8.8): parsed and validated with the
//! field named, absent from the default document and from a re-serialised default cost, the
//! excess measure's cost the documented sum, and batched costs bitwise those of single runs.

mod support;
use rand::SeedableRng;
use sfc_docs::default_tuning_text;
use sfc_docs::ControllerDoc;
use sfc_tuning::{score_doc, LoadedTuning, SaturationMeasure};

/// The default document with the cost's measure set to `value` (a JSON literal).
fn with_measure(value: &str) -> String {
    let t = default_tuning_text();
    let from = "\"diverged_cost\": 10000.0";
    assert!(t.contains(from));
    t.replace(
        from,
        &format!("{from},\n    \"saturation_measure\": {value}"),
    )
}

#[test]
fn the_option_parses_and_a_wrong_value_names_the_field() {
    let d = LoadedTuning::default_doc();
    assert_eq!(d.doc.cost.saturation_measure, SaturationMeasure::Count);
    let x = LoadedTuning::parse(&with_measure("\"excess_rms\""), "t.json").unwrap();
    assert_eq!(x.doc.cost.saturation_measure, SaturationMeasure::ExcessRms);
    // Stating the default explicitly parses to the same document (the digest is of the
    // text, so it differs).
    let c = LoadedTuning::parse(&with_measure("\"count\""), "t.json").unwrap();
    assert_eq!(c.doc.cost, d.doc.cost);
    for bad in ["\"steps\"", "1", "null", "\"Count\""] {
        let e = LoadedTuning::parse(&with_measure(bad), "t.json")
            .err()
            .unwrap_or_else(|| panic!("{bad} accepted"))
            .to_string();
        assert!(e.contains("cost.saturation_measure"), "{bad}: {e}");
    }
}

#[test]
fn the_default_is_not_written() {
    // Outputs echo the cost: with the default measure the key must not appear, so every
    // default output keeps its bytes; the other measure is written.
    let d = LoadedTuning::default_doc();
    let s = serde_json::to_string(&d.doc.cost).unwrap();
    assert!(!s.contains("saturation_measure"), "{s}");
    let x = LoadedTuning::parse(&with_measure("\"excess_rms\""), "t.json").unwrap();
    let s = serde_json::to_string(&x.doc.cost).unwrap();
    assert!(s.contains("\"saturation_measure\":\"excess_rms\""), "{s}");
}

#[test]
fn the_excess_cost_is_the_documented_sum() {
    // PD gains high enough to saturate joint 1 at the start (Kp 700 N m/rad x 90 deg = 1,100
    // N m against 150): the two measures differ by s (sum excess - sum fraction).
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let count = LoadedTuning::default_doc();
    let excess = LoadedTuning::parse(&with_measure("\"excess_rms\""), "t.json").unwrap();
    let doc = ControllerDoc::pd_ff(vec![700.0, 95.0], vec![160.0, 44.0], None, None);
    let a = score_doc(&scenario, &count.doc.cost, &doc).unwrap();
    let b = score_doc(&scenario, &excess.doc.cost, &doc).unwrap();
    let m = a.metrics.unwrap();
    assert_eq!(&m, b.metrics.as_ref().unwrap());
    assert!(m[0].saturated_fraction > 0.0 && m[0].rms_excess_ratio > 0.0);
    let frac: f64 = m.iter().map(|j| 100.0 * j.saturated_fraction).sum();
    let exc: f64 = m.iter().map(|j| 100.0 * j.rms_excess_ratio).sum();
    assert_eq!(a.cost.saturation, frac);
    assert_eq!(b.cost.saturation, exc);
    assert!((b.cost.total - (a.cost.total - frac + exc)).abs() < 1e-12);
}

#[test]
fn batched_excess_costs_equal_single_simulations() {
    let scenario = sfc_docs::load_scenario(None).unwrap();
    let tuning = LoadedTuning::parse(&with_measure("\"excess_rms\""), "t.json").unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    support::assert_lockstep_costs_are_single_costs(&scenario, &tuning, 16, &mut rng);
}
