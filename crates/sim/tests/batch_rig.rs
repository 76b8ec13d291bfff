//! The lockstep batch with a rig (docs/rig.md §9.3) equals the scalar `SimPlan::metrics`
//! (the 2-DOF rig fast path) per candidate, bitwise: paper-rig-like rigs with noise, a
//! delay, amplifier gains != 1, a D/A converter and a lag; both position sources; controller
//! periods of one and two steps; SFC+ff, PD+ff and per-lane laws; diverging lanes; every
//! instruction set the processor has, 2, 4 and 8 lanes, every chunk remainder.

use robot::{ExpSine, TwoLinkArm, TwoLinkParams, Vector};
use sim::batch::{BatchPlan, Simd};
use sim::rig::{Encoder, Friction, PositionSource, Rounding, VelocityEstimator};
use sim::{Controller, ControllerMode, Metrics, PdFf, Rig, SfcFf, SimConfig, SimError, SimPlan};

#[path = "../benches/common/mod.rs"]
#[allow(dead_code)]
mod common;
use common::sfc;

/// The paper rig's plant (joint-1 Coulomb 17.925 N m, fixtures/paper-rig) under the
/// paper's protocol with a controller sampled every `period` s, and `rig`.
fn rig_plan(period: f64, rig: Rig<2>) -> SimPlan<TwoLinkArm, 2> {
    let mut p = TwoLinkParams::paper();
    p.fc[0] = 17.925;
    SimPlan::new(
        TwoLinkArm::new(p),
        Box::new(TwoLinkArm::new(TwoLinkParams::paper())),
        Box::new(ExpSine::paper()),
        SimConfig {
            mode: ControllerMode::Sampled { period },
            ..SimConfig::paper()
        },
    )
    .unwrap()
    .with_rig(rig)
    .unwrap()
}

/// The rig of fixtures/paper-rig/scenario.json: encoders of 1,024,000 and 655,360 counts
/// (floor), filtered-difference velocities at 200 rad/s, metrics from the measured positions.
fn paper_rig() -> Rig<2> {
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

/// A robust variant of the paper rig: seeded noise, a delay of one sample, amplifier gains
/// 0.93 and 1.07, a 16-bit D/A converter on joint 1, a 1 ms lag on joint 2.
fn busy_rig() -> Rig<2> {
    let mut rig = paper_rig();
    rig.delay_samples = 1.0;
    rig.noise_seed = 42;
    for j in &mut rig.joints {
        j.noise_std_rad = 2e-5;
    }
    rig.joints[0].amplifier_gain = 0.93;
    rig.joints[1].amplifier_gain = 1.07;
    rig.joints[0].dac_bits = Some(16);
    rig.joints[1].lag_time_constant_s = 1e-3;
    rig
}

/// The other branches: true positions for the metrics, an offset, exact velocity on
/// joint 2, lags on both joints, a D/A converter on joint 2.
fn true_source_rig() -> Rig<2> {
    let mut rig = busy_rig();
    rig.metrics_from = PositionSource::True;
    rig.delay_samples = 0.5;
    rig.joints[0].offset_rad = 0.01;
    rig.joints[1].encoder = None;
    rig.joints[1].velocity = VelocityEstimator::Exact {};
    rig.joints[0].lag_time_constant_s = 4e-3;
    rig.joints[1].dac_bits = Some(12);
    rig
}

/// The plans: (period, rig).
fn plans() -> Vec<SimPlan<TwoLinkArm, 2>> {
    vec![
        rig_plan(2.5e-3, paper_rig()),
        rig_plan(2.5e-3, busy_rig()),
        // delay 0.5 samples of two steps: one step.
        rig_plan(5e-3, true_source_rig()),
    ]
}

/// The paper's SFC+ff scaled by `s` (supports and singletons).
fn scaled_sfc(s: f64) -> SfcFf<2> {
    let m = |a: [f64; 3]| a.map(|x| x * s);
    SfcFf::new([
        sfc(
            m([6.518, 53.77, 125.5]),
            m([122.2, 138.5, 871.8]),
            [82.29 * s, 204.5 * s],
        ),
        sfc(
            m([5.982, 36.67, 163.5]),
            m([153.8, 318.7, 1016.0]),
            [15.0 * s, 180.0 * s],
        ),
    ])
}

fn same(a: &[Result<Metrics<2>, SimError>], b: &[Result<Metrics<2>, SimError>], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        // Bitwise equal (PartialEq of f64; NaN never occurs in finished metrics).
        assert_eq!(x, y, "{what}: candidate {i}");
    }
}

