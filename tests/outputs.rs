//! Every JSON document a command writes (`simulate`, `compare`, `check`, `dynamics` with
//! `--json`, and the checkpoints of `tune`) validates against the schema `sfc-tune schema
//! KIND` prints for it, and each schema rejects an unknown field and a wrong format tag.

use std::path::Path;
use std::process::{Command, Stdio};

/// Runs the binary with `args`; returns its exit code and standard output.
fn run(args: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_sfc-tune"))
        .args(args)
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."))
        .stdin(Stdio::null())
        .output()
        .expect("binary runs");
    (
        o.status.code().expect("exited normally"),
        String::from_utf8(o.stdout).expect("UTF-8 output"),
    )
}

/// The schema the binary prints for `kind`, compiled.
fn validator(kind: &str) -> jsonschema::Validator {
    let (code, out) = run(&["schema", kind]);
    assert_eq!(code, 0, "schema {kind}");
    let schema: serde_json::Value = serde_json::from_str(&out).expect("schema is JSON");
    jsonschema::validator_for(&schema).expect("the schema compiles")
}

/// Runs a command writing its JSON to standard output, checks it against the `kind` schema
/// and returns the document.
fn assert_valid(kind: &str, v: &jsonschema::Validator, args: &[&str]) -> serde_json::Value {
    let (code, out) = run(args);
    assert!(code == 0 || code == 1, "{args:?}: exit {code}");
    let doc: serde_json::Value = serde_json::from_str(&out).expect("the output is JSON");
    let errors: Vec<String> = v
        .iter_errors(&doc)
        .map(|e| format!("{e} at {}", e.instance_path))
        .collect();
    assert!(
        errors.is_empty(),
        "{args:?} against the {kind} schema: {errors:?}"
    );
    assert_eq!(doc["format"], format!("sfc-tune/{kind}@1"));
    doc
}

/// The schema rejects `doc` with an unknown top-level field or another format tag.
fn assert_strict(kind: &str, v: &jsonschema::Validator, doc: &serde_json::Value) {
    let mut bad = doc.clone();
    bad["no_such_field"] = 1.into();
    assert!(!v.is_valid(&bad), "{kind}: unknown field accepted");
    let mut bad = doc.clone();
    bad["format"] = format!("sfc-tune/{kind}@2").into();
    assert!(!v.is_valid(&bad), "{kind}: wrong format accepted");
}

const P: &str = "fixtures/paper";
const U: &str = "fixtures/puma560";

#[test]
fn simulate_json_matches_the_metrics_schema() {
    let v = validator("metrics");
    let mut last = None;
    for (ctrl, scen) in [
        (format!("{P}/sfc-ff.json"), None),
        (
            format!("{P}/pd-ff-ga.json"),
            Some(format!("{P}/scenario-no-coulomb.json")),
        ),
        (
            format!("{U}/sfc-ff.json"),
            Some(format!("{U}/scenario.json")),
        ),
    ] {
        let mut args = vec!["simulate", "--controller", &ctrl, "--json", "-"];
        if let Some(s) = &scen {
            args.extend(["--scenario", s]);
        }
        last = Some(assert_valid("metrics", &v, &args));
    }
    let doc = last.unwrap();
    assert_eq!(doc["joints"].as_array().unwrap().len(), 6);
    assert_strict("metrics", &v, &doc);
    let mut bad = doc.clone();
    bad["joints"][0]["rms_error_deg"] = "small".into();
    assert!(!v.is_valid(&bad), "a string metric accepted");
    let mut bad = doc.clone();
    bad["joints"][0]["peak"] = 1.into();
    assert!(!v.is_valid(&bad), "an unknown metric accepted");
}

