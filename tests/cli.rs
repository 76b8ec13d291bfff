//! Integration tests of the sfc-tune binary: `simulate`, `compare`, `eval` and `check` run as a
//! user would, in temporary directories, with exit codes and messages asserted.

use std::path::{Path, PathBuf};

mod support;
use support::{assert_refused, fixture, read_json, Out};

fn run(args: &[&str], stdin: Option<&str>) -> Out {
    support::run_bin(args, stdin)
}

/// Runs `simulate --controller CONTROLLER` followed by `extra`.
fn simulate(controller: &Path, extra: &[&str]) -> Out {
    let mut args = vec!["simulate", "--controller", controller.to_str().unwrap()];
    args.extend_from_slice(extra);
    run(&args, None)
}

/// Runs `check FILE` followed by `extra`.
fn check(file: &Path, extra: &[&str]) -> Out {
    let mut args = vec!["check", file.to_str().unwrap()];
    args.extend_from_slice(extra);
    run(&args, None)
}

/// Runs `eval --controller CONTROLLER --joint JOINT` with `input` on standard input.
fn eval(controller: &Path, joint: &str, input: &str) -> Out {
    let args = [
        "eval",
        "--controller",
        controller.to_str().unwrap(),
        "--joint",
        joint,
    ];
    run(&args, Some(input))
}

/// Writes `value` into a temp dir as `name` and returns its path (the dir lives as long as the guard).
fn write_doc(dir: &tempfile::TempDir, name: &str, value: &serde_json::Value) -> PathBuf {
    support::write_json(dir.path(), name, value)
}

fn assert_no_panic(o: &Out) {
    assert!(!o.stderr.contains("panicked"), "panic: {}", o.stderr);
}

// ---------------------------------------------------------------------------------------
// The published figure (docs/simulation.md §7): PD+ff with the GA gains, no Coulomb friction in the plant.

