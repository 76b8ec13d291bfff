//! The SIMD and portable lockstep loops against the scalar simulator off the paper's path:
//! negative and zero initial errors, steady-state windows at 0 and at the end, infinite and
//! tiny torque limits, maps of widths 3, 8 and 0 (minimum inference) in one chunk, and lanes
//! that diverge in mid-run; every instruction set the processor has, 4 and 8 lanes.

mod common;

use common::{paper_pd, plan_with, scaled_paper_sfc};
use plant::batch::{BatchPlan, Simd};
use plant::{Metrics, PdFf, SfcFf, SimConfig, SimError, SimPlan, TwoLinkArm, Vector};

/// m1 = 3 trapezoidal on x1 (5 breakpoints -> width 8).
fn wide_sfc(s: f64) -> SfcFf<2> {
    let rules: Vec<Vec<i32>> = (-2..=2)
        .map(|l2: i32| (-3..=3).map(|l1: i32| (l1 + l2).clamp(-3, 3)).collect())
        .collect();
    let j = |a: f64, b: f64| {
        sfc::Sfc::new(sfc::SfcSpec {
            family: sfc::Family::Trapezoidal,
            inference: sfc::Inference::Product,
            x1_supports: vec![2.0 * s, 10.0 * s, 30.0 * s, 60.0 * s, 120.0 * s],
            x2_supports: vec![100.0 * s, 200.0 * s, 800.0 * s],
            singletons: vec![a * s, b * s, 1.5 * b * s],
            rules: rules.clone(),
        })
        .unwrap()
    };
    SfcFf::new([j(60.0, 150.0), j(10.0, 14.0)])
}

fn same(a: &[Result<Metrics<2>, SimError>], b: &[Result<Metrics<2>, SimError>], what: &str) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x, y, "{what}: candidate {i}");
    }
}

fn all_isas<C: plant::batch::BatchController + ?Sized>(
    p: &SimPlan<TwoLinkArm, 2>,
    cs: &[&C],
    what: &str,
) {
    let scalar: Vec<_> = cs.iter().map(|c| p.metrics(*c)).collect();
    for isa in [Simd::Portable, Simd::Avx2, Simd::Avx512] {
        let bp = BatchPlan::new(p).with_simd(isa);
        assert!(bp.is_lockstep());
        same(
            &bp.metrics_lanes::<4, _>(cs),
            &scalar,
            &format!("{what} {isa:?} K4"),
        );
        same(
            &bp.metrics_lanes::<8, _>(cs),
            &scalar,
            &format!("{what} {isa:?} K8"),
        );
    }
}

/// The paper's configuration cut to 3 s, the steady-state window from `steady_state_start` s.
fn three_seconds(steady_state_start: f64) -> SimConfig<2> {
    SimConfig {
        duration: 3.0,
        steady_state_start,
        ..SimConfig::paper()
    }
}

/// [`three_seconds`] from 1 s with unlimited torque.
fn unlimited() -> SimConfig<2> {
    SimConfig {
        torque_limits: Vector::<2>::new(f64::INFINITY, f64::INFINITY),
        ..three_seconds(1.0)
    }
}

#[test]
fn configs_edge() {
    let sf: Vec<SfcFf<2>> = (0..11)
        .map(|i| scaled_paper_sfc(0.5 + 0.09 * i as f64, sfc::Inference::Product))
        .collect();
    let refs: Vec<&SfcFf<2>> = sf.iter().collect();
    let half_pi = std::f64::consts::FRAC_PI_2;
    let cfgs = [
        ("ss0", three_seconds(0.0)),
        ("ssend", three_seconds(3.0)),
        (
            "e0neg",
            SimConfig {
                q0: Vector::<2>::new(2.5, 2.9),
                qd0: Vector::<2>::new(-1.0, 3.0),
                ..three_seconds(1.0)
            },
        ),
        (
            "e0zero",
            SimConfig {
                q0: Vector::<2>::new(half_pi, half_pi),
                ..three_seconds(1.0)
            },
        ),
        (
            "e0zero1",
            SimConfig {
                q0: Vector::<2>::new(half_pi, 0.0),
                ..three_seconds(1.0)
            },
        ),
        ("inflim", unlimited()),
        (
            "tiny lim",
            SimConfig {
                torque_limits: Vector::<2>::new(5.0, 0.5),
                ..three_seconds(1.0)
            },
        ),
    ];
    for (name, c) in cfgs {
        all_isas(&plan_with(true, c), &refs, name);
    }
}

#[test]
fn widths_in_loop() {
    let p = plan_with(true, three_seconds(1.0));
    let mut v = vec![];
    for i in 0..5 {
        v.push(scaled_paper_sfc(
            0.6 + 0.1 * i as f64,
            sfc::Inference::Product,
        ));
        v.push(wide_sfc(0.7 + 0.1 * i as f64));
    }
    v.push(scaled_paper_sfc(1.0, sfc::Inference::Minimum));
    v.push(scaled_paper_sfc(0.8, sfc::Inference::Product));
    let refs: Vec<&SfcFf<2>> = v.iter().collect();
    all_isas(&p, &refs, "widths");
}

#[test]
fn mid_run_divergence() {
    let p = plan_with(true, unlimited());
    let good = paper_pd();
    let mut laws = vec![];
    for i in 0..11 {
        if i % 3 == 1 {
            let g = [-30.0, -60.0, -120.0, -250.0][i % 4];
            laws.push(PdFf::new(
                Vector::<2>::new(100.0, 20.0),
                Vector::<2>::new(g, g / 10.0),
            ));
        } else {
            laws.push(PdFf::new(good.kp * (1.0 + 0.1 * i as f64), good.kv));
        }
    }
    let refs: Vec<&PdFf<2>> = laws.iter().collect();
    let scalar: Vec<_> = refs.iter().map(|c| p.metrics(*c)).collect();
    // Negative damping with unlimited torque: those lanes blow up part of the way through
    // (not at the first step), the others finish.
    let mut diverged = 0;
    for (i, r) in scalar.iter().enumerate() {
        match r {
            Err(SimError::Diverged { t, .. }) => {
                assert!(i % 3 == 1 && *t > 0.01, "candidate {i} diverged at {t} s");
                diverged += 1;
            }
            Err(e) => panic!("candidate {i}: {e}"),
            Ok(_) => assert!(i % 3 != 1, "candidate {i} should diverge"),
        }
    }
    assert_eq!(diverged, 4);
    all_isas(&p, &refs, "diverge");
}