#[test]
fn compare_json_matches_the_comparison_schema() {
    let v = validator("comparison");
    let (a, b, c) = (
        format!("{P}/sfc-ff.json"),
        format!("{P}/pd-ff-ga.json"),
        format!("{P}/pd-ff-retuned.json"),
    );
    let doc = assert_valid("comparison", &v, &["compare", &a, &b, &c, "--json", "-"]);
    assert_eq!(doc["controllers"].as_array().unwrap().len(), 3);
    let (d, e, s) = (
        format!("{U}/sfc-ff.json"),
        format!("{U}/pd-ff.json"),
        format!("{U}/scenario.json"),
    );
    assert_valid(
        "comparison",
        &v,
        &["compare", &d, &e, "--scenario", &s, "--json", "-"],
    );
    assert_strict("comparison", &v, &doc);
    // A failed run is `joints: null` with an `error` string; both shapes validate.
    let mut failed = doc.clone();
    failed["controllers"][0]["joints"] = serde_json::Value::Null;
    failed["controllers"][0]["error"] = "diverged".into();
    assert!(v.is_valid(&failed));
}

#[test]
fn check_json_matches_the_check_schema() {
    let v = validator("check");
    let dir = tempfile::tempdir().unwrap();
    // A definition violating condition 2 (supports not increasing): violations, no analysis.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper/sfc-ff.json"),
    )
    .unwrap();
    let bad_path = dir.path().join("bad.json");
    std::fs::write(&bad_path, text.replacen("53.77", "5.1", 1)).unwrap();
    let bad_path = bad_path.to_str().unwrap().to_string();
    let (sfc, pd) = (format!("{P}/sfc-ff.json"), format!("{P}/pd-ff-ga.json"));
    let (us, uc) = (format!("{U}/sfc-ff.json"), format!("{U}/scenario.json"));
    let full = assert_valid(
        "check",
        &v,
        &[
            "check",
            &sfc,
            "--uncertainty",
            "0.1",
            "--samples",
            "400",
            "--json",
            "-",
        ],
    );
    assert!(full["certificate"]["sensitivity"].is_object());
    assert_valid("check", &v, &["check", &pd, "--json", "-"]);
    let broken = assert_valid("check", &v, &["check", &bad_path, "--json", "-"]);
    assert_eq!(broken["sectorial_conditions_hold"], false);
    assert_valid(
        "check",
        &v,
        &[
            "check",
            &us,
            "--scenario",
            &uc,
            "--samples",
            "200",
            "--json",
            "-",
        ],
    );
    assert_strict("check", &v, &full);
    // The certificate part is typed too: an unknown field deep inside is rejected.
    let mut deep = full.clone();
    deep["certificate"]["theorem"]["extra"] = true.into();
    assert!(!v.is_valid(&deep), "unknown certificate field accepted");
    let mut deep = full.clone();
    deep["joints"][0]["analysis"]["constants"]["alpha"]["extra"] = true.into();
    assert!(!v.is_valid(&deep), "unknown analysis field accepted");
}

#[test]
fn dynamics_json_matches_the_dynamics_schema() {
    let v = validator("dynamics");
    let doc = assert_valid(
        "dynamics",
        &v,
        &[
            "dynamics", "--q", "0.1,-0.2", "--qd", "0.3 0.4", "--json", "-",
        ],
    );
    assert_valid(
        "dynamics",
        &v,
        &[
            "dynamics",
            "--q",
            "0,0",
            "--qd",
            "1,1",
            "--qdd",
            "1,-1",
            "--model",
            "controller",
            "--json",
            "-",
        ],
    );
    let s = format!("{U}/scenario.json");
    assert_valid(
        "dynamics",
        &v,
        &[
            "dynamics",
            "--scenario",
            &s,
            "--q",
            "0 0 0 0 0 0",
            "--qd",
            "0 0 0 0 0 0",
            "--json",
            "-",
        ],
    );
    assert_strict("dynamics", &v, &doc);
}

#[test]
fn robustness_and_rig_metrics_json_match_their_schemas() {
    let v = validator("robustness");
    let doc = assert_valid(
        "robustness",
        &v,
        &[
            "robustness",
            "--controller",
            &format!("{P}/sfc-ff.json"),
            "--controller",
            &format!("{P}/pd-ff-ga.json"),
            "--scenario",
            "fixtures/paper-rig/scenario.json",
            "--tuning",
            "fixtures/paper-rig/tuning-robust.json",
            "--variants",
            "3",
            "--seed",
            "5",
            "--json",
            "-",
        ],
    );
    assert_eq!(doc["controllers"].as_array().unwrap().len(), 2);
    assert_strict("robustness", &v, &doc);
    // A rig's metrics carry the torque increment and the position source.
    let m = validator("metrics");
    let doc = assert_valid(
        "metrics",
        &m,
        &[
            "simulate",
            "--controller",
            &format!("{P}/sfc-ff.json"),
            "--scenario",
            "fixtures/paper-rig/scenario.json",
            "--json",
            "-",
        ],
    );
    assert!(doc["joints"][0]["rms_torque_increment_nm"].is_number());
    assert_strict("metrics", &m, &doc);
}

