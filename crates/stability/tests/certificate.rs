//! Tests of the certificate module against closed forms and independent checks.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot::{ExpSine, RobotModel, Trajectory, TwoLinkArm, TwoLinkParams, Vector};
use stability::{
    h_full, k_dh_two_link, robot_constants, sensitivity, theorem1, Estimate, Extremum,
    RobotConstants, SamplingSettings, SfcConstants,
};

fn settings() -> SamplingSettings {
    SamplingSettings {
        samples: 3000,
        seed: 7,
        refine_starts: 4,
        refine_iters: 200,
    }
}

fn paper_constants() -> RobotConstants {
    let arm = TwoLinkArm::new(TwoLinkParams::paper());
    robot_constants(&arm, &ExpSine::paper(), 10.0, &settings()).unwrap()
}

#[test]
fn mass_matrix_extremes_and_k_c1_match_closed_forms() {
    let p = TwoLinkParams::paper();
    let rc = paper_constants();
    // Closed form: M depends on q2 only; eigenvalues of [[a + 2b c, d + b c], [d + b c, d]].
    let a = p.m1 * p.lc1.powi(2) + p.m2 * (p.l1.powi(2) + p.lc2.powi(2)) + p.i1 + p.i2;
    let b = p.m2 * p.l1 * p.lc2;
    let d = p.m2 * p.lc2.powi(2) + p.i2;
    let (mut lmin, mut lmax) = (f64::INFINITY, 0.0_f64);
    for i in 0..=200_000 {
        let c = (std::f64::consts::PI * f64::from(i) / 200_000.0).cos();
        let (m11, m12, m22) = (a + 2.0 * b * c, d + b * c, d);
        let mid = 0.5 * (m11 + m22);
        let rad = (0.25 * (m11 - m22).powi(2) + m12 * m12).sqrt();
        lmin = lmin.min(mid - rad);
        lmax = lmax.max(mid + rad);
    }
    assert!(
        (rc.lambda_min_m.value / lmin - 1.0).abs() < 1e-8,
        "{} vs {lmin}",
        rc.lambda_min_m.value
    );
    assert!(
        (rc.lambda_max_m.value / lmax - 1.0).abs() < 1e-8,
        "{} vs {lmax}",
        rc.lambda_max_m.value
    );
    assert_eq!(rc.lambda_min_m.extremum, Extremum::Min);
    // k_C1 = b * max over unit x of sigma_max([[-x2, -(x1 + x2)], [x1, 0]]).
    let mut k = 0.0_f64;
    for i in 0..200_000 {
        let th = std::f64::consts::PI * f64::from(i) / 200_000.0;
        let (x1, x2) = (th.cos(), th.sin());
        let (k11, k12, k21) = (-x2, -(x1 + x2), x1);
        // sigma_max^2 = largest eigenvalue of K^T K.
        let (p11, p12, p22) = (k11 * k11 + k21 * k21, k11 * k12, k12 * k12);
        let mid = 0.5 * (p11 + p22);
        let s2 = mid + (0.25 * (p11 - p22).powi(2) + p12 * p12).sqrt();
        k = k.max(s2.sqrt());
    }
    assert!(
        (rc.k_c1.value / (b * k) - 1.0).abs() < 1e-7,
        "{} vs {}",
        rc.k_c1.value,
        b * k
    );
    assert_eq!((rc.lambda_min_fv, rc.lambda_max_fv), (0.175, 2.288));
}

#[test]
fn trajectory_velocity_norm_matches_a_dense_scan() {
    let rc = paper_constants();
    let traj = ExpSine::paper();
    let dense = (0..=1_000_000)
        .map(|i| traj.eval(1e-5 * f64::from(i)).qd.norm())
        .fold(0.0, f64::max);
    assert!(
        rc.qd_dot_max.value >= dense * (1.0 - 1e-9),
        "{} < {dense}",
        rc.qd_dot_max.value
    );
    assert!(rc.qd_dot_max.value <= dense * (1.0 + 1e-6));
    assert!((rc.k_h1 - rc.k_c1.value * rc.qd_dot_max.value).abs() < 1e-15);
}

