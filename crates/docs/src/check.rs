//! The `sfc-tune/check@1` document (`check --json`): the design report of a controller
//! definition, and its text form (what `check` prints).
//!
//! The certificate part reuses `stability::CertificateReport`; its JSON Schema comes
//! from the serde "remote" mirrors below, which the compiler checks field by field against
//! the plant types (a field added to or removed from a plant type fails to build here).

use schemars::JsonSchema;
use serde::Serialize;
use sfc::analysis::{self, Analysis};
use sfc::numfmt::general;
use stability::CertificateReport;
use std::fmt::Write as _;

/// Format tag of [`CheckDoc`].
pub const CHECK_FORMAT: &str = "sfc-tune/check@1";

/// One violated rule of a joint.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Violation {
    /// Sectorial condition 1 to 6 of docs/sfc.md §4; 0 for a rule outside them (a PD gain).
    pub condition: u8,
    /// Dotted path of the field in the definition, e.g. `joints[0].rules`.
    pub field: String,
    /// What rule was violated, with the offending values.
    pub message: String,
}

/// The checks of one joint.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointCheck {
    /// Joint number, from 1.
    pub joint: usize,
    /// Whether the joint satisfies every rule.
    pub valid: bool,
    /// The violated rules (empty when valid).
    pub violations: Vec<Violation>,
    /// Properties, constants, inert parameters, local gains (valid SFCs only).
    pub analysis: Option<Analysis>,
    /// PD+ff proportional gain, N m/rad (pd_ff only).
    pub kp: Option<f64>,
    /// PD+ff derivative gain, N m s/rad (pd_ff only).
    pub kv: Option<f64>,
}

/// `sfc-tune/check@1`: the design report of one controller definition.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CheckDoc {
    /// Format tag, [`CHECK_FORMAT`].
    #[schemars(extend("const" = CHECK_FORMAT))]
    pub format: &'static str,
    /// The definition's path as given.
    pub file: String,
    /// `sfc_ff` or `pd_ff`.
    pub kind: &'static str,
    /// One entry per joint, joint 1 first.
    pub joints: Vec<JointCheck>,
    /// Robot constants, Theorem 1, sensitivity (sfc_ff with every joint valid only).
    #[schemars(with = "Option<mirror::CertificateReportDef>")]
    pub certificate: Option<CertificateReport>,
    /// Scenario whose nominal arm the certificate used.
    pub scenario: Option<String>,
    /// Whether every joint satisfies every sectorial condition (every gain for pd_ff).
    pub sectorial_conditions_hold: bool,
    /// Whether every numeric property check P1-P6 passed.
    pub properties_hold: bool,
    /// Whether Theorem 1 holds; `null` when the certificate was not evaluated.
    pub certified: Option<bool>,
    /// The exit code of `check`: 0 valid, 1 a condition, property or required certificate
    /// fails.
    pub exit_code: u8,
}

/// The text line of condition `k` (1 to 6), `?` for another number.
fn condition_text(k: usize) -> &'static str {
    k.checked_sub(1)
        .and_then(|i| analysis::SECTORIAL_CONDITIONS.get(i))
        .copied()
        .unwrap_or("?")
}

/// The text `check` prints when the definition names an unsupported inference (condition 6)
/// or family (condition 3): `field` and `message` of the loader's error.
pub fn unsupported_text(source: &str, condition: usize, field: &str, message: &str) -> String {
    format!(
        "{source}: sfc_ff controller\n  FAILED  condition {}: {field}: {message}\n\n\
         == Result\n  sectorial conditions: VIOLATED\n  exit code 1\n",
        condition_text(condition)
    )
}

impl CheckDoc {
    /// The text report `check` prints; `require_certificate` marks Theorem 1 as required.
    pub fn text(&self, require_certificate: bool) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{}: {} controller, {} joint(s)",
            self.file,
            self.kind,
            self.joints.len()
        );
        let _ = writeln!(s, "\n== Sectorial conditions (docs/sfc.md §4)");
        for j in &self.joints {
            if self.kind == "pd_ff" {
                pd_joint_text(&mut s, j);
            } else {
                conditions_text(&mut s, j);
            }
        }
        let analysed: Vec<(usize, &Analysis)> = self
            .joints
            .iter()
            .filter_map(|j| j.analysis.as_ref().map(|a| (j.joint, a)))
            .collect();
        if !analysed.is_empty() {
            analysis_text(&mut s, &analysed);
        }
        if let Some(c) = &self.certificate {
            certificate_text(&mut s, c, self.scenario.as_deref().unwrap_or(""));
        }
        let _ = writeln!(s, "\n== Result");
        let _ = writeln!(
            s,
            "  sectorial conditions: {}; properties: {}; Theorem 1: {}{}",
            if self.sectorial_conditions_hold {
                "hold"
            } else {
                "VIOLATED"
            },
            if self.properties_hold { "hold" } else { "FAIL" },
            match self.certified {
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
        let _ = writeln!(s, "  exit code {}", self.exit_code);
        s
    }
}

