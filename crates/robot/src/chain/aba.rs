//! Articulated-body algorithm (Featherstone's ABA): forward dynamics in O(N), the second
//! algorithm next to CRBA + Cholesky, in joint frames (frames.rs) with block-structured
//! articulated inertias.

use super::frames::{JointConst, Planar, Sym3};
use super::SerialChain;
use crate::Vector;
use nalgebra::{Matrix3, Vector3};

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;

/// A symmetric 6x6 articulated inertia `[[a, b], [b^T, c]]` acting on motions `(w, v)`:
/// `n = a w + b v`, `f = b^T w + c v`.
#[derive(Clone, Copy, Debug)]
struct Articulated {
    a: Sym3,
    b: M3,
    c: Sym3,
}

/// `R B R^T` for the plane rotation `R` of axes `I`, `J` (`Rz`: 0, 1; `Rx`: 1, 2): rows
/// `I`, `J` turned, then columns `I`, `J`.
#[inline(always)]
fn m3_rot<const I: usize, const J: usize>(b: &M3, r: &Planar) -> M3 {
    let mut t = *b;
    for k in 0..3 {
        let (x, y) = (t[(I, k)], t[(J, k)]);
        t[(I, k)] = r.c * x - r.s * y;
        t[(J, k)] = r.s * x + r.c * y;
    }
    for k in 0..3 {
        let (x, y) = (t[(k, I)], t[(k, J)]);
        t[(k, I)] = r.c * x - r.s * y;
        t[(k, J)] = r.s * x + r.c * y;
    }
    t
}

