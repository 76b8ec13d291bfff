//! Integration tests of `sfc-tune export`, `plot` and `report`: exported FLL / FIS files
//! evaluated by other fuzzy-logic tools (pyfuzzylite, fuzzylite's FIS importer, an independent
//! reading of the MATLAB semantics), the C99 export compiled with the system C compiler, the
//! SVG figures, and the HTML report loaded in headless Chromium. Every reference value comes
//! from `sfc-tune eval` (the Rust evaluation) or from the `plant` model, never from an export.
//! A test whose external tool is missing skips with a loud message on stderr.

use robot::{RobotModel, TwoLinkArm, TwoLinkParams, Vector};
use sfc_docs::PlanVisitor;
use std::path::{Path, PathBuf};
use std::process::Command;

mod support;
use support::{
    assert_refused, bin, browser_probe, chromium, fixture, has, ok, ok_on, or_skip, run_cmd, skip,
    succeeded, support, Out,
};

fn run(args: &[&str], stdin: Option<&str>) -> Out {
    let mut cmd = bin();
    cmd.args(args);
    let o = run_cmd(cmd, stdin);
    assert!(!o.stderr.contains("panicked"), "panic: {}", o.stderr);
    o
}

/// `sfc-tune COMMAND --controller CONTROLLER ARGS...` ([`run`], no standard input).
fn run_on(command: &str, controller: &str, args: &[&str]) -> Out {
    let mut all = vec![command, "--controller", controller];
    all.extend_from_slice(args);
    run(&all, None)
}

/// A tiny seeded generator (xorshift64*), so the points are the same on every run.
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// The supports of a joint of the paper's SFC fixture (docs/paper-values.md §6).
fn paper_supports(joint: usize) -> ([f64; 3], [f64; 3]) {
    match joint {
        1 => ([6.518, 53.77, 125.5], [122.2, 138.5, 871.8]),
        _ => ([5.982, 36.67, 163.5], [153.8, 318.7, 1016.0]),
    }
}

/// Points (deg, deg/s) covering every interval: a grid to 1.3 x the outer supports, every
/// breakpoint, 1e-9 (relative) either side of it, random points, and points far outside
/// (up to `far` times the outer supports).
fn points(joint: usize, far: f64, near_breaks: bool) -> Vec<(f64, f64)> {
    let (p1, p2) = paper_supports(joint);
    let (t1, t2) = (p1[2], p2[2]);
    let mut pts = Vec::new();
    for i in -20..=20 {
        for k in -20..=20 {
            pts.push((1.3 * t1 * i as f64 / 20.0, 1.3 * t2 * k as f64 / 20.0));
        }
    }
    let mut b1: Vec<f64> = vec![0.0];
    let mut b2: Vec<f64> = vec![0.0];
    for (bs, ps) in [(&mut b1, p1), (&mut b2, p2)] {
        for p in ps {
            bs.extend([p, -p]);
            if near_breaks {
                bs.extend([
                    p * (1.0 + 1e-9),
                    p * (1.0 - 1e-9),
                    -p * (1.0 + 1e-9),
                    -p * (1.0 - 1e-9),
                ]);
            }
        }
    }
    for &x1 in &b1 {
        for &x2 in &b2 {
            pts.push((x1, x2));
        }
    }
    let mut rng = Rng(0x5EED_0000 + joint as u64);
    for _ in 0..1500 {
        pts.push((
            rng.range(-1.5 * t1, 1.5 * t1),
            rng.range(-1.5 * t2, 1.5 * t2),
        ));
        pts.push((
            rng.range(-2.0 * p1[0], 2.0 * p1[0]),
            rng.range(-2.0 * p2[0], 2.0 * p2[0]),
        ));
    }
    for f in [2.0, 10.0, far] {
        for (s1, s2) in [
            (1.0, 1.0),
            (-1.0, 1.0),
            (1.0, -1.0),
            (-1.0, -1.0),
            (0.0, 1.0),
            (1.0, 0.0),
        ] {
            pts.push((s1 * f * t1, s2 * f * t2));
            pts.push((s1 * f * t1, 0.5 * p2[0]));
            pts.push((0.5 * p1[0], s2 * f * t2));
        }
    }
    pts
}

fn points_text(pts: &[(f64, f64)]) -> String {
    pts.iter().map(|(a, b)| format!("{a:?} {b:?}\n")).collect()
}

fn parse_lines(text: &str) -> Vec<f64> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.trim()
                .parse::<f64>()
                .unwrap_or_else(|_| panic!("not a number: {l:?}"))
        })
        .collect()
}

/// phi from `sfc-tune eval` (the reference Rust evaluation).
fn eval_reference(controller: &Path, joint: usize, pts: &[(f64, f64)]) -> Vec<f64> {
    let o = run(
        &[
            "eval",
            "--controller",
            controller.to_str().unwrap(),
            "--joint",
            &joint.to_string(),
        ],
        Some(&points_text(pts)),
    );
    assert_eq!(o.code, 0, "eval failed: {}", o.stderr);
    let v = parse_lines(&o.stdout);
    assert_eq!(v.len(), pts.len());
    v
}

/// Asserts |got - want| <= rel * max(|want|, abs_floor) at every point.
fn assert_close(
    what: &str,
    pts: &[(f64, f64)],
    want: &[f64],
    got: &[f64],
    rel: f64,
    abs_floor: f64,
) {
    assert_eq!(want.len(), got.len(), "{what}: number of outputs");
    let mut worst = 0.0_f64;
    for (i, ((w, g), p)) in want.iter().zip(got).zip(pts).enumerate() {
        let tol = rel * w.abs().max(abs_floor);
        let err = (w - g).abs();
        assert!(
            err <= tol,
            "{what}: point {i} {p:?}: reference {w:?}, got {g:?} (error {err:e})"
        );
        worst = worst.max(err / w.abs().max(abs_floor));
    }
    eprintln!(
        "{what}: {} points, worst relative error {worst:e}",
        want.len()
    );
}

fn python_with_fuzzylite() -> Option<String> {
    // .ci/run's virtual environment first (SFC_TUNE_FUZZYLITE_PYTHON), then the system's.
    let venv = std::env::var("SFC_TUNE_FUZZYLITE_PYTHON").ok();
    for py in venv.iter().map(String::as_str).chain(["python3", "python"]) {
        let mut cmd = Command::new(py);
        cmd.arg(support("fuzzylite_eval.py")).arg("probe");
        if let Ok(o) = cmd.output() {
            if o.status.success() {
                return Some(py.to_string());
            }
        }
    }
    None
}

fn external_eval(
    py: &str,
    mode: &str,
    file: &Path,
    pts: &[(f64, f64)],
) -> Result<Vec<f64>, String> {
    let mut cmd = Command::new(py);
    cmd.arg(support("fuzzylite_eval.py")).arg(mode).arg(file);
    let o = run_cmd(cmd, Some(&points_text(pts)));
    match o.code {
        0 => Ok(parse_lines(&o.stdout)),
        3 => Err(o.stderr),
        c => panic!(
            "{mode} on {} failed with exit {c}: {}",
            file.display(),
            o.stderr
        ),
    }
}

// ---------------------------------------------------------------------------------------
// FLL and FIS

fn export_paper(dir: &Path, format: &str) -> PathBuf {
    let out = dir.join(format);
    let sfc = fixture("sfc-ff.json");
    ok_on(
        "export",
        &sfc,
        &["--format", format, "--out", out.to_str().unwrap()],
    );
    out
}

