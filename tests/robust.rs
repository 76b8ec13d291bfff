//! Regression tests of issue 12 through the binary: bad input never panics or hangs (size
//! limits, malformed checkpoints, closed or full standard output), writers never clobber or
//! follow what they should not (special files, planted symlinks, existing outputs, concurrent
//! tunes), and documents that must be rejected are (duplicate keys, bad checkpoints).

use std::path::{Path, PathBuf};

mod support;
use support::{assert_exit, assert_refused, fixture, run_bin, Out};

/// The GA tuning document (`fixtures/tuning/ga.json`, the embedded default until it became
/// SHADE) with `from` replaced by `to`, written as `dir/t.json`.
fn tuning_with(dir: &Path, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(support::root().join("fixtures/tuning/ga.json")).unwrap();
    assert!(
        text.contains(from),
        "{from:?} not in the GA tuning document"
    );
    let p = dir.join("t.json");
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The paper's SFC+ff definition (fixtures/paper/sfc-ff.json), as an argument.
fn sfc() -> &'static str {
    static PATH: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    PATH.get_or_init(|| s(&fixture("sfc-ff.json")).to_string())
}

/// The arguments `COMMAND --controller fixtures/paper/sfc-ff.json ARGS...`.
fn on_sfc<'a>(command: &'a str, args: &[&'a str]) -> Vec<&'a str> {
    let mut all = vec![command, "--controller", sfc()];
    all.extend_from_slice(args);
    all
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
    let o = run_bin(&on_sfc("simulate", &["--scenario", s(&p)]), None);
    assert_refused(&o, &["s.json", "simulation.duration_s", "2000000"]);
}

// ---------------------------------------------------------------------------------------
// Checkpoints.

/// A small PD tune in `dir` writing `dir/ck.json`; returns the checkpoint as JSON.
fn small_checkpoint(dir: &Path) -> serde_json::Value {
    let o = small_tune(dir, &["--out", "a", "--checkpoint", "ck.json"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    support::read_json(&dir.join("ck.json"))
}

/// Resumes the small PD tune of [`small_checkpoint`] from `ck` (written as `dir/bad.json`).
fn resume_from(dir: &Path, ck: &serde_json::Value) -> Out {
    support::write_json(dir, "bad.json", ck);
    resume(dir, "bad.json")
}

/// Continues the small PD tune of [`small_checkpoint`] to generation 3 from the checkpoint
/// `dir/name`.
fn resume(dir: &Path, name: &str) -> Out {
    small_tune(dir, &["--generations", "3", "--out", "b", "--resume", name])
}

/// Resumes the small PD tune from the text of a fresh [`small_checkpoint`] with the first
/// `from` replaced by `to`, written as `dir/name`.
fn resume_from_text(dir: &Path, from: &str, to: &str, name: &str) -> Out {
    small_checkpoint(dir);
    let text = std::fs::read_to_string(dir.join("ck.json")).unwrap();
    std::fs::write(dir.join(name), text.replacen(from, to, 1)).unwrap();
    resume(dir, name)
}

/// Asserts that the small PD tune refuses the GA tuning document with the first `from`
/// replaced by `to`, with `message` on standard error.
fn tuning_refused(dir: &Path, from: &str, to: &str, message: &str) {
    let t = tuning_with(dir, from, to);
    let o = small_tune(dir, &["--tuning", s(&t), "--out", "o"]);
    assert_refused(&o, &[message]);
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
            v(&on_sfc("export", &["--format", "fll", "--out", &o("fll")])),
            None,
        ),
        (v(&on_sfc("plot", &["--out", &o("figs")])), None),
        (v(&on_sfc("report", &["--out", &o("r.html")])), None),
        (
            v(&pd_tune_args(&["--generations", "2", "--out", &o("tuned")])),
            None,
        ),
        (v(&on_sfc("eval", &["--joint", "1"])), Some(points)),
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

// ---------------------------------------------------------------------------------------
// Writers: special files, planted symlinks, existing outputs, concurrent tunes.

/// Makes a FIFO at `p` with mkfifo(1); false (and a loud skip) where that is impossible.
fn mkfifo(p: &Path) -> bool {
    let ok = std::process::Command::new("mkfifo")
        .arg(p)
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        eprintln!("*** SKIPPED *** mkfifo {} failed", p.display());
    }
    ok
}

#[cfg(unix)]
fn is_fifo(p: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_fifo())
}

#[cfg(unix)]
#[test]
fn a_fifo_given_as_an_output_is_written_in_place_never_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let fifo = tmp.path().join("joint1.fll");
    if !mkfifo(&fifo) {
        return;
    }
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = fifo.clone();
    std::thread::spawn(move || {
        let _ = tx.send(std::fs::read_to_string(&reader));
    });
    let o = run_bin(
        &on_sfc(
            "export",
            &["--format", "fll", "--joint", "1", "--out", s(&fifo)],
        ),
        None,
    );
    let still_fifo = is_fifo(&fifo);
    if !still_fifo {
        // Release the reader thread, which waits for a writer that never came.
        let _ = std::fs::remove_file(&fifo);
    }
    assert!(still_fifo, "the FIFO was replaced; {}", o.stderr);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let got = rx
        .recv_timeout(std::time::Duration::from_secs(30))
        .expect("the reader saw the export")
        .unwrap();
    assert!(got.contains("\nEngine: sfc_joint1\n"), "{got}");
    // A directory is never an output file.
    let o = run_bin(
        &on_sfc("report", &["--out", s(tmp.path()), "--force"]),
        None,
    );
    assert_refused(&o, &["is a directory"]);
    assert!(tmp.path().is_dir());
}

