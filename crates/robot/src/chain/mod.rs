//! Serial chains of revolute joints from Denavit-Hartenberg parameters: the n-DOF model of (1)-(2).
//!
//! [`ChainParams`] is the plain (serde) description a document holds: the DH convention, the
//! gravity vector and one [`LinkParams`] per link. [`SerialChain::new`] validates it and
//! precomputes the constant parts (body inertias about the link-frame origins, joint axes,
//! reflected motor inertias); the chain is then read-only and shared (`Send + Sync`). In the
//! spirit of Pinocchio's model/data split the algorithms never allocate: every workspace is a
//! stack array sized by the const DOF `N`.
//!
//! Algorithms (Featherstone's spatial algebra, written with 3-vectors, in link coordinates),
//! one per file as in Pinocchio: `spatial.rs` (motions, forces, inertias), `kinematics.rs`
//! (link transforms, frames), `rnea.rs`, `crba.rs`, `partials.rs` (dM/dq), `coriolis.rs`,
//! `forward.rs` (CRBA + Cholesky), `aba.rs`, `energy.rs`:
//! - [`SerialChain::rnea`]: recursive Newton-Euler inverse dynamics, `M q'' + C q' + g` in one
//!   pass, optionally without gravity (with q' = 0 it gives `M q''`, with q'' = 0 `C q' + g`).
//! - `mass_matrix` ([`RobotModel`](crate::RobotModel)): the composite-rigid-body algorithm (CRBA).
//! - [`SerialChain::mass_matrix_partials`]: the exact derivatives dM/dq_k, from the
//!   composite inertias in base coordinates (method in its docs).
//! - `coriolis_matrix` (trait): the matrix of the Christoffel symbols of the first kind
//!   `Gamma_ijk = (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) / 2`, `C_ij = sum_k Gamma_ijk q'_k`,
//!   so that `M' = C + C^T` (5)-(6) holds exactly; computed in O(N^2) from composite
//!   inertias, their rates and momenta (coriolis.rs); `mass_matrix_partials` gives the same
//!   C from its definition (tests/kernels.rs).
//! - CRBA, the Coriolis matrix and ABA run in joint frames where every joint turns about z
//!   (frames.rs), as Pinocchio models a chain; RNEA and the energies in the link frames.
//! - `forward_dynamics` (trait): CRBA + RNEA bias + Cholesky (nalgebra, static size), and
//!   [`SerialChain::forward_dynamics_aba`], the articulated-body algorithm, as a second
//!   algorithm to cross-check it (in joint frames with 3x3 blocks, aba.rs).
//! - [`SerialChain::kinetic_energy`], [`SerialChain::potential_energy`],
//!   [`SerialChain::link_frames`], [`SerialChain::com_positions`]: for energy checks and plots.
//!
//! **Armature.** A joint driven through a gear of ratio `G` by a motor of rotor inertia `Jm`
//! (motor side) adds the reflected inertia `G^2 Jm` to the diagonal entry `M_ii` (and
//! `G^2 Jm q''_i` to the inverse dynamics): the rotor spins at `G q'_i` about an axis fixed in
//! the previous link, and, as in the Robotics Toolbox and Corke and Armstrong-Helouvry (1994),
//! its gyroscopic coupling with the moving links is neglected.
//!
//! **Friction** parameters are link side (motor-side values reflected through the gear:
//! viscous `B G^2`, Coulomb `Tc |G|`); they enter (2) and never the rigid-body algorithms.

mod aba;
mod coriolis;
mod crba;
mod energy;
mod forward;
mod frames;
mod kinematics;
mod lanes;
mod partials;
mod rnea;
mod spatial;

pub use kinematics::LinkFrame;
pub use lanes::ChainDynV;

use crate::{Matrix, Vector};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Which Denavit-Hartenberg convention the link parameters follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DhConvention {
    /// Standard (distal) DH, Paul / Spong / the Robotics Toolbox default: frame i sits at the
    /// distal end of link i, `T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`, joint i turns
    /// about z_{i-1}.
    StandardDh,
    /// Modified (proximal) DH, Craig: frame i sits on joint i,
    /// `T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)`, joint i turns about z_i. The
    /// `a_m` and `alpha_rad` of link i are Craig's `a_{i-1}`, `alpha_{i-1}` (the Robotics
    /// Toolbox's `'modified'` links store them the same way).
    ModifiedDh,
    /// Joint frames as a URDF gives them (docs/model.md §1.4): every link has a
    /// `joint_origin` (the joint's origin xyz, rpy in the previous link's frame and its axis);
    /// the link frame is the joint frame turned by q about the axis; the DH fields are unused
    /// (0). Built by `robot::urdf::chain_from_urdf`.
    Urdf,
}

