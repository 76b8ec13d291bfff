//! Composite-rigid-body algorithm (Featherstone's CRBA): the joint-space inertia matrix M(q),
//! in joint frames (frames.rs) as Pinocchio's local convention computes it.

use super::frames::{BodyInertia, Planar};
use super::SerialChain;
use crate::Matrix;
use nalgebra::Vector3;

impl<const N: usize> SerialChain<N> {
    /// Composite-rigid-body algorithm: M(q) with the armature on the diagonal, kg m^2, from the
    /// joint rotations `rz` ([`SerialChain::joint_rotations`]).
    ///
    /// From the tip inwards, with `Ic_i` the composite inertia of links i..N in joint frame i:
    /// `F = Ic_i S_i` is the column (xz, yz, zz) of its rotational part and `(-h_y, h_x, 0)`
    /// (as `S_i = (e_z, 0)`); `M_ii` is its z moment; carried to each joint frame j < i,
    /// `M_ji` is again the z moment; then `Ic_i` is carried to frame i-1 and added there.
    pub(super) fn crba(&self, rz: &[Planar; N]) -> Matrix<N> {
        if self.placements_x {
            self.crba_in::<true>(rz)
        } else {
            self.crba_in::<false>(rz)
        }
    }

    /// [`SerialChain::crba`] with every placement an `Rx` (`X`) or general.
    #[inline(always)]
    fn crba_in<const X: bool>(&self, rz: &[Planar; N]) -> Matrix<N> {
        let mut ic: [BodyInertia; N] = std::array::from_fn(|i| self.joints[i].body);
        let mut n = [Vector3::zeros(); N];
        let mut f = [Vector3::zeros(); N];
        let mut m = Matrix::<N>::zeros();
        for i in (0..N).rev() {
            let b = &ic[i];
            n[i] = Vector3::new(b.i.xz, b.i.yz, b.i.zz);
            f[i] = Vector3::new(-b.h.y, b.h.x, 0.0);
            m[(i, i)] = n[i].z + self.armature[i];
            if i > 0 {
                let outer = self.joints[i].inertia_to_parent::<X>(&rz[i], &ic[i]);
                ic[i - 1].add_assign(&outer);
            }
        }
        // The columns F_i (i >= j) move to joint frame j-1 together: independent work for the
        // pipeline, one transform at a time.
        for j in (1..N).rev() {
            let x = &self.joints[j];
            for i in j..N {
                (n[i], f[i]) = x.force_to_parent::<X>(&rz[j], &n[i], &f[i]);
                m[(j - 1, i)] = n[i].z;
                m[(i, j - 1)] = n[i].z;
            }
        }
        m
    }
}
