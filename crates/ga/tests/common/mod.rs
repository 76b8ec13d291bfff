//! Shared test support of the ga crate's integration tests: the analytic test problems with
//! known optima (sphere, Rosenbrock, Rastrigin, Ackley), cubic bounds and a rayon pool of a
//! given size.
#![allow(dead_code)]

use ga::Bounds;

/// Shifted sphere: minimum 0 at (0.5, ..., 0.5).
pub fn sphere(g: &[f64]) -> f64 {
    g.iter().map(|x| (x - 0.5) * (x - 0.5)).sum()
}

/// Rosenbrock: minimum 0 at (1, ..., 1).
pub fn rosenbrock(g: &[f64]) -> f64 {
    g.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

/// Rastrigin: minimum 0 at the origin, a local minimum near every integer point.
pub fn rastrigin(g: &[f64]) -> f64 {
    10.0 * g.len() as f64
        + g.iter()
            .map(|x| x * x - 10.0 * (2.0 * std::f64::consts::PI * x).cos())
            .sum::<f64>()
}

/// Ackley: minimum 0 at the origin.
pub fn ackley(g: &[f64]) -> f64 {
    let n = g.len() as f64;
    let s2 = g.iter().map(|x| x * x).sum::<f64>() / n;
    let sc = g
        .iter()
        .map(|x| (2.0 * std::f64::consts::PI * x).cos())
        .sum::<f64>()
        / n;
    -20.0 * (-0.2 * s2.sqrt()).exp() - sc.exp() + 20.0 + std::f64::consts::E
}

/// The cube [lo, hi]^dim.
pub fn cube(dim: usize, lo: f64, hi: f64) -> Bounds {
    Bounds::new(vec![lo; dim], vec![hi; dim]).unwrap()
}

/// A rayon pool of `threads` threads (runs must not depend on the count).
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}
