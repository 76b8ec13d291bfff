//! Articulated-body algorithm (Featherstone's ABA): forward dynamics in O(N), the second
//! algorithm next to CRBA + Cholesky.

use super::spatial::{axis, motion_transform, six, six_f, Inertia, Motion};
use super::SerialChain;
use crate::Vector;
use nalgebra::{Matrix6, Vector6};

impl<const N: usize> SerialChain<N> {
    /// Forward dynamics by the articulated-body algorithm (Featherstone's ABA, O(N)), the
    /// second algorithm next to the trait's CRBA + Cholesky: q'' (rad/s^2) of (1) with the
    /// friction (2) for torques `tau` (N m). The armature adds to each joint's articulated
    /// inertia `D_i = S_i^T IA_i S_i + G_i^2 Jm_i`. NaN if some `D_i` is not positive.
    pub fn forward_dynamics_aba(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        tau: &Vector<N>,
    ) -> Vector<N> {
        let kin = self.kinematics(q);
        let u_tau = tau - crate::RobotModel::friction(self, qd);
        let xs: [Matrix6<f64>; N] =
            std::array::from_fn(|i| motion_transform(&kin.rot[i], &kin.r[i]));
        let s: [Vector6<f64>; N] = std::array::from_fn(|i| six(&axis(&self.links[i])));
        let mut c = [Vector6::<f64>::zeros(); N];
        let mut ia = [Matrix6::<f64>::zeros(); N];
        let mut pa = [Vector6::<f64>::zeros(); N];
        let mut parent = Motion::ZERO;
        for i in 0..N {
            let l = &self.links[i];
            let vj = axis(l).scaled(qd[i]);
            let vi = kin.motion_in(i, &parent).add(&vj);
            c[i] = six(&vi.cross_m(&vj));
            let inertia = Inertia::of(l);
            ia[i] = inertia.matrix();
            pa[i] = six_f(&vi.cross_f(&inertia.mul(&vi)));
            parent = vi;
        }
        let mut u_vec = [Vector6::<f64>::zeros(); N];
        let mut d = [0.0; N];
        let mut u = [0.0; N];
        for i in (0..N).rev() {
            let ui = ia[i] * s[i];
            let di = s[i].dot(&ui) + self.armature[i];
            if di.is_nan() || di <= 0.0 {
                return Vector::<N>::repeat(f64::NAN);
            }
            u[i] = u_tau[i] - s[i].dot(&pa[i]);
            u_vec[i] = ui;
            d[i] = di;
            if i > 0 {
                let i_a = ia[i] - ui * ui.transpose() / di;
                let p_a = pa[i] + i_a * c[i] + ui * (u[i] / di);
                let x = &xs[i];
                ia[i - 1] += x.transpose() * i_a * x;
                pa[i - 1] += x.transpose() * p_a;
            }
        }
        let mut qdd = Vector::<N>::zeros();
        let mut a_parent = Vector6::new(
            0.0,
            0.0,
            0.0,
            -self.gravity.x,
            -self.gravity.y,
            -self.gravity.z,
        );
        for i in 0..N {
            let a = xs[i] * a_parent + c[i];
            qdd[i] = (u[i] - u_vec[i].dot(&a)) / d[i];
            a_parent = a + s[i] * qdd[i];
        }
        qdd
    }
}
