//! k_Dh of (94) for serial chains (`certificate::k_dh_chain`): on the paper's arm as a DH
//! chain it equals the triangle sum computed from the closed-form two-link model, and it
//! bounds the worst vertex of the parameter box (brute force on the closed form, and on a
//! 3-link chain).

use robot::{ChainParams, RobotModel, TrajPoint, Trajectory, TwoLinkArm, TwoLinkParams, Vector};
use stability::{k_dh_chain, k_dh_two_link, SamplingSettings};

/// A "trajectory" frozen at one state, so the sup over t is the value at that state.
struct Fixed<const N: usize>(TrajPoint<N>);

impl<const N: usize> Trajectory<N> for Fixed<N> {
    fn eval(&self, _t: f64) -> TrajPoint<N> {
        self.0
    }
}

fn chain(rel: &str) -> ChainParams {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel);
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn settings() -> SamplingSettings {
    SamplingSettings {
        samples: 50,
        ..SamplingSettings::default()
    }
}

fn h2(p: &TwoLinkParams, x: &TrajPoint<2>) -> Vector<2> {
    let a = TwoLinkArm::new(p.clone());
    a.mass_matrix(&x.q) * x.qdd + a.coriolis_times_qd(&x.q, &x.qd) + a.gravity(&x.q)
}

#[test]
fn paper_dh_chain_equals_the_closed_form_triangle_sum_and_bounds_the_vertices() {
    let nominal = TwoLinkParams::paper();
    let dh = chain("paper-dh/arm.json");
    let f = 0.1;
    for (q, qd, qdd) in [
        ([0.3, -0.7], [1.1, 0.4], [0.5, -2.0]),
        ([2.0, 1.0], [-3.0, 4.5], [10.0, -7.0]),
        ([0.0, 0.0], [0.0, 0.0], [0.0, 0.0]),
    ] {
        let x = TrajPoint {
            q: Vector::<2>::from(q),
            qd: Vector::<2>::from(qd),
            qdd: Vector::<2>::from(qdd),
        };
        let got = k_dh_chain::<2>(&dh, &Fixed(x), 1.0, f, &settings())
            .unwrap()
            .value;
        // Closed form: the four unit directions m1, I1, m2, I2 doubled.
        let h0 = h2(&nominal, &x);
        let mut sum = 0.0;
        for k in 0..4 {
            let mut p = nominal.clone();
            match k {
                0 => p.m1 *= 2.0,
                1 => p.i1 *= 2.0,
                2 => p.m2 *= 2.0,
                _ => p.i2 *= 2.0,
            }
            sum += (h2(&p, &x) - h0).norm();
        }
        assert!(
            (got - f * sum).abs() <= 1e-9 * (1.0 + f * sum),
            "{got} vs {}",
            f * sum
        );
        // The exact worst vertex (16 closed-form arms) is below the bound.
        let vertex = k_dh_two_link(&nominal, &Fixed(x), 1.0, f, &settings())
            .unwrap()
            .value;
        assert!(vertex <= got + 1e-12, "vertex {vertex} > bound {got}");
        if qdd != [0.0, 0.0] {
            assert!(vertex > 0.0);
        }
    }
}

#[test]
fn three_link_chain_bound_covers_every_vertex() {
    // The PUMA's first three links (a real 3-D chain with offsets and twists).
    let mut p = chain("puma560/arm.json");
    p.links.truncate(3);
    let x = TrajPoint {
        q: Vector::<3>::from([0.4, 0.9, -1.3]),
        qd: Vector::<3>::from([0.7, -1.2, 2.0]),
        qdd: Vector::<3>::from([3.0, -2.0, 5.0]),
    };
    let f = 0.2;
    let bound = k_dh_chain::<3>(&p, &Fixed(x), 1.0, f, &settings())
        .unwrap()
        .value;
    let nom = robot::SerialChain::<3>::new(p.clone()).unwrap();
    let h0 = nom.inverse_dynamics(&x.q, &x.qd, &x.qdd);
    let mut worst: f64 = 0.0;
    for v in 0..64u32 {
        let mut q = p.clone();
        for i in 0..3 {
            let s = |bit: u32| {
                if v & (1 << bit) != 0 {
                    1.0 + f
                } else {
                    1.0 - f
                }
            };
            q.links[i].mass_kg *= s(2 * i as u32);
            let si = s(2 * i as u32 + 1);
            q.links[i].inertia_kg_m2.iter_mut().for_each(|x| *x *= si);
        }
        let a = robot::SerialChain::<3>::new(q).unwrap();
        let h = a.inverse_dynamics(&x.q, &x.qd, &x.qdd);
        worst = worst.max((h - h0).norm());
    }
    assert!(worst > 0.0);
    assert!(worst <= bound + 1e-9, "vertex {worst} > bound {bound}");
    // Not absurdly loose: each term f ||a_k|| is half the difference of two vertices that
    // differ in parameter k only, so at most the worst vertex; there are 2n = 6 terms.
    assert!(bound <= 6.0 * worst, "{bound} vs {worst}");
}
