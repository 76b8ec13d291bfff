//! The sections of the `sfc-tune report` HTML page (inline CSS and SVG, no scripts, no
//! network): the scenario, the controllers, their metrics side by side (docs/simulation.md §7, laid out like
//! the paper's Tables 2-7), the tracking / error / torque figures, the SFC figures, the GA
//! convergence, and the check results (sectorial validity, properties P1-P6, constants,
//! inert parameters). Every function takes data already loaded and computed; the page is a
//! pure function of it.

use crate::html::{Cell, Page, Table};
use sfc::analysis::{
    check_properties, constants, inert_parameters, local_gains, Constant, Constants,
    InertParameter, LocalGains, Probe, PropertyCheck,
};
use sfc::numfmt::general_trimmed;
use sfc::Sfc;
use sfc_docs::{
    ArmParamsDoc, ChainDoc, ControllerBody, ControllerDoc, IntegratorDoc, LoadedScenario, ModeDoc,
    ScenarioDoc, TrajectoryDoc,
};
use sim::{SimLog, SimOutput};
use stability::CertificateReport;

/// One controller of the report.
pub struct ReportEntry<const N: usize> {
    /// Display name, unique within the report.
    pub name: String,
    /// The definition's path as given.
    pub source: String,
    /// The definition.
    pub doc: ControllerDoc,
    /// Sectorial / gain problems (empty: valid).
    pub problems: Vec<String>,
    /// The logged simulation, or why there is none; `None` when the definition is invalid.
    pub run: Option<Result<SimOutput<N>, String>>,
    /// The analysis of every joint's map (valid sfc_ff definitions only, else empty).
    pub maps: Vec<MapAnalysis>,
    /// The Theorem 1 certificate on the scenario's nominal arm (docs/stability.md §5), or
    /// why it could not be computed; `None` for pd_ff and invalid definitions.
    pub certificate: Option<Result<CertificateReport, String>>,
    /// What the report found about how the design was tuned (`None`: no tune provenance).
    pub tuning: Option<TuningInfo>,
}

/// What a reviewer needs to reproduce a tuned design, beyond its provenance.
pub struct TuningInfo {
    /// The `cost` section of the tuning document the provenance names (read again and
    /// matched by its digest), or why it is not shown.
    pub cost: Result<serde_json::Value, String>,
    /// The GA history found beside the controller (`history-<kind>.csv`): path and points.
    pub history: Option<(String, Vec<crate::ConvergencePoint>)>,
}

/// Grid points per axis of the report's property checks (fewer than `check`'s).
pub const REPORT_PROBE_POINTS: usize = 120;

/// What the report shows about one joint's SFC map.
pub struct MapAnalysis {
    /// Joint number, from 1.
    pub joint: usize,
    /// The validated map.
    pub sfc: Sfc,
    /// Numeric checks of P1..P6 on [`REPORT_PROBE_POINTS`] points per axis.
    pub properties: Vec<PropertyCheck>,
    /// alpha, beta, zeta, rho, delta in SI units.
    pub constants: Constants,
    /// Equivalent PD gains at the origin.
    pub local_gains: LocalGains,
    /// Supports and singletons that cannot change phi.
    pub inert: Vec<InertParameter>,
}

impl MapAnalysis {
    /// Analyses the map `sfc` of joint `joint` (from 1).
    pub fn new(joint: usize, sfc: Sfc) -> MapAnalysis {
        let (properties, constants, local_gains) = {
            let probe = Probe::from_sfc(&sfc);
            (
                check_properties(&probe, REPORT_PROBE_POINTS),
                constants(&probe),
                local_gains(&probe),
            )
        };
        let inert = inert_parameters(&sfc);
        MapAnalysis {
            joint,
            sfc,
            properties,
            constants,
            local_gains,
            inert,
        }
    }

    /// The analyses of every joint of a valid sfc_ff definition whose map builds; empty for
    /// pd_ff and for a definition with `problems`.
    pub fn of_doc(doc: &ControllerDoc, problems: &[String]) -> Vec<MapAnalysis> {
        match &doc.body {
            ControllerBody::SfcFf(specs) if problems.is_empty() => specs
                .iter()
                .enumerate()
                .filter_map(|(i, spec)| Sfc::new(spec.clone()).ok().map(|s| (i, s)))
                .map(|(i, s)| MapAnalysis::new(i + 1, s))
                .collect(),
            _ => Vec::new(),
        }
    }
}

/// A number of the report: 4 decimals, trailing zeros dropped, exponent outside [1e-3, 1e6).
fn f(x: f64) -> String {
    general_trimmed(x, 4)
}

fn list(v: impl IntoIterator<Item = f64>) -> String {
    v.into_iter().map(f).collect::<Vec<_>>().join(", ")
}

/// The scenario rows of a two_link_arm plant.
fn two_link_rows(doc: &ScenarioDoc, p: &ArmParamsDoc, rows: &mut Vec<(&str, String)>) {
    rows.extend([
        ("l1, l2 [m]", format!("{}, {}", f(p.l1_m), f(p.l2_m))),
        ("lc1, lc2 [m]", format!("{}, {}", f(p.lc1_m), f(p.lc2_m))),
        ("m1, m2 [kg]", format!("{}, {}", f(p.m1_kg), f(p.m2_kg))),
        (
            "I1, I2 [kg m^2]",
            format!("{}, {}", f(p.i1_kg_m2), f(p.i2_kg_m2)),
        ),
        ("g [m/s^2]", f(p.g_m_s2)),
        (
            "viscous friction Fv [N m s/rad]",
            list(p.viscous_friction_nm_s_rad),
        ),
        (
            "Coulomb friction Fc [N m]",
            if doc.plant.coulomb_friction {
                p.coulomb_friction_nm
                    .map(list)
                    .unwrap_or_else(|| "on".into())
            } else {
                "off".into()
            },
        ),
        ("controller model (feedforward)", {
            match doc.controller_model.params.as_ref() {
                None => format!("{} (DH chain)", doc.controller_model.model),
                Some(c)
                    if c == p
                        || (c.coulomb_friction_nm.is_none() && {
                            let mut q = p.clone();
                            q.coulomb_friction_nm = None;
                            &q == c
                        }) =>
                {
                    "same parameters as the plant (viscous friction only)".to_string()
                }
                Some(c) => mismatch_text(&doc.controller_model.model, p, c),
            }
        }),
    ]);
}