#[test]
fn published_pd_ff_rms_errors_are_reproduced_within_half_a_percent() {
    let o = simulate(
        &fixture("pd-ff-ga.json"),
        &[
            "--scenario",
            fixture("scenario-no-coulomb.json").to_str().unwrap(),
            "--json",
            "-",
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value = serde_json::from_str(&o.stdout).expect("--json - writes JSON only");
    let j = v["joints"].as_array().unwrap();
    let rms1 = j[0]["rms_error_deg"].as_f64().unwrap();
    let rms2 = j[1]["rms_error_deg"].as_f64().unwrap();
    // Published: 11.7759 deg and 16.3671 deg (Pizarro-Lerma et al. 2021, Section 5.3).
    assert!((rms1 / 11.7759 - 1.0).abs() < 0.005, "joint 1 RMS {rms1}");
    assert!((rms2 / 16.3671 - 1.0).abs() < 0.005, "joint 2 RMS {rms2}");
    // Published steady state: 0 and 0.0005 deg.
    assert!(j[0]["rms_error_ss_deg"].as_f64().unwrap() < 0.001);
    assert!(j[1]["rms_error_ss_deg"].as_f64().unwrap() < 0.002);
    for key in [
        "rms_error_deg",
        "rms_error_ss_deg",
        "rms_torque",
        "rms_torque_ss",
        "max_abs_torque",
        "saturated_fraction",
        "overshoot_pct",
        "rise_time_s",
        "settling_time_s",
    ] {
        assert!(j[0].get(key).is_some(), "metric {key} missing from --json");
    }
}

#[test]
fn simulate_prints_a_table_and_writes_csv_and_json_files() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out/log.csv");
    let json = dir.path().join("m.json");
    let o = simulate(
        &fixture("sfc-ff.json"),
        &[
            "--csv",
            csv.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("RMS position error"), "{}", o.stdout);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t_s,qd1_deg,q1_deg,error1_deg,tau1_nm,qd2_deg,q2_deg,error2_deg,tau2_nm"
    );
    // T = 10 s at h = 2.5 ms: samples k = 0..=4000.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4001);
    let first: Vec<f64> = rows[0].split(',').map(|x| x.parse().unwrap()).collect();
    // t = 0: qd = a = 90 deg on both joints, q = 0, error = 90 deg.
    assert_eq!(first[0], 0.0);
    assert!((first[1] - 90.0).abs() < 1e-9 && first[2] == 0.0 && (first[3] - 90.0).abs() < 1e-9);
    let last: Vec<f64> = rows[4000].split(',').map(|x| x.parse().unwrap()).collect();
    assert!((last[0] - 10.0).abs() < 1e-9);
    // Applied torques respect the actuator limits 150 and 15 N m.
    for r in &rows {
        let v: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
        assert!(v[4].abs() <= 150.0 + 1e-9 && v[8].abs() <= 15.0 + 1e-9);
    }
    let m = read_json(&json);
    assert_eq!(m["joints"].as_array().unwrap().len(), 2);
    // The paper's SFC+ff tracks: steady-state error well under a degree on both joints.
    assert!(m["joints"][0]["rms_error_ss_deg"].as_f64().unwrap() < 1.0);
    assert!(m["joints"][1]["rms_error_ss_deg"].as_f64().unwrap() < 1.0);
}

#[test]
fn compare_lays_controllers_side_by_side() {
    let o = run(
        &[
            "compare",
            fixture("sfc-ff.json").to_str().unwrap(),
            fixture("pd-ff-ga.json").to_str().unwrap(),
            fixture("pd-ff-retuned.json").to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    // Second line: the column titles (the first names the scenario).
    let header = o.stdout.lines().nth(1).unwrap();
    assert!(
        o.stdout.contains("RMS position error [deg]"),
        "{}",
        o.stdout
    );
    assert!(
        header.contains("Paper SFC+ff") && header.contains("Paper PD+ff (GA"),
        "{header}"
    );
    // One row per joint per quantity, one column per controller.
    let row = o
        .stdout
        .lines()
        .find(|l| l.trim_start().starts_with("q~1"))
        .unwrap();
    assert_eq!(row.split_whitespace().count(), 4, "{row}");

    let o = run(
        &[
            "compare",
            fixture("sfc-ff.json").to_str().unwrap(),
            fixture("pd-ff-ga.json").to_str().unwrap(),
            "--json",
            "-",
        ],
        None,
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    assert_eq!(v["controllers"].as_array().unwrap().len(), 2);
}

// ---------------------------------------------------------------------------------------
// eval

#[test]
fn eval_prints_round_trippable_phi_values_and_names_bad_lines() {
    // Points where the paper's joint-1 SFC has a closed form (Table 1, supports of docs/paper-values.md §6):
    // (0, 0) -> 0; far outside the supports both inputs are in PB: rule (2, 2) -> Y2 = 204.5;
    // x1 = 0, x2 = 500 (x2 in PB, only Z of x1): r(0, 2) = 1 -> Y1 = 82.29;
    // x1 = 6.518/2 (mu_Z = mu_PS = 0.5), x2 = 0: 0.5 * r(0,0) + 0.5 * r(1,0) -> 0.5 * 82.29.
    let input = "0 0\n1000 5000\n0 500\n# comment\n\n3.259 0\n";
    let o = eval(&fixture("sfc-ff.json"), "1", input);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let vals: Vec<f64> = o.stdout.lines().map(|l| l.parse().unwrap()).collect();
    assert_eq!(vals.len(), 4);
    assert_eq!(vals[0], 0.0);
    assert!((vals[1] - 204.5).abs() < 1e-12);
    assert!((vals[2] - 82.29).abs() < 1e-12);
    assert!((vals[3] - 41.145).abs() < 1e-9);

    let o = eval(&fixture("sfc-ff.json"), "2", "1 2\n3 oops\n");
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("line 2"), "{}", o.stderr);
    assert_eq!(
        o.stdout.lines().count(),
        1,
        "the good line before the bad one is printed"
    );

    let o = eval(&fixture("sfc-ff.json"), "3", "0 0\n");
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("--joint 3"), "{}", o.stderr);

    let o = eval(&fixture("pd-ff-ga.json"), "1", "0 0\n");
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("sfc_ff"), "{}", o.stderr);
}

#[test]
fn eval_output_round_trips_f64_exactly() {
    // The same point through eval twice must print the same shortest representation, and a
    // value parsed back must print identically (round trip).
    let o = eval(&fixture("sfc-ff.json"), "1", "1.2345678901234 -17.5\n");
    assert_eq!(o.code, 0, "{}", o.stderr);
    let s = o.stdout.trim();
    let v: f64 = s.parse().unwrap();
    assert_eq!(format!("{v}"), s);
}

// ---------------------------------------------------------------------------------------
// check

#[test]
fn check_exit_codes_valid_invalid_unreadable() {
    let o = check(&fixture("sfc-ff.json"), &[]);
    assert_eq!(o.code, 0, "{}{}", o.stdout, o.stderr);
    assert!(
        o.stdout.contains("sectorial conditions: hold"),
        "{}",
        o.stdout
    );

    let dir = tempfile::tempdir().unwrap();
    let mut v = read_json(&fixture("sfc-ff.json"));
    v["joints"][1]["position_error_supports_deg"] = serde_json::json!([5.9, 5.1, 163.5]);
    let p = write_doc(&dir, "bad.json", &v);
    let o = check(&p, &[]);
    assert_eq!(o.code, 1, "{}{}", o.stdout, o.stderr);
    assert!(o.stdout.contains("joint 2"), "{}", o.stdout);
    assert!(
        o.stdout.contains("5.9") && o.stdout.contains("5.1"),
        "{}",
        o.stdout
    );

    let o = check(&dir.path().join("missing.json"), &[]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("missing.json"), "{}", o.stderr);

    std::fs::write(dir.path().join("junk.json"), "{ not json").unwrap();
    let o = check(&dir.path().join("junk.json"), &[]);
    assert_eq!(o.code, 2);
    assert_no_panic(&o);
}

// ---------------------------------------------------------------------------------------
// Every invalid input: exit code 2, message naming file, field and rule. Never a panic.

/// Asserts an invalid-input failure: exit 2, no panic, and the file, field and rule named.
fn assert_invalid(o: &Out, file: &str, field: &str, rule: &str) {
    assert_no_panic(o);
    assert_eq!(o.code, 2, "stdout {} stderr {}", o.stdout, o.stderr);
    assert!(o.stderr.contains(file), "file not named: {}", o.stderr);
    assert!(
        o.stderr.contains(field),
        "field {field} not named: {}",
        o.stderr
    );
    assert!(
        o.stderr.to_lowercase().contains(&rule.to_lowercase()),
        "rule {rule:?} not named: {}",
        o.stderr
    );
}

/// Runs `simulate` on a modified paper SFC+ff controller and asserts the error.
fn bad_controller(modify: impl FnOnce(&mut serde_json::Value), field: &str, rule: &str) {
    let dir = tempfile::tempdir().unwrap();
    let mut v = read_json(&fixture("sfc-ff.json"));
    modify(&mut v);
    let p = write_doc(&dir, "ctrl.json", &v);
    let o = simulate(&p, &[]);
    assert_invalid(&o, "ctrl.json", field, rule);
}

/// Runs `simulate` with the paper PD+ff on a modified paper scenario and asserts the error.
fn bad_scenario(modify: impl FnOnce(&mut serde_json::Value), field: &str, rule: &str) {
    let dir = tempfile::tempdir().unwrap();
    let mut v = read_json(&fixture("scenario.json"));
    modify(&mut v);
    let p = write_doc(&dir, "scen.json", &v);
    let o = simulate(
        &fixture("pd-ff-ga.json"),
        &["--scenario", p.to_str().unwrap()],
    );
    assert_invalid(&o, "scen.json", field, rule);
}

#[test]
fn non_increasing_supports_are_rejected() {
    bad_controller(
        |v| v["joints"][1]["position_error_supports_deg"] = serde_json::json!([5.9, 5.1, 163.5]),
        "joints[1].position_error_supports_deg",
        "strictly increasing",
    );
    bad_controller(
        |v| {
            v["joints"][0]["velocity_error_supports_deg_s"] =
                serde_json::json!([122.2, 122.2, 871.8])
        },
        "joints[0].velocity_error_supports_deg_s",
        "strictly increasing",
    );
}

#[test]
fn rule_tables_that_break_a_condition_are_rejected() {
    // (joint 1's rule table in the paper's controller, the field named, the rule broken).
    let cases = [
        // Four sets per input: the number of sets must be odd.
        (
            "[[-1, -1, 0, 0], [-1, -1, 0, 1], [-1, 0, 1, 1], [0, 0, 1, 1]]",
            "joints[0].rules",
            "odd",
        ),
        // Table 1 with r(2,-2) = r(2,-1) = 1: still monotone, r(0,0) = 0 and Lemma 3 hold,
        // but r(-2, 2) = 0 != -r(2, -2) = -1.
        (
            "[[-2, -2, -1, 0, 1], [-2, -2, -1, 0, 1], [-1, -1, 0, 1, 1], [0, 0, 1, 2, 2], [0, 0, 1, 2, 2]]",
            "joints[0].rules",
            "antisymmetr",
        ),
        // The middle row, 1, -1, 0, 1, -1, is not monotone.
        (
            "[[-2, -2, -1, 0, 0], [-2, -2, -1, 0, 0], [1, -1, 0, 1, -1], [0, 0, 1, 2, 2], [0, 0, 1, 2, 2]]",
            "joints[0].rules",
            "non-decreasing",
        ),
        // A row one entry short.
        (
            "[[-2, -2, -1, 0, 0], [-2, -2, -1, 0], [-1, -1, 0, 1, 1], [0, 0, 1, 2, 2], [0, 0, 1, 2, 2]]",
            "joints[0].rules",
            "row",
        ),
        // A 3 x 3 table with supports for 5 sets.
        ("[[-1, -1, 0], [-1, 0, 1], [0, 1, 1]]", "joints[0]", "support"),
    ];
    for (rules, field, rule) in cases {
        let rules: serde_json::Value = serde_json::from_str(rules).unwrap();
        bad_controller(|v| v["joints"][0]["rules"] = rules, field, rule);
    }
}

#[test]
fn violated_lemma3_distinctness_is_rejected() {
    // Monotone, antisymmetric, r(0,0) = 0, but r(1, 0) = r(0, 0) = 0 (and r(-1,-1) = r(0,-1)).
    bad_controller(
        |v| {
            v["joints"][0]["position_error_supports_deg"] = serde_json::json!([6.5]);
            v["joints"][0]["velocity_error_supports_deg_s"] = serde_json::json!([120.0]);
            v["joints"][0]["output_singletons_nm"] = serde_json::json!([80.0]);
            v["joints"][0]["rules"] = serde_json::json!([[-1, -1, 0], [0, 0, 0], [0, 1, 1]]);
        },
        "joints[0].rules",
        "lemma 3",
    );
}

#[test]
fn nan_and_infinities_are_rejected_with_their_field() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(fixture("sfc-ff.json")).unwrap();
    for token in ["NaN", "Infinity", "-inf", "1e999"] {
        let bad = text.replacen("82.29", token, 1);
        let p = dir.path().join("ctrl.json");
        std::fs::write(&p, bad).unwrap();
        let o = simulate(&p, &[]);
        assert_refused(
            &o,
            &["ctrl.json", "joints[0].output_singletons_nm[0]", "finite"],
        );
    }
}

