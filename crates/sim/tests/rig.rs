//! Integration tests of the rig in the loop (docs/rig.md §9.3): each effect against an
//! independent derivation (a shifted sequence, a closed-form exponential, integer counts),
//! and an empty rig against the plain sampled loop.

use robot::quintic::{Quintic, QuinticJoint};
use robot::{RobotModel, TwoLinkArm, TwoLinkParams, Vector};
use sim::rig::{Encoder, Friction, PositionSource, Rounding, VelocityEstimator};
use sim::{ControllerMode, JointRig, PdFf, Rig, SimConfig, SimError, SimPlan};

use sim::testing::{paper_pd, paper_sfc, plan_with};

fn sampled() -> SimConfig<2> {
    SimConfig {
        mode: ControllerMode::Sampled { period: 2.5e-3 },
        ..SimConfig::paper()
    }
}

fn with(rig: Rig<2>) -> SimPlan<TwoLinkArm, 2> {
    plan_with(true, sampled()).unwrap().with_rig(rig).unwrap()
}

/// Pure feedforward: the command does not depend on the state.
fn ff_only() -> PdFf<2> {
    PdFf::new(Vector::<2>::zeros(), Vector::<2>::zeros())
}

#[test]
fn a_near_ideal_rig_is_the_plain_sampled_loop() {
    // Gain 1, no sensing, a 52-bit D/A converter (an LSB of 3.3e-14 N m over 150 N m): the
    // rig loop must reproduce the plain sampled loop up to that rounding.
    let plain = plan_with(true, sampled()).unwrap();
    let mut rig = Rig::<2> {
        metrics_from: PositionSource::True,
        ..Rig::default()
    };
    rig.joints[0].dac_bits = Some(52);
    let rigged = with(rig);
    for c in [&paper_sfc() as &dyn sim::Controller<2>, &paper_pd()] {
        let a = plain.run(&c).unwrap();
        let b = rigged.run(&c).unwrap();
        for k in 0..a.log.q.len() {
            assert!((a.log.q[k] - b.log.q[k]).amax() < 1e-9, "k {k}");
            assert!((a.log.tau[k] - b.log.tau[k]).amax() < 1e-6, "k {k}");
        }
    }
}

#[test]
fn an_integer_delay_shifts_the_applied_torque_by_that_many_samples() {
    let ideal = Rig::<2> {
        metrics_from: PositionSource::True,
        ..Rig::default()
    };
    let base = with(ideal.clone()).run(&ff_only()).unwrap();
    for d in [1usize, 2, 5] {
        let late = with(Rig {
            delay_samples: d as f64,
            ..ideal.clone()
        })
        .run(&ff_only())
        .unwrap();
        for k in 0..d {
            assert_eq!(late.log.tau[k], Vector::<2>::zeros(), "k {k}");
        }
        for k in d..base.log.tau.len() {
            assert_eq!(late.log.tau[k], base.log.tau[k - d], "delay {d}, k {k}");
        }
    }
}

/// A plan that holds the arm's initial pose as its desired trajectory, so that the
/// feedforward is the constant gravity torque g(q0).
fn holding_plan(cfg: SimConfig<2>) -> SimPlan<TwoLinkArm, 2> {
    let p = TwoLinkParams::paper().without_coulomb();
    let hold = |q: f64| QuinticJoint::new(q, q + 1.0, 100.0, 101.0).unwrap();
    SimPlan::new(
        TwoLinkArm::new(p.clone()),
        Box::new(TwoLinkArm::new(p)),
        Box::new(Quintic {
            joints: [hold(0.3), hold(-0.2)],
        }),
        SimConfig {
            q0: Vector::<2>::new(0.3, -0.2),
            duration: 1.0,
            steady_state_start: 0.5,
            ..cfg
        },
    )
    .unwrap()
}

#[test]
fn the_actuator_lag_is_the_exact_exponential() {
    // Constant command u = g(q0), actuator output from 0: tau(t) = u (1 - exp(-t / T)).
    let t_lag = [0.02, 0.005];
    let mut rig = Rig::<2>::default();
    for (j, t) in rig.joints.iter_mut().zip(t_lag) {
        j.lag_time_constant_s = t;
    }
    let plan = holding_plan(sampled()).with_rig(rig).unwrap();
    let u = TwoLinkArm::new(TwoLinkParams::paper()).gravity(&Vector::<2>::new(0.3, -0.2));
    let out = plan.run(&ff_only()).unwrap();
    for (k, tau) in out.log.tau.iter().enumerate() {
        let t = k as f64 * 2.5e-3;
        for j in 0..2 {
            let want = u[j] * (1.0 - (-t / t_lag[j]).exp());
            assert!(
                (tau[j] - want).abs() <= 1e-12 * u[j].abs(),
                "k {k} joint {j}: {} vs {want}",
                tau[j]
            );
        }
    }
}

#[test]
fn amplifier_gain_scales_the_delivered_torque() {
    let mut rig = Rig::<2>::default();
    rig.joints[0].amplifier_gain = 0.9;
    rig.joints[1].amplifier_gain = 1.1;
    let plan = holding_plan(sampled()).with_rig(rig).unwrap();
    let u = TwoLinkArm::new(TwoLinkParams::paper()).gravity(&Vector::<2>::new(0.3, -0.2));
    let out = plan.run(&ff_only()).unwrap();
    assert_eq!(out.log.tau[3][0], 0.9 * u[0]);
    assert_eq!(out.log.tau[3][1], 1.1 * u[1]);
}