/// The scenario rows of a serial_chain plant.
fn chain_rows(doc: &ScenarioDoc, c: &ChainDoc, rows: &mut Vec<(&str, String)>) {
    rows.extend([
        (
            "links, convention",
            format!(
                "{}, {}",
                c.links.len(),
                match c.convention {
                    robot::DhConvention::StandardDh => "standard DH",
                    robot::DhConvention::ModifiedDh => "modified DH",
                    robot::DhConvention::Urdf => "URDF joint frames",
                }
            ),
        ),
        ("gravity [m/s^2]", list(c.gravity_m_s2)),
    ]);
    // A URDF arm has joint origins and axes, not DH parameters (its a, alpha, d are unused
    // zeros, docs/model.md §1.4).
    let origins: Vec<&robot::JointOrigin> = c
        .links
        .iter()
        .filter_map(|l| l.joint_origin.as_ref())
        .collect();
    if c.convention == robot::DhConvention::Urdf && origins.len() == c.links.len() {
        let per_joint = |f: &dyn Fn(&robot::JointOrigin) -> [f64; 3]| {
            origins
                .iter()
                // + 0.0 writes -0 (an rpy of the URDF) as 0.
                .map(|o| format!("({})", list(f(o).map(|x| x + 0.0))))
                .collect::<Vec<_>>()
                .join(", ")
        };
        rows.extend([
            ("joint origins xyz [m]", per_joint(&|o| o.xyz_m)),
            ("joint origins rpy [rad]", per_joint(&|o| o.rpy_rad)),
            ("joint axes", per_joint(&|o| o.axis)),
        ]);
    } else {
        rows.extend([
            ("a [m]", list(c.links.iter().map(|l| l.a_m))),
            ("alpha [rad]", list(c.links.iter().map(|l| l.alpha_rad))),
            ("d [m]", list(c.links.iter().map(|l| l.d_m))),
        ]);
    }
    rows.extend([
        ("masses [kg]", list(c.links.iter().map(|l| l.mass_kg))),
        (
            "armature G^2 Jm [kg m^2]",
            list(
                c.links
                    .iter()
                    .map(|l| l.gear_ratio * l.gear_ratio * l.motor_inertia_kg_m2),
            ),
        ),
        (
            "viscous friction Fv [N m s/rad]",
            list(c.links.iter().map(|l| l.viscous_friction_nm_s_rad)),
        ),
        (
            "Coulomb friction Fc [N m]",
            if doc.plant.coulomb_friction {
                list(c.links.iter().map(|l| l.coulomb_friction_nm))
            } else {
                "off".into()
            },
        ),
        (
            "controller model (feedforward)",
            match &doc.controller_model.chain {
                Some(m) if m == c => {
                    "same chain as the plant (Coulomb friction not known)".to_string()
                }
                Some(m) => mismatch_text(&doc.controller_model.model, c, m),
                None => format!("{} (its own model)", doc.controller_model.model),
            },
        ),
    ]);
}

/// The parameters where the controller's model differs from the plant, leaf by leaf of
/// their JSON form (`path: plant X, model Y (+Z %)`); Coulomb friction, which the model never
/// carries, is left out.
pub fn model_mismatch(plant: &serde_json::Value, model: &serde_json::Value) -> Vec<String> {
    fn walk(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
        use serde_json::Value;
        if path.contains("coulomb") {
            return;
        }
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                for (k, va) in x.iter().filter(|(k, _)| !k.contains("coulomb")) {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    match y.get(k) {
                        Some(vb) => walk(&p, va, vb, out),
                        None => out.push(format!("{p}: plant {}, model has none", json_words(va))),
                    }
                }
            }
            (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
                for (i, (va, vb)) in x.iter().zip(y).enumerate() {
                    walk(&format!("{path}[{i}]"), va, vb, out);
                }
            }
            (Value::Number(x), Value::Number(y)) => {
                let (x, y) = (
                    x.as_f64().unwrap_or(f64::NAN),
                    y.as_f64().unwrap_or(f64::NAN),
                );
                if x != y {
                    let rel = if x != 0.0 {
                        let r = 100.0 * (y - x) / x.abs();
                        let sign = if r > 0.0 { "+" } else { "" };
                        format!(" ({sign}{} %)", sfc::numfmt::significant(r, 3))
                    } else {
                        String::new()
                    };
                    out.push(format!("{path}: plant {}, model {}{rel}", f(x), f(y)));
                }
            }
            _ if a != b => out.push(format!(
                "{path}: plant {}, model {}",
                json_words(a),
                json_words(b)
            )),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk("", plant, model, &mut out);
    out
}

/// The "controller model" row of a model that is not the plant's: the parameters that
/// differ, or that only the Coulomb friction does.
fn mismatch_text<T: serde::Serialize>(model: &str, plant: &T, ctrl: &T) -> String {
    let to = |x: &T| serde_json::to_value(x).unwrap_or(serde_json::Value::Null);
    let diffs = model_mismatch(&to(plant), &to(ctrl));
    if diffs.is_empty() {
        format!("{model}: the plant's parameters (Coulomb friction not known to the model)")
    } else {
        format!(
            "{model} DIFFERENT from the plant in {} parameter(s): {}",
            diffs.len(),
            diffs.join("; ")
        )
    }
}

