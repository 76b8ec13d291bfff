//! JSON Schemas (draft 2020-12) of the documents, generated from the Rust types with
//! schemars so they cannot drift from what the loader accepts structurally. Semantic rules
//! (sectorial conditions, positivity) are enforced by the loader, not by the schema.

use crate::scenario::ScenarioDoc;
use schemars::{json_schema, JsonSchema, Schema, SchemaGenerator};
use serde::Deserialize;

fn family(_: &mut SchemaGenerator) -> Schema {
    json_schema!({ "type": "string", "enum": ["trapezoidal", "triangular"], "default": "trapezoidal" })
}

fn inference(_: &mut SchemaGenerator) -> Schema {
    json_schema!({ "type": "string", "enum": ["product", "minimum"], "default": "product" })
}

fn object(_: &mut SchemaGenerator) -> Schema {
    json_schema!({ "type": "object" })
}

/// Schema-only mirror of one SFC joint of a controller document.
#[allow(dead_code)]
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct SfcJoint {
    /// Membership-function family (docs/sfc.md §4).
    #[serde(default)]
    #[schemars(schema_with = "family")]
    family: Option<String>,
    /// Inference t-norm (19)/(20).
    #[serde(default)]
    #[schemars(schema_with = "inference")]
    inference: Option<String>,
    /// Positive supports P1 < P2 < ... of the position-error input q~, deg.
    position_error_supports_deg: Vec<f64>,
    /// Positive supports of the velocity-error input q~', deg/s.
    velocity_error_supports_deg_s: Vec<f64>,
    /// Positive output singletons Y1 < ... < Ym', N m.
    output_singletons_nm: Vec<f64>,
    /// Consequent indices: rows = velocity-error sets l2 = -m2..m2, columns = position-error sets.
    rules: Vec<Vec<i32>>,
}

/// Schema-only mirror of one PD joint.
#[allow(dead_code)]
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct PdJoint {
    /// Proportional gain, N m/rad.
    kp: f64,
    /// Derivative gain, N m s/rad.
    kv: f64,
}

/// Schema-only mirror of a controller definition, `sfc-tune/controller@1`.
#[allow(dead_code)]
#[derive(Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum Controller {
    /// SFC + feedforward (16).
    SfcFf {
        /// Format tag.
        #[schemars(extend("const" = crate::CONTROLLER_FORMAT))]
        format: String,
        /// Short name.
        #[serde(default)]
        name: Option<String>,
        /// Free text.
        #[serde(default)]
        description: Option<String>,
        /// One SFC per joint.
        joints: Vec<SfcJoint>,
        /// Where the controller came from.
        #[serde(default)]
        #[schemars(schema_with = "object")]
        provenance: Option<serde_json::Value>,
    },
    /// PD + feedforward (11).
    PdFf {
        /// Format tag.
        #[schemars(extend("const" = crate::CONTROLLER_FORMAT))]
        format: String,
        /// Short name.
        #[serde(default)]
        name: Option<String>,
        /// Free text.
        #[serde(default)]
        description: Option<String>,
        /// Gains per joint.
        joints: Vec<PdJoint>,
        /// Where the controller came from.
        #[serde(default)]
        #[schemars(schema_with = "object")]
        provenance: Option<serde_json::Value>,
    },
}

/// The JSON Schema of controller definitions.
pub fn controller_schema() -> serde_json::Value {
    titled::<Controller>("sfc-tune controller definition (sfc-tune/controller@1)")
}

/// The JSON Schema of scenarios.
pub fn scenario_schema() -> serde_json::Value {
    titled_document::<ScenarioDoc>(
        "sfc-tune scenario (sfc-tune/scenario@1)",
        crate::SCENARIO_FORMAT,
    )
}

/// A schema generated from `T` with its `title`.
pub(crate) fn titled<T: JsonSchema>(title: &str) -> serde_json::Value {
    let mut s = schemars::schema_for!(T);
    s.insert("title".into(), title.into());
    s.to_value()
}

/// [`titled`] for a document type whose `format` property is replaced by the constant
/// `format` (no description: the loader's documents keep their schema's bytes).
pub(crate) fn titled_document<T: JsonSchema>(title: &str, format: &str) -> serde_json::Value {
    let mut s = titled::<T>(title);
    if let Some(props) = s.get_mut("properties").and_then(|p| p.as_object_mut()) {
        props.insert(
            "format".into(),
            serde_json::json!({ "type": "string", "const": format }),
        );
    }
    s
}

/// The JSON Schema of `simulate --json` output.
pub fn metrics_schema() -> serde_json::Value {
    titled::<crate::MetricsDoc>("sfc-tune metrics of one controller (sfc-tune/metrics@1)")
}

/// The JSON Schema of `robustness --json` output.
pub fn robustness_schema() -> serde_json::Value {
    titled::<crate::RobustnessDoc>(
        "sfc-tune robustness of controllers over plant variants (sfc-tune/robustness@1)",
    )
}

/// The JSON Schema of `compare --json` output.
pub fn comparison_schema() -> serde_json::Value {
    titled::<crate::ComparisonDoc>(
        "sfc-tune metrics of several controllers (sfc-tune/comparison@1)",
    )
}

/// The JSON Schema of `check --json` output.
pub fn check_schema() -> serde_json::Value {
    titled::<crate::CheckDoc>("sfc-tune design report of a controller (sfc-tune/check@1)")
}

/// The JSON Schema of `dynamics --json` output.
pub fn dynamics_schema() -> serde_json::Value {
    titled::<crate::DynamicsDoc>("sfc-tune rigid-body terms at one state (sfc-tune/dynamics@1)")
}

