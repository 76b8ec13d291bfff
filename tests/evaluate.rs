//! `sfc-tune evaluate` through the binary: the cost of a genome is the tuning document's cost
//! (docs/tuning.md §8.1) of the controller it decodes to, recomputed here from `simulate
//! --json`; answers do not depend on threads or batching; bad lines exit 2 naming the line;
//! problem documents resolve their paths and name their fields.

use std::path::Path;

mod support;
use support::{root, run_bin, simulate_metrics, write_json};

fn describe(args: &[&str]) -> serde_json::Value {
    let o = run_bin(&[&["evaluate", "--describe"], args].concat(), None);
    assert_eq!(o.code, 0, "{}", o.stderr);
    serde_json::from_str(&o.stdout).unwrap()
}

/// Genomes spread inside the bounds of a described problem: k/(n+1) of the way from the
/// lower to the upper bound, gene by gene (shifted per gene so they are not all alike).
fn genomes(d: &serde_json::Value, n: usize) -> Vec<Vec<f64>> {
    let lo: Vec<f64> = serde_json::from_value(d["lower"].clone()).unwrap();
    let hi: Vec<f64> = serde_json::from_value(d["upper"].clone()).unwrap();
    (0..n)
        .map(|k| {
            lo.iter()
                .zip(&hi)
                .enumerate()
                .map(|(i, (l, h))| {
                    let f = ((k + i) % n + 1) as f64 / (n + 1) as f64;
                    l + (h - l) * f
                })
                .collect()
        })
        .collect()
}

fn lines(gs: &[Vec<f64>]) -> String {
    gs.iter()
        .map(|g| serde_json::to_string(g).unwrap() + "\n")
        .collect()
}

fn answers(stdout: &str) -> Vec<serde_json::Value> {
    stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// J of docs/tuning.md §8.1 from the metrics of `simulate --json` with the embedded default
/// tuning's weights (error 1, steady-state error 5, RMS torque 1 relative to the limit,
/// saturation 100) and the paper scenario's limits (150, 15 N m).
fn cost_from_metrics(m: &serde_json::Value) -> f64 {
    let limits = [150.0, 15.0];
    let mut total = 0.0;
    for (j, l) in limits.iter().enumerate() {
        let x = &m["joints"][j];
        let f = |k: &str| x[k].as_f64().unwrap();
        total += f("rms_error_deg")
            + 5.0 * f("rms_error_ss_deg")
            + f("rms_torque") / l
            + 100.0 * f("saturated_fraction");
    }
    total
}

#[test]
fn a_genomes_cost_is_the_cost_of_the_controller_it_decodes_to() {
    let tmp = tempfile::tempdir().unwrap();
    for kind in ["sfc", "pd"] {
        let d = describe(&["--controller", kind]);
        let gs = genomes(&d, 3);
        let o = run_bin(&["evaluate", "--controller", kind], Some(&lines(&gs)));
        assert_eq!(o.code, 0, "{}", o.stderr);
        let costs = answers(&o.stdout);
        let o = run_bin(
            &["evaluate", "--controller", kind, "--decode"],
            Some(&lines(&gs)),
        );
        assert_eq!(o.code, 0, "{}", o.stderr);
        for (k, a) in answers(&o.stdout).iter().enumerate() {
            assert_eq!(a["index"], k);
            let c = write_json(tmp.path(), &format!("{kind}{k}.json"), &a["controller"]);
            let want = cost_from_metrics(&simulate_metrics(&c, &[]));
            let got = costs[k]["cost"].as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-12 * want.abs(),
                "{kind} genome {k}: evaluate {got}, from simulate {want}"
            );
        }
    }
}

#[test]
fn answers_do_not_depend_on_threads_or_batches_and_keep_ids_in_order() {
    let d = describe(&["--controller", "sfc"]);
    let gs = genomes(&d, 11);
    let mut input = String::new();
    for (k, g) in gs.iter().enumerate() {
        if k % 2 == 0 {
            input += &format!(
                "{{\"id\": \"g{k}\", \"genome\": {}}}\n",
                serde_json::to_string(g).unwrap()
            );
        } else {
            input += &(serde_json::to_string(g).unwrap() + "\n");
        }
        if k == 4 {
            input += "\n";
        }
    }
    let one = run_bin(
        &["evaluate", "--threads", "1", "--batch", "1"],
        Some(&input),
    );
    let two = run_bin(
        &["evaluate", "--threads", "2", "--batch", "3"],
        Some(&input),
    );
    let all = run_bin(&["evaluate", "--threads", "2"], Some(&input));
    assert_eq!(one.code, 0, "{}", one.stderr);
    assert_eq!(one.stdout, two.stdout);
    assert_eq!(one.stdout, all.stdout);
    let a = answers(&one.stdout);
    assert_eq!(a.len(), 11);
    for (k, x) in a.iter().enumerate() {
        assert_eq!(x["index"], k);
        assert_eq!(x.get("id").is_some(), k % 2 == 0);
        assert!(x["cost"].as_f64().unwrap() > 0.0);
    }
    assert_eq!(a[4]["id"], "g4");
}

