//! Recursive Newton-Euler algorithm (Featherstone's RNEA): inverse dynamics in link coordinates.

use super::kinematics::Kin;
use super::spatial::{axis, Force, Inertia, Motion, V3};
use super::SerialChain;
use crate::Vector;

impl<const N: usize> SerialChain<N> {
    /// Recursive Newton-Euler inverse dynamics (Featherstone): the joint torques (N m) that
    /// give accelerations `qdd` (rad/s^2) at `q` (rad), `qd` (rad/s):
    /// `M(q) qdd + C(q, qd) qd + g(q)` with the armature in M, no friction. With
    /// `gravity = false` the `g(q)` term is left out; `qd = 0` drops `C qd`. Gravity enters as
    /// the fictitious base acceleration `-gravity_m_s2`.
    pub fn rnea(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>, gravity: bool) -> Vector<N> {
        self.rnea_kin(&self.kinematics(q), qd, Some(qdd), gravity)
    }

    /// Inverse dynamics `M(q) qdd + C(q, qd) qd + g(q)`, N m (RNEA with gravity; no friction).
    pub fn inverse_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>) -> Vector<N> {
        self.rnea(q, qd, qdd, true)
    }

    pub(super) fn rnea_kin(
        &self,
        kin: &Kin<N>,
        qd: &Vector<N>,
        qdd: Option<&Vector<N>>,
        gravity: bool,
    ) -> Vector<N> {
        let mut f = [Force::ZERO; N];
        let mut parent_v = Motion::ZERO;
        let mut parent_a = Motion {
            w: V3::zeros(),
            v: if gravity { -self.gravity } else { V3::zeros() },
        };
        for i in 0..N {
            let l = &self.links[i];
            let s = axis(l);
            let vj = s.scaled(qd[i]);
            let vi = kin.motion_in(i, &parent_v).add(&vj);
            let mut ai = kin.motion_in(i, &parent_a).add(&vi.cross_m(&vj));
            if let Some(qdd) = qdd {
                ai = ai.add(&s.scaled(qdd[i]));
            }
            let inertia = Inertia::of(l);
            // Newton-Euler: f = I a + v x_f (I v).
            f[i] = inertia.mul(&ai).add(&vi.cross_f(&inertia.mul(&vi)));
            parent_v = vi;
            parent_a = ai;
        }
        let mut tau = Vector::<N>::zeros();
        for i in (0..N).rev() {
            tau[i] = axis(&self.links[i]).dot(&f[i]);
            if let Some(qdd) = qdd {
                tau[i] += self.armature[i] * qdd[i];
            }
            if i > 0 {
                let fo = kin.force_out(i, &f[i]);
                f[i - 1].n += fo.n;
                f[i - 1].f += fo.f;
            }
        }
        tau
    }
}
