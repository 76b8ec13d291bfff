//! Joint frames for the lean kernels: each joint turns about z of its own frame, and the
//! parent-from-child transform is `P_i Rz(q_i + offset_i)` with a constant placement `P_i`.
//!
//! This is Pinocchio's model of a serial chain. The link frames of the DH conventions and of a
//! URDF are re-expressed once, at construction, in *joint frames* `J_i`:
//! `J_i = J_{i-1} P_i Rz(theta_i)`, with the body inertia of link i about the origin of `J_i`
//! in `J_i` axes (a constant). Then
//! - the motion subspace of every joint is `S = (e_z, 0)`: `S^T F` is the z moment of `F` and
//!   `I S` is a column of the inertia, no multiplication;
//! - the joint rotation `Rz` mixes two coordinates only (a 2-D rotation, for a symmetric
//!   tensor by the double angle);
//! - the placement rotation is `Rx(alpha)` for both DH conventions and for URDF arms whose joint
//!   origins turn about x only (the Panda); only other URDF arms take a general 3x3 rotation.
//!
//! Per convention (link frame `L_i`, `C_i = Tz(d_i) Tx(a_i) Rx(alpha_i)`):
//! - standard DH: `L_i = J_i C_i`, `P_i = C_{i-1}` (`P_0 = 1`), the offset turns with q;
//! - modified DH: `L_i = J_i`, `P_i = Rx(alpha_i) Tx(a_i) Tz(d_i)` (Tz(d) commutes with Rz);
//! - urdf: `L_i = J_i A_i^T` with `A_i` turning e_z onto the joint axis,
//!   `P_i = A_{i-1}^T (R0_i, p0_i) A_i`.

use super::spatial::{Inertia, M3, V3};
use super::{ChainParams, DhConvention, LinkConst};

/// A symmetric 3x3 tensor by its six entries, kg m^2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Sym3 {
    pub(super) xx: f64,
    pub(super) yy: f64,
    pub(super) zz: f64,
    pub(super) xy: f64,
    pub(super) yz: f64,
    pub(super) xz: f64,
}

impl Sym3 {
    pub(super) fn from_matrix(m: &M3) -> Sym3 {
        Sym3 {
            xx: m[(0, 0)],
            yy: m[(1, 1)],
            zz: m[(2, 2)],
            xy: 0.5 * (m[(0, 1)] + m[(1, 0)]),
            yz: 0.5 * (m[(1, 2)] + m[(2, 1)]),
            xz: 0.5 * (m[(0, 2)] + m[(2, 0)]),
        }
    }

    pub(super) fn matrix(&self) -> M3 {
        M3::new(
            self.xx, self.xy, self.xz, self.xy, self.yy, self.yz, self.xz, self.yz, self.zz,
        )
    }

    #[inline(always)]
    pub(super) fn mul(&self, v: &V3) -> V3 {
        V3::new(
            self.xx * v.x + self.xy * v.y + self.xz * v.z,
            self.xy * v.x + self.yy * v.y + self.yz * v.z,
            self.xz * v.x + self.yz * v.y + self.zz * v.z,
        )
    }

    #[inline(always)]
    pub(super) fn add_assign(&mut self, o: &Sym3) {
        self.xx += o.xx;
        self.yy += o.yy;
        self.zz += o.zz;
        self.xy += o.xy;
        self.yz += o.yz;
        self.xz += o.xz;
    }

    /// `R S R^T` for `R = Rz`: the (x, y) block turns by the double angle
    /// (`c2 = cos 2t`, `s2 = sin 2t`), `(xz, yz)` by the angle, zz stays.
    #[inline(always)]
    pub(super) fn rot_z(&self, r: &Planar) -> Sym3 {
        let mean = 0.5 * (self.xx + self.yy);
        let dif = 0.5 * (self.xx - self.yy);
        let a = r.c2 * dif - r.s2 * self.xy;
        Sym3 {
            xx: mean + a,
            yy: mean - a,
            xy: r.s2 * dif + r.c2 * self.xy,
            xz: r.c * self.xz - r.s * self.yz,
            yz: r.s * self.xz + r.c * self.yz,
            zz: self.zz,
        }
    }

    /// `R S R^T` for `R = Rx`: the (y, z) block by the double angle, `(xy, xz)` by the angle.
    #[inline(always)]
    pub(super) fn rot_x(&self, r: &Planar) -> Sym3 {
        let mean = 0.5 * (self.yy + self.zz);
        let dif = 0.5 * (self.yy - self.zz);
        let a = r.c2 * dif - r.s2 * self.yz;
        Sym3 {
            yy: mean + a,
            zz: mean - a,
            yz: r.s2 * dif + r.c2 * self.yz,
            xy: r.c * self.xy - r.s * self.xz,
            xz: r.s * self.xy + r.c * self.xz,
            xx: self.xx,
        }
    }

