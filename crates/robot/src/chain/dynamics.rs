//! The algorithms of [`SerialChain`]: link transforms, RNEA, CRBA, exact dM/dq, kinematics, energy.
//!
//! Spatial vectors are written as pairs of 3-vectors (Featherstone's notation): a motion
//! `(w, v)` is an angular velocity and the linear velocity of the point at the frame origin; a
//! force `(n, f)` is a moment about the frame origin and a force. Link quantities are in link
//! coordinates except in [`SerialChain::mass_matrix_partials`], which works in base
//! coordinates.

use super::{LinkConst, SerialChain};
use crate::fastmath::sin_cos;
use crate::{Matrix, Vector};
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;

/// Pose of a link frame in base coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkFrame {
    /// Axes of the link frame as columns, in base coordinates (rotation base <- link).
    pub rotation: Matrix3<f64>,
    /// Origin of the link frame in base coordinates, m.
    pub origin_m: Vector3<f64>,
}

#[derive(Clone, Copy, Debug)]
struct Motion {
    w: V3,
    v: V3,
}

#[derive(Clone, Copy, Debug)]
struct Force {
    n: V3,
    f: V3,
}

impl Motion {
    const ZERO: Motion = Motion {
        w: V3::new(0.0, 0.0, 0.0),
        v: V3::new(0.0, 0.0, 0.0),
    };

    #[inline(always)]
    fn scaled(&self, s: f64) -> Motion {
        Motion {
            w: self.w * s,
            v: self.v * s,
        }
    }

    #[inline(always)]
    fn add(&self, o: &Motion) -> Motion {
        Motion {
            w: self.w + o.w,
            v: self.v + o.v,
        }
    }

    /// Motion cross product `self x_m o`.
    #[inline(always)]
    fn cross_m(&self, o: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&o.w),
            v: self.w.cross(&o.v) + self.v.cross(&o.w),
        }
    }

    /// Force cross product `self x_f f`.
    #[inline(always)]
    fn cross_f(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    /// Power pairing `self . f`.
    #[inline(always)]
    fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
}

impl Force {
    const ZERO: Force = Force {
        n: V3::new(0.0, 0.0, 0.0),
        f: V3::new(0.0, 0.0, 0.0),
    };

    #[inline(always)]
    fn add(&self, o: &Force) -> Force {
        Force {
            n: self.n + o.n,
            f: self.f + o.f,
        }
    }
}

/// Rigid-body inertia about a frame origin: mass (kg), first moment `h = m c` (kg m),
/// rotational inertia about the origin (kg m^2).
#[derive(Clone, Copy, Debug)]
struct Inertia {
    m: f64,
    h: V3,
    i: M3,
}

impl Inertia {
    #[inline(always)]
    fn of(l: &LinkConst) -> Inertia {
        Inertia {
            m: l.m,
            h: l.h,
            i: l.i_o,
        }
    }

    /// The 6x6 matrix `[[I_O, [h]], [[h]^T, m 1]]` acting on `(w, v)`.
    fn matrix(&self) -> Matrix6<f64> {
        let hx = skew(&self.h);
        let mut x = Matrix6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.i);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        x.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx.transpose());
        x.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&M3::from_diagonal_element(self.m));
        x
    }

    /// Momentum `I v`.
    #[inline(always)]
    fn mul(&self, v: &Motion) -> Force {
        Force {
            n: self.i * v.w + self.h.cross(&v.v),
            f: v.v * self.m - self.h.cross(&v.w),
        }
    }

    #[inline(always)]
    fn add_assign(&mut self, o: &Inertia) {
        self.m += o.m;
        self.h += o.h;
        self.i += o.i;
    }

    /// The same body in the coordinates of a frame in which this frame has axes `rot` and
    /// origin `p`: rotate, then shift the origin,
    /// `I_new = R I R^T + m (|p|^2 1 - p p^T) + 2 (p.h') 1 - h' p^T - p h'^T`, `h' = R h`.
    #[inline(always)]
    fn expressed_in(&self, rot: &M3, p: &V3) -> Inertia {
        let h1 = rot * self.h;
        let i1 = rot * self.i * rot.transpose();
        let diag = self.m * p.dot(p) + 2.0 * p.dot(&h1);
        let i = i1 + M3::from_diagonal_element(diag)
            - p * (p.transpose() * self.m + h1.transpose())
            - h1 * p.transpose();
        Inertia {
            m: self.m,
            h: h1 + p * self.m,
            i,
        }
    }
}

/// Parent-to-child transforms of all links at one q: `rot[i]` = axes of frame i in frame i-1
/// coordinates, `r[i]` = origin of frame i in frame i-1 coordinates (m).
pub(super) struct Kin<const N: usize> {
    rot: [M3; N],
    r: [V3; N],
}

