//! Kinetic and potential energy of the chain, for energy-conservation checks and g = dU/dq.

use super::spatial::{axis, Inertia, Motion};
use super::SerialChain;
use crate::Vector;

impl<const N: usize> SerialChain<N> {
    /// Potential energy `U(q) = -sum_i m_i gravity . c_i(q)`, J (zero with every centre of mass
    /// at the base origin's height); `g(q) = dU/dq`.
    pub fn potential_energy(&self, q: &Vector<N>) -> f64 {
        self.com_positions(q)
            .iter()
            .zip(self.links.iter())
            .map(|(c, l)| -l.m * self.gravity.dot(c))
            .sum()
    }

    /// Kinetic energy, J, from the link velocities of the forward recursion (not from M):
    /// `sum_i v_i . I_i v_i / 2` plus the rotors' `G_i^2 Jm_i q'_i^2 / 2`; equals
    /// `q'^T M(q) q' / 2`.
    pub fn kinetic_energy(&self, q: &Vector<N>, qd: &Vector<N>) -> f64 {
        let kin = self.kinematics(q);
        let mut parent = Motion::ZERO;
        let mut t = 0.0;
        for i in 0..N {
            let l = &self.links[i];
            let vi = kin.motion_in(i, &parent).add(&axis(l).scaled(qd[i]));
            t += 0.5 * vi.dot(&Inertia::of(l).mul(&vi));
            t += 0.5 * self.armature[i] * qd[i] * qd[i];
            parent = vi;
        }
        t
    }
}