fn pd_joint_text(s: &mut String, j: &JointCheck) {
    match (&j.kp, &j.kv, j.violations.first()) {
        (_, _, Some(v)) => {
            let _ = writeln!(s, "  joint {}: INVALID {}: {}", j.joint, v.field, v.message);
        }
        (Some(p), Some(v), None) => {
            let _ = writeln!(
                s,
                "  joint {}: PD+ff, kp = {p} N m/rad, kv = {v} N m s/rad (no fuzzy map to check)",
                j.joint
            );
        }
        _ => {}
    }
}

fn conditions_text(s: &mut String, j: &JointCheck) {
    for (k, c) in analysis::SECTORIAL_CONDITIONS.iter().enumerate() {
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

fn analysis_text(s: &mut String, analysed: &[(usize, &Analysis)]) {
    let g6 = |x: f64| general(x, 6);
    let _ = writeln!(
        s,
        "\n== Properties (numeric verification, worst case found; a worst value that also occurs \
         within the probed region is placed there)"
    );
    for (joint, a) in analysed {
        if let Some(p) = a.properties.first() {
            let _ = writeln!(
                s,
                "  joint {joint}: probed a dense grid over |q~| <= {} deg, |q~'| <= {} deg/s \
                 (1.5 x the outer supports), points near 0 and every support, and far points out to 1e300",
                g6(p.region[0]),
                g6(p.region[1])
            );
        }
        for p in &a.properties {
            let _ = writeln!(
                s,
                "  joint {joint}: {:<6} {:?} {}: worst {} ({}) at q~ = {} deg, q~' = {} deg/s, {} points",
                if p.passed { "ok" } else { "FAILED" },
                p.property,
                p.clause,
                g6(p.worst),
                p.worst_is,
                g6(p.at[0]),
                g6(p.at[1]),
                p.points
            );
        }
    }
    let _ = writeln!(
        s,
        "\n== Constants (SI units: phi of q~ in rad and q~' in rad/s, docs/stability.md §5)"
    );
    for (joint, a) in analysed {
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
                        g6(k.at[0]),
                        g6(k.at[1])
                    )
                }
                _ => String::new(),
            };
            let _ = writeln!(
                s,
                "  joint {joint}: {name:<5} = {} {} ({}, {}) {how}",
                g6(k.value),
                k.unit,
                k.bound.words(),
                k.method.words()
            );
        }
    }
    let _ = writeln!(
        s,
        "\n== Inert parameters (cannot change phi under the rule table)"
    );
    for (joint, a) in analysed {
        if a.inert.is_empty() {
            let _ = writeln!(s, "  joint {joint}: none");
        }
        for p in &a.inert {
            let _ = writeln!(
                s,
                "  joint {joint}: {} = {} of {}: {} (moving it changes phi by at most {} N m)",
                p.name,
                p.value,
                crate::doc_field(p.field),
                p.reason,
                g6(p.max_phi_change_when_moved)
            );
        }
    }
    let _ = writeln!(s, "\n== Equivalent local PD gains at the origin");
    for (joint, a) in analysed {
        let g = &a.local_gains;
        let _ = writeln!(
            s,
            "  joint {joint}: Kp = {} N m/rad (left {}), Kv = {} N m s/rad (left {})",
            g6(g.kp),
            g6(g.kp_left),
            g6(g.kv),
            g6(g.kv_left)
        );
    }
}