/// A joint's frame in the frame of the link before it, as a URDF `<joint>` gives it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointOrigin {
    /// Origin of the joint frame, m.
    pub xyz_m: [f64; 3],
    /// Orientation of the joint frame as fixed-axis roll, pitch, yaw: `Rz(y) Ry(p) Rx(r)`,
    /// rad.
    pub rpy_rad: [f64; 3],
    /// Unit joint axis in the joint frame (the link turns by q about it).
    pub axis: [f64; 3],
}

/// One link and its joint (revolute), all SI; vectors and tensors in the link frame of the
/// chosen [`DhConvention`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkParams {
    /// DH link length a, m.
    pub a_m: f64,
    /// DH link twist alpha, rad.
    pub alpha_rad: f64,
    /// DH link offset d, m.
    pub d_m: f64,
    /// Constant added to the joint angle: `theta_i = q_i + theta_offset_rad`, rad.
    pub theta_offset_rad: f64,
    /// Link mass, kg (>= 0).
    pub mass_kg: f64,
    /// Centre of mass in the link frame, m.
    pub com_m: [f64; 3],
    /// Inertia tensor about the centre of mass in link-frame axes,
    /// `[ixx, iyy, izz, ixy, iyz, ixz]`, kg m^2 (the Robotics Toolbox order); positive
    /// semi-definite. Products are the tensor's off-diagonal entries (`I_xy = -sum m x y`).
    pub inertia_kg_m2: [f64; 6],
    /// Rotor inertia of the joint's motor, motor side, kg m^2 (>= 0); adds
    /// `gear_ratio^2 * motor_inertia_kg_m2` to M_ii (module docs, Armature).
    pub motor_inertia_kg_m2: f64,
    /// Gear ratio G = motor speed / joint speed (nonzero; the sign is kept as published and
    /// only G^2 is used). 1 for a direct drive.
    pub gear_ratio: f64,
    /// Viscous friction coefficient Fv_ii of (2), link side, N m s/rad (>= 0).
    pub viscous_friction_nm_s_rad: f64,
    /// Coulomb friction level Fc_ii of (2), link side, N m (>= 0).
    pub coulomb_friction_nm: f64,
    /// Actuator torque limit, link side, N m (> 0): |tau_i| <= limit.
    pub torque_limit_nm: f64,
    /// Joint range `[lo, hi]`, rad (lo < hi). Scenarios refuse desired trajectories and
    /// initial states outside it; the dynamics do not enforce it. Infinite for a URDF
    /// continuous joint.
    pub joint_limits_rad: [f64; 2],
    /// The joint's frame for the `urdf` convention (required there, refused otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_origin: Option<JointOrigin>,
}

/// A serial chain of revolute joints (the `chain` part of a scenario document).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ChainParams {
    /// DH convention of every link.
    pub convention: DhConvention,
    /// Gravitational acceleration in base coordinates, m/s^2, e.g. `[0, 0, -9.81]` for a base
    /// with z up (the Robotics Toolbox's `gravity = [0 0 9.81]` is the opposite vector: it is
    /// the fictitious base acceleration).
    pub gravity_m_s2: [f64; 3],
    /// Links from the base outwards; their number is the DOF.
    pub links: Vec<LinkParams>,
}