#[test]
fn fll_export_loads_in_pyfuzzylite_and_matches_eval() {
    let Some(py) = or_skip(
        python_with_fuzzylite(),
        "fll_export_loads_in_pyfuzzylite_and_matches_eval",
        "python3 with pyfuzzylite not found (pip install pyfuzzylite)",
    ) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = export_paper(dir.path(), "fll");
    for joint in [1, 2] {
        let pts = points(joint, 1e6, true);
        let want = eval_reference(&fixture("sfc-ff.json"), joint, &pts);
        let file = out.join(format!("joint{joint}.fll"));
        let got = external_eval(&py, "fll", &file, &pts).unwrap();
        assert_close(
            &format!("pyfuzzylite FLL joint {joint}"),
            &pts,
            &want,
            &got,
            1e-9,
            1.0,
        );
        // The C++ fuzzylite compares with a 1e-6 tolerance: no points right at a breakpoint.
        let pts = points(joint, 1e6, false);
        let want = eval_reference(&fixture("sfc-ff.json"), joint, &pts);
        match external_eval(&py, "fll-fuzzylite", &file, &pts) {
            Ok(got) => assert_close(
                &format!("fuzzylite 6 (C++) FLL joint {joint}"),
                &pts,
                &want,
                &got,
                1e-9,
                1.0,
            ),
            Err(why) => skip("fll (C++ fuzzylite part)", why.trim()),
        }
    }
}

#[test]
fn fis_export_loads_in_fuzzylite_and_matches_eval() {
    let dir = tempfile::tempdir().unwrap();
    let out = export_paper(dir.path(), "fis");
    let py = python_with_fuzzylite();
    for joint in [1, 2] {
        // The FIS range is 100 x the outer support: stay inside it (50 x).
        let pts = points(joint, 50.0, true);
        let want = eval_reference(&fixture("sfc-ff.json"), joint, &pts);
        let file = out.join(format!("joint{joint}.fis"));
        // MATLAB semantics read independently (needs python3 only).
        match external_eval(
            py.as_deref().unwrap_or("python3"),
            "fis-matlab",
            &file,
            &pts,
        ) {
            Ok(got) => assert_close(
                &format!("MATLAB-semantics FIS joint {joint}"),
                &pts,
                &want,
                &got,
                1e-9,
                1.0,
            ),
            Err(why) => skip("fis (MATLAB semantics)", why.trim()),
        }
        let Some(py) = &py else {
            skip(
                "fis_export_loads_in_fuzzylite_and_matches_eval",
                "python3 with pyfuzzylite not found (pip install pyfuzzylite)",
            );
            continue;
        };
        let pts = points(joint, 50.0, false);
        let want = eval_reference(&fixture("sfc-ff.json"), joint, &pts);
        match external_eval(py, "fis-fuzzylite", &file, &pts) {
            Ok(got) => assert_close(
                &format!("fuzzylite FIS importer + pyfuzzylite joint {joint}"),
                &pts,
                &want,
                &got,
                1e-9,
                1.0,
            ),
            Err(why) => skip(
                "fis (fuzzylite's FIS importer; apt-get install fuzzylite)",
                why.trim(),
            ),
        }
    }
}

/// Variants of the paper's SFC: the triangular family with minimum inference (joint 1), and
/// 7 x 7 sets with 6 output singletons (r = l1 + l2) in the trapezoidal family (joint 2).
fn variant_doc(dir: &Path) -> PathBuf {
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("sfc-ff.json")).unwrap()).unwrap();
    let j = &mut doc["joints"][0];
    j["family"] = "triangular".into();
    j["inference"] = "minimum".into();
    j["position_error_supports_deg"] = serde_json::json!([6.518, 53.77]);
    j["velocity_error_supports_deg_s"] = serde_json::json!([122.2, 871.8]);
    let j = &mut doc["joints"][1];
    j["position_error_supports_deg"] = serde_json::json!([2.0, 10.0, 30.0, 60.0, 120.0]);
    j["velocity_error_supports_deg_s"] = serde_json::json!([20.0, 100.0, 300.0, 600.0, 900.0]);
    j["output_singletons_nm"] = serde_json::json!([1.0, 3.0, 8.0, 20.0, 50.0, 120.0]);
    let rules: Vec<Vec<i32>> = (-3..=3)
        .map(|l2| (-3..=3).map(|l1| l1 + l2).collect())
        .collect();
    j["rules"] = serde_json::json!(rules);
    let path = dir.join("variants.json");
    std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    path
}

#[test]
fn other_families_inferences_and_set_counts_export_too() {
    let dir = tempfile::tempdir().unwrap();
    let path = variant_doc(dir.path());
    let py = python_with_fuzzylite();
    if let Some(cc) = cc() {
        let exe = build_c(&cc, &dir.path().join("c"), &path, &[]);
        for joint in [1, 2] {
            let pts = points(1, 1e6, true);
            let want = eval_reference(&path, joint, &pts);
            assert_close(
                &format!("C double variant joint {joint}"),
                &pts,
                &want,
                &c_phi(&exe, joint, &pts),
                1e-12,
                1e-3,
            );
        }
    } else {
        skip("other_families (C part)", "no C compiler");
    }
    let Some(py) = or_skip(
        py,
        "other_families_inferences_and_set_counts_export_too",
        "python3 with pyfuzzylite not found",
    ) else {
        return;
    };
    for joint in [1, 2] {
        for (format, mode) in [("fll", "fll"), ("fis", "fis-matlab")] {
            let out = dir.path().join(format!("j{joint}.{format}"));
            ok_on(
                "export",
                &path,
                &[
                    "--format",
                    format,
                    "--joint",
                    &joint.to_string(),
                    "--out",
                    out.to_str().unwrap(),
                ],
            );
            let pts = points(1, 20.0, true);
            let want = eval_reference(&path, joint, &pts);
            let got = external_eval(&py, mode, &out, &pts).unwrap();
            assert_close(
                &format!("variant joint {joint} {mode}"),
                &pts,
                &want,
                &got,
                1e-9,
                1.0,
            );
        }
    }
}

#[test]
fn exports_are_deterministic_bytes() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    for format in ["fll", "fis", "c"] {
        let pa = export_paper(a.path(), format);
        let pb = export_paper(b.path(), format);
        let mut names: Vec<_> = std::fs::read_dir(&pa)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        names.sort();
        assert!(!names.is_empty());
        for n in names {
            let x = std::fs::read(pa.join(&n)).unwrap();
            let y = std::fs::read(pb.join(&n)).unwrap();
            assert!(x == y, "{format}: {n:?} differs between two runs");
        }
    }
}

#[test]
fn bad_export_requests_exit_2_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let o = out.to_str().unwrap();
    let pd = fixture("pd-ff-ga.json");
    let sfc = fixture("sfc-ff.json");
    let (pd, sfc) = (pd.to_str().unwrap(), sfc.to_str().unwrap());
    // (controller, format, more arguments, what the message names)
    let cases: [(&str, &str, &[&str], &str); 5] = [
        (pd, "fll", &[], "kind"),
        (sfc, "fis", &["--joint", "3"], "joint 3"),
        (sfc, "c", &["--c-name", "bad-name"], "--c-name"),
        ("/nonexistent.json", "c", &[], "/nonexistent.json"),
        (sfc, "xml", &[], "xml"),
    ];
    for (controller, format, more, needle) in cases {
        let mut full = vec!["export", "--controller", controller, "--format", format];
        full.extend(more);
        full.extend(["--out", o]);
        let r = run(&full, None);
        assert_eq!(r.code, 2, "{full:?}: {}", r.stderr);
        assert!(
            r.stderr.contains(needle),
            "{full:?}: {needle:?} not in {}",
            r.stderr
        );
    }
}

