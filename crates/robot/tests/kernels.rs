//! The lean joint-frame kernels (CRBA, Coriolis matrix, ABA) against independent algorithms of
//! the crate, at random states, to 1e-12 relative: M against the columns of RNEA with unit
//! accelerations, C against the Christoffel symbols of the exact dM/dq
//! (`mass_matrix_partials`), ABA against RNEA inverted. Arms: the PUMA 560 (standard DH), the
//! Panda and UR5 URDFs (joints about z after x turns; about y after y turns), a general 7-link
//! chain in both DH conventions, and a URDF chain with tilted axes and arbitrary rpy (the
//! general placement path).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot::{ChainParams, DhConvention, JointOrigin, Matrix, RobotModel, SerialChain, Vector};

mod common;
use common::{fixture, mass_matrix_by_rnea, puma};

const TOL: f64 = 1e-12;

fn urdf_arm(dir: &str, file: &str, base: &str, tip: &str) -> ChainParams {
    let path = format!("{}/../../fixtures/{dir}/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    robot::urdf::chain_from_urdf(&text, base, tip, [0.0, 0.0, -9.81]).expect("URDF arm")
}

/// The PUMA's links with twists, offsets, COMs, products of inertia and armature everywhere.
fn general7(convention: DhConvention) -> ChainParams {
    let mut p = fixture("puma560");
    p.convention = convention;
    p.gravity_m_s2 = [0.3, -1.2, -9.7];
    let extra = p.links[5].clone();
    p.links.push(extra);
    for (k, l) in p.links.iter_mut().enumerate() {
        let kf = k as f64;
        l.a_m += 0.05 * kf;
        l.d_m -= 0.03 * kf;
        l.alpha_rad += 0.1 * kf + 0.3;
        l.theta_offset_rad = 0.2 - 0.07 * kf;
        l.mass_kg += 1.0 + 0.5 * kf;
        l.com_m = [0.02 * kf - 0.05, 0.03, -0.01 * kf];
        l.inertia_kg_m2 = [0.3, 0.25, 0.2, 0.01 * kf, -0.02, 0.015];
    }
    p
}

/// The general chain as a URDF with tilted unit axes and rpy turning about every axis.
fn tilted7() -> ChainParams {
    let mut p = general7(DhConvention::ModifiedDh);
    p.convention = DhConvention::Urdf;
    for (k, l) in p.links.iter_mut().enumerate() {
        let kf = k as f64;
        let axis = nalgebra::Vector3::new(0.3 - 0.1 * kf, 0.5, 0.8 - 0.05 * kf).normalize();
        l.joint_origin = Some(JointOrigin {
            xyz_m: [l.a_m, 0.1 - 0.02 * kf, l.d_m],
            rpy_rad: [l.alpha_rad, 0.4 - 0.1 * kf, -0.3 + 0.2 * kf],
            axis: axis.into(),
        });
        (l.a_m, l.alpha_rad, l.d_m) = (0.0, 0.0, 0.0);
    }
    p
}

fn rand_vec<const N: usize>(rng: &mut ChaCha8Rng, r: f64) -> Vector<N> {
    Vector::<N>::from_fn(|_, _| rng.gen_range(-r..r))
}

fn check<const N: usize>(what: &str, params: ChainParams, seed: u64) {
    let chain = SerialChain::<N>::new(params).expect(what);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..40 {
        let q = rand_vec::<N>(&mut rng, 3.0);
        let qd = rand_vec::<N>(&mut rng, 3.0);
        let tau = rand_vec::<N>(&mut rng, 20.0);
        // M: the columns of RNEA with q' = 0, q'' = e_j and no gravity.
        let m = chain.mass_matrix(&q);
        let m_rnea = mass_matrix_by_rnea(&chain, &q);
        let scale = m.amax();
        assert!((m - m_rnea).amax() <= TOL * scale, "{what}: CRBA vs RNEA");
        assert_eq!(m, m.transpose(), "{what}: M symmetric");
        // C: the Christoffel symbols of the first kind of dM/dq.
        let dm = chain.mass_matrix_partials(&q);
        let c_christoffel = Matrix::<N>::from_fn(|i, j| {
            (0..N)
                .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                .sum()
        });
        let c = chain.coriolis_matrix(&q, &qd);
        let c_scale = c_christoffel.amax().max(scale * qd.amax());
        assert!(
            (c - c_christoffel).amax() <= TOL * c_scale,
            "{what}: C vs Christoffel: {}",
            (c - c_christoffel).amax() / c_scale
        );
        // ABA: the accelerations whose RNEA torques (plus friction) are tau.
        let qdd = chain.forward_dynamics_aba(&q, &qd, &tau);
        let back = chain.inverse_dynamics(&q, &qd, &qdd) + chain.friction(&qd);
        let t_scale = tau.amax().max(back.amax());
        assert!(
            (back - tau).amax() <= TOL * 10.0 * t_scale,
            "{what}: RNEA(ABA(tau)) vs tau: {}",
            (back - tau).amax() / t_scale
        );
        let qdd_crba = chain.forward_dynamics(&q, &qd, &tau);
        let a_scale = qdd_crba.amax().max(1.0);
        assert!(
            (qdd - qdd_crba).amax() <= 1e-10 * a_scale,
            "{what}: ABA vs CRBA + Cholesky"
        );
    }
}

#[test]
fn lean_kernels_agree_with_independent_algorithms() {
    check::<6>("puma560", puma().params().clone(), 1);
    check::<7>(
        "panda",
        urdf_arm("panda", "panda.urdf", "panda_link0", "panda_link8"),
        2,
    );
    check::<6>(
        "ur5",
        urdf_arm("ur5", "ur5_robot.urdf", "base_link", "wrist_3_link"),
        3,
    );
    check::<7>("general7 standard", general7(DhConvention::StandardDh), 4);
    check::<7>("general7 modified", general7(DhConvention::ModifiedDh), 5);
    check::<7>("tilted7 urdf", tilted7(), 6);
    check::<2>("paper-dh", fixture("paper-dh"), 7);
}
