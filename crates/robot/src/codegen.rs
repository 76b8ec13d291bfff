//! The constants a [`SerialChain`]'s recursive Newton-Euler pass works with, as plain arrays for
//! code generators (the C export of `sfc-export`, docs/export.md §11.4): exactly the values that
//! [`SerialChain::rnea`] reads, bit for bit, so that generated code can repeat its arithmetic.
//!
//! Kept outside `chain/` so that the kernels there can change freely; only the names of the
//! precomputed link constants tie the two together.

use crate::chain::SerialChain;
use nalgebra::{Matrix3, Vector3};

/// How link i's frame follows from link i-1's at the joint angle: `theta = q + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LinkTransform {
    /// Standard DH: `rot = Rz(theta) Rx(alpha)`, origin `(a cos theta, a sin theta, d)`.
    StandardDh {
        /// DH a, m.
        a_m: f64,
        /// DH d, m.
        d_m: f64,
        /// cos alpha.
        cos_alpha: f64,
        /// sin alpha.
        sin_alpha: f64,
    },
    /// Modified DH: `rot = Rx(alpha) Rz(theta)`, origin `(a, -d sin alpha, d cos alpha)`.
    ModifiedDh {
        /// Craig's a_{i-1}, m.
        a_m: f64,
        /// DH d, m.
        d_m: f64,
        /// cos alpha_{i-1}.
        cos_alpha: f64,
        /// sin alpha_{i-1}.
        sin_alpha: f64,
    },
    /// URDF joint frame: `rot = R0 (1 + sin theta [k] + (1 - cos theta) [k]^2)` (Rodrigues about
    /// the unit axis k, [`RneaLink::axis`]), origin `p0`.
    Urdf {
        /// R0: the joint frame's axes in link i-1's frame, `rotation[row][col]`.
        rotation: [[f64; 3]; 3],
        /// p0: the joint frame's origin in link i-1's frame, m.
        origin_m: [f64; 3],
    },
}

/// One link's constants in its own frame (docs/model.md §1.2.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RneaLink {
    /// Parent-to-child transform.
    pub transform: LinkTransform,
    /// Joint angle offset, rad.
    pub theta_offset_rad: f64,
    /// Mass m, kg.
    pub mass_kg: f64,
    /// First moment `h = m c` about the link-frame origin, kg m.
    pub first_moment_kg_m: [f64; 3],
    /// Rotational inertia about the link-frame origin, `[row][col]`, kg m^2.
    pub inertia_kg_m2: [[f64; 3]; 3],
    /// Angular part of the joint's motion axis S_i (a unit vector), link frame.
    pub axis: [f64; 3],
    /// Linear part of S_i at the link-frame origin, m/rad.
    pub axis_linear_m: [f64; 3],
    /// Reflected rotor inertia `G^2 Jm`, kg m^2.
    pub armature_kg_m2: f64,
    /// Viscous friction Fv_ii, N m s/rad.
    pub viscous_nm_s_rad: f64,
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl<const N: usize> SerialChain<N> {
    /// The constants of every link as [`SerialChain::rnea`] uses them (module docs).
    pub fn rnea_links(&self) -> [RneaLink; N] {
        let fv = crate::RobotModel::viscous(self);
        std::array::from_fn(|i| {
            let l = &self.links[i];
            let transform = match &l.origin {
                Some((r0, p0)) => LinkTransform::Urdf {
                    rotation: rows(r0),
                    origin_m: arr(p0),
                },
                None if l.modified => LinkTransform::ModifiedDh {
                    a_m: l.a,
                    d_m: l.d,
                    cos_alpha: l.ca,
                    sin_alpha: l.sa,
                },
                None => LinkTransform::StandardDh {
                    a_m: l.a,
                    d_m: l.d,
                    cos_alpha: l.ca,
                    sin_alpha: l.sa,
                },
            };
            RneaLink {
                transform,
                theta_offset_rad: l.offset,
                mass_kg: l.m,
                first_moment_kg_m: arr(&l.h),
                inertia_kg_m2: rows(&l.i_o),
                axis: arr(&l.s_w),
                axis_linear_m: arr(&l.s_v),
                armature_kg_m2: self.armature[i],
                viscous_nm_s_rad: fv[i],
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::{LinkTransform, SerialChain};

    #[test]
    fn constants_of_a_one_link_chain() {
        // The chain tests' rod, twisted by 0.3 rad, offset by 0.1 m and 0.2 rad, with
        // Ixx = 0.01 kg m^2.
        let mut p = crate::chain::tests::one_link();
        let link = &mut p.links[0];
        link.alpha_rad = 0.3;
        link.d_m = 0.1;
        link.theta_offset_rad = 0.2;
        link.inertia_kg_m2[0] = 0.01;
        let c = SerialChain::<1>::new(p).unwrap();
        let [l] = c.rnea_links();
        assert_eq!(
            l.transform,
            LinkTransform::StandardDh {
                a_m: 0.5,
                d_m: 0.1,
                cos_alpha: 0.3f64.cos(),
                sin_alpha: 0.3f64.sin(),
            }
        );
        assert_eq!(l.theta_offset_rad, 0.2);
        assert_eq!(l.first_moment_kg_m, [-0.5, 0.0, 0.0]);
        // Parallel axes: I_O = I_c + m (|c|^2 1 - c c^T); m |c|^2 = 0.125.
        assert_eq!(l.inertia_kg_m2[0][0], 0.01);
        assert!((l.inertia_kg_m2[1][1] - 0.165).abs() < 1e-15);
        assert_eq!(l.axis, [0.0, 0.3f64.sin(), 0.3f64.cos()]);
        assert_eq!(l.armature_kg_m2, 400.0 * 1e-4);
        assert_eq!(l.viscous_nm_s_rad, 0.1);
    }
}
