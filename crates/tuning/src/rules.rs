//! Rule tables as genes, and the parameters a rule table makes inert (docs/sfc.md §4).
//!
//! [`decode_rules`] maps genes in [0, 1] onto rule tables that satisfy every sectorial
//! condition on consequents by construction (monotone left to right and top to bottom,
//! r(0,0) = 0, antisymmetric, Lemma 3 distinctness (42), |r| <= m') and whose every column
//! steps strictly from row 0 to rows +-1, which the sector condition (22) of P3 needs (a
//! column constant there makes phi(x1,x2) = phi(x1,0) on that set's core). [`inert_supports`] and
//! [`inert_singletons`] find the parameters that cannot change phi under a given table.

use sfc::{Family, Inference, Input};

/// Number of genes [`decode_rules`] reads for a table of `2 m1 + 1` columns and
/// `2 m2 + 1` rows: m1 for the positive half of row 0, then `2 m1 + 1` per row l2 = 1..m2.
pub fn rule_genes(m1: usize, m2: usize) -> usize {
    m1 + (2 * m1 + 1) * m2
}

/// An integer in `lo..=hi` from a gene in [0, 1] (equal-width bins).
fn pick(lo: i32, hi: i32, g: f64) -> i32 {
    let span = (hi - lo + 1) as f64;
    let k = (g.clamp(0.0, 1.0) * span).floor() as i32;
    lo + k.min(hi - lo)
}

/// A rule table (`rules[row][col]`, rows l2 = -m2..m2, columns l1 = -m1..m1) from
/// [`rule_genes`]`(m1, m2)` genes in [0, 1], for `mp` = m' >= 2 positive output singletons.
///
/// Construction: row 0 is `-a_m1 .. -a_1, 0, a_1 .. a_m1` with `1 <= a_1 <= .. <= a_m1 <= m' - 1`
/// (room for the strict step up into row 1 in column m1).
/// Rows l2 = 1..m2 are filled left to right, each entry drawn from the interval
/// `[max(left + s, below), m' - strict steps still to come]`, where `s = 1` on the two steps
/// into columns 0 and 1 (Lemma 3 makes them strict, monotonicity makes them increase) and 0
/// elsewhere; `below` is the entry of row l2 - 1 (top-to-bottom monotonicity). The interval
/// is never empty: the row below is itself feasible. In row 1, `below` is raised to
/// `r(l1, 0) + 1`: (22) of P3 needs `r(l1, 1) > r(l1, 0)` in every column (at the core of set
/// l1, phi(x1, x2) - phi(x1, 0) = mu_1(x2) (ybar^{r(l1,1)} - ybar^{r(l1,0)}) for small x2 > 0);
/// the interval stays non-empty since `a_m1 <= m' - 1` and, for l1 <= 0, `r(l1, 0) + 1 <= 1
/// <= m' - 1`. Rows l2 < 0 follow by antisymmetry `r(l1, -l2) = -r(-l1, l2)`, which also
/// carries monotonicity, distinctness and the strict step into row -1 over.
///
/// With m' = 1 no table satisfies (22) (row 0 already reaches +-m'), hence the panic;
/// [`crate::tuning::TuningDoc::validate`] refuses rule search with fewer than 2 singletons.
///
/// # Panics
/// If `genes.len() != rule_genes(m1, m2)` or `mp < 2`.
pub fn decode_rules(genes: &[f64], m1: usize, m2: usize, mp: usize) -> Vec<Vec<i32>> {
    assert_eq!(genes.len(), rule_genes(m1, m2), "rule gene count");
    assert!(
        mp >= 2,
        "rule search needs at least two positive singletons"
    );
    let (m1i, m2i, mpi) = (m1 as i32, m2 as i32, mp as i32);
    let cols = 2 * m1 + 1;
    let mut t = vec![vec![0i32; cols]; 2 * m2 + 1];
    let row = |l2: i32| (l2 + m2i) as usize;
    let col = |l1: i32| (l1 + m1i) as usize;
    let mut g = genes.iter().copied();
    // Row 0.
    let mut prev = 1;
    for l1 in 1..=m1i {
        let a = pick(prev, mpi - 1, g.next().unwrap_or(0.0));
        t[row(0)][col(l1)] = a;
        t[row(0)][col(-l1)] = -a;
        prev = a;
    }
    // Rows 1..=m2.
    for l2 in 1..=m2i {
        let mut left = -mpi;
        for l1 in -m1i..=m1i {
            let (lo, hi) = entry_bounds(l1, l2, m1i, mpi, left, t[row(l2 - 1)][col(l1)]);
            debug_assert!(lo <= hi, "rule decoding interval empty");
            let v = pick(lo, hi.max(lo), g.next().unwrap_or(0.0));
            t[row(l2)][col(l1)] = v;
            left = v;
        }
    }
    for l2 in 1..=m2i {
        for l1 in -m1i..=m1i {
            t[row(-l2)][col(l1)] = -t[row(l2)][col(-l1)];
        }
    }
    t
}