// ---------------------------------------------------------------------------------------
// C99

fn cc() -> Option<String> {
    ["cc", "gcc", "clang"]
        .iter()
        .find(|c| has(c, "--version"))
        .map(|c| c.to_string())
}

/// The C compiler, or `None` after reporting `test` as skipped without one.
fn cc_for(test: &str) -> Option<String> {
    or_skip(cc(), test, "no C compiler (cc, gcc, clang)")
}

const HARNESS: &str = r#"
#include <stdio.h>
#include <string.h>
#include "sfc_controller.h"

/* phi: lines "joint x1 x2"; ff: "q1 q2 qd1 qd2 qdd1 qdd2"; control: those then "q1 q2 v1 v2". */
int main(int argc, char **argv)
{
    double a[10];
    if (argc < 2) return 2;
    if (strcmp(argv[1], "phi") == 0) {
#if SFC_CONTROLLER_IS_SFC
        int j;
        while (scanf("%d %lf %lf", &j, &a[0], &a[1]) == 3) {
            printf("%.17g\n", (double)sfc_controller_phi(j, (sfc_controller_real)a[0], (sfc_controller_real)a[1]));
        }
#endif
        return 0;
    }
#if SFC_CONTROLLER_HAS_FEEDFORWARD
    if (strcmp(argv[1], "ff") == 0) {
        while (scanf("%lf %lf %lf %lf %lf %lf", &a[0], &a[1], &a[2], &a[3], &a[4], &a[5]) == 6) {
            sfc_controller_real q[2], v[2], acc[2], t[2];
            q[0] = a[0]; q[1] = a[1]; v[0] = a[2]; v[1] = a[3]; acc[0] = a[4]; acc[1] = a[5];
            sfc_controller_feedforward(q, v, acc, t);
            printf("%.17g %.17g\n", (double)t[0], (double)t[1]);
        }
        return 0;
    }
    /* control: the two torques; guarded: the fault code, then the two torques. */
    if (strcmp(argv[1], "control") == 0 || strcmp(argv[1], "guarded") == 0) {
        int guarded = strcmp(argv[1], "guarded") == 0;
        while (scanf("%lf %lf %lf %lf %lf %lf %lf %lf %lf %lf", &a[0], &a[1], &a[2], &a[3], &a[4],
                     &a[5], &a[6], &a[7], &a[8], &a[9]) == 10) {
            sfc_controller_real qd[2], v[2], acc[2], q[2], qv[2], t[2];
            qd[0] = a[0]; qd[1] = a[1]; v[0] = a[2]; v[1] = a[3]; acc[0] = a[4]; acc[1] = a[5];
            q[0] = a[6]; q[1] = a[7]; qv[0] = a[8]; qv[1] = a[9];
            if (guarded) {
                printf("%d ", sfc_controller_control_guarded(qd, v, acc, q, qv, t));
            } else {
                sfc_controller_control(qd, v, acc, q, qv, t);
            }
            printf("%.17g %.17g\n", (double)t[0], (double)t[1]);
        }
        return 0;
    }
#endif
    return 2;
}
"#;

/// Exports `controller` as C into `dir`, compiles it with the harness under the strict flags,
/// and returns the executable.
fn build_c(cc: &str, dir: &Path, controller: &Path, extra: &[&str]) -> PathBuf {
    build_c_with(cc, dir, controller, extra, HARNESS, &[])
}

/// [`build_c`] with another harness and extra compiler flags.
fn build_c_with(
    cc: &str,
    dir: &Path,
    controller: &Path,
    extra: &[&str],
    harness: &str,
    cflags: &[&str],
) -> PathBuf {
    let mut args = vec![
        "export",
        "--controller",
        controller.to_str().unwrap(),
        "--format",
        "c",
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend(extra);
    ok(&args);
    std::fs::write(dir.join("harness.c"), harness).unwrap();
    let exe = dir.join("harness");
    let o = Command::new(cc)
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O2",
        ])
        .args(cflags)
        .arg("-o")
        .arg(&exe)
        .arg(dir.join("harness.c"))
        .arg(dir.join("sfc_controller.c"))
        .arg("-lm")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{cc} rejected the export: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    exe
}

fn c_phi(exe: &Path, joint: usize, pts: &[(f64, f64)]) -> Vec<f64> {
    let input: String = pts
        .iter()
        .map(|(a, b)| format!("{} {a:?} {b:?}\n", joint - 1))
        .collect();
    let mut cmd = Command::new(exe);
    cmd.arg("phi");
    let o = run_cmd(cmd, Some(&input));
    assert_eq!(o.code, 0, "{}", o.stderr);
    parse_lines(&o.stdout)
}

#[test]
fn c_export_compiles_strictly_and_matches_eval_in_double_and_float() {
    let test = "c_export_compiles_strictly_and_matches_eval_in_double_and_float";
    let Some(cc) = cc_for(test) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let sfc = fixture("sfc-ff.json");
    let exe = build_c(&cc, &dir.path().join("double"), &sfc, &[]);
    let src = std::fs::read_to_string(dir.path().join("double/sfc_controller.c")).unwrap();
    assert!(
        !src.contains("malloc") && !src.contains("math.h"),
        "feedback part must not need libm or malloc"
    );
    let fexe = build_c(&cc, &dir.path().join("float"), &sfc, &["--float"]);
    for joint in [1, 2] {
        let mut pts = points(joint, 1e6, true);
        pts.extend([(1e300, -1e300), (-1e300, 3.0), (f64::MAX, f64::MIN)]);
        let want = eval_reference(&sfc, joint, &pts);
        let got = c_phi(&exe, joint, &pts);
        assert_close(
            &format!("C double joint {joint}"),
            &pts,
            &want,
            &got,
            1e-12,
            1e-3,
        );
        // float: 24-bit mantissa; the map is Lipschitz, so a few ulp of the inputs and weights.
        let pts: Vec<(f64, f64)> = points(joint, 1e6, false);
        let want = eval_reference(&sfc, joint, &pts);
        let got = c_phi(&fexe, joint, &pts);
        assert_close(
            &format!("C float joint {joint}"),
            &pts,
            &want,
            &got,
            1e-4,
            10.0,
        );
    }
}

fn arm_params_from_fixture() -> TwoLinkParams {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("scenario.json")).unwrap()).unwrap();
    let p = &v["controller_model"]["params"];
    let f = |k: &str| p[k].as_f64().unwrap();
    TwoLinkParams {
        l1: f("l1_m"),
        l2: f("l2_m"),
        lc1: f("lc1_m"),
        lc2: f("lc2_m"),
        m1: f("m1_kg"),
        m2: f("m2_kg"),
        i1: f("i1_kg_m2"),
        i2: f("i2_kg_m2"),
        g: f("g_m_s2"),
        fv: [
            p["viscous_friction_nm_s_rad"][0].as_f64().unwrap(),
            p["viscous_friction_nm_s_rad"][1].as_f64().unwrap(),
        ],
        fc: [0.0, 0.0],
    }
}

