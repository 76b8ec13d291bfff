//! The controller definition document `sfc-tune/controller@1`: an SFC+ff (one SFC per joint,
//! docs/sfc.md §4 and (16)) or a PD+ff (gains per joint, (11)), with optional provenance.

use crate::parse::{parse_object, parse_typed, positive, read_file};
use crate::DocError;
use robot::Vector;
use serde::{Deserialize, Serialize};
use sfc::{Family, Inference, Sfc, SfcSpec};
use sim::{Controller, PdFf, SfcFf};
use std::path::Path;

/// Format tag of controller definitions.
pub const CONTROLLER_FORMAT: &str = "sfc-tune/controller@1";

/// A validated controller definition.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerDoc {
    /// Short human-readable name (used as the column title in `compare`).
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// The law and its parameters.
    pub body: ControllerBody,
    /// Where the controller came from (tool version, seed, cost, ...); free-form JSON object.
    pub provenance: Option<serde_json::Value>,
}

/// The control law of a controller definition.
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerBody {
    /// SFC + feedforward (16): one validated SFC description per joint.
    SfcFf(Vec<SfcSpec>),
    /// PD + feedforward (11): `kp` in N m/rad and `kv` in N m s/rad per joint.
    PdFf {
        /// Proportional gains, N m/rad.
        kp: Vec<f64>,
        /// Derivative gains, N m s/rad.
        kv: Vec<f64>,
    },
}

/// A constructed controller of either kind, ready for `sim::SimPlan`.
pub enum AnyController<const N: usize> {
    /// SFC + feedforward.
    Sfc(SfcFf<N>),
    /// PD + feedforward.
    Pd(PdFf<N>),
}

impl<const N: usize> Controller<N> for AnyController<N> {
    #[inline]
    fn feedback(&self, e: &Vector<N>, ed: &Vector<N>) -> Vector<N> {
        match self {
            AnyController::Sfc(c) => c.feedback(e, ed),
            AnyController::Pd(c) => c.feedback(e, ed),
        }
    }
}

// ---- raw (on-disk) shapes ------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHeader {
    #[allow(dead_code)]
    format: String,
    #[allow(dead_code)]
    kind: String,
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    provenance: Option<serde_json::Value>,
    #[allow(dead_code)]
    joints: serde_json::Value,
}

/// A whole document as written on disk with joints of type `J` (the header was read as
/// [`RawHeader`]).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDoc<J> {
    #[serde(rename = "format")]
    _format: String,
    #[serde(rename = "kind")]
    _kind: String,
    #[serde(rename = "name", default)]
    _name: Option<String>,
    #[serde(rename = "description", default)]
    _description: Option<String>,
    #[serde(rename = "provenance", default)]
    _provenance: Option<serde_json::Value>,
    joints: Vec<J>,
}

/// One joint of an `sfc_ff` document, as written on disk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SfcJointDoc {
    #[serde(default = "default_family")]
    family: Family,
    #[serde(default = "default_inference")]
    inference: Inference,
    position_error_supports_deg: Vec<f64>,
    velocity_error_supports_deg_s: Vec<f64>,
    output_singletons_nm: Vec<f64>,
    rules: Vec<Vec<i32>>,
}

fn default_family() -> Family {
    Family::Trapezoidal
}
fn default_inference() -> Inference {
    Inference::Product
}

/// One joint of a `pd_ff` document, as written on disk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PdJointDoc {
    kp: f64,
    kv: f64,
}

#[derive(Serialize)]
struct OutDoc<'a, J: Serialize> {
    format: &'static str,
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    name: &'a Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    description: &'a Option<String>,
    joints: Vec<J>,
    #[serde(skip_serializing_if = "Option::is_none")]
    provenance: &'a Option<serde_json::Value>,
}

/// Maps a field of `sfc::SfcSpec` to the name it has in the document.
fn doc_field(sfc_field: &str) -> &str {
    match sfc_field {
        "x1_supports" => "position_error_supports_deg",
        "x2_supports" => "velocity_error_supports_deg_s",
        "singletons" => "output_singletons_nm",
        other => other,
    }
}

impl ControllerDoc {
    /// Parses and validates a controller definition. `source` names the document in errors.
    /// Every SFC is checked against all sectorial conditions (docs/sfc.md §4); gains must be positive.
    pub fn parse(text: &str, source: &str) -> Result<ControllerDoc, DocError> {
        let (doc, mut problems) = Self::parse_lenient(text, source)?;
        if problems.is_empty() {
            Ok(doc)
        } else {
            Err(problems.remove(0))
        }
    }