/// `tune --checkpoint` files of every search strategy validate against `schema checkpoint`
/// (their strategy states included), the multi-objective one against `schema
/// pareto-checkpoint`, and both schemas refuse an unknown field, another format tag and a
/// generator state of the wrong shape.
#[test]
fn checkpoints_match_their_schemas() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // The GA document: its text has no `algorithm` to replace (the embedded default is SHADE).
    let default = std::fs::read_to_string(root.join("fixtures/tuning/ga.json")).unwrap();
    let tune = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_sfc-tune"))
            .args([
                "tune",
                "--quiet",
                "--controller",
                "pd",
                "--generations",
                "2",
            ])
            .args(["--population", "8"])
            .args(args)
            .current_dir(&root)
            .stdin(Stdio::null())
            .output()
            .expect("binary runs");
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let check = |kind: &str, path: &Path, run_state: &str| {
        let v = validator(kind);
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let errors: Vec<String> = v
            .iter_errors(&doc)
            .map(|e| format!("{e} at {}", e.instance_path))
            .collect();
        assert!(errors.is_empty(), "{path:?} against {kind}: {errors:?}");
        assert_strict(kind, &v, &doc);
        let mut bad = doc.clone();
        let rng = &mut bad["runs"]["pd"]["state"]["rng"];
        assert!(rng.is_object(), "{kind}: no generator state in {run_state}");
        rng["seed"].as_array_mut().unwrap().pop();
        assert!(!v.is_valid(&bad), "{kind}: a 31-byte seed accepted");
        doc
    };
    for algorithm in ["ga", "de", "shade", "cmaes"] {
        let t = d.join(format!("{algorithm}.json"));
        let text = default.replace(
            "\"seed\": 1\n",
            &format!("\"seed\": 1, \"algorithm\": \"{algorithm}\"\n"),
        );
        assert_ne!(text, default);
        std::fs::write(&t, text).unwrap();
        let ck = d.join(format!("{algorithm}-ck.json"));
        let out = d.join(algorithm);
        tune(&[
            "--tuning",
            t.to_str().unwrap(),
            "--checkpoint",
            ck.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let doc = check("checkpoint", &ck, algorithm);
        // The strategies other than the GA checkpoint their own state too.
        let strategy = &doc["runs"]["pd"]["state"]["strategy"];
        assert_eq!(
            strategy.is_null(),
            algorithm == "ga",
            "{algorithm}: {strategy}"
        );
    }
    let ck = d.join("pareto-ck.json");
    let out = d.join("pareto");
    tune(&[
        "--objectives",
        "rms_error,rms_torque",
        "--checkpoint",
        ck.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    check("pareto-checkpoint", &ck, "nsga2");
}

#[test]
fn problem_documents_match_their_schema() {
    let v = validator("problem");
    let good = serde_json::json!({
        "format": "sfc-tune/problem@1",
        "controller": "sfc",
        "scenario": "scenario.json",
        "joint": 2,
        "base": "sfc-ff.json"
    });
    assert!(
        v.is_valid(&good),
        "{:?}",
        v.iter_errors(&good)
            .map(|e| e.to_string())
            .collect::<Vec<_>>()
    );
    // Another format tag, another kind, an unknown field: each refused by the schema.
    for bad in [
        serde_json::json!({"format": "sfc-tune/problem@2", "controller": "sfc"}),
        serde_json::json!({"format": "sfc-tune/problem@1", "controller": "lqr"}),
        serde_json::json!({"format": "sfc-tune/problem@1", "controller": "pd", "seed": 1}),
    ] {
        assert!(!v.is_valid(&bad), "{bad} passed the problem schema");
    }
}