/// Why a [`ChainParams`] does not describe a valid chain. Link indices are 0-based in the
/// value and 1-based in the message ("link 2" is `links[1]`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// The number of links differs from the model's DOF.
    #[error("links: the chain has {found} links, the model needs {expected}")]
    LinkCount {
        /// DOF of the model being built (N).
        expected: usize,
        /// Number of links given.
        found: usize,
    },
    /// The gravity vector has a non-finite component.
    #[error("gravity_m_s2: {message}")]
    Gravity {
        /// What is wrong, with the value.
        message: String,
    },
    /// One link parameter is out of range.
    #[error("link {} ({field}): {message}", link + 1)]
    Link {
        /// 0-based link index.
        link: usize,
        /// The offending [`LinkParams`] field, e.g. "mass_kg".
        field: &'static str,
        /// What is wrong, with the value.
        message: String,
    },
    /// M(0) is not positive definite: some joint moves no inertia (e.g. massless distal links
    /// without armature).
    #[error("links: the inertia matrix M(q) at q = 0 is not positive definite ({message})")]
    SingularInertia {
        /// Details (the diagonal of M(0)).
        message: String,
    },
}

impl ChainError {
    /// The offending field ("links", "gravity_m_s2", or a [`LinkParams`] field name).
    pub fn field(&self) -> &'static str {
        match self {
            ChainError::LinkCount { .. } | ChainError::SingularInertia { .. } => "links",
            ChainError::Gravity { .. } => "gravity_m_s2",
            ChainError::Link { field, .. } => field,
        }
    }

    /// 0-based index of the offending link, if the error is about one link.
    pub fn link(&self) -> Option<usize> {
        match self {
            ChainError::Link { link, .. } => Some(*link),
            _ => None,
        }
    }
}

/// Constant, precomputed data of one link (link-frame coordinates).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LinkConst {
    pub(crate) modified: bool,
    pub(crate) a: f64,
    pub(crate) d: f64,
    pub(crate) ca: f64,
    pub(crate) sa: f64,
    pub(crate) offset: f64,
    /// Mass, kg.
    pub(crate) m: f64,
    /// First moment m c about the link-frame origin, kg m.
    pub(crate) h: Vector3<f64>,
    /// Rotational inertia about the link-frame origin, kg m^2.
    pub(crate) i_o: Matrix3<f64>,
    /// Joint axis (angular part of the motion subspace S_i) in link coordinates.
    pub(crate) s_w: Vector3<f64>,
    /// Linear part of S_i at the link-frame origin, m/rad.
    pub(crate) s_v: Vector3<f64>,
    /// `urdf` convention: the joint frame's rotation and origin in the previous link frame;
    /// the axis is `s_w`.
    pub(crate) origin: Option<(Matrix3<f64>, Vector3<f64>)>,
}

/// A validated, read-only serial chain of `N` revolute joints (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct SerialChain<const N: usize> {
    params: ChainParams,
    pub(crate) links: [LinkConst; N],
    /// The same links in joint frames (frames.rs), for the lean kernels.
    pub(crate) joints: [frames::JointConst; N],
    /// Every joint placement rotates about x only (the kernels' fast path).
    pub(crate) placements_x: bool,
    pub(crate) gravity: Vector3<f64>,
    pub(crate) armature: Vector<N>,
    fv: Vector<N>,
    fc: Vector<N>,
    torque_limits: Vector<N>,
}

fn link_err(link: usize, field: &'static str, message: String) -> ChainError {
    ChainError::Link {
        link,
        field,
        message,
    }
}

fn check_finite(link: usize, field: &'static str, x: f64) -> Result<(), ChainError> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(link_err(link, field, format!("must be finite, found {x}")))
    }
}

fn check_nonneg(link: usize, field: &'static str, x: f64) -> Result<(), ChainError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(link_err(
            link,
            field,
            format!("must be finite and >= 0, found {x}"),
        ))
    }
}

/// The `[ixx, iyy, izz, ixy, iyz, ixz]` ([`LinkParams::inertia_kg_m2`]) of the symmetric
/// inertia tensor `i` (kg m^2; read from its upper triangle).
pub fn inertia_entries(i: &Matrix3<f64>) -> [f64; 6] {
    [
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        i[(0, 1)],
        i[(1, 2)],
        i[(0, 2)],
    ]
}

/// The COM inertia tensor of `[ixx, iyy, izz, ixy, iyz, ixz]`.
fn inertia_tensor(i: &[f64; 6]) -> Matrix3<f64> {
    let [ixx, iyy, izz, ixy, iyz, ixz] = *i;
    Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
}

