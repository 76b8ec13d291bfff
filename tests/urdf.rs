//! URDF arms through the binary (docs/model.md §1.4): the UR5 and the Franka Panda of the
//! PyPI package example-robot-data, loaded by `"model": "urdf"` scenarios, give the same
//! M(q), g(q), C(q, q') q' and inverse dynamics as Pinocchio (PyPI `pin`) at random states, to
//! 1e-9 relative; scenario errors name the urdf fields. The reference numbers come from
//! Pinocchio (`tests/support/pinocchio_dynamics.py`), run by the Python of
//! `SFC_TUNE_PYTHON` (.ci/run sets it to a virtual environment with pinned `pin` and
//! `example-robot-data`); without it the cross-check is skipped loudly.

use std::path::{Path, PathBuf};
use std::process::Command;

mod support;
use support::{or_skip, run_bin, simulate_metrics, write_json};

fn python() -> Option<String> {
    let py = std::env::var("SFC_TUNE_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = Command::new(&py)
        .args(["-c", "import pinocchio"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    ok.then_some(py)
}

/// A scenario for the URDF arm at `urdf` between `base` and `tip`: joints held at `hold` by a
/// quintic move of zero length (inside the joint limits), torque limits from the URDF.
fn scenario(
    dir: &Path,
    name: &str,
    urdf: &str,
    base: &str,
    tip: &str,
    hold: &[f64],
) -> std::path::PathBuf {
    let model = serde_json::json!({
        "model": "urdf",
        "urdf": {"path": urdf, "base_link": base, "tip_link": tip}
    });
    let mut plant = model.clone();
    plant["coulomb_friction"] = false.into();
    let joints: Vec<serde_json::Value> = hold
        .iter()
        .map(|q| serde_json::json!({"q0_rad": q, "qf_rad": q, "t0_s": 0.0, "tf_s": 1.0}))
        .collect();
    let doc = serde_json::json!({
        "format": "sfc-tune/scenario@1",
        "name": name,
        "plant": plant,
        "controller_model": model,
        "trajectory": {"kind": "quintic", "joints": joints},
        "initial_state": {"q_rad": hold, "qd_rad_s": vec![0.0; hold.len()]},
        "simulation": {
            "duration_s": 1.0, "step_s": 0.0025, "integrator": {"kind": "dp5"},
            "controller_mode": {"kind": "continuous"}, "steady_state_start_s": 0.5
        }
    });
    write_json(dir, &format!("{name}.json"), &doc)
}

fn list(v: &serde_json::Value) -> String {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| format!("{:?}", x.as_f64().unwrap()))
        .collect::<Vec<_>>()
        .join(",")
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn ur5_and_panda_dynamics_match_pinocchio() {
    let Some(py) = or_skip(
        python(),
        "ur5_and_panda_dynamics_match_pinocchio",
        "no Python with pinocchio (set SFC_TUNE_PYTHON; .ci/run installs pin and example-robot-data)",
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let script = support::support("pinocchio_dynamics.py");
    let o = Command::new(&py)
        .arg(&script)
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let reference: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for r in reference["robots"].as_array().unwrap() {
        let n = r["joints"].as_u64().unwrap() as usize;
        // Hold the arm mid-range (the Panda's joint 4 range excludes 0).
        let hold: Vec<f64> = match r["name"].as_str().unwrap() {
            "panda" => vec![0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0],
            _ => vec![0.0; n],
        };
        let sc = scenario(
            dir.path(),
            r["name"].as_str().unwrap(),
            r["urdf"].as_str().unwrap(),
            r["base"].as_str().unwrap(),
            r["tip"].as_str().unwrap(),
            &hold,
        );
        for s in r["states"].as_array().unwrap() {
            let out = run_bin(
                &[
                    "dynamics",
                    "--scenario",
                    sc.to_str().unwrap(),
                    "--q",
                    &list(&s["q"]),
                    "--qd",
                    &list(&s["qd"]),
                    "--qdd",
                    &list(&s["qdd"]),
                    "--json",
                    "-",
                ],
                None,
            );
            assert_eq!(out.code, 0, "{}", out.stderr);
            let d: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
            let close = |what: &str, ours: &[f64], pin: &[f64], scale: f64| {
                for (k, (a, b)) in ours.iter().zip(pin).enumerate() {
                    assert!(
                        (a - b).abs() <= 1e-9 * scale,
                        "{} {what}[{k}]: sfc-tune {a:?}, Pinocchio {b:?} (scale {scale})",
                        r["name"]
                    );
                }
            };
            let vec_scale = |v: &[f64]| v.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
            let m_pin: Vec<f64> = s["M"].as_array().unwrap().iter().flat_map(floats).collect();
            let m_ours: Vec<f64> = d["mass_matrix"]
                .as_array()
                .unwrap()
                .iter()
                .flat_map(floats)
                .collect();
            assert_eq!(m_ours.len(), n * n);
            close("M", &m_ours, &m_pin, vec_scale(&m_pin));
            for (ours, pin) in [
                ("gravity_nm", "g"),
                ("coriolis_times_qd_nm", "c"),
                ("inverse_dynamics_nm", "tau"),
            ] {
                let p = floats(&s[pin]);
                close(ours, &floats(&d[ours]), &p, vec_scale(&p));
            }
        }
    }
}

#[test]
fn urdf_scenario_errors_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("arm.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="r"><link name="a"/><link name="b"><inertial><origin xyz="0.1 0 0" rpy="0 0 0"/>
<mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<joint name="j" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/>
<limit lower="-1" upper="1" effort="10" velocity="1"/></joint></robot>"#,
    )
    .unwrap();
    // (scenario name, URDF path, tip link, what the message must say)
    let cases: [(&str, &str, &str, &[&str]); 3] = [
        (
            "bad",
            "arm.urdf",
            "b",
            &["plant.urdf", "\"j\" is prismatic"],
        ),
        (
            "missing",
            "nope.urdf",
            "b",
            &["plant.urdf.path", "nope.urdf"],
        ),
        ("tip", "arm.urdf", "c", &["plant.urdf.tip_link"]),
    ];
    for (name, path, tip, says) in cases {
        let sc = scenario(dir.path(), name, path, "a", tip, &[0.0]);
        let sc = sc.to_str().unwrap();
        let o = run_bin(
            &["dynamics", "--scenario", sc, "--q", "0", "--qd", "0"],
            None,
        );
        assert_eq!(o.code, 2, "{name}: {}", o.stderr);
        for s in says {
            assert!(o.stderr.contains(s), "{name}: {}", o.stderr);
        }
    }
}

/// The HTML that `report --scenario SCENARIO --controller CONTROLLERS... --out OUT` writes;
/// the run must succeed.
fn report_html(scenario: &Path, controllers: &[PathBuf], out: &Path) -> String {
    let mut args = vec![
        "report",
        "--scenario",
        scenario.to_str().unwrap(),
        "--controller",
    ];
    args.extend(controllers.iter().map(|c| c.to_str().unwrap()));
    args.extend(["--out", out.to_str().unwrap()]);
    let o = run_bin(&args, None);
    assert_eq!(o.code, 0, "{}", o.stderr);
    std::fs::read_to_string(out).unwrap()
}

#[test]
fn the_shipped_urdf_fixtures_reproduce_and_every_command_runs_on_them() {
    let dir = tempfile::tempdir().unwrap();
    for arm in ["ur5", "panda"] {
        let fx = support::root().join("fixtures").join(arm);
        let sc = fx.join("scenario.json");
        let sc = sc.to_str().unwrap();
        // The tuning document is init's output for the scenario, written when the embedded
        // default was the GA (fixtures/tuning/ga.json): today's output with that document's
        // search and budgets, and the description of then.
        let o = run_bin(&["init", "--scenario", sc], None);
        assert_eq!(o.code, 0, "{}", o.stderr);
        let shipped = support::read_json(&fx.join("tuning.json"));
        // init names the scenario as given; the shipped one was written from the repository root.
        let rel = format!("fixtures/{arm}/scenario.json");
        let mut now: serde_json::Value = serde_json::from_str(&o.stdout.replace(sc, &rel)).unwrap();
        let ga_path = support::root().join("fixtures/tuning/ga.json");
        let ga = support::read_json(&ga_path);
        let section = |t: &sfc_tuning::LoadedTuning| serde_json::to_value(&t.doc.ga).unwrap();
        let default = sfc_tuning::LoadedTuning::default_doc();
        assert_eq!(
            now["ga"],
            section(&default),
            "{arm}: init writes the default's search"
        );
        let text = std::fs::read_to_string(&ga_path).unwrap();
        now["ga"] = section(&sfc_tuning::LoadedTuning::parse(&text, "ga.json").unwrap());
        for kind in ["sfc", "pd"] {
            assert_eq!(now[kind]["termination"]["max_generations"], 1_000_000);
            now[kind]["termination"] = shipped[kind]["termination"].clone();
            assert_eq!(
                shipped[kind]["termination"]["max_generations"],
                ga[kind]["termination"]["max_generations"]
            );
        }
        let then = "the default cost and GA per joint, search bounds";
        now["description"] = now["description"]
            .as_str()
            .unwrap()
            .replace("the default cost per joint and search, bounds", then)
            .into();
        assert_eq!(now, shipped, "{arm}: init output differs");
        // Each tuned controller's recorded metrics are what simulate gives now.
        for ctrl in ["sfc-ff.json", "pd-ff.json"] {
            let c = fx.join(ctrl);
            let doc = support::read_json(&c);
            let m = simulate_metrics(&c, &["--scenario", sc]);
            assert_eq!(
                m["joints"], doc["provenance"]["metrics"],
                "{arm} {ctrl}: metrics differ from the tune that produced it"
            );
        }
        let sfc = fx.join("sfc-ff.json");
        let o = run_bin(&["check", sfc.to_str().unwrap(), "--scenario", sc], None);
        assert_eq!(o.code, 0, "{}", o.stderr);
        assert!(o.stdout.contains("verdict: NOT certified"), "{}", o.stdout);
        let html = dir.path().join(format!("{arm}.html"));
        let text = report_html(
            &fx.join("scenario.json"),
            &[sfc, fx.join("pd-ff.json")],
            &html,
        );
        assert!(text.contains("URDF joint frames"), "{arm} report");
    }
}

#[test]
fn the_report_of_a_urdf_arm_lists_its_joint_origins_and_axes_not_dh_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r.html");
    let root = support::root();
    let html = report_html(
        &root.join("fixtures/ur5/scenario.json"),
        &[root.join("fixtures/ur5/sfc-ff.json")],
        &out,
    );
    // The UR5 URDF's shoulder_pan_joint: <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.089159"/>,
    // <axis xyz="0 0 1"/>; the shoulder_lift_joint turns about y.
    for want in [
        "joint origins xyz [m]",
        "(0, 0, 0.0892)",
        "joint axes",
        "(0, 0, 1), (0, 1, 0)",
    ] {
        assert!(html.contains(want), "the report lacks {want:?}");
    }
    assert!(
        !html.contains("alpha [rad]"),
        "a URDF arm has no DH alpha row"
    );
    assert!(!html.contains("(0, -0, 0)"), "-0 is written as 0");
}
