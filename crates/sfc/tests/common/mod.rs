//! Shared test helpers: the paper's SFCs (docs/paper-values.md §6, with the crate's Table 1,
//! which the hand derivations of the tests check) and an independent reference evaluation
//! (memberships written straight from the definitions of docs/sfc.md §4, all rules summed).
#![allow(dead_code)]

use sfc::{paper_rule_table, Family, Inference, SfcSpec};

/// A trapezoidal product SFC with Table 1: supports `x1`, `x2`, singletons `y`.
fn trapezoidal_product(x1: [f64; 3], x2: [f64; 3], y: [f64; 2]) -> SfcSpec {
    SfcSpec {
        family: Family::Trapezoidal,
        inference: Inference::Product,
        x1_supports: x1.to_vec(),
        x2_supports: x2.to_vec(),
        singletons: y.to_vec(),
        rules: paper_rule_table(),
    }
}

/// The paper's joint-1 SFC (docs/paper-values.md §6).
pub fn paper_joint1() -> SfcSpec {
    trapezoidal_product([6.518, 53.77, 125.5], [122.2, 138.5, 871.8], [82.29, 204.5])
}

/// The paper's joint-2 SFC (docs/paper-values.md §6).
pub fn paper_joint2() -> SfcSpec {
    trapezoidal_product([5.982, 36.67, 163.5], [153.8, 318.7, 1016.0], [15.0, 180.0])
}

fn trapezoid(a: f64, b: f64, c: f64, d: f64, x: f64) -> f64 {
    if x <= a || x >= d {
        0.0
    } else if x < b {
        (x - a) / (b - a)
    } else if x <= c {
        1.0
    } else {
        (d - x) / (d - c)
    }
}

/// The outermost set's rise: 0 up to a, 1 from b on, linear between.
fn ramp(a: f64, b: f64, x: f64) -> f64 {
    if x <= a {
        0.0
    } else if x >= b {
        1.0
    } else {
        (x - a) / (b - a)
    }
}

/// mu of set l (-m..m) at x, straight from docs/sfc.md §4's definitions (positive side, mirrored).
pub fn reference_membership(family: Family, supports: &[f64], m: usize, l: i64, x: f64) -> f64 {
    let (l, x) = if l < 0 { (-l, -x) } else { (l, x) };
    let l = l as usize;
    if l > m {
        return 0.0;
    }
    let p = |i: usize| if i == 0 { 0.0 } else { supports[i - 1] };
    if l == 0 {
        // triangle(-P1, 0, P1)
        return (1.0 - x.abs() / p(1)).max(0.0);
    }
    match family {
        Family::Trapezoidal => {
            if l < m {
                trapezoid(p(2 * l - 2), p(2 * l - 1), p(2 * l), p(2 * l + 1), x)
            } else {
                ramp(p(2 * m - 2), p(2 * m - 1), x)
            }
        }
        Family::Triangular => {
            if l < m {
                trapezoid(p(l - 1), p(l), p(l), p(l + 1), x)
            } else {
                ramp(p(m - 1), p(m), x)
            }
        }
    }
}

/// phi by summing every rule of the table (no fast path), centre average.
pub fn reference_phi(spec: &SfcSpec, x1: f64, x2: f64) -> f64 {
    let m2 = spec.rules.len() / 2;
    let m1 = spec.rules[0].len() / 2;
    let (mut num, mut den) = (0.0, 0.0);
    for (row, rr) in spec.rules.iter().enumerate() {
        let l2 = row as i64 - m2 as i64;
        let mu2 = reference_membership(spec.family, &spec.x2_supports, m2, l2, x2);
        for (col, &r) in rr.iter().enumerate() {
            let l1 = col as i64 - m1 as i64;
            let mu1 = reference_membership(spec.family, &spec.x1_supports, m1, l1, x1);
            let w = match spec.inference {
                Inference::Product => mu1 * mu2,
                Inference::Minimum => mu1.min(mu2),
            };
            let y = match r {
                0 => 0.0,
                r if r > 0 => spec.singletons[r as usize - 1],
                r => -spec.singletons[(-r) as usize - 1],
            };
            num += w * y;
            den += w;
        }
    }
    num / den
}