#[test]
fn negative_masses_and_inertias_are_rejected() {
    bad_scenario(
        |v| v["plant"]["params"]["m1_kg"] = serde_json::json!(-23.902),
        "plant.params.m1_kg",
        "positive",
    );
    bad_scenario(
        |v| v["controller_model"]["params"]["i2_kg_m2"] = serde_json::json!(-0.093),
        "controller_model.params.i2_kg_m2",
        "negative",
    );
    bad_scenario(
        |v| v["plant"]["params"]["m2_kg"] = serde_json::json!(0.0),
        "plant.params.m2_kg",
        "positive",
    );
}

#[test]
fn zero_or_negative_steps_and_end_times_not_after_start_are_rejected() {
    // (setting of `simulation`, its value, the rule broken)
    let cases = [
        ("step_s", 0.0, "positive"),
        ("step_s", -0.0025, "positive"),
        ("duration_s", 0.0, "after"),
        ("duration_s", -1.0, "after"),
    ];
    for (setting, value, rule) in cases {
        bad_scenario(
            |v| v["simulation"][setting] = serde_json::json!(value),
            &format!("simulation.{setting}"),
            rule,
        );
    }
}

#[test]
fn unknown_fields_are_rejected() {
    bad_controller(
        |v| v["joints"][0]["gain"] = serde_json::json!(1.0),
        "joints[0]",
        "unknown field",
    );
    bad_controller(
        |v| v["colour"] = serde_json::json!("red"),
        "colour",
        "unknown field",
    );
    bad_scenario(
        |v| v["plant"]["params"]["m3_kg"] = serde_json::json!(1.0),
        "plant.params",
        "unknown field",
    );
    bad_scenario(
        |v| v["simulation"]["stepsize"] = serde_json::json!(0.001),
        "simulation",
        "unknown field",
    );
}