#[inline(always)]
fn skew(x: &V3) -> M3 {
    M3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

impl Articulated {
    #[inline(always)]
    fn mul(&self, w: &V3, v: &V3) -> (V3, V3) {
        (self.a.mul(w) + self.b * v, self.b.tr_mul(w) + self.c.mul(v))
    }

    #[inline(always)]
    fn add_assign(&mut self, o: &Articulated) {
        self.a.add_assign(&o.a);
        self.b += o.b;
        self.c.add_assign(&o.c);
    }

    /// `X^T I X` for the motion transform X from `J_{i-1}` to `J_i` coordinates: rotate every
    /// block by `R = P_i Rz`, then shift by `p` (`[p]` the cross-product matrix):
    /// `a + [p] b^T - b [p] - [p] c [p]`, `b + [p] c`, `c`.
    #[inline(always)]
    fn carried_to_parent<const X: bool>(&self, j: &JointConst, rz: &Planar) -> Articulated {
        let (a, b, c) = (
            self.a.rot_z(rz),
            m3_rot::<0, 1>(&self.b, rz),
            self.c.rot_z(rz),
        );
        let (a, b, c) = if X {
            (a.rot_x(&j.rx), m3_rot::<1, 2>(&b, &j.rx), c.rot_x(&j.rx))
        } else {
            (a.rot(&j.r), j.r * b * j.r.transpose(), c.rot(&j.r))
        };
        let px = skew(&j.p);
        let k = b * px;
        let cp = c.matrix() * px;
        let pcp = px * cp;
        let sa = Sym3 {
            xx: a.xx - 2.0 * k[(0, 0)] - pcp[(0, 0)],
            yy: a.yy - 2.0 * k[(1, 1)] - pcp[(1, 1)],
            zz: a.zz - 2.0 * k[(2, 2)] - pcp[(2, 2)],
            xy: a.xy - k[(0, 1)] - k[(1, 0)] - pcp[(0, 1)],
            yz: a.yz - k[(1, 2)] - k[(2, 1)] - pcp[(1, 2)],
            xz: a.xz - k[(0, 2)] - k[(2, 0)] - pcp[(0, 2)],
        };
        Articulated {
            a: sa,
            b: b - cp.transpose(),
            c,
        }
    }
}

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
        let rz = self.joint_rotations(q);
        let u_tau = tau - crate::RobotModel::friction(self, qd);
        if self.placements_x {
            self.aba_in::<true>(&rz, qd, &u_tau)
        } else {
            self.aba_in::<false>(&rz, qd, &u_tau)
        }
    }

    #[inline(always)]
    fn aba_in<const X: bool>(
        &self,
        rz: &[Planar; N],
        qd: &Vector<N>,
        u_tau: &Vector<N>,
    ) -> Vector<N> {
        // Pass 1: link velocities, velocity-product accelerations c_i = v_i x S q'_i, rigid
        // inertias and bias forces v x* I v, all in joint frame i (S = (e_z, 0)).
        let mut c_w = [V3::zeros(); N];
        let mut c_v = [V3::zeros(); N];
        let mut pa_n = [V3::zeros(); N];
        let mut pa_f = [V3::zeros(); N];
        let mut ia = [Articulated {
            a: Sym3::from_matrix(&M3::zeros()),
            b: M3::zeros(),
            c: Sym3::from_matrix(&M3::zeros()),
        }; N];
        let (mut w, mut v) = (V3::zeros(), V3::zeros());
        for i in 0..N {
            let j = &self.joints[i];
            (w, v) = j.motion_from_parent::<X>(&rz[i], &w, &v);
            w.z += qd[i];
            c_w[i] = V3::new(w.y, -w.x, 0.0) * qd[i];
            c_v[i] = V3::new(v.y, -v.x, 0.0) * qd[i];
            let b = &j.body;
            let n = b.i.mul(&w) + b.h.cross(&v);
            let f = v * b.m - b.h.cross(&w);
            pa_n[i] = w.cross(&n) + v.cross(&f);
            pa_f[i] = w.cross(&f);
            ia[i] = Articulated {
                a: b.i,
                b: skew(&b.h),
                c: Sym3 {
                    xx: b.m,
                    yy: b.m,
                    zz: b.m,
                    xy: 0.0,
                    yz: 0.0,
                    xz: 0.0,
                },
            };
        }
        // Pass 2: articulated inertias and bias forces, tip inwards.
        let mut uw = [V3::zeros(); N];
        let mut uv = [V3::zeros(); N];
        let mut d = [0.0; N];
        let mut u = [0.0; N];
        for i in (0..N).rev() {
            let x = &ia[i];
            // U = IA S: the z column.
            let (u_w, u_v) = (
                V3::new(x.a.xz, x.a.yz, x.a.zz),
                V3::new(x.b[(2, 0)], x.b[(2, 1)], x.b[(2, 2)]),
            );
            let di = u_w.z + self.armature[i];
            if di.is_nan() || di <= 0.0 {
                return Vector::<N>::repeat(f64::NAN);
            }
            let ui = u_tau[i] - pa_n[i].z;
            (uw[i], uv[i], d[i], u[i]) = (u_w, u_v, di, ui);
            if i > 0 {
                let inv = 1.0 / di;
                let (gw, gv) = (u_w * inv, u_v * inv);
                let outer = |p: &V3, q: &V3| Sym3 {
                    xx: p.x * q.x,
                    yy: p.y * q.y,
                    zz: p.z * q.z,
                    xy: p.x * q.y,
                    yz: p.y * q.z,
                    xz: p.x * q.z,
                };
                let mut small = *x;
                let ow = outer(&gw, &u_w);
                let ov = outer(&gv, &u_v);
                small.a.add_assign(&Sym3 {
                    xx: -ow.xx,
                    yy: -ow.yy,
                    zz: -ow.zz,
                    xy: -ow.xy,
                    yz: -ow.yz,
                    xz: -ow.xz,
                });
                small.c.add_assign(&Sym3 {
                    xx: -ov.xx,
                    yy: -ov.yy,
                    zz: -ov.zz,
                    xy: -ov.xy,
                    yz: -ov.yz,
                    xz: -ov.xz,
                });
                small.b -= gw * u_v.transpose();
                let (an, af) = small.mul(&c_w[i], &c_v[i]);
                let pn = pa_n[i] + an + u_w * (ui * inv);
                let pf = pa_f[i] + af + u_v * (ui * inv);
                let j = &self.joints[i];
                let up = small.carried_to_parent::<X>(j, &rz[i]);
                ia[i - 1].add_assign(&up);
                let (fn_, ff) = j.force_to_parent::<X>(&rz[i], &pn, &pf);
                pa_n[i - 1] += fn_;
                pa_f[i - 1] += ff;
            }
        }
        // Pass 3: accelerations, base outwards; gravity as the base acceleration.
        let mut qdd = Vector::<N>::zeros();
        let (mut aw, mut av) = (V3::zeros(), -self.gravity);
        for i in 0..N {
            (aw, av) = self.joints[i].motion_from_parent::<X>(&rz[i], &aw, &av);
            aw += c_w[i];
            av += c_v[i];
            qdd[i] = (u[i] - uw[i].dot(&aw) - uv[i].dot(&av)) / d[i];
            aw.z += qdd[i];
        }
        qdd
    }
}