#[test]
fn the_controller_sees_the_encoder_counts() {
    // A PD law with Kp = 1 and no damping on a resting, balanced arm (gravity off) sees
    // e = qd - y; with the desired pose q0 and an encoder, the command is
    // q0 - D floor((q0 - offset) / D), computed here in integer counts.
    let mut p = TwoLinkParams::paper().without_coulomb();
    p.g = 0.0;
    let q0 = [0.123_456_789, -0.987_654_321];
    let hold = |q: f64| QuinticJoint::new(q, q + 1.0, 100.0, 101.0).unwrap();
    let plan = SimPlan::new(
        TwoLinkArm::new(p.clone()),
        Box::new(TwoLinkArm::new(p)),
        Box::new(Quintic {
            joints: [hold(q0[0]), hold(q0[1])],
        }),
        SimConfig {
            q0: Vector::<2>::from(q0),
            duration: 0.01,
            steady_state_start: 0.0,
            ..sampled()
        },
    )
    .unwrap();
    let counts = [1_024_000u64, 4096];
    let offset = [0.0, 0.01];
    let mut rig = Rig::<2>::default();
    for j in 0..2 {
        rig.joints[j].encoder = Some(Encoder {
            counts_per_rev: counts[j],
            rounding: Rounding::Floor,
        });
        rig.joints[j].offset_rad = offset[j];
    }
    let plan = plan.with_rig(rig).unwrap();
    let out = plan
        .run(&PdFf::new(Vector::<2>::new(1.0, 1.0), Vector::<2>::zeros()))
        .unwrap();
    for j in 0..2 {
        let d = std::f64::consts::TAU / counts[j] as f64;
        // Integer count: the largest n with n D <= q0 - offset.
        let x = q0[j] - offset[j];
        let mut n = (x / d) as i64 - 2;
        while ((n + 1) as f64) * d <= x {
            n += 1;
        }
        let y = n as f64 * d;
        assert!((out.log.tau[0][j] - (q0[j] - y)).abs() < 1e-15, "joint {j}");
        // Metrics from measured positions: the logged position is the reading.
        assert_eq!(out.log.q[0][j], y);
    }
}

#[test]
fn noise_is_seeded_and_friction_laws_act() {
    let mut rig = Rig::<2> {
        noise_seed: 7,
        ..Rig::default()
    };
    rig.joints[0].noise_std_rad = 1e-4;
    rig.joints[0].velocity = VelocityEstimator::FilteredDifference {
        cutoff_rad_s: 200.0,
    };
    let a = with(rig.clone()).metrics(&paper_sfc()).unwrap();
    let b = with(rig.clone()).metrics(&paper_sfc()).unwrap();
    assert_eq!(a, b);
    rig.noise_seed = 8;
    let c = with(rig).metrics(&paper_sfc()).unwrap();
    assert_ne!(a, c);
    assert!(a.joints[0].rms_torque_increment_nm.unwrap() > 0.0);

    // A friction law equal to the plant's symmetric Coulomb level, on a plant without it,
    // gives the plant with it (same sgn model, one subtraction apart).
    let fc = TwoLinkParams::paper().fc;
    let mut rig = Rig::<2>::default();
    for (j, fc) in rig.joints.iter_mut().zip(fc) {
        j.friction = Some(Friction {
            coulomb_positive_nm: fc,
            coulomb_negative_nm: fc,
            stribeck: None,
            smooth_velocity_rad_s: None,
        });
    }
    let with_law = plan_with(false, SimConfig::paper())
        .unwrap()
        .with_rig(rig)
        .unwrap();
    assert!(with_law.has_rig());
    let native = plan_with(true, SimConfig::paper()).unwrap();
    let x = with_law.metrics(&paper_pd()).unwrap();
    let y = native.metrics(&paper_pd()).unwrap();
    for (p, q) in x.joints.iter().zip(&y.joints) {
        assert!((p.rms_error_deg - q.rms_error_deg).abs() < 1e-9 * q.rms_error_deg);
    }
}

#[test]
fn rig_settings_are_validated() {
    let field = |r: Result<SimPlan<TwoLinkArm, 2>, SimError>| match r {
        Err(SimError::InvalidConfig { field, .. }) => field,
        Err(e) => panic!("{e}"),
        Ok(_) => panic!("accepted"),
    };
    let mut r = Rig::<2>::default();
    r.joints[1].encoder = Some(Encoder {
        counts_per_rev: 1000,
        rounding: Rounding::Floor,
    });
    // Sensing in a continuous-controller scenario.
    assert_eq!(
        field(plan_with(true, SimConfig::paper()).unwrap().with_rig(r)),
        "rig"
    );
    let bad = [
        Rig {
            delay_samples: -1.0,
            ..Rig::default()
        },
        Rig {
            delay_samples: 0.5,
            ..Rig::default()
        },
        Rig {
            delay_samples: 1e15,
            ..Rig::default()
        },
        Rig {
            joints: [
                JointRig {
                    amplifier_gain: 0.0,
                    ..JointRig::default()
                },
                JointRig::default(),
            ],
            ..Rig::default()
        },
        Rig {
            joints: [
                JointRig::default(),
                JointRig {
                    dac_bits: Some(0),
                    ..JointRig::default()
                },
            ],
            ..Rig::default()
        },
    ];
    let fields = [
        "rig.delay_samples",
        "rig.delay_samples",
        "rig.delay_samples",
        "rig.amplifier_gain",
        "rig.dac_bits",
    ];
    for (r, f) in bad.into_iter().zip(fields) {
        assert_eq!(field(plan_with(true, sampled()).unwrap().with_rig(r)), f);
    }
}
