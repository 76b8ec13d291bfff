//! Tests of `sfc::analysis`: the paper's constants against hand derivations (docs/sfc.md §4, docs/stability.md §5),
//! every constant against brute-force sampling (paper maps and random valid maps), property
//! checks on valid and deliberately broken maps, inert parameters and local gains.

mod common;

use std::f64::consts::PI;

use common::{paper_joint1, paper_joint2};
use proptest::prelude::*;
use sfc::analysis::{
    analyse, check_properties, constants, inert_parameters, local_gains, Constants, Probe,
    Property, PropertyCheck,
};
use sfc::{Family, Inference, Input, Sfc, SfcSpec};

const D: f64 = 180.0 / PI;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Independent bisection for a sign change of f on [a, b].
fn root(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    assert!(f(a).signum() != f(b).signum());
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(m).signum() == f(a).signum() {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Hand derivation for an SFC with Table 1 (columns and rows +-1, +-2 identical, so phi
/// depends on each input only through u = mu_Z(x1), v = mu_Z(x2)). For x1 > 0:
///   x2 >= 0: phi = (1-u) v Y1 + u (1-v) Y1 + (1-u)(1-v) Y2
///   x2 <  0: phi = (1-u) v Y1 - u (1-v) Y1
/// g = phi(x1,x2) - phi(0,x2) for x1 >= P1 (u = 0): x2 < 0 gives Y1, x2 >= 0 gives
/// v Y1 + (1-v)(Y2 - Y1). Hence (SI, a = P1 of q~ in rad, c = P1 of q~' in rad/s):
///   alpha = min(Y1, Y2 - Y1) (approached as x1 -> inf, since g/tanh > g; near 0 g/tanh
///           -> g/a > g because a < 1);
///   rho   = max(Y1, Y2 - Y1) / a (g/x1 constant on (0, P1], decreasing beyond);
///   zeta  = max(Y1, Y2 - Y1) / c (Table 1 is symmetric: same argument in x2);
///   delta = Y2;
///   beta  = min(Y1/(2a), min over x >= a of Y1 (x - a/2)/tanh^2 x), since
///           phi(s,0) = Y1 min(s/a, 1); the interior minimum solves
///           sinh(2x)/2 = 2x - a (derivative of (x - a/2)/tanh^2 x);
///   kp    = Y1/a, kv = Y1/c (phi(x1,0) = Y1 x1/P1 on the first cell; same for x2).
struct Hand {
    constants: Expected,
    kp: f64,
    kv: f64,
}

/// The five constants of docs/sfc.md §4 worked out without the analysis module (by hand or
/// by sampling).
struct Expected {
    alpha: f64,
    beta: f64,
    zeta: f64,
    rho: f64,
    delta: f64,
}

impl Expected {
    /// Each constant of `c` (got) with this one (want), by name.
    fn against(&self, c: &Constants) -> [(&'static str, f64, f64); 5] {
        [
            ("alpha", c.alpha.value, self.alpha),
            ("beta", c.beta.value, self.beta),
            ("zeta", c.zeta.value, self.zeta),
            ("rho", c.rho.value, self.rho),
            ("delta", c.delta.value, self.delta),
        ]
    }
}

fn hand(spec: &SfcSpec) -> Hand {
    let (y1, y2) = (spec.singletons[0], spec.singletons[1]);
    let a = spec.x1_supports[0] / D;
    let c = spec.x2_supports[0] / D;
    let xs = root(|x| (2.0 * x).sinh() / 2.0 - 2.0 * x + a, 0.5, 3.0);
    let interior = y1 * (xs - a / 2.0) / xs.tanh().powi(2);
    Hand {
        constants: Expected {
            alpha: y1.min(y2 - y1),
            beta: (y1 / (2.0 * a)).min(interior),
            zeta: y1.max(y2 - y1) / c,
            rho: y1.max(y2 - y1) / a,
            delta: y2,
        },
        kp: y1 / a,
        kv: y1 / c,
    }
}

#[test]
fn paper_constants_match_hand_derivation() {
    for spec in [paper_joint1(), paper_joint2()] {
        let h = hand(&spec);
        let sfc = Sfc::new(spec).unwrap();
        let c = constants(&Probe::from_sfc(&sfc));
        let g = local_gains(&Probe::from_sfc(&sfc));
        let gains = [
            ("kp", g.kp, h.kp),
            ("kp_left", g.kp_left, h.kp),
            ("kv", g.kv, h.kv),
            ("kv_left", g.kv_left, h.kv),
        ];
        for (name, got, want) in h.constants.against(&c).into_iter().chain(gains) {
            assert!(rel(got, want) < 1e-9, "{name}: {got} vs hand {want}");
        }
    }
    // The published joint-1 numbers, to 4 figures, as a sanity anchor of the formulas.
    let h = hand(&paper_joint1()).constants;
    assert!((h.rho - 1074.27).abs() < 0.01 && (h.zeta - 57.300).abs() < 0.001);
    assert!((h.beta - 133.696).abs() < 0.001, "{}", h.beta);
}

fn grid(breaks: &[f64], per_cell: usize, far: f64) -> Vec<f64> {
    let mut v = vec![0.0];
    let mut prev = 0.0;
    for &b in breaks {
        for i in 1..=per_cell {
            let x = prev + (b - prev) * i as f64 / per_cell as f64;
            v.extend([x, -x]);
        }
        prev = b;
    }
    let mut x = prev;
    while x < far {
        x *= 1.05;
        v.extend([x, -x]);
    }
    v
}

/// min over x of f on a sorted grid, refined by a 2000-point grid around the best sample.
fn sampled_min(f: &dyn Fn(f64) -> f64, xs: &[f64]) -> f64 {
    let (mut bi, mut bv) = (0, f64::INFINITY);
    for (i, &x) in xs.iter().enumerate() {
        let v = f(x);
        if v < bv {
            (bi, bv) = (i, v);
        }
    }
    let lo = xs[bi.saturating_sub(1)];
    let hi = xs[(bi + 1).min(xs.len() - 1)];
    for k in 0..=2000 {
        bv = bv.min(f(lo + (hi - lo) * k as f64 / 2000.0));
    }
    bv
}

/// Brute-force estimates by plain sampling of `phi` (no structure used beyond including the
/// breakpoints in the grids).
fn brute(sfc: &Sfc) -> Expected {
    let b1 = sfc.breakpoints(Input::X1);
    let b2 = sfc.breakpoints(Input::X2);
    let g1 = grid(b1, 40, 3e3);
    let g2 = grid(b2, 40, 3e4);
    let (mut rho, mut zeta, mut delta) = (f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0_f64);
    for &x1 in &g1 {
        for &x2 in &g2 {
            let p = sfc.phi(x1, x2);
            delta = delta.max(p.abs());
            if x1 != 0.0 {
                rho = rho.max((p - sfc.phi(0.0, x2)) / (x1 / D));
            }
            if x2 != 0.0 {
                zeta = zeta.max((p - sfc.phi(x1, 0.0)) / (x2 / D));
            }
        }
    }
    // alpha: x1 in rad on a fine grid from 1e-9 to 50 rad (tanh(50) = 1), both signs.
    let mut xr: Vec<f64> = (1..=10000).map(|i| i as f64 * 1e-3).collect();
    // phi is only continuous at breakpoints, where |g|/tanh may have its minimum at a kink:
    // the breakpoints (in rad) belong in the grid.
    xr.extend(b1.iter().map(|b| b / D));
    // (Not much below 1e-4 rad: g there is a difference of O(delta) values and rounds.)
    xr.extend([1e-4, 3e-4, 20.0, 50.0]);
    xr.sort_by(f64::total_cmp);
    let mut alpha = f64::INFINITY;
    for &x2 in &g2 {
        for sigma in [1.0, -1.0] {
            let base = sfc.phi(0.0, x2);
            let f = |x: f64| (sfc.phi(sigma * x * D, x2) - base).abs() / x.tanh();
            alpha = alpha.min(sampled_min(&f, &xr));
        }
    }
    // beta: cumulative trapezoid integral of phi(s, 0), step 1e-6 rad below 0.2 rad (where
    // the integral is small, so the trapezoid's O(h^2) error at kinks matters most) and
    // 1e-4 rad up to 25 rad; then the best sample's neighbourhood again with step 1e-8.
    let mut beta = f64::INFINITY;
    for sigma in [1.0, -1.0] {
        let q = |x: f64| sigma * sfc.phi(sigma * x * D, 0.0);
        let (mut x, mut integral, mut prev) = (0.0, 0.0, q(0.0));
        let mut best = f64::INFINITY;
        let mut before = (0.0, 0.0);
        while x < 25.0 {
            let h = if x < 0.2 { 1e-6 } else { 1e-4 };
            let prev_point = (x, integral);
            let p = q(x + h);
            integral += 0.5 * h * (prev + p);
            prev = p;
            x += h;
            let r = integral / x.tanh().powi(2);
            if r < best {
                best = r;
                before = prev_point;
            }
        }
        beta = beta.min(best);
        let (mut x, mut integral) = before;
        let hf = 1e-8;
        let mut prev = q(x);
        for _ in 0..20_000 {
            let p = q(x + hf);
            integral += 0.5 * hf * (prev + p);
            prev = p;
            x += hf;
            beta = beta.min(integral / x.tanh().powi(2));
        }
    }
    Expected {
        alpha,
        beta,
        zeta,
        rho,
        delta,
    }
}

fn assert_matches_brute(sfc: &Sfc, tol: f64) {
    let c = constants(&Probe::from_sfc(sfc));
    let b = brute(sfc);
    let floor = 1e-9 * sfc.delta();
    for (name, got, want) in b.against(&c) {
        assert!(
            (got - want).abs() <= tol * want.abs() + floor,
            "{name}: analysis {got} vs sampling {want} (rel {:e}) for {:?}",
            rel(got, want),
            sfc.spec()
        );
    }
    // Tight bounds: sampling can never beat the infimum / supremum.
    // (beta's sampled integral carries quadrature error O(h^2), hence its looser margin.)
    assert!(
        b.alpha >= c.alpha.value * (1.0 - 1e-12) - floor,
        "{} {:?}",
        b.alpha,
        c.alpha
    );
    assert!(
        b.beta >= c.beta.value * (1.0 - 1e-8) - floor,
        "{} {}",
        b.beta,
        c.beta.value
    );
    assert!(b.rho <= c.rho.value * (1.0 + 1e-12) + floor);
    assert!(b.zeta <= c.zeta.value * (1.0 + 1e-12) + floor);
}

#[test]
fn paper_constants_match_sampling() {
    for spec in [paper_joint1(), paper_joint2()] {
        assert_matches_brute(&Sfc::new(spec).unwrap(), 1e-6);
    }
}

prop_compose! {
    /// Random valid product-inference SFCs: 3/5/7 sets per input, both families, rule
    /// table r = round(f(l1) + g(l2)) clamped, with f, g increasing and odd.
    fn random_sfc()(m1 in 1usize..=3, m2 in 1usize..=3, tri in any::<bool>())
        (x1 in prop::collection::vec(0.5f64..60.0, if tri { m1 } else { 2 * m1 - 1 }),
         x2 in prop::collection::vec(5.0f64..400.0, if tri { m2 } else { 2 * m2 - 1 }),
         ys in prop::collection::vec(1.0f64..80.0, 3),
         f in prop::collection::vec(0.0f64..1.5, m1), g in prop::collection::vec(0.0f64..1.5, m2),
         tri in Just(tri)) -> Option<Sfc> {
        let prof = |first_min: f64, inc: &[f64]| {
            let mut pos = vec![0.0];
            for (k, d) in inc.iter().enumerate() {
                pos.push(pos[k] + d + if k == 0 { first_min } else { 0.0 });
            }
            let m = pos.len() as i64 - 1;
            (-m..=m).map(|l| if l < 0 { -pos[(-l) as usize] } else { pos[l as usize] }).collect::<Vec<f64>>()
        };
        let (pf, pg) = (prof(1.0, &f), prof(0.0, &g));
        let cum = |v: &[f64]| v.iter().scan(0.0, |a, d| { *a += d; Some(*a) }).collect::<Vec<f64>>();
        let rules = pg.iter().map(|gv| pf.iter().map(|fv| (fv + gv).round().clamp(-3.0, 3.0) as i32).collect()).collect();
        Sfc::new(SfcSpec {
            family: if tri { Family::Triangular } else { Family::Trapezoidal },
            inference: Inference::Product,
            x1_supports: cum(&x1), x2_supports: cum(&x2), singletons: cum(&ys), rules,
        }).ok()
    }
}

/// Column distinctness, the analogue of Lemma 3 (42) for q~': r(l1, +-1) != r(l1, 0) for
/// every column. Not a sectorial condition of docs/sfc.md §4, but (22) needs it: at the core of
/// set l1 and small x2, phi(x1,x2) - phi(x1,0) = mu(x2) (ybar^{l1,1} - ybar^{l1,0}).
fn columns_distinct(spec: &SfcSpec) -> bool {
    let m1 = spec.rules[0].len() as i64 / 2;
    (-m1..=m1).all(|l1| {
        let c = spec.rule(l1, 0).unwrap();
        spec.rule(l1, 1).unwrap() != c && spec.rule(l1, -1).unwrap() != c
    })
}

fn find<'a>(checks: &'a [PropertyCheck], p: Property, clause_prefix: &str) -> &'a PropertyCheck {
    checks
        .iter()
        .find(|c| c.property == p && c.clause.starts_with(clause_prefix))
        .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    #[test]
    fn random_constants_match_sampling(sfc in random_sfc()) {
        if let Some(sfc) = sfc {
            assert_matches_brute(&sfc, 1e-6);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Inert iff moving the parameter leaves phi unchanged: checked both ways by moving every
    /// support halfway to its lower neighbour and every singleton likewise.
    #[test]
    fn inert_parameters_are_exactly_those_that_do_not_move_phi(sfc in random_sfc()) {
        if let Some(sfc) = sfc {
            let inert = inert_parameters(&sfc);
            let spec = sfc.spec();
            let pts: Vec<(f64, f64)> = {
                let g1 = grid(sfc.breakpoints(Input::X1), 7, 1.0);
                let g2 = grid(sfc.breakpoints(Input::X2), 7, 1.0);
                g1.iter().flat_map(|&a| g2.iter().map(move |&b| (a, b))).collect()
            };
            let fields: [(&str, &[f64]); 3] = [
                ("x1_supports", &spec.x1_supports),
                ("x2_supports", &spec.x2_supports),
                ("singletons", &spec.singletons),
            ];
            for (field, values) in fields {
                for i in 0..values.len() {
                    let mut moved = spec.clone();
                    let lower = if i == 0 { 0.0 } else { values[i - 1] };
                    let v = 0.5 * (lower + values[i]);
                    match field {
                        "x1_supports" => moved.x1_supports[i] = v,
                        "x2_supports" => moved.x2_supports[i] = v,
                        _ => moved.singletons[i] = v,
                    }
                    let m = Sfc::new(moved).unwrap();
                    let change = pts.iter().map(|&(a, b)| (m.phi(a, b) - sfc.phi(a, b)).abs()).fold(0.0, f64::max);
                    let reported = inert.iter().any(|p| p.field == field && p.index == i);
                    prop_assert_eq!(reported, change <= 1e-9 * sfc.delta(),
                        "{} [{}]: change {} reported {}", field, i, change, reported);
                }
            }
        }
    }

    #[test]
    fn random_valid_maps_satisfy_properties(sfc in random_sfc()) {
        if let Some(sfc) = sfc {
            let checks = check_properties(&Probe::from_sfc(&sfc), 60);
            for c in &checks {
                if c.clause.starts_with("(22)") {
                    prop_assert_eq!(c.passed, columns_distinct(sfc.spec()), "{:?}", c);
                } else {
                    prop_assert!(c.passed, "{:?} for {:?}", c, sfc.spec());
                }
            }
        }
    }
}

#[test]
fn paper_maps_pass_every_property() {
    for spec in [paper_joint1(), paper_joint2()] {
        let sfc = Sfc::new(spec).unwrap();
        let a = analyse(&sfc);
        assert!(a.properties_hold, "{:#?}", a.properties);
        assert_eq!(a.properties.len(), 7);
        // P1 and P2 hold exactly for the fast path (mirrored cells, same arithmetic).
        assert_eq!(find(&a.properties, Property::P1, "").worst, 0.0);
        assert_eq!(find(&a.properties, Property::P2, "").worst, 0.0);
        // (21) worst, sign(x1) g / min(|x1|, P1): on (0, P1] g = (x1/P1) G(x2), beyond
        // g = G(x2), so the measure is G/P1 everywhere; min over x2 of G is
        // min(Y1, Y2 - Y1) = Y1 for both joints (see `hand`).
        let w = find(&a.properties, Property::P3, "(21)").worst;
        let want = sfc.spec().singletons[0] / sfc.spec().x1_supports[0];
        assert!(rel(w, want) < 1e-6, "{w} vs {want}");
    }
}

/// Evaluates an unvalidated joint-1 spec after `edit` and returns its property checks.
fn broken(edit: impl FnOnce(&mut SfcSpec)) -> Vec<PropertyCheck> {
    let mut spec = paper_joint1();
    edit(&mut spec);
    assert!(
        Sfc::new(spec.clone()).is_err(),
        "the edit must break a condition"
    );
    let probe = Probe::from_spec_unchecked(&spec).unwrap();
    check_properties(&probe, 100)
}

fn failed(checks: &[PropertyCheck]) -> Vec<(Property, &'static str)> {
    checks
        .iter()
        .filter(|c| !c.passed)
        .map(|c| (c.property, &c.clause[..4]))
        .collect()
}

#[test]
fn broken_p1_centre_rule() {
    // r(0,0) = 1: phi(0,0) = Y1 (only rule (0,0) fires at the origin).
    let checks = broken(|s| s.rules[2][2] = 1);
    let p1 = find(&checks, Property::P1, "");
    assert!(!p1.passed);
    assert!(rel(p1.worst, 82.29) < 1e-12);
}

#[test]
fn broken_p2_antisymmetry() {
    // r(2,-2) = r(2,-1) = 1 with mirrors left at 0 (monotone, not antisymmetric).
    let checks = broken(|s| {
        s.rules[0][4] = 1;
        s.rules[1][4] = 1;
    });
    let p2 = find(&checks, Property::P2, "");
    assert!(!p2.passed);
    // worst |phi(x) + phi(-x)|: at (x1 >= P1, x2 <= -P1) phi = Y1 and the mirror 0.
    assert!(rel(p2.worst, 82.29) < 1e-9, "{p2:?}");
}

#[test]
fn broken_p3_lemma3() {
    // Lemma 3 (42) broken in row l2 = 1: r(1,1) = r(0,1) = 1 (mirrored in row -1).
    let checks = broken(|s| {
        s.rules[3] = vec![0, 0, 1, 1, 2];
        s.rules[1] = vec![-2, -1, -1, 0, 0];
    });
    let f = failed(&checks);
    assert!(f.contains(&(Property::P3, "(21)")), "{f:?}");
    assert!(!f.contains(&(Property::P1, "phi(")), "{f:?}");
}

#[test]
fn valid_map_can_fail_p3_22() {
    // A valid SFC (every sectorial condition holds) whose column l1 = 2 has
    // r(2,1) = r(2,0) = 2: for x1 beyond P2 and small x2 > 0, phi(x1,x2) = phi(x1,0).
    let spec = SfcSpec {
        family: Family::Trapezoidal,
        inference: Inference::Product,
        x1_supports: vec![1.0, 2.0, 3.0],
        x2_supports: vec![10.0],
        singletons: vec![5.0, 9.0],
        rules: vec![
            vec![-2, -2, -1, 0, 1],
            vec![-2, -1, 0, 1, 2],
            vec![-1, 0, 1, 2, 2],
        ],
    };
    let sfc = Sfc::new(spec).unwrap();
    let checks = check_properties(&Probe::from_sfc(&sfc), 100);
    let f = failed(&checks);
    assert_eq!(f, vec![(Property::P3, "(22)")]);
    let c = find(&checks, Property::P3, "(22)");
    assert!(c.worst.abs() < 1e-9, "{c:?}");
    // Only column +-2 repeats: the zero is at |x1| >= P3 = 3 with x2 of the same sign.
    assert!(c.at[0].abs() >= 3.0 && c.at[0] * c.at[1] > 0.0, "{c:?}");
}

#[test]
fn broken_p4_zero_on_axis() {
    // Row l2 = 0 = [-1, 0, 0, 0, 1]: phi(x1, 0) = 0 for |x1| <= P2 (breaks Lemma 3 too).
    let checks = broken(|s| s.rules[2] = vec![-1, 0, 0, 0, 1]);
    let p4 = find(&checks, Property::P4, "");
    assert!(!p4.passed);
    assert_eq!(p4.worst, 0.0);
    assert!(p4.at[0].abs() > 0.0 && p4.at[0].abs() <= 53.77);
}

#[test]
fn broken_p5_scaled_map() {
    let sfc = Sfc::new(paper_joint1()).unwrap();
    let probe = Probe::from_sfc(&sfc).with_eval(|a, b| 1.5 * sfc.phi(a, b));
    let checks = check_properties(&probe, 100);
    let p5 = find(&checks, Property::P5, "");
    assert!(!p5.passed);
    assert!(rel(p5.worst, 1.5 * 204.5) < 1e-9);
    // Scaling keeps P1..P4 (sign and zero structure unchanged).
    assert_eq!(
        failed(&checks),
        vec![(Property::P5, "|phi"), (Property::P6, "ybar")]
    );
}

#[test]
fn broken_p6_non_monotone_axis_row() {
    // Row l2 = 0 = [-1, -2, 0, 2, 1]: antisymmetric but not monotone, so on the interval
    // between PS and PB the band [ybar^{1,0}, ybar^{2,0}] = [Y2, Y1] is empty.
    let checks = broken(|s| s.rules[2] = vec![-1, -2, 0, 2, 1]);
    let p6 = find(&checks, Property::P6, "");
    assert!(!p6.passed);
    // At x1 = P2 (PS full) |phi| = Y2 exceeds hi = Y1 by Y2 - Y1 = 122.21.
    assert!(rel(p6.worst, 204.5 - 82.29) < 1e-9, "{p6:?}");
    // A bump on the axis breaks P6 for a valid structure as well.
    let sfc = Sfc::new(paper_joint1()).unwrap();
    let bump = Probe::from_sfc(&sfc)
        .with_eval(|a, b| sfc.phi(a, b) + if (a - 30.0).abs() < 1.0 { 10.0 } else { 0.0 });
    let f = failed(&check_properties(&bump, 200));
    assert!(f.contains(&(Property::P6, "ybar")), "{f:?}");
}

#[test]
fn unchecked_spec_matches_fast_path_when_valid() {
    let spec = paper_joint2();
    let sfc = Sfc::new(spec.clone()).unwrap();
    let raw = Probe::from_spec_unchecked(&spec).unwrap();
    for &(a, b) in &[(1.0, 2.0), (-40.0, 300.0), (200.0, -2000.0), (5.0, -160.0)] {
        assert!((raw.eval(a, b) - sfc.phi(a, b)).abs() < 1e-12);
    }
    // Shape errors are still refused.
    let mut bad = spec;
    bad.x1_supports.pop();
    assert!(Probe::from_spec_unchecked(&bad).is_err());
}

#[test]
fn inert_parameters_of_the_paper() {
    for spec in [paper_joint1(), paper_joint2()] {
        let sfc = Sfc::new(spec.clone()).unwrap();
        let inert = inert_parameters(&sfc);
        let names: Vec<(&str, &str)> = inert.iter().map(|p| (p.field, p.name.as_str())).collect();
        assert_eq!(
            names,
            vec![
                ("x1_supports", "P2"),
                ("x1_supports", "P3"),
                ("x2_supports", "P2"),
                ("x2_supports", "P3")
            ]
        );
        for p in &inert {
            assert!(p.reason.contains("identical"), "{}", p.reason);
            assert!(p.max_phi_change_when_moved < 1e-9, "{p:?}");
        }
        // Independent confirmation that P1 is not inert: halving P1 of q~ changes
        // phi(P1/2, 0) from Y1/2 to Y1.
        let mut moved = spec.clone();
        moved.x1_supports[0] *= 0.5;
        let m = Sfc::new(moved).unwrap();
        let x = spec.x1_supports[0] * 0.5;
        assert!((m.phi(x, 0.0) - sfc.phi(x, 0.0) - spec.singletons[0] / 2.0).abs() < 1e-9);
    }
}

#[test]
fn inert_parameters_of_triangular_table1() {
    // Triangular: PS peaks at P1, PB is full from P2. Breakpoint P1 sits between Z (0) and
    // PS/PB (columns +-1 = +-2 of Table 1), so it matters; P2 only separates PS from PB,
    // whose columns are identical, so it is inert (on both inputs).
    let mut spec = paper_joint1();
    spec.family = Family::Triangular;
    spec.x1_supports = vec![6.518, 53.77];
    spec.x2_supports = vec![122.2, 138.5];
    let sfc = Sfc::new(spec).unwrap();
    let names: Vec<(&str, String)> = inert_parameters(&sfc)
        .into_iter()
        .map(|p| (p.field, p.name))
        .collect();
    assert_eq!(
        names,
        vec![
            ("x1_supports", "P2".to_string()),
            ("x2_supports", "P2".to_string())
        ]
    );
}

#[test]
fn unused_singleton_and_minimum_inference_are_handled() {
    // Table 1 with a third singleton nobody references: Y3 is inert.
    let mut spec = paper_joint1();
    spec.singletons.push(300.0);
    let sfc = Sfc::new(spec.clone()).unwrap();
    let inert = inert_parameters(&sfc);
    assert!(inert
        .iter()
        .any(|p| p.field == "singletons" && p.name == "Y3"));
    assert!(!inert.iter().any(|p| p.name == "Y1" || p.name == "Y2"));
    // Under minimum inference identical columns no longer make P2, P3 inert (min weights
    // do not factor): moving them changes phi, and none is reported.
    spec.singletons.pop();
    spec.inference = Inference::Minimum;
    let sfc = Sfc::new(spec.clone()).unwrap();
    assert!(inert_parameters(&sfc).is_empty());
    let mut moved = spec.clone();
    moved.x1_supports[1] = 30.0;
    let m = Sfc::new(moved).unwrap();
    // x1 = 40: originally PS alone (flat up to 53.77), so phi(40, 30.55) with x2 at Z .75,
    // PS .25 is .75 Y1 + .25 Y2 = 112.8425. Moved (P2 = 30): PB = 10/95.5 = .104712,
    // PS = .895288; min weights (PS,Z) .75, (PB,Z) .104712, (PS,PS) .25, (PB,PS) .104712;
    // num = .854712 Y1 + .354712 Y2 = 70.33425 + 72.53861, den = 1.209424 -> 118.1350.
    assert!((sfc.phi(40.0, 30.55) - 112.8425).abs() < 1e-9);
    let want = (0.854712 * 82.29 + 0.354712 * 204.5) / 1.209424;
    assert!(
        (m.phi(40.0, 30.55) - want).abs() < 1e-3,
        "{} vs {want}",
        m.phi(40.0, 30.55)
    );
}

#[test]
fn analysis_serialises() {
    let sfc = Sfc::new(paper_joint1()).unwrap();
    let json = serde_json::to_value(analyse(&sfc)).unwrap();
    for key in [
        "properties",
        "constants",
        "inert",
        "local_gains",
        "properties_hold",
    ] {
        assert!(json.get(key).is_some(), "{key}");
    }
    assert_eq!(json["constants"]["alpha"]["bound"], "tight_infimum");
    assert_eq!(json["constants"]["rho"]["unit"], "N m/rad");
    assert_eq!(json["inert"].as_array().unwrap().len(), 4);
}

#[test]
fn minimum_inference_constants() {
    // Along the axes both inferences coincide (one input at its Z core, min(mu, 1) = mu),
    // so beta and the local gains are the same exact numbers; alpha, zeta, rho are sampled
    // estimates, checked against the brute-force sampler.
    let prod = Sfc::new(paper_joint1()).unwrap();
    let mut spec = paper_joint1();
    spec.inference = Inference::Minimum;
    let min = Sfc::new(spec).unwrap();
    let (cp, cm) = (
        constants(&Probe::from_sfc(&prod)),
        constants(&Probe::from_sfc(&min)),
    );
    assert!(rel(cm.beta.value, cp.beta.value) < 1e-12);
    assert_eq!(
        local_gains(&Probe::from_sfc(&min)),
        local_gains(&Probe::from_sfc(&prod))
    );
    use sfc::analysis::BoundKind;
    for c in [&cm.alpha, &cm.zeta, &cm.rho] {
        assert_eq!(c.bound, BoundKind::SampledEstimate);
    }
    let b = brute(&min);
    assert!(
        rel(cm.alpha.value, b.alpha) < 1e-3,
        "{} vs {}",
        cm.alpha.value,
        b.alpha
    );
    assert!(rel(cm.delta.value, b.delta) < 1e-12);
    // Min weights make the P3 ratios largest as the other input -> 0: sample that end
    // geometrically (1e-7 .. 1 times P1) on top of a uniform grid.
    let near = |breaks: &[f64]| {
        let top = *breaks.last().unwrap();
        let mut v: Vec<f64> = (-1000..=1000)
            .map(|i| 1.5 * top * i as f64 / 1000.0)
            .collect();
        for k in 0..=140 {
            let x = breaks[0] * 10f64.powf(-7.0 + k as f64 / 20.0);
            v.extend([x, -x]);
        }
        v.extend(breaks.iter().flat_map(|&b| [b, -b]));
        v
    };
    let (g1, g2) = (
        near(min.breakpoints(Input::X1)),
        near(min.breakpoints(Input::X2)),
    );
    let (mut rho, mut zeta) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for &x1 in g1.iter().step_by(3) {
        for &x2 in g2.iter().step_by(3) {
            let p = min.phi(x1, x2);
            if x1 != 0.0 {
                rho = rho.max((p - min.phi(0.0, x2)) / (x1 / D));
            }
            if x2 != 0.0 {
                zeta = zeta.max((p - min.phi(x1, 0.0)) / (x2 / D));
            }
        }
    }
    assert!(
        rel(cm.rho.value, rho) < 1e-3,
        "rho {} vs sampling {rho}",
        cm.rho.value
    );
    assert!(
        rel(cm.zeta.value, zeta) < 1e-3,
        "zeta {} vs sampling {zeta}",
        cm.zeta.value
    );
}
