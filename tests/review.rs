//! Integration tests of what a design review reads (issue "a design review you can trust"):
//! the report's Theorem 1 section and tuning provenance, checked as laid out by headless
//! Chromium (visible, not only present), the figures' readability fixes, the words and digits
//! of the text outputs. Reference values come from the fixtures (supports, limits) or from
//! closed forms, never from the output under test.

use std::path::Path;

mod support;
use support::{
    assert_refused, browser_probe, chromium, fixture, ok, ok_on, or_skip, read_json, run_bin,
    succeeded, Out,
};

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// `sfc-tune COMMAND --controller fixtures/paper/sfc-ff.json ARGS...`, which must succeed.
fn ok_on_paper_sfc(command: &str, args: &[&str]) -> Out {
    ok_on(command, &fixture("sfc-ff.json"), args)
}

/// `tune --controller sfc --population 8 --generations GENERATIONS --out OUT` and `extra`.
fn sfc_tune(out: &Path, generations: &str, extra: &[&str]) -> Out {
    let mut args = vec![
        "tune",
        "--controller",
        "sfc",
        "--population",
        "8",
        "--generations",
        generations,
        "--out",
        p(out),
    ];
    args.extend_from_slice(extra);
    run_bin(&args, None)
}

/// A small SFC+ff tune into `dir/tuned` (controller, history CSV and SVG).
fn small_tune(dir: &Path) -> std::path::PathBuf {
    let out = dir.join("tuned");
    succeeded(sfc_tune(&out, "3", &["--quiet"]), "tune");
    out
}

/// Marks, for every needle, the deepest element whose text holds it, scrolled into view:
/// "visible" when it has a size, is displayed, not transparent, and is what the browser hits
/// at its centre; "missing" or "hidden ..." otherwise. Also the verdict box's colour.
const VISIBILITY_PROBE: &str = r#"<script>(function(){
var needles=NEEDLES, r={};
needles.forEach(function(n){
  var best=null;
  document.querySelectorAll('body *').forEach(function(e){
    if(e.tagName==='SCRIPT'||e.tagName==='PRE')return;
    if(e.textContent.indexOf(n)>=0&&(!best||best.contains(e)))best=e;
  });
  if(!best){r[n]='missing';return;}
  best.scrollIntoView({block:'center'});
  var b=best.getBoundingClientRect(), st=getComputedStyle(best);
  var hit=document.elementFromPoint(b.left+Math.min(b.width/2,10), b.top+b.height/2);
  var ok=b.width>0&&b.height>0&&st.visibility==='visible'&&st.display!=='none'&&parseFloat(st.opacity)>0&&hit&&(hit===best||best.contains(hit)||hit.contains(best));
  r[n]=ok?'visible':('hidden '+JSON.stringify([b.width,b.height,st.visibility,st.display,hit&&hit.tagName]));
});
var v=document.querySelector('p.verdict');
r.verdict_colour=v?getComputedStyle(v).color:'none';
var pre=document.createElement('pre');pre.id='probe';pre.textContent=JSON.stringify(r);document.body.appendChild(pre);})();</script>"#;

#[test]
fn the_report_shows_the_theorem_1_verdict_constants_and_provenance_visibly() {
    let dir = tempfile::tempdir().unwrap();
    let tuned = small_tune(dir.path());
    let html = dir.path().join("report.html");
    ok_on_paper_sfc(
        "report",
        &[p(&tuned.join("sfc-ff.json")), "--out", p(&html)],
    );
    let text = std::fs::read_to_string(&html).unwrap();
    // The paper's arm has lambda_min(Fv) = 0.175 N m s/rad (joint 2's viscous friction in the
    // fixture); (71) needs it above k_h1 > 1, so the design is not certified.
    let fv: f64 = read_json(&fixture("scenario.json"))["plant"]["params"]
        ["viscous_friction_nm_s_rad"][1]
        .as_f64()
        .unwrap();
    assert_eq!(fv, 0.175);
    let needles = [
        "NOT certified",
        "(71) fails by",
        "lambda_min(Fv) = 0.175",
        "FAILS",
        "Robot constants of the nominal arm: ESTIMATES, not proven bounds",
        "lambda_min{M}",
        "k_h2 (10)",
        "Sensitivity (110), masses and inertias within +-10 %",
        "How the designs were tuned",
        "tuned on scenario",
        "the same scenario as this report's",
        "cost weights (the tuning document's cost)",
        "saturation weight 100, 100",
        "evaluations (simulations)",
        "stopped because",
        "found beside the controller",
        "Theorem 1 (see below)",
    ];
    for n in needles {
        assert!(text.contains(&n.replace('>', "&gt;")), "report lacks {n:?}");
    }
    let Some(browser) = or_skip(
        chromium(),
        "the_report_shows_the_theorem_1_verdict_constants_and_provenance_visibly (browser part)",
        "chromium not installed (apt-get install chromium)",
    ) else {
        return;
    };
    let script = VISIBILITY_PROBE.replace("NEEDLES", &serde_json::to_string(&needles).unwrap());
    let v = browser_probe(&browser, &text, &script, dir.path());
    for n in needles {
        assert_eq!(v[n], "visible", "{n:?} is not visible: {v}");
    }
    // The verdict box is red (p.verdict.bad), so "not certified" cannot be read as a pass.
    assert_eq!(v["verdict_colour"], "rgb(139, 0, 24)", "{v}");
}

