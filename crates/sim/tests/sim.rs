//! Integration tests of the simulation loop: validation, integrator cross-checks, modes,
//! saturation, divergence and the adaptive integrator's collapse report.

use robot::{ExpSine, RobotModel, TwoLinkArm, TwoLinkParams, Vector};
use sim::{Controller, ControllerMode, IntegratorKind, PdFf, SimConfig, SimError, SimPlan, State};

use sim::testing::{dp45, paper_pd as pd, plan_with, ConstantGravity};

fn field_of(r: Result<SimPlan<TwoLinkArm, 2>, SimError>) -> &'static str {
    match r {
        Err(SimError::InvalidConfig { field, .. }) => field,
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("accepted an invalid config"),
    }
}

#[test]
fn invalid_configs_name_the_field() {
    let base = SimConfig::paper;
    let cases: Vec<(&str, SimConfig<2>)> = vec![
        (
            "step",
            SimConfig {
                step: 0.0,
                ..base()
            },
        ),
        (
            "step",
            SimConfig {
                step: -1e-3,
                ..base()
            },
        ),
        (
            "step",
            SimConfig {
                step: f64::NAN,
                ..base()
            },
        ),
        (
            "duration",
            SimConfig {
                duration: 0.0,
                ..base()
            },
        ),
        (
            "duration",
            SimConfig {
                duration: f64::INFINITY,
                ..base()
            },
        ),
        (
            "duration",
            SimConfig {
                duration: 10.001,
                ..base()
            },
        ),
        (
            "duration",
            SimConfig {
                duration: 1e5,
                step: 1e-5,
                ..base()
            },
        ),
        (
            "torque_limits",
            SimConfig {
                torque_limits: Vector::<2>::new(150.0, 0.0),
                ..base()
            },
        ),
        (
            "torque_limits",
            SimConfig {
                torque_limits: Vector::<2>::new(f64::NAN, 1.0),
                ..base()
            },
        ),
        (
            "steady_state_start",
            SimConfig {
                steady_state_start: 10.5,
                ..base()
            },
        ),
        (
            "steady_state_start",
            SimConfig {
                steady_state_start: -0.1,
                ..base()
            },
        ),
        (
            "q0",
            SimConfig {
                q0: Vector::<2>::new(0.0, f64::NAN),
                ..base()
            },
        ),
        (
            "qd0",
            SimConfig {
                qd0: Vector::<2>::new(f64::INFINITY, 0.0),
                ..base()
            },
        ),
        (
            "mode.period",
            SimConfig {
                mode: ControllerMode::Sampled { period: 0.0 },
                ..base()
            },
        ),
        (
            "mode.period",
            SimConfig {
                mode: ControllerMode::Sampled { period: 3e-3 },
                ..base()
            },
        ),
        (
            "mode.period",
            SimConfig {
                mode: ControllerMode::Sampled { period: 1e-3 },
                ..base()
            },
        ),
        ("integrator.rtol", dp45(0.0, 1e-9, 1e-9)),
        ("integrator.atol", dp45(1e-6, -1.0, 1e-9)),
        ("integrator.h_min", dp45(1e-6, 1e-9, 0.0)),
    ];
    for (field, cfg) in cases {
        assert_eq!(field_of(plan_with(false, cfg.clone())), field, "{cfg:?}");
    }
    // Within rounding: 10 s is 4000 steps of 2.5 ms although 0.0025 is not exact in binary.
    assert!(plan_with(
        false,
        SimConfig {
            duration: 0.1 + 0.2,
            step: 0.1,
            steady_state_start: 0.0,
            ..base()
        }
    )
    .is_ok());
    let ok = plan_with(
        false,
        SimConfig {
            mode: ControllerMode::Sampled { period: 0.01 },
            ..base()
        },
    );
    assert!(ok.is_ok());
    let msg = SimError::InvalidConfig {
        field: "step",
        message: "x".into(),
    }
    .to_string();
    assert!(msg.contains("step"));
}

#[test]
fn dp5_agrees_with_a_tight_adaptive_reference_and_with_rk4() {
    // Smooth plant (no Coulomb): three integrators, same closed loop.
    let dp5 = plan_with(false, SimConfig::paper())
        .unwrap()
        .metrics(&pd())
        .unwrap();
    let cfg = dp45(1e-10, 1e-12, 1e-12);
    let reference = plan_with(false, cfg).unwrap().metrics(&pd()).unwrap();
    let rk4 = plan_with(
        false,
        SimConfig {
            integrator: IntegratorKind::Rk4,
            ..SimConfig::paper()
        },
    )
    .unwrap()
    .metrics(&pd())
    .unwrap();
    for j in 0..2 {
        let (a, r, b) = (&dp5.joints[j], &reference.joints[j], &rk4.joints[j]);
        assert!(
            (a.rms_error_deg / r.rms_error_deg - 1.0).abs() < 1e-7,
            "joint {j}"
        );
        assert!(
            (a.rms_torque / r.rms_torque - 1.0).abs() < 1e-7,
            "joint {j}"
        );
        assert!(
            (b.rms_error_deg / r.rms_error_deg - 1.0).abs() < 1e-5,
            "joint {j}"
        );
        assert!((a.rms_error_ss_deg - r.rms_error_ss_deg).abs() < 1e-7);
    }
}

