//! Analysis of one SFC (docs/sfc.md §4 "Properties" and "Constants", docs/stability.md §5 "units"): numeric checks
//! of P1..P6 over a dense grid plus adversarial points, the constants alpha (Lemma 3,
//! (43)-(44)), beta (Lemma 2, (27)), zeta and rho (P3, (21)-(22)) and delta (P5) in SI
//! units, inert parameters, and the equivalent local PD gains at the origin.
//!
//! **Units.** Property checks work in the map's own units (x1 in deg, x2 in deg/s, N m).
//! Constants are SI as docs/stability.md §5 decides: phi is taken as a function of q~ in rad and q~' in
//! rad/s, `tanh` is of radians; alpha, beta, delta in N m, rho in N m/rad, zeta in
//! N m s/rad.
//!
//! **Closed forms.** With product inference phi is bilinear on every cell of the breakpoint
//! grid and constant beyond the outermost breakpoints. Hence the suprema of the P3 ratios are
//! attained on grid vertices, the infimum over q~' in (43) is attained on vertex rows, the
//! infimum over q~ is the minimum of `H(x)/tanh(x)` with `H` piecewise linear (one stationary
//! point per segment, found by bisection on a monotone function), and the integral of (27) is
//! piecewise quadratic in closed form. Minimum inference is not bilinear off the axes: there
//! alpha, zeta and rho are sampled estimates (beta and the gains only use the axis x2 = 0,
//! where both inferences coincide and phi is piecewise linear, so they stay exact).

use serde::Serialize;

use crate::error::SfcError;
use crate::map::{singleton_value, Sfc};
use crate::spec::{check_spec, Family, Inference, Input, SfcSpec};

/// Degrees per radian: x_deg = x_rad * DEG_PER_RAD (docs/stability.md §5 "units").
pub const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;

/// Beyond this |x| (rad) tanh(x)^2 = 1 to within 4e-17, so H/tanh and I/tanh^2 equal their
/// numerators to working precision.
const TANH_FLAT: f64 = 20.0;

/// The structure of a map the property checker and the constants need besides its values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Structure {
    /// Positive breakpoints of |x1|, deg (b_0 = 0 implicit).
    pub x1_breakpoints: Vec<f64>,
    /// Positive breakpoints of |x2|, deg/s.
    pub x2_breakpoints: Vec<f64>,
    /// The P5 bound max |ybar|, N m.
    pub delta: f64,
    /// P6 bands on the axis x2 = 0, both signs of x1.
    pub p6_bands: Vec<P6Band>,
    /// Whether phi is bilinear on every cell of the breakpoint grid (product inference),
    /// which enables the closed forms; otherwise constants are sampled.
    pub bilinear: bool,
}

/// One P6 band: for x1 in [from, to] (deg, `to` may be +-inf) and x2 = 0 the property
/// requires lo <= |phi(x1, 0)| <= hi with lo = |ybar^{k,0}|, hi = |ybar^{k+1,0}| (k, k+1 the
/// sets active there; on the negative side -k, -(k+1)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct P6Band {
    /// Start of the x1 interval, deg.
    pub from: f64,
    /// End of the x1 interval, deg.
    pub to: f64,
    /// Lower bound on |phi(x1, 0)|, N m.
    pub lo: f64,
    /// Upper bound on |phi(x1, 0)|, N m.
    pub hi: f64,
}

/// A map to analyse: an evaluation closure phi(x1_deg, x2_deg_s) -> N m plus its
/// [`Structure`]. Build it from a validated [`Sfc`], from an unvalidated [`SfcSpec`] (so a
/// deliberately broken rule table can be analysed), or from any closure.
pub struct Probe<'a> {
    eval: Box<dyn Fn(f64, f64) -> f64 + 'a>,
    structure: Structure,
}

impl<'a> Probe<'a> {
    /// Any map with a declared structure.
    pub fn new(eval: impl Fn(f64, f64) -> f64 + 'a, structure: Structure) -> Probe<'a> {
        Probe {
            eval: Box::new(eval),
            structure,
        }
    }

    /// A validated SFC, evaluated by [`Sfc::phi`].
    pub fn from_sfc(sfc: &'a Sfc) -> Probe<'a> {
        let spec = sfc.spec();
        let structure = structure_of(spec, sfc.delta());
        Probe::new(move |a, b| sfc.phi(a, b), structure)
    }

    /// An unvalidated spec, evaluated by summing every rule with memberships taken from the
    /// family definitions. Only the shape and the values must be sound (conditions 1..3);
    /// violations of the rule-table conditions 4 and 5 are accepted, so their effect on
    /// P1..P6 can be examined.
    pub fn from_spec_unchecked(spec: &SfcSpec) -> Result<Probe<'static>, SfcError> {
        if let Some(e) = check_spec(spec).into_iter().find(|e| e.condition() <= 3) {
            return Err(e);
        }
        let delta = spec
            .rules
            .iter()
            .flatten()
            .map(|&r| singleton_value(&spec.singletons, r).abs())
            .fold(0.0, f64::max);
        let structure = structure_of(spec, delta);
        let raw = spec.clone();
        Ok(Probe::new(move |a, b| all_rules_phi(&raw, a, b), structure))
    }

    /// The same structure with another evaluation (e.g. a scaled or perturbed map).
    pub fn with_eval<'b>(self, eval: impl Fn(f64, f64) -> f64 + 'b) -> Probe<'b> {
        Probe::new(eval, self.structure)
    }

    /// The declared structure.
    pub fn structure(&self) -> &Structure {
        &self.structure
    }

    /// phi(x1_deg, x2_deg_s), N m.
    pub fn eval(&self, x1_deg: f64, x2_deg_s: f64) -> f64 {
        (self.eval)(x1_deg, x2_deg_s)
    }

    /// phi of SI arguments: q~ in rad, q~' in rad/s (docs/stability.md §5).
    fn eval_si(&self, e: f64, ed: f64) -> f64 {
        self.eval(e * DEG_PER_RAD, ed * DEG_PER_RAD)
    }
}