fn certificate_text(s: &mut String, c: &CertificateReport, scenario: &str) {
    let g6 = |x: f64| general(x, 6);
    let rc = &c.robot;
    let _ = writeln!(
        s,
        "\n== Robot constants of the nominal arm ({scenario}): ESTIMATES by sampling + local search, not proven bounds"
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
            "  {name:<14} = {} ({}; {} samples, {} refinement evaluations)",
            g6(e.value),
            match e.extremum {
                stability::Extremum::Max => "largest value found",
                stability::Extremum::Min => "smallest value found",
            },
            e.samples,
            e.refine_evaluations
        );
    }
    let _ = writeln!(s, "  {:<14} = {}", "k_h1 (10)", g6(rc.k_h1));
    let _ = writeln!(
        s,
        "  {:<14} = {}  lambda_max{{Fv}} = {}",
        "lambda_min{Fv}",
        g6(rc.lambda_min_fv),
        g6(rc.lambda_max_fv)
    );
    let th = &c.theorem;
    let _ = writeln!(s, "\n== Theorem 1 (70)-(72)");
    let _ = writeln!(
        s,
        "  gamma bound of (72): {}; gamma used: {}",
        g6(th.gamma_max),
        th.gamma.map_or("none".to_string(), g6)
    );
    for m in &th.conditions {
        let _ = writeln!(
            s,
            "  {:<6} {}: {} {} {}  margin {}",
            if m.holds { "ok" } else { "FAILED" },
            m.condition,
            m.quantity,
            g6(m.lhs),
            m.rhs
                .map_or("(no rhs)".to_string(), |x| format!("vs {}", g6(x))),
            m.margin.map_or("n/a".to_string(), g6)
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
                g6(sv.k_dh.value),
                sv.k_sup.map_or("not available".to_string(), g6)
            );
            let _ = writeln!(s, "  {}", sv.note);
            for a in &sv.assumptions {
                let _ = writeln!(s, "  assumption: {a}");
            }
        }
    }
}

/// Schema mirrors of the certificate types of `stability::certificate`. `serde(remote)` makes the
/// compiler check that every mirror has exactly the fields of its plant type; `JsonSchema`
/// gives the schema. Only the schema is used, never the mirrors' serde code.
#[allow(dead_code)]
mod mirror {
    use schemars::JsonSchema;
    use serde::Deserialize;
    use stability::{
        CertificateReport, ConditionMargin, Estimate, Extremum, RobotConstants, SamplingSettings,
        SensitivityReport, SfcConstants, TheoremReport,
    };

    /// Whether an estimate approximates a supremum or an infimum.
    #[derive(Deserialize, JsonSchema)]
    #[serde(remote = "Extremum", rename_all = "snake_case")]
    pub enum ExtremumDef {
        /// Largest value found (a lower estimate of the supremum).
        Max,
        /// Smallest value found (an upper estimate of the infimum).
        Min,
    }

    /// A constant found by sampling plus local search: an estimate, not a proven bound.
    #[derive(Deserialize, JsonSchema)]
    #[serde(remote = "Estimate", deny_unknown_fields)]
    pub struct EstimateDef {
        /// The extreme value found, in the constant's unit.
        value: f64,
        /// Supremum or infimum.
        #[serde(with = "ExtremumDef")]
        extremum: Extremum,
        /// Random samples drawn.
        samples: usize,
        /// Further evaluations of the local search.
        refine_evaluations: usize,
        /// Where the extreme was found (the search variables, documented per constant).
        at: Vec<f64>,
    }

    /// Robot constants of (4), (10) and Theorem 1 for one model and trajectory (SI units).
    #[derive(Deserialize, JsonSchema)]
    #[serde(remote = "RobotConstants", deny_unknown_fields)]
    pub struct RobotConstantsDef {
        /// Number of joints n.
        n: usize,
        /// lambda_min{M(q)} over q, kg m^2 (at: q).
        #[serde(with = "EstimateDef")]
        lambda_min_m: Estimate,
        /// lambda_max{M(q)} over q, kg m^2 (at: q).
        #[serde(with = "EstimateDef")]
        lambda_max_m: Estimate,
        /// k_C1 of (4), kg m^2 (at: q, then unit x).
        #[serde(with = "EstimateDef")]
        k_c1: Estimate,
        /// ||qd'||_M = max over t in [0, T] of ||qd'(t)||, rad/s (at: t).
        #[serde(with = "EstimateDef")]
        qd_dot_max: Estimate,
        /// k_h1 of (10) = k_C1 ||qd'||_M, N m s/rad.
        k_h1: f64,
        /// k_h2 of (10), N m (at: t, then q~).
        #[serde(with = "EstimateDef")]
        k_h2: Estimate,
        /// lambda_min{Fv}, N m s/rad.
        lambda_min_fv: f64,
        /// lambda_max{Fv}, N m s/rad.
        lambda_max_fv: f64,
        /// Time range searched for the trajectory-dependent constants, s.
        t_span: [f64; 2],
    }

    /// Per-arm SFC constants of docs/sfc.md §4 in SI units over the joints.
    #[derive(Deserialize, JsonSchema)]
    #[serde(remote = "SfcConstants", deny_unknown_fields)]
    pub struct SfcConstantsDef {
        /// lambda_min{A}, N m (Lemma 3).
        lambda_min_a: f64,
        /// lambda_min{B}, N m (Lemma 2).
        lambda_min_b: f64,
        /// lambda_max{Z}, N m s/rad (P3).
        lambda_max_z: f64,
        /// lambda_max{R}, N m/rad (P3).
        lambda_max_r: Option<f64>,
    }

