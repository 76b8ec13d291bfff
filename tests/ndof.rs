//! Integration tests of the n-DOF toolkit through the real binary: `dynamics` of the paper's
//! arm as a DH chain against its closed form, the PUMA 560 tracking under the shipped tuned
//! controllers, a small deterministic `tune` on the PUMA, joint-by-joint tuning, the quintic
//! trajectory, and invalid n-DOF documents (exit 2 naming the field).

use serde_json::{json, Value};
use std::path::{Path, PathBuf};

mod support;
use support::{assert_refused, read_json, root, write_json, Out};

fn fixture(rel: &str) -> PathBuf {
    root().join("fixtures").join(rel)
}

fn run(args: &[&str]) -> Out {
    support::run_bin(args, None)
}

fn ok(o: &Out) {
    assert_eq!(o.code, 0, "stdout:\n{}\nstderr:\n{}", o.stdout, o.stderr);
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `simulate --scenario SCENARIO --controller CONTROLLER` and `extra`.
fn simulate_on(scenario: &Path, controller: &Path, extra: &[&str]) -> Out {
    let mut args = vec![
        "simulate",
        "--scenario",
        path(scenario),
        "--controller",
        path(controller),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

fn dynamics(scenario: Option<&Path>, q: &str, qd: &str, qdd: &str) -> Value {
    let mut args = vec![
        "dynamics", "--q", q, "--qd", qd, "--qdd", qdd, "--json", "-",
    ];
    if let Some(s) = scenario {
        args.extend(["--scenario", path(s)]);
    }
    let o = run(&args);
    ok(&o);
    serde_json::from_str(&o.stdout).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        _ => panic!("not numeric: {v}"),
    }
}

#[test]
fn dynamics_of_the_paper_dh_chain_equal_the_closed_form() {
    let dh = fixture("paper-dh/scenario.json");
    let states = [
        ("0.3,-0.7", "1.1 0.4", "0.5,-2"),
        ("0, 0", "0,0", "0,0"),
        ("-2.5 1.9", "-3.0 4.5", "10 -7"),
        ("3.1,-3.1", "0.01,-0.02", "-0.3,0.2"),
    ];
    for (q, qd, qdd) in states {
        let a = dynamics(Some(&dh), q, qd, qdd);
        let b = dynamics(None, q, qd, qdd);
        assert_eq!(a["joints"], 2);
        for key in [
            "mass_matrix",
            "coriolis_times_qd_nm",
            "gravity_nm",
            "viscous_friction_nm",
            "inverse_dynamics_nm",
        ] {
            let (x, y) = (floats(&a[key]), floats(&b[key]));
            assert_eq!(x.len(), y.len(), "{key}");
            for (u, v) in x.iter().zip(&y) {
                assert!(
                    (u - v).abs() <= 1e-12 * (1.0 + v.abs()),
                    "{key} at q={q} qd={qd} qdd={qdd}: chain {u} vs closed form {v}"
                );
            }
        }
    }
    // A hand value of the closed form (docs/model.md §1.1) at q = 0, q' = 0, q'' = 0: g1 = (m1 lc1 +
    // m2 l1) g sin 0 = 0 and M11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2) + I1 + I2.
    let z = dynamics(Some(&dh), "0 0", "0 0", "0 0");
    let m11 = 23.902 * 0.091f64.powi(2)
        + 3.88 * (0.45f64.powi(2) + 0.048f64.powi(2) + 2.0 * 0.45 * 0.048)
        + 1.266
        + 0.093;
    let m = floats(&z["mass_matrix"]);
    assert!((m[0] - m11).abs() < 1e-12, "{} vs {m11}", m[0]);
    assert!(floats(&z["gravity_nm"]).iter().all(|g| g.abs() < 1e-12));
}

#[test]
fn dynamics_rejects_the_wrong_number_of_values() {
    let puma = fixture("puma560/scenario.json");
    let o = run(&[
        "dynamics",
        "--scenario",
        path(&puma),
        "--q",
        "0,0,0,0,0",
        "--qd",
        "0,0,0,0,0,0",
    ]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("--q") && o.stderr.contains("6 joints"),
        "{}",
        o.stderr
    );
    let o = run(&["dynamics", "--q", "0,x", "--qd", "0,0"]);
    assert_refused(&o, &["\"x\""]);
    // PUMA 560 gravity at the toolbox's qs = (0, 0, -pi/2, 0, 0, 0), derived by hand in
    // fixtures/puma560/README.md and printed by Corke's p560.gravload(qs):
    // (0, 46.0069, 8.7722, 0, 0.0283, 0) N m.
    let o = run(&[
        "dynamics",
        "--scenario",
        path(&puma),
        "--q",
        "0 0 -1.5707963267948966 0 0 0",
        "--qd",
        "0 0 0 0 0 0",
        "--json",
        "-",
    ]);
    ok(&o);
    let v: Value = serde_json::from_str(&o.stdout).unwrap();
    let g = floats(&v["gravity_nm"]);
    let expect = [0.0, 46.0069, 8.7722, 0.0, 0.0283, 0.0];
    for (a, b) in g.iter().zip(expect) {
        assert!((a - b).abs() < 5e-4, "{g:?}");
    }
}

fn ss_rms(controller: &Path) -> Vec<f64> {
    let o = simulate_on(
        &fixture("puma560/scenario.json"),
        controller,
        &["--json", "-"],
    );
    ok(&o);
    let v: Value = serde_json::from_str(&o.stdout).unwrap();
    v["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["rms_error_ss_deg"].as_f64().unwrap())
        .collect()
}

/// Steady-state RMS tracking error bound, deg. The smallest sine amplitude of the PUMA
/// trajectory is 0.3 rad = 17.2 deg, whose RMS is 12.2 deg; a controller that did not track
/// (e.g. the arm held still at the mean) would be near that. 1 deg is under 10 % of it on
/// every joint, and is what a geared industrial arm with sub-degree repeatability should
/// reach with model-based feedforward.
const PUMA_SS_BOUND_DEG: f64 = 1.0;

#[test]
fn the_puma_tracks_under_the_shipped_controllers() {
    for f in ["puma560/sfc-ff.json", "puma560/pd-ff.json"] {
        let e = ss_rms(&fixture(f));
        assert_eq!(e.len(), 6);
        for (j, x) in e.iter().enumerate() {
            assert!(
                x.is_finite() && *x < PUMA_SS_BOUND_DEG,
                "{f}: joint {} steady-state RMS {x} deg",
                j + 1
            );
        }
        // They are real `tune` outputs.
        let doc = read_json(&fixture(f));
        assert_eq!(doc["provenance"]["command"], "tune");
        assert_eq!(doc["joints"].as_array().unwrap().len(), 6);
    }
}

#[test]
fn the_puma_controllers_pass_check() {
    let o = run(&[
        "check",
        path(&fixture("puma560/sfc-ff.json")),
        "--scenario",
        path(&fixture("puma560/scenario.json")),
        "--uncertainty",
        "0.1",
        "--samples",
        "200",
    ]);
    assert_eq!(o.code, 0, "{}\n{}", o.stdout, o.stderr);
    // The sensitivity part runs for chains too (k_Dh by the triangle bound over the 2n
    // mass/inertia directions).
    assert!(
        o.stdout.contains("+-10.0 % on masses and inertias: k_Dh ="),
        "{}",
        o.stdout
    );
    assert!(o.stdout.contains("triangle inequality"), "{}", o.stdout);
}

fn small_tune(dir: &Path, out: &str, extra: &[&str]) -> Out {
    let (sc, tu) = (
        fixture("puma560/scenario.json"),
        fixture("puma560/tuning.json"),
    );
    let mut args = vec![
        "tune",
        "--scenario",
        path(&sc),
        "--tuning",
        path(&tu),
        "--population",
        "4",
        "--generations",
        "1",
        "--quiet",
    ];
    let out = dir.join(out);
    let out = out.to_str().unwrap().to_string();
    args.extend(["--out", &out]);
    args.extend(extra);
    run(&args)
}

#[test]
fn a_small_puma_tune_is_valid_and_deterministic() {
    let tmp = tempfile::tempdir().unwrap();
    let a = small_tune(tmp.path(), "a", &["--threads", "1"]);
    ok(&a);
    let b = small_tune(tmp.path(), "b", &["--threads", "2"]);
    ok(&b);
    assert_eq!(a.stdout, b.stdout);
    for f in ["sfc-ff.json", "pd-ff.json"] {
        let x = std::fs::read(tmp.path().join("a").join(f)).unwrap();
        let y = std::fs::read(tmp.path().join("b").join(f)).unwrap();
        assert!(x == y, "{f} differs");
        let p = tmp.path().join("a").join(f);
        // A valid 6-joint controller of the scenario: it loads, simulates and (SFC) checks.
        let v = read_json(&p);
        assert_eq!(v["joints"].as_array().unwrap().len(), 6, "{f}");
        ok(&run(&[
            "simulate",
            "--scenario",
            path(&fixture("puma560/scenario.json")),
            "--controller",
            path(&p),
        ]));
        if f == "sfc-ff.json" {
            let c = run(&["check", path(&p), "--samples", "50"]);
            // The embedded paper scenario has 2 joints: the robot half refuses, naming it.
            assert_refused(&c, &["6 joints"]);
        }
    }
    // The table has one column per joint.
    assert!(
        a.stdout.contains("rms e6") && a.stdout.contains("sat6 %"),
        "{}",
        a.stdout
    );
}

#[test]
fn joint_by_joint_tuning_changes_only_that_joint() {
    let tmp = tempfile::tempdir().unwrap();
    let base = fixture("puma560/pd-ff.json");
    let o = small_tune(
        tmp.path(),
        "j3",
        &["--controller", "pd", "--joint", "3", "--base", path(&base)],
    );
    ok(&o);
    let tuned = read_json(&tmp.path().join("j3/pd-ff.json"));
    let base_v = read_json(&base);
    let (t, b) = (
        tuned["joints"].as_array().unwrap(),
        base_v["joints"].as_array().unwrap(),
    );
    assert_eq!(t.len(), 6);
    // Joint 3 keeps the base's gains unless the search found better ones: the base seeds the
    // initial population (docs/tuning.md §8.10).
    for j in (0..6).filter(|&j| j != 2) {
        assert_eq!(t[j], b[j], "joint {} changed", j + 1);
    }
    let p = &tuned["provenance"];
    assert_eq!(p["joint_only"], 3);
    assert_eq!(p["base_seeded"], true);
    assert!(
        p["evaluations"].as_u64().unwrap() > 1,
        "joint 3 was not searched"
    );
    // The wrong kind of base, a joint out of range, --joint without --base: exit 2.
    for (extra, needle) in [
        (
            vec!["--controller", "sfc", "--joint", "3", "--base", path(&base)],
            "the base controller is pd_ff",
        ),
        (
            vec!["--controller", "pd", "--joint", "7", "--base", path(&base)],
            "joint 7 does not exist",
        ),
        (vec!["--controller", "pd", "--joint", "2"], "--base"),
    ] {
        let o = small_tune(tmp.path(), "bad", &extra);
        assert_eq!(o.code, 2, "{}", o.stderr);
        assert!(o.stderr.contains(needle), "{needle}: {}", o.stderr);
    }
}

#[test]
fn a_quintic_point_to_point_move_is_tracked_and_held() {
    // PUMA, quintic moves of 0.5 rad on every joint over [0.5, 2.5] s, then holding: the
    // final error after the hold must be small under the shipped PD+ff.
    let tmp = tempfile::tempdir().unwrap();
    let mut v = read_json(&fixture("puma560/scenario.json"));
    let q0: [f64; 6] = [0.0, 0.5, -1.0, 0.0, 0.0, 0.0];
    v["trajectory"] = json!({
        "kind": "quintic",
        "joints": q0.iter().map(|q| json!({"q0_rad": q, "qf_rad": q + 0.5, "t0_s": 0.5, "tf_s": 2.5})).collect::<Vec<_>>()
    });
    v["initial_state"]["q_rad"] = json!(q0);
    v["simulation"]["duration_s"] = json!(5.0);
    v["simulation"]["steady_state_start_s"] = json!(4.0);
    let p = write_json(tmp.path(), "quintic.json", &v);
    let csv = tmp.path().join("run.csv");
    let o = simulate_on(&p, &fixture("puma560/pd-ff.json"), &["--csv", path(&csv)]);
    ok(&o);
    let text = std::fs::read_to_string(&csv).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.ends_with(",qd6_deg,q6_deg,error6_deg,tau6_nm"),
        "{header}"
    );
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(last.len(), 1 + 4 * 6);
    for j in 0..6 {
        let qd = last[1 + 4 * j];
        // The desired position is held at qf = q0 + 0.5 rad (independent of the code).
        assert!(
            (qd - (q0[j] + 0.5).to_degrees()).abs() < 1e-9,
            "joint {}",
            j + 1
        );
        let err = last[3 + 4 * j];
        assert!(err.abs() < 1.0, "joint {} final error {err} deg", j + 1);
    }
}

fn bad_puma(modify: impl FnOnce(&mut Value), controller: &Path, field: &str, rule: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let mut v = read_json(&fixture("puma560/scenario.json"));
    modify(&mut v);
    let p = write_json(tmp.path(), "bad-puma.json", &v);
    let o = simulate_on(&p, controller, &[]);
    assert_eq!(o.code, 2, "stdout {} stderr {}", o.stdout, o.stderr);
    assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    assert!(o.stderr.contains("bad-puma.json"), "{}", o.stderr);
    assert!(o.stderr.contains(field), "field {field}: {}", o.stderr);
    assert!(o.stderr.contains(rule), "rule {rule}: {}", o.stderr);
}

#[test]
fn invalid_ndof_documents_exit_2_naming_the_field() {
    let pd = fixture("puma560/pd-ff.json");
    bad_puma(
        |v| {
            v["trajectory"]["joints"].as_array_mut().unwrap().pop();
        },
        &pd,
        "trajectory.joints",
        "one entry per joint (6), got 5",
    );
    bad_puma(
        |v| {
            v["torque_limits_nm"]
                .as_array_mut()
                .unwrap()
                .push(json!(1.0));
        },
        &pd,
        "torque_limits_nm",
        "one value per joint (6 for the serial_chain), got 7",
    );
    bad_puma(
        |v| v["initial_state"]["qd_rad_s"] = json!([0.0, 0.0]),
        &pd,
        "initial_state.qd_rad_s",
        "(6), got 2",
    );
    bad_puma(
        |v| v["plant"]["chain"]["links"][2]["mass_kg"] = json!(-4.8),
        &pd,
        "plant.chain.links[2].mass_kg",
        "link 3",
    );
    bad_puma(
        |v| v["plant"]["chain"]["links"][1]["radius_m"] = json!(0.1),
        &pd,
        "plant.chain.links[1]",
        "unknown field",
    );
    bad_puma(
        |v| {
            v["controller_model"]["chain"]["links"]
                .as_array_mut()
                .unwrap()
                .pop();
        },
        &pd,
        "controller_model",
        "5 joints, the plant has 6",
    );
    bad_puma(
        |v| v["plant"]["model"] = json!("scara"),
        &pd,
        "plant.model",
        "unknown model",
    );
    bad_puma(
        |v| {
            v["plant"]["params"] =
                read_json(&fixture("paper/scenario.json"))["plant"]["params"].clone();
        },
        &pd,
        "plant.params",
        "not allowed for model \"serial_chain\"",
    );
    bad_puma(
        |v| {
            v["trajectory"] = json!({"kind": "quintic", "joints": (0..6).map(|_| json!({"q0_rad": 0.0, "qf_rad": 1.0, "t0_s": 2.0, "tf_s": 1.0})).collect::<Vec<_>>()});
        },
        &pd,
        "trajectory.joints[0].tf_s",
        "must end after it starts",
    );
    // A controller for another number of joints.
    let o = run(&[
        "simulate",
        "--scenario",
        path(&fixture("puma560/scenario.json")),
        "--controller",
        path(&fixture("paper/pd-ff-ga.json")),
    ]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains(
            "pd-ff-ga.json: joints: the controller has 2 joints but the scenario's arm has 6"
        ),
        "{}",
        o.stderr
    );
    // A tuning document for another number of joints.
    let o = run(&[
        "tune",
        "--scenario",
        path(&fixture("puma560/scenario.json")),
        "--generations",
        "0",
        "--quiet",
        "--out",
        path(&tempfile::tempdir().unwrap().path().join("o")),
    ]);
    assert_refused(&o, &["cost weights are for 2 joints, the arm has 6"]);
}

#[test]
fn the_report_covers_all_six_joints() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r.html");
    let o = run(&[
        "report",
        "--controller",
        path(&fixture("puma560/sfc-ff.json")),
        path(&fixture("puma560/pd-ff.json")),
        "--scenario",
        path(&fixture("puma560/scenario.json")),
        "--out",
        path(&out),
    ]);
    ok(&o);
    let html = std::fs::read_to_string(&out).unwrap();
    for j in 1..=6 {
        assert!(
            html.contains(&format!("trajectory joint {j} (111)-(112)")),
            "joint {j}"
        );
    }
    assert!(html.contains("serial_chain"));
    // The C export carries the chain's feedforward (tests/export.rs runs it against the
    // simulator); a controller for another number of joints is refused, naming the option.
    let export = |controller: &str, out: &str| {
        run(&[
            "export",
            "--controller",
            path(&fixture(controller)),
            "--format",
            "c",
            "--scenario",
            path(&fixture("puma560/scenario.json")),
            "--out",
            path(&tmp.path().join(out)),
        ])
    };
    ok(&export("puma560/sfc-ff.json", "c"));
    let h = std::fs::read_to_string(tmp.path().join("c/sfc_controller.h")).unwrap();
    assert!(
        h.contains("#define SFC_CONTROLLER_JOINTS 6")
            && h.contains("#define SFC_CONTROLLER_HAS_FEEDFORWARD 1"),
        "{h}"
    );
    let o = export("paper/sfc-ff.json", "c2");
    assert_refused(
        &o,
        &["--scenario: the scenario's controller model has 6 joints, the controller 2"],
    );
}

/// The PUMA tuning document with a `robust` section perturbing `parameters`.
fn puma_robust(dir: &Path, parameters: Value) -> PathBuf {
    let mut t = read_json(&fixture("puma560/tuning.json"));
    t["robust"] = json!({
        "variants": 4, "seed": 1, "include_nominal": false,
        "aggregate": {"kind": "cvar", "level": 0.5},
        "parameters": parameters,
    });
    write_json(dir, "robust.json", &t)
}

/// `robustness` of both shipped PUMA controllers over `variants` variants, `--json -`.
fn puma_robustness(tuning: &Path, variants: &str, simd: &str) -> Value {
    puma_robustness_on(&fixture("puma560/scenario.json"), tuning, variants, simd)
}

/// [`puma_robustness`] on the scenario `sc`.
fn puma_robustness_on(sc: &Path, tuning: &Path, variants: &str, simd: &str) -> Value {
    let (sfc, pd) = (
        fixture("puma560/sfc-ff.json"),
        fixture("puma560/pd-ff.json"),
    );
    let extra = ["--simd", simd, "--json", "-"];
    let o = support::robustness(&[&sfc, &pd], sc, tuning, variants, "5", &extra);
    ok(&o);
    serde_json::from_str(&o.stdout).unwrap()
}

#[test]
fn puma_robustness_on_a_rig_in_lockstep_equals_one_variant_at_a_time() {
    // The PUMA scenario sampled at 2.5 ms behind a rig (encoders, filtered-difference
    // velocity, position noise, one sample of delay). Plant variants share the rig and run
    // in the rig lockstep; variants that also draw their own noise seed cannot share one
    // noise stream and run one at a time. Either way the costs are `--simd portable`'s.
    let tmp = tempfile::tempdir().unwrap();
    let mut sc = read_json(&fixture("puma560/scenario.json"));
    sc["simulation"]["controller_mode"] = json!({"kind": "sampled", "period_s": 0.0025});
    let joint = json!({
        "encoder": {"counts_per_rev": 1024000, "rounding": "floor"},
        "velocity": {"kind": "filtered_difference", "cutoff_rad_s": 200.0},
        "noise_std_rad": 2e-5,
    });
    sc["rig"] = json!({"delay_samples": 1, "noise_seed": 3, "joints": vec![joint; 6]});
    let sc = write_json(tmp.path(), "rig.json", &sc);
    let plant = json!([
        {"name": "mass", "relative": [-0.2, 0.2]},
        {"name": "inertia", "relative": [-0.2, 0.2]},
        {"name": "viscous", "relative": [-0.3, 0.3]},
    ]);
    let mut seeded = plant.clone();
    seeded
        .as_array_mut()
        .unwrap()
        .push(json!({"name": "noise_seed"}));
    for (what, parameters) in [("one rig", plant), ("own noise seeds", seeded)] {
        let dir = tmp.path().join(what.replace(' ', "-"));
        std::fs::create_dir(&dir).unwrap();
        let t = puma_robust(&dir, parameters);
        let one = puma_robustness_on(&sc, &t, "9", "portable");
        let costs = one["controllers"][0]["costs"].as_array().unwrap();
        assert_eq!(costs.len(), 9, "{what}");
        assert!(
            costs.windows(2).any(|w| w[0] != w[1]),
            "{what}: the variants differ: {costs:?}"
        );
        for simd in ["avx2", "avx512", "auto"] {
            let got = puma_robustness_on(&sc, &t, "9", simd);
            assert_eq!(got, one, "{what}, --simd {simd}");
        }
    }
}

#[test]
fn puma_robustness_in_lockstep_equals_one_variant_at_a_time() {
    // Plant variants of a chain run eight (AVX-512) or four (AVX2) per lockstep; `--simd
    // portable` simulates each on its own. Eleven variants: a full chunk and a remainder.
    let tmp = tempfile::tempdir().unwrap();
    let t = puma_robust(
        tmp.path(),
        json!([
            {"name": "mass", "relative": [-0.2, 0.2]},
            {"name": "inertia", "relative": [-0.2, 0.2]},
            {"name": "com", "relative": [-0.1, 0.1]},
            {"name": "viscous", "relative": [-0.3, 0.3]},
            {"name": "coulomb", "relative": [-0.5, 0.5]},
        ]),
    );
    let one = puma_robustness(&t, "11", "portable");
    let costs = one["controllers"][0]["costs"].as_array().unwrap();
    assert_eq!(costs.len(), 11);
    assert!(
        costs.windows(2).any(|w| w[0] != w[1]),
        "the variants differ: {costs:?}"
    );
    for simd in ["avx2", "avx512", "auto"] {
        assert_eq!(puma_robustness(&t, "11", simd), one, "--simd {simd}");
    }
}

#[test]
fn puma_robustness_of_unperturbed_variants_is_the_cost_of_simulate() {
    // Zero-width perturbations: every variant is the nominal PUMA, so each cost (in
    // lockstep) must be J recomputed here from `simulate --json` with the document's weights
    // (docs/tuning.md §8.8): sum a e + b e_ss + c tau/L + s sat (no peak term: weight 0).
    let tmp = tempfile::tempdir().unwrap();
    let t = puma_robust(
        tmp.path(),
        json!([{"name": "mass", "relative": [0.0, 0.0]}]),
    );
    let r = puma_robustness(&t, "9", "auto");
    let sc = fixture("puma560/scenario.json");
    let w = read_json(&fixture("puma560/tuning.json"))["cost"].clone();
    let lims = support::f64s(&read_json(&sc)["torque_limits_nm"]);
    assert_eq!(lims.len(), 6);
    for (c, name) in ["sfc-ff.json", "pd-ff.json"].iter().enumerate() {
        let o = simulate_on(&sc, &fixture(&format!("puma560/{name}")), &["--json", "-"]);
        ok(&o);
        let m: Value = serde_json::from_str(&o.stdout).unwrap();
        let mut want = 0.0;
        for (j, lim) in lims.iter().enumerate() {
            let x = &m["joints"][j];
            let g = |k: &str| x[k].as_f64().unwrap();
            let wt = |k: &str| w[k][j].as_f64().unwrap();
            want += wt("rms_error_weight") * g("rms_error_deg")
                + wt("rms_error_ss_weight") * g("rms_error_ss_deg")
                + wt("rms_torque_weight") * g("rms_torque") / lim
                + wt("saturation_weight") * g("saturated_fraction");
        }
        let entry = &r["controllers"][c];
        assert_eq!(entry["diverged"], 0);
        for cost in entry["costs"].as_array().unwrap() {
            let got = cost.as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-12 * want,
                "{name}: {got} vs {want}"
            );
        }
    }
}
