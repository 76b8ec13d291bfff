//! Regression tests of issue 12 through the binary: bad input never panics or hangs (size
//! limits, malformed checkpoints, closed or full standard output), writers never clobber or
//! follow what they should not (special files, planted symlinks, existing outputs, concurrent
//! tunes), and documents that must be rejected are (duplicate keys, bad checkpoints).

use std::path::{Path, PathBuf};

mod support;
use support::{fixture, run_bin, Out};

/// Asserts exit 2 with every one of `needles` in standard error, and no panic.
fn assert_refused(o: &Out, needles: &[&str]) {
    assert!(!o.stderr.contains("panicked"), "panic: {}", o.stderr);
    assert_eq!(o.code, 2, "stdout:\n{}\nstderr:\n{}", o.stdout, o.stderr);
    for n in needles {
        assert!(o.stderr.contains(n), "{n:?} missing from:\n{}", o.stderr);
    }
}

/// The default tuning document with `from` replaced by `to`, written as `dir/t.json`.
fn tuning_with(dir: &Path, from: &str, to: &str) -> PathBuf {
    let text = sfc_tuning::doc::default_tuning_text();
    assert!(
        text.contains(from),
        "{from:?} not in the default tuning document"
    );
    let p = dir.join("t.json");
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

// ---------------------------------------------------------------------------------------
// Sizes that drive allocations have documented limits, checked before allocating.

#[test]
fn population_tournament_elitism_and_generation_limits_exit_2_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let out = d.join("out");
    let tune = |extra: &[&str]| {
        let mut a = vec!["tune", "--quiet", "--out", s(&out)];
        a.extend_from_slice(extra);
        run_bin(&a, None)
    };
    for p in [
        "9223372036854775808",
        "2305843009213693952",
        "1000000000000",
    ] {
        assert_refused(&tune(&["--population", p]), &["--population", "100000"]);
    }
    assert_refused(
        &tune(&["--generations", "18446744073709551615"]),
        &["--generations", "1000000"],
    );
    // 40 x 10^9 evaluations.
    assert_refused(
        &tune(&["--generations", "1000000", "--population", "100000"]),
        &["--generations", "10000000000"],
    );
    let cases = [
        (
            "\"population\": 40",
            "\"population\": 9223372036854775808",
            "ga.population",
            "100000",
        ),
        (
            "\"population\": 40",
            "\"population\": 10000000",
            "ga.population",
            "100000",
        ),
        (
            "\"size\": 2",
            "\"size\": 9223372036854775808",
            "ga.selection.size",
            "1000",
        ),
        (
            "\"elitism\": 2",
            "\"elitism\": 9223372036854775808",
            "ga.elitism",
            "smaller than the population",
        ),
        (
            "\"max_generations\": 100",
            "\"max_generations\": 18446744073709551615",
            "sfc.termination.max_generations",
            "1000000",
        ),
    ];
    for (from, to, field, limit) in cases {
        let t = tuning_with(d, from, to);
        let o = tune(&["--tuning", s(&t)]);
        assert_refused(&o, &["t.json", field, limit]);
    }
    assert!(!out.join("sfc-ff.json").exists());
}

#[test]
fn a_time_series_beyond_the_step_limit_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let mut sc = support::read_json(&fixture("scenario.json"));
    sc["simulation"]["duration_s"] = serde_json::json!(1e9);
    let p = support::write_json(tmp.path(), "s.json", &sc);
    let o = run_bin(
        &[
            "simulate",
            "--controller",
            s(&fixture("sfc-ff.json")),
            "--scenario",
            s(&p),
        ],
        None,
    );
    assert_refused(&o, &["s.json", "simulation.duration_s", "2000000"]);
}

// ---------------------------------------------------------------------------------------
// Checkpoints.

