//! The Python bindings' pytest suite (`python/tests`, docs/python.md) run by `cargo test`:
//! documents, simulation, the SFC map, check, `Problem.evaluate`, the ask/tell `Tuner`
//! against this binary bit for bit, pycma driving the fitness, the speed bar, and a robust
//! tune on a local Ray cluster. The interpreter is `SFC_TUNE_BINDINGS_PYTHON`, a Python with
//! the package installed (`pip install ./python`; .ci/run makes target/ci-venv-python);
//! without it the suite is skipped loudly.

use std::process::Command;

mod support;
use support::{root, skip};

#[test]
fn the_python_bindings_pass_their_pytest_suite() {
    let Ok(py) = std::env::var("SFC_TUNE_BINDINGS_PYTHON") else {
        skip(
            "the_python_bindings_pass_their_pytest_suite",
            "SFC_TUNE_BINDINGS_PYTHON is not set (a Python with `pip install ./python`, pytest)",
        );
        return;
    };
    let o = Command::new(&py)
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "python/tests",
        ])
        .current_dir(root())
        .env("SFC_TUNE_BIN", env!("CARGO_BIN_EXE_sfc-tune"))
        .output()
        .expect("the bindings' Python runs");
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    println!("{out}");
    assert!(o.status.success(), "pytest failed:\n{out}\n{err}");
    // CI (SFC_TUNE_REQUIRE_RAY=1) installs everything: nothing may be skipped there.
    if std::env::var("SFC_TUNE_REQUIRE_RAY").as_deref() == Ok("1") {
        assert!(
            !out.contains("skipped"),
            "a pytest test was skipped where CI needs it:\n{out}"
        );
    }
}
