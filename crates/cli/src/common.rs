//! Shared plumbing of the subcommands: loading documents, running a simulation with a clear
//! report of divergence, metric tables, writing outputs to files or standard output.

use anyhow::{anyhow, bail, Context, Result};
use ga::checkpoint::Existing;
use robot::RobotModel;
use serde::Serialize;
use sfc::{Sfc, SfcSpec};
use sfc_docs::{AnyController, ControllerBody, ControllerDoc, LoadedScenario};
use sim::{Metrics, SimError, SimLog, SimOutput, SimPlan};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Loads the scenario (embedded paper scenario when `None`).
pub fn scenario(path: Option<&PathBuf>) -> Result<LoadedScenario> {
    let sc = sfc_docs::load_scenario(path.map(|p| p.as_path()))?;
    for w in &sc.warnings {
        err_str(&format!("sfc-tune: warning: {}: {w}\n", sc.source));
    }
    Ok(sc)
}

/// Runs a subcommand on the concrete plan of its `--scenario`: `on_plan!(module, args)` loads
/// the scenario and calls `module::run_on(plan, &scenario, &args)`, generic over the plan's
/// model and DOF.
macro_rules! on_plan {
    ($module:ident, $args:expr) => {
        (|| -> anyhow::Result<std::process::ExitCode> {
            let args = $args;
            let sc = common::scenario(args.scenario.as_ref())?;
            sfc_docs::with_plan!(&sc.plan, |p| $module::run_on(p, &sc, &args))
        })()
    };
}
pub(crate) use on_plan;

/// Loads a controller definition and builds it for the `N`-joint arm of `sc`.
pub fn controller<const N: usize>(
    path: &Path,
    sc: &LoadedScenario,
) -> Result<(ControllerDoc, AnyController<N>)> {
    let doc = sfc_docs::load_controller(path)?;
    if doc.joints() != N {
        anyhow::bail!(
            "{}: joints: the controller has {} joints but the scenario's arm has {N} ({})",
            path.display(),
            doc.joints(),
            sc.arm_hint()
        );
    }
    let built = doc.build::<N>(&path.display().to_string())?;
    Ok((doc, built))
}

/// The joints of an sfc_ff controller definition, for the commands that work on one joint's
/// fuzzy map (`eval`, `plot`).
pub struct SfcJoints {
    /// The definition's path, as errors name it.
    pub source: String,
    /// One spec per joint, joint 1 first.
    pub specs: Vec<SfcSpec>,
}

impl SfcJoints {
    /// Loads a controller definition that must be of kind sfc_ff; a pd_ff one is the error
    /// "FILE: kind: {needs}, this one is pd_ff".
    pub fn load(path: &Path, needs: &str) -> Result<SfcJoints> {
        let source = path.display().to_string();
        match sfc_docs::load_controller(path)?.body {
            ControllerBody::SfcFf(specs) => Ok(SfcJoints { source, specs }),
            ControllerBody::PdFf { .. } => bail!("{source}: kind: {needs}, this one is pd_ff"),
        }
    }

    /// Checks the joint number `j` given with `--joint` (numbered from 1).
    pub fn check_joint(&self, j: usize) -> Result<()> {
        if j == 0 || j > self.specs.len() {
            bail!(
                "--joint {j}: joints are numbered 1 to {} in {}",
                self.specs.len(),
                self.source
            );
        }
        Ok(())
    }

    /// The SFC of joint `j` (numbered from 1, checked with [`SfcJoints::check_joint`]).
    pub fn sfc(&self, j: usize) -> Result<Sfc> {
        Sfc::new(self.specs[j - 1].clone()).map_err(|e| anyhow!("{}: joint {j}: {e}", self.source))
    }
}

/// Why a simulation produced no metrics; not an input error (exit 1, "a check found problems").
#[derive(Debug)]
pub struct SimFailed {
    /// Which controller.
    pub name: String,
    /// What happened.
    pub error: SimError,
}

impl std::fmt::Display for SimFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "simulation of {} failed: {}", self.name, self.error)
    }
}

/// Runs one full logged simulation.
pub fn simulate<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    ctrl: &AnyController<N>,
    name: &str,
) -> std::result::Result<SimOutput<N>, SimFailed> {
    plan.run(ctrl).map_err(|error| SimFailed {
        name: name.to_string(),
        error,
    })
}

/// Writes the tracking figures of `runs` (per joint: desired vs actual position, error with a
/// steady-state zoom, applied torque with the scenario's actuator limits) into `dir`
/// ([`write_in_dir`]), each file name after `prefix` (`compare-` for compare, so that it
/// and simulate can share a directory), and prints each path written (on standard error
/// when `to_stderr`: standard output carries a JSON document).
pub fn write_tracking_figures<const N: usize>(
    dir: &Path,
    prefix: &str,
    runs: &[(&str, &SimLog<N>)],
    sc: &LoadedScenario,
    force: bool,
    to_stderr: bool,
) -> Result<()> {
    let figures = sfc_plot::tracking_figures(
        runs,
        &sc.doc.torque_limits_nm,
        sc.doc.simulation.steady_state_start_s,
    );
    for (file, svg) in figures {
        let path = write_in_dir(dir, &format!("{prefix}{file}"), svg.as_bytes(), force)?;
        // With `--json -` standard output carries the document alone: the list goes to
        // standard error instead.
        if to_stderr {
            errln!("wrote {}", path.display());
        } else {
            outln!("wrote {}", path.display())?;
        }
    }
    Ok(())
}

