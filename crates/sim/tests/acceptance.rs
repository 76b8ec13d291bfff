//! Acceptance test of docs/simulation.md §7: the paper's PD+ff figure without Coulomb friction.

use robot::{ExpSine, TwoLinkArm, TwoLinkParams};
use sim::testing;
use sim::{SimConfig, SimPlan};

fn paper_plan_without_coulomb() -> SimPlan<TwoLinkArm, 2> {
    testing::plan_with(false, SimConfig::paper()).unwrap()
}

#[test]
fn pd_ff_ga_gains_reproduce_the_published_rms_errors() {
    let plan = paper_plan_without_coulomb();
    let pd = testing::paper_pd();
    let m = plan.metrics(&pd).unwrap();
    let (e1, e2) = (m.joints[0].rms_error_deg, m.joints[1].rms_error_deg);
    eprintln!(
        "RMS {e1} {e2}; ss {} {}",
        m.joints[0].rms_error_ss_deg, m.joints[1].rms_error_ss_deg
    );
    // Published (docs/simulation.md §7): 11.7759 deg and 16.3671 deg, within 0.5 %.
    assert!((e1 / 11.7759 - 1.0).abs() < 5e-3, "joint 1 RMS {e1}");
    assert!((e2 / 16.3671 - 1.0).abs() < 5e-3, "joint 2 RMS {e2}");
    // Steady state: published 0 and 0.0005 deg (4 decimals).
    assert!(
        m.joints[0].rms_error_ss_deg < 5e-5,
        "{}",
        m.joints[0].rms_error_ss_deg
    );
    assert!(
        m.joints[1].rms_error_ss_deg < 1e-3,
        "{}",
        m.joints[1].rms_error_ss_deg
    );
}

#[test]
fn paper_sfc_ff_tracks_without_saturating() {
    // docs/tuning.md §8: the paper's tuned controllers stay inside the actuator limits (Coulomb on).
    let plan = testing::paper_plan(true);
    let out = plan.run(&testing::paper_sfc()).unwrap();
    let m = &out.metrics;
    for j in &m.joints {
        assert_eq!(j.saturated_fraction, 0.0, "{j:?}");
    }
    // Joint 2 starts exactly at its limit: phi(90 deg, 0) = Y1 = 15 N m and g2(qd(0)) = 0.
    assert!(m.joints[0].max_abs_torque < 150.0 && m.joints[1].max_abs_torque <= 15.0);
    assert!((out.log.tau[0][1] - 15.0).abs() < 1e-12);
    // It tracks: the steady-state error is a small fraction of the 90 deg initial error.
    assert!(m.joints[0].rms_error_ss_deg < 1.0 && m.joints[1].rms_error_ss_deg < 1.0);
    assert_eq!(m, &plan.metrics(&testing::paper_sfc()).unwrap());
}

#[test]
fn printed_lc2_does_not_reproduce_the_published_figure() {
    // docs/decisions.md §10.1 (lc2): with the printed lc2 = 0.091 m the published RMS is missed.
    let mut p = TwoLinkParams::paper().without_coulomb();
    p.lc2 = 0.091;
    let model = TwoLinkParams {
        fc: TwoLinkParams::paper().fc,
        ..p.clone()
    };
    let plan = SimPlan::new(
        TwoLinkArm::new(p),
        Box::new(TwoLinkArm::new(model)),
        Box::new(ExpSine::paper()),
        SimConfig::paper(),
    )
    .unwrap();
    let pd = testing::paper_pd();
    let m = plan.metrics(&pd).unwrap();
    let (e1, e2) = (m.joints[0].rms_error_deg, m.joints[1].rms_error_deg);
    eprintln!("lc2 = 0.091: RMS {e1} {e2}");
    assert!((e1 / 11.7759 - 1.0).abs() > 5e-3 || (e2 / 16.3671 - 1.0).abs() > 5e-3);
}