#[test]
fn wrong_format_tags_and_kinds_are_rejected() {
    bad_controller(
        |v| v["format"] = serde_json::json!("sfc-tune/controller@9"),
        "format",
        "unsupported",
    );
    bad_controller(|v| v["kind"] = serde_json::json!("pid"), "kind", "sfc_ff");
    bad_scenario(
        |v| v["format"] = serde_json::json!("something-else"),
        "format",
        "unsupported",
    );
}

#[test]
fn bad_usage_exits_2() {
    let o = run(&["simulate"], None);
    assert_eq!(o.code, 2);
    let o = run(&["no-such-command"], None);
    assert_eq!(o.code, 2);
    let o = simulate(Path::new("/nonexistent/ctrl.json"), &[]);
    assert_eq!(o.code, 2);
    assert!(o.stderr.contains("/nonexistent/ctrl.json"), "{}", o.stderr);
}

#[test]
fn a_controller_for_the_wrong_number_of_joints_is_rejected() {
    bad_controller(
        |v| {
            let first = v["joints"][0].clone();
            v["joints"] = serde_json::json!([first]);
        },
        "joints",
        "2",
    );
}

#[test]
fn a_diverging_simulation_is_reported_not_propagated() {
    // Absurd gains with a huge step make the closed loop blow up numerically; the tool must
    // say so (exit 1) instead of printing NaN metrics.
    let dir = tempfile::tempdir().unwrap();
    let mut s = read_json(&fixture("scenario.json"));
    s["simulation"]["step_s"] = serde_json::json!(0.5);
    s["torque_limits_nm"] = serde_json::json!([1e12, 1e12]);
    let sp = write_doc(&dir, "scen.json", &s);
    let mut c = read_json(&fixture("pd-ff-ga.json"));
    c["joints"][0]["kp"] = serde_json::json!(1e9);
    c["joints"][0]["kv"] = serde_json::json!(1e9);
    let cp = write_doc(&dir, "ctrl.json", &c);
    let o = simulate(&cp, &["--scenario", sp.to_str().unwrap()]);
    assert_no_panic(&o);
    assert_eq!(o.code, 1, "{}{}", o.stdout, o.stderr);
    assert!(o.stderr.to_lowercase().contains("diverge"), "{}", o.stderr);
    assert!(!o.stdout.contains("NaN"));
}