/// Why the COM inertia tensor is not positive semi-definite, if it is not: every principal
/// minor must be >= 0 (closed form, no iteration), with a round-off allowance relative to the
/// largest entry.
fn not_psd(i: &[f64; 6]) -> Option<String> {
    let t = inertia_tensor(i);
    let scale = t.amax();
    if !(scale.is_finite()) {
        return Some("entries too large".into());
    }
    let tol = 1e-12;
    for k in 0..3 {
        if t[(k, k)] < -tol * scale {
            return Some(format!("negative moment {}", t[(k, k)]));
        }
    }
    for (a, b) in [(0, 1), (1, 2), (0, 2)] {
        let minor = t[(a, a)] * t[(b, b)] - t[(a, b)] * t[(a, b)];
        if minor < -tol * scale * scale {
            return Some(format!("principal minor ({a},{b}) = {minor:e}"));
        }
    }
    let det = t.determinant();
    if det < -tol * scale * scale * scale {
        return Some(format!("determinant {det:e}"));
    }
    None
}

fn validate_link(k: usize, l: &LinkParams, urdf: bool) -> Result<(), ChainError> {
    check_finite(k, "a_m", l.a_m)?;
    check_finite(k, "alpha_rad", l.alpha_rad)?;
    check_finite(k, "d_m", l.d_m)?;
    check_finite(k, "theta_offset_rad", l.theta_offset_rad)?;
    check_nonneg(k, "mass_kg", l.mass_kg)?;
    if let Some(x) = l.com_m.iter().find(|x| !x.is_finite()) {
        return Err(link_err(
            k,
            "com_m",
            format!("must be finite, found {x} in {:?}", l.com_m),
        ));
    }
    if let Some(x) = l.inertia_kg_m2.iter().find(|x| !x.is_finite()) {
        return Err(link_err(
            k,
            "inertia_kg_m2",
            format!("must be finite, found {x} in {:?}", l.inertia_kg_m2),
        ));
    }
    if let Some(message) = not_psd(&l.inertia_kg_m2) {
        return Err(link_err(
            k,
            "inertia_kg_m2",
            format!(
                "[ixx, iyy, izz, ixy, iyz, ixz] = {:?} is not positive semi-definite ({message})",
                l.inertia_kg_m2
            ),
        ));
    }
    check_nonneg(k, "motor_inertia_kg_m2", l.motor_inertia_kg_m2)?;
    if !(l.gear_ratio.is_finite() && l.gear_ratio != 0.0) {
        return Err(link_err(
            k,
            "gear_ratio",
            format!("must be finite and nonzero, found {}", l.gear_ratio),
        ));
    }
    check_nonneg(k, "viscous_friction_nm_s_rad", l.viscous_friction_nm_s_rad)?;
    check_nonneg(k, "coulomb_friction_nm", l.coulomb_friction_nm)?;
    // A URDF joint without an effort limit has an infinite one.
    let positive = l.torque_limit_nm > 0.0;
    if !(positive && (urdf || l.torque_limit_nm.is_finite())) {
        return Err(link_err(
            k,
            "torque_limit_nm",
            format!(
                "must be {}> 0, found {}",
                if urdf { "" } else { "finite and " },
                l.torque_limit_nm
            ),
        ));
    }
    let [lo, hi] = l.joint_limits_rad;
    let finite = lo.is_finite() && hi.is_finite();
    if !((finite || urdf) && lo < hi) {
        return Err(link_err(
            k,
            "joint_limits_rad",
            format!("must be finite with lo < hi, found [{lo}, {hi}]"),
        ));
    }
    match (&l.joint_origin, urdf) {
        (None, true) => Err(link_err(
            k,
            "joint_origin",
            "the urdf convention needs every link's joint_origin".into(),
        )),
        (Some(_), false) => Err(link_err(
            k,
            "joint_origin",
            "only the urdf convention takes a joint_origin (DH links use a_m, alpha_rad, d_m)"
                .into(),
        )),
        (Some(o), true) => {
            let all = o.xyz_m.iter().chain(&o.rpy_rad).chain(&o.axis);
            if let Some(x) = all.clone().find(|x| !x.is_finite()) {
                return Err(link_err(
                    k,
                    "joint_origin",
                    format!("must be finite, found {x}"),
                ));
            }
            let n = Vector3::from(o.axis).norm();
            if (n - 1.0).abs() > 1e-9 {
                return Err(link_err(
                    k,
                    "joint_origin",
                    format!("axis {:?} must be a unit vector (norm {n})", o.axis),
                ));
            }
            Ok(())
        }
        (None, false) => Ok(()),
    }
}