fn kv(rows: &[(&str, String)]) -> Table {
    Table {
        header: vec!["quantity".into(), "value".into()],
        rows: rows
            .iter()
            .map(|(k, v)| vec![Cell::text(*k), Cell::text(v.clone())])
            .collect(),
        ..Table::default()
    }
}

/// The whole report page: title (default `sfc-tune report: SCENARIO`), then the sections
/// below in order, then a note naming `version` (of the generating program). Returns the
/// HTML and whether every controller is valid, simulated and passed its property checks.
pub fn report_html<const N: usize>(
    sc: &LoadedScenario,
    entries: &[ReportEntry<N>],
    histories: &[(String, Vec<crate::ConvergencePoint>)],
    fronts: &[FrontSection],
    title: Option<&str>,
    version: &str,
) -> (String, bool) {
    let title = title
        .map(str::to_string)
        .unwrap_or_else(|| format!("sfc-tune report: {}", sc.display_name()));
    let mut page = Page::new(title);
    scenario_section(&mut page, sc);
    controllers_section(&mut page, entries);
    let doc = &sc.doc;
    let ss = doc.simulation.steady_state_start_s;
    metrics_section(
        &mut page,
        entries,
        doc.simulation.duration_s,
        ss,
        &doc.torque_limits_nm,
    );
    tracking_section(&mut page, entries, &doc.torque_limits_nm, ss);
    sfc_section(&mut page, entries);
    provenance_section(&mut page, entries, sc);
    tuning_section(&mut page, histories);
    fronts_section(&mut page, fronts);
    let all_ok = checks_section(&mut page, entries);
    certificate_section(&mut page, entries, sc);
    page.note(&format!("Generated by sfc-tune {version} from the documents listed above; the same inputs give the same bytes."));
    (page.html(), all_ok)
}

/// Section "Scenario": source and digest, the plant's parameters, limits, trajectory,
/// initial state, integration and controller mode.
pub fn scenario_section(page: &mut Page, sc: &LoadedScenario) {
    let doc = &sc.doc;
    page.section("scenario", "Scenario");
    if let Some(d) = &doc.description {
        page.paragraph(d);
    }
    let sim = &doc.simulation;
    // Labels built at run time, declared before the rows that borrow them.
    let (shape, moves): (&str, Vec<String>) = match &doc.trajectory {
        TrajectoryDoc::Quintic { joints } => (
            "(quintic)",
            joints
                .iter()
                .map(|j| {
                    format!(
                        "q0 {} rad, qf {} rad, t0 {} s, tf {} s",
                        f(j.q0_rad),
                        f(j.qf_rad),
                        f(j.t0_s),
                        f(j.tf_s)
                    )
                })
                .collect(),
        ),
        TrajectoryDoc::ExpSine { joints } => (
            "(111)-(112)",
            joints
                .iter()
                .map(|j| {
                    format!(
                        "a {} rad, b {} rad, c {} rad, d {} 1/s^3, w {} rad/s",
                        f(j.a_rad),
                        f(j.b_rad),
                        f(j.c_rad),
                        f(j.d_per_s3),
                        f(j.w_rad_s)
                    )
                })
                .collect(),
        ),
    };
    let move_labels: Vec<String> = (1..=moves.len())
        .map(|j| format!("trajectory joint {j} {shape}"))
        .collect();
    let mut rows = vec![
        ("source", format!("{} (sha256 {})", sc.source, sc.digest)),
        ("plant model", doc.plant.model.clone()),
    ];
    match (doc.plant.params.as_ref(), doc.plant.chain.as_ref()) {
        (Some(p), _) => two_link_rows(doc, p, &mut rows),
        (None, Some(c)) => chain_rows(doc, c, &mut rows),
        (None, None) => {}
    }
    rows.push((
        "torque limits [N m]",
        list(doc.torque_limits_nm.iter().copied()),
    ));
    rows.extend(move_labels.iter().map(String::as_str).zip(moves));
    rows.push((
        "initial state q(0) [rad], q'(0) [rad/s]",
        format!(
            "({}), ({})",
            list(doc.initial_state.q_rad.iter().copied()),
            list(doc.initial_state.qd_rad_s.iter().copied())
        ),
    ));
    rows.push((
        "duration T, step h [s]",
        format!("{}, {}", f(sim.duration_s), f(sim.step_s)),
    ));
    rows.push((
        "integrator",
        match sim.integrator {
            IntegratorDoc::Dp5 {} => "fixed-step Dormand-Prince 5 (ode5)".into(),
            IntegratorDoc::Rk4 {} => "fixed-step RK4".into(),
            IntegratorDoc::Dp45 {
                rtol,
                atol,
                h_min_s,
                ..
            } => {
                format!("adaptive Dormand-Prince 4(5), rtol {rtol}, atol {atol}, h_min {h_min_s} s")
            }
        },
    ));
    rows.push((
        "controller mode",
        match sim.controller_mode {
            ModeDoc::Continuous {} => "continuous (law evaluated at every stage)".into(),
            ModeDoc::Sampled { period_s } => {
                format!("sampled, period {period_s} s, zero-order hold")
            }
        },
    ));
    rows.push(("steady state from [s]", f(sim.steady_state_start_s)));
    page.table(&kv(&rows));
}