impl<const N: usize> Kin<N> {
    /// Motion in parent coordinates to child coordinates.
    #[inline(always)]
    fn motion_in(&self, i: usize, m: &Motion) -> Motion {
        let rt = &self.rot[i];
        Motion {
            w: rt.tr_mul(&m.w),
            v: rt.tr_mul(&(m.v - self.r[i].cross(&m.w))),
        }
    }

    /// Force in child coordinates to parent coordinates.
    #[inline(always)]
    fn force_out(&self, i: usize, f: &Force) -> Force {
        let ff = self.rot[i] * f.f;
        Force {
            n: self.rot[i] * f.n + self.r[i].cross(&ff),
            f: ff,
        }
    }
}

#[inline(always)]
fn link_transform(l: &LinkConst, q: f64) -> (M3, V3) {
    let (st, ct) = sin_cos(q + l.offset);
    if let Some((r0, p0)) = &l.origin {
        // URDF: the joint frame, then Rodrigues' rotation by q about the unit axis k:
        // R = I + sin q [k] + (1 - cos q) [k]^2.
        let k = skew(&l.s_w);
        return (r0 * (M3::identity() + k * st + k * k * (1.0 - ct)), *p0);
    }
    let (ca, sa) = (l.ca, l.sa);
    if l.modified {
        // Rx(alpha) Rz(theta); origin Tx(a) then d along the rotated z.
        (
            M3::new(ct, -st, 0.0, ca * st, ca * ct, -sa, sa * st, sa * ct, ca),
            V3::new(l.a, -sa * l.d, ca * l.d),
        )
    } else {
        // Rz(theta) Rx(alpha); origin (a cos theta, a sin theta, d).
        (
            M3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca),
            V3::new(l.a * ct, l.a * st, l.d),
        )
    }
}

/// `(w, v)` as a 6-vector.
#[inline(always)]
fn six(m: &Motion) -> Vector6<f64> {
    Vector6::new(m.w.x, m.w.y, m.w.z, m.v.x, m.v.y, m.v.z)
}

/// `(n, f)` as a 6-vector.
#[inline(always)]
fn six_f(f: &Force) -> Vector6<f64> {
    Vector6::new(f.n.x, f.n.y, f.n.z, f.f.x, f.f.y, f.f.z)
}

/// Skew matrix `[x]` with `[x] y = x cross y`.
#[inline(always)]
fn skew(x: &V3) -> M3 {
    M3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

/// 6x6 motion transform parent -> child, `[[R^T, 0], [-R^T [r], R^T]]`.
#[inline(always)]
fn motion_transform(rot: &M3, r: &V3) -> Matrix6<f64> {
    let e = rot.transpose();
    let mut x = Matrix6::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(&e);
    x.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
    x.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-e * skew(r)));
    x
}

#[inline(always)]
fn axis(l: &LinkConst) -> Motion {
    Motion { w: l.s_w, v: l.s_v }
}

impl<const N: usize> SerialChain<N> {
    /// The parent-to-child link transforms at `q`.
    pub(super) fn kinematics(&self, q: &Vector<N>) -> Kin<N> {
        let mut rot = [M3::zeros(); N];
        let mut r = [V3::zeros(); N];
        for i in 0..N {
            (rot[i], r[i]) = link_transform(&self.links[i], q[i]);
        }
        Kin { rot, r }
    }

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

    /// Link frames in base coordinates at `q` (forward kinematics).
    pub fn link_frames(&self, q: &Vector<N>) -> [LinkFrame; N] {
        let kin = self.kinematics(q);
        let mut out = [LinkFrame {
            rotation: M3::identity(),
            origin_m: V3::zeros(),
        }; N];
        let mut rot = M3::identity();
        let mut p = V3::zeros();
        for (i, frame) in out.iter_mut().enumerate() {
            p += rot * kin.r[i];
            rot *= kin.rot[i];
            *frame = LinkFrame {
                rotation: rot,
                origin_m: p,
            };
        }
        out
    }

    /// Centres of mass of the links in base coordinates at `q`, m.
    pub fn com_positions(&self, q: &Vector<N>) -> [Vector3<f64>; N] {
        let frames = self.link_frames(q);
        std::array::from_fn(|i| {
            let com = Vector3::from(self.params().links[i].com_m);
            frames[i].origin_m + frames[i].rotation * com
        })
    }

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::{ChainParams, DhConvention, LinkParams};
    use nalgebra::{Rotation3, Unit};