fn structure_of(spec: &SfcSpec, delta: f64) -> Structure {
    let m1 = spec.rules[0].len() / 2;
    let mut bands = Vec::new();
    let cells = cell_sets(spec.family, m1, &spec.x1_supports);
    for sigma in [1i64, -1] {
        for &(from, to, lower) in &cells {
            let y = |l: i64| {
                spec.rule(sigma * l, 0)
                    .map_or(f64::NAN, |r| singleton_value(&spec.singletons, r).abs())
            };
            let (from, to) = if sigma > 0 { (from, to) } else { (-to, -from) };
            bands.push(P6Band {
                from,
                to,
                lo: y(lower as i64),
                hi: y(lower as i64 + 1),
            });
        }
    }
    Structure {
        x1_breakpoints: spec.x1_supports.clone(),
        x2_breakpoints: spec.x2_supports.clone(),
        delta,
        p6_bands: bands,
        bilinear: spec.inference == Inference::Product,
    }
}

/// Cells [from, to) of |x| (to = inf for the last) with the lower of the two sets active.
fn cell_sets(family: Family, m: usize, ps: &[f64]) -> Vec<(f64, f64, usize)> {
    let n = ps.len();
    (0..=n)
        .map(|j| {
            let from = if j == 0 { 0.0 } else { ps[j - 1] };
            let to = ps.get(j).copied().unwrap_or(f64::INFINITY);
            let lower = match family {
                Family::Trapezoidal if j < n && j % 2 == 0 => j / 2,
                Family::Trapezoidal => j.div_ceil(2) - 1,
                Family::Triangular if j < n => j,
                Family::Triangular => m - 1,
            };
            (from, to, lower)
        })
        .collect()
}

/// Membership of set l at x straight from the family definitions of docs/sfc.md §4 (a second
/// implementation, independent of the fast path's cell tables).
fn raw_membership(family: Family, ps: &[f64], m: usize, l: i64, x: f64) -> f64 {
    let (l, x) = if l < 0 { (-l, -x) } else { (l, x) };
    let l = l as usize;
    if l > m || x.is_nan() {
        return if x.is_nan() { f64::NAN } else { 0.0 };
    }
    // Past the last support (only reached for the outer shoulder's unused end) = +inf.
    let p = |i: usize| {
        if i == 0 {
            0.0
        } else {
            ps.get(i - 1).copied().unwrap_or(f64::INFINITY)
        }
    };
    let rise = |a: f64, b: f64| ((x - a) / (b - a)).clamp(0.0, 1.0);
    let fall = |c: f64, d: f64| ((d - x) / (d - c)).clamp(0.0, 1.0);
    if l == 0 {
        return if x < 0.0 {
            rise(-p(1), 0.0)
        } else {
            fall(0.0, p(1))
        };
    }
    let (a, b, c, d) = match family {
        Family::Trapezoidal => (p(2 * l - 2), p(2 * l - 1), p(2 * l), p(2 * l + 1)),
        Family::Triangular => (p(l - 1), p(l), p(l), p(l + 1)),
    };
    if x < b {
        rise(a, b)
    } else if l == m || x <= c {
        1.0
    } else {
        fall(c, d)
    }
}

/// Centre average over every rule (19)/(20), no fast path.
fn all_rules_phi(spec: &SfcSpec, x1: f64, x2: f64) -> f64 {
    let m1 = spec.rules[0].len() / 2;
    let m2 = spec.rules.len() / 2;
    let (mut num, mut den) = (0.0, 0.0);
    for (row, rr) in spec.rules.iter().enumerate() {
        let l2 = row as i64 - m2 as i64;
        let mu2 = raw_membership(spec.family, &spec.x2_supports, m2, l2, x2);
        for (col, &r) in rr.iter().enumerate() {
            let l1 = col as i64 - m1 as i64;
            let mu1 = raw_membership(spec.family, &spec.x1_supports, m1, l1, x1);
            let w = match spec.inference {
                Inference::Product => mu1 * mu2,
                Inference::Minimum => mu1.min(mu2),
            };
            num += w * singleton_value(&spec.singletons, r);
            den += w;
        }
    }
    num / den
}

// ---------------------------------------------------------------------------------------
// Properties P1..P6
// ---------------------------------------------------------------------------------------

/// The properties of docs/sfc.md §4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, schemars::JsonSchema)]
pub enum Property {
    /// phi(0,0) = 0.
    P1,
    /// phi(-x1,-x2) = -phi(x1,x2).
    P2,
    /// Sector conditions (21)-(22).
    P3,
    /// phi(x1,0) = 0 => x1 = 0.
    P4,
    /// |phi| <= delta = max |ybar|.
    P5,
    /// ybar^{k,0} <= |phi(x1,0)| <= ybar^{k+1,0} on interval k.
    P6,
}

/// Result of the numeric verification of one property (one clause for P3).
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct PropertyCheck {
    /// Which property.
    pub property: Property,
    /// The clause checked, in words with its equation number.
    pub clause: &'static str,
    /// Whether the property held at every probe point.
    pub passed: bool,
    /// The worst value found (meaning in `worst_is`).
    pub worst: f64,
    /// What `worst` measures and the pass criterion.
    pub worst_is: &'static str,
    /// Where the worst value was found: [x1 deg, x2 deg/s]; when the worst value also
    /// occurs inside `region`, a point inside it.
    pub at: [f64; 2],
    /// Half-widths [deg, deg/s] of the dense grid, 1.5 times the outermost support of each
    /// input: the region that matters. Points beyond it out to 1e300 are probed too.
    pub region: [f64; 2],
    /// Number of points evaluated.
    pub points: usize,
}