#[test]
fn c_feedforward_and_control_law_match_the_plant_model() {
    let Some(cc) = cc_for("c_feedforward_and_control_law_match_the_plant_model") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let scenario = fixture("scenario.json");
    let arm = TwoLinkArm::new(arm_params_from_fixture());
    let mut rng = Rng(42);
    let mut states = Vec::new();
    for _ in 0..400 {
        let s: Vec<f64> = (0..10)
            .map(|i| match i {
                0 | 1 | 6 | 7 => rng.range(-7.0, 7.0),
                2 | 3 | 8 | 9 => rng.range(-10.0, 10.0),
                _ => rng.range(-100.0, 100.0),
            })
            .collect();
        states.push(s);
    }
    let v = |a: f64, b: f64| Vector::<2>::new(a, b);
    // Feedforward (11)/(16) against robot::TwoLinkArm::feedforward.
    let ff_in: String = states
        .iter()
        .map(|s| {
            format!(
                "{:?} {:?} {:?} {:?} {:?} {:?}\n",
                s[0], s[1], s[2], s[3], s[4], s[5]
            )
        })
        .collect();
    let ff_ref: Vec<Vector<2>> = states
        .iter()
        .map(|s| arm.feedforward(&v(s[0], s[1]), &v(s[2], s[3]), &v(s[4], s[5])))
        .collect();
    let scale = 1.0; // N m: absolute floor near zero torque
    for (ctrl, tag) in [
        (fixture("sfc-ff.json"), "sfc"),
        (fixture("pd-ff-ga.json"), "pd"),
    ] {
        let exe = build_c(
            &cc,
            &dir.path().join(tag),
            &ctrl,
            &["--scenario", scenario.to_str().unwrap()],
        );
        let mut cmd = Command::new(&exe);
        cmd.arg("ff");
        let o = run_cmd(cmd, Some(&ff_in));
        assert_eq!(o.code, 0, "{}", o.stderr);
        let got = parse_lines(&o.stdout.replace(' ', "\n"));
        for (k, r) in ff_ref.iter().enumerate() {
            for i in 0..2 {
                let (w, g) = (r[i], got[2 * k + i]);
                assert!(
                    (w - g).abs() <= 1e-12 * w.abs().max(scale),
                    "{tag} ff state {k} joint {i}: plant {w:?}, C {g:?}"
                );
            }
        }
        // Full law with saturation against the library controller of the same document.
        let doc = sfc_docs::load_controller(&ctrl).unwrap();
        let law = doc.build::<2>("fixture").unwrap();
        let lim = [150.0, 15.0];
        let c_in: String = states
            .iter()
            .map(|s| s.iter().map(|x| format!("{x:?} ")).collect::<String>() + "\n")
            .collect();
        let mut cmd = Command::new(&exe);
        cmd.arg("control");
        let o = run_cmd(cmd, Some(&c_in));
        assert_eq!(o.code, 0, "{}", o.stderr);
        let got = parse_lines(&o.stdout.replace(' ', "\n"));
        let mut saturated = 0;
        for (k, s) in states.iter().enumerate() {
            use sim::Controller;
            let e = v(s[0] - s[6], s[1] - s[7]);
            let ed = v(s[2] - s[8], s[3] - s[9]);
            let u = law.feedback(&e, &ed) + ff_ref[k];
            for i in 0..2 {
                let w = u[i].clamp(-lim[i], lim[i]);
                saturated += usize::from(w.abs() == lim[i]);
                let g = got[2 * k + i];
                assert!(
                    (w - g).abs() <= 1e-12 * w.abs().max(scale),
                    "{tag} control state {k} joint {i}: Rust {w:?}, C {g:?}"
                );
            }
        }
        assert!(
            saturated > 0 && saturated < 800,
            "the states exercise both saturated and free torques"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Plots

/// Renders an SVG with rsvg-convert (librsvg) when available: a strict XML and SVG parser.
fn svg_renders(path: &Path) -> Option<bool> {
    if !has("rsvg-convert", "--version") {
        return None;
    }
    let png = path.with_extension("png");
    let st = Command::new("rsvg-convert")
        .arg(path)
        .arg("-o")
        .arg(&png)
        .status()
        .ok()?;
    Some(
        st.success()
            && std::fs::metadata(&png)
                .map(|m| m.len() > 1000)
                .unwrap_or(false),
    )
}

#[test]
fn plot_writes_membership_and_surface_svgs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plots");
    let sfc = fixture("sfc-ff.json");
    let o = ok_on(
        "plot",
        &sfc,
        &["--joint", "2", "--out", out.to_str().unwrap()],
    );
    assert_eq!(o.stdout.lines().count(), 3, "{}", o.stdout);
    let mf = std::fs::read_to_string(out.join("joint2-membership.svg")).unwrap();
    // Two inputs of five sets, plus the q~ sets again in a panel zoomed near 0 (joint 2's
    // P1 = 5.982 deg is below 5 % of its outer support 163.5 deg), five singleton stems, the
    // joint-2 singletons in the legend.
    assert_eq!(mf.matches("<polyline").count(), 15);
    assert!(mf.contains("zoomed near 0 (P1 = 5.982)"));
    assert_eq!(mf.matches("<circle").count(), 5);
    assert!(mf.contains("PS = 15 N m") && mf.contains("NB = -180 N m"));
    assert!(
        mf.contains("q~ [deg]") && mf.contains("q~&apos; [deg/s]") || mf.contains("q~' [deg/s]")
    );
    let surf = std::fs::read_to_string(out.join("joint2-surface.svg")).unwrap();
    assert!(surf.contains("class=\"colorbar\"") && surf.contains("phi [N m]"));
    for name in [
        "joint2-membership.svg",
        "joint2-surface.svg",
        "joint2-surface-core.svg",
    ] {
        let text = std::fs::read_to_string(out.join(name)).unwrap();
        assert!(
            text.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\"")
                && text.trim_end().ends_with("</svg>")
        );
        match svg_renders(&out.join(name)) {
            Some(ok) => assert!(ok, "rsvg-convert cannot render {name}"),
            None => skip(
                "plot (rendering check)",
                "rsvg-convert not installed (apt-get install librsvg2-bin)",
            ),
        }
    }
    // Same input, same bytes.
    let again = dir.path().join("again");
    ok_on(
        "plot",
        &sfc,
        &["--joint", "2", "--out", again.to_str().unwrap()],
    );
    assert_eq!(
        std::fs::read(out.join("joint2-surface.svg")).unwrap(),
        std::fs::read(again.join("joint2-surface.svg")).unwrap()
    );
    // Bad requests: exit 2 naming the problem.
    let r = run_on(
        "plot",
        fixture("pd-ff-ga.json").to_str().unwrap(),
        &["--out", out.to_str().unwrap()],
    );
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("kind") && r.stderr.contains("pd_ff"),
        "{}",
        r.stderr
    );
    let r = run_on(
        "plot",
        sfc.to_str().unwrap(),
        &["--joint", "0", "--out", out.to_str().unwrap()],
    );
    assert_refused(&r, &["--joint 0"]);
}

// ---------------------------------------------------------------------------------------
// Report

/// A script appended to a copy of the report: it measures what the browser laid out and
/// writes it into the DOM, which `--dump-dom` then returns.
const PROBE: &str = r#"<script>(function(){
var r={tables:[],figures:[],polylines:0,drawn:0,heat:0,metricsRows:0,broken:0};
document.querySelectorAll('table').forEach(function(t){var b=t.getBoundingClientRect();r.tables.push([t.className,Math.round(b.width),Math.round(b.height),t.rows.length]);});
document.querySelectorAll('table.metrics tbody tr').forEach(function(){r.metricsRows++;});
document.querySelectorAll('figure.plot svg').forEach(function(s){var b=s.getBoundingClientRect();r.figures.push([Math.round(b.width),Math.round(b.height)]);});
document.querySelectorAll('polyline').forEach(function(p){r.polylines++;var b=p.getBBox();if(b.width>1||b.height>1)r.drawn++;});
document.querySelectorAll('g.heat rect').forEach(function(){r.heat++;});
var pre=document.createElement('pre');pre.id='probe';pre.textContent=JSON.stringify(r);document.body.appendChild(pre);})();</script>"#;