    /// Parses a controller definition whose structure is sound (valid JSON, the right format,
    /// known fields, right types) and returns it together with every content problem found
    /// (one per joint at most: a violated sectorial condition, a non-positive gain). A
    /// structural problem is the `Err`. `sfc-tune check` uses this to report all joints.
    pub fn parse_lenient(
        text: &str,
        source: &str,
    ) -> Result<(ControllerDoc, Vec<DocError>), DocError> {
        let value = parse_object(text, source, "a controller definition", CONTROLLER_FORMAT)?;
        let kind = match value.get("kind") {
            Some(serde_json::Value::String(k)) => k.clone(),
            Some(other) => {
                return Err(DocError::new(
                    source,
                    "kind",
                    format!("must be \"sfc_ff\" or \"pd_ff\", got {other}"),
                ))
            }
            None => {
                return Err(DocError::new(
                    source,
                    "kind",
                    "missing; must be \"sfc_ff\" or \"pd_ff\"",
                ))
            }
        };
        let header: RawHeader = parse_typed_header(text, source, &kind)?;
        if let Some(p) = &header.provenance {
            if !p.is_object() {
                return Err(DocError::new(source, "provenance", "must be a JSON object"));
            }
        }
        let mut problems = Vec::new();
        let body = match kind.as_str() {
            "sfc_ff" => {
                let raw: RawDoc<SfcJointDoc> = parse_joints(text, source)?;
                let mut specs = Vec::with_capacity(raw.joints.len());
                for (i, j) in raw.joints.into_iter().enumerate() {
                    let spec = SfcSpec {
                        family: j.family,
                        inference: j.inference,
                        x1_supports: j.position_error_supports_deg,
                        x2_supports: j.velocity_error_supports_deg_s,
                        singletons: j.output_singletons_nm,
                        rules: j.rules,
                    };
                    // Validate now so that every consumer sees only valid definitions.
                    if let Err(e) = Sfc::new(spec.clone()) {
                        problems.push(sfc_doc_error(source, i, &e));
                    }
                    specs.push(spec);
                }
                ControllerBody::SfcFf(specs)
            }
            "pd_ff" => {
                let raw: RawDoc<PdJointDoc> = parse_joints(text, source)?;
                let mut kp = Vec::new();
                let mut kv = Vec::new();
                for (i, j) in raw.joints.iter().enumerate() {
                    for (name, x) in [("kp", j.kp), ("kv", j.kv)] {
                        if let Err(e) = positive(source, &format!("joints[{i}].{name}"), x) {
                            problems.push(DocError {
                                message: format!("joint {}, {}", i + 1, e.message),
                                ..e
                            });
                        }
                    }
                    kp.push(j.kp);
                    kv.push(j.kv);
                }
                ControllerBody::PdFf { kp, kv }
            }
            _ => unreachable!("kind checked by parse_typed_header"),
        };
        let doc = ControllerDoc {
            name: header.name,
            description: header.description,
            body,
            provenance: header.provenance,
        };
        Ok((doc, problems))
    }

    /// A definition with no description.
    fn with_body(
        body: ControllerBody,
        name: Option<String>,
        provenance: Option<serde_json::Value>,
    ) -> Self {
        ControllerDoc {
            name,
            description: None,
            body,
            provenance,
        }
    }

    /// An SFC+ff definition from validated specs.
    pub fn sfc_ff(
        specs: Vec<SfcSpec>,
        name: Option<String>,
        provenance: Option<serde_json::Value>,
    ) -> Self {
        Self::with_body(ControllerBody::SfcFf(specs), name, provenance)
    }

    /// A PD+ff definition from gains (N m/rad, N m s/rad).
    pub fn pd_ff(
        kp: Vec<f64>,
        kv: Vec<f64>,
        name: Option<String>,
        provenance: Option<serde_json::Value>,
    ) -> Self {
        Self::with_body(ControllerBody::PdFf { kp, kv }, name, provenance)
    }