/// Every lockstep entry point on `cs[..len]` for every length, lane count and instruction
/// set, against `scalar`.
fn check_all<C: sim::batch::BatchController + ?Sized>(
    plan: &SimPlan<TwoLinkArm, 2>,
    cs: &[&C],
    scalar: &[Result<Metrics<2>, SimError>],
) {
    for len in 0..=cs.len() {
        let refs = &cs[..len];
        same(&plan.metrics_batch(refs), &scalar[..len], "metrics_batch");
        for isa in [Simd::Portable, Simd::Avx2, Simd::Avx512] {
            let p = BatchPlan::new(plan).with_simd(isa);
            assert!(p.is_lockstep() && p.simd() <= isa);
            let what = format!("{isa:?}, length {len}");
            same(&p.metrics_lanes::<2, _>(refs), &scalar[..len], &what);
            same(&p.metrics_lanes::<4, _>(refs), &scalar[..len], &what);
            same(&p.metrics_lanes::<8, _>(refs), &scalar[..len], &what);
            same(&p.metrics_batch(refs), &scalar[..len], &what);
        }
    }
}

#[test]
fn rig_batches_equal_scalar_metrics_bitwise() {
    let cands: Vec<SfcFf<2>> = (0..9).map(|i| scaled_sfc(0.6 + 0.07 * i as f64)).collect();
    let refs: Vec<&SfcFf<2>> = cands.iter().collect();
    for plan in plans() {
        let bp = BatchPlan::new(&plan);
        assert!(bp.is_lockstep());
        assert_eq!(bp.simd(), Simd::detected());
        let scalar: Vec<_> = cands.iter().map(|c| plan.metrics(c)).collect();
        for m in &scalar {
            let m = m.as_ref().unwrap();
            assert!(m
                .joints
                .iter()
                .all(|j| j.rms_torque_increment_nm.unwrap() > 0.0));
        }
        // The candidates differ, so lanes cannot be swapped unnoticed.
        assert_ne!(scalar[0], scalar[1]);
        check_all(&plan, &refs, &scalar);
    }
}

#[test]
fn rig_batches_of_pd_laws_with_diverging_lanes() {
    // A NaN gain gives NaN commands: those lanes diverge once the command arrives, the
    // others go on unchanged.
    let good = PdFf::new(
        Vector::<2>::new(70.7137, 41.7283),
        Vector::<2>::new(11.1162, 4.377),
    );
    let stiff = PdFf::new(Vector::<2>::new(700.0, 90.0), Vector::<2>::new(60.0, 10.0));
    let nan = PdFf::new(Vector::<2>::new(f64::NAN, 9.5), Vector::<2>::new(16.0, 4.0));
    let cs = [
        &good, &nan, &stiff, &good, &stiff, &good, &nan, &good, &stiff,
    ];
    for plan in plans() {
        let scalar: Vec<_> = cs.iter().map(|c| plan.metrics(*c)).collect();
        assert!(
            matches!(scalar[1], Err(SimError::Diverged { .. })),
            "{:?}",
            scalar[1]
        );
        assert!(scalar[0].is_ok() && scalar[2].is_ok());
        check_all(&plan, &cs, &scalar);
        // A chunk whose lanes all diverge ends early.
        let all = [&nan; 8];
        let scalar: Vec<_> = all.iter().map(|c| plan.metrics(*c)).collect();
        check_all(&plan, &all, &scalar);
    }
}

/// A PD law that turns NaN once joint 1's error falls below a threshold (rad).
struct Blows(f64);
impl Controller<2> for Blows {
    fn feedback(&self, e: &Vector<2>, ed: &Vector<2>) -> Vector<2> {
        if e[0].abs() < self.0 {
            Vector::<2>::new(f64::NAN, 0.0)
        } else {
            Vector::<2>::new(100.0 * e[0] + 20.0 * ed[0], 20.0 * e[1] + 5.0 * ed[1])
        }
    }
}

#[test]
fn rig_batches_of_mixed_laws_lane_by_lane() {
    let pd = PdFf::new(
        Vector::<2>::new(70.7137, 41.7283),
        Vector::<2>::new(11.1162, 4.377),
    );
    let s = scaled_sfc(1.0);
    let s2 = scaled_sfc(0.8);
    let late = Blows(0.05);
    let cs: Vec<&dyn Controller<2>> = vec![&pd, &s, &late, &s2, &pd, &s];
    for plan in plans() {
        let scalar: Vec<_> = cs.iter().map(|c| plan.metrics(*c)).collect();
        assert!(
            matches!(scalar[2], Err(SimError::Diverged { t, .. }) if t > 0.1),
            "{:?}",
            scalar[2]
        );
        check_all(&plan, &cs, &scalar);
    }
}

#[test]
fn rigs_with_friction_laws_fall_back_to_scalar() {
    let mut rig = busy_rig();
    rig.joints[0].friction = Some(Friction {
        coulomb_positive_nm: 17.0,
        coulomb_negative_nm: 19.0,
        stribeck: None,
        smooth_velocity_rad_s: None,
    });
    let plan = rig_plan(2.5e-3, rig);
    assert!(!BatchPlan::new(&plan).is_lockstep());
    let cands: Vec<SfcFf<2>> = (0..3).map(|i| scaled_sfc(0.8 + 0.1 * i as f64)).collect();
    let refs: Vec<&SfcFf<2>> = cands.iter().collect();
    let scalar: Vec<_> = cands.iter().map(|c| plan.metrics(c)).collect();
    same(&plan.metrics_batch(&refs), &scalar, "fallback");
}
