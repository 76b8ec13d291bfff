//! `sfc-tune dynamics`: the rigid-body terms of a scenario's arm at one state (M(q),
//! C(q,q')q', g(q), Fv q' and the inverse-dynamics torque), to check a robot description
//! against another tool. Terms that overflow f64 (finite but huge inputs) are a diverged
//! evaluation: exit 1, nothing printed.

use crate::common;
use anyhow::{bail, Result};
use robot::{RobotModel, Vector};
use sfc_docs::{DynamicsDoc, LoadedScenario};
use sim::SimPlan;
use std::path::PathBuf;
use std::process::ExitCode;

/// Which of the scenario's two models to evaluate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// The simulated arm (`plant`; Coulomb friction is not part of these terms).
    Plant,
    /// The controller's nominal model (`controller_model`, the feedforward's).
    Controller,
}

/// Arguments of `sfc-tune dynamics`.
#[derive(clap::Args)]
pub struct Args {
    /// Scenario (sfc-tune/scenario@1); default: the embedded paper scenario.
    #[arg(long, value_name = "FILE")]
    pub(crate) scenario: Option<PathBuf>,
    /// Joint angles q, rad: n values separated by commas and/or spaces.
    #[arg(long, value_name = "VALUES", allow_hyphen_values = true)]
    q: String,
    /// Joint velocities q', rad/s (n values).
    #[arg(long, value_name = "VALUES", allow_hyphen_values = true)]
    qd: String,
    /// Joint accelerations q'', rad/s^2 (n values); default zeros.
    #[arg(long, value_name = "VALUES", allow_hyphen_values = true)]
    qdd: Option<String>,
    /// Which model.
    #[arg(long, value_enum, default_value_t = Which::Plant)]
    model: Which,
    /// Write the terms as JSON to FILE, or to standard output with `-`.
    #[arg(long, value_name = "FILE|-")]
    json: Option<PathBuf>,
    /// Replace output files that exist (without it an existing output file is an error,
    /// exit 2, and nothing is written over it).
    #[arg(long)]
    force: bool,
}

/// Parses `n` finite numbers separated by commas and/or whitespace.
fn values(flag: &str, text: &str, n: usize, scenario: &str) -> Result<Vec<f64>> {
    let mut v = Vec::new();
    for tok in text
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
    {
        match tok.parse::<f64>() {
            Ok(x) if x.is_finite() => v.push(x),
            _ => bail!("--{flag}: {tok:?} is not a finite number"),
        }
    }
    if v.len() != n {
        bail!(
            "--{flag}: {} value{} given, but the arm of scenario {scenario} has {n} joints: \
             give one value per joint",
            v.len(),
            if v.len() == 1 { "" } else { "s" }
        );
    }
    Ok(v)
}

/// Runs `sfc-tune dynamics` on the scenario's plan (`common::on_plan!`).
pub fn run_on<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    sc: &LoadedScenario,
    args: &Args,
) -> Result<ExitCode> {
    let q = values("q", &args.q, N, &sc.source)?;
    let qd = values("qd", &args.qd, N, &sc.source)?;
    let qdd = match &args.qdd {
        Some(t) => values("qdd", t, N, &sc.source)?,
        None => vec![0.0; N],
    };
    let (model, kind): (&dyn RobotModel<N>, String) = match args.model {
        Which::Plant => (plan.plant(), format!("plant ({})", sc.doc.plant.model)),
        Which::Controller => (
            plan.controller_model(),
            format!("controller_model ({})", sc.doc.controller_model.model),
        ),
    };
    let (qv, qdv, qddv) = (
        Vector::<N>::from_column_slice(&q),
        Vector::<N>::from_column_slice(&qd),
        Vector::<N>::from_column_slice(&qdd),
    );
    let m = model.mass_matrix(&qv);
    let cqd = model.coriolis_times_qd(&qv, &qdv);
    let g = model.gravity(&qv);
    let fv = model.viscous().component_mul(&qdv);
    let tau = model.feedforward(&qv, &qdv, &qddv);
    // Finite inputs can still overflow (q' = 1e308 squared): a diverged evaluation, exit 1,
    // instead of printing NaN or infinities.
    let terms: [(&str, &[f64]); 5] = [
        ("mass_matrix", m.as_slice()),
        ("coriolis_times_qd_nm", cqd.as_slice()),
        ("gravity_nm", g.as_slice()),
        ("viscous_friction_nm", fv.as_slice()),
        ("inverse_dynamics_nm", tau.as_slice()),
    ];
    for (name, values) in terms {
        if let Some(x) = values.iter().find(|x| !x.is_finite()) {
            crate::common::errln!(
                "sfc-tune: {}: {kind}: {name} is not finite ({x}) at --q {q:?} --qd {qd:?} \
                 --qdd {qdd:?}: the terms overflow (a diverged evaluation)",
                sc.source
            );
            return Ok(ExitCode::from(1));
        }
    }
    let col = |v: &Vector<N>| v.as_slice().to_vec();
    let report = DynamicsDoc {
        format: sfc_docs::DYNAMICS_FORMAT,
        scenario: sc.display_name(),
        model: kind,
        joints: N,
        q_rad: q,
        qd_rad_s: qd,
        qdd_rad_s2: qdd,
        mass_matrix: (0..N)
            .map(|i| (0..N).map(|j| m[(i, j)]).collect())
            .collect(),
        coriolis_times_qd_nm: col(&cqd),
        gravity_nm: col(&g),
        viscous_friction_nm: col(&fv),
        inverse_dynamics_nm: col(&tau),
    };
    if !common::json_to_stdout(args.json.as_deref()) {
        common::out!("{}", report.text())?;
    }
    if let Some(path) = &args.json {
        common::write_json(path, &report, args.force)?;
    }
    Ok(ExitCode::SUCCESS)
}