#[test]
fn worst_points_lie_in_the_probed_region_which_is_stated() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("check.json");
    ok(&["check", p(&fixture("sfc-ff.json")), "--json", p(&json)]);
    let report = read_json(&json);
    let ctrl = read_json(&fixture("sfc-ff.json"));
    for (j, joint) in report["joints"].as_array().unwrap().iter().enumerate() {
        // 1.5 x the outermost support of each input, from the definition itself.
        let top = |field: &str| {
            ctrl["joints"][j][field]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .fold(0.0, f64::max)
        };
        let region = [
            1.5 * top("position_error_supports_deg"),
            1.5 * top("velocity_error_supports_deg_s"),
        ];
        for c in joint["analysis"]["properties"].as_array().unwrap() {
            let r = [
                c["region"][0].as_f64().unwrap(),
                c["region"][1].as_f64().unwrap(),
            ];
            assert_eq!(r, region, "{c}");
            let at = [c["at"][0].as_f64().unwrap(), c["at"][1].as_f64().unwrap()];
            // Every worst value of the paper's maps also occurs within the supports (the
            // maps saturate outside them), so no worst point may sit at 1e300.
            assert!(
                at[0].abs() <= region[0] && at[1].abs() <= region[1],
                "joint {} {} worst at {at:?}, outside {region:?}",
                j + 1,
                c["clause"]
            );
        }
    }
    let text = ok(&["check", p(&fixture("sfc-ff.json"))]).stdout;
    assert!(
        text.contains("probed a dense grid over |q~| <= 188.250000 deg"),
        "{text}"
    );
    assert!(!text.contains("e300 deg"), "{text}");
    for internal in ["TightInfimum", "PiecewiseClosedForm", "Max;", "Min;"] {
        assert!(!text.contains(internal), "check prints {internal}: {text}");
    }
}

#[test]
fn figures_draw_the_desired_curve_on_top_and_zoom_on_narrow_sets() {
    let dir = tempfile::tempdir().unwrap();
    let tuned = small_tune(dir.path());
    let plots = dir.path().join("sim");
    ok_on_paper_sfc("simulate", &["--plot", p(&plots)]);
    let svg = std::fs::read_to_string(plots.join("joint1-position.svg")).unwrap();
    // SVG paints in document order: the desired curve (dashed black) comes after the actual.
    let desired = svg.find("stroke=\"#000000\"").expect("desired curve");
    let actual = svg.find("stroke=\"#1f77b4\"").expect("actual curve");
    assert!(
        desired > actual,
        "the desired curve is painted first, under the actual one"
    );

    // A membership figure whose Z set is narrower than 5 % of the outer support gets a zoomed
    // panel; the paper's (P1 = 6.518 of 125.5 deg, 5.2 %) does not.
    let mut narrow = read_json(&fixture("sfc-ff.json"));
    narrow["joints"][0]["position_error_supports_deg"] = serde_json::json!([0.5877, 11.5, 27.0]);
    let narrow_path = support::write_json(dir.path(), "narrow.json", &narrow);
    let figs = dir.path().join("figs");
    ok(&[
        "plot",
        "--controller",
        p(&narrow_path),
        "--joint",
        "1",
        "--out",
        p(&figs),
    ]);
    let mf = std::fs::read_to_string(figs.join("joint1-membership.svg")).unwrap();
    assert!(mf.contains("zoomed near 0 (P1 = 0.5877)"), "no zoom panel");
    let paper = dir.path().join("paper-figs");
    ok_on_paper_sfc("plot", &["--joint", "1", "--out", p(&paper)]);
    let mf = std::fs::read_to_string(paper.join("joint1-membership.svg")).unwrap();
    assert!(
        !mf.contains("zoomed near 0"),
        "a zoom panel the sets do not need"
    );
    // Legends carry four significant digits, not 17.
    assert!(mf.contains("PB = 204.5 N m"), "legend digits");
    let long_number = regex_like_long_number(&mf);
    assert!(
        long_number.is_none(),
        "a long number in a figure: {long_number:?}"
    );

    // The convergence figure has a best-cost panel whose axis fits the best costs.
    let history = std::fs::read_to_string(tuned.join("history-sfc.svg")).unwrap();
    assert!(
        history.contains("best cost, axis fitted to it"),
        "no fitted panel"
    );
}

