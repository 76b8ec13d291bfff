//! Loading and validation errors of the input documents: every error names the file, the
//! field (a dotted path) and the violated rule.

use crate::{load_controller, load_scenario, ControllerDoc, DocError, LoadedScenario};

const SFC: &str = include_str!("../../../fixtures/paper/sfc-ff.json");
const PD: &str = include_str!("../../../fixtures/paper/pd-ff-ga.json");
const SCENARIO: &str = include_str!("../../../fixtures/paper/scenario.json");

fn controller_err(text: &str) -> DocError {
    ControllerDoc::parse(text, "ctrl.json").expect_err("must be rejected")
}

fn scenario_err(text: &str) -> DocError {
    match LoadedScenario::parse(text, "scen.json") {
        Ok(_) => panic!("must be rejected"),
        Err(e) => e,
    }
}

/// Asserts the error's field and that its message contains every one of `words`, and that
/// it displays as `SOURCE: FIELD: MESSAGE`.
fn assert_names(e: &DocError, source: &str, field: &str, words: &[&str]) {
    assert_eq!(e.source_name, source, "{e}");
    assert_eq!(e.field, field, "{e}");
    for w in words {
        assert!(e.message.contains(w), "{e}: lacks {w:?}");
    }
    let shown = e.to_string();
    if field.is_empty() {
        assert_eq!(shown, format!("{source}: {}", e.message));
    } else {
        assert_eq!(shown, format!("{source}: {field}: {}", e.message));
    }
}

#[test]
fn the_fixtures_load() {
    ControllerDoc::parse(SFC, "sfc.json").unwrap();
    ControllerDoc::parse(PD, "pd.json").unwrap();
    assert!(LoadedScenario::parse(SCENARIO, "scen.json").is_ok());
}

#[test]
fn an_unreadable_file_names_the_file() {
    let e = load_controller(std::path::Path::new("/no/such/ctrl.json")).unwrap_err();
    assert_names(&e, "/no/such/ctrl.json", "", &["cannot read file"]);
    let Err(e) = load_scenario(Some(std::path::Path::new("/no/such/scen.json"))) else {
        panic!("a missing scenario loaded");
    };
    assert_names(&e, "/no/such/scen.json", "", &["cannot read file"]);
}

#[test]
fn syntax_errors_name_the_field_they_sit_in() {
    let e = controller_err(&SFC[..SFC.len() / 2]);
    assert!(e.field.starts_with("joints[0]."), "{e}");
    assert!(e.message.starts_with("not valid JSON: EOF"), "{e}");
    let e = controller_err(&SFC.replacen("53.77", "NaN", 1));
    assert_names(
        &e,
        "ctrl.json",
        "joints[0].position_error_supports_deg[1]",
        &["must be a finite number", "NaN", "line 12"],
    );
    assert_names(
        &controller_err("[1, 2]"),
        "ctrl.json",
        "",
        &["must be a JSON object"],
    );
}

#[test]
fn structural_errors_name_the_field_and_the_rule() {
    assert_names(
        &controller_err(&SFC.replacen("controller@1", "controller@9", 1)),
        "ctrl.json",
        "format",
        &[
            "unsupported format",
            "controller@9",
            "expected \"sfc-tune/controller@1\"",
        ],
    );
    assert_names(
        &controller_err(&SFC.replacen("\"rules\"", "\"gain\": 1, \"rules\"", 1)),
        "ctrl.json",
        "joints[0].gain",
        &["unknown field `gain`", "position_error_supports_deg"],
    );
    assert_names(
        &controller_err(&PD.replacen("70.7137", "\"big\"", 1)),
        "ctrl.json",
        "joints[0].kp",
        &["wrong type", "expected f64"],
    );
    assert_names(
        &controller_err(&SFC.replacen("\"sfc_ff\"", "\"pid\"", 1)),
        "ctrl.json",
        "kind",
        &["\"sfc_ff\" or \"pd_ff\"", "pid"],
    );
    assert_names(
        &scenario_err(&SCENARIO.replacen("\"duration_s\"", "\"duration\"", 1)),
        "scen.json",
        "simulation.duration",
        &["unknown field `duration`", "duration_s"],
    );
}

