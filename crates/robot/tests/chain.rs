//! Cross-checks of the DH serial-chain model: CRBA vs RNEA, forward vs inverse dynamics, the
//! paper's arm vs its closed form, energy conservation, Christoffel consistency, PUMA 560 figures.

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot::{
    ChainError, ChainParams, DhConvention, Matrix, RobotModel, SerialChain, TwoLinkArm,
    TwoLinkParams, Vector,
};

mod common;
use common::{fixture, mass_matrix_by_rnea, puma};
use robot::chain::inertia_entries;

fn paper_dh() -> SerialChain<2> {
    SerialChain::new(fixture("paper-dh")).expect("paper-dh fixture")
}

fn rand_vec<const N: usize>(rng: &mut ChaCha8Rng, r: f64) -> Vector<N> {
    Vector::<N>::from_fn(|_, _| rng.gen_range(-r..r))
}

fn no_friction(mut p: ChainParams) -> ChainParams {
    for l in &mut p.links {
        l.viscous_friction_nm_s_rad = 0.0;
        l.coulomb_friction_nm = 0.0;
    }
    p
}

/// A 7-link chain mixing twists, offsets, general COMs and full inertia tensors (with
/// products of inertia) and armature: exercises every term the PUMA leaves at zero.
fn general7(convention: DhConvention) -> SerialChain<7> {
    let mut p = fixture("puma560");
    p.convention = convention;
    p.gravity_m_s2 = [0.3, -1.2, -9.7];
    let mut extra = p.links[5].clone();
    extra.a_m = 0.12;
    extra.alpha_rad = 0.7;
    p.links.push(extra);
    for (k, l) in p.links.iter_mut().enumerate() {
        let kf = k as f64;
        l.a_m += 0.05 * kf;
        l.d_m -= 0.03 * kf;
        l.alpha_rad += 0.1 * kf;
        l.theta_offset_rad = 0.2 - 0.07 * kf;
        l.mass_kg += 1.0 + 0.5 * kf;
        l.com_m = [0.02 * kf - 0.05, 0.03, -0.01 * kf];
        // Principal moments (0.2, 0.3, 0.4) rotated: positive definite with products.
        let (c, s) = (0.5 + 0.1 * kf).sin_cos();
        let rz = nalgebra::Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let rx = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, s, -c, 0.0, c, s);
        let r = rz * rx;
        let i = r * nalgebra::Matrix3::from_diagonal(&Vector3::new(0.2, 0.3, 0.4)) * r.transpose();
        l.inertia_kg_m2 = inertia_entries(&i);
    }
    SerialChain::new(p).expect("general chain")
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * 1.0f64.max(a.abs()).max(b.abs())
}

fn assert_vec_close<const N: usize>(a: &Vector<N>, b: &Vector<N>, tol: f64, what: &str) {
    for i in 0..N {
        assert!(close(a[i], b[i], tol), "{what}[{i}]: {} vs {}", a[i], b[i]);
    }
}

fn assert_mat_close<const N: usize>(a: &Matrix<N>, b: &Matrix<N>, tol: f64, what: &str) {
    for i in 0..N {
        for j in 0..N {
            assert!(
                close(a[(i, j)], b[(i, j)], tol),
                "{what}({i},{j}): {} vs {}",
                a[(i, j)],
                b[(i, j)]
            );
        }
    }
}