struct Zero;
impl Controller<2> for Zero {
    fn feedback(&self, _: &Vector<2>, _: &Vector<2>) -> Vector<2> {
        Vector::<2>::zeros()
    }
}

#[test]
fn unforced_frictionless_arm_conserves_energy() {
    // Independent physics check of M, C (with the + sign of C21), g and the integrator:
    // with tau = 0 and no friction, T + U is constant.
    let mut p = TwoLinkParams::paper();
    p.fv = [0.0, 0.0];
    p.fc = [0.0, 0.0];
    let arm = TwoLinkArm::new(p);
    let cfg = SimConfig {
        q0: Vector::<2>::new(1.0, -0.5),
        qd0: Vector::<2>::new(0.0, 2.0),
        ..SimConfig::paper()
    };
    let plan = SimPlan::new(
        arm.clone(),
        // No inertia, gravity or friction: the feedforward is zero.
        Box::new(ConstantGravity([0.0, 0.0])),
        Box::new(ExpSine::paper()),
        cfg,
    )
    .unwrap();
    let energy = |y: &State<2>| {
        0.5 * (y.v.transpose() * arm.mass_matrix(&y.q) * y.v)[(0, 0)] + arm.potential_energy(&y.q)
    };
    let mut y = State {
        q: Vector::<2>::new(1.0, -0.5),
        v: Vector::<2>::new(0.0, 2.0),
    };
    let e0 = energy(&y);
    let mut worst = 0.0_f64;
    for k in 0..plan.n_steps() {
        y = plan.step_from(&Zero, k, &y).unwrap();
        worst = worst.max((energy(&y) - e0).abs());
    }
    assert!(worst < 1e-8 * e0.abs(), "energy drift {worst} of {e0}");
    // The wrong (printed) C21 sign would not conserve energy: sanity of the test's power is in
    // the model's unit tests (skew symmetry), here we also check the motion is non-trivial.
    assert!(y.q[1].abs() > 1e-3);
}

#[test]
fn run_and_metrics_agree_and_the_log_is_complete() {
    let plan = plan_with(true, SimConfig::paper()).unwrap();
    let out = plan.run(&pd()).unwrap();
    assert_eq!(out.metrics, plan.metrics(&pd()).unwrap());
    assert_eq!(out.log.t.len(), 4001);
    assert_eq!(out.log.q.len(), 4001);
    assert_eq!(out.log.tau.len(), 4001);
    assert_eq!(out.log.qd.len(), 4001);
    assert_eq!(out.log.t[4000], 10.0);
    // Metrics recomputed from the log by a plain second implementation.
    let e1: Vec<f64> = (0..4001)
        .map(|k| (out.log.qd[k][0] - out.log.q[k][0]).to_degrees())
        .collect();
    let rms = (e1.iter().map(|e| e * e).sum::<f64>() / 4001.0).sqrt();
    assert!((rms - out.metrics.joints[0].rms_error_deg).abs() < 1e-12);
    let ss = (e1[2000..].iter().map(|e| e * e).sum::<f64>() / 2001.0).sqrt();
    assert!((ss - out.metrics.joints[0].rms_error_ss_deg).abs() < 1e-12);
    let tmax = out.log.tau.iter().map(|t| t[1].abs()).fold(0.0, f64::max);
    assert_eq!(tmax, out.metrics.joints[1].max_abs_torque);
    // The initial error is 90 deg on both joints (docs/trajectory.md §2).
    assert!((e1[0] - 90.0).abs() < 1e-12);
    // With the paper's gains the first sample's torque is Kp * pi/2 + ff(0) on joint 1.
    let ff0 = TwoLinkArm::new(TwoLinkParams::paper()).gravity(&Vector::<2>::new(
        std::f64::consts::FRAC_PI_2,
        std::f64::consts::FRAC_PI_2,
    ))[0];
    assert!((out.log.tau[0][0] - (70.7137 * std::f64::consts::FRAC_PI_2 + ff0)).abs() < 1e-9);
}

