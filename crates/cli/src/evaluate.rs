//! `sfc-tune evaluate`: the tuner's fitness as a stateless filter: genomes as JSON lines on
//! standard input, their costs (bitwise those `tune` computes) as JSON lines on standard
//! output, for any outside optimiser or scheduler (scipy, pycma, Slurm array jobs, GNU
//! parallel). The problem document is docs/tuning.md §8.16.

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use serde_json::{json, Value};
use sfc_tuning::{ControllerKind, Evaluator, LoadedProblem, LoadedTuning, Overrides, TuneRun};

use crate::common::StdoutError;

/// The controller kind of a problem given by flags.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// SFC+ff: the tuning document's `sfc` search space.
    Sfc,
    /// PD+ff: the tuning document's `pd` search space.
    Pd,
}

/// Evaluate the tuner's cost of genomes read as JSON lines from standard input: each line a
/// JSON array of genes, or an object {"id": ..., "genome": [...]}; each answer one JSON line
/// {"index", "id", "cost"} in input order. Genomes are evaluated in parallel in batches that
/// end at a blank line, at --batch genomes or at the end of the input; the answers of a
/// batch are written (and flushed) before the next line is read.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Problem document (sfc-tune/problem@1: scenario, tuning document, controller kind,
    /// optional joint and base). Without it: --scenario, --tuning, --controller.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["scenario", "tuning", "controller"])]
    problem: Option<PathBuf>,
    /// Scenario (without --problem); default: the embedded paper scenario.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Tuning document (without --problem); default: the embedded one.
    #[arg(long, value_name = "FILE")]
    tuning: Option<PathBuf>,
    /// Controller kind (without --problem).
    #[arg(long, value_enum)]
    controller: Option<Kind>,
    /// Print the problem (dimension, bounds of every gene, run digest) as JSON and exit.
    #[arg(long)]
    describe: bool,
    /// Also give each genome's cost terms and per-joint metrics on the nominal scenario (one
    /// more simulation per genome).
    #[arg(long)]
    metrics: bool,
    /// Instead of costs, give each genome's controller definition (sfc-tune/controller@1,
    /// as `tune` would write it, without provenance) under "controller".
    #[arg(long, conflicts_with = "metrics")]
    decode: bool,
    /// Most genomes per evaluation batch.
    #[arg(long, value_name = "N", default_value_t = 256)]
    batch: usize,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

/// Runs `sfc-tune evaluate`.
pub fn run(args: Args) -> Result<ExitCode> {
    if args.batch == 0 {
        bail!("--batch must be at least 1");
    }
    if args.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    let (scenario, run) = match &args.problem {
        Some(p) => {
            let lp = LoadedProblem::load(p)?;
            let run = lp.run()?;
            (lp.scenario, run)
        }
        None => {
            let scenario = sfc_docs::load_scenario(args.scenario.as_deref())?;
            let tuning = LoadedTuning::load(args.tuning.as_deref())?;
            let kind = match args.controller.unwrap_or(Kind::Sfc) {
                Kind::Sfc => ControllerKind::Sfc,
                Kind::Pd => ControllerKind::Pd,
            };
            let run = TuneRun::new(&scenario, &tuning, kind, &Overrides::default())?;
            (scenario, run)
        }
    };
    let ev = Evaluator::new(run, scenario)?;
    if args.describe {
        crate::common::outln!("{}", serde_json::to_string_pretty(&ev.describe())?)?;
        return Ok(ExitCode::SUCCESS);
    }
    let (pool, _) = crate::common::worker_pool(args.threads)?;

    let stdin = std::io::stdin().lock();
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    let mut batch = Batch::default();
    let mut index = 0u64;
    for (i, line) in stdin.lines().enumerate() {
        let line = line.with_context(|| format!("<stdin>: line {}: cannot read", i + 1))?;
        let t = line.trim();
        if t.is_empty() {
            batch.flush(&ev, &pool, mode(&args), &mut out)?;
            continue;
        }
        match genome_of(t, &ev) {
            Ok((id, genome)) => {
                batch.items.push((index, id, genome));
                index += 1;
            }
            Err(why) => {
                batch.flush(&ev, &pool, mode(&args), &mut out)?;
                bail!("<stdin>: line {}: {why}", i + 1);
            }
        }
        if batch.items.len() >= args.batch {
            batch.flush(&ev, &pool, mode(&args), &mut out)?;
        }
    }
    batch.flush(&ev, &pool, mode(&args), &mut out)?;
    Ok(ExitCode::SUCCESS)
}

