//! C99 export for embedded targets (the paper's DSP/FPGA motivation): a header and a source
//! file holding the SFC maps of all joints (or the PD gains) as constant data, the
//! feedback law, and optionally the feedforward of (11)/(16) with the full law and saturation:
//! the 2-DOF closed form for a `two_link_arm` controller model, or the recursive Newton-Euler
//! pass of any serial chain (`serial_chain`, `urdf`; [`ChainFeedforward`], docs/export.md §11.4).
//!
//! The generated evaluation uses the breakpoints and precomputed reciprocal widths of
//! [`sfc::Sfc::phi`] and sums the four rules of (37) one weight at a time (`sfc::Sfc::phi` now
//! factors that sum), so in double precision it agrees with the Rust values to about 1e-14
//! relative (docs/export.md §11.1). The chain feedforward repeats the Rust recursion operation
//! for operation and differs only through `sin` and `cos`. The code uses no `malloc`, no
//! recursion, no static mutable state (reentrant) and no libm at all for the feedback; the
//! feedforward needs `sin` and `cos` from `<math.h>` (link with `-lm`). `float` instead of
//! `double` is an option.

mod chain;

pub use chain::ChainFeedforward;

use crate::shapes::set_labels;
use crate::{num, plain, ExportError};
use sfc::{Family, Inference, Input, Sfc, SfcSpec};
use sfc_docs::{ControllerBody, ControllerDoc, ScenarioDoc};
use std::fmt::Write;

/// The feedforward of (11)/(16) with a scenario's controller model (docs/control-laws.md §3.4:
/// viscous friction only, Coulomb levels dropped), and the scenario's actuator limits.
#[derive(Clone, Debug, PartialEq)]
pub enum Feedforward {
    /// The paper's 2-DOF arm in closed form (`"model": "two_link_arm"`).
    TwoLink(TwoLinkFeedforward),
    /// A serial chain of revolute joints by recursive Newton-Euler (`"serial_chain"`,
    /// `"urdf"`).
    Chain(ChainFeedforward),
}

impl Feedforward {
    /// The feedforward of a scenario's `controller_model` with its `torque_limits_nm`. The
    /// document should come from [`sfc_docs::load_scenario`] (which fills a `urdf` model's
    /// chain from its URDF); every model a scenario can load is supported.
    pub fn from_scenario(doc: &ScenarioDoc) -> Result<Feedforward, ExportError> {
        match doc.controller_model.model.as_str() {
            "two_link_arm" => TwoLinkFeedforward::from_scenario(doc).map(Feedforward::TwoLink),
            "serial_chain" | "urdf" => ChainFeedforward::from_scenario(doc).map(Feedforward::Chain),
            other => Err(ExportError::BadScenario {
                field: "controller_model.model".into(),
                message: format!(
                    "the C feedforward knows \"two_link_arm\", \"serial_chain\" and \"urdf\", \
                     got {other:?}"
                ),
            }),
        }
    }

    /// Number of joints of the controller model.
    pub fn joints(&self) -> usize {
        match self {
            Feedforward::TwoLink(_) => 2,
            Feedforward::Chain(c) => c.links.len(),
        }
    }

    /// Actuator limits, N m, one per joint.
    pub fn torque_limits(&self) -> &[f64] {
        match self {
            Feedforward::TwoLink(t) => &t.torque_limits,
            Feedforward::Chain(c) => &c.torque_limits,
        }
    }
}

/// The scenario's `torque_limits_nm`, which must be `n` finite positive values (the C source
/// writes them as literals).
fn torque_limits(doc: &ScenarioDoc, n: usize) -> Result<Vec<f64>, ExportError> {
    let l = &doc.torque_limits_nm;
    if l.len() != n {
        return Err(ExportError::BadScenario {
            field: "torque_limits_nm".into(),
            message: format!("needs {n} values, got {}", l.len()),
        });
    }
    if let Some((j, x)) = l
        .iter()
        .enumerate()
        .find(|(_, x)| !(x.is_finite() && **x > 0.0))
    {
        return Err(ExportError::BadScenario {
            field: format!("torque_limits_nm[{j}]"),
            message: format!("must be finite and positive, got {x}"),
        });
    }
    Ok(l.clone())
}

