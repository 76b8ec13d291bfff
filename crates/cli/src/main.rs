//! `sfc-tune`: the command-line front end; parses arguments and dispatches to one module per subcommand.

mod check;
mod common;
mod compare;
mod dynamics;
mod eval;
mod evaluate;
mod export;
mod init;
mod plot;
mod report;
mod robustness;
mod schema;
mod simulate;
mod tune;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Design, tune, simulate and check Sectorial Fuzzy Controllers plus feedforward (SFC+ff)
/// for the trajectory tracking of robot arms.
#[derive(Parser)]
#[command(name = "sfc-tune", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one controller on a scenario and print the metrics of docs/simulation.md §7.
    Simulate(simulate::Args),
    /// Simulate several controllers on one scenario and print their metrics side by side.
    Compare(compare::Args),
    /// Evaluate one joint's SFC map phi(x1, x2) on lines "x1 x2" (deg, deg/s) read from stdin.
    Eval(eval::Args),
    /// The tuner's fitness of genomes read as JSON lines (for outside optimisers and
    /// schedulers).
    Evaluate(evaluate::Args),
    /// Validate a controller definition against the sectorial conditions.
    Check(check::Args),
    /// Write a starting tuning document for a scenario's arm (bounds scaled from the arm).
    Init(init::Args),
    /// Tune SFC+ff and/or PD+ff controllers with a genetic algorithm.
    Tune(tune::Args),
    /// Print M(q), C(q,q')q', g(q) and the inverse-dynamics torque of a scenario's arm.
    Dynamics(dynamics::Args),
    /// Export a controller for other tools: fuzzylite FLL, MATLAB FIS, or C99 source.
    Export(export::Args),
    /// Plot one joint's SFC: membership functions, singletons and the control surface (SVG).
    Plot(plot::Args),
    /// Write a self-contained HTML report comparing controllers on a scenario.
    Report(report::Args),
    /// Evaluate controllers over held-out plant variants: cost and metric distributions.
    Robustness(robustness::Args),
    /// Print the JSON Schema of a document kind.
    Schema(schema::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help/version to stdout with exit 0, usage errors to stderr.
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Simulate(a) => common::on_plan!(simulate, a),
        Command::Compare(a) => common::on_plan!(compare, a),
        Command::Eval(a) => eval::run(a),
        Command::Evaluate(a) => evaluate::run(a),
        Command::Check(a) => check::run(a),
        Command::Init(a) => init::run(a),
        Command::Tune(a) => tune::run(a),
        Command::Dynamics(a) => common::on_plan!(dynamics, a),
        Command::Export(a) => export::run(a),
        Command::Plot(a) => plot::run(a),
        Command::Report(a) => common::on_plan!(report, a),
        Command::Robustness(a) => robustness::run(a),
        Command::Schema(a) => schema::run(a),
    };
    // The last line may still sit in standard output's buffer.
    let result = result.and_then(|code| Ok(common::flush_stdout().map(|()| code)?));
    match result {
        Ok(code) => code,
        // A closed standard output (`sfc-tune simulate ... | head -c1`) ends the program
        // quietly, as ripgrep does: the reader has what it wanted.
        Err(e) if broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            crate::common::errln!("sfc-tune: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Whether `e` is a write to a standard output whose reader has gone.
fn broken_pipe(e: &anyhow::Error) -> bool {
    e.chain()
        .filter_map(|c| c.downcast_ref::<common::StdoutError>())
        .any(|s| s.0.kind() == std::io::ErrorKind::BrokenPipe)
}