/// What each answer holds.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// The cost.
    Cost,
    /// The cost, its terms and the metrics.
    Metrics,
    /// The controller definition.
    Decode,
}

fn mode(args: &Args) -> Mode {
    if args.decode {
        Mode::Decode
    } else if args.metrics {
        Mode::Metrics
    } else {
        Mode::Cost
    }
}

/// A genome's place in the input and its id.
type Key = (u64, Option<Value>);

/// Genomes read and not yet answered: (index in the input, id, genes).
#[derive(Default)]
struct Batch {
    items: Vec<(u64, Option<Value>, Vec<f64>)>,
}

impl Batch {
    /// Evaluates the pending genomes and writes their answers, in input order.
    fn flush(
        &mut self,
        ev: &Evaluator,
        pool: &rayon::ThreadPool,
        mode: Mode,
        out: &mut impl Write,
    ) -> Result<()> {
        if mode == Mode::Decode {
            for (index, id, g) in self.items.drain(..) {
                let mut v = json!({ "index": index });
                if let Some(id) = id {
                    v["id"] = id;
                }
                let doc: Value = serde_json::from_str(&ev.controller(&g).to_json_pretty())?;
                v["controller"] = doc;
                writeln!(out, "{}", serde_json::to_string(&v)?).map_err(StdoutError)?;
            }
        } else if !self.items.is_empty() {
            let (keys, genomes): (Vec<Key>, Vec<Vec<f64>>) = self
                .items
                .drain(..)
                .map(|(index, id, g)| ((index, id), g))
                .unzip();
            let costs = ev.costs(&genomes, Some(pool));
            let scores = if mode == Mode::Metrics {
                pool.install(|| genomes.par_iter().map(|g| Some(ev.score(g))).collect())
            } else {
                vec![None; genomes.len()]
            };
            for (((index, id), cost), score) in keys.into_iter().zip(costs).zip(scores) {
                let mut v = json!({ "index": index });
                if let Some(id) = id {
                    v["id"] = id;
                }
                v["cost"] = json!(cost);
                if let Some(s) = score {
                    v["terms"] = serde_json::to_value(&s.cost)?;
                    v["metrics"] = serde_json::to_value(&s.metrics)?;
                    if let Some(e) = &s.error {
                        v["error"] = json!(e.to_string());
                    }
                }
                writeln!(out, "{}", serde_json::to_string(&v)?).map_err(StdoutError)?;
            }
        }
        out.flush().map_err(StdoutError)?;
        Ok(())
    }
}

/// The id and genome of one input line: a JSON array of numbers, or an object with
/// `genome` (that array) and an optional `id` (any JSON value, echoed back).
fn genome_of(line: &str, ev: &Evaluator) -> Result<(Option<Value>, Vec<f64>), String> {
    let v = sfc_json::parse(line).map_err(|e| {
        if e.field.is_empty() {
            format!("not JSON: {}", e.message)
        } else {
            format!("not JSON: {}: {}", e.field, e.message)
        }
    })?;
    let (id, genes) = match v {
        Value::Array(a) => (None, a),
        Value::Object(mut o) => {
            if let Some(k) = o.keys().find(|k| *k != "id" && *k != "genome") {
                return Err(format!(
                    "unknown field {k:?}: a line is a genome array or {{\"id\": ..., \"genome\": [...]}}"
                ));
            }
            let id = o.remove("id");
            match o.remove("genome") {
                Some(Value::Array(a)) => (id, a),
                Some(_) => return Err("genome: must be an array of numbers".into()),
                None => return Err("genome: missing".into()),
            }
        }
        _ => return Err("expected a genome array or {\"id\": ..., \"genome\": [...]}".into()),
    };
    let genome = genes
        .iter()
        .enumerate()
        .map(|(i, g)| {
            g.as_f64()
                .ok_or_else(|| format!("genome[{i}]: must be a number, got {g}"))
        })
        .collect::<Result<Vec<f64>, String>>()?;
    ev.check_genome(&genome)
        .map_err(|e| format!("genome {e}"))?;
    Ok((id, genome))
}