/// Probe points on one axis: a dense uniform grid of 2 `dense` + 1 points over +-1.5 b_n, log-spaced points towards
/// zero, and adversarial points: 0, every +-b_j and its two float neighbourhoods (1 +- 1e-9),
/// cell midpoints, tiny values either side of zero, and points far outside the supports.
pub fn axis_probes(breaks: &[f64], dense: usize) -> Vec<f64> {
    let top = breaks.iter().copied().fold(0.0, f64::max);
    let b1 = breaks.iter().copied().fold(f64::INFINITY, f64::min);
    let mut v = vec![0.0];
    if top > 0.0 && top.is_finite() {
        let dense = dense.max(2);
        // Integer numerators keep the grid exactly symmetric with an exact 0.
        for i in 0..=2 * dense {
            v.push(1.5 * top * (i as f64 - dense as f64) / dense as f64);
        }
        for k in 0..24 {
            let x = b1 * 10f64.powf(-9.0 + 9.0 * k as f64 / 23.0);
            v.extend([x, -x]);
        }
        let mut prev = 0.0;
        for &b in breaks {
            for x in [b, b * (1.0 - 1e-9), b * (1.0 + 1e-9), 0.5 * (prev + b)] {
                v.extend([x, -x]);
            }
            prev = b;
        }
        for x in [2.0 * top, 10.0 * top, 1e6 * top, 1e12 * top.max(1.0), 1e300] {
            v.extend([x, -x]);
        }
    }
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Numeric verification of P1..P6 (P3 as its two clauses (21), (22)) over the product of the
/// axis probes of [`axis_probes`] (with `dense` uniform points per axis), reporting the worst
/// case of each. A property fails if any probe violates it beyond the tolerance stated in
/// `worst_is`.
pub fn check_properties(probe: &Probe, dense: usize) -> Vec<PropertyCheck> {
    check_properties_by(probe, dense, true)
}

/// [`check_properties`], reading phi(-a, -b) from the grid's mirror when `mirror` (and the
/// axes are symmetric), else evaluating it: the same result either way (tested).
fn check_properties_by(probe: &Probe, dense: usize, mirror: bool) -> Vec<PropertyCheck> {
    let s = probe.structure();
    let xs1 = axis_probes(&s.x1_breakpoints, dense);
    let xs2 = axis_probes(&s.x2_breakpoints, dense);
    let scale = s.delta.abs().max(1.0);
    let phi00 = probe.eval(0.0, 0.0);
    let col0: Vec<f64> = xs2.iter().map(|&b| probe.eval(0.0, b)).collect();
    let row0: Vec<f64> = xs1.iter().map(|&a| probe.eval(a, 0.0)).collect();
    let n = xs1.len() * xs2.len();
    let n1 = s.x1_breakpoints.first().copied().unwrap_or(1.0);
    let n2 = s.x2_breakpoints.first().copied().unwrap_or(1.0);
    let region = [
        1.5 * s.x1_breakpoints.iter().copied().fold(0.0, f64::max),
        1.5 * s.x2_breakpoints.iter().copied().fold(0.0, f64::max),
    ];

    // phi over the whole grid, row by row. Both axes are symmetric (every probe x comes with
    // -x, and the dense grid has integer numerators), so phi(-a, -b) is the grid's mirrored
    // entry and P2 needs no second evaluation; only where a or b is 0 is it evaluated again,
    // since -0.0 is not the grid's 0.0 and phi may tell them apart.
    let symmetric = |xs: &[f64]| xs.iter().zip(xs.iter().rev()).all(|(x, y)| *x == -*y);
    let grid: Option<Vec<f64>> = (mirror && symmetric(&xs1) && symmetric(&xs2)).then(|| {
        xs1.iter()
            .flat_map(|&a| xs2.iter().map(move |&b| (a, b)))
            .map(|(a, b)| probe.eval(a, b))
            .collect()
    });
    let (l1, l2) = (xs1.len(), xs2.len());
    let mut p2 = Worst::max(region);
    let mut p3a = Worst::min(region);
    let mut p3b = Worst::min(region);
    let mut p5 = Worst::max(region);
    for (i, &a) in xs1.iter().enumerate() {
        for (j, &b) in xs2.iter().enumerate() {
            let (v, mirror) = match &grid {
                Some(g) if a != 0.0 && b != 0.0 => {
                    (g[i * l2 + j], g[(l1 - 1 - i) * l2 + (l2 - 1 - j)])
                }
                Some(g) => (g[i * l2 + j], probe.eval(-a, -b)),
                None => (probe.eval(a, b), probe.eval(-a, -b)),
            };
            p2.see((v + mirror).abs(), a, b);
            p5.see(v.abs(), a, b);
            // sign(x) g / min(|x|, P1): the sector ratio near 0, g itself (scaled) far out,
            // so the worst case is informative at both ends.
            if a != 0.0 {
                p3a.see((v - col0[j]) * a.signum() / a.abs().min(n1), a, b);
            }
            if b != 0.0 {
                p3b.see((v - row0[i]) * b.signum() / b.abs().min(n2), a, b);
            }
        }
    }
    let mut p4 = Worst::min(region);
    let mut p6 = Worst::max(region);
    for (&a, &v) in xs1.iter().zip(&row0) {
        if a != 0.0 {
            p4.see(v.abs() / a.abs().min(n1), a, 0.0);
        }
        for band in &s.p6_bands {
            if a >= band.from.min(band.to) && a <= band.to.max(band.from) {
                let viol = (band.lo - v.abs()).max(v.abs() - band.hi).max(0.0);
                p6.see(if v.is_nan() { f64::INFINITY } else { viol }, a, 0.0);
            }
        }
    }
    let tol1 = 1e-12 * scale;
    let tol2 = 1e-9 * scale;
    // "Clearly positive": a true zero computed through different weights rounds to about
    // 1e-13 scale either way, so strict positivity needs a margin above rounding.
    let pos1 = 1e-9 * scale / n1;
    let pos2 = 1e-9 * scale / n2;
    vec![
        PropertyCheck {
            property: Property::P1,
            clause: "phi(0,0) = 0",
            passed: phi00.abs() <= tol1,
            worst: phi00.abs(),
            worst_is: "|phi(0,0)| in N m; passes if <= 1e-12 max(delta,1)",
            at: [0.0, 0.0],
            region,
            points: 1,
        },
        p2.finish(
            Property::P2,
            "phi(-x1,-x2) = -phi(x1,x2)",
            "max |phi(-x1,-x2) + phi(x1,x2)| in N m; passes if <= 1e-9 max(delta,1)",
            |w| w <= tol2,
            n,
        ),
        p3a.finish(
            Property::P3,
            "(21): x1 [phi(x1,x2) - phi(0,x2)] > 0 for x1 != 0",
            "min of sign(x1) (phi(x1,x2) - phi(0,x2)) / min(|x1|, P1 of q~) in N m/deg; passes if > 1e-9 max(delta,1)/P1",
            |w| w > pos1,
            n,
        ),
        p3b.finish(
            Property::P3,
            "(22): x2 [phi(x1,x2) - phi(x1,0)] > 0 for x2 != 0",
            "min of sign(x2) (phi(x1,x2) - phi(x1,0)) / min(|x2|, P1 of q~') in N m s/deg; passes if > 1e-9 max(delta,1)/P1",
            |w| w > pos2,
            n,
        ),
        p4.finish(
            Property::P4,
            "phi(x1,0) = 0 only at x1 = 0",
            "min of |phi(x1,0)| / min(|x1|, P1 of q~) over x1 != 0 in N m/deg; passes if > 1e-9 max(delta,1)/P1",
            |w| w > pos1,
            xs1.len(),
        ),
        p5.finish(
            Property::P5,
            "|phi(x1,x2)| <= delta",
            "max |phi| in N m; passes if <= delta (1 + 1e-12)",
            |w| w <= s.delta * (1.0 + 1e-12),
            n,
        ),
        p6.finish(
            Property::P6,
            "ybar^{k,0} <= |phi(x1,0)| <= ybar^{k+1,0} on interval k",
            "max violation of the band in N m; passes if <= 1e-9 max(delta,1)",
            |w| w <= tol2,
            xs1.len(),
        ),
    ]
}

/// Running worst case (NaN counts as the worst possible value). Of equal worst values the
/// first inside `region` is kept, so a tie between a point at 1e300 and one within the
/// supports reports the one a reader can place.
struct Worst {
    value: f64,
    at: [f64; 2],
    is_max: bool,
    region: [f64; 2],
}

impl Worst {
    fn new(is_max: bool, region: [f64; 2]) -> Worst {
        let value = if is_max {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        };
        Worst {
            value,
            at: [f64::NAN; 2],
            is_max,
            region,
        }
    }
    fn max(region: [f64; 2]) -> Worst {
        Worst::new(true, region)
    }
    fn min(region: [f64; 2]) -> Worst {
        Worst::new(false, region)
    }
    fn inside(&self, a: f64, b: f64) -> bool {
        a.abs() <= self.region[0] && b.abs() <= self.region[1]
    }
    fn see(&mut self, v: f64, a: f64, b: f64) {
        let v = if v.is_nan() {
            if self.is_max {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            }
        } else {
            v
        };
        let better = (self.is_max && v > self.value) || (!self.is_max && v < self.value);
        let tie_inside =
            v == self.value && self.inside(a, b) && !self.inside(self.at[0], self.at[1]);
        if better || tie_inside {
            self.value = v;
            self.at = [a, b];
        }
    }
    fn finish(
        self,
        property: Property,
        clause: &'static str,
        worst_is: &'static str,
        pass: impl Fn(f64) -> bool,
        points: usize,
    ) -> PropertyCheck {
        PropertyCheck {
            property,
            clause,
            passed: pass(self.value),
            worst: self.value,
            worst_is,
            at: self.at,
            region: self.region,
            points,
        }
    }
}

// ---------------------------------------------------------------------------------------
// Constants
// ---------------------------------------------------------------------------------------

/// Which kind of bound a constant is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BoundKind {
    /// The infimum over all inputs (the largest valid lower-bound constant).
    TightInfimum,
    /// The supremum over all inputs (the smallest valid upper-bound constant).
    TightSupremum,
    /// An estimate from sampling (minimum inference); not a proven bound.
    SampledEstimate,
}

