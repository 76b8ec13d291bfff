//! A serial chain (the PUMA 560 from DH parameters) in the closed loop: the generic
//! simulator tracks an exp-sine trajectory under PD+ff to integrator round-off without
//! Coulomb friction, and to about the static offset Fc / kp with it.

use robot::{ExpSine, ExpSineJoint, RobotModel, SerialChain, Vector};
use sim::{IntegratorKind, PdFf, SimConfig, SimPlan};

#[path = "../../robot/tests/common/mod.rs"]
mod common;
use common::{fixture, puma};

#[test]
fn puma_tracks_an_exp_sine_trajectory_under_pd_ff_in_the_simulator() {
    // The chain plugs into the generic simulator. The trajectory starts at rest at q0, so with
    // the exact feedforward and no Coulomb friction the error stays at integrator round-off;
    // with Coulomb friction (unknown to the feedforward) the PD leaves at most about the
    // static offset Fc / kp.
    let chain = puma();
    let joints = std::array::from_fn(|i| ExpSineJoint {
        a: [0.0, 0.8, -2.0, 0.0, 0.5, 0.0][i],
        b: 0.3,
        c: 0.2,
        d: 2.0,
        w: 2.0 + i as f64,
    });
    let inertia = chain.mass_matrix(&Vector::<6>::zeros()).diagonal();
    let kp = inertia * 400.0;
    let kv = inertia * 40.0;
    let q0 = Vector::<6>::from_fn(|i, _| joints[i].a);
    let config = SimConfig {
        duration: 2.0,
        step: 2.5e-3,
        integrator: IntegratorKind::Dp5,
        mode: sim::ControllerMode::Continuous,
        torque_limits: chain.torque_limits(),
        steady_state_start: 1.0,
        q0,
        qd0: Vector::<6>::zeros(),
    };
    let pd = PdFf::new(kp, kv);
    let smooth = SerialChain::<6>::new({
        let mut p = fixture("puma560");
        p.links.iter_mut().for_each(|l| l.coulomb_friction_nm = 0.0);
        p
    })
    .unwrap();
    let traj = ExpSine { joints };
    let plan = SimPlan::new(
        smooth,
        Box::new(chain.clone()),
        Box::new(traj),
        config.clone(),
    )
    .unwrap();
    for (i, j) in plan.metrics(&pd).unwrap().joints.iter().enumerate() {
        assert!(j.rms_error_deg < 1e-6, "joint {}: {j:?}", i + 1);
    }
    let fc = chain.coulomb();
    let plan = SimPlan::new(chain.clone(), Box::new(chain), Box::new(traj), config).unwrap();
    for (i, j) in plan.metrics(&pd).unwrap().joints.iter().enumerate() {
        let offset_deg = (fc[i] / kp[i]).to_degrees();
        assert!(
            j.rms_error_deg < 1.1 * offset_deg,
            "joint {}: {j:?}, Fc/kp = {offset_deg} deg",
            i + 1
        );
        assert!(j.rms_error_deg > 0.1 * offset_deg, "joint {}: {j:?}", i + 1);
    }
}