/// The 2-DOF arm's controller model for the feedforward (docs/model.md §1.1, docs/control-laws.md §3), as the products the
/// closed form needs: M11 = a + 2 b cos q2, M12 = d + b cos q2, M22 = d, h = b sin q2,
/// g1 = ga sin q1 + gb sin(q1 + q2), g2 = gb sin(q1 + q2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLinkFeedforward {
    /// m1 lc1^2 + m2 (l1^2 + lc2^2) + I1 + I2, kg m^2.
    pub a: f64,
    /// m2 l1 lc2, kg m^2.
    pub b: f64,
    /// m2 lc2^2 + I2, kg m^2.
    pub d: f64,
    /// (m1 lc1 + m2 l1) g, N m.
    pub ga: f64,
    /// m2 lc2 g, N m.
    pub gb: f64,
    /// Viscous friction Fv, N m s/rad.
    pub fv: [f64; 2],
    /// Actuator limits, N m.
    pub torque_limits: [f64; 2],
}

impl TwoLinkFeedforward {
    /// The controller model of a scenario whose `controller_model` is a `two_link_arm`
    /// (Coulomb friction ignored as in docs/model.md §1) and its actuator limits.
    pub fn from_scenario(doc: &ScenarioDoc) -> Result<TwoLinkFeedforward, ExportError> {
        if doc.controller_model.model != "two_link_arm" {
            return Err(ExportError::BadScenario {
                field: "controller_model.model".into(),
                message: format!(
                    "the closed-form feedforward is the two_link_arm's, got {:?}",
                    doc.controller_model.model
                ),
            });
        }
        let limits = torque_limits(doc, 2)?;
        let Some(p) = doc.controller_model.params.as_ref() else {
            return Err(ExportError::BadScenario {
                field: "controller_model.params".into(),
                message: "required for the two_link_arm".into(),
            });
        };
        // The same expressions, in the same order, as robot::TwoLinkArm::new.
        Ok(TwoLinkFeedforward {
            a: p.m1_kg * p.lc1_m * p.lc1_m
                + p.m2_kg * (p.l1_m * p.l1_m + p.lc2_m * p.lc2_m)
                + p.i1_kg_m2
                + p.i2_kg_m2,
            b: p.m2_kg * p.l1_m * p.lc2_m,
            d: p.m2_kg * p.lc2_m * p.lc2_m + p.i2_kg_m2,
            ga: (p.m1_kg * p.lc1_m + p.m2_kg * p.l1_m) * p.g_m_s2,
            gb: p.m2_kg * p.lc2_m * p.g_m_s2,
            fv: p.viscous_friction_nm_s_rad,
            torque_limits: [limits[0], limits[1]],
        })
    }
}

/// Options of the C export.
#[derive(Clone, Debug, PartialEq)]
pub struct COptions {
    /// File stem of `NAME.h` / `NAME.c` and prefix of every identifier (a C identifier).
    pub name: String,
    /// `float` instead of `double`.
    pub float: bool,
    /// Emit the feedforward and the full control law with saturation.
    pub feedforward: Option<Feedforward>,
}

impl Default for COptions {
    fn default() -> Self {
        COptions {
            name: "sfc_controller".into(),
            float: false,
            feedforward: None,
        }
    }
}

/// The two generated files.
#[derive(Clone, Debug, PartialEq)]
pub struct CFiles {
    /// `NAME.h`.
    pub header_name: String,
    /// Header text.
    pub header: String,
    /// `NAME.c`.
    pub source_name: String,
    /// Source text.
    pub source: String,
}

/// Evaluation data of one input, mirroring the four-rule fast path of `sfc::Sfc`: cells
/// [b_j, b_{j+1}) of |x| (b_0 = 0), in each the membership of set `lower + 1` is
/// `c + (|x| - start) k`.
struct AxisData {
    m: usize,
    breaks: Vec<f64>,
    start: Vec<f64>,
    c: Vec<f64>,
    k: Vec<f64>,
    lower: Vec<usize>,
}

fn axis_data(family: Family, m: usize, supports: &[f64]) -> AxisData {
    let n = supports.len();
    let mut d = AxisData {
        m,
        breaks: supports.to_vec(),
        start: Vec::new(),
        c: Vec::new(),
        k: Vec::new(),
        lower: Vec::new(),
    };
    let mut start = 0.0;
    for j in 0..=n {
        let end = supports.get(j).copied();
        let transition = match family {
            Family::Trapezoidal => end.is_some() && j % 2 == 0,
            Family::Triangular => end.is_some(),
        };
        let (c, k) = match end {
            Some(e) if transition => (0.0, 1.0 / (e - start)),
            _ => (1.0, 0.0),
        };
        let lower = match (family, transition) {
            (Family::Trapezoidal, true) => j / 2,
            (Family::Trapezoidal, false) => j.div_ceil(2) - 1,
            (Family::Triangular, true) => j,
            (Family::Triangular, false) => m - 1,
        };
        d.start.push(start);
        d.c.push(c);
        d.k.push(k);
        d.lower.push(lower);
        if let Some(e) = end {
            start = e;
        }
    }
    d
}

fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && s.len() <= 40
}

/// Appends `template` to `w` with every `{name}` of `vars` replaced by its value (the C text
/// itself has no such braces, so they stand only for the generator's names and literals).
fn emit(w: &mut String, template: &str, vars: &[(&str, &str)]) {
    let mut text = template.to_string();
    for (name, value) in vars {
        text = text.replace(&format!("{{{name}}}"), value);
    }
    w.push_str(&text);
}

/// Generates `NAME.h` and `NAME.c` for every joint of `doc` (SFC+ff or PD+ff).
pub fn c_source(doc: &ControllerDoc, opts: &COptions) -> Result<CFiles, ExportError> {
    if !is_c_identifier(&opts.name) {
        return Err(ExportError::BadOption {
            option: "--c-name",
            message: format!(
                "{:?} is not a C identifier of at most 40 characters ([A-Za-z_][A-Za-z0-9_]*)",
                opts.name
            ),
        });
    }
    let joints = doc.joints();
    if let Some(ff) = &opts.feedforward {
        if ff.joints() != joints {
            return Err(ExportError::BadOption {
                option: "--scenario",
                message: format!(
                    "the scenario's controller model has {} joints, the controller {joints}: \
                     give the scenario of the controller's arm",
                    ff.joints()
                ),
            });
        }
    }
    if let ControllerBody::SfcFf(specs) = &doc.body {
        for (i, s) in specs.iter().enumerate() {
            Sfc::new(s.clone()).map_err(|e| ExportError::InvalidSfc {
                joint: i + 1,
                field: e.field(),
                message: e.to_string(),
            })?;
        }
    }
    let g = Gen {
        p: opts.name.clone(),
        up: opts.name.to_ascii_uppercase(),
        float: opts.float,
    };
    Ok(CFiles {
        header_name: format!("{}.h", opts.name),
        header: g.header(doc, opts),
        source_name: format!("{}.c", opts.name),
        source: g.source(doc, opts),
    })
}

struct Gen {
    p: String,
    up: String,
    float: bool,
}

impl Gen {
    /// A real literal of the chosen type.
    fn lit(&self, x: f64) -> String {
        if self.float {
            let s = format!("{:?}", x as f32);
            let s = if s == "-0.0" { "0.0".to_string() } else { s };
            format!("{s}f")
        } else {
            num(x)
        }
    }