#[test]
fn inequality_10_holds_at_random_points() {
    // Independent of the split used to compute k_h1, k_h2: the full h of (7).
    let rc = paper_constants();
    let arm = TwoLinkArm::new(TwoLinkParams::paper());
    let traj = ExpSine::paper();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut worst = 0.0_f64;
    for _ in 0..20_000 {
        let t = rng.gen_range(0.0..10.0);
        let s = 10f64.powf(rng.gen_range(-3.0..1.0));
        let e = Vector::<2>::new(rng.gen_range(-s..s), rng.gen_range(-s..s));
        let ed = Vector::<2>::new(rng.gen_range(-10.0..10.0), rng.gen_range(-10.0..10.0));
        let lhs = h_full(&arm, &traj, t, &e, &ed).norm();
        let rhs = rc.k_h1 * ed.norm() + rc.k_h2.value * e.map(f64::tanh).norm();
        worst = worst.max(lhs / rhs);
    }
    assert!(worst <= 1.0 + 1e-6, "ratio {worst}");
    assert!(worst > 0.3, "the bound should not be vacuous: {worst}");
}

#[test]
fn constants_are_deterministic_and_serialisable() {
    let a = paper_constants();
    let b = paper_constants();
    assert_eq!(a, b);
    let json = serde_json::to_string(&a).unwrap();
    let back: RobotConstants = serde_json::from_str(&json).unwrap();
    assert_eq!(back, a);
}

fn est(v: f64) -> Estimate {
    Estimate {
        value: v,
        extremum: Extremum::Max,
        samples: 1,
        refine_evaluations: 0,
        at: vec![],
    }
}

fn synthetic(k_c1: f64, k_h1: f64, k_h2: f64, fv: (f64, f64)) -> RobotConstants {
    RobotConstants {
        n: 2,
        lambda_min_m: est(1.0),
        lambda_max_m: est(4.0),
        k_c1: est(k_c1),
        qd_dot_max: est(if k_c1 > 0.0 { k_h1 / k_c1 } else { 0.0 }),
        k_h1,
        k_h2: est(k_h2),
        lambda_min_fv: fv.0,
        lambda_max_fv: fv.1,
        t_span: [0.0, 1.0],
    }
}

/// SFC constants lmin{A} = `a`, lmin{B} = `b`, lmax{Z} = `z`, lmax{R} = `r`.
fn sfc_constants(a: f64, b: f64, z: f64, r: Option<f64>) -> SfcConstants {
    SfcConstants {
        lambda_min_a: a,
        lambda_min_b: b,
        lambda_max_z: z,
        lambda_max_r: r,
    }
}

/// Round SFC constants of the size of the paper's (the sfc crate computes the real ones):
/// verdicts with them depend only on the arm.
fn paper_sized_sfc() -> SfcConstants {
    sfc_constants(15.0, 24.0, 61.0, Some(1600.0))
}

#[test]
fn theorem1_by_hand() {
    // k_C1 = k_h1 = k_h2 = 0: (71) is Fv > 4 gamma and (70) is
    // A > gamma c^2 / (4 (Fv - 4 gamma)) with c = Z + lmax Fv: holds for a small gamma.
    let robot = synthetic(0.0, 0.0, 0.0, (2.0, 3.0));
    let sfc = sfc_constants(5.0, 16.0, 1.0, Some(50.0));
    let r = theorem1(&robot, &sfc);
    assert!((r.gamma_max - 1.0).abs() < 1e-15); // sqrt(1 * 16) / 4
    assert!((r.c - 4.0).abs() < 1e-15 && (r.e - 4.0).abs() < 1e-15);
    assert!(r.certified, "{r:?}");
    let g = r.gamma.unwrap();
    assert!(g > 0.0 && g < 1.0);
    // Recompute both margins by hand at the reported gamma.
    let rhs71 = 4.0 * g;
    let rhs70 = g * 16.0 / (4.0 * (2.0 - 4.0 * g));
    assert!((r.conditions[1].rhs.unwrap() - rhs71).abs() < 1e-12);
    assert!((r.conditions[2].rhs.unwrap() - rhs70).abs() < 1e-12);
    assert!(r.failures.is_empty());
    // With k_h2 = 1 the optimum is interior; compare with a brute-force scan of gamma.
    let robot = synthetic(0.0, 0.0, 1.0, (2.0, 3.0));
    let r = theorem1(&robot, &sfc);
    let worst = |g: f64| {
        let m71 = (2.0 - 4.0 * g) / 2.0;
        let rhs70 = 1.0 + (1.0 + 4.0 * g).powi(2) / (4.0 * g * (2.0 - 4.0 * g));
        let m70 = if 2.0 - 4.0 * g > 0.0 {
            (5.0 - rhs70) / 5.0_f64.max(rhs70)
        } else {
            -1.0
        };
        m71.min(m70)
    };
    let brute = (1..1_000_000)
        .map(|i| worst(f64::from(i) * 1e-6))
        .fold(f64::NEG_INFINITY, f64::max);
    let g = r.gamma.unwrap();
    assert!(
        (worst(g) - brute).abs() < 1e-6,
        "{} vs {brute} at {g}",
        worst(g)
    );
    assert!(g > 0.01 && g < 0.5, "{g}");
    assert!(r.certified);
}

