//! The metric documents: `sfc-tune/metrics@1` (`simulate --json`, one controller) and
//! `sfc-tune/comparison@1` (`compare --json`, several controllers on one scenario), and the
//! rows of docs/simulation.md §7 that the text table (`simulate`, `compare`) and the HTML report share.

use schemars::JsonSchema;
use serde::Serialize;
use sim::{JointMetrics, Metrics};

/// Format tag of [`MetricsDoc`].
pub const METRICS_FORMAT: &str = "sfc-tune/metrics@1";
/// Format tag of [`ComparisonDoc`].
pub const COMPARISON_FORMAT: &str = "sfc-tune/comparison@1";

/// `sfc-tune/metrics@1`: the docs/simulation.md §7 metrics of one controller on one scenario, written by
/// `simulate --json` in field order.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MetricsDoc {
    /// Format tag, [`METRICS_FORMAT`].
    #[schemars(extend("const" = METRICS_FORMAT))]
    pub format: &'static str,
    /// Controller name (the definition's `name`, else its kind).
    pub controller: String,
    /// Scenario name or source.
    pub scenario: String,
    /// Per-joint metrics (deg, N m, s, percent as named), joint 1 first.
    pub joints: Vec<JointMetrics>,
    /// With a rig (docs/rig.md §9.3): whether the position errors are of the `measured`
    /// positions (as the rig logs them) or the `true` ones; absent without a rig.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub positions_from: Option<sim::rig::PositionSource>,
}

impl MetricsDoc {
    /// The document of `controller` on `scenario` with the metrics `joints`.
    pub fn new(controller: String, scenario: String, joints: Vec<JointMetrics>) -> MetricsDoc {
        MetricsDoc {
            format: METRICS_FORMAT,
            controller,
            scenario,
            joints,
            positions_from: None,
        }
    }

    /// The document with the rig's position source recorded.
    pub fn with_positions(mut self, from: Option<sim::rig::PositionSource>) -> MetricsDoc {
        self.positions_from = from;
        self
    }
}

/// One controller of a [`ComparisonDoc`]: its metrics, or why its simulation failed.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ComparisonEntry {
    /// Controller name.
    pub controller: String,
    /// The definition's path as given on the command line.
    pub file: String,
    /// Per-joint metrics; `null` when the simulation failed.
    pub joints: Option<Vec<JointMetrics>>,
    /// Why the simulation failed; `null` when it completed.
    pub error: Option<String>,
}

/// `sfc-tune/comparison@1`: several controllers on one scenario, written by `compare --json`.
/// [`ComparisonDoc::to_value`] gives the JSON as written: every object's keys sorted.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ComparisonDoc {
    /// Format tag, [`COMPARISON_FORMAT`].
    #[schemars(extend("const" = COMPARISON_FORMAT))]
    pub format: &'static str,
    /// Scenario name or source.
    pub scenario: String,
    /// One entry per controller, in command-line order.
    pub controllers: Vec<ComparisonEntry>,
}

impl ComparisonDoc {
    /// The document of `controllers` on `scenario`.
    pub fn new(scenario: String, controllers: Vec<ComparisonEntry>) -> ComparisonDoc {
        ComparisonDoc {
            format: COMPARISON_FORMAT,
            scenario,
            controllers,
        }
    }

    /// The document as a JSON value with every object's keys in sorted order, the layout
    /// `compare --json` has always written.
    pub fn to_value(&self) -> serde_json::Value {
        // Serialising plain strings, numbers and options into a Value cannot fail.
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }
}

/// One quantity of docs/simulation.md §7 as the metric tables show it (text for `simulate` and `compare`,
/// HTML for `report`): a section titled `title`, one row `{sym}{joint}` per joint.
pub struct MetricRow {
    /// Section title.
    pub title: String,
    /// Row label before the joint number.
    pub sym: &'static str,
    /// The value of one joint; `None` for a time that was never reached.
    pub get: fn(&JointMetrics) -> Option<f64>,
    /// Decimals shown.
    pub decimals: usize,
    /// An RMS quantity, where lower is better (the report marks the best controller).
    pub rms: bool,
    /// How the cell reads beyond the number.
    pub kind: RowKind,
}