/// The `--json`, `--plot` and `--force` options of the commands that report metrics
/// (simulate, compare, robustness), flattened into their arguments. The help here is
/// simulate's; compare and robustness reword it (`#[command(mut_arg(...))]`).
#[derive(clap::Args)]
pub struct Outputs {
    /// Write the metrics as JSON to FILE, or to standard output with `-`.
    #[arg(long, value_name = "FILE|-")]
    pub json: Option<PathBuf>,
    /// Write SVG figures (per joint: desired vs actual position, error with a steady-state
    /// zoom, applied torque with the actuator limits) into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Replace output files that exist (without it an existing output file is an error,
    /// exit 2, and nothing is written over it).
    #[arg(long)]
    pub force: bool,
}

impl Outputs {
    /// Refuses, before any work, a `--json` file ([`check_output`]) or a `--plot` directory
    /// ([`check_output_dir`]) that could not be written at the end.
    pub fn check(&self) -> Result<()> {
        if let Some(p) = &self.json {
            check_output("--json", p, self.force)?;
        }
        if let Some(d) = &self.plot {
            check_output_dir("--plot", d)?;
        }
        Ok(())
    }

    /// Whether `--json -`: standard output then carries the JSON only ([`json_to_stdout`]).
    pub fn json_to_stdout(&self) -> bool {
        json_to_stdout(self.json.as_deref())
    }

    /// With `--plot DIR`, writes the tracking figures of `runs` into DIR
    /// ([`write_tracking_figures`]); the list of files goes to standard error with `--json -`.
    pub fn tracking_figures<const N: usize>(
        &self,
        prefix: &str,
        runs: &[(&str, &SimLog<N>)],
        sc: &LoadedScenario,
    ) -> Result<()> {
        match &self.plot {
            Some(dir) => {
                write_tracking_figures(dir, prefix, runs, sc, self.force, self.json_to_stdout())
            }
            None => Ok(()),
        }
    }

    /// With `--json FILE`, writes the document `value` makes ([`write_json`]).
    pub fn write_json<T: Serialize>(&self, value: impl FnOnce() -> T) -> Result<()> {
        match &self.json {
            Some(path) => write_json(path, &value(), self.force),
            None => Ok(()),
        }
    }
}

/// Prints, unless `--json -` took standard output, the line `heading` and the metrics table
/// of the runs (`None`: the run failed) on the plan's timing and the scenario's torque limits.
pub fn print_metrics<P: RobotModel<N>, const N: usize>(
    outputs: &Outputs,
    heading: &str,
    names: &[String],
    metrics: &[Option<&Metrics<N>>],
    plan: &SimPlan<P, N>,
    sc: &LoadedScenario,
) -> Result<()> {
    if outputs.json_to_stdout() {
        return Ok(());
    }
    let cfg = plan.config();
    outln!("{heading}")?;
    out!(
        "{}",
        sfc_docs::metrics_table(
            names,
            metrics,
            cfg.steady_state_start,
            cfg.duration,
            &sc.doc.torque_limits_nm
        )
    )?;
    Ok(())
}

/// Refuses, before any work, an output that could not be written at the end: `path` is a
/// directory, or an existing regular file without `force`, or its parent is not a
/// directory. `-` (standard output) and special files (written in place) pass; `what` names
/// the option (`--csv`).
pub fn check_output(what: &str, path: &Path, force: bool) -> Result<()> {
    if is_stdout(path) {
        return Ok(());
    }
    if let Ok(m) = std::fs::metadata(path) {
        if m.is_dir() {
            bail!("{what} {}: is a directory", path.display());
        }
        if m.is_file() && !force {
            bail!(
                "{what} {}: exists; an existing output is replaced only with --force",
                path.display()
            );
        }
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if let Ok(m) = std::fs::metadata(dir) {
            if !m.is_dir() {
                bail!(
                    "{what} {}: {} is not a directory",
                    path.display(),
                    dir.display()
                );
            }
        }
    }
    Ok(())
}

/// Refuses, before any work, a `--plot` directory that exists and is not a directory.
pub fn check_output_dir(what: &str, dir: &Path) -> Result<()> {
    match std::fs::metadata(dir) {
        Ok(m) if !m.is_dir() => bail!("{what} {}: exists and is not a directory", dir.display()),
        _ => Ok(()),
    }
}

/// A failed write to standard output. `main` ends a program whose standard output was
/// closed (a broken pipe: `sfc-tune simulate ... | head -c1`) quietly with exit 0, as ripgrep
/// does; any other write error (a full device) is exit 2 with this message.
#[derive(Debug)]
pub struct StdoutError(pub std::io::Error);

impl std::fmt::Display for StdoutError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "<stdout>: cannot write to standard output: {}", self.0)
    }
}