/// The first run of 9 or more digits in `s` (a number printed with too many digits), if any.
fn regex_like_long_number(s: &str) -> Option<String> {
    let mut run = String::new();
    for c in s.chars() {
        if c.is_ascii_digit() {
            run.push(c);
        } else {
            if run.len() >= 9 {
                return Some(run);
            }
            run.clear();
        }
    }
    (run.len() >= 9).then_some(run)
}

#[test]
fn tune_prints_words_and_meaningful_digits() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let o = sfc_tune(&out, "2", &[]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(!o.stderr.contains("MaxGenerations"), "{}", o.stderr);
    assert!(
        o.stderr.contains("stopped: max generations"),
        "{}",
        o.stderr
    );
    let inert: Vec<&str> = o
        .stdout
        .lines()
        .skip_while(|l| !l.contains("inert parameters"))
        .skip(1)
        .take_while(|l| l.starts_with("    joint"))
        .collect();
    assert_eq!(inert.len(), 2, "one line per joint: {}", o.stdout);
    for l in inert {
        assert!(l.len() < 140, "{l}");
        assert!(regex_like_long_number(l).is_none(), "{l}");
        assert!(l.contains("q~ supports P2 = ") && l.contains(" deg"), "{l}");
    }
}

fn root_fixture(path: &str) -> std::path::PathBuf {
    support::root().join("fixtures").join(path)
}

#[test]
fn init_writes_tuning_documents_that_tune_accepts_for_three_arms() {
    let dir = tempfile::tempdir().unwrap();
    for (arm, joints) in [("paper", 2), ("paper-dh", 2), ("puma560", 6)] {
        let scenario = root_fixture(&format!("{arm}/scenario.json"));
        let tuning = dir.path().join(format!("{arm}.json"));
        let o = ok(&["init", "--scenario", p(&scenario), "--out", p(&tuning)]);
        assert!(
            o.stdout.contains("next: sfc-tune tune --scenario"),
            "{}",
            o.stdout
        );
        let doc = read_json(&tuning);
        assert_eq!(doc["sfc"]["joints"].as_array().unwrap().len(), joints);
        assert_eq!(doc["pd"]["joints"].as_array().unwrap().len(), joints);
        assert_eq!(
            doc["cost"]["rms_error_weight"].as_array().unwrap().len(),
            joints
        );
        // The singleton bounds scale with the torque limit L (docs/tuning.md §8.15):
        // Y1 in [L/150, L] and Y_max = 3 L, L from the scenario.
        let limits = read_json(&scenario)["torque_limits_nm"].clone();
        for j in 0..joints {
            let l = limits[j].as_f64().unwrap();
            let y = &doc["sfc"]["joints"][j];
            let hi = y["singleton_increments_nm"][0][1].as_f64().unwrap();
            assert!(
                (hi - l).abs() <= 0.005 * l,
                "joint {j}: Y1 upper {hi} vs L {l}"
            );
            let max = y["singleton_max_nm"].as_f64().unwrap();
            assert!(
                (max - 3.0 * l).abs() <= 0.01 * l,
                "joint {j}: Y_max {max} vs 3L"
            );
        }
        let out = dir.path().join(format!("{arm}-out"));
        ok(&[
            "tune",
            "--scenario",
            p(&scenario),
            "--tuning",
            p(&tuning),
            "--population",
            "4",
            "--generations",
            "1",
            "--quiet",
            "--out",
            p(&out),
        ]);
        assert!(out.join("sfc-ff.json").is_file() && out.join("pd-ff.json").is_file());
    }
    // Without --out the document goes to standard output, and an existing file needs --force.
    let o = ok(&["init"]);
    assert!(o.stdout.starts_with('{') && o.stdout.contains("sfc-tune/tuning@1"));
    let again = run_bin(&["init", "--out", p(&dir.path().join("paper.json"))], None);
    assert_refused(&again, &["--force"]);
}