#[test]
fn report_is_self_contained_and_renders_in_headless_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let html = dir.path().join("report.html");
    let (s, g, r) = (
        fixture("sfc-ff.json"),
        fixture("pd-ff-ga.json"),
        fixture("pd-ff-retuned.json"),
    );
    let o = ok_on(
        "report",
        &s,
        &[
            g.to_str().unwrap(),
            r.to_str().unwrap(),
            "--scenario",
            fixture("scenario.json").to_str().unwrap(),
            "--out",
            html.to_str().unwrap(),
        ],
    );
    assert!(o.stdout.contains("wrote"));
    let text = std::fs::read_to_string(&html).unwrap();
    // Self-contained: no scripts, no stylesheets or images fetched, nothing but the SVG namespace.
    assert!(!text.contains("<script") && !text.contains("<link") && !text.contains("<img"));
    let urls = text.matches("http://").count() + text.matches("https://").count();
    assert_eq!(
        urls,
        text.matches("xmlns=\"http://www.w3.org/2000/svg\"").count(),
        "only SVG namespaces may name a URL"
    );
    // The content: scenario, one column per controller, docs/simulation.md §7 rows, checks.
    for needle in [
        "Scenario",
        "Paper SFC+ff",
        "Paper PD+ff (GA-tuned gains",
        "RMS position error [deg]",
        "Settling time",
        "Checks",
        "valid",
        "joint1-error",
        "steady state, t &gt;= 5 s",
        "P1",
        "alpha",
    ] {
        assert!(text.contains(needle), "report lacks {needle:?}");
    }
    let Some(browser) = or_skip(
        chromium(),
        "report_is_self_contained_and_renders_in_headless_chromium (browser part)",
        "chromium not installed (apt-get install chromium)",
    ) else {
        return;
    };
    let v = browser_probe(&browser, &text, PROBE, dir.path());
    eprintln!("chromium probe: {v}");
    let figures = v["figures"].as_array().unwrap();
    // 3 figures per joint for the runs + 3 per joint for the one SFC.
    assert_eq!(figures.len(), 12, "{v}");
    for f in figures {
        let (w, h) = (f[0].as_f64().unwrap(), f[1].as_f64().unwrap());
        assert!(w >= 600.0 && h >= 350.0, "figure laid out at {w} x {h}");
    }
    let tables = v["tables"].as_array().unwrap();
    assert!(tables.len() >= 8, "{v}");
    for t in tables {
        assert!(
            t[1].as_f64().unwrap() > 100.0 && t[2].as_f64().unwrap() > 20.0,
            "table laid out at {t}"
        );
    }
    let metrics = tables
        .iter()
        .find(|t| t[0] == "metrics")
        .expect("metrics table");
    // Header + 9 quantities x (1 group row + 2 joints).
    assert_eq!(metrics[3].as_u64().unwrap(), 1 + 27);
    assert!(v["polylines"].as_u64().unwrap() >= 30);
    assert_eq!(
        v["polylines"], v["drawn"],
        "every curve has a non-empty bounding box"
    );
    assert!(v["heat"].as_u64().unwrap() > 100, "heat maps drawn");
}

#[test]
fn report_with_an_invalid_controller_exits_1_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let mut doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("sfc-ff.json")).unwrap()).unwrap();
    doc["joints"][1]["rules"][2][2] = 1.into(); // r(0,0) = 1 violates sectorial condition 4
    doc["name"] = "broken".into();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, serde_json::to_string(&doc).unwrap()).unwrap();
    let html = dir.path().join("r.html");
    let r = run_on(
        "report",
        bad.to_str().unwrap(),
        &[
            fixture("pd-ff-ga.json").to_str().unwrap(),
            "--out",
            html.to_str().unwrap(),
        ],
    );
    assert_eq!(r.code, 1, "{}", r.stderr);
    let text = std::fs::read_to_string(&html).unwrap();
    assert!(
        text.contains("invalid")
            && text.contains("r(0,0)")
            && text.contains("sectorial condition 4"),
        "report does not explain the problem"
    );
    let r = run_on(
        "report",
        "/nonexistent.json",
        &["--out", html.to_str().unwrap()],
    );
    assert_refused(&r, &["/nonexistent.json"]);
}

#[test]
fn report_includes_tuning_histories_and_rejects_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("history-pd.csv");
    std::fs::write(
        &csv,
        "generation,evaluations,best,mean,median\n0,10,40,900,300\n1,20,35,300,60\n2,30,31,45,38\n",
    )
    .unwrap();
    let html = dir.path().join("r.html");
    let pd = fixture("pd-ff-ga.json");
    let report = |out: &Path| {
        let args = [
            "--history",
            csv.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        run_on("report", pd.to_str().unwrap(), &args)
    };
    succeeded(report(&html), "report");
    let text = std::fs::read_to_string(&html).unwrap();
    assert!(text.contains("Tuning convergence") && text.contains("GA convergence: history-pd.csv"));
    assert!(text.contains("cost (log scale)"));
    // Same inputs, same bytes.
    let html2 = dir.path().join("r2.html");
    succeeded(report(&html2), "report");
    assert!(
        std::fs::read(&html).unwrap() == std::fs::read(&html2).unwrap(),
        "report bytes differ between runs"
    );
    std::fs::write(&csv, "generation,best,mean,median\n0,1,2,3\n1,oops,2,3\n").unwrap();
    let r = report(&html);
    assert_eq!(r.code, 2);
    assert!(
        r.stderr.contains("history-pd.csv")
            && r.stderr.contains("line 3")
            && r.stderr.contains("best"),
        "{}",
        r.stderr
    );
}

#[test]
fn c_guarded_control_returns_a_fault_code_and_zero_torque_on_non_finite_values() {
    let Some(cc) =
        cc_for("c_guarded_control_returns_a_fault_code_and_zero_torque_on_non_finite_values")
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let exe = build_c(
        &cc,
        dir.path(),
        &fixture("sfc-ff.json"),
        &["--scenario", fixture("scenario.json").to_str().unwrap()],
    );
    let finite = "1.5 0.5 0.2 -0.1 3.0 -2.0 1.4 0.45 0.1 0.0";
    // Each line: one bad value in a different input (qd, qd', qd'', q, q'), then an overflow
    // from finite inputs: with qd' = (1e200, 1e200) and qd'' = (1e308, 1e308), M11 qd''1
    // overflows to +inf and the Coriolis term -h qd'2 (2 qd'1 + qd'2) to -inf (h = B sin q2 > 0
    // at q2 = 0.5), and inf - inf is NaN.
    let lines = [
        finite,
        "nan 0.5 0.2 -0.1 3.0 -2.0 1.4 0.45 0.1 0.0",
        "1.5 0.5 inf -0.1 3.0 -2.0 1.4 0.45 0.1 0.0",
        "1.5 0.5 0.2 -0.1 -inf -2.0 1.4 0.45 0.1 0.0",
        "1.5 0.5 0.2 -0.1 3.0 -2.0 1.4 nan 0.1 0.0",
        "1.5 0.5 0.2 -0.1 3.0 -2.0 1.4 0.45 0.1 inf",
        "1.5 0.5 1e200 1e200 1e308 1e308 1.4 0.45 0.1 0.0",
    ];
    let rows = c_rows(&exe, "guarded", &lines);
    // Finite inputs: OK and exactly the unguarded law's torques.
    let want = &c_rows(&exe, "control", &[finite])[0];
    assert_eq!(rows[0], vec![0.0, want[0], want[1]]);
    for (k, row) in rows.iter().enumerate().skip(1).take(5) {
        assert_eq!(
            row,
            &vec![1.0, 0.0, 0.0],
            "line {k}: a bad input must give FAULT_INPUT"
        );
    }
    assert_eq!(
        rows[6],
        vec![2.0, 0.0, 0.0],
        "an overflow must give FAULT_OUTPUT"
    );
    // And the unguarded law really does let the NaN through (what the guard is for).
    let mut cmd = Command::new(&exe);
    cmd.arg("control");
    let raw = run_cmd(cmd, Some(&format!("{}\n", lines[1])));
    assert!(raw.stdout.to_lowercase().contains("nan"), "{}", raw.stdout);
}

