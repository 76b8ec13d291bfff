//! The Theorem 1 certificate of an SFC+ff design on a loaded scenario (docs/stability.md §5):
//! the one place `check` and `report` compute it, from the per-joint analyses of the maps and
//! the scenario's nominal (controller) model.

use crate::{LoadedScenario, ModelParams};
use sfc::analysis::Constants;
use stability::{CertificateReport, NominalArm, SamplingSettings, SfcConstants};

/// The certificate (robot constants, Theorem 1 (70)-(72), and (110) when `uncertainty` is
/// given) of the SFCs whose constants are `constants` (one per joint, in joint order) on `sc`'s nominal
/// arm along its desired trajectory over the run's duration.
///
/// # Errors
/// A message naming `controller` (the definition's path) when the joint counts differ, or
/// the scenario when its controller model cannot be certified on its plant; the stability
/// crate's message for an invalid duration or fraction.
pub fn certify_design(
    sc: &LoadedScenario,
    controller: &str,
    constants: &[&Constants],
    uncertainty: Option<f64>,
    settings: &SamplingSettings,
) -> Result<CertificateReport, String> {
    let n = sc.dof();
    if constants.len() != n {
        return Err(format!(
            "{controller}: joints: the controller has {} joints but the scenario's arm has {n} \
             ({})",
            constants.len(),
            sc.arm_hint()
        ));
    }
    let pick = |f: fn(&Constants) -> f64| -> Vec<f64> { constants.iter().map(|c| f(c)).collect() };
    let sfc_constants = SfcConstants::from_joints(
        &pick(|c| c.alpha.value),
        &pick(|c| c.beta.value),
        &pick(|c| c.zeta.value),
        &pick(|c| c.rho.value),
    );
    let nominal = match &sc.controller_params {
        ModelParams::TwoLink(_) if sc.plan.two_link().is_none() => {
            return Err(format!(
                "{}: controller_model: a two_link_arm controller model on a {} plant cannot be \
                 certified",
                sc.source,
                sc.plan.model_name()
            ))
        }
        ModelParams::TwoLink(p) => NominalArm::TwoLink(p),
        ModelParams::Chain(c) => NominalArm::Chain(c),
    };
    crate::with_plan!(&sc.plan, |p| stability::certify(
        nominal,
        p.trajectory(),
        p.config().duration,
        &sfc_constants,
        uncertainty,
        settings
    ))
    .map_err(|e| format!("{}: {e}", sc.source))
}

/// The design report `sfc-tune check` prints (`sfc-tune/check@1`) of the definition `doc`
/// read from `source`, with the content `problems` [`crate::ControllerDoc::parse_lenient`]
/// found: per joint the sectorial conditions (docs/sfc.md §4) and for a valid SFC the
/// analysis (properties P1-P6, constants); for a valid SFC+ff the certificate on the
/// scenario `scenario()` gives (called only then, so the embedded one is loaded only when
/// needed). `require_certificate` makes a failed Theorem 1 exit 1.
///
/// # Errors
/// The scenario's error, or [`certify_design`]'s message.
pub fn check_design(
    doc: &crate::ControllerDoc,
    problems: &[crate::DocError],
    source: &str,
    scenario: impl FnOnce() -> Result<LoadedScenario, String>,
    uncertainty: Option<f64>,
    settings: &SamplingSettings,
    require_certificate: bool,
) -> Result<crate::CheckDoc, String> {
    use crate::{ControllerBody, JointCheck, Violation};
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
                    .filter(|e| of_joint(&e.field, i))
                    .map(|e| Violation {
                        condition: 0,
                        field: e.field.clone(),
                        message: e.message.clone(),
                    })
                    .collect();
                joints.push(JointCheck {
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
    if matches!(doc.body, ControllerBody::SfcFf(_)) && conditions_hold {
        let sc = scenario()?;
        scenario_name = Some(sc.display_name());
        // Every joint is valid here, so every joint has its analysis.
        let constants: Vec<&Constants> = joints
            .iter()
            .filter_map(|j| j.analysis.as_ref().map(|a| &a.constants))
            .collect();
        certificate = Some(certify_design(
            &sc,
            source,
            &constants,
            uncertainty,
            settings,
        )?);
    }
    let certified = certificate.as_ref().map(|c| c.theorem.certified);
    let fails =
        !conditions_hold || !properties_hold || (require_certificate && certified != Some(true));
    Ok(crate::CheckDoc {
        format: crate::CHECK_FORMAT,
        file: source.to_string(),
        kind: doc.kind(),
        joints,
        certificate,
        scenario: scenario_name,
        sectorial_conditions_hold: conditions_hold,
        properties_hold,
        certified,
        exit_code: if fails { 1 } else { 0 },
    })
}

/// Whether the document field `field` belongs to joint `i` (0-based): `joints[i]` itself or
/// a field inside it (`joints[1]` is not a field of `joints[11]`).
fn of_joint(field: &str, i: usize) -> bool {
    field
        .strip_prefix(&format!("joints[{i}]"))
        .is_some_and(|rest| rest.is_empty() || rest.starts_with('.') || rest.starts_with('['))
}

/// The check of one SFC joint: its violated sectorial conditions, or its analysis.
fn sfc_joint(i: usize, spec: &sfc::SfcSpec) -> crate::JointCheck {
    let errors = sfc::check_spec(spec);
    let violations: Vec<crate::Violation> = errors
        .iter()
        .map(|e| crate::Violation {
            condition: e.condition(),
            field: format!("joints[{i}].{}", crate::doc_field(e.field())),
            message: e.to_string(),
        })
        .collect();
    let analysis = if violations.is_empty() {
        sfc::Sfc::new(spec.clone())
            .ok()
            .map(|s| sfc::analysis::analyse(&s))
    } else {
        None
    };
    crate::JointCheck {
        joint: i + 1,
        valid: violations.is_empty() && analysis.is_some(),
        violations,
        analysis,
        kp: None,
        kv: None,
    }
}

#[cfg(test)]
mod tests {
    use super::of_joint;

    #[test]
    fn a_joints_fields_are_its_own_and_not_those_of_joints_with_longer_numbers() {
        assert!(of_joint("joints[1]", 1));
        assert!(of_joint("joints[1].kp", 1));
        assert!(!of_joint("joints[11].kp", 1));
        assert!(!of_joint("joints[10]", 1));
        assert!(of_joint("joints[10].kv", 10));
        assert!(!of_joint("joints[2].kv", 1));
    }
}