/// Section "Controllers": per controller its file, kind and gains or SFC definition.
pub fn controllers_section<const N: usize>(page: &mut Page, entries: &[ReportEntry<N>]) {
    page.section("controllers", "Controllers");
    for e in entries {
        page.subheading(&e.name);
        let mut rows = vec![
            ("file", e.source.clone()),
            ("kind", e.doc.kind().to_string()),
        ];
        if let Some(d) = &e.doc.description {
            rows.push(("description", d.clone()));
        }
        page.table(&kv(&rows));
        match &e.doc.body {
            ControllerBody::PdFf { kp, kv: gains } => {
                page.table(&Table {
                    caption: "PD + feedforward (11)".into(),
                    header: vec![
                        "joint".into(),
                        "Kp [N m/rad]".into(),
                        "Kv [N m s/rad]".into(),
                    ],
                    rows: kp
                        .iter()
                        .zip(gains)
                        .enumerate()
                        .map(|(i, (p, v))| {
                            vec![
                                Cell::text(format!("{}", i + 1)),
                                Cell::num(f(*p)),
                                Cell::num(f(*v)),
                            ]
                        })
                        .collect(),
                    ..Table::default()
                });
            }
            ControllerBody::SfcFf(specs) => {
                page.table(&Table {
                    caption: "SFC + feedforward (16), docs/sfc.md §4".into(),
                    header: vec![
                        "joint".into(),
                        "family / inference".into(),
                        "q~ supports [deg]".into(),
                        "q~' supports [deg/s]".into(),
                        "singletons [N m]".into(),
                        "rules (rows q~' sets, columns q~ sets)".into(),
                    ],
                    rows: specs
                        .iter()
                        .enumerate()
                        .map(|(i, s)| {
                            vec![
                                Cell::text(format!("{}", i + 1)),
                                Cell::text(format!(
                                    "{} / {}",
                                    s.family.words(),
                                    if s.inference == sfc::Inference::Product {
                                        "product"
                                    } else {
                                        "minimum"
                                    }
                                )),
                                Cell::text(list(s.x1_supports.iter().copied())),
                                Cell::text(list(s.x2_supports.iter().copied())),
                                Cell::text(list(s.singletons.iter().copied())),
                                Cell::text(
                                    s.rules
                                        .iter()
                                        .map(|r| format!("{r:?}"))
                                        .collect::<Vec<_>>()
                                        .join(" "),
                                ),
                            ]
                        })
                        .collect(),
                    ..Table::default()
                });
            }
        }
    }
}

/// Section "Metrics (docs/simulation.md §7)": one row per quantity and joint, one column per controller,
/// the best RMS value of a row marked; `duration` and `ss` (steady-state start) in s.
pub fn metrics_section<const N: usize>(
    page: &mut Page,
    entries: &[ReportEntry<N>],
    duration: f64,
    ss: f64,
    limits: &[f64],
) {
    page.section("metrics", "Metrics (docs/simulation.md §7)");
    let completed = runs(entries).len();
    let mut header = vec!["quantity".to_string()];
    header.extend(entries.iter().map(|e| e.name.clone()));
    let mut rows = Vec::new();
    let inc = sfc_docs::has_increments(
        runs(entries)
            .into_iter()
            .flat_map(|(_, o)| o.metrics.joints.iter()),
    );
    for metric in sfc_docs::metric_rows(&f(duration), &f(ss), inc) {
        rows.push(vec![Cell::text(metric.title.clone())
            .class("group")
            .span(entries.len() + 1)]);
        for j in 0..N {
            let vals: Vec<Option<f64>> = entries
                .iter()
                .map(|e| match &e.run {
                    Some(Ok(o)) => o.metrics.joints.get(j).and_then(metric.get),
                    _ => None,
                })
                .collect();
            let best = vals.iter().flatten().copied().fold(f64::INFINITY, f64::min);
            let mut row = vec![Cell::text(format!("{}{}", metric.sym, j + 1))];
            let limit = limits.get(j).copied().unwrap_or(f64::INFINITY);
            for (e, v) in entries.iter().zip(&vals) {
                row.push(match (&e.run, v) {
                    (Some(Ok(o)), Some(x)) => {
                        let c = Cell::num(metric.cell(&o.metrics.joints[j], limit));
                        if metric.rms && *x == best && completed > 1 {
                            c.class("best")
                        } else {
                            c
                        }
                    }
                    (Some(Ok(o)), None) => Cell::num(metric.cell(&o.metrics.joints[j], limit)),
                    (Some(Err(_)), _) => Cell::num("diverged").class("bad"),
                    (None, _) => Cell::num("invalid").class("bad"),
                });
            }
            rows.push(row);
        }
    }
    page.table(&Table {
        caption: "Metrics per joint; best RMS value of each row in bold".into(),
        class: "metrics",
        header,
        rows,
    });
    for e in entries {
        if let Some(Ok(o)) = &e.run {
            for (j, m) in o.metrics.joints.iter().enumerate() {
                for note in sfc_docs::metric_notes(&format!("q~{} of {}", j + 1, e.name), m) {
                    page.note(&format!("Note: {note}."));
                }
            }
        }
    }
    page.note(
        "Transient figures (docs/simulation.md §7) are relative to the initial error e0 = \
         qd(0) - q(0): overshoot past zero in % of |e0|, rise time to the first zero of the \
         error, settling time into the band 2 % of |e0|; \"never\" means not reached within the \
         run, \"undefined\" that e0 = 0 (no transient).",
    );
}

/// The completed runs of `entries`, by name.
fn runs<const N: usize>(entries: &[ReportEntry<N>]) -> Vec<(&str, &SimOutput<N>)> {
    entries
        .iter()
        .filter_map(|e| match &e.run {
            Some(Ok(o)) => Some((e.name.as_str(), o)),
            _ => None,
        })
        .collect()
}

