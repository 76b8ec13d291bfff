//! Setup shared by the integration tests and (through `#[path]`) the benches: the paper's
//! scenario and GA-tuned controllers (SPEC 1.1, 2, 6, 7) and the fixture files.

// Every test target and bench uses a different part of this module.
#![allow(dead_code)]

use plant::{
    ChainParams, ExpSine, PdFf, RobotModel, SerialChain, SfcFf, SimConfig, SimError, SimPlan,
    TrajPoint, TwoLinkArm, TwoLinkParams, Vector,
};
use std::path::PathBuf;

/// The paper's scenario (trajectory, model with Coulomb friction) with the configuration
/// `cfg`; `coulomb` switches Coulomb friction in the plant.
pub fn try_plan_with(coulomb: bool, cfg: SimConfig<2>) -> Result<SimPlan<TwoLinkArm, 2>, SimError> {
    let p = TwoLinkParams::paper();
    let plant = TwoLinkArm::new(if coulomb {
        p.clone()
    } else {
        p.clone().without_coulomb()
    });
    SimPlan::new(
        plant,
        Box::new(TwoLinkArm::new(p)),
        Box::new(ExpSine::paper()),
        cfg,
    )
}

/// [`try_plan_with`] for a configuration known to be valid.
pub fn plan_with(coulomb: bool, cfg: SimConfig<2>) -> SimPlan<TwoLinkArm, 2> {
    try_plan_with(coulomb, cfg).expect("paper scenario")
}

/// The paper's scenario with the paper's configuration.
pub fn paper_plan(coulomb: bool) -> SimPlan<TwoLinkArm, 2> {
    plan_with(coulomb, SimConfig::paper())
}

/// Supports of q~ and q~' and the singletons of the paper's two GA-tuned SFCs (SPEC 6).
const PAPER_SFC: [([f64; 3], [f64; 3], [f64; 2]); 2] = [
    ([6.518, 53.77, 125.5], [122.2, 138.5, 871.8], [82.29, 204.5]),
    ([5.982, 36.67, 163.5], [153.8, 318.7, 1016.0], [15.0, 180.0]),
];

/// A map of the paper's shape: trapezoidal sets, the paper's rule table.
pub fn paper_shaped_sfc(
    inference: sfc::Inference,
    x1: Vec<f64>,
    x2: Vec<f64>,
    y: Vec<f64>,
) -> sfc::Sfc {
    sfc::Sfc::new(sfc::SfcSpec {
        family: sfc::Family::Trapezoidal,
        inference,
        x1_supports: x1,
        x2_supports: x2,
        singletons: y,
        rules: sfc::paper_rule_table(),
    })
    .expect("paper-shaped SFC")
}

/// The paper's SFC+ff with every support and singleton scaled by `s` (s = 1: SPEC 6) and
/// the given inference.
pub fn scaled_paper_sfc(s: f64, inference: sfc::Inference) -> SfcFf<2> {
    let m = |a: &[f64]| a.iter().map(|x| x * s).collect::<Vec<_>>();
    SfcFf::new(PAPER_SFC.map(|(x1, x2, y)| paper_shaped_sfc(inference, m(&x1), m(&x2), m(&y))))
}

/// The paper's GA-tuned SFC+ff (SPEC 6).
pub fn paper_sfc() -> SfcFf<2> {
    scaled_paper_sfc(1.0, sfc::Inference::Product)
}

/// The paper's GA-tuned PD+ff (SPEC 6).
pub fn paper_pd() -> PdFf<2> {
    PdFf::new(
        Vector::<2>::new(70.7137, 9.5283),
        Vector::<2>::new(16.1162, 4.377),
    )
}

/// `M(q) q'' + C(q, q') q' + g(q)` of the closed-form arm along `x` (no friction), N m.
pub fn rigid_body_torque(arm: &TwoLinkArm, x: &TrajPoint<2>) -> Vector<2> {
    arm.mass_matrix(&x.q) * x.qdd + arm.coriolis_times_qd(&x.q, &x.qd) + arm.gravity(&x.q)
}

/// `fixtures/<name>/arm.json` of the workspace.
pub fn fixture_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
        .join("arm.json")
}

/// The chain parameters of `fixtures/<name>/arm.json`.
pub fn fixture(name: &str) -> ChainParams {
    let path = fixture_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The PUMA 560 fixture (standard DH, Robotics Toolbox `mdl_puma560`).
pub fn puma() -> SerialChain<6> {
    SerialChain::new(fixture("puma560")).expect("PUMA 560 fixture")
}