#[test]
fn theorem1_reports_failing_premises() {
    let robot = synthetic(0.1, 3.2, 10.0, (0.175, 2.288));
    let sfc = sfc_constants(50.0, 16.0, 1.0, None);
    let r = theorem1(&robot, &sfc);
    assert!(!r.certified);
    assert!(
        r.failures[0].starts_with("(71) needs lambda_min(Fv) > "),
        "{:?}",
        r.failures
    );
    assert!(
        r.failures[0].contains("k_h1 = 3.2000") && r.failures[0].contains("the arm has 0.1750")
    );
    // Nothing satisfies (71), so gamma goes to the bottom of the interval: rhs -> k_h1.
    assert!(
        (r.conditions[1].rhs.unwrap() - 3.2).abs() < 1e-6,
        "{:?}",
        r.conditions[1]
    );
    assert_eq!(r.conditions[2].rhs, None);
    let json = serde_json::to_string(&r).unwrap();
    assert_eq!(
        serde_json::from_str::<stability::TheoremReport>(&json).unwrap(),
        r
    );
    assert!(r.failures[1].starts_with("(70) cannot hold"));
    assert!(!r.conditions[1].holds && r.conditions[1].margin.unwrap() < -3.0);
    let none = theorem1(
        &robot,
        &SfcConstants {
            lambda_min_b: 0.0,
            ..sfc.clone()
        },
    );
    assert!(none.gamma.is_none() && none.failures[0].starts_with("(72)"));
    let s = sensitivity(&robot, &sfc, &r, 0.1, est(1.0)).unwrap();
    assert!(s.k_sup.is_none());
}

#[test]
fn sensitivity_bound_by_hand() {
    let robot = synthetic(0.0, 0.0, 0.0, (2.0, 3.0));
    let sfc = sfc_constants(5.0, 16.0, 1.0, Some(50.0));
    let th = theorem1(&robot, &sfc);
    let s = sensitivity(&robot, &sfc, &th, 0.1, est(1e-4)).unwrap();
    let (r, k) = (s.radius.unwrap(), s.k_sup.unwrap());
    assert!(k <= r);
    // Recompute (110) at the reported radius and gamma from the matrices written out.
    let g = s.gamma.unwrap();
    let eps = r.tanh() / r;
    let eig = |a: f64, b: f64, d: f64| {
        let m = 0.5 * (a + d);
        let q = (0.25 * (a - d) * (a - d) + b * b).sqrt();
        (m - q, m + q)
    };
    let q1 = eig(0.5 * eps * eps * 16.0, -0.5 * g * 4.0, 0.5).0;
    let q2 = eig(eps * eps * g * 5.0, -0.5 * g * 4.0, 2.0 - 4.0 * g).0;
    let q3 = eig(25.0, 2.0 * g, 2.0).1;
    let lminv = 1.0 / 0.9;
    let expect = 2f64.sqrt() * lminv * 1e-4 * g.max(1.0) / (g * q2) * (q3 / q1).sqrt();
    assert!((k / expect - 1.0).abs() < 1e-12, "{k} vs {expect}");
}