/// Section "Tracking, error and torque": the figures of every completed run, with the
/// actuator limits `torque_limits` (N m) and the steady-state start `ss` (s).
pub fn tracking_section<const N: usize>(
    page: &mut Page,
    entries: &[ReportEntry<N>],
    torque_limits: &[f64],
    ss: f64,
) {
    let runs = runs(entries);
    page.section(
        "tracking",
        "Tracking, error and torque (paper Figures 13-24 style)",
    );
    if runs.is_empty() {
        page.paragraph("No controller produced a simulation.");
    } else {
        let logs: Vec<(&str, &SimLog<N>)> = runs.iter().map(|(n, o)| (*n, &o.log)).collect();
        for (name, svg) in crate::tracking_figures(&logs, torque_limits, ss) {
            let caption = match name.split_once('-').map(|(_, r)| r) {
                Some("position.svg") => "desired and actual joint position",
                Some("error.svg") => "position error; lower panel zoomed on the steady state",
                Some("torque.svg") => "applied (saturated) torque with the actuator limits",
                _ => "",
            };
            page.figure(
                &svg,
                &format!("{}: {caption}", name.trim_end_matches(".svg")),
            );
        }
    }
}

/// Section "Fuzzy sets and control surfaces" of every analysed map (none: no section).
pub fn sfc_section<const N: usize>(page: &mut Page, entries: &[ReportEntry<N>]) {
    if entries.iter().all(|e| e.maps.is_empty()) {
        return;
    }
    page.section("sfc", "Fuzzy sets and control surfaces");
    for e in entries.iter().filter(|e| !e.maps.is_empty()) {
        page.subheading(&e.name);
        for m in &e.maps {
            for (name, svg) in crate::sfc_figures(&m.sfc, m.joint) {
                page.figure(
                    &svg,
                    &format!("{}: {}", e.name, name.trim_end_matches(".svg")),
                );
            }
        }
    }
}

/// Section "Tuning convergence": one figure per GA history (file name, points).
pub fn tuning_section(page: &mut Page, histories: &[(String, Vec<crate::ConvergencePoint>)]) {
    if !histories.is_empty() {
        page.section("tuning", "Tuning convergence");
        for (source, points) in histories {
            let name = std::path::Path::new(source)
                .file_name()
                .map_or(source.clone(), |n| n.to_string_lossy().into_owned());
            let svg = crate::convergence_svg(points, &format!("GA convergence: {name}"));
            page.figure(
                &svg,
                &format!(
                    "{source}: best, median and mean cost per generation ({} generations)",
                    points.len()
                ),
            );
        }
    }
}

/// A Pareto front of `tune --objectives` (its CSV) and where the report's designs sit on
/// it (docs/tuning.md §8.17).
#[derive(Clone, Debug, PartialEq)]
pub struct FrontSection {
    /// Where the front was read from.
    pub source: String,
    /// The objective names, in the front's order (all minimised).
    pub names: Vec<String>,
    /// The members: file (as the CSV names it) and objective values.
    pub members: Vec<(String, Vec<f64>)>,
    /// The knee member, if the CSV marks one.
    pub knee: Option<usize>,
    /// The report's designs with their objective values on the report's scenario and cost
    /// (designs whose simulation failed are left out).
    pub designs: Vec<crate::MarkedDesign>,
    /// Where each design sits against the members (index-aligned with `designs`): on the
    /// front, dominated by a member, or not dominated.
    pub positions: Vec<String>,
}

/// Section "Pareto fronts": per front, the scatter and parallel-coordinate figure with the
/// report's designs marked, and a table of their objective values and positions.
pub fn fronts_section(page: &mut Page, fronts: &[FrontSection]) {
    if fronts.is_empty() {
        return;
    }
    page.section("fronts", "Pareto fronts");
    for f in fronts {
        page.subheading(&f.source);
        let names: Vec<&str> = f.names.iter().map(String::as_str).collect();
        let rows: Vec<Vec<f64>> = f.members.iter().map(|(_, v)| v.clone()).collect();
        let svg = crate::pareto_svg(&names, &rows, f.knee, &f.designs, &f.source);
        page.figure(
            &svg,
            &format!(
                "{}: {} members{}; the report's designs marked",
                f.source,
                f.members.len(),
                f.knee
                    .map(|k| format!(", knee {}", f.members[k].0))
                    .unwrap_or_default()
            ),
        );
        let mut header = vec!["design".to_string()];
        header.extend(f.names.iter().cloned());
        header.push("position".into());
        let rows = f
            .designs
            .iter()
            .zip(&f.positions)
            .map(|(d, p)| {
                let mut r = vec![Cell::text(d.name.clone())];
                r.extend(
                    d.objectives
                        .iter()
                        .map(|v| Cell::text(general_trimmed(*v, 6))),
                );
                r.push(Cell::text(p.clone()));
                r
            })
            .collect();
        page.table(&Table {
            caption:
                "The report's designs on this front's objectives (scenario and cost of the report)"
                    .into(),
            header,
            rows,
            ..Table::default()
        });
    }
}