// ---------------------------------------------------------------------------------------
// check: the full design report (issue 4)

fn check_modified(modify: impl FnOnce(&mut serde_json::Value)) -> Out {
    let dir = tempfile::tempdir().unwrap();
    let mut v = read_json(&fixture("sfc-ff.json"));
    modify(&mut v);
    let p = write_doc(&dir, "design.json", &v);
    check(&p, &[])
}

/// The FAILED line of a condition must name it.
fn assert_condition_failed(o: &Out, condition: u8) {
    assert_no_panic(o);
    assert_eq!(o.code, 1, "{}{}", o.stdout, o.stderr);
    let needle = format!("FAILED  condition {condition} ");
    assert!(
        o.stdout.contains(&needle),
        "condition {condition} not named:\n{}",
        o.stdout
    );
}

#[test]
fn check_names_each_violated_sectorial_condition() {
    // 1: even number of sets.
    let o = check_modified(|v| {
        v["joints"][0]["rules"] =
            serde_json::json!([[-1, -1, 0, 0], [-1, -1, 0, 1], [-1, 0, 1, 1], [0, 0, 1, 1]])
    });
    assert_condition_failed(&o, 1);
    // 2: supports not strictly increasing.
    let o = check_modified(|v| {
        v["joints"][1]["position_error_supports_deg"] = serde_json::json!([5.9, 5.1, 163.5])
    });
    assert_condition_failed(&o, 2);
    assert!(o.stdout.contains("5.9 then 5.1"), "{}", o.stdout);
    // 4: non-monotone consequents.
    let o = check_modified(|v| {
        v["joints"][0]["rules"] = serde_json::json!([
            [-2, -2, -1, 0, 0],
            [-2, -2, -1, 0, 0],
            [1, -1, 0, 1, -1],
            [0, 0, 1, 2, 2],
            [0, 0, 1, 2, 2]
        ])
    });
    assert_condition_failed(&o, 4);
    // 4: r(0,0) != 0 (the rest kept monotone).
    let o = check_modified(|v| {
        v["joints"][0]["rules"] = serde_json::json!([
            [-2, -2, -1, 0, 0],
            [-2, -2, -1, 0, 0],
            [-1, -1, 1, 1, 1],
            [0, 0, 1, 2, 2],
            [0, 0, 1, 2, 2]
        ])
    });
    assert_condition_failed(&o, 4);
    // 5: Lemma 3 distinctness.
    let o = check_modified(|v| {
        v["joints"][0]["position_error_supports_deg"] = serde_json::json!([6.5]);
        v["joints"][0]["velocity_error_supports_deg_s"] = serde_json::json!([120.0]);
        v["joints"][0]["output_singletons_nm"] = serde_json::json!([80.0]);
        v["joints"][0]["rules"] = serde_json::json!([[-1, -1, 0], [0, 0, 0], [0, 1, 1]]);
    });
    assert_condition_failed(&o, 5);
    // 6: an inference that is neither product nor minimum.
    let o = check_modified(|v| v["joints"][0]["inference"] = serde_json::json!("maximum"));
    assert_condition_failed(&o, 6);
}