    /// `R S R^T` for a general rotation.
    #[inline(always)]
    pub(super) fn rot(&self, r: &M3) -> Sym3 {
        let t = r * self.matrix();
        let e = |a: usize, b: usize| {
            t[(a, 0)] * r[(b, 0)] + t[(a, 1)] * r[(b, 1)] + t[(a, 2)] * r[(b, 2)]
        };
        Sym3 {
            xx: e(0, 0),
            yy: e(1, 1),
            zz: e(2, 2),
            xy: e(0, 1),
            yz: e(1, 2),
            xz: e(0, 2),
        }
    }
}

/// A rotation about one coordinate axis by t: `c = cos t`, `s = sin t`, and the double
/// angle's `c2 = cos 2t`, `s2 = sin 2t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Planar {
    pub(super) c: f64,
    pub(super) s: f64,
    pub(super) c2: f64,
    pub(super) s2: f64,
}

impl Planar {
    #[inline(always)]
    pub(super) fn new(s: f64, c: f64) -> Planar {
        Planar {
            c,
            s,
            c2: c * c - s * s,
            s2: 2.0 * c * s,
        }
    }

    /// `Rz v`.
    #[inline(always)]
    pub(super) fn z(&self, v: &V3) -> V3 {
        V3::new(
            self.c * v.x - self.s * v.y,
            self.s * v.x + self.c * v.y,
            v.z,
        )
    }

    /// `Rz^T v`.
    #[inline(always)]
    pub(super) fn z_t(&self, v: &V3) -> V3 {
        V3::new(
            self.c * v.x + self.s * v.y,
            self.c * v.y - self.s * v.x,
            v.z,
        )
    }

    /// `Rx v`.
    #[inline(always)]
    pub(super) fn x(&self, v: &V3) -> V3 {
        V3::new(
            v.x,
            self.c * v.y - self.s * v.z,
            self.s * v.y + self.c * v.z,
        )
    }

    /// `Rx^T v`.
    #[inline(always)]
    pub(super) fn x_t(&self, v: &V3) -> V3 {
        V3::new(
            v.x,
            self.c * v.y + self.s * v.z,
            self.c * v.z - self.s * v.y,
        )
    }
}

/// The rotation of a joint placement: about x (the DH twist), or general.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum PlacementRot {
    /// `Rx(alpha)`.
    X(Planar),
    /// Any rotation (columns: the joint frame's axes in the parent joint frame).
    General(M3),
}

impl PlacementRot {
    /// The placement's rotation as `Rx` when it is one exactly, else general.
    fn of(r: &M3) -> PlacementRot {
        let x_fixed = r[(0, 0)] == 1.0
            && r[(0, 1)] == 0.0
            && r[(0, 2)] == 0.0
            && r[(1, 0)] == 0.0
            && r[(2, 0)] == 0.0;
        if x_fixed && r[(1, 1)] == r[(2, 2)] && r[(1, 2)] == -r[(2, 1)] {
            PlacementRot::X(Planar::new(r[(2, 1)], r[(1, 1)]))
        } else {
            PlacementRot::General(*r)
        }
    }
}

/// A rigid-body inertia about a frame origin with symmetric storage: mass (kg), first moment
/// `h = m c` (kg m), rotational inertia about the origin (kg m^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BodyInertia {
    pub(super) m: f64,
    pub(super) h: V3,
    pub(super) i: Sym3,
}

impl BodyInertia {
    #[inline(always)]
    pub(super) fn add_assign(&mut self, o: &BodyInertia) {
        self.m += o.m;
        self.h += o.h;
        self.i.add_assign(&o.i);
    }

    /// The same body about an origin at `-p` (this frame's origin sits at `p` in the new
    /// frame, axes parallel): `I + (m |p|^2 + 2 p.h) 1 - p (m p + h)^T - h p^T`, `h + m p`.
    #[inline(always)]
    pub(super) fn shifted(&self, p: &V3) -> BodyInertia {
        let mp = p * self.m;
        let g = mp + self.h;
        let diag = p.dot(&mp) + 2.0 * p.dot(&self.h);
        let i = &self.i;
        BodyInertia {
            m: self.m,
            h: g,
            i: Sym3 {
                xx: i.xx + diag - p.x * g.x - self.h.x * p.x,
                yy: i.yy + diag - p.y * g.y - self.h.y * p.y,
                zz: i.zz + diag - p.z * g.z - self.h.z * p.z,
                xy: i.xy - p.x * g.y - self.h.x * p.y,
                yz: i.yz - p.y * g.z - self.h.y * p.z,
                xz: i.xz - p.x * g.z - self.h.x * p.z,
            },
        }
    }
}