/// Section "Checks": validity and simulation of every controller, then per analysed map
/// its properties, constants and inert parameters. Returns whether everything passed.
pub fn checks_section<const N: usize>(page: &mut Page, entries: &[ReportEntry<N>]) -> bool {
    let mut all_ok = true;
    page.section("checks", "Checks");
    let mut rows = Vec::new();
    for e in entries {
        let (valid, detail) = if e.problems.is_empty() {
            (
                Cell::text("valid").class("good"),
                if e.doc.kind() == "sfc_ff" {
                    "every sectorial condition of docs/sfc.md §4 holds".to_string()
                } else {
                    "positive gains".to_string()
                },
            )
        } else {
            all_ok = false;
            (Cell::text("invalid").class("bad"), e.problems.join("; "))
        };
        let sim = match &e.run {
            Some(Ok(_)) => Cell::text("completed").class("good"),
            Some(Err(m)) => {
                all_ok = false;
                Cell::text(format!("failed: {m}")).class("bad")
            }
            None => Cell::text("not run (invalid)"),
        };
        let theorem = match &e.certificate {
            Some(Ok(c)) if c.theorem.certified => Cell::text("certified").class("good"),
            Some(Ok(_)) => Cell::text("NOT certified").class("bad"),
            Some(Err(_)) => Cell::text("not computed").class("bad"),
            None if e.doc.kind() == "pd_ff" => Cell::text("not applicable (PD+ff)"),
            None => Cell::text("not computed (invalid)"),
        };
        rows.push(vec![
            Cell::text(e.name.clone()),
            valid,
            Cell::text(detail),
            sim,
            theorem,
        ]);
    }
    page.table(&Table {
        caption: "Validity and simulation".into(),
        class: "checks",
        header: vec![
            "controller".into(),
            "definition".into(),
            "details".into(),
            "simulation".into(),
            "Theorem 1 (see below)".into(),
        ],
        rows,
    });
    for e in entries {
        for m in &e.maps {
            all_ok &= map_tables(page, &e.name, m);
        }
    }
    all_ok
}

/// The property, constant and inert-parameter tables of the map `m` of controller `name`;
/// whether every property check passed.
fn map_tables(page: &mut Page, name: &str, m: &MapAnalysis) -> bool {
    page.subheading(&format!("{name}, joint {}: analysis of the map", m.joint));
    let mut all_ok = true;
    let mut rows = Vec::new();
    for c in &m.properties {
        if !c.passed {
            all_ok = false;
        }
        rows.push(vec![
            Cell::text(format!("{:?}", c.property)),
            Cell::text(c.clause),
            if c.passed {
                Cell::text("holds").class("good")
            } else {
                Cell::text("VIOLATED").class("bad")
            },
            Cell::num(format!("{:.3e}", c.worst)),
            Cell::text(c.worst_is),
            Cell::num(format!("({}, {})", f(c.at[0]), f(c.at[1]))),
            Cell::num(c.points.to_string()),
        ]);
    }
    let region = m.properties.first().map_or([0.0; 2], |c| c.region);
    page.table(&Table {
        caption: format!(
            "Properties of docs/sfc.md §4, checked numerically on a dense grid over |q~| <= {} \
             deg, |q~'| <= {} deg/s (1.5 x the outer supports), points near 0 and every support, \
             and far points out to 1e300; a worst value that also occurs in that region is placed there",
            f(region[0]),
            f(region[1])
        ),
        header: [
            "property",
            "clause",
            "result",
            "worst",
            "worst is",
            "at (deg, deg/s)",
            "points",
        ]
        .map(String::from)
        .to_vec(),
        rows,
        ..Table::default()
    });
    let (k, g) = (&m.constants, &m.local_gains);
    let crow = |name: &str, c: &Constant| {
        vec![
            Cell::text(name),
            Cell::num(f(c.value)),
            Cell::text(c.unit),
            Cell::text(format!("{}, {}", c.bound.words(), c.method.words())),
        ]
    };
    let mut rows = vec![
        crow("alpha (Lemma 3)", &k.alpha),
        crow("beta (Lemma 2)", &k.beta),
        crow("zeta (P3, (22))", &k.zeta),
        crow("rho (P3, (21))", &k.rho),
        crow("delta (P5)", &k.delta),
    ];
    rows.push(vec![
        Cell::text("local Kp at the origin"),
        Cell::num(f(g.kp)),
        Cell::text("N m/rad"),
        Cell::text("slope of phi along q~"),
    ]);
    rows.push(vec![
        Cell::text("local Kv at the origin"),
        Cell::num(f(g.kv)),
        Cell::text("N m s/rad"),
        Cell::text("slope of phi along q~'"),
    ]);
    page.table(&Table {
        caption: "Constants for the stability analysis (SI units, docs/stability.md §5)".into(),
        header: ["constant", "value", "unit", "kind"]
            .map(String::from)
            .to_vec(),
        rows,
        ..Table::default()
    });
    let inert = &m.inert;
    if inert.is_empty() {
        page.note("No inert parameter: every support and singleton changes phi.");
    } else {
        page.table(&Table {
            caption: "Inert parameters (moving them does not change phi)".into(),
            header: [
                "parameter",
                "field",
                "value",
                "reason",
                "max |phi change| when moved [N m]",
            ]
            .map(String::from)
            .to_vec(),
            rows: inert
                .iter()
                .map(|p| {
                    vec![
                        Cell::text(p.name.clone()),
                        Cell::text(format!("{}[{}]", sfc_docs::doc_field(p.field), p.index)),
                        Cell::num(f(p.value)),
                        Cell::text(p.reason.clone()),
                        Cell::num(format!("{:.1e}", p.max_phi_change_when_moved)),
                    ]
                })
                .collect(),
            ..Table::default()
        });
    }
    all_ok
}

/// The unit of the two sides of a Theorem 1 condition.
fn condition_unit(condition: &str) -> &'static str {
    match condition {
        "(70)" => "N m",
        "(71)" => "N m s/rad",
        _ => "",
    }
}