/// Every entry of `dir` by name, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[cfg(unix)]
#[test]
fn symlinks_planted_at_the_old_temporary_names_are_not_followed() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let victim = d.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    // (output, the temporary name the writers used to open with O_TRUNC, command)
    let cases: [(&str, &str, Vec<&str>); 3] = [
        ("r.html", "r.html.tmp", on_sfc("report", &["--out"])),
        ("m.json", "m.json.tmp", on_sfc("simulate", &["--json"])),
        (
            "j1.fis",
            "j1.fis.tmp",
            on_sfc("export", &["--format", "fis", "--joint", "1", "--out"]),
        ),
    ];
    let mut expected = vec!["victim.txt".to_string()];
    for (out, planted, mut args) in cases {
        std::os::unix::fs::symlink(&victim, d.join(planted)).unwrap();
        let target = d.join(out);
        args.push(s(&target));
        let o = run_bin(&args, None);
        assert_eq!(o.code, 0, "{args:?}: {}", o.stderr);
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        assert!(std::fs::symlink_metadata(d.join(planted))
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(std::fs::metadata(&target).unwrap().len() > 100);
        expected.push(out.to_string());
        expected.push(planted.to_string());
    }
    // No temporary file is left behind.
    expected.sort();
    assert_eq!(names(d), expected);
}

#[test]
fn existing_output_files_are_replaced_only_with_force() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let sfc = fixture("sfc-ff.json");
    let p = |n: &str| d.join(n);
    let fll_dir = p("fll");
    std::fs::create_dir(&fll_dir).unwrap();
    let figs = p("figs");
    std::fs::create_dir(&figs).unwrap();
    // (a file the command writes, the command)
    let cases: Vec<(PathBuf, Vec<String>)> = vec![
        (p("r.html"), on_sfc("report", &["--out", s(&p("r.html"))])),
        (
            p("run.csv"),
            on_sfc("simulate", &["--csv", s(&p("run.csv"))]),
        ),
        (
            p("m.json"),
            on_sfc("simulate", &["--json", s(&p("m.json"))]),
        ),
        (
            p("c.json"),
            vec!["compare", s(&sfc), "--json", s(&p("c.json"))],
        ),
        (
            p("k.json"),
            vec!["check", s(&sfc), "--json", s(&p("k.json"))],
        ),
        (
            p("j.fis"),
            on_sfc(
                "export",
                &["--format", "fis", "--joint", "1", "--out", s(&p("j.fis"))],
            ),
        ),
        (
            fll_dir.join("joint2.fll"),
            on_sfc("export", &["--format", "fll", "--out", s(&fll_dir)]),
        ),
        (
            figs.join("joint1-membership.svg"),
            on_sfc("plot", &["--joint", "1", "--out", s(&figs)]),
        ),
    ]
    .into_iter()
    .map(|(f, a)| (f, a.into_iter().map(String::from).collect()))
    .collect();
    for (file, args) in &cases {
        std::fs::write(file, "mine").unwrap();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = run_bin(&args, None);
        assert_refused(&o, &[s(file), "exists", "--force"]);
        assert_eq!(std::fs::read_to_string(file).unwrap(), "mine", "{args:?}");
        let o = run_bin(&[&args[..], &["--force"]].concat(), None);
        assert_eq!(o.code, 0, "{args:?}: {}", o.stderr);
        assert_ne!(std::fs::read_to_string(file).unwrap(), "mine", "{args:?}");
    }
}

#[test]
fn an_output_file_in_a_missing_directory_is_written_and_the_creation_reported() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("new/dir/r.html");
    let o = run_bin(&on_sfc("report", &["--out", s(&out)]), None);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.contains(&format!(
            "created directory {}",
            tmp.path().join("new/dir").display()
        )),
        "{}",
        o.stderr
    );
    assert!(out.is_file());
}

/// The arguments `tune --quiet --controller pd --population 8 ARGS...` of a small PD tune.
fn pd_tune_args<'a>(args: &[&'a str]) -> Vec<&'a str> {
    let mut all = vec!["tune", "--quiet", "--controller", "pd", "--population", "8"];
    all.extend_from_slice(args);
    all
}

/// A small PD tune in `dir` with `extra` arguments (2 generations unless they say otherwise)
/// of the GA document (`fixtures/tuning/ga.json`) unless they give `--tuning`: the checkpoint
/// cases below state the GA's counts (8 + 6 evaluations per generation with 2 elites).
fn small_tune(dir: &Path, extra: &[&str]) -> Out {
    let mut a = pd_tune_args(&["--threads", "1"]);
    if !extra.contains(&"--generations") {
        a.extend(["--generations", "2"]);
    }
    let ga = support::root().join("fixtures/tuning/ga.json");
    if !extra.contains(&"--tuning") {
        a.extend(["--tuning", s(&ga)]);
    }
    a.extend_from_slice(extra);
    let mut cmd = support::bin();
    cmd.current_dir(dir).args(&a);
    support::run_cmd(cmd, None)
}

