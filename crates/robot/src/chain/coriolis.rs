//! The Coriolis matrix C(q, q') from the Christoffel symbols of the exact dM/dq.

use super::SerialChain;
use crate::{Matrix, Vector};

impl<const N: usize> SerialChain<N> {
    /// Christoffel symbols of the first kind from the exact dM/dq (module docs),
    /// `C_ij = sum_k (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) q'_k / 2`, N m s/rad.
    pub(super) fn coriolis(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        let dm = self.mass_matrix_partials(q);
        Matrix::<N>::from_fn(|i, j| {
            (0..N)
                .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                .sum()
        })
    }
}
