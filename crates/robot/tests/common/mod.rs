//! The arm fixtures of the repository (`fixtures/NAME/arm.json`), shared by the chain tests
//! of this crate and the chain tests and benches of `sim` (which include this file by path).

use robot::{ChainParams, Matrix, SerialChain, Vector};

/// The chain parameters of `fixtures/NAME/arm.json`.
pub fn fixture(name: &str) -> ChainParams {
    let path = format!(
        "{}/../../fixtures/{name}/arm.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The PUMA 560 of `fixtures/puma560`.
pub fn puma() -> SerialChain<6> {
    SerialChain::new(fixture("puma560")).expect("PUMA 560 fixture")
}

/// M(q) column by column from RNEA: column j is the torque of q' = 0, q'' = e_j, no gravity.
#[allow(dead_code)]
pub fn mass_matrix_by_rnea<const N: usize>(chain: &SerialChain<N>, q: &Vector<N>) -> Matrix<N> {
    let z = Vector::<N>::zeros();
    Matrix::<N>::from_fn(|i, j| {
        let mut e = z;
        e[j] = 1.0;
        chain.rnea(q, &z, &e, false)[i]
    })
}
