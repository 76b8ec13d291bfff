//! `sfc-tune check`: the design report of a controller definition: sectorial conditions
//! (docs/sfc.md §4), numeric verification of properties P1-P6, the constants alpha, beta, zeta, rho,
//! delta, inert parameters, local PD gains, the robot constants of the scenario's nominal arm,
//! the Theorem 1 verdict with margins and the sensitivity bound (110) (docs/stability.md §5).
//! Exit 0 valid and properties hold; 1 a condition or property fails (or, with
//! `--require-certificate`, Theorem 1 is not met); 2 unreadable input.

use crate::common;
use anyhow::Result;
use robot::RobotModel;
use serde::Serialize;
use sfc::analysis::{self, Analysis};
use sfc::{Sfc, SfcSpec};
use sfc_docs::{ControllerBody, ControllerDoc, ModelParams};
use sim::SimPlan;
use stability::{self, CertificateReport, SamplingSettings, SfcConstants};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `sfc-tune check`.
#[derive(clap::Args)]
pub struct Args {
    /// Controller definition to check.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// Scenario whose nominal arm and trajectory the stability analysis uses; default: the
    /// embedded paper scenario.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Fractional bound on deviations of masses and inertias (e.g. 0.1 for +-10 %) for the
    /// sensitivity bound k_sup of (110).
    #[arg(long, value_name = "FRACTION")]
    uncertainty: Option<f64>,
    /// Write the full report as JSON to FILE, or to standard output with `-`.
    #[arg(long, value_name = "FILE|-")]
    json: Option<PathBuf>,
    /// Exit 1 unless the conditions of Theorem 1 are met.
    #[arg(long)]
    require_certificate: bool,
    /// Random samples for the robot constants (estimates, seeded).
    #[arg(long, value_name = "N", default_value_t = SamplingSettings::default().samples)]
    samples: usize,
}

#[derive(Serialize)]
struct Violation {
    condition: u8,
    field: String,
    message: String,
}

#[derive(Serialize)]
struct JointReport {
    joint: usize,
    valid: bool,
    violations: Vec<Violation>,
    /// Properties, constants, inert parameters, local gains (valid SFCs only).
    analysis: Option<Analysis>,
    /// PD+ff gains (pd_ff only): kp N m/rad, kv N m s/rad.
    kp: Option<f64>,
    kv: Option<f64>,
}

#[derive(Serialize)]
struct Report {
    format: &'static str,
    file: String,
    kind: &'static str,
    joints: Vec<JointReport>,
    /// Robot constants, Theorem 1, sensitivity (sfc_ff with every joint valid only).
    certificate: Option<CertificateReport>,
    scenario: Option<String>,
    sectorial_conditions_hold: bool,
    properties_hold: bool,
    certified: Option<bool>,
    exit_code: u8,
}

/// The certificate of a scenario whose nominal model is the serial chain `nominal`.
fn chain_certificate<P: RobotModel<N>, const N: usize>(
    plan: &SimPlan<P, N>,
    nominal: &robot::ChainParams,
    sfc: &SfcConstants,
    uncertainty: Option<f64>,
    settings: &SamplingSettings,
) -> Result<CertificateReport> {
    Ok(stability::certify_chain::<N>(
        nominal,
        plan.trajectory(),
        plan.config().duration,
        sfc,
        uncertainty,
        settings,
    )?)
}