impl BoundKind {
    /// The kind in words, for text and HTML reports.
    pub fn words(self) -> &'static str {
        match self {
            BoundKind::TightInfimum => "tight lower bound (infimum)",
            BoundKind::TightSupremum => "tight upper bound (supremum)",
            BoundKind::SampledEstimate => "estimate by sampling, not a proven bound",
        }
    }
}

impl Method {
    /// The method in words, for text and HTML reports.
    pub fn words(self) -> &'static str {
        match self {
            Method::GridVertices => "on the vertices of the breakpoint grid",
            Method::PiecewiseClosedForm => "piecewise closed form",
            Method::Formula => "formula",
            Method::Sampling => "dense sampling",
        }
    }
}

/// How a constant was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Enumerated on the vertices of the breakpoint grid (exact for bilinear cells).
    GridVertices,
    /// Piecewise closed form plus a one-dimensional root or minimum per segment.
    PiecewiseClosedForm,
    /// The formula delta = max |ybar| (P5), equal to the supremum of |phi|.
    Formula,
    /// Dense sampling of the map.
    Sampling,
}

/// One constant of docs/sfc.md §4 "Constants" in SI units.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct Constant {
    /// The value (see `unit`).
    pub value: f64,
    /// SI unit.
    pub unit: &'static str,
    /// Infimum / supremum / estimate.
    pub bound: BoundKind,
    /// How it was computed.
    pub method: Method,
    /// Where it is attained or approached: [q~ rad, q~' rad/s]; NaN (`null` in JSON) when no
    /// single point applies.
    #[schemars(with = "[Option<f64>; 2]")]
    pub at: [f64; 2],
    /// Whether `at` attains it (else it is a limit, see `limit`).
    pub attained: bool,
    /// The limit through which it is approached, if not attained (e.g. "q~ -> 0").
    pub limit: Option<&'static str>,
}

impl Constant {
    fn new(value: f64, unit: &'static str, bound: BoundKind, method: Method) -> Constant {
        Constant {
            value,
            unit,
            bound,
            method,
            at: [f64::NAN; 2],
            attained: true,
            limit: None,
        }
    }
}

/// The constants of docs/sfc.md §4 for one SFC, SI units (docs/stability.md §5).
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct Constants {
    /// alpha of Lemma 3 (43)-(44): |phi(x1,x2) - phi(0,x2)| >= alpha |tanh(x1)|, N m.
    pub alpha: Constant,
    /// beta of Lemma 2 (27): int_0^x phi(s,0) ds >= beta tanh(x)^2, N m.
    pub beta: Constant,
    /// zeta of P3 (22): x2 [phi(x1,x2) - phi(x1,0)] <= zeta x2^2, N m s/rad.
    pub zeta: Constant,
    /// rho of P3 (21): x1 [phi(x1,x2) - phi(0,x2)] <= rho x1^2, N m/rad.
    pub rho: Constant,
    /// delta of P5: |phi| <= delta = max |ybar|, N m.
    pub delta: Constant,
}

fn vertices(breaks: &[f64], with_zero: bool) -> Vec<f64> {
    let mut v: Vec<f64> = if with_zero { vec![0.0] } else { vec![] };
    for &b in breaks {
        v.extend([b, -b]);
    }
    v
}

