//! Hand-computed values of the paper's joint-1 SFC (docs/paper-values.md §6, Table 1) at points in every
//! interval of both inputs, plus memberships, families, minimum inference and saturation.
//!
//! Joint 1: q~ supports P1 = 6.518, P2 = 53.77, P3 = 125.5 deg; q~' supports 122.2, 138.5,
//! 871.8 deg/s; Y1 = 82.29, Y2 = 204.5 N m. Intervals of |x1|: A [0, 6.518) Z->PS,
//! B [6.518, 53.77) PS flat, C [53.77, 125.5) PS->PB, D beyond (PB). Same for |x2| with
//! A [0, 122.2), B [122.2, 138.5), C [138.5, 871.8), D beyond. Each expected value below
//! is worked out in the comment: memberships, the firing rules r(l1,l2) read off Table 1,
//! then the weighted sum (weights sum to 1).

mod common;

use common::paper_joint1;
use sfc::{paper_rule_table, Family, Inference, Input, Sfc, SfcSpec};

const Y1: f64 = 82.29;
const Y2: f64 = 204.5;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + b.abs())
}

#[test]
fn phi_in_every_interval_of_joint1() {
    let sfc = Sfc::new(paper_joint1()).unwrap();
    let cases: &[(f64, f64, f64, &str)] = &[
        // x1 = 3.259 = P1/2: Z .5, PS .5; x2 = 61.1 = 122.2/2: Z .5, PS .5.
        // r(0,0)=0, r(1,0)=1, r(0,1)=1, r(1,1)=2 -> .25*(0 + Y1 + Y1 + Y2) = .25*369.08
        (3.259, 61.1, 92.27, "+A,+A"),
        // x1 = 30 in B: PS 1; x2 = 130 in B: PS 1. r(1,1) = 2 -> Y2
        (30.0, 130.0, Y2, "+B,+B"),
        // x1 = 53.77 + .25*71.73 = 71.7025: PS .75, PB .25; x2 = -(138.5 + .5*733.3) =
        // -505.15: NS .5, NB .5. r(1,-1) = r(2,-1) = r(1,-2) = r(2,-2) = 0 -> 0
        (71.7025, -505.15, 0.0, "+C,-C"),
        // x1 = 200 in D: PB 1; x2 = -30.55 = -.25*122.2: Z .75, NS .25.
        // r(2,0) = 1, r(2,-1) = 0 -> .75*Y1 = 61.7175
        (200.0, -30.55, 61.7175, "+D,-A"),
        // x1 = -1.6295 = -.25*6.518: Z .75, NS .25; x2 = 1000: PB 1.
        // r(0,2) = 1, r(-1,2) = 0 -> .75*Y1 = 61.7175
        (-1.6295, 1000.0, 61.7175, "-A,+D"),
        // x1 = -20: NS 1; x2 = -125: NS 1. r(-1,-1) = -2 -> -Y2
        (-20.0, -125.0, -Y2, "-B,-B"),
        // x1 = -(53.77 + .5*71.73) = -89.635: NS .5, NB .5; x2 = 91.65 = .75*122.2:
        // Z .25, PS .75. r(-1,0) = r(-2,0) = -1, r(-1,1) = r(-2,1) = 0
        // -> (.5*.25 + .5*.25)*(-Y1) = -.25*82.29 = -20.5725
        (-89.635, 91.65, -20.5725, "-C,+A"),
        // x1 = -500: NB 1; x2 = -(138.5 + .25*733.3) = -321.825: NS .75, NB .25.
        // r(-2,-1) = r(-2,-2) = -2 -> -Y2
        (-500.0, -321.825, -Y2, "-D,-C"),
        // x1 = 4.8885 = .75*6.518: Z .25, PS .75; x2 = -2000: NB 1.
        // r(0,-2) = -1, r(1,-2) = 0 -> .25*(-Y1) = -20.5725
        (4.8885, -2000.0, -20.5725, "+A,-D"),
        // x1 = 71.7025: PS .75, PB .25; x2 = 30.55: Z .75, PS .25.
        // r(1,0) = r(2,0) = 1, r(1,1) = r(2,1) = 2 -> .75*Y1 + .25*Y2 = 61.7175 + 51.125
        (71.7025, 30.55, 112.8425, "+C,+A"),
        // x1 = 30: PS 1; x2 = 505.15: PS .5, PB .5. r(1,1) = r(1,2) = 2 -> Y2
        (30.0, 505.15, Y2, "+B,+C"),
        // x1 = -1.6295: Z .75, NS .25; x2 = 91.65: Z .25, PS .75. Weights:
        // (0,0) .1875 r=0; (-1,0) .0625 r=-1; (0,1) .5625 r=1; (-1,1) .1875 r=0
        // -> (.5625 - .0625)*Y1 = .5*82.29 = 41.145
        (-1.6295, 91.65, 41.145, "-A,+A"),
        // x2 in -B: x1 = 4.8885 (Z .25, PS .75), x2 = -130 (NS 1):
        // r(0,-1) = -1, r(1,-1) = 0 -> .25*(-Y1) = -20.5725
        (4.8885, -130.0, -20.5725, "+A,-B"),
        // breakpoints exactly: x1 = P1 (PS 1), x2 = 0 (Z 1): r(1,0) = 1 -> Y1
        (6.518, 0.0, Y1, "x1 = P1"),
        // x1 = P2 = 53.77 (PS 1), x2 = 122.2 (PS 1): r(1,1) = 2 -> Y2
        (53.77, 122.2, Y2, "x1 = P2, x2 = P1"),
        // x1 = 0 (Z 1), x2 = -871.8 (NB 1): r(0,-2) = -1 -> -Y1
        (0.0, -871.8, -Y1, "x2 = -P3"),
        (0.0, 0.0, 0.0, "origin"),
    ];
    for &(x1, x2, want, what) in cases {
        let got = sfc.phi(x1, x2);
        assert!(
            close(got, want),
            "{what}: phi({x1}, {x2}) = {got}, want {want}"
        );
    }
}

