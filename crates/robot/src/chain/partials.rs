//! The exact partial derivatives dM/dq_k of the joint-space inertia matrix, in base coordinates.

use super::spatial::{Inertia, Motion};
use super::SerialChain;
use crate::{Matrix, Vector};

impl<const N: usize> SerialChain<N> {
    /// The exact partial derivatives `dM/dq_k` (k = 0..N), kg m^2/rad.
    ///
    /// Method: in base coordinates `M_ij = s_a . Ic_l s_l` with `a = min(i, j)`,
    /// `l = max(i, j)`, `s_i` the motion axis of joint i and `Ic_l` the composite inertia of
    /// links l..N. Turning joint k moves links k..N rigidly about `s_k`: a moving motion
    /// vector changes at the rate `s_k x_m s`, a moving force `s_k x_f F`, a moving inertia
    /// `s_k x_f I - I s_k x_m`, and the pairing of quantities that all move is unchanged. So
    /// `dM_ij/dq_k = 0` for `k <= a`; `s_a . (s_k x_f (Ic_l s_l))` for `a < k <= l`; and
    /// `s_a . (s_k x_f (Ic_k s_l)) - s_a . Ic_k (s_k x_m s_l)` for `k > l` (only the part
    /// `Ic_k` of `Ic_l` moves). The armature is constant.
    pub fn mass_matrix_partials(&self, q: &Vector<N>) -> [Matrix<N>; N] {
        let frames = self.link_frames(q);
        // Joint axes and link inertias in base coordinates (about the base origin).
        let s: [Motion; N] = std::array::from_fn(|i| {
            let rot = &frames[i].rotation;
            let w = rot * self.links[i].s_w;
            Motion {
                w,
                v: rot * self.links[i].s_v + frames[i].origin_m.cross(&w),
            }
        });
        let mut ic: [Inertia; N] = std::array::from_fn(|i| {
            Inertia::of(&self.links[i]).expressed_in(&frames[i].rotation, &frames[i].origin_m)
        });
        for i in (0..N.saturating_sub(1)).rev() {
            let next = ic[i + 1];
            ic[i].add_assign(&next);
        }
        let mut dm = [Matrix::<N>::zeros(); N];
        for (k, dmk) in dm.iter_mut().enumerate() {
            for l in 0..N {
                for a in 0..=l {
                    if k <= a {
                        continue;
                    }
                    let val = if k <= l {
                        s[a].dot(&s[k].cross_f(&ic[l].mul(&s[l])))
                    } else {
                        s[a].dot(&s[k].cross_f(&ic[k].mul(&s[l])))
                            - s[a].dot(&ic[k].mul(&s[k].cross_m(&s[l])))
                    };
                    dmk[(a, l)] = val;
                    dmk[(l, a)] = val;
                }
            }
        }
        dm
    }
}