/// Dense sample grid for the non-bilinear case: vertices, 32 points inside every cell and
/// points beyond the outermost breakpoint, both signs.
fn sample_grid(breaks: &[f64]) -> Vec<f64> {
    let mut v = vec![0.0];
    let mut prev = 0.0;
    for &b in breaks {
        for i in 1..=32 {
            let x = prev + (b - prev) * i as f64 / 32.0;
            v.extend([x, -x]);
        }
        prev = b;
    }
    for k in [1e-6, 1e-3] {
        let x = breaks.first().copied().unwrap_or(1.0) * k;
        v.extend([x, -x]);
    }
    for f in [1.5, 3.0, 10.0, 1e3] {
        v.extend([prev * f, -prev * f]);
    }
    v
}

/// sup of (phi(x1,x2) - phi(other axis 0)) / x (SI) over x != 0 on `input`'s axis, for
/// rho ((21), `Input::X1`) and zeta ((22), `Input::X2`).
fn sector_sup(probe: &Probe, input: Input) -> Constant {
    let s = probe.structure();
    let (own, other) = match input {
        Input::X1 => (&s.x1_breakpoints, &s.x2_breakpoints),
        Input::X2 => (&s.x2_breakpoints, &s.x1_breakpoints),
    };
    let (xs, ys, method, bound) = if s.bilinear {
        (
            vertices(own, false),
            vertices(other, true),
            Method::GridVertices,
            BoundKind::TightSupremum,
        )
    } else {
        let mut xs = sample_grid(own);
        xs.retain(|&x| x != 0.0);
        (
            xs,
            sample_grid(other),
            Method::Sampling,
            BoundKind::SampledEstimate,
        )
    };
    // (own, other) -> phi argument order.
    let swap = input == Input::X2;
    let eval = |x: f64, y: f64| {
        if swap {
            probe.eval(y, x)
        } else {
            probe.eval(x, y)
        }
    };
    let unit = if swap { "N m s/rad" } else { "N m/rad" };
    let mut best = Worst::max([f64::INFINITY; 2]);
    for &y in &ys {
        let base = eval(0.0, y);
        for &x in &xs {
            best.see((eval(x, y) - base) / x * DEG_PER_RAD, x, y);
        }
    }
    let mut c = Constant::new(best.value, unit, bound, method);
    c.at = match input {
        Input::X1 => [best.at[0] / DEG_PER_RAD, best.at[1] / DEG_PER_RAD],
        Input::X2 => [best.at[1] / DEG_PER_RAD, best.at[0] / DEG_PER_RAD],
    };
    c
}

/// alpha of Lemma 3 (43)-(44): inf over x1 != 0, x2 of |phi(x1,x2) - phi(0,x2)|/|tanh x1|.
fn alpha(probe: &Probe) -> Constant {
    let s = probe.structure();
    if !s.bilinear {
        return alpha_sampled(probe);
    }
    let nodes: Vec<f64> = std::iter::once(0.0)
        .chain(s.x1_breakpoints.iter().map(|b| b / DEG_PER_RAD))
        .collect();
    let v2s = vertices(&s.x2_breakpoints, true);
    let mut c = Constant::new(
        f64::INFINITY,
        "N m",
        BoundKind::TightInfimum,
        Method::PiecewiseClosedForm,
    );
    let mut take = |value: f64, at: [f64; 2], limit: Option<&'static str>| {
        if value < c.value || value.is_nan() {
            c.value = value;
            c.at = at;
            c.attained = limit.is_none();
            c.limit = limit;
        }
    };
    for sigma in [1.0, -1.0] {
        // h_j(v2) = sigma (phi(sigma a_j, v2) - phi(0, v2)); its sign must not change.
        let rows: Vec<Vec<f64>> = v2s
            .iter()
            .map(|&v2| {
                let base = probe.eval(0.0, v2);
                nodes
                    .iter()
                    .map(|&a| sigma * (probe.eval(sigma * a * DEG_PER_RAD, v2) - base))
                    .collect()
            })
            .collect();
        let sign = rows[0].get(1).copied().unwrap_or(0.0).signum();
        for (row, &v2) in rows.iter().zip(&v2s) {
            for (j, &h) in row.iter().enumerate().skip(1) {
                if h.is_nan() || h == 0.0 || h.signum() != sign {
                    // g vanishes (or changes sign) at some x1 != 0: the infimum is 0.
                    take(0.0, [sigma * nodes[j], v2 / DEG_PER_RAD], None);
                }
            }
        }
        for (row, &v2) in rows.iter().zip(&v2s) {
            let at2 = v2 / DEG_PER_RAD;
            let hh: Vec<f64> = row.iter().map(|h| h * sign).collect();
            let n = nodes.len() - 1;
            // First segment: H = slope a, H/tanh increases from its limit `slope` at 0.
            take(hh[1] / nodes[1], [0.0, at2], Some("q~ -> 0"));
            for j in 1..n {
                let (a0, a1, h0, h1) = (nodes[j], nodes[j + 1], hh[j], hh[j + 1]);
                let slope = (h1 - h0) / (a1 - a0);
                let f = |a: f64| (h0 + slope * (a - a0)) / a.tanh();
                take(f(a0), [sigma * a0, at2], None);
                take(f(a1), [sigma * a1, at2], None);
                // Stationary point: slope (sinh(2a)/2 - a) = h0 - slope a0, monotone in a.
                let c0 = h0 - slope * a0;
                let st = |a: f64| slope * ((2.0 * a).sinh() / 2.0 - a) - c0;
                let hi = a1.min(300.0);
                if hi > a0 && st(a0).signum() != st(hi).signum() {
                    let a = bisect(st, a0, hi);
                    take(f(a), [sigma * a, at2], None);
                }
            }
            // Beyond the last breakpoint H is constant: H/tanh decreases to H.
            take(hh[n], [sigma * nodes[n], at2], Some("|q~| -> infinity"));
        }
    }
    c
}