#[test]
fn memberships_of_joint1_by_hand() {
    let sfc = Sfc::new(paper_joint1()).unwrap();
    // (input, set, x, mu) worked from the set definitions of docs/sfc.md §4.
    let cases: &[(Input, i32, f64, f64)] = &[
        (Input::X1, 0, 3.259, 0.5),               // 1 - 3.259/6.518
        (Input::X1, 1, 3.259, 0.5),               // 3.259/6.518
        (Input::X1, -1, 3.259, 0.0),              // NS is zero for x > 0
        (Input::X1, 1, 30.0, 1.0),                // PS flat top [P1, P2]
        (Input::X1, 2, 30.0, 0.0),                // PB starts at P2
        (Input::X1, 1, 60.0, 1.0 - 6.23 / 71.73), // falling edge (125.5 - 60)/71.73
        (Input::X1, 2, 60.0, 6.23 / 71.73),       // (60 - 53.77)/71.73
        (Input::X1, 2, 1e6, 1.0),
        (Input::X1, -2, -1e6, 1.0),
        (Input::X1, -1, -60.0, 1.0 - 6.23 / 71.73),
        (Input::X1, 3, 0.0, 0.0),     // outside -m..m
        (Input::X2, 0, -30.55, 0.75), // 1 - 30.55/122.2
        (Input::X2, -1, -30.55, 0.25),
        (Input::X2, 1, 130.0, 1.0),
        (Input::X2, 2, 321.825, 0.25), // (321.825 - 138.5)/733.3
        (Input::X2, 1, 321.825, 0.75),
        (Input::X2, 2, f64::INFINITY, 1.0),
        (Input::X2, -2, f64::NEG_INFINITY, 1.0),
        (Input::X2, 0, 0.0, 1.0),
    ];
    for &(input, set, x, want) in cases {
        let got = sfc.membership(input, set, x);
        assert!(
            close(got, want),
            "mu_{set}({x}) of {input:?} = {got}, want {want}"
        );
    }
    assert_eq!(sfc.sets(Input::X1), 5);
    assert_eq!(sfc.sets(Input::X2), 5);
    assert_eq!(sfc.delta(), 204.5);
    assert!(sfc.membership(Input::X1, 0, f64::NAN).is_nan());
    // Extreme indices answer, never panic.
    assert_eq!(sfc.membership(Input::X2, i32::MIN, 1.0), 0.0);
    assert_eq!(sfc.membership(Input::X2, i32::MAX, 1e9), 0.0);
    assert_eq!(sfc.consequent(i64::MIN, 0), None);
    assert_eq!(sfc.spec().rule(0, i64::MAX), None);
    // ybar read off Table 1: r(2,1) = 2 -> Y2, r(-1,0) = -1 -> -Y1, r(2,-2) = 0.
    assert_eq!(sfc.consequent(2, 1), Some(Y2));
    assert_eq!(sfc.consequent(-1, 0), Some(-Y1));
    assert_eq!(sfc.consequent(2, -2), Some(0.0));
    assert_eq!(sfc.consequent(3, 0), None);
}

