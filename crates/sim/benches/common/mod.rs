//! Shared setup of the benches: the paper's scenario and controllers (docs/model.md §1.1, docs/trajectory.md §2, docs/paper-values.md §6, docs/simulation.md §7).

use robot::{ExpSine, TwoLinkArm, TwoLinkParams, Vector};
use sim::rig::{Encoder, Rounding, VelocityEstimator};
use sim::{ControllerMode, PdFf, Rig, SfcFf, SimConfig, SimError, SimPlan};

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

/// The rig of fixtures/paper-rig/scenario.json (docs/rig.md §9.3): encoders of 1,024,000 and
/// 655,360 counts per revolution (floor), filtered-difference velocities with w_c = 200
/// rad/s, no delay, metrics from the measured positions.
#[allow(dead_code)] // the rig benches only
pub fn paper_rig() -> Rig<2> {
    let mut rig = Rig::<2>::default();
    for (j, counts) in rig.joints.iter_mut().zip([1_024_000, 655_360]) {
        j.encoder = Some(Encoder {
            counts_per_rev: counts,
            rounding: Rounding::Floor,
        });
        j.velocity = VelocityEstimator::FilteredDifference {
            cutoff_rad_s: 200.0,
        };
    }
    rig
}

/// The paper rig's scenario (fixtures/paper-rig/scenario.json) with `rig`: the paper's arm
/// with joint-1 Coulomb 17.925 N m, the nominal model for the feedforward, the paper's
/// trajectory and protocol with the controller sampled every 2.5 ms (one step).
#[allow(dead_code)] // the rig benches only
pub fn paper_rig_plan(rig: Rig<2>) -> SimPlan<TwoLinkArm, 2> {
    let mut p = TwoLinkParams::paper();
    p.fc[0] = 17.925;
    SimPlan::new(
        TwoLinkArm::new(p),
        Box::new(TwoLinkArm::new(TwoLinkParams::paper())),
        Box::new(ExpSine::paper()),
        SimConfig {
            mode: ControllerMode::Sampled { period: 2.5e-3 },
            ..SimConfig::paper()
        },
    )
    .and_then(|plan| plan.with_rig(rig))
    .expect("paper rig scenario")
}