/// What a metric row shows, beyond the plain number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RowKind {
    /// A plain number.
    Plain,
    /// The largest |torque|: marked "at the limit" when it equals the actuator limit.
    PeakTorque,
    /// The saturated fraction in percent: a non-zero value that rounds to 0 shows "<0.01".
    Saturated,
    /// A transient time (rise, settling): `None` is "never", or "undefined" when e0 = 0.
    Transient,
}

impl MetricRow {
    /// The cell of joint metrics `m` whose actuator limit is `limit` (N m): the value with
    /// the row's decimals; "at the limit" beside a peak torque equal to the limit;
    /// "<0.01" for a saturated percentage above 0 that would print as 0.00; "never" for a
    /// time never reached and "undefined (e0 = 0)" for a transient of a joint that starts on
    /// its trajectory (docs/simulation.md §7).
    pub fn cell(&self, m: &JointMetrics, limit: f64) -> String {
        let decimals = self.decimals;
        match ((self.get)(m), self.kind) {
            (None, _) if m.initial_error_deg == 0.0 => "undefined (e0 = 0)".to_string(),
            (None, _) => "never".to_string(),
            (Some(v), RowKind::PeakTorque) if limit.is_finite() && v >= limit * (1.0 - 1e-12) => {
                format!("{v:.decimals$} (at the limit)")
            }
            (Some(v), RowKind::Saturated) if v > 0.0 && v < 0.005 => "<0.01".to_string(),
            (Some(v), _) => format!("{v:.decimals$}"),
        }
    }
}

/// Remarks on joint metrics `m` that a reader could take for an error: a settling time
/// before the rise time (the error entered the 2 % band from one side, then crossed zero).
/// `label` names the joint, e.g. "q~1 of PD+ff".
pub fn metric_notes(label: &str, m: &JointMetrics) -> Vec<String> {
    let mut notes = Vec::new();
    if let (Some(r), Some(s)) = (m.rise_time_s, m.settling_time_s) {
        if s < r {
            notes.push(format!(
                "{label}: settles (t_s {s:.4} s) before it first reaches zero (t_r {r:.4} s): \
                 the error entered the 2 % band from one side and crossed zero inside it"
            ));
        }
    }
    notes
}

/// The quantities of docs/simulation.md §7 in the order of the paper's Tables 2-7; `duration` and
/// `ss_start` (seconds) are formatted by the caller for the section titles. With `increments`
/// (runs with a rig, docs/rig.md §9.3) a last row gives the RMS torque increment between
/// controller samples.
pub fn metric_rows(duration: &str, ss_start: &str, increments: bool) -> Vec<MetricRow> {
    fn row(
        title: String,
        sym: &'static str,
        get: fn(&JointMetrics) -> Option<f64>,
        decimals: usize,
        rms: bool,
    ) -> MetricRow {
        MetricRow {
            title,
            sym,
            get,
            decimals,
            rms,
            kind: RowKind::Plain,
        }
    }
    let with = |mut r: MetricRow, kind: RowKind| {
        r.kind = kind;
        r
    };
    let rows = [
        row(
            format!("RMS position error [deg], t in [0, {duration}] s"),
            "q~",
            |m| Some(m.rms_error_deg),
            4,
            true,
        ),
        row(
            format!("RMS position error [deg], t >= {ss_start} s"),
            "q~",
            |m| Some(m.rms_error_ss_deg),
            4,
            true,
        ),
        row(
            format!("RMS torque [N m], t in [0, {duration}] s"),
            "tau",
            |m| Some(m.rms_torque),
            4,
            true,
        ),
        row(
            format!("RMS torque [N m], t >= {ss_start} s"),
            "tau",
            |m| Some(m.rms_torque_ss),
            4,
            true,
        ),
        with(
            row(
                "Max |torque| [N m]".to_string(),
                "tau",
                |m| Some(m.max_abs_torque),
                4,
                false,
            ),
            RowKind::PeakTorque,
        ),
        with(
            row(
                "Time saturated [%]".to_string(),
                "tau",
                |m| Some(100.0 * m.saturated_fraction),
                2,
                false,
            ),
            RowKind::Saturated,
        ),
        row(
            "Overshoot Mp [%]".to_string(),
            "q~",
            |m| Some(m.overshoot_pct),
            2,
            false,
        ),
        with(
            row(
                "Rise time t_r (0-100 %) [s]".to_string(),
                "q~",
                |m| m.rise_time_s,
                4,
                false,
            ),
            RowKind::Transient,
        ),
        with(
            row(
                "Settling time t_s (2 % of |e0|) [s]".to_string(),
                "q~",
                |m| m.settling_time_s,
                4,
                false,
            ),
            RowKind::Transient,
        ),
    ];
    let mut rows = Vec::from(rows);
    if increments {
        rows.push(row(
            "RMS torque increment between samples [N m]".to_string(),
            "tau",
            |m| m.rms_torque_increment_nm,
            4,
            true,
        ));
    }
    rows
}