// ---------------------------------------------------------------------------------------
// C99 feedforward of serial chains

/// Harness for an export of any joint count n: `ff` reads lines of 3n numbers (qd, qd', qd''),
/// `control` and `guarded` lines of 5n (qd, qd', qd'', q, q'); each prints the n torques,
/// `guarded` its return code first.
const CHAIN_HARNESS: &str = r#"
#include <stdio.h>
#include <string.h>
#include "sfc_controller.h"

#define N SFC_CONTROLLER_JOINTS

static int read_values(double *a, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (scanf("%lf", &a[i]) != 1) {
            return 0;
        }
    }
    return 1;
}

int main(int argc, char **argv)
{
    double a[5 * N];
    sfc_controller_real x[5][N], t[N];
    int mode, groups, i, k;
    if (argc < 2) return 2;
    mode = strcmp(argv[1], "ff") == 0 ? 0
        : strcmp(argv[1], "control") == 0 ? 1
        : strcmp(argv[1], "guarded") == 0 ? 2 : -1;
    if (mode < 0) return 2;
    groups = mode == 0 ? 3 : 5;
    while (read_values(a, groups * N)) {
        for (k = 0; k < groups; ++k) {
            for (i = 0; i < N; ++i) {
                x[k][i] = (sfc_controller_real)a[k * N + i];
            }
        }
        if (mode == 0) {
            sfc_controller_feedforward(x[0], x[1], x[2], t);
        } else if (mode == 1) {
            sfc_controller_control(x[0], x[1], x[2], x[3], x[4], t);
        } else {
            printf("%d ", sfc_controller_control_guarded(x[0], x[1], x[2], x[3], x[4], t));
        }
        for (i = 0; i < N; ++i) {
            printf("%.17g%s", (double)t[i], i + 1 < N ? " " : "\n");
        }
    }
    return 0;
}
"#;

/// `sin` and `cos` as the simulator evaluates them (`robot::fastmath::sin_cos`: one Cody-Waite
/// reduction by pi/2, the fdlibm kernels), in C: linked into a harness in place of the C
/// library's, they show whether the generated feedforward repeats the Rust arithmetic bit for
/// bit apart from the sine and cosine (for |x| <= 1e5, all the states here).
const FASTMATH_SIN_COS: &str = r#"
static const double PIO2_1 = 1.57079632673412561417e+00;
static const double PIO2_2 = 6.07710050630396597660e-11;
static const double PIO2_2T = 2.02226624879595063154e-21;
static const double ROUND_MAGIC = 6755399441055744.0;
static const double INV_PIO2 = 6.36619772367581382433e-01;
static const double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
    S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
    S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
static const double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
    C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
    C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;

static double kernel_sin(double x, double y)
{
    double z = x * x, w = z * z;
    double r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    double v = z * x;
    return x - ((z * (0.5 * y - v * r) - y) - v * S1);
}

static double kernel_cos(double x, double y)
{
    double z = x * x, w = z * z;
    double r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    double hz = 0.5 * z, w1 = 1.0 - hz;
    return w1 + (((1.0 - w1) - hz) + (z * r - x * y));
}

static void sin_cos(double x, double *s, double *c)
{
    double n = (x * INV_PIO2 + ROUND_MAGIC) - ROUND_MAGIC;
    double t = x - n * PIO2_1, w = n * PIO2_2, r = t - w, hi, lo, ks, kc;
    w = n * PIO2_2T - ((t - r) - w);
    hi = r - w;
    lo = (r - hi) - w;
    ks = kernel_sin(hi, lo);
    kc = kernel_cos(hi, lo);
    switch ((long)n & 3) {
    case 0: *s = ks; *c = kc; break;
    case 1: *s = kc; *c = -ks; break;
    case 2: *s = -ks; *c = -kc; break;
    default: *s = -kc; *c = ks; break;
    }
}

double sin(double x)
{
    double s, c;
    sin_cos(x, &s, &c);
    return s;
}

double cos(double x)
{
    double s, c;
    sin_cos(x, &s, &c);
    return c;
}
"#;

/// The simulator's side at each state `[qd, qd', qd'', q, q']` (5n values): the feedforward
/// of the scenario plan's controller model (what `simulate` adds to the feedback), and the
/// full law, the controller document's feedback plus that feedforward saturated to the
/// plan's torque limits.
struct ChainReference<'a> {
    controller: &'a sfc_docs::ControllerDoc,
    states: &'a [Vec<f64>],
}

impl PlanVisitor for ChainReference<'_> {
    type Output = (Vec<Vec<f64>>, Vec<Vec<f64>>);
    fn visit<P: RobotModel<N>, const N: usize>(self, plan: &sim::SimPlan<P, N>) -> Self::Output {
        use sim::Controller;
        let law = self.controller.build::<N>("fixture").unwrap();
        let lim = plan.config().torque_limits;
        let part = |s: &[f64], k: usize| Vector::<N>::from_column_slice(&s[k * N..(k + 1) * N]);
        self.states
            .iter()
            .map(|s| {
                let (qd, v, acc, q, qv) =
                    (part(s, 0), part(s, 1), part(s, 2), part(s, 3), part(s, 4));
                let ff = plan.controller_model().feedforward(&qd, &v, &acc);
                let u = law.feedback(&(qd - q), &(v - qv)) + ff;
                let tau = (0..N).map(|i| u[i].clamp(-lim[i], lim[i])).collect();
                (ff.as_slice().to_vec(), tau)
            })
            .unzip()
    }
}

/// Runs the harness in `mode` on `lines` (one state per line) and returns each line's numbers.
fn c_rows<S: std::borrow::Borrow<str>>(exe: &Path, mode: &str, lines: &[S]) -> Vec<Vec<f64>> {
    let mut cmd = Command::new(exe);
    cmd.arg(mode);
    let o = run_cmd(cmd, Some(&(lines.join("\n") + "\n")));
    assert_eq!(o.code, 0, "{}", o.stderr);
    let rows: Vec<Vec<f64>> = o
        .stdout
        .lines()
        .map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), lines.len(), "{}", o.stdout);
    rows
}

