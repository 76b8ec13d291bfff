//! The input fuzzy sets of an SFC (docs/sfc.md §4, Decision "membership functions") as named
//! piecewise-linear shapes that fuzzylite and MATLAB know: triangles, trapezoids and the two
//! outer shoulders.

use sfc::{Family, Input, SfcSpec};

/// The sets' linguistic labels, as [`sfc::set_labels`] gives them.
pub use sfc::set_labels;

/// One membership function, vertices in the input's unit (deg or deg/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Triangle rising on [a, b], falling on [b, c].
    Triangle(f64, f64, f64),
    /// Trapezoid rising on [a, b], 1 on [b, c], falling on [c, d].
    Trapezoid(f64, f64, f64, f64),
    /// Left shoulder: 1 for x <= outer, falling to 0 at inner (outer < inner < 0).
    ShoulderLeft {
        /// Vertex where the membership reaches 1 (the outermost support, negated).
        outer: f64,
        /// Vertex where the membership reaches 0.
        inner: f64,
    },
    /// Right shoulder: 0 for x <= inner, rising to 1 at outer and 1 beyond.
    ShoulderRight {
        /// Vertex where the membership leaves 0.
        inner: f64,
        /// Vertex where the membership reaches 1 (the outermost support).
        outer: f64,
    },
}

/// The 2m+1 sets of `input`, ordered l = -m..m. `spec` must be valid.
pub fn input_sets(spec: &SfcSpec, input: Input) -> Vec<Shape> {
    let m = spec.set_count(input) / 2;
    let ps = spec.supports(input);
    // P_0 = 0, P_1.. the supports.
    let p = |k: usize| if k == 0 { 0.0 } else { ps[k - 1] };
    let mut positive = Vec::with_capacity(m + 1);
    positive.push(Shape::Triangle(-p(1), 0.0, p(1)));
    for k in 1..=m {
        let shape = match spec.family {
            Family::Trapezoidal if k < m => {
                Shape::Trapezoid(p(2 * k - 2), p(2 * k - 1), p(2 * k), p(2 * k + 1))
            }
            Family::Trapezoidal => Shape::ShoulderRight {
                inner: p(2 * m - 2),
                outer: p(2 * m - 1),
            },
            Family::Triangular if k < m => Shape::Triangle(p(k - 1), p(k), p(k + 1)),
            Family::Triangular => Shape::ShoulderRight {
                inner: p(m - 1),
                outer: p(m),
            },
        };
        positive.push(shape);
    }
    let mirror = |s: &Shape| match *s {
        Shape::Triangle(a, b, c) => Shape::Triangle(-c, -b, -a),
        Shape::Trapezoid(a, b, c, d) => Shape::Trapezoid(-d, -c, -b, -a),
        Shape::ShoulderRight { inner, outer } => Shape::ShoulderLeft {
            outer: -outer,
            inner: -inner,
        },
        Shape::ShoulderLeft { outer, inner } => Shape::ShoulderRight {
            inner: -inner,
            outer: -outer,
        },
    };
    let mut all: Vec<Shape> = positive[1..].iter().rev().map(mirror).collect();
    all.extend_from_slice(&positive);
    all
}

#[cfg(test)]
mod tests {
    use super::*;
    use sfc::{paper_rule_table, Inference, Sfc};

    fn paper() -> SfcSpec {
        SfcSpec {
            family: Family::Trapezoidal,
            inference: Inference::Product,
            x1_supports: vec![6.518, 53.77, 125.5],
            x2_supports: vec![122.2, 138.5, 871.8],
            singletons: vec![82.29, 204.5],
            rules: paper_rule_table(),
        }
    }

    /// Evaluates a shape by its textbook definition.
    fn mu(s: Shape, x: f64) -> f64 {
        let up = |a: f64, b: f64| ((x - a) / (b - a)).clamp(0.0, 1.0);
        match s {
            Shape::Triangle(a, b, c) => up(a, b).min(1.0 - up(b, c)),
            Shape::Trapezoid(a, b, c, d) => up(a, b).min(1.0 - up(c, d)),
            Shape::ShoulderRight { inner, outer } => up(inner, outer),
            Shape::ShoulderLeft { outer, inner } => 1.0 - up(outer, inner),
        }
    }

    #[test]
    fn paper_sets_are_the_spec_ones() {
        let sets = input_sets(&paper(), Input::X1);
        assert_eq!(sets.len(), 5);
        assert_eq!(sets[2], Shape::Triangle(-6.518, 0.0, 6.518));
        assert_eq!(sets[3], Shape::Trapezoid(0.0, 6.518, 53.77, 125.5));
        assert_eq!(
            sets[4],
            Shape::ShoulderRight {
                inner: 53.77,
                outer: 125.5
            }
        );
        assert_eq!(sets[1], Shape::Trapezoid(-125.5, -53.77, -6.518, -0.0));
        assert_eq!(
            sets[0],
            Shape::ShoulderLeft {
                outer: -125.5,
                inner: -53.77
            }
        );
    }

    #[test]
    fn shapes_match_the_sfc_memberships_for_both_families() {
        let mut tri = paper();
        tri.family = Family::Triangular;
        tri.x1_supports = vec![3.0, 10.0];
        tri.x2_supports = vec![50.0, 400.0];
        for spec in [paper(), tri] {
            let sfc = Sfc::new(spec.clone()).unwrap();
            for input in [Input::X1, Input::X2] {
                let sets = input_sets(&spec, input);
                let top = *spec.supports(input).last().unwrap();
                for i in -300..=300 {
                    let x = top * 1.5 * i as f64 / 300.0;
                    for (l, s) in sets.iter().enumerate() {
                        let want = sfc.membership(input, l as i32 - 2, x);
                        assert!((mu(*s, x) - want).abs() < 1e-12, "{input:?} set {l} at {x}");
                    }
                }
            }
        }
    }

    #[test]
    fn labels() {
        assert_eq!(set_labels(1), ["N", "Z", "P"]);
        assert_eq!(set_labels(2), ["NB", "NS", "Z", "PS", "PB"]);
        assert_eq!(
            set_labels(4),
            ["N4", "N3", "N2", "N1", "Z", "P1", "P2", "P3", "P4"]
        );
    }
}
