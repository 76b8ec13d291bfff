//! Support shared by the integration tests at the repository root (`mod support;`): running
//! the real binary and finding the fixtures. Each test file uses only part of it.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The release binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sfc-tune"))
}

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A file of the paper's fixtures (`fixtures/paper/NAME`).
pub fn fixture(name: &str) -> PathBuf {
    root().join("fixtures/paper").join(name)
}

/// A file of this folder (`tests/support/NAME`).
pub fn support(name: &str) -> PathBuf {
    root().join("tests/support").join(name)
}

/// What a command printed and how it exited.
pub struct Out {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `cmd` with `stdin` (none: /dev/null) and captures its output; a signal (a panic
/// abort) fails the test.
pub fn run_cmd(mut cmd: Command, stdin: Option<&str>) -> Out {
    cmd.stdin(if stdin.is_some() {
        Stdio::piped()
    } else {
        Stdio::null()
    })
    .stdout(Stdio::piped())
    .stderr(Stdio::piped());
    let mut child = cmd.spawn().expect("command runs");
    if let Some(s) = stdin {
        let mut pipe = child.stdin.take().unwrap();
        let s = s.to_string();
        // Write from a thread so a child that fills its stdout pipe cannot deadlock us; the
        // child may exit before reading (e.g. a bad --joint): a broken pipe is fine.
        std::thread::spawn(move || {
            let _ = pipe.write_all(s.as_bytes());
        });
    }
    let o = child.wait_with_output().unwrap();
    Out {
        code: o.status.code().expect("exited normally, not by a signal"),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

/// Runs the binary with `args` and `stdin`.
pub fn run_bin(args: &[&str], stdin: Option<&str>) -> Out {
    let mut cmd = bin();
    cmd.args(args);
    run_cmd(cmd, stdin)
}

/// `sfc-tune robustness` of `controllers` on `scenario` with the tuning document `tuning`,
/// `variants` variants drawn with `seed`, then `extra` arguments.
pub fn robustness(
    controllers: &[&Path],
    scenario: &Path,
    tuning: &Path,
    variants: &str,
    seed: &str,
    extra: &[&str],
) -> Out {
    let mut args = vec!["robustness"];
    for c in controllers {
        args.extend(["--controller", c.to_str().unwrap()]);
    }
    let sc = [scenario, tuning].map(|p| p.to_str().unwrap());
    args.extend(["--scenario", sc[0], "--tuning", sc[1]]);
    args.extend(["--variants", variants, "--seed", seed]);
    args.extend(extra);
    run_bin(&args, None)
}

/// Asserts exit `code` with every one of `needles` in standard error, and no panic.
pub fn assert_exit(o: &Out, code: i32, needles: &[&str]) {
    assert!(!o.stderr.contains("panicked"), "panic: {}", o.stderr);
    assert_eq!(o.code, code, "stdout:\n{}\nstderr:\n{}", o.stdout, o.stderr);
    for n in needles {
        assert!(o.stderr.contains(n), "{n:?} missing from:\n{}", o.stderr);
    }
}

/// Asserts exit 2 (a refused input) with every one of `needles` in standard error, and no
/// panic.
pub fn assert_refused(o: &Out, needles: &[&str]) {
    assert_exit(o, 2, needles);
}

/// Runs `sfc-tune tune --quiet --controller KIND` with `args` after them.
pub fn tune_kind(kind: &str, args: &[&str]) -> Out {
    let mut all = vec!["tune", "--quiet", "--controller", kind];
    all.extend_from_slice(args);
    run_bin(&all, None)
}

/// Asserts that `o`, the output of `sfc-tune what`, exited 0 without a panic; returns it.
pub fn succeeded(o: Out, what: &str) -> Out {
    assert!(!o.stderr.contains("panicked"), "panic: {}", o.stderr);
    assert_eq!(o.code, 0, "sfc-tune {what} failed: {}", o.stderr);
    o
}

/// Runs the binary with `args`, which must succeed ([`succeeded`]).
pub fn ok(args: &[&str]) -> Out {
    succeeded(run_bin(args, None), &format!("{args:?}"))
}

/// `sfc-tune COMMAND --controller CONTROLLER ARGS...`, which must succeed ([`succeeded`]).
pub fn ok_on(command: &str, controller: &Path, args: &[&str]) -> Out {
    let mut all = vec![command, "--controller", controller.to_str().unwrap()];
    all.extend_from_slice(args);
    ok(&all)
}

/// The `sfc-tune/metrics@1` document that `simulate --controller CONTROLLER --json -`
/// prints with `args` (e.g. `--scenario FILE`) after them; the run must succeed.
pub fn simulate_metrics(controller: &Path, args: &[&str]) -> serde_json::Value {
    let mut all = vec![
        "simulate",
        "--controller",
        controller.to_str().unwrap(),
        "--json",
        "-",
    ];
    all.extend_from_slice(args);
    let o = run_bin(&all, None);
    assert_eq!(o.code, 0, "{}", o.stderr);
    serde_json::from_str(&o.stdout).unwrap()
}

/// The JSON document at `path`.
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Writes `value` (pretty JSON) as `dir/name` and returns its path.
pub fn write_json(dir: &Path, name: &str, value: &serde_json::Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(value).unwrap()).unwrap();
    p
}

/// Reports a skipped check on the real stderr (not captured by the test harness, so it shows
/// in a plain `cargo test` run).
pub fn skip(test: &str, why: &str) {
    let _ = writeln!(std::io::stderr(), "\n*** SKIPPED {test}: {why} ***\n");
}

/// `found`, or `None` after reporting `test` as skipped because of `why` ([`skip`]): for
/// `let Some(tool) = or_skip(find(), test, why) else { return };`.
pub fn or_skip<T>(found: Option<T>, test: &str, why: &str) -> Option<T> {
    if found.is_none() {
        skip(test, why);
    }
    found
}

/// Whether `program arg` runs at all.
pub fn has(program: &str, arg: &str) -> bool {
    Command::new(program)
        .arg(arg)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok()
}

/// Flags of the headless Chromium the report tests run: no network, no GPU, a fixed window.
pub const CHROMIUM_FLAGS: &[&str] = &[
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1280,900",
];

/// The Chromium on this machine, if any.
pub fn chromium() -> Option<String> {
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find(|c| has(c, "--version"))
        .map(|c| c.to_string())
}

/// Loads `html` with the `script` appended (before `</body>`) in headless Chromium and
/// returns the JSON the script leaves as the text of `<pre id="probe">` (the DOM is read back
/// with `--dump-dom`); `dir` holds the copy and the browser profile.
pub fn browser_probe(browser: &str, html: &str, script: &str, dir: &Path) -> serde_json::Value {
    let probe = dir.join("probe.html");
    std::fs::write(&probe, html.replace("</body>", &format!("{script}</body>"))).unwrap();
    let profile = dir.join("chromium-profile");
    let out = Command::new(browser)
        .args(CHROMIUM_FLAGS)
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", probe.display()))
        .stdin(Stdio::null())
        .output()
        .expect("chromium runs");
    let dom = String::from_utf8_lossy(&out.stdout);
    let start = dom.find("<pre id=\"probe\">").unwrap_or_else(|| {
        panic!(
            "probe missing; chromium said: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    let json = &dom[start + "<pre id=\"probe\">".len()..];
    let json = &json[..json.find("</pre>").unwrap()];
    serde_json::from_str(
        &json
            .replace("&quot;", "\"")
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&amp;", "&"),
    )
    .unwrap()
}

/// The numbers of the JSON array `v` (panics on anything else).
#[allow(dead_code)]
pub fn f64s(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
