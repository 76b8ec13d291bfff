//! Butcher tableaux of the explicit Runge-Kutta methods (docs/simulation.md §7), as named constants.

/// An explicit `S`-stage Runge-Kutta method: stage times `c`, strictly lower-triangular `a`,
/// weights `b` (of the propagated solution).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tableau<const S: usize> {
    /// Stage nodes, as fractions of the step.
    pub c: [f64; S],
    /// Stage coefficients; only entries with column < row are used.
    pub a: [[f64; S]; S],
    /// Weights of the propagated solution.
    pub b: [f64; S],
}

/// An embedded pair: `b` propagates the solution, `b_hat` is the lower-order companion used
/// only for the error estimate `h sum (b - b_hat) k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmbeddedTableau<const S: usize> {
    /// The propagating method.
    pub tableau: Tableau<S>,
    /// Weights of the embedded lower-order solution.
    pub b_hat: [f64; S],
    /// Order of `b` (the step-size controller uses `1 / (min order + 1)`).
    pub order: u32,
    /// Order of `b_hat`.
    pub order_hat: u32,
}

/// Classical fourth-order Runge-Kutta.
pub const RK4: Tableau<4> = Tableau {
    c: [0.0, 0.5, 0.5, 1.0],
    a: [
        [0.0, 0.0, 0.0, 0.0],
        [0.5, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ],
    b: [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
};

/// Stage nodes of Dormand-Prince 5(4).
pub const DP_C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];

/// Stage coefficients of Dormand-Prince 5(4) (row 7 equals the 5th-order weights: FSAL).
pub const DP_A: [[f64; 7]; 7] = [
    [0.0; 7],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
        0.0,
    ],
    // FSAL: the last stage is evaluated at the step's fifth-order solution.
    DP_B5,
];

/// Fifth-order weights of Dormand-Prince (docs/simulation.md §7: 35/384, 0, 500/1113, 125/192, -2187/6784, 11/84).
pub const DP_B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];

/// Embedded fourth-order weights of Dormand-Prince.
pub const DP_B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

const fn first6(m: [[f64; 7]; 7]) -> [[f64; 6]; 6] {
    let mut out = [[0.0; 6]; 6];
    let mut i = 0;
    while i < 6 {
        let mut j = 0;
        while j < 6 {
            out[i][j] = m[i][j];
            j += 1;
        }
        i += 1;
    }
    out
}

/// Fixed-step fifth-order Dormand-Prince, Simulink's "ode5" (docs/simulation.md §7): the first six stages of
/// the pair with the 5th-order weights (the seventh, FSAL stage only serves the error estimate).
pub const DP5: Tableau<6> = Tableau {
    c: [DP_C[0], DP_C[1], DP_C[2], DP_C[3], DP_C[4], DP_C[5]],
    a: first6(DP_A),
    b: [DP_B5[0], DP_B5[1], DP_B5[2], DP_B5[3], DP_B5[4], DP_B5[5]],
};

/// Adaptive Dormand-Prince 5(4), seven stages, FSAL (local extrapolation: the 5th-order
/// solution is propagated).
pub const DP45: EmbeddedTableau<7> = EmbeddedTableau {
    tableau: Tableau {
        c: DP_C,
        a: DP_A,
        b: DP_B5,
    },
    b_hat: DP_B4,
    order: 5,
    order_hat: 4,
};

#[cfg(test)]
mod tests {
    use super::*;

    /// Row sums of `a` equal `c` (consistency), and the weights sum to 1.
    fn check<const S: usize>(t: &Tableau<S>) {
        for i in 0..S {
            let s: f64 = t.a[i][..i].iter().sum();
            assert!((s - t.c[i]).abs() < 1e-14, "row {i}");
            assert!(t.a[i][i..].iter().all(|&x| x == 0.0));
        }
        assert!((t.b.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn tableaux_are_consistent() {
        check(&RK4);
        check(&DP5);
        check(&DP45.tableau);
        assert!((DP45.b_hat.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        assert_eq!(DP_A[6], DP_B5, "FSAL");
        // Order conditions up to 5 for the b weights of DP5 (sum b c^k = 1/(k+1)).
        for k in 0..5 {
            let s: f64 = (0..6).map(|i| DP5.b[i] * DP5.c[i].powi(k)).sum();
            assert!((s - 1.0 / f64::from(k as u8 + 1)).abs() < 1e-14, "k={k}");
        }
    }
}