fn link_const(modified: bool, l: &LinkParams) -> LinkConst {
    let (sa, ca) = l.alpha_rad.sin_cos();
    let c = Vector3::from(l.com_m);
    let m = l.mass_kg;
    // Parallel axes: I_O = I_c + m (|c|^2 1 - c c^T).
    let i_o = inertia_tensor(&l.inertia_kg_m2)
        + (Matrix3::identity() * c.dot(&c) - c * c.transpose()) * m;
    let origin = l
        .joint_origin
        .map(|o| (crate::urdf::rpy_matrix(o.rpy_rad), Vector3::from(o.xyz_m)));
    let (s_w, s_v) = if let Some(o) = &l.joint_origin {
        // The link turns about its joint axis through the link-frame origin.
        (Vector3::from(o.axis), Vector3::zeros())
    } else if modified {
        // Joint i turns about z_i through the link-frame origin.
        (Vector3::z(), Vector3::zeros())
    } else {
        // Joint i turns about z_{i-1}: in frame i the axis is Rx(alpha)^T z = (0, sa, ca), through
        // p = -(a, d sa, d ca) (origin of frame i-1); linear part p x axis = (0, a ca, -a sa).
        (
            Vector3::new(0.0, sa, ca),
            Vector3::new(0.0, l.a_m * ca, -l.a_m * sa),
        )
    };
    LinkConst {
        modified,
        a: l.a_m,
        d: l.d_m,
        ca,
        sa,
        offset: l.theta_offset_rad,
        m,
        h: c * m,
        i_o,
        s_w,
        s_v,
        origin,
    }
}

impl<const N: usize> SerialChain<N> {
    /// Validates `params` (link count = N, every value finite and in range, COM inertias
    /// positive semi-definite, M(0) positive definite) and precomputes the constant parts.
    pub fn new(params: ChainParams) -> Result<Self, ChainError> {
        if params.links.len() != N {
            return Err(ChainError::LinkCount {
                expected: N,
                found: params.links.len(),
            });
        }
        if let Some(x) = params.gravity_m_s2.iter().find(|x| !x.is_finite()) {
            return Err(ChainError::Gravity {
                message: format!("must be finite, found {x} in {:?}", params.gravity_m_s2),
            });
        }
        let urdf = params.convention == DhConvention::Urdf;
        for (k, l) in params.links.iter().enumerate() {
            validate_link(k, l, urdf)?;
        }
        let modified = params.convention == DhConvention::ModifiedDh;
        let links: [LinkConst; N] = std::array::from_fn(|i| link_const(modified, &params.links[i]));
        let col = |f: fn(&LinkParams) -> f64| Vector::<N>::from_fn(|i, _| f(&params.links[i]));
        let joints = frames::joint_consts(&params, &links);
        let chain = SerialChain {
            links,
            placements_x: frames::all_x(&joints),
            joints,
            gravity: Vector3::from(params.gravity_m_s2),
            armature: col(|l| l.gear_ratio * l.gear_ratio * l.motor_inertia_kg_m2),
            fv: col(|l| l.viscous_friction_nm_s_rad),
            fc: col(|l| l.coulomb_friction_nm),
            torque_limits: col(|l| l.torque_limit_nm),
            params,
        };
        let m0 = crate::RobotModel::mass_matrix(&chain, &Vector::<N>::zeros());
        if m0.cholesky().is_none() {
            return Err(ChainError::SingularInertia {
                message: format!("diagonal of M(0) = {:?} kg m^2", m0.diagonal().as_slice()),
            });
        }
        Ok(chain)
    }

    /// The parameters the chain was built from.
    pub fn params(&self) -> &ChainParams {
        &self.params
    }

    /// Reflected motor inertias `G_i^2 Jm_i` added to the diagonal of M, kg m^2.
    pub fn armature(&self) -> Vector<N> {
        self.armature
    }

    /// Actuator torque limits, N m (for `SimConfig::torque_limits`).
    pub fn torque_limits(&self) -> Vector<N> {
        self.torque_limits
    }

    /// Joint ranges `[lo, hi]`, rad.
    pub fn joint_limits(&self) -> [[f64; 2]; N] {
        std::array::from_fn(|i| self.params.links[i].joint_limits_rad)
    }