/// The admissible range `[lo, hi]` of entry (l1, l2 > 0) given its left neighbour `left` (or
/// -m' at the row start) and the entry below it in row l2 - 1: monotone left to right and
/// top to bottom, strictly increasing where Lemma 3 (42) needs it (into columns 0 and 1) and
/// where (22) needs it (from row 0 into row 1), and leaving room for the strict steps still
/// to come on the right. Shared by [`decode_rules`] and [`encode_rules`], which must agree
/// exactly.
fn entry_bounds(l1: i32, l2: i32, m1i: i32, mpi: i32, left: i32, below: i32) -> (i32, i32) {
    let below = below + i32::from(l2 == 1);
    let s = i32::from(l1 == 0 || l1 == 1);
    let strict_right = i32::from(l1 < 0) + i32::from(l1 < 1);
    let lo = if l1 == -m1i {
        below.max(-mpi)
    } else {
        (left + s).max(below)
    };
    (lo, mpi - strict_right)
}

/// Genes that [`decode_rules`] turns into `table` (the centre of each entry's bin), if the
/// table is reachable (it is whenever it satisfies the sectorial conditions, steps strictly
/// from row 0 into row 1 in every column, and `mp >= 2`).
pub fn encode_rules(table: &[Vec<i32>], mp: usize) -> Option<Vec<f64>> {
    let m2 = table.len() / 2;
    let m1 = table.first()?.len() / 2;
    let (m1i, m2i, mpi) = (m1 as i32, m2 as i32, mp as i32);
    let row = |l2: i32| (l2 + m2i) as usize;
    let col = |l1: i32| (l1 + m1i) as usize;
    let mut genes = Vec::with_capacity(rule_genes(m1, m2));
    let gene = |lo: i32, hi: i32, v: i32| -> Option<f64> {
        if v < lo || v > hi {
            return None;
        }
        Some(((v - lo) as f64 + 0.5) / (hi - lo + 1) as f64)
    };
    if mp < 2 {
        return None;
    }
    let mut prev = 1;
    for l1 in 1..=m1i {
        let a = table[row(0)][col(l1)];
        genes.push(gene(prev, mpi - 1, a)?);
        prev = a;
    }
    for l2 in 1..=m2i {
        let mut left = -mpi;
        for l1 in -m1i..=m1i {
            let (lo, hi) = entry_bounds(l1, l2, m1i, mpi, left, table[row(l2 - 1)][col(l1)]);
            let v = table[row(l2)][col(l1)];
            genes.push(gene(lo, hi, v)?);
            left = v;
        }
    }
    (decode_rules(&genes, m1, m2, mp) == table).then_some(genes)
}

/// Whether the sets `t` and `t + 1` of `input` (and their mirrors `-t`, `-(t + 1)`) carry
/// identical consequents for every set of the other input: then only the sum of their
/// memberships enters phi.
fn flat_transition(table: &[Vec<i32>], input: Input, t: usize) -> bool {
    let m1 = table[0].len() / 2;
    let m2 = table.len() / 2;
    let (a, b, ma, mb) = (t as i64, t as i64 + 1, -(t as i64), -(t as i64 + 1));
    match input {
        Input::X1 => table.iter().all(|r| {
            let c = |l: i64| r[(l + m1 as i64) as usize];
            c(a) == c(b) && c(ma) == c(mb)
        }),
        Input::X2 => {
            let r = |l: i64| &table[(l + m2 as i64) as usize];
            r(a) == r(b) && r(ma) == r(mb)
        }
    }
}