/// Section "Stability certificate (Theorem 1)": per SFC+ff design the verdict in words,
/// each condition (70)-(72) with what is available, what it needs and the margin, the robot
/// constants of the nominal arm (estimates) and the sensitivity bound (110).
pub fn certificate_section<const N: usize>(
    page: &mut Page,
    entries: &[ReportEntry<N>],
    sc: &LoadedScenario,
) {
    if entries.iter().all(|e| e.certificate.is_none()) {
        return;
    }
    page.section("certificate", "Stability certificate (Theorem 1)");
    page.paragraph(&format!(
        "Theorem 1 (docs/stability.md §5) proves global uniform asymptotic stability of the \
         SFC+ff loop when the inequalities (70)-(72) hold for the nominal arm of the scenario \
         ({}); Coulomb friction and the rig are disturbances outside the theorem. The robot \
         constants are estimates found by sampling and local search, not proven bounds.",
        sc.display_name()
    ));
    for e in entries {
        let Some(cert) = &e.certificate else { continue };
        page.subheading(&format!("{}: Theorem 1", e.name));
        let c = match cert {
            Ok(c) => c,
            Err(m) => {
                page.verdict(
                    &format!("Not certified: the certificate could not be computed: {m}"),
                    false,
                );
                continue;
            }
        };
        let th = &c.theorem;
        if th.certified {
            page.verdict(
                "CERTIFIED: the conditions (70)-(72) of Theorem 1 hold (with the estimated \
                 robot constants below)",
                true,
            );
        } else {
            let failing: Vec<String> = th
                .conditions
                .iter()
                .filter(|m| !m.holds)
                .map(|m| match (m.rhs, m.margin) {
                    (Some(r), Some(g)) => format!(
                        "{} fails by {} {} ({} = {}, it needs more than {})",
                        m.condition,
                        f(-g),
                        condition_unit(&m.condition),
                        m.quantity,
                        f(m.lhs),
                        f(r)
                    ),
                    _ => format!(
                        "{} cannot hold ({} = {})",
                        m.condition,
                        m.quantity,
                        f(m.lhs)
                    ),
                })
                .collect();
            page.verdict(
                &format!(
                    "NOT certified: the conditions of Theorem 1 are not met for this arm and \
                     design: {}",
                    failing.join("; ")
                ),
                false,
            );
        }
        let rows = th
            .conditions
            .iter()
            .map(|m| {
                vec![
                    Cell::text(m.condition.clone()),
                    Cell::text(m.quantity.clone()),
                    Cell::num(f(m.lhs)),
                    Cell::num(m.rhs.map_or("unbounded".to_string(), f)),
                    Cell::num(m.margin.map_or("n/a".to_string(), f)),
                    Cell::text(condition_unit(&m.condition)),
                    if m.holds {
                        Cell::text("holds").class("good")
                    } else {
                        Cell::text("FAILS").class("bad")
                    },
                ]
            })
            .collect();
        page.table(&Table {
            caption: format!(
                "Conditions at gamma = {} (gamma chosen in (0, {}) to maximise the worse \
                 relative margin)",
                th.gamma.map_or("none".to_string(), f),
                f(th.gamma_max)
            ),
            header: [
                "condition",
                "quantity",
                "available",
                "needed (more than)",
                "margin",
                "unit",
                "result",
            ]
            .map(String::from)
            .to_vec(),
            rows,
            ..Table::default()
        });
        for why in &th.failures {
            page.paragraph(&format!("Premise not met: {why}"));
        }
        let rc = &c.robot;
        let est = |name: &str, unit: &str, e: &stability::Estimate| {
            vec![
                Cell::text(name),
                Cell::num(f(e.value)),
                Cell::text(unit),
                Cell::text(format!(
                    "ESTIMATE: {} found over {} samples and {} refinement evaluations",
                    match e.extremum {
                        stability::Extremum::Max => "largest value",
                        stability::Extremum::Min => "smallest value",
                    },
                    e.samples,
                    e.refine_evaluations
                )),
            ]
        };
        let exact = |name: &str, unit: &str, v: f64, how: &str| {
            vec![
                Cell::text(name),
                Cell::num(f(v)),
                Cell::text(unit),
                Cell::text(how),
            ]
        };
        page.table(&Table {
            caption: format!(
                "Robot constants of the nominal arm: ESTIMATES, not proven bounds (seed {}, \
                 trajectory over [{}, {}] s)",
                c.settings.seed,
                f(rc.t_span[0]),
                f(rc.t_span[1])
            ),
            header: ["constant", "value", "unit", "how it was found"]
                .map(String::from)
                .to_vec(),
            rows: vec![
                est("lambda_min{M}", "kg m^2", &rc.lambda_min_m),
                est("lambda_max{M}", "kg m^2", &rc.lambda_max_m),
                est("k_C1 (4)", "kg m^2", &rc.k_c1),
                est("||qd'||_M", "rad/s", &rc.qd_dot_max),
                exact("k_h1 (10)", "N m s/rad", rc.k_h1, "k_C1 ||qd'||_M"),
                est("k_h2 (10)", "N m", &rc.k_h2),
                exact(
                    "lambda_min{Fv}",
                    "N m s/rad",
                    rc.lambda_min_fv,
                    "exact (diagonal)",
                ),
                exact(
                    "lambda_max{Fv}",
                    "N m s/rad",
                    rc.lambda_max_fv,
                    "exact (diagonal)",
                ),
            ],
            ..Table::default()
        });
        let s = &c.sfc;
        page.table(&Table {
            caption: "Constants of the SFCs the verdict uses (minimum or maximum over joints)"
                .into(),
            header: ["constant", "value", "unit"].map(String::from).to_vec(),
            rows: vec![
                vec![
                    Cell::text("lambda_min{A} (Lemma 3)"),
                    Cell::num(f(s.lambda_min_a)),
                    Cell::text("N m"),
                ],
                vec![
                    Cell::text("lambda_min{B} (Lemma 2)"),
                    Cell::num(f(s.lambda_min_b)),
                    Cell::text("N m"),
                ],
                vec![
                    Cell::text("lambda_max{Z} (P3)"),
                    Cell::num(f(s.lambda_max_z)),
                    Cell::text("N m s/rad"),
                ],
            ],
            ..Table::default()
        });
        match &c.sensitivity {
            None => page.note("Sensitivity bound (110): not computed."),
            Some(sv) => {
                let bound = match sv.k_sup {
                    Some(k) => format!(
                        "k_sup = {} (ultimate bound on ||[q~, q~']||, rad and rad/s)",
                        f(k)
                    ),
                    None => "k_sup: none exists".to_string(),
                };
                page.paragraph(&format!(
                    "Sensitivity (110), masses and inertias within +-{} %: k_Dh = {} N m \
                     (estimate); {bound}. {}",
                    f(100.0 * sv.fraction),
                    f(sv.k_dh.value),
                    sv.note
                ));
            }
        }
    }
}