fn alpha_sampled(probe: &Probe) -> Constant {
    let s = probe.structure();
    let mut xs = sample_grid(&s.x1_breakpoints);
    xs.retain(|&x| x != 0.0);
    xs.extend([1e4 * DEG_PER_RAD, -1e4 * DEG_PER_RAD]);
    let ys = sample_grid(&s.x2_breakpoints);
    let mut best = Worst::min([f64::INFINITY; 2]);
    for &y in &ys {
        let base = probe.eval(0.0, y);
        for &x in &xs {
            let v = (probe.eval(x, y) - base).abs() / (x / DEG_PER_RAD).tanh().abs();
            best.see(v, x, y);
        }
    }
    let mut c = Constant::new(
        best.value,
        "N m",
        BoundKind::SampledEstimate,
        Method::Sampling,
    );
    c.at = [best.at[0] / DEG_PER_RAD, best.at[1] / DEG_PER_RAD];
    c
}

/// beta of Lemma 2 (27): inf over x != 0 of int_0^x phi(s,0) ds / tanh(x)^2, SI (N m).
/// phi(s,0) is piecewise linear in s for both inferences, so the integral is piecewise
/// quadratic in closed form; each segment's ratio is minimised by sampling plus golden
/// section, the limit at 0 is phi'(0)/2.
fn beta(probe: &Probe) -> Constant {
    let s = probe.structure();
    let nodes: Vec<f64> = std::iter::once(0.0)
        .chain(s.x1_breakpoints.iter().map(|b| b / DEG_PER_RAD))
        .collect();
    let n = nodes.len() - 1;
    let mut c = Constant::new(
        f64::INFINITY,
        "N m",
        BoundKind::TightInfimum,
        Method::PiecewiseClosedForm,
    );
    let mut take = |value: f64, at: f64, limit: Option<&'static str>| {
        if value < c.value || value.is_nan() {
            c.value = value;
            c.at = [at, 0.0];
            c.attained = limit.is_none();
            c.limit = limit;
        }
    };
    for sigma in [1.0, -1.0] {
        // q(u) = sigma phi(sigma u, 0): int_0^{sigma a} phi = int_0^a q.
        let q: Vec<f64> = nodes
            .iter()
            .map(|&a| sigma * probe.eval_si(sigma * a, 0.0))
            .collect();
        let mut cum = vec![0.0; n + 1];
        for j in 0..n {
            cum[j + 1] = cum[j] + 0.5 * (nodes[j + 1] - nodes[j]) * (q[j] + q[j + 1]);
        }
        // Limit at 0: I ~ q0 a + q'(0) a^2 / 2.
        if q[0] != 0.0 || q[0].is_nan() {
            let v = if q[0] > 0.0 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            };
            take(
                if q[0].is_nan() { f64::NAN } else { v },
                0.0,
                Some("x -> 0"),
            );
        } else {
            take(0.5 * (q[1] - q[0]) / nodes[1], 0.0, Some("x -> 0"));
        }
        for j in 0..n {
            let (a0, a1) = (nodes[j], nodes[j + 1]);
            let (q0, i0) = (q[j], cum[j]);
            let k = (q[j + 1] - q[j]) / (a1 - a0);
            let f = |a: f64| {
                let d = a - a0;
                (i0 + q0 * d + 0.5 * k * d * d) / a.tanh().powi(2)
            };
            let lo = if j == 0 { a1 * 1e-6 } else { a0 };
            let (x, v) = minimise(f, lo, a1, 64);
            take(v, sigma * x, None);
        }
        // Beyond the last breakpoint: I = I_n + q_n (a - a_n), linear.
        let (an, qn, i_n) = (nodes[n], q[n], cum[n]);
        let f = |a: f64| (i_n + qn * (a - an)) / a.tanh().powi(2);
        if qn < 0.0 {
            take(
                f64::NEG_INFINITY,
                sigma * f64::INFINITY,
                Some("|x| -> infinity"),
            );
        } else {
            let hi = an.max(TANH_FLAT);
            if hi > an {
                let (x, v) = minimise(f, an, hi, 256);
                take(v, sigma * x, None);
            }
            take(f(an), sigma * an, None);
            if qn == 0.0 {
                take(i_n, sigma * an, Some("|x| -> infinity"));
            }
        }
    }
    c
}

/// Minimum of f on [lo, hi]: `samples` uniform samples, then golden section in the
/// bracket around the best sample.
fn minimise(f: impl Fn(f64) -> f64, lo: f64, hi: f64, samples: usize) -> (f64, f64) {
    let mut best = (lo, f(lo));
    let h = (hi - lo) / samples as f64;
    let mut best_i = 0;
    for i in 1..=samples {
        let x = if i == samples { hi } else { lo + h * i as f64 };
        let v = f(x);
        if v < best.1 {
            best = (x, v);
            best_i = i;
        }
    }
    let mut a = lo + h * best_i.saturating_sub(1) as f64;
    let mut b = (lo + h * (best_i + 1) as f64).min(hi);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a) <= 1e-15 * b.abs().max(1e-300) {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    for (x, v) in [(c, fc), (d, fd)] {
        if v < best.1 {
            best = (x, v);
        }
    }
    best
}

/// Root of a function with a sign change on [a, b], by bisection to full precision.
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if f(m).signum() == fa.signum() {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// All constants of docs/sfc.md §4 in SI units (docs/stability.md §5) for the map of `probe`.
pub fn constants(probe: &Probe) -> Constants {
    let s = probe.structure();
    let mut delta = Constant::new(s.delta, "N m", BoundKind::TightSupremum, Method::Formula);
    // The supremum of |phi| is reached where one rule fires alone: at a vertex.
    let mut best = Worst::max([f64::INFINITY; 2]);
    for &a in &vertices(&s.x1_breakpoints, true) {
        for &b in &vertices(&s.x2_breakpoints, true) {
            best.see(probe.eval(a, b).abs(), a, b);
        }
    }
    delta.at = [best.at[0] / DEG_PER_RAD, best.at[1] / DEG_PER_RAD];
    delta.attained = (best.value - s.delta).abs() <= 1e-12 * s.delta.abs();
    Constants {
        alpha: alpha(probe),
        beta: beta(probe),
        zeta: sector_sup(probe, Input::X2),
        rho: sector_sup(probe, Input::X1),
        delta,
    }
}

// ---------------------------------------------------------------------------------------
// Inert parameters, local gains, the bundle
// ---------------------------------------------------------------------------------------

/// A support or singleton that cannot change phi under the rule table.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct InertParameter {
    /// Spec field: "x1_supports", "x2_supports" or "singletons".
    pub field: &'static str,
    /// Name in docs/sfc.md §4's notation: "P2", "Y1", ...
    pub name: String,
    /// 0-based index in the field's vector.
    pub index: usize,
    /// Its value (deg, deg/s or N m).
    pub value: f64,
    /// Why it is inert, from the rule table.
    pub reason: String,
    /// Numeric confirmation: max |phi change| (N m) over a dense grid when the parameter is
    /// moved to another valid value.
    pub max_phi_change_when_moved: f64,
}