fn state_line(s: &[f64]) -> String {
    s.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Asserts |C - Rust| <= rel * max(|Rust|, 1 N m) for every torque; returns the worst
/// relative error and how many torques are bitwise equal.
fn compare_torques(what: &str, want: &[Vec<f64>], got: &[Vec<f64>], rel: f64) -> (f64, usize) {
    assert_eq!(want.len(), got.len(), "{what}: number of states");
    let (mut worst, mut same) = (0.0_f64, 0);
    for (k, (w, g)) in want.iter().zip(got).enumerate() {
        assert_eq!(w.len(), g.len(), "{what} state {k}: number of torques");
        for (i, (w, g)) in w.iter().zip(g).enumerate() {
            let err = (w - g).abs() / w.abs().max(1.0);
            assert!(
                err <= rel,
                "{what} state {k} joint {}: Rust {w:?}, C {g:?} (relative error {err:e})",
                i + 1
            );
            worst = worst.max(err);
            same += usize::from(w.to_bits() == g.to_bits());
        }
    }
    (worst, same)
}

/// Random states `[qd, qd', qd'', q, q']` of an n-joint arm: angles anywhere in [-pi, pi],
/// speeds to 2 rad/s, accelerations to 10 rad/s^2; the arm off the reference by up to 0.05
/// rad and 0.5 rad/s in the first half of the states (mostly unsaturated), by up to 1 rad and
/// 5 rad/s in the second (mostly saturated).
fn chain_states(n: usize, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Rng(seed);
    let pi = std::f64::consts::PI;
    (0..count)
        .map(|k| {
            let big = k >= count / 2;
            let (de, dv) = if big { (1.0, 5.0) } else { (0.05, 0.5) };
            let qd: Vec<f64> = (0..n).map(|_| rng.range(-pi, pi)).collect();
            let v: Vec<f64> = (0..n).map(|_| rng.range(-2.0, 2.0)).collect();
            let acc: Vec<f64> = (0..n).map(|_| rng.range(-10.0, 10.0)).collect();
            let q: Vec<f64> = qd.iter().map(|x| x + rng.range(-de, de)).collect();
            let qv: Vec<f64> = v.iter().map(|x| x + rng.range(-dv, dv)).collect();
            [qd, v, acc, q, qv].concat()
        })
        .collect()
}

/// `sfc-tune dynamics --model controller`: the controller model's inverse-dynamics torque
/// (its feedforward) at one state.
fn dynamics_cli(scenario: &Path, s: &[f64], n: usize) -> Vec<f64> {
    let text = |k: usize| state_line(&s[k * n..(k + 1) * n]);
    let o = ok(&[
        "dynamics",
        "--scenario",
        scenario.to_str().unwrap(),
        "--model",
        "controller",
        "--q",
        &text(0),
        "--qd",
        &text(1),
        "--qdd",
        &text(2),
        "--json",
        "-",
    ]);
    let v: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
    support::f64s(&v["inverse_dynamics_nm"])
}

/// The chain scenarios of the C feedforward tests, each with its tuned controllers: the PUMA
/// 560 (standard DH), the UR5 and the Panda (URDF), the paper's arm as a 2-joint chain, and
/// three variants written into `tmp` whose controller models have joint axes off the frame
/// axes (so that every product and sum of the recursion matters): the PUMA with its twists
/// and offsets turned, the same links read as modified DH, and the Panda's URDF chain as an
/// embedded `serial_chain` with its joint frames turned and its axes tilted. The variants are
/// other arms than the plants, which is allowed (docs/control-laws.md §3.4); the reference is
/// the simulator's feedforward of the same controller model.
fn chain_cases(tmp: &Path) -> Vec<(String, PathBuf, Vec<PathBuf>)> {
    let fixtures = support::root().join("fixtures");
    let tuned = |arm: &str| {
        vec![
            fixtures.join(arm).join("sfc-ff.json"),
            fixtures.join(arm).join("pd-ff.json"),
        ]
    };
    let read = |path: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
    };
    let write = |name: &str, v: &serde_json::Value| {
        let path = tmp.join(name);
        std::fs::write(&path, v.to_string()).unwrap();
        path
    };
    let mut cases: Vec<(String, PathBuf, Vec<PathBuf>)> = ["puma560", "ur5", "panda"]
        .iter()
        .map(|arm| {
            (
                arm.to_string(),
                fixtures.join(arm).join("scenario.json"),
                tuned(arm),
            )
        })
        .collect();
    cases.push((
        "paper-dh".into(),
        fixtures.join("paper-dh/scenario.json"),
        vec![fixture("sfc-ff.json"), fixture("pd-ff-ga.json")],
    ));
    let mut puma = read(&fixtures.join("puma560/scenario.json"));
    for (i, l) in puma["controller_model"]["chain"]["links"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .enumerate()
    {
        let turn = 0.1 * (i + 1) as f64;
        l["alpha_rad"] = (l["alpha_rad"].as_f64().unwrap() + turn).into();
        l["theta_offset_rad"] = (0.3 - turn).into();
    }
    cases.push((
        "puma560-turned".into(),
        write("puma560-turned.json", &puma),
        tuned("puma560"),
    ));
    puma["controller_model"]["chain"]["convention"] = "modified_dh".into();
    cases.push((
        "puma560-turned-modified-dh".into(),
        write("puma560-turned-modified-dh.json", &puma),
        tuned("puma560"),
    ));
    let panda_path = fixtures.join("panda/scenario.json");
    let chain = sfc_docs::load_scenario(Some(&panda_path))
        .unwrap()
        .doc
        .controller_model
        .chain
        .unwrap();
    let mut chain = serde_json::to_value(chain).unwrap();
    for (i, l) in chain["links"]
        .as_array_mut()
        .unwrap()
        .iter_mut()
        .enumerate()
    {
        let o = &mut l["joint_origin"];
        let t = 0.1 * (i + 1) as f64;
        let axis = [0.3 * t, -0.2 + t, 1.0];
        let norm = axis.iter().map(|x| x * x).sum::<f64>().sqrt();
        o["axis"] = serde_json::json!(axis.map(|x| x / norm));
        for (k, d) in [t, -0.5 * t, 0.7 * t].into_iter().enumerate() {
            o["rpy_rad"][k] = (o["rpy_rad"][k].as_f64().unwrap() + d).into();
        }
    }
    let mut panda = read(&panda_path);
    panda["plant"]["urdf"]["path"] = fixtures.join("panda/panda.urdf").to_str().unwrap().into();
    panda["controller_model"] = serde_json::json!({"model": "serial_chain", "chain": chain});
    cases.push((
        "panda-tilted".into(),
        write("panda-tilted.json", &panda),
        tuned("panda"),
    ));
    cases
}

/// The exported C feedforward and full law of each chain scenario against the simulator's
/// (docs/export.md §11.4): within 1e-12 relative (the C library's sin and cos against the
/// simulator's), and bitwise equal once the simulator's sin and cos are linked in, which shows
/// that the generated recursion repeats `robot::SerialChain::rnea` operation for operation.
#[test]
fn c_chain_feedforward_and_control_law_match_the_simulator() {
    let test = "c_chain_feedforward_and_control_law_match_the_simulator";
    let Some(cc) = cc_for(test) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let fm_src = dir.path().join("fastmath.c");
    std::fs::write(&fm_src, FASTMATH_SIN_COS).unwrap();
    for (arm, scenario, controllers) in chain_cases(dir.path()) {
        let sc = sfc_docs::load_scenario(Some(&scenario)).unwrap();
        let n = sc.dof();
        let states = chain_states(n, 48, 7 + n as u64);
        let lines: Vec<String> = states.iter().map(|s| state_line(s)).collect();
        let ff_lines: Vec<String> = states.iter().map(|s| state_line(&s[..3 * n])).collect();
        for (k, ctrl) in controllers.iter().enumerate() {
            let doc = sfc_docs::load_controller(ctrl).unwrap();
            let what = format!("{arm} {}", ctrl.file_name().unwrap().to_string_lossy());
            let (ff_ref, law_ref) = sc.plan.visit(ChainReference {
                controller: &doc,
                states: &states,
            });
            if k == 0 {
                // The simulator's feedforward is what `sfc-tune dynamics` prints for the
                // controller model.
                for (s, want) in states.iter().zip(&ff_ref).take(12) {
                    assert_eq!(&dynamics_cli(&scenario, s, n), want, "{arm}: dynamics CLI");
                }
            }
            let out = dir.path().join(format!("{arm}-{k}"));
            let sc_arg = ["--scenario", scenario.to_str().unwrap()];
            let exe = build_c_with(
                &cc,
                &out,
                ctrl,
                &sc_arg,
                CHAIN_HARNESS,
                &["-ffp-contract=off"],
            );
            let src = std::fs::read_to_string(out.join("sfc_controller.c")).unwrap();
            assert!(
                src.contains("_feedforward") && !src.contains("malloc"),
                "{what}"
            );
            if k == 0 {
                assert_only_sin_cos(&cc, &out, &what);
            }
            for (mode, want, input) in [("ff", &ff_ref, &ff_lines), ("control", &law_ref, &lines)] {
                let (worst, same) = compare_torques(
                    &format!("{what} {mode}"),
                    want,
                    &c_rows(&exe, mode, input),
                    1e-12,
                );
                eprintln!(
                    "{what} {mode}: {} torques, worst relative error {worst:e}, {same} bitwise \
                     equal",
                    n * states.len()
                );
            }
            // The same source with the simulator's sin and cos in place of the C library's.
            let fm = build_c_with(
                &cc,
                &dir.path().join(format!("{arm}-{k}-fastmath")),
                ctrl,
                &sc_arg,
                CHAIN_HARNESS,
                &[
                    "-ffp-contract=off",
                    "-fno-builtin",
                    fm_src.to_str().unwrap(),
                ],
            );
            // (The full law is compared to 1e-12 only: the exported SFC map sums its four
            // rules in another order than sfc::Sfc::phi does now.)
            let got = c_rows(&fm, "ff", &ff_lines);
            let (_, same) = compare_torques(&format!("{what} ff"), &ff_ref, &got, 1e-12);
            assert_eq!(
                same,
                n * states.len(),
                "{what} ff with the simulator's sin/cos: not every torque is bitwise equal, so \
                 the C no longer repeats robot::SerialChain::rnea operation for operation \
                 (crates/export/src/c/chain.rs follows its order)"
            );
            let lim = &sc.doc.torque_limits_nm;
            let saturated: usize = law_ref
                .iter()
                .flat_map(|t| t.iter().zip(lim).map(|(x, l)| usize::from(x.abs() == *l)))
                .sum();
            assert!(
                saturated > 0 && saturated < n * states.len(),
                "{what}: the states exercise both saturated and free torques ({saturated})"
            );
            // The guarded law on finite states: code OK and the plain law's torques.
            let control = c_rows(&exe, "control", &lines);
            for (g, c) in c_rows(&exe, "guarded", &lines).iter().zip(&control) {
                assert_eq!((g[0], &g[1..]), (0.0, &c[..]), "{what}: guarded law");
            }
            if k == 0 {
                // float: a 24-bit mantissa through the whole recursion.
                let fl = build_c_with(
                    &cc,
                    &dir.path().join(format!("{arm}-float")),
                    ctrl,
                    &[&sc_arg[..], &["--float"]].concat(),
                    CHAIN_HARNESS,
                    &["-ffp-contract=off"],
                );
                let got = c_rows(&fl, "ff", &ff_lines);
                let (worst, _) = compare_float(&format!("{what} float ff"), &ff_ref, &got, 1e-4);
                eprintln!("{what} float ff: worst error {worst:e} of the state's largest torque");
            }
        }
    }
}

/// The generated source, compiled alone, calls nothing but `sin` and `cos` (gcc at -O2 may
/// fuse the two of one angle into glibc's `sincos`): no allocation, no other library code.
fn assert_only_sin_cos(cc: &str, dir: &Path, what: &str) {
    if !has("nm", "--version") {
        return skip("assert_only_sin_cos", "no nm");
    }
    let obj = dir.join("sfc_controller.o");
    let o = Command::new(cc)
        .args(["-std=c99", "-O2", "-c", "-o"])
        .arg(&obj)
        .arg(dir.join("sfc_controller.c"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = Command::new("nm").arg("-u").arg(&obj).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    let undefined: Vec<&str> = text.split_whitespace().filter(|w| *w != "U").collect();
    assert!(
        !undefined.is_empty()
            && undefined
                .iter()
                .all(|u| ["sin", "cos", "sincos"].contains(u)),
        "{what}: undefined symbols {undefined:?}"
    );
}

/// Asserts |C - Rust| <= rel * max(largest |torque| of the state, 1 N m) (float rounding
/// scales with the largest terms of the recursion, not with each joint's torque).
fn compare_float(what: &str, want: &[Vec<f64>], got: &[Vec<f64>], rel: f64) -> (f64, usize) {
    let mut worst = 0.0_f64;
    for (k, (w, g)) in want.iter().zip(got).enumerate() {
        let scale = w.iter().fold(1.0_f64, |m, x| m.max(x.abs()));
        for (i, (w, g)) in w.iter().zip(g).enumerate() {
            let err = (w - g).abs() / scale;
            assert!(
                err <= rel,
                "{what} state {k} joint {}: Rust {w:?}, C {g:?}",
                i + 1
            );
            worst = worst.max(err);
        }
    }
    (worst, want.len())
}

/// The guarded law of a chain export: a NaN or an infinity in any input group gives
/// FAULT_INPUT and zero torques; a finite state whose recursion overflows into a NaN gives
/// FAULT_OUTPUT and zero torques (the plain law lets the NaN through).
#[test]
fn c_chain_guarded_control_faults_on_non_finite_values() {
    let Some(cc) = cc_for("c_chain_guarded_control_faults_on_non_finite_values") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let fixtures = support::root().join("fixtures");
    for arm in ["puma560", "panda"] {
        let scenario = fixtures.join(arm).join("scenario.json");
        let exe = build_c_with(
            &cc,
            &dir.path().join(arm),
            &fixtures.join(arm).join("sfc-ff.json"),
            &["--scenario", scenario.to_str().unwrap()],
            CHAIN_HARNESS,
            &[],
        );
        let n = sfc_docs::load_scenario(Some(&scenario)).unwrap().dof();
        let finite = chain_states(n, 1, 3).remove(0);
        let mut lines = vec![state_line(&finite)];
        for (group, bad) in [
            (0, f64::NAN),
            (1, f64::INFINITY),
            (2, f64::NEG_INFINITY),
            (3, f64::NAN),
            (4, f64::INFINITY),
        ] {
            let mut s = finite.clone();
            s[group * n + n - 1] = bad;
            lines.push(state_line(&s).replace("NaN", "nan"));
        }
        // Joint speeds of 1e200 rad/s: the velocity products overflow to +-inf and their
        // sums to NaN.
        let mut s = finite.clone();
        for x in &mut s[n..2 * n] {
            *x = 1e200;
        }
        lines.push(state_line(&s));
        let rows = c_rows(&exe, "guarded", &lines);
        let plain = c_rows(&exe, "control", &lines);
        assert_eq!(
            (rows[0][0], &rows[0][1..]),
            (0.0, &plain[0][..]),
            "{arm}: finite state"
        );
        let zeros = vec![0.0; n];
        for (k, row) in rows.iter().enumerate().skip(1).take(5) {
            assert_eq!(
                (row[0], &row[1..]),
                (1.0, &zeros[..]),
                "{arm} line {k}: FAULT_INPUT"
            );
        }
        assert!(plain[6].iter().any(|x| x.is_nan()), "{arm}: {:?}", plain[6]);
        assert_eq!(
            (rows[6][0], &rows[6][1..]),
            (2.0, &zeros[..]),
            "{arm}: FAULT_OUTPUT"
        );
    }
}