/// A JSON value of a provenance in words: numbers with [`f`]'s digits, objects as
/// `key value, ...`, null as "none".
fn json_words(v: &serde_json::Value) -> String {
    use serde_json::Value;
    match v {
        Value::Null => "none".into(),
        Value::Bool(b) => if *b { "yes" } else { "no" }.into(),
        Value::Number(n) => n
            .as_u64()
            .map(|u| u.to_string())
            .or_else(|| n.as_i64().map(|i| i.to_string()))
            .unwrap_or_else(|| n.as_f64().map_or(n.to_string(), f)),
        Value::String(s) => s.replace('_', " "),
        Value::Array(a) => a.iter().map(json_words).collect::<Vec<_>>().join(", "),
        Value::Object(o) => o
            .iter()
            .filter(|(_, v)| !v.is_null())
            .map(|(k, v)| match v {
                Value::Object(_) => format!("{} ({})", k.replace('_', " "), json_words(v)),
                _ => format!("{} {}", k.replace('_', " "), json_words(v)),
            })
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// Section "How the designs were tuned": for every controller with a `tune` provenance,
/// what a reviewer needs to reproduce it (tool, documents and digests, cost weights, GA
/// settings, seed, budget, termination, robust variants) and its convergence figure.
pub fn provenance_section<const N: usize>(
    page: &mut Page,
    entries: &[ReportEntry<N>],
    sc: &LoadedScenario,
) {
    let tuned: Vec<(&ReportEntry<N>, &serde_json::Value)> = entries
        .iter()
        .filter_map(|e| e.doc.provenance.as_ref().map(|p| (e, p)))
        .filter(|(_, p)| p.get("command").and_then(|c| c.as_str()) == Some("tune"))
        .collect();
    if tuned.is_empty() {
        return;
    }
    page.section("provenance", "How the designs were tuned");
    for (e, p) in tuned {
        page.subheading(&format!("{}: tuning provenance", e.name));
        let get = |k: &str| p.get(k).filter(|v| !v.is_null());
        let mut rows: Vec<(String, String)> = Vec::new();
        let mut row = |k: &str, v: String| rows.push((k.to_string(), v));
        row(
            "produced by",
            format!(
                "{} {} {}",
                get("tool").map_or("?".into(), json_words),
                get("version").map_or("?".into(), json_words),
                get("command").map_or("?".into(), json_words)
            ),
        );
        if let Some(s) = get("scenario") {
            let digest = s.get("digest").and_then(|d| d.as_str()).unwrap_or("");
            let same = if digest == sc.digest {
                "the same scenario as this report's"
            } else {
                "NOT this report's scenario (digests differ): the metrics above are on another plant"
            };
            row(
                "tuned on scenario",
                format!(
                    "{} (sha256 {digest}): {same}",
                    s.get("source").and_then(|x| x.as_str()).unwrap_or("?")
                ),
            );
        }
        if let Some(t) = get("tuning") {
            row(
                "tuning document",
                format!(
                    "{} (sha256 {})",
                    t.get("source").and_then(|x| x.as_str()).unwrap_or("?"),
                    t.get("digest").and_then(|x| x.as_str()).unwrap_or("?")
                ),
            );
        }
        if let Some(info) = &e.tuning {
            row(
                "cost weights (the tuning document's cost)",
                match &info.cost {
                    Ok(c) => json_words(c),
                    Err(m) => format!("not shown: {m}"),
                },
            );
        }
        for (key, label) in [
            ("cost", "cost J of the design (nominal scenario)"),
            ("ga_best_cost", "best cost the search saw"),
            ("cost_terms", "cost terms"),
            ("ga", "search settings"),
            ("seed", "seed"),
            ("generations", "generations run"),
            ("evaluations", "evaluations (simulations)"),
            ("termination", "termination limits"),
            ("termination_reason", "stopped because"),
            ("robust", "robust tuning"),
            ("joint_only", "joint-by-joint: tuned joint"),
            ("base_seeded", "population seeded with the base"),
            (
                "initial_seeded",
                "population seeded with --initial controllers",
            ),
            ("run_digest", "run digest"),
        ] {
            if let Some(v) = get(key) {
                row(label, json_words(v));
            }
        }
        let rows: Vec<(&str, String)> = rows.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        page.table(&kv(&rows));
        if let Some(TuningInfo {
            history: Some((source, points)),
            ..
        }) = &e.tuning
        {
            let svg = crate::convergence_svg(points, &format!("GA convergence: {}", e.name));
            page.figure(
                &svg,
                &format!(
                    "{source} (found beside the controller): best, median and mean cost per \
                     generation ({} generations)",
                    points.len()
                ),
            );
        }
    }
}