#[test]
fn metrics_say_undefined_never_and_at_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    // The paper's SFC+ff on its arm: joint 2's torque reaches its 15 N m limit (the scenario's
    // torque_limits_nm), and both joints enter the 2 % band before the error first crosses 0.
    let o = ok_on_paper_sfc("simulate", &[]);
    let tau2 = o
        .stdout
        .lines()
        .skip_while(|l| !l.starts_with("Max |torque|"))
        .nth(2)
        .unwrap();
    assert!(tau2.contains("15.0000 (at the limit)"), "{}", o.stdout);
    assert!(o.stdout.contains("note: q~1 of"), "{}", o.stdout);
    assert!(
        o.stdout.contains("before it first reaches zero"),
        "{}",
        o.stdout
    );
    // A PUMA run that starts on its trajectory (quintic moves from the initial state): e0 = 0,
    // so rise and settling times are undefined, not "never".
    let mut sc = read_json(&root_fixture("puma560/scenario.json"));
    let q0 = sc["initial_state"]["q_rad"].clone();
    let joints: Vec<serde_json::Value> = q0
        .as_array()
        .unwrap()
        .iter()
        .map(|q| {
            let q = q.as_f64().unwrap();
            serde_json::json!({"q0_rad": q, "qf_rad": q + 0.1, "t0_s": 0.0, "tf_s": 1.0})
        })
        .collect();
    sc["trajectory"] = serde_json::json!({"kind": "quintic", "joints": joints});
    sc["simulation"]["duration_s"] = 2.0.into();
    sc["simulation"]["steady_state_start_s"] = 1.0.into();
    let o = succeeded(
        simulate_puma_pd(dir.path(), "on-track.json", &sc),
        "simulate",
    );
    let settle: Vec<&str> = o
        .stdout
        .lines()
        .skip_while(|l| !l.starts_with("Settling time"))
        .skip(1)
        .take(6)
        .collect();
    for l in &settle {
        assert!(l.ends_with("undefined (e0 = 0)"), "{l}\n{}", o.stdout);
    }
    assert!(!o.stdout.contains("never"), "{}", o.stdout);
}

/// Writes the scenario `sc` as `dir/name` and runs `sfc-tune COMMAND --scenario dir/name
/// ARGS...`.
fn on_scenario(
    dir: &Path,
    name: &str,
    sc: &serde_json::Value,
    command: &str,
    args: &[&str],
) -> Out {
    let path = support::write_json(dir, name, sc);
    let mut all = vec![command, "--scenario", p(&path)];
    all.extend_from_slice(args);
    run_bin(&all, None)
}

/// `simulate` of the PUMA's tuned PD+ff on the scenario `sc`, written as `dir/name`.
fn simulate_puma_pd(dir: &Path, name: &str, sc: &serde_json::Value) -> Out {
    let pd = root_fixture("puma560/pd-ff.json");
    on_scenario(dir, name, sc, "simulate", &["--controller", p(&pd)])
}