    fn chain(convention: DhConvention) -> SerialChain<3> {
        let link = |a: f64, alpha: f64, d: f64, off: f64| LinkParams {
            a_m: a,
            alpha_rad: alpha,
            d_m: d,
            theta_offset_rad: off,
            mass_kg: 2.0,
            com_m: [0.1, -0.05, 0.2],
            inertia_kg_m2: [0.3, 0.2, 0.25, 0.01, -0.02, 0.03],
            motor_inertia_kg_m2: 1e-4,
            gear_ratio: 30.0,
            viscous_friction_nm_s_rad: 0.0,
            coulomb_friction_nm: 0.0,
            torque_limit_nm: 100.0,
            joint_limits_rad: [-3.0, 3.0],
            joint_origin: None,
        };
        SerialChain::new(ChainParams {
            convention,
            gravity_m_s2: [0.0, 0.0, -9.81],
            links: vec![
                link(0.2, 0.9, 0.3, 0.1),
                link(0.4, -1.3, -0.1, -0.4),
                link(0.1, 0.5, 0.2, 0.7),
            ],
        })
        .unwrap()
    }

    #[test]
    fn link_transforms_compose_elementary_motions() {
        let rz = |t: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), t).into_inner();
        let rx = |t: f64| Rotation3::from_axis_angle(&Vector3::x_axis(), t).into_inner();
        for convention in [DhConvention::StandardDh, DhConvention::ModifiedDh] {
            let c = chain(convention);
            let l = &c.links[1];
            let p = &c.params().links[1];
            let q = 0.77;
            let th = q + p.theta_offset_rad;
            let (rot, r) = link_transform(l, q);
            let (want_rot, want_r) = match convention {
                // Rz(theta) Tz(d) Tx(a) Rx(alpha)
                DhConvention::StandardDh => (
                    rz(th) * rx(p.alpha_rad),
                    rz(th) * Vector3::new(p.a_m, 0.0, 0.0) + Vector3::new(0.0, 0.0, p.d_m),
                ),
                // Rx(alpha) Tx(a) Rz(theta) Tz(d)
                DhConvention::ModifiedDh => (
                    rx(p.alpha_rad) * rz(th),
                    Vector3::new(p.a_m, 0.0, 0.0) + rx(p.alpha_rad) * Vector3::new(0.0, 0.0, p.d_m),
                ),
                DhConvention::Urdf => unreachable!("the loop lists the DH conventions only"),
            };
            assert!((rot - want_rot).amax() < 1e-15, "{convention:?}");
            assert!((r - want_r).amax() < 1e-15, "{convention:?}");
        }
    }

    #[test]
    fn inertia_change_of_frame_matches_point_masses() {
        // Three point masses: inertia about A in A coordinates, then about B in B coordinates.
        let pts = [
            (1.0, Vector3::new(0.1, 0.2, -0.3)),
            (2.0, Vector3::new(-0.4, 0.0, 0.5)),
            (0.5, Vector3::new(0.3, -0.6, 0.1)),
        ];
        let about = |pts: &[(f64, V3)]| {
            let mut i = Inertia {
                m: 0.0,
                h: V3::zeros(),
                i: M3::zeros(),
            };
            for (m, p) in pts {
                i.m += m;
                i.h += p * *m;
                i.i += (M3::identity() * p.dot(p) - p * p.transpose()) * *m;
            }
            i
        };
        let rot =
            Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5)), 0.9)
                .into_inner();
        let origin = Vector3::new(0.7, -0.2, 1.1);
        let in_b: Vec<(f64, V3)> = pts.iter().map(|(m, p)| (*m, rot * p + origin)).collect();
        let want = about(&in_b);
        let got = about(&pts).expressed_in(&rot, &origin);
        assert!((got.m - want.m).abs() < 1e-15);
        assert!((got.h - want.h).amax() < 1e-14);
        assert!((got.i - want.i).amax() < 1e-14);
    }

    #[test]
    fn joint_axes_give_the_link_velocities_of_the_kinematics() {
        // Link velocities of the forward recursion (S_i q'_i) against finite differences of
        // the link frames: origin velocity and angular velocity from R' R^T.
        for convention in [DhConvention::StandardDh, DhConvention::ModifiedDh] {
            let c = chain(convention);
            let q = Vector::<3>::new(0.3, -1.1, 2.0);
            let qd = Vector::<3>::new(0.7, 1.3, -0.9);
            let kin = c.kinematics(&q);
            let frames = c.link_frames(&q);
            let eps = 1e-6;
            let fp = c.link_frames(&(q + qd * eps));
            let fm = c.link_frames(&(q - qd * eps));
            let mut parent = Motion::ZERO;
            for i in 0..3 {
                let vi = kin
                    .motion_in(i, &parent)
                    .add(&axis(&c.links[i]).scaled(qd[i]));
                parent = vi;
                let rot = frames[i].rotation;
                let v_fd = (fp[i].origin_m - fm[i].origin_m) / (2.0 * eps);
                assert!(
                    (rot * vi.v - v_fd).amax() < 1e-8,
                    "{convention:?} link {i} v"
                );
                let w = (fp[i].rotation - fm[i].rotation) / (2.0 * eps) * rot.transpose();
                let w_fd = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
                assert!(
                    (rot * vi.w - w_fd).amax() < 1e-8,
                    "{convention:?} link {i} w"
                );
            }
        }
    }
}