impl std::error::Error for StdoutError {}

/// Writes `text` to standard output; errors are [`StdoutError`]s. Use through [`out!`] and
/// [`outln!`] instead of `print!` and `println!`, which panic on a closed pipe.
pub fn out_str(text: &str) -> std::result::Result<(), StdoutError> {
    std::io::stdout()
        .lock()
        .write_all(text.as_bytes())
        .map_err(StdoutError)
}

/// Flushes standard output (at the end of `main`: the last line may still be buffered).
pub fn flush_stdout() -> std::result::Result<(), StdoutError> {
    std::io::stdout().lock().flush().map_err(StdoutError)
}

/// `print!` that returns a [`StdoutError`] instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::common::out_str(&format!($($arg)*))
    };
}
pub(crate) use out;

/// `println!` that returns a [`StdoutError`] instead of panicking.
macro_rules! outln {
    ($($arg:tt)*) => {{
        let mut line = format!($($arg)*);
        line.push('\n');
        $crate::common::out_str(&line)
    }};
}
pub(crate) use outln;

/// Writes `text` to standard error, ignoring failure: a closed, broken or full standard
/// error (`2>&-`, `2>/dev/full`, a reader that has gone) loses the message but never
/// panics, where `eprint!` would. Use through [`errln!`].
pub fn err_str(text: &str) {
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// `eprintln!` that never panics ([`err_str`]).
macro_rules! errln {
    ($($arg:tt)*) => {{
        let mut line = format!($($arg)*);
        line.push('\n');
        $crate::common::err_str(&line)
    }};
}
pub(crate) use errln;

/// Whether `path` names standard output (`-`).
fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Whether `--json` goes to standard output, which then carries the JSON only (no text report).
pub fn json_to_stdout(json: Option<&Path>) -> bool {
    json.is_some_and(is_stdout)
}

/// Writes `value` as pretty JSON with a trailing newline to `path`, or to standard output when
/// `path` is `-`; an existing file is replaced only with `force`.
pub fn write_json(path: &Path, value: &impl Serialize, force: bool) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    if is_stdout(path) {
        out_str(&text)?;
        flush_stdout()?;
        Ok(())
    } else {
        write_file(path, text.as_bytes(), force)
    }
}

/// Writes the output file `path` (`--csv`, `--json`, `report --out`, `export --joint J
/// --out`): atomically, through a temporary file with an unpredictable name in the same
/// directory (`ga::checkpoint::write_file`); an existing regular file is replaced only with
/// `force` (`--force`); a FIFO or character device is written in place; a directory is
/// refused. A missing directory of the file is created, and standard error says so
/// (`sfc-tune: created directory DIR for FILE`).
pub fn write_file(path: &Path, bytes: &[u8], force: bool) -> Result<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() && std::fs::symlink_metadata(dir).is_err() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create directory {}", dir.display()))?;
            crate::common::errln!(
                "sfc-tune: created directory {} for {}",
                dir.display(),
                path.display()
            );
        }
    }
    let existing = if force {
        Existing::Replace
    } else {
        Existing::Refuse
    };
    ga::checkpoint::write_file(path, bytes, existing).map_err(|e| {
        if e.kind() == std::io::ErrorKind::AlreadyExists {
            anyhow!(
                "{}: exists; an existing output is replaced only with --force",
                path.display()
            )
        } else {
            anyhow!("{}: cannot write: {e}", path.display())
        }
    })
}

/// Writes `name` into the output directory `dir` (`--plot`, `plot --out`, `export --out`),
/// which is created with its parents if missing, silently (as those options document), as
/// [`write_file`] does; returns the file's path.
pub fn write_in_dir(dir: &Path, name: &str, bytes: &[u8], force: bool) -> Result<PathBuf> {
    if !dir.as_os_str().is_empty() {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create directory {}", dir.display()))?;
    }
    let path = dir.join(name);
    write_file(&path, bytes, force)?;
    Ok(path)
}

/// The time series of a simulation as CSV: t, then per joint qd, q, error (deg) and applied
/// torque (N m).
pub fn log_csv<const N: usize>(out: &SimOutput<N>) -> String {
    let deg = 180.0 / std::f64::consts::PI;
    let log = &out.log;
    let mut s = String::from("t_s");
    for j in 1..=N {
        s.push_str(&format!(",qd{j}_deg,q{j}_deg,error{j}_deg,tau{j}_nm"));
    }
    s.push('\n');
    for k in 0..log.t.len() {
        s.push_str(&format!("{}", log.t[k]));
        for j in 0..N {
            let qd = log.qd[k][j] * deg;
            let q = log.q[k][j] * deg;
            s.push_str(&format!(
                ",{},{},{},{}",
                qd,
                q,
                (log.qd[k][j] - log.q[k][j]) * deg,
                log.tau[k][j]
            ));
        }
        s.push('\n');
    }
    s
}

/// The worker threads of the fitness evaluations: `threads` of them (default: every core
/// the machine has), with the count.
pub fn worker_pool(threads: Option<usize>) -> Result<(rayon::ThreadPool, usize)> {
    let threads =
        threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;
    Ok((pool, threads))
}