/// Whether any of `joints` carries the rig's torque-increment figure.
pub fn has_increments<'a>(mut joints: impl Iterator<Item = &'a JointMetrics>) -> bool {
    joints.any(|j| j.rms_torque_increment_nm.is_some())
}

/// The metric rows of docs/simulation.md §7 for a set of controllers, laid out like the paper's Tables 2-7:
/// one row per quantity and joint, one column per controller (a failed run shows "diverged").
pub fn metrics_table<const N: usize>(
    names: &[String],
    metrics: &[Option<&Metrics<N>>],
    ss_start: f64,
    duration: f64,
    torque_limits: &[f64],
) -> String {
    let n_joints = metrics
        .iter()
        .flatten()
        .map(|m| m.joints.len())
        .next()
        .unwrap_or(0);
    let inc = has_increments(metrics.iter().flatten().flat_map(|m| m.joints.iter()));
    let rows = metric_rows(&duration.to_string(), &ss_start.to_string(), inc);
    let limit = |j: usize| torque_limits.get(j).copied().unwrap_or(f64::INFINITY);
    let cells: Vec<Vec<Vec<String>>> = rows
        .iter()
        .map(|row| {
            (0..n_joints)
                .map(|j| {
                    metrics
                        .iter()
                        .map(|m| match m {
                            Some(m) => row.cell(&m.joints[j], limit(j)),
                            None => "diverged".to_string(),
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let width = names
        .iter()
        .map(|n| n.chars().count())
        .chain(cells.iter().flatten().flatten().map(|c| c.chars().count()))
        .max()
        .unwrap_or(8)
        .max(10);
    let label_w = 10;
    let mut out = String::new();
    out.push_str(&format!("{:<label_w$}", ""));
    for n in names {
        out.push_str(&format!("  {n:>width$}"));
    }
    out.push('\n');
    for (row, cells) in rows.iter().zip(&cells) {
        out.push_str(&row.title);
        out.push('\n');
        for (j, cells) in cells.iter().enumerate() {
            out.push_str(&format!("{:<label_w$}", format!("  {}{}", row.sym, j + 1)));
            for cell in cells {
                out.push_str(&format!("  {cell:>width$}"));
            }
            out.push('\n');
        }
    }
    for (name, m) in names.iter().zip(metrics) {
        for (j, jm) in m.iter().flat_map(|m| m.joints.iter().enumerate()) {
            for note in metric_notes(&format!("q~{} of {name}", j + 1), jm) {
                out.push_str(&format!("note: {note}\n"));
            }
        }
    }
    out
}
