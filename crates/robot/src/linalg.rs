//! Linear-algebra aliases shared by every crate that handles joint quantities (a leaf: it
//! depends on nothing in the workspace, so no dependency arrow runs back up to it).

/// Column vector of `N` joint quantities (rad, rad/s, N m, ... as named).
pub type Vector<const N: usize> = nalgebra::SVector<f64, N>;
/// `N x N` matrix (e.g. the inertia matrix M(q), kg m^2).
pub type Matrix<const N: usize> = nalgebra::SMatrix<f64, N, N>;