#[test]
fn tune_replaces_another_runs_outputs_or_checkpoint_only_with_force() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let o = small_tune(d, &["--out", "o", "--checkpoint", "ck.json"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let first = std::fs::read(d.join("o/pd-ff.json")).unwrap();
    // Another seed is another run.
    let o = small_tune(d, &["--out", "o", "--seed", "9"]);
    assert_refused(&o, &["o/pd-ff.json", "another run", "--force"]);
    assert_eq!(std::fs::read(d.join("o/pd-ff.json")).unwrap(), first);
    // The same run again (here: more generations) replaces its own outputs.
    let o = small_tune(d, &["--out", "o", "--generations", "3"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = small_tune(d, &["--out", "o", "--seed", "9", "--force"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_ne!(std::fs::read(d.join("o/pd-ff.json")).unwrap(), first);
    // A file of another kind in the way.
    std::fs::write(d.join("o/history-pd.csv"), "mine").unwrap();
    std::fs::remove_file(d.join("o/pd-ff.json")).unwrap();
    let o = small_tune(d, &["--out", "o"]);
    assert_refused(&o, &["history-pd.csv", "not an output of this run"]);
    // An existing checkpoint is continued with --resume or replaced with --force.
    let ck = std::fs::read(d.join("ck.json")).unwrap();
    let o = small_tune(d, &["--out", "p", "--checkpoint", "ck.json"]);
    assert_refused(
        &o,
        &["--checkpoint ck.json", "exists", "--resume", "--force"],
    );
    assert_eq!(std::fs::read(d.join("ck.json")).unwrap(), ck);
    let o = small_tune(d, &["--out", "p", "--checkpoint", "ck.json", "--force"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let o = small_tune(
        d,
        &["--out", "p", "--resume", "ck.json", "--generations", "4"],
    );
    assert_eq!(o.code, 0, "{}", o.stderr);
    // No lock or temporary file is left behind.
    assert_eq!(
        names(&d.join("p")),
        ["history-pd.csv", "history-pd.svg", "pd-ff.json"]
    );
    assert_eq!(names(d), ["ck.json", "o", "p"]);
}

#[test]
fn a_second_concurrent_tune_on_the_same_out_or_checkpoint_exits_2_naming_the_holder() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mut first = support::bin()
        .current_dir(d)
        .args([
            "tune",
            "--quiet",
            "--controller",
            "pd",
            "--population",
            "8",
            "--generations",
            "100000",
            "--threads",
            "1",
            "--out",
            "a",
            "--checkpoint",
            "ck.json",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let holder = format!("pid {}", first.id());
    let t0 = std::time::Instant::now();
    let locked = |p: &str| std::fs::read_to_string(d.join(p)).is_ok_and(|t| t == holder);
    while !(locked("a/.sfc-tune.lock") && locked("ck.json.lock"))
        && t0.elapsed() < std::time::Duration::from_secs(60)
    {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let same_out = small_tune(d, &["--out", "a", "--force"]);
    let same_checkpoint = small_tune(d, &["--out", "b", "--checkpoint", "ck.json", "--force"]);
    let _ = first.kill();
    let _ = first.wait();
    assert_refused(
        &same_out,
        &["--out a", "in use by another sfc-tune tune", &holder],
    );
    assert_refused(
        &same_checkpoint,
        &[
            "--checkpoint ck.json",
            "in use by another sfc-tune tune",
            &holder,
        ],
    );
    // The killed run's lock files hold no lock: the next run takes them over and removes them.
    let o = small_tune(d, &["--out", "a", "--checkpoint", "ck.json", "--force"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(!d.join("a/.sfc-tune.lock").exists() && !d.join("ck.json.lock").exists());
}

// ---------------------------------------------------------------------------------------
// Documents that must be rejected.

/// The text of fixture `name` with the first `from` replaced by `to`, as `dir/name`.
fn fixture_with(dir: &Path, name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(fixture(name)).unwrap();
    assert!(text.contains(from), "{from:?} not in {name}");
    let p = dir.join(name);
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

#[test]
fn duplicate_keys_are_rejected_in_every_document_naming_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // Controller.
    let c = fixture_with(
        d,
        "pd-ff-ga.json",
        "\"kind\": \"pd_ff\"",
        "\"kind\": \"pd_ff\", \"kind\": \"sfc_ff\"",
    );
    let o = run_bin(&["check", s(&c)], None);
    assert_refused(&o, &["pd-ff-ga.json: kind: duplicate key \"kind\""]);
    // Scenario (also through check with a PD controller, which used to skip the scenario).
    let sc = fixture_with(
        d,
        "scenario.json",
        "\"step_s\": 0.0025",
        "\"step_s\": 0.0025, \"step_s\": 0.5",
    );
    for args in [
        on_sfc("simulate", &["--scenario", s(&sc)]),
        vec!["check", s(&fixture("pd-ff-ga.json")), "--scenario", s(&sc)],
    ] {
        let o = run_bin(&args, None);
        assert_refused(
            &o,
            &["scenario.json: simulation.step_s: duplicate key \"step_s\""],
        );
    }
    // Tuning document.
    tuning_refused(
        d,
        "\"population\": 40",
        "\"population\": 40, \"population\": 6",
        "t.json: ga.population: duplicate key \"population\"",
    );
    // Checkpoint.
    let o = resume_from_text(
        d,
        "\"generation\":",
        "\"generation\":0,\"generation\":",
        "dup.json",
    );
    assert_refused(
        &o,
        &[
            "dup.json",
            "runs.pd.state.generation: duplicate key \"generation\"",
        ],
    );
}

#[test]
fn syntax_errors_in_tuning_documents_and_checkpoints_name_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let seed = "t.json: ga.seed: not valid JSON";
    tuning_refused(d, "\"seed\": 1", "\"seed\": tru", seed);
    tuning_refused(
        d,
        "\"crossover_probability\": 0.9",
        "\"crossover_probability\": NaN",
        "t.json: ga.crossover_probability: must be a finite number",
    );
    let o = resume_from_text(
        d,
        "\"best_cost\":",
        "\"best_cost\":Infinity,\"x\":",
        "bad.json",
    );
    assert_refused(
        &o,
        &[
            "bad.json",
            "runs.pd.state.best_cost: must be a finite number",
        ],
    );
}

/// An edit of a JSON document.
type Edit = fn(&mut serde_json::Value);

#[test]
fn checkpoint_fields_are_validated_against_the_run_they_continue() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let good = small_checkpoint(d);
    let cases: Vec<(Edit, &str, &str)> = vec![
        (
            |c| c["runs"]["pd"]["state"]["generation"] = u64::MAX.into(),
            "runs.pd.state.generation",
            "at most 1000000",
        ),
        (
            |c| c["runs"]["pd"]["state"]["evaluations"] = u64::MAX.into(),
            "runs.pd.state.evaluations",
            "must be 20 after generation 2",
        ),
        (
            |c| c["runs"]["pd"]["state"]["population"][0][0] = 1e308.into(),
            "runs.pd.state.population[0][0]",
            "outside its bounds",
        ),
        (
            |c| c["runs"]["pd"]["state"]["best_genome"][1] = (-1e308).into(),
            "runs.pd.state.best_genome[1]",
            "outside its bounds",
        ),
        (
            |c| {
                let h = c["runs"]["pd"]["state"]["history"].as_array_mut().unwrap();
                h.pop();
            },
            "runs.pd.state.history",
            "one per generation",
        ),
        (
            |c| c["runs"]["pd"]["state"]["history"][1]["evaluations"] = 4559.into(),
            "runs.pd.state.history[1].evaluations",
            "must be 14",
        ),
        (
            |c| c["runs"]["pd"]["state"]["Name"] = 1.into(),
            "runs.pd.state",
            "unknown field `Name`",
        ),
        (
            |c| c["runs"]["pd"]["state"]["history"][0]["Name"] = 1.into(),
            "runs.pd.state.history[0]",
            "unknown field `Name`",
        ),
        (|c| c["extra"] = 1.into(), ".", "unknown field `extra`"),
        (
            |c| {
                let pd = c["runs"]["pd"].clone();
                c["runs"]["other"] = pd;
            },
            "runs.other",
            "unknown run",
        ),
    ];
    for (modify, field, rule) in cases {
        let mut ck = good.clone();
        modify(&mut ck);
        let o = resume_from(d, &ck);
        assert_refused(&o, &["bad.json", field, rule]);
    }
    // The unmodified checkpoint resumes.
    let o = resume_from(d, &good);
    assert_eq!(o.code, 0, "{}", o.stderr);
}

#[test]
fn check_with_an_unreadable_scenario_fails_whatever_the_controller() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let missing = d.join("nonexistent.json");
    let garbage = d.join("garbage.json");
    std::fs::write(&garbage, "garbage").unwrap();
    let number = d.join("42.json");
    std::fs::write(&number, "42").unwrap();
    let latin1 = d.join("latin1.json");
    std::fs::write(&latin1, b"{\"name\": \"\xe9\"}").unwrap();
    let invalid_sfc = fixture_with(d, "sfc-ff.json", "53.77", "5.1");
    for ctrl in [fixture("pd-ff-ga.json"), invalid_sfc] {
        for sc in [&missing, &garbage, &number, &latin1] {
            let o = run_bin(&["check", s(&ctrl), "--scenario", s(sc)], None);
            assert_refused(&o, &[s(sc)]);
        }
    }
}

#[test]
fn eval_quotes_only_a_short_prefix_of_a_rejected_line() {
    let line = format!("1 {}\n", "x".repeat(1_000_000));
    let o = run_bin(
        &[
            "eval",
            "--controller",
            s(&fixture("sfc-ff.json")),
            "--joint",
            "1",
        ],
        Some(&line),
    );
    assert_refused(
        &o,
        &["<stdin>: line 1", "\"1 xxxxx", "1000002 bytes in all"],
    );
    assert!(o.stderr.len() < 400, "{} bytes of message", o.stderr.len());
}

#[test]
fn dynamics_with_overflowing_terms_is_a_diverged_evaluation() {
    let o = run_bin(&["dynamics", "--q", "0 0", "--qd", "1e308 1e308"], None);
    assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    assert_eq!(o.code, 1, "{}{}", o.stdout, o.stderr);
    assert!(o.stdout.is_empty(), "{}", o.stdout);
    assert!(o.stderr.contains("is not finite"), "{}", o.stderr);
    let o = run_bin(
        &[
            "dynamics",
            "--q",
            "0 0",
            "--qd",
            "1e308 1e308",
            "--json",
            "-",
        ],
        None,
    );
    assert_eq!(o.code, 1, "{}", o.stderr);
    assert!(o.stdout.is_empty(), "{}", o.stdout);
}

#[test]
fn the_adaptive_step_budget_is_a_scenario_setting() {
    // A budget of 50 steps cannot cover 10 s with rtol 1e-8: the run gives up at once and
    // says which setting raises the budget; a budget of 0 is refused at load.
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(fixture("scenario.json")).unwrap();
    let with = |budget: &str| {
        text.replace(
            r#""kind": "dp5""#,
            &format!(r#""kind": "dp45", "rtol": 1e-8, "atol": 1e-10, "h_min_s": 1e-9, "max_steps": {budget}"#),
        )
    };
    let small = tmp.path().join("small.json");
    std::fs::write(&small, with("50")).unwrap();
    let ctrl = fixture("sfc-ff.json");
    let simulate_on = |scenario: &Path| {
        run_bin(
            &[
                "simulate",
                "--controller",
                s(&ctrl),
                "--scenario",
                s(scenario),
            ],
            None,
        )
    };
    let o = simulate_on(&small);
    assert_exit(
        &o,
        1,
        &["budget of 50 steps", "simulation.integrator.max_steps"],
    );
    let zero = tmp.path().join("zero.json");
    std::fs::write(&zero, with("0")).unwrap();
    let o = simulate_on(&zero);
    assert_refused(&o, &["simulation.integrator.max_steps", "at least 1"]);
}

// ---------------------------------------------------------------------------------------
// Unknown fields inside tagged enums.

#[test]
fn unknown_fields_inside_tagged_enums_are_refused_naming_the_path() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    type Edit = fn(&mut serde_json::Value);
    // Scenario: every tagged enum, unit-like variants (no settings) and variants with settings.
    let scenario_cases: Vec<(Edit, &str, &str)> = vec![
        (
            |s| {
                s["simulation"]["controller_mode"] =
                    serde_json::json!({"kind": "continuous", "Name": 1})
            },
            "simulation.controller_mode",
            "Name",
        ),
        (
            |s| s["simulation"]["integrator"] = serde_json::json!({"kind": "rk4", "order": 4}),
            "simulation.integrator",
            "order",
        ),
        (
            |s| s["simulation"]["integrator"] = serde_json::json!({"kind": "dp5", "order": 5}),
            "simulation.integrator",
            "order",
        ),
        (
            |s| {
                s["simulation"]["integrator"] = serde_json::json!({
                    "kind": "dp45", "rtol": 1e-6, "atol": 1e-8, "h_min_s": 1e-9, "order": 5
                })
            },
            "simulation.integrator",
            "order",
        ),
        (
            |s| {
                s["simulation"]["controller_mode"] =
                    serde_json::json!({"kind": "sampled", "period_s": 0.0025, "hold": 1})
            },
            "simulation.controller_mode",
            "hold",
        ),
        (
            |s| s["trajectory"]["smooth"] = serde_json::json!(true),
            "trajectory",
            "smooth",
        ),
    ];
    for (edit, field, key) in scenario_cases {
        let mut sc = support::read_json(&fixture("scenario.json"));
        edit(&mut sc);
        let p = support::write_json(d, "s.json", &sc);
        let o = run_bin(&on_sfc("simulate", &["--scenario", s(&p)]), None);
        assert_refused(&o, &["s.json", field, key, "unknown field"]);
    }
    // The rig's velocity estimators (a scenario with a rig section).
    let rig = support::root().join("fixtures/paper-rig/scenario.json");
    for (estimator, key) in [
        (serde_json::json!({"kind": "exact", "gain": 1}), "gain"),
        (
            serde_json::json!({"kind": "backward_difference", "gain": 1}),
            "gain",
        ),
        (
            serde_json::json!({"kind": "filtered_difference", "cutoff_rad_s": 50.0, "gain": 1}),
            "gain",
        ),
    ] {
        let mut sc = support::read_json(&rig);
        sc["rig"]["joints"][0]["velocity"] = estimator;
        let p = support::write_json(d, "rig.json", &sc);
        let o = run_bin(&on_sfc("simulate", &["--scenario", s(&p)]), None);
        assert_refused(&o, &["rig.json", "rig.joints[0].velocity", key]);
    }
    // Tuning: the robust aggregate and the GA operators. `tune --quiet ARGS` with the tuning
    // document `t` (as t.json).
    let tune_with = |t: &serde_json::Value, args: &[&str]| {
        let p = support::write_json(d, "t.json", t);
        let out = d.join("out");
        let mut all = vec!["tune", "--quiet"];
        all.extend_from_slice(args);
        all.extend(["--tuning", s(&p), "--out", s(&out)]);
        run_bin(&all, None)
    };
    let robust = support::root().join("fixtures/paper-rig/tuning-robust.json");
    let rig_scenario = support::root().join("fixtures/paper-rig/scenario.json");
    let aggregates = [
        serde_json::json!({"kind": "mean", "level": 0.5}),
        serde_json::json!({"kind": "worst", "level": 0.5}),
        serde_json::json!({"kind": "cvar", "level": 0.5, "factor": 1}),
    ];
    for a in aggregates {
        let mut t = support::read_json(&robust);
        t["robust"]["aggregate"] = a;
        let o = tune_with(&t, &["--scenario", s(&rig_scenario)]);
        assert_refused(&o, &["t.json", "robust.aggregate", "unknown field"]);
    }
    let mut t: serde_json::Value = serde_json::from_str(sfc_tuning::default_tuning_text()).unwrap();
    t["ga"]["selection"]["extra"] = serde_json::json!(1);
    let o = tune_with(&t, &[]);
    assert_refused(&o, &["t.json", "ga.selection", "extra"]);
}

// ---------------------------------------------------------------------------------------
// A closed, full or broken standard error.

/// Runs `sh -c SCRIPT` with the binary in `$B` and the SFC fixture in `$F`; returns the
/// exit code (standard output discarded, standard error as the script redirects it).
fn sh_with_bin(script: &str) -> i32 {
    let o = std::process::Command::new("sh")
        .arg("-c")
        .arg(script)
        .env("B", env!("CARGO_BIN_EXE_sfc-tune"))
        .env("F", fixture("sfc-ff.json"))
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .status()
        .unwrap();
    o.code().expect("sh exited normally")
}

#[test]
fn a_closed_full_or_broken_standard_error_never_panics() {
    // An error (exit 2) and a success that writes to standard error (the created-directory
    // note), each with standard error closed, full, and a pipe whose reader has gone.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("new-dir/m.json");
    let commands = [
        ("\"$B\" simulate --controller /nonexistent.json", 2),
        (
            &*format!(
                "\"$B\" simulate --controller \"$F\" --json {} --force",
                out.display()
            ),
            0,
        ),
    ];
    for (cmd, code) in commands {
        for redirect in ["2>&-", "2>/dev/full"] {
            let _ = std::fs::remove_dir_all(tmp.path().join("new-dir"));
            let got = sh_with_bin(&format!("{cmd} {redirect}"));
            assert_eq!(got, code, "{cmd} {redirect}");
        }
        // A pipe whose reader has gone: the read end is closed before the binary writes.
        let _ = std::fs::remove_dir_all(tmp.path().join("new-dir"));
        let mut child = support::bin();
        let args: Vec<String> = if code == 2 {
            vec![
                "simulate".into(),
                "--controller".into(),
                "/nonexistent.json".into(),
            ]
        } else {
            vec![
                "simulate".into(),
                "--controller".into(),
                fixture("sfc-ff.json").display().to_string(),
                "--json".into(),
                out.display().to_string(),
            ]
        };
        child
            .args(&args)
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped());
        let mut c = child.spawn().unwrap();
        drop(c.stderr.take());
        let status = c.wait().unwrap();
        assert_eq!(
            status.code(),
            Some(code),
            "{args:?} with a broken stderr pipe"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Inputs that are not regular files are refused, never opened (a FIFO would block).

/// Runs the binary with `args` in `dir`, killing it after 20 s (a hang fails the test).
fn run_with_timeout(dir: &Path, args: &[&str]) -> Out {
    let mut cmd = support::bin();
    cmd.current_dir(dir)
        .args(args)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    let mut child = cmd.spawn().unwrap();
    let t0 = std::time::Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if t0.elapsed() > std::time::Duration::from_secs(20) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?} still running after 20 s (blocked on a FIFO?)");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    Out {
        code: o.status.code().expect("exited normally"),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

#[test]
fn a_fifo_or_device_given_as_an_input_is_refused_without_blocking() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let fifo = d.join("ck.fifo");
    if !mkfifo(&fifo) {
        return;
    }
    let f = s(&fifo);
    let cases: Vec<Vec<&str>> = vec![
        vec!["tune", "--quiet", "--resume", f, "--out", "o1"],
        vec!["simulate", "--controller", f],
        on_sfc("simulate", &["--scenario", f]),
        vec!["check", f],
        vec!["tune", "--quiet", "--tuning", f, "--out", "o2"],
        vec!["report", "--controller", f, "--out", "r.html"],
        vec!["simulate", "--controller", "/dev/zero"],
        vec!["simulate", "--controller", "."],
    ];
    for a in cases {
        let o = run_with_timeout(d, &a);
        let path = a[a
            .iter()
            .position(|x| *x == f || *x == "/dev/zero" || *x == ".")
            .unwrap()];
        assert_refused(&o, &[path, "not a regular file"]);
    }
    assert!(is_fifo(&fifo), "the FIFO is left as it was");
}

// ---------------------------------------------------------------------------------------
// Errors name the file and the field.

#[test]
fn a_non_finite_trajectory_names_the_scenario_file_and_the_trajectory() {
    let tmp = tempfile::tempdir().unwrap();
    for integrator in [
        serde_json::json!({"kind": "dp5"}),
        serde_json::json!({"kind": "dp45", "rtol": 1e-6, "atol": 1e-8, "h_min_s": 1e-9}),
    ] {
        let mut sc = support::read_json(&fixture("scenario.json"));
        sc["trajectory"]["joints"][0]["b_rad"] = serde_json::json!(1e308);
        sc["trajectory"]["joints"][0]["c_rad"] = serde_json::json!(1e308);
        sc["simulation"]["integrator"] = integrator;
        let p = support::write_json(tmp.path(), "traj.json", &sc);
        let o = run_bin(&on_sfc("simulate", &["--scenario", s(&p)]), None);
        // The file, then the field (before: no field for dp5, a failed run for dp45).
        assert_refused(&o, &["traj.json: trajectory: ", "not finite"]);
    }
}

#[test]
fn a_base_controller_of_another_arm_names_the_base_file_and_the_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let mut c = support::read_json(&fixture("sfc-ff.json"));
    c["joints"].as_array_mut().unwrap().truncate(1);
    let base = support::write_json(tmp.path(), "one-joint.json", &c);
    let o = run_bin(
        &[
            "tune",
            "--quiet",
            "--controller",
            "sfc",
            "--joint",
            "1",
            "--base",
            s(&base),
            "--out",
            s(&tmp.path().join("out")),
        ],
        None,
    );
    assert_refused(
        &o,
        &[
            "--base",
            "one-joint.json",
            "1 joint",
            "embedded paper scenario",
            "2",
        ],
    );
}

#[test]
fn dynamics_with_the_wrong_number_of_values_says_how_many_and_names_the_scenario() {
    let o = run_bin(&["dynamics", "--q", "0 0 0", "--qd", "0 0"], None);
    assert_refused(
        &o,
        &[
            "--q",
            "3 values given",
            "embedded paper scenario",
            "2 joints",
        ],
    );
    let puma = support::root().join("fixtures/puma560/scenario.json");
    let o = run_bin(
        &[
            "dynamics",
            "--scenario",
            s(&puma),
            "--q",
            "0 0 0 0 0 0",
            "--qd",
            "0",
        ],
        None,
    );
    assert_refused(
        &o,
        &["--qd", "1 value given", "puma560/scenario.json", "6 joints"],
    );
}

// ---------------------------------------------------------------------------------------
// Full devices: a small tmpfs mounted by the test.

/// A tmpfs of `size` mounted on a fresh temporary directory; unmounted on drop.
struct Tmpfs {
    dir: tempfile::TempDir,
}

impl Tmpfs {
    /// Mounts one, or prints a loud skip and returns None where mounting is not possible
    /// (not root, no mount(8), a container without the capability).
    fn mount(size: &str) -> Option<Tmpfs> {
        let dir = tempfile::tempdir().unwrap();
        let ok = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir.path())
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            eprintln!(
                "*** SKIPPED *** cannot mount a tmpfs on {} (needs root and mount(8)): the \
                 full-device tests did not run",
                dir.path().display()
            );
            return None;
        }
        Some(Tmpfs { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Fills the device but for `free_pages` pages of 4 KiB, with the file `.filler`.
    fn fill(&self, free_pages: usize) {
        use std::io::Write;
        let filler = self.path().join(".filler");
        let _ = std::fs::remove_file(&filler);
        let mut f = std::fs::File::create(&filler).unwrap();
        let page = [0u8; 4096];
        let mut pages = 0usize;
        while f.write_all(&page).is_ok() {
            pages += 1;
        }
        drop(f);
        let keep = pages.saturating_sub(free_pages);
        std::fs::OpenOptions::new()
            .write(true)
            .open(&filler)
            .unwrap()
            .set_len((keep * 4096) as u64)
            .unwrap();
    }

    /// Frees the device again.
    fn empty(&self) {
        let _ = std::fs::remove_file(self.path().join(".filler"));
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount")
            .arg(self.dir.path())
            .status();
    }
}

/// Every entry under `dir` (recursively, relative), sorted, but the filler.
fn tree(dir: &Path) -> Vec<String> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(base).unwrap().display().to_string();
            if rel == ".filler" {
                continue;
            }
            if p.is_dir() {
                walk(base, &p, out);
            }
            out.push(rel);
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

#[test]
fn writes_to_a_full_device_exit_2_naming_the_path_and_leave_the_previous_file() {
    let Some(fs) = Tmpfs::mount("64k") else {
        return;
    };
    let d = fs.path();
    let ck_out = tempfile::tempdir().unwrap();
    std::fs::create_dir(d.join("fll")).unwrap();
    let cases: Vec<(&str, Vec<String>)> = vec![
        ("m.json", on_sfc("simulate", &["--json"])),
        (
            "j1.fll",
            on_sfc("export", &["--format", "fll", "--joint", "1", "--out"]),
        ),
        (
            "fll/joint1.fll",
            on_sfc("export", &["--format", "fll", "--out"]),
        ),
        ("r.html", on_sfc("report", &["--out"])),
        (
            "ck.json",
            pd_tune_args(&[
                "--generations",
                "2",
                "--out",
                s(ck_out.path()),
                "--checkpoint",
            ]),
        ),
    ]
    .into_iter()
    .map(|(file, a)| (file, a.into_iter().map(String::from).collect()))
    .collect();
    for (file, args) in cases {
        let target = d.join(file);
        std::fs::write(&target, "previous\n").unwrap();
        let before = tree(d);
        let mut a: Vec<&str> = args.iter().map(|x| x.as_str()).collect();
        // export into a directory gives the directory.
        let given = if file == "fll/joint1.fll" {
            d.join("fll")
        } else {
            target.clone()
        };
        a.push(s(&given));
        a.push("--force");
        fs.fill(0);
        let o = run_bin(&a, None);
        fs.empty();
        assert_refused(&o, &[s(&target)]);
        assert_eq!(
            std::fs::read_to_string(&target).unwrap(),
            "previous\n",
            "{file}: the previous file is intact"
        );
        assert_eq!(tree(d), before, "{file}: no temporary file is left");
    }
}

#[test]
fn a_tune_whose_out_fills_up_leaves_the_previous_complete_set() {
    let Some(fs) = Tmpfs::mount("256k") else {
        return;
    };
    let out = fs.path().join("out");
    let tune = |seed: &str| {
        run_bin(
            &[
                "tune",
                "--quiet",
                "--controller",
                "both",
                "--population",
                "6",
                "--generations",
                "2",
                "--threads",
                "1",
                "--seed",
                seed,
                "--force",
                "--out",
                s(&out),
            ],
            None,
        )
    };
    let o = tune("1");
    assert_eq!(o.code, 0, "{}", o.stderr);
    let read_set = || {
        tree(&out)
            .into_iter()
            .map(|n| {
                let bytes = std::fs::read(out.join(&n)).unwrap_or_default();
                (n, bytes)
            })
            .collect::<Vec<_>>()
    };
    let previous = read_set();
    assert_eq!(previous.len(), 6, "{:?}", tree(&out));
    // No room at all, then room for a page or a few: the device fills at the first file or
    // mid-way through the set.
    let mut failed = Vec::new();
    for free in [0, 1, 2, 4] {
        fs.fill(free);
        let o = tune("2");
        fs.empty();
        if o.code == 0 {
            // It all fitted: the new complete set, then; put the previous one back.
            assert_eq!(tree(&out).len(), 6);
            let o = tune("1");
            assert_eq!(o.code, 0, "{}", o.stderr);
            continue;
        }
        assert_refused(&o, &[s(&out), "previous complete set"]);
        assert_eq!(
            read_set(),
            previous,
            "free pages {free}: the previous set is intact"
        );
        failed.push(free);
    }
    // With no page free the first file fails; with one, a later one (mid-way).
    assert!(
        failed.contains(&0) && failed.contains(&1),
        "the device did not fill as planned: failed with {failed:?} free pages"
    );
}

// ---------------------------------------------------------------------------------------
// Found by the in-project fuzzer (crates/fuzz).

#[test]
fn check_on_an_arm_whose_parameters_overflow_ends() {
    // An inertia of -1e308 off the diagonal: the arm's matrices hold infinities, on which
    // the eigenvalue and SVD solvers of the certificate never converged (check hung).
    let tmp = tempfile::tempdir().unwrap();
    let puma = support::root().join("fixtures/puma560");
    let mut sc = support::read_json(&puma.join("scenario.json"));
    for part in ["plant", "controller_model"] {
        sc[part]["chain"]["links"][2]["inertia_kg_m2"][3] = serde_json::json!(-1e308);
    }
    sc["simulation"]["duration_s"] = serde_json::json!(0.1);
    sc["simulation"]["steady_state_start_s"] = serde_json::json!(0.05);
    let p = support::write_json(tmp.path(), "overflow.json", &sc);
    let o = run_with_timeout(
        tmp.path(),
        &[
            "check",
            s(&puma.join("sfc-ff.json")),
            "--scenario",
            s(&p),
            "--samples",
            "500",
        ],
    );
    assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    assert!(o.code <= 2, "{}\n{}", o.stdout, o.stderr);
}

#[test]
fn a_controller_with_more_joints_than_any_arm_is_refused_at_once() {
    // 3002 copies of a joint: check analysed every one (minutes) before the joint count was
    // limited to the largest arm's.
    let tmp = tempfile::tempdir().unwrap();
    let mut c = support::read_json(&fixture("sfc-ff.json"));
    let j = c["joints"][0].clone();
    c["joints"] = serde_json::Value::Array(vec![j; 3002]);
    let p = support::write_json(tmp.path(), "many.json", &c);
    for args in [
        vec!["check", s(&p)],
        vec!["simulate", "--controller", s(&p)],
        vec![
            "export",
            "--controller",
            s(&p),
            "--format",
            "fll",
            "--out",
            "x",
        ],
    ] {
        let o = run_with_timeout(tmp.path(), &args);
        assert_refused(&o, &["many.json", "joints", "3002", "at most 7"]);
    }
}

#[test]
fn a_missing_or_unknown_top_level_key_is_named_as_the_field() {
    // Found by the fuzzer: "missing field `joints`" named no field.
    let tmp = tempfile::tempdir().unwrap();
    let mut c = support::read_json(&fixture("sfc-ff.json"));
    c.as_object_mut().unwrap().remove("joints");
    let p = support::write_json(tmp.path(), "nojoints.json", &c);
    let o = run_bin(&["simulate", "--controller", s(&p)], None);
    assert_refused(&o, &["nojoints.json: joints: missing field `joints`"]);
    let mut t: serde_json::Value = serde_json::from_str(sfc_tuning::default_tuning_text()).unwrap();
    t.as_object_mut().unwrap().remove("cost");
    let p = support::write_json(tmp.path(), "nocost.json", &t);
    let o = run_bin(
        &[
            "tune",
            "--quiet",
            "--tuning",
            s(&p),
            "--out",
            s(&tmp.path().join("o")),
        ],
        None,
    );
    assert_refused(&o, &["nocost.json: cost: missing field `cost`"]);
}

// ---------------------------------------------------------------------------------------
// Findings of the fuzzer on the strategy and robust-tuning fixtures.

#[test]
fn a_strategy_setting_refused_at_run_time_names_the_tuning_file_and_field() {
    // SHADE with no section of its own takes the GA's population, here 3: below DE's 4.
    let dir = tempfile::tempdir().unwrap();
    let t = tuning_with(
        dir.path(),
        "\"population\": 40,",
        "\"algorithm\": \"shade\", \"population\": 3,",
    );
    let o = run_bin(
        &[
            "tune",
            "--quiet",
            "--controller",
            "sfc",
            "--tuning",
            s(&t),
            "--out",
            s(&dir.path().join("o")),
        ],
        None,
    );
    assert_refused(&o, &[s(&t), "ga.shade.population", "at least 4"]);
}

#[test]
fn a_relative_perturbation_too_wide_to_sample_is_refused_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let root = fixture("").parent().unwrap().to_path_buf();
    let text = std::fs::read_to_string(root.join("paper-rig/tuning-robust.json")).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    // The fuzzer's case: an upper end of 1.8e308 made the sampler's range overflow (a panic).
    let params = doc["robust"]["parameters"].as_array_mut().unwrap();
    params[0]["relative"] = serde_json::json!([-0.1, 1.7976931348623157e308]);
    let t = dir.path().join("t.json");
    std::fs::write(&t, serde_json::to_string(&doc).unwrap()).unwrap();
    let o = run_bin(
        &[
            "tune",
            "--quiet",
            "--scenario",
            s(&root.join("paper-rig/scenario.json")),
            "--tuning",
            s(&t),
            "--generations",
            "1",
            "--out",
            s(&dir.path().join("o")),
        ],
        None,
    );
    assert_refused(&o, &[s(&t), "robust.parameters[0].relative", "hi <= 1000"]);
}
