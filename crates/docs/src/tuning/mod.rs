//! The tuning document `sfc-tune/tuning@1`: cost weights, GA settings, budgets and the
//! search spaces of both controller kinds. Parsed with unknown fields rejected, validated
//! with errors that name the field; the default is embedded (`fixtures/tuning/default.json`).

use serde::{Deserialize, Serialize};
use sfc::{Family, Inference, Sfc, SfcSpec};

use crate::DocError;
use ga::{GaSettings, Termination};

pub mod cost;
pub mod objectives;
pub mod robust;

use cost::CostSpec;

/// Format tag of tuning documents.
pub const TUNING_FORMAT: &str = "sfc-tune/tuning@1";

/// Source name of the embedded default in messages and provenance.
pub const DEFAULT_TUNING_NAME: &str = "<embedded default tuning>";

/// The embedded default tuning document (same bytes as `fixtures/tuning/default.json`).
pub fn default_tuning_text() -> &'static str {
    include_str!("../../../../fixtures/tuning/default.json")
}

/// How a gene maps to a positive parameter value.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum GeneScale {
    /// gene = value, searched uniformly between the bounds.
    Linear,
    /// gene = ln(value): equal search effort per decade, for ranges spanning several
    /// orders of magnitude (gains, support widths).
    #[default]
    Log,
}

/// `[lo, hi]` bounds of one positive parameter.
pub type Range = [f64; 2];

/// The search space of one joint's SFC, as bounded positive increments: P_k = P_{k-1} + d_k
/// (P_0 = 0) and Y_k = Y_{k-1} + e_k (Y_0 = 0), so every genome gives strictly increasing,
/// positive supports and singletons (sectorial conditions 1, 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SfcJointSpace {
    /// Bounds of d_1, d_2, ... of the q~ input, deg (2m1 - 1 of them for the trapezoidal
    /// family, m1 for the triangular one).
    pub position_error_increments_deg: Vec<Range>,
    /// Bounds of the increments of the q~' input, deg/s.
    pub velocity_error_increments_deg_s: Vec<Range>,
    /// Bounds of the singleton increments e_1, ..., e_m', N m (m' = their number).
    pub singleton_increments_nm: Vec<Range>,
    /// Largest admissible output singleton Y_m', N m; must be at least the sum of the
    /// increments' upper bounds, so every genome respects it.
    pub singleton_max_nm: f64,
}

/// SFC+ff search space and budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SfcSpace {
    /// Membership family of both inputs.
    #[serde(default)]
    pub family: Family,
    /// Inference t-norm.
    #[serde(default)]
    pub inference: Inference,
    /// The rule table of every joint (docs/sfc.md §4 layout); also fixes the set counts. Default:
    /// the paper's Table 1.
    #[serde(default = "sfc::paper_rule_table")]
    pub rules: Vec<Vec<i32>>,
    /// Also search the rule table of each joint over the valid tables of the same shape.
    #[serde(default)]
    pub search_rules: bool,
    /// Gene scale of supports and singletons.
    #[serde(default)]
    pub gene_scale: GeneScale,
    /// One search space per joint.
    pub joints: Vec<SfcJointSpace>,
    /// When to stop.
    pub termination: Termination,
}

/// PD+ff gain bounds of one joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PdJointSpace {
    /// Bounds of Kp, N m/rad.
    pub kp: Range,
    /// Bounds of Kv, N m s/rad.
    pub kv: Range,
}

/// PD+ff search space and budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PdSpace {
    /// Gene scale of the gains.
    #[serde(default)]
    pub gene_scale: GeneScale,
    /// One entry per joint.
    pub joints: Vec<PdJointSpace>,
    /// When to stop.
    pub termination: Termination,
}

/// A tuning document.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TuningDoc {
    /// Always [`TUNING_FORMAT`].
    pub format: String,
    /// Short name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The cost both controller kinds are scored with.
    pub cost: CostSpec,
    /// Search settings shared by both runs: the GA's population, operators and seed, and
    /// the search strategy (`algorithm`: `"ga"` by default, or `"de"`, `"shade"`, `"cmaes"`
    /// with their own sections `de`, `shade`, `cmaes`; docs/tuning.md §8.12).
    pub ga: GaSettings,
    /// Checkpoint every this many generations (when checkpointing is on).
    #[serde(default = "default_checkpoint_every")]
    pub checkpoint_every: u64,
    /// SFC+ff search.
    pub sfc: SfcSpace,
    /// PD+ff search.
    pub pd: PdSpace,
    /// Robust tuning over plant variants (docs/rig.md §9.6); absent: the scenario alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<robust::RobustSpec>,
    /// Multi-objective tuning with NSGA-II over named cost terms (docs/tuning.md §8.17);
    /// absent: the single-objective search of `ga`. `tune --objectives a,b` gives the same
    /// without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objectives: Option<objectives::ObjectivesSpec>,
}

fn default_checkpoint_every() -> u64 {
    10
}