    /// The end of a guarded entry point, after the test of its inputs (the `if (...) {` line):
    /// on a non-finite input every one of the `n` torques is zeroed with the input fault;
    /// otherwise `{p}_CALL;` runs, and a non-finite torque is zeroed with the output fault.
    fn guarded_tail(&self, w: &mut String, call: &str, n: &str) {
        emit(
            w,
            r#"        {p}_zero({n}, tau_nm);
        return {up}_FAULT_INPUT;
    }
    {p}_{call};
    if (!{p}_finite(tau_nm, {n})) {
        {p}_zero({n}, tau_nm);
        return {up}_FAULT_OUTPUT;
    }
    return {up}_OK;
}
"#,
            &[("p", &self.p), ("up", &self.up), ("n", n), ("call", call)],
        );
    }

    fn array(&self, w: &mut String, name: &str, xs: &[f64]) {
        let body: Vec<String> = xs.iter().map(|&x| self.lit(x)).collect();
        let _ = writeln!(
            w,
            "static const {p}_real {name}[{}] = {{ {} }};",
            xs.len(),
            body.join(", "),
            p = self.p
        );
    }

    fn header(&self, doc: &ControllerDoc, opts: &COptions) -> String {
        let (p, up) = (&self.p, &self.up);
        let real = if self.float { "float" } else { "double" };
        let sfc = matches!(doc.body, ControllerBody::SfcFf(_));
        let mut w = String::new();
        let _ = writeln!(
            w,
            "/* {p}.h: controller \"{}\" exported by sfc-tune (C99).",
            plain(&doc.display_name())
        );
        emit(
            &mut w,
            r#" * Generated from the controller definition; do not edit. Units: rad, rad/s, N m;
 * the SFC inputs are in deg and deg/s (docs/control-laws.md §3). No malloc, no recursion, no
 * mutable state: every function is reentrant. The feedback needs no libm;
 * the feedforward (if present) calls sin and cos from <math.h> (link -lm). */
#ifndef {up}_H
#define {up}_H

#ifdef __cplusplus
extern "C" {
#endif

/* Real type of every quantity. */
typedef {real} {p}_real;

/* Number of joints. */
"#,
            &[("p", p), ("up", up), ("real", real)],
        );
        let _ = writeln!(w, "#define {up}_JOINTS {}", doc.joints());
        let _ = writeln!(w, "/* 1 for SFC+ff (16), 0 for PD+ff (11). */");
        let _ = writeln!(w, "#define {up}_IS_SFC {}", i32::from(sfc));
        let _ = writeln!(
            w,
            "/* 1 when the feedforward and the full control law are included. */"
        );
        let _ = writeln!(
            w,
            "#define {up}_HAS_FEEDFORWARD {}",
            i32::from(opts.feedforward.is_some())
        );
        let _ = writeln!(w);
        if sfc {
            emit(
                &mut w,
                r#"/* phi of joint `joint` (0-based): the sectorial fuzzy map of docs/sfc.md §4 at x1 = q~ (deg),
 * x2 = q~' (deg/s), in N m. NaN in gives NaN out; 0 for a joint out of range. */
{p}_real {p}_phi(int joint, {p}_real x1_deg, {p}_real x2_deg_s);
"#,
                &[("p", p)],
            );
        } else {
            emit(
                &mut w,
                r#"/* PD gains of (11): Kp in N m/rad, Kv in N m s/rad, per joint. */
extern const {p}_real {p}_kp[{up}_JOINTS];
extern const {p}_real {p}_kv[{up}_JOINTS];
"#,
                &[("p", p), ("up", up)],
            );
        }
        let _ = writeln!(w);
        let _ = writeln!(
            w,
            "/* Feedback part of the law: tau[i] = {} with e = qd - q (rad),",
            if sfc {
                "phi_i(deg(e[i]), deg(ed[i]))"
            } else {
                "kp[i] e[i] + kv[i] ed[i]"
            }
        );
        emit(
            &mut w,
            r#" * ed = qd' - q' (rad/s), tau in N m. */
void {p}_feedback(const {p}_real e_rad[{up}_JOINTS], const {p}_real ed_rad_s[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS]);

/* Fault codes of the guarded entry points. On a fault every torque is set to 0 N m (the
 * safe torque: the caller's brake or hold logic takes over), never to NaN. */
#define {up}_OK 0
/* An input was NaN or infinite. */
#define {up}_FAULT_INPUT 1
/* The law produced a NaN or infinite torque from finite inputs. */
#define {up}_FAULT_OUTPUT 2

/* {p}_feedback with its inputs and outputs checked: returns {up}_OK with the same torques,
 * or a fault code with every torque 0. */
int {p}_feedback_guarded(const {p}_real e_rad[{up}_JOINTS], const {p}_real ed_rad_s[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS]);
"#,
            &[("p", p), ("up", up)],
        );
        if let Some(Feedforward::Chain(c)) = &opts.feedforward {
            self.chain_header(&mut w, c);
        }
        if let Some(Feedforward::TwoLink(ff)) = &opts.feedforward {
            let _ = writeln!(w);
            let _ = writeln!(
                w,
                "/* Actuator limits, N m: {} and {}. */",
                num(ff.torque_limits[0]),
                num(ff.torque_limits[1])
            );
            emit(
                &mut w,
                r#"extern const {p}_real {p}_torque_limits[2];

/* Feedforward of (11)/(16) with the scenario's controller model:
 * tau = M(qd) qd'' + C(qd, qd') qd' + g(qd) + Fv qd' (rad, rad/s, rad/s^2 -> N m). */
void {p}_feedforward(const {p}_real qd[2], const {p}_real qd_dot[2],
    const {p}_real qd_ddot[2], {p}_real tau_nm[2]);

/* The full law: feedback(qd - q, qd' - q') + feedforward, saturated to the limits. NaN in
 * gives NaN out: prefer {p}_control_guarded on a robot. */
void {p}_control(const {p}_real qd[2], const {p}_real qd_dot[2], const {p}_real qd_ddot[2],
    const {p}_real q[2], const {p}_real q_dot[2], {p}_real tau_nm[2]);

/* {p}_control with every input and output checked: returns {up}_OK with the same torques, or a
 * fault code ({up}_FAULT_INPUT, {up}_FAULT_OUTPUT) with both torques 0 N m. */
int {p}_control_guarded(const {p}_real qd[2], const {p}_real qd_dot[2], const {p}_real qd_ddot[2],
    const {p}_real q[2], const {p}_real q_dot[2], {p}_real tau_nm[2]);
"#,
                &[("p", p), ("up", up)],
            );
        }
        emit(
            &mut w,
            r#"
#ifdef __cplusplus
}
#endif

#endif /* {up}_H */
"#,
            &[("up", up)],
        );
        w
    }

    fn source(&self, doc: &ControllerDoc, opts: &COptions) -> String {
        let (p, up) = (&self.p, &self.up);
        let mut w = String::new();
        let _ = writeln!(
            w,
            "/* {p}.c: controller \"{}\" exported by sfc-tune (C99); see {p}.h. */",
            plain(&doc.display_name())
        );
        let _ = writeln!(w, "#include \"{p}.h\"");
        if opts.feedforward.is_some() {
            let _ = writeln!(w, "#include <math.h>");
        }
        let _ = writeln!(w);
        let _ = writeln!(w, "/* Degrees per radian, as f64::to_degrees. */");
        let _ = writeln!(
            w,
            "#define {up}_DEG_PER_RAD {}",
            self.lit(180.0 / std::f64::consts::PI)
        );
        let _ = writeln!(w);
        match &doc.body {
            ControllerBody::SfcFf(specs) => self.sfc_part(&mut w, specs),
            ControllerBody::PdFf { kp, kv } => {
                let body = |xs: &[f64]| {
                    xs.iter()
                        .map(|&x| self.lit(x))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let _ = writeln!(
                    w,
                    "const {p}_real {p}_kp[{up}_JOINTS] = {{ {} }};",
                    body(kp)
                );
                let _ = writeln!(
                    w,
                    "const {p}_real {p}_kv[{up}_JOINTS] = {{ {} }};",
                    body(kv)
                );
                emit(
                    &mut w,
                    r#"
void {p}_feedback(const {p}_real e_rad[{up}_JOINTS], const {p}_real ed_rad_s[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS])
{
    int i;
    for (i = 0; i < {up}_JOINTS; ++i) {
        tau_nm[i] = {p}_kp[i] * e_rad[i] + {p}_kv[i] * ed_rad_s[i];
    }
}
"#,
                    &[("p", p), ("up", up)],
                );
            }
        }
        emit(
            &mut w,
            r#"
/* Finite without libm: x - x is 0 for finite x and NaN for NaN and +-inf. */
static int {p}_finite(const {p}_real *x, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (!(x[i] - x[i] == 0)) {
            return 0;
        }
    }
    return 1;
}

/* Every torque set to the safe 0 N m. */
static void {p}_zero(int n, {p}_real *tau_nm)
{
    int i;
    for (i = 0; i < n; ++i) {
        tau_nm[i] = 0;
    }
}

int {p}_feedback_guarded(const {p}_real e_rad[{up}_JOINTS], const {p}_real ed_rad_s[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS])
{
    if (!{p}_finite(e_rad, {up}_JOINTS) || !{p}_finite(ed_rad_s, {up}_JOINTS)) {
"#,
            &[("p", p), ("up", up)],
        );
        self.guarded_tail(
            &mut w,
            "feedback(e_rad, ed_rad_s, tau_nm)",
            &format!("{up}_JOINTS"),
        );
        match &opts.feedforward {
            Some(Feedforward::TwoLink(ff)) => self.ff_part(&mut w, ff),
            Some(Feedforward::Chain(c)) => self.chain_part(&mut w, c),
            None => {}
        }
        w
    }

    fn sfc_part(&self, w: &mut String, specs: &[SfcSpec]) {
        let (p, up) = (&self.p, &self.up);
        let one = self.lit(1.0);
        emit(
            w,
            r#"/* One input: cells [b_j, b_(j+1)) of |x| (b_0 = 0, the last cell unbounded); in cell j the
 * sets lower[j] and lower[j] + 1 are active and set lower[j] + 1 has membership
 * c[j] + (|x| - start[j]) k[j] (k = 1 / width). */
typedef struct {
    int m;                 /* 2m+1 sets */
    int n;                 /* positive breakpoints (supports) */
    const {p}_real *breaks; /* n values */
    const {p}_real *start;  /* n + 1 values */
    const {p}_real *c;
    const {p}_real *k;
    const int *lower;
} {p}_axis;

/* One SFC: both inputs and the consequents ybar at (l2 + m2) * cols + (l1 + m1), N m. */
typedef struct {
    {p}_axis x1;
    {p}_axis x2;
    int cols;
    int minimum;           /* 1: minimum inference (20); 0: product (19) */
    const {p}_real *ybar;
} {p}_map;
"#,
            &[("p", p)],
        );
        let mut maps = Vec::new();
        for (i, spec) in specs.iter().enumerate() {
            let j = i + 1;
            let _ = writeln!(w);
            let _ = writeln!(
                w,
                "/* Joint {j}: {} family, {} inference, {}x{} rules. */",
                spec.family.words(),
                match spec.inference {
                    Inference::Product => "product",
                    Inference::Minimum => "minimum",
                },
                spec.rules.len(),
                spec.rules[0].len()
            );
            let mut axes = Vec::new();
            for (input, tag) in [(Input::X1, "x1"), (Input::X2, "x2")] {
                let m = spec.set_count(input) / 2;
                let d = axis_data(spec.family, m, spec.supports(input));
                let base = format!("{p}_j{j}_{tag}");
                self.array(w, &format!("{base}_breaks"), &d.breaks);
                self.array(w, &format!("{base}_start"), &d.start);
                self.array(w, &format!("{base}_c"), &d.c);
                self.array(w, &format!("{base}_k"), &d.k);
                let lower: Vec<String> = d.lower.iter().map(|l| l.to_string()).collect();
                let _ = writeln!(
                    w,
                    "static const int {base}_lower[{}] = {{ {} }};",
                    lower.len(),
                    lower.join(", ")
                );
                axes.push(format!(
                    "{{ {}, {}, {base}_breaks, {base}_start, {base}_c, {base}_k, {base}_lower }}",
                    d.m,
                    d.breaks.len()
                ));
            }
            let mp = spec.singletons.len();
            let labels = set_labels(mp);
            let ybar: Vec<f64> = spec
                .rules
                .iter()
                .flatten()
                .map(|&r| crate::fll::singleton(spec, r as i64))
                .collect();
            let _ = writeln!(w, "/* Output singletons {}: {}. */", labels.join(" "), {
                (-(mp as i64)..=mp as i64)
                    .map(|r| num(crate::fll::singleton(spec, r)))
                    .collect::<Vec<_>>()
                    .join(" ")
            });
            self.array(w, &format!("{p}_j{j}_ybar"), &ybar);
            maps.push(format!(
                "    {{ {}, {}, {}, {}, {p}_j{j}_ybar }}",
                axes[0],
                axes[1],
                spec.rules[0].len(),
                i32::from(spec.inference == Inference::Minimum)
            ));
        }
        let _ = writeln!(w);
        let _ = writeln!(w, "static const {p}_map {p}_maps[{up}_JOINTS] = {{");
        let _ = writeln!(w, "{}", maps.join(",\n"));
        emit(
            w,
            r#"};

/* Positions lo, hi (0..2m) of the two active sets at x and the membership t of set hi. */
static void {p}_locate(const {p}_axis *a, {p}_real x, int *lo, int *hi, {p}_real *t)
{
    {p}_real ax = x < 0 ? -x : x;
    {p}_real top = a->breaks[a->n - 1];
    {p}_real u;
    int i, j = 0;
    if (ax > top) {
        ax = top; /* beyond the outermost support nothing changes (also for inf) */
    }
    for (i = 0; i < a->n; ++i) {
        if (ax >= a->breaks[i]) {
            ++j;
        }
    }
    u = a->c[j] + (ax - a->start[j]) * a->k[j];
    if (u > {one}) {
        u = {one}; /* 1/width may round a hair above 1 */
    }
    if (x < 0) {
        *lo = a->m - a->lower[j];
        *hi = *lo - 1;
    } else {
        *lo = a->m + a->lower[j];
        *hi = *lo + 1;
    }
    *t = u;
}

{p}_real {p}_phi(int joint, {p}_real x1_deg, {p}_real x2_deg_s)
{
    const {p}_map *mp;
    const {p}_real *y;
    int a1, b1, a2, b2, ra, rb;
    {p}_real t1, t2, s1, s2, waa, wab, wba, wbb, num, den;
    if (joint < 0 || joint >= {up}_JOINTS) {
        return 0;
    }
    if (x1_deg != x1_deg || x2_deg_s != x2_deg_s) {
        return x1_deg + x2_deg_s; /* NaN */
    }
    mp = &{p}_maps[joint];
    {p}_locate(&mp->x1, x1_deg, &a1, &b1, &t1);
    {p}_locate(&mp->x2, x2_deg_s, &a2, &b2, &t2);
    s1 = {one} - t1;
    s2 = {one} - t2;
    if (mp->minimum) {
        waa = s1 < s2 ? s1 : s2;
        wab = t1 < s2 ? t1 : s2;
        wba = s1 < t2 ? s1 : t2;
        wbb = t1 < t2 ? t1 : t2;
    } else {
        waa = s1 * s2;
        wab = t1 * s2;
        wba = s1 * t2;
        wbb = t1 * t2;
    }
    y = mp->ybar;
    ra = a2 * mp->cols;
    rb = b2 * mp->cols;
    num = waa * y[ra + a1] + wab * y[ra + b1] + wba * y[rb + a1] + wbb * y[rb + b1];
    den = waa + wab + wba + wbb; /* 1 for complementary sets; computed anyway (docs/sfc.md §4) */
    return num / den;
}

void {p}_feedback(const {p}_real e_rad[{up}_JOINTS], const {p}_real ed_rad_s[{up}_JOINTS],
    {p}_real tau_nm[{up}_JOINTS])
{
    int i;
    for (i = 0; i < {up}_JOINTS; ++i) {
        tau_nm[i] = {p}_phi(i, e_rad[i] * {up}_DEG_PER_RAD, ed_rad_s[i] * {up}_DEG_PER_RAD);
    }
}
"#,
            &[("p", p), ("up", up), ("one", &one)],
        );
    }

    fn ff_part(&self, w: &mut String, ff: &TwoLinkFeedforward) {
        let (p, up) = (&self.p, &self.up);
        let (sin, cos) = if self.float {
            ("(float)sin", "(float)cos")
        } else {
            ("sin", "cos")
        };
        let two = self.lit(2.0);
        let _ = writeln!(w);
        let _ = writeln!(
            w,
            "const {p}_real {p}_torque_limits[2] = {{ {}, {} }};",
            self.lit(ff.torque_limits[0]),
            self.lit(ff.torque_limits[1])
        );
        emit(
            w,
            r#"
/* Controller model (docs/model.md §1.1): M11 = A + 2 B cos q2, M12 = D + B cos q2, M22 = D,
 * h = B sin q2, g1 = GA sin q1 + GB sin(q1 + q2), g2 = GB sin(q1 + q2), Fv = FV1, FV2. */
"#,
            &[],
        );
        for (n, v) in [
            ("A", ff.a),
            ("B", ff.b),
            ("D", ff.d),
            ("GA", ff.ga),
            ("GB", ff.gb),
            ("FV1", ff.fv[0]),
            ("FV2", ff.fv[1]),
        ] {
            let _ = writeln!(w, "#define {up}_{n} {}", self.lit(v));
        }
        emit(
            w,
            r#"
void {p}_feedforward(const {p}_real qd[2], const {p}_real qd_dot[2],
    const {p}_real qd_ddot[2], {p}_real tau_nm[2])
{
    {p}_real s1 = {sin}(qd[0]), c1 = {cos}(qd[0]);
    {p}_real s2 = {sin}(qd[1]), c2 = {cos}(qd[1]);
    {p}_real s12 = s1 * c2 + c1 * s2;
    {p}_real h = {up}_B * s2;
    {p}_real m11 = {up}_A + {two} * {up}_B * c2;
    {p}_real m12 = {up}_D + {up}_B * c2;
    tau_nm[0] = m11 * qd_ddot[0] + m12 * qd_ddot[1] - h * qd_dot[1] * ({two} * qd_dot[0] + qd_dot[1])
        + {up}_GA * s1 + {up}_GB * s12 + {up}_FV1 * qd_dot[0];
    tau_nm[1] = m12 * qd_ddot[0] + {up}_D * qd_ddot[1] + h * qd_dot[0] * qd_dot[0] + {up}_GB * s12
        + {up}_FV2 * qd_dot[1];
}

void {p}_control(const {p}_real qd[2], const {p}_real qd_dot[2], const {p}_real qd_ddot[2],
    const {p}_real q[2], const {p}_real q_dot[2], {p}_real tau_nm[2])
{
    {p}_real e[2], ed[2], fb[2], ffw[2];
    int i;
    for (i = 0; i < 2; ++i) {
        e[i] = qd[i] - q[i];
        ed[i] = qd_dot[i] - q_dot[i];
    }
    {p}_feedback(e, ed, fb);
    {p}_feedforward(qd, qd_dot, qd_ddot, ffw);
    for (i = 0; i < 2; ++i) {
        {p}_real u = fb[i] + ffw[i];
        {p}_real lim = {p}_torque_limits[i];
        tau_nm[i] = u > lim ? lim : (u < -lim ? -lim : u);
    }
}

int {p}_control_guarded(const {p}_real qd[2], const {p}_real qd_dot[2], const {p}_real qd_ddot[2],
    const {p}_real q[2], const {p}_real q_dot[2], {p}_real tau_nm[2])
{
    if (!{p}_finite(qd, 2) || !{p}_finite(qd_dot, 2) || !{p}_finite(qd_ddot, 2)
        || !{p}_finite(q, 2) || !{p}_finite(q_dot, 2)) {
"#,
            &[
                ("p", p),
                ("up", up),
                ("two", &two),
                ("sin", sin),
                ("cos", cos),
            ],
        );
        self.guarded_tail(w, "control(qd, qd_dot, qd_ddot, q, q_dot, tau_nm)", "2");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_data_of_the_paper_input() {
        let d = axis_data(Family::Trapezoidal, 2, &[6.518, 53.77, 125.5]);
        assert_eq!(d.start, [0.0, 6.518, 53.77, 125.5]);
        assert_eq!(d.c, [0.0, 1.0, 0.0, 1.0]);
        assert_eq!(d.k, [1.0 / 6.518, 0.0, 1.0 / (125.5 - 53.77), 0.0]);
        assert_eq!(d.lower, [0, 0, 1, 1]);
        let t = axis_data(Family::Triangular, 2, &[3.0, 10.0]);
        assert_eq!(t.c, [0.0, 0.0, 1.0]);
        assert_eq!(t.lower, [0, 1, 1]);
    }

    #[test]
    fn names_are_checked_and_output_is_deterministic() {
        let doc = sfc_docs::fixtures::paper_sfc();
        let bad = COptions {
            name: "9lives".into(),
            ..COptions::default()
        };
        assert!(c_source(&doc, &bad)
            .unwrap_err()
            .to_string()
            .starts_with("--c-name:"));
        let a = c_source(&doc, &COptions::default()).unwrap();
        assert_eq!(a, c_source(&doc, &COptions::default()).unwrap());
        assert!(a.source.contains("static const sfc_controller_real sfc_controller_j1_x1_breaks[3] = { 6.518, 53.77, 125.5 };"));
        assert!(!a.source.contains("math.h"));
        let pd = c_source(
            &sfc_docs::fixtures::paper_pd_ga(),
            &COptions {
                float: true,
                ..COptions::default()
            },
        )
        .unwrap();
        assert!(
            pd.source
                .contains("sfc_controller_kp[SFC_CONTROLLER_JOINTS] = { 70.7137f, 9.5283f };"),
            "{}",
            pd.source
        );
    }

    #[test]
    fn feedforward_constants_match_the_plant_model() {
        let sc = sfc_docs::load_scenario(None).unwrap().doc;
        let Feedforward::TwoLink(ff) = Feedforward::from_scenario(&sc).unwrap() else {
            panic!("the paper scenario's controller model is the two_link_arm");
        };
        // Hand computation from docs/model.md §1.1: b = m2 l1 lc2 = 3.88 * 0.45 * 0.048.
        assert!((ff.b - 0.083808).abs() < 1e-15);
        assert!((ff.d - (3.88 * 0.048 * 0.048 + 0.093)).abs() < 1e-15);
        assert!((ff.gb - 3.88 * 0.048 * 9.81).abs() < 1e-12);
        assert_eq!(ff.torque_limits, [150.0, 15.0]);
    }
}
