//! Integration tests of the rig and of robust tuning through the real binary
//! (docs/rig.md §9.3, §9.6): scenario validation, robust tunes that do not depend on the
//! thread count, `robustness` against an independent recomputation of the cost.

use std::path::Path;

mod support;
use support::{read_json, root, run_bin, simulate_metrics, write_json, Out};

fn rig_scenario() -> serde_json::Value {
    read_json(&root().join("fixtures/paper-rig/scenario.json"))
}

fn robust_tuning() -> serde_json::Value {
    read_json(&root().join("fixtures/paper-rig/tuning-robust.json"))
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn expect_error(o: &Out, needle: &str) {
    assert_eq!(o.code, 2, "stdout {}\nstderr {}", o.stdout, o.stderr);
    assert!(
        o.stderr.contains(needle),
        "missing {needle:?} in {}",
        o.stderr
    );
}

/// `sfc-tune robustness` of the paper's SFC+ff design on the paper rig scenario with the
/// tuning document `tuning`, `variants` variants drawn with `seed`, then `extra` arguments.
fn robustness_on_rig(tuning: &Path, variants: &str, seed: &str, extra: &[&str]) -> Out {
    let sc = root().join("fixtures/paper-rig/scenario.json");
    let ctrl = root().join("fixtures/paper/sfc-ff.json");
    support::robustness(&[&ctrl], &sc, tuning, variants, seed, extra)
}

/// An edit of a scenario document.
type Edit = Box<dyn Fn(&mut serde_json::Value)>;

#[test]
fn rig_errors_name_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let ctrl = root().join("fixtures/paper/sfc-ff.json");
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|s| s["rig"]["joints"][1]["dac_bits"] = 0.into()),
            "rig.joints[1].dac_bits: must be in 1..=52, got 0",
        ),
        (
            Box::new(|s| s["rig"]["joints"][0]["amplifier_gain"] = (-1.0).into()),
            "rig.joints[0].amplifier_gain",
        ),
        (
            Box::new(|s| {
                s["rig"]["joints"][0]["velocity"]["cutoff_rad_s"] = 0.0.into();
            }),
            "rig.joints[0].velocity.cutoff_rad_s",
        ),
        (
            Box::new(|s| s["rig"]["delay_samples"] = 0.5.into()),
            "rig.delay_samples",
        ),
        (
            Box::new(|s| {
                s["rig"]["joints"].as_array_mut().unwrap().pop();
            }),
            "rig.joints: must have one entry per joint (2), got 1",
        ),
        (
            Box::new(|s| {
                s["simulation"]["controller_mode"] = serde_json::json!({"kind": "continuous"});
            }),
            "need a sampled controller",
        ),
        (
            Box::new(|s| s["rig"]["joints"][0]["encoder"]["count"] = 5.into()),
            "unknown field `count`",
        ),
    ];
    for (k, (edit, needle)) in cases.into_iter().enumerate() {
        let mut s = rig_scenario();
        edit(&mut s);
        let f = write_json(d, &format!("s{k}.json"), &s);
        let o = run_bin(
            &[
                "simulate",
                "--controller",
                path(&ctrl),
                "--scenario",
                path(&f),
            ],
            None,
        );
        expect_error(&o, needle);
        assert!(o.stderr.contains(&format!("s{k}.json")), "{}", o.stderr);
    }
}

/// A small robust tuning: `variants` variants, the default cost without rig terms.
fn small_robust(d: &Path, variants: usize) -> std::path::PathBuf {
    let mut t = robust_tuning();
    t["robust"]["variants"] = variants.into();
    write_json(d, "t.json", &t)
}

#[test]
fn robust_tune_is_byte_identical_for_1_and_2_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let t = small_robust(d, 3);
    let sc = root().join("fixtures/paper-rig/scenario.json");
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out = d.join(format!("out{threads}"));
        let o = run_bin(
            &[
                "tune",
                "--scenario",
                path(&sc),
                "--tuning",
                path(&t),
                "--population",
                "8",
                "--generations",
                "2",
                "--threads",
                threads,
                "--quiet",
                "--out",
                path(&out),
            ],
            None,
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        outs.push((o.stdout, std::fs::read(out.join("sfc-ff.json")).unwrap()));
    }
    assert_eq!(outs[0], outs[1]);
    let doc: serde_json::Value = serde_json::from_slice(&outs[0].1).unwrap();
    let p = &doc["provenance"];
    assert_eq!(p["robust"]["variants"], 3);
    assert!(p["gains"]["kp_nm_rad"].as_array().unwrap().len() == 2);
    assert!(doc["name"]
        .as_str()
        .unwrap()
        .contains("robust over 3 plant variants"));
    // The GA minimised the aggregate over the variants, not the nominal cost.
    assert_ne!(p["robust"]["aggregate_cost"], p["cost"]);
}

