//! The files of one `sfc-tune tune` run in `--out`: their names, and their staging into the
//! invocation's output set ([`super::outset`]).

use std::path::{Path, PathBuf};

use anyhow::Result;
use sfc_tuning::{history_csv, ControllerKind, TuneResult, TuneRun};

use super::outset::OutputSet;

/// The controller file's stem of kind `k`.
fn file_stem(k: ControllerKind) -> &'static str {
    match k {
        ControllerKind::Sfc => "sfc-ff",
        ControllerKind::Pd => "pd-ff",
    }
}

/// The files run `r` writes into `out`: its controller definition first.
pub(super) fn outputs(out: &Path, r: &TuneRun) -> [PathBuf; 3] {
    let k = r.kind().name();
    [
        out.join(format!("{}.json", file_stem(r.kind()))),
        out.join(format!("history-{k}.csv")),
        out.join(format!("history-{k}.svg")),
    ]
}

/// Stages run `r`'s outputs in `set`: the tuned definition, the history CSV and its
/// convergence plot (log-scale cost per generation).
pub(super) fn stage_outputs(
    set: &mut OutputSet,
    r: &TuneRun,
    res: &TuneResult,
    label: &str,
) -> Result<()> {
    let stem = file_stem(r.kind());
    set.stage(&format!("{stem}.json"), res.doc.to_json_pretty().as_bytes())?;
    set.stage(
        &format!("history-{}.csv", r.kind().name()),
        history_csv(&res.outcome.state).as_bytes(),
    )?;
    let points: Vec<sfc_plot::ConvergencePoint> = res
        .outcome
        .state
        .history
        .iter()
        .map(|h| sfc_plot::ConvergencePoint {
            generation: h.generation,
            best: h.best,
            mean: h.mean,
            median: h.median,
        })
        .collect();
    set.stage(
        &format!("history-{}.svg", r.kind().name()),
        sfc_plot::convergence_svg(&points, &format!("GA convergence: {label}")).as_bytes(),
    )
}
