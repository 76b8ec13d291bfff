//! Forward dynamics by CRBA + RNEA bias + Cholesky, the trait's `forward_dynamics`.

use super::SerialChain;
use crate::Vector;

impl<const N: usize> SerialChain<N> {
    /// The link transforms once, RNEA bias `C q' + g`, CRBA `M`, Cholesky solve: q'' of (1)
    /// with the friction (2) for torques `tau` (N m); NaN if M is not positive definite,
    /// rad/s^2.
    pub(super) fn forward_dynamics_crba(
        &self,
        q: &Vector<N>,
        qd: &Vector<N>,
        tau: &Vector<N>,
    ) -> Vector<N> {
        let kin = self.kinematics(q);
        let bias = self.rnea_kin(&kin, qd, None, true);
        let rhs = tau - bias - crate::RobotModel::friction(self, qd);
        match self.crba(&kin.rz).cholesky() {
            Some(ch) => ch.solve(&rhs),
            None => Vector::<N>::repeat(f64::NAN),
        }
    }
}