#[test]
fn fixtures_parse_validate_and_round_trip() {
    for name in ["puma560", "paper-dh"] {
        let p = fixture(name);
        let text = serde_json::to_string_pretty(&p).unwrap();
        assert_eq!(serde_json::from_str::<ChainParams>(&text).unwrap(), p);
    }
    let p = puma();
    assert_eq!(p.params().links.len(), 6);
    // Reflected armature G^2 Jm of joint 2: 107.815^2 * 200e-6.
    assert!(close(p.armature()[1], 107.815f64.powi(2) * 200e-6, 1e-15));
    assert_eq!(p.torque_limits()[1], 186.4);
    // Wrong DOF, unknown field.
    assert_eq!(
        SerialChain::<5>::new(fixture("puma560")).unwrap_err(),
        ChainError::LinkCount {
            expected: 5,
            found: 6
        }
    );
    let text = std::fs::read_to_string(format!(
        "{}/../../fixtures/paper-dh/arm.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replacen("\"mass_kg\"", "\"mass\"", 1);
    let err = serde_json::from_str::<ChainParams>(&text).unwrap_err();
    assert!(err.to_string().contains("unknown field `mass`"), "{err}");
}

#[test]
fn invalid_parameters_name_link_and_field() {
    type Edit = fn(&mut ChainParams);
    let cases: [(Edit, usize, &str); 9] = [
        (|p| p.links[1].mass_kg = -1.0, 1, "mass_kg"),
        (|p| p.links[0].a_m = f64::NAN, 0, "a_m"),
        (|p| p.links[1].com_m[2] = f64::INFINITY, 1, "com_m"),
        (
            |p| p.links[0].inertia_kg_m2 = [1.0, 1.0, 1.0, 2.0, 0.0, 0.0],
            0,
            "inertia_kg_m2",
        ),
        (|p| p.links[1].gear_ratio = 0.0, 1, "gear_ratio"),
        (
            |p| p.links[0].motor_inertia_kg_m2 = -1e-6,
            0,
            "motor_inertia_kg_m2",
        ),
        (
            |p| p.links[1].coulomb_friction_nm = -0.1,
            1,
            "coulomb_friction_nm",
        ),
        (|p| p.links[1].torque_limit_nm = 0.0, 1, "torque_limit_nm"),
        (
            |p| p.links[0].joint_limits_rad = [1.0, -1.0],
            0,
            "joint_limits_rad",
        ),
    ];
    for (edit, link, field) in cases {
        let mut p = fixture("paper-dh");
        edit(&mut p);
        let err = SerialChain::<2>::new(p).unwrap_err();
        assert_eq!(err.link(), Some(link), "{err}");
        assert_eq!(err.field(), field, "{err}");
        assert!(
            err.to_string()
                .starts_with(&format!("link {} ({field})", link + 1)),
            "{err}"
        );
    }
    let mut p = fixture("paper-dh");
    p.gravity_m_s2[1] = f64::NAN;
    assert_eq!(
        SerialChain::<2>::new(p).unwrap_err().field(),
        "gravity_m_s2"
    );
    // A massless, inertia-free last link without armature: M(0) is singular.
    let mut p = fixture("paper-dh");
    p.links[1].mass_kg = 0.0;
    p.links[1].inertia_kg_m2 = [0.0; 6];
    let err = SerialChain::<2>::new(p).unwrap_err();
    assert!(matches!(err, ChainError::SingularInertia { .. }), "{err}");
}

/// A check of one chain from a random seed, run on every test chain ([`on_test_chains`]).
trait ChainCheck {
    /// Checks `chain` at random states from `seed`.
    fn check<const N: usize>(&self, chain: &SerialChain<N>, seed: u64);
}

/// `c` on the PUMA 560, the paper's arm in DH and the general 7-link chain in both
/// conventions, with the seeds `seed`, `seed + 1`, `seed + 2` and `seed + 3`.
fn on_test_chains(c: impl ChainCheck, seed: u64) {
    c.check(&puma(), seed);
    c.check(&paper_dh(), seed + 1);
    c.check(&general7(DhConvention::StandardDh), seed + 2);
    c.check(&general7(DhConvention::ModifiedDh), seed + 3);
}

/// CRBA's M equals M rebuilt column by column from RNEA (q'' = e_i, q' = 0, no gravity).
struct CrbaVsRnea;

impl ChainCheck for CrbaVsRnea {
    fn check<const N: usize>(&self, chain: &SerialChain<N>, seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for _ in 0..50 {
            let q = rand_vec::<N>(&mut rng, 3.0);
            let m = chain.mass_matrix(&q);
            let from_rnea = mass_matrix_by_rnea(chain, &q);
            assert_mat_close(&m, &from_rnea, 1e-13, "CRBA vs RNEA");
            assert_mat_close(&m, &m.transpose(), 0.0, "symmetry");
        }
    }
}

#[test]
fn crba_equals_mass_matrix_from_rnea_columns() {
    on_test_chains(CrbaVsRnea, 1);
}

/// Forward dynamics (CRBA + Cholesky, and ABA) inverts RNEA's inverse dynamics, whose parts
/// add up.
struct ForwardInvertsInverse;

impl ChainCheck for ForwardInvertsInverse {
    fn check<const N: usize>(&self, chain: &SerialChain<N>, seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for _ in 0..100 {
            let q = rand_vec::<N>(&mut rng, 3.0);
            let qd = rand_vec::<N>(&mut rng, 2.0);
            let qdd = rand_vec::<N>(&mut rng, 5.0);
            // tau of (1) from RNEA and the friction (2), then back through forward dynamics.
            let tau = chain.inverse_dynamics(&q, &qd, &qdd) + chain.friction(&qd);
            let back = chain.forward_dynamics(&q, &qd, &tau);
            assert_vec_close(&back, &qdd, 1e-10, "forward(inverse(qdd))");
            // The articulated-body algorithm (a second, O(N) forward dynamics) agrees.
            let aba = chain.forward_dynamics_aba(&q, &qd, &tau);
            assert_vec_close(&aba, &qdd, 1e-10, "ABA(inverse(qdd))");
            // The pieces add up: RNEA = M qdd + C qd + g; feedforward adds Fv qd.
            let sum =
                chain.mass_matrix(&q) * qdd + chain.coriolis_times_qd(&q, &qd) + chain.gravity(&q);
            assert_vec_close(
                &sum,
                &chain.inverse_dynamics(&q, &qd, &qdd),
                1e-12,
                "M qdd + C qd + g",
            );
            let ff = chain.feedforward(&q, &qd, &qdd);
            assert_vec_close(
                &ff,
                &(sum + chain.viscous().component_mul(&qd)),
                1e-12,
                "feedforward",
            );
        }
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    on_test_chains(ForwardInvertsInverse, 5);
}

/// The paper's arm in modified DH (frames on the joints): COMs at +lc_i along x_i.
fn paper_modified_dh() -> SerialChain<2> {
    let mut p = fixture("paper-dh");
    p.convention = DhConvention::ModifiedDh;
    p.links[1].a_m = 0.45; // Craig's a_1 = l1, between joint 1 and joint 2
    p.links[0].a_m = 0.0;
    p.links[0].com_m = [0.091, 0.0, 0.0];
    p.links[1].com_m = [0.048, 0.0, 0.0];
    SerialChain::new(p).unwrap()
}

#[test]
fn paper_arm_as_dh_chain_matches_the_closed_form() {
    let closed = TwoLinkArm::new(TwoLinkParams::paper());
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for chain in [paper_dh(), paper_modified_dh()] {
        assert_vec_close(&chain.viscous(), &closed.viscous(), 0.0, "Fv");
        assert_vec_close(&chain.coulomb(), &closed.coulomb(), 0.0, "Fc");
        for _ in 0..500 {
            let q = rand_vec::<2>(&mut rng, 7.0);
            let qd = rand_vec::<2>(&mut rng, 6.0);
            let qdd = rand_vec::<2>(&mut rng, 40.0);
            let tau = rand_vec::<2>(&mut rng, 150.0);
            let tol = 1e-12;
            assert_mat_close(&chain.mass_matrix(&q), &closed.mass_matrix(&q), tol, "M");
            assert_mat_close(
                &chain.coriolis_matrix(&q, &qd),
                &closed.coriolis_matrix(&q, &qd),
                tol,
                "C",
            );
            assert_vec_close(
                &chain.coriolis_times_qd(&q, &qd),
                &closed.coriolis_times_qd(&q, &qd),
                tol,
                "C qd",
            );
            assert_vec_close(&chain.gravity(&q), &closed.gravity(&q), tol, "g");
            assert_vec_close(
                &chain.feedforward(&q, &qd, &qdd),
                &closed.feedforward(&q, &qd, &qdd),
                tol,
                "feedforward",
            );
            assert_vec_close(
                &chain.forward_dynamics(&q, &qd, &tau),
                &closed.forward_dynamics(&q, &qd, &tau),
                tol,
                "forward dynamics",
            );
            assert!(close(
                chain.potential_energy(&q) - chain.potential_energy(&Vector::<2>::zeros()),
                closed.potential_energy(&q),
                tol
            ));
        }
    }
}

/// Classical RK4 on (q, q') with tau = 0; returns the largest |E(t) - E(0)| over `t_end`.
fn energy_drift<const N: usize>(
    chain: &SerialChain<N>,
    q0: Vector<N>,
    qd0: Vector<N>,
    h: f64,
    t_end: f64,
) -> f64 {
    let tau = Vector::<N>::zeros();
    let f = |q: &Vector<N>, qd: &Vector<N>| (*qd, chain.forward_dynamics(q, qd, &tau));
    let energy =
        |q: &Vector<N>, qd: &Vector<N>| chain.kinetic_energy(q, qd) + chain.potential_energy(q);
    let (mut q, mut qd) = (q0, qd0);
    let e0 = energy(&q, &qd);
    let mut drift: f64 = 0.0;
    let steps = (t_end / h).round() as usize;
    for _ in 0..steps {
        let (k1q, k1v) = f(&q, &qd);
        let (k2q, k2v) = f(&(q + k1q * (h / 2.0)), &(qd + k1v * (h / 2.0)));
        let (k3q, k3v) = f(&(q + k2q * (h / 2.0)), &(qd + k2v * (h / 2.0)));
        let (k4q, k4v) = f(&(q + k3q * h), &(qd + k3v * h));
        q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
        qd += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        drift = drift.max((energy(&q, &qd) - e0).abs());
    }
    drift
}

/// The energy drift over 2 s from `(q0, qd0)` with h = 4 ms (J), after asserting that
/// h = 8 ms drifts 11 to 24 times more: RK4's energy error is O(h^4), so halving h divides
/// the drift by about 16.
fn fourth_order_drift<const N: usize>(
    chain: &SerialChain<N>,
    q0: Vector<N>,
    qd0: Vector<N>,
) -> f64 {
    let coarse = energy_drift(chain, q0, qd0, 8e-3, 2.0);
    let fine = energy_drift(chain, q0, qd0, 4e-3, 2.0);
    let ratio = coarse / fine;
    assert!(
        (11.0..24.0).contains(&ratio),
        "drift {coarse:e} / {fine:e} = {ratio}"
    );
    fine
}

#[test]
fn energy_is_conserved_without_friction_and_torque() {
    let chain = SerialChain::<6>::new(no_friction(fixture("puma560"))).unwrap();
    let q0 = Vector::<6>::from_column_slice(&[0.3, 0.8, -1.9, 0.5, 1.0, -0.4]);
    let qd0 = Vector::<6>::from_column_slice(&[1.0, -1.5, 2.0, 3.0, -2.0, 4.0]);
    let fine = fourth_order_drift(&chain, q0, qd0);
    let e_scale = chain.kinetic_energy(&q0, &qd0);
    assert!(fine < 1e-6 * e_scale, "drift {fine:e} J of {e_scale} J");

    let chain = general7(DhConvention::ModifiedDh);
    let chain = SerialChain::<7>::new(no_friction(chain.params().clone())).unwrap();
    let q0 = Vector::<7>::from_fn(|i, _| 0.3 * i as f64 - 0.8);
    let qd0 = Vector::<7>::from_fn(|i, _| 1.5 - 0.4 * i as f64);
    fourth_order_drift(&chain, q0, qd0);
}

/// The central difference `(f(q + eps e_k) - f(q - eps e_k)) / (2 eps)` along joint k.
fn central_difference<const N: usize, R>(
    q: &Vector<N>,
    k: usize,
    eps: f64,
    f: impl Fn(&Vector<N>) -> R,
) -> R
where
    R: std::ops::Sub<Output = R> + std::ops::Div<f64, Output = R>,
{
    let mut qp = *q;
    let mut qm = *q;
    qp[k] += eps;
    qm[k] -= eps;
    (f(&qp) - f(&qm)) / (2.0 * eps)
}

#[test]
fn kinetic_energy_from_link_velocities_equals_quadratic_form_of_m() {
    let chain = general7(DhConvention::StandardDh);
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    for _ in 0..100 {
        let q = rand_vec::<7>(&mut rng, 3.0);
        let qd = rand_vec::<7>(&mut rng, 3.0);
        let t = 0.5 * (qd.transpose() * chain.mass_matrix(&q) * qd)[(0, 0)];
        assert!(close(chain.kinetic_energy(&q, &qd), t, 1e-13));
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential_energy() {
    let chain = general7(DhConvention::ModifiedDh);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..30 {
        let q = rand_vec::<7>(&mut rng, 3.0);
        let g = chain.gravity(&q);
        for k in 0..7 {
            let fd = central_difference(&q, k, 1e-6, |q| chain.potential_energy(q));
            assert!(
                (fd - g[k]).abs() < 1e-7 * g.amax().max(1.0),
                "g[{k}] {} vs {fd}",
                g[k]
            );
        }
    }
}

fn check_christoffel<const N: usize>(chain: &SerialChain<N>, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let eps = 1e-6;
    for _ in 0..50 {
        let q = rand_vec::<N>(&mut rng, 3.0);
        let qd = rand_vec::<N>(&mut rng, 2.0);
        // dM/dq_k against central differences.
        let dm = chain.mass_matrix_partials(&q);
        let scale = chain.mass_matrix(&q).amax();
        for (k, dmk) in dm.iter().enumerate() {
            let fd = central_difference(&q, k, eps, |q| chain.mass_matrix(q));
            assert!((fd - dmk).amax() < 1e-8 * scale, "dM/dq{k}");
        }
        // M' along the motion, by central differences.
        let md =
            (chain.mass_matrix(&(q + qd * eps)) - chain.mass_matrix(&(q - qd * eps))) / (2.0 * eps);
        let c = chain.coriolis_matrix(&q, &qd);
        let n = md - c * 2.0;
        let tol = 1e-8 * scale * qd.amax().max(1.0);
        assert!((n + n.transpose()).amax() < tol, "M' - 2C not skew");
        assert!((md - c - c.transpose()).amax() < tol, "M' != C + C^T");
        assert_vec_close(
            &(c * qd),
            &chain.coriolis_times_qd(&q, &qd),
            1e-11,
            "C qd vs RNEA",
        );
    }
}

#[test]
fn coriolis_matrix_is_christoffel_consistent() {
    check_christoffel(&puma(), 12);
    check_christoffel(&general7(DhConvention::StandardDh), 13);
    check_christoffel(&general7(DhConvention::ModifiedDh), 14);
}

#[test]
fn puma_mass_matrix_is_symmetric_positive_definite() {
    let chain = puma();
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let limits = chain.joint_limits();
    for _ in 0..1000 {
        let q = Vector::<6>::from_fn(|i, _| rng.gen_range(limits[i][0]..limits[i][1]));
        let m = chain.mass_matrix(&q);
        assert_eq!(m, m.transpose());
        let eig = m.symmetric_eigenvalues();
        // The smallest eigenvalue is at least about the smallest reflected motor inertia.
        assert!(eig.min() > 0.1, "eigenvalues {eig:?} at {q:?}");
        assert!(m.cholesky().is_some());
    }
}

/// The standard-DH PUMA rewritten in modified DH, derived by hand: modified frame i =
/// standard frame i-1 moved by Rz(theta_i) Tz(d_i), so link i takes alpha_{i-1}, a_{i-1} of
/// the standard table, and its COM and inertia are mapped by Tx(a_i) Rx(alpha_i).
#[test]
fn standard_and_modified_dh_descriptions_of_the_puma_agree() {
    let std = fixture("puma560");
    let mut md = std.clone();
    md.convention = DhConvention::ModifiedDh;
    for i in 0..6 {
        let (a_prev, alpha_prev) = if i == 0 {
            (0.0, 0.0)
        } else {
            (std.links[i - 1].a_m, std.links[i - 1].alpha_rad)
        };
        let l = &std.links[i];
        let (s, c) = l.alpha_rad.sin_cos();
        let rx = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c);
        let com = Vector3::new(l.a_m, 0.0, 0.0) + rx * Vector3::from(l.com_m);
        let [ixx, iyy, izz, ixy, iyz, ixz] = l.inertia_kg_m2;
        let i3 = rx
            * nalgebra::Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
            * rx.transpose();
        let m = &mut md.links[i];
        m.a_m = a_prev;
        m.alpha_rad = alpha_prev;
        m.com_m = com.into();
        m.inertia_kg_m2 = inertia_entries(&i3);
    }
    let a = puma();
    let b = SerialChain::<6>::new(md).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    for _ in 0..100 {
        let q = rand_vec::<6>(&mut rng, 3.0);
        let qd = rand_vec::<6>(&mut rng, 2.0);
        let tau = rand_vec::<6>(&mut rng, 50.0);
        assert_mat_close(&a.mass_matrix(&q), &b.mass_matrix(&q), 1e-12, "M");
        assert_vec_close(
            &a.coriolis_times_qd(&q, &qd),
            &b.coriolis_times_qd(&q, &qd),
            1e-12,
            "C qd",
        );
        assert_mat_close(
            &a.coriolis_matrix(&q, &qd),
            &b.coriolis_matrix(&q, &qd),
            1e-11,
            "C",
        );
        assert_vec_close(&a.gravity(&q), &b.gravity(&q), 1e-12, "g");
        assert_vec_close(
            &a.forward_dynamics(&q, &qd, &tau),
            &b.forward_dynamics(&q, &qd, &tau),
            1e-10,
            "qdd",
        );
    }
}

/// Gravity torques of the PUMA 560 derived by hand from the DH table (Robotics Toolbox
/// `mdl_puma560`, base z up, g = 9.81 m/s^2).
///
/// At qs = (0, 0, -pi/2, 0, 0, 0) the arm is stretched along x0: frame 1 has x1 = x0,
/// y1 = z0, z1 = -y0; frame 2 is frame 1 moved by a2 = 0.4318 along x0; frame 3 has x3 = -z0,
/// y3 = y0, z3 = x0 and origin (a2, -d3, -a3) = (0.4318, -0.15005, -0.0203); frames 4-6 sit at
/// (a2 + d4, -d3, -a3) with z4 = -y0, y4 = x0 and z5 = z6 = x0. The centres of mass then have
/// base x coordinates
///   c2: 0.4318 - 0.3638 = 0.068          c3: 0.4318 + 0.070 = 0.5018
///   c4: 0.8636 + 0.019 = 0.8826           c5: 0.8636          c6: 0.8636 + 0.032 = 0.8956
/// and base z coordinates 0.006 (c2), 0 (c3), -0.0203 (c4..c6). Joints 2, 3 and 5 turn about
/// -y0 through x = 0, 0.4318 and 0.8636, so `g_j = 9.81 * sum_{i >= j} m_i (x_i - x_axis_j)`;
/// joints 1 (z0 vertical), 4 and 6 (x0 axes through c4..c6) carry no gravity load.
/// At qr = (0, pi/2, -pi/2, 0, 0, 0) the same arm is turned up by +90 deg about -y0 through
/// the origin (x -> -z_old), so `g_2 = -9.81 * sum m_i z_i`, `g_3 = -9.81 * sum_{i>=3} m_i z_i`.
///
/// These agree with the figures printed in Corke's Robotics, Vision and Control for
/// `p560.gravload(qs)` = (0, 46.0069, 8.7722, 0, 0.0283, 0) and `p560.gravload(qr)` =
/// (0, -0.7752, 0.2489, 0, 0, 0), checked to their 4 decimals.
#[test]
fn puma_gravity_torques_match_hand_derivation() {
    let chain = puma();
    let g = 9.81;
    let m = [0.0, 17.4, 4.8, 0.82, 0.34, 0.09];
    let x = [0.0, 0.068, 0.5018, 0.8826, 0.8636, 0.8956];
    let z = [0.0, 0.006, 0.0, -0.0203, -0.0203, -0.0203];
    let lever = |from: usize, axis_x: f64| -> f64 {
        (from..6).map(|i| m[i] * (x[i] - axis_x)).sum::<f64>() * g
    };
    let qs =
        Vector::<6>::from_column_slice(&[0.0, 0.0, -std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0]);
    let hand = Vector::<6>::from_column_slice(&[
        0.0,
        lever(1, 0.0),
        lever(2, 0.4318),
        0.0,
        lever(5, 0.8636),
        0.0,
    ]);
    let got = chain.gravity(&qs);
    assert!((got - hand).amax() < 1e-12, "{got:?} vs {hand:?}");
    let published = [0.0, 46.0069, 8.7722, 0.0, 0.0283, 0.0];
    for i in 0..6 {
        assert!(
            (got[i] - published[i]).abs() < 5e-5,
            "qs joint {}: {}",
            i + 1,
            got[i]
        );
    }
    let mut qr = qs;
    qr[1] = std::f64::consts::FRAC_PI_2;
    let up = |from: usize| -> f64 { -(from..6).map(|i| m[i] * z[i]).sum::<f64>() * g };
    let hand = Vector::<6>::from_column_slice(&[0.0, up(1), up(2), 0.0, 0.0, 0.0]);
    let got = chain.gravity(&qr);
    assert!((got - hand).amax() < 1e-12, "{got:?} vs {hand:?}");
    let published = [0.0, -0.7752, 0.2489, 0.0, 0.0, 0.0];
    for i in 0..6 {
        assert!(
            (got[i] - published[i]).abs() < 5e-5,
            "qr joint {}: {}",
            i + 1,
            got[i]
        );
    }
}

#[test]
fn arbitrary_parameters_never_panic() {
    // Extreme and degenerate values: construction either fails with an error or yields a
    // chain whose algorithms run (possibly returning non-finite numbers) without panicking.
    let pool = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        1e-300,
        1e300,
        -1e300,
        f64::MAX,
        f64::MIN_POSITIVE,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.3,
        2.5,
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    let pick = |rng: &mut ChaCha8Rng, base: f64| {
        if rng.gen_bool(0.03) {
            pool[rng.gen_range(0..pool.len())]
        } else {
            base
        }
    };
    let (mut ok, mut err) = (0, 0);
    for _ in 0..3000 {
        let mut p = fixture("puma560");
        for g in &mut p.gravity_m_s2 {
            *g = pick(&mut rng, *g);
        }
        for l in &mut p.links {
            l.a_m = pick(&mut rng, l.a_m);
            l.alpha_rad = pick(&mut rng, l.alpha_rad);
            l.mass_kg = pick(&mut rng, l.mass_kg);
            l.com_m[1] = pick(&mut rng, l.com_m[1]);
            l.inertia_kg_m2[rng.gen_range(0..6)] = pick(&mut rng, 0.1);
            l.motor_inertia_kg_m2 = pick(&mut rng, l.motor_inertia_kg_m2);
            l.gear_ratio = pick(&mut rng, l.gear_ratio);
            l.torque_limit_nm = pick(&mut rng, l.torque_limit_nm);
            l.joint_limits_rad[0] = pick(&mut rng, l.joint_limits_rad[0]);
        }
        match SerialChain::<6>::new(p) {
            Ok(chain) => {
                ok += 1;
                let q = rand_vec::<6>(&mut rng, 3.0);
                let qd = rand_vec::<6>(&mut rng, 3.0);
                let _ = chain.forward_dynamics(&q, &qd, &qd);
                let _ = chain.coriolis_matrix(&q, &qd);
                let _ = chain.kinetic_energy(&q, &qd) + chain.potential_energy(&q);
            }
            Err(e) => {
                err += 1;
                assert!(!e.to_string().is_empty());
            }
        }
    }
    assert!(ok > 0 && err > 0, "ok {ok}, err {err}");
}