    /// Gravitational acceleration in base coordinates, m/s^2.
    pub fn gravity_vector(&self) -> Vector3<f64> {
        self.gravity
    }
}

impl<const N: usize> crate::RobotModel<N> for SerialChain<N> {
    /// CRBA (with the armature on the diagonal), kg m^2.
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N> {
        self.crba(&self.joint_rotations(q))
    }

    /// Christoffel symbols of the first kind from the exact dM/dq (module docs), N m s/rad.
    fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        self.coriolis(q, qd)
    }

    /// RNEA with q'' = 0 and no gravity, N m.
    fn coriolis_times_qd(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.rnea(q, qd, &Vector::<N>::zeros(), false)
    }

    /// RNEA with q' = q'' = 0, N m.
    fn gravity(&self, q: &Vector<N>) -> Vector<N> {
        let z = Vector::<N>::zeros();
        self.rnea(q, &z, &z, true)
    }

    fn viscous(&self) -> Vector<N> {
        self.fv
    }

    fn coulomb(&self) -> Vector<N> {
        self.fc
    }

    /// One RNEA pass (`M qdd + C qd qd + g`, armature included) plus `Fv qd`, N m.
    fn feedforward(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>) -> Vector<N> {
        self.rnea(q, qd, qdd, true) + self.fv.component_mul(qd)
    }

    /// The link transforms once, RNEA bias `C q' + g`, CRBA `M`, Cholesky solve; NaN if M is
    /// not positive definite, rad/s^2.
    fn forward_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        self.forward_dynamics_crba(q, qd, tau)
    }

    fn as_serial_chain(&self) -> Option<&SerialChain<N>> {
        Some(self)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A geared rod of 2 kg and 0.5 m about z (COM at its middle), gravity -9.81 m/s^2
    /// along y, standard DH with no twist or offsets.
    pub(crate) fn one_link() -> ChainParams {
        ChainParams {
            convention: DhConvention::StandardDh,
            gravity_m_s2: [0.0, -9.81, 0.0],
            links: vec![LinkParams {
                a_m: 0.5,
                alpha_rad: 0.0,
                d_m: 0.0,
                theta_offset_rad: 0.0,
                mass_kg: 2.0,
                com_m: [-0.25, 0.0, 0.0],
                inertia_kg_m2: [0.0, 0.04, 0.04, 0.0, 0.0, 0.0],
                motor_inertia_kg_m2: 1e-4,
                gear_ratio: -20.0,
                viscous_friction_nm_s_rad: 0.1,
                coulomb_friction_nm: 0.2,
                torque_limit_nm: 10.0,
                joint_limits_rad: [-1.0, 1.0],
                joint_origin: None,
            }],
        }
    }

    #[test]
    fn pendulum_by_hand() {
        // A rod about z: M = I_c + m lc^2 + G^2 Jm = 0.04 + 2 * 0.25^2 + 400e-4 = 0.205;
        // gravity -y, q = 0 horizontal along x: g(q) = m g lc cos q.
        let c = SerialChain::<1>::new(one_link()).unwrap();
        let q = Vector::<1>::new(0.4);
        let m = crate::RobotModel::mass_matrix(&c, &q)[(0, 0)];
        assert!((m - 0.205).abs() < 1e-15, "{m}");
        let g = crate::RobotModel::gravity(&c, &q)[0];
        assert!((g - 2.0 * 9.81 * 0.25 * 0.4f64.cos()).abs() < 1e-14, "{g}");
        assert_eq!(c.armature()[0], 400.0 * 1e-4);
    }

    #[test]
    fn error_messages_name_link_field_and_value() {
        let mut p = one_link();
        p.links[0].viscous_friction_nm_s_rad = -2.5;
        let e = SerialChain::<1>::new(p).unwrap_err();
        assert_eq!(
            e.to_string(),
            "link 1 (viscous_friction_nm_s_rad): must be finite and >= 0, found -2.5"
        );
        assert_eq!(e.field(), "viscous_friction_nm_s_rad");
        assert_eq!(e.link(), Some(0));
        let e = SerialChain::<2>::new(one_link()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "links: the chain has 1 links, the model needs 2"
        );
        assert_eq!(e.link(), None);
    }
}
