//! The commanded torque's RMS excess over the limit (`JointMetrics::rms_excess_ratio`) in a
//! closed-form case, a constant command, through the scalar loop, every lockstep loop, and a
//! rig whose delay line holds the first command back.

use robot::{ExpSine, TwoLinkArm, TwoLinkParams, Vector};
use sim::batch::{BatchPlan, Simd};
use sim::testing::ConstantGravity;
use sim::{ControllerMode, Metrics, PdFf, Rig, SimConfig, SimPlan};

/// The paper's arm driven by the constant command under limits (40, 25) N m.
fn plan(mode: ControllerMode) -> SimPlan<TwoLinkArm, 2> {
    SimPlan::new(
        TwoLinkArm::new(TwoLinkParams::paper()),
        // Gravity (60, -20) N m and nothing else: the feedforward is that constant.
        Box::new(ConstantGravity([60.0, -20.0])),
        Box::new(ExpSine::paper()),
        SimConfig {
            torque_limits: Vector::<2>::new(40.0, 25.0),
            mode,
            ..SimConfig::paper()
        },
    )
    .unwrap()
}

/// Zero gains: the command is the feedforward alone.
fn ff_only() -> PdFf<2> {
    PdFf::new(Vector::<2>::zeros(), Vector::<2>::zeros())
}

/// Every lockstep loop gives the scalar bits `m` of `ff_only` on `p`, this figure included.
fn every_lockstep_loop_gives(p: &SimPlan<TwoLinkArm, 2>, m: &Metrics<2>) {
    let c = ff_only();
    for isa in [Simd::Portable, Simd::Avx2, Simd::Avx512] {
        let bp = BatchPlan::new(p).with_simd(isa);
        assert!(bp.is_lockstep());
        for r in bp.metrics_lanes::<4, _>(&[&c, &c]) {
            assert_eq!(&r.unwrap(), m, "{isa:?}");
        }
    }
}

#[test]
fn a_constant_command_above_the_limit() {
    // Joint 1 commands 60 N m against 40 at all 4001 samples: excess 20 N m throughout,
    // RMS 20, relative 20 / 40 = 0.5, every sample saturated. Joint 2 (|-20| < 25): none.
    let p = plan(ControllerMode::Continuous);
    let m = p.metrics(&ff_only()).unwrap();
    assert!((m.joints[0].rms_excess_ratio - 0.5).abs() < 1e-15);
    assert_eq!(m.joints[0].saturated_fraction, 1.0);
    assert_eq!(m.joints[0].max_abs_torque, 40.0);
    assert_eq!(m.joints[1].rms_excess_ratio, 0.0);
    assert_eq!(m.joints[1].saturated_fraction, 0.0);
    every_lockstep_loop_gives(&p, &m);
}

#[test]
fn a_rig_delay_holds_the_excess_back() {
    // Sampled at 10 ms (4 steps of 2.5 ms), the command applied 2 samples = 8 steps late:
    // before k = 8 the actuator has no command (u = 0), from then on 60 N m. Excess 20 N m
    // at 4001 - 8 = 3993 samples: RMS 20 sqrt(3993 / 4001), relative to 40.
    let rig = Rig::<2> {
        delay_samples: 2.0,
        ..Rig::<2>::default()
    };
    let p = plan(ControllerMode::Sampled { period: 0.01 })
        .with_rig(rig)
        .unwrap();
    let m = p.metrics(&ff_only()).unwrap();
    let want = 20.0 * (3993.0_f64 / 4001.0).sqrt() / 40.0;
    assert!((m.joints[0].rms_excess_ratio - want).abs() < 1e-15);
    assert!((m.joints[0].saturated_fraction - 3993.0 / 4001.0).abs() < 1e-15);
    assert_eq!(m.joints[1].rms_excess_ratio, 0.0);
    every_lockstep_loop_gives(&p, &m);
}