/// Constant data of one joint frame `J_i` (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct JointConst {
    /// Rotation of the placement `P_i`: axes of `J_i` (at theta = 0) in `J_{i-1}`.
    pub(super) rot: PlacementRot,
    /// The same rotation as `Rx` (used when `rot` is one; identity otherwise).
    pub(super) rx: Planar,
    /// The same rotation as a matrix.
    pub(super) r: M3,
    /// Origin of `J_i` in `J_{i-1}` coordinates, m.
    pub(super) p: V3,
    /// Body inertia of link i about the origin of `J_i`, in `J_i` axes.
    pub(super) body: BodyInertia,
}

impl JointConst {
    /// Placement rotation of a vector: `Rx` when `X` (every joint of the chain has an `Rx`
    /// placement, [`super::SerialChain`]'s `placements_x`), the matrix otherwise.
    #[inline(always)]
    fn rot_v<const X: bool>(&self, v: &V3) -> V3 {
        if X {
            self.rx.x(v)
        } else {
            self.r * v
        }
    }

    #[inline(always)]
    fn rot_t<const X: bool>(&self, v: &V3) -> V3 {
        if X {
            self.rx.x_t(v)
        } else {
            self.r.tr_mul(v)
        }
    }

    #[inline(always)]
    fn rot_sym<const X: bool>(&self, s: &Sym3) -> Sym3 {
        if X {
            s.rot_x(&self.rx)
        } else {
            s.rot(&self.r)
        }
    }

    /// The axes of `J_i` in base coordinates from those of `J_{i-1}`: `rot P_i Rz`.
    #[inline(always)]
    pub(super) fn rotate_frame<const X: bool>(&self, rot: &M3, rz: &Planar) -> M3 {
        let (c0, c1, c2) = if X {
            let (c1, c2) = (rot.column(1), rot.column(2));
            let r = &self.rx;
            (
                rot.column(0).into_owned(),
                c1 * r.c + c2 * r.s,
                c2 * r.c - c1 * r.s,
            )
        } else {
            let m = rot * self.r;
            (
                m.column(0).into_owned(),
                m.column(1).into_owned(),
                m.column(2).into_owned(),
            )
        };
        M3::from_columns(&[c0 * rz.c + c1 * rz.s, c1 * rz.c - c0 * rz.s, c2])
    }

    /// A force `(n, f)` in `J_i` coordinates (`rz` = Rz(theta_i)) to `J_{i-1}` coordinates.
    #[inline(always)]
    pub(super) fn force_to_parent<const X: bool>(&self, rz: &Planar, n: &V3, f: &V3) -> (V3, V3) {
        let f1 = self.rot_v::<X>(&rz.z(f));
        let n1 = self.rot_v::<X>(&rz.z(n)) + self.p.cross(&f1);
        (n1, f1)
    }

    /// A motion `(w, v)` in `J_{i-1}` coordinates to `J_i` coordinates.
    #[inline(always)]
    pub(super) fn motion_from_parent<const X: bool>(
        &self,
        rz: &Planar,
        w: &V3,
        v: &V3,
    ) -> (V3, V3) {
        let w1 = rz.z_t(&self.rot_t::<X>(w));
        let v1 = rz.z_t(&self.rot_t::<X>(&(v - self.p.cross(w))));
        (w1, v1)
    }

    /// A rigid-body inertia in `J_i` coordinates to `J_{i-1}` coordinates.
    #[inline(always)]
    pub(super) fn inertia_to_parent<const X: bool>(
        &self,
        rz: &Planar,
        b: &BodyInertia,
    ) -> BodyInertia {
        let rotated = BodyInertia {
            m: b.m,
            h: self.rot_v::<X>(&rz.z(&b.h)),
            i: self.rot_sym::<X>(&b.i.rot_z(rz)),
        };
        rotated.shifted(&self.p)
    }
}

/// The rotation turning e_z onto the unit vector `k` (identity for e_z, Rx(pi) for -e_z):
/// `1 + [v] + [v]^2 / (1 + k_z)`, `v = e_z x k`.
fn align_z(k: &V3) -> M3 {
    if k.x == 0.0 && k.y == 0.0 {
        return if k.z > 0.0 {
            M3::identity()
        } else {
            M3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)
        };
    }
    let v = V3::new(-k.y, k.x, 0.0);
    let vx = M3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0);
    M3::identity() + vx + vx * vx / (1.0 + k.z)
}