#[test]
fn minimum_inference_by_hand() {
    let mut spec = paper_joint1();
    spec.inference = Inference::Minimum;
    let sfc = Sfc::new(spec).unwrap();
    // x1 = 1.6295: Z .75, PS .25; x2 = 91.65: Z .25, PS .75. min weights:
    // (0,0) .25 r=0; (1,0) .25 r=1; (0,1) .75 r=1; (1,1) .25 r=2; den = 1.5
    // num = .25*82.29 + .75*82.29 + .25*204.5 = 82.29 + 51.125 = 133.415 -> 88.9433...
    let got = sfc.phi(1.6295, 91.65);
    assert!(close(got, 133.415 / 1.5), "{got}");
    // product for the same point: .0625*Y1 + .5625*Y1 + .1875*Y2 = 51.43125 + 38.34375
    let prod = Sfc::new(paper_joint1()).unwrap();
    assert!(close(prod.phi(1.6295, 91.65), 89.775));
    // Where one input is at a core, min and product agree: x2 = 0 (Z 1), x1 = 4.8885:
    // Z .25, PS .75 -> .75*Y1
    assert!(close(sfc.phi(4.8885, 0.0), 0.75 * Y1));
}

#[test]
fn triangular_family_by_hand() {
    // 5 sets per input, triangular supports P1 = 1, P2 = 3 (both inputs);
    // Z = tri(-1,0,1), PS = tri(0,1,3), PB = shoulder on [1,3].
    let spec = SfcSpec {
        family: Family::Triangular,
        inference: Inference::Product,
        x1_supports: vec![1.0, 3.0],
        x2_supports: vec![1.0, 3.0],
        singletons: vec![10.0, 30.0],
        rules: paper_rule_table(),
    };
    let sfc = Sfc::new(spec).unwrap();
    // x1 = 2: PS .5, PB .5; x2 = .5: Z .5, PS .5.
    // r(1,0) = r(2,0) = 1, r(1,1) = r(2,1) = 2 -> .5*10 + .5*30 = 20
    assert!(close(sfc.phi(2.0, 0.5), 20.0));
    // x1 = .25: Z .75, PS .25; x2 = -2.5: NS .25, NB .75.
    // r(0,-1) = -1 (w .1875), r(1,-1) = 0, r(0,-2) = -1 (w .5625), r(1,-2) = 0
    // -> -.75*10 = -7.5
    assert!(close(sfc.phi(0.25, -2.5), -7.5));
    assert!(close(sfc.membership(Input::X1, 1, 2.0), 0.5));
    assert!(close(sfc.membership(Input::X1, 1, 1.0), 1.0));
    assert!(close(sfc.membership(Input::X1, 2, 5.0), 1.0));
}