/// 0-based indices (into the support vector P1, P2, ...) of the supports of `input` that
/// cannot change phi under `table`.
///
/// With product inference phi = sum mu_l1 mu_l2 ybar, so when the sets on both sides of a
/// transition carry identical consequents, only mu_t + mu_{t+1} matters, and that sum is 1
/// across the transition whatever its breakpoints are. A support is inert when every
/// transition it shapes is such a flat one: trapezoidal P_{2t}, P_{2t+1} shape transition t
/// (between sets t and t+1); triangular P_k shapes transitions k-1 and k. Lemma 3 keeps the
/// transition 0 -> 1 from ever being flat, so P1 is never inert. With minimum inference the
/// split between the two memberships does matter, and nothing is reported.
pub fn inert_supports(
    table: &[Vec<i32>],
    family: Family,
    inference: Inference,
    input: Input,
) -> Vec<usize> {
    if inference != Inference::Product || table.is_empty() {
        return Vec::new();
    }
    let m = match input {
        Input::X1 => table[0].len() / 2,
        Input::X2 => table.len() / 2,
    };
    let n = family.supports_needed(m);
    let flat: Vec<bool> = (0..m).map(|t| flat_transition(table, input, t)).collect();
    (1..=n)
        .filter(|&j| match family {
            Family::Trapezoidal => flat[j / 2],
            Family::Triangular => flat[j - 1] && (j == m || flat[j]),
        })
        .map(|j| j - 1)
        .collect()
}