/// Runs `sfc-tune check`.
pub fn run(args: Args) -> Result<ExitCode> {
    let source = args.file.display().to_string();
    let text = std::fs::read_to_string(&args.file)
        .map_err(|e| anyhow::anyhow!("{source}: cannot read file: {e}"))?;
    let (doc, problems) = match ControllerDoc::parse_lenient(&text, &source) {
        Ok(x) => x,
        // An unsupported inference or family is a violated sectorial condition (6, resp. 3),
        // not an unreadable document.
        Err(e) if e.field.ends_with(".inference") || e.field.ends_with(".family") => {
            let condition = if e.field.ends_with(".inference") {
                6
            } else {
                3
            };
            println!("{source}: sfc_ff controller");
            println!(
                "  FAILED  condition {}: {}: {}",
                CONDITIONS[condition - 1],
                e.field,
                e.message
            );
            println!("\n== Result\n  sectorial conditions: VIOLATED\n  exit code 1");
            eprintln!("sfc-tune: {e}");
            return Ok(ExitCode::from(1));
        }
        Err(e) => return Err(e.into()),
    };
    if let Some(u) = args.uncertainty {
        if !(u.is_finite() && u > 0.0 && u < 1.0) {
            anyhow::bail!("--uncertainty {u}: must be a fraction in (0, 1), e.g. 0.1 for +-10 %");
        }
    }
    if args.samples == 0 {
        anyhow::bail!("--samples 0: at least one sample is needed");
    }

    let mut joints = Vec::new();
    match &doc.body {
        ControllerBody::SfcFf(specs) => {
            for (i, spec) in specs.iter().enumerate() {
                joints.push(sfc_joint(i, spec));
            }
        }
        ControllerBody::PdFf { kp, kv } => {
            for (i, (p, v)) in kp.iter().zip(kv).enumerate() {
                let violations: Vec<Violation> = problems
                    .iter()
                    .filter(|e| e.field.starts_with(&format!("joints[{i}]")))
                    .map(|e| Violation {
                        condition: 0,
                        field: e.field.clone(),
                        message: e.message.clone(),
                    })
                    .collect();
                joints.push(JointReport {
                    joint: i + 1,
                    valid: violations.is_empty(),
                    violations,
                    analysis: None,
                    kp: Some(*p),
                    kv: Some(*v),
                });
            }
        }
    }
    let conditions_hold = joints.iter().all(|j| j.valid);
    let properties_hold = joints
        .iter()
        .all(|j| j.analysis.as_ref().is_none_or(|a| a.properties_hold));

    // The robot half needs the scenario; only meaningful for a complete, valid SFC+ff.
    let mut certificate = None;
    let mut scenario_name = None;
    let is_sfc = matches!(doc.body, ControllerBody::SfcFf(_));
    if is_sfc && conditions_hold {
        let sc = common::scenario(args.scenario.as_ref())?;
        scenario_name = Some(sc.display_name());
        // Every joint is valid here, so every joint has its analysis.
        let analyses: Vec<&Analysis> = joints.iter().filter_map(|j| j.analysis.as_ref()).collect();
        let n = sc.dof();
        if analyses.len() != n {
            anyhow::bail!(
                "{source}: joints: the controller has {} joints but the scenario's arm has {n}",
                analyses.len()
            );
        }
        let pick =
            |f: fn(&Analysis) -> f64| -> Vec<f64> { analyses.iter().map(|a| f(a)).collect() };
        let sfc_constants = SfcConstants::from_joints(
            &pick(|a| a.constants.alpha.value),
            &pick(|a| a.constants.beta.value),
            &pick(|a| a.constants.zeta.value),
            &pick(|a| a.constants.rho.value),
        );
        let settings = SamplingSettings {
            samples: args.samples,
            ..SamplingSettings::default()
        };
        certificate = Some(match (&sc.controller_params, sc.plan.two_link()) {
            (ModelParams::TwoLink(nominal), Some(plan)) => stability::certify_two_link(
                nominal,
                plan.trajectory(),
                sc.plan.duration(),
                &sfc_constants,
                args.uncertainty,
                &settings,
            )?,
            (ModelParams::Chain(nominal), _) => {
                sfc_docs::with_plan!(&sc.plan, |p| chain_certificate(
                    p,
                    nominal,
                    &sfc_constants,
                    args.uncertainty,
                    &settings
                ))?
            }
            (ModelParams::TwoLink(_), None) => {
                anyhow::bail!(
                    "{}: controller_model: a two_link_arm controller model on a {} plant is not \
                     supported by check",
                    sc.source,
                    sc.plan.model_name()
                )
            }
        });
    }
    let certified = certificate.as_ref().map(|c| c.theorem.certified);
    let fails = !conditions_hold
        || !properties_hold
        || (args.require_certificate && certified != Some(true));
    let exit_code: u8 = if fails { 1 } else { 0 };

    let report = Report {
        format: "sfc-tune/check@1",
        file: source.clone(),
        kind: doc.kind(),
        joints,
        certificate,
        scenario: scenario_name,
        sectorial_conditions_hold: conditions_hold,
        properties_hold,
        certified,
        exit_code,
    };
    if !common::json_to_stdout(args.json.as_deref()) {
        print!("{}", text_report(&report, args.require_certificate));
    }
    if let Some(path) = &args.json {
        common::write_json(path, &report)?;
    }
    Ok(ExitCode::from(exit_code))
}