#[test]
fn k_dh_is_zero_without_deviation_and_linear_in_it() {
    let p = TwoLinkParams::paper();
    let traj = ExpSine::paper();
    let s = settings();
    assert!(k_dh_two_link(&p, &traj, 10.0, 0.0, &s).unwrap().value < 1e-12);
    let a = k_dh_two_link(&p, &traj, 10.0, 0.1, &s).unwrap();
    let b = k_dh_two_link(&p, &traj, 10.0, 0.2, &s).unwrap();
    assert!(
        (b.value / a.value - 2.0).abs() < 1e-6,
        "{} {}",
        a.value,
        b.value
    );
    // Hand check at the maximiser: all parameters +10 % scales every term by 1.1, so that
    // vertex gives 0.1 * ||M qdd + C qd + g|| (nominal); k_Dh is at least that.
    let t = a.at[0];
    let pt = traj.eval(t);
    let arm = TwoLinkArm::new(p);
    let f =
        arm.mass_matrix(&pt.q) * pt.qdd + arm.coriolis_times_qd(&pt.q, &pt.qd) + arm.gravity(&pt.q);
    assert!(a.value >= 0.1 * f.norm() * (1.0 - 1e-12));
}

#[test]
fn paper_arm_verdict() {
    // Paper SFC constants are inputs here (the sfc crate computes them); use round values
    // of the right size: the verdict below depends only on the arm.
    let sfc = paper_sized_sfc();
    let rep = stability::certify_two_link(
        &TwoLinkParams::paper(),
        &ExpSine::paper(),
        10.0,
        &sfc,
        Some(0.1),
        &settings(),
    )
    .unwrap();
    assert!(!rep.theorem.certified);
    // (71) can never hold: the arm's smallest viscous coefficient 0.175 is below k_h1.
    assert!(rep.robot.k_h1 > 0.175);
    assert!(
        rep.theorem.failures[0].contains("the arm has 0.1750"),
        "{:?}",
        rep.theorem.failures
    );
    let s = rep.sensitivity.clone().unwrap();
    assert!(s.k_sup.is_none() && s.k_dh.value > 0.0);
    let json = serde_json::to_string(&rep).unwrap();
    assert_eq!(
        serde_json::from_str::<stability::CertificateReport>(&json).unwrap(),
        rep
    );
}

#[test]
fn bad_end_times_and_fractions_are_errors_not_panics() {
    use stability::{certify_two_link, CertificateError};
    let arm = TwoLinkArm::new(TwoLinkParams::paper());
    let few = SamplingSettings {
        samples: 20,
        seed: 1,
        refine_starts: 1,
        refine_iters: 2,
    };
    for t_end in [-1.0, -1e-300, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = robot_constants(&arm, &ExpSine::paper(), t_end, &few).unwrap_err();
        assert!(matches!(e, CertificateError::EndTime { .. }), "{e:?}");
        assert!(
            e.to_string().starts_with(&format!("t_end = {t_end}: ")),
            "{e}"
        );
        assert!(e.to_string().contains("finite and >= 0"), "{e}");
        let e = k_dh_two_link(&TwoLinkParams::paper(), &ExpSine::paper(), t_end, 0.1, &few)
            .unwrap_err();
        assert!(matches!(e, CertificateError::EndTime { .. }), "{e:?}");
    }
    // t_end = 0 is a (degenerate) valid range [0, 0].
    assert!(robot_constants(&arm, &ExpSine::paper(), 0.0, &few).is_ok());
    let robot = robot_constants(&arm, &ExpSine::paper(), 1.0, &few).unwrap();
    let sfc = paper_sized_sfc();
    let th = theorem1(&robot, &sfc);
    for f in [-0.1, 1.0, 1.5, f64::NAN, f64::INFINITY] {
        let e = sensitivity(&robot, &sfc, &th, f, est(1.0)).unwrap_err();
        assert!(matches!(e, CertificateError::Fraction { .. }), "{e:?}");
        assert!(e.to_string().contains("must be in [0, 1)"), "{e}");
        let e =
            k_dh_two_link(&TwoLinkParams::paper(), &ExpSine::paper(), 1.0, f, &few).unwrap_err();
        assert!(matches!(e, CertificateError::Fraction { .. }), "{e:?}");
        let e = certify_two_link(
            &TwoLinkParams::paper(),
            &ExpSine::paper(),
            1.0,
            &sfc,
            Some(f),
            &few,
        )
        .unwrap_err();
        assert!(matches!(e, CertificateError::Fraction { .. }), "{e:?}");
    }
    assert!(sensitivity(&robot, &sfc, &th, 0.0, est(1.0)).is_ok());
}