#[test]
fn check_reports_a_failing_property_on_a_valid_sfc() {
    // Identical rows [-1, 0, 1]: every sectorial condition holds, but phi does not depend on
    // q~', so x2 [phi(x1,x2) - phi(x1,0)] > 0 of P3 (22) fails.
    let o = check_modified(|v| {
        v["joints"][0]["position_error_supports_deg"] = serde_json::json!([6.5]);
        v["joints"][0]["velocity_error_supports_deg_s"] = serde_json::json!([120.0]);
        v["joints"][0]["output_singletons_nm"] = serde_json::json!([80.0]);
        v["joints"][0]["rules"] = serde_json::json!([[-1, 0, 1], [-1, 0, 1], [-1, 0, 1]]);
    });
    assert_no_panic(&o);
    assert_eq!(o.code, 1, "{}{}", o.stdout, o.stderr);
    let line = o
        .stdout
        .lines()
        .find(|l| l.contains("joint 1: FAILED") && l.contains("P3"))
        .unwrap_or_else(|| panic!("no failed P3 line:\n{}", o.stdout));
    assert!(line.contains("(22)"), "{line}");
    assert!(
        o.stdout.contains("sectorial conditions: hold"),
        "{}",
        o.stdout
    );
}

#[test]
fn check_of_the_paper_sfc_reports_inert_parameters_constants_and_the_theorem() {
    let o = check(
        &fixture("sfc-ff.json"),
        &["--uncertainty", "0.1", "--json", "-"],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    let deg = std::f64::consts::PI / 180.0;
    // docs/paper-values.md §6 values; closed forms for Table 1 (phi depends on each input only through mu_Z):
    // alpha = min(Y1, Y2 - Y1), rho = (Y2 - Y1) / P1[rad], zeta = (Y2 - Y1) / P1'[rad/s].
    let published = [
        ((82.29, 204.5), 6.518, 122.2),
        ((15.0, 180.0), 5.982, 153.8),
    ];
    for (j, ((y1, y2), p1, p1v)) in published.iter().enumerate() {
        let c = &v["joints"][j]["analysis"]["constants"];
        let rel = |key: &str, want: f64| {
            let got = c[key]["value"].as_f64().unwrap();
            assert!(
                (got / want - 1.0).abs() < 1e-9,
                "joint {} {key}: {got} vs {want}",
                j + 1
            );
        };
        rel("alpha", f64::min(*y1, y2 - y1));
        rel("rho", (y2 - y1) / (p1 * deg));
        rel("zeta", (y2 - y1) / (p1v * deg));
        rel("delta", *y2);
        let inert: Vec<(String, String)> = v["joints"][j]["analysis"]["inert"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                (
                    p["field"].as_str().unwrap().to_string(),
                    p["name"].as_str().unwrap().to_string(),
                )
            })
            .collect();
        for field in ["x1_supports", "x2_supports"] {
            for name in ["P2", "P3"] {
                assert!(
                    inert.contains(&(field.to_string(), name.to_string())),
                    "joint {}: {field} {name} not reported inert: {inert:?}",
                    j + 1
                );
            }
        }
        assert_eq!(inert.len(), 4, "{inert:?}");
    }
    let cert = &v["certificate"];
    assert!(cert["robot"]["lambda_min_m"]["value"].as_f64().unwrap() > 0.0);
    // The theorem's verdict and margins are present, whichever way they fall.
    assert!(cert["theorem"]["certified"].is_boolean());
    assert!(!cert["theorem"]["conditions"].as_array().unwrap().is_empty());
    assert!(cert["sensitivity"]["fraction"].as_f64().unwrap() == 0.1);

    let o = check(&fixture("sfc-ff.json"), &[]);
    for section in [
        "Sectorial conditions",
        "Properties",
        "Constants",
        "Inert parameters",
        "Robot constants",
        "Theorem 1",
        "Sensitivity",
    ] {
        assert!(
            o.stdout.contains(&format!("== {section}")),
            "section {section} missing"
        );
    }
    assert!(
        o.stdout.contains("ESTIMATES"),
        "robot constants must be labelled estimates"
    );
}