fn rx(ca: f64, sa: f64) -> M3 {
    M3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca)
}

/// Whether every placement rotation is an `Rx` (the kernels' fast path).
pub(super) fn all_x(joints: &[JointConst]) -> bool {
    joints.iter().all(|j| matches!(j.rot, PlacementRot::X(_)))
}

/// The joint frames of a validated chain (`links` from [`super::link_const`]).
pub(super) fn joint_consts<const N: usize>(
    params: &ChainParams,
    links: &[LinkConst; N],
) -> [JointConst; N] {
    let mut prev_align = M3::identity();
    std::array::from_fn(|i| {
        let l = &links[i];
        // Placement of J_i in J_{i-1}, and the link frame in J_i (x_J = rb x_L + pb).
        let (rot, p, rb, pb) = match params.convention {
            DhConvention::StandardDh => {
                let (rot, p) = if i == 0 {
                    (M3::identity(), V3::zeros())
                } else {
                    let q = &links[i - 1];
                    (rx(q.ca, q.sa), V3::new(q.a, 0.0, q.d))
                };
                (rot, p, rx(l.ca, l.sa), V3::new(l.a, 0.0, l.d))
            }
            DhConvention::ModifiedDh => (
                rx(l.ca, l.sa),
                V3::new(l.a, -l.sa * l.d, l.ca * l.d),
                M3::identity(),
                V3::zeros(),
            ),
            DhConvention::Urdf => {
                let (r0, p0) = l.origin.expect("urdf links have a joint origin");
                let align = align_z(&l.s_w);
                let rot = prev_align.transpose() * r0 * align;
                let p = prev_align.transpose() * p0;
                prev_align = align;
                (rot, p, align.transpose(), V3::zeros())
            }
        };
        let body = Inertia {
            m: l.m,
            h: l.h,
            i: l.i_o,
        }
        .expressed_in(&rb, &pb);
        let kind = PlacementRot::of(&rot);
        JointConst {
            rot: kind,
            rx: match kind {
                PlacementRot::X(p) => p,
                PlacementRot::General(_) => Planar::new(0.0, 1.0),
            },
            r: rot,
            p,
            body: BodyInertia {
                m: body.m,
                h: body.h,
                i: Sym3::from_matrix(&body.i),
            },
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    #[test]
    fn structured_rotations_match_matrix_products() {
        let s = Sym3 {
            xx: 0.3,
            yy: 0.2,
            zz: 0.25,
            xy: 0.01,
            yz: -0.02,
            xz: 0.03,
        };
        let (st, ct) = 0.77f64.sin_cos();
        let p = Planar::new(st, ct);
        let rz = Rotation3::from_axis_angle(&V3::z_axis(), 0.77).into_inner();
        let rxm = Rotation3::from_axis_angle(&V3::x_axis(), 0.77).into_inner();
        let v = V3::new(0.4, -1.2, 0.7);
        assert!((s.rot_z(&p).matrix() - rz * s.matrix() * rz.transpose()).amax() < 1e-15);
        assert!((s.rot_x(&p).matrix() - rxm * s.matrix() * rxm.transpose()).amax() < 1e-15);
        assert!((p.z(&v) - rz * v).amax() < 1e-15 && (p.z_t(&v) - rz.tr_mul(&v)).amax() < 1e-15);
        assert!((p.x(&v) - rxm * v).amax() < 1e-15 && (p.x_t(&v) - rxm.tr_mul(&v)).amax() < 1e-15);
        let r = Rotation3::from_axis_angle(&Unit::new_normalize(V3::new(1.0, -2.0, 0.5)), 0.9)
            .into_inner();
        assert!((s.rot(&r).matrix() - r * s.matrix() * r.transpose()).amax() < 1e-15);
        assert_eq!(PlacementRot::of(&rxm), PlacementRot::X(Planar::new(st, ct)));
        assert!(matches!(PlacementRot::of(&r), PlacementRot::General(_)));
        for k in [V3::z(), -V3::z(), V3::y(), V3::new(0.6, 0.0, -0.8)] {
            let a = align_z(&k);
            assert!((a * V3::z() - k).amax() < 1e-15, "{k:?}");
            assert!((a * a.transpose() - M3::identity()).amax() < 1e-15, "{k:?}");
        }
    }
}
