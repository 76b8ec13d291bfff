//! Composite-rigid-body algorithm (Featherstone's CRBA): the joint-space inertia matrix M(q).

use super::kinematics::Kin;
use super::spatial::{axis, Inertia};
use super::SerialChain;
use crate::Matrix;

impl<const N: usize> SerialChain<N> {
    /// Composite-rigid-body algorithm: M(q) with the armature on the diagonal, kg m^2.
    pub(super) fn crba(&self, kin: &Kin<N>) -> Matrix<N> {
        let mut ic: [Inertia; N] = std::array::from_fn(|i| Inertia::of(&self.links[i]));
        for i in (1..N).rev() {
            let outer = ic[i].expressed_in(&kin.rot[i], &kin.r[i]);
            ic[i - 1].add_assign(&outer);
        }
        let mut m = Matrix::<N>::zeros();
        for i in 0..N {
            let mut fi = ic[i].mul(&axis(&self.links[i]));
            m[(i, i)] = axis(&self.links[i]).dot(&fi) + self.armature[i];
            let mut j = i;
            while j > 0 {
                fi = kin.force_out(j, &fi);
                j -= 1;
                let mij = axis(&self.links[j]).dot(&fi);
                m[(i, j)] = mij;
                m[(j, i)] = mij;
            }
        }
        m
    }
}