/// Supports and singletons of `sfc` that cannot change phi, with the structural reason and a
/// numeric confirmation.
///
/// A breakpoint b_j of an input is inert iff the sets full at b_{j-1}, b_j, b_{j+1}
/// (b_{n+1} := b_n) have identical rule-table columns (q~) or rows (q~') on both signs: phi
/// is then constant across the transitions that b_j bounds. Under minimum inference those
/// columns must in addition be constant, since min weights do not factor. A singleton is
/// inert iff no rule uses it.
pub fn inert_parameters(sfc: &Sfc) -> Vec<InertParameter> {
    let spec = sfc.spec();
    let mut out = Vec::new();
    for input in [Input::X1, Input::X2] {
        let other_m = sfc.half_sets(match input {
            Input::X1 => Input::X2,
            Input::X2 => Input::X1,
        }) as i64;
        // Consequent line of set l of this input: a column (q~) or a row (q~').
        let line = |l: i64| -> Vec<i32> {
            (-other_m..=other_m)
                .map(|o| match input {
                    Input::X1 => spec.rule(l, o).unwrap_or(i32::MIN),
                    Input::X2 => spec.rule(o, l).unwrap_or(i32::MIN),
                })
                .collect()
        };
        let n = sfc.breakpoints(input).len();
        for j in 1..=n {
            let sets: Vec<i64> = [j - 1, j, (j + 1).min(n)]
                .iter()
                .filter_map(|&k| sfc.full_set_at(input, k))
                .map(|l| l as i64)
                .collect();
            let same = |sigma: i64| {
                sets.iter()
                    .all(|&l| line(sigma * l) == line(sigma * sets[0]))
            };
            let flat_ok = spec.inference == Inference::Product
                || sets
                    .iter()
                    .all(|&l| line(l).windows(2).all(|w| w[0] == w[1]));
            if !(same(1) && same(-1) && flat_ok) {
                continue;
            }
            let mut distinct: Vec<i64> = sets.clone();
            distinct.dedup();
            let what = match input {
                Input::X1 => "columns l1",
                Input::X2 => "rows l2",
            };
            let list = distinct
                .iter()
                .map(|l| format!("+-{l}"))
                .collect::<Vec<_>>()
                .join(" and ");
            let reason = if distinct.len() == 1 {
                format!(
                    "P{j} lies inside set +-{} of input {} alone, so moving it changes no membership that matters",
                    distinct[0],
                    input.words()
                )
            } else {
                format!(
                    "{what} = {list} of the rule table are identical, so P{j} only moves the boundary between sets of input {} with the same consequents",
                    input.words()
                )
            };
            let value = sfc.breakpoints(input)[j - 1];
            let lower = if j == 1 {
                0.0
            } else {
                sfc.breakpoints(input)[j - 2]
            };
            let moved = 0.5 * (lower + value);
            let change = moved_change(sfc, |s| match input {
                Input::X1 => s.x1_supports[j - 1] = moved,
                Input::X2 => s.x2_supports[j - 1] = moved,
            });
            out.push(InertParameter {
                field: input.supports_field(),
                name: format!("P{j}"),
                index: j - 1,
                value,
                reason,
                max_phi_change_when_moved: change,
            });
        }
    }
    let used: Vec<usize> = spec
        .rules
        .iter()
        .flatten()
        .map(|r| r.unsigned_abs() as usize)
        .collect();
    for (i, &y) in spec.singletons.iter().enumerate() {
        if used.contains(&(i + 1)) {
            continue;
        }
        let lower = if i == 0 { 0.0 } else { spec.singletons[i - 1] };
        let change = moved_change(sfc, |s| s.singletons[i] = 0.5 * (lower + y));
        out.push(InertParameter {
            field: "singletons",
            name: format!("Y{}", i + 1),
            index: i,
            value: y,
            reason: format!("no rule of the table has consequent +-{}", i + 1),
            max_phi_change_when_moved: change,
        });
    }
    out
}

/// max |phi' - phi| over the property grid after `edit` (NaN if the edit makes it invalid).
fn moved_change(sfc: &Sfc, edit: impl FnOnce(&mut SfcSpec)) -> f64 {
    let mut spec = sfc.spec().clone();
    edit(&mut spec);
    let Ok(moved) = Sfc::new(spec) else {
        return f64::NAN;
    };
    let xs1 = axis_probes(sfc.breakpoints(Input::X1), 120);
    let xs2 = axis_probes(sfc.breakpoints(Input::X2), 120);
    let mut worst = 0.0_f64;
    for &a in &xs1 {
        for &b in &xs2 {
            worst = worst.max((moved.phi(a, b) - sfc.phi(a, b)).abs());
        }
    }
    worst
}

/// Equivalent PD gains of the map at the origin (SI): one-sided slopes of phi along each
/// axis. phi is linear on the first cell along both axes (for both inferences, one input at
/// its Z core), so the secant to the first breakpoint is the exact one-sided derivative.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct LocalGains {
    /// dphi/dq~ at (0,0) from the right, N m/rad (compare with Kp of (11)).
    pub kp: f64,
    /// dphi/dq~ at (0,0) from the left, N m/rad (equal to `kp` for an antisymmetric map).
    pub kp_left: f64,
    /// dphi/dq~' at (0,0) from the right, N m s/rad (compare with Kv of (11)).
    pub kv: f64,
    /// dphi/dq~' at (0,0) from the left, N m s/rad.
    pub kv_left: f64,
}

/// The local PD gains of `probe`'s map at the origin.
pub fn local_gains(probe: &Probe) -> LocalGains {
    let s = probe.structure();
    let b1 = s.x1_breakpoints.first().copied().unwrap_or(f64::NAN);
    let b2 = s.x2_breakpoints.first().copied().unwrap_or(f64::NAN);
    let p0 = probe.eval(0.0, 0.0);
    LocalGains {
        kp: (probe.eval(b1, 0.0) - p0) / b1 * DEG_PER_RAD,
        kp_left: (p0 - probe.eval(-b1, 0.0)) / b1 * DEG_PER_RAD,
        kv: (probe.eval(0.0, b2) - p0) / b2 * DEG_PER_RAD,
        kv_left: (p0 - probe.eval(0.0, -b2)) / b2 * DEG_PER_RAD,
    }
}

