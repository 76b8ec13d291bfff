//! The SIMD lockstep loop (and its no-SIMD fallback) against the scalar simulator off the
//! paper's path:
//! negative and zero initial errors, steady-state windows at 0 and at the end, infinite and
//! tiny torque limits, maps of widths 3, 8 and 0 (minimum inference) in one chunk, and lanes
//! that diverge in mid-run; every instruction set the processor has, 4 and 8 lanes.

use robot::{ExpSine, TwoLinkArm, TwoLinkParams, Vector};
use sim::batch::{BatchPlan, Simd};
use sim::{Metrics, PdFf, SfcFf, SimConfig, SimError, SimPlan};

fn plan(cfg: SimConfig<2>) -> SimPlan<TwoLinkArm, 2> {
    let p = TwoLinkParams::paper();
    SimPlan::new(
        TwoLinkArm::new(p.clone()),
        Box::new(TwoLinkArm::new(p)),
        Box::new(ExpSine::paper()),
        cfg,
    )
    .unwrap()
}

fn sfc_map(
    inf: sfc::Inference,
    fam: sfc::Family,
    x1: Vec<f64>,
    x2: Vec<f64>,
    y: Vec<f64>,
    rules: Vec<Vec<i32>>,
) -> sfc::Sfc {
    sfc::Sfc::new(sfc::SfcSpec {
        family: fam,
        inference: inf,
        x1_supports: x1,
        x2_supports: x2,
        singletons: y,
        rules,
    })
    .unwrap()
}

fn paper_sfc(s: f64, inf: sfc::Inference) -> SfcFf<2> {
    let m = |a: &[f64]| a.iter().map(|x| x * s).collect::<Vec<_>>();
    SfcFf::new([
        sfc_map(
            inf,
            sfc::Family::Trapezoidal,
            m(&[6.518, 53.77, 125.5]),
            m(&[122.2, 138.5, 871.8]),
            vec![82.29 * s, 204.5 * s],
            sfc::paper_rule_table(),
        ),
        sfc_map(
            inf,
            sfc::Family::Trapezoidal,
            m(&[5.982, 36.67, 163.5]),
            m(&[153.8, 318.7, 1016.0]),
            vec![15.0 * s, 180.0 * s],
            sfc::paper_rule_table(),
        ),
    ])
}

/// m1 = 3 trapezoidal on x1 (5 breakpoints -> width 8).
fn wide_sfc(s: f64) -> SfcFf<2> {
    let rules: Vec<Vec<i32>> = (-2..=2)
        .map(|l2: i32| (-3..=3).map(|l1: i32| (l1 + l2).clamp(-3, 3)).collect())
        .collect();
    let j = |a: f64, b: f64| {
        sfc_map(
            sfc::Inference::Product,
            sfc::Family::Trapezoidal,
            vec![2.0 * s, 10.0 * s, 30.0 * s, 60.0 * s, 120.0 * s],
            vec![100.0 * s, 200.0 * s, 800.0 * s],
            vec![a * s, b * s, 1.5 * b * s],
            rules.clone(),
        )
    };
    SfcFf::new([j(60.0, 150.0), j(10.0, 14.0)])
}

fn same(a: &[Result<Metrics<2>, SimError>], b: &[Result<Metrics<2>, SimError>], what: &str) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x, y, "{what}: candidate {i}");
    }
}

fn all_isas<C: sim::batch::LockstepLaw<2> + ?Sized>(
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

#[test]
fn configs_edge() {
    let sf: Vec<SfcFf<2>> = (0..11)
        .map(|i| paper_sfc(0.5 + 0.09 * i as f64, sfc::Inference::Product))
        .collect();
    let refs: Vec<&SfcFf<2>> = sf.iter().collect();
    let mut cfgs = vec![];
    let mut c = SimConfig::paper();
    c.duration = 3.0;
    c.steady_state_start = 0.0;
    cfgs.push(("ss0", c));
    let mut c = SimConfig::paper();
    c.duration = 3.0;
    c.steady_state_start = 3.0;
    cfgs.push(("ssend", c));
    let mut c = SimConfig::paper();
    c.duration = 3.0;
    c.steady_state_start = 1.0;
    c.q0 = Vector::<2>::new(2.5, 2.9);
    c.qd0 = Vector::<2>::new(-1.0, 3.0);
    cfgs.push(("e0neg", c));
    let mut c = SimConfig::paper();
    c.duration = 3.0;
    c.steady_state_start = 1.0;
    c.q0 = Vector::<2>::new(std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
    cfgs.push(("e0zero", c));
    let mut c = SimConfig::paper();
    c.duration = 3.0;
    c.steady_state_start = 1.0;
    c.q0 = Vector::<2>::new(std::f64::consts::FRAC_PI_2, 0.0);
    cfgs.push(("e0zero1", c));
    let mut c = SimConfig::paper();
    c.duration = 3.0;
    c.steady_state_start = 1.0;
    c.torque_limits = Vector::<2>::new(f64::INFINITY, f64::INFINITY);
    cfgs.push(("inflim", c));
    let mut c = SimConfig::paper();
    c.duration = 3.0;
    c.steady_state_start = 1.0;
    c.torque_limits = Vector::<2>::new(5.0, 0.5);
    cfgs.push(("tiny lim", c));
    for (name, c) in cfgs {
        let p = plan(c);
        all_isas(&p, &refs, name);
        // The tiny limits clip: the commanded torque's excess is compared with bits too.
        if name == "tiny lim" {
            let m = p.metrics(refs[0]).unwrap();
            assert!(m.joints.iter().all(|j| j.rms_excess_ratio > 0.0));
        }
    }
}

#[test]
fn widths_in_loop() {
    let mut c = SimConfig::paper();
    c.duration = 3.0;
    c.steady_state_start = 1.0;
    let p = plan(c);
    let mut v = vec![];
    for i in 0..5 {
        v.push(paper_sfc(0.6 + 0.1 * i as f64, sfc::Inference::Product));
        v.push(wide_sfc(0.7 + 0.1 * i as f64));
    }
    v.push(paper_sfc(1.0, sfc::Inference::Minimum));
    v.push(paper_sfc(0.8, sfc::Inference::Product));
    let refs: Vec<&SfcFf<2>> = v.iter().collect();
    all_isas(&p, &refs, "widths");
}

#[test]
fn mid_run_divergence() {
    let mut c = SimConfig::paper();
    c.duration = 3.0;
    c.steady_state_start = 1.0;
    c.torque_limits = Vector::<2>::new(f64::INFINITY, f64::INFINITY);
    let p = plan(c);
    let good = sim::testing::paper_pd();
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