/// A parsed, validated tuning document with its origin and digest.
#[derive(Clone, Debug)]
pub struct LoadedTuning {
    /// The document.
    pub doc: TuningDoc,
    /// File name or [`DEFAULT_TUNING_NAME`].
    pub source: String,
    /// SHA-256 of the document's canonical JSON (keys sorted, compact), as
    /// [`crate::canonical_digest`] computes it.
    pub digest: String,
}

impl LoadedTuning {
    /// The embedded default.
    pub fn default_doc() -> LoadedTuning {
        Self::parse(default_tuning_text(), DEFAULT_TUNING_NAME)
            .expect("the embedded tuning document is valid (tested)")
    }

    /// Reads a tuning file, or the embedded default for `None`.
    pub fn load(path: Option<&std::path::Path>) -> Result<LoadedTuning, DocError> {
        match path {
            None => Ok(Self::default_doc()),
            Some(p) => {
                let name = p.display().to_string();
                let text = sfc_json::read_document(p)
                    .map_err(|e| DocError::new(&name, "", format!("cannot read file: {e}")))?;
                Self::parse(&text, &name)
            }
        }
    }

    /// Parses and validates `text`; `source` names it in errors, with the field path of
    /// every error (syntax errors and duplicate keys included).
    pub fn parse(text: &str, source: &str) -> Result<LoadedTuning, DocError> {
        // Strict: a syntax error names the field it sits in, a repeated key is refused.
        let value = sfc_json::parse(text).map_err(|e| DocError::new(source, e.field, e.message))?;
        let fmt = value.get("format").and_then(|f| f.as_str());
        if fmt != Some(TUNING_FORMAT) {
            return Err(DocError::new(
                source,
                "format",
                format!("must be \"{TUNING_FORMAT}\", got {fmt:?}"),
            ));
        }
        let doc: TuningDoc = serde_path_to_error::deserialize(&value).map_err(|e| {
            let path = e.path().to_string();
            let message = e.inner().to_string();
            DocError::new(source, sfc_json::serde_field(&path, &message), message)
        })?;
        doc.validate(source)?;
        Ok(LoadedTuning {
            digest: crate::canonical_digest(&value),
            doc,
            source: source.to_string(),
        })
    }
}

fn check_range(source: &str, field: &str, r: Range) -> Result<(), DocError> {
    if r[0].is_finite() && r[1].is_finite() && r[0] > 0.0 && r[0] < r[1] {
        Ok(())
    } else {
        Err(DocError::new(
            source,
            field,
            format!(
                "bounds must be finite with 0 < lo < hi, got [{}, {}]",
                r[0], r[1]
            ),
        ))
    }
}

fn check_termination(
    source: &str,
    field: &str,
    t: &Termination,
    population: usize,
) -> Result<(), DocError> {
    if let Err(ga::GaError::InvalidSettings { field: f, message }) = t.check(population) {
        return Err(DocError::new(source, format!("{field}.{f}"), message));
    }
    if t.target_cost.is_some_and(|c| !c.is_finite()) {
        return Err(DocError::new(
            source,
            format!("{field}.target_cost"),
            "must be finite",
        ));
    }
    if t.wall_clock_s.is_some_and(|w| !(w.is_finite() && w > 0.0)) {
        return Err(DocError::new(
            source,
            format!("{field}.wall_clock_s"),
            "must be > 0",
        ));
    }
    Ok(())
}