#[test]
fn robust_tuning_errors_name_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let sc = root().join("fixtures/paper-rig/scenario.json");
    // `tune` with `tuning` (on `scenario`, else the embedded one) into the temporary directory.
    let tune = |tuning: &Path, scenario: Option<&Path>| {
        let out = d.join("out");
        let mut args = vec![
            "tune",
            "--tuning",
            path(tuning),
            "--quiet",
            "--out",
            path(&out),
        ];
        if let Some(s) = scenario {
            args.extend(["--scenario", path(s)]);
        }
        run_bin(&args, None)
    };
    let mut t = robust_tuning();
    t["robust"]["variants"] = 0.into();
    expect_error(
        &tune(&write_json(d, "a.json", &t), Some(&sc)),
        "robust.variants",
    );
    let mut t = robust_tuning();
    t["robust"]["parameters"][2]["relative"] = serde_json::json!([0.5, 0.1]);
    expect_error(
        &tune(&write_json(d, "b.json", &t), Some(&sc)),
        "robust.parameters[2].relative",
    );
    // Amplifier gains and delays perturb a rig: the continuous paper scenario has none.
    let o = tune(&small_robust(d, 2), None);
    expect_error(
        &o,
        "robust.parameters[3]: amplifier_gain perturbs the scenario's rig",
    );
}

#[test]
fn robustness_of_unperturbed_variants_is_the_cost_of_simulate() {
    // Perturbations of zero width: every variant is the nominal rig scenario, so each cost
    // must equal J recomputed here from `simulate --json` with the weights of the document
    // (docs/tuning.md §8.8): sum a e + b e_ss + c tau/L + s sat + d dtau/L.
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mut t = robust_tuning();
    t["cost"].as_object_mut().unwrap().remove("gain_cap");
    t["robust"]["parameters"] = serde_json::json!([{"name": "mass", "relative": [0.0, 0.0]}, {"name": "amplifier_gain", "values": [1.0]}]);
    let tf = write_json(d, "t.json", &t);
    let sc = root().join("fixtures/paper-rig/scenario.json");
    let ctrl = root().join("fixtures/paper/sfc-ff.json");
    let o = robustness_on_rig(&tf, "3", "9", &["--json", "-"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let r: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    let m = simulate_metrics(&ctrl, &["--scenario", path(&sc)]);
    assert_eq!(m["positions_from"], "measured");
    let c = &t["cost"];
    let w = |k: &str, j: usize| c[k][j].as_f64().unwrap();
    let lim = [150.0, 15.0];
    let mut want = 0.0;
    for j in 0..2 {
        let x = &m["joints"][j];
        let g = |k: &str| x[k].as_f64().unwrap();
        want += w("rms_error_weight", j) * g("rms_error_deg")
            + w("rms_error_ss_weight", j) * g("rms_error_ss_deg")
            + w("rms_torque_weight", j) * g("rms_torque") / lim[j]
            + w("saturation_weight", j) * g("saturated_fraction")
            + w("torque_increment_weight", j) * g("rms_torque_increment_nm") / lim[j];
    }
    let entry = &r["controllers"][0];
    for cost in entry["costs"].as_array().unwrap() {
        let got = cost.as_f64().unwrap();
        assert!((got - want).abs() <= 1e-12 * want, "{got} vs {want}");
    }
    assert_eq!(entry["diverged"], 0);
    assert_eq!(r["variants"], 3);
}

#[test]
fn robustness_needs_perturbations_and_warns_on_the_tuning_seed() {
    let ctrl = root().join("fixtures/paper/sfc-ff.json");
    let o = run_bin(
        &["robustness", "--controller", path(&ctrl), "--seed", "1"],
        None,
    );
    expect_error(&o, "no robust section");
    let t = root().join("fixtures/paper-rig/tuning-robust.json");
    let o = robustness_on_rig(&t, "4", "1", &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stderr.contains("not held-out"), "{}", o.stderr);
    assert!(o.stdout.contains("p90"), "{}", o.stdout);
}

#[test]
fn the_shipped_paper_rig_designs_reproduce_byte_for_byte() {
    // The README's commands, run from the repository root into a temporary directory: every
    // file equals the one in fixtures/paper-rig/ (the provenance records the relative paths).
    let tmp = tempfile::tempdir().unwrap();
    for kind in ["nominal", "robust"] {
        let out = tmp.path().join(kind);
        let o = support::run_cmd(
            {
                let mut c = support::bin();
                c.current_dir(root()).args([
                    "tune",
                    "--scenario",
                    "fixtures/paper-rig/scenario.json",
                    "--tuning",
                    &format!("fixtures/paper-rig/tuning-{kind}.json"),
                    "--quiet",
                    "--out",
                    path(&out),
                ]);
                c
            },
            None,
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        for f in [
            "sfc-ff.json",
            "pd-ff.json",
            "history-sfc.csv",
            "history-pd.csv",
        ] {
            let want = std::fs::read(root().join("fixtures/paper-rig").join(kind).join(f)).unwrap();
            let got = std::fs::read(out.join(f)).unwrap();
            assert!(
                got == want,
                "fixtures/paper-rig/{kind}/{f} differs from a rerun"
            );
        }
    }
}