/// 0-based indices (into Y1, Y2, ...) of the singletons no rule of `table` refers to.
pub fn inert_singletons(table: &[Vec<i32>], mp: usize) -> Vec<usize> {
    (1..=mp)
        .filter(|&r| {
            !table
                .iter()
                .flatten()
                .any(|&v| v.unsigned_abs() as usize == r)
        })
        .map(|r| r - 1)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use sfc::{paper_rule_table, Sfc, SfcSpec};

    fn spec(table: Vec<Vec<i32>>, family: Family, mp: usize) -> SfcSpec {
        let m1 = table[0].len() / 2;
        let m2 = table.len() / 2;
        SfcSpec {
            family,
            inference: Inference::Product,
            x1_supports: (1..=family.supports_needed(m1))
                .map(|k| 3.0 * k as f64)
                .collect(),
            x2_supports: (1..=family.supports_needed(m2))
                .map(|k| 20.0 * k as f64)
                .collect(),
            singletons: (1..=mp).map(|k| 10.0 * k as f64).collect(),
            rules: table,
        }
    }

    #[test]
    fn table1_round_trips_and_has_inert_p2_p3() {
        let t = paper_rule_table();
        let g = encode_rules(&t, 2).expect("Table 1 is reachable");
        assert_eq!(decode_rules(&g, 2, 2, 2), t);
        // docs/sfc.md §4 note: P2 and P3 (indices 1, 2) of both inputs are inert; P1 is not.
        for input in [Input::X1, Input::X2] {
            assert_eq!(
                inert_supports(&t, Family::Trapezoidal, Inference::Product, input),
                vec![1, 2]
            );
            assert!(inert_supports(&t, Family::Trapezoidal, Inference::Minimum, input).is_empty());
        }
        assert!(inert_singletons(&t, 2).is_empty());
        assert_eq!(inert_singletons(&t, 3), vec![2]);
    }

    #[test]
    fn a_table_without_flat_transitions_has_no_inert_support() {
        // r = l1 + l2 with m' = 4: every column (and row) differs from its neighbour.
        let t: Vec<Vec<i32>> = (-2..=2)
            .map(|l2: i32| (-2..=2).map(|l1: i32| l1 + l2).collect())
            .collect();
        assert!(Sfc::new(spec(t.clone(), Family::Trapezoidal, 4)).is_ok());
        assert!(inert_supports(&t, Family::Trapezoidal, Inference::Product, Input::X1).is_empty());
        assert!(inert_supports(&t, Family::Triangular, Inference::Product, Input::X2).is_empty());
    }

    fn phi_grid(s: &Sfc) -> Vec<f64> {
        let mut v = Vec::new();
        for i in -40..=40 {
            for j in -40..=40 {
                v.push(s.phi(i as f64 * 0.97, j as f64 * 6.1));
            }
        }
        v
    }

    /// A rule table decoded from random genes, its family, m1, m2 and mp (m1, m2 in 1..4,
    /// mp in 2..5).
    fn decoded() -> impl Strategy<Value = (Vec<Vec<i32>>, Family, usize, usize, usize)> {
        (
            1usize..4,
            1usize..4,
            2usize..5,
            proptest::collection::vec(0.0f64..=1.0, 40),
            any::<bool>(),
        )
            .prop_map(|(m1, m2, mp, seed, tri)| {
                let n = rule_genes(m1, m2);
                let t = decode_rules(&seed[..n], m1, m2, mp);
                let family = if tri {
                    Family::Triangular
                } else {
                    Family::Trapezoidal
                };
                (t, family, m1, m2, mp)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn decoded_tables_are_always_valid(
            (t, family, m1, m2, mp) in decoded(),
        ) {
            let s = spec(t.clone(), family, mp);
            prop_assert!(Sfc::new(s).is_ok(), "invalid table {:?}", t);
            let g = encode_rules(&t, mp);
            prop_assert!(g.is_some());
            prop_assert_eq!(decode_rules(&g.unwrap(), m1, m2, mp), t);
        }

        #[test]
        fn decoded_tables_pass_every_property_check(
            (t, family, _, _, mp) in decoded(),
        ) {
            // What `sfc-tune check` requires of a design: the sectorial conditions and every
            // numeric property P1..P6 (P3 as both clauses (21), (22)).
            // Product inference: rule search refuses minimum inference, under which P3 also
            // depends on the supports and singletons.
            let s = spec(t.clone(), family, mp);
            prop_assert!(sfc::check_spec(&s).is_empty(), "conditions fail for {:?}", t);
            let sfc = Sfc::new(s).unwrap();
            let probe = sfc::analysis::Probe::from_sfc(&sfc);
            for c in sfc::analysis::check_properties(&probe, 60) {
                prop_assert!(c.passed, "{:?} {} fails (worst {} at {:?}) for {:?}", c.property, c.clause, c.worst, c.at, t);
            }
        }

        #[test]
        fn inert_parameters_do_not_change_phi(
            (t, family, _, _, mp) in decoded(),
            factor in 1.05f64..1.6,
        ) {
            let base = spec(t.clone(), family, mp);
            let phi0 = phi_grid(&Sfc::new(base.clone()).unwrap());
            // Moving one inert support within its admissible interval leaves phi unchanged;
            // scaling a non-inert one (and everything above it, to stay increasing) changes it.
            for input in [Input::X1, Input::X2] {
                let inert = inert_supports(&t, family, Inference::Product, input);
                let sup = base.supports(input).to_vec();
                for j in 0..sup.len() {
                    let lo = if j == 0 { 0.0 } else { sup[j - 1] };
                    let moved: Vec<f64> = if inert.contains(&j) {
                        let hi = sup.get(j + 1).copied().unwrap_or(sup[j] * 2.0);
                        let f = 0.05 + 0.9 * (factor - 1.05) / 0.55;
                        let mut s = sup.clone();
                        s[j] = lo + (hi - lo) * f;
                        s
                    } else {
                        sup.iter().enumerate().map(|(k, &v)| if k >= j { v * factor } else { v }).collect()
                    };
                    let mut s2 = base.clone();
                    match input { Input::X1 => s2.x1_supports = moved, Input::X2 => s2.x2_supports = moved }
                    let phi1 = phi_grid(&Sfc::new(s2).unwrap());
                    let same = phi0.iter().zip(&phi1).all(|(a, b)| (a - b).abs() <= 1e-9);
                    if inert.contains(&j) {
                        prop_assert!(same, "inert {:?} support {} changed phi", input, j);
                    } else {
                        prop_assert!(!same, "non-inert {:?} support {} left phi unchanged in {:?}", input, j, t);
                    }
                }
            }
        }
    }
}