impl TuningDoc {
    /// Every rule not expressible in serde: ranges, lengths against the rule table, the
    /// singleton bound, the rule table's sectorial conditions, GA settings.
    pub fn validate(&self, source: &str) -> Result<(), DocError> {
        self.cost.validate(source)?;
        if let Some(r) = &self.robust {
            r.validate(source)?;
        }
        if let Some(o) = &self.objectives {
            o.validate(source, &self.cost, self.robust.is_some())?;
        }
        self.ga.validate().map_err(|e| match e {
            ga::GaError::InvalidSettings { field, message } => {
                DocError::new(source, format!("ga.{field}"), message)
            }
            other => DocError::new(source, "ga", other.to_string()),
        })?;
        for (name, present, algorithm) in [
            ("de", self.ga.de.is_some(), ga::Algorithm::De),
            ("shade", self.ga.shade.is_some(), ga::Algorithm::Shade),
            ("cmaes", self.ga.cmaes.is_some(), ga::Algorithm::Cmaes),
        ] {
            if present && self.ga.algorithm != algorithm {
                return Err(DocError::new(
                    source,
                    format!("ga.{name}"),
                    format!(
                        "holds the settings of \"{name}\" but ga.algorithm is \"{}\": set \"algorithm\": \"{name}\" or remove the section",
                        self.ga.algorithm.name()
                    ),
                ));
            }
        }
        for (name, c) in [
            ("selection", self.ga.selection.build().err()),
            ("crossover", self.ga.crossover.build().err()),
            ("mutation", self.ga.mutation.build().err()),
        ] {
            if let Some(e) = c {
                let msg = match e {
                    ga::GaError::InvalidSettings { field, message } => {
                        return Err(DocError::new(source, format!("ga.{field}"), message))
                    }
                    other => other.to_string(),
                };
                return Err(DocError::new(source, format!("ga.{name}"), msg));
            }
        }
        if self.checkpoint_every == 0 {
            return Err(DocError::new(
                source,
                "checkpoint_every",
                "must be at least 1",
            ));
        }
        let population = self.ga.population;
        check_termination(source, "sfc.termination", &self.sfc.termination, population)?;
        check_termination(source, "pd.termination", &self.pd.termination, population)?;
        let s = &self.sfc;
        let rows = s.rules.len();
        let cols = s.rules.first().map_or(0, Vec::len);
        if rows < 3 || cols < 3 || rows % 2 == 0 || cols % 2 == 0 {
            return Err(DocError::new(
                source,
                "sfc.rules",
                format!("need an odd number (>= 3) of rows and columns, got {rows} x {cols}"),
            ));
        }
        if s.joints.is_empty() {
            return Err(DocError::new(
                source,
                "sfc.joints",
                "needs one entry per joint",
            ));
        }
        if s.search_rules && s.inference != Inference::Product {
            return Err(DocError::new(
                source,
                "sfc.inference",
                "search_rules needs product inference: with minimum inference the sector \
                 conditions (21)-(22) of P3 depend on the supports and singletons, not only on \
                 the rule table, so a searched table cannot be guaranteed to pass them",
            ));
        }
        let (m1, m2) = (cols / 2, rows / 2);
        for (j, jt) in s.joints.iter().enumerate() {
            let f = |name: &str| format!("sfc.joints[{j}].{name}");
            for (name, ranges, need) in [
                (
                    "position_error_increments_deg",
                    &jt.position_error_increments_deg,
                    s.family.supports_needed(m1),
                ),
                (
                    "velocity_error_increments_deg_s",
                    &jt.velocity_error_increments_deg_s,
                    s.family.supports_needed(m2),
                ),
            ] {
                if ranges.len() != need {
                    return Err(DocError::new(
                        source,
                        f(name),
                        format!(
                            "the {} family with this rule table needs {need} increments, got {}",
                            s.family.words(),
                            ranges.len()
                        ),
                    ));
                }
                for (k, r) in ranges.iter().enumerate() {
                    check_range(source, &format!("{}[{k}]", f(name)), *r)?;
                }
            }
            let mp = jt.singleton_increments_nm.len();
            if mp == 0 {
                return Err(DocError::new(
                    source,
                    f("singleton_increments_nm"),
                    "needs at least one singleton",
                ));
            }
            if s.search_rules && mp < 2 {
                return Err(DocError::new(
                    source,
                    f("singleton_increments_nm"),
                    format!(
                        "search_rules needs at least 2 singletons, got {mp}: with one, row 0 of \
                         every table already reaches +-Y1, so no column can step up into row 1 \
                         and the sector condition (22) of P3 fails"
                    ),
                ));
            }
            for (k, r) in jt.singleton_increments_nm.iter().enumerate() {
                check_range(
                    source,
                    &format!("{}[{k}]", f("singleton_increments_nm")),
                    *r,
                )?;
            }
            let top: f64 = jt.singleton_increments_nm.iter().map(|r| r[1]).sum();
            if !(jt.singleton_max_nm.is_finite() && jt.singleton_max_nm >= top) {
                return Err(DocError::new(
                    source,
                    f("singleton_max_nm"),
                    format!(
                        "must be at least the sum of the singleton increments' upper bounds ({top}), got {}",
                        jt.singleton_max_nm
                    ),
                ));
            }
            // The table's sectorial conditions, on a spec with valid dummy values.
            let probe = SfcSpec {
                family: s.family,
                inference: s.inference,
                x1_supports: (1..=s.family.supports_needed(m1))
                    .map(|k| k as f64)
                    .collect(),
                x2_supports: (1..=s.family.supports_needed(m2))
                    .map(|k| k as f64)
                    .collect(),
                singletons: (1..=mp).map(|k| k as f64).collect(),
                rules: s.rules.clone(),
            };
            if let Err(e) = Sfc::new(probe) {
                return Err(DocError::new(
                    source,
                    "sfc.rules",
                    format!("joint {}, {e}", j + 1),
                ));
            }
        }
        if self.pd.joints.is_empty() {
            return Err(DocError::new(
                source,
                "pd.joints",
                "needs one entry per joint",
            ));
        }
        for (j, jt) in self.pd.joints.iter().enumerate() {
            check_range(source, &format!("pd.joints[{j}].kp"), jt.kp)?;
            check_range(source, &format!("pd.joints[{j}].kv"), jt.kv)?;
        }
        Ok(())
    }
}

/// The JSON Schema (draft 2020-12) of tuning documents, generated from [`TuningDoc`].
pub fn tuning_schema() -> serde_json::Value {
    crate::schema::titled_document::<TuningDoc>(
        "sfc-tune tuning document (sfc-tune/tuning@1)",
        TUNING_FORMAT,
    )
}