/// One versioned document kind: the name `sfc-tune schema NAME` takes, its format tag and
/// its JSON Schema (draft 2020-12, generated from the Rust type).
#[derive(Clone, Copy, Debug)]
pub struct DocumentKind {
    /// The kind's name on the command line (`controller`, `pareto-checkpoint`, ...).
    pub name: &'static str,
    /// The `"format"` tag its documents carry.
    pub format: &'static str,
    /// Its JSON Schema.
    pub schema: fn() -> serde_json::Value,
}

/// Every versioned document kind of sfc-tune, inputs first, then outputs and checkpoints.
pub const KINDS: [DocumentKind; 11] = [
    DocumentKind {
        name: "controller",
        format: crate::CONTROLLER_FORMAT,
        schema: controller_schema,
    },
    DocumentKind {
        name: "scenario",
        format: crate::SCENARIO_FORMAT,
        schema: scenario_schema,
    },
    DocumentKind {
        name: "tuning",
        format: crate::TUNING_FORMAT,
        schema: crate::tuning_schema,
    },
    DocumentKind {
        name: "problem",
        format: crate::PROBLEM_FORMAT,
        schema: crate::problem_schema,
    },
    DocumentKind {
        name: "metrics",
        format: crate::METRICS_FORMAT,
        schema: metrics_schema,
    },
    DocumentKind {
        name: "comparison",
        format: crate::COMPARISON_FORMAT,
        schema: comparison_schema,
    },
    DocumentKind {
        name: "check",
        format: crate::CHECK_FORMAT,
        schema: check_schema,
    },
    DocumentKind {
        name: "dynamics",
        format: crate::DYNAMICS_FORMAT,
        schema: dynamics_schema,
    },
    DocumentKind {
        name: "robustness",
        format: crate::ROBUSTNESS_FORMAT,
        schema: robustness_schema,
    },
    DocumentKind {
        name: "checkpoint",
        format: crate::CHECKPOINT_FORMAT,
        schema: crate::checkpoint_schema,
    },
    DocumentKind {
        name: "pareto-checkpoint",
        format: crate::PARETO_CHECKPOINT_FORMAT,
        schema: crate::pareto_checkpoint_schema,
    },
];

/// The kind named `name` (as `sfc-tune schema` takes it), if any.
pub fn kind(name: &str) -> Option<&'static DocumentKind> {
    KINDS.iter().find(|k| k.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn validate(schema: &serde_json::Value, text: &str) -> Vec<String> {
        let v = jsonschema::validator_for(schema).expect("schema compiles");
        let doc: serde_json::Value = serde_json::from_str(text).unwrap();
        v.iter_errors(&doc)
            .map(|e| format!("{} at {}", e, e.instance_path))
            .collect()
    }

    #[test]
    fn every_fixture_validates_against_its_schema() {
        let c = controller_schema();
        for text in [
            include_str!("../../../fixtures/paper/sfc-ff.json"),
            include_str!("../../../fixtures/paper/pd-ff-ga.json"),
            include_str!("../../../fixtures/paper/pd-ff-retuned.json"),
        ] {
            assert_eq!(validate(&c, text), Vec::<String>::new());
        }
        let s = scenario_schema();
        for text in [
            include_str!("../../../fixtures/paper/scenario.json"),
            include_str!("../../../fixtures/paper/scenario-no-coulomb.json"),
        ] {
            assert_eq!(validate(&s, text), Vec::<String>::new());
        }
    }

    #[test]
    fn the_schemas_reject_what_the_loader_rejects_structurally() {
        let c = controller_schema();
        let mut v: serde_json::Value =
            serde_json::from_str(include_str!("../../../fixtures/paper/sfc-ff.json")).unwrap();
        v["joints"][0]["gain"] = 1.into();
        assert!(
            !validate(&c, &v.to_string()).is_empty(),
            "unknown field accepted"
        );
        let mut v: serde_json::Value =
            serde_json::from_str(include_str!("../../../fixtures/paper/pd-ff-ga.json")).unwrap();
        v["kind"] = "pid".into();
        assert!(
            !validate(&c, &v.to_string()).is_empty(),
            "unknown kind accepted"
        );
        let mut v: serde_json::Value =
            serde_json::from_str(include_str!("../../../fixtures/paper/scenario.json")).unwrap();
        v["format"] = "sfc-tune/scenario@2".into();
        assert!(
            !validate(&scenario_schema(), &v.to_string()).is_empty(),
            "wrong format accepted"
        );
        v["format"] = crate::SCENARIO_FORMAT.into();
        v["simulation"]["integrator"] = serde_json::json!({"kind": "euler"});
        assert!(
            !validate(&scenario_schema(), &v.to_string()).is_empty(),
            "unknown integrator accepted"
        );
    }

    #[test]
    fn every_kind_has_a_compiling_schema_that_names_its_format() {
        let mut names = std::collections::BTreeSet::new();
        for k in KINDS {
            assert!(names.insert(k.name), "{} listed twice", k.name);
            assert!(k.format.starts_with("sfc-tune/") && k.format.ends_with("@1"));
            let s = (k.schema)();
            jsonschema::validator_for(&s).unwrap_or_else(|e| panic!("{}: {e}", k.name));
            // The format tag is in the schema (a const, or the description of the field).
            assert!(
                s.to_string().contains(k.format),
                "{}: no {}",
                k.name,
                k.format
            );
        }
        assert!(kind("tuning").is_some() && kind("tune").is_none());
    }
}
