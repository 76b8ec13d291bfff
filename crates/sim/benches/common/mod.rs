//! Shared setup of the benches: the paper's scenario and controllers (docs/model.md §1.1, docs/trajectory.md §2, docs/paper-values.md §6, docs/simulation.md §7).

use robot::{ExpSine, TwoLinkArm, TwoLinkParams, Vector};
use sim::{PdFf, SfcFf, SimConfig, SimError, SimPlan};

/// The paper's scenario; `coulomb` switches Coulomb friction in the plant.
pub fn paper_plan(coulomb: bool) -> SimPlan<TwoLinkArm, 2> {
    plan_with(coulomb, SimConfig::paper()).expect("paper scenario")
}

/// The paper's arm and trajectory under `cfg`; `coulomb` switches Coulomb friction in the
/// plant (the controller model is the paper's arm either way).
pub fn plan_with(coulomb: bool, cfg: SimConfig<2>) -> Result<SimPlan<TwoLinkArm, 2>, SimError> {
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

/// A trapezoidal product SFC with the paper's rule table, supports `x1`, `x2` and
/// singletons `y`.
pub fn sfc(x1: [f64; 3], x2: [f64; 3], y: [f64; 2]) -> sfc::Sfc {
    sfc::Sfc::new(sfc::SfcSpec {
        family: sfc::Family::Trapezoidal,
        inference: sfc::Inference::Product,
        x1_supports: x1.to_vec(),
        x2_supports: x2.to_vec(),
        singletons: y.to_vec(),
        rules: sfc::paper_rule_table(),
    })
    .expect("paper SFC")
}

/// The paper's GA-tuned SFC+ff (docs/paper-values.md §6).
pub fn paper_sfc() -> SfcFf<2> {
    SfcFf::new([
        sfc([6.518, 53.77, 125.5], [122.2, 138.5, 871.8], [82.29, 204.5]),
        sfc([5.982, 36.67, 163.5], [153.8, 318.7, 1016.0], [15.0, 180.0]),
    ])
}

/// The paper's GA-tuned PD+ff (docs/paper-values.md §6).
pub fn paper_pd() -> PdFf<2> {
    PdFf::new(
        Vector::<2>::new(70.7137, 9.5283),
        Vector::<2>::new(16.1162, 4.377),
    )
}