#[test]
fn bad_lines_exit_2_naming_the_line_after_answering_the_lines_before() {
    let d = describe(&["--controller", "pd"]);
    let g = &genomes(&d, 1)[0];
    let good = serde_json::to_string(g).unwrap();
    let mut outside = g.clone();
    outside[2] = d["upper"][2].as_f64().unwrap() + 1.0;
    let cases: Vec<(String, &str)> = vec![
        ("[1, 2]".into(), "genome has 2 genes, the problem has 4"),
        ("[1, 2".into(), "not JSON"),
        (
            "{\"genome\": [1, \"x\", 2, 3]}".into(),
            "genome[1]: must be a number",
        ),
        ("{\"id\": 1}".into(), "genome: missing"),
        ("{\"genes\": []}".into(), "unknown field \"genes\""),
        ("17".into(), "expected a genome array"),
        (serde_json::to_string(&outside).unwrap(), "genome gene 2 = "),
    ];
    for (bad, why) in cases {
        let input = format!("{good}\n{bad}\n{good}\n");
        let o = run_bin(&["evaluate", "--controller", "pd"], Some(&input));
        assert_eq!(o.code, 2, "{bad}: {}", o.stderr);
        assert!(
            o.stderr.contains("<stdin>: line 2: "),
            "{bad}: {}",
            o.stderr
        );
        assert!(o.stderr.contains(why), "{bad}: {}", o.stderr);
        assert_eq!(
            o.stdout.lines().count(),
            1,
            "{bad}: the first line is answered"
        );
    }
    for args in [&["--batch", "0"][..], &["--threads", "0"][..]] {
        let o = run_bin(&[&["evaluate"], args].concat(), Some(""));
        assert_eq!(o.code, 2, "{args:?}");
    }
}

#[test]
fn a_problem_document_resolves_its_paths_and_names_its_fields() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let fixtures = root().join("fixtures");
    std::fs::copy(fixtures.join("paper/scenario.json"), dir.join("s.json")).unwrap();
    std::fs::copy(fixtures.join("tuning/default.json"), dir.join("t.json")).unwrap();
    let p = write_json(
        dir,
        "problem.json",
        &serde_json::json!({
            "format": "sfc-tune/problem@1",
            "scenario": "s.json",
            "tuning": "t.json",
            "controller": "pd"
        }),
    );
    // Run from another folder: the paths are the document's.
    let problem = p.to_str().unwrap();
    let via_doc = describe(&["--problem", problem]);
    let via_flags = describe(&["--controller", "pd"]);
    assert_eq!(via_doc["lower"], via_flags["lower"]);
    assert_eq!(via_doc["upper"], via_flags["upper"]);
    let input = lines(&genomes(&via_doc, 2));
    let a = run_bin(&["evaluate", "--problem", problem], Some(&input));
    let b = run_bin(&["evaluate", "--controller", "pd"], Some(&input));
    assert_eq!(a.code, 0, "{}", a.stderr);
    assert_eq!(a.stdout, b.stdout);

    let bad = |name: &str, v: serde_json::Value, want: &str| {
        let f = write_json(dir, name, &v);
        let o = run_bin(
            &["evaluate", "--problem", f.to_str().unwrap(), "--describe"],
            None,
        );
        assert_eq!(o.code, 2, "{name}: {}", o.stderr);
        assert!(o.stderr.contains(want), "{name}: {}", o.stderr);
    };
    bad(
        "kind.json",
        serde_json::json!({"format": "sfc-tune/problem@1", "controller": "lqr"}),
        "controller",
    );
    bad(
        "fmt.json",
        serde_json::json!({"format": "sfc-tune/problem@2", "controller": "pd"}),
        "format: must be \"sfc-tune/problem@1\"",
    );
    bad(
        "missing.json",
        serde_json::json!({"format": "sfc-tune/problem@1", "controller": "pd", "scenario": "nope.json"}),
        "scenario",
    );
    bad(
        "joint.json",
        serde_json::json!({"format": "sfc-tune/problem@1", "controller": "pd", "joint": 1}),
        "base: a joint-by-joint problem",
    );
    bad(
        "extra.json",
        serde_json::json!({"format": "sfc-tune/problem@1", "controller": "pd", "seed": 1}),
        "seed",
    );
    assert!(Path::new(problem).exists());
}