#[test]
fn content_errors_name_the_joint_and_the_violated_condition() {
    assert_names(
        &controller_err(&SFC.replacen("53.77", "5.1", 1)),
        "ctrl.json",
        "joints[0].position_error_supports_deg",
        &[
            "joint 1",
            "strictly increasing",
            "6.518 then 5.1",
            "sectorial condition 2",
        ],
    );
    assert_names(
        &controller_err(&PD.replacen("70.7137", "-1", 1)),
        "ctrl.json",
        "joints[0].kp",
        &["joint 1", "must be positive", "-1"],
    );
    assert_names(
        &scenario_err(&SCENARIO.replacen("23.902", "-1", 1)),
        "scen.json",
        "plant.params.m1_kg",
        &["must be positive", "-1"],
    );
    assert_names(
        &scenario_err(&SCENARIO.replacen("\"step_s\": 0.0025", "\"step_s\": 0", 1)),
        "scen.json",
        "simulation.step_s",
        &["must be positive", "got 0"],
    );
}

#[test]
fn the_lenient_parse_reports_every_bad_joint_and_keeps_the_document() {
    let text = PD.replacen("70.7137", "-1", 1).replacen("4.377", "0", 1);
    let (doc, problems) = ControllerDoc::parse_lenient(&text, "pd.json").unwrap();
    assert_eq!(doc.kind(), "pd_ff");
    let fields: Vec<&str> = problems.iter().map(|p| p.field.as_str()).collect();
    assert_eq!(fields, ["joints[0].kp", "joints[1].kv"]);
    // A structural problem is still the error.
    assert!(ControllerDoc::parse_lenient("{}", "pd.json").is_err());
}

#[test]
fn spec_fields_map_to_document_fields() {
    assert_eq!(
        crate::doc_field("x1_supports"),
        "position_error_supports_deg"
    );
    assert_eq!(
        crate::doc_field("x2_supports"),
        "velocity_error_supports_deg_s"
    );
    assert_eq!(crate::doc_field("singletons"), "output_singletons_nm");
    assert_eq!(crate::doc_field("rules"), "rules");
}

#[test]
fn the_output_schemas_require_their_format_tags() {
    for (schema, tag) in [
        (crate::metrics_schema(), crate::METRICS_FORMAT),
        (crate::comparison_schema(), crate::COMPARISON_FORMAT),
        (crate::check_schema(), crate::CHECK_FORMAT),
        (crate::dynamics_schema(), crate::DYNAMICS_FORMAT),
    ] {
        assert_eq!(schema["properties"]["format"]["const"], tag);
        assert_eq!(schema["additionalProperties"], false, "{tag}");
        assert!(schema["title"].as_str().unwrap().contains(tag));
        jsonschema::validator_for(&schema).expect("compiles");
    }
}

#[test]
fn the_comparison_is_written_with_sorted_keys() {
    let doc = crate::ComparisonDoc::new(
        "paper".into(),
        vec![crate::ComparisonEntry {
            controller: "a".into(),
            file: "a.json".into(),
            joints: None,
            error: Some("diverged".into()),
        }],
    );
    let text = serde_json::to_string(&doc.to_value()).unwrap();
    assert_eq!(
        text,
        r#"{"controllers":[{"controller":"a","error":"diverged","file":"a.json","joints":null}],"format":"sfc-tune/comparison@1","scenario":"paper"}"#
    );
}

#[test]
fn simulator_settings_are_reported_with_their_document_fields() {
    // The simulator names its own settings (`mode.period`, `integrator.h_min`); the loader
    // reports them as the scenario spells them.
    let sampled = SCENARIO.replace(
        r#""kind": "continuous""#,
        r#""kind": "sampled", "period_s": 0.001"#,
    );
    assert_names(
        &scenario_err(&sampled),
        "scen.json",
        "simulation.controller_mode.period_s",
        &["whole multiple of the step"],
    );
    let dp45 = SCENARIO.replace(
        r#""kind": "dp5""#,
        r#""kind": "dp45", "rtol": 1e-6, "atol": 1e-8, "h_min_s": 0.01"#,
    );
    assert_names(
        &scenario_err(&dp45),
        "scen.json",
        "simulation.integrator.h_min_s",
        &["at most the step"],
    );
}
