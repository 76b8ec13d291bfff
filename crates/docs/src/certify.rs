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