    /// One inequality `lhs > rhs` of Theorem 1 at the chosen gamma.
    #[derive(Deserialize, JsonSchema)]
    #[serde(remote = "ConditionMargin", deny_unknown_fields)]
    pub struct ConditionMarginDef {
        /// "(70)", "(71)" or "(72)".
        condition: String,
        /// What the left side is, e.g. "lambda_min(Fv)".
        quantity: String,
        /// Left side, in the condition's unit.
        lhs: f64,
        /// Right side; `null` when undefined.
        rhs: Option<f64>,
        /// lhs - rhs (positive = holds); `null` when rhs is undefined.
        margin: Option<f64>,
        /// Whether `lhs > rhs`.
        holds: bool,
    }

    /// Verdict of Theorem 1 (70)-(72).
    #[derive(Deserialize, JsonSchema)]
    #[serde(remote = "TheoremReport", deny_unknown_fields)]
    pub struct TheoremReportDef {
        /// Upper end of (72), 1/s; `null` (NaN) if lmin{B} <= 0.
        #[schemars(with = "Option<f64>")]
        gamma_max: f64,
        /// The chosen gamma in (0, gamma_max), or `null` if the interval is empty.
        gamma: Option<f64>,
        /// c = lmax{Z} + lmax{Fv} + k_h1 + k_C1 ||qd'||_M.
        c: f64,
        /// e = sqrt(n) k_C1 + lmax{M}.
        e: f64,
        /// (72), (71), (70) at gamma.
        #[schemars(with = "Vec<ConditionMarginDef>")]
        conditions: Vec<ConditionMargin>,
        /// All three hold for gamma.
        certified: bool,
        /// One sentence per failing premise, with the numbers.
        failures: Vec<String>,
    }

    /// Sensitivity bound (110) with its ingredients.
    #[derive(Deserialize, JsonSchema)]
    #[serde(remote = "SensitivityReport", deny_unknown_fields)]
    pub struct SensitivityReportDef {
        /// Fractional bound on the deviation of masses and inertias (0.1 = +-10 %).
        fraction: f64,
        /// k_Dh of (94), N m.
        #[serde(with = "EstimateDef")]
        k_dh: Estimate,
        /// Bound on lambda_max{M^-1} of the true arm, 1/(kg m^2).
        lambda_max_m_inv: f64,
        /// gamma used.
        gamma: Option<f64>,
        /// Radius r of the ball.
        radius: Option<f64>,
        /// eps = tanh(r)/r.
        epsilon: Option<f64>,
        /// lambda_min{Q1D}, lambda_min{Q2D}, lambda_max{Q3D} at r.
        q_extremes: Option<[f64; 3]>,
        /// Ultimate bound on ||[q~, q~']|| (rad, rad/s), (110).
        k_sup: Option<f64>,
        /// Why k_sup is missing, or caveats.
        note: String,
        /// Assumptions made.
        assumptions: Vec<String>,
    }

    /// How the robot constants are searched.
    #[derive(Deserialize, JsonSchema)]
    #[serde(remote = "SamplingSettings", deny_unknown_fields)]
    pub struct SamplingSettingsDef {
        /// Random samples per constant.
        samples: usize,
        /// Seed of the ChaCha8 generator.
        seed: u64,
        /// Best samples refined by the local pattern search.
        refine_starts: usize,
        /// Iterations of each pattern search.
        refine_iters: usize,
    }

    /// Robot constants, Theorem 1 and (optionally) the sensitivity bound.
    #[derive(Deserialize, JsonSchema)]
    #[serde(remote = "CertificateReport", deny_unknown_fields)]
    pub struct CertificateReportDef {
        /// Estimated robot constants of the nominal model.
        #[serde(with = "RobotConstantsDef")]
        robot: RobotConstants,
        /// The SFC constants the verdict used.
        #[serde(with = "SfcConstantsDef")]
        sfc: SfcConstants,
        /// Theorem 1 verdict and margins.
        #[serde(with = "TheoremReportDef")]
        theorem: TheoremReport,
        /// (110) for the given parameter uncertainty, if one was given.
        #[schemars(with = "Option<SensitivityReportDef>")]
        sensitivity: Option<SensitivityReport>,
        /// The sampling settings.
        #[serde(with = "SamplingSettingsDef")]
        settings: SamplingSettings,
    }
}
