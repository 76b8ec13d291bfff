//! Forward kinematics of the chain: the parent-to-child link transforms at q, link frames and
//! centres of mass in base coordinates.

use super::frames::Planar;
use super::spatial::{skew, Force, Motion, M3, V3};
use super::{LinkConst, SerialChain};
use crate::fastmath::sin_cos;
use crate::Vector;
use nalgebra::{Matrix3, Vector3};

/// Pose of a link frame in base coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkFrame {
    /// Axes of the link frame as columns, in base coordinates (rotation base <- link).
    pub rotation: Matrix3<f64>,
    /// Origin of the link frame in base coordinates, m.
    pub origin_m: Vector3<f64>,
}

/// Parent-to-child transforms of all links at one q: `rot[i]` = axes of frame i in frame i-1
/// coordinates, `r[i]` = origin of frame i in frame i-1 coordinates (m).
pub(super) struct Kin<const N: usize> {
    pub(super) rot: [M3; N],
    pub(super) r: [V3; N],
    /// The joint rotations of the joint frames (frames.rs).
    pub(super) rz: [Planar; N],
}

impl<const N: usize> Kin<N> {
    /// Motion in parent coordinates to child coordinates.
    #[inline(always)]
    pub(super) fn motion_in(&self, i: usize, m: &Motion) -> Motion {
        let rt = &self.rot[i];
        Motion {
            w: rt.tr_mul(&m.w),
            v: rt.tr_mul(&(m.v - self.r[i].cross(&m.w))),
        }
    }

    /// Force in child coordinates to parent coordinates.
    #[inline(always)]
    pub(super) fn force_out(&self, i: usize, f: &Force) -> Force {
        let ff = self.rot[i] * f.f;
        Force {
            n: self.rot[i] * f.n + self.r[i].cross(&ff),
            f: ff,
        }
    }
}

#[inline(always)]
#[cfg(test)]
pub(super) fn link_transform(l: &LinkConst, q: f64) -> (M3, V3) {
    let (st, ct) = sin_cos(q + l.offset);
    link_transform_sc(l, st, ct)
}

/// [`link_transform`] from `sin`, `cos` of the joint angle `q + offset`.
#[inline(always)]
pub(super) fn link_transform_sc(l: &LinkConst, st: f64, ct: f64) -> (M3, V3) {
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

impl<const N: usize> SerialChain<N> {
    /// The parent-to-child link transforms at `q`.
    pub(super) fn kinematics(&self, q: &Vector<N>) -> Kin<N> {
        let mut rot = [M3::zeros(); N];
        let mut r = [V3::zeros(); N];
        let mut rz = [Planar::new(0.0, 1.0); N];
        for i in 0..N {
            let (st, ct) = sin_cos(q[i] + self.links[i].offset);
            (rot[i], r[i]) = link_transform_sc(&self.links[i], st, ct);
            rz[i] = Planar::new(st, ct);
        }
        Kin { rot, r, rz }
    }

    /// The joint rotations `Rz(q_i + offset_i)` of the joint frames (frames.rs).
    #[inline(always)]
    pub(super) fn joint_rotations(&self, q: &Vector<N>) -> [Planar; N] {
        std::array::from_fn(|i| {
            let (st, ct) = sin_cos(q[i] + self.links[i].offset);
            Planar::new(st, ct)
        })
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
}

#[cfg(test)]
mod tests {
    use super::super::spatial::axis;
    use super::*;
    use crate::chain::{ChainParams, DhConvention, LinkParams};
    use nalgebra::Rotation3;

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