/// Everything [`analyse`] finds about one SFC.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct Analysis {
    /// Numeric checks of P1..P6 (P3 as two clauses).
    pub properties: Vec<PropertyCheck>,
    /// Whether every property check passed.
    pub properties_hold: bool,
    /// alpha, beta, zeta, rho, delta in SI units.
    pub constants: Constants,
    /// Supports and singletons that cannot change phi.
    pub inert: Vec<InertParameter>,
    /// Equivalent PD gains at the origin.
    pub local_gains: LocalGains,
}

/// The six sectorial conditions of docs/sfc.md §4, condition `k` at index `k - 1`, as the design
/// report names them (the numbers of [`crate::SfcError::condition`]).
pub const SECTORIAL_CONDITIONS: [&str; 6] = [
    "1 two inputs, one output; odd numbers of sets and singletons; table shape",
    "2 sets symmetric about zero; supports strictly increasing, finite, positive",
    "3 adjacent sets complementary, convex; triangle at zero",
    "4 consequents non-decreasing; r(0,0) = 0; antisymmetric",
    "5 Lemma 3 distinctness (42)",
    "6 centre-average defuzzifier, product or minimum inference",
];

/// Number of uniform grid points per axis used by [`analyse`] for the property checks.
pub const DENSE_POINTS: usize = 400;

/// Properties, constants, inert parameters and local gains of a validated SFC.
pub fn analyse(sfc: &Sfc) -> Analysis {
    let probe = Probe::from_sfc(sfc);
    let properties = check_properties(&probe, DENSE_POINTS);
    Analysis {
        properties_hold: properties.iter().all(|p| p.passed),
        properties,
        constants: constants(&probe),
        inert: inert_parameters(sfc),
        local_gains: local_gains(&probe),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimise_finds_interior_and_end_minima() {
        // (x - 0.3)^2 + 1 on [0, 1]: minimum 1 at 0.3.
        let (x, v) = minimise(|x| (x - 0.3) * (x - 0.3) + 1.0, 0.0, 1.0, 16);
        assert!((x - 0.3).abs() < 1e-7 && (v - 1.0).abs() < 1e-14, "{x} {v}");
        // Increasing function: minimum at the left end.
        let (x, v) = minimise(|x| x.exp(), 2.0, 3.0, 8);
        assert_eq!((x, v), (2.0, 2f64.exp()));
    }

    #[test]
    fn bisect_solves_cosine() {
        let r = bisect(f64::cos, 1.0, 2.0);
        assert!((r - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn raw_membership_of_trapezoidal_sets() {
        // Supports 1, 2, 4 (m = 2): PS = trap(0, 1, 2, 4), PB = shoulder on [2, 4].
        let ps = [1.0, 2.0, 4.0];
        let mu = |l, x| raw_membership(Family::Trapezoidal, &ps, 2, l, x);
        assert_eq!(mu(0, 0.25), 0.75);
        assert_eq!(mu(1, 0.25), 0.25);
        assert_eq!(mu(1, 3.0), 0.5);
        assert_eq!(mu(2, 3.0), 0.5);
        assert_eq!(mu(-2, -9.0), 1.0);
        assert_eq!(mu(2, -9.0), 0.0);
        assert_eq!(mu(3, 1.0), 0.0);
    }

    #[test]
    fn mirrored_grid_gives_the_checks_of_two_evaluations() {
        // The paper's joint-1 SFC and edits of it that break P2, P3 and P5 in places, so
        // the worst cases and where they sit are not all trivial.
        let base = SfcSpec {
            family: Family::Trapezoidal,
            inference: Inference::Product,
            x1_supports: vec![6.518, 53.77, 125.5],
            x2_supports: vec![122.2, 138.5, 871.8],
            singletons: vec![82.29, 204.5],
            rules: crate::paper_rule_table(),
        };
        let mut tri = base.clone();
        tri.family = Family::Triangular;
        tri.inference = Inference::Minimum;
        tri.x1_supports = vec![6.518, 53.77];
        tri.x2_supports = vec![122.2, 138.5];
        let p0 = Probe::from_spec_unchecked(&base).unwrap();
        let p0 = &p0;
        let probes = [
            Probe::from_spec_unchecked(&base).unwrap(),
            Probe::from_spec_unchecked(&tri).unwrap(),
            // Not odd (P2), not a sector in x1 (P3 (21)), and telling -0.0 from 0.0.
            Probe::from_spec_unchecked(&base)
                .unwrap()
                .with_eval(move |a, b| p0.eval(a, b) + 1e-3 * a * a.abs() - 0.9 * a),
            Probe::from_spec_unchecked(&base)
                .unwrap()
                .with_eval(move |a, b| {
                    p0.eval(a, b) + if a.is_sign_negative() { 1e-6 } else { 0.0 } + 1e-9 * b * b
                }),
        ];
        for (n, probe) in probes.iter().enumerate() {
            let fast = check_properties_by(probe, 60, true);
            let slow = check_properties_by(probe, 60, false);
            assert!(
                n < 2 || fast.iter().any(|c| !c.passed),
                "probe {n} passes everything"
            );
            assert_eq!(fast.len(), slow.len());
            for (f, w) in fast.iter().zip(&slow) {
                assert_eq!(
                    (
                        f.passed,
                        f.worst.to_bits(),
                        f.at.map(f64::to_bits),
                        f.points
                    ),
                    (
                        w.passed,
                        w.worst.to_bits(),
                        w.at.map(f64::to_bits),
                        w.points
                    ),
                    "spec {n}, {:?} {}",
                    f.property,
                    f.clause
                );
            }
        }
    }

    #[test]
    fn axis_probes_are_symmetric_and_include_breakpoints() {
        let v = axis_probes(&[1.0, 5.0], 10);
        for x in &v {
            assert!(v.contains(&-x), "{x}");
        }
        for x in [0.0, 1.0, 5.0, -5.0, 1e300] {
            assert!(v.contains(&x), "{x}");
        }
    }
}