#[test]
fn three_and_seven_sets_by_hand() {
    // 3 sets x 3 sets, trapezoidal (1 support each): Z = tri(-2,0,2), P = shoulder [0,2]
    // on x1; Z = tri(-4,0,4), P = shoulder [0,4] on x2.
    let spec = SfcSpec {
        family: Family::Trapezoidal,
        inference: Inference::Product,
        x1_supports: vec![2.0],
        x2_supports: vec![4.0],
        singletons: vec![5.0, 7.0],
        rules: vec![vec![-2, -1, 0], vec![-1, 0, 1], vec![0, 1, 2]],
    };
    let sfc = Sfc::new(spec).unwrap();
    // x1 = 1: Z .5, P .5; x2 = 3: Z .25, P .75.
    // r(0,0)=0 (.125), r(1,0)=1 (.125), r(0,1)=1 (.375), r(1,1)=2 (.375)
    // -> .125*5 + .375*5 + .375*7 = .625 + 1.875 + 2.625
    assert!(close(sfc.phi(1.0, 3.0), 5.125));
    assert_eq!(sfc.sets(Input::X1), 3);

    // 7 sets on x1 (5 supports), 3 on x2: row 0 = [-3,-2,-1,0,1,2,3].
    let spec = SfcSpec {
        family: Family::Trapezoidal,
        inference: Inference::Product,
        x1_supports: vec![1.0, 2.0, 3.0, 4.0, 5.0],
        x2_supports: vec![1.0],
        singletons: vec![1.0, 2.0, 4.0],
        rules: vec![
            vec![-3, -3, -2, -1, 0, 1, 2],
            vec![-3, -2, -1, 0, 1, 2, 3],
            vec![-2, -1, 0, 1, 2, 3, 3],
        ],
    };
    let sfc = Sfc::new(spec).unwrap();
    // x1 = 4.5: on [P4, P5], set 2 falls .5, set 3 rises .5; x2 = 0: Z 1.
    // r(2,0) = 2 -> Y2 = 2, r(3,0) = 3 -> Y3 = 4: .5*2 + .5*4 = 3
    assert!(close(sfc.phi(4.5, 0.0), 3.0));
    // x1 = 2.5: set 1 flat on [P1, P2]? No: set 1 = trap(0,1,2,3): falls on [2,3] -> .5,
    // set 2 = trap(2,3,4,5) rises -> .5. r(1,0)=1, r(2,0)=2 -> .5*1 + .5*2 = 1.5
    assert!(close(sfc.phi(2.5, 0.0), 1.5));
    // x1 = -1.5 (set -1 flat on [1,2] -> 1), x2 = -0.5 (Z .5, N .5):
    // r(-1,0) = -1, r(-1,-1) = -2 -> .5*(-1) + .5*(-2) = -1.5
    assert!(close(sfc.phi(-1.5, -0.5), -1.5));
    assert_eq!(sfc.sets(Input::X1), 7);
    assert_eq!(sfc.delta(), 4.0);
}

#[test]
fn non_finite_inputs_do_not_panic() {
    let sfc = Sfc::new(paper_joint1()).unwrap();
    assert!(sfc.phi(f64::NAN, 0.0).is_nan());
    assert!(sfc.phi(0.0, f64::NAN).is_nan());
    // +-inf saturate onto the outer sets: (PB, PB) -> Y2; (NB, Z) -> r(-2,0) = -1 -> -Y1
    assert_eq!(sfc.phi(f64::INFINITY, f64::INFINITY), Y2);
    assert_eq!(sfc.phi(f64::NEG_INFINITY, 0.0), -Y1);
    assert_eq!(sfc.phi(f64::MAX, -f64::MAX), 0.0);
    assert!(close(sfc.phi(1e300, 1e-300), Y1));
}