#[test]
fn require_certificate_follows_the_theorem_verdict() {
    let o = check(&fixture("sfc-ff.json"), &["--json", "-"]);
    let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    let certified = v["certificate"]["theorem"]["certified"].as_bool().unwrap();
    let o = check(&fixture("sfc-ff.json"), &["--require-certificate"]);
    assert_eq!(o.code, if certified { 0 } else { 1 }, "{}", o.stdout);
    let o = check(&fixture("sfc-ff.json"), &["--uncertainty", "1.5"]);
    assert_eq!(o.code, 2);
}

#[test]
fn simulate_and_compare_write_svg_figures() {
    let dir = tempfile::tempdir().unwrap();
    let sim_dir = dir.path().join("sim");
    let o = simulate(
        &fixture("sfc-ff.json"),
        &["--plot", sim_dir.to_str().unwrap()],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    let cmp_dir = dir.path().join("cmp");
    let o = run(
        &[
            "compare",
            fixture("sfc-ff.json").to_str().unwrap(),
            fixture("pd-ff-ga.json").to_str().unwrap(),
            "--plot",
            cmp_dir.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    // compare's figures carry a prefix, so the two commands can share a directory.
    for (d, prefix) in [(&sim_dir, ""), (&cmp_dir, "compare-")] {
        for j in 1..=2 {
            for what in ["position", "error", "torque"] {
                let p = d.join(format!("{prefix}joint{j}-{what}.svg"));
                let svg =
                    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                assert!(
                    svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
                    "{}",
                    p.display()
                );
            }
        }
    }
    // One curve per controller: both names appear in the comparison's legend.
    let svg = std::fs::read_to_string(cmp_dir.join("compare-joint1-error.svg")).unwrap();
    assert!(
        svg.contains("Paper SFC+ff") && svg.contains("Paper PD+ff"),
        "legend lacks a controller"
    );
}

#[test]
fn every_fixture_validates_against_the_schema_the_binary_prints() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let cases: [(&str, Vec<PathBuf>); 3] = [
        (
            "controller",
            vec![
                fixture("sfc-ff.json"),
                fixture("pd-ff-ga.json"),
                fixture("pd-ff-retuned.json"),
                root.join("puma560/sfc-ff.json"),
                root.join("puma560/pd-ff.json"),
            ],
        ),
        (
            "scenario",
            vec![
                fixture("scenario.json"),
                fixture("scenario-no-coulomb.json"),
                root.join("puma560/scenario.json"),
                root.join("paper-dh/scenario.json"),
            ],
        ),
        (
            "tuning",
            vec![
                root.join("tuning/default.json"),
                root.join("tuning/ga.json"),
                root.join("puma560/tuning.json"),
            ],
        ),
    ];
    for (which, files) in cases {
        let o = run(&["schema", which], None);
        assert_eq!(o.code, 0, "{}", o.stderr);
        let schema: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
        let validator = jsonschema::validator_for(&schema).expect("the schema compiles");
        for f in files {
            let doc = read_json(&f);
            let errors: Vec<String> = validator.iter_errors(&doc).map(|e| e.to_string()).collect();
            assert!(
                errors.is_empty(),
                "{} against the {which} schema: {errors:?}",
                f.display()
            );
        }
        // And a document with an unknown field does not validate.
        let mut bad = read_json(&match which {
            "controller" => fixture("sfc-ff.json"),
            "scenario" => fixture("scenario.json"),
            _ => root.join("tuning/default.json"),
        });
        bad["no_such_field"] = serde_json::json!(1);
        assert!(!validator.is_valid(&bad), "{which}: unknown field accepted");
    }
}

#[test]
fn adaptive_integration_through_coulomb_friction_gives_up_instead_of_crawling() {
    // DP45 with a tiny h_min on the Coulomb plant: the sgn(q') chatter of a sticking joint
    // would take billions of steps; the run must stop with a clear error (exit 1).
    let dir = tempfile::tempdir().unwrap();
    let mut s = read_json(&fixture("scenario.json"));
    s["simulation"]["integrator"] =
        serde_json::json!({"kind": "dp45", "rtol": 1e-8, "atol": 1e-10, "h_min_s": 1e-15});
    let sp = write_doc(&dir, "scen.json", &s);
    let t0 = std::time::Instant::now();
    let o = simulate(
        &fixture("pd-ff-ga.json"),
        &["--scenario", sp.to_str().unwrap()],
    );
    assert_no_panic(&o);
    assert_eq!(o.code, 1, "{}{}", o.stdout, o.stderr);
    assert!(o.stderr.contains("adaptive"), "{}", o.stderr);
    assert!(t0.elapsed().as_secs() < 60, "took {:?}", t0.elapsed());
}