fn sfc_joint(i: usize, spec: &SfcSpec) -> JointReport {
    let errors = sfc::check_spec(spec);
    let violations: Vec<Violation> = errors
        .iter()
        .map(|e| Violation {
            condition: e.condition(),
            field: format!("joints[{i}].{}", common::doc_field(e.field())),
            message: e.to_string(),
        })
        .collect();
    let analysis = if violations.is_empty() {
        Sfc::new(spec.clone()).ok().map(|s| analysis::analyse(&s))
    } else {
        None
    };
    JointReport {
        joint: i + 1,
        valid: violations.is_empty() && analysis.is_some(),
        violations,
        analysis,
        kp: None,
        kv: None,
    }
}

const CONDITIONS: [&str; 6] = [
    "1 two inputs, one output; odd numbers of sets and singletons; table shape",
    "2 sets symmetric about zero; supports strictly increasing, finite, positive",
    "3 adjacent sets complementary, convex; triangle at zero",
    "4 consequents non-decreasing; r(0,0) = 0; antisymmetric",
    "5 Lemma 3 distinctness (42)",
    "6 centre-average defuzzifier, product or minimum inference",
];

fn fmt_g(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x:.6}")
    } else {
        format!("{x:.6e}")
    }
}

fn text_report(r: &Report, require_certificate: bool) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} controller, {} joint(s)",
        r.file,
        r.kind,
        r.joints.len()
    );
    let _ = writeln!(s, "\n== Sectorial conditions (docs/sfc.md §4)");
    for j in &r.joints {
        if r.kind == "pd_ff" {
            match (&j.kp, &j.kv, j.violations.first()) {
                (_, _, Some(v)) => {
                    let _ = writeln!(s, "  joint {}: INVALID {}: {}", j.joint, v.field, v.message);
                }
                (Some(p), Some(v), None) => {
                    let _ = writeln!(s, "  joint {}: PD+ff, kp = {p} N m/rad, kv = {v} N m s/rad (no fuzzy map to check)", j.joint);
                }
                _ => {}
            }
            continue;
        }
        for (k, c) in CONDITIONS.iter().enumerate() {
            let bad: Vec<&Violation> = j
                .violations
                .iter()
                .filter(|v| v.condition as usize == k + 1)
                .collect();
            if bad.is_empty() {
                let _ = writeln!(s, "  joint {}: ok      condition {c}", j.joint);
            } else {
                for v in bad {
                    let _ = writeln!(
                        s,
                        "  joint {}: FAILED  condition {c}: {}: {}",
                        j.joint, v.field, v.message
                    );
                }
            }
        }
    }
    let analysed: Vec<(usize, &Analysis)> = r
        .joints
        .iter()
        .filter_map(|j| j.analysis.as_ref().map(|a| (j.joint, a)))
        .collect();
    if !analysed.is_empty() {
        let _ = writeln!(
            s,
            "\n== Properties (numeric verification, worst case found)"
        );
        for (joint, a) in &analysed {
            for p in &a.properties {
                let _ = writeln!(
                    s,
                    "  joint {joint}: {:<6} {:?} {}: worst {} ({}) at q~ = {} deg, q~' = {} deg/s, {} points",
                    if p.passed { "ok" } else { "FAILED" },
                    p.property,
                    p.clause,
                    fmt_g(p.worst),
                    p.worst_is,
                    fmt_g(p.at[0]),
                    fmt_g(p.at[1]),
                    p.points
                );
            }
        }
        let _ = writeln!(
            s,
            "\n== Constants (SI units: phi of q~ in rad and q~' in rad/s, docs/stability.md §5)"
        );
        for (joint, a) in &analysed {
            let c = &a.constants;
            for (name, k) in [
                ("alpha", &c.alpha),
                ("beta", &c.beta),
                ("zeta", &c.zeta),
                ("rho", &c.rho),
                ("delta", &c.delta),
            ] {
                let how = match k.limit {
                    _ if matches!(k.method, analysis::Method::Formula) => {
                        "max |ybar| over the rule table".to_string()
                    }
                    Some(l) if !k.attained => format!("approached as {l}"),
                    _ if k.at.iter().all(|x| x.is_finite()) => {
                        format!(
                            "attained at q~ = {} rad, q~' = {} rad/s",
                            fmt_g(k.at[0]),
                            fmt_g(k.at[1])
                        )
                    }
                    _ => String::new(),
                };
                let _ = writeln!(
                    s,
                    "  joint {joint}: {name:<5} = {} {} ({:?}, {:?}) {how}",
                    fmt_g(k.value),
                    k.unit,
                    k.bound,
                    k.method
                );
            }
        }
        let _ = writeln!(
            s,
            "\n== Inert parameters (cannot change phi under the rule table)"
        );
        for (joint, a) in &analysed {
            if a.inert.is_empty() {
                let _ = writeln!(s, "  joint {joint}: none");
            }
            for p in &a.inert {
                let _ = writeln!(
                    s,
                    "  joint {joint}: {} = {} of {}: {} (moving it changes phi by at most {} N m)",
                    p.name,
                    p.value,
                    common::doc_field(p.field),
                    p.reason,
                    fmt_g(p.max_phi_change_when_moved)
                );
            }
        }
        let _ = writeln!(s, "\n== Equivalent local PD gains at the origin");
        for (joint, a) in &analysed {
            let g = &a.local_gains;
            let _ = writeln!(
                s,
                "  joint {joint}: Kp = {} N m/rad (left {}), Kv = {} N m s/rad (left {})",
                fmt_g(g.kp),
                fmt_g(g.kp_left),
                fmt_g(g.kv),
                fmt_g(g.kv_left)
            );
        }
    }
    if let Some(c) = &r.certificate {
        let rc = &c.robot;
        let _ = writeln!(
            s,
            "\n== Robot constants of the nominal arm ({}): ESTIMATES by sampling + local search, not proven bounds",
            r.scenario.as_deref().unwrap_or("")
        );
        for (name, e) in [
            ("lambda_min{M}", &rc.lambda_min_m),
            ("lambda_max{M}", &rc.lambda_max_m),
            ("k_C1 (4)", &rc.k_c1),
            ("||qd'||_M", &rc.qd_dot_max),
            ("k_h2 (10)", &rc.k_h2),
        ] {
            let _ = writeln!(
                s,
                "  {name:<14} = {} ({:?}; {} samples, {} refinement evaluations)",
                fmt_g(e.value),
                e.extremum,
                e.samples,
                e.refine_evaluations
            );
        }
        let _ = writeln!(s, "  {:<14} = {}", "k_h1 (10)", fmt_g(rc.k_h1));
        let _ = writeln!(
            s,
            "  {:<14} = {}  lambda_max{{Fv}} = {}",
            "lambda_min{Fv}",
            fmt_g(rc.lambda_min_fv),
            fmt_g(rc.lambda_max_fv)
        );
        let th = &c.theorem;
        let _ = writeln!(s, "\n== Theorem 1 (70)-(72)");
        let _ = writeln!(
            s,
            "  gamma bound of (72): {}; gamma used: {}",
            fmt_g(th.gamma_max),
            th.gamma.map_or("none".to_string(), fmt_g)
        );
        for m in &th.conditions {
            let _ = writeln!(
                s,
                "  {:<6} {}: {} {} {}  margin {}",
                if m.holds { "ok" } else { "FAILED" },
                m.condition,
                m.quantity,
                fmt_g(m.lhs),
                m.rhs
                    .map_or("(no rhs)".to_string(), |x| format!("vs {}", fmt_g(x))),
                m.margin.map_or("n/a".to_string(), fmt_g)
            );
        }
        for f in &th.failures {
            let _ = writeln!(s, "  premise not met: {f}");
        }
        let _ = writeln!(
            s,
            "  verdict: {}",
            if th.certified {
                "the conditions of Theorem 1 hold (with the estimated robot constants): global uniform asymptotic stability"
            } else {
                "NOT certified: the conditions of Theorem 1 are not met for this arm and design"
            }
        );
        let _ = writeln!(s, "\n== Sensitivity (110)");
        match &c.sensitivity {
            None => {
                let _ = writeln!(s, "  not computed (give --uncertainty FRACTION, e.g. 0.1)");
            }
            Some(sv) => {
                let _ = writeln!(
                    s,
                    "  +-{:.1} % on masses and inertias: k_Dh = {} N m (estimate), k_sup = {}",
                    100.0 * sv.fraction,
                    fmt_g(sv.k_dh.value),
                    sv.k_sup.map_or("not available".to_string(), fmt_g)
                );
                let _ = writeln!(s, "  {}", sv.note);
                for a in &sv.assumptions {
                    let _ = writeln!(s, "  assumption: {a}");
                }
            }
        }
    }
    let _ = writeln!(s, "\n== Result");
    let _ = writeln!(
        s,
        "  sectorial conditions: {}; properties: {}; Theorem 1: {}{}",
        if r.sectorial_conditions_hold {
            "hold"
        } else {
            "VIOLATED"
        },
        if r.properties_hold { "hold" } else { "FAIL" },
        match r.certified {
            Some(true) => "certified",
            Some(false) => "not certified",
            None => "not evaluated",
        },
        if require_certificate {
            " (required)"
        } else {
            ""
        }
    );
    let _ = writeln!(s, "  exit code {}", r.exit_code);
    s
}
