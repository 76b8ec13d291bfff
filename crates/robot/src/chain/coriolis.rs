//! The Coriolis matrix C(q, q') in O(N^2), from composite inertias, their rates and momenta in
//! base coordinates (the Christoffel-consistent C, so `M' = C + C^T`).
//!
//! With `J_k` the Jacobian of link k (columns: the joint axes `S_j`, j <= k, in base
//! coordinates), `M = sum_k J_k^T I_k J_k`, and the Christoffel-consistent factorisation is
//! `C = sum_k J_k^T (I_k J_k' + B_k J_k)` with `B_k = (I_k' + [L_k])/2`, where
//! `I_k' = v_k x* I_k - I_k v_k x` is the rate of the link's inertia (itself an inertia: first
//! moment `m v + w x h`, rotational part `[w] I - I [w] + 2 (h.v) 1 - v h^T - h v^T`),
//! `L_k = I_k v_k` its momentum and `[L] u = u x* L` (skew) — the form Echeandia and Wensing
//! (2021) give and Pinocchio's `computeCoriolisMatrix` evaluates. The sums over the links
//! outboard of a joint are composite quantities (`Ic`, `Ic'`, `Lc`), and with
//! `S_j' = v_j x S_j`:
//! - `C_ij = S_i . (Ic_j S_j' + (Ic_j' S_j + S_j x* Lc_j)/2)` for `i <= j`;
//! - `C_ij = S_j' . (Ic_i S_i) + S_j . (Ic_i' S_i - S_i x* Lc_i)/2` for `i > j`.

use super::frames::{BodyInertia, Planar, Sym3};
use super::SerialChain;
use crate::{Matrix, Vector};
use nalgebra::{Matrix3, Vector3};

type V3 = Vector3<f64>;

/// `(n, f)` of a rigid-body (or inertia-rate) `b` times the motion `(w, v)`.
#[inline(always)]
fn inertia_mul(b: &BodyInertia, w: &V3, v: &V3) -> (V3, V3) {
    (b.i.mul(w) + b.h.cross(v), v * b.m - b.h.cross(w))
}

impl<const N: usize> SerialChain<N> {
    /// The Christoffel-consistent Coriolis matrix (module docs), N m s/rad.
    pub(super) fn coriolis(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        let rz = self.joint_rotations(q);
        if self.placements_x {
            self.coriolis_in::<true>(&rz, qd)
        } else {
            self.coriolis_in::<false>(&rz, qd)
        }
    }

    #[inline(always)]
    fn coriolis_in<const X: bool>(&self, rz: &[Planar; N], qd: &Vector<N>) -> Matrix<N> {
        // Forward: joint frames in base coordinates, axes S, their rates S', link inertias,
        // inertia rates and momenta about the base origin.
        let mut s_w = [V3::zeros(); N];
        let mut s_v = [V3::zeros(); N];
        let mut sd_w = [V3::zeros(); N];
        let mut sd_v = [V3::zeros(); N];
        let zero = BodyInertia {
            m: 0.0,
            h: V3::zeros(),
            i: Sym3::from_matrix(&Matrix3::zeros()),
        };
        let mut ic = [zero; N];
        let mut icd = [zero; N];
        let mut lc_n = [V3::zeros(); N];
        let mut lc_f = [V3::zeros(); N];
        let mut rot = Matrix3::<f64>::identity();
        let mut p = V3::zeros();
        let (mut w, mut v) = (V3::zeros(), V3::zeros());
        for i in 0..N {
            let jc = &self.joints[i];
            p += rot * jc.p;
            rot = jc.rotate_frame::<X>(&rot, &rz[i]);
            let axis = V3::new(rot[(0, 2)], rot[(1, 2)], rot[(2, 2)]);
            let lin = p.cross(&axis);
            w += axis * qd[i];
            v += lin * qd[i];
            s_w[i] = axis;
            s_v[i] = lin;
            sd_w[i] = w.cross(&axis);
            sd_v[i] = w.cross(&lin) + v.cross(&axis);
            let b = &jc.body;
            let body = BodyInertia {
                m: b.m,
                h: rot * b.h,
                i: b.i.rot(&rot),
            }
            .shifted(&p);
            // The inertia's rate: first moment m v + w x h, rotational part
            // [w] I - I [w] + 2 (h.v) 1 - v h^T - h v^T.
            let wi = skew(&w) * body.i.matrix();
            let hv = 2.0 * body.h.dot(&v);
            let rate = Sym3 {
                xx: 2.0 * wi[(0, 0)] + hv - 2.0 * v.x * body.h.x,
                yy: 2.0 * wi[(1, 1)] + hv - 2.0 * v.y * body.h.y,
                zz: 2.0 * wi[(2, 2)] + hv - 2.0 * v.z * body.h.z,
                xy: wi[(0, 1)] + wi[(1, 0)] - v.x * body.h.y - body.h.x * v.y,
                yz: wi[(1, 2)] + wi[(2, 1)] - v.y * body.h.z - body.h.y * v.z,
                xz: wi[(0, 2)] + wi[(2, 0)] - v.x * body.h.z - body.h.x * v.z,
            };
            icd[i] = BodyInertia {
                m: 0.0,
                h: v * body.m + w.cross(&body.h),
                i: rate,
            };
            (lc_n[i], lc_f[i]) = inertia_mul(&body, &w, &v);
            ic[i] = body;
        }
        // Backward: composites of links i..N.
        for i in (1..N).rev() {
            let (a, b) = (ic[i], icd[i]);
            ic[i - 1].add_assign(&a);
            icd[i - 1].add_assign(&b);
            let (n, f) = (lc_n[i], lc_f[i]);
            lc_n[i - 1] += n;
            lc_f[i - 1] += f;
        }
        // Per joint: F_j (upper part, paired with S_i), G_j = Ic_j S_j and H_j (lower part).
        let mut f_n = [V3::zeros(); N];
        let mut f_f = [V3::zeros(); N];
        let mut g_n = [V3::zeros(); N];
        let mut g_f = [V3::zeros(); N];
        let mut h_n = [V3::zeros(); N];
        let mut h_f = [V3::zeros(); N];
        for j in 0..N {
            let (sw, sv) = (&s_w[j], &s_v[j]);
            let (a_n, a_f) = inertia_mul(&ic[j], &sd_w[j], &sd_v[j]);
            let (p_n, p_f) = inertia_mul(&icd[j], sw, sv);
            // S_j x* Lc_j
            let q_n = sw.cross(&lc_n[j]) + sv.cross(&lc_f[j]);
            let q_f = sw.cross(&lc_f[j]);
            f_n[j] = a_n + (p_n + q_n) * 0.5;
            f_f[j] = a_f + (p_f + q_f) * 0.5;
            h_n[j] = (p_n - q_n) * 0.5;
            h_f[j] = (p_f - q_f) * 0.5;
            (g_n[j], g_f[j]) = inertia_mul(&ic[j], sw, sv);
        }
        Matrix::<N>::from_fn(|i, j| {
            if i <= j {
                s_w[i].dot(&f_n[j]) + s_v[i].dot(&f_f[j])
            } else {
                sd_w[j].dot(&g_n[i])
                    + sd_v[j].dot(&g_f[i])
                    + s_w[j].dot(&h_n[i])
                    + s_v[j].dot(&h_f[i])
            }
        })
    }
}

#[inline(always)]
fn skew(x: &V3) -> Matrix3<f64> {
    Matrix3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}