#[test]
fn sampled_mode_holds_the_torque() {
    let cfg = SimConfig {
        mode: ControllerMode::Sampled { period: 0.01 },
        ..SimConfig::paper()
    };
    let plan = plan_with(true, cfg).unwrap();
    let out = plan.run(&pd()).unwrap();
    for k in 0..4000 {
        if (k + 1) % 4 != 0 {
            assert_eq!(out.log.tau[k], out.log.tau[k + 1], "k = {k}");
        }
    }
    assert_ne!(out.log.tau[3], out.log.tau[4]);
    // A 2.5 ms sampled controller is close to the continuous one (within 2 % on RMS error).
    let cs = plan_with(
        true,
        SimConfig {
            mode: ControllerMode::Sampled { period: 2.5e-3 },
            ..SimConfig::paper()
        },
    )
    .unwrap()
    .metrics(&pd())
    .unwrap();
    let cc = plan_with(true, SimConfig::paper())
        .unwrap()
        .metrics(&pd())
        .unwrap();
    for j in 0..2 {
        let r = cs.joints[j].rms_error_deg / cc.joints[j].rms_error_deg;
        assert!((r - 1.0).abs() < 0.02 && r != 1.0, "joint {j}: {r}");
    }
}

#[test]
fn saturation_clips_and_is_counted() {
    let cfg = SimConfig {
        torque_limits: Vector::<2>::new(40.0, 5.0),
        ..SimConfig::paper()
    };
    let m = plan_with(true, cfg).unwrap().metrics(&pd()).unwrap();
    assert_eq!(m.joints[0].max_abs_torque, 40.0);
    assert_eq!(m.joints[1].max_abs_torque, 5.0);
    assert!(m.joints[0].saturated_fraction > 0.0 && m.joints[0].saturated_fraction < 1.0);
    let free = plan_with(true, SimConfig::paper())
        .unwrap()
        .metrics(&pd())
        .unwrap();
    assert_eq!(free.joints[0].saturated_fraction, 0.0);
    assert!(free.joints[0].max_abs_torque < 150.0);
}

/// NaN on joint 2 as soon as the arm moves (at rest, t = 0, both velocity errors are 0).
struct NanController;
impl Controller<2> for NanController {
    fn feedback(&self, _: &Vector<2>, ed: &Vector<2>) -> Vector<2> {
        Vector::<2>::new(0.0, if ed[1] == 0.0 { 0.0 } else { f64::NAN })
    }
}

#[test]
fn non_finite_state_is_reported_as_divergence() {
    let plan = plan_with(true, SimConfig::paper()).unwrap();
    match plan.metrics(&NanController) {
        Err(SimError::Diverged { t, joint }) => {
            // The first step's second stage already sees q~2' != 0.
            assert_eq!(t, 2.5e-3);
            assert_eq!(
                joint, 0,
                "joint 1's acceleration is NaN too (coupled through M^-1)"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        plan.run(&NanController),
        Err(SimError::Diverged { .. })
    ));
    // The adaptive path reports divergence too, not a step-size collapse.
    let cfg = dp45(1e-6, 1e-8, 1e-10);
    let r = plan_with(false, cfg).unwrap().metrics(&NanController);
    match r {
        Err(SimError::Diverged { t, .. }) => assert!(t > 0.0 && t < 2.5e-3, "{t}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn adaptive_integrator_reports_collapse_at_coulomb_friction() {
    let cfg = dp45(1e-10, 1e-12, 1e-8);
    match plan_with(true, cfg).unwrap().metrics(&pd()) {
        Err(e @ SimError::StepSizeCollapsed { .. }) => {
            let SimError::StepSizeCollapsed { t, h } = e else {
                unreachable!()
            };
            // Already at t = 0: sgn(q') jumps from sgn(0) = 0 to +-1 as soon as the arm moves.
            assert!(t >= 0.0 && h < 1e-8, "{t} {h}");
            assert!(e.to_string().contains("Coulomb"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn steady_state_window_at_the_end_uses_one_sample() {
    let cfg = SimConfig {
        steady_state_start: 10.0,
        ..SimConfig::paper()
    };
    let out = plan_with(false, cfg).unwrap().run(&pd()).unwrap();
    let e = (out.log.qd[4000][1] - out.log.q[4000][1])
        .to_degrees()
        .abs();
    assert!((out.metrics.joints[1].rms_error_ss_deg - e).abs() < 1e-15);
}

#[test]
fn plans_and_controllers_are_shareable_between_threads() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<SimPlan<TwoLinkArm, 2>>();
    assert_send_sync::<PdFf<2>>();
    assert_send_sync::<sim::SfcFf<2>>();
    assert_send_sync::<Box<dyn Controller<2>>>();
    // The same plan used from two threads gives the same bytes as from one.
    let plan = plan_with(true, SimConfig::paper()).unwrap();
    let here = plan.metrics(&pd()).unwrap();
    let there = std::thread::scope(|s| {
        let h = s.spawn(|| plan.metrics(&pd()).unwrap());
        h.join().unwrap()
    });
    assert_eq!(here, there);
}