/// A small PD tune in `dir` writing `dir/ck.json`; returns the checkpoint as JSON.
fn small_checkpoint(dir: &Path) -> serde_json::Value {
    let o = run_bin(
        &[
            "tune",
            "--quiet",
            "--controller",
            "pd",
            "--population",
            "8",
            "--generations",
            "2",
            "--threads",
            "1",
            "--out",
            s(&dir.join("a")),
            "--checkpoint",
            s(&dir.join("ck.json")),
        ],
        None,
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    support::read_json(&dir.join("ck.json"))
}

/// Resumes the small PD tune of [`small_checkpoint`] from `ck` (written as `dir/bad.json`).
fn resume_from(dir: &Path, ck: &serde_json::Value) -> Out {
    let p = support::write_json(dir, "bad.json", ck);
    run_bin(
        &[
            "tune",
            "--quiet",
            "--controller",
            "pd",
            "--population",
            "8",
            "--generations",
            "3",
            "--threads",
            "1",
            "--out",
            s(&dir.join("b")),
            "--resume",
            s(&p),
        ],
        None,
    )
}

#[test]
fn a_checkpoint_digest_with_multibyte_characters_is_refused_without_a_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mut ck = small_checkpoint(d);
    ck["runs"]["pd"]["digest"] = serde_json::json!("é".repeat(20));
    let o = resume_from(d, &ck);
    assert_refused(&o, &["bad.json", "different setup", "éééééééééééé"]);
}

// ---------------------------------------------------------------------------------------
// Standard output closed or full.

/// One invocation of every command that prints to standard output, writing its files (if
/// any) under `dir`; the last element is the file to read standard input from, if any.
fn printing_commands(dir: &Path) -> Vec<(Vec<String>, Option<PathBuf>)> {
    let f = |n: &str| fixture(n).to_str().unwrap().to_string();
    let o = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let points = dir.join("points.txt");
    std::fs::write(&points, "0 0\n10 -50\n".repeat(2000)).unwrap();
    let v = |a: &[&str]| a.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    vec![
        (v(&["simulate", "--controller", &f("sfc-ff.json")]), None),
        (
            v(&["compare", &f("sfc-ff.json"), &f("pd-ff-ga.json")]),
            None,
        ),
        (v(&["check", &f("sfc-ff.json")]), None),
        (v(&["dynamics", "--q", "0 0", "--qd", "0 0"]), None),
        (v(&["schema", "controller"]), None),
        (
            v(&[
                "export",
                "--controller",
                &f("sfc-ff.json"),
                "--format",
                "fll",
                "--out",
                &o("fll"),
            ]),
            None,
        ),
        (
            v(&[
                "plot",
                "--controller",
                &f("sfc-ff.json"),
                "--out",
                &o("figs"),
            ]),
            None,
        ),
        (
            v(&[
                "report",
                "--controller",
                &f("sfc-ff.json"),
                "--out",
                &o("r.html"),
            ]),
            None,
        ),
        (
            v(&[
                "tune",
                "--quiet",
                "--controller",
                "pd",
                "--population",
                "8",
                "--generations",
                "2",
                "--out",
                &o("tuned"),
            ]),
            None,
        ),
        (
            v(&["eval", "--controller", &f("sfc-ff.json"), "--joint", "1"]),
            Some(points),
        ),
    ]
}

fn stdin_of(p: &Option<PathBuf>) -> std::process::Stdio {
    match p {
        Some(p) => std::fs::File::open(p).unwrap().into(),
        None => std::process::Stdio::null(),
    }
}

#[test]
fn a_closed_standard_output_ends_every_command_quietly_with_exit_0() {
    let tmp = tempfile::tempdir().unwrap();
    for (args, input) in printing_commands(tmp.path()) {
        let mut child = support::bin()
            .args(&args)
            .stdin(stdin_of(&input))
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Close the reading end before the command prints anything.
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?} printed on stderr: {err}");
    }
}

#[test]
fn a_full_standard_output_is_exit_2_naming_it() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("*** SKIPPED *** no /dev/full on this machine");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for (args, input) in printing_commands(dir.path()) {
        let o = support::bin()
            .args(&args)
            .stdin(stdin_of(&input))
            .stdout(full.try_clone().unwrap())
            .stderr(std::process::Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("<stdout>: cannot write to standard output") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
}