    /// `"sfc_ff"` or `"pd_ff"`.
    pub fn kind(&self) -> &'static str {
        match self.body {
            ControllerBody::SfcFf(_) => "sfc_ff",
            ControllerBody::PdFf { .. } => "pd_ff",
        }
    }

    /// Number of joints the definition covers.
    pub fn joints(&self) -> usize {
        match &self.body {
            ControllerBody::SfcFf(s) => s.len(),
            ControllerBody::PdFf { kp, .. } => kp.len(),
        }
    }

    /// A display name: the document's name, else a default built from the kind.
    pub fn display_name(&self) -> String {
        self.name.clone().unwrap_or_else(|| match self.body {
            ControllerBody::SfcFf(_) => "SFC+ff".to_string(),
            ControllerBody::PdFf { .. } => "PD+ff".to_string(),
        })
    }

    /// The document as pretty JSON (deterministic bytes, trailing newline); `parse` reads it back.
    pub fn to_json_pretty(&self) -> String {
        let mut s = match &self.body {
            ControllerBody::SfcFf(specs) => serde_json::to_string_pretty(&OutDoc {
                format: CONTROLLER_FORMAT,
                kind: "sfc_ff",
                name: &self.name,
                description: &self.description,
                joints: specs
                    .iter()
                    .map(|s| SfcJointDoc {
                        family: s.family,
                        inference: s.inference,
                        position_error_supports_deg: s.x1_supports.clone(),
                        velocity_error_supports_deg_s: s.x2_supports.clone(),
                        output_singletons_nm: s.singletons.clone(),
                        rules: s.rules.clone(),
                    })
                    .collect(),
                provenance: &self.provenance,
            }),
            ControllerBody::PdFf { kp, kv } => serde_json::to_string_pretty(&OutDoc {
                format: CONTROLLER_FORMAT,
                kind: "pd_ff",
                name: &self.name,
                description: &self.description,
                joints: kp
                    .iter()
                    .zip(kv)
                    .map(|(&kp, &kv)| PdJointDoc { kp, kv })
                    .collect(),
                provenance: &self.provenance,
            }),
        }
        .expect("controller documents always serialize");
        s.push('\n');
        s
    }

    /// Builds the controller for an `N`-joint scenario; the joint count must match.
    pub fn build<const N: usize>(&self, source: &str) -> Result<AnyController<N>, DocError> {
        if self.joints() != N {
            return Err(DocError::new(
                source,
                "joints",
                format!(
                    "the controller has {} joints but the scenario's arm has {N}",
                    self.joints()
                ),
            ));
        }
        match &self.body {
            ControllerBody::SfcFf(specs) => {
                let mut sfcs = Vec::with_capacity(N);
                for (i, s) in specs.iter().enumerate() {
                    sfcs.push(Sfc::new(s.clone()).map_err(|e| sfc_doc_error(source, i, &e))?);
                }
                let arr: [Sfc; N] = sfcs
                    .try_into()
                    .unwrap_or_else(|_| unreachable!("length checked"));
                Ok(AnyController::Sfc(SfcFf::new(arr)))
            }
            ControllerBody::PdFf { kp, kv } if kv.len() != kp.len() => Err(DocError::new(
                source,
                "joints",
                format!(
                    "kp has {} gains and kv has {}: every joint needs both",
                    kp.len(),
                    kv.len()
                ),
            )),
            ControllerBody::PdFf { kp, kv } => Ok(AnyController::Pd(PdFf::new(
                Vector::<N>::from_column_slice(kp),
                Vector::<N>::from_column_slice(kv),
            ))),
        }
    }
}

/// The document error for joint `i` (0-based) whose SFC violates a sectorial condition.
fn sfc_doc_error(source: &str, i: usize, e: &sfc::SfcError) -> DocError {
    DocError::new(
        source,
        format!("joints[{i}].{}", doc_field(e.field())),
        format!("joint {}, {e}", i + 1),
    )
}

/// The document with joints of type `J`; at least one joint, and no more than the largest
/// arm has ([`crate::MAX_DOF`]): every joint costs an analysis in `check` and a map in each
/// simulation step, and more joints than that fit no scenario.
fn parse_joints<J: serde::de::DeserializeOwned>(
    text: &str,
    source: &str,
) -> Result<RawDoc<J>, DocError> {
    let raw: RawDoc<J> = parse_typed(text, source)?;
    if raw.joints.is_empty() {
        return Err(DocError::new(
            source,
            "joints",
            "must list at least one joint",
        ));
    }
    if raw.joints.len() > crate::MAX_DOF {
        return Err(DocError::new(
            source,
            "joints",
            format!(
                "lists {} joints; at most {} (sfc_docs::MAX_DOF, the largest arm a scenario \
                 may describe)",
                raw.joints.len(),
                crate::MAX_DOF
            ),
        ));
    }
    Ok(raw)
}

fn parse_typed_header(text: &str, source: &str, kind: &str) -> Result<RawHeader, DocError> {
    if kind != "sfc_ff" && kind != "pd_ff" {
        return Err(DocError::new(
            source,
            "kind",
            format!("must be \"sfc_ff\" or \"pd_ff\", got \"{kind}\""),
        ));
    }
    parse_typed(text, source)
}

/// Reads and validates a controller definition file.
pub fn load_controller(path: &Path) -> Result<ControllerDoc, DocError> {
    let text = read_file(path)?;
    ControllerDoc::parse(&text, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn build_refuses_unequal_gain_counts_instead_of_panicking() {
        // ControllerDoc::pd_ff takes kp and kv separately; a mismatch used to panic in
        // Vector::from_column_slice.
        let doc = ControllerDoc::pd_ff(vec![100.0, 50.0], vec![10.0], None, None);
        let e = doc
            .build::<2>("x.json")
            .err()
            .expect("an error, not a panic");
        assert_eq!(e.field, "joints");
        assert!(e.to_string().contains("kp has 2 gains and kv has 1"), "{e}");
        let ok = ControllerDoc::pd_ff(vec![100.0, 50.0], vec![10.0, 5.0], None, None);
        assert!(ok.build::<2>("x.json").is_ok());
    }
}
