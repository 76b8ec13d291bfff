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
                Some(c) => format!(
                    "{} with its own parameters (m1 {} kg, m2 {} kg, lc2 {} m, Fv {})",
                    doc.controller_model.model,
                    f(c.m1_kg),
                    f(c.m2_kg),
                    f(c.lc2_m),
                    list(c.viscous_friction_nm_s_rad)
                ),
            }
        }),
    ]);
}

/// The scenario rows of a serial_chain plant.
fn chain_rows(doc: &ScenarioDoc, c: &ChainDoc, rows: &mut Vec<(&str, String)>) {
    rows.extend([
        (
            "links, convention",
            format!("{}, {:?}", c.links.len(), c.convention),
        ),
        ("gravity [m/s^2]", list(c.gravity_m_s2)),
        ("a [m]", list(c.links.iter().map(|l| l.a_m))),
        ("alpha [rad]", list(c.links.iter().map(|l| l.alpha_rad))),
        ("d [m]", list(c.links.iter().map(|l| l.d_m))),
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
                _ => format!("{} with its own parameters", doc.controller_model.model),
            },
        ),
    ]);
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
    metrics_section(&mut page, entries, doc.simulation.duration_s, ss);
    tracking_section(&mut page, entries, &doc.torque_limits_nm, ss);
    sfc_section(&mut page, entries);
    tuning_section(&mut page, histories);
    let all_ok = checks_section(&mut page, entries);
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
            "{:?}, {:?}",
            doc.initial_state.q_rad, doc.initial_state.qd_rad_s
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
            for (e, v) in entries.iter().zip(&vals) {
                row.push(match (&e.run, v) {
                    (Some(Ok(_)), Some(x)) => {
                        let c = Cell::num(metric.cell(Some(*x)));
                        if metric.rms && *x == best && completed > 1 {
                            c.class("best")
                        } else {
                            c
                        }
                    }
                    (Some(Ok(_)), None) => Cell::num(metric.cell(None)),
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
        rows.push(vec![
            Cell::text(e.name.clone()),
            valid,
            Cell::text(detail),
            sim,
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
    page.table(&Table {
        caption: "Properties of docs/sfc.md §4, checked numerically".into(),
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
            Cell::text(format!("{:?}, {:?}", c.bound, c.method)),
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