#[test]
fn chain_trajectories_and_initial_states_outside_the_joint_limits_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let base = read_json(&root_fixture("puma560/scenario.json"));
    let limit = base["plant"]["chain"]["links"][1]["joint_limits_rad"][1]
        .as_f64()
        .unwrap();
    // A quintic move of joint 2 to 69 rad, far beyond its limit.
    let mut sc = base.clone();
    let joints: Vec<serde_json::Value> = (0..6)
        .map(|j| {
            let q = base["initial_state"]["q_rad"][j].as_f64().unwrap();
            let qf = if j == 1 { 69.0 } else { q };
            serde_json::json!({"q0_rad": q, "qf_rad": qf, "t0_s": 0.0, "tf_s": 2.0})
        })
        .collect();
    sc["trajectory"] = serde_json::json!({"kind": "quintic", "joints": joints});
    let o = simulate_puma_pd(dir.path(), "far.json", &sc);
    assert_refused(
        &o,
        &[
            "trajectory.joints[1]",
            "joint 2 leaves its joint limits",
            " at t = ",
        ],
    );
    // An initial state beyond the limit.
    let mut sc = base.clone();
    sc["initial_state"]["q_rad"][1] = (limit + 0.5).into();
    let o = simulate_puma_pd(dir.path(), "start.json", &sc);
    assert_refused(&o, &["initial_state.q_rad[1]"]);
    // A 450 m link loads (the dynamics are defined) but draws a warning.
    let mut sc = base;
    sc["plant"]["chain"]["links"][2]["a_m"] = 450.0.into();
    let six_zeros = "0,0,0,0,0,0";
    let o = on_scenario(
        dir.path(),
        "long.json",
        &sc,
        "dynamics",
        &["--q", six_zeros, "--qd", six_zeros],
    );
    assert!(
        o.stderr
            .contains("plant.chain.links[2].a_m = 450 m: physically implausible"),
        "{}",
        o.stderr
    );
}

#[test]
fn messages_name_the_embedded_scenario_and_a_step_that_works() {
    let dir = tempfile::tempdir().unwrap();
    // A 6-joint controller without --scenario.
    let o = run_bin(
        &[
            "simulate",
            "--controller",
            p(&root_fixture("puma560/sfc-ff.json")),
        ],
        None,
    );
    assert_refused(
        &o,
        &[
            "the controller has 6 joints",
            "embedded paper scenario",
            "--scenario FILE",
        ],
    );
    // A 1 ms controller period on the 2.5 ms step: the largest step below 2.5 ms that divides
    // 1 ms is 1 ms itself, and 10 s = 10000 x 1 ms.
    let mut sc = read_json(&fixture("scenario.json"));
    sc["simulation"]["controller_mode"] = serde_json::json!({"kind": "sampled", "period_s": 0.001});
    let sfc = fixture("sfc-ff.json");
    let o = on_scenario(
        dir.path(),
        "1ms.json",
        &sc,
        "simulate",
        &["--controller", p(&sfc)],
    );
    assert_refused(
        &o,
        &[
            "simulation.controller_mode.period_s",
            "a step of 0.001 s would work",
        ],
    );
}

#[test]
fn every_command_takes_controller_and_checks_outputs_before_running() {
    let dir = tempfile::tempdir().unwrap();
    let sfc = fixture("sfc-ff.json");
    let pd = fixture("pd-ff-ga.json");
    // check and compare accept --controller as well as arguments, with the same output.
    let a = ok(&["check", p(&sfc)]);
    let b = ok(&["check", "--controller", p(&sfc)]);
    assert_eq!(a.stdout, b.stdout);
    let a = ok(&["compare", p(&sfc), p(&pd)]);
    let b = ok(&["compare", "--controller", p(&sfc), p(&pd)]);
    assert_eq!(a.stdout, b.stdout);
    // simulate --plot lists what it writes; compare's figures carry their own prefix, so both
    // can share one directory.
    let plots = dir.path().join("plots");
    let o = ok(&["simulate", "--controller", p(&sfc), "--plot", p(&plots)]);
    assert!(
        o.stdout.contains("wrote ") && o.stdout.contains("joint2-torque.svg"),
        "{}",
        o.stdout
    );
    let o = ok(&["compare", p(&sfc), p(&pd), "--plot", p(&plots)]);
    assert!(
        o.stdout.contains("compare-joint1-position.svg"),
        "{}",
        o.stdout
    );
    // A --csv path that cannot be written fails before the table is printed.
    let o = run_bin(
        &["simulate", "--controller", p(&sfc), "--csv", p(dir.path())],
        None,
    );
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stdout.is_empty(), "printed before failing: {}", o.stdout);
    assert!(o.stderr.contains("is a directory"), "{}", o.stderr);
}

#[test]
fn with_json_on_standard_output_the_figure_list_goes_to_standard_error() {
    let dir = tempfile::tempdir().unwrap();
    let plots = dir.path().join("plots");
    let o = ok_on_paper_sfc("simulate", &["--json", "-", "--plot", p(&plots)]);
    let doc: serde_json::Value = serde_json::from_str(&o.stdout).expect("stdout is the document");
    assert_eq!(doc["format"], "sfc-tune/metrics@1");
    assert!(o.stderr.contains("joint1-position.svg"), "{}", o.stderr);
}
